"""The receiver-loads model's wake lookup: the table's velocity at many points at once, cells kept between steps.

numpy only (the loads FMU embeds it). :mod:`.loads` samples the wake with it at every lattice
point each step; the interpolation is the table's own rule (:mod:`.table`).
"""

from __future__ import annotations

import math

import numpy as np

from .table import _CORNERS

__all__ = ["VelocityLookup"]


class VelocityLookup:
    """Trilinear interpolation of a wake table's velocity only, at many points at once.

    The table's rule (:meth:`aarwake.runtime.table.WakeTable.interpolate`: the cell holding the
    point, the point clamped to the grid's box, the weights of
    :func:`~aarwake.runtime.table._corner_weights`), arranged for speed: the cell search is a
    uniform bin map per axis (bins no wider than the narrowest cell, so a bin holds at most
    one cell edge and one comparison settles the cell) instead of a binary search, and one
    gather fetches the 8 corner velocities of all points.

    The cells of the last call are kept (for up to :data:`_KEEP_POINTS` points): a receiver
    moves centimetres per step, so its points usually stay in their cells, and then the search,
    the gather and the grid check are skipped; only the points that left their cells are searched
    again. A kept cell is used only where the point lies at least a margin (1e-9 of the
    coordinates, far above the bin map's rounding of some 1e-13 m) inside its faces: there the
    search finds that very cell, so the numbers are the search's. An instance keeps state: one
    per thread (each FMU instance has its own).
    """

    def __init__(self, table):
        self.table = table
        axes = [np.asarray(a, float) for a in (table.x_m, table.y_m, table.z_m)]
        self._lo = np.array([a[0] for a in axes])
        self._hi = np.array([a[-1] for a in axes])
        self._last = np.array([a.size - 2 for a in axes])
        widths = [np.diff(a) for a in axes]
        self._inv_bin = np.array([1.0 / w.min() for w in widths])
        bins, edges, inv_widths = [], [], []
        self._bin_offset, self._edge_offset, self._bin_last = np.zeros(3, np.intp), np.zeros(3, np.intp), []
        for c, (a, w) in enumerate(zip(axes, widths)):
            n_bins = int(np.floor((a[-1] - a[0]) * self._inv_bin[c])) + 1
            starts = a[0] + np.arange(n_bins) / self._inv_bin[c]
            self._bin_offset[c] = sum(b.size for b in bins)
            self._edge_offset[c] = sum(e.size for e in edges)
            bins.append(np.clip(np.searchsorted(a, starts, side="right") - 1, 0, a.size - 2))
            edges.append(np.append(a, np.inf))  # the sentinel: the last cell's upper neighbour
            inv_widths.append(np.append(1.0 / w, [0.0, 0.0]))
            self._bin_last.append(n_bins - 1)
        self._bins = np.concatenate(bins)
        self._edges = np.concatenate(edges)
        self._inv_widths = np.concatenate(inv_widths)
        self._bin_last = np.array(self._bin_last, float)
        # the per-axis constants as columns: the search runs on the points' transpose (3, k), where
        # each axis' coordinates are contiguous
        self._lo_c, self._hi_c, self._last_c = self._lo[:, None], self._hi[:, None], self._last[:, None]
        self._inv_bin_c, self._bin_last_c = self._inv_bin[:, None], self._bin_last[:, None]
        self._bin_offset_c, self._edge_offset_c = self._bin_offset[:, None], self._edge_offset[:, None]
        # a kept cell serves a point whose fraction t in it is at least tau from 0 and 1: tau is the
        # margin of the class docstring in the narrowest cell's widths
        margin_m = 1e-9 * (1.0 + np.maximum(np.abs(self._lo), np.abs(self._hi)))
        self._tau = float(np.max(margin_m * self._inv_bin))
        nx, ny, nz = table.shape
        # the velocity at the grid's nodes (u, v, w rows) and, for a cell's lower corner node, the
        # offsets of its 8 corners in the table's order (_CORNERS: z fastest, then y, then x)
        self._vel_T = np.ascontiguousarray(np.asarray(table.vel, float).reshape(-1, 3).T)
        self._vel_nodes = np.ascontiguousarray(self._vel_T.T)
        self._strides = np.array([ny * nz, nz, 1])
        self._corner_offsets = np.array([i * ny * nz + j * nz + k for i, j, k in _CORNERS])
        self._kept = None
        # the search's arrays as Python numbers, for a few points on floats (_refresh_few)
        self._floats = tuple(
            a.tolist()
            for a in (
                self._lo,
                self._hi,
                self._inv_bin,
                self._bin_last,
                self._bins,
                self._edges,
                self._inv_widths,
                self._bin_offset,
                self._edge_offset,
                self._last,
                self._strides,
            )
        )

    def cells(self, points_T_m):
        """(cell indices (k, 3), fractions (k, 3) in them) of points (k, 3), m: the table's clamp rule."""
        i, t, _, _ = self._search(np.asarray(points_T_m, float).T)
        return i.T, t.T

    def _search(self, qT):
        """(cell indices, fractions in them, the cells' lower edges and inverse widths), each (3, k), of the
        points' transpose qT."""
        b = np.minimum(np.maximum((qT - self._lo_c) * self._inv_bin_c, 0.0), self._bin_last_c).astype(np.intp)
        i = self._bins[b + self._bin_offset_c]
        i += qT >= self._edges[i + (self._edge_offset_c + 1)]
        np.minimum(i, self._last_c, out=i)
        at = i + self._edge_offset_c
        edge, inv_width = self._edges[at], self._inv_widths[at]
        t = np.minimum(np.maximum((qT - edge) * inv_width, 0.0), 1.0)
        return i, t, edge, inv_width

    def velocity(self, points_T_m):
        """(velocity / V_ref (k, 3), tanker axes; True if every point (k, 3), m, is inside the grid)."""
        v, inside = self.velocity_columns(np.asarray(points_T_m, float).T)
        return np.ascontiguousarray(v.T), inside

    def velocity_columns(self, points_columns_T_m):
        """:meth:`velocity` on the points' transpose (3, k): (velocity / V_ref (3, k), inside)."""
        qT = points_columns_T_m
        kept, inside = self._kept, None
        if kept is not None and kept[0].shape == qT.shape:
            edge, inv_width, corners, _ = kept
            t = np.subtract(qT, edge)
            t *= inv_width
            t_min, t_max = t.min(), t.max()
            if t_min >= self._tau and t_max <= 1.0 - self._tau:
                # every point a margin inside its kept cell: so inside the grid, and t needs no clamp
                inside = True
            elif t_min == t_min and t_max == t_max:  # no NaN (that one goes to the search, which rejects it)
                inside = self._refresh(qT, t, kept)
        if inside is None:
            inside = bool((qT >= self._lo_c).all() and (qT <= self._hi_c).all())
            i, t, edge, inv_width = self._search(qT)
            corners = self._corners(i)
            # (no points: nothing to keep, and the kept path's min/max would have nothing to reduce)
            self._kept = (edge, inv_width, corners, i) if 0 < qT.shape[1] <= _KEEP_POINTS else None
        # the weights of _corner_weights, (s_a s_b) s_c over the corners (a, b, c) of _CORNERS with
        # s = [1 - t, t] per axis: the same products in the same order, on broadcast factors
        s = np.empty((3, 2) + t.shape[1:])
        np.subtract(1.0, t, out=s[:, 0])
        s[:, 1] = t
        xy = s[0][:, None] * s[1]  # (2, 2, k)
        weights = (xy.reshape(4, 1, -1) * s[2]).reshape(8, 1, -1)
        # the corners summed in order, as the table's interpolation does
        return np.add.reduce(weights * corners, axis=0), inside

    def _corners(self, i):
        """The 8 corner velocities (8, 3, k) of the cells i (3, k): corner, component, point."""
        nodes = self._corner_offsets[:, None] + self._strides @ i  # (8, k)
        return np.ascontiguousarray(np.take(self._vel_T, nodes, axis=1).transpose(1, 0, 2))

    def _refresh(self, qT, t, kept):
        """Search anew the points that left the margin of their kept cells, in place in ``t`` and ``kept``;
        whether every point is inside the grid (those that stayed are), or None if so many left that the
        whole search is the cheaper (then ``kept`` is dropped)."""
        edge, inv_width, corners, cell = kept
        left = np.flatnonzero((t < self._tau) | (t > 1.0 - self._tau)).tolist()  # axis * k + point
        if len(left) <= _FEW_AXES:
            inside = self._refresh_few(qT, left, t, kept)
            if inside is not None:
                return inside
        k = qT.shape[1]
        moved = sorted({f % k for f in left})
        if len(moved) > k // 8:
            return None  # most of the cells anew: the whole search costs no more
        q = qT[:, moved]
        cell[:, moved], t[:, moved], edge[:, moved], inv_width[:, moved] = self._search(q)
        corners[:, :, moved] = self._corners(cell[:, moved])
        return bool((q >= self._lo_c).all() and (q <= self._hi_c).all())

    def _refresh_few(self, qT, left, t, kept):
        """:meth:`_refresh` for a few (axis, point) pairs ``left`` (flat indices into (3, k)), on floats:
        :meth:`_search`'s IEEE double operations one by one, so the same numbers, without numpy's cost per
        call, and only on the axes a point left its cell on. None for a fraction of -0.0, whose clamp numpy
        may give either zero (then :meth:`_search` redoes the points)."""
        edge, inv_width, corners, cell = kept
        lo, hi, inv_bin, bin_last, bins, edges, inv_widths, bin_offset, edge_offset, last, strides = self._floats
        k = qT.shape[1]
        inside, moved = True, set()
        for f, q in zip(left, np.take(qT, left).tolist()):
            c, j = divmod(f, k)
            inside = inside and lo[c] <= q <= hi[c]
            i = bins[int(min(max((q - lo[c]) * inv_bin[c], 0.0), bin_last[c])) + bin_offset[c]]
            if q >= edges[i + edge_offset[c] + 1]:
                i += 1
            i = min(i, last[c])
            e, w = edges[i + edge_offset[c]], inv_widths[i + edge_offset[c]]
            fraction = (q - e) * w
            if fraction == 0.0 and math.copysign(1.0, fraction) < 0.0:
                return None
            edge[c, j], inv_width[c, j], t[c, j], cell[c, j] = e, w, min(max(fraction, 0.0), 1.0), i
            moved.add(j)
        if len(moved) > 3:  # one gather for them all
            moved = sorted(moved)
            corners[:, :, moved] = self._corners(cell[:, moved])
            return inside
        for j in moved:
            node = cell.item(0, j) * strides[0] + cell.item(1, j) * strides[1] + cell.item(2, j) * strides[2]
            corners[:, :, j] = self._vel_nodes[self._corner_offsets + node]
        return inside


#: the most points whose cells :class:`VelocityLookup` keeps (a lattice has a few hundred; a
#: batch of many positions is not kept)
_KEEP_POINTS = 4096
#: up to this many (axis, point) pairs that left their kept cells are searched on floats, more with numpy
_FEW_AXES = 12
