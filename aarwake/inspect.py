"""What a wake table, an FMU or the refuelling geometry holds, as lines of text (``aarwake info``).

:func:`describe_table` (a ``.npz``), :func:`describe_fmu` (any AARWake FMU, FMI 2.0 or 3.0: the
pythonfmu ones with their embedded ``.npz``, the native ones with their ``.awt`` table and, the loads
FMU, its ``.awl`` receiver lattice) and :func:`describe_positions` (the
VC10's refuelling positions) return lists of lines; the command line prints them.
:func:`format_accuracy` is the table-accuracy report as ``aarwake regenerate`` prints it.
"""

from __future__ import annotations

import json
import tempfile
import zipfile
from pathlib import Path

from .errors import UsageError

__all__ = ["describe_table", "describe_fmu", "describe_positions", "format_accuracy", "human_size"]


def human_size(n_bytes):
    """A byte count as text: 950 B, 1.23 kB, 4.56 MB."""
    for unit in ("B", "kB", "MB", "GB"):
        if n_bytes < 1000 or unit == "GB":
            return f"{n_bytes:.0f} {unit}" if unit == "B" else f"{n_bytes:.2f} {unit}"
        n_bytes /= 1000.0


def format_accuracy(report):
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
    lines.append(f"size        {human_size(size)} on disk")
    if "generator" in m:
        lines.append(f"generator   {m['generator']}")
    acc = m.get("accuracy")
    if isinstance(acc, dict):
        lines.append(format_accuracy(acc))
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
        f"fmu         {fmu_path} ({human_size(Path(fmu_path).stat().st_size)})",
        f"model       {md.modelName}, FMI {md.fmiVersion}, "
        f"{'co-simulation' if md.coSimulation else 'model exchange'}, generated by {md.generationTool}",
        "validation  fmpy.validate_fmu: " + ("no problems" if not problems else "; ".join(problems)),
    ]
    if md.modelName.startswith("AARWakeLoads"):  # its description names the receiver, its file and panels
        lines.append(f"receiver    {(md.description or '').partition('Receiver: ')[2] or 'not named'}")
    if md.fmiVersion.startswith("3"):
        types = sorted({v.type for v in md.modelVariables})
        arrays = [v.name for v in md.modelVariables if getattr(v, "dimensions", None)]
        lines.append(
            f"fmi 3.0     instantiationToken {md.guid}; {', '.join(types)} variables, "
            + (f"arrays {', '.join(arrays)}" if arrays else "all scalars")
        )
    lines.append("variables   name, causality, type, unit: description")
    for v in md.modelVariables:
        unit = v.unit or ("" if v.type != "Real" else "-")
        start = f" (start {v.start})" if v.start not in (None, "") else ""
        lines.append(f"  {v.name:9s} {v.causality:9s} {v.type:7s} {unit:6s} {v.description or ''}{start}")
    with tempfile.TemporaryDirectory(prefix="aarwake_info_") as tmp:
        try:
            with zipfile.ZipFile(fmu_path) as zf:
                names = zf.namelist()
                platforms = sorted({n.split("/")[1] for n in names if n.startswith("binaries/") and n.count("/") > 1})
                lines.append("binaries    " + (", ".join(platforms) or "none (sources only)"))
                if "resources/receiver_lattice.awl" in names:  # the native loads FMU's binary lattice
                    lines.append(_lattice_line(zf, tmp))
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


def _lattice_line(zf, tmp):
    """The ``lattice`` line of :func:`describe_fmu`: the native loads FMU's ``.awl`` resource, read and checked."""
    from .fmus.awl import read_lattice
    from .runtime.loads import ReceiverResourceError

    zf.extract("resources/receiver_lattice.awl", tmp)
    try:
        lattice = read_lattice(Path(tmp) / "resources" / "receiver_lattice.awl")
    except ReceiverResourceError as exc:
        return f"lattice     resources/receiver_lattice.awl: {exc}"
    meta = lattice["meta"]
    return (
        f"lattice     resources/receiver_lattice.awl (binary, CRC-32 checked): {lattice['n_panels']} panels, "
        f"{lattice['n_points']} sample points, Mach {float(meta.get('mach', float('nan'))):g}, "
        f"S_ref {float(meta.get('S_ref_m2', float('nan'))):g} m^2, b_ref {float(meta.get('b_ref_m', float('nan'))):g} m"
    )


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
