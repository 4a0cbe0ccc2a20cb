"""The table's grid: non-uniform tensor axes refined where the computed wake is.

:func:`design_grid` places the x, y, z nodes of a table from a marched wake and the ``[grid]``
settings: x steps growing linearly downstream, y and z graded away from the refinement bands of
:func:`wake_bands` (where the tip vortices roll up, where the sheet and vortices lie) by
:func:`graded_axis`.
"""

from __future__ import annotations

import numpy as np

from .model import TankerError
from .rollup import RolledUpWake
from .settings import GridSettings

__all__ = ["graded_axis", "wake_bands", "design_grid"]


def graded_axis(lo, hi, bands, h_fine, growth, h_max):
    """Nodes from lo to hi (both included) with spacing h(s) = min(h_max, h_fine + growth * d(s)),
    d the distance of s from the nearest band [a, b]; no bands means h_max everywhere."""

    def h(s):
        if not bands:
            return h_max
        d = min(max(a - s, 0.0, s - b2) for a, b2 in bands)
        return min(h_max, h_fine + growth * d)

    nodes = [lo]
    s = lo
    while s < hi:
        # midpoint rule for the step: h evaluated half a step ahead
        step = h(s + 0.5 * h(s))
        s = s + step
        nodes.append(s)
    nodes = np.asarray(nodes)
    # stretch so that the last node lands on hi exactly
    nodes = lo + (nodes - lo) * (hi - lo) / (nodes[-1] - lo)
    if nodes.size >= 3 and nodes[-1] - nodes[-2] < 0.25 * (nodes[-2] - nodes[-3]):
        nodes = np.delete(nodes, -2)
    return nodes


def _merge(bands):
    out = []
    for a, b in sorted(bands):
        if out and a <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], b))
        else:
            out.append((a, b))
    return out


def wake_bands(wake: RolledUpWake, x_range_m, margin_m):
    """Refinement bands from the computed wake over ``x_range_m`` (lo, hi) of tanker x.

    y: where the starboard tip vortex rolls up, i.e. the y range (over the domain's x range)
    of the line vortices outboard of the starboard circulation centroid, mirrored to port;
    z: the z range of every line vortex over the domain's x range (sheet and vortices).
    Each band is widened by ``margin_m`` on both sides. Returns (y_bands, z_bands) as lists
    of (lo, hi) in m.
    """
    p = wake.points_T_m
    x = p[..., 0]
    sel = (x >= x_range_m[0] - margin_m) & (x <= x_range_m[1] + margin_m)
    if not np.any(sel):
        raise TankerError("the wake does not reach the grid's x range; march it further")
    gam = wake.gamma_m2ps
    y_lo, y_hi = np.inf, -np.inf
    for k in np.unique(np.nonzero(sel)[0]):
        row = p[k]
        st = row[:, 1] > 0
        w = gam * st
        yc = float((w * row[:, 1]).sum() / w.sum())
        outer = st & (row[:, 1] >= yc) & sel[k]
        # the centroid itself belongs to the band: the core forms around it
        y_lo = min(y_lo, yc, float(row[outer, 1].min()) if np.any(outer) else yc)
        y_hi = max(y_hi, yc, float(row[outer, 1].max()) if np.any(outer) else yc)
    z = p[..., 2][sel]
    yb = _merge([(-y_hi - margin_m, -y_lo + margin_m), (y_lo - margin_m, y_hi + margin_m)])
    zb = [(float(z.min()) - margin_m, float(z.max()) + margin_m)]
    return yb, zb


def design_grid(wake: RolledUpWake, span_m, grid: GridSettings):
    """The table's x, y, z nodes (m, tanker axes), refined where the computed wake is."""
    b = float(span_m)
    x_lo, x_hi = grid.x_spans[0] * b, grid.x_spans[1] * b
    y_max = grid.y_max_spans * b
    z_lo, z_hi = grid.z_spans[0] * b, grid.z_spans[1] * b
    yb, zb = wake_bands(wake, (x_lo, x_hi), grid.band_margin_m)
    # x: the roll-up changes fastest just behind the wing, so the spacing grows linearly from
    # h_x_upstream at the upstream end to h_x_downstream at the downstream end
    h0, h1 = grid.h_x_upstream_m, grid.h_x_downstream_m
    xs = [x_hi]
    while xs[-1] > x_lo:
        f = (x_hi - xs[-1]) / (x_hi - x_lo)
        xs.append(xs[-1] - (h0 + (h1 - h0) * f))
    xs = np.asarray(xs)
    xs = x_hi + (xs - x_hi) * (x_hi - x_lo) / (x_hi - xs[-1])
    x = np.sort(xs)
    y = graded_axis(-y_max, y_max, yb, grid.h_fine_y_m, grid.growth_y, grid.h_max_y_m)
    # exact symmetry about y = 0 keeps V, W's symmetry properties in the table
    y = 0.5 * (y - y[::-1])
    z = graded_axis(z_lo, z_hi, zb, grid.h_fine_z_m, grid.growth_z, grid.h_max_z_m)
    return x, y, z
