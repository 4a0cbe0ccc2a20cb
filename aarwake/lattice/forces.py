"""Loads on the lattice: Kutta-Joukowski on every on-surface vortex leg, and coefficients.

Each horseshoe's bound leg and its two trailing legs on the surface (te_a -> a, b -> te_b)
carry the force rho * Gamma * (V x l), with V the velocity at the leg's mid-point. On the
bound leg V is the onset plus the velocity all horseshoes induce there (Prandtl-Glauert
corrected). On the trailing legs V is the onset alone (freestream, rotation and any external
field such as a tanker's wake), as in AVL (its trailing-leg forces use freestream plus
rotation) and VortexLattice.jl: a leg lies on its neighbour's coincident leg and runs past
the bound vortices behind it, so the lattice's own velocity sampled at its mid-point is no
estimate of the mean along it. With it, the wing-tail-fin case of docs/conventions.md was 0.24 %,
1.2 % and 2.3 % off AVL's CL, CD and Cm; without it 0.01 %, 0.01 % and 0.04 %
(docs/lattice.md). The trailing legs matter in sideslip and rotation (side force, rolling
moment); the free legs off the surface carry no load. Forces and moments are in body axes
(x forward, y starboard, z down); moments are about a reference point given in body axes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .system import LatticeSystem, SolvedLattice

#: index of the bound leg among a horseshoe's on-surface legs (te_a -> a, a -> b, b -> te_b)
BOUND_LEG = 1

__all__ = ["Loads", "cross3", "compute_loads", "leg_forces", "batch_loads", "stability_axes", "stability_coefficients"]


def cross3(a, b):
    """np.cross for (..., 3) arrays without its argument checks (hot in a receiver's trim)."""
    return np.stack(
        (
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ),
        axis=-1,
    )


@dataclass(frozen=True)
class Loads:
    """Aerodynamic loads, body axes: total force (N) and moment (N m) about ``ref_point_m``."""

    force_N: np.ndarray  # (3,)
    moment_Nm: np.ndarray  # (3,)
    panel_force_N: np.ndarray  # (n, 3) per horseshoe (its three on-surface legs)
    panel_moment_Nm: np.ndarray  # (n, 3) per horseshoe, about ref_point_m
    ref_point_m: np.ndarray  # (3,) body axes

    def subset(self, mask):
        """Loads of the panels selected by a boolean mask (e.g. ``lattice.mask('fin')``)."""
        return Loads(
            self.panel_force_N[mask].sum(axis=0),
            self.panel_moment_Nm[mask].sum(axis=0),
            self.panel_force_N[mask],
            self.panel_moment_Nm[mask],
            self.ref_point_m,
        )


def leg_forces(system: LatticeSystem, gamma_m2ps, onset_force_mps, rho_kgpm3):
    """Kutta-Joukowski force (..., n, 3, 3), N, on every on-surface leg, for circulations (..., n).

    ``onset_force_mps`` is the onset at ``lattice.force_points_m``, (..., n, 3, 3) or (3,);
    the bound leg's velocity adds what the lattice itself induces there, the trailing legs'
    does not (see the module docstring).
    """
    lat = system.lattice
    gamma = np.asarray(gamma_m2ps, float)
    seg = lat.surface_segments()  # (n, 3, 2, 3)
    dl = seg[:, :, 1] - seg[:, :, 0]  # (n, 3, 3)
    onset = np.asarray(onset_force_mps, float)
    v_local = np.broadcast_to(onset, np.broadcast_shapes(onset.shape, gamma.shape + (3, 3))).copy()
    v_local[..., BOUND_LEG, :] += (gamma @ system.bound_force_influence.T).reshape(gamma.shape + (3,))
    return rho_kgpm3 * gamma[..., None, None] * cross3(v_local, dl)


def compute_loads(solved: SolvedLattice, onset_force_mps, rho_kgpm3, ref_point_m) -> Loads:
    """Loads for a solved lattice; ``onset_force_mps`` (n, 3, 3) or (3,) at ``lattice.force_points_m``."""
    f_leg = leg_forces(solved.system, solved.gamma_m2ps, onset_force_mps, rho_kgpm3)
    ref = np.asarray(ref_point_m, float)
    m_leg = cross3(solved.lattice.force_points_m - ref, f_leg)
    pf, pm = f_leg.sum(axis=1), m_leg.sum(axis=1)
    return Loads(pf.sum(axis=0), pm.sum(axis=0), pf, pm, ref)


def batch_loads(system: LatticeSystem, onset_control_mps, onset_force_mps, rho_kgpm3, ref_point_m, panels=None):
    """Total force (N, 3), N, and moment about ``ref_point_m`` (N, 3), N m, and circulation (N, n)
    for N onsets at once: control points (N, n, 3), force points (N, n, 3, 3). Body axes.

    ``panels``, a boolean (n,) mask, sums the loads of those panels only (e.g. the fin's); the
    circulation is always the whole lattice's.
    """
    gamma = system.circulation(onset_control_mps)
    onset_force = np.asarray(onset_force_mps, float)
    if not np.all(np.isfinite(onset_force)):
        raise ValueError("onset velocities must be finite")
    f_leg = leg_forces(system, gamma, onset_force, rho_kgpm3)
    arm = system.lattice.force_points_m - np.asarray(ref_point_m, float)
    m_leg = cross3(arm, f_leg)
    if panels is not None:
        f_leg, m_leg = f_leg[..., panels, :, :], m_leg[..., panels, :, :]
    return f_leg.sum(axis=(-3, -2)), m_leg.sum(axis=(-3, -2)), gamma


def stability_axes(alpha_rad):
    """Rotation (3, 3) taking body-axis vectors to stability axes (turned by alpha about y)."""
    ca, sa = np.cos(alpha_rad), np.sin(alpha_rad)
    return np.array([[ca, 0.0, sa], [0.0, 1.0, 0.0], [-sa, 0.0, ca]])


def stability_coefficients(loads: Loads, q_Pa, S_m2, b_m, c_m, alpha_rad=0.0):
    """CL, CD, CY, Cl, Cm, Cn in stability axes (AVL's and the usual flight-mechanics signs)."""
    R = stability_axes(alpha_rad)
    F = R @ loads.force_N
    M = R @ loads.moment_Nm
    qS = q_Pa * S_m2
    return {
        "CL": -F[2] / qS,
        "CD": -F[0] / qS,
        "CY": F[1] / qS,
        "Cl": M[0] / (qS * b_m),
        "Cm": M[1] / (qS * c_m),
        "Cn": M[2] / (qS * b_m),
    }
