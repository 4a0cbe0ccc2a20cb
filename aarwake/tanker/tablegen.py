"""Regenerate a wake table: tanker lattice, free-wake roll-up, grid design, sampling, file.

``regenerate(tanker_path, out_path)`` is the one command behind the shipped table
``wake_tables/vc10_m0544_cl0335.npz``:

1. read the tanker file (planform, flight condition, ``[wake]`` and ``[grid]`` settings;
   a bad field stops here with an error naming it and the file, before anything is written),
   and estimate the run's time and memory from the settings (:func:`check_cost`): a run beyond
   :class:`CostLimits` (30 min of the reference machine's work, 8 GB by default) stops here too,
   naming the fields that drive it;
2. solve the wing on the lattice core (:func:`aarwake.tanker.model.solve_tanker`);
3. march the free wake (:func:`aarwake.tanker.rollup.march_wake`);
4. design a non-uniform tensor grid from the computed wake (:func:`design_grid`);
5. sample the induced velocity and its analytic gradient at every node with the kernel of
   docs/conventions.md summed over exactly the segments stored in the file (wing on-surface legs,
   marched wake, far-wake extension), divided by V_ref;
6. write the table atomically (:func:`aarwake.files.save_table`), every setting in meta.

The run is deterministic: no random numbers, and the kernel sums each point's segments in a
fixed order, so the same code, machine and software give the same file bit for bit; a
refactoring that reorders arithmetic, or another CPU or numpy/numba/LLVM build, agrees to
round-off (docs/tanker_wake.md). Velocities are stored in float32 (relative rounding 6e-8, far below the grid's
interpolation error); grid coordinates, segments and circulations in float64.

Compressibility: Prandtl-Glauert is applied in the wing's lifting-surface solution only. The
wake's field in the table is the plain (incompressible) kernel sum over the physical
segments, as the table contract says; far downstream the cross-flow obeys a 2-D Laplace
equation independent of Mach, and the Prandtl-Glauert stretching of x by 1/beta changes only
the field's streamwise variation near the wing, well upstream of the table's domain.

The stages live in their own modules: the cost check in :mod:`.cost`, the grid in :mod:`.grid`,
the sampling in :mod:`.sampling`, the accuracy report in :mod:`.accuracy`, the progress bars in
:mod:`.progress`; this module runs them in order and keeps their names importable from here.
Its command line is ``aarwake regenerate`` (:mod:`aarwake.cli.regenerate`).
"""

from __future__ import annotations

import copy
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import __version__
from ..files import refuse_existing, save_table
from ..runtime.naming import table_file_name
from ..runtime.table import WakeTable
from ..settings_check import check_keys
from ..shipped import default_table_path, default_tanker_path
from .accuracy import accuracy_points, accuracy_report, default_roll_arm_m, min_distance_to_segments
from .cost import CostEstimate, CostLimits, check_cost, estimate_cost
from .grid import design_grid, graded_axis, wake_bands
from .model import (
    FLIGHT_FIELDS,
    PLANFORM_FIELDS,
    TANKER_TABLES,
    TankerError,
    TankerFile,
    TankerSolution,
    load_tanker,
    read_toml_document,
    solve_tanker,
    tanker_from_dict,
)
from .compilation import announce_compilation
from .progress import bar as _bar
from .rollup import RolledUpWake, line_vortex_strengths, march_wake
from .sampling import sample_grid
from .settings import GridSettings, WakeSettings, read_settings

__all__ = [
    "WakeSettings",
    "GridSettings",
    "read_settings",
    "CostLimits",
    "CostEstimate",
    "estimate_cost",
    "check_cost",
    "compute_wake",
    "design_grid",
    "sample_grid",
    "build_table",
    "regenerate",
    "accuracy_report",
    "accuracy_points",
    "min_distance_to_segments",
    "wake_bands",
    "read_tanker",
    "TankerError",
    "parse_overrides",
    "graded_axis",
    "default_roll_arm_m",
    "default_output_path",
    "override_schema",
    "announce_compilation",
]


_DEFAULT_LIMITS = CostLimits()


# ---------------------------------------------------------------------------------- wake
@dataclass
class WakeModel:
    """A solved tanker and its rolled-up wake, with the settings that made them."""

    solution: TankerSolution
    wake: RolledUpWake
    wake_settings: WakeSettings
    timings_s: dict

    @property
    def tanker(self) -> TankerFile:
        return self.solution.tanker

    def segments(self):
        """All segments (N, 2, 3), m, tanker axes, and their circulations (N,), m^2/s."""
        return self.wake.all_segments()


def compute_wake(tanker: TankerFile, wake_settings: WakeSettings, progress=True) -> WakeModel:
    """Solve the tanker wing and march its free wake."""
    t0 = time.perf_counter()
    sol = solve_tanker(tanker)
    t1 = time.perf_counter()
    lat = sol.lattice
    te = sol.trailing_edge_points_T_m()
    gam = line_vortex_strengths(sol.to_T(lat.te_a_m), sol.to_T(lat.te_b_m), sol.gamma_m2ps, te)
    wing_seg, wing_gam = sol.wing_segments_T_m()
    b = tanker.span_m
    step = wake_settings.step_mean_chords * tanker.mean_chord_m
    n_steps = int(math.ceil(wake_settings.rollup_spans * b / step - 1e-9))
    bar = _bar(n_steps, "roll-up (steps)", progress)
    try:
        wake = march_wake(
            te,
            gam,
            wing_seg,
            wing_gam,
            tanker.flight.V_mps,
            step,
            n_steps,
            wake_settings.delta_spans * b,
            wake_settings.extension_spans * b,
            progress=bar.update if bar else None,
        )
    finally:
        if bar:
            bar.close()
    t2 = time.perf_counter()
    return WakeModel(sol, wake, wake_settings, {"lattice": t1 - t0, "rollup": t2 - t1})


# ---------------------------------------------------------------------------------- table
def build_table(
    tanker: TankerFile, wake_settings: WakeSettings, grid: GridSettings, progress=True, source="<memory>"
) -> WakeTable:
    """Everything but the file: the :class:`WakeTable` for a tanker and settings."""
    model = compute_wake(tanker, wake_settings, progress)
    t0 = time.perf_counter()
    x, y, z = design_grid(model.wake, tanker.span_m, grid)
    seg, gam = model.segments()
    delta = model.wake.delta_m
    V = tanker.flight.V_mps
    vel, grad = sample_grid(x, y, z, seg, gam, delta, progress)
    t1 = time.perf_counter()
    sol = model.solution
    a = tanker.aircraft
    meta = {
        "tanker": a.name,
        "tanker_file": Path(str(tanker.source)).name,
        "span_m": tanker.span_m,
        "area_m2": a.S_ref_m2,
        "mean_chord_m": tanker.mean_chord_m,
        "mach": tanker.flight.mach,
        "CL": tanker.flight.CL,
        "CL_lattice": float(sol.coefficients["CL"]),
        "alpha_deg": math.degrees(sol.alpha_rad),
        "altitude_m": tanker.flight.altitude_m,
        "rho_kgpm3": tanker.flight.rho_kgpm3,
        "V_ref_mps": V,
        "delta_m": delta,
        "n_spanwise": int(sum(s.n_span * (2 if s.mirror else 1) for s in a.surfaces)),
        "n_chordwise": int(a.surfaces[0].n_chord),
        "n_line_vortices": model.wake.n_line_vortices,
        "n_steps": model.wake.n_steps,
        "step_m": model.wake.step_m,
        "rollup_length_m": model.wake.n_steps * model.wake.step_m,
        "extension_m": wake_settings.extension_spans * tanker.span_m,
        "n_segments": int(seg.shape[0]),
        "segments_layout": "wing on-surface legs (3 per horseshoe), then the marched wake row by row, "
        "then one far-wake extension per line vortex",
        "compressibility": "Prandtl-Glauert in the wing solution only; the table is the incompressible "
        "kernel sum over the physical segments",
        "generator": f"aarwake.tanker.tablegen {__version__}",
        "settings": {
            "wake": wake_settings.__dict__,
            "grid": {k: (list(v) if isinstance(v, tuple) else v) for k, v in grid.__dict__.items()},
        },
        "grid_shape": [len(x), len(y), len(z)],
    }
    table = WakeTable(
        x_m=x,
        y_m=y,
        z_m=z,
        vel=(vel / V).astype(np.float32),
        grad=(grad / V).astype(np.float32),
        segments_m=seg,
        gamma_m=gam / V,
        meta=meta,
        source=str(source),
    )
    t2 = time.perf_counter()
    # the wake's landmarks (docs/table_format.md): the FMU reads them instead of computing them on load
    from .landmarks import table_landmarks
    from ..runtime.landmarks import landmark_arrays

    table.extra.update(landmark_arrays(table_landmarks(table)))
    table.timings_s = dict(model.timings_s, grid=t1 - t0, landmarks=time.perf_counter() - t2)
    return table


def override_schema() -> dict:
    """The tables ``--set`` may change and their known fields (a list of surfaces cannot be overridden)."""
    from ..lattice.geometry import AIRCRAFT_FIELDS

    return {
        "planform": PLANFORM_FIELDS,
        "flight": FLIGHT_FIELDS,
        "wake": tuple(WakeSettings.__dataclass_fields__),
        "grid": tuple(GridSettings.__dataclass_fields__),
        "aircraft": AIRCRAFT_FIELDS,
    }


def read_tanker(path, overrides=None) -> TankerFile:
    """Load a tanker file with ``overrides`` ({table: {field: value}}) merged over its tables."""
    path = Path(path)
    if not overrides:
        return load_tanker(path)
    load_tanker(path)  # the file itself must be valid (same errors as without overrides)
    doc = copy.deepcopy(read_toml_document(path))
    schema = override_schema()
    where = f"--set for tanker file {path}"
    check_keys(overrides, [k for k in TANKER_TABLES if k in schema], where, TankerError, "table")
    for section, values in overrides.items():
        if not isinstance(values, dict):
            raise TankerError(f"override for [{section}] must be a table of field = value, got {values!r}")
        check_keys(values, schema[section], f"{where}: [{section}]", TankerError)
        doc.setdefault(section, {}).update(values)
    return tanker_from_dict(doc, f"{path} (with overrides {json.dumps(overrides, sort_keys=True)})")


def default_output_path(geometry_path, tanker: TankerFile) -> Path:
    """Where :func:`regenerate` writes without ``out_path``: the current directory, under the name
    :func:`aarwake.runtime.naming.table_file_name` makes from the tanker file's stem and the
    condition used (overrides included), e.g. ``vc10_m0500_cl0420.npz``.

    Never the shipped table's folder nor the package: run from there, it raises
    :class:`TankerError` asking for an explicit path.
    """
    out = Path.cwd() / table_file_name(Path(geometry_path).stem, tanker.flight.mach, tanker.flight.CL)
    here = Path.cwd().resolve()
    for protected in (default_table_path().resolve().parent, Path(__file__).resolve().parents[1]):
        if here == protected or protected in here.parents:
            raise TankerError(
                f"the current directory {here} is inside {protected}, where a regeneration without "
                "-o would add a table to the shipped files; run it from another folder or give -o "
                "PATH (and --force to replace an existing table)"
            )
    return out


def regenerate(
    geometry_path=None,
    out_path=None,
    overrides=None,
    progress=True,
    accuracy_points=10_000,
    roll_arm_m=None,
    limits=_DEFAULT_LIMITS,
    force=False,
) -> WakeTable:
    """Regenerate a wake table from a tanker file and write it atomically to ``out_path``.

    ``geometry_path`` defaults to the shipped VC10 file; ``out_path`` to
    :func:`default_output_path` (the current directory, a name stating the tanker file and
    the condition). A file already at the output path is replaced only with ``force``
    (:class:`~aarwake.errors.UsageError` otherwise, before any work): the shipped table is
    updated by ``aarwake regenerate -o wake_tables/vc10_m0544_cl0335.npz --force``.
    The table's ``source`` is the path written.
    ``overrides`` ({"wake": {...}, "grid": {...}, "planform": {...}, "flight": {...}}) replace fields of the file for this run (e.g. a coarser grid in tests); they are recorded
    in meta. ``accuracy_points`` random points (0: none) check the interpolated table against
    the direct kernel sum (:func:`accuracy_report`); the report goes into meta["accuracy"].
    Every input is checked before any work starts, and so is the run's estimated time and
    memory against ``limits`` (:func:`check_cost`; None for no limit); the file is written only
    at the end, complete (a temporary file renamed over the target).
    """
    geometry_path = default_tanker_path() if geometry_path is None else Path(geometry_path)
    tanker = read_tanker(geometry_path, overrides)
    wake_settings, grid = read_settings(tanker)
    out_path = default_output_path(geometry_path, tanker) if out_path is None else Path(out_path)
    refuse_existing([out_path], force)
    check_cost(tanker, wake_settings, grid, limits, accuracy_points)
    if progress:
        announce_compilation()
    t0 = time.perf_counter()
    table = build_table(tanker, wake_settings, grid, progress, source=str(out_path))
    table.meta["overrides"] = overrides or {}
    table.meta["tanker_file"] = geometry_path.name  # the file's name alone, not the overrides' source text
    if accuracy_points:
        ta = time.perf_counter()
        table.meta["accuracy"], _ = accuracy_report(table, accuracy_points, roll_arm_m=roll_arm_m, progress=progress)
        table.timings_s["accuracy"] = time.perf_counter() - ta
    t1 = time.perf_counter()
    save_table(table, out_path, overwrite=force)
    table.timings_s["write"] = time.perf_counter() - t1
    table.timings_s["total"] = time.perf_counter() - t0
    return table


# ---------------------------------------------------------------------------------- overrides
def parse_overrides(items) -> dict:
    """``{table: {field: value}}`` from ``--set`` items ``TABLE.FIELD=VALUE`` (VALUE in TOML syntax).

    For :func:`regenerate`'s ``overrides``; a malformed item raises :class:`TankerError` saying
    what is wrong and how to write it.
    """
    from ..lattice.geometry import tomllib

    out = {}
    for item in items or ():
        key, sep, value = item.partition("=")
        section, dot, name = key.strip().partition(".")
        if not (sep and dot and section and name):
            raise TankerError(
                f"--set expects TABLE.FIELD=VALUE, got {item!r}; write it as TABLE.FIELD=VALUE, "
                "e.g. --set grid.h_fine_y_m=0.6"
            )
        try:
            parsed = tomllib.loads(f"v = {value.strip()}")["v"]
        except tomllib.TOMLDecodeError as exc:
            raise TankerError(
                f"--set {item!r}: the value is not a TOML value ({exc}); write a number as 0.6, "
                "a string in quotes, a list as [a, b]"
            ) from None
        values = out.setdefault(section, {})
        if name in values and values[name] != parsed:
            # the later one would win without a word
            raise TankerError(
                f"--set {section}.{name} is given twice, as {values[name]!r} and {parsed!r}; give it once"
            )
        values[name] = parsed
    return out
