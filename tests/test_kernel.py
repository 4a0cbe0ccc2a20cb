"""The smoothed Biot-Savart kernel against analytic limits and finite differences."""

import numpy as np
import pytest

from aarwake.kernel import induced_velocity, induced_velocity_gradient
from aarwake.tanker.layout import row_layout

GAMMA = 3.7  # m^2/s


def long_vortex(length=1e5):
    """A straight vortex along +x, long enough to stand for an infinite line."""
    return np.array([[[-length, 0.0, 0.0], [length, 0.0, 0.0]]])


@pytest.mark.parametrize("r", [0.5, 2.0, 10.0])
def test_long_vortex_far_from_core_is_gamma_over_2_pi_r(r):
    v = induced_velocity([[0.0, 0.0, r]], long_vortex(), [GAMMA], delta=0.0)[0]
    # right-hand rule about +x: at +z the air moves along -y
    assert v[0] == pytest.approx(0.0, abs=1e-12)
    assert v[1] == pytest.approx(-GAMMA / (2 * np.pi * r), rel=1e-6)
    assert v[2] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("r", [0.0, 0.01, 0.1, 0.3, 1.0, 5.0])
def test_smoothed_long_vortex_is_finite_and_matches_the_smoothed_profile(r):
    delta = 0.3
    v = induced_velocity([[0.0, r, 0.0]], long_vortex(), [GAMMA], delta=delta)[0]
    assert np.all(np.isfinite(v))
    # for an infinite line the kernel reduces to Gamma r / (2 pi (r^2 + delta^2))
    assert v[2] == pytest.approx(GAMMA * r / (2 * np.pi * (r * r + delta * delta)), rel=1e-6, abs=1e-12)
    assert abs(v[2]) <= GAMMA / (4 * np.pi * delta) * (1 + 1e-9)


def test_point_on_the_segment_line_and_at_its_end_points_gives_zero():
    seg = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]])
    pts = [[2.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 0.0, 0.0]]
    for delta in (0.0, 0.1):
        v = induced_velocity(pts, seg, [1.0], delta)
        assert np.all(np.isfinite(v))
        assert np.allclose(v, 0.0)


def test_closed_ring_field_matches_the_analytic_centre_value():
    # circular ring of radius R, N segments: centre velocity Gamma / (2 R)
    R, N = 2.0, 2000
    th = np.linspace(0, 2 * np.pi, N + 1)
    pts = np.stack((R * np.cos(th), R * np.sin(th), 0 * th), axis=1)
    seg = np.stack((pts[:-1], pts[1:]), axis=1)
    v = induced_velocity([[0.0, 0.0, 0.0]], seg, np.full(N, GAMMA), 0.0)[0]
    assert v[2] == pytest.approx(GAMMA / (2 * R), rel=1e-5)


@pytest.mark.parametrize("delta", [0.0, 0.25])
def test_gradient_matches_central_differences(delta):
    rng = np.random.default_rng(7)
    seg = rng.normal(size=(40, 2, 3))
    gam = rng.normal(size=40)
    p = rng.normal(size=(25, 3)) * 2.0
    v, G = induced_velocity_gradient(p, seg, gam, delta)
    assert np.allclose(v, induced_velocity(p, seg, gam, delta), rtol=1e-12, atol=1e-14)
    h = 1e-6
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        fd = (induced_velocity(p + e, seg, gam, delta) - induced_velocity(p - e, seg, gam, delta)) / (2 * h)
        np.testing.assert_allclose(G[:, i, :], fd, rtol=1e-5, atol=1e-7)


def test_closed_unsmoothed_loop_field_is_solenoidal_and_irrotational():
    # a closed polygon with delta = 0 is a potential flow away from the line vortex
    sq = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 0]], float)
    seg = np.stack((sq[:-1], sq[1:]), axis=1)
    p = np.array([[0.3, 0.4, 0.5], [2.0, -1.0, 0.3], [0.5, 0.5, -0.2]])
    _, G = induced_velocity_gradient(p, seg, np.ones(4), 0.0)
    assert np.allclose(np.trace(G, axis1=1, axis2=2), 0.0, atol=1e-12)
    assert np.allclose(G - np.swapaxes(G, 1, 2), 0.0, atol=1e-12)


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="delta"):
        induced_velocity([[0, 0, 0]], long_vortex(), [1.0], delta=-1.0)
    with pytest.raises(ValueError, match="segments"):
        induced_velocity([[0, 0, 0]], np.zeros((3, 3)), [1.0])
    with pytest.raises(ValueError, match="gamma"):
        induced_velocity([[0, 0, 0]], long_vortex(), [1.0, 2.0])


def _marched_rows(rng, n_rows=9, n_f=6):
    """A wake-like set of chained rows: n_f wavy line vortices marched aft in n_rows steps."""
    y0 = np.linspace(-5.0, 5.0, n_f)
    x = -np.arange(n_rows + 1)[:, None] * 0.8 + 0.0 * y0
    nodes = np.stack(
        [
            x + 0.0 * y0,
            y0 + 0.3 * np.sin(0.7 * x) + 0.05 * rng.normal(size=x.shape),
            0.2 * np.cos(0.5 * x + y0) + 0.05 * rng.normal(size=x.shape),
        ],
        axis=-1,
    )  # (n_rows + 1, n_f, 3)
    segments = np.stack([nodes[:-1], nodes[1:]], axis=2).reshape(-1, 2, 3)
    gamma_f = rng.normal(size=n_f)
    return nodes, segments, np.tile(gamma_f, n_rows)


@pytest.mark.parametrize("delta", [0.0, 0.3])
def test_the_row_kernel_equals_the_general_kernel_on_a_marched_wake(delta):
    """induced_velocity(rows=...) runs the marched rows through row_segment_velocity (one square
    root per pair): the same field to round-off, with other segments before and after the rows,
    at random points, at nodes and on a segment's line (the unsmoothed on-line rule)."""
    rng = np.random.default_rng(4)
    nodes, rows, gamma_rows = _marched_rows(rng)
    legs = rng.normal(size=(5, 2, 3))
    tail = rng.normal(size=(3, 2, 3)) - [8.0, 0.0, 0.0]
    segments = np.concatenate([legs, rows, tail])
    gamma = np.concatenate([rng.normal(size=5), gamma_rows, rng.normal(size=3)])
    a, b = rows[10]
    points = np.concatenate(
        [rng.uniform(-9, 2, (200, 3)) * [1, 1, 0.3], nodes.reshape(-1, 3)[::7], [a + 0.37 * (b - a), a + 1.6 * (b - a)]]
    )
    ref = induced_velocity(points, segments, gamma, delta)
    got = induced_velocity(points, segments, gamma, delta, rows=(5, 9, 6))
    assert np.all(np.isfinite(got))
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    assert np.abs(ref).max() > 0.1  # the comparison means something


def test_rows_that_are_not_a_marched_wake_are_refused():
    rng = np.random.default_rng(5)
    _, rows, gamma = _marched_rows(rng)
    p = np.zeros((1, 3))
    broken = rows.copy()
    broken[20, 1] += 0.1  # segment (3, 2) no longer ends where (4, 2) starts
    with pytest.raises(ValueError, match="not chained"):
        induced_velocity(p, broken, gamma, 0.1, rows=(0, 9, 6))
    varying = gamma.copy()
    varying[13] += 1.0
    with pytest.raises(ValueError, match="circulation changes along a line vortex"):
        induced_velocity(p, rows, varying, 0.1, rows=(0, 9, 6))
    with pytest.raises(ValueError, match="do not fit"):
        induced_velocity(p, rows, gamma, 0.1, rows=(1, 9, 6))


def test_a_zero_length_segment_contributes_nothing_and_stays_finite():
    p = np.array([[0.3, 0.2, -0.1], [1.0, 1.0, 1.0]])
    zero = np.array([[[1.0, 1.0, 1.0], [1.0, 1.0, 1.0]]])
    for delta in (0.0, 0.2):
        v = induced_velocity(p, zero, [2.0], delta)
        vg, g = induced_velocity_gradient(p, zero, [2.0], delta)
        assert np.array_equal(v, np.zeros_like(v)) and np.array_equal(vg, np.zeros_like(vg))
        assert np.array_equal(g, np.zeros_like(g))


def test_the_row_kernel_refuses_nodes_that_are_not_whole_rows():
    from aarwake.kernel import row_segment_velocity

    x = np.zeros(1)
    with pytest.raises(ValueError, match="n_rows"):
        row_segment_velocity(x, x, x, np.zeros(7), np.zeros(7), np.zeros(7), 3, np.ones(3), 0.1)
    with pytest.raises(ValueError, match="n_rows"):
        row_segment_velocity(x, x, x, np.zeros(3), np.zeros(3), np.zeros(3), 3, np.ones(3), 0.1)


def test_a_table_gives_its_row_layout_only_when_the_rows_are_exactly_a_marched_wake(tmp_path):
    """row_layout: the shipped table's rows; None (the general kernel for every segment)
    for a table without the layout in meta, chained only to 1e-11 m, or with a circulation that
    changes along a line vortex."""
    import dataclasses

    from aarwake.tanker.horseshoe import horseshoe_table
    from aarwake.runtime.table import WakeTable, load_table
    from aarwake.shipped import default_table_path

    shipped = load_table(default_table_path())
    first, n_rows, n_f = row_layout(shipped)
    assert (n_rows, n_f) == (shipped.meta["n_steps"], shipped.meta["n_line_vortices"])
    assert first + n_rows * n_f + n_f == shipped.segments_m.shape[0]  # then one extension per line vortex

    def variant(segments=None, gamma=None):
        fields = {f.name: getattr(shipped, f.name) for f in dataclasses.fields(WakeTable) if f.init}
        fields.update(
            segments_m=shipped.segments_m if segments is None else segments,
            gamma_m=shipped.gamma_m if gamma is None else gamma,
        )
        return WakeTable(**fields)

    nudged = np.array(shipped.segments_m, float)
    nudged[first + 5 * n_f + 3, 1, 2] += 1e-11
    assert row_layout(variant(segments=nudged)) is None
    changed = np.array(shipped.gamma_m, float)
    changed[first + 7 * n_f + 2] *= 1.001
    assert row_layout(variant(gamma=changed)) is None
    assert row_layout(variant()) == (first, n_rows, n_f)
    assert row_layout(horseshoe_table(tmp_path / "hs.npz", spacing_m=5.0)) is None
