"""Benchmark: ``aarwake fly --model loads`` with the native (C) loads FMU beside the pythonfmu one.

Run by hand (not part of the test suite): ``python benchmarks/bench_fly_native.py [--duration S]
[--repeats N] [--fmi-version 2|3]``. Needs a C compiler (the native FMU is built) and jsbsim.

For each receiver (f16, A320), a station-keeping flight of ``--duration`` s at 120 Hz with the
native AARWakeLoadsNative FMU, with the pythonfmu AARWakeLoads FMU (both built once, outside the
timing, as ``aarwake fly`` builds them) and without a wake (``--model none``: the floor),
``--repeats`` times, the cases interleaved (the order
reversed every other repeat) so that all see the same machine load. Reported, medians over the
repeats: the loop's real-time factor and cost a step (JSBSim, the FMU, the autopilot, the
history), the set-up (table, FMU instantiation and initialization, JSBSim load and trim) and the
real-time factor of the whole run, set-up included (the build not). Target: a whole-run real-time
factor of at least 100 with the native FMU for both receivers. (benchmarks/bench_fly.py measures
the other couplings.)
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import statistics
import sys
import tempfile
from pathlib import Path

from aarwake.fly import fly
from aarwake.fly.jsbsim_model import receiver
from aarwake.fly.master import loads_fmu
from aarwake.fmus.native_loads import build_native_loads_fmu
from aarwake.shipped import default_table_path

RECEIVERS = ("f16", "A320")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=60.0, help="simulated seconds per flight (default 60)")
    ap.add_argument("--repeats", type=int, default=5, help="flights per case (default 5)")
    ap.add_argument("--fmi-version", type=int, default=2, choices=(2, 3), help="the native FMU's (default 2)")
    args = ap.parse_args(argv)
    table = default_table_path()
    with tempfile.TemporaryDirectory(prefix="bench_fly_native_") as work:
        fmus = {}
        for a in RECEIVERS:  # built once, outside the timing
            fmus[(a, "pythonfmu")] = loads_fmu(receiver(a), table, kind="pythonfmu")
            fmus[(a, "native")] = build_native_loads_fmu(
                receiver(a).geometry_path(),
                table,
                Path(work) / a / "AARWakeLoadsNative.fmu",
                fmi_version=args.fmi_version,
            )
        # the no-wake baseline: JSBSim, the autopilot and the history alone (the floor under both)
        cases = [(a, kind) for a in RECEIVERS for kind in ("none", "pythonfmu", "native")]
        print(
            f"{datetime.datetime.now().isoformat(timespec='minutes')}, {platform.node()}, "
            f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, Python {sys.version.split()[0]}; "
            "load average at start " + ", ".join(f"{v:.2f}" for v in os.getloadavg())
        )
        times = {c: [] for c in cases}
        for r in range(args.repeats):
            for c in cases if r % 2 == 0 else cases[::-1]:
                model = "none" if c[1] == "none" else "loads"
                f = fly(c[0], model, "station", duration_s=args.duration, loads_fmu_path=fmus.get(c))
                times[c].append(f.timing_s)
    print(
        f"station keeping, --model loads, {args.duration:g} s at 120 Hz, medians of {args.repeats} "
        f"(native: FMI {args.fmi_version}.0):"
    )
    print(f"{'aircraft':8} {'coupling':10} {'loop RTF':>9} {'µs/step':>8} {'set-up s':>9} {'whole RTF':>10}")
    for (a, kind), ts in times.items():
        loop = statistics.median(t["loop"] for t in ts)
        setup = statistics.median(t["setup"] for t in ts)
        print(
            f"{a:8} {kind:10} {args.duration / loop:9.0f} {loop / (args.duration * 120) * 1e6:8.1f} {setup:9.3f} "
            f"{args.duration / (loop + setup):10.0f}"
        )
    print("load average at end: " + ", ".join(f"{v:.2f}" for v in os.getloadavg()))


if __name__ == "__main__":
    main()
