"""Loads on the lattice: Kutta-Joukowski on every on-surface vortex leg, and coefficients.

Each horseshoe's bound leg and its two trailing legs on the surface (te_a -> a, b -> te_b)
carry the force rho * Gamma * (V x l), with V the local velocity at the leg's mid-point:
onset plus the velocity all horseshoes induce there (Prandtl-Glauert corrected). The
trailing legs matter in sideslip and rotation (side force, rolling moment); the free legs
off the surface carry no load. Forces and moments are in body axes (x forward, y starboard,
z down); moments are about a reference point given in body axes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .system import SolvedLattice

__all__ = ["Loads", "compute_loads", "stability_axes", "stability_coefficients"]


@dataclass(frozen=True)
class Loads:
    """Aerodynamic loads, body axes: total force (N) and moment (N m) about ``ref_point_m``."""

    force_N: np.ndarray           # (3,)
    moment_Nm: np.ndarray         # (3,)
    panel_force_N: np.ndarray     # (n, 3) per horseshoe (its three on-surface legs)
    panel_moment_Nm: np.ndarray   # (n, 3) per horseshoe, about ref_point_m
    ref_point_m: np.ndarray       # (3,) body axes

    def subset(self, mask):
        """Loads of the panels selected by a boolean mask (e.g. ``lattice.mask('fin')``)."""
        return Loads(self.panel_force_N[mask].sum(axis=0), self.panel_moment_Nm[mask].sum(axis=0),
                     self.panel_force_N[mask], self.panel_moment_Nm[mask], self.ref_point_m)


def compute_loads(solved: SolvedLattice, onset_force_mps, rho_kgpm3, ref_point_m) -> Loads:
    """Loads for a solved lattice; ``onset_force_mps`` (n, 3, 3) or (3,) at ``lattice.force_points_m``."""
    lat = solved.lattice
    seg = lat.surface_segments()                       # (n, 3, 2, 3)
    mid = seg.mean(axis=2)                             # (n, 3, 3)
    dl = seg[:, :, 1] - seg[:, :, 0]                   # (n, 3, 3)
    onset = np.broadcast_to(np.asarray(onset_force_mps, float), mid.shape)
    v_local = onset + solved.system.induced_velocity(mid.reshape(-1, 3), solved.gamma_m2ps).reshape(mid.shape)
    f_leg = rho_kgpm3 * solved.gamma_m2ps[:, None, None] * np.cross(v_local, dl)
    ref = np.asarray(ref_point_m, float)
    m_leg = np.cross(mid - ref, f_leg)
    pf, pm = f_leg.sum(axis=1), m_leg.sum(axis=1)
    return Loads(pf.sum(axis=0), pm.sum(axis=0), pf, pm, ref)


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
    return {"CL": -F[2] / qS, "CD": -F[0] / qS, "CY": F[1] / qS,
            "Cl": M[0] / (qS * b_m), "Cm": M[1] / (qS * c_m), "Cn": M[2] / (qS * b_m)}
