"""``aarwake export-table``: a wake table (.npz) -> the native FMU's binary table (.awt)."""

from __future__ import annotations

from .common import force_parent, out_file, output_parent, table_path

HELP = "convert a .npz wake table into the native FMU's binary table (.awt)"


def add_parser(sub):
    p = sub.add_parser(
        "export-table",
        parents=[
            output_parent("AWT", "file to write (default: TABLE with the suffix .awt)"),
            force_parent("the output file"),
        ],
        help=HELP,
        description="Write the binary form of a wake table (docs/table_format.md) that the native "
        "FMU's 'table' parameter reads.",
    )
    p.add_argument("table", metavar="TABLE", help="wake table (.npz) written by 'aarwake regenerate'")
    p.set_defaults(func=run)


def run(args):
    from ..files import refuse_existing
    from ..fmus.native import BINARY_TABLE_SUFFIX, export_table

    table = table_path(args.table)
    out = out_file(args.output or table.with_suffix(BINARY_TABLE_SUFFIX), BINARY_TABLE_SUFFIX, "output table")
    refuse_existing([out], args.force)
    export_table(table, out)
    print(f"wrote {out} from {table} (for the native FMU's 'table' parameter)")
    return 0
