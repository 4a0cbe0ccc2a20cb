"""``aarwake compare``: the loads model and the single point's loads along a path (:func:`aarwake.compare.compare_path`)."""

from __future__ import annotations

from .common import existing_file, force_parent, receiver_file, table_parent, table_path, writable_dir

HELP = "both receiver models' dC_l, dC_m, dC_n and the trust flag along a path (CSV)"
OUTPUTS = ("compare.csv", "compare.png")


def add_parser(sub):
    p = sub.add_parser(
        "compare",
        parents=[table_parent(), force_parent("those files", plural=True)],
        help=HELP,
        description="Along a path (a CSV with columns t, x, y, z, phi, theta, psi and optionally "
        "p, q, r: the receiver's CG in tanker axes, m, its attitude relative to them, rad, its body "
        "rates, rad/s), evaluate the wake's dC_l, dC_m, dC_n on a receiver file's lattice by the "
        "loads model (the receiver-loads FMU's: the table's wake at every lattice point) and by the "
        "single-point model (the single-point FMU's velocity and equivalent rates at the CG applied "
        "to the same lattice), with the single-point FMU's single_point_trusted flag; write "
        "compare.csv and compare.png and print a summary (docs/fmu_loads.md).",
    )
    p.add_argument(
        "--path", required=True, metavar="CSV", help="the path: columns t, x, y, z, phi, theta, psi [, p, q, r]"
    )
    p.add_argument(
        "--receiver", required=True, metavar="TOML", help="receiver geometry file (e.g. aarwake/aircraft/tornado.toml)"
    )
    p.add_argument(
        "-o",
        "--output",
        default="compare",
        metavar="DIR",
        help=f"folder for {' and '.join(OUTPUTS)} (default: compare)",
    )
    p.set_defaults(func=run)


def run(args):
    from ..compare import compare_path, read_path, summary, write_comparison
    from ..files import refuse_existing
    from ..lattice import load_aircraft
    from ..runtime.table import load_table

    path_csv = existing_file(args.path, "path file", "give a CSV with columns t, x, y, z, phi, theta, psi")
    receiver = receiver_file(args.receiver)
    table = table_path(args.table)
    out = writable_dir(args.output, "output folder")
    path = read_path(path_csv)
    refuse_existing([out / name for name in OUTPUTS], args.force)
    wake = load_table(table)
    result = compare_path(wake, receiver, path)
    s = summary(result)
    title = (
        f"The wake's moments on the {load_aircraft(receiver).name} along {path_csv.name}\n"
        f"{wake.meta.get('tanker', 'tanker')}, V = {wake.V_ref_mps:.1f} m/s; loads model and single point"
    )
    paths = write_comparison(result, out, title, s["criterion"])
    d = s["max_abs_diff"]
    trusted_part = s["share_over_criterion_trusted"]
    print(
        f"{s['points']} points of {path_csv}: max |single point - loads| dC_l {d['dC_l']:.3g}, "
        f"dC_m {d['dC_m']:.3g}, dC_n {d['dC_n']:.3g}"
    )
    print(
        f"|dC_l difference| over {s['criterion']:g}: {100 * s['share_over_criterion']:.1f} % of the points"
        + ("" if trusted_part != trusted_part else f" ({100 * trusted_part:.1f} % of the trusted ones)")
        + f"; single point not trusted at {100 * s['share_untrusted']:.1f} %"
        + (
            f"; a lattice point outside the grid at {100 * s['share_outside_grid_loads']:.1f} %"
            if s["share_outside_grid_loads"]
            else ""
        )
    )
    for p in paths:
        print(f"wrote {p}")
    return 0
