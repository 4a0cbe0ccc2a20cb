"""Sampling the wake on the table's grid: the kernel's velocity and analytic gradient at every node.

:func:`sample_grid` sums the smoothed straight-segment kernel (docs/conventions.md) over exactly
the segments stored in the table, x plane by x plane, each point's segments in a fixed order (so
the result does not depend on the threads).
"""

from __future__ import annotations

import numpy as np

from ..kernel import segment_velocity_gradient
from .progress import bar as _bar

__all__ = ["sample_grid"]


def sample_grid(x_m, y_m, z_m, segments_m, gamma_m2ps, delta_m, progress=True):
    """Velocity (nx, ny, nz, 3) and gradient (nx, ny, nz, 3, 3) of the segments at the nodes, float64."""
    seg = np.asarray(segments_m, float)
    g = np.ascontiguousarray(np.asarray(gamma_m2ps, float))
    cols = [np.ascontiguousarray(seg[:, e, k]) for e in range(2) for k in range(3)]
    Y, Z = np.meshgrid(y_m, z_m, indexing="ij")
    py, pz = np.ascontiguousarray(Y.ravel()), np.ascontiguousarray(Z.ravel())
    nx, ny, nz = len(x_m), len(y_m), len(z_m)
    vel = np.empty((nx, ny, nz, 3))
    grad = np.empty((nx, ny, nz, 3, 3))
    bar = _bar(nx, "grid (x planes)", progress)
    try:
        for i, xi in enumerate(x_m):
            px = np.full(py.size, float(xi))
            u, v, w, G = segment_velocity_gradient(px, py, pz, *cols, g, float(delta_m))
            vel[i] = np.stack((u, v, w), axis=1).reshape(ny, nz, 3)
            grad[i] = G.reshape(ny, nz, 3, 3)
            if bar:
                bar.update(1)
    finally:
        if bar:
            bar.close()
    return vel, grad
