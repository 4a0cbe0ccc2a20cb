"""The region rule measured at several distances: the sizes that hold, written as the runtime's package data.

For one study run (a folder of ``aarwake study``: ``study.csv`` and ``study.json``) at x_spans X
behind the tanker, with receiver span b_R, every position where the single point misses the
criterion (trimmed, inside the table, |dCl_sp| > :data:`~aarwake.receiver.study.CRITERION_CL`) must
lie inside an untrusted region. With the nominal sizes s_i (tip radius 1, kink radius 0.3, sheet
half-thickness 0.1 receiver span: :mod:`aarwake.receiver.study`) and the position's distances d_i
by the runtime's rule (:func:`aarwake.runtime.landmarks.distances_point`, the FMU's), its ratios
are q_i = d_i / (s_i b_R). A position with some q_i < 1 is inside a nominal region. One with every
q_i >= 1 enlarges the region it is relatively nearest to (the smallest q_i) to k_i s_i, k_i the
smallest multiple of 0.01 strictly above that q_i (so it lies strictly inside, as the rule's
"within" needs). The sizes that **hold** at X are k_i s_i with k_i the largest such factor of
region i, or 1: never smaller than the nominal rule, and just large enough that no
over-criterion position of the map is trusted.

:func:`write_trust_regions` writes ``aarwake/runtime/trust_regions.json`` (``aarwake trust-regions``;
:func:`aarwake.runtime.trust_rule.read_rule` reads it): the sizes at each measured X and the
span-ratio limit, the largest b_R / b_T of the measured maps (the span-ratio study finds no clear
region from 0.6 up, docs/accuracy.md).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from ..errors import StudyError
from ..files import atomic_output
from ..runtime.landmarks import distances_point
from ..runtime.trust_rule import RULE_FILE, RULE_FORMAT, RULE_FORMAT_VERSION
from .regions import CRITERION_CL, KINK_RADIUS_SPANS, SHEET_HALF_THICKNESS_SPANS, TIP_RADIUS_SPANS

__all__ = [
    "measure_region_sizes",
    "trust_regions_rule",
    "write_trust_regions",
    "trust_module",
    "NOMINAL_SPANS",
    "TRUST_REGIONS_PATH",
    "TRUST_MODULE_PATH",
]

#: the nominal sizes (tip radius, kink radius, sheet half-thickness), receiver spans
NOMINAL_SPANS = (TIP_RADIUS_SPANS, KINK_RADIUS_SPANS, SHEET_HALF_THICKNESS_SPANS)
#: where the FMU's runtime reads the measured sizes (package data)
TRUST_REGIONS_PATH = RULE_FILE
#: the earlier name of :data:`TRUST_REGIONS_PATH` (the file is JSON now, not a generated module)
TRUST_MODULE_PATH = TRUST_REGIONS_PATH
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


def trust_regions_rule(study_dirs, landmarks):
    """(rule, text): the rule measured in every study run of ``study_dirs`` (with the table's ``landmarks``)
    and the JSON text of :data:`TRUST_REGIONS_PATH` that holds it."""
    runs = sorted((measure_region_sizes(d, landmarks) for d in study_dirs), key=lambda m: m["x_spans"])
    xs = [m["x_spans"] for m in runs]
    if not runs or any(b <= a for a, b in zip(xs, xs[1:])):
        raise StudyError(f"need study runs at distinct distances, got x_spans {xs}")
    rule = {
        "format": RULE_FORMAT,
        "format_version": RULE_FORMAT_VERSION,
        "x_spans": xs,
        "tip_radius_spans": [m["sizes_spans"][0] for m in runs],
        "kink_radius_spans": [m["sizes_spans"][1] for m in runs],
        "sheet_half_thickness_spans": [m["sizes_spans"][2] for m in runs],
        "span_ratio_limit": max(m["span_ratio"] for m in runs),
        "measured": runs,
    }
    return rule, json.dumps(rule, indent=1) + "\n"


#: the earlier name of :func:`trust_regions_rule`
trust_module = trust_regions_rule


def write_trust_regions(study_dirs, landmarks=None, path=None, check=False) -> dict:
    """Measure every study run in ``study_dirs`` and write the rule's JSON to ``path`` (default
    :data:`TRUST_REGIONS_PATH`, atomically); returns the rule.

    ``landmarks``: the table's (default the shipped table's, :func:`aarwake.tanker.landmarks.table_landmarks`).
    ``check``: write nothing; :class:`~aarwake.errors.StudyError` unless the file holds what the runs give.
    """
    if landmarks is None:
        from ..runtime.table import load_table
        from ..shipped import default_table_path
        from ..tanker.landmarks import table_landmarks

        landmarks = table_landmarks(load_table(default_table_path()))
    path = Path(TRUST_REGIONS_PATH if path is None else path)
    rule, text = trust_regions_rule([Path(d).as_posix() for d in study_dirs], landmarks)
    if check:
        if not path.is_file() or path.read_text(encoding="utf-8") != text:
            raise StudyError(
                f"{path} is not what these study runs give; rewrite it: 'aarwake trust-regions' without --check"
            )
        return rule
    with atomic_output(path) as fh:
        fh.write(text.encode())
    return rule
