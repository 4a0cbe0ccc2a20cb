"""The study's map trimmed with the native (C) loads FMU gives docs/accuracy.md's loads column.

The study's loads column (docs/accuracy/study.json ``loads_model``, written by ``aarwake study``)
is the map of docs/accuracy/study.csv trimmed with the loads FMU's model in Python
(:func:`aarwake.receiver.loads_check.trimmed_map`: the Tornado's lattice in the shipped wide
table, lift = weight, wings level, no yaw, no rates). Here the same trim gives each position's
pitch, the native AARWakeLoadsNative FMU built on the same table and receiver is driven at those
attitudes (FMI 2.0, fmpy). Its dC_l (the whole rolling moment there: without the wake the
symmetric receiver, wings level, has none) is the runtime loads model's (aarwake/runtime/loads.py)
at the same attitudes to the parity rule, and the trim's own Cl to the trim's tolerance (the
trim's Cl is of the wake sampled at its previous pitch iterate: 9e-11 apart at most here); per
region the count over the 0.001 criterion against the exact model's Cl is the recorded one and
the largest |dCl| the recorded one to 1e-12.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from aarwake.fly.master import native_build_possible
from aarwake.fmus.drive import FmuSession
from aarwake.fmus.native_loads import build_native_loads_fmu
from aarwake.receiver.model import Receiver, flight_condition
from aarwake.receiver.regions import CRITERION_CL
from aarwake.receiver.trim import TableWake, trim
from aarwake.runtime.table import load_table
from aarwake.shipped import default_receiver_path, wide_table_path

STUDY = Path(__file__).resolve().parent.parent / "docs" / "accuracy"

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not native_build_possible(), reason="no C compiler for the native loads FMU"),
    pytest.mark.skipif(not wide_table_path().is_file(), reason="the shipped wide table is not here (LFS data)"),
]


def native_map(tmp_path):
    """(the study's rows, the trim's result, the native FMU's dC_l at the trimmed attitudes, the study.json record)."""
    table = load_table(wide_table_path())
    condition = flight_condition(table)
    receiver = Receiver.from_file(default_receiver_path(), condition.mach)
    with open(STUDY / "study.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    pos = np.array([[float(r["x_m"]), float(r["y_m"]), float(r["z_m"])] for r in rows])
    theta_exact = np.radians([float(r["theta_deg_exact"]) for r in rows])
    result = trim(
        receiver,
        TableWake(receiver, table, condition.V_mps),
        pos,
        condition.rho_kgpm3,
        condition.q_Pa,
        theta0_rad=theta_exact,
    )
    fmu = build_native_loads_fmu(default_receiver_path(), wide_table_path(), tmp_path / "AARWakeLoadsNative.fmu")
    start = {"V_tanker": condition.V_mps, "rho": condition.rho_kgpm3}
    with FmuSession(fmu, start, instance_name="study_map") as session:
        # one instance stepping from position to position (its lookup keeps the last cells: any order works)
        out = session.run({"x": pos[:, 0], "y": pos[:, 1], "z": pos[:, 2], "theta": result.theta_rad})
    recorded = json.loads((STUDY / "study.json").read_text())["loads_model"]
    return rows, result, out, recorded


def runtime_dC_l(pos, theta_rad):
    """aarwake/runtime/loads.py's dC_l at the positions, wings level, pitch ``theta_rad``, no yaw or rates."""
    from aarwake.receiver.loads_model import receiver_lattice
    from aarwake.runtime.loads import LOADS_OUTPUTS, VelocityLookup, wake_increments

    table = load_table(wide_table_path())
    condition = flight_condition(table)
    lattice = receiver_lattice(Receiver.from_file(default_receiver_path(), condition.mach))
    lookup = VelocityLookup(table)
    k = LOADS_OUTPUTS.index("dC_l")
    return np.array(
        [
            wake_increments(lattice, lookup, p, 0.0, th, 0.0, (0.0, 0.0, 0.0), condition.V_mps, condition.rho_kgpm3)[0][
                k
            ]
            for p, th in zip(pos, theta_rad)
        ]
    )


def test_the_native_fmu_at_the_trimmed_map_gives_the_studys_loads_column(tmp_path):
    rows, result, out, recorded = native_map(tmp_path)
    runtime_cl = runtime_dC_l(np.array([[float(r[k]) for k in ("x_m", "y_m", "z_m")] for r in rows]), result.theta_rad)
    assert out["in_table"].all()  # the wide table holds every lattice point, as the study says
    # the parity rule for a coefficient (scale 1): the native FMU's dC_l is the runtime loads model's
    assert np.max(np.abs(out["dC_l"] - runtime_cl)) <= max(4 * math.ulp(float(np.max(np.abs(runtime_cl)))), 1e-12)
    # and the trim's Cl to the trim's tolerance on the pitch (a few 1e-11 of Cl)
    assert np.max(np.abs(out["dC_l"] - result.coefficients["Cl"])) <= 1e-9
    dcl = np.abs(out["dC_l"] - np.array([float(r["Cl_exact"]) for r in rows]))
    regions = np.array([r["region"] for r in rows])
    for region, figures in recorded["regions"].items():
        mask = np.ones(len(rows), bool) if region == "all" else regions == region
        assert int(mask.sum()) == figures["positions"], region
        assert int((dcl[mask] > CRITERION_CL).sum()) == figures["over"], region
        # study.json holds the Python trim's figure: the same to the parity rule
        assert abs(float(dcl[mask].max()) - figures["max_abs_dCl"]) <= 1e-12, region
