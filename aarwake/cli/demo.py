"""``aarwake demo``: build the FMU if needed and fly a receiver across the wake through fmpy
(:func:`aarwake.demo.single_point_traverse`, with --receiver :func:`aarwake.demo.loads_traverse`)."""

from __future__ import annotations

import numpy as np

from ..errors import UsageError
from .common import finite, force_parent, out_file, output_parent, receiver_file, table_parent, table_path

HELP = "build the FMU if needed and fly a receiver across the wake (fmpy)"


def add_parser(sub):
    p = sub.add_parser(
        "demo",
        parents=[
            table_parent(),
            output_parent("PNG", "plot to write (default: build/demo_traverse.png)", default="build/demo_traverse.png"),
            force_parent("the plot, and the FMU when it is (re)built,", plural=True, build_outputs=True),
        ],
        help=HELP,
        description="Build build/AARWake.fmu from the table if it is missing or stale, run a short "
        "fmpy co-simulation of a lateral traverse one span behind the tanker, print what the "
        "receiver sees and plot it.",
    )
    p.add_argument(
        "--fmu",
        metavar="FMU",
        help="FMU to use or build (default: build/AARWake.fmu; with --receiver build/AARWakeLoads.fmu, "
        "with --native too build/AARWakeLoadsNative.fmu)",
    )
    p.add_argument(
        "--receiver",
        metavar="TOML",
        help="fly the traverse with the receiver-loads FMU of this receiver "
        "file (built for the run) and plot its dC_l beside the single-point model's prediction",
    )
    p.add_argument(
        "--native",
        action="store_true",
        help="with --receiver: build and run the native (C) loads FMU instead of the pythonfmu one (needs a C compiler)",
    )
    p.add_argument(
        "--x-spans", type=float, default=1.0, metavar="S", help="distance behind the apex in tanker spans (default 1)"
    )
    p.add_argument(
        "--z", type=float, default=None, metavar="M", help="height of the traverse below the apex, m (default 0.1 span)"
    )
    p.add_argument(
        "--y-max-spans",
        type=float,
        default=0.75,
        metavar="S",
        help="the traverse runs from -S to +S spans (default 0.75)",
    )
    p.add_argument("--points", type=int, default=31, metavar="N", help="number of co-simulation steps (default 31)")
    p.add_argument("--step", type=float, default=0.1, metavar="S", help="communication step, s (default 0.1)")
    p.add_argument("--rebuild", action="store_true", help="rebuild the FMU even if it is current")
    p.set_defaults(func=run)


def run(args):
    table = table_path(args.table).resolve()
    loads = args.receiver is not None
    if args.native and not loads:
        raise UsageError(
            "--native runs the native loads FMU and needs --receiver FILE (e.g. aarwake/aircraft/tornado.toml)"
        )
    if loads and args.native:
        from ..fmus.native_loads import default_native_loads_fmu_path as default_path
    elif loads:
        from ..fmus.loads import default_loads_fmu_path as default_path
    else:
        from ..fmus.build import default_fmu_path as default_path
    fmu_path = out_file(args.fmu or default_path(), ".fmu", "FMU")
    png = out_file(args.output, ".png", "plot")
    if args.points < 2:
        raise UsageError(f"--points must be at least 2, got {args.points}")
    if not finite(args.step, "--step") > 0:
        raise UsageError(
            f"--step is the communication step in s and must be > 0, got {args.step:g}; for instance --step 0.1"
        )
    line = (
        finite(args.x_spans, "--x-spans"),
        None if args.z is None else finite(args.z, "--z"),
        finite(args.y_max_spans, "--y-max-spans"),
        args.points,
    )
    if loads:
        from ..demo import loads_traverse

        receiver = receiver_file(args.receiver)
        run = loads_traverse(
            table, receiver, fmu_path, png, line=line, step_s=args.step, force=args.force, native=args.native
        )
        _print_loads(run)
        return 0
    from ..demo import single_point_traverse

    run = single_point_traverse(
        table, fmu_path, png, line=line, step_s=args.step, rebuild=args.rebuild, force=args.force
    )
    _print_traverse(run)
    if not run.agrees:
        raise UsageError(
            f"the FMU and the package disagree by {run.max_difference:.3e}; rebuild the FMU with --rebuild"
        )
    return 0


def _print_traverse(run):
    table, x, y, z, out = run.table, run.x_m, run.y_m, run.z_m, run.out
    b = table.span_m
    print(
        f"\nlateral traverse at x = {x:.2f} m ({x / b:g} spans), z = {z:.2f} m below the apex, wings level, "
        f"V_tanker = {table.V_ref_mps:.2f} m/s (fmpy, {y.size} steps of {run.step_s:g} s)"
    )
    print(
        f"{'t (s)':>6} {'y (m)':>8} {'u_w':>8} {'v_w':>8} {'w_w':>8} {'p_w':>9} {'p2_w':>9} {'q_w':>9} "
        f"{'r_w':>9} {'r2_w':>9} in_table"
    )
    print(
        f"{'':>6} {'':>8} {'m/s':>8} {'m/s':>8} {'m/s':>8} {'rad/s':>9} {'rad/s':>9} {'rad/s':>9} {'rad/s':>9} "
        f"{'rad/s':>9}"
    )
    for k in range(y.size):
        print(
            f"{run.times_s[k]:6.2f} {y[k]:8.2f} {out['u_w'][k]:8.3f} {out['v_w'][k]:8.3f} {out['w_w'][k]:8.3f} "
            f"{out['p_w'][k]:9.4f} {out['p2_w'][k]:9.4f} {out['q_w'][k]:9.4f} {out['r_w'][k]:9.4f} "
            f"{out['r2_w'][k]:9.4f} {bool(out['in_table'][k])}"
        )
    n_out = int(np.count_nonzero(~out["in_table"]))
    if n_out:
        (x_lo, x_hi), (y_lo, y_hi), (z_lo, z_hi) = table.bounds_m
        print(
            f"\n{n_out} of {y.size} positions lie outside the table's grid (x {x_lo:.1f} .. {x_hi:.1f}, "
            f"y {y_lo:.1f} .. {y_hi:.1f}, z {z_lo:.1f} .. {z_hi:.1f} m): there in_table is False and the FMU "
            "uses the nearest point of the grid's box"
        )
    print(
        f"\nFMU against the package's single-point model at the same inputs: max |difference| = {run.max_difference:.1e}"
    )
    print(f"wrote {run.plot_path}")


def _print_loads(run):
    table, x, y, z, out, predicted = run.table, run.x_m, run.y_m, run.z_m, run.out, run.predicted
    b = table.span_m
    print(
        f"\nlateral traverse at x = {x:.2f} m ({x / b:g} spans), z = {z:.2f} m below the apex, wings level, "
        f"V_tanker = {table.V_ref_mps:.2f} m/s, receiver {run.receiver_path} ({run.fmu_kind} loads FMU through fmpy, {y.size} steps)"
    )
    print(f"{'y (m)':>8} {'dC_l FMU':>10} {'dC_l sp':>10} {'|diff|':>9} {'dF_z (N)':>10} {'dM_x (N m)':>11} in_table")
    for k in range(y.size):
        print(
            f"{y[k]:8.2f} {out['dC_l'][k]:10.5f} {predicted['dC_l'][k]:10.5f} "
            f"{abs(out['dC_l'][k] - predicted['dC_l'][k]):9.2e} {out['dF_z'][k]:10.1f} {out['dM_x'][k]:11.1f} "
            f"{bool(out['in_table'][k])}"
        )
    print(
        f"\nthe single-point model misses the lattice's dC_l by more than the note's {run.criterion:g} at "
        f"{run.n_over_criterion} of {y.size} positions"
    )
    print(f"wrote {run.plot_path}")
