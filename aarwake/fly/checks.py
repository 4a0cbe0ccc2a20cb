"""Physics checks of the coupling that the tests and docs/fly.md run: the first roll acceleration.

:func:`roll_acceleration_check` releases the F-16 hands off near the starboard tip vortex twice
from the same trimmed state, once with the single-point coupling whole and once with its wind
only, and compares the difference in JSBSim's first roll acceleration with what the aircraft's
own rate-damping tables (Clp, Clr, Cnp, Cnr of the stock f16.xml, read and interpolated here)
give for the FMU's equivalent rates, through JSBSim's inertia with its cross product.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np

from .jsbsim_model import jsbsim_root, FT_M
from .master import fly

__all__ = ["rate_table", "roll_acceleration_check"]

_EXPECTED_FACTORS = {"aero/qbar-psf", "metrics/Sw-sqft", "metrics/bw-ft", "aero/bi2vel"}


def rate_table(model, function_name):
    """(alpha_rad, coefficient) of a stock JSBSim rate-derivative function of the form
    qbar S b (b/2V) rate C(alpha): the table, checked to be that form."""
    root = ET.parse(jsbsim_root() / "aircraft" / model / f"{model}.xml").getroot()
    for fn in root.find("aerodynamics").iter("function"):
        if fn.get("name") == function_name:
            product = fn.find("product")
            factors = {e.text.strip() for e in product.findall("property")}
            tables = product.findall("table")
            if not (
                _EXPECTED_FACTORS <= factors
                and len(tables) == 1
                and [v.text.strip() for v in tables[0].findall("independentVar")] == ["aero/alpha-rad"]
            ):
                raise ValueError(f"{model}: {function_name} is not qbar S b (b/2V) rate C(alpha)")
            data = np.array(tables[0].find("tableData").text.split(), float).reshape(-1, 2)
            return data[:, 0], data[:, 1]
    raise ValueError(f"{model}: no function {function_name}")


def roll_acceleration_check(table_path=None, fmu_path=None, position_T_m=None):
    """Measured and predicted first roll acceleration (rad/s^2) of the wake's rates; a dict."""
    kw = dict(table_path=table_path, fmu_path=fmu_path, position_T_m=position_T_m, hold_s=0.0, duration_s=1.0 / 120.0)
    whole = fly("f16", "single-point", "release", **kw)
    wind_only = fly("f16", "single-point", "release", coupling_options=dict(rates=False), **kw)
    row = dict(zip(whole.columns, whole.rows[0]))
    measured = math.radians(row["pdot_degps2"] - dict(zip(wind_only.columns, wind_only.rows[0]))["pdot_degps2"])
    alpha = math.radians(row["alpha_deg"])
    S, b = 300.0 * FT_M**2, 30.0 * FT_M  # f16.xml metrics
    k = row["qbar_Pa"] * S * b * b / (2.0 * row["vt_mps"])
    c = {n: float(np.interp(alpha, *rate_table("f16", f"aero/coefficient/{n}"))) for n in ("Clp", "Clr", "Cnp", "Cnr")}
    # the effective rates are the aircraft's minus the wake's: the wake adds -C * rate_w
    dL = k * (c["Clp"] * -row["p_w_radps"] + c["Clr"] * -row["r_w_radps"])
    dN = k * (c["Cnp"] * -row["p2_w_radps"] + c["Cnr"] * -row["r2_w_radps"])
    Ixx, Iyy, Izz, Ixz = whole.inertia_kgm2
    J = np.array([[Ixx, 0.0, Ixz], [0.0, Iyy, 0.0], [Ixz, 0.0, Izz]])
    predicted = float(np.linalg.solve(J, [dL, 0.0, dN])[0])
    return dict(
        measured_radps2=measured,
        predicted_radps2=predicted,
        p_w_radps=row["p_w_radps"],
        dL_Nm=dL,
        dN_Nm=dN,
        alpha_deg=row["alpha_deg"],
        y_m=row["y_m"],
        z_m=row["z_m"],
        relative_error=abs(measured - predicted) / abs(predicted),
    )
