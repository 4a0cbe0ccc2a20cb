"""Etkin's single-point receiver model: wake velocity and equivalent rates at the receiver's CG.

Path of a sample: receiver CG position in tanker axes -> table interpolation (tanker axes,
velocity / V_ref and gradient / V_ref) -> scaling by the tanker's true airspeed -> L_RT
transform to receiver axes (:mod:`aarwake.runtime.frames`) -> the equivalent rates below. numpy only:
the FMU runs exactly this code.

Equivalent rates (receiver axes, rad/s), with G[i, j] = d v_j / d x_i (docs/conventions.md):

    P1w =  dW_w/dy = G[1, 2]    wing and tailplane (rolling moment)
    P2w = -dV_w/dz = -G[2, 1]   fin (side force, yawing moment)
    Q_w = -dW_w/dx = -G[0, 2]   all surfaces
    R1w = -dU_w/dy = -G[1, 0]   wing and tailplane (rolling moment)
    R2w =  dV_w/dx = G[0, 1]    fin (side force, yawing moment)

The note's eq. (5) prints P2w = +dV_w/dz; with z down that fails the solid-body check (air
turning as v = Omega x r must give every rate equal to Omega's component), so the sign above
is used, as docs/conventions.md fixes. The receiver's effective rates are P - P_w, Q - Q_w, R - R_w.
"""

from __future__ import annotations

import operator
from dataclasses import dataclass

import numpy as np

from .frames import dcm_receiver_from_tanker, dcm_rows, gradient_to_receiver, to_receiver_point, velocity_to_receiver

__all__ = [
    "EquivalentRates",
    "equivalent_rates",
    "SinglePointSample",
    "single_point",
    "POINT_OUTPUTS",
    "POINT_FIELDS",
    "single_point_floats",
]


@dataclass(frozen=True)
class EquivalentRates:
    """Etkin's equivalent wake rates in receiver axes, rad/s, each of shape (...)."""

    p1_radps: np.ndarray
    p2_radps: np.ndarray
    q_radps: np.ndarray
    r1_radps: np.ndarray
    r2_radps: np.ndarray


#: (i, j, sign) of P1w, P2w, Q_w, R1w, R2w = sign * G[i, j]: the one place the signs are written
_RATE_TERMS = ((1, 2, 1.0), (2, 1, -1.0), (0, 2, -1.0), (1, 0, -1.0), (0, 1, 1.0))
#: the same as the indices into G flattened row by row (one itemgetter) and the signs
_RATE_ITEMS = operator.itemgetter(*(3 * i + j for i, j, _ in _RATE_TERMS))
_RATE_SIGNS = tuple(sign for _, _, sign in _RATE_TERMS)


def equivalent_rates(gradient_R_per_s) -> EquivalentRates:
    """Equivalent rates from the wake velocity gradient in receiver axes (..., 3, 3), 1/s."""
    G = np.asarray(gradient_R_per_s, dtype=float)
    return EquivalentRates(*(sign * G[..., i, j] for i, j, sign in _RATE_TERMS))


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

    ``table`` is a :class:`aarwake.runtime.table.WakeTable`; ``V_tanker_mps`` defaults to the table's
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


#: the order of :func:`single_point_floats`' outputs (the FMU's Real output names)
POINT_OUTPUTS = ("u_w", "v_w", "w_w", "p_w", "p2_w", "q_w", "r_w", "r2_w", "u_wT", "v_wT", "w_wT")
#: every output of the FMU (docs/conventions.md): the Reals above and the Boolean in_table
POINT_FIELDS = POINT_OUTPUTS + ("in_table",)


def single_point_floats(table, x_m, y_m, z_m, phi_rad, theta_rad, psi_rad, V_tanker_mps):
    """:func:`single_point` for one position and attitude, floats in and out: the FMU's step.

    The same rate signs as :func:`single_point`; the table's one-point interpolation and the
    frames' one-point transform (the same formulas as the array ones, on floats), on a path that costs a
    few microseconds. Returns (outputs, in_table): ``outputs`` is a list of floats in the order of
    :data:`POINT_OUTPUTS`: wake velocity in receiver axes (m/s), the equivalent rates P1w, P2w,
    Q_w, R1w, R2w (rad/s), wake velocity in tanker axes (m/s).
    """
    values, inside = table.interpolate_point(x_m, y_m, z_m, V_tanker_mps)
    velocity_gradient_T = values.tolist()
    velocity_R, gradient_R = to_receiver_point(dcm_rows(phi_rad, theta_rad, psi_rad), velocity_gradient_T)
    return [*velocity_R, *map(operator.mul, _RATE_SIGNS, _RATE_ITEMS(gradient_R)), *velocity_gradient_T[:3]], inside
