"""The one-point landmark path (distances_point, untrusted_cause) gives the numbers of the numpy code it replaced.

The reference below is that code as it was (aarwake/runtime/landmarks.py before the float path),
kept here verbatim so that the comparison cannot drift with the module: every output must be the
same float, bit for bit, at random points, on and next to every landmark, on the sheet's
segments, outside the stations' x range, along smooth trajectories (which exercise what the
float path keeps from step to step) and in random order (which defeats it).
"""

import math
from fractions import Fraction

import numpy as np
import pytest

from aarwake.runtime import landmarks as lm_module
from aarwake.runtime.landmarks import NO_KINK_DISTANCE_M, Landmarks, distances_point, untrusted_cause
from aarwake.runtime.table import load_table
from aarwake.runtime.trust_regions import RULE
from aarwake.shipped import default_table_path
from aarwake.tanker.landmarks import table_landmarks


# ------------------------------------------------------------------ the reference (the replaced code, verbatim)
def _ref_polyline_distance(point, line, skip=-1):
    a = line[:-1]
    ab = line[1:] - a
    ap = point - a
    t = (ap * ab.conjugate()).real / np.maximum((ab * ab.conjugate()).real, 1e-300)
    np.minimum(np.maximum(t, 0.0, out=t), 1.0, out=t)
    d = np.abs(ap - t * ab)
    if skip >= 0:
        d[skip] = np.inf
    return float(d.min())


def _ref_sheet_height(py, pz, half):
    ay, az = abs(half[0].real), half[0].imag
    if py <= ay:
        return az - pz
    for v in half[1:]:
        by, bz = abs(v.real), v.imag
        if by <= ay:
            break
        if py <= by:
            return az + (bz - az) * (py - ay) / (by - ay) - pz
        ay, az = by, bz
    return az - pz


def _ref_at_packed(lm, x_m):
    k, w = lm_module._station(lm.x_m.tolist(), float(x_m))
    return (1.0 - w) * lm._packed[k] + w * lm._packed[k + 1]


def reference_distances_point(lm, x_m, y_m, z_m):
    p = _ref_at_packed(lm, x_m)
    q = complex(y_m, z_m)
    t0, t1, k0, k1 = p[:4].tolist()
    d_tip = min(abs(q - t0), abs(q - t1))
    d_kink = min(abs(q - k0), abs(q - k1)) if lm.has_kink else NO_KINK_DISTANCE_M
    sheet = p[4:]
    n = sheet.shape[0]
    d_sheet = _ref_polyline_distance(q, sheet, n // 2 - 1 if n % 2 == 0 else -1)
    half = sheet[n // 2 :] if y_m >= 0.0 else sheet[n - n // 2 - 1 :: -1]
    height = _ref_sheet_height(abs(y_m), z_m, half.tolist())
    return d_tip, d_kink, d_sheet, height


def reference_region_sizes_spans(rule, x_spans):
    xs = rule["x_spans"]
    if not (xs[0] <= x_spans <= xs[-1]):
        return None
    if len(xs) == 1:
        return tuple(rule[key][0] for key in ("tip_radius_spans", "kink_radius_spans", "sheet_half_thickness_spans"))
    k, w = lm_module._station(xs, x_spans)
    return tuple(
        (1.0 - w) * rule[key][k] + w * rule[key][k + 1]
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


def _assert_same(lm, points):
    for p in points:
        new, ref = distances_point(lm, *p), reference_distances_point(lm, *p)
        assert type(new) is tuple and all(type(v) is float for v in new), (p, new)
        assert new == ref, (p, new, ref)


RECORDS = {"61 sheet points, kink": (61, True), "40 sheet points, no kink": (40, False), "7, kink": (7, True)}


@pytest.mark.parametrize("record", ["shipped"] + list(RECORDS))
def test_distances_are_the_replaced_numpy_codes_bit_for_bit(shipped_lm, record):
    lm = shipped_lm if record == "shipped" else _synthetic(*RECORDS[record], seed=len(record))
    rng = np.random.default_rng(2024)
    _assert_same(lm, _points(lm, rng, 6000))  # random order: every step searches afresh
    _assert_same(lm, _trajectory(lm, 6000))  # smooth: steps reuse the last search
    _assert_same(lm, [(x, -y, z) for x, y, z in _trajectory(lm, 3000)][::-1])


def test_the_numpy_path_and_the_float_segment_distance_are_the_replaced_codes(shipped_lm):
    rng = np.random.default_rng(5)
    for p in _points(shipped_lm, rng, 1500):
        assert lm_module._distances_point_numpy(shipped_lm, *p) == reference_distances_point(shipped_lm, *p)
    # the module checks its float segment distance against numpy when it loads; where it does not match
    # (another numpy or CPU), distances_point uses the numpy path and the comparison above still holds
    if not lm_module._FLOATS_MATCH_NUMPY:
        pytest.skip("this machine's numpy rounds otherwise: distances_point uses the numpy path")
    line = rng.normal(size=50) * 10.0 + 1j * rng.normal(size=50) * 3.0
    for q in (rng.normal(size=400) * 10.0 + 1j * rng.normal(size=400) * 3.0).tolist():
        for s in range(line.size - 1):
            a, b = complex(line[s]), complex(line[s + 1])
            assert lm_module._segment_distance(
                q.real, q.imag, a.real, a.imag, b.real, b.imag
            ) == _ref_polyline_distance(q, line[s : s + 2])


def test_a_non_finite_position_gives_the_numpy_codes_numbers(shipped_lm):
    for p in ((math.nan, 1.0, 2.0), (-44.0, math.inf, 0.0), (-44.0, 3.0, -math.inf)):
        new, ref = distances_point(shipped_lm, *p), reference_distances_point(shipped_lm, *p)
        assert [repr(v) for v in new] == [repr(v) for v in ref]


def test_the_fused_multiply_add_is_exact():
    rng = np.random.default_rng(9)
    values = np.concatenate(
        (
            rng.normal(size=3000) * 30.0,
            rng.normal(size=300) * 1e-200,
            rng.normal(size=300) * 1e100,
            [0.0, -0.0, 1e-310, 5e-324],
        )
    )
    for a, b, c in rng.choice(values, size=(20000, 3)).tolist():
        assert lm_module._fma(a, b, c) == float(Fraction(a) * Fraction(b) + Fraction(c)), (a, b, c)


@pytest.mark.parametrize("b_receiver", [13.91, 30.0, 5.0])
def test_untrusted_cause_and_its_phrase_are_the_replaced_reason(shipped_lm, b_receiver):
    rng = np.random.default_rng(11)
    for i, p in enumerate(_points(shipped_lm, rng, 3000)):
        d = distances_point(shipped_lm, *p)
        inside = i % 13 != 0
        ref = reference_untrusted_reason(RULE, shipped_lm, p[0], d, b_receiver, inside)
        cause = untrusted_cause(RULE, shipped_lm, p[0], d, b_receiver, inside)
        assert (cause is None) == (ref is None), (p, cause, ref)
        assert lm_module.untrusted_reason(RULE, shipped_lm, p[0], d, b_receiver, inside) == ref
        assert lm_module.region_sizes_spans(RULE, -p[0] / shipped_lm.span_m) == reference_region_sizes_spans(
            RULE, -p[0] / shipped_lm.span_m
        )
