"""``aarwake regenerate``: a tanker file -> a wake table (.npz), by :func:`aarwake.tanker.tablegen.regenerate`."""

from __future__ import annotations

import math
import sys
from pathlib import Path

from ..errors import UsageError
from .common import force_parent, output_parent, quiet_parent, out_file, tanker_file, writable_dir

HELP = "regenerate a wake table from a tanker file (progress bars; the numba kernels compile on the first run)"


def add_parser(sub):
    p = sub.add_parser(
        "regenerate",
        parents=[
            output_parent(
                "NPZ",
                "table to write (default: in the current directory, named after the tanker file and the "
                "condition used: <tanker file stem>_m<1000 M>_cl<1000 CL>.npz, four digits each, e.g. "
                "vc10_m0500_cl0420.npz for --set flight.mach=0.5 --set flight.CL=0.42; never into the package "
                "or wake_tables/). The shipped table is updated with "
                "-o wake_tables/vc10_m0544_cl0335.npz --force",
            ),
            force_parent("the output table"),
            quiet_parent(),
        ],
        help=HELP,
        description="Solve the tanker wing on the vortex lattice, march its free wake and sample "
        "the induced velocity and its gradient on a grid into a .npz table (written atomically).",
    )
    p.add_argument("--tanker", metavar="TOML", help="tanker file (default: the shipped aarwake/aircraft/vc10.toml)")
    p.add_argument(
        "--set",
        action="append",
        metavar="TABLE.FIELD=VALUE",
        help="override a field of the tanker file for this run (repeatable), e.g. "
        "--set wake.rollup_spans=3 --set grid.h_fine_y_m=0.6; an unknown table or field is refused "
        "with the closest known name",
    )
    p.add_argument(
        "--accuracy",
        type=int,
        default=10_000,
        metavar="N",
        help="compare the table with the direct kernel sum at N random points, store the error "
        "table in the table's meta (read by 'aarwake info') and print it (default %(default)s; 0 skips)",
    )
    # the defaults are tablegen.CostLimits' (written out: tablegen imports numba, --help must not)
    p.add_argument(
        "--max-minutes",
        type=float,
        default=None,
        metavar="M",
        help="refuse, before starting, a run whose work (counted from the settings, in minutes of the "
        "reference two-core machine) exceeds M minutes (default 30); raise it for a deliberate big run",
    )
    p.add_argument(
        "--max-memory-gb",
        type=float,
        default=None,
        metavar="G",
        help="refuse, before starting, a run estimated to need more than G GB of memory (default 8); "
        "raise it for a deliberate big run",
    )
    p.set_defaults(func=run)


def run(args):
    tanker = tanker_file(args.tanker, "copy aarwake/aircraft/vc10.toml, edit it and give its path with --tanker")
    out = None if args.output is None else out_file(args.output, ".npz", "output table")
    if out is None:
        writable_dir(Path.cwd(), "the current directory (where a table without -o goes)")
    if args.accuracy < 0:
        raise UsageError(f"--accuracy must be >= 0 points, got {args.accuracy}")
    for flag, value in (("--max-minutes", args.max_minutes), ("--max-memory-gb", args.max_memory_gb)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise UsageError(f"{flag} must be a positive number, got {value:g}")
    from ..tanker import tablegen  # numba: imported only when a table is to be made

    d = tablegen.CostLimits()
    limits = tablegen.CostLimits(
        d.max_minutes if args.max_minutes is None else args.max_minutes,
        d.max_memory_gb if args.max_memory_gb is None else args.max_memory_gb,
    )
    table = tablegen.regenerate(
        tanker,
        out,
        tablegen.parse_overrides(args.set),
        progress=not args.quiet,
        accuracy_points=args.accuracy,
        limits=limits,
        force=args.force,
    )
    from ..inspect import format_accuracy, human_size
    from ..runtime.naming import name_disagreement

    out = Path(table.source)
    problem = name_disagreement(out.name, table.meta)
    if problem is not None:  # a name given with -o that states another condition
        print(f"warning: the table written, {out}: {problem}", file=sys.stderr)
    nx, ny, nz = table.shape
    print(
        f"wrote {out}: grid {nx} x {ny} x {nz}, {table.segments_m.shape[0]} segments, {human_size(out.stat().st_size)}"
    )
    timings = getattr(table, "timings_s", None)
    if timings:
        print("timings (s): " + ", ".join(f"{k} {v:.2f}" for k, v in timings.items()))
    if args.accuracy:
        print(format_accuracy(table.meta["accuracy"]))
    return 0
