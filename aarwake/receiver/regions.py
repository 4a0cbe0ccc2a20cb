"""The study's regions: where the wake's features are in the map's plane, and which positions lie near them.

The wake's features are read from the table's own segments (:func:`wake_features`), by the
runtime's one implementation of each (:mod:`aarwake.runtime.landmark_record`: the line vortices'
crossings, the trailing-edge kink, the tip vortex's centre): the starboard tip vortex's centre
in the map's plane and the line vortex shed at the trailing edge's kink, followed to that plane.
Positions are classed (:func:`classify`), in this order, as

- ``tip``:   within ``TIP_RADIUS_SPANS`` (1) receiver span of the tip vortex's centre;
- ``kink``:  within ``KINK_RADIUS_SPANS`` (0.3) receiver span of the kink's line vortex;
- ``sheet``: the CG within ``SHEET_HALF_THICKNESS_SPANS`` (0.1) receiver span of the vortex sheet
  (the polyline of the line vortices' crossings);
- ``clear``: everything else, where the note's criterion |dCl| <= :data:`CRITERION_CL` is expected to hold.

The three sizes are measured (docs/accuracy.md): the kink disc holds every over-criterion
position that a control table without the kink clears; the sheet band holds those that the
control also fails, whose CG lay within 0.044 receiver span of the sheet.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import StudyError
from ..runtime.landmarks import (
    KINK_MIN_SLOPE_CHANGE,
    LandmarkError,
    line_vortex_crossings,
    polyline_distance,
    tip_and_kink_indices,
    vorticity_centroid,
)
from ..tanker.layout import line_vortices

__all__ = [
    "WakeFeatures",
    "wake_features",
    "feature_distances",
    "classify",
    "near_a_vortex",
    "region_rule",
    "REGIONS",
    "CRITERION_CL",
    "TIP_RADIUS_SPANS",
    "KINK_RADIUS_SPANS",
    "SHEET_HALF_THICKNESS_SPANS",
    "FIN_NEAR_FIELD_SPANS",
    "KINK_MIN_SLOPE_CHANGE",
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
    kink, whose sweep changes by less than
    :data:`~aarwake.runtime.landmark_record.KINK_MIN_SLOPE_CHANGE`); ``delta_m``: the wake's smoothing length (the table's).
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


def wake_features(table, x_T_m=None, box_m=None, h_m=None) -> WakeFeatures:
    """The tip-vortex centre and the kink's line vortex in the plane x = ``x_T_m`` (default: one span behind).

    The tip-vortex centre is the centroid of the streamwise vorticity omega_x = dW/dy - dV/dz
    (the kernel's analytic gradient over the table's segments) where it exceeds half its peak,
    in a box of half-width ``box_m`` (default 0.1 tanker span) around the starboard tip's line
    vortex, sampled every ``h_m`` (default delta / 3): the runtime's
    :func:`~aarwake.runtime.landmark_record.vorticity_centroid`, through the compiled kernel.
    """
    from ..tanker.landmarks import kernel_vorticity  # numba: lazy, so the CLI's --help can read StudySettings

    b = table.span_m
    x0 = -b if x_T_m is None else float(x_T_m)
    lines = line_vortices(table)
    pts, gamma = lines.points_T_m, lines.gamma_m2ps
    try:
        cross = line_vortex_crossings(pts, x0)
    except LandmarkError as exc:
        raise StudyError(str(exc)) from None
    te = pts[0]
    (_, tip), (_, kink) = tip_and_kink_indices(te)
    delta = float(table.meta["delta_m"])
    box = 0.1 * b if box_m is None else float(box_m)
    h = delta / 3.0 if h_m is None else float(h_m)
    yc, zc = cross[tip]
    centre = vorticity_centroid(table, x0, (yc, zc), box, h, delta, kernel_vorticity)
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


def feature_distances(y_m, z_m, features: WakeFeatures):
    """Distances (m) of CG positions to the wake's features, each (n,): ``tip`` (the tip vortex's
    centre), ``kink`` (the kink's line vortex), ``sheet`` (the polyline of the starboard line
    vortices' crossings in trailing-edge order, which runs from the centreline through the
    sheet into the rolled-up tip; :func:`aarwake.runtime.landmark_distances.polyline_distance`) and
    ``vortex`` (the nearest single crossing). Port positions are mirrored: the wake is symmetric."""
    p = (np.abs(np.asarray(y_m, float)) + 1j * np.asarray(z_m, float)).reshape(-1)
    fil = np.asarray(features.line_vortices_yz_m, float)
    starboard = fil[fil.shape[0] // 2 :]  # port to starboard at the trailing edge: the centre one, then outward
    line = starboard[:, 0] + 1j * starboard[:, 1]
    return {
        "tip": np.abs(p - complex(*features.tip_centre_yz_m)),
        "kink": (
            np.full(p.shape[0], np.inf)
            if features.kink_yz_m is None  # no kink: never near it
            else np.abs(p - complex(*features.kink_yz_m))
        ),
        "sheet": polyline_distance(p, line),
        "vortex": np.abs(p[:, None] - line).min(axis=1),
    }


def classify(y_m, z_m, features: WakeFeatures, receiver_span_m):
    """Region of each position (array of 'tip', 'kink', 'sheet', 'clear'), see the module docstring."""
    d = feature_distances(y_m, z_m, features)
    tip = d["tip"] < TIP_RADIUS_SPANS * receiver_span_m
    kink = ~tip & (d["kink"] < KINK_RADIUS_SPANS * receiver_span_m)
    sheet = ~tip & ~kink & (d["sheet"] < SHEET_HALF_THICKNESS_SPANS * receiver_span_m)
    return np.where(tip, "tip", np.where(kink, "kink", np.where(sheet, "sheet", "clear")))


REGIONS = ("clear", "tip", "kink", "sheet")


def region_rule():
    """The regions' sizes in receiver spans, as study.json records them (summary 'region_rule_spans')."""
    return {
        "tip_radius": TIP_RADIUS_SPANS,
        "kink_radius": KINK_RADIUS_SPANS,
        "sheet_half_thickness": SHEET_HALF_THICKNESS_SPANS,
    }


def near_a_vortex(distances, features: WakeFeatures, receiver_span_m):
    """Boolean mask of the positions where the single point's linear field cannot describe the
    sidewash over the fin: the CG within ``FIN_NEAR_FIELD_SPANS`` b_R of the tip vortex's centre
    or within two smoothing lengths of a line vortex. ``distances`` is :func:`feature_distances`'."""
    return (distances["tip"] < FIN_NEAR_FIELD_SPANS * receiver_span_m) | (distances["vortex"] < 2.0 * features.delta_m)
