"""Benchmark: the accuracy study's full map, both models trimmed, against a 60 s target.

Run by hand (not part of the test suite): ``python benchmarks/bench_study.py [--repeats N] [--n-y N] [--no-record]
[--record PATH]``.

What is measured, in one process, on the shipped VC10 table and the shipped Tornado:

- the full map of the study's defaults (``StudySettings``: 31 positions across y x 11 heights =
  341 positions one span behind the tanker), every position trimmed in the exact model and in
  both single-point variants (:func:`aarwake.receiver.study.run_map`), with the single-point inputs from
  the FMU through fmpy (the study's default) and, side by side, from the same numpy code in
  process. Each configuration runs ``--repeats`` times, interleaved (FMU, direct, FMU, ...) so
  both see the same machine load; the figures are medians.
- the exact model's kernel throughput: point-segment pairs per second over its resamplings
  (one batched kernel call per resampling, all positions' control and force points together).

The target: the full map (>= 300 positions, both models trimmed) in <= 60 s. The figures go to
the record (benchmarks/figures.json, rendered as docs/figures.md) unless ``--no-record``.
"""

from __future__ import annotations

import argparse
import sys
import time

from aarwake.receiver.model import Receiver, flight_condition
from aarwake.shipped import default_receiver_path
from aarwake.receiver.study import StudySettings, map_positions, run_map
from aarwake.shipped import default_table_path
from aarwake.runtime.table import load_table
from aarwake.study_sources import single_point_source
from figures import add_record_options, publish, start

TARGET_S = 60.0


def recorded_figures(n_positions, median_runs):
    """The figures this benchmark records: ``median_runs`` is source ("fmu", "direct") -> the run
    with the median total, (total seconds, the run's timings_s, its outer iterations)."""
    fmu_s, direct_s = median_runs["fmu"][0], median_runs["direct"][0]
    return [
        (f"study map ({n_positions} positions), single point through the FMU, median total", round(fmu_s, 2), "s"),
        (f"study map ({n_positions} positions), single point in-process, median total", round(direct_s, 2), "s"),
        ("study map, exact trim in the median FMU run", round(median_runs["fmu"][1]["exact"], 2), "s"),
        ("study map, FMU / in-process", round(fmu_s / direct_s, 2), ""),
    ]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--n-y", type=int, default=StudySettings().n_y)
    add_record_options(ap)
    a = ap.parse_args(argv)
    load = start("bench_study.py")
    s = StudySettings(n_y=a.n_y)
    table = load_table(default_table_path())
    fc = flight_condition(table)
    t0 = time.perf_counter()
    receiver = Receiver.from_file(default_receiver_path(), fc.mach)
    t_receiver = time.perf_counter() - t0
    pos = map_positions(table, s.x_spans, s.y_max_spans, s.n_y, s.heights_m)
    sources = {"fmu": single_point_source("fmu", table), "direct": single_point_source("direct", table)}
    # warm-up: numba compilation and the first FMU extraction are not the map's cost
    run_map(receiver, table, pos[:4], sources["direct"], progress=False)
    runs = {k: [] for k in sources}
    for _ in range(a.repeats):
        for name, src in sources.items():
            t = time.perf_counter()
            res = run_map(receiver, table, pos, src, s.tol_rad, progress=False)
            total = time.perf_counter() - t
            runs[name].append((total, res["timings_s"], res["outer_iterations"]))
    sources["fmu"].close()
    n_points = receiver.sample_points_m().shape[0]
    n_seg = table.segments_m.shape[0]
    print(
        f"map: {pos.shape[0]} positions, receiver {receiver.n} panels ({n_points} wake points each), "
        f"table {n_seg} segments; receiver set-up (lattice, LU, force influence) {t_receiver:.3f} s"
    )
    median_runs = {}
    for name, rr in runs.items():
        # the run with the median total, reported whole so that its parts add up
        tot, t, it = median_runs[name] = sorted(rr, key=lambda r: r[0])[len(rr) // 2]
        pairs = it["exact"] * pos.shape[0] * n_points * n_seg
        print(
            f"single point from {name:6s}: total {tot:6.2f} s (median of {len(rr)}: "
            f"{', '.join(f'{r[0]:.2f}' for r in rr)}); in that run exact trim {t['exact']:6.2f} s "
            f"({it['exact']} resamplings, {pairs / t['exact'] / 1e9:.2f} G pairs/s incl. the trim's solves), "
            f"single-point trims {t['sp']:5.2f} + {t['sp1']:5.2f} s ({it['sp']} + {it['sp1']} resamplings)"
        )
    slowest_s = max(run[0] for run in median_runs.values())
    print(
        f"target {TARGET_S:.0f} s: {'met' if slowest_s <= TARGET_S else 'NOT met'} (slowest median {slowest_s:.2f} s)"
    )
    publish("bench_study.py", recorded_figures(pos.shape[0], median_runs), load, a)
    return 0


if __name__ == "__main__":
    sys.exit(main())
