"""The table generator's settings: the tanker file's [wake] (roll-up) and [grid] (table domain) tables.

Read and checked here, before any work: every field known (one checker for all files), every
value finite and in range, the grid inside the marched wake. numpy-free, so that reading a
tanker file (:func:`aarwake.tanker.model.load_tanker`) checks these tables without loading the
generator's compiled kernels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import TankerError
from ..settings_check import check_keys

__all__ = ["WakeSettings", "GridSettings", "read_settings", "MAX_Y_SPANS", "MAX_ABS_Z_SPANS"]

#: The grid's reach (spans). The marched line vortices start on the trailing edge (|y| <= 0.5
#: span, z near the wing's plane) and roll up inboard; a table reaching further tabulates a
#: field with no structure in it, at the cost of nodes.
MAX_Y_SPANS = 3.0
MAX_ABS_Z_SPANS = 3.0


@dataclass(frozen=True)
class WakeSettings:
    """Roll-up settings, in units of the mean chord S/b and the span b."""

    step_mean_chords: float = 0.125
    rollup_spans: float = 5.0
    delta_spans: float = 0.01
    extension_spans: float = 100.0


@dataclass(frozen=True)
class GridSettings:
    """Table domain (spans, tanker axes) and the spacing rule of :func:`design_grid` (m)."""

    x_spans: tuple = (-3.0, -0.5)
    y_max_spans: float = 0.8
    z_spans: tuple = (-0.3, 0.5)
    band_margin_m: float = 2.0
    h_fine_y_m: float = 0.4
    h_fine_z_m: float = 0.4
    growth_y: float = 0.1
    growth_z: float = 0.1
    h_max_y_m: float = 2.5
    h_max_z_m: float = 2.5
    h_x_upstream_m: float = 2.0
    h_x_downstream_m: float = 8.0


def _positive(table, key, where, default):
    value = table.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise TankerError(f"{where}: field '{key}' must be a finite number, got {value!r}")
    if not value > 0:
        raise TankerError(f"{where}: field '{key}' must be > 0, got {value!r}")
    return float(value)


def _pair(table, key, where, default):
    value = table.get(key, list(default))
    if not (
        isinstance(value, (list, tuple))
        and len(value) == 2
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)
    ):
        raise TankerError(f"{where}: field '{key}' must be a list of 2 numbers [low, high], got {value!r}")
    if not value[0] < value[1]:
        raise TankerError(f"{where}: field '{key}' must have low < high, got {value!r}")
    return (float(value[0]), float(value[1]))


def read_settings(tanker):
    """(WakeSettings, GridSettings) from the tanker file's [wake] and [grid] tables (defaults if absent)."""
    where = f"tanker file {tanker.source}"
    raw_w = tanker.settings.get("wake", {})
    raw_g = tanker.settings.get("grid", {})
    for name, raw, cls in (("wake", raw_w, WakeSettings), ("grid", raw_g, GridSettings)):
        if not isinstance(raw, dict):
            raise TankerError(f"{where}: [{name}] must be a table")
        check_keys(raw, cls.__dataclass_fields__, f"{where}: [{name}]", TankerError)
    dw, dg = WakeSettings(), GridSettings()
    ww, wg = f"{where}: [wake]", f"{where}: [grid]"
    wake = WakeSettings(**{k: _positive(raw_w, k, ww, getattr(dw, k)) for k in WakeSettings.__dataclass_fields__})
    kw = {}
    for k in GridSettings.__dataclass_fields__:
        if k in ("x_spans", "z_spans"):
            kw[k] = _pair(raw_g, k, wg, getattr(dg, k))
        else:
            kw[k] = _positive(raw_g, k, wg, getattr(dg, k))
    grid = GridSettings(**kw)
    if grid.x_spans[1] > 0:
        raise TankerError(f"{wg}: field 'x_spans' must lie behind the apex (x <= 0), got {list(grid.x_spans)}")
    if -grid.x_spans[0] > wake.rollup_spans:
        raise TankerError(
            f"{wg}: field 'x_spans' reaches {grid.x_spans[0]} spans, beyond the marched wake "
            f"([wake] rollup_spans = {wake.rollup_spans}); shorten the grid or march further"
        )
    if grid.y_max_spans > MAX_Y_SPANS:
        raise TankerError(
            f"{wg}: field 'y_max_spans' = {grid.y_max_spans:g} puts the grid's edge "
            f"{grid.y_max_spans - 0.5:g} spans outboard of the wing tip, far beyond the marched wake "
            f"(its line vortices leave the trailing edge within |y| <= 0.5 span and roll up inboard); "
            f"it must be <= {MAX_Y_SPANS:g} spans: use a smaller value (the default is "
            f"{GridSettings().y_max_spans:g})"
        )
    if max(abs(z) for z in grid.z_spans) > MAX_ABS_Z_SPANS:
        raise TankerError(
            f"{wg}: field 'z_spans' = {list(grid.z_spans)} reaches {max(map(abs, grid.z_spans)):g} "
            f"spans from the wing's plane, far beyond the marched wake (it leaves the trailing edge "
            f"near that plane and descends slowly); both ends must lie within "
            f"[-{MAX_ABS_Z_SPANS:g}, {MAX_ABS_Z_SPANS:g}] spans: use a narrower range (the default "
            f"is {list(GridSettings().z_spans)})"
        )
    return wake, grid
