"""``aarwake plot``: PNG plots of a table's wake, the tanker's span loading, the trust map, the
refuelling positions, the axes drawing and the study's figures (:func:`aarwake.plot_sets.write_plots`)."""

from __future__ import annotations

from pathlib import Path

from ..errors import UsageError
from ..plot_sets import PLOT_CHOICES, expand_choices
from ..runtime.variables import SINGLE_POINT_VARIABLES
from .common import existing_file, finite, force_parent, table_parent, table_path, writable_dir

HELP = "PNG plots of the wake, the axes drawing and the study's figures"

#: the FMU's default receiver span (its declared start), the plot's default
B_RECEIVER_M = next(v.start for v in SINGLE_POINT_VARIABLES if v.name == "b_receiver")


def add_parser(sub):
    p = sub.add_parser(
        "plot",
        parents=[
            table_parent(),
            force_parent(
                "PNG files of these names in --out-dir (the study's own figures in --study-dir are redrawn regardless)",
                plural=True,
            ),
        ],
        help=HELP,
        description="Write PNG plots: fig1 (spanwise downwash one span behind, the note's Fig. 1), "
        "sections (the rolled-up wake at several stations), tip (its starboard tip there, true to scale), "
        "oyz (downwash and sidewash contours), "
        "span-loading (the spanwise loading of the table's tanker from its lattice solution, kink marked; "
        "the tanker file named in the table's meta, or --tanker), axes (the axes and signs drawing), "
        "trust (where the single point is trusted, at --x-spans), positions (the refuelling positions "
        "over the wake), study (the note's Fig. 4, the |dCl| error map and the span-ratio curve, "
        "redrawn from the results of 'aarwake study' in --study-dir), all (the default: every one of "
        "these nine, study included when --study-dir holds a study's results, else the other eight).",
    )
    p.add_argument("--out-dir", default="plots", metavar="DIR", help="folder for the PNG files (default: plots)")
    p.add_argument(
        "--which",
        action="append",
        choices=PLOT_CHOICES,
        metavar="NAME",
        help=f"which plot (repeatable; one of {', '.join(PLOT_CHOICES)}; default all)",
    )
    p.add_argument(
        "--tanker",
        metavar="TOML",
        help="for 'span-loading': the tanker file (default: the one the table was made from, named in its "
        "meta and looked for beside the table, in the current folder and among the shipped aircraft)",
    )
    p.add_argument(
        "--x-spans",
        type=float,
        default=1.0,
        metavar="S",
        help="distance behind the apex, in tanker spans, of fig1, oyz and trust (default 1; it must lie inside the table's grid, 0.5 to 3 spans for the shipped table)",
    )
    p.add_argument(
        "--b-receiver",
        type=float,
        default=B_RECEIVER_M,
        metavar="M",
        help=f"for 'trust': the receiver's wing span, m (default {B_RECEIVER_M:g}, the FMU's b_receiver)",
    )
    p.add_argument(
        "--study-dir",
        default="study",
        metavar="DIR",
        help="for 'study' (and 'all'): the folder of an 'aarwake study' run; its plots are redrawn there "
        "(default: study)",
    )
    p.set_defaults(func=run)


def run(args):
    from ..plots import WAKE_PLOTS

    which = expand_choices(args.which, args.study_dir)
    out_dir = writable_dir(args.out_dir, "output folder")
    x_spans = -abs(finite(args.x_spans, "--x-spans"))
    # a missing input is named before an existing output
    needs_table = any(w in WAKE_PLOTS or w in ("trust", "positions", "span-loading") for w in which)
    table = table_path(args.table) if needs_table else None
    tanker = None
    if "span-loading" in which:
        if args.tanker is not None:
            tanker = existing_file(args.tanker, "tanker file", "give the tanker TOML the table was made from")
        else:  # the table's own tanker, never a default one
            from ..plot_sets import table_tanker

            tanker = table_tanker(table)
    if "trust" in which:
        b_R = finite(args.b_receiver, "--b-receiver")
        if not b_R > 0:
            raise UsageError(f"--b-receiver must be the receiver's span, a positive length in m, got {b_R:g}")
    study_dir = Path(args.study_dir)
    if "study" in which and not (study_dir / "study.csv").is_file():
        raise UsageError(
            f"no study results in {study_dir} (study.csv); run 'aarwake study -o {study_dir}' first, or give --study-dir"
        )
    from ..plot_sets import write_plots

    written = write_plots(
        which,
        out_dir,
        table_path=table,
        tanker=tanker,
        study_dir=study_dir,
        x_spans=x_spans,
        b_receiver_m=args.b_receiver,
        force=args.force,
    )
    for path in written:
        print(f"wrote {path}")
    if (args.which is None or "all" in args.which) and "study" not in which:
        print(
            f"(the study's figures left out: no study results in {study_dir}; run 'aarwake study -o {study_dir}' "
            "or give --study-dir)"
        )
    return 0
