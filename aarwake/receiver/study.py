"""The note's accuracy study of the single-point model, and its extension to larger receivers.

The receiver (the Tornado of ``aarwake/aircraft/tornado.toml`` by default) is placed one tanker
span behind the tanker's wing apex, zero yaw and bank, on a map of positions over the Oyz plane
from the centreline to beyond the tanker's wing tip at several heights. At every position it
is trimmed (pitch, controls neutral, lift = weight; :mod:`aarwake.receiver.trim`) in three models
(:mod:`.study_run`), and CL, CDi, CY, Cl, Cm, Cn and the pitch are recorded with the differences
single point minus exact; positions are classed by the wake's regions (:mod:`.regions`).

:func:`run_study` writes ``study.csv`` (one row per position), ``study.json`` (settings, wake
features, region extents and the summary), ``span_ratio.csv`` (:mod:`.study_files`) and the plots
``fig4_rolling_moment.png`` (the note's Fig. 4), ``dCl_map.png`` (|dCl| against the criterion,
regions drawn) and ``span_ratio.png`` (:mod:`.study_plots`). Its command line is ``aarwake study``
(:mod:`aarwake.cli`). This module also re-exports the public names of those modules.
"""

from __future__ import annotations

import csv
import json
import math
import time
from dataclasses import asdict
from pathlib import Path

from .regions import (
    CRITERION_CL,
    FIN_NEAR_FIELD_SPANS,
    KINK_MIN_SLOPE_CHANGE,
    KINK_RADIUS_SPANS,
    REGIONS,
    SHEET_HALF_THICKNESS_SPANS,
    TIP_RADIUS_SPANS,
    WakeFeatures,
    classify,
    feature_distances,
    near_a_vortex,
    wake_features,
)
from .study_files import atomic_write, csv_bytes, map_rows, recorded_path
from .study_plots import plot_study
from .study_run import COEFFS, FIN_COEFFS, MODELS, StudySettings, map_positions, run_map, span_ratio_study, summarise

__all__ = [
    "WakeFeatures",
    "wake_features",
    "StudySettings",
    "map_positions",
    "run_map",
    "classify",
    "feature_distances",
    "near_a_vortex",
    "summarise",
    "span_ratio_study",
    "run_study",
    "plot_study",
    "CRITERION_CL",
    "TIP_RADIUS_SPANS",
    "KINK_RADIUS_SPANS",
    "SHEET_HALF_THICKNESS_SPANS",
    "FIN_NEAR_FIELD_SPANS",
    "KINK_MIN_SLOPE_CHANGE",
    "REGIONS",
    "COEFFS",
    "FIN_COEFFS",
    "MODELS",
]


def run_study(
    table_path=None,
    receiver_path=None,
    out_dir="study",
    settings: StudySettings | None = None,
    span_ratio=True,
    plots=True,
    progress=True,
    loads_model=True,
    single_point_source=None,
):
    """Run the study and write its files to ``out_dir``; returns the summary dict (also in study.json).

    ``single_point_source(kind, table, fmu_path, table_path)`` makes the single-point model's
    source for ``settings.single_point``; the default makes the in-process one (``"direct"``)
    only, since driving an FMU is above the receiver: :func:`aarwake.study_sources.run_study`
    (what ``aarwake study`` calls) passes the one that also drives the FMU.

    ``table_path`` defaults to the shipped VC10 table, ``receiver_path`` to the shipped Tornado.
    ``loads_model``: also trim every position with the third model, the receiver-loads FMU's
    (the lattice in the tabulated wake, :func:`_loads_model`), into ``loads_model.csv`` and
    study.json's "loads_model".
    """
    from .model import Receiver, flight_condition
    from ..shipped import default_receiver_path
    from ..shipped import default_table_path
    from ..runtime.table import load_table

    settings = (settings or StudySettings()).validate()
    single_point_source = single_point_source or _direct_source
    recorded = {
        "table": recorded_path(table_path, default_table_path()),
        "receiver": recorded_path(receiver_path, default_receiver_path()),
    }
    table_path = default_table_path() if table_path is None else Path(table_path)
    receiver_path = default_receiver_path() if receiver_path is None else Path(receiver_path)
    table = load_table(table_path)
    fc = flight_condition(table)
    receiver = Receiver.from_file(receiver_path, fc.mach)
    t_start = time.perf_counter()
    features = wake_features(table, -settings.x_spans * table.span_m)
    source = single_point_source(settings.single_point, table, settings.fmu_path, Path(table_path).resolve())
    try:
        doc = _study(
            receiver, table, recorded, receiver_path, source, settings, features, out_dir, span_ratio, progress
        )
    finally:
        if hasattr(source, "close"):
            source.close()
    if loads_model:
        t_loads = time.perf_counter()
        doc["loads_model"] = _loads_model(table_path, receiver_path, out_dir, settings if span_ratio else None)
        doc["timings_s"]["loads_model"] = time.perf_counter() - t_loads
    doc["timings_s"]["total"] = time.perf_counter() - t_start
    atomic_write(Path(out_dir) / "study.json", json.dumps(doc, indent=1).encode())
    if plots:
        doc["plots"] = [str(p) for p in plot_study(out_dir)]
    return doc


def _direct_source(kind, table, fmu_path=None, table_path=""):
    from ..errors import StudyError
    from .trim import DirectSinglePoint

    if kind != "direct":
        raise StudyError(
            f"the single-point source {kind!r} drives an FMU: run the study with "
            "aarwake.study_sources.run_study (as 'aarwake study' does), or use single_point='direct'"
        )
    return DirectSinglePoint(table)


def _loads_model(table_path, receiver_path, out_dir, span_ratio_settings):
    """The study's map (and span-ratio map) trimmed with the receiver-loads FMU's model against the exact one.

    That model needs every lattice point inside the grid: on the shipped table it runs on the
    shipped wide table (the same wake, a grid to 1.5 tanker spans), on any other on that table.
    Writes ``loads_model.csv`` (the map's positions, Cl of the loads model, whether a lattice point
    was outside the grid) and returns the summary for study.json.
    """
    from ..runtime.table import load_table
    from ..shipped import default_table_path, wide_table_path
    from .loads_check import span_ratio_map, trimmed_map

    wide = wide_table_path()
    use = wide if Path(table_path).resolve() == default_table_path().resolve() and wide.is_file() else Path(table_path)
    table = load_table(use)
    out_dir = Path(out_dir)
    report = trimmed_map(table, receiver_path, out_dir / "study.csv")
    with open(out_dir / "study.csv", newline="") as fh:
        positions = [(r["x_m"], r["y_m"], r["z_m"], r["region"]) for r in csv.DictReader(fh)]
    rows = [
        {"x_m": x, "y_m": y, "z_m": z, "region": region, "Cl_loads": cl, "outside_grid": outside}
        for (x, y, z, region), cl, outside in zip(positions, report.pop("Cl_loads"), report.pop("outside_grid"))
    ]
    atomic_write(out_dir / "loads_model.csv", csv_bytes(rows, list(rows[0])))
    report["table"] = recorded_path(use, use)
    if span_ratio_settings is not None:
        st = span_ratio_settings
        positions = map_positions(table, st.x_spans, st.y_max_spans, st.span_ratio_n_y, st.span_ratio_heights_m)
        report["span_ratio"] = span_ratio_map(table, receiver_path, positions, st.span_ratios)
    return report


def _study(receiver, table, recorded, receiver_path, source, settings, features, out_dir, span_ratio, progress):
    from .model import flight_condition
    from .trim import free_flight_trim

    fc = flight_condition(table)
    pos = map_positions(table, settings.x_spans, settings.y_max_spans, settings.n_y, settings.heights_m)
    res = run_map(receiver, table, pos, source, settings.tol_rad, progress)
    summary = summarise(res, features, receiver.span_m)
    region = classify(res["y_m"], res["z_m"], features, receiver.span_m)
    out_dir = Path(out_dir)
    rows, cols = map_rows(res, region)
    atomic_write(out_dir / "study.csv", csv_bytes(rows, cols))
    doc = {
        "settings": asdict(settings),
        "table": {
            "path": recorded["table"],
            "tanker": table.meta.get("tanker", "?"),
            "span_m": table.span_m,
            "V_mps": fc.V_mps,
            "rho_kgpm3": fc.rho_kgpm3,
            "mach": fc.mach,
        },
        "receiver": {
            "path": recorded["receiver"],
            "name": receiver.aircraft.name,
            "span_m": receiver.span_m,
            "mass_kg": receiver.mass_kg,
            "n_panels": receiver.n,
            "free_flight_theta_deg": math.degrees(free_flight_trim(receiver, fc.V_mps, fc.rho_kgpm3)),
        },
        "wake_features": dict(features.as_dict(), line_vortices_yz_m=features.line_vortices_yz_m.tolist()),
        "summary": summary,
        "timings_s": res["timings_s"],
        "outer_iterations": res["outer_iterations"],
        "single_point_source": settings.single_point,
    }
    if span_ratio:
        sr = span_ratio_study(receiver_path, table, features, source, settings, progress)
        atomic_write(out_dir / "span_ratio.csv", csv_bytes(sr, list(sr[0])))
        doc["span_ratio"] = sr
    return doc
