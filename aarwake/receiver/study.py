"""The note's accuracy study of the single-point model, and its extension to larger receivers.

The receiver (the Tornado of ``aarwake/aircraft/tornado.toml`` by default) is placed one tanker
span behind the tanker's wing apex, zero yaw and bank, on a map of positions over the Oyz plane
from the centreline to beyond the tanker's wing tip at several heights. At every position it
is trimmed (pitch, controls neutral, lift = weight; :mod:`aarwake.receiver.trim`) in three models:

- ``exact``: the wake's velocity at every lattice point (:mod:`aarwake.receiver`);
- ``sp``: the single-point model, the FMU's outputs with per-surface rates (wing and tailplane
  P1w, Q_w, R1w; fin P2w, Q_w, R2w);
- ``sp1``: the single-point variant with P1w and R1w on every surface.

and CL, CDi, CY, Cl, Cm, Cn and the pitch are recorded with the differences single point
minus exact. The wake's features are read from the table's own segments (:func:`wake_features`):
the starboard tip vortex's centre in the map's plane and the line vortex shed at the trailing
edge's kink, followed to that plane. Positions are classed (:func:`classify`), in this order, as

- ``tip``:   within ``TIP_RADIUS_SPANS`` (1) receiver span of the tip vortex's centre;
- ``kink``:  within ``KINK_RADIUS_SPANS`` (0.3) receiver span of the kink's line vortex;
- ``sheet``: the CG within ``SHEET_HALF_THICKNESS_SPANS`` (0.1) receiver span of the vortex sheet
  (the polyline of the line vortices' crossings);
- ``clear``: everything else, where the note's criterion |dCl| <= 0.001 is expected to hold.

The three sizes are measured (docs/accuracy.md): the kink disc holds every over-criterion
position that a control table without the kink clears; the sheet band holds those that the
control also fails, whose CG lay within 0.044 receiver span of the sheet.

:func:`run_study` writes ``study.csv`` (one row per position), ``study.json`` (settings, wake
features, region extents and the summary), ``span_ratio.csv`` and the plots ``fig4_rolling_moment.png``
(the note's Fig. 4), ``dCl_map.png`` (|dCl| against the 0.001 criterion, regions drawn) and
``span_ratio.png``. Its command line is ``aarwake study`` (:mod:`aarwake.cli`).
"""

from __future__ import annotations

import csv
import io
import json
import math
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..files import atomic_output
from ..tanker.layout import line_vortices
from ..errors import StudyError

__all__ = [
    "WakeFeatures",
    "wake_features",
    "StudySettings",
    "map_positions",
    "run_map",
    "classify",
    "feature_distances",
    "near_a_vortex",
    "summarise",
    "span_ratio_study",
    "run_study",
    "plot_study",
    "CRITERION_CL",
    "TIP_RADIUS_SPANS",
    "KINK_RADIUS_SPANS",
    "SHEET_HALF_THICKNESS_SPANS",
    "FIN_NEAR_FIELD_SPANS",
]

#: the note's acceptable rolling-moment error (about 3 deg/s of steady roll for the Tornado)
CRITERION_CL = 0.001

# The regions' sizes in receiver spans b_R (measured on the Tornado behind the VC10 and a control
# VC10 with a straight trailing edge, docs/accuracy.md): the note's one span around the tip
# vortex; around the kink's line vortex the farthest position over the criterion that the
# control clears lies 0.284 b_R away; the control's sheet-only failures have the CG within
# 0.044 b_R of the sheet, and the control's next positions out (0.106 b_R) pass.
TIP_RADIUS_SPANS = 1.0
KINK_RADIUS_SPANS = 0.3
SHEET_HALF_THICKNESS_SPANS = 0.1
#: Within this many b_R of the tip vortex's centre the fin (up to 0.27 b_R above the Tornado's
#: CG) reaches as far from the CG as the vortex is: the side-force rates' exception (summarise)
FIN_NEAR_FIELD_SPANS = 0.3


# ---------------------------------------------------------------------------------- wake features
@dataclass(frozen=True)
class WakeFeatures:
    """Where the table's wake is in the plane x = ``x_T_m`` (tanker axes, m), starboard side.

    ``line_vortices_yz_m`` (n_f, 2): every line vortex's crossing of the plane, port to starboard
    at the trailing edge; ``tip_centre_yz_m``: the starboard tip vortex's centre (centroid of
    the streamwise vorticity above half its peak); ``kink_te_y_m``: the spanwise position of
    the trailing-edge kink (where the trailing edge's sweep changes); ``kink_yz_m``: the line
    vortex shed there, in the plane (both None, ``kink_index`` -1, for a trailing edge without a
    kink, whose sweep changes by less than :data:`KINK_MIN_SLOPE_CHANGE`); ``delta_m``: the wake's smoothing length (the table's).
    """

    x_T_m: float
    line_vortices_yz_m: np.ndarray
    line_vortex_gamma_m2ps: np.ndarray
    tip_centre_yz_m: tuple
    tip_line_vortex_yz_m: tuple
    kink_te_y_m: float
    kink_yz_m: tuple
    kink_index: int
    delta_m: float

    def as_dict(self):
        return {
            "x_T_m": self.x_T_m,
            "tip_centre_yz_m": list(self.tip_centre_yz_m),
            "tip_line_vortex_yz_m": list(self.tip_line_vortex_yz_m),
            "kink_te_y_m": self.kink_te_y_m,
            "kink_yz_m": None if self.kink_yz_m is None else list(self.kink_yz_m),
            "n_line_vortices": int(self.line_vortices_yz_m.shape[0]),
            "delta_m": self.delta_m,
        }


#: the smallest change of the trailing edge's dx/dy between neighbouring strip edges that counts
#: as a kink (the VC10's is 0.46; a straight trailing edge shows round-off, 2.4e-15 for the control)
KINK_MIN_SLOPE_CHANGE = 1e-6


def _crossing(pts, x0):
    """(n_f, 2) y, z where each line vortex (x decreasing along the rows) crosses x = x0."""
    out = np.empty((pts.shape[1], 2))
    for f in range(pts.shape[1]):
        x = pts[:, f, 0]
        if not (x[-1] <= x0 <= x[0]):
            raise StudyError(f"the plane x = {x0:.2f} m is outside the marched wake ({x[-1]:.1f} to {x[0]:.1f} m)")
        out[f, 0] = np.interp(x0, x[::-1], pts[::-1, f, 1])
        out[f, 1] = np.interp(x0, x[::-1], pts[::-1, f, 2])
    return out


def wake_features(table, x_T_m=None, box_m=None, h_m=None) -> WakeFeatures:
    """The tip-vortex centre and the kink's line vortex in the plane x = ``x_T_m`` (default: one span behind).

    The tip-vortex centre is the centroid of the streamwise vorticity omega_x = dW/dy - dV/dz
    (the kernel's analytic gradient over the table's segments) where it exceeds half its peak,
    in a box of half-width ``box_m`` (default 0.1 tanker span) around the starboard tip's line
    vortex, sampled every ``h_m`` (default delta / 3).
    """
    from ..kernel import induced_velocity_gradient  # numba: lazy, so the CLI's --help can read StudySettings

    b = table.span_m
    x0 = -b if x_T_m is None else float(x_T_m)
    lines = line_vortices(table)
    pts, gamma = lines.points_T_m, lines.gamma_m2ps
    cross = _crossing(pts, x0)
    te = pts[0]
    st = np.flatnonzero(te[:, 1] > 1e-9)
    st = st[np.argsort(te[st, 1])]
    # the kink: the largest change of trailing-edge sweep between neighbouring strip edges, if
    # there is one (a straight trailing edge has only round-off there)
    ys, xs = te[st, 1], te[st, 0]
    slope = np.diff(xs) / np.diff(ys)
    dslope = np.abs(np.diff(slope))
    kink = int(st[int(np.argmax(dslope)) + 1]) if dslope.size and dslope.max() >= KINK_MIN_SLOPE_CHANGE else -1
    tip = int(st[-1])
    delta = float(table.meta["delta_m"])
    box = 0.1 * b if box_m is None else float(box_m)
    h = delta / 3.0 if h_m is None else float(h_m)
    yc, zc = cross[tip]
    gy = np.arange(yc - box, yc + box + 0.5 * h, h)
    gz = np.arange(zc - box, zc + box + 0.5 * h, h)
    Y, Z = np.meshgrid(gy, gz, indexing="ij")
    P = np.stack((np.full(Y.size, x0), Y.ravel(), Z.ravel()), axis=1)
    _, G = induced_velocity_gradient(P, table.segments_m, np.asarray(table.gamma_m, float) * table.V_ref_mps, delta)
    omega = G[:, 1, 2] - G[:, 2, 1]
    omega = omega * np.sign(omega[np.argmax(np.abs(omega))])
    core = omega >= 0.5 * omega.max()
    centre = (float(np.average(P[core, 1], weights=omega[core])), float(np.average(P[core, 2], weights=omega[core])))
    if kink < 0:
        return WakeFeatures(x0, cross, gamma, centre, (float(yc), float(zc)), None, None, -1, delta)
    return WakeFeatures(
        x0,
        cross,
        gamma,
        centre,
        (float(yc), float(zc)),
        float(te[kink, 1]),
        (float(cross[kink, 0]), float(cross[kink, 1])),
        kink,
        delta,
    )


# ---------------------------------------------------------------------------------- the map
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


# ---------------------------------------------------------------------------------- regions
def _polyline_distance(p, line):
    """Distance (n,) from points p (n, 2) to the polyline through ``line`` (m, 2)."""
    a, ab = line[:-1], np.diff(line, axis=0)
    t = np.clip(
        np.einsum("nmk,mk->nm", p[:, None, :] - a, ab) / np.maximum(np.einsum("mk,mk->m", ab, ab), 1e-300), 0.0, 1.0
    )
    return np.linalg.norm(p[:, None, :] - (a + t[..., None] * ab), axis=-1).min(axis=1)


def feature_distances(y_m, z_m, features: WakeFeatures):
    """Distances (m) of CG positions to the wake's features, each (n,): ``tip`` (the tip vortex's
    centre), ``kink`` (the kink's line vortex), ``sheet`` (the polyline of the starboard line
    vortices' crossings in trailing-edge order, which runs from the centreline through the
    sheet into the rolled-up tip) and ``vortex`` (the nearest single crossing). Port positions
    are mirrored: the wake is symmetric."""
    p = np.stack((np.abs(np.asarray(y_m, float)), np.asarray(z_m, float)), axis=-1).reshape(-1, 2)
    fil = np.asarray(features.line_vortices_yz_m, float)
    starboard = fil[fil.shape[0] // 2 :]  # port to starboard at the trailing edge: the centre one, then outward
    return {
        "tip": np.hypot(*(p - np.asarray(features.tip_centre_yz_m)).T),
        "kink": (
            np.full(p.shape[0], np.inf)
            if features.kink_yz_m is None  # no kink: never near it
            else np.hypot(*(p - np.asarray(features.kink_yz_m)).T)
        ),
        "sheet": _polyline_distance(p, starboard),
        "vortex": np.linalg.norm(p[:, None, :] - starboard, axis=-1).min(axis=1),
    }


def classify(y_m, z_m, features: WakeFeatures, receiver_span_m):
    """Region of each position (array of 'tip', 'kink', 'sheet', 'clear'), see the module docstring."""
    d = feature_distances(y_m, z_m, features)
    tip = d["tip"] < TIP_RADIUS_SPANS * receiver_span_m
    kink = ~tip & (d["kink"] < KINK_RADIUS_SPANS * receiver_span_m)
    sheet = ~tip & ~kink & (d["sheet"] < SHEET_HALF_THICKNESS_SPANS * receiver_span_m)
    return np.where(tip, "tip", np.where(kink, "kink", np.where(sheet, "sheet", "clear")))


REGIONS = ("clear", "tip", "kink", "sheet")


def _region_rule():
    """The regions' sizes in receiver spans, as study.json records them (summary 'region_rule_spans')."""
    return {
        "tip_radius": TIP_RADIUS_SPANS,
        "kink_radius": KINK_RADIUS_SPANS,
        "sheet_half_thickness": SHEET_HALF_THICKNESS_SPANS,
    }


def _stats(a):
    a = np.abs(np.asarray(a, float))
    if a.size == 0:
        return {"max": None, "rms": None, "median": None}
    return {"max": float(a.max()), "rms": float(np.sqrt(np.mean(a * a))), "median": float(np.median(a))}


def near_a_vortex(distances, features: WakeFeatures, receiver_span_m):
    """Boolean mask of the positions where the single point's linear field cannot describe the
    sidewash over the fin: the CG within ``FIN_NEAR_FIELD_SPANS`` b_R of the tip vortex's centre
    or within two smoothing lengths of a line vortex. ``distances`` is :func:`feature_distances`'."""
    return (distances["tip"] < FIN_NEAR_FIELD_SPANS * receiver_span_m) | (distances["vortex"] < 2.0 * features.delta_m)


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
        "region_rule_spans": _region_rule(),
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


# ---------------------------------------------------------------------------------- files
def _atomic_write(path, data: bytes):
    """Write ``data`` to ``path`` atomically (:func:`aarwake.files.atomic_output`); returns the path."""
    with atomic_output(path) as fh:
        fh.write(data)
    return Path(path)


def _csv_bytes(rows, columns):
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([("" if r[c] is None else (f"{r[c]:.10g}" if isinstance(r[c], float) else r[c])) for c in columns])
    return buf.getvalue().encode()


def _map_rows(res, region):
    keys = [k for k, v in res.items() if isinstance(v, np.ndarray)]
    n = res["y_m"].shape[0]
    rows = []
    for i in range(n):
        row = {k: (bool(res[k][i]) if res[k].dtype == bool else float(res[k][i])) for k in keys}
        row["region"] = str(region[i])
        rows.append(row)
    return rows, keys + ["region"]


def _savefig(fig, path):
    with atomic_output(path) as fh:
        fig.savefig(fh, format="png", dpi=130)
    return Path(path)


# ---------------------------------------------------------------------------------- plots
def _cell_edges(centres, single_width):
    """Edges (n + 1,) of cells around sorted centres (n,): midpoints inside, half a spacing outside.

    A single centre gets a cell ``single_width`` wide.
    """
    c = np.asarray(centres, float)
    if c.size == 1:
        return c[0] + np.array([-0.5, 0.5]) * single_width
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate(([c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]))


def plot_study(out_dir, fig4_heights_m=None):
    """Draw the study's PNGs from ``study.csv``, ``study.json`` and ``span_ratio.csv`` in ``out_dir``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm
    from matplotlib.patches import Circle

    out_dir = Path(out_dir)
    doc = json.loads((out_dir / "study.json").read_text())
    with open(out_dir / "study.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    col = {}
    for k in rows[0]:
        try:
            col[k] = np.array([float(r[k]) for r in rows])
        except ValueError:  # the region names and the True/False flags
            continue
    trimmed = np.array([r["trimmed"] == "True" for r in rows])
    col = {k: v[trimmed] for k, v in col.items()}
    feat = doc["wake_features"]
    bR = doc["receiver"]["span_m"]
    yc, zc = feat["tip_centre_yz_m"]
    kink = feat.get("kink_yz_m")  # None: a trailing edge without a kink
    heights = doc["settings"]["fig4_heights_m"] if fig4_heights_m is None else fig4_heights_m
    paths = []
    # the third model, the receiver-loads FMU's, where the study ran it (loads_model.csv, same rows)
    loads = None
    if (out_dir / "loads_model.csv").is_file() and "loads_model" in doc:
        with open(out_dir / "loads_model.csv", newline="") as fh:
            loads = np.array([float(r["Cl_loads"]) for r in csv.DictReader(fh)])
        if loads.size != trimmed.size:
            loads = None  # a file of another run
        else:
            loads = loads[trimmed]

    # the note's Fig. 4: rolling moment against y, exact and single point, several heights
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, zh in enumerate(heights):
        m = np.isclose(col["z_m"], zh)
        if not m.any():
            continue
        o = np.argsort(col["y_m"][m])
        c = colours[k % len(colours)]
        ax.plot(col["y_m"][m][o], col["Cl_exact"][m][o], "-", color=c, label=f"z = {zh:g} m, exact")
        ax.plot(col["y_m"][m][o], col["Cl_sp"][m][o], "o--", ms=3, color=c, label=f"z = {zh:g} m, single point")
        if loads is not None:
            ax.plot(col["y_m"][m][o], loads[m][o], "x", ms=5, color=c, label=f"z = {zh:g} m, loads FMU")
    ax.axvline(yc, color="0.4", lw=0.8, ls=":")
    ax.text(yc, ax.get_ylim()[1], " tip vortex", va="top", fontsize=8)
    if kink is not None:
        ax.axvline(kink[0], color="0.4", lw=0.8, ls="-.")
        ax.text(kink[0], ax.get_ylim()[1], " kink", va="top", fontsize=8)
    ax.set_xlabel("y, m (starboard of the tanker's centreline)")
    ax.set_ylabel("rolling moment coefficient Cl")
    ax.set_title(f"{doc['receiver']['name']} one span behind the {doc['table']['tanker']}", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    paths.append(_savefig(fig, out_dir / "fig4_rolling_moment.png"))
    plt.close(fig)

    # |dCl| over the Oyz plane against the 0.001 criterion, with the two regions
    ys, zs = np.unique(col["y_m"]), np.unique(col["z_m"])
    D = np.full((zs.size, ys.size), np.nan)
    iy, iz = np.searchsorted(ys, col["y_m"]), np.searchsorted(zs, col["z_m"])
    D[iz, iy] = np.abs(col["dCl_sp"])
    fig, ax = plt.subplots(figsize=(8, 4.8))
    floor = CRITERION_CL * 1e-2
    # cells centred on the positions (what shading="nearest" draws), built here so that a map of
    # one height or one y still has cells: one receiver span tall or wide
    y_edges, z_edges = _cell_edges(ys, bR), _cell_edges(zs, bR)
    pc = ax.pcolormesh(
        y_edges,
        z_edges,
        np.maximum(D, floor),
        shading="flat",
        cmap="viridis",
        norm=LogNorm(vmin=floor, vmax=max(np.nanmax(D), 10 * CRITERION_CL)),
    )
    fig.colorbar(pc, ax=ax, label="|Cl single point - Cl exact|")
    if min(D.shape) >= 2:  # a contour needs a 2-D map
        ax.contour(ys, zs, D, levels=[CRITERION_CL], colors="w", linewidths=1.5)
    rule = doc["summary"].get("region_rule_spans", _region_rule())  # (results written before it was recorded)
    ax.add_patch(Circle((yc, zc), rule["tip_radius"] * bR, fill=False, ec="r", lw=1.2, ls="--"))
    if kink is not None:
        ax.add_patch(Circle(tuple(kink), rule["kink_radius"] * bR, fill=False, ec="orange", lw=1.2, ls="--"))
    fil = np.asarray(doc["wake_features"]["line_vortices_yz_m"])
    sheet = fil[fil.shape[0] // 2 :]
    # the sheet's band drawn where the sheet is still a sheet (y increasing), before the roll-up
    flat = sheet[: int(np.argmax(np.diff(sheet[:, 0]) <= 0)) + 1] if np.any(np.diff(sheet[:, 0]) <= 0) else sheet
    h = rule["sheet_half_thickness"] * bR
    for sign in (-1.0, 1.0):  # edges, not a fill: a fill vanishes on the colour map
        ax.plot(
            flat[:, 0],
            flat[:, 1] + sign * h,
            color="c",
            lw=1.0,
            ls="--",
            label=f"sheet band: +- {rule['sheet_half_thickness']:g} b_R" if sign > 0 else None,
        )
    st = fil[:, 0] >= 0
    ax.plot(fil[st, 0], fil[st, 1], "k.", ms=2, label="line vortices (table segments)")
    ax.plot([yc], [zc], "r+", ms=10, label=f"tip-vortex centre; circle: {rule['tip_radius']:g} b_R")
    if kink is not None:
        ax.plot(
            [kink[0]],
            [kink[1]],
            "x",
            color="orange",
            ms=8,
            label=f"kink's line vortex; circle: {rule['kink_radius']:g} b_R",
        )
    ax.plot([], [], "w-", label=f"|dCl| = {CRITERION_CL:g}")
    ax.set_xlim(*((y_edges[0], y_edges[-1]) if ys.size == 1 else (ys.min() - 0.5, ys.max() + 0.5)))
    z_lo, z_hi = (z_edges[0], z_edges[-1]) if zs.size == 1 else (zs.min() - 0.5, zs.max() + 0.5)
    ax.set_ylim(z_hi, z_lo)  # z down: keep down down
    ax.set_aspect("equal")
    ax.set_xlabel("y, m")
    ax.set_ylabel("z, m (below the wing apex)")
    ax.set_title("Single-point rolling-moment error, one span behind the tanker", fontsize=9)
    ax.legend(fontsize=7, loc="lower left", facecolor="0.85")
    fig.tight_layout()
    paths.append(_savefig(fig, out_dir / "dCl_map.png"))
    plt.close(fig)

    sr_path = out_dir / "span_ratio.csv"
    # a span_ratio.csv left by an earlier run in the folder is not this study's: study.json
    # records whether this one made it
    if sr_path.exists() and "span_ratio" in doc:
        with open(sr_path, newline="") as fh:
            sr = list(csv.DictReader(fh))
        r = np.array([float(x["span_ratio"]) for x in sr])
        fig, ax = plt.subplots(figsize=(6.5, 4.2))
        ax.semilogy(r, [float(x["max_abs_dCl"]) for x in sr], "o-", label="max |dCl| over the map")
        ax.semilogy(r, [float(x["p90_abs_dCl"]) for x in sr], "d-", label="90th percentile of |dCl|")
        ax.semilogy(r, [float(x["median_abs_dCl"]) for x in sr], "s-", label="median |dCl|")
        ax.axhline(CRITERION_CL, color="k", ls="--", lw=0.8, label=f"criterion {CRITERION_CL:g}")
        ax2 = ax.twinx()
        ax2.plot(r, [100 * float(x["fraction_over_criterion"]) for x in sr], "^:", color="C3")
        ax2.set_ylabel("positions over the criterion, %", color="C3")
        ax2.set_ylim(0, 100)
        ax.set_xlabel("span ratio b_receiver / b_tanker")
        ax.set_ylabel("|Cl single point - Cl exact|")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8, loc="upper left")
        fig.tight_layout()
        paths.append(_savefig(fig, out_dir / "span_ratio.png"))
        plt.close(fig)
    return paths


# ---------------------------------------------------------------------------------- the command
def run_study(
    table_path=None,
    receiver_path=None,
    out_dir="study",
    settings: StudySettings | None = None,
    span_ratio=True,
    plots=True,
    progress=True,
    loads_model=True,
):
    """Run the study and write its files to ``out_dir``; returns the summary dict (also in study.json).

    ``table_path`` defaults to the shipped VC10 table, ``receiver_path`` to the shipped Tornado.
    ``loads_model``: also trim every position with the third model, the receiver-loads FMU's
    (the lattice in the tabulated wake, :func:`_loads_model`), into ``loads_model.csv`` and
    study.json's "loads_model".
    """
    from .model import Receiver, flight_condition
    from ..shipped import default_receiver_path
    from ..shipped import default_table_path
    from ..runtime.table import load_table
    from .trim import single_point_source

    settings = (settings or StudySettings()).validate()
    recorded = {
        "table": _recorded_path(table_path, default_table_path()),
        "receiver": _recorded_path(receiver_path, default_receiver_path()),
    }
    table_path = default_table_path() if table_path is None else Path(table_path)
    receiver_path = default_receiver_path() if receiver_path is None else Path(receiver_path)
    table = load_table(table_path)
    fc = flight_condition(table)
    receiver = Receiver.from_file(receiver_path, fc.mach)
    t_start = time.perf_counter()
    features = wake_features(table, -settings.x_spans * table.span_m)
    source = single_point_source(settings.single_point, table, settings.fmu_path, Path(table_path).resolve())
    try:
        doc = _study(
            receiver, table, recorded, receiver_path, source, settings, features, out_dir, span_ratio, progress
        )
    finally:
        if hasattr(source, "close"):
            source.close()
    if loads_model:
        t_loads = time.perf_counter()
        doc["loads_model"] = _loads_model(table_path, receiver_path, out_dir, settings if span_ratio else None)
        doc["timings_s"]["loads_model"] = time.perf_counter() - t_loads
    doc["timings_s"]["total"] = time.perf_counter() - t_start
    _atomic_write(Path(out_dir) / "study.json", json.dumps(doc, indent=1).encode())
    if plots:
        doc["plots"] = [str(p) for p in plot_study(out_dir)]
    return doc


def _loads_model(table_path, receiver_path, out_dir, span_ratio_settings):
    """The study's map (and span-ratio map) trimmed with the receiver-loads FMU's model against the exact one.

    That model needs every lattice point inside the grid: on the shipped table it runs on the
    shipped wide table (the same wake, a grid to 1.5 tanker spans), on any other on that table.
    Writes ``loads_model.csv`` (the map's positions, Cl of the loads model, whether a lattice point
    was outside the grid) and returns the summary for study.json.
    """
    from ..runtime.table import load_table
    from ..shipped import default_table_path, wide_table_path
    from .loads_check import span_ratio_map, trimmed_map

    wide = wide_table_path()
    use = wide if Path(table_path).resolve() == default_table_path().resolve() and wide.is_file() else Path(table_path)
    table = load_table(use)
    out_dir = Path(out_dir)
    report = trimmed_map(table, receiver_path, out_dir / "study.csv")
    with open(out_dir / "study.csv", newline="") as fh:
        positions = [(r["x_m"], r["y_m"], r["z_m"], r["region"]) for r in csv.DictReader(fh)]
    rows = [
        {"x_m": x, "y_m": y, "z_m": z, "region": region, "Cl_loads": cl, "outside_grid": outside}
        for (x, y, z, region), cl, outside in zip(positions, report.pop("Cl_loads"), report.pop("outside_grid"))
    ]
    _atomic_write(out_dir / "loads_model.csv", _csv_bytes(rows, list(rows[0])))
    report["table"] = _recorded_path(use, use)
    if span_ratio_settings is not None:
        st = span_ratio_settings
        positions = map_positions(table, st.x_spans, st.y_max_spans, st.span_ratio_n_y, st.span_ratio_heights_m)
        report["span_ratio"] = span_ratio_map(table, receiver_path, positions, st.span_ratios)
    return report


def _recorded_path(given, default):
    """The path study.json records: a file inside the checkout (or the installed package's
    parent folder) relative to it, any other as given; so committed results carry no machine's
    folder, whether the path was the default, forwarded by the CLI as absolute, or typed."""
    path = Path(default if given is None else given)
    root = Path(__file__).resolve().parents[2]
    try:
        return path.resolve().relative_to(root).as_posix()
    except ValueError:
        return str(path)


def _study(receiver, table, recorded, receiver_path, source, settings, features, out_dir, span_ratio, progress):
    from .model import flight_condition
    from .trim import free_flight_trim

    fc = flight_condition(table)
    pos = map_positions(table, settings.x_spans, settings.y_max_spans, settings.n_y, settings.heights_m)
    res = run_map(receiver, table, pos, source, settings.tol_rad, progress)
    summary = summarise(res, features, receiver.span_m)
    region = classify(res["y_m"], res["z_m"], features, receiver.span_m)
    out_dir = Path(out_dir)
    rows, cols = _map_rows(res, region)
    _atomic_write(out_dir / "study.csv", _csv_bytes(rows, cols))
    doc = {
        "settings": asdict(settings),
        "table": {
            "path": recorded["table"],
            "tanker": table.meta.get("tanker", "?"),
            "span_m": table.span_m,
            "V_mps": fc.V_mps,
            "rho_kgpm3": fc.rho_kgpm3,
            "mach": fc.mach,
        },
        "receiver": {
            "path": recorded["receiver"],
            "name": receiver.aircraft.name,
            "span_m": receiver.span_m,
            "mass_kg": receiver.mass_kg,
            "n_panels": receiver.n,
            "free_flight_theta_deg": math.degrees(free_flight_trim(receiver, fc.V_mps, fc.rho_kgpm3)),
        },
        "wake_features": dict(features.as_dict(), line_vortices_yz_m=features.line_vortices_yz_m.tolist()),
        "summary": summary,
        "timings_s": res["timings_s"],
        "outer_iterations": res["outer_iterations"],
        "single_point_source": settings.single_point,
    }
    if span_ratio:
        sr = span_ratio_study(receiver_path, table, features, source, settings, progress)
        _atomic_write(out_dir / "span_ratio.csv", _csv_bytes(sr, list(sr[0])))
        doc["span_ratio"] = sr
    return doc
