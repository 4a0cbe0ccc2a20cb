"""Etkin's single-point receiver model: wake velocity and equivalent rates at the receiver's CG.

Path of a sample: receiver CG position in tanker axes -> table interpolation (tanker axes,
velocity / V_ref and gradient / V_ref) -> scaling by the tanker's true airspeed -> L_RT
transform to receiver axes (:mod:`aarwake.frames`) -> the equivalent rates below. numpy only:
the FMU runs exactly this code.

Equivalent rates (receiver axes, rad/s), with G[i, j] = d v_j / d x_i (CONVENTIONS.md):

    P1w =  dW_w/dy = G[1, 2]    wing and tailplane (rolling moment)
    P2w = -dV_w/dz = -G[2, 1]   fin (side force, yawing moment)
    Q_w = -dW_w/dx = -G[0, 2]   all surfaces
    R1w = -dU_w/dy = -G[1, 0]   wing and tailplane (rolling moment)
    R2w =  dV_w/dx = G[0, 1]    fin (side force, yawing moment)

The note's eq. (5) prints P2w = +dV_w/dz; with z down that fails the solid-body check (air
turning as v = Omega x r must give every rate equal to Omega's component), so the sign above
is used, as CONVENTIONS.md fixes. The receiver's effective rates are P - P_w, Q - Q_w, R - R_w.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .frames import dcm_receiver_from_tanker, gradient_to_receiver, velocity_to_receiver

__all__ = ["EquivalentRates", "equivalent_rates", "SinglePointSample", "single_point"]


@dataclass(frozen=True)
class EquivalentRates:
    """Etkin's equivalent wake rates in receiver axes, rad/s, each of shape (...)."""

    p1_radps: np.ndarray
    p2_radps: np.ndarray
    q_radps: np.ndarray
    r1_radps: np.ndarray
    r2_radps: np.ndarray


def equivalent_rates(gradient_R_per_s) -> EquivalentRates:
    """Equivalent rates from the wake velocity gradient in receiver axes (..., 3, 3), 1/s."""
    G = np.asarray(gradient_R_per_s, dtype=float)
    return EquivalentRates(
        p1_radps=G[..., 1, 2],
        p2_radps=-G[..., 2, 1],
        q_radps=-G[..., 0, 2],
        r1_radps=-G[..., 1, 0],
        r2_radps=G[..., 0, 1],
    )


@dataclass(frozen=True)
class SinglePointSample:
    """What the single-point model gives at the receiver CG (arrays over the samples).

    velocity_T_mps: wake velocity in tanker axes (..., 3), m/s
    velocity_R_mps: wake velocity in receiver axes (..., 3), m/s
    gradient_R_per_s: wake velocity gradient in receiver axes (..., 3, 3), G[i, j] = dv_j/dx_i, 1/s
    rates: the equivalent rates, rad/s
    in_table: whether each position lies inside the table's grid
    """

    velocity_T_mps: np.ndarray
    velocity_R_mps: np.ndarray
    gradient_R_per_s: np.ndarray
    rates: EquivalentRates
    in_table: np.ndarray


def single_point(table, position_T_m, phi_rad, theta_rad, psi_rad, V_tanker_mps=None) -> SinglePointSample:
    """Evaluate the single-point model for receiver CG positions (..., 3) in tanker axes, m.

    ``table`` is a :class:`aarwake.table.WakeTable`; ``V_tanker_mps`` defaults to the table's
    V_ref (velocities scale with V_tanker / V_ref at fixed CL and Mach).
    """
    V = table.V_ref_mps if V_tanker_mps is None else float(V_tanker_mps)
    vel_over_V, grad_over_V, inside = table.interpolate(position_T_m)
    velocity_T = vel_over_V * V
    gradient_T = grad_over_V * V
    L_RT = dcm_receiver_from_tanker(phi_rad, theta_rad, psi_rad)
    velocity_R = velocity_to_receiver(L_RT, velocity_T)
    gradient_R = gradient_to_receiver(L_RT, gradient_T)
    return SinglePointSample(
        velocity_T_mps=velocity_T,
        velocity_R_mps=velocity_R,
        gradient_R_per_s=gradient_R,
        rates=equivalent_rates(gradient_R),
        in_table=inside,
    )
