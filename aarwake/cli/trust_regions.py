"""``aarwake trust-regions``: the trust rule's region sizes measured by study runs
(:func:`aarwake.receiver.trust.write_trust_regions`)."""

from __future__ import annotations

from pathlib import Path

from .common import existing_file, table_parent, table_path

HELP = "the region rule's sizes measured by study runs, for the FMU's trusted flag"


def add_parser(sub):
    from ..receiver.study import CRITERION_CL

    p = sub.add_parser(
        "trust-regions",
        parents=[table_parent()],
        help=HELP,
        description="Measure, in each 'aarwake study' folder given, the sizes of the untrusted "
        f"regions that cover every position over the {CRITERION_CL:g} criterion (aarwake/receiver/trust.py "
        "defines them) and write them as the rule file the FMU runtime reads, aarwake/runtime/trust_regions.json (versioned package data).",
    )
    p.add_argument("study_dirs", nargs="+", metavar="DIR", help="folders of 'aarwake study' runs, one per distance")
    p.add_argument(
        "-o", "--out", metavar="JSON", help="the rule file to write (default: aarwake/runtime/trust_regions.json)"
    )
    p.add_argument(
        "--check",
        action="store_true",
        help="write nothing: fail (status 2) unless the rule file is what the study runs give",
    )
    p.set_defaults(func=run)


def run(args):
    from ..receiver.study import CRITERION_CL
    from ..receiver.trust import TRUST_REGIONS_PATH, write_trust_regions
    from ..runtime.table import load_table
    from ..tanker.landmarks import table_landmarks

    dirs = [
        existing_file(Path(d) / "study.json", "study result", f"run 'aarwake study -o {d}' first").parent
        for d in args.study_dirs
    ]
    table = load_table(table_path(args.table))
    out = Path(args.out) if args.out else TRUST_REGIONS_PATH
    here = Path.cwd().resolve()
    shown = out.resolve().relative_to(here) if out.resolve().is_relative_to(here) else out
    rule = write_trust_regions(dirs, table_landmarks(table), out, check=args.check)
    if args.check:
        print(f"{shown} is what these study runs give: span ratio limit {rule['span_ratio_limit']:.4f}")
    else:
        print(f"wrote {shown}: span ratio limit {rule['span_ratio_limit']:.4f}")
    print(
        "x_spans  tip radius  kink radius  sheet half-thickness  (receiver spans)  "
        f"over {CRITERION_CL:g}  outside the nominal"
    )
    for m in rule["measured"]:
        tip, kink, sheet = m["sizes_spans"]
        where = "; ".join(
            f"y {o['y_m']:.2f} z {o['z_m']:g} m enlarges {o['enlarges']}" for o in m["over_outside_nominal"]
        )
        print(
            f"{m['x_spans']:7g}  {tip:10.4g}  {kink:11.4g}  {sheet:20.4g}  {m['n_over_criterion']:28d}  "
            f"{len(m['over_outside_nominal'])}{': ' + where if where else ''}"
        )
    return 0
