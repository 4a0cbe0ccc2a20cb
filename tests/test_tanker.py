"""The VC10 tanker: planform file, wing solution at M = 0.544, CL = 0.335, and bad input."""

import math

import numpy as np
import pytest

from aarwake.tanker.rollup import line_vortex_strengths
from aarwake.tanker import tablegen
from aarwake.shipped import default_table_path
from aarwake.runtime.table import read_table_meta
from aarwake.tanker.tablegen import (
    CostLimits,
    GridSettings,
    check_cost,
    parse_overrides,
    read_settings,
    read_tanker,
    regenerate,
)
from aarwake.tanker.model import (
    TankerError,
    isa_atmosphere,
    load_tanker,
    planform_sections,
    solve_tanker,
    tanker_from_dict,
)
from aarwake.shipped import default_tanker_path
from aarwake.tanker.model import tomllib

VC10 = default_tanker_path()


@pytest.fixture(scope="module")
def vc10():
    tanker = load_tanker(VC10)
    return tanker, solve_tanker(tanker)


def test_planform_reproduces_the_file_values():
    doc = tomllib.loads(VC10.read_text())["planform"]
    secs, _ = planform_sections(
        doc["span_m"],
        doc["area_m2"],
        doc["sweep_quarter_chord_deg"],
        doc["taper"],
        doc["dihedral_deg"],
        doc["kink_y_m"],
    )
    le = np.array([s.le_m for s in secs])
    c = np.array([s.chord_m for s in secs])
    # projected area of the two trapezoids, both halves
    area = 2 * sum(0.5 * (c[i] + c[i + 1]) * (le[i + 1, 1] - le[i, 1]) for i in range(2))
    assert area == pytest.approx(doc["area_m2"], rel=1e-12)
    assert 2 * le[-1, 1] == pytest.approx(doc["span_m"])
    assert c[-1] / c[0] == pytest.approx(doc["taper"])
    # outer-panel quarter-chord sweep
    q = le[:, 0] + 0.25 * c
    assert math.degrees(math.atan((q[2] - q[1]) / (le[2, 1] - le[1, 1]))) == pytest.approx(
        doc["sweep_quarter_chord_deg"]
    )
    # unswept trailing edge inboard of the kink
    te = le[:, 0] + c
    assert te[1] == pytest.approx(te[0])
    assert math.degrees(math.atan(le[2, 2] / le[2, 1])) == pytest.approx(doc["dihedral_deg"])


def test_isa_at_10000_ft_and_the_flight_speed():
    T, p, rho, a = isa_atmosphere(3048.0)
    # ISA tables: 268.34 K, 69.68 kPa, 0.9046 kg/m^3, 328.4 m/s
    assert (T, p, rho, a) == pytest.approx((268.338, 69682.0, 0.90464, 328.39), rel=2e-4)
    tanker = load_tanker(VC10)
    assert tanker.flight.V_mps == pytest.approx(0.544 * a)


def test_lift_from_the_circulation_equals_the_target_CL(vc10):
    tanker, sol = vc10
    assert sol.coefficients["CL"] == pytest.approx(0.335, abs=1e-9)
    # independent of the loads module: Kutta-Joukowski on the bound legs with the freestream only,
    # L = rho V sum(Gamma dy), turned into stability axes
    lat = sol.lattice
    a, b = sol.to_T(lat.bound_a_m), sol.to_T(lat.bound_b_m)
    V = tanker.flight.V_mps
    onset = np.array([-V, 0.0, 0.0])
    force = np.cross(onset, b - a) * sol.gamma_m2ps[:, None]  # per unit density
    lift = -force[:, 2].sum()
    CL = 2 * lift / (V * V * tanker.aircraft.S_ref_m2)
    assert CL == pytest.approx(0.335, rel=0.01)
    # the wake's impulse: L = rho V sum(gamma_j y_j) over the line vortices leaving the trailing edge
    te = sol.trailing_edge_points_T_m()
    gam = line_vortex_strengths(sol.to_T(lat.te_a_m), sol.to_T(lat.te_b_m), sol.gamma_m2ps, te)
    assert 2 * np.sum(gam * te[:, 1]) / (V * tanker.aircraft.S_ref_m2) == pytest.approx(CL, rel=1e-9)


def test_prandtl_glauert_raises_the_lift_slope_by_less_than_one_over_beta(vc10):
    tanker, sol = vc10
    doc = tomllib.loads(VC10.read_text())
    doc["flight"]["mach"] = 0.01  # incompressible for practical purposes (beta = 0.99995)
    sol0 = solve_tanker(tanker_from_dict(doc, "M0.01"))
    # zero-lift angle is zero (untwisted flat wing), so CL_alpha ~ CL / alpha
    ratio = sol0.alpha_rad / sol.alpha_rad
    beta = math.sqrt(1 - 0.544**2)
    assert 1.05 < ratio < 1 / beta
    assert 2.0 < math.degrees(sol.alpha_rad) < 8.0


def test_span_loading_is_symmetric_positive_and_falls_to_the_tips(vc10):
    tanker, sol = vc10
    y, gam, ccl = sol.span_loading()
    assert len(y) == 60
    assert np.allclose(y, -y[::-1])
    assert np.allclose(gam, gam[::-1], rtol=1e-9)
    assert np.all(gam > 0)
    half = gam[30:]
    assert np.all(np.diff(half) < 0)
    assert half[-1] < 0.35 * half[0]
    assert np.allclose(ccl, 2 * gam / (tanker.flight.V_mps * tanker.mean_chord_m))


def test_trailing_edge_points_are_the_61_strip_edges(vc10):
    _, sol = vc10
    te = sol.trailing_edge_points_T_m()
    assert te.shape == (61, 3)
    assert np.all(np.diff(te[:, 1]) > 0)
    assert te[30, 1] == pytest.approx(0.0, abs=1e-12)
    assert np.allclose(np.diff(te[:, 1]), 44.55 / 60)
    # behind the apex, in stability axes
    assert np.all(te[:, 0] < 0)


# ---------------------------------------------------------------------------------- bad input
def _write_variant(tmp_path, edit):
    doc_text = VC10.read_text()
    lines = doc_text.splitlines()
    lines = edit(lines)
    p = tmp_path / "tanker.toml"
    p.write_text("\n".join(lines) + "\n")
    return p


def _replace(key, value):
    def edit(lines):
        out = []
        for line in lines:
            if line.split("=")[0].strip() == key:
                if value is not None:
                    out.append(f"{key} = {value}")
            else:
                out.append(line)
        return out

    return edit


@pytest.mark.parametrize(
    "key, value, expected",
    [
        ("span_m", None, "missing field 'span_m'"),
        ("span_m", "-44.55", "'span_m' must be > 0"),
        ("kink_y_m", "30.0", "'kink_y_m' = 30.0 lies outside the semispan"),
        ("kink_y_m", "-1.0", "'kink_y_m' = -1.0 lies outside the semispan"),
        ("n_span_per_side", "0", "'n_span_per_side' must be a whole number >= 1"),
        ("n_chord", "0", "'n_chord' must be a whole number >= 1"),
        ("delta_spans", "0.0", "'delta_spans' must be > 0"),
        ("delta_spans", "-0.01", "'delta_spans' must be > 0"),
        ("mach", None, "missing field 'mach'"),
        ("CL", '"high"', "'CL' must be a finite number"),
        ("step_mean_chords", "0", "'step_mean_chords' must be > 0"),
    ],
)
def test_bad_field_names_field_and_file_and_writes_no_table(tmp_path, key, value, expected):
    path = _write_variant(tmp_path, _replace(key, value))
    out = tmp_path / "out" / "table.npz"
    with pytest.raises(TankerError) as err:
        regenerate(path, out, progress=False)
    assert expected in str(err.value)
    assert str(path) in str(err.value)
    assert not out.exists()
    assert not list(tmp_path.rglob("*.part"))


# runaway settings: each refused before any work, naming field, file, estimate, limit
@pytest.mark.parametrize(
    "item, expected",
    [
        (
            "wake.step_mean_chords=1e-9",
            [
                "step_mean_chords = 1e-09",
                "min on two cores (limit 30 min)",
                "GB of memory (limit 8 GB)",
                "make [wake] step_mean_chords larger",
            ],
        ),
        (
            "planform.n_chord=1000",
            ["60,000 lattice panels", "wing 30 x 1000", "about 231 GB of memory (limit 8 GB)", "use fewer panels"],
        ),
        ("grid.y_max_spans=100", ["field 'y_max_spans' = 100", "must be <= 3 spans", "default is 0.8"]),
        ("grid.z_spans=[-100,100]", ["field 'z_spans' = [-100.0, 100.0]", "within [-3, 3] spans"]),
    ],
)
def test_runaway_settings_are_refused_before_any_work(tmp_path, monkeypatch, item, expected):
    def no_work(*args, **kwargs):
        raise AssertionError("the run started although its settings should have been refused")

    monkeypatch.setattr(tablegen, "build_table", no_work)
    out = tmp_path / "out" / "table.npz"
    with pytest.raises(TankerError) as err:
        regenerate(VC10, out, parse_overrides([item]), progress=False)
    message = str(err.value)
    assert str(VC10) in message
    for text in expected:
        assert text in message, (text, message)
    assert not out.exists()
    assert not list(tmp_path.rglob("*.part"))


def test_the_command_line_refuses_a_runaway_step_and_offers_the_override(tmp_path, capsys):
    out = tmp_path / "t.npz"
    from aarwake.cli import main

    assert main(["regenerate", "--quiet", "-o", str(out), "--set", "wake.step_mean_chords=1e-9"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("aarwake: error: tanker file ") and "step_mean_chords" in err and "--max-minutes" in err
    assert not out.exists() and not list(tmp_path.rglob("*.part"))
    with pytest.raises(SystemExit):
        main(["regenerate", "--help"])
    help_text = capsys.readouterr().out
    assert "--max-minutes" in help_text and "--max-memory-gb" in help_text


def _estimate(overrides, limits=None):
    limits = CostLimits() if limits is None else limits
    tanker = read_tanker(VC10, overrides)
    return check_cost(tanker, *read_settings(tanker), limits=limits)


def test_the_estimate_counts_what_the_shipped_regeneration_made():
    meta = read_table_meta(default_table_path())
    est = _estimate(None)
    assert est.n_segments == meta["n_segments"] and est.n_steps == meta["n_steps"]
    assert est.n_line_vortices == meta["n_line_vortices"]
    # the grid's bound (finest spacing everywhere) holds the designed grid on every axis
    assert all(bound >= n for bound, n in zip(est.grid_shape, meta["grid_shape"]))
    assert est.n_nodes < 4 * np.prod(meta["grid_shape"])


def test_a_table_refined_twice_in_every_setting_passes_the_check():
    g = GridSettings()
    refined = {
        "grid": {
            k: getattr(g, k) / 2
            for k in ("h_fine_y_m", "h_fine_z_m", "h_max_y_m", "h_max_z_m", "h_x_upstream_m", "h_x_downstream_m")
        },
        "wake": {"step_mean_chords": 0.0625},
        "planform": {"n_span_per_side": 60, "n_chord": 4},
    }
    default, est = _estimate(None), _estimate(refined)
    limits = CostLimits()
    assert est.n_panels == 4 * default.n_panels and abs(est.n_steps - 2 * default.n_steps) <= 1
    # far costlier than the shipped run, yet inside the limits with room
    assert est.seconds > 20 * default.seconds
    assert est.seconds < 0.5 * 60 * limits.max_minutes
    assert est.memory_bytes < 0.5 * 1e9 * limits.max_memory_gb


def test_raised_limits_let_a_deliberate_big_run_through_the_check():
    big = {"planform": {"n_chord": 1000}}
    with pytest.raises(TankerError, match="n_chord"):
        _estimate(big)
    est = _estimate(big, CostLimits(max_minutes=1000.0, max_memory_gb=1000.0))
    assert est.memory_bytes / 1e9 == pytest.approx(230.4, rel=0.01)


def test_missing_and_unreadable_files_are_named(tmp_path):
    with pytest.raises(TankerError, match="no such file"):
        load_tanker(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[planform\nspan_m = 3")
    with pytest.raises(TankerError, match=f"{bad}.*not valid TOML"):
        load_tanker(bad)


def test_unknown_setting_is_named(tmp_path):
    path = _write_variant(tmp_path, lambda lines: [ln.replace("rollup_spans", "rolup_spans") for ln in lines])
    with pytest.raises(TankerError, match="rolup_spans"):
        regenerate(path, tmp_path / "t.npz", progress=False)
    assert not (tmp_path / "t.npz").exists()


def test_a_sections_file_in_the_lattice_format_gives_the_same_tanker(tmp_path, vc10):
    # the alternative to [planform]: [aircraft] and [[surfaces]] as the lattice core reads them
    tanker, sol = vc10
    secs = tanker.aircraft.surfaces[0].sections
    rows = ",\n  ".join(
        f"{{ le_m = [{s.le_m[0]!r}, {s.le_m[1]!r}, {s.le_m[2]!r}], chord_m = {s.chord_m!r} }}" for s in secs
    )
    text = f"""
[aircraft]
name = "VC10 by sections"
S_ref_m2 = 272.4
c_ref_m = {272.4 / 44.55!r}
b_ref_m = 44.55

[[surfaces]]
name = "wing"
kind = "wing"
n_span = 30
n_chord = 2
sections = [
  {rows},
]

[flight]
mach = 0.544
CL = 0.335
altitude_m = 3048.0
"""
    path = tmp_path / "by_sections.toml"
    path.write_text(text)
    other = solve_tanker(load_tanker(path))
    assert other.alpha_rad == pytest.approx(sol.alpha_rad, rel=1e-12)
    assert np.allclose(other.gamma_m2ps, sol.gamma_m2ps, rtol=1e-12)


@pytest.mark.slow
def test_a_lattice_too_large_for_memory_is_refused_by_name_outside_regenerate_too(tmp_path):
    """solve_tanker (the span-loading plot, the study) has no cost check of its own: the lattice
    core refuses a system that would not fit in memory before allocating it, naming the file."""
    src = default_tanker_path().read_text()
    assert "\nn_chord = 2\n" in src
    big = tmp_path / "big.toml"
    big.write_text(src.replace("\nn_chord = 2\n", "\nn_chord = 1000\n"))
    with pytest.raises(TankerError, match=r"big\.toml: a lattice of 60,000 panels needs about 230 GB") as caught:
        solve_tanker(load_tanker(big))
    assert "fewer spanwise or chordwise panels" in str(caught.value)
    # the limit counts the loads' force-influence array, not only the set-up: 12,000 panels
    # (9.2 GB with the loads, 5.8 GB for the set-up alone) is refused too
    mid = tmp_path / "mid.toml"
    mid.write_text(src.replace("\nn_chord = 2\n", "\nn_chord = 200\n"))
    with pytest.raises(TankerError, match="12,000 panels"):
        solve_tanker(load_tanker(mid))
