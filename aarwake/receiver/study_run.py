"""The study's run: the map of CG positions, the receiver trimmed at each in the three models, the summary.

Models (:mod:`aarwake.receiver.trim`): ``exact``, the wake's velocity at every lattice point;
``sp``, the single-point model (the FMU's outputs with per-surface rates: wing and tailplane
P1w, Q_w, R1w; fin P2w, Q_w, R2w); ``sp1``, the single-point variant with P1w and R1w on every
surface. :func:`summarise` sorts the differences single point minus exact by the regions of
:mod:`aarwake.receiver.regions`; :func:`span_ratio_study` repeats the map for larger receivers.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import numpy as np

from ..errors import StudyError
from .regions import (
    CRITERION_CL,
    FIN_NEAR_FIELD_SPANS,
    REGIONS,
    WakeFeatures,
    classify,
    feature_distances,
    near_a_vortex,
    region_rule,
)

__all__ = [
    "StudySettings",
    "map_positions",
    "run_map",
    "summarise",
    "span_ratio_study",
    "COEFFS",
    "FIN_COEFFS",
    "MODELS",
]


@dataclass
class StudySettings:
    """What the study computes. Lengths in m, tanker axes; ``x_spans`` in tanker spans behind the apex."""

    x_spans: float = 1.0
    y_max_spans: float = 0.75
    n_y: int = 31
    heights_m: tuple = (-6.0, -4.0, -2.0, 0.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 14.0)
    fig4_heights_m: tuple = (4.0, 6.0, 8.0, 12.0)
    span_ratios: tuple = (0.3, 0.6, 0.91, 1.12)
    span_ratio_n_y: int = 18
    span_ratio_heights_m: tuple = (-4.0, 2.0, 8.0, 14.0)
    single_point: str = "fmu"
    fmu_path: str | None = None
    tol_rad: float = 1e-8

    def validate(self):
        if not (self.n_y >= 2 and self.span_ratio_n_y >= 2):
            raise StudyError(f"n_y and span_ratio_n_y must be >= 2, got {self.n_y}, {self.span_ratio_n_y}")
        if not (self.x_spans > 0 and self.y_max_spans > 0):
            raise StudyError("x_spans and y_max_spans must be > 0 (the map lies behind the tanker, to starboard)")
        if not self.heights_m or not self.span_ratios:
            raise StudyError("heights_m and span_ratios must not be empty")
        if any(not r > 0 for r in self.span_ratios):
            raise StudyError(f"span ratios must be > 0, got {self.span_ratios}")
        if self.single_point not in ("direct", "fmu"):
            raise StudyError(f"single_point must be 'direct' or 'fmu', got {self.single_point!r}")
        return self


def map_positions(table, x_spans, y_max_spans, n_y, heights_m):
    """CG positions (n_y * n_z, 3), tanker axes: x = -x_spans b_T, y from 0 to y_max_spans b_T, z = heights."""
    b = table.span_m
    ys = np.linspace(0.0, y_max_spans * b, int(n_y))
    zs = np.asarray(heights_m, float)
    Y, Z = np.meshgrid(ys, zs, indexing="ij")
    return np.stack((np.full(Y.size, -x_spans * b), Y.ravel(), Z.ravel()), axis=1)


COEFFS = ("CL", "CDi", "CY", "Cl", "Cm", "Cn")
#: the coefficients whose fin part the map records (the single point's per-surface rates differ on the fin only)
FIN_COEFFS = ("CY", "Cn")
MODELS = ("exact", "sp", "sp1")


class _EventCount:
    """A ``progress`` for :func:`aarwake.receiver.trim.trim` that counts its events on another bar's postfix."""

    def __init__(self, bar, label):
        self.bar, self.label, self.n = bar, label, 0

    def update(self, n=1):
        self.n += n
        self.bar.set_postfix_str(f"{self.n} {self.label}")


def run_map(receiver, table, positions_T_m, source, tol_rad=1e-8, progress=True, desc="map"):
    """Trim the receiver at every position in the three models; a dict of (N,) arrays.

    Keys: ``x_m, y_m, z_m``, ``in_table``, ``trimmed`` (all three trims converged), for each model m in (exact, sp, sp1) ``theta_deg_m`` and
    ``<coeff>_m`` for CL, CDi, CY, Cl, Cm, Cn, the fin's part of the side force and yawing
    moment ``CY_fin_m``, ``Cn_fin_m`` (the fin panels' loads alone, in the trimmed state), the
    differences ``d<coeff>_sp`` = sp - exact (and ``_sp1``, and ``dCY_fin_sp`` ...),
    ``dtheta_deg_sp``, and ``timings_s`` (a dict), ``outer_iterations`` (a dict).
    """
    from .model import flight_condition
    from .trim import ExactWake, SinglePointWake, panel_coefficients, trim

    fc = flight_condition(table)
    pos = np.asarray(positions_T_m, float).reshape(-1, 3)
    bar = counter = None
    if progress:
        from tqdm import tqdm

        # the main bar counts the three trims (a total, hence an ETA); the resamplings, an event
        # count with no total known in advance, ride on it as its postfix
        bar = tqdm(
            total=len(MODELS),
            desc=f"{desc}: trims of {len(pos)} positions (models)",
            unit="",
            leave=False,
            file=sys.stderr,
        )
        counter = _EventCount(bar, "trim resamplings")
    out = {"x_m": pos[:, 0], "y_m": pos[:, 1], "z_m": pos[:, 2]}
    timings, iters = {}, {}
    try:
        results, models = {}, {}
        for name, variant in (("sp", "per_surface"), ("sp1", "p1_everywhere")):
            t0 = time.perf_counter()
            models[name] = SinglePointWake(receiver, source, fc.V_mps, variant)
            results[name] = trim(
                receiver,
                models[name],
                pos,
                fc.rho_kgpm3,
                fc.q_Pa,
                tol_rad=tol_rad,
                progress=counter,
                allow_unconverged=True,
            )
            timings[name] = time.perf_counter() - t0
            if bar is not None:
                bar.update(1)
        t0 = time.perf_counter()
        # the single-point pitch is within a fraction of a degree of the exact one: a good start
        models["exact"] = ExactWake(receiver, table, fc.V_mps)
        results["exact"] = trim(
            receiver,
            models["exact"],
            pos,
            fc.rho_kgpm3,
            fc.q_Pa,
            theta0_rad=results["sp"].theta_rad,
            tol_rad=tol_rad,
            progress=counter,
            allow_unconverged=True,
        )
        timings["exact"] = time.perf_counter() - t0
        if bar is not None:
            bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    out["in_table"] = np.asarray(results["sp"].sample["in_table"], bool)
    # a trim that did not settle (a large receiver's single point in a vortex core, where the
    # rates swing with the pitch) is flagged and left out of the statistics
    out["trimmed"] = np.logical_and.reduce([results[m].converged for m in MODELS])
    for name in MODELS:
        r = results[name]
        out[f"theta_deg_{name}"] = np.degrees(r.theta_rad)
        for c in COEFFS:
            out[f"{c}_{name}"] = np.asarray(r.coefficients[c])
        fin = panel_coefficients(receiver, models[name], r, fc.rho_kgpm3, fc.q_Pa, receiver.is_fin)
        for c in FIN_COEFFS:
            out[f"{c}_fin_{name}"] = np.asarray(fin[c])
        iters[name] = r.outer_iterations
    for name in ("sp", "sp1"):
        out[f"dtheta_deg_{name}"] = out[f"theta_deg_{name}"] - out["theta_deg_exact"]
        for c in COEFFS:
            out[f"d{c}_{name}"] = out[f"{c}_{name}"] - out[f"{c}_exact"]
        for c in FIN_COEFFS:
            out[f"d{c}_fin_{name}"] = out[f"{c}_fin_{name}"] - out[f"{c}_fin_exact"]
    out["timings_s"] = timings
    out["outer_iterations"] = iters
    return out


def _stats(a):
    a = np.abs(np.asarray(a, float))
    if a.size == 0:
        return {"max": None, "rms": None, "median": None}
    return {"max": float(a.max()), "rms": float(np.sqrt(np.mean(a * a))), "median": float(np.median(a))}


def summarise(res, features: WakeFeatures, receiver_span_m, criterion=CRITERION_CL):
    """Per region: counts, errors of every coefficient in both variants, and where |dCl| > criterion.

    Also ``side_force_rates``: where the per-surface variant loses to P1w-everywhere in rms over
    the whole map (the positions with the CG within ``FIN_NEAR_FIELD_SPANS`` b_R of the tip
    vortex's centre or within two smoothing lengths of a line vortex), their share of the sum of
    squared errors, and the rms and medians of both variants on either side.
    """
    region = classify(res["y_m"], res["z_m"], features, receiver_span_m)
    dist = feature_distances(res["y_m"], res["z_m"], features)
    out = {
        "criterion_Cl": criterion,
        "receiver_span_m": receiver_span_m,
        "region_rule_spans": region_rule(),
        "regions": {},
    }
    trimmed = np.asarray(res["trimmed"], bool)
    out["n_untrimmed"] = int((~trimmed).sum())
    bad_all = (np.abs(res["dCl_sp"]) > criterion) & trimmed
    for name in REGIONS + ("all",):
        m = (np.ones(region.shape, bool) if name == "all" else region == name) & trimmed
        bad = m & bad_all
        r = {"n_positions": int(m.sum()), "n_over_criterion": int(bad.sum())}
        for c in COEFFS + ("theta_deg",):
            key = "dtheta_deg" if c == "theta_deg" else f"d{c}"
            r[f"{key}_sp"] = _stats(res[f"{key}_sp"][m])
            r[f"{key}_sp1"] = _stats(res[f"{key}_sp1"][m])
        for c in ("CY", "Cn"):
            ref = np.abs(res[f"{c}_exact"][m]).max() if m.any() else 0.0
            r[f"{c}_exact_max"] = float(ref)
            for v in ("sp", "sp1"):
                # error relative to the largest exact value in the region: the note's "up to 30 %"
                r[f"{c}_max_rel_error_{v}"] = float(np.abs(res[f"d{c}_{v}"][m]).max() / ref) if ref > 0 else None
        if bad.any():
            y, z = res["y_m"][bad], res["z_m"][bad]
            r["over_criterion_extent"] = {
                "y_m": [float(y.min()), float(y.max())],
                "z_m": [float(z.min()), float(z.max())],
                "max_distance_from_tip_centre_m": float(dist["tip"][bad].max()),
                "max_distance_from_sheet_m": float(dist["sheet"][bad].max()),
            }
            if features.kink_yz_m is not None:
                yk, zk = features.kink_yz_m
                r["over_criterion_extent"].update(
                    {
                        "max_distance_from_kink_m": float(dist["kink"][bad].max()),
                        "y_minus_kink_m": [float((y - yk).min()), float((y - yk).max())],
                        "z_minus_kink_m": [float((z - zk).min()), float((z - zk).max())],
                    }
                )
        out["regions"][name] = r
    near = near_a_vortex(dist, features, receiver_span_m)
    sf = {
        "near_rule": f"CG within {FIN_NEAR_FIELD_SPANS:g} b_R of the tip vortex's centre or within 2 delta of a "
        "line vortex",
        "n_near": int((near & trimmed).sum()),
    }
    for c in FIN_COEFFS:
        e = {v: np.asarray(res[f"d{c}_{v}"], float) for v in ("sp", "sp1")}
        sq = np.sum(e["sp"][trimmed] ** 2)
        sf[c] = {
            "share_of_sp_sum_of_squares_near": float(np.sum(e["sp"][near & trimmed] ** 2) / sq) if sq > 0 else None
        }
        for side, m in (("near", near & trimmed), ("elsewhere", ~near & trimmed), ("all", trimmed)):
            sf[c][side] = {v: _stats(e[v][m]) for v in e}
            # the fin's part of the error and the split of the squared error: sum(total^2) =
            # sum(fin^2) + sum(rest^2) + 2 sum(fin rest), each as a fraction of it; fin_share is
            # sum(fin total) / sum(total^2) (half the cross term each: fin and rest shares add up
            # to 1, but either can fall outside [0, 1] when the parts cancel)
            for v in e:
                fin = np.asarray(res[f"d{c}_fin_{v}"], float)[m]
                tot = e[v][m]
                rest = tot - fin
                den = float(np.sum(tot * tot))
                sf[c][side][f"{v}_fin"] = _stats(fin)
                sf[c][side][f"{v}_rest"] = _stats(rest)
                part = lambda a, den=den: float(a / den) if den > 0 else None  # noqa: E731
                sf[c][side][f"{v}_fin_share"] = part(np.sum(fin * tot))
                sf[c][side][f"{v}_squared_error_split"] = {
                    "fin": part(np.sum(fin * fin)),
                    "rest": part(np.sum(rest * rest)),
                    "cross": part(2.0 * np.sum(fin * rest)),
                }
    out["side_force_rates"] = sf
    return out


# ---------------------------------------------------------------------------------- span ratio
def span_ratio_study(receiver_path, table, features, source, settings: StudySettings, progress=True):
    """The map (coarser) for geometrically similar receivers of the given span ratios b_R / b_T.

    The mass scales with the area (same wing loading, so the same trimmed lift coefficient).
    Returns a list of rows (dicts): ratio, span, scale, the error statistics over the map and
    per region, the fraction of positions over the criterion.
    """
    from ..lattice import load_aircraft
    from .model import Receiver, flight_condition

    fc = flight_condition(table)
    base = load_aircraft(receiver_path)
    pos = map_positions(
        table, settings.x_spans, settings.y_max_spans, settings.span_ratio_n_y, settings.span_ratio_heights_m
    )
    rows = []
    for ratio in settings.span_ratios:
        scale = ratio * table.span_m / base.b_ref_m
        rec = Receiver.from_file(receiver_path, fc.mach, scale=scale)
        res = run_map(rec, table, pos, source, settings.tol_rad, progress, desc=f"span ratio {ratio:g}")
        summ = summarise(res, features, rec.span_m)
        reg = summ["regions"]
        over = (np.abs(res["dCl_sp"]) > CRITERION_CL)[res["trimmed"]]
        rows.append(
            {
                "span_ratio": float(ratio),
                "span_m": rec.span_m,
                "scale": scale,
                "mass_kg": rec.mass_kg,
                "n_positions": int(pos.shape[0]),
                "n_untrimmed": summ["n_untrimmed"],
                "fraction_over_criterion": float(over.mean()),
                "max_abs_dCl": reg["all"]["dCl_sp"]["max"],
                "median_abs_dCl": reg["all"]["dCl_sp"]["median"],
                "p90_abs_dCl": float(np.percentile(np.abs(res["dCl_sp"][res["trimmed"]]), 90)),
                "max_abs_dCl_clear": reg["clear"]["dCl_sp"]["max"],
                "n_clear": reg["clear"]["n_positions"],
                "rms_dCY": reg["all"]["dCY_sp"]["rms"],
                "rms_dCn": reg["all"]["dCn_sp"]["rms"],
                "max_abs_dtheta_deg": reg["all"]["dtheta_deg_sp"]["max"],
                "max_abs_Cl_exact": float(np.abs(res["Cl_exact"][res["trimmed"]]).max()),
            }
        )
    return rows
