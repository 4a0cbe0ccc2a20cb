"""Free-wake roll-up of the tanker's trailing line vortices, marched downstream (steady wake).

The model (the note's, after Bloy and West): the wing's lattice solution sheds one line vortex
from each strip edge of its trailing edge, of strength equal to the jump of the strip's bound
circulation there. Each line vortex is a chain of straight segments; its points are marched
downstream in tanker axes T (x forward, y starboard, z down, origin at the wing apex; the air
streams along -x at V) one step ``step_m`` at a time in -x, as a steady streamline trace:

    dy/ds = v / (V - u),   dz/ds = w / (V - u),   x decreases by ds each step,

where (u, v, w) is the velocity induced at the newest row of points by everything known so far:
the wing's bound vortices and on-wing trailing legs, every wake segment already marched, and a
long straight continuation of each line vortex from the newest row straight downstream (the part
of the wake not yet computed; without it the newest row would feel only half of the 2-D
cross-flow of a vortex that ends there). The trace is second order (Heun's predictor-corrector:
the corrector re-evaluates the velocity at the predicted row with the predicted segments).
Krasny's smoothing length ``delta`` keeps the sheet's roll-up regular. The kernel is
:mod:`aarwake.kernel`, the marched rows through its row kernel (one square root per pair, about
1.5 times the general kernel's rate; docs/tanker_wake.md, "Speed", has the figures)
(incompressible: far downstream the cross-flow obeys a 2-D Laplace equation whatever the Mach
number; Prandtl-Glauert belongs to the lifting-surface solution).

Beyond the marched length a far-wake extension continues each line vortex straight downstream
(along -x) for ``extension_m``, so that the field near the end of the table's domain is not
disturbed by an abrupt end of the wake.

Cost: step k evaluates n_f points against n_w + (k + 1) n_f segments, twice, so the whole march
is about n_f^2 n_steps^2 point-segment pairs: quadratic in both the number of line vortices and
the number of steps (measured in benchmarks/bench_regenerate.py).

The march is deterministic: the kernel sums each point's segments in a fixed order.

Threads: each evaluation is small (n_f = 61 points), so the march runs the kernel on one
thread. With numba's OpenMP layer, a parallel region per evaluation (584 of them, two kernel
calls each) costs a
thread barrier each, and when other processes compete for the cores a barrier waits for a
descheduled thread, which made the two-thread march several times slower than one thread on
the project's loaded two-core machine (benchmarks/bench_regenerate.py measures both; figures
in docs/tanker_wake.md). One thread is the robust choice; the grid sampling, with thousands
of points per call, keeps all threads.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from ..kernel import row_segment_velocity, segment_velocity

__all__ = ["RolledUpWake", "march_wake", "line_vortex_strengths"]


@dataclass
class RolledUpWake:
    """The rolled-up wake in tanker axes, m, and the wing's on-surface vortex segments.

    ``points_T_m`` (n_rows, n_line_vortices, 3): row 0 is the trailing edge, row k is k steps
    downstream. ``gamma_m2ps`` (n_line_vortices,): each line vortex's circulation, positive by the
    right-hand rule about its downstream direction (-x). ``extension_end_T_m`` (n_line_vortices, 3):
    the far ends of the straight far-wake extensions from the last row.
    """

    points_T_m: np.ndarray
    gamma_m2ps: np.ndarray
    extension_end_T_m: np.ndarray
    wing_segments_T_m: np.ndarray
    wing_gamma_m2ps: np.ndarray
    step_m: float
    delta_m: float
    V_mps: float

    @property
    def n_steps(self) -> int:
        return self.points_T_m.shape[0] - 1

    @property
    def n_line_vortices(self) -> int:
        return self.points_T_m.shape[1]

    def wake_segments(self):
        """Marched segments (n_steps * n_line_vortices, 2, 3), row-major, and their circulations."""
        p = self.points_T_m
        seg = np.stack((p[:-1], p[1:]), axis=2).reshape(-1, 2, 3)
        gam = np.tile(self.gamma_m2ps, self.n_steps)
        return seg, gam

    def extension_segments(self):
        """The far-wake extensions (n_line_vortices, 2, 3) and their circulations."""
        return np.stack((self.points_T_m[-1], self.extension_end_T_m), axis=1), self.gamma_m2ps.copy()

    def all_segments(self):
        """Wing, marched wake and far-wake extension: the segments (N, 2, 3) whose field is the wake's."""
        ws, wg = self.wake_segments()
        es, eg = self.extension_segments()
        seg = np.concatenate((self.wing_segments_T_m, ws, es), axis=0)
        gam = np.concatenate((self.wing_gamma_m2ps, wg, eg))
        return seg, gam

    def starboard_circulation_m2ps(self) -> float:
        """Sum of the strengths of the line vortices with y > 0 at the last row."""
        return float(self.gamma_m2ps[self.points_T_m[-1, :, 1] > 0].sum())


def line_vortex_strengths(te_a_T_m, te_b_T_m, gamma_m2ps, te_points_T_m, tol_m=1e-6):
    """Strength of the line vortex leaving each trailing-edge point, from the horseshoes.

    A horseshoe of circulation gamma runs in from far downstream to its ``te_a`` point, across
    the wing, and out from its ``te_b`` point downstream; so the line vortex at a trailing-edge
    point carries (sum of gamma over horseshoes whose te_b is there) minus (those whose te_a
    is there), oriented downstream. Each te point must match one of ``te_points_T_m``.
    """
    te_points = np.asarray(te_points_T_m, float)
    out = np.zeros(te_points.shape[0])
    for ends, sign in ((te_b_T_m, 1.0), (te_a_T_m, -1.0)):
        ends = np.asarray(ends, float)
        d = np.linalg.norm(ends[:, None, :] - te_points[None, :, :], axis=2)
        j = np.argmin(d, axis=1)
        if np.any(d[np.arange(len(j)), j] > tol_m):
            raise ValueError("a horseshoe's trailing-edge point matches none of the trailing-edge points given")
        np.add.at(out, j, sign * np.asarray(gamma_m2ps, float))
    return out


class _WakeStore:
    """The march's segments in preallocated contiguous arrays, so each step passes slices.

    The wing's on-surface segments and the far-wake continuation of the newest row (written at
    each evaluation, from the evaluation points aft) go through the general kernel; the marched
    line vortices, kept as rows of nodes (row k at k steps), through the row kernel
    (:func:`aarwake.kernel.row_segment_velocity`: the same sum, one square root per pair).
    """

    def __init__(self, wing_a, wing_b, wing_gamma, n_f, n_rows_max):
        n_w = wing_a.shape[0]
        self.n_w = n_w
        self.cols = [np.empty(n_w + n_f) for _ in range(6)]
        for c in range(3):
            self.cols[c][:n_w] = wing_a[:, c]
            self.cols[3 + c][:n_w] = wing_b[:, c]
        self.gamma = np.empty(n_w + n_f)
        self.gamma[:n_w] = wing_gamma
        self.n_f = n_f
        self.nodes = [np.empty(n_rows_max * n_f) for _ in range(3)]

    def set_row(self, k, points):
        """Row k of nodes (n_f, 3): the line vortices' points k steps downstream."""
        sl = slice(k * self.n_f, (k + 1) * self.n_f)
        for c in range(3):
            self.nodes[c][sl] = points[:, c]

    def evaluate(self, points, far, gamma, delta, n_rows):
        """Velocity (n, 3) at ``points`` from the wing, the marched rows 0 .. n_rows - 1 (their
        segments join row k to row k + 1) and straight continuations from ``points`` to
        ``points + far`` of strength ``gamma``."""
        n_w, n_f = self.n_w, self.n_f
        for c in range(3):
            self.cols[c][n_w:] = points[:, c]
            self.cols[3 + c][n_w:] = points[:, c] + far[c]
        self.gamma[n_w:] = gamma
        px, py, pz = (np.ascontiguousarray(points[:, c]) for c in range(3))
        u, v, w = segment_velocity(px, py, pz, *self.cols, self.gamma, delta)
        if n_rows >= 2:
            ur, vr, wr = row_segment_velocity(px, py, pz, *(c[: n_rows * n_f] for c in self.nodes), n_f, gamma, delta)
            u, v, w = u + ur, v + vr, w + wr
        return np.stack((u, v, w), axis=1)


def march_wake(
    te_points_T_m,
    gamma_m2ps,
    wing_segments_T_m,
    wing_gamma_m2ps,
    V_mps,
    step_m,
    n_steps,
    delta_m,
    extension_m,
    progress=None,
    threads=1,
):
    """March the trailing line vortices ``n_steps`` steps of ``step_m`` downstream (see module doc).

    ``te_points_T_m`` (n_f, 3) trailing-edge points, ``gamma_m2ps`` (n_f,) line-vortex
    strengths, ``wing_segments_T_m`` (n_w, 2, 3) / ``wing_gamma_m2ps`` (n_w,) the wing's
    on-surface segments, all in tanker axes. ``progress``: optional callable(n) called after
    each step (e.g. a tqdm bar's ``update``). ``threads``: numba threads for the kernel during
    the march (see the module docstring; None keeps numba's setting). Returns a :class:`RolledUpWake`.
    """
    te = np.array(te_points_T_m, dtype=float)
    gam = np.asarray(gamma_m2ps, dtype=float).copy()
    wing_seg = np.asarray(wing_segments_T_m, dtype=float).reshape(-1, 2, 3)
    wing_gam = np.asarray(wing_gamma_m2ps, dtype=float).reshape(-1)
    for name, value in (("V_mps", V_mps), ("step_m", step_m), ("extension_m", extension_m)):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"march_wake: {name} must be positive, got {value!r}")
    if not (np.isfinite(delta_m) and delta_m > 0):
        raise ValueError(f"march_wake: delta_m must be positive, got {delta_m!r}")
    if int(n_steps) != n_steps or n_steps < 1:
        raise ValueError(f"march_wake: n_steps must be a whole number >= 1, got {n_steps!r}")
    n_steps = int(n_steps)
    n_f = te.shape[0]
    if te.shape != (n_f, 3) or gam.shape != (n_f,):
        raise ValueError(f"march_wake: te points {te.shape} and strengths {gam.shape} do not match")
    far = np.array([-extension_m, 0.0, 0.0])

    store = _WakeStore(wing_seg[:, 0], wing_seg[:, 1], wing_gam, n_f, n_steps + 1)
    rows = np.empty((n_steps + 1, n_f, 3))
    rows[0] = te
    store.set_row(0, te)
    ds = float(step_m)
    V = float(V_mps)

    def slope(p, vel):
        # dp/ds along the streamline, with the march's x step fixed at -ds
        dxds = np.full(p.shape[0], -1.0)
        denom = V - vel[:, 0]
        return np.stack((dxds, vel[:, 1] / denom, vel[:, 2] / denom), axis=1)

    previous = numba.get_num_threads()
    if threads is not None:
        numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    try:
        for k in range(n_steps):
            p = rows[k]
            f0 = slope(p, store.evaluate(p, far, gam, delta_m, k + 1))
            pred = p + ds * f0
            # the predicted row stands as row k + 1 for the corrector evaluation only
            store.set_row(k + 1, pred)
            f1 = slope(pred, store.evaluate(pred, far, gam, delta_m, k + 2))
            new = p + 0.5 * ds * (f0 + f1)
            store.set_row(k + 1, new)
            rows[k + 1] = new
            if progress is not None:
                progress(1)
    finally:
        numba.set_num_threads(previous)

    return RolledUpWake(
        points_T_m=rows,
        gamma_m2ps=gam,
        extension_end_T_m=rows[-1] + far,
        wing_segments_T_m=wing_seg,
        wing_gamma_m2ps=wing_gam,
        step_m=ds,
        delta_m=float(delta_m),
        V_mps=V,
    )
