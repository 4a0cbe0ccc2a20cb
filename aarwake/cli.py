"""The ``aarwake`` command line: one entry point, a subcommand for each job.

    aarwake regenerate   tanker file -> wake table (.npz), with progress bars (aarwake.tanker.tablegen)
    aarwake build-fmu    wake table -> FMI 2.0 co-simulation FMU (aarwake.fmus.build; as build_fmu.py;
                         --native: the C FMU, aarwake.fmus.native)
    aarwake export-table wake table (.npz) -> the native FMU's binary table (.awt)
    aarwake study        accuracy of the single-point model against the lattice receiver (aarwake.receiver.study)
    aarwake plot         PNG plots of a table's wake, the axes drawing and the study's figures
    aarwake info         what a table (.npz) or an FMU (.fmu) holds
    aarwake demo         build the FMU if needed and fly a receiver across the wake through fmpy
    aarwake fly          fly a JSBSim receiver through the wake with a wake FMU (aarwake.fly)

``aarwake SUBCOMMAND --help`` explains each. A wrong argument, a missing file or a bad table
gives one line on stderr that says what is wrong and how to fix it, and exit status 2; no
traceback. Heavy modules (numba, pythonfmu, fmpy, matplotlib) are imported only by the
subcommand that needs them, so ``--help`` and ``info`` are quick.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import zipfile
from pathlib import Path

from .errors import AarwakeError, UsageError
from .runtime.variables import SINGLE_POINT_VARIABLES

__all__ = ["main", "UsageError", "build_parser", "describe_table", "describe_fmu"]

PROG = "aarwake"


class _Parser(argparse.ArgumentParser):
    """argparse with its errors on one line (and the hint to ask for --help) instead of usage + error."""

    def error(self, message):
        raise UsageError(f"{message} (see '{self.prog} --help')")


# ---------------------------------------------------------------------------------- helpers
def _existing_file(path, what, hint):
    """``path`` as a Path if it is a file, else a UsageError naming it and how to get one."""
    p = Path(path)
    if not p.is_file():
        raise UsageError(f"{what} {p} does not exist (no such file); {hint}")
    return p


def _table_path(arg):
    from .shipped import default_table_path

    if arg is None:
        return _existing_file(
            default_table_path(), "the shipped table", "regenerate it with 'aarwake regenerate' or give --table PATH"
        )
    path = _existing_file(arg, "table", "give the path of a .npz table written by 'aarwake regenerate'")
    if path.suffix != ".npz":
        raise UsageError(
            f"table {path} is not a .npz file; give the path of a .npz table written by 'aarwake regenerate'"
        )
    return path


def _writable_dir(path, what):
    """``path`` as a folder the command can write into, checked but not created: the writers
    (aarwake.files.atomic_output) create it when a file is written, so a command refused for
    another argument leaves nothing behind."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise UsageError(f"{what} {p} is a file, not a folder; give a folder path")
    existing = p.absolute()
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise UsageError(f"cannot create {what} {p}: {existing} is a file, not a folder; choose another path")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise UsageError(f"cannot create {what} {p}: {existing} is not writable; choose a folder you can write")
    return p


def _out_file(path, suffix, what):
    p = Path(path)
    if p.suffix != suffix:
        raise UsageError(f"{what} {p} must end in {suffix}; give a path like {p.with_suffix(suffix).name}")
    if p.is_dir():
        raise UsageError(f"{what} {p} is a folder; give a file path ending in {suffix}")
    _writable_dir(p.parent if str(p.parent) else ".", f"the folder of {what}")
    return p


def _finite(value, what):
    if not math.isfinite(value):
        raise UsageError(f"{what} must be a finite number, got {value}")
    return value


def _human_size(n_bytes):
    for unit in ("B", "kB", "MB", "GB"):
        if n_bytes < 1000 or unit == "GB":
            return f"{n_bytes:.0f} {unit}" if unit == "B" else f"{n_bytes:.2f} {unit}"
        n_bytes /= 1000.0


# ---------------------------------------------------------------------------------- regenerate
def _cmd_regenerate(args):
    from .shipped import default_tanker_path

    tanker = _existing_file(
        args.tanker or default_tanker_path(),
        "tanker file",
        "copy aarwake/aircraft/vc10.toml, edit it and give its path with --tanker",
    )
    out = None if args.output is None else _out_file(args.output, ".npz", "output table")
    if out is None:
        _writable_dir(Path.cwd(), "the current directory (where a table without -o goes)")
    if args.accuracy < 0:
        raise UsageError(f"--accuracy must be >= 0 points, got {args.accuracy}")
    for flag, value in (("--max-minutes", args.max_minutes), ("--max-memory-gb", args.max_memory_gb)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise UsageError(f"{flag} must be a positive number, got {value:g}")
    from .tanker import tablegen  # numba: imported only when a table is to be made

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
    out = Path(table.source)
    from .runtime.naming import name_disagreement

    problem = name_disagreement(out.name, table.meta)
    if problem is not None:  # a name given with -o that states another condition
        print(f"warning: the table written, {out}: {problem}", file=sys.stderr)
    nx, ny, nz = table.shape
    print(
        f"wrote {out}: grid {nx} x {ny} x {nz}, {table.segments_m.shape[0]} segments, {_human_size(out.stat().st_size)}"
    )
    timings = getattr(table, "timings_s", None)
    if timings:
        print("timings (s): " + ", ".join(f"{k} {v:.2f}" for k, v in timings.items()))
    if args.accuracy:
        print(_format_accuracy(table.meta["accuracy"]))
    return 0


# ---------------------------------------------------------------------------------- build-fmu
def _cmd_build_fmu(args):
    from .files import refuse_existing

    table = _table_path(args.table)
    if args.native and args.receiver:
        raise UsageError(
            "--native and --receiver build different FMUs; give one (the native FMU is the single-point model)"
        )
    # inputs first, then the output: a refused command names what is wrong with what it was given
    receiver = (
        None
        if args.receiver is None
        else _existing_file(
            args.receiver, "receiver file", "give a receiver geometry .toml such as aarwake/aircraft/tornado.toml"
        )
    )
    if args.native:
        from .fmus.native import build_native_fmu as build, default_native_fmu_path as default_path
    elif receiver is not None:
        from .fmus.loads import build_loads_fmu, default_loads_fmu_path as default_path

        def build(table, out, quiet):
            return build_loads_fmu(receiver, table, out, quiet=quiet)
    else:
        from .fmus.build import build_fmu as build, default_fmu_path as default_path
    out = _out_file(args.output or default_path(), ".fmu", "output FMU")
    refuse_existing([out], args.force)
    build(table, out, quiet=False)
    return 0


def _cmd_export_table(args):
    from .fmus.native import BINARY_TABLE_SUFFIX, export_table

    table = _table_path(args.table)
    from .files import refuse_existing

    out = _out_file(args.output or table.with_suffix(BINARY_TABLE_SUFFIX), BINARY_TABLE_SUFFIX, "output table")
    refuse_existing([out], args.force)
    export_table(table, out)
    print(f"wrote {out} from {table} (for the native FMU's 'table' parameter)")
    return 0


# ---------------------------------------------------------------------------------- study
#: --quick: a coarse map for a first look (a few seconds instead of the full map and span-ratio study)
_QUICK_STUDY = {"n_y": 6, "heights": "-2,4", "no_span_ratio": True}


def _floats(text):
    """A comma list of finite numbers, kept as text (argparse's type): '-2,0,4'."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers like -2,0,4, got {text!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"expected finite numbers, got {text!r}")
    return text


def _listed(values):
    """1.0, -2.5 -> '1,-2.5': a default as the comma list the option takes."""
    return ",".join(f"{v:g}" for v in values)


def _quick_listed():
    return " ".join(f"--{k.replace('_', '-')}" + ("" if v is True else f"={v}") for k, v in _QUICK_STUDY.items())


def study_settings(args):
    """The :class:`~aarwake.receiver.study.StudySettings` of ``aarwake study``'s arguments (--quick first,
    then the options given, then the defaults)."""
    from .receiver.study import StudySettings  # numpy only

    d = StudySettings()
    quick = _QUICK_STUDY if args.quick else {}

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


def _cmd_study(args):
    from .shipped import default_receiver_path

    table = _table_path(args.table)
    receiver = _existing_file(
        args.receiver or default_receiver_path(),
        "receiver file",
        "copy aarwake/aircraft/tornado.toml, edit it and give its path with --receiver",
    )
    out_dir = _writable_dir(args.out_dir, "output folder")
    settings = study_settings(args)
    if args.fmu is not None:
        _existing_file(args.fmu, "FMU", "build it with 'aarwake build-fmu' or leave --fmu out")
    no_span_ratio = args.no_span_ratio or (args.quick and _QUICK_STUDY["no_span_ratio"])
    from .files import refuse_existing

    made = ["study.csv", "study.json", "fig4_rolling_moment.png", "dCl_map.png"]
    made += [] if no_span_ratio else ["span_ratio.csv", "span_ratio.png"]
    made += [] if args.no_loads_model else ["loads_model.csv"]
    refuse_existing([out_dir / name for name in made], args.force)
    from .receiver.study import CRITERION_CL, run_study  # numba and the receiver model: only for this subcommand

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


def _cmd_trust_regions(args):
    from .runtime.table import load_table
    from .receiver.trust import TRUST_MODULE_PATH, trust_module
    from .files import atomic_output
    from .tanker.landmarks import table_landmarks

    dirs = [
        _existing_file(Path(d) / "study.json", "study result", f"run 'aarwake study -o {d}' first").parent
        for d in args.study_dirs
    ]
    table = load_table(_table_path(args.table))
    out = Path(args.out) if args.out else TRUST_MODULE_PATH
    rule, text = trust_module([d.as_posix() for d in dirs], table_landmarks(table))
    shown = (
        out.resolve().relative_to(Path.cwd().resolve()) if out.resolve().is_relative_to(Path.cwd().resolve()) else out
    )
    if args.check:
        if not out.is_file() or out.read_text() != text:
            raise UsageError(f"{shown} is not what these study runs give; rewrite it: the same command without --check")
        print(f"{shown} is what these study runs give: span ratio limit {rule['span_ratio_limit']:.4f}")
    else:
        with atomic_output(out) as fh:
            fh.write(text.encode())
        print(f"wrote {shown}: span ratio limit {rule['span_ratio_limit']:.4f}")
    print("x_spans  tip radius  kink radius  sheet half-thickness  (receiver spans)  over 0.001  outside the nominal")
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


# ---------------------------------------------------------------------------------- lattice-check
def _cmd_lattice_check(args):
    from .lattice.avl_cases import comparison_table  # numba

    print(comparison_table())
    return 0


# ---------------------------------------------------------------------------------- plot
#: the FMU's default receiver span (its declared start), the plot's default
_B_RECEIVER_M = next(v.start for v in SINGLE_POINT_VARIABLES if v.name == "b_receiver")
_PLOT_CHOICES = ("fig1", "sections", "tip", "oyz", "span-loading", "axes", "study", "trust", "positions", "all")


def _cmd_plot(args):
    which = args.which or ["all"]
    if "all" in which:
        which = ["fig1", "sections", "tip", "oyz", "span-loading", "axes"] + (
            ["study"] if (Path(args.study_dir) / "study.csv").is_file() else []
        )
    out_dir = _writable_dir(args.out_dir, "output folder")
    x_spans = -abs(_finite(args.x_spans, "--x-spans"))
    from . import plots
    from .files import refuse_existing

    names = [plots.WAKE_PLOTS[w][1] for w in which if w in plots.WAKE_PLOTS]
    names += [name for w, name in (("span-loading", "span_loading.png"), ("axes", "axes_and_signs.png")) if w in which]
    if "study" in which and Path(args.study_dir).resolve() != out_dir.resolve():
        names += ["fig4_rolling_moment.png", "dCl_map.png", "span_ratio.png"]
    if "span-loading" in which:  # a missing input is named before an existing output
        from .shipped import default_tanker_path

        _existing_file(
            args.tanker or default_tanker_path(),
            "tanker file",
            "give the tanker TOML the table was made from with --tanker",
        )
    if [w for w in which if w in plots.WAKE_PLOTS]:
        _table_path(args.table)
    # the study's own figures in --study-dir are redrawn there: the study made them
    refuse_existing([out_dir / name for name in names], args.force)

    written = []
    wake = [w for w in which if w in plots.WAKE_PLOTS]
    if wake:
        table = plots.load_or_default(_table_path(args.table))
        try:
            written += plots.plot_wake(table, out_dir, wake, x_spans=x_spans)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
    if "span-loading" in which:
        from .shipped import default_tanker_path

        tanker = _existing_file(
            args.tanker or default_tanker_path(),
            "tanker file",
            "give the tanker TOML the table was made from with --tanker",
        )
        written.append(plots.plot_span_loading(tanker, out_dir / "span_loading.png"))
    if "axes" in which:
        written.append(plots.plot_axes_drawing(out_dir / "axes_and_signs.png"))
    if "trust" in which or "positions" in which:
        from . import trust_plots

        table = plots.load_or_default(_table_path(args.table))
        if "trust" in which:
            b_R = _finite(args.b_receiver, "--b-receiver")
            if not b_R > 0:
                raise UsageError(f"--b-receiver must be the receiver's span, a positive length in m, got {b_R:g}")
            lo, hi = (-b / table.span_m for b in table.bounds_m[0][::-1])
            if not lo <= -x_spans <= hi:
                raise UsageError(f"--x-spans {-x_spans:g} is outside the table's grid ({lo:g} to {hi:g} spans behind)")
            written.append(trust_plots.plot_trust_region(table, out_dir / "trust_region.png", x_spans, b_R))
        if "positions" in which:
            written.append(trust_plots.plot_refuelling_positions(table, out_dir / "refuelling_positions.png"))
    if "study" in which:
        study_dir = Path(args.study_dir)
        if not (study_dir / "study.csv").is_file():
            raise UsageError(
                f"no study results in {study_dir} (study.csv); run 'aarwake study -o {study_dir}' "
                "first, or give --study-dir"
            )
        for made in plots.plot_study(study_dir):
            made = Path(made)
            written.append(made)
            if made.parent.resolve() != out_dir.resolve():
                from .files import atomic_output

                with atomic_output(out_dir / made.name) as fh:  # a copy, written as every file is
                    fh.write(made.read_bytes())
                written.append(out_dir / made.name)
    for path in written:
        print(f"wrote {path}")
    return 0


# ---------------------------------------------------------------------------------- info
def _format_accuracy(report):
    """Lines of the table-accuracy report (percentiles of the interpolation error)."""
    lines = [
        f"accuracy against the direct kernel sum at {report.get('n_points', '?')} random points "
        "(percentiles p50 / p95 / p99 / max):"
    ]
    # a report without its arm is older than the field and used the shipped receiver's semispan
    if "roll_arm_m" in report:
        arm_m = report["roll_arm_m"]
    else:
        from .tanker.tablegen import default_roll_arm_m

        arm_m = default_roll_arm_m()
    for key, label in (("velocity", "|dv| / V"), ("dWdy", f"|d(dW/dy)| * {arm_m:g} m / V")):
        if key in report:
            q = report[key]
            lines.append(f"  {label:28s} " + " / ".join(f"{q[k]:.2e}" for k in ("p50", "p95", "p99", "max")))
    return "\n".join(lines)


def describe_table(table_path, meta=None, size_bytes=None, name=None):
    """Human-readable lines about a wake table: flight condition, grid, extent, size, accuracy.

    ``name`` is the file name to check against meta's condition (default the path's; an FMU's
    embedded table is checked under the name it was built from). A disagreement is a warning line.
    """
    from .runtime.naming import name_disagreement
    from .runtime.table import load_table

    import numpy as np

    table = load_table(table_path)
    m = table.meta if meta is None else meta
    b = table.span_m
    nx, ny, nz = table.shape
    lines = [
        f"table       {table_path}",
        f"tanker      {m.get('tanker', '?')}: span {b:g} m, area {_num(m.get('area_m2'), '{:.1f}')} m^2, "
        f"mean chord {_num(m.get('mean_chord_m'))} m",
    ]
    cond = [f"V_ref {table.V_ref_mps:.2f} m/s"]
    for key, label, fmt in (
        ("mach", "M", "{:g}"),
        ("CL", "CL", "{:g}"),
        ("alpha_deg", "alpha", "{:.3f} deg"),
        ("altitude_m", "altitude", "{:.0f} m"),
        ("rho_kgpm3", "rho", "{:.4f} kg/m^3"),
    ):
        if key in m:
            cond.append(f"{label} {fmt.format(float(m[key]))}")
    lines.append("flight      " + ", ".join(cond))
    problem = name_disagreement(Path(table_path).name if name is None else name, m)
    if problem is not None:
        lines.append(f"WARNING     {problem}")
    model = []
    for key, label in (("n_spanwise", "spanwise"), ("n_chordwise", "chordwise"), ("n_line_vortices", "line vortices")):
        if key in m:
            model.append(f"{m[key]} {label}")
    if "step_m" in m:
        model.append(f"step {float(m['step_m']):.3f} m")
    if "rollup_length_m" in m:
        model.append(f"roll-up {float(m['rollup_length_m']):.1f} m ({float(m['rollup_length_m']) / b:.2f} spans)")
    if "delta_m" in m:
        model.append(f"delta {float(m['delta_m']):.4f} m")
    lines.append("wake model  " + ", ".join(model))
    lines.append(f"grid        {nx} x {ny} x {nz} = {nx * ny * nz} nodes, {table.segments_m.shape[0]} segments")
    for name, axis in zip("xyz", (table.x_m, table.y_m, table.z_m)):
        h = np.diff(axis)
        lines.append(
            f"  {name}         {axis[0]:9.2f} .. {axis[-1]:8.2f} m ({axis[0] / b:+.2f} .. {axis[-1] / b:+.2f} "
            f"spans), spacing {h.min():.3f} .. {h.max():.3f} m"
        )
    size = Path(table_path).stat().st_size if size_bytes is None else size_bytes
    lines.append(f"size        {_human_size(size)} on disk")
    if "generator" in m:
        lines.append(f"generator   {m['generator']}")
    acc = m.get("accuracy")
    if isinstance(acc, dict):
        lines.append(_format_accuracy(acc))
    else:
        lines.append("accuracy    not stored in this table (run 'aarwake regenerate --accuracy 10000' to measure it)")
    return lines


def _num(value, fmt="{:.3f}"):
    try:
        return fmt.format(float(value))
    except (TypeError, ValueError):
        return "?"


def describe_fmu(fmu_path):
    """Human-readable lines about an AARWake FMU: its variables and the embedded table."""
    from fmpy import read_model_description

    try:
        md = read_model_description(str(fmu_path))
    except Exception as exc:  # fmpy raises zip, XML and schema errors alike
        raise UsageError(
            f"{fmu_path} is not a readable FMU ({type(exc).__name__}: {exc}); build one with 'aarwake build-fmu'"
        ) from None
    from fmpy.validation import validate_fmu

    problems = validate_fmu(str(fmu_path))
    lines = [
        f"fmu         {fmu_path} ({_human_size(Path(fmu_path).stat().st_size)})",
        f"model       {md.modelName}, FMI {md.fmiVersion}, "
        f"{'co-simulation' if md.coSimulation else 'model exchange'}, generated by {md.generationTool}",
        "validation  fmpy.validate_fmu: " + ("no problems" if not problems else "; ".join(problems)),
    ]
    if md.modelName == "AARWakeLoads":  # its description names the receiver, its file and panels
        lines.append(f"receiver    {(md.description or '').partition('Receiver: ')[2] or 'not named'}")
    lines.append("variables   name, causality, type, unit: description")
    for v in md.modelVariables:
        unit = v.unit or ("" if v.type != "Real" else "-")
        start = f" (start {v.start})" if v.start not in (None, "") else ""
        lines.append(f"  {v.name:9s} {v.causality:9s} {v.type:7s} {unit:6s} {v.description or ''}{start}")
    with tempfile.TemporaryDirectory(prefix="aarwake_info_") as tmp:
        try:
            with zipfile.ZipFile(fmu_path) as zf:
                names = zf.namelist()
                if "resources/wake_table.awt" in names:  # the native FMU's binary table
                    from .fmus.native import read_binary_table

                    zf.extract("resources/wake_table.awt", tmp)
                    t = read_binary_table(Path(tmp) / "resources" / "wake_table.awt")
                    lines.append(
                        f"table       resources/wake_table.awt (binary, float{8 * t['value_bytes']}): grid "
                        f"{t['x'].size} x {t['y'].size} x {t['z'].size}, V_ref {t['V_ref_mps']:g} m/s, "
                        f"span {t['span_m']:g} m"
                    )
                    lines.append(
                        "landmarks   "
                        + (
                            f"{t['landmark_x_m'].size} stations, {t['landmark_sheet_yz_m'].shape[1]} sheet points"
                            if "landmark_x_m" in t
                            else f"none ({t['no_landmarks_reason']})"
                        )
                    )
                    return lines
                if "resources/wake_table.npz" not in names:
                    lines.append("table       none embedded (not an AARWake FMU?)")
                    return lines
                zf.extract("resources/wake_table.npz", tmp)
                info = zf.infolist()[names.index("resources/wake_table.npz")]
                try:
                    built_from = Path(json.loads(zf.read("resources/aarwake_fmu_build.json"))["table_source"])
                except (KeyError, ValueError):
                    built_from = None
        except zipfile.BadZipFile as exc:
            raise UsageError(f"{fmu_path} is not a zip archive ({exc}); build one with 'aarwake build-fmu'") from None
        lines.append(
            "embedded table (resources/wake_table.npz"
            + (f", built from {built_from}):" if built_from is not None else "):")
        )
        lines += [
            "  " + line
            for line in describe_table(
                Path(tmp) / "resources" / "wake_table.npz",
                size_bytes=info.file_size,
                name=None if built_from is None else built_from.name,
            )[1:]
        ]
    return lines


def describe_positions():
    """The lines of ``aarwake info --positions``: :mod:`aarwake.refuelling`'s positions, tanker axes."""
    from .refuelling import HOSE_ANGLE_DEG, PRE_CONTACT_BEHIND_M, RECEIVERS, STATIONS, positions

    lines = [
        "VC10 refuelling positions, tanker axes (x forward, y starboard, z down; origin at the wing apex), m",
        f"hose {HOSE_ANGLE_DEG:g} deg below the flight path; pre-contact {PRE_CONTACT_BEHIND_M:g} m behind contact; "
        "sources and estimates: aarwake/refuelling.py, docs/refuelling_positions.md",
        f"{'receiver':16s} {'station':18s} {'position':12s} {'x':>8s} {'y':>8s} {'z':>8s}",
    ]
    for s in STATIONS:
        lines.append(
            f"{'-':16s} {s.name:18s} {'hose exit':12s} {s.exit_T_m[0]:8.2f} {s.exit_T_m[1]:8.2f} {s.exit_T_m[2]:8.2f}"
        )
    for receiver, station, what, (x, y, z) in positions():
        lines.append(f"{receiver:16s} {station:18s} {what:12s} {x:8.2f} {y:8.2f} {z:8.2f}")
    lines.append("receiver spans: " + ", ".join(f"{r.name} {r.span_m:g} m" for r in RECEIVERS))
    return lines


def _cmd_info(args):
    if args.positions:
        print("\n".join(describe_positions()))
        if args.path is None:
            return 0
    if args.path is None:
        raise UsageError(
            "the argument PATH (a wake table .npz or an FMU .fmu) is required unless --positions is "
            "given; see aarwake info --help"
        )
    path = _existing_file(args.path, "file", "give the path of a wake table (.npz) or an FMU (.fmu)")
    if path.suffix == ".fmu":
        lines = describe_fmu(path)
    elif path.suffix == ".npz":
        lines = describe_table(path)
    else:
        raise UsageError(f"{path} is neither a .npz table nor a .fmu; give one of those")
    print("\n".join(lines))
    return 0


# ---------------------------------------------------------------------------------- demo
def _plot_traverse(y_m, out, title, path):
    import numpy as np

    from . import plots  # sets the Agg backend
    import matplotlib.pyplot as plt

    step_y = float(np.mean(np.diff(y_m))) if len(y_m) > 1 else 1.0

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8.5, 7.0), sharex=True, constrained_layout=True)
    for name, label in (
        ("w_w", "w_w: downwash (down +)"),
        ("v_w", "v_w: sidewash (starboard +)"),
        ("u_w", "u_w: along x_R (forward +)"),
    ):
        ax1.plot(y_m, out[name], ".-", ms=4, label=label)
    ax1.set_ylabel("wake velocity, receiver axes (m/s)")
    ax1.legend(fontsize=8)
    ax1.grid(True, alpha=0.3)
    for name, label in (
        ("p_w", "p_w = P1w = dW_w/dy (wing, tail)"),
        ("p2_w", "p2_w = P2w = -dV_w/dz (fin)"),
        ("q_w", "q_w = Q_w = -dW_w/dx"),
        ("r_w", "r_w = R1w = -dU_w/dy"),
        ("r2_w", "r2_w = R2w = dV_w/dx"),
    ):
        ax2.plot(y_m, out[name], ".-", ms=4, label=label)
    ax2.set_ylabel("equivalent wake rates (rad/s)")
    outside = ~np.asarray(out["in_table"], bool)
    for ax in (ax1, ax2):
        for yk in np.asarray(y_m)[outside]:
            ax.axvspan(yk - 0.5 * step_y, yk + 0.5 * step_y, color="0.9", zorder=0)
    if outside.any():
        ax1.plot([], [], "s", color="0.9", label="outside the table (clamped, in_table false)")
        ax1.legend(fontsize=8)
    ax2.set_xlabel("receiver CG y (m, starboard positive), tanker axes")
    ax2.legend(fontsize=8)
    ax2.grid(True, alpha=0.3)
    fig.suptitle(title, fontsize=10)
    return plots._save(fig, path)


def _plot_loads_traverse(y_m, out, predicted, title, path):
    """dC_l along the traverse: the loads FMU's (the lattice in the wake) beside the single-point prediction."""
    import numpy as np

    from . import plots  # sets the Agg backend
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8.5, 7.0), sharex=True, constrained_layout=True)
    ax1.plot(y_m, out["dC_l"], ".-", ms=4, label="loads FMU: the receiver's lattice in the tabulated wake")
    ax1.plot(y_m, predicted["dC_l"], "--", label="single-point model (wake velocity and rates at the CG)")
    ax1.set_ylabel("wake's rolling-moment increment dC_l")
    ax1.legend(fontsize=8)
    ax1.grid(True, alpha=0.3)
    for name in ("dC_l_wing", "dC_l_tail", "dC_l_fin"):
        ax2.plot(y_m, out[name], ".-", ms=4, label=name)
    ax2.plot(y_m, np.abs(out["dC_l"] - predicted["dC_l"]), "k:", label="|loads - single point|")
    ax2.axhline(0.001, color="tab:red", lw=1.0, label="the note's criterion 0.001")
    ax2.set_ylabel("dC_l by surface (loads FMU)")
    ax2.set_xlabel("receiver CG y (m, starboard positive), tanker axes")
    ax2.legend(fontsize=8)
    ax2.grid(True, alpha=0.3)
    for ax in (ax1, ax2):
        for yk in np.asarray(y_m)[~np.asarray(out["in_table"], bool)]:
            ax.axvline(yk, color="0.85", lw=3.0, zorder=0)
    fig.suptitle(title, fontsize=10)
    return plots._save(fig, path)


def _demo_loads(args, table, table_path, receiver, png, x, y, z):
    """``aarwake demo --receiver``: the traverse through the loads FMU, beside the single-point prediction."""
    import numpy as np

    from .files import refuse_existing
    from .fmus.drive import FmuSession
    from .fmus.loads import build_loads_fmu, default_loads_fmu_path
    from .receiver.loads_check import single_point_increments

    fmu_path = _out_file(args.fmu or default_loads_fmu_path(), ".fmu", "FMU")
    refuse_existing([png, fmu_path], args.force)
    print(f"building {fmu_path} for {receiver} from {table_path} ...")
    build_loads_fmu(receiver, table_path, fmu_path, quiet=False)
    with FmuSession(fmu_path, instance_name="aarwake_demo_loads") as session:
        out = session.run({"x": x, "y": y, "z": z}, args.step)
    predicted = single_point_increments(table, receiver, np.column_stack((np.full_like(y, x), y, np.full_like(y, z))))
    b = table.span_m
    print(
        f"\nlateral traverse at x = {x:.2f} m ({x / b:g} spans), z = {z:.2f} m below the apex, wings level, "
        f"V_tanker = {table.V_ref_mps:.2f} m/s, receiver {receiver} (loads FMU through fmpy, {y.size} steps)"
    )
    print(f"{'y (m)':>8} {'dC_l FMU':>10} {'dC_l sp':>10} {'|diff|':>9} {'dF_z (N)':>10} {'dM_x (N m)':>11} in_table")
    for k in range(y.size):
        print(
            f"{y[k]:8.2f} {out['dC_l'][k]:10.5f} {predicted['dC_l'][k]:10.5f} "
            f"{abs(out['dC_l'][k] - predicted['dC_l'][k]):9.2e} {out['dF_z'][k]:10.1f} {out['dM_x'][k]:11.1f} "
            f"{bool(out['in_table'][k])}"
        )
    over = int(np.count_nonzero(np.abs(out["dC_l"] - predicted["dC_l"]) > 0.001))
    print(
        f"\nthe single-point model misses the lattice's dC_l by more than the note's 0.001 at {over} of {y.size} "
        "positions"
    )
    from .lattice import load_aircraft

    title = (
        f"The wake's rolling moment on the {load_aircraft(receiver).name} across the wake at x = {x:.1f} m ({x / b:g} spans), "
        f"z = {z:.1f} m\n{table.meta.get('tanker', 'tanker')}, V = {table.V_ref_mps:.1f} m/s"
    )
    _plot_loads_traverse(y, out, predicted, title, png)
    print(f"wrote {png}")
    return 0


def _cmd_demo(args):
    import numpy as np

    from .fmus.build import SLAVE_MODULE, default_fmu_path, fmu_is_current
    from .runtime.single_point import POINT_OUTPUTS, single_point_floats
    from .runtime.table import load_table

    table_path = _table_path(args.table).resolve()
    fmu_path = _out_file(args.fmu or default_fmu_path(), ".fmu", "FMU")
    png = _out_file(args.output, ".png", "plot")
    if args.points < 2:
        raise UsageError(f"--points must be at least 2, got {args.points}")
    if not _finite(args.step, "--step") > 0:
        raise UsageError(
            f"--step is the communication step in s and must be > 0, got {args.step:g}; for instance --step 0.1"
        )
    table = load_table(table_path)
    b = table.span_m
    x = -abs(_finite(args.x_spans, "--x-spans")) * b
    z = 0.1 * b if args.z is None else _finite(args.z, "--z")
    y_max = abs(_finite(args.y_max_spans, "--y-max-spans")) * b
    if args.receiver is not None:
        receiver = _existing_file(
            args.receiver, "receiver file", "give a receiver geometry .toml such as aarwake/aircraft/tornado.toml"
        )
        return _demo_loads(args, table, table_path, receiver, png, x, np.linspace(-y_max, y_max, args.points), z)
    rebuild = args.rebuild or not fmu_is_current(fmu_path, table_path, slave_module=SLAVE_MODULE)
    from .files import refuse_existing

    refuse_existing([png] + ([fmu_path] if rebuild else []), args.force)
    if rebuild:
        from .fmus.build import build_fmu

        print(f"building {fmu_path} from {table_path} ...")
        build_fmu(table_path, fmu_path, quiet=False)
    else:
        print(f"using {fmu_path} (built from {table_path})")
    y = np.linspace(-y_max, y_max, args.points)
    from .fmus.drive import traverse

    times, out = traverse(fmu_path, x, y, z, step_s=args.step)
    # the same positions through the package's own single-point model: the FMU must agree
    ref = np.array([single_point_floats(table, x, float(yk), z, 0.0, 0.0, 0.0, table.V_ref_mps)[0] for yk in y])
    fmu_values = np.stack([out[n] for n in POINT_OUTPUTS], axis=1)
    diff = float(np.max(np.abs(fmu_values - ref)))
    print(
        f"\nlateral traverse at x = {x:.2f} m ({x / b:g} spans), z = {z:.2f} m below the apex, wings level, "
        f"V_tanker = {table.V_ref_mps:.2f} m/s (fmpy, {args.points} steps of {args.step:g} s)"
    )
    head = (
        f"{'t (s)':>6} {'y (m)':>8} {'u_w':>8} {'v_w':>8} {'w_w':>8} {'p_w':>9} {'p2_w':>9} {'q_w':>9} "
        f"{'r_w':>9} {'r2_w':>9} in_table"
    )
    print(head)
    print(
        f"{'':>6} {'':>8} {'m/s':>8} {'m/s':>8} {'m/s':>8} {'rad/s':>9} {'rad/s':>9} {'rad/s':>9} {'rad/s':>9} "
        f"{'rad/s':>9}"
    )
    for k in range(y.size):
        print(
            f"{times[k]:6.2f} {y[k]:8.2f} {out['u_w'][k]:8.3f} {out['v_w'][k]:8.3f} {out['w_w'][k]:8.3f} "
            f"{out['p_w'][k]:9.4f} {out['p2_w'][k]:9.4f} {out['q_w'][k]:9.4f} {out['r_w'][k]:9.4f} "
            f"{out['r2_w'][k]:9.4f} {bool(out['in_table'][k])}"
        )
    n_out = int(np.count_nonzero(~out["in_table"]))
    if n_out:
        (x_lo, x_hi), (y_lo, y_hi), (z_lo, z_hi) = table.bounds_m
        print(
            f"\n{n_out} of {y.size} positions lie outside the table's grid (x {x_lo:.1f} .. {x_hi:.1f}, "
            f"y {y_lo:.1f} .. {y_hi:.1f}, z {z_lo:.1f} .. {z_hi:.1f} m): there in_table is False and the FMU "
            "uses the nearest point of the grid's box"
        )
    print(f"\nFMU against the package's single-point model at the same inputs: max |difference| = {diff:.1e}")
    title = (
        f"What a receiver sees flying across the wake at x = {x:.1f} m ({x / b:g} spans), z = {z:.1f} m "
        f"(FMU through fmpy)\n{table.meta.get('tanker', 'tanker')}, V = {table.V_ref_mps:.1f} m/s"
    )
    _plot_traverse(y, out, title, png)
    print(f"wrote {png}")
    if diff > 1e-9 * max(1.0, float(np.max(np.abs(ref)))):
        raise UsageError(f"the FMU and the package disagree by {diff:.3e}; rebuild the FMU with --rebuild")
    return 0


def _cmd_fly(args):
    from .fly.master import fly, summary, write_outputs

    from .files import refuse_existing

    out = _writable_dir(args.out, "output folder")
    refuse_existing([out / name for name in ("flight.csv", "flight_history.png", "flight_oyz.png")], args.force)
    position = None if args.position is None else tuple(float(v) for v in args.position.split(","))
    if position is not None and len(position) != 3:
        raise UsageError(f"--position takes x,y,z in m (tanker axes), got {args.position!r}")
    table = None if args.table is None else _table_path(args.table)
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
    )
    paths = write_outputs(flight, out)
    s = summary(flight)
    x, y, z = flight.start_T_m
    print(
        f"{flight.aircraft}, model {flight.model}, scenario {flight.scenario}: {s['duration_s']:g} s at "
        f"{flight.rate_hz:g} Hz from x, y, z = {x:.2f}, {y:.2f}, {z:.2f} m (tanker axes)"
    )
    print(
        f"peak bank {s['peak_bank_deg']:.2f} deg at {s['peak_bank_t_s']:.2f} s, peak roll rate "
        f"{s['peak_roll_rate_degps']:.1f} deg/s, lateral displacement {s['lateral_displacement_m']:.2f} m "
        f"(largest {s['max_lateral_excursion_m']:.2f} m), vertical {s['vertical_displacement_m']:.2f} m (down +)"
        + ("; the receiver left the table's grid" if s["left_table"] else "")
    )
    for path in paths:
        print(f"wrote {path}")
    return 0


# ---------------------------------------------------------------------------------- parser
def _add_table_option(p, what="wake table"):
    """The --table option of every subcommand that reads a table (checked by :func:`_table_path`)."""
    p.add_argument("--table", metavar="NPZ", help=f"{what} (default: the shipped table)")


def build_parser() -> argparse.ArgumentParser:
    """The argparse parser of the ``aarwake`` command and its subcommands."""
    ap = _Parser(
        prog=PROG,
        description="Tanker-wake aerodynamics for air-to-air refuelling simulation: wake "
        "tables, the Etkin single-point receiver model and an FMI 2.0 co-simulation FMU.",
        epilog="Run 'aarwake SUBCOMMAND --help' for the options of each. Start with 'aarwake demo'.",
    )
    from . import __version__

    ap.add_argument("--version", action="version", version=f"aarwake {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="SUBCOMMAND", parser_class=_Parser)

    p = sub.add_parser(
        "regenerate",
        help="regenerate a wake table from a tanker file (about 10 s for the VC10 on two cores, plus the kernels' compilation on the first run; progress bars)",
        description="Solve the tanker wing on the vortex lattice, march its free wake and sample "
        "the induced velocity and its gradient on a grid into a .npz table (written atomically).",
    )
    p.add_argument("--tanker", metavar="TOML", help="tanker file (default: the shipped aarwake/aircraft/vc10.toml)")
    p.add_argument(
        "-o",
        "--output",
        metavar="NPZ",
        help="table to write (default: in the current directory, named after the tanker file and the "
        "condition used: <tanker file stem>_m<1000 M>_cl<1000 CL>.npz, four digits each, e.g. "
        "vc10_m0500_cl0420.npz for --set flight.mach=0.5 --set flight.CL=0.42; never into the package "
        "or wake_tables/). The shipped table is updated with "
        "-o wake_tables/vc10_m0544_cl0335.npz --force",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="replace the output table if it exists (without it an existing file is refused, before any work)",
    )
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
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    # the defaults are tablegen.CostLimits' (written out: tablegen imports numba, --help must not)
    p.add_argument(
        "--max-minutes",
        type=float,
        default=None,
        metavar="M",
        help="refuse, before starting, a run estimated (from the settings, at the kernel rates measured "
        "on two idle cores) to take longer than M minutes (default 30); raise it for a deliberate "
        "big run",
    )
    p.add_argument(
        "--max-memory-gb",
        type=float,
        default=None,
        metavar="G",
        help="refuse, before starting, a run estimated to need more than G GB of memory (default 8); "
        "raise it for a deliberate big run",
    )
    p.set_defaults(func=_cmd_regenerate)

    p = sub.add_parser(
        "build-fmu",
        help="build the FMI 2.0 co-simulation FMU from a table",
        description="Build the AARWake FMU (pythonfmu) with the table embedded; the same as 'python build_fmu.py'.",
    )
    _add_table_option(p, "wake table to embed")
    p.add_argument(
        "-o",
        "--output",
        metavar="FMU",
        help="FMU to write (default: build/AARWake.fmu; with --native build/AARWakeNative.fmu, with "
        "--receiver build/AARWakeLoads.fmu)",
    )
    p.add_argument(
        "--native",
        action="store_true",
        help="build the native C FMU instead (no Python in the host; needs a C compiler, $CC or cc)",
    )
    p.add_argument(
        "--receiver",
        metavar="TOML",
        help="build the receiver-loads FMU AARWakeLoads for this receiver geometry file instead",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="replace the output FMU if it exists "
        "(FMUs and plots under the current directory's build/ folder are build outputs and are replaced without it)",
    )
    p.set_defaults(func=_cmd_build_fmu)

    p = sub.add_parser(
        "export-table",
        help="convert a .npz wake table into the native FMU's binary table (.awt)",
        description="Write the binary form of a wake table (docs/table_format.md) that the native "
        "FMU's 'table' parameter reads.",
    )
    p.add_argument("table", metavar="TABLE", help="wake table (.npz) written by 'aarwake regenerate'")
    p.add_argument("-o", "--output", metavar="AWT", help="file to write (default: TABLE with the suffix .awt)")
    p.add_argument("--force", action="store_true", help="replace the output file if it exists")
    p.set_defaults(func=_cmd_export_table)

    from .receiver.study import StudySettings  # numpy only: its defaults are the help's

    study_d = StudySettings()
    p = sub.add_parser(
        "study",
        help="accuracy of the single-point model against the lattice receiver",
        description="Trim the lattice Tornado receiver at points of the Oyz plane one span "
        "behind the tanker, once in the full wake and once with the single-point model, and "
        "compare the loads (the note's Fig. 4 and the error map).",
    )
    _add_table_option(p)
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
        help=f"distance of the map's plane behind the apex, tanker spans (default {study_d.x_spans:g}; "
        "inside the table's grid, 0.5 to 3 for the shipped table)",
    )
    p.add_argument("--n-y", type=int, default=None, metavar="N", help=f"positions across y (default {study_d.n_y})")
    p.add_argument(
        "--heights",
        type=_floats,
        default=None,
        metavar="Z1,Z2,...",
        help=f"heights below the wing apex, m (default {_listed(study_d.heights_m)}; write "
        "--heights=-2,4 when the first is negative)",
    )
    p.add_argument(
        "--span-ratios",
        type=_floats,
        default=None,
        metavar="R1,R2,...",
        help=f"receiver / tanker span ratios of the span-ratio study (default {_listed(study_d.span_ratios)})",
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
        f"in-process (direct) (default {study_d.single_point})",
    )
    p.add_argument(
        "--fmu",
        metavar="FMU",
        help="the FMU for --single-point fmu (default: built from --table "
        "into a temporary folder for the run, about 2 s)",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="replace study.csv, study.json, span_ratio.csv and the plots in the output folder if they "
        "exist (without it an existing one is refused before any work)",
    )
    p.set_defaults(func=_cmd_study)

    p = sub.add_parser(
        "trust-regions",
        help="the region rule's sizes measured by study runs, for the FMU's trusted flag",
        description="Measure, in each 'aarwake study' folder given, the sizes of the untrusted "
        "regions that cover every position over the 0.001 criterion (aarwake/receiver/trust.py "
        "defines them) and write them as the FMU runtime's aarwake/runtime/trust_regions.py.",
    )
    p.add_argument("study_dirs", nargs="+", metavar="DIR", help="folders of 'aarwake study' runs, one per distance")
    _add_table_option(p)
    p.add_argument("-o", "--out", metavar="PY", help="the module to write (default: aarwake/runtime/trust_regions.py)")
    p.add_argument(
        "--check",
        action="store_true",
        help="write nothing: fail (status 2) unless the module is what the study runs give",
    )
    p.set_defaults(func=_cmd_trust_regions)

    p = sub.add_parser(
        "plot",
        help="PNG plots of the wake, the axes drawing and the study's figures",
        description="Write PNG plots: fig1 (spanwise downwash one span behind, the note's Fig. 1), "
        "sections (the rolled-up wake at several stations), tip (its starboard tip there, true to scale), "
        "oyz (downwash and sidewash contours), "
        "span-loading (the tanker's spanwise loading from its lattice solution, kink marked; "
        "from --tanker), axes (the axes and signs drawing), study (the note's Fig. 4 and the |dCl| error map, "
        "redrawn from the results of 'aarwake study'), all (every one).",
    )
    _add_table_option(p)
    p.add_argument("--out-dir", default="plots", metavar="DIR", help="folder for the PNG files (default: plots)")
    p.add_argument(
        "--which",
        action="append",
        choices=_PLOT_CHOICES,
        metavar="NAME",
        help=f"which plot (repeatable; one of {', '.join(_PLOT_CHOICES)}; default all)",
    )
    p.add_argument(
        "--tanker",
        metavar="TOML",
        help="for 'span-loading': the tanker file (default: the shipped aarwake/aircraft/vc10.toml)",
    )
    p.add_argument(
        "--x-spans",
        type=float,
        default=1.0,
        metavar="S",
        help="distance behind the apex, in tanker spans, of fig1 and oyz (default 1; it must lie inside the table's grid, 0.5 to 3 spans for the shipped table)",
    )
    p.add_argument(
        "--b-receiver",
        type=float,
        default=_B_RECEIVER_M,
        metavar="M",
        help=f"for 'trust': the receiver's wing span, m (default {_B_RECEIVER_M:g}, the FMU's b_receiver)",
    )
    p.add_argument(
        "--study-dir",
        default="study",
        metavar="DIR",
        help="for 'study': the folder of an 'aarwake study' run; its plots are redrawn there (default: study)",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="replace PNG files of these names in --out-dir if they exist (without it an existing one is "
        "refused before any work); the study's own figures in --study-dir are redrawn regardless",
    )
    p.set_defaults(func=_cmd_plot)

    p = sub.add_parser(
        "info",
        help="what a table (.npz) or an FMU (.fmu) holds",
        description="Print the flight condition, grid, extent, size and (when stored) accuracy of "
        "a wake table, or the variables and embedded table of an FMU.",
    )
    p.add_argument("path", metavar="PATH", nargs="?", help="a wake table (.npz) or an AARWake FMU (.fmu)")
    p.add_argument(
        "--positions",
        action="store_true",
        help="print the VC10's refuelling positions (drogues, receivers' contact and pre-contact CG), tanker axes",
    )
    p.set_defaults(func=_cmd_info)

    p = sub.add_parser(
        "lattice-check",
        help="the vortex-lattice core against AVL's reference numbers",
        description="Solve the AVL reference cases pinned in VortexLattice.jl's tests (a simple "
        "wing; wing, tailplane and fin) on the lattice core and print the comparison table "
        "of docs/lattice.md.",
    )
    p.set_defaults(func=_cmd_lattice_check)

    p = sub.add_parser(
        "demo",
        help="build the FMU if needed and fly a receiver across the wake (fmpy)",
        description="Build build/AARWake.fmu from the table if it is missing or stale, run a short "
        "fmpy co-simulation of a lateral traverse one span behind the tanker, print what the "
        "receiver sees and plot it.",
    )
    _add_table_option(p)
    p.add_argument(
        "--fmu",
        metavar="FMU",
        help="FMU to use or build (default: build/AARWake.fmu; with --receiver build/AARWakeLoads.fmu)",
    )
    p.add_argument(
        "--receiver",
        metavar="TOML",
        help="fly the traverse with the receiver-loads FMU of this receiver "
        "file (built for the run) and plot its dC_l beside the single-point model's prediction",
    )
    p.add_argument(
        "-o",
        "--output",
        default="build/demo_traverse.png",
        metavar="PNG",
        help="plot to write (default: build/demo_traverse.png)",
    )
    p.add_argument(
        "--x-spans", type=float, default=1.0, metavar="S", help="distance behind the apex in tanker spans (default 1)"
    )
    p.add_argument(
        "--z", type=float, default=None, metavar="M", help="height of the traverse below the apex, m (default 0.1 span)"
    )
    p.add_argument(
        "--y-max-spans",
        type=float,
        default=0.75,
        metavar="S",
        help="the traverse runs from -S to +S spans (default 0.75)",
    )
    p.add_argument("--points", type=int, default=31, metavar="N", help="number of co-simulation steps (default 31)")
    p.add_argument("--step", type=float, default=0.1, metavar="S", help="communication step, s (default 0.1)")
    p.add_argument("--rebuild", action="store_true", help="rebuild the FMU even if it is current")
    p.add_argument(
        "--force",
        action="store_true",
        help="replace the plot, and the FMU when it is (re)built, if they "
        "exist (FMUs and plots under the current directory's build/ folder are build outputs and are replaced without it)",
    )
    p.set_defaults(func=_cmd_demo)

    p = sub.add_parser(
        "fly",
        help="fly a JSBSim receiver through the wake with a wake FMU (jsbsim: pip install -e '.[fly]')",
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
        type=_floats,
        metavar="X,Y,Z",
        help="start position of the CG, tanker axes, m (default: the scenario's)",
    )
    p.add_argument("--duration", type=float, metavar="S", help="simulated time, s (default: the scenario's)")
    p.add_argument("--rate", type=float, default=120.0, metavar="HZ", help="steps per second of both (default 120)")
    p.add_argument(
        "--out",
        default="out/fly",
        metavar="DIR",
        help="output folder (default out/fly) for flight.csv, flight_history.png and flight_oyz.png",
    )
    p.add_argument("--force", action="store_true", help="replace those files if they exist")
    p.add_argument("--fmu", metavar="FMU", help="single-point FMU to use or build (default: build/AARWake.fmu)")
    p.add_argument("--loads-fmu", metavar="FMU", help="a built AARWakeLoads FMU for --model loads")
    _add_table_option(p)
    p.set_defaults(func=_cmd_fly)
    return ap


#: options whose value may begin with '-' (a negative x): argparse would take "-44.55,0,4" for an option
_VALUES_MAY_BE_NEGATIVE = ("--position",)


def _attach_negative_values(argv):
    """``argv`` with ``--position -44.55,0,4`` written as ``--position=-44.55,0,4``, which argparse reads."""
    out = []
    it = iter(argv)
    for token in it:
        # the option or an abbreviation argparse accepts ("--pos"): at least "--" and three letters
        if len(token) >= 5 and any(option.startswith(token) for option in _VALUES_MAY_BE_NEGATIVE):
            value = next(it, None)
            if value is not None and value.startswith("-") and value[1:2] in tuple("0123456789."):
                token = f"{token}={value}"
            elif value is not None:
                out.append(token)
                token = value
        out.append(token)
    return out


def main(argv=None) -> int:
    """Run the ``aarwake`` command; returns the exit status (0 done, 2 a user error)."""
    parser = build_parser()
    try:
        args = parser.parse_args(_attach_negative_values(sys.argv[1:] if argv is None else list(argv)))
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


if __name__ == "__main__":
    sys.exit(main())
