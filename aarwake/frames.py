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

import numpy as np

__all__ = ["dcm_receiver_from_tanker", "velocity_to_receiver", "gradient_to_receiver"]


def dcm_receiver_from_tanker(phi_rad, theta_rad, psi_rad):
    """L_RT (..., 3, 3) of the note's eq. (3) from bank phi, pitch theta, yaw psi (rad)."""
    phi, theta, psi = np.broadcast_arrays(
        np.asarray(phi_rad, dtype=float), np.asarray(theta_rad, dtype=float),
        np.asarray(psi_rad, dtype=float))
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    L = np.empty(phi.shape + (3, 3))
    L[..., 0, 0] = ct * cp
    L[..., 0, 1] = ct * sp
    L[..., 0, 2] = -st
    L[..., 1, 0] = sf * st * cp - cf * sp
    L[..., 1, 1] = sf * st * sp + cf * cp
    L[..., 1, 2] = sf * ct
    L[..., 2, 0] = cf * st * cp + sf * sp
    L[..., 2, 1] = cf * st * sp - sf * cp
    L[..., 2, 2] = cf * ct
    return L


def velocity_to_receiver(L_RT, velocity_T):
    """v_R = L_RT v_T for (..., 3) velocities in tanker axes."""
    return np.einsum("...ij,...j->...i", L_RT, velocity_T)


def gradient_to_receiver(L_RT, gradient_T):
    """G_R = L_RT G_T L_RT^T for (..., 3, 3) gradients with G[i, j] = d v_j / d x_i."""
    return np.einsum("...ik,...kl,...jl->...ij", L_RT, gradient_T, L_RT)
