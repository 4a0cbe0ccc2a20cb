"""``aarwake study``: the single-point model's accuracy against the lattice receiver
(:func:`aarwake.study_sources.run_study`)."""

from __future__ import annotations

import math

from ..errors import UsageError
from .common import (
    existing_file,
    floats,
    force_parent,
    listed,
    receiver_file,
    table_parent,
    table_path,
    writable_dir,
)

HELP = "accuracy of the single-point model against the lattice receiver"

#: --quick: a coarse map for a first look instead of the full map and span-ratio study
QUICK_STUDY = {"n_y": 6, "heights": "-2,4", "no_span_ratio": True}


def _quick_listed():
    return " ".join(f"--{k.replace('_', '-')}" + ("" if v is True else f"={v}") for k, v in QUICK_STUDY.items())


def add_parser(sub):
    from ..receiver.study import StudySettings  # numpy only: its defaults are the help's

    d = StudySettings()
    p = sub.add_parser(
        "study",
        parents=[
            table_parent(),
            force_parent("study.csv, study.json, span_ratio.csv and the plots in the output folder", plural=True),
        ],
        help=HELP,
        description="Trim the lattice Tornado receiver at points of the Oyz plane one span "
        "behind the tanker, once in the full wake and once with the single-point model, and "
        "compare the loads (the note's Fig. 4 and the error map).",
    )
    p.add_argument(
        "--receiver", metavar="TOML", help="receiver file (default: the shipped aarwake/aircraft/tornado.toml)"
    )
    p.add_argument(
        "-o",
        "--out-dir",
        default="study",
        metavar="DIR",
        help="folder for study.csv, study.json and the plots (default: study)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help=f"a coarse map for a first look ({_quick_listed()}); options given override it",
    )
    p.add_argument(
        "--x-spans",
        type=float,
        default=None,
        metavar="S",
        help=f"distance of the map's plane behind the apex, tanker spans (default {d.x_spans:g}; "
        "inside the table's grid, 0.5 to 3 for the shipped table)",
    )
    p.add_argument("--n-y", type=int, default=None, metavar="N", help=f"positions across y (default {d.n_y})")
    p.add_argument(
        "--heights",
        type=floats,
        default=None,
        metavar="Z1,Z2,...",
        help=f"heights below the wing apex, m (default {listed(d.heights_m)}; write "
        "--heights=-2,4 when the first is negative)",
    )
    p.add_argument(
        "--span-ratios",
        type=floats,
        default=None,
        metavar="R1,R2,...",
        help=f"receiver / tanker span ratios of the span-ratio study (default {listed(d.span_ratios)})",
    )
    p.add_argument("--no-span-ratio", action="store_true", help="skip the span-ratio study")
    p.add_argument(
        "--no-loads-model",
        action="store_true",
        help="skip the third model, the receiver-loads FMU's (the lattice in the tabulated wake; on the "
        "shipped table it runs on the shipped wide table), into loads_model.csv",
    )
    p.add_argument(
        "--single-point",
        choices=("direct", "fmu"),
        default=None,
        help="single-point inputs from the FMU through fmpy (fmu) or from the same numpy code "
        f"in-process (direct) (default {d.single_point})",
    )
    p.add_argument(
        "--fmu",
        metavar="FMU",
        help="the FMU for --single-point fmu (default: built from --table into a temporary folder for the run)",
    )
    p.set_defaults(func=run)


def study_settings(args):
    """The :class:`~aarwake.receiver.study.StudySettings` of ``aarwake study``'s arguments (--quick first,
    then the options given, then the defaults)."""
    from ..receiver.study import StudySettings  # numpy only

    d = StudySettings()
    quick = QUICK_STUDY if args.quick else {}

    def given(name):
        value = getattr(args, name)
        return quick.get(name) if value is None else value

    n_y = given("n_y")
    if n_y is not None and n_y < 2:
        raise UsageError(f"--n-y must be at least 2, got {n_y}")
    heights = given("heights")
    heights_m = d.heights_m if heights is None else tuple(float(v) for v in heights.split(","))
    ratios = given("span_ratios")
    x_spans = d.x_spans if args.x_spans is None else args.x_spans
    if not (math.isfinite(x_spans) and x_spans > 0):
        raise UsageError(f"--x-spans must be a positive number of tanker spans behind the apex, got {x_spans:g}")
    return StudySettings(
        x_spans=x_spans,
        n_y=d.n_y if n_y is None else n_y,
        heights_m=heights_m,
        span_ratios=d.span_ratios if ratios is None else tuple(float(v) for v in ratios.split(",")),
        single_point=given("single_point") or d.single_point,
        fmu_path=args.fmu,
        fig4_heights_m=tuple(h for h in d.fig4_heights_m if h in heights_m) or heights_m[:3],
    )


def run(args):
    table = table_path(args.table)
    receiver = receiver_file(args.receiver, default=True)
    out_dir = writable_dir(args.out_dir, "output folder")
    settings = study_settings(args)
    if args.fmu is not None:
        existing_file(args.fmu, "FMU", "build it with 'aarwake build-fmu' or leave --fmu out")
    no_span_ratio = args.no_span_ratio or (args.quick and QUICK_STUDY["no_span_ratio"])
    from ..files import refuse_existing

    made = ["study.csv", "study.json", "fig4_rolling_moment.png", "dCl_map.png"]
    made += [] if no_span_ratio else ["span_ratio.csv", "span_ratio.png"]
    made += [] if args.no_loads_model else ["loads_model.csv"]
    refuse_existing([out_dir / name for name in made], args.force)
    from ..receiver.study import CRITERION_CL  # numba and the receiver model: only for this subcommand
    from ..study_sources import run_study

    doc = run_study(
        table, receiver, out_dir, settings, span_ratio=not no_span_ratio, loads_model=not args.no_loads_model
    )
    reg = doc["summary"]["regions"]
    print(
        f"wrote {out_dir}: {reg['all']['n_positions']} positions; |dCl| over {CRITERION_CL:g} at "
        f"{reg['clear']['n_over_criterion']} of {reg['clear']['n_positions']} clear positions, "
        f"{reg['tip']['n_over_criterion']} of {reg['tip']['n_positions']} in the tip region, "
        f"{reg['kink']['n_over_criterion']} of {reg['kink']['n_positions']} around the kink's vortex, "
        f"{reg['sheet']['n_over_criterion']} of {reg['sheet']['n_positions']} in the sheet; "
        f"{doc['timings_s']['total']:.1f} s"
    )
    return 0
