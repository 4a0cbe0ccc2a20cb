"""``aarwake build-fmu``: a wake table -> an FMU (:mod:`aarwake.fmus`; the same as ``python build_fmu.py``)."""

from __future__ import annotations

from ..errors import UsageError
from .common import force_parent, out_file, output_parent, receiver_file, table_parent, table_path

HELP = "build the FMI 2.0 co-simulation FMU from a table"


def add_parser(sub):
    p = sub.add_parser(
        "build-fmu",
        parents=[
            table_parent("wake table to embed"),
            output_parent(
                "FMU",
                "FMU to write (default: build/AARWake.fmu; with --native build/AARWakeNative.fmu, with "
                "--receiver build/AARWakeLoads.fmu, with both build/AARWakeLoadsNative.fmu)",
            ),
            force_parent("the output FMU", build_outputs=True),
        ],
        help=HELP,
        description="Build the AARWake FMU (pythonfmu) with the table embedded; the same as 'python build_fmu.py'.",
    )
    p.add_argument(
        "--native",
        action="store_true",
        help="build the native C FMU instead (no Python in the host; needs a C compiler, $CC or cc); with "
        "--receiver the native receiver-loads FMU AARWakeLoadsNative",
    )
    p.add_argument(
        "--fmi-version",
        type=int,
        choices=(2, 3),
        default=2,
        help="with --native: the FMI standard, 2 (FMI 2.0, the default) or 3 (FMI 3.0 co-simulation from the same "
        "C model; default output build/fmi3/<model>.fmu)",
    )
    p.add_argument(
        "--receiver",
        metavar="TOML",
        help="build the receiver-loads FMU AARWakeLoads for this receiver geometry file instead",
    )
    p.set_defaults(func=run)


def run(args):
    from ..files import refuse_existing

    table = table_path(args.table)
    # inputs first, then the output: a refused command names what is wrong with what it was given
    receiver = None if args.receiver is None else receiver_file(args.receiver)
    if args.fmi_version != 2 and not args.native:
        raise UsageError("--fmi-version 3 builds the native FMUs only: add --native (the pythonfmu FMUs are FMI 2.0)")
    if args.native and receiver is not None:
        from ..fmus.native_loads import build_native_loads_fmu, default_native_loads_fmu_path

        def default_path():
            return default_native_loads_fmu_path(args.fmi_version)

        def build(table, out, quiet):
            return build_native_loads_fmu(receiver, table, out, quiet=quiet, fmi_version=args.fmi_version)
    elif args.native:
        from ..fmus.native import build_native_fmu, default_native_fmu_path

        def default_path():
            return default_native_fmu_path(args.fmi_version)

        def build(table, out, quiet):
            return build_native_fmu(table, out, quiet=quiet, fmi_version=args.fmi_version)
    elif receiver is not None:
        from ..fmus.loads import build_loads_fmu, default_loads_fmu_path as default_path

        def build(table, out, quiet):
            return build_loads_fmu(receiver, table, out, quiet=quiet)
    else:
        from ..fmus.build import build_fmu as build, default_fmu_path as default_path
    out = out_file(args.output or default_path(), ".fmu", "output FMU")
    refuse_existing([out], args.force)
    build(table, out, quiet=False)
    return 0
