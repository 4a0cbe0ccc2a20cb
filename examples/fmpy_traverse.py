"""Lateral traverse one tanker span behind the tanker, through the AARWake FMU in fmpy.

    python examples/fmpy_traverse.py                 # builds the FMU from the shipped table
    python examples/fmpy_traverse.py --fmu build/AARWake.fmu --z 3.0 --rows 9

The receiver CG moves along y from -0.8 to +0.8 tanker spans at x = -b (one span behind the
wing apex) and a fixed height z (m, down), wings level, over 20 s in steps of 0.01 s; the
script prints the FMU's outputs at evenly spaced rows. The wake velocities are in m/s (W_w > 0
is downwash), the equivalent rates in deg/s.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from fmpy import read_model_description

from aarwake.fmus.build import build_fmu
from aarwake.fmus.drive import input_signals, simulate


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--fmu", type=Path, default=None, help="an AARWake FMU (default: build one in a temporary folder)"
    )
    parser.add_argument(
        "--table",
        type=Path,
        default=None,
        help="table to build the FMU from when --fmu is not given (default: the shipped one)",
    )
    parser.add_argument(
        "--z", type=float, default=2.0, help="height of the traverse, m below the wing apex (default 2)"
    )
    parser.add_argument("--rows", type=int, default=11, help="rows to print (default 11)")
    args = parser.parse_args(argv)

    with tempfile.TemporaryDirectory(prefix="aarwake_example_") as work:
        fmu_path = args.fmu or build_fmu(args.table, Path(work) / "AARWake.fmu")
        # the FMU's x starts one tanker span behind the apex: its start value gives the span
        start_x_m = next(float(v.start) for v in read_model_description(str(fmu_path)).modelVariables if v.name == "x")
        span_m = -start_x_m
        step_s, duration_s = 0.01, 20.0
        time_s = np.linspace(0.0, duration_s, int(round(duration_s / step_s)) + 1)
        signals = input_signals(
            time_s, x_m=-span_m, y_m=np.linspace(-0.8 * span_m, 0.8 * span_m, time_s.size), z_m=args.z
        )
        result = simulate(fmu_path, signals, step_s)

    # the outputs at time t come from the inputs applied at the start of the step that ended there
    applied_y_m = np.interp(np.maximum(result["time"] - step_s, 0.0), signals["time"], signals["y"])
    rows = np.linspace(0, len(result) - 1, args.rows).round().astype(int)
    deg = 180.0 / np.pi
    print(f"lateral traverse at x = {-span_m:.2f} m, z = {args.z:.2f} m (tanker axes), wings level")
    print(
        f"{'y m':>8} {'u_w':>7} {'v_w':>7} {'w_w':>7} {'P1w':>8} {'P2w':>8} {'Q_w':>8} {'R1w':>8} {'R2w':>8}  in_table"
    )
    print(f"{'':>8} {'m/s':>7} {'m/s':>7} {'m/s':>7} {'deg/s':>8} {'deg/s':>8} {'deg/s':>8} {'deg/s':>8} {'deg/s':>8}")
    for k in rows:
        r = result[k]
        print(
            f"{applied_y_m[k]:8.2f} {r['u_w']:7.3f} {r['v_w']:7.3f} {r['w_w']:7.3f} {r['p_w'] * deg:8.3f} "
            f"{r['p2_w'] * deg:8.3f} {r['q_w'] * deg:8.3f} {r['r_w'] * deg:8.3f} {r['r2_w'] * deg:8.3f}  "
            f"{bool(r['in_table'])}"
        )
    return result


if __name__ == "__main__":
    main()
