"""The region rule measured at several distances: the sizes that hold, written as the FMU's data module.

For one study run (a folder of ``aarwake study``: ``study.csv`` and ``study.json``) at x_spans X
behind the tanker, with receiver span b_R, every position where the single point misses the
criterion (trimmed, inside the table, |dCl_sp| > 0.001) must lie inside an untrusted region.
Keeping the nominal sizes' proportions (tip radius 1, kink radius 0.3, sheet half-thickness 0.1
receiver span: :mod:`aarwake.receiver.study`), the scale each such position needs is

    q = min(d_tip / (1 b_R), d_kink / (0.3 b_R), d_sheet / (0.1 b_R))

(its distances by the runtime's rule, :func:`aarwake.runtime.landmarks.distances_point`, which
the FMU uses). f = max q over those positions is the smallest scale that covers them all (0 if
there are none). The sizes that **hold** at X are the nominal ones times max(1, f rounded up to
the next 0.01, strictly above f): never smaller than the nominal rule, larger where it misses a position; the
rounding up puts the farthest position strictly inside, as the rule's "within" needs.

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

__all__ = ["measure_region_sizes", "write_trust_module", "NOMINAL_SPANS", "TRUST_MODULE_PATH"]

#: the nominal sizes (tip radius, kink radius, sheet half-thickness), receiver spans
NOMINAL_SPANS = (TIP_RADIUS_SPANS, KINK_RADIUS_SPANS, SHEET_HALF_THICKNESS_SPANS)
#: where the FMU's runtime reads the measured sizes
TRUST_MODULE_PATH = Path(__file__).resolve().parents[1] / "runtime" / "trust_regions.py"


def _read(study_dir):
    study_dir = Path(study_dir)
    try:
        doc = json.loads((study_dir / "study.json").read_text())
        with open(study_dir / "study.csv", newline="") as fh:
            rows = list(csv.DictReader(fh))
    except (OSError, ValueError) as exc:
        raise StudyError(f"{study_dir}: not the folder of an 'aarwake study' run ({exc}); run "
                         f"'aarwake study -o {study_dir}' first") from None
    return doc, rows


def measure_region_sizes(study_dir, landmarks) -> dict:
    """The sizes that hold (module docstring) in the study run in ``study_dir``, with the table's ``landmarks``."""
    doc, rows = _read(study_dir)
    b_R, b_T = float(doc["receiver"]["span_m"]), float(doc["table"]["span_m"])
    x_spans = float(doc["settings"]["x_spans"])
    worst, n_over, n_outside = 0.0, 0, 0
    for r in rows:
        if r["trimmed"] != "True" or r["in_table"] != "True" or not abs(float(r["dCl_sp"])) > CRITERION_CL:
            continue
        d = distances_point(landmarks, float(r["x_m"]), float(r["y_m"]), float(r["z_m"]))
        q = min(d[0] / (NOMINAL_SPANS[0] * b_R), d[1] / (NOMINAL_SPANS[1] * b_R), d[2] / (NOMINAL_SPANS[2] * b_R))
        n_over += 1
        n_outside += q >= 1.0
        worst = max(worst, q)
    # the smallest multiple of 0.01 strictly above the covering scale
    scale = max(1.0, round(math.floor(worst * 100.0) / 100.0 + 0.01, 2))
    return {"x_spans": x_spans, "study": Path(study_dir).as_posix(), "receiver_span_m": b_R,
            "span_ratio": b_R / b_T, "n_positions": len(rows), "n_over_criterion": n_over,
            "n_over_outside_nominal": int(n_outside), "covering_scale": worst, "scale": scale,
            "sizes_spans": [scale * s for s in NOMINAL_SPANS]}


def write_trust_module(study_dirs, landmarks, path=None) -> dict:
    """Measure every study run in ``study_dirs`` and write the runtime's data module (atomically); returns the rule."""
    runs = sorted((measure_region_sizes(d, landmarks) for d in study_dirs), key=lambda m: m["x_spans"])
    xs = [m["x_spans"] for m in runs]
    if not runs or any(b <= a for a, b in zip(xs, xs[1:])):
        raise StudyError(f"need study runs at distinct distances, got x_spans {xs}")
    rule = {"x_spans": xs,
            "tip_radius_spans": [m["sizes_spans"][0] for m in runs],
            "kink_radius_spans": [m["sizes_spans"][1] for m in runs],
            "sheet_half_thickness_spans": [m["sizes_spans"][2] for m in runs],
            "span_ratio_limit": max(m["span_ratio"] for m in runs),
            "measured": runs}
    text = ('"""The region rule\'s sizes measured at several distances behind the tanker (generated: do not edit).\n\n'
            "Written by ``aarwake trust-regions`` (:mod:`aarwake.receiver.trust`, which defines the sizes that\n"
            "hold) from the study runs listed in RULE['measured']; read by the FMU's single_point_trusted\n"
            "(:func:`aarwake.runtime.landmarks.trusted_point`). Sizes in receiver spans, x in tanker spans\n"
            'behind the apex. Plain data: the FMU embeds this module.\n"""\n\n'
            f"RULE = {json.dumps(rule, indent=1)}\n")
    text = text.replace("true", "True").replace("false", "False").replace("null", "None")
    with atomic_output(TRUST_MODULE_PATH if path is None else path) as fh:
        fh.write(text.encode())
    return rule
