"""Smoothed straight-segment Biot-Savart kernel (numba), velocity and analytic gradient.

The kernel is fixed by docs/conventions.md. For a segment x1 -> x2 of circulation Gamma and a
point p, with r0 = x2 - x1, r1 = p - x1, r2 = p - x2:

    v(p) = Gamma/(4 pi) * (r1 x r2) / (|r1 x r2|^2 + delta^2 |r0|^2) * r0 . (r1/|r1| - r2/|r2|)

delta is the Krasny smoothing length (m); delta = 0 is the classical singular kernel. With
delta = 0 a point on the segment's line (|r1 x r2|^2 <= 1e-20 |r1|^2 |r2|^2) gets exactly zero
from that segment, the exact value, instead of 0/0 or amplified rounding noise.

The gradient is analytic, G[i, j] = d v_j / d p_i (the project's convention, docs/conventions.md).
With c = r1 x r2, s = r0 . (r1/|r1| - r2/|r2|), D = |c|^2 + delta^2 |r0|^2:

    d c_j / d p_i = (r0 x e_i)_j
    d s / d p     = (r0 - (r0 . t1) t1)/|r1| - (r0 - (r0 . t2) t2)/|r2|,   t = r/|r|
    d D / d p     = 2 (c x r0)

Performance: the coordinates travel as separate contiguous x, y, z arrays (not (N, 3)); the
outer loop over evaluation points is ``prange`` and the inner loop over segments is branch-free
so that LLVM vectorises it (``fastmath`` reassoc/contract only: no unsafe NaN/inf assumptions).
Units: whatever the caller uses; with Gamma in m^2/s and lengths in m, v is in m/s.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange


__all__ = [
    "segment_velocity",
    "segment_velocity_gradient",
    "row_segment_velocity",
    "segment_rows",
    "induced_velocity",
    "induced_velocity_gradient",
]

_FOUR_PI = 4.0 * math.pi
_TINY = 1e-300
#: sin^2 of the angle below which an unsmoothed point counts as on the segment's line
_ON_LINE = 1e-20
_FASTMATH = {"reassoc", "contract"}


@njit(fastmath=_FASTMATH, cache=True, inline="always")
def _pair_from_distances(r0x, r0y, r0z, r1x, r1y, r1z, r1sq, n1, r2x, r2y, r2z, r2sq, n2, gamma, d2):
    """Velocity at one point from one segment, times 4 pi, from r0 = b - a, r1 = p - a, r2 = p - b,
    |r|^2 (each + _TINY) and |r|: the scalar core that both loops, general and by rows, share."""
    cx = r1y * r2z - r1z * r2y
    cy = r1z * r2x - r1x * r2z
    cz = r1x * r2y - r1y * r2x
    r0sq = r0x * r0x + r0y * r0y + r0z * r0z
    c2 = cx * cx + cy * cy + cz * cz
    den = c2 + d2 * r0sq
    d01 = r0x * r1x + r0y * r1y + r0z * r1z
    d02 = r0x * r2x + r0y * r2y + r0z * r2z
    # s / den = (d01 n2 - d02 n1) / (den n1 n2): one division instead of three,
    # which is what lets the vectorised loop reach ~0.8 G pairs/s
    # (+ _TINY: a zero-length segment, r0 = 0 and so a zero numerator, gives 0, not 0/0)
    f = gamma * (d01 * n2 - d02 * n1) / (den * n1 * n2 + _TINY)
    # unsmoothed, a point on the segment's line (to round-off) gets nothing: the exact value
    # there is 0, and 0/0 or rounding noise / tiny would otherwise leak in
    if not (c2 > _ON_LINE * r1sq * r2sq or d2 > 0.0):
        f = 0.0
    return f * cx, f * cy, f * cz


@njit(fastmath=_FASTMATH, cache=True, inline="always")
def _pair_velocity(xi, yi, zi, ax, ay, az, bx, by, bz, gamma, d2):
    """Velocity at one point from one segment, times 4 pi (the scalar core of the kernel)."""
    r1x = xi - ax
    r1y = yi - ay
    r1z = zi - az
    r2x = xi - bx
    r2y = yi - by
    r2z = zi - bz
    # _TINY keeps a point exactly on an end point finite (there c = 0 anyway)
    r1sq = r1x * r1x + r1y * r1y + r1z * r1z + _TINY
    r2sq = r2x * r2x + r2y * r2y + r2z * r2z + _TINY
    return _pair_from_distances(
        bx - ax, by - ay, bz - az, r1x, r1y, r1z, r1sq, math.sqrt(r1sq), r2x, r2y, r2z, r2sq, math.sqrt(r2sq), gamma, d2
    )


@njit(parallel=True, fastmath=_FASTMATH, cache=True)
def segment_velocity(px, py, pz, ax, ay, az, bx, by, bz, gamma, delta):
    """Velocity induced at points (px, py, pz) by segments a -> b of circulation gamma.

    All arguments are 1-D float64 arrays except ``delta`` (float, m). Returns (u, v, w),
    each of the points' length, in the units of gamma / length.
    """
    n = px.size
    m = ax.size
    u = np.empty(n)
    v = np.empty(n)
    w = np.empty(n)
    d2 = delta * delta
    for i in prange(n):
        xi = px[i]
        yi = py[i]
        zi = pz[i]
        su = 0.0
        sv = 0.0
        sw = 0.0
        for j in range(m):
            du, dv, dw = _pair_velocity(xi, yi, zi, ax[j], ay[j], az[j], bx[j], by[j], bz[j], gamma[j], d2)
            su += du
            sv += dv
            sw += dw
        u[i] = su / _FOUR_PI
        v[i] = sv / _FOUR_PI
        w[i] = sw / _FOUR_PI
    return u, v, w


@njit(parallel=True, fastmath=_FASTMATH, cache=True)
def influence_matrix(px, py, pz, ax, ay, az, bx, by, bz, owner, n_owner, delta):
    """Velocity at each point per unit circulation of each owner (a horseshoe, a vortex ring).

    Segment j belongs to owner ``owner[j]`` (0 <= owner < n_owner) with unit circulation
    (a segment's sign is in its direction). Returns (npts, n_owner, 3).
    """
    n = px.size
    m = ax.size
    out = np.zeros((n, n_owner, 3))
    d2 = delta * delta
    for i in prange(n):
        for j in range(m):
            du, dv, dw = _pair_velocity(px[i], py[i], pz[i], ax[j], ay[j], az[j], bx[j], by[j], bz[j], 1.0, d2)
            k = owner[j]
            out[i, k, 0] += du / _FOUR_PI
            out[i, k, 1] += dv / _FOUR_PI
            out[i, k, 2] += dw / _FOUR_PI
    return out


@njit(parallel=True, fastmath=_FASTMATH, cache=True)
def segment_velocity_gradient(px, py, pz, ax, ay, az, bx, by, bz, gamma, delta):
    """Velocity and its gradient at points p induced by segments a -> b.

    Returns (u, v, w, grad) with grad of shape (n, 3, 3), grad[k, i, j] = d v_j / d p_i.
    """
    n = px.size
    m = ax.size
    u = np.empty(n)
    v = np.empty(n)
    w = np.empty(n)
    grad = np.empty((n, 3, 3))
    d2 = delta * delta
    for i in prange(n):
        xi = px[i]
        yi = py[i]
        zi = pz[i]
        su = 0.0
        sv = 0.0
        sw = 0.0
        g00 = 0.0
        g01 = 0.0
        g02 = 0.0
        g10 = 0.0
        g11 = 0.0
        g12 = 0.0
        g20 = 0.0
        g21 = 0.0
        g22 = 0.0
        for j in range(m):
            r0x = bx[j] - ax[j]
            r0y = by[j] - ay[j]
            r0z = bz[j] - az[j]
            r1x = xi - ax[j]
            r1y = yi - ay[j]
            r1z = zi - az[j]
            r2x = xi - bx[j]
            r2y = yi - by[j]
            r2z = zi - bz[j]
            cx = r1y * r2z - r1z * r2y
            cy = r1z * r2x - r1x * r2z
            cz = r1x * r2y - r1y * r2x
            r0sq = r0x * r0x + r0y * r0y + r0z * r0z
            c2 = cx * cx + cy * cy + cz * cz
            r1sq = r1x * r1x + r1y * r1y + r1z * r1z + _TINY
            r2sq = r2x * r2x + r2y * r2y + r2z * r2z + _TINY
            on_line = not (c2 > _ON_LINE * r1sq * r2sq or d2 > 0.0)
            # on the line (unsmoothed) the pair is dropped; den = 1 keeps the arithmetic finite
            den = c2 + d2 * r0sq if not on_line else 1.0
            n1 = math.sqrt(r1sq)
            n2 = math.sqrt(r2sq)
            # one division gives 1/den, 1/n1 and 1/n2
            q = 1.0 / (den * n1 * n2 + _TINY)  # (+ _TINY: a zero-length segment gives 0, not 0/0)
            invden = n1 * n2 * q
            inv1 = den * n2 * q
            inv2 = den * n1 * q
            if on_line:
                invden = 0.0
            t1x = r1x * inv1
            t1y = r1y * inv1
            t1z = r1z * inv1
            t2x = r2x * inv2
            t2y = r2y * inv2
            t2z = r2z * inv2
            s = r0x * (t1x - t2x) + r0y * (t1y - t2y) + r0z * (t1z - t2z)
            k = gamma[j] * invden
            f = k * s
            su += f * cx
            sv += f * cy
            sw += f * cz
            # grad s
            a1 = r0x * t1x + r0y * t1y + r0z * t1z
            a2 = r0x * t2x + r0y * t2y + r0z * t2z
            gsx = (r0x - a1 * t1x) * inv1 - (r0x - a2 * t2x) * inv2
            gsy = (r0y - a1 * t1y) * inv1 - (r0y - a2 * t2y) * inv2
            gsz = (r0z - a1 * t1z) * inv1 - (r0z - a2 * t2z) * inv2
            # (s / D) * grad D, grad D = 2 c x r0
            h = 2.0 * s * invden
            gdx = gsx - h * (cy * r0z - cz * r0y)
            gdy = gsy - h * (cz * r0x - cx * r0z)
            gdz = gsz - h * (cx * r0y - cy * r0x)
            # d c_j/d p_i = (r0 x e_i)_j:  i=x: (0, r0z, -r0y); i=y: (-r0z, 0, r0x); i=z: (r0y, -r0x, 0)
            g00 += k * (gdx * cx)
            g01 += k * (s * r0z + gdx * cy)
            g02 += k * (-s * r0y + gdx * cz)
            g10 += k * (-s * r0z + gdy * cx)
            g11 += k * (gdy * cy)
            g12 += k * (s * r0x + gdy * cz)
            g20 += k * (s * r0y + gdz * cx)
            g21 += k * (-s * r0x + gdz * cy)
            g22 += k * (gdz * cz)
        u[i] = su / _FOUR_PI
        v[i] = sv / _FOUR_PI
        w[i] = sw / _FOUR_PI
        grad[i, 0, 0] = g00 / _FOUR_PI
        grad[i, 0, 1] = g01 / _FOUR_PI
        grad[i, 0, 2] = g02 / _FOUR_PI
        grad[i, 1, 0] = g10 / _FOUR_PI
        grad[i, 1, 1] = g11 / _FOUR_PI
        grad[i, 1, 2] = g12 / _FOUR_PI
        grad[i, 2, 0] = g20 / _FOUR_PI
        grad[i, 2, 1] = g21 / _FOUR_PI
        grad[i, 2, 2] = g22 / _FOUR_PI
    return u, v, w, grad


@njit(parallel=True, fastmath=_FASTMATH, cache=True)
def row_segment_velocity(px, py, pz, nx, ny, nz, n_f, gamma, delta):
    """:func:`segment_velocity` for line vortices stored as rows of nodes: a marched wake.

    The nodes (nx, ny, nz, each (n_rows + 1) * n_f, row-major) are ``n_f`` line vortices sampled
    at ``n_rows + 1`` stations; segment (k, f) runs from node (k, f) to node (k + 1, f) with
    circulation ``gamma[f]`` (constant along a line vortex). The same kernel and the same
    on-line rule as :func:`segment_velocity`, to round-off; it is faster because each node's
    distance |p - x| is computed once per point and carried to the next row's segment, one
    square root per pair instead of two (the kernel is bound by its square roots and division).
    The loop over the line vortices of a row is the vectorised one.
    """
    if n_f < 1 or nx.size % n_f != 0 or nx.size < 2 * n_f:
        raise ValueError("row_segment_velocity: the nodes must be (n_rows + 1) * n_f with n_rows >= 1")
    n = px.size
    n_rows = nx.size // n_f - 1
    u = np.empty(n)
    v = np.empty(n)
    w = np.empty(n)
    d2 = delta * delta
    for i in prange(n):
        xi = px[i]
        yi = py[i]
        zi = pz[i]
        # p - node and |p - node|^2, |p - node| of the previous row, per line vortex
        qx = np.empty(n_f)
        qy = np.empty(n_f)
        qz = np.empty(n_f)
        qs = np.empty(n_f)
        qn = np.empty(n_f)
        for f in range(n_f):
            ax = xi - nx[f]
            ay = yi - ny[f]
            az = zi - nz[f]
            sq = ax * ax + ay * ay + az * az + _TINY
            qx[f] = ax
            qy[f] = ay
            qz[f] = az
            qs[f] = sq
            qn[f] = math.sqrt(sq)
        su = 0.0
        sv = 0.0
        sw = 0.0
        for k in range(n_rows):
            base = (k + 1) * n_f
            for f in range(n_f):
                r1x = qx[f]
                r1y = qy[f]
                r1z = qz[f]
                r1sq = qs[f]
                n1 = qn[f]
                r2x = xi - nx[base + f]
                r2y = yi - ny[base + f]
                r2z = zi - nz[base + f]
                r2sq = r2x * r2x + r2y * r2y + r2z * r2z + _TINY
                n2 = math.sqrt(r2sq)
                du, dv, dw = _pair_from_distances(
                    r1x - r2x, r1y - r2y, r1z - r2z, r1x, r1y, r1z, r1sq, n1, r2x, r2y, r2z, r2sq, n2, gamma[f], d2
                )
                su += du
                sv += dv
                sw += dw
                qx[f] = r2x
                qy[f] = r2y
                qz[f] = r2z
                qs[f] = r2sq
                qn[f] = n2
        u[i] = su / _FOUR_PI
        v[i] = sv / _FOUR_PI
        w[i] = sw / _FOUR_PI
    return u, v, w


def segment_rows(segments, gamma, first, n_rows, n_f):
    """The nodes ((n_rows + 1) * n_f, 3) and circulations (n_f,) of the row-major chained rows
    ``segments[first:first + n_rows * n_f]``, for :func:`aarwake.kernel.row_segment_velocity`; ValueError if
    those segments are not chained row to row or their circulation changes along a line vortex."""
    s = np.asarray(segments, dtype=np.float64)
    g = np.asarray(gamma, dtype=np.float64).reshape(-1)
    end = first + n_rows * n_f
    if first < 0 or n_rows < 1 or n_f < 1 or end > s.shape[0]:
        raise ValueError(f"rows ({first}, {n_rows}, {n_f}) do not fit in {s.shape[0]} segments")
    rows = s[first:end].reshape(n_rows, n_f, 2, 3)
    if n_rows > 1 and not np.array_equal(rows[1:, :, 0], rows[:-1, :, 1]):
        raise ValueError("the rows' segments are not chained: segment (k, f) must end where (k + 1, f) starts")
    g_rows = g[first:end].reshape(n_rows, n_f)
    if not np.array_equal(g_rows, np.broadcast_to(g_rows[0], g_rows.shape)):
        raise ValueError("the rows' circulation changes along a line vortex")
    nodes = np.concatenate((rows[:, :, 0], rows[-1:, :, 1]), axis=0).reshape(-1, 3)
    return nodes, np.ascontiguousarray(g_rows[0])


def _split(points, segments, gamma):
    """(N, 3) points and (M, 2, 3) segments -> contiguous float64 coordinate arrays."""
    p = np.asarray(points, dtype=np.float64)
    s = np.asarray(segments, dtype=np.float64)
    g = np.ascontiguousarray(np.asarray(gamma, dtype=np.float64).reshape(-1))
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {p.shape}")
    if s.ndim != 3 or s.shape[1:] != (2, 3):
        raise ValueError(f"segments must have shape (M, 2, 3), got {s.shape}")
    if g.shape[0] != s.shape[0]:
        raise ValueError(f"gamma has {g.shape[0]} values for {s.shape[0]} segments")
    cols = [np.ascontiguousarray(p[:, k]) for k in range(3)]
    cols += [np.ascontiguousarray(s[:, 0, k]) for k in range(3)]
    cols += [np.ascontiguousarray(s[:, 1, k]) for k in range(3)]
    return cols, g


def induced_velocity(points, segments, gamma, delta=0.0, rows=None):
    """Velocity (N, 3) induced at ``points`` (N, 3) by ``segments`` (M, 2, 3) of circulation ``gamma`` (M,).

    ``delta`` is the smoothing length in the units of the coordinates. ``rows`` = (first, n_rows,
    n_f), optional, says that ``segments[first:first + n_rows * n_f]`` are a marched wake's
    chained rows (:func:`segment_rows`; a wake table's :func:`aarwake.tanker.layout.row_layout`):
    those go through :func:`row_segment_velocity`, the rest through :func:`segment_velocity`.
    The result is the same to round-off, about 1.5 times faster for a wake.
    """
    if not delta >= 0.0:
        raise ValueError(f"smoothing length delta must be >= 0, got {delta}")
    if rows is None:
        cols, g = _split(points, segments, gamma)
        u, v, w = segment_velocity(*cols, g, float(delta))
        return np.stack((u, v, w), axis=1)
    first, n_rows, n_f = (int(k) for k in rows)
    s = np.asarray(segments, dtype=np.float64)
    g = np.asarray(gamma, dtype=np.float64).reshape(-1)
    nodes, g_f = segment_rows(s, g, first, n_rows, n_f)
    end = first + n_rows * n_f
    rest = np.concatenate((s[:first], s[end:]), axis=0)
    cols, g_rest = _split(points, rest, np.concatenate((g[:first], g[end:])))
    u, v, w = segment_velocity(*cols, g_rest, float(delta))
    ur, vr, wr = row_segment_velocity(
        *cols[:3], *(np.ascontiguousarray(nodes[:, k]) for k in range(3)), n_f, g_f, float(delta)
    )
    return np.stack((u + ur, v + vr, w + wr), axis=1)


def induced_velocity_gradient(points, segments, gamma, delta=0.0):
    """Velocity (N, 3) and gradient (N, 3, 3), grad[k, i, j] = d v_j / d x_i, at ``points``."""
    if not delta >= 0.0:
        raise ValueError(f"smoothing length delta must be >= 0, got {delta}")
    cols, g = _split(points, segments, gamma)
    u, v, w, grad = segment_velocity_gradient(*cols, g, float(delta))
    return np.stack((u, v, w), axis=1), grad
