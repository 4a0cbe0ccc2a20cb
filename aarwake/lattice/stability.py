"""Steady flight of a lattice and its stability-axis derivatives (AVL's definitions).

Rates are in stability axes and non-dimensional as AVL gives them: p b / 2V, q c / 2V,
r b / 2V; derivatives are per radian. They are central differences of fully solved
lattices (the lattice is linear in the onset, so the differences are exact to round-off
for the rates; alpha and beta derivatives carry the small non-linearity of the rotation).
"""

from __future__ import annotations

import numpy as np

from .forces import compute_loads, stability_axes, stability_coefficients
from .geometry import Aircraft
from .panels import FILE_TO_BODY
from .system import LatticeSystem, freestream_onset, rotation_onset

__all__ = ["flight_coefficients", "stability_derivatives"]


def flight_coefficients(
    system: LatticeSystem,
    aircraft: Aircraft,
    alpha_rad,
    beta_rad=0.0,
    rates_hat=(0.0, 0.0, 0.0),
    V_mps=1.0,
    rho_kgpm3=1.0,
):
    """Coefficients (stability axes, about the aircraft's reference point) in steady flight.

    ``rates_hat`` = (p b/2V, q c/2V, r b/2V) in stability axes.
    """
    lat = system.lattice
    ref = FILE_TO_BODY @ np.asarray(aircraft.ref_point_m, float)
    ph, qh, rh = rates_hat
    omega_s = np.array(
        [ph * 2 * V_mps / aircraft.b_ref_m, qh * 2 * V_mps / aircraft.c_ref_m, rh * 2 * V_mps / aircraft.b_ref_m]
    )
    omega_b = stability_axes(alpha_rad).T @ omega_s
    v_inf = freestream_onset(V_mps, alpha_rad, beta_rad)
    solved = system.solve(v_inf + rotation_onset(omega_b, lat.control_m, ref))
    fp = lat.force_points_m
    loads = compute_loads(solved, v_inf + rotation_onset(omega_b, fp, ref), rho_kgpm3, ref)
    q = 0.5 * rho_kgpm3 * V_mps**2
    return stability_coefficients(loads, q, aircraft.S_ref_m2, aircraft.b_ref_m, aircraft.c_ref_m, alpha_rad)


def stability_derivatives(system: LatticeSystem, aircraft: Aircraft, alpha_rad, beta_rad=0.0, step=1e-4):
    """Derivatives of CL, CY, Cl, Cm, Cn w.r.t. alpha, beta (per rad) and p, q, r hat."""
    names = ("CL", "CY", "Cl", "Cm", "Cn")
    out = {}

    def diff(kw_plus, kw_minus, label):
        cp = flight_coefficients(system, aircraft, **kw_plus)
        cm = flight_coefficients(system, aircraft, **kw_minus)
        for n in names:
            out[f"{n}{label}"] = (cp[n] - cm[n]) / (2 * step)

    base = dict(alpha_rad=alpha_rad, beta_rad=beta_rad)
    diff(dict(base, alpha_rad=alpha_rad + step), dict(base, alpha_rad=alpha_rad - step), "a")
    diff(dict(base, beta_rad=beta_rad + step), dict(base, beta_rad=beta_rad - step), "b")
    for k, label in enumerate("pqr"):
        rp = [0.0, 0.0, 0.0]
        rm = [0.0, 0.0, 0.0]
        rp[k], rm[k] = step, -step
        diff(dict(base, rates_hat=tuple(rp)), dict(base, rates_hat=tuple(rm)), label)
    return out
