"""Wake landmarks: where the tip vortices, the kink's line vortex and the sheet are, and the CG's distances to them.

numpy only: the FMU embeds this module. A table written by ``aarwake regenerate`` carries the
record (keys ``landmark_*``, docs/table_format.md); for an older table (the shipped one) it is
computed on load by :func:`compute_landmarks`, from the table's own segments and grid, with
the same code the generator uses, so both give the same numbers.

The record, at the stations ``x_m`` (the table's own x axis), tanker axes, m:

- ``tip_yz_m`` (n_x, 2, 2): [station, side (0 port, 1 starboard), (y, z)] the tip vortex's
  centre: the centroid of the streamwise vorticity omega_x = dW/dy - dV/dz above half its peak
  (the study's rule, :func:`aarwake.receiver.study.wake_features`), here of the table's
  interpolated gradient sampled every delta / 3 in a box of half-width 0.1 tanker span around
  the tip's line vortex;
- ``kink_yz_m`` (n_x, 2, 2): the crossing of the line vortex shed at the trailing-edge kink
  (NaN for a trailing edge without a kink);
- ``sheet_yz_m`` (n_x, n_f, 2): every marched line vortex's crossing of the station's plane,
  in the generator's order (port to starboard at the trailing edge): the sheet.

Between stations every landmark point is linear in x; outside them, the end station's.
:func:`distances_point` is the distance rule (docs/table_format.md, "Landmarks", states it
exactly for the native FMU); :func:`trusted_point` the region rule of docs/accuracy.md.
"""

from __future__ import annotations

import math
from math import fsum as _fsum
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
    "streamwise_vorticity",
    "distances_point",
    "distances",
    "untrusted_reason",
    "untrusted_cause",
    "untrusted_text",
    "trusted_point",
    "region_sizes_spans",
    "LANDMARK_KEYS",
    "NO_KINK_DISTANCE_M",
]

#: the table keys of the record (docs/table_format.md)
LANDMARK_KEYS = ("landmark_x_m", "landmark_tip_yz_m", "landmark_kink_yz_m", "landmark_sheet_yz_m")
#: distance_kink_m of a table whose trailing edge has no kink (outputs stay finite)
NO_KINK_DISTANCE_M = 1.0e9
#: the smallest change of the trailing edge's dx/dy that counts as a kink (the study's value)
_KINK_MIN_SLOPE_CHANGE = 1e-6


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
        # Python lists for the one-point path, as the table's own fast path does
        object.__setattr__(self, "_x_list", self.x_m.tolist())
        object.__setattr__(self, "_has_kink", bool(np.all(np.isfinite(self.kink_yz_m))))
        # every landmark point of a station in one row of 4 + n_f complex numbers y + i z, so that a
        # step interpolates once and measures its distances with few numpy calls
        packed = np.concatenate((self.tip_yz_m, np.nan_to_num(self.kink_yz_m), self.sheet_yz_m), axis=1)
        object.__setattr__(self, "_packed", np.ascontiguousarray(packed[..., 0] + 1j * packed[..., 1]))
        # the one-point path's per-cell data (:func:`_cell`), built when the CG first enters a cell, and
        # what its last search found (where the next step's starts)
        object.__setattr__(self, "_cells", {})
        object.__setattr__(self, "_last", _StepMemory())

    @property
    def has_kink(self) -> bool:
        return self._has_kink

    def at(self, x_m):
        """(tip (2, 2), kink (2, 2), sheet (n_f, 2)) interpolated linearly at ``x_m`` (clamped to the stations)."""
        p = self._at_packed(x_m)
        p = np.stack((p.real, p.imag), axis=-1)
        return p[:2], (p[2:4] if self._has_kink else np.full((2, 2), np.nan)), p[4:]

    def _at_packed(self, x_m):
        k, w = _station(self._x_list, float(x_m))
        return (1.0 - w) * self._packed[k] + w * self._packed[k + 1]


#: (k, w): x lies between stations k and k + 1 at fraction w, clamped to [0, 1] outside: the table's
#: own one-point cell rule, the same arithmetic the grid interpolation uses
_station = _cell


# ---------------------------------------------------------------------------------- computing the record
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


def _crossings(pts, x0):
    """(n_f, 2) where each line vortex (x decreasing along the rows) crosses x = x0 (the study's rule)."""
    out = np.empty((pts.shape[1], 2))
    for f in range(pts.shape[1]):
        x = pts[::-1, f, 0]
        if not (x[0] <= x0 <= x[-1]):
            raise LandmarkError(f"the plane x = {x0:.2f} m is outside the marched wake ({x[0]:.1f} to {x[-1]:.1f} m)")
        out[f, 0] = np.interp(x0, x, pts[::-1, f, 1])
        out[f, 1] = np.interp(x0, x, pts[::-1, f, 2])
    return out


def _tip_and_kink(te):
    """Indices (port, starboard) of the tip's line vortices and of the kink's (-1 without a kink)."""
    tips, kinks = [], []
    for sign in (-1.0, 1.0):
        side = np.flatnonzero(sign * te[:, 1] > 1e-9)
        side = side[np.argsort(sign * te[side, 1])]  # from the centreline outward
        ys, xs = sign * te[side, 1], te[side, 0]
        dslope = np.abs(np.diff(np.diff(xs) / np.diff(ys)))
        kinks.append(
            int(side[int(np.argmax(dslope)) + 1]) if dslope.size and dslope.max() >= _KINK_MIN_SLOPE_CHANGE else -1
        )
        tips.append(int(side[-1]))
    return tips, kinks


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


def _vorticity_centroid(table, x0, yz, box_m, h_m, delta, vorticity):
    """Centroid (y, z) of omega_x above half its peak, sampled every ``h_m`` in a box of half-width ``box_m``
    around ``yz`` in the plane x = x0: the study's rule (:func:`aarwake.receiver.study.wake_features`), its
    samples, and at the samples that can be in the core the vorticity summed over every segment."""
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
    (tip_p, tip_s), (kink_p, kink_s) = _tip_and_kink(te)
    gamma_f = np.asarray(table.gamma_m, float)[-te.shape[0] :]
    symmetric = np.allclose(te[::-1] * [1.0, -1.0, 1.0], te, atol=1e-9, rtol=0.0) and np.allclose(
        gamma_f[::-1], -gamma_f, rtol=1e-12, atol=1e-15
    )
    b = table.span_m
    try:
        delta = float(table.meta["delta_m"])
    except (KeyError, TypeError, ValueError):
        raise LandmarkError(f"wake table {table.source}: meta lacks the smoothing length 'delta_m'") from None
    xs = np.asarray(table.x_m, float)
    tip = np.empty((xs.size, 2, 2))
    kink = np.full((xs.size, 2, 2), np.nan)
    sheet = np.empty((xs.size, pts.shape[1], 2))
    for k, x0 in enumerate(xs):
        cross = _crossings(pts, x0)
        sheet[k] = cross
        tip[k, 1] = _vorticity_centroid(table, x0, cross[tip_s], 0.1 * b, delta / 3.0, delta, vorticity)
        tip[k, 0] = (
            (-tip[k, 1, 0], tip[k, 1, 1])
            if symmetric
            else _vorticity_centroid(table, x0, cross[tip_p], 0.1 * b, delta / 3.0, delta, vorticity)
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


# ---------------------------------------------------------------------------------- the distance rule
def _segment_distances(point, line):
    """Distances (array) of the complex ``point`` (y + i z) to each segment of the polyline through the
    complex array ``line``, with the projection parameter clamped to [0, 1]."""
    a = line[:-1]
    ab = line[1:] - a
    ap = point - a
    t = (ap * ab.conjugate()).real / np.maximum((ab * ab.conjugate()).real, 1e-300)
    np.minimum(np.maximum(t, 0.0, out=t), 1.0, out=t)  # (np.clip costs twice as much on 60 numbers)
    return np.abs(ap - t * ab)


def _polyline_distance(point, line, skip=-1):
    """Distance of the complex ``point`` (y + i z) to the polyline through the complex array ``line``,
    leaving out segment ``skip``: :func:`_segment_distances`' least."""
    d = _segment_distances(point, line)
    if skip >= 0:
        d[skip] = np.inf
    return float(d.min())


def _sheet_height(py, pz, half):
    """z_sheet(|y|) - z on ``half`` (an iterable of complex y + i z, centre outward), over its part where
    |y| keeps increasing, held constant beyond its ends."""
    half = iter(half)
    v = next(half)
    ay, az = abs(v.real), v.imag
    if py <= ay:
        return az - pz
    for v in half:
        by, bz = abs(v.real), v.imag
        if by <= ay:  # the sheet turns inward: it rolls into the tip; the height stops here
            break
        if py <= by:
            return az + (bz - az) * (py - ay) / (by - ay) - pz
        ay, az = by, bz
    return az - pz


def _fma_exact(a, b, c):
    """a * b + c rounded once, from exact integers (float denominators are powers of two, so their least
    common multiple is the larger) and one correctly rounded division."""
    na, da = a.as_integer_ratio()
    nb, db = b.as_integer_ratio()
    nc, dc = c.as_integer_ratio()
    d = da * db
    if d >= dc:
        return (na * nb + nc * (d // dc)) / d
    return (na * nb * (dc // d) + nc) / dc


def _fma(a, b, c):
    """a * b + c rounded once (a fused multiply-add): a * b split exactly into two floats (Dekker's
    product, exact while neither factor is near over- or underflow) and the three summed with one
    rounding (math.fsum); outside that range :func:`_fma_exact`."""
    if a and b and not (1e-140 < abs(a) < 1e140 and 1e-140 < abs(b) < 1e140):
        return _fma_exact(a, b, c)
    p = a * b
    s = 134217729.0 * a
    ah = s - (s - a)
    al = a - ah
    s = 134217729.0 * b
    bh = s - (s - b)
    bl = b - bh
    return _fsum((p, ((ah * bh - p) + ah * bl + al * bh) + al * bl, c))


def _segment_distance(qy, qz, ay, az, by, bz):
    """:func:`_polyline_distance`'s distance of (qy, qz) to one segment (ay, az)-(by, bz), on floats with the
    roundings numpy's loops make on x86-64 with FMA: the complex product's real part
    fma(a_re, b_re, -(a_im b_im)), and the complex absolute value sqrt(fma(r, r, 1)) max(|re|, |im|),
    r = min / max. :data:`_FLOATS_MATCH_NUMPY` checks this against numpy when the module loads."""
    abr, abi = by - ay, bz - az
    apr, api = qy - ay, qz - az
    # t clamped to 0 or 1 where the rounded products already decide it (their error is a few units in
    # the last place of the products' magnitude), else from the fused products
    p, q = apr * abr, api * abi
    num, den, err = p + q, abr * abr + abi * abi, 1e-12 * (abs(p) + abs(q))
    if num < -err:
        re, im = abs(apr), abs(api)
    elif den > 1e-290 and num - err > den * (1.0 + 1e-12):
        re, im = abs(apr - abr), abs(api - abi)
    else:
        t = _fma(apr, abr, q) / max(_fma(abr, abr, abi * abi), 1e-300)
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
        re, im = abs(apr - t * abr), abs(api - t * abi)
    larger, smaller = (re, im) if re >= im else (im, re)
    if larger == 0.0:
        return 0.0
    r = smaller / larger
    return math.sqrt(_fma(r, r, 1.0)) * larger


def _segment_distance_rounded(qy, qz, ay, az, by, bz):
    """:func:`_segment_distance` with every operation rounded (no fused multiply-add, math.hypot): within
    a few units in the last place of it, the search's cheap estimate."""
    abr, abi = by - ay, bz - az
    apr, api = qy - ay, qz - az
    t = (apr * abr + api * abi) / max(abr * abr + abi * abi, 1e-300)
    t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
    return math.hypot(apr - t * abr, api - t * abi)


def _floats_match_numpy():
    """True if :func:`_segment_distance` gives numpy's :func:`_polyline_distance` bit for bit here (fixed
    pseudo-random segments and points, some on and beside the segments); else the one-point path uses numpy."""
    rng = np.random.default_rng(12)
    line = rng.normal(size=25) * 20.0 + 1j * rng.normal(size=25) * 5.0
    points = np.concatenate(
        (
            rng.normal(size=60) * 20.0 + 1j * rng.normal(size=60) * 5.0,
            line[:-1] + 0.37 * (line[1:] - line[:-1]),
            line[:-1],
        )
    )
    ends = list(zip(line[:-1].tolist(), line[1:].tolist()))
    try:
        for q in points.tolist():
            if [
                _segment_distance(q.real, q.imag, a.real, a.imag, b.real, b.imag) for a, b in ends
            ] != _segment_distances(q, line).tolist():
                return False
    except Exception:  # noqa: BLE001 - any surprise means: use numpy
        return False
    return True


#: the segments of the sheet in one block of the search (:func:`_cell`)
_BLOCK = 8
#: the search's margin, relative and in m, above the rounding of its bounds (a segment is measured
#: whenever its box is nearer than the nearest distance found so far plus this)
_MARGIN_REL, _MARGIN_M = 1e-9, 1e-9


def _cell(lm: Landmarks, k):
    """The one-point path's data of the cell between stations k and k + 1: both stations' landmark points
    as float lists (y0, z0, y1, z1; tips, kinks, then the sheet), the box (y_lo, y_hi, z_lo, z_hi) of each
    sheet segment's four end points at the two stations (which holds the segment anywhere between them,
    each interpolated point lying on the segment between its stations), and blocks of :data:`_BLOCK`
    segments with their boxes (the segments' boxes' union) and index ranges."""
    c = lm._cells.get(k)
    if c is not None:
        return c
    p0, p1 = lm._packed[k], lm._packed[k + 1]
    y0, z0, y1, z1 = p0.real.tolist(), p0.imag.tolist(), p1.real.tolist(), p1.imag.tolist()
    ys = np.stack((p0.real[4:-1], p0.real[5:], p1.real[4:-1], p1.real[5:]))
    zs = np.stack((p0.imag[4:-1], p0.imag[5:], p1.imag[4:-1], p1.imag[5:]))
    boxes = list(zip(ys.min(0).tolist(), ys.max(0).tolist(), zs.min(0).tolist(), zs.max(0).tolist()))
    blocks = []
    for lo in range(0, len(boxes), _BLOCK):
        part = boxes[lo : lo + _BLOCK]
        blocks.append(
            (
                min(b[0] for b in part),
                max(b[1] for b in part),
                min(b[2] for b in part),
                max(b[3] for b in part),
                lo,
                lo + len(part),
            )
        )
    n = len(y0) - 4
    halves = {}
    for side, idx in ((1.0, range(4 + n // 2, 4 + n)), (-1.0, range(3 + n - n // 2, 3, -1))):
        idx = list(idx)
        halves[side] = (idx, _increasing_prefix([y0[i] for i in idx], [y1[i] for i in idx], side))
    c = (y0, z0, y1, z1, boxes, blocks, halves)
    lm._cells[k] = c
    return c


def _increasing_prefix(ya, yb, side):
    """How many points from the centre outward of a half of the sheet (y at the two stations ``ya``, ``yb``)
    have |y| strictly increasing at every x between the stations, as the points are interpolated on floats:
    every point after the first on the ``side`` (+1 starboard, -1 port) at both stations and each step
    outward larger at both by far more than the interpolation's rounding (then its |y| is a positive
    weighted mean of two positive steps)."""
    tol = 1e-9 * (1.0 + max(abs(v) for v in ya + yb))
    pa, pb = abs(ya[0]), abs(yb[0])
    first = max(pa, pb)  # |y| of the first point may change sign between the stations
    m = 1
    for a, b in zip(ya[1:], yb[1:]):
        a, b = side * a, side * b
        if m == 1 and min(a, b) - first <= tol or m > 1 and min(a - pa, b - pb) <= tol:
            break
        m += 1
        pa, pb = a, b
    return m


class _StepMemory:
    """What :func:`distances_point`'s last search found: its cell k, the CG (y, z) it searched at, the
    segments it estimated, a distance every other segment's box kept from that CG (gap_m), the nearest
    segment, and per half of the sheet (starboard, port) the first point the height's bisection found
    (any answer is checked before it is used: a stale one costs a search, never a number)."""

    __slots__ = ("k", "y", "z", "candidates", "gap_m", "best", "first")

    def __init__(self):
        self.k, self.y, self.z, self.candidates, self.gap_m, self.best, self.first = -1, 0.0, 0.0, [], 0.0, 0, [-1, -1]


def distances_point(lm: Landmarks, x_m, y_m, z_m):
    """(distance_tip_m, distance_kink_m, distance_sheet_m, height_above_sheet_m) of one CG position, m.

    distance_tip_m: to the nearer tip-vortex centre; distance_kink_m: to the nearer of the two
    kink line vortices (:data:`NO_KINK_DISTANCE_M` without a kink); distance_sheet_m: to the
    nearer half of the sheet, the polyline of the crossings from the centre line vortex outward
    (the study's rule); height_above_sheet_m: z_sheet(y) - z, positive above the sheet (z down),
    on the CG's side. All in the plane x = x_m, the landmarks interpolated there.

    On floats (a step's path; :func:`_distances_point_numpy` gives the same numbers, which the
    tests check): the CG's x cell's points are kept (:func:`_cell`), only the tips, the kinks and
    the sheet points the height walks over are interpolated, and the sheet distance measures
    only the segments whose box is nearer than the nearest distance found, starting from the
    last step's nearest segment.
    """
    x, y, z = float(x_m), float(y_m), float(z_m)
    if not (_FLOATS_MATCH_NUMPY and math.isfinite(x + y + z)):
        return _distances_point_numpy(lm, x_m, y_m, z_m)
    k, w = _station(lm._x_list, x)
    y0, z0, y1, z1, boxes, blocks, halves = lm._cells.get(k) or _cell(lm, k)
    u = 1.0 - w
    q = complex(y, z)
    d_tip = min(
        abs(q - complex(u * y0[0] + w * y1[0], u * z0[0] + w * z1[0])),
        abs(q - complex(u * y0[1] + w * y1[1], u * z0[1] + w * z1[1])),
    )
    d_kink = (
        min(
            abs(q - complex(u * y0[2] + w * y1[2], u * z0[2] + w * z1[2])),
            abs(q - complex(u * y0[3] + w * y1[3], u * z0[3] + w * z1[3])),
        )
        if lm.has_kink
        else NO_KINK_DISTANCE_M
    )
    n = len(y0) - 4
    skip = n // 2 - 1 if n % 2 == 0 else -1
    # the sheet: the segments the last search in this cell estimated, if every other segment's box was
    # then so far that the CG's move since cannot have brought one within reach; else a search: each
    # segment whose box is nearer than the least estimate so far (plus a margin far above the
    # estimate's rounding) estimated, from the last nearest. Then the segments whose estimate is
    # within the margin of the least measured exactly, their least kept.
    last = lm._last
    estimates = []
    least = math.inf
    if last.k == k:
        for s in last.candidates:
            i = 4 + s
            e = _segment_distance_rounded(
                y,
                z,
                u * y0[i] + w * y1[i],
                u * z0[i] + w * z1[i],
                u * y0[i + 1] + w * y1[i + 1],
                u * z0[i + 1] + w * z1[i + 1],
            )
            estimates.append((e, s))
            if e < least:
                least = e
        bound = least * (1.0 + _MARGIN_REL) + _MARGIN_M
        if not last.gap_m - abs(complex(y - last.y, z - last.z)) > bound * (1.0 + _MARGIN_REL) + _MARGIN_M:
            estimates = None
    else:
        estimates = None
    if estimates is None:
        best = last.best if 0 <= last.best < n - 1 and last.best != skip else (1 if skip == 0 else 0)
        i = 4 + best
        least = _segment_distance_rounded(
            y,
            z,
            u * y0[i] + w * y1[i],
            u * z0[i] + w * z1[i],
            u * y0[i + 1] + w * y1[i + 1],
            u * z0[i + 1] + w * z1[i + 1],
        )
        y_lo, y_hi, z_lo, z_hi = boxes[best]
        dy = y_lo - y if y < y_lo else (y - y_hi if y > y_hi else 0.0)
        dz = z_lo - z if z < z_lo else (z - z_hi if z > z_hi else 0.0)
        box2 = {best: dy * dy + dz * dz}  # the squared box distance of each segment estimated
        estimates = [(least, best)]
        bound = least * (1.0 + _MARGIN_REL) + _MARGIN_M
        bound2 = bound * bound
        gap2 = math.inf  # the least squared box distance of the segments not estimated
        for y_lo, y_hi, z_lo, z_hi, lo, hi in blocks:
            dy = y_lo - y if y < y_lo else (y - y_hi if y > y_hi else 0.0)
            dz = z_lo - z if z < z_lo else (z - z_hi if z > z_hi else 0.0)
            d2 = dy * dy + dz * dz
            if d2 >= bound2:
                if d2 < gap2:
                    gap2 = d2
                continue
            for s in range(lo, hi):
                if s == best or s == skip:
                    continue
                y_lo, y_hi, z_lo, z_hi = boxes[s]
                dy = y_lo - y if y < y_lo else (y - y_hi if y > y_hi else 0.0)
                dz = z_lo - z if z < z_lo else (z - z_hi if z > z_hi else 0.0)
                d2 = dy * dy + dz * dz
                if d2 >= bound2:
                    if d2 < gap2:
                        gap2 = d2
                    continue
                i = 4 + s
                e = _segment_distance_rounded(
                    y,
                    z,
                    u * y0[i] + w * y1[i],
                    u * z0[i] + w * z1[i],
                    u * y0[i + 1] + w * y1[i + 1],
                    u * z0[i + 1] + w * z1[i + 1],
                )
                estimates.append((e, s))
                box2[s] = d2
                if e < least:
                    least = e
                    bound = least * (1.0 + _MARGIN_REL) + _MARGIN_M
                    bound2 = bound * bound
        # the next steps estimate only the segments whose box is within the final bound; the others
        # estimated on the way (before the bound had tightened) join the gap
        last.k, last.y, last.z = k, y, z
        last.candidates = []
        for s, d2 in box2.items():
            if d2 < bound2:
                last.candidates.append(s)
            elif d2 < gap2:
                gap2 = d2
        last.gap_m = math.sqrt(gap2) * (1.0 - _MARGIN_REL) - _MARGIN_M
    d_sheet = math.inf
    for e, s in estimates:
        if e <= bound:
            i = 4 + s
            d = _segment_distance(
                y,
                z,
                u * y0[i] + w * y1[i],
                u * z0[i] + w * z1[i],
                u * y0[i + 1] + w * y1[i + 1],
                u * z0[i + 1] + w * z1[i + 1],
            )
            if d < d_sheet:
                d_sheet, last.best = d, s
    # the half on the CG's side, from the centre outward: over its prefix where |y| surely increases, the
    # first point with |y| >= the CG's found by bisection, and the walk started at the point before it
    # (where the whole walk would be by then), so that only the points it reads are interpolated
    side = 0 if y_m >= 0.0 else 1
    idx, m = halves[1.0 - 2.0 * side]
    py = abs(y_m)
    lo = last.first[side]  # the last step's answer, if it still is one
    if not (
        0 <= lo <= m
        and (lo == m or py <= abs(u * y0[idx[lo]] + w * y1[idx[lo]]))
        and (lo == 0 or py > abs(u * y0[idx[lo - 1]] + w * y1[idx[lo - 1]]))
    ):
        lo, hi = 0, m
        while lo < hi:
            mid = (lo + hi) // 2
            i = idx[mid]
            if py <= abs(u * y0[i] + w * y1[i]):
                hi = mid
            else:
                lo = mid + 1
        last.first[side] = lo
    start = max(lo - 1, 0) if lo < m else m - 1
    height = _sheet_height(py, z_m, (complex(u * y0[i] + w * y1[i], u * z0[i] + w * z1[i]) for i in idx[start:]))
    return d_tip, d_kink, d_sheet, height


def _distances_point_numpy(lm: Landmarks, x_m, y_m, z_m):
    """:func:`distances_point` in numpy on the whole record (where the float path cannot promise numpy's
    numbers: a machine whose numpy rounds otherwise, or a non-finite position)."""
    p = lm._at_packed(x_m)
    q = complex(y_m, z_m)
    t0, t1, k0, k1 = p[:4].tolist()
    d_tip = min(abs(q - t0), abs(q - t1))
    d_kink = min(abs(q - k0), abs(q - k1)) if lm.has_kink else NO_KINK_DISTANCE_M
    sheet = p[4:]
    n = sheet.shape[0]
    # the two halves, each from the centre outward, are the whole polyline in order (port tip to
    # starboard tip); for an even n_f the segment between the two centre line vortices belongs to neither
    d_sheet = _polyline_distance(q, sheet, n // 2 - 1 if n % 2 == 0 else -1)
    half = sheet[n // 2 :] if y_m >= 0.0 else sheet[n - n // 2 - 1 :: -1]
    height = _sheet_height(abs(y_m), z_m, half.tolist())
    return d_tip, d_kink, d_sheet, height


#: :func:`_segment_distance` gives numpy's numbers on this machine (checked once, at import)
_FLOATS_MATCH_NUMPY = _floats_match_numpy()


def distances(lm: Landmarks, positions_T_m):
    """:func:`distances_point` over positions (..., 3): a dict of arrays tip, kink, sheet, height."""
    p = np.asarray(positions_T_m, float).reshape(-1, 3)
    out = np.array([distances_point(lm, *q) for q in p.tolist()]).reshape(-1, 4)
    lead = np.shape(positions_T_m)[:-1]
    return {k: out[:, i].reshape(lead) for i, k in enumerate(("tip", "kink", "sheet", "height"))}


# ---------------------------------------------------------------------------------- the region rule
def region_sizes_spans(rule, x_spans):
    """(tip radius, kink radius, sheet half-thickness) in receiver spans at ``x_spans`` tanker spans behind
    the apex, linear between the measured planes of ``rule`` (:mod:`.trust_regions`); None outside them."""
    xs = rule["x_spans"]
    if not (xs[0] <= x_spans <= xs[-1]):
        return None
    tip, kink, sheet = rule["tip_radius_spans"], rule["kink_radius_spans"], rule["sheet_half_thickness_spans"]
    if len(xs) == 1:
        return tip[0], kink[0], sheet[0]
    k, w = _station(xs, x_spans)
    u = 1.0 - w
    return u * tip[k] + w * tip[k + 1], u * kink[k] + w * kink[k + 1], u * sheet[k] + w * sheet[k + 1]


_LANDMARK_NAMES = ("a tip-vortex centre", "the kink's line vortex", "the vortex sheet")


def untrusted_cause(rule, lm: Landmarks, x_m, dist, b_receiver_m, in_table=True):
    """None where the region rule (docs/accuracy.md) trusts the single point, else why not as a tuple
    (:func:`untrusted_reason` is its phrase; a step needs only whether it is None, the phrase when it logs).

    Not trusted: outside the table's grid, outside the measured x range, for a span ratio
    b_receiver / b_tanker above the measured limit, or with the CG within the tip radius of a
    tip-vortex centre, the kink radius of the kink's vortex or the sheet half-thickness of the
    sheet (``dist``: :func:`distances_point`'s tuple; the sizes in receiver spans, linear in x
    between the measured planes of ``rule``). The comparisons are strict, as the study's classify.
    """
    if not in_table:
        return ("grid",)
    ratio = b_receiver_m / lm.span_m
    if not ratio <= rule["span_ratio_limit"]:
        return ("ratio", ratio)
    x_spans = -x_m / lm.span_m
    sizes = region_sizes_spans(rule, x_spans)
    if sizes is None:
        return ("x", x_spans)
    for j in range(3):
        if dist[j] < sizes[j] * b_receiver_m:
            return ("near", j, dist[j], sizes[j], b_receiver_m)
    return None


def untrusted_text(rule, cause):
    """The phrase of an :func:`untrusted_cause` (not None)."""
    kind = cause[0]
    if kind == "grid":
        return "off the table's grid"
    if kind == "ratio":
        return (
            f"span ratio b_receiver / b_tanker {cause[1]:.3g} above the measured limit {rule['span_ratio_limit']:.3g}"
        )
    if kind == "x":
        return (
            f"{cause[1]:.3g} tanker spans behind, outside the measured {rule['x_spans'][0]:g} to "
            f"{rule['x_spans'][-1]:g} spans"
        )
    _, j, d, size, b_receiver_m = cause
    return f"{d:.3g} m from {_LANDMARK_NAMES[j]}, within {size:.3g} b_receiver = {size * b_receiver_m:.3g} m"


def untrusted_reason(rule, lm: Landmarks, x_m, dist, b_receiver_m, in_table=True):
    """None where the region rule (docs/accuracy.md) trusts the single point, else why not (a short phrase):
    :func:`untrusted_cause`, in words."""
    cause = untrusted_cause(rule, lm, x_m, dist, b_receiver_m, in_table)
    return None if cause is None else untrusted_text(rule, cause)


def trusted_point(rule, lm: Landmarks, x_m, dist, b_receiver_m, in_table=True) -> bool:
    """True where :func:`untrusted_cause` finds nothing: the single point is expected to meet the 0.001 criterion."""
    return untrusted_cause(rule, lm, x_m, dist, b_receiver_m, in_table) is None


def read_landmarks(path, table) -> Landmarks:
    """The landmark record stored in the .npz ``path`` (keys :data:`LANDMARK_KEYS`) for ``table``."""
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in LANDMARK_KEYS}
    except Exception as exc:  # zipfile, format and missing keys alike
        raise LandmarkError(f"landmark file {path}: not readable ({type(exc).__name__}: {exc})") from None
    return _from_arrays(arrays, f"landmark file {path}", table.span_m)
