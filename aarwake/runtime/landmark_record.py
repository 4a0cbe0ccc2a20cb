"""The wake's landmark record: where the tip vortices, the kink's line vortex and the sheet are. numpy only.

The one implementation of each landmark computation (the FMU embeds this module; the study, the
plots and the generator import it): a line vortex's crossing of a station plane
(:func:`line_vortex_crossings`), the trailing-edge kink (:func:`tip_and_kink_indices`, with the
one :data:`KINK_MIN_SLOPE_CHANGE`), a tip vortex's centre (:func:`vorticity_centroid`).

A table written by ``aarwake regenerate`` carries the record (keys ``landmark_*``,
docs/table_format.md); for an older table (the shipped one) it is computed on load by
:func:`compute_landmarks`, from the table's own segments and grid. The record, at the stations
``x_m`` (the table's own x axis), tanker axes, m:

- ``tip_yz_m`` (n_x, 2, 2): [station, side (0 port, 1 starboard), (y, z)] the tip vortex's
  centre: the centroid of the streamwise vorticity omega_x = dW/dy - dV/dz above half its peak,
  sampled every delta / 3 in a box of half-width 0.1 tanker span around the tip's line vortex;
- ``kink_yz_m`` (n_x, 2, 2): the crossing of the line vortex shed at the trailing-edge kink
  (NaN for a trailing edge without a kink);
- ``sheet_yz_m`` (n_x, n_f, 2): every marched line vortex's crossing of the station's plane,
  in the generator's order (port to starboard at the trailing edge): the sheet.

Between stations every landmark point is linear in x; outside them, the end station's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import AarwakeError
from .layout import line_vortices
from .table import WakeTableError, _cell

__all__ = [
    "Landmarks",
    "LandmarkError",
    "compute_landmarks",
    "landmarks_of",
    "landmark_arrays",
    "read_landmarks",
    "line_vortex_crossings",
    "tip_and_kink_indices",
    "streamwise_vorticity",
    "vorticity_centroid",
    "LANDMARK_KEYS",
    "KINK_MIN_SLOPE_CHANGE",
]

#: the table keys of the record (docs/table_format.md)
LANDMARK_KEYS = ("landmark_x_m", "landmark_tip_yz_m", "landmark_kink_yz_m", "landmark_sheet_yz_m")
#: the smallest change of the trailing edge's dx/dy between neighbouring strip edges that counts as a
#: kink (the VC10's is 0.46; a straight trailing edge shows round-off, 2.4e-15 for the study's control)
KINK_MIN_SLOPE_CHANGE = 1e-6


class LandmarkError(AarwakeError):
    """A table's landmarks cannot be read or computed (its segments do not follow the generator's layout)."""


@dataclass(frozen=True)
class Landmarks:
    """The landmark record (module docstring); arrays in m, tanker axes."""

    x_m: np.ndarray
    tip_yz_m: np.ndarray
    kink_yz_m: np.ndarray
    sheet_yz_m: np.ndarray
    span_m: float

    def __post_init__(self):
        object.__setattr__(self, "_x_list", self.x_m.tolist())
        object.__setattr__(self, "_has_kink", bool(np.all(np.isfinite(self.kink_yz_m))))
        # every landmark point of a station in one row of 4 + n_f complex numbers y + i z (tips, kinks,
        # sheet), so that a step interpolates once and measures its distances with few numpy calls
        packed = np.concatenate((self.tip_yz_m, np.nan_to_num(self.kink_yz_m), self.sheet_yz_m), axis=1)
        object.__setattr__(self, "_packed", np.ascontiguousarray(packed[..., 0] + 1j * packed[..., 1]))

    @property
    def has_kink(self) -> bool:
        return self._has_kink

    def at(self, x_m):
        """(tip (2, 2), kink (2, 2), sheet (n_f, 2)) interpolated linearly at ``x_m`` (clamped to the stations)."""
        p = self.packed_at(x_m)
        p = np.stack((p.real, p.imag), axis=-1)
        return p[:2], (p[2:4] if self._has_kink else np.full((2, 2), np.nan)), p[4:]

    def packed_at(self, x_m):
        """The station row (4 + n_f complex y + i z: tips, kinks, sheet) interpolated at ``x_m``, by the
        table's own one-point cell rule (clamped to the stations)."""
        k, w = _cell(self._x_list, float(x_m))
        return (1.0 - w) * self._packed[k] + w * self._packed[k + 1]


# ---------------------------------------------------------------------------------- the wake's geometry
def line_vortex_crossings(points_T_m, x0):
    """(n_f, 2) y, z where each line vortex (``points_T_m`` (n_rows, n_f, 3), x decreasing along the
    rows) crosses the plane x = ``x0``, linear between its nodes. :class:`LandmarkError` if the plane
    is outside the marched wake."""
    pts = np.asarray(points_T_m, float)
    out = np.empty((pts.shape[1], 2))
    for f in range(pts.shape[1]):
        x = pts[::-1, f, 0]
        if not (x[0] <= x0 <= x[-1]):
            raise LandmarkError(f"the plane x = {x0:.2f} m is outside the marched wake ({x[0]:.1f} to {x[-1]:.1f} m)")
        out[f, 0] = np.interp(x0, x, pts[::-1, f, 1])
        out[f, 1] = np.interp(x0, x, pts[::-1, f, 2])
    return out


def tip_and_kink_indices(te):
    """((port tip, starboard tip), (port kink, starboard kink)): indices of the line vortices shed at
    the tips and at the trailing-edge kink, from their trailing-edge points ``te`` (n_f, 3). The kink is
    the largest change of the trailing edge's dx/dy between neighbouring strip edges on a side, -1 where
    it is below :data:`KINK_MIN_SLOPE_CHANGE` (a straight trailing edge shows only round-off there)."""
    tips, kinks = [], []
    for sign in (-1.0, 1.0):
        side = np.flatnonzero(sign * te[:, 1] > 1e-9)
        side = side[np.argsort(sign * te[side, 1])]  # from the centreline outward
        ys, xs = sign * te[side, 1], te[side, 0]
        dslope = np.abs(np.diff(np.diff(xs) / np.diff(ys)))
        kinks.append(
            int(side[int(np.argmax(dslope)) + 1]) if dslope.size and dslope.max() >= KINK_MIN_SLOPE_CHANGE else -1
        )
        tips.append(int(side[-1]))
    return tuple(tips), tuple(kinks)


def _marched_points(table):
    """(n_steps + 1, n_f, 3) the marched line vortices' nodes, read back by the generator's layout
    (:func:`aarwake.runtime.layout.line_vortices`); a table whose segments do not follow it, or
    that has fewer than three line vortices, has no landmarks."""
    try:
        lines = line_vortices(table)
    except WakeTableError as exc:
        raise LandmarkError(f"{exc}; regenerate the table with 'aarwake regenerate'") from None
    if lines.n < 3:
        raise LandmarkError(
            f"wake table {table.source}: {lines.n} line vortices, fewer than the 3 a tip and a sheet need"
        )
    return lines.points_T_m


#: samples whose vorticity, from the table's interpolated gradient, is below this fraction of
#: that field's peak are not summed from the segments: they cannot reach half the true peak
#: (the grid's trilinear interpolation lowers a core's peak, measured 0.86 of it on the shipped
#: table, and moves its values by far less than this margin elsewhere)
_CANDIDATE_FRACTION = 0.25


def streamwise_vorticity(P, seg, gamma, delta):
    """omega_x = dW/dy - dV/dz (n,) at points P (n, 3) from segments (m, 2, 3) of circulation gamma (m,),
    the kernel of docs/conventions.md differentiated analytically (aarwake/kernel.py's formulas in numpy;
    :func:`aarwake.tanker.landmarks.kernel_vorticity` is the same sum through the compiled kernel)."""
    out = np.zeros(P.shape[0])
    d2 = delta * delta
    step = max(1, 65536 // max(1, P.shape[0]))
    for lo in range(0, seg.shape[0], step):
        a, b, g = seg[lo : lo + step, 0], seg[lo : lo + step, 1], gamma[lo : lo + step]
        r0 = np.broadcast_to((b - a)[None], (P.shape[0],) + a.shape)
        r1 = P[:, None, :] - a[None]
        r2 = P[:, None, :] - b[None]
        c = np.cross(r1, r2)
        n1 = np.sqrt(np.einsum("nmk,nmk->nm", r1, r1)) + 1e-300
        n2 = np.sqrt(np.einsum("nmk,nmk->nm", r2, r2)) + 1e-300
        t1, t2 = r1 / n1[..., None], r2 / n2[..., None]
        s = np.einsum("nmk,nmk->nm", r0, t1 - t2)
        D = np.einsum("nmk,nmk->nm", c, c) + d2 * np.einsum("nmk,nmk->nm", r0, r0)
        ds = (r0 - np.einsum("nmk,nmk->nm", r0, t1)[..., None] * t1) / n1[..., None] - (
            r0 - np.einsum("nmk,nmk->nm", r0, t2)[..., None] * t2
        ) / n2[..., None]
        dD = 2.0 * np.cross(c, r0)
        # G[i, j] = K (dc_j/dp_i s / D + c_j ds_i / D - c_j s dD_i / D^2), dc_j/dp_i = (r0 x e_i)_j:
        # dW/dy = G[1, 2] with (r0 x e_y)_z = r0_x; dV/dz = G[2, 1] with (r0 x e_z)_y = -r0_x
        g12 = (r0[..., 0] * s + c[..., 2] * ds[..., 1]) / D - c[..., 2] * s * dD[..., 1] / D**2
        g21 = (-r0[..., 0] * s + c[..., 1] * ds[..., 2]) / D - c[..., 1] * s * dD[..., 2] / D**2
        out += (g12 - g21) @ (g / (4.0 * math.pi))
    return out


def vorticity_centroid(table, x0, yz, box_m, h_m, delta, vorticity=streamwise_vorticity):
    """Centroid (y, z) of omega_x above half its peak, sampled every ``h_m`` in a box of half-width ``box_m``
    around ``yz`` in the plane x = ``x0``: a tip vortex's centre. At the samples that can be in the core
    (the table's interpolated vorticity at least :data:`_CANDIDATE_FRACTION` of its peak) the vorticity
    is summed over every segment by ``vorticity(P, segments, gamma, delta)``."""
    gy = np.arange(yz[0] - box_m, yz[0] + box_m + 0.5 * h_m, h_m)
    gz = np.arange(yz[1] - box_m, yz[1] + box_m + 0.5 * h_m, h_m)
    Y, Z = np.meshgrid(gy, gz, indexing="ij")
    P = np.stack((np.full(Y.size, x0), Y.ravel(), Z.ravel()), axis=1)
    _, G, _ = table.interpolate(P)
    rough = G[:, 1, 2] - G[:, 2, 1]
    rough = rough * np.sign(rough[np.argmax(np.abs(rough))])
    cand = np.flatnonzero(rough >= _CANDIDATE_FRACTION * rough.max())
    omega = vorticity(
        P[cand], np.asarray(table.segments_m, float), np.asarray(table.gamma_m, float) * table.V_ref_mps, delta
    )
    omega = omega * np.sign(omega[np.argmax(np.abs(omega))])
    core = omega >= 0.5 * omega.max()
    Pc, w = P[cand][core], omega[core]
    return float(np.average(Pc[:, 1], weights=w)), float(np.average(Pc[:, 2], weights=w))


def smoothing_length_m(table):
    """The wake's smoothing length delta (m), meta 'delta_m'; :class:`LandmarkError` if meta lacks it."""
    try:
        return float(table.meta["delta_m"])
    except (KeyError, TypeError, ValueError):
        raise LandmarkError(f"wake table {table.source}: meta lacks the smoothing length 'delta_m'") from None


# ---------------------------------------------------------------------------------- the record
def compute_landmarks(table, vorticity=None) -> Landmarks:
    """The landmark record of ``table`` (a :class:`~aarwake.runtime.table.WakeTable`), from its segments and grid.

    ``vorticity(P, segments, gamma, delta)`` sums omega_x over the segments (default
    :func:`streamwise_vorticity`, numpy: some 0.3 s a station on two cores; the generator
    and the FMU's build pass the compiled kernel's). A wake whose trailing edge and line-vortex
    strengths are mirror-symmetric (the generator's, at zero sideslip) gets the port tip centre
    as the starboard one mirrored; any other, its own. :class:`LandmarkError` if the segments do
    not follow the generator's layout or the marched wake does not cover the grid's x range.
    """
    vorticity = streamwise_vorticity if vorticity is None else vorticity
    pts = _marched_points(table)
    te = pts[0]
    (tip_p, tip_s), (kink_p, kink_s) = tip_and_kink_indices(te)
    gamma_f = np.asarray(table.gamma_m, float)[-te.shape[0] :]
    symmetric = np.allclose(te[::-1] * [1.0, -1.0, 1.0], te, atol=1e-9, rtol=0.0) and np.allclose(
        gamma_f[::-1], -gamma_f, rtol=1e-12, atol=1e-15
    )
    b = table.span_m
    delta = smoothing_length_m(table)
    xs = np.asarray(table.x_m, float)
    tip = np.empty((xs.size, 2, 2))
    kink = np.full((xs.size, 2, 2), np.nan)
    sheet = np.empty((xs.size, pts.shape[1], 2))
    for k, x0 in enumerate(xs):
        cross = line_vortex_crossings(pts, x0)
        sheet[k] = cross
        tip[k, 1] = vorticity_centroid(table, x0, cross[tip_s], 0.1 * b, delta / 3.0, delta, vorticity)
        tip[k, 0] = (
            (-tip[k, 1, 0], tip[k, 1, 1])
            if symmetric
            else vorticity_centroid(table, x0, cross[tip_p], 0.1 * b, delta / 3.0, delta, vorticity)
        )
        if kink_p >= 0 and kink_s >= 0:
            kink[k] = cross[[kink_p, kink_s]]
    return Landmarks(xs, tip, kink, sheet, b)


def landmark_arrays(lm: Landmarks) -> dict:
    """The record as the table's extra keys (:data:`LANDMARK_KEYS`)."""
    return dict(zip(LANDMARK_KEYS, (lm.x_m, lm.tip_yz_m, lm.kink_yz_m, lm.sheet_yz_m)))


def landmarks_of(table, vorticity=None) -> Landmarks:
    """The table's stored record (keys ``landmark_*``) if it has one, else :func:`compute_landmarks` (with ``vorticity``)."""
    extra = getattr(table, "extra", {}) or {}
    if not all(k in extra for k in LANDMARK_KEYS):
        return compute_landmarks(table, vorticity)
    return _from_arrays(extra, table.source, table.span_m)


def _from_arrays(arrays, source, span_m) -> Landmarks:
    x, tip, kink, sheet = (np.asarray(arrays[k], float) for k in LANDMARK_KEYS)
    n = x.shape[0] if x.ndim == 1 else -1
    if (
        n < 2
        or not np.all(np.diff(x) > 0)
        or tip.shape != (n, 2, 2)
        or kink.shape != (n, 2, 2)
        or sheet.ndim != 3
        or sheet.shape[0] != n
        or sheet.shape[1] < 3
        or sheet.shape[2] != 2
        or not (np.all(np.isfinite(tip)) and np.all(np.isfinite(sheet)))
    ):
        raise LandmarkError(
            f"{source}: the landmark keys {', '.join(LANDMARK_KEYS)} break docs/table_format.md's "
            "shapes; remove them (they are then computed on load) or regenerate the table"
        )
    return Landmarks(x, tip, kink, sheet, float(span_m))


def read_landmarks(path, table) -> Landmarks:
    """The landmark record stored in the .npz ``path`` (keys :data:`LANDMARK_KEYS`) for ``table``."""
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in LANDMARK_KEYS}
    except Exception as exc:  # zipfile, format and missing keys alike
        raise LandmarkError(f"landmark file {path}: not readable ({type(exc).__name__}: {exc})") from None
    return _from_arrays(arrays, f"landmark file {path}", table.span_m)
