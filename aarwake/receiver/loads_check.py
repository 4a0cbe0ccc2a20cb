"""The loads model on the accuracy study's map: agreement with the kernel-sum lattice, and coverage.

:func:`map_agreement` takes the study's positions and trimmed pitches (``docs/accuracy/study.csv``,
the exact model's ``theta_deg_exact``), evaluates at each the loads model
(:func:`aarwake.runtime.loads.wake_increments`, what the FMU runs) and the lattice fed the
kernel-sum wake (:class:`aarwake.receiver.trim.ExactWake`) at the same attitude, and reports
the percentiles of the coefficient differences in three groups: every lattice point inside the
grid and at least two smoothing lengths from every segment; inside but near a vortex core; and
poking out of the grid. :func:`coverage` says how far a receiver's lattice reaches.
"""

from __future__ import annotations

import csv

import numpy as np

from ..runtime.loads import LOADS_OUTPUTS, VelocityLookup, wake_increments
from ..tanker.accuracy import min_distance_to_segments
from .loads_model import receiver_lattice
from .model import Receiver, attitude_dcm, flight_condition
from .regions import CRITERION_CL
from .trim import ExactWake, NoWake

__all__ = ["map_agreement", "coverage", "single_point_increments", "COMPARED"]

#: the FMU outputs compared with the kernel-sum lattice
COMPARED = ("dC_Y", "dC_l", "dC_m", "dC_n")


def _read_map(study_csv):
    with open(study_csv, newline="") as fh:
        rows = list(csv.DictReader(fh))
    pos = np.array([[float(r["x_m"]), float(r["y_m"]), float(r["z_m"])] for r in rows])
    theta = np.radians([float(r["theta_deg_exact"]) for r in rows])
    return pos, theta


def map_agreement(table, receiver_path, study_csv) -> dict:
    """Differences loads model - kernel-sum lattice on the study's map (see the module docstring).

    Returns {"groups": {group: {"n": count, name: {"p50", "p95", "p99", "max"}}}, "max_abs": {name: ...}}
    with ``name`` in :data:`COMPARED`; groups "clear", "near_core" and "outside_grid".
    """
    condition = flight_condition(table)
    receiver = Receiver.from_file(receiver_path, condition.mach)
    lattice = receiver_lattice(receiver)
    lookup = VelocityLookup(table)
    pos, theta = _read_map(study_csv)
    n = pos.shape[0]
    zero = np.zeros(n)
    L = attitude_dcm(zero, theta, zero, n)
    exact = ExactWake(receiver, table, condition.V_mps)
    frozen = exact.sample(pos, L, None)
    F, M, _ = receiver.loads(*exact.onset(frozen, L), condition.rho_kgpm3)
    free = NoWake(receiver, condition.V_mps)
    F0, M0, _ = receiver.loads(*free.onset(free.sample(pos, L, None), L), condition.rho_kgpm3)
    ac = receiver.aircraft
    qS = condition.q_Pa * ac.S_ref_m2
    want = np.column_stack(((F - F0)[:, 1] / qS, (M - M0) / (qS * np.array([ac.b_ref_m, ac.c_ref_m, ac.b_ref_m]))))
    got = np.empty_like(want)
    inside = np.empty(n, bool)
    for k in range(n):
        out, inside[k] = wake_increments(
            lattice, lookup, pos[k], 0.0, theta[k], 0.0, np.zeros(3), condition.V_mps, condition.rho_kgpm3
        )
        got[k] = [out[LOADS_OUTPUTS.index(name)] for name in COMPARED]
    points = receiver.points_T_m(pos, L)
    distance = min_distance_to_segments(points.reshape(-1, 3), table.segments_m).reshape(n, -1).min(axis=1)
    near = distance < 2.0 * float(table.meta["delta_m"])
    groups = {"clear": inside & ~near, "near_core": inside & near, "outside_grid": ~inside}
    diff = np.abs(got - want)
    report = {"receiver": ac.name, "positions": n, "groups": {}}
    for group, mask in groups.items():
        entry = {"n": int(mask.sum())}
        if mask.any():
            for j, name in enumerate(COMPARED):
                p50, p95, p99 = np.percentile(diff[mask, j], [50, 95, 99])
                entry[name] = {
                    "p50": float(p50),
                    "p95": float(p95),
                    "p99": float(p99),
                    "max": float(diff[mask, j].max()),
                }
        report["groups"][group] = entry
    report["max_abs"] = {name: float(np.abs(want[:, j]).max()) for j, name in enumerate(COMPARED)}
    return report


def single_point_increments(
    table, receiver_path, positions_T_m, theta_rad=0.0, *, phi_rad=0.0, psi_rad=0.0, body_rate_radps=None
) -> dict:
    """What the single-point model predicts for the wake's increments of the receiver's coefficients.

    The receiver's lattice under the single-point onset (the wake velocity and Etkin's rates at
    the CG, per surface: :class:`aarwake.receiver.trim.SinglePointWake` on the table's own
    numpy model) minus the lattice without the wake, at the same attitude and body rates, for
    CG positions (n, 3), m, tanker axes, attitudes ``phi_rad``, ``theta_rad``, ``psi_rad``
    relative to tanker axes (scalars or (n,)) and body rates ``body_rate_radps`` (p, q, r; (3,)
    or (n, 3), rad/s; None: not turning). Returns {name: (n,) array} for dC_Y, dC_l, dC_m, dC_n
    (on the receiver file's S_ref, b_ref, c_ref), the loads FMU's outputs of the same names.
    """
    from .trim import DirectSinglePoint, SinglePointWake

    condition = flight_condition(table)
    receiver = Receiver.from_file(receiver_path, condition.mach)
    pos = np.asarray(positions_T_m, float).reshape(-1, 3)
    n = pos.shape[0]
    phi, theta, psi = (np.broadcast_to(np.asarray(a, float), (n,)) for a in (phi_rad, theta_rad, psi_rad))
    L = attitude_dcm(phi, theta, psi, n)
    model = SinglePointWake(receiver, DirectSinglePoint(table, condition.V_mps), condition.V_mps)
    onset = model.onset(model.sample(pos, L, (phi, theta, psi)), L, body_rate_radps)
    F, M, _ = receiver.loads(*onset, condition.rho_kgpm3)
    free = NoWake(receiver, condition.V_mps)
    F0, M0, _ = receiver.loads(*free.onset(free.sample(pos, L, None), L, body_rate_radps), condition.rho_kgpm3)
    ac = receiver.aircraft
    qS = condition.q_Pa * ac.S_ref_m2
    dM = (M - M0) / (qS * np.array([ac.b_ref_m, ac.c_ref_m, ac.b_ref_m]))
    return {"dC_Y": (F - F0)[:, 1] / qS, "dC_l": dM[:, 0], "dC_m": dM[:, 1], "dC_n": dM[:, 2]}


def coverage(table, receiver_path, scale=1.0, theta_rad=0.05) -> dict:
    """How far the receiver's lattice reaches at the grid's edges: the CG positions it fits in, m.

    For the receiver at pitch ``theta_rad``, level, the lattice's extent about its CG; the CG
    ranges over which every point is inside the grid follow (tanker axes).
    """
    condition = flight_condition(table)
    receiver = Receiver.from_file(receiver_path, condition.mach, scale=scale)
    r_T = receiver.points_T_m(np.zeros((1, 3)), attitude_dcm(0.0, theta_rad, 0.0, 1))[0]
    lo, hi = r_T.min(axis=0), r_T.max(axis=0)
    bounds = table.bounds_m
    return {
        "receiver": receiver.aircraft.name,
        "span_m": receiver.span_m,
        "extent_T_m": [[float(a), float(b)] for a, b in zip(lo, hi)],
        "cg_range_T_m": [[float(b[0] - a), float(b[1] - c)] for b, a, c in zip(bounds, lo, hi)],
        "grid_T_m": [list(b) for b in bounds],
    }


def trimmed_map(table, receiver_path, study_csv, criterion=CRITERION_CL) -> dict:
    """The study's map trimmed with the exact-in-table model (the loads FMU's), against the exact trim.

    Each position of ``study_csv`` is trimmed (:func:`aarwake.receiver.trim.trim`, lift = weight,
    bank and yaw zero) with :class:`aarwake.receiver.trim.TableWake` on ``table``, from the exact
    model's trimmed pitch; its Cl is compared with the study's ``Cl_exact``. Returns, per region
    of the study's ``region`` column and for all: positions, those with |dCl| over
    ``criterion``, max |dCl|, max |dtheta| (deg), and how many had a lattice point outside the grid.
    """
    from .trim import TableWake, trim

    condition = flight_condition(table)
    receiver = Receiver.from_file(receiver_path, condition.mach)
    with open(study_csv, newline="") as fh:
        rows = list(csv.DictReader(fh))
    pos = np.array([[float(r["x_m"]), float(r["y_m"]), float(r["z_m"])] for r in rows])
    theta_exact = np.radians([float(r["theta_deg_exact"]) for r in rows])
    cl_exact = np.array([float(r["Cl_exact"]) for r in rows])
    regions = np.array([r["region"] for r in rows])
    model = TableWake(receiver, table, condition.V_mps)
    result = trim(receiver, model, pos, condition.rho_kgpm3, condition.q_Pa, theta0_rad=theta_exact)
    dcl = np.abs(result.coefficients["Cl"] - cl_exact)
    dtheta = np.degrees(np.abs(result.theta_rad - theta_exact))
    report = {"receiver": receiver.aircraft.name, "table": str(table.source), "criterion": criterion, "regions": {}}
    for region in [*dict.fromkeys(regions), "all"]:
        mask = np.ones(len(rows), bool) if region == "all" else regions == region
        report["regions"][region] = {
            "positions": int(mask.sum()),
            "over": int((dcl[mask] > criterion).sum()),
            "max_abs_dCl": float(dcl[mask].max()),
            "max_abs_dtheta_deg": float(dtheta[mask].max()),
            "outside_grid": int((~model.inside[mask]).sum()),
        }
    report["Cl_loads"] = [float(v) for v in result.coefficients["Cl"]]
    report["outside_grid"] = [bool(v) for v in ~model.inside]
    return report


def span_ratio_map(table, receiver_path, positions_T_m, span_ratios, criterion=CRITERION_CL) -> list:
    """The span-ratio map trimmed with the exact model and with the exact-in-table model.

    At CG positions (n, 3), m, tanker axes (the study's span-ratio map:
    :func:`aarwake.receiver.study.map_positions` of its settings), geometrically similar
    receivers of the given span ratios (mass scaled with the area). Both trims use ``table``:
    its segments for the exact model, its grid for the loads model. One row per ratio: positions,
    those over ``criterion`` in |dCl| (loads - exact), max |dCl|, max |dtheta| (deg), positions
    with a lattice point outside the grid.
    """
    from .trim import ExactWake, TableWake, trim

    condition = flight_condition(table)
    pos = np.asarray(positions_T_m, float).reshape(-1, 3)
    base = Receiver.from_file(receiver_path, condition.mach)
    rows = []
    for ratio in span_ratios:
        scale = ratio * table.span_m / base.span_m
        receiver = Receiver.from_file(receiver_path, condition.mach, scale=scale)
        exact = trim(receiver, ExactWake(receiver, table, condition.V_mps), pos, condition.rho_kgpm3, condition.q_Pa)
        model = TableWake(receiver, table, condition.V_mps)
        loads = trim(receiver, model, pos, condition.rho_kgpm3, condition.q_Pa, theta0_rad=exact.theta_rad)
        dcl = np.abs(loads.coefficients["Cl"] - exact.coefficients["Cl"])
        rows.append(
            {
                "span_ratio": float(ratio),
                "span_m": receiver.span_m,
                "positions": int(pos.shape[0]),
                "over": int((dcl > criterion).sum()),
                "max_abs_dCl": float(dcl.max()),
                "max_abs_dtheta_deg": float(np.degrees(np.abs(loads.theta_rad - exact.theta_rad)).max()),
                "outside_grid": int((~model.inside).sum()),
                "max_abs_Cl_exact": float(np.abs(exact.coefficients["Cl"]).max()),
            }
        )
    return rows
