"""Benchmark: the smoothed Biot-Savart kernel in point-segment pairs per second, float64.

Run by hand (not part of the test suite): ``python benchmarks/bench_kernel.py [--points N]
[--segments M] [--repeats R] [--no-record] [--record PATH]``.

What is measured, in one process, side by side: ``aarwake.kernel.segment_velocity`` (velocity)
and ``segment_velocity_gradient`` (velocity and its analytic 3 x 3 gradient) on the same N
random points and M random segments (a wake-like size: the default table samples ~18k
segments), after a warm-up call that compiles them. The two are interleaved repeat by repeat
so that both see the same machine load; the figures are medians over the repeats of
N * M / wall time, with all of numba's threads (``numba.get_num_threads()``). The
target: velocity >= 0.8 G pairs/s on the project's two-core machine.

Then the same for the velocity of the shipped table's marched wake, the general kernel on its
segments against ``row_segment_velocity`` on its nodes (one square root per pair instead of
two), side by side. The figures go to the record (benchmarks/figures.json, rendered as
docs/figures.md) unless ``--no-record``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numba
import numpy as np

from aarwake.kernel import segment_velocity, segment_velocity_gradient
from aarwake.tanker.layout import row_layout
from figures import add_record_options, publish, start


def _columns(rng, n, m):
    pts = [np.ascontiguousarray(rng.uniform(-50, 50, n)) for _ in range(3)]
    a = rng.uniform(-50, 50, (m, 3))
    b = a + rng.normal(0, 1.0, (m, 3))
    seg = [np.ascontiguousarray(a[:, k]) for k in range(3)] + [np.ascontiguousarray(b[:, k]) for k in range(3)]
    return pts, seg, np.ascontiguousarray(rng.normal(size=m))


def run(n_points=4096, n_segments=18_000, repeats=7, delta=0.4455):
    rng = np.random.default_rng(1)
    pts, seg, gam = _columns(rng, n_points, n_segments)
    funcs = {"velocity": segment_velocity, "velocity + gradient": segment_velocity_gradient}
    for f in funcs.values():  # compile (or load the cache) outside the timing
        f(*[p[:8] for p in pts], *seg, gam, delta)
    times = {k: [] for k in funcs}
    for r in range(repeats):
        order = list(funcs) if r % 2 == 0 else list(funcs)[::-1]
        for name in order:
            t0 = time.perf_counter()
            funcs[name](*pts, *seg, gam, delta)
            times[name].append(time.perf_counter() - t0)
    pairs = n_points * n_segments
    return {
        name: {"median_s": statistics.median(t), "pairs_per_s": pairs / statistics.median(t)}
        for name, t in times.items()
    }


def run_wake(n_points=4096, repeats=7, table_path=None):
    """The shipped table's marched wake (17,812 segments in 292 rows of 61) at random points of
    its grid, side by side: the general kernel on its segments and the row kernel on its nodes,
    the same sum (aarwake.kernel.row_segment_velocity), interleaved repeat by repeat."""
    from aarwake.kernel import row_segment_velocity, segment_rows
    from aarwake.shipped import default_table_path
    from aarwake.runtime.table import load_table

    table = load_table(table_path or default_table_path())
    first, n_rows, n_f = row_layout(table)
    gamma = np.asarray(table.gamma_m, float) * table.V_ref_mps
    delta = float(table.meta["delta_m"])
    nodes, gamma_f = segment_rows(table.segments_m, gamma, first, n_rows, n_f)
    rows = np.asarray(table.segments_m, float)[first : first + n_rows * n_f]
    rng = np.random.default_rng(2)
    lo, hi = np.array([b[0] for b in table.bounds_m]), np.array([b[1] for b in table.bounds_m])
    p = lo + (hi - lo) * rng.random((n_points, 3))
    pts = [np.ascontiguousarray(p[:, k]) for k in range(3)]
    seg = [np.ascontiguousarray(rows[:, e, k]) for e in (0, 1) for k in range(3)]
    g_seg = np.ascontiguousarray(gamma[first : first + n_rows * n_f])
    node_cols = [np.ascontiguousarray(nodes[:, k]) for k in range(3)]
    funcs = {
        "velocity, general kernel": lambda: segment_velocity(*pts, *seg, g_seg, delta),
        "velocity, row kernel": lambda: row_segment_velocity(*pts, *node_cols, n_f, gamma_f, delta),
    }
    a, b = (f() for f in funcs.values())  # compile or load the cache; and the two agree
    assert max(np.abs(x - y).max() for x, y in zip(a, b)) <= 1e-12 * max(np.abs(x).max() for x in a)
    times = {k: [] for k in funcs}
    for r in range(repeats):
        for name in list(funcs) if r % 2 == 0 else list(funcs)[::-1]:
            t0 = time.perf_counter()
            funcs[name]()
            times[name].append(time.perf_counter() - t0)
    pairs = n_points * rows.shape[0]
    return rows.shape[0], {
        name: {"median_s": statistics.median(t), "pairs_per_s": pairs / statistics.median(t)}
        for name, t in times.items()
    }


def recorded_figures(threads, res, wake):
    """The figures this benchmark records (``run``'s and ``run_wake``'s results), in G pairs/s."""
    v, g = res["velocity"]["pairs_per_s"], res["velocity + gradient"]["pairs_per_s"]
    general, row = wake["velocity, general kernel"]["pairs_per_s"], wake["velocity, row kernel"]["pairs_per_s"]
    return [
        (f"kernel, velocity, {threads} threads", round(v / 1e9, 3), "G pairs/s"),
        (f"kernel, velocity + gradient, {threads} threads", round(g / 1e9, 3), "G pairs/s"),
        ("kernel, velocity / velocity + gradient", round(v / g, 2), ""),
        ("the wake's marched rows: row kernel", round(row / 1e9, 3), "G pairs/s"),
        ("the wake's marched rows: general kernel", round(general / 1e9, 3), "G pairs/s"),
        ("the wake's marched rows: row kernel / general kernel", round(row / general, 2), ""),
    ]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--points", type=int, default=4096)
    ap.add_argument("--segments", type=int, default=18_000)
    ap.add_argument("--repeats", type=int, default=7)
    add_record_options(ap)
    args = ap.parse_args(argv)
    load = start("bench_kernel.py")
    res = run(args.points, args.segments, args.repeats)
    print(
        f"kernel benchmark: {args.points} points x {args.segments} segments, float64, "
        f"{numba.get_num_threads()} numba threads, median of {args.repeats} repeats"
    )
    m, wake = run_wake(args.points, args.repeats)
    print(f"the shipped table's marched wake: {args.points} points x {m} segments, median of {args.repeats} repeats")
    print("| kernel | median time (s) |\n| --- | --- |")
    for name, r in {**res, **wake}.items():
        print(f"| {name} | {r['median_s']:.4f} |")
    publish("bench_kernel.py", recorded_figures(numba.get_num_threads(), res, wake), load, args)


if __name__ == "__main__":
    main()
