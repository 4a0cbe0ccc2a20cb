"""The region rule: where the single point is trusted, from the CG's landmark distances. numpy only.

Its sizes are package data, ``trust_regions.json`` beside this module (written by
:func:`aarwake.receiver.trust.write_trust_regions` from study runs, embedded in every Python FMU
and in the native FMU's table): read by :func:`read_rule`, held by :data:`.trust_regions.RULE`.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from .errors import AarwakeError
from .landmark_distances import PointDistances
from .table import _cell

__all__ = [
    "TrustRuleError",
    "RULE_FILE",
    "RULE_FORMAT",
    "RULE_FORMAT_VERSION",
    "RULE_SIZE_KEYS",
    "read_rule",
    "region_sizes_spans",
    "untrusted_cause",
    "KeptCause",
    "untrusted_text",
    "untrusted_reason",
    "trusted_point",
]

#: the region rule's data file, package data beside this module (and beside it in an FMU's runtime)
RULE_FILE = Path(__file__).with_name("trust_regions.json")
#: what the file's "format" field says, and the version of its layout this code reads
RULE_FORMAT = "aarwake trust regions"
RULE_FORMAT_VERSION = 1
#: the rule's lists, one value per measured plane (x in tanker spans behind the apex, sizes in receiver spans)
RULE_SIZE_KEYS = ("x_spans", "tip_radius_spans", "kink_radius_spans", "sheet_half_thickness_spans")


class TrustRuleError(AarwakeError):
    """The region rule's data file is missing, unreadable or not of the layout this code reads."""


def read_rule(path=RULE_FILE) -> dict:
    """The region rule in the JSON file ``path`` (default :data:`RULE_FILE`), checked: its format and
    version, the lists of :data:`RULE_SIZE_KEYS` of one length with x increasing, a positive span-ratio limit."""
    fix = "write it again with 'aarwake trust-regions' (or restore it from the package)"
    try:
        rule = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise TrustRuleError(f"region rule {path}: not readable ({type(exc).__name__}: {exc}); {fix}") from None
    if not isinstance(rule, dict) or rule.get("format") != RULE_FORMAT:
        raise TrustRuleError(f"region rule {path}: not an {RULE_FORMAT!r} file (its 'format' field); {fix}")
    if rule.get("format_version") != RULE_FORMAT_VERSION:
        raise TrustRuleError(
            f"region rule {path}: format_version {rule.get('format_version')!r}, this code reads "
            f"{RULE_FORMAT_VERSION}; {fix}"
        )
    try:
        lists = [[float(v) for v in rule[k]] for k in RULE_SIZE_KEYS]
        limit = float(rule["span_ratio_limit"])
    except (KeyError, TypeError, ValueError) as exc:
        raise TrustRuleError(f"region rule {path}: a field is missing or not numbers ({exc!r}); {fix}") from None
    n = len(lists[0])
    if (
        n < 1
        or any(len(v) != n for v in lists)
        or any(b <= a for a, b in zip(lists[0], lists[0][1:]))
        or not all(math.isfinite(v) and v > 0 for v in sum(lists, []) + [limit])
    ):
        raise TrustRuleError(
            f"region rule {path}: {', '.join(RULE_SIZE_KEYS)} must be lists of one length of positive numbers, "
            f"x_spans increasing, and span_ratio_limit positive; {fix}"
        )
    return rule


def region_sizes_spans(rule, x_spans):
    """(tip radius, kink radius, sheet half-thickness) in receiver spans at ``x_spans`` tanker spans behind
    the apex, linear between the measured planes of ``rule``; None outside them."""
    xs = rule["x_spans"]
    if not (xs[0] <= x_spans <= xs[-1]):
        return None
    tip, kink, sheet = rule["tip_radius_spans"], rule["kink_radius_spans"], rule["sheet_half_thickness_spans"]
    if len(xs) == 1:
        return tip[0], kink[0], sheet[0]
    k, w = _cell(xs, x_spans)
    u = 1.0 - w
    return u * tip[k] + w * tip[k + 1], u * kink[k] + w * kink[k + 1], u * sheet[k] + w * sheet[k + 1]


#: [(rule, x_spans, region_sizes_spans(rule, x_spans))] of the last call of untrusted_cause
_LAST_SIZES = [(None, None, None)]

_LANDMARK_NAMES = ("a tip-vortex centre", "the kink's line vortex", "the vortex sheet")


def _sizes_at(rule, x_spans):
    """:func:`region_sizes_spans`, the last plane's kept: a receiver keeps its station for many steps."""
    last = _LAST_SIZES[0]  # (one tuple, read and replaced whole: instances in other threads share it)
    if last[0] is rule and last[1] == x_spans:
        return last[2]
    sizes = region_sizes_spans(rule, x_spans)
    _LAST_SIZES[0] = (rule, x_spans, sizes)
    return sizes


def untrusted_cause(rule, lm, x_m, dist, b_receiver_m, in_table=True):
    """None where the region rule (docs/accuracy.md) trusts the single point, else why not as a tuple
    (:func:`untrusted_text` is its phrase; a step needs only whether it is None, the phrase when it logs).

    Not trusted: outside the table's grid, outside the measured x range, for a span ratio
    b_receiver / b_tanker above the measured limit, or with the CG within the tip radius of a
    tip-vortex centre, the kink radius of the kink's vortex or the sheet half-thickness of the
    sheet (``dist``: :func:`.landmark_distances.distances_point`'s tuple, or any sequence whose
    items 0 to 2 are those distances, read in that order and only as far as needed; the sizes in
    receiver spans, linear in x between the measured planes of ``rule``; ``lm``: the
    :class:`~.landmark_record.Landmarks`). The comparisons are strict, as the study's classify.
    """
    if not in_table:
        return ("grid",)
    ratio = b_receiver_m / lm.span_m
    if not ratio <= rule["span_ratio_limit"]:
        return ("ratio", ratio)
    x_spans = -x_m / lm.span_m
    sizes = _sizes_at(rule, x_spans)
    if sizes is None:
        return ("x", x_spans)
    for j in range(3):
        if dist[j] < sizes[j] * b_receiver_m:
            return ("near", j, dist[j], sizes[j], b_receiver_m)
    return None


class KeptCause:
    """:func:`untrusted_cause` along a trajectory, evaluated only where its answer may have changed.

    A distance to a set of points and segments changes by at most as much as the CG moves relative to them
    (it is 1-Lipschitz): within one pair of landmark stations the landmarks move linearly in x, at most
    ``station.pair.speed`` m per m of x, so from the CG where the rule was last evaluated (the anchor, its
    distances kept) to a CG displaced by dq in its plane and dx in x every distance changes by at most
    ``|dq| + speed |dx|``. While that is below every kept distance's margin to its region's size (the sizes
    at the new x) by more than round-off, the answer's kind (trusted, or within the same region) cannot
    have changed, and the anchor's cause (None, or why not) is returned without a distance computed. Any
    other case (another rule, landmark record, receiver span or station pair, off the grid, outside the
    measured x range, a margin not clear) evaluates :func:`untrusted_cause` and anchors there.

    The kept cause's numbers are the anchor's: the FMU formats a cause only when the answer changes from
    trusted, which a kept answer never does.
    """

    __slots__ = ("_key", "_y", "_z", "_x", "_d", "_j", "_cause", "_eps", "_margin")

    def __init__(self):
        self._key = None

    def cause(self, rule, lm, station, y_m, z_m, b_receiver_m, in_table=True, dist=None):
        """:func:`untrusted_cause` (rule, lm, station.x_m, dist, b_receiver_m, in_table) at the CG
        (station.x_m, y_m, z_m), ``station`` its :class:`.landmark_distances.Station`: ``dist`` its
        :class:`.landmark_distances.PointDistances` if the caller has it (read only when evaluated), else
        made only then."""
        x_m = station.x_m
        key = self._key
        if in_table and key is not None and key[3] is station.pair and key[0] is rule and key[2] == b_receiver_m:
            # (the pair belongs to the landmark record: the same pair, the same record)
            if x_m == self._x:  # in the anchor's plane: the anchor's sizes, so its least margin
                if abs(complex(y_m - self._y, z_m - self._z)) + self._eps < self._margin:
                    return self._cause
                sizes = None
            else:
                sizes = _sizes_at(rule, -x_m / lm.span_m)
            if sizes is not None:
                move = abs(complex(y_m - self._y, z_m - self._z)) + station.pair.speed * abs(x_m - self._x) + self._eps
                d, j = self._d, self._j
                if j < 0:  # trusted: clear of every region
                    if (
                        d[0] - sizes[0] * b_receiver_m > move
                        and d[1] - sizes[1] * b_receiver_m > move
                        and d[2] - sizes[2] * b_receiver_m > move
                    ):
                        return None
                elif sizes[j] * b_receiver_m - d[j] > move:  # still within region j
                    return self._cause
        if dist is None:
            dist = PointDistances(lm, x_m, y_m, z_m, station)
        cause = untrusted_cause(rule, lm, x_m, dist, b_receiver_m, in_table)
        if cause is None or cause[0] == "near":
            self._key = (rule, lm, b_receiver_m, station.pair)
            self._y, self._z, self._x = y_m, z_m, x_m
            self._j = -1 if cause is None else cause[1]
            self._d = (dist[0], dist[1], dist[2]) if cause is None else {cause[1]: dist[cause[1]]}
            self._cause = cause
            sizes = _sizes_at(rule, -x_m / lm.span_m)
            d = self._d
            self._margin = (
                min(d[0] - sizes[0] * b_receiver_m, d[1] - sizes[1] * b_receiver_m, d[2] - sizes[2] * b_receiver_m)
                if cause is None
                else sizes[cause[1]] * b_receiver_m - d[cause[1]]
            )
            # round-off of the distances and sizes (m): far below any margin worth keeping
            self._eps = 1e-9 * (lm.span_m + abs(x_m) + abs(y_m) + abs(z_m))
        else:
            self._key = None
        return cause


def untrusted_text(rule, cause):
    """The phrase of an :func:`untrusted_cause` (not None)."""
    kind = cause[0]
    if kind == "grid":
        return "off the table's grid"
    if kind == "ratio":
        return (
            f"span ratio b_receiver / b_tanker {cause[1]:.3g} above the measured limit {rule['span_ratio_limit']:.3g}"
        )
    if kind == "x":
        return (
            f"{cause[1]:.3g} tanker spans behind, outside the measured {rule['x_spans'][0]:g} to "
            f"{rule['x_spans'][-1]:g} spans"
        )
    _, j, d, size, b_receiver_m = cause
    return f"{d:.3g} m from {_LANDMARK_NAMES[j]}, within {size:.3g} b_receiver = {size * b_receiver_m:.3g} m"


def untrusted_reason(rule, lm, x_m, dist, b_receiver_m, in_table=True):
    """None where the region rule (docs/accuracy.md) trusts the single point, else why not (a short phrase):
    :func:`untrusted_cause`, in words."""
    cause = untrusted_cause(rule, lm, x_m, dist, b_receiver_m, in_table)
    return None if cause is None else untrusted_text(rule, cause)


def trusted_point(rule, lm, x_m, dist, b_receiver_m, in_table=True) -> bool:
    """True where :func:`untrusted_cause` finds nothing: the single point is expected to meet the note's
    rolling-moment criterion (:data:`aarwake.receiver.study.CRITERION_CL`)."""
    return untrusted_cause(rule, lm, x_m, dist, b_receiver_m, in_table) is None
