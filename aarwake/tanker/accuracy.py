"""The table's accuracy report: the interpolated table against the direct kernel sum at random points.

:func:`accuracy_report` draws seeded random points of the grid's box at least a few smoothing
radii from every segment (:func:`accuracy_points`, with :func:`min_distance_to_segments`), sums
the kernel over the table's segments there and reports percentiles of the velocity error and of
the gradient's error as a receiver of :func:`default_roll_arm_m` semispan feels it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..kernel import segment_velocity_gradient
from ..runtime.table import WakeTable
from .progress import bar as _bar

__all__ = ["min_distance_to_segments", "accuracy_points", "default_roll_arm_m", "accuracy_report"]


@njit(parallel=True, cache=True)
def _min_distance(px, py, pz, ax, ay, az, bx, by, bz):
    n = px.size
    out = np.empty(n)
    for i in prange(n):
        best = np.inf
        for j in range(ax.size):
            dx = bx[j] - ax[j]
            dy = by[j] - ay[j]
            dz = bz[j] - az[j]
            rx = px[i] - ax[j]
            ry = py[i] - ay[j]
            rz = pz[i] - az[j]
            ll = dx * dx + dy * dy + dz * dz
            t = (rx * dx + ry * dy + rz * dz) / ll if ll > 0 else 0.0
            t = min(1.0, max(0.0, t))
            ex = rx - t * dx
            ey = ry - t * dy
            ez = rz - t * dz
            d = ex * ex + ey * ey + ez * ez
            if d < best:
                best = d
        out[i] = math.sqrt(best)
    return out


def min_distance_to_segments(points_m, segments_m):
    """Distance (n,) from each point to the nearest segment, m."""
    p = np.asarray(points_m, float).reshape(-1, 3)
    s = np.asarray(segments_m, float)
    cols = [np.ascontiguousarray(p[:, k]) for k in range(3)]
    cols += [np.ascontiguousarray(s[:, e, k]) for e in range(2) for k in range(3)]
    return _min_distance(*cols)


def accuracy_points(table: WakeTable, n_points, seed=20240611, clearance_deltas=3.0):
    """``n_points`` random points of the accuracy domain at least ``clearance_deltas`` delta from every segment.

    The domain is the grid settings' box (x, y, z spans) recorded in meta; points are drawn
    uniformly (seeded, so the set is reproducible) and those too close to a segment redrawn.
    """
    b = table.span_m
    g = table.meta["settings"]["grid"]
    lo = np.array([g["x_spans"][0] * b, -g["y_max_spans"] * b, g["z_spans"][0] * b])
    hi = np.array([g["x_spans"][1] * b, g["y_max_spans"] * b, g["z_spans"][1] * b])
    clearance = clearance_deltas * float(table.meta["delta_m"])
    rng = np.random.default_rng(seed)
    kept = []
    n_kept = 0
    while n_kept < n_points:
        cand = lo + (hi - lo) * rng.random((max(2 * (n_points - n_kept), 64), 3))
        ok = min_distance_to_segments(cand, table.segments_m) >= clearance
        kept.append(cand[ok])
        n_kept += int(ok.sum())
    return np.concatenate(kept)[:n_points]


def default_roll_arm_m() -> float:
    """The semispan of the shipped receiver file (the Tornado's, 6.955 m): the default arm of the
    table's accuracy report, read from that file rather than typed here."""
    from ..lattice.geometry import load_aircraft
    from ..shipped import default_receiver_path

    return load_aircraft(default_receiver_path()).b_ref_m / 2.0


def accuracy_report(table: WakeTable, n_points=10_000, seed=20240611, roll_arm_m=None, progress=False):
    """Interpolated table against the direct kernel sum at random points (see :func:`accuracy_points`).

    ``roll_arm_m`` (m, default :func:`default_roll_arm_m`) turns a gradient error into a rate
    error as a receiver of that semispan feels it. Returns a dict of percentiles (50, 95, 99,
    max) of |dv| / V and of |d(dW/dy)| * roll_arm_m / V, the same for every gradient component,
    and ``roll_arm_m``; plus the points used. ``progress``: a bar over the points (sampled in
    chunks; each point's sum is the same whatever the chunk).
    """
    roll_arm_m = default_roll_arm_m() if roll_arm_m is None else float(roll_arm_m)
    pts = accuracy_points(table, n_points, seed)
    V = table.V_ref_mps
    delta = float(table.meta["delta_m"])
    chunk = 500
    bar = _bar(len(pts), "accuracy (points)", progress)
    v_ex, g_ex = [], []
    try:
        for start in range(0, len(pts), chunk):
            v, g = _direct(pts[start : start + chunk], table.segments_m, table.gamma_m * V, delta)
            v_ex.append(v)
            g_ex.append(g)
            if bar:
                bar.update(len(v))
    finally:
        if bar:
            bar.close()
    v_ex, g_ex = np.concatenate(v_ex), np.concatenate(g_ex)
    v_in, g_in, inside = table.interpolate(pts)
    assert np.all(inside)
    dv = np.linalg.norm(v_in * V - v_ex, axis=1) / V
    dg = np.abs(g_in * V - g_ex) * roll_arm_m / V
    q = (50, 95, 99, 100)
    report = {
        "n_points": int(len(pts)),
        "seed": seed,
        "roll_arm_m": roll_arm_m,
        "velocity": dict(zip(("p50", "p95", "p99", "max"), map(float, np.percentile(dv, q)))),
        "dWdy": dict(zip(("p50", "p95", "p99", "max"), map(float, np.percentile(dg[:, 1, 2], q)))),
    }
    names = "xyz"
    comp = "UVW"
    for i in range(3):
        for j in range(3):
            report[f"d{comp[j]}d{names[i]}"] = dict(
                zip(("p50", "p95", "p99", "max"), map(float, np.percentile(dg[:, i, j], q)))
            )
    return report, pts


def _direct(points, segments, gamma_m2ps, delta):
    p = np.asarray(points, float)
    s = np.asarray(segments, float)
    cols = [np.ascontiguousarray(p[:, k]) for k in range(3)]
    cols += [np.ascontiguousarray(s[:, e, k]) for e in range(2) for k in range(3)]
    u, v, w, G = segment_velocity_gradient(*cols, np.ascontiguousarray(gamma_m2ps, dtype=float), float(delta))
    return np.stack((u, v, w), axis=1), G
