"""Tanker axes T to receiver axes R: the note's eqs. (3) and (4). numpy only.

Tanker axes T: origin at the tanker wing apex, x forward along the tanker's flight path,
y to starboard, z down. Receiver axes R: body axes at the receiver's centre of gravity, its
attitude relative to T given by the Euler angles psi (yaw), theta (pitch), phi (roll), applied
in that order. L_RT is the direction-cosine matrix of the note's eq. (3):

    v_R = L_RT v_T                    (velocities)
    G_R = L_RT G_T L_RT^T             (velocity gradients, G[i, j] = d v_j / d x_i)

All functions broadcast over leading dimensions, so a trajectory of N attitudes gives
N matrices in one call.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "dcm_receiver_from_tanker",
    "dcm_one",
    "velocity_to_receiver",
    "gradient_to_receiver",
    "dcm_rows",
    "to_receiver_point",
]


def _dcm_rows(cf, sf, ct, st, cp, sp):
    """The nine entries of eq. (3), row by row, from the cosines and sines of phi, theta, psi."""
    return (
        (ct * cp, ct * sp, -st),
        (sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct),
        (cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct),
    )


def dcm_rows(phi_rad: float, theta_rad: float, psi_rad: float):
    """L_RT of one attitude as three row tuples of floats (math, no arrays: the one-point path)."""
    return _dcm_rows(
        math.cos(phi_rad),
        math.sin(phi_rad),
        math.cos(theta_rad),
        math.sin(theta_rad),
        math.cos(psi_rad),
        math.sin(psi_rad),
    )


def dcm_receiver_from_tanker(phi_rad, theta_rad, psi_rad):
    """L_RT (..., 3, 3) of the note's eq. (3) from bank phi, pitch theta, yaw psi (rad)."""
    phi, theta, psi = np.broadcast_arrays(
        np.asarray(phi_rad, dtype=float), np.asarray(theta_rad, dtype=float), np.asarray(psi_rad, dtype=float)
    )
    rows = _dcm_rows(np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi))
    L = np.empty(phi.shape + (3, 3))
    for i, row in enumerate(rows):
        for j, entry in enumerate(row):
            L[..., i, j] = entry
    return L


def dcm_one(phi_rad, theta_rad, psi_rad):
    """L_RT (3, 3) of one attitude: :func:`dcm_receiver_from_tanker`'s numbers without its broadcasting.

    numpy's cosine and sine of the three angles in one call each (the functions
    :func:`dcm_receiver_from_tanker` calls, so the same values, unlike :mod:`math`'s, which may
    round differently), the products on floats: a third of the cost for the loads FMU's step.
    """
    angles = np.array((phi_rad, theta_rad, psi_rad), dtype=float)
    cf, ct, cp = np.cos(angles).tolist()
    sf, st, sp = np.sin(angles).tolist()
    return np.array(_dcm_rows(cf, sf, ct, st, cp, sp))


def velocity_to_receiver(L_RT, velocity_T):
    """v_R = L_RT v_T for (..., 3) velocities in tanker axes."""
    L, v = np.asarray(L_RT, dtype=float), np.asarray(velocity_T, dtype=float)
    rows = tuple(tuple(L[..., i, j] for j in range(3)) for i in range(3))
    return np.stack(np.broadcast_arrays(*_rotate_vector(rows, v[..., 0], v[..., 1], v[..., 2])), axis=-1)


def gradient_to_receiver(L_RT, gradient_T):
    """G_R = L_RT G_T L_RT^T for (..., 3, 3) gradients with G[i, j] = d v_j / d x_i."""
    L, G = np.asarray(L_RT, dtype=float), np.asarray(gradient_T, dtype=float)
    rows = tuple(tuple(L[..., i, j] for j in range(3)) for i in range(3))
    entries = np.broadcast_arrays(*_rotate_gradient(rows, *(G[..., i, j] for i in range(3) for j in range(3))))
    return np.stack(entries, axis=-1).reshape(entries[0].shape + (3, 3))


def to_receiver_point(L_rows, velocity_gradient_T):
    """v_R = L v_T and G_R = L G_T L^T for one attitude, in plain floats (the FMU's every step).

    ``L_rows`` is :func:`dcm_rows`' result, ``velocity_gradient_T`` the 12 floats v_T then G_T
    row by row. Returns (v_R as 3 floats, G_R as 9 floats row by row). The same written-out
    arithmetic as :func:`velocity_to_receiver` and :func:`gradient_to_receiver`, on floats:
    for one point CPython arithmetic costs half of what numpy calls do.
    """
    u, v, w, *g = velocity_gradient_T
    return _rotate_vector(L_rows, u, v, w), _rotate_gradient(L_rows, *g)


# Eq. (4) written out once, entry by entry: the arithmetic works alike on floats (one point, the
# FMU) and on arrays (any number of points), so both paths run the same formula.
def _rotate_vector(L_rows, u, v, w):
    """L v: (the three components of v_R) from L's rows and v_T's components."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = L_rows
    return (a00 * u + a01 * v + a02 * w, a10 * u + a11 * v + a12 * w, a20 * u + a21 * v + a22 * w)


def _rotate_gradient(L_rows, g00, g01, g02, g10, g11, g12, g20, g21, g22):
    """L G L^T: the nine entries of G_R row by row from L's rows and G_T's entries."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = L_rows
    # H = G_T L^T, column j is G_T (row j of L)
    h00 = g00 * a00 + g01 * a01 + g02 * a02
    h10 = g10 * a00 + g11 * a01 + g12 * a02
    h20 = g20 * a00 + g21 * a01 + g22 * a02
    h01 = g00 * a10 + g01 * a11 + g02 * a12
    h11 = g10 * a10 + g11 * a11 + g12 * a12
    h21 = g20 * a10 + g21 * a11 + g22 * a12
    h02 = g00 * a20 + g01 * a21 + g02 * a22
    h12 = g10 * a20 + g11 * a21 + g12 * a22
    h22 = g20 * a20 + g21 * a21 + g22 * a22
    return (
        a00 * h00 + a01 * h10 + a02 * h20,
        a00 * h01 + a01 * h11 + a02 * h21,
        a00 * h02 + a01 * h12 + a02 * h22,
        a10 * h00 + a11 * h10 + a12 * h20,
        a10 * h01 + a11 * h11 + a12 * h21,
        a10 * h02 + a11 * h12 + a12 * h22,
        a20 * h00 + a21 * h10 + a22 * h20,
        a20 * h01 + a21 * h11 + a22 * h21,
        a20 * h02 + a21 * h12 + a22 * h22,
    )
