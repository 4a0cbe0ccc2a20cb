"""Benchmark: real-time factor of ``aarwake fly`` (simulated seconds per wall-clock second).

Run by hand (not part of the test suite): ``python benchmarks/bench_fly.py [--duration S] [--repeats N] [--no-record]
[--record PATH]``.

For each receiver (f16, A320) and coupling (none, single-point, and loads when the
receiver-loads FMU is available), a station-keeping flight of ``--duration`` s at 120 Hz is
flown ``--repeats`` times, the runs of the different cases interleaved so that all see the same
machine load. Reported, medians over the repeats: the loop's real-time factor (the steps:
JSBSim, the FMU, the autopilot, the history), the set-up time (table, FMU instantiation and
initialization, JSBSim load and trim) and the real-time factor of the whole run, set-up included.
The targets: >= 50 with the single-point FMU, >= 20 with the loads FMU. The figures go to the
record (benchmarks/figures.json, rendered as docs/figures.md) unless ``--no-record``.
"""

from __future__ import annotations

import argparse
import statistics

from aarwake.fly import fly
from aarwake.fly.master import single_point_fmu
from aarwake.shipped import default_table_path
from figures import add_record_options, publish, start


#: the names the record gives the receivers and couplings
AIRCRAFT = {"f16": "F-16", "A320": "A320"}
COUPLINGS = {"none": "no wake", "single-point": "single point", "loads": "loads"}
RATE_HZ = 120


def recorded_figures(duration_s, times):
    """The figures this benchmark records: per case ((aircraft, coupling) -> the runs' ``timing_s``),
    medians over the runs of the loop's and the whole run's real-time factor, the step and the set-up."""
    rows = []
    for (aircraft, coupling), runs in times.items():
        loop_s = statistics.median(t["loop"] for t in runs)
        setup_s = statistics.median(t["setup"] for t in runs)
        case = f"{AIRCRAFT[aircraft]}, {COUPLINGS[coupling]}"
        rows += [
            (f"{case}: loop real-time factor", round(duration_s / loop_s), ""),
            (f"{case}: per step", round(loop_s / (duration_s * RATE_HZ) * 1e6, 1), "us"),
            (f"{case}: set-up", round(setup_s, 3), "s"),
            (
                f"{case}: whole-run real-time factor ({duration_s:g} s flight)",
                round(duration_s / (loop_s + setup_s)),
                "",
            ),
        ]
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=60.0, help="simulated seconds per flight (default 60)")
    ap.add_argument("--repeats", type=int, default=5, help="flights per case (default 5)")
    add_record_options(ap)
    args = ap.parse_args(argv)
    load = start("bench_fly.py")
    single_point_fmu(default_table_path())  # built once, outside the timing
    cases = [(a, m) for a in AIRCRAFT for m in ("none", "single-point")]
    try:
        import aarwake.fmus.loads  # noqa: F401

        cases += [(a, "loads") for a in AIRCRAFT]
    except ImportError:
        print("loads: not measured, aarwake.fmus.loads (the receiver-loads FMU) is not installed")
    times = {c: [] for c in cases}
    for r in range(args.repeats):
        for c in cases if r % 2 == 0 else cases[::-1]:
            f = fly(c[0], c[1], "station", duration_s=args.duration, rate_hz=RATE_HZ)
            times[c].append(f.timing_s)
    print(f"station keeping, {args.duration:g} s at {RATE_HZ} Hz, medians of {args.repeats}:")
    publish("bench_fly.py", recorded_figures(args.duration, times), load, args)


if __name__ == "__main__":
    main()
