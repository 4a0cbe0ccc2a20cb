"""The wake plots: their data against closed-form vortex results, and the PNG files they write."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aarwake import axes_drawing, plots
from aarwake.runtime.table import load_table

SPAN_M = 44.55
SEMI_M = math.pi / 4 * SPAN_M / 2  # the horseshoe's trailing vortices (aarwake.tanker.horseshoe)
LENGTH_M = 5 * SPAN_M


@pytest.fixture(scope="module")
def table(small_table):
    return load_table(small_table)


def _segment_speed(gamma, d, cos1, cos2, delta):
    """|v| of a smoothed straight segment at distance d: Gamma/(4 pi d) (cos1 - cos2) d^2/(d^2 + delta^2)."""
    return gamma / (4 * math.pi * d) * (cos1 - cos2) * d * d / (d * d + delta * delta)


def test_spanwise_downwash_on_the_centre_line_is_the_closed_form(table):
    """Downwash at (-b, 0, 0) from the bound vortex and two finite trailing vortices, exactly."""
    gamma = table.gamma_m[0] * table.V_ref_mps
    delta = table.meta["delta_m"]
    b, s = SPAN_M, SEMI_M
    # trailing legs from x = 0 to x = -5b, point at x = -b, distance s; both add downwash
    trailing = 2 * _segment_speed(gamma, s, b / math.hypot(b, s), -(4 * b) / math.hypot(4 * b, s), delta)
    # bound leg from y = -s to s at x = 0, point at distance b behind it
    bound = _segment_speed(gamma, b, s / math.hypot(s, b), -s / math.hypot(s, b), delta)
    data = plots.spanwise_downwash(table, -b, [0.0], n_points=3)  # y = -y_max, 0, y_max
    assert data["y_m"][1] == 0.0
    assert data["w_direct_mps"][0, 1] == pytest.approx(trailing + bound, rel=1e-12)
    # the table (trilinear between nodes of the same kernel) is close to it at the centre line
    assert data["w_table_mps"][0, 1] == pytest.approx(trailing + bound, rel=2e-2)


def test_spanwise_downwash_is_symmetric_and_upwash_outboard(table):
    data = plots.spanwise_downwash(table, -SPAN_M, [2.0, 6.0], n_points=201)
    w = data["w_direct_mps"]
    np.testing.assert_allclose(w, w[:, ::-1], rtol=0, atol=1e-12 * np.abs(w).max())
    outboard = np.abs(data["y_m"]) > SEMI_M + 5.0
    assert np.all(w[:, outboard] < 0)  # upwash outside the vortices
    assert np.all(w[:, np.abs(data["y_m"]) < SEMI_M - 5.0] > 0)  # downwash between them
    # the line spans exactly the grid's y range, so the table's curve is defined everywhere on it
    assert np.all(np.isfinite(data["w_table_mps"]))
    assert plots.spanwise_downwash(table, -SPAN_M, [50.0], n_points=5)["w_table_mps"].size == 5
    assert np.all(np.isnan(plots.spanwise_downwash(table, -SPAN_M, [50.0], n_points=5)["w_table_mps"]))


def test_wake_crossings_find_the_trailing_vortices(table):
    y, z, g = plots.wake_crossings(table, -2 * SPAN_M)
    order = np.argsort(y)
    np.testing.assert_allclose(y[order], [-SEMI_M, SEMI_M], rtol=1e-12)
    np.testing.assert_allclose(z, 0.0, atol=1e-12)
    gamma = table.gamma_m[0] * table.V_ref_mps
    # right-hand rule about -x: the starboard vortex positive, the port one negative
    np.testing.assert_allclose(g[order], [-gamma, gamma], rtol=1e-12)
    assert plots.wake_crossings(table, -6 * SPAN_M)[0].size == 0  # beyond the wake's end


def test_wake_crossings_follow_the_generator_layout():
    """With meta's layout, crossings are sorted by line vortex and the wing's legs are left out."""
    from aarwake.runtime.table import WakeTable

    n_f, n_steps = 3, 2
    wing = np.array([[[0.0, -1.0, 0.0], [-2.5, -1.0, 0.0]]])  # an on-wing leg that crosses the plane too
    # row-major marched wake with rows at x = -1, -2, -3 (row 0 at the trailing edge x = -1), the
    # starboard line vortex's trailing edge further aft (swept wing), so rows cross at other places
    te = np.array([[-1.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [-1.5, 1.0, 0.0]])
    rows = np.stack([te + [-k, 0.0, 0.1 * k] for k in range(n_steps + 1)])
    marched = np.stack((rows[:-1], rows[1:]), axis=2).reshape(-1, 2, 3)
    ext = np.stack((rows[-1], rows[-1] + [-100.0, 0, 0]), axis=1)
    seg = np.concatenate((wing, marched, ext))
    gam = np.concatenate(([1.0], np.tile([-1.0, 0.0, 1.0], n_steps + 1)))
    t = WakeTable(
        x_m=np.array([-3.0, -1.0]),
        y_m=np.array([-1.0, 1.0]),
        z_m=np.array([-1.0, 1.0]),
        vel=np.zeros((2, 2, 2, 3)),
        grad=np.zeros((2, 2, 2, 3, 3)),
        segments_m=seg,
        gamma_m=gam,
        meta={"V_ref_mps": 1.0, "span_m": 2.0, "n_line_vortices": n_f, "n_steps": n_steps},
    )
    y, z, g = plots.wake_crossings(t, -2.2)
    np.testing.assert_allclose(y, [-1.0, 0.0, 1.0])  # port to starboard, whatever the row
    np.testing.assert_allclose(g, [-1.0, 0.0, 1.0])
    np.testing.assert_allclose(z, [0.12, 0.12, 0.07])


@pytest.mark.slow  # draws all five figures; test_first_hour's plots keep drawing in the fast tier
def test_plots_write_readable_pngs(table, tmp_path):
    import matplotlib.image

    written = plots.plot_wake(table, tmp_path)
    written.append(plots.plot_axes_drawing(tmp_path / "axes.png"))
    assert len(written) == 5
    for path in written:
        image = matplotlib.image.imread(path)
        assert image.shape[0] >= 600 and image.shape[1] >= 900
        assert image[..., :3].std() > 0.05  # something is drawn


def test_plot_errors_name_the_problem(table, tmp_path):
    with pytest.raises(ValueError, match="outside the table's grid"):
        plots.plot_oyz_contours(table, tmp_path / "o.png", x_spans=-10.0)
    with pytest.raises(ValueError, match="outside the table's grid"):
        plots.plot_spanwise_downwash(table, tmp_path / "f.png", x_spans=-10.0)
    with pytest.raises(ValueError, match="none of the stations"):
        plots.plot_wake_cross_sections(table, tmp_path / "s.png", stations_spans=(8.0,))
    with pytest.raises(ValueError, match="none of the stations"):
        plots.plot_tip_vortex_rollup(table, tmp_path / "t.png", stations_spans=(8.0,))
    with pytest.raises(ValueError, match="unknown plot"):
        plots.plot_wake(table, tmp_path, which=["fig9"])
    assert not list(tmp_path.iterdir())  # nothing half-written


def test_span_loading_carries_the_lift_and_marks_the_kink(tmp_path):
    """The tanker's span loading: it integrates to the lattice's CL, is symmetric, and the kink is the file's."""
    import matplotlib.image

    from aarwake.shipped import default_tanker_path
    from aarwake.tanker.model import load_tanker, solve_tanker, tomllib

    tanker = load_tanker(default_tanker_path())
    sol = solve_tanker(tanker)
    d = plots.span_loading(sol)
    # the integral of c cl / c_mean over 2y/b is 2 CL (the strips tile the span)
    assert np.sum(d["ccl_over_cmean"] * d["width_eta"]) == pytest.approx(2 * d["CL"], rel=2e-3)
    np.testing.assert_allclose(d["ccl_over_cmean"], d["ccl_over_cmean"][::-1], rtol=1e-9)
    np.testing.assert_allclose(d["gamma_over_Vb"], d["ccl_over_cmean"] * tanker.mean_chord_m / (2 * tanker.span_m))
    planform = tomllib.loads(default_tanker_path().read_text())["planform"]
    assert d["breaks_eta"] == pytest.approx([planform["kink_y_m"] / (planform["span_m"] / 2)])
    path = plots.plot_span_loading(sol, tmp_path / "span_loading.png")
    image = matplotlib.image.imread(path)
    assert image.shape[0] >= 600 and image.shape[1] >= 900
    assert image[..., :3].std() > 0.05  # something is drawn


def test_the_axes_drawing_shows_the_modelled_planforms():
    """The drawing's outlines are the files' surfaces: the VC10's unswept inboard trailing edge
    ends at the kink, the Tornado's wing spans its b_ref, the tanker's apex is at the origin."""
    from aarwake.lattice.geometry import load_aircraft
    from aarwake.shipped import default_receiver_path
    from aarwake.shipped import default_tanker_path
    from aarwake.tanker.model import load_tanker, read_toml_document

    tanker = load_tanker(default_tanker_path()).aircraft
    ((y, x),) = axes_drawing._plan_outlines(tanker)
    assert x.max() == pytest.approx(0.0, abs=1e-9) and np.ptp(y) == pytest.approx(tanker.b_ref_m)
    kink_y = read_toml_document(default_tanker_path())["planform"]["kink_y_m"]
    root_te = x[np.isclose(y, 0.0)].min()
    inboard_te = np.isclose(x, root_te) & (np.abs(y) > 0)  # trailing-edge points level with the root's
    assert np.abs(y[inboard_te]) == pytest.approx(kink_y)
    receiver = load_aircraft(default_receiver_path())
    outlines = axes_drawing._plan_outlines(receiver, ("wing", "tailplane"))
    assert len(outlines) == 2 and np.ptp(outlines[0][0]) == pytest.approx(receiver.b_ref_m)
