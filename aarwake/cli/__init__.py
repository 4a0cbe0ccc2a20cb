"""The ``aarwake`` command line: one entry point, a module per subcommand, each thin over one library function.

    aarwake regenerate    tanker file -> wake table (.npz), with progress bars (aarwake.tanker.tablegen)
    aarwake build-fmu     wake table -> FMI 2.0 co-simulation FMU (aarwake.fmus.build; as build_fmu.py;
                          --native: the C FMU, aarwake.fmus.native)
    aarwake export-table  wake table (.npz) -> the native FMU's binary table (.awt)
    aarwake study         accuracy of the single-point model against the lattice receiver (aarwake.receiver.study)
    aarwake trust-regions the trust rule's region sizes measured by study runs (aarwake.receiver.trust)
    aarwake plot          PNG plots of a table's wake, the axes drawing and the study's figures (aarwake.plot_sets)
    aarwake info          what a table (.npz) or an FMU (.fmu) holds (aarwake.inspect)
    aarwake lattice-check the lattice core against AVL's reference numbers (aarwake.lattice.avl_cases)
    aarwake demo          build the FMU if needed and fly a receiver across the wake through fmpy (aarwake.demo)
    aarwake fly           fly a JSBSim receiver through the wake with a wake FMU (aarwake.fly)
    aarwake compare       both receiver models' moments along a path (aarwake.compare)

Each module ``aarwake.cli.<command>`` has ``add_parser(subparsers)`` and ``run(args)``: ``run``
checks the arguments, hands the work to the library and prints what it returns. The options
several commands share (--table, --force, --quiet, -o/--output) are parent parsers of
:mod:`.common`. ``aarwake SUBCOMMAND --help`` explains each. A wrong argument, a missing file or
a bad table gives one line on stderr that says what is wrong and how to fix it, and exit status
2; no traceback. Heavy modules (numba, pythonfmu, fmpy, matplotlib) are imported only by the
subcommand that needs them, so ``--help`` and ``info`` are quick.
"""

from __future__ import annotations

import argparse
import os
import sys

from ..errors import AarwakeError, UsageError
from ..inspect import describe_fmu, describe_positions, describe_table
from ..plot_sets import PLOT_CHOICES as _PLOT_CHOICES
from . import (
    build_fmu,
    compare,
    demo,
    export_table,
    fly,
    info,
    lattice_check,
    plot,
    regenerate,
    study,
    trust_regions,
)
from .common import PROG, Parser
from .fly import attach_negative_values as _attach_negative_values
from .study import study_settings

__all__ = [
    "main",
    "UsageError",
    "build_parser",
    "describe_table",
    "describe_fmu",
    "describe_positions",
    "study_settings",
    "_PLOT_CHOICES",
    "_attach_negative_values",
]

#: the subcommands, in the order of the help
COMMANDS = (regenerate, build_fmu, export_table, study, trust_regions, plot, info, lattice_check, demo, fly, compare)


def build_parser() -> argparse.ArgumentParser:
    """The argparse parser of the ``aarwake`` command and its subcommands."""
    from .. import __version__

    ap = Parser(
        prog=PROG,
        description="Tanker-wake aerodynamics for air-to-air refuelling simulation: wake "
        "tables, the Etkin single-point receiver model and an FMI 2.0 co-simulation FMU.",
        epilog="Run 'aarwake SUBCOMMAND --help' for the options of each. Start with 'aarwake demo'.",
    )
    ap.add_argument("--version", action="version", version=f"aarwake {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="SUBCOMMAND", parser_class=Parser)
    for command in COMMANDS:
        command.add_parser(sub)
    return ap


def _parse(parser, argv):
    """``parser.parse_args(argv)``, an unknown option reported by its subcommand's parser (whose
    error names 'aarwake SUBCOMMAND --help', where the options it takes are listed)."""
    args, extras = parser.parse_known_args(argv)
    if extras:
        owner = parser
        # an extra after the subcommand's name is the subcommand's (before it, the top level's)
        if args.command is not None and argv.index(extras[0]) > argv.index(args.command):
            sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
            owner = sub.choices[args.command]
        owner.error(f"unrecognized arguments: {' '.join(extras)}")
    return args


def main(argv=None) -> int:
    """Run the ``aarwake`` command; returns the exit status (0 done, 2 a user error)."""
    parser = build_parser()
    try:
        args = _parse(parser, _attach_negative_values(sys.argv[1:] if argv is None else list(argv)))
        if args.command is None:
            parser.print_help()
            return 2
        return int(args.func(args) or 0)
    except AarwakeError as exc:
        # the project's own input errors name the file, the field and the fix: one line
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader of our output (e.g. '| head') has gone: not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    # anything else is a bug: it keeps its traceback
