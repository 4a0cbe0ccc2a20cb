"""Benchmark: full regeneration of the default wake table, its stages, and how the roll-up scales.

Run by hand (not part of the test suite): ``python benchmarks/bench_regenerate.py [--repeats R]
[--no-scaling] [--convergence] [--no-record] [--record PATH]``.

What is measured, in one process:

1. the default regeneration, exactly what ``aarwake regenerate`` does with the shipped
   ``vc10.toml`` (lattice, roll-up, grid design and sampling, 10,000-point accuracy check,
   atomic write to a temporary folder), ``R`` times after a warm-up run that loads numba's
   cache; per stage and total, medians. The target: total <= 120 s on this machine.
2. roll-up scaling: the march alone (``compute_wake`` minus the lattice) for 21, 41, 61 and 81
   line vortices (10, 20, 30, 40 strips per side) at the default 292 steps, and for 73, 146 and
   292 steps (1.25, 2.5 and 5 spans) at 61 line vortices; medians of ``R`` runs each,
   interleaved, with the fitted exponent of time against each (the model: pairs ~ n_f^2 n_steps^2).
3. the march on one numba thread (the default, ``march_wake(threads=1)``) against all threads,
   interleaved, medians of ``R`` runs: with numba's OpenMP layer each of the march's 584 small
   kernel calls ends in a thread barrier, which is cheap on an idle machine and costly when
   other processes compete for the cores.
4. with ``--convergence`` (not a timing): how much the wake's field in the table's domain moves
   when the march is refined or lengthened: step halved, roll-up to 6 instead of 5 spans,
   far-wake extension 300 instead of 100 spans; differences of the velocity (|dv| / V) and
   of dW/dy * 6.955 m / V at 4,000 random points of the planes x = -1 and -3 spans (points
   within 3 delta of a segment left out).

The timings (1 to 3) go to the record (benchmarks/figures.json, rendered as docs/figures.md)
unless ``--no-record``.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from aarwake.tanker.tablegen import compute_wake, read_settings, read_tanker, regenerate
from aarwake.shipped import default_tanker_path
from figures import add_record_options, publish, start


def bench_default(repeats):
    stages = {}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "t.npz"
        regenerate(None, out, progress=False, force=True)  # warm-up: numba cache, imports (the file is ours)
        for _ in range(repeats):
            table = regenerate(None, out, progress=False, force=True)
            for k, v in table.timings_s.items():
                stages.setdefault(k, []).append(v)
    return {k: statistics.median(v) for k, v in stages.items()}, table


def _rollup_time(tanker, settings):
    model = compute_wake(tanker, settings, progress=False)
    return model.timings_s["rollup"], model.wake.n_line_vortices, model.wake.n_steps


def bench_scaling(repeats):
    base = read_tanker(default_tanker_path())
    ws, _ = read_settings(base)
    cases = []
    for n_side in (10, 20, 30, 40):
        cases.append(
            ("line vortices", read_tanker(default_tanker_path(), {"planform": {"n_span_per_side": n_side}}), ws)
        )
    for spans in (1.25, 2.5):
        cases.append(("steps", base, dataclasses.replace(ws, rollup_spans=spans)))
    times = [[] for _ in cases]
    for case in cases:  # warm-up
        _rollup_time(case[1], case[2])
    meta = [None] * len(cases)
    for r in range(repeats):
        order = range(len(cases)) if r % 2 == 0 else reversed(range(len(cases)))
        for i in order:
            t, nf, ns = _rollup_time(cases[i][1], cases[i][2])
            times[i].append(t)
            meta[i] = (nf, ns)
    rows = [(cases[i][0], meta[i][0], meta[i][1], statistics.median(times[i])) for i in range(len(cases))]
    return rows


def convergence():
    from aarwake.kernel import induced_velocity_gradient
    from aarwake.tanker.tablegen import min_distance_to_segments

    tanker = read_tanker(default_tanker_path())
    ws, _ = read_settings(tanker)
    b, V = tanker.span_m, tanker.flight.V_mps
    base = compute_wake(tanker, ws, progress=False)
    variants = {
        "step / 2": dataclasses.replace(ws, step_mean_chords=ws.step_mean_chords / 2),
        "roll-up 6 spans": dataclasses.replace(ws, rollup_spans=6.0),
        "extension 300 spans": dataclasses.replace(ws, extension_spans=300.0),
    }
    models = {k: compute_wake(tanker, v, progress=False) for k, v in variants.items()}
    rng = np.random.default_rng(3)
    rows = []
    for x_spans in (-1.0, -3.0):
        n = 4000
        pts = np.column_stack(
            (np.full(n, x_spans * b), rng.uniform(-0.8 * b, 0.8 * b, n), rng.uniform(-0.3 * b, 0.5 * b, n))
        )
        pts = pts[min_distance_to_segments(pts, base.segments()[0]) >= 3 * base.wake.delta_m]
        v0, g0 = induced_velocity_gradient(pts, *base.segments(), base.wake.delta_m)
        for name, m in models.items():
            v, g = induced_velocity_gradient(pts, *m.segments(), m.wake.delta_m)
            dv = np.linalg.norm(v - v0, axis=1) / V
            dp = np.abs(g[:, 1, 2] - g0[:, 1, 2]) * 6.955 / V
            rows.append((x_spans, name, np.percentile(dv, [50, 95, 100]), np.percentile(dp, [50, 95, 100])))
    return rows


def bench_threads(repeats):
    import numba

    from aarwake.tanker.rollup import march_wake

    tanker = read_tanker(default_tanker_path())
    ws, _ = read_settings(tanker)
    model = compute_wake(tanker, ws, progress=False)
    w = model.wake
    te = w.points_T_m[0]
    args = (
        te,
        w.gamma_m2ps,
        w.wing_segments_T_m,
        w.wing_gamma_m2ps,
        w.V_mps,
        w.step_m,
        w.n_steps,
        w.delta_m,
        float(np.linalg.norm(w.extension_end_T_m[0] - w.points_T_m[-1, 0])),
    )
    counts = {"1 thread": 1, f"{numba.config.NUMBA_NUM_THREADS} threads": numba.config.NUMBA_NUM_THREADS}
    times = {k: [] for k in counts}
    for r in range(repeats):
        for name in list(counts) if r % 2 == 0 else list(counts)[::-1]:
            t0 = time.perf_counter()
            march_wake(*args, threads=counts[name])
            times[name].append(time.perf_counter() - t0)
    return {k: statistics.median(v) for k, v in times.items()}


def _slope(xs, ys):
    return float(np.polyfit(np.log(xs), np.log(ys), 1)[0])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--no-scaling", action="store_true")
    ap.add_argument("--convergence", action="store_true", help="only the convergence study (item 3)")
    add_record_options(ap)
    args = ap.parse_args(argv)
    if args.convergence:
        print("| x (spans) | change | abs(dv)/V p50 / p95 / max | abs(d dW/dy) 6.955 m/V p50 / p95 / max |")
        print("| --- | --- | --- | --- |")
        for x_spans, name, dv, dp in convergence():
            print(
                f"| {x_spans:g} | {name} | "
                + " / ".join(f"{q:.1e}" for q in dv)
                + " | "
                + " / ".join(f"{q:.1e}" for q in dp)
                + " |"
            )
        return
    load = start("bench_regenerate.py")
    stages, table = bench_default(args.repeats)
    print(f"default regeneration, median of {args.repeats} runs")
    figures = default_figures(stages, table)
    if not args.no_scaling:
        rows = bench_scaling(args.repeats)
        print(f"\nroll-up scaling (march only), median of {args.repeats} runs:")
        print("| varied | line vortices | steps | roll-up (s) | point-segment pairs | G pairs/s |")
        print("| --- | --- | --- | --- | --- | --- |")
        for kind, nf, ns, t in rows:
            # per step: predictor and corrector, n_f points each, against the wing's 6 (n_f - 1) legs,
            # the rows marched so far and the n_f extensions
            pairs = sum(nf * (12 * (nf - 1) + (2 * k + 3) * nf) for k in range(ns))
            print(f"| {kind} | {nf} | {ns} | {t:.3f} | {pairs:.3g} | {pairs / t / 1e9:.3f} |")
        thr = bench_threads(args.repeats)
        fil = [(nf, t) for kind, nf, ns, t in rows if kind == "line vortices"]
        default_ns = fil and [ns for kind, nf, ns, t in rows if kind == "line vortices"][0]
        steps = [(ns, t) for kind, nf, ns, t in rows if kind == "steps"]
        steps.append((default_ns, [t for kind, nf, ns, t in rows if kind == "line vortices" and nf == 61][0]))
        print(
            f"fitted exponent of roll-up time: vs line vortices {_slope(*zip(*fil)):.2f}, "
            f"vs steps {_slope(*zip(*sorted(steps))):.2f} (pair count model: 2 and 2)"
        )
        figures += rollup_figures(rows, thr, table.meta)
    publish("bench_regenerate.py", figures, load, args)


def default_figures(stages, table):
    """The figures of the default regeneration: its stages' medians (``stages``: name -> seconds,
    as ``timings_s`` names them) and the sizes of the table it wrote."""
    meta = table.meta
    what = {
        "total": "default regeneration, median",
        "lattice": "of which the lattice (build, factorise, alpha for CL)",
        "rollup": f"of which the roll-up ({meta['n_steps']} steps x {meta['n_line_vortices']} line vortices)",
        "grid": f"of which the grid ({int(np.prod(table.shape)):,} nodes x {table.segments_m.shape[0]:,} segments)",
        "landmarks": "of which the landmark record",
        "accuracy": f"of which the accuracy check ({meta['accuracy']['n_points']:,} points)",
        "write": "of which the write",
    }
    unknown = sorted(set(stages) - set(what))
    if unknown:
        raise ValueError(f"regeneration stages {unknown} have no figure name: add them to default_figures")
    return [(what[k], round(stages[k], 2), "s") for k in what if k in stages]


def rollup_figures(rows, threads, meta):
    """The roll-up's figures: ``rows`` of ``bench_scaling`` (one thread each), ``threads`` of
    ``bench_threads`` (the default table's march by thread count, interleaved)."""
    figures = [
        (f"roll-up alone, {nf} line vortices x {ns} steps, one thread", round(t, 3), "s") for _, nf, ns, t in rows
    ]
    case = f"roll-up alone, {meta['n_line_vortices']} line vortices x {meta['n_steps']} steps"
    one, many = threads
    figures.append((f"{case}, {one}, interleaved with {many.split()[0]}", round(threads[one], 3), "s"))
    figures.append((f"{case}, {many}", round(threads[many], 3), "s"))
    return figures


if __name__ == "__main__":
    main()
