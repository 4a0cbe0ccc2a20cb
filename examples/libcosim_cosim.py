"""The AARWake FMU in OSP libcosim (libcosimpy): a receiver flown across the wake, step by step.

    python examples/libcosim_cosim.py                       # builds the FMU from the shipped table
    python examples/libcosim_cosim.py --fmu build/AARWake.fmu --z 3.0 --points 9

libcosim is the second FMI importer the project is checked with (fmpy is the first). The
receiver CG is moved along y at x = -b (one tanker span behind the wing apex) and a fixed
height z (m, down), wings level, by an override manipulator before each step; a last-value
observer reads the outputs after it. Each row is checked against the package's own
single-point model at the same inputs (the FMU runs that very code, so they agree exactly).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimManipulator import CosimManipulator
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

from aarwake.fmus.build import build_fmu
from aarwake.runtime.single_point import POINT_OUTPUTS, single_point_floats
from aarwake.shipped import default_table_path
from aarwake.runtime.table import load_table


def traverse(fmu_path, x_m, y_m, z_m, step_s=0.1):
    """Outputs (name -> array) of the FMU in libcosim for each y in ``y_m``, one step per position."""
    log_output_level(CosimLogLevel.WARNING)  # libcosim logs every FMI call at its default level
    execution = CosimExecution.from_step_size(step_size=int(round(step_s * 1e9)))  # ns
    index = execution.add_local_slave(local_slave=CosimLocalSlave(fmu_path=str(fmu_path), instance_name="wake"))
    ref = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    manipulator = CosimManipulator.create_override()
    execution.add_manipulator(manipulator=manipulator)
    execution.real_initial_value(index, ref["x"], float(x_m))
    execution.real_initial_value(index, ref["y"], float(y_m[0]))
    execution.real_initial_value(index, ref["z"], float(z_m))
    out = {name: np.empty(len(y_m)) for name in POINT_OUTPUTS}
    out["in_table"] = np.empty(len(y_m), dtype=bool)
    for k, y in enumerate(y_m):
        manipulator.slave_real_values(index, [ref["y"]], [float(y)])
        execution.step()
        for name, value in zip(POINT_OUTPUTS, observer.last_real_values(index, [ref[n] for n in POINT_OUTPUTS])):
            out[name][k] = value
        out["in_table"][k] = observer.last_boolean_values(index, [ref["in_table"]])[0]
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--fmu", type=Path, default=None, help="an AARWake FMU (default: build one in a temporary folder)"
    )
    parser.add_argument(
        "--table",
        type=Path,
        default=None,
        help="table to build the FMU from, and to check it against (default: the shipped one)",
    )
    parser.add_argument(
        "--z", type=float, default=3.0, help="height of the traverse, m below the wing apex (default 3)"
    )
    parser.add_argument("--points", type=int, default=9, help="positions along the traverse (default 9)")
    args = parser.parse_args(argv)
    table_path = args.table or default_table_path()
    table = load_table(table_path)
    b = table.span_m
    y = np.linspace(-0.6 * b, 0.6 * b, args.points)
    with tempfile.TemporaryDirectory(prefix="aarwake_example_") as work:
        fmu_path = args.fmu or build_fmu(table_path, Path(work) / "AARWake.fmu")
        out = traverse(fmu_path, -b, y, args.z)

    print(f"libcosim: lateral traverse at x = {-b:.2f} m, z = {args.z:.2f} m (tanker axes), wings level")
    print(f"{'y m':>8} {'v_w m/s':>9} {'w_w m/s':>9} {'P1w rad/s':>10} {'P2w rad/s':>10}  in_table")
    worst = 0.0
    for k, yk in enumerate(y):
        expected, inside = single_point_floats(table, -b, float(yk), args.z, 0.0, 0.0, 0.0, table.V_ref_mps)
        worst = max(worst, max(abs(out[n][k] - e) for n, e in zip(POINT_OUTPUTS, expected)))
        assert bool(out["in_table"][k]) == inside
        print(
            f"{yk:8.2f} {out['v_w'][k]:9.3f} {out['w_w'][k]:9.3f} {out['p_w'][k]:10.4f} {out['p2_w'][k]:10.4f}  "
            f"{bool(out['in_table'][k])}"
        )
    print(f"largest difference from aarwake.runtime.single_point at the same inputs: {worst:.1e}")
    if worst > 1e-9:
        raise SystemExit("the FMU in libcosim disagrees with the package's single-point model")
    return out


if __name__ == "__main__":
    main()
