"""Fly the note's upset with the library API: an F-16 held just inboard of the tanker's starboard tip vortex, then let go.

    python examples/fly_release.py
    python examples/fly_release.py --model none --duration 4 --out out/release

Uses :func:`aarwake.fly.fly` (JSBSim's f16 and the single-point FMU, stepped together at 120 Hz)
and prints what the aircraft did; with --out it also writes flight.csv and the plots.
Needs jsbsim (pip install -e ".[fly]").
"""

from __future__ import annotations

import argparse

from aarwake.fly import fly, write_outputs
from aarwake.fly.master import summary


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--model", default="single-point", choices=("none", "single-point"), help="wake coupling (default single-point)"
    )
    parser.add_argument("--duration", type=float, default=None, help="simulated seconds (default: the scenario's, 8)")
    parser.add_argument("--out", default=None, help="folder for flight.csv and the plots (default: none)")
    args = parser.parse_args(argv)

    flight = fly("f16", args.model, "release", duration_s=args.duration)
    s = summary(flight)
    x, y, z = flight.start_T_m
    print(f"F-16 released at y = {y:.2f} m, z = {z:.2f} m, {-x:.2f} m behind the tanker's apex ({args.model}):")
    print(
        f"  peak bank {s['peak_bank_deg']:+.1f} deg at {s['peak_bank_t_s']:.2f} s, peak roll rate "
        f"{s['peak_roll_rate_degps']:+.1f} deg/s"
    )
    print(
        f"  after {s['duration_s']:g} s: {s['lateral_displacement_m']:+.2f} m sideways (starboard +), "
        f"{s['vertical_displacement_m']:+.2f} m vertically (down +)"
    )
    if args.out:
        for path in write_outputs(flight, args.out):
            print(f"wrote {path}")


if __name__ == "__main__":
    main()
