"""``aarwake fly``: a JSBSim receiver through the wake with a wake FMU (:func:`aarwake.fly.master.fly`)."""

from __future__ import annotations

from ..errors import UsageError
from .common import floats, force_parent, table_parent, table_path, writable_dir

HELP = "fly a JSBSim receiver through the wake with a wake FMU (jsbsim: pip install -e '.[fly]')"
OUTPUTS = ("flight.csv", "flight_history.png", "flight_oyz.png")

#: options whose value may begin with '-' (a negative x): argparse would take "-44.55,0,4" for an option
VALUES_MAY_BE_NEGATIVE = ("--position",)


def add_parser(sub):
    p = sub.add_parser(
        "fly",
        parents=[table_parent(), force_parent("those files", plural=True)],
        help=HELP,
        description="Co-simulate a JSBSim receiver and a wake FMU (fmpy) at one rate, the tanker "
        "straight and level at the table's airspeed and altitude; write flight.csv and PNG plots "
        "(docs/fly.md).",
    )
    p.add_argument("--aircraft", default="f16", metavar="NAME", help="JSBSim receiver (default f16; also A320)")
    p.add_argument(
        "--model",
        default="single-point",
        choices=("none", "single-point", "loads"),
        help="wake coupling (default single-point; none: no wake)",
    )
    p.add_argument(
        "--scenario",
        default="station",
        choices=("station", "traverse", "release"),
        help="station keeping, a traverse across the starboard tip vortex, or a release near it",
    )
    p.add_argument(
        "--position",
        type=floats,
        metavar="X,Y,Z",
        help="start position of the CG, tanker axes, m (default: the scenario's)",
    )
    p.add_argument("--duration", type=float, metavar="S", help="simulated time, s (default: the scenario's)")
    p.add_argument("--rate", type=float, default=120.0, metavar="HZ", help="steps per second of both (default 120)")
    p.add_argument(
        "--out",
        default="out/fly",
        metavar="DIR",
        help=f"output folder (default out/fly) for {', '.join(OUTPUTS[:-1])} and {OUTPUTS[-1]}",
    )
    p.add_argument("--fmu", metavar="FMU", help="single-point FMU to use or build (default: build/AARWake.fmu)")
    p.add_argument(
        "--loads-fmu",
        metavar="FMU",
        help="a built loads FMU for --model loads (AARWakeLoads or AARWakeLoadsNative, FMI 2.0 or 3.0)",
    )
    p.add_argument(
        "--loads-kind",
        default="auto",
        choices=("auto", "native", "pythonfmu"),
        help="without --loads-fmu, the loads FMU to build and reuse in build/: the native C one "
        "(AARWakeLoadsNative_<aircraft>.fmu), the pythonfmu one (AARWakeLoads_<aircraft>.fmu), or auto "
        "(default: native where a C compiler is found)",
    )
    p.set_defaults(func=run)


def attach_negative_values(argv):
    """``argv`` with ``--position -44.55,0,4`` written as ``--position=-44.55,0,4``, which argparse reads."""
    out = []
    it = iter(argv)
    for token in it:
        # the option or an abbreviation argparse accepts ("--pos"): at least "--" and three letters
        if len(token) >= 5 and any(option.startswith(token) for option in VALUES_MAY_BE_NEGATIVE):
            value = next(it, None)
            if value is not None and value.startswith("-") and value[1:2] in tuple("0123456789."):
                token = f"{token}={value}"
            elif value is not None:
                out.append(token)
                token = value
        out.append(token)
    return out


def run(args):
    import time

    from ..files import refuse_existing
    from ..fly.master import fly, realtime_factors, summary, write_outputs

    t_start = time.perf_counter()
    out = writable_dir(args.out, "output folder")
    refuse_existing([out / name for name in OUTPUTS], args.force)
    position = None if args.position is None else tuple(float(v) for v in args.position.split(","))
    if position is not None and len(position) != 3:
        raise UsageError(f"--position takes x,y,z in m (tanker axes), got {args.position!r}")
    table = None if args.table is None else table_path(args.table)
    # a FlyError is an AarwakeError: main() prints it on one line
    flight = fly(
        args.aircraft,
        args.model,
        args.scenario,
        position,
        args.duration,
        args.rate,
        table_path=table,
        fmu_path=args.fmu,
        loads_fmu_path=args.loads_fmu,
        progress=True,
        loads_kind=args.loads_kind,
    )
    paths = write_outputs(flight, out)
    s = summary(flight)
    x, y, z = flight.start_T_m
    print(
        f"{flight.aircraft}, model {flight.model}, scenario {flight.scenario}: {s['duration_s']:g} s at "
        f"{flight.rate_hz:g} Hz from x, y, z = {x:.2f}, {y:.2f}, {z:.2f} m (tanker axes)"
        + (f", wake FMU {flight.fmu_path}" if flight.fmu_path else "")
    )
    print(
        f"peak bank {s['peak_bank_deg']:.2f} deg at {s['peak_bank_t_s']:.2f} s, peak roll rate "
        f"{s['peak_roll_rate_degps']:.1f} deg/s, lateral displacement {s['lateral_displacement_m']:.2f} m "
        f"(largest {s['max_lateral_excursion_m']:.2f} m), vertical {s['vertical_displacement_m']:.2f} m (down +)"
        + ("; the receiver left the table's grid" if s["left_table"] else "")
    )
    rt = realtime_factors(flight, time.perf_counter() - t_start)
    print(
        f"real-time factor {rt['loop']:.1f} in the loop ({rt['simulated_s']:g} s simulated in {rt['loop_s']:.3g} s), "
        f"{rt['run']:.1f} over the whole run ({rt['run_s']:.3g} s: set-up, FMU build if any, loop and files)"
    )
    for path in paths:
        print(f"wrote {path}")
    return 0
