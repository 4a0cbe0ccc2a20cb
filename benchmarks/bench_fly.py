"""Benchmark: real-time factor of ``aarwake fly`` (simulated seconds per wall-clock second).

Run by hand (not part of the test suite): ``python benchmarks/bench_fly.py [--duration S] [--repeats N]``.

For each receiver (f16, A320) and coupling (none, single-point, and loads when the
receiver-loads FMU is available), a station-keeping flight of ``--duration`` s at 120 Hz is
flown ``--repeats`` times, the runs of the different cases interleaved so that all see the same
machine load. Reported, medians over the repeats: the loop's real-time factor (the steps:
JSBSim, the FMU, the autopilot, the history), the set-up time (table, FMU instantiation and
initialization, JSBSim load and trim) and the real-time factor of the whole run, set-up included.
The targets: >= 50 with the single-point FMU, >= 20 with the loads FMU.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import statistics
import sys

from aarwake.fly import fly
from aarwake.fly.master import single_point_fmu
from aarwake.shipped import default_table_path


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=60.0, help="simulated seconds per flight (default 60)")
    ap.add_argument("--repeats", type=int, default=5, help="flights per case (default 5)")
    args = ap.parse_args(argv)
    single_point_fmu(default_table_path())  # built once, outside the timing
    cases = [(a, m) for a in ("f16", "A320") for m in ("none", "single-point")]
    try:
        import aarwake.fmus.loads  # noqa: F401

        cases += [("f16", "loads"), ("A320", "loads")]
    except ImportError:
        print("loads: not measured, aarwake.fmus.loads (the receiver-loads FMU) is not installed")
    print(
        f"{datetime.datetime.now().isoformat(timespec='minutes')}, {platform.node()}, {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} CPUs, Python {sys.version.split()[0]}; load average at start "
        + ", ".join(f"{v:.2f}" for v in os.getloadavg())
    )
    times = {c: [] for c in cases}
    for r in range(args.repeats):
        for c in cases if r % 2 == 0 else cases[::-1]:
            f = fly(c[0], c[1], "station", duration_s=args.duration)
            times[c].append(f.timing_s)
    print(f"station keeping, {args.duration:g} s at 120 Hz, medians of {args.repeats}:")
    print(f"{'aircraft':8} {'model':13} {'loop RTF':>9} {'µs/step':>8} {'set-up s':>9} {'whole RTF':>10}")
    for (a, m), ts in times.items():
        loop = statistics.median(t["loop"] for t in ts)
        setup = statistics.median(t["setup"] for t in ts)
        print(
            f"{a:8} {m:13} {args.duration / loop:9.0f} {loop / (args.duration * 120) * 1e6:8.1f} {setup:9.3f} "
            f"{args.duration / (loop + setup):10.0f}"
        )
    print("load average at end: " + ", ".join(f"{v:.2f}" for v in os.getloadavg()))


if __name__ == "__main__":
    main()
