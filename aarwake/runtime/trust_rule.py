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
    # a receiver keeps its station for many steps: the sizes of the last plane are kept
    last = _LAST_SIZES[0]  # (one tuple, read and replaced whole: instances in other threads share it)
    if last[0] is rule and last[1] == x_spans:
        sizes = last[2]
    else:
        sizes = region_sizes_spans(rule, x_spans)
        _LAST_SIZES[0] = (rule, x_spans, sizes)
    if sizes is None:
        return ("x", x_spans)
    for j in range(3):
        if dist[j] < sizes[j] * b_receiver_m:
            return ("near", j, dist[j], sizes[j], b_receiver_m)
    return None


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
