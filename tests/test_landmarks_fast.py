"""The landmark distances and the region rule against references written out plainly, to the parity tolerance.

The references below restate each rule in real arithmetic, point by point (math.hypot, np.interp for
the stations), independently of the module's complex-number numpy code; every distance must agree
within max(4 ulp, 1e-12 of the tanker span), at random points, on and next to every landmark, on the
sheet's segments, outside the stations' x range and along smooth trajectories. The region rule's
flag must agree except where a distance lies within that tolerance of a region's boundary.
"""

import json
import math

import numpy as np
import pytest

from aarwake.runtime.landmarks import (
    NO_KINK_DISTANCE_M,
    Landmarks,
    PointDistances,
    distances,
    distances_point,
    polyline_distance,
    region_sizes_spans,
    untrusted_cause,
    untrusted_reason,
)
from aarwake.runtime.table import load_table
from aarwake.runtime.trust_regions import RULE
from aarwake.runtime.trust_rule import RULE_FILE, TrustRuleError, read_rule
from aarwake.shipped import default_table_path
from aarwake.tanker.landmarks import table_landmarks


def tolerance(value, scale):
    """The parity tolerance of a quantity of this value and output scale: max(4 ulp, 1e-12 scale)."""
    return max(4.0 * math.ulp(abs(value)), 1e-12 * scale)


# ------------------------------------------------------------------ the references
def _ref_landmarks_at(lm, x_m):
    """(tips, kinks, sheet) as lists of (y, z) at x_m: each coordinate by np.interp over the stations."""

    def at(a):
        return [
            (float(np.interp(x_m, lm.x_m, a[:, j, 0])), float(np.interp(x_m, lm.x_m, a[:, j, 1])))
            for j in range(a.shape[1])
        ]

    return at(lm.tip_yz_m), (at(lm.kink_yz_m) if lm.has_kink else None), at(lm.sheet_yz_m)


def _ref_segment_distance(p, a, b):
    abx, aby = b[0] - a[0], b[1] - a[1]
    apx, apy = p[0] - a[0], p[1] - a[1]
    t = min(max((apx * abx + apy * aby) / max(abx * abx + aby * aby, 1e-300), 0.0), 1.0)
    return math.hypot(apx - t * abx, apy - t * aby)


def _ref_height(py, pz, half):
    """z_sheet(|y|) - z over the centre-outward half's part where |y| increases, constant beyond."""
    ay, az = abs(half[0][0]), half[0][1]
    if py <= ay:
        return az - pz
    for by, bz in half[1:]:
        by = abs(by)
        if by <= ay:
            break
        if py <= by:
            return az + (bz - az) * (py - ay) / (by - ay) - pz
        ay, az = by, bz
    return az - pz


def reference_distances_point(lm, x_m, y_m, z_m):
    tips, kinks, sheet = _ref_landmarks_at(lm, x_m)
    p = (y_m, z_m)
    d_tip = min(math.hypot(y_m - y, z_m - z) for y, z in tips)
    d_kink = NO_KINK_DISTANCE_M if kinks is None else min(math.hypot(y_m - y, z_m - z) for y, z in kinks)
    n = len(sheet)
    skip = n // 2 - 1 if n % 2 == 0 else -1  # an even count: the centre segment belongs to neither half
    d_sheet = min(_ref_segment_distance(p, sheet[s], sheet[s + 1]) for s in range(n - 1) if s != skip)
    half = sheet[n // 2 :] if y_m >= 0.0 else sheet[n - n // 2 - 1 :: -1]
    return d_tip, d_kink, d_sheet, _ref_height(abs(y_m), z_m, half)


def reference_region_sizes_spans(rule, x_spans):
    xs = rule["x_spans"]
    if not (xs[0] <= x_spans <= xs[-1]):
        return None
    return tuple(
        float(np.interp(x_spans, xs, rule[key]))
        for key in ("tip_radius_spans", "kink_radius_spans", "sheet_half_thickness_spans")
    )


def reference_untrusted_reason(rule, lm, x_m, dist, b_receiver_m, in_table=True):
    if not in_table:
        return "off the table's grid"
    ratio = b_receiver_m / lm.span_m
    if not ratio <= rule["span_ratio_limit"]:
        return f"span ratio b_receiver / b_tanker {ratio:.3g} above the measured limit {rule['span_ratio_limit']:.3g}"
    x_spans = -x_m / lm.span_m
    sizes = reference_region_sizes_spans(rule, x_spans)
    if sizes is None:
        return (
            f"{x_spans:.3g} tanker spans behind, outside the measured {rule['x_spans'][0]:g} to "
            f"{rule['x_spans'][-1]:g} spans"
        )
    for d, size, what in zip(dist[:3], sizes, ("a tip-vortex centre", "the kink's line vortex", "the vortex sheet")):
        if d < size * b_receiver_m:
            return f"{d:.3g} m from {what}, within {size:.3g} b_receiver = {size * b_receiver_m:.3g} m"
    return None


# ------------------------------------------------------------------ records and points
@pytest.fixture(scope="module")
def shipped_lm():
    return table_landmarks(load_table(default_table_path()))


def _synthetic(n_f, kink, seed):
    """A record with ``n_f`` sheet points (an even count leaves out the centre segment), a sheet that rolls
    up into each tip (|y| turning inward: the height's walk stops there), with or without a kink."""
    rng = np.random.default_rng(seed)
    x = np.sort(rng.uniform(-200.0, -10.0, 9))
    n_x = x.size
    half = (n_f + 1) // 2
    sheet = np.empty((n_x, n_f, 2))
    for k in range(n_x):
        s = np.linspace(0.0, 1.0, half)
        r = 20.0 * s + rng.normal(size=half) * 0.05
        zs = 0.5 * s**2 + rng.normal(size=half) * 0.02
        if half > 6:  # rolled up: inward again
            r[-4:] = r[-5] - np.linspace(0.3, 1.2, 4)
            zs[-4:] = zs[-5] + np.linspace(0.4, 1.5, 4)
        if n_f % 2:
            ys, z_all = np.concatenate((-r[:0:-1], r)), np.concatenate((zs[:0:-1], zs))
        else:
            ys, z_all = np.concatenate((-r[::-1] - 0.1, r + 0.1)), np.concatenate((zs[::-1], zs))
        sheet[k, :, 0], sheet[k, :, 1] = ys[:n_f], z_all[:n_f]
    tip = np.stack(
        (
            np.column_stack((-19.0 + rng.normal(size=n_x), 1.0 + rng.normal(size=n_x))),
            np.column_stack((19.0 + rng.normal(size=n_x), 1.0 + rng.normal(size=n_x))),
        ),
        axis=1,
    )
    kinks = (
        np.stack(
            (
                np.column_stack((-8.0 + rng.normal(size=n_x), 0.3 * rng.normal(size=n_x))),
                np.column_stack((8.0 + rng.normal(size=n_x), 0.3 * rng.normal(size=n_x))),
            ),
            axis=1,
        )
        if kink
        else np.full((n_x, 2, 2), np.nan)
    )
    return Landmarks(x, tip, kinks, sheet, 44.55)


def _points(lm, rng, n):
    """Random points, points on and a hair (1e-9, 1e-4, 1e-2 m) beside every landmark point and on the
    sheet's segments, and x beyond the stations on either side."""
    x_lo, x_hi = float(lm.x_m[0]), float(lm.x_m[-1])
    out = []
    for i in range(n):
        x = float(rng.uniform(x_lo - 30.0, x_hi + 30.0)) if i % 7 else float(lm.x_m[rng.integers(lm.x_m.size)])
        tip, kink, sheet = lm.at(x)
        marks = np.concatenate((tip, np.nan_to_num(kink), sheet))
        kind = i % 5
        if kind == 0:
            y, z = rng.uniform(-35.0, 35.0), rng.uniform(-15.0, 15.0)
        elif kind == 4:
            j = rng.integers(4, marks.shape[0] - 1)
            y, z = marks[j] + rng.uniform() * (marks[j + 1] - marks[j])
        else:
            y, z = marks[rng.integers(marks.shape[0])] + rng.normal(size=2) * (0.0, 1e-9, 1e-4, 1e-2)[kind]
        out.append((x, float(y), float(z)))
    return out


def _trajectory(lm, n):
    """A smooth path through the wake: centimetres per step, across x cells and both halves."""
    s = np.linspace(0.0, 1.0, n)
    x = float(lm.x_m[0]) - 5.0 + (float(lm.x_m[-1]) - float(lm.x_m[0]) + 10.0) * s
    return list(zip(x.tolist(), (30.0 * np.sin(9.0 * s)).tolist(), (1.0 + 4.0 * np.sin(23.0 * s)).tolist()))


RECORDS = {"61 sheet points, kink": (61, True), "40 sheet points, no kink": (40, False), "7, kink": (7, True)}


def _assert_within_tolerance(lm, points):
    """Every distance and the height within the tolerance of the reference (scale: the tanker span)."""
    for p in points:
        new, ref = distances_point(lm, *p), reference_distances_point(lm, *p)
        assert type(new) is tuple and all(type(v) is float for v in new), (p, new)
        for j in range(4):
            assert abs(new[j] - ref[j]) <= tolerance(ref[j], lm.span_m), (p, j, new, ref)


@pytest.mark.parametrize("record", ["shipped"] + list(RECORDS))
def test_distances_are_the_plain_references_within_the_tolerance(shipped_lm, record):
    lm = shipped_lm if record == "shipped" else _synthetic(*RECORDS[record], seed=len(record))
    rng = np.random.default_rng(2024)
    n = 2000 if record == "shipped" else 800
    _assert_within_tolerance(lm, _points(lm, rng, n))
    _assert_within_tolerance(lm, _trajectory(lm, n // 2))
    _assert_within_tolerance(lm, [(x, -y, z) for x, y, z in _trajectory(lm, n // 4)][::-1])


def test_the_lazy_distances_and_the_array_ones_are_the_one_points(shipped_lm):
    rng = np.random.default_rng(5)
    points = _points(shipped_lm, rng, 500)
    arrays = distances(shipped_lm, points)
    for i, p in enumerate(points):
        d = distances_point(shipped_lm, *p)
        lazy = PointDistances(shipped_lm, *p)
        assert lazy[3] == d[3] and lazy[2] == d[2] and lazy.values() == d  # any order of reading
        assert [float(arrays[k][i]) for k in ("tip", "kink", "sheet", "height")] == list(d)
        assert untrusted_cause(RULE, shipped_lm, p[0], PointDistances(shipped_lm, *p), 13.91) == untrusted_cause(
            RULE, shipped_lm, p[0], d, 13.91
        )


def test_polyline_distance_over_an_array_is_each_points(shipped_lm):
    rng = np.random.default_rng(6)
    line = rng.normal(size=30) * 10.0 + 1j * rng.normal(size=30) * 3.0
    q = rng.normal(size=(7, 11)) * 10.0 + 1j * rng.normal(size=(7, 11)) * 3.0
    many = polyline_distance(q, line, skip=4)
    assert many.shape == q.shape
    assert all(many[i, j] == polyline_distance(q[i, j], line, skip=4) for i in range(7) for j in range(11))


def test_a_non_finite_position_gives_non_finite_distances_not_an_exception(shipped_lm):
    # (the slaves answer a non-finite input before they ask for distances; this is the module's own promise)
    for p in ((math.nan, 1.0, 2.0), (-44.0, math.inf, 0.0), (-44.0, 3.0, -math.inf), (-44.0, math.nan, 1.0)):
        d = distances_point(shipped_lm, *p)
        assert len(d) == 4 and not any(math.isfinite(v) for v in d[:3]), (p, d)


@pytest.mark.parametrize("b_receiver", [13.91, 30.0, 5.0])
def test_untrusted_cause_and_its_phrase_are_the_reference_reason(shipped_lm, b_receiver):
    rng = np.random.default_rng(11)
    near_a_boundary = 0
    for i, p in enumerate(_points(shipped_lm, rng, 2000)):
        d = distances_point(shipped_lm, *p)
        inside = i % 13 != 0
        ref = reference_untrusted_reason(RULE, shipped_lm, p[0], d, b_receiver, inside)
        cause = untrusted_cause(RULE, shipped_lm, p[0], d, b_receiver, inside)
        sizes = region_sizes_spans(RULE, -p[0] / shipped_lm.span_m)
        ref_sizes = reference_region_sizes_spans(RULE, -p[0] / shipped_lm.span_m)
        assert (sizes is None) == (ref_sizes is None)
        if sizes is not None:
            assert all(abs(a - b) <= tolerance(b, 1.0) for a, b in zip(sizes, ref_sizes)), (sizes, ref_sizes)
            if any(abs(d[j] - s * b_receiver) <= tolerance(d[j], shipped_lm.span_m) for j, s in enumerate(sizes)):
                near_a_boundary += 1  # the two interpolations may round to either side of the boundary
                continue
        assert (cause is None) == (ref is None), (p, cause, ref)
        assert untrusted_reason(RULE, shipped_lm, p[0], d, b_receiver, inside) == ref
    assert near_a_boundary < 20


# ------------------------------------------------------------------ the rule's data file
def test_the_rule_is_the_package_data_file_and_a_bad_file_is_named(tmp_path):
    doc = json.loads(RULE_FILE.read_text())
    assert read_rule() == doc == RULE and doc["format_version"] == 1
    for change, needle in (
        ({"format_version": 2}, "format_version 2"),
        ({"format": "something else"}, "'format' field"),
        ({"kink_radius_spans": [0.3]}, "one length"),
        ({"x_spans": [2.0, 1.0, 0.5, 3.0]}, "increasing"),
        ({"span_ratio_limit": "high"}, "not numbers"),
    ):
        path = tmp_path / "rule.json"
        path.write_text(json.dumps(dict(doc, **change)))
        with pytest.raises(TrustRuleError, match=str(path)) as err:
            read_rule(path)
        assert needle in str(err.value) and "aarwake trust-regions" in str(err.value)
    with pytest.raises(TrustRuleError, match="not readable"):
        read_rule(tmp_path / "missing.json")


# ------------------------------------------------------------------ the wake's geometry
def _trailing_edge(dslope):
    """Trailing-edge points (n_f, 3), port to starboard, of a wing whose sweep changes by ``dslope`` at y = +-6 m."""
    y = np.linspace(-20.0, 20.0, 21)
    x = -np.where(np.abs(y) > 6.0, 0.1 * np.abs(y) + dslope * (np.abs(y) - 6.0), 0.1 * np.abs(y))
    return np.column_stack((x, y, np.zeros_like(y)))


def test_the_kink_is_found_where_the_sweep_changes_by_the_threshold_or_more():
    from aarwake.runtime.landmark_record import KINK_MIN_SLOPE_CHANGE, tip_and_kink_indices

    te = _trailing_edge(0.46)
    (tip_p, tip_s), (kink_p, kink_s) = tip_and_kink_indices(te)
    assert (te[tip_p, 1], te[tip_s, 1]) == (-20.0, 20.0)
    assert (te[kink_p, 1], te[kink_s, 1]) == (-6.0, 6.0)
    assert tip_and_kink_indices(_trailing_edge(0.0))[1] == (-1, -1)  # straight: round-off only
    assert tip_and_kink_indices(_trailing_edge(0.5 * KINK_MIN_SLOPE_CHANGE))[1] == (-1, -1)
    assert tip_and_kink_indices(_trailing_edge(2.0 * KINK_MIN_SLOPE_CHANGE))[1] != (-1, -1)


def test_a_line_vortex_crossing_is_linear_between_its_nodes_and_a_plane_beyond_the_wake_is_named():
    from aarwake.runtime.landmark_record import LandmarkError, line_vortex_crossings

    # two line vortices marched downstream (x decreasing along the rows), y and z linear in x between nodes
    x = np.array([-1.0, -3.0, -7.0])
    pts = np.stack([np.column_stack((x, 2.0 + 0.5 * x, 0.1 * x**2)), np.column_stack((x, -2.0 - 0.5 * x, -x))], axis=1)
    got = line_vortex_crossings(pts, -5.0)
    z0 = 0.1 * 9.0 + (0.1 * 49.0 - 0.1 * 9.0) * 0.5  # halfway between the nodes at x = -3 and -7
    np.testing.assert_allclose(got, [[2.0 - 2.5, z0], [-2.0 + 2.5, 5.0]], rtol=0.0, atol=1e-15)
    with pytest.raises(LandmarkError, match="outside the marched wake"):
        line_vortex_crossings(pts, -8.0)
