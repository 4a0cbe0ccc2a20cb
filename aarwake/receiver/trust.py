"""The region rule measured at several distances: the sizes that hold, written as the FMU's data module.

For one study run (a folder of ``aarwake study``: ``study.csv`` and ``study.json``) at x_spans X
behind the tanker, with receiver span b_R, every position where the single point misses the
criterion (trimmed, inside the table, |dCl_sp| > 0.001) must lie inside an untrusted region.
With the nominal sizes s_i (tip radius 1, kink radius 0.3, sheet half-thickness 0.1 receiver
span: :mod:`aarwake.receiver.study`) and the position's distances d_i by the runtime's rule
(:func:`aarwake.runtime.landmarks.distances_point`, the FMU's), its ratios are q_i = d_i / (s_i b_R).
A position with some q_i < 1 is inside a nominal region. One with every q_i >= 1 enlarges the
region it is relatively nearest to (the smallest q_i) to k_i s_i, k_i the smallest multiple of
0.01 strictly above that q_i (so it lies strictly inside, as the rule's "within" needs). The
sizes that **hold** at X are k_i s_i with k_i the largest such factor of region i, or 1: never
smaller than the nominal rule, and just large enough that no over-criterion position of the map
is trusted.

:func:`write_trust_module` writes ``aarwake/runtime/trust_regions.py`` (``aarwake trust-regions``):
the sizes at each measured X and the span-ratio limit, the largest b_R / b_T of the measured
maps (the span-ratio study finds no clear region from 0.6 up, docs/accuracy.md).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from ..errors import StudyError
from ..files import atomic_output
from ..runtime.landmarks import distances_point
from .study import CRITERION_CL, KINK_RADIUS_SPANS, SHEET_HALF_THICKNESS_SPANS, TIP_RADIUS_SPANS

__all__ = ["measure_region_sizes", "trust_module", "write_trust_module", "NOMINAL_SPANS", "TRUST_MODULE_PATH"]

#: the nominal sizes (tip radius, kink radius, sheet half-thickness), receiver spans
NOMINAL_SPANS = (TIP_RADIUS_SPANS, KINK_RADIUS_SPANS, SHEET_HALF_THICKNESS_SPANS)
#: where the FMU's runtime reads the measured sizes
TRUST_MODULE_PATH = Path(__file__).resolve().parents[1] / "runtime" / "trust_regions.py"
_REGIONS = ("tip", "kink", "sheet")


def _read(study_dir):
    study_dir = Path(study_dir)
    try:
        doc = json.loads((study_dir / "study.json").read_text())
        with open(study_dir / "study.csv", newline="") as fh:
            rows = list(csv.DictReader(fh))
    except (OSError, ValueError) as exc:
        raise StudyError(
            f"{study_dir}: not the folder of an 'aarwake study' run ({exc}); run 'aarwake study -o {study_dir}' first"
        ) from None
    return doc, rows


def measure_region_sizes(study_dir, landmarks) -> dict:
    """The sizes that hold (module docstring) in the study run in ``study_dir``, with the table's ``landmarks``."""
    doc, rows = _read(study_dir)
    b_R, b_T = float(doc["receiver"]["span_m"]), float(doc["table"]["span_m"])
    x_spans = float(doc["settings"]["x_spans"])
    factors, n_over, outside = [1.0, 1.0, 1.0], 0, []
    for r in rows:
        if r["trimmed"] != "True" or r["in_table"] != "True" or not abs(float(r["dCl_sp"])) > CRITERION_CL:
            continue
        n_over += 1
        d = distances_point(landmarks, float(r["x_m"]), float(r["y_m"]), float(r["z_m"]))
        q = [d[i] / (NOMINAL_SPANS[i] * b_R) for i in range(3)]
        if min(q) < 1.0:
            continue
        i = q.index(min(q))
        # the smallest multiple of 0.01 strictly above q_i
        factors[i] = max(factors[i], round(math.floor(q[i] * 100.0) / 100.0 + 0.01, 2))
        outside.append(
            {
                "y_m": float(r["y_m"]),
                "z_m": float(r["z_m"]),
                "dCl_sp": float(r["dCl_sp"]),
                # (rounded: the record stays the same under round-off of the distances)
                "ratios": [round(v, 4) for v in q],
                "enlarges": _REGIONS[i],
            }
        )
    return {
        "x_spans": x_spans,
        "study": Path(study_dir).as_posix(),
        "receiver_span_m": b_R,
        "span_ratio": b_R / b_T,
        "n_positions": len(rows),
        "n_over_criterion": n_over,
        "over_outside_nominal": outside,
        "factors": factors,
        "sizes_spans": [k * s for k, s in zip(factors, NOMINAL_SPANS)],
    }


def trust_module(study_dirs, landmarks):
    """(rule, text): the rule measured in every study run of ``study_dirs`` and the data module that holds it."""
    runs = sorted((measure_region_sizes(d, landmarks) for d in study_dirs), key=lambda m: m["x_spans"])
    xs = [m["x_spans"] for m in runs]
    if not runs or any(b <= a for a, b in zip(xs, xs[1:])):
        raise StudyError(f"need study runs at distinct distances, got x_spans {xs}")
    rule = {
        "x_spans": xs,
        "tip_radius_spans": [m["sizes_spans"][0] for m in runs],
        "kink_radius_spans": [m["sizes_spans"][1] for m in runs],
        "sheet_half_thickness_spans": [m["sizes_spans"][2] for m in runs],
        "span_ratio_limit": max(m["span_ratio"] for m in runs),
        "measured": runs,
    }
    text = (
        '"""The region rule\'s sizes measured at several distances behind the tanker (generated: do not edit).\n\n'
        "Written by ``aarwake trust-regions`` (:mod:`aarwake.receiver.trust`, which defines the sizes that\n"
        "hold) from the study runs listed in RULE['measured']; read by the FMU's single_point_trusted\n"
        "(:func:`aarwake.runtime.landmarks.untrusted_reason`). Sizes in receiver spans, x in tanker spans\n"
        'behind the apex. Plain data: the FMU embeds this module.\n"""\n\n'
        f"RULE = {json.dumps(rule, indent=1)}\n"
    )
    return rule, text.replace("true", "True").replace("false", "False").replace("null", "None")


def write_trust_module(study_dirs, landmarks, path=None) -> dict:
    """Measure every study run in ``study_dirs`` and write the runtime's data module (atomically); returns the rule."""
    rule, text = trust_module(study_dirs, landmarks)
    with atomic_output(TRUST_MODULE_PATH if path is None else path) as fh:
        fh.write(text.encode())
    return rule
