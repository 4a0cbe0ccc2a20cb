"""The wake landmarks through the compiled kernel: what the generator writes and the FMU's build embeds.

:func:`aarwake.runtime.landmarks.compute_landmarks` is the one computation (numpy, the FMU's);
here it gets the streamwise vorticity from :mod:`aarwake.kernel` instead of its numpy sum, the
same kernel and analytic gradient, some fifty times faster, so that writing a table or building
an FMU does not wait on numpy.
"""

from __future__ import annotations

import numpy as np

from ..runtime.landmarks import Landmarks, compute_landmarks, landmarks_of

__all__ = ["kernel_vorticity", "table_landmarks"]


def kernel_vorticity(P, segments, gamma, delta):
    """omega_x = dW/dy - dV/dz at points P (n, 3) from the segments, through the compiled kernel."""
    from ..kernel import induced_velocity_gradient

    _, G = induced_velocity_gradient(np.ascontiguousarray(P, float), segments, gamma, delta)
    return G[:, 1, 2] - G[:, 2, 1]


def table_landmarks(table, recompute=False) -> Landmarks:
    """The landmarks of ``table``: its stored record, or (absent, or ``recompute``) computed with the compiled kernel."""
    if recompute:
        return compute_landmarks(table, kernel_vorticity)
    return landmarks_of(table, kernel_vorticity)
