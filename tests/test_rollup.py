"""The free-wake roll-up: an analytic vortex pair, circulation and impulse conservation, Fig. 1."""

import numpy as np
import pytest

from aarwake.kernel import induced_velocity
from aarwake.tanker.rollup import march_wake
from aarwake.tanker.tablegen import compute_wake, read_settings
from aarwake.shipped import default_tanker_path
from aarwake.tanker.model import load_tanker


@pytest.fixture(scope="module")
def vc10_wake():
    tanker = load_tanker(default_tanker_path())
    wake_settings, _ = read_settings(tanker)
    return compute_wake(tanker, wake_settings, progress=False)


def test_a_vortex_pair_descends_at_the_analytic_speed():
    # two line vortices 2 s apart, the starboard one positive about -x: mutual induction
    # carries both down (z+) at w = Gamma d / (2 pi (d^2 + delta^2)) for the smoothed kernel
    G, s, delta, V = 300.0, 15.0, 0.4, 180.0
    te = np.array([[0.0, -s, 0.0], [0.0, s, 0.0]])
    gam = np.array([-G, G])
    wake = march_wake(te, gam, np.zeros((0, 2, 3)), np.zeros(0), V, 0.75, 400, delta, 1e5)
    d = 2 * s
    w_inf = G * d / (2 * np.pi * (d * d + delta * delta))
    L = 0.75 * 400
    end = wake.points_T_m[-1]
    # a row at distance x behind the start sees the other vortex's upstream part (0..x) and its
    # downstream continuation: w(x) = w_inf (1 + x / sqrt(x^2 + d^2)) / 2; the drop is its integral / V
    drop = w_inf / V * 0.5 * (L + np.hypot(L, d) - d)
    assert end[:, 2] == pytest.approx(np.full(2, drop), rel=1e-3)
    # the pair stays symmetric and keeps its spacing (no lateral drift for an isolated pair)
    assert end[1, 1] == pytest.approx(-end[0, 1], abs=1e-9)
    assert end[1, 1] == pytest.approx(s, abs=1e-3)
    assert wake.points_T_m[-1, 0, 0] == pytest.approx(-L)


def test_starboard_circulation_equals_the_root_bound_circulation(vc10_wake):
    wake = vc10_wake.wake
    root = vc10_wake.solution.lattice.strip_sum(vc10_wake.solution.gamma_m2ps).max()
    # the line vortices keep their strengths; none crosses the plane of symmetry as the wake rolls up
    y = wake.points_T_m[..., 1]
    starboard = wake.gamma_m2ps[y[0] > 0]
    assert np.all(y[:, y[0] > 0] > 0)
    assert np.all(y[:, y[0] < 0] < 0)
    assert starboard.sum() == pytest.approx(root, rel=1e-9)
    assert wake.starboard_circulation_m2ps() == pytest.approx(root, rel=1e-9)


def _contour(x, Y, Z, n_panels=300, order=6):
    """Gauss-Legendre nodes and weighted tangents around (0,-Z) -> (0,Z) -> (Y,Z) -> (Y,-Z) -> (0,-Z)."""
    t, w = np.polynomial.legendre.leggauss(order)
    corners = np.array([[0, -Z], [0, Z], [Y, Z], [Y, -Z], [0, -Z]], float)
    pts, dl = [], []
    for a, b in zip(corners[:-1], corners[1:]):
        # cluster the panels near the sheet (|z| small) and the plane of symmetry with a cubic map
        u = np.linspace(-1, 1, n_panels + 1)
        u = 0.5 * (u + u**3)
        for u0, u1 in zip(u[:-1], u[1:]):
            s = 0.5 * (u0 + u1) + 0.5 * (u1 - u0) * t
            p = 0.5 * (a + b)[None] + 0.5 * (b - a)[None] * s[:, None]
            pts.append(p)
            dl.append(np.outer(0.5 * (u1 - u0) * w, 0.5 * (b - a)))
    p2, d2 = np.concatenate(pts), np.concatenate(dl)
    pts3 = np.column_stack((np.full(len(p2), x), p2))
    dl3 = np.column_stack((np.zeros(len(p2)), d2))
    return pts3, dl3


def test_circulation_around_the_starboard_half_is_conserved_downstream(vc10_wake):
    # line integral of the velocity around the starboard half of the plane x = const (3 spans
    # out in y and z): the circulation of the line vortices it encloses, at every station
    b = vc10_wake.tanker.span_m
    seg, gam = vc10_wake.segments()
    circulation = []
    for x_spans in (-0.5, -1.0, -3.0):
        pts, dl = _contour(x_spans * b, 3 * b, 3 * b)
        v = induced_velocity(pts, seg, gam, vc10_wake.wake.delta_m)
        circulation.append(np.sum(v * dl))
    # Krasny smoothing spreads each vortex's circulation with algebraic tails, so a little of it
    # (about 0.15 %) lies outside the contour, which runs 0.74 m from the root vortices
    assert circulation == pytest.approx(np.full(3, vc10_wake.wake.starboard_circulation_m2ps()), rel=3e-3)
    assert np.ptp(circulation) < 5e-4 * circulation[0]


def test_lateral_impulse_centroid_is_conserved_and_the_wake_descends(vc10_wake):
    # 2-D vortex dynamics conserves the circulation-weighted y of each half (the lift's impulse);
    # the centroid's z grows (the wake descends under its own downwash)
    wake = vc10_wake.wake
    p = wake.points_T_m
    st = p[0, :, 1] > 0
    g = wake.gamma_m2ps[st]
    yc = (p[:, st, 1] * g).sum(axis=1) / g.sum()
    zc = (p[:, st, 2] * g).sum(axis=1) / g.sum()
    assert np.ptp(yc) < 2e-3 * yc[0]
    # elliptic loading would put it at pi/4 of the semispan; the VC10's kinked loading is near that
    assert 0.72 < yc[0] / (0.5 * vc10_wake.tanker.span_m) < 0.80
    assert np.all(np.diff(zc[10:]) > 0)


def test_downwash_at_one_span_peaks_near_the_tip_vortex_and_turns_to_upwash_outboard(vc10_wake):
    # the note's Fig. 1: spanwise distribution of downwash one span downstream
    b = vc10_wake.tanker.span_m
    seg, gam = vc10_wake.segments()
    p = vc10_wake.wake.points_T_m
    row = p[np.argmin(np.abs(p[:, -1, 0] + b))]
    z_tip = row[-1, 2]
    y = np.linspace(0.0, 0.8 * b, 801)
    pts = np.column_stack((np.full_like(y, -b), y, np.full_like(y, z_tip)))
    W = induced_velocity(pts, seg, gam, vc10_wake.wake.delta_m)[:, 2]
    i_peak = int(np.argmax(W))
    i_up = int(np.argmin(W))
    # the peak downwash lies near the tip vortex (outer 15 % of the semispan) ...
    assert 0.85 * 0.5 * b < y[i_peak] < 0.5 * b
    # ... well above the downwash at the centreline (large gradients near the tip vortex) ...
    assert W[i_peak] > 1.4 * W[0] > 0
    # ... and just outboard the flow is an upwash, strongest close to the tip, all the way out
    assert y[i_peak] < y[i_up] < y[i_peak] + 0.1 * b
    assert np.all(W[y > y[i_peak] + 0.05 * b] < 0)
    assert np.all(W[y < 0.8 * 0.5 * b] > 0)


def test_the_march_is_deterministic(vc10_wake):
    tanker = vc10_wake.tanker
    again = compute_wake(tanker, vc10_wake.wake_settings, progress=False)
    assert np.array_equal(again.wake.points_T_m, vc10_wake.wake.points_T_m)


def test_march_rejects_bad_arguments():
    te = np.zeros((2, 3))
    with pytest.raises(ValueError, match="delta_m must be positive"):
        march_wake(te, np.ones(2), np.zeros((0, 2, 3)), np.zeros(0), 100.0, 1.0, 3, 0.0, 100.0)
    with pytest.raises(ValueError, match="n_steps"):
        march_wake(te, np.ones(2), np.zeros((0, 2, 3)), np.zeros(0), 100.0, 1.0, 0, 0.1, 100.0)
