"""``aarwake info``: what a table (.npz) or an FMU (.fmu) holds, and the refuelling positions
(:mod:`aarwake.inspect`)."""

from __future__ import annotations

from ..errors import UsageError
from .common import existing_file

HELP = "what a table (.npz) or an FMU (.fmu) holds"


def add_parser(sub):
    p = sub.add_parser(
        "info",
        help=HELP,
        description="Print the flight condition, grid, extent, size and (when stored) accuracy of "
        "a wake table, or the variables and embedded table of an FMU.",
    )
    p.add_argument("path", metavar="PATH", nargs="?", help="a wake table (.npz) or an AARWake FMU (.fmu)")
    p.add_argument(
        "--positions",
        action="store_true",
        help="print the VC10's refuelling positions (drogues, receivers' contact and pre-contact CG), tanker axes",
    )
    p.set_defaults(func=run)


def run(args):
    from ..inspect import describe_fmu, describe_positions, describe_table

    if args.positions:
        print("\n".join(describe_positions()))
        if args.path is None:
            return 0
    if args.path is None:
        raise UsageError(
            "the argument PATH (a wake table .npz or an FMU .fmu) is required unless --positions is "
            "given; see aarwake info --help"
        )
    path = existing_file(args.path, "file", "give the path of a wake table (.npz) or an FMU (.fmu)")
    if path.suffix == ".fmu":
        lines = describe_fmu(path)
    elif path.suffix == ".npz":
        lines = describe_table(path)
    else:
        raise UsageError(f"{path} is neither a .npz table nor a .fmu; give one of those")
    print("\n".join(lines))
    return 0
