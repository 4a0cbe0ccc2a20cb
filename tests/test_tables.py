"""The shipped wake table: contract, accuracy of the grid, regeneration, atomic writes."""

import json

import numpy as np
import pytest

from aarwake.shipped import default_table_path
from aarwake.runtime.table import load_table
from aarwake.tanker.tablegen import accuracy_report, design_grid, min_distance_to_segments, regenerate, wake_bands
from aarwake.tanker.model import TankerError
from aarwake.shipped import default_tanker_path
from aarwake.tanker.layout import line_vortices

#: a coarse grid with the shipped wake: seconds, not tens of seconds
COARSE = {
    "grid": {
        "h_fine_y_m": 1.6,
        "h_fine_z_m": 1.6,
        "growth_y": 0.4,
        "growth_z": 0.4,
        "h_max_y_m": 8.0,
        "h_max_z_m": 8.0,
        "h_x_upstream_m": 10.0,
        "h_x_downstream_m": 20.0,
    }
}


@pytest.fixture(scope="module")
def shipped():
    return load_table(default_table_path())


@pytest.fixture(scope="module")
def coarse(tmp_path_factory):
    out = tmp_path_factory.mktemp("tables") / "coarse.npz"
    table = regenerate(default_tanker_path(), out, overrides=COARSE, progress=False, accuracy_points=200)
    return out, table


def test_shipped_table_keeps_the_file_contract(shipped):
    path = default_table_path()
    assert path.stat().st_size <= 16e6
    m = shipped.meta
    for key in (
        "tanker",
        "span_m",
        "area_m2",
        "mean_chord_m",
        "mach",
        "CL",
        "alpha_deg",
        "V_ref_mps",
        "delta_m",
        "n_spanwise",
        "n_chordwise",
        "step_m",
        "rollup_length_m",
        "generator",
        "settings",
    ):
        assert key in m, key
    assert (m["mach"], m["CL"], m["n_spanwise"], m["n_chordwise"]) == (0.544, 0.335, 60, 2)
    b = m["span_m"]
    assert m["delta_m"] == pytest.approx(0.01 * b)
    assert m["step_m"] == pytest.approx(m["mean_chord_m"] / 8)
    assert m["rollup_length_m"] >= 5 * b
    # the grid covers the specified domain: 0.5 to 3 spans behind, |y| <= 0.8 b, -0.3 b to 0.5 b in z
    (x0, x1), (y0, y1), (z0, z1) = shipped.bounds_m
    assert x0 <= -3 * b + 1e-9 and x1 >= -0.5 * b - 1e-9
    assert y0 <= -0.8 * b + 1e-9 and y1 >= 0.8 * b - 1e-9
    assert z0 <= -0.3 * b + 1e-9 and z1 >= 0.5 * b - 1e-9
    # segments: wing legs, 61 line vortices x n_steps, one far-wake extension each
    assert shipped.segments_m.shape[0] == 3 * 120 + 61 * m["n_steps"] + 61
    assert shipped.vel.dtype == np.float32
    # the generator's own 10,000-point error table travels with the file
    acc = m["accuracy"]
    assert acc["n_points"] == 10_000
    assert acc["velocity"]["p95"] <= 1e-3 and acc["velocity"]["p99"] <= 5e-3 and acc["dWdy"]["p95"] <= 5e-4


@pytest.mark.slow
def test_interpolated_table_matches_the_direct_kernel_sum(shipped):
    # the accuracy targets at 10,000 points, measured live (docs/tanker_wake.md's table)
    report, pts = accuracy_report(shipped, n_points=10_000)
    assert len(pts) == 10_000
    d = min_distance_to_segments(pts, shipped.segments_m)
    assert d.min() >= 3 * shipped.meta["delta_m"]
    assert report["velocity"]["p95"] <= 1e-3
    assert report["velocity"]["p99"] <= 5e-3
    assert report["dWdy"]["p95"] <= 5e-4


@pytest.mark.slow
def test_regeneration_at_reduced_resolution_agrees_with_the_shipped_table(shipped, coarse):
    out, table = coarse
    again = load_table(out)
    # same wake: the roll-up does not depend on the grid, and the run is deterministic
    assert np.allclose(again.segments_m, shipped.segments_m, rtol=0, atol=1e-9)
    # the centre line vortex's circulation is zero by symmetry, i.e. round-off: an absolute floor
    # of 1e-12 of the largest circulation keeps the 1e-12 relative test meaningful for the rest
    assert np.allclose(again.gamma_m, shipped.gamma_m, rtol=1e-12, atol=1e-12 * np.abs(shipped.gamma_m).max())
    assert again.meta["overrides"] == COARSE
    # the coarse table's nodes are exact samples; the shipped table interpolated there agrees
    X, Y, Z = np.meshgrid(again.x_m, again.y_m, again.z_m, indexing="ij")
    nodes = np.stack((X, Y, Z), axis=-1).reshape(-1, 3)
    vel = again.vel.reshape(-1, 3)
    grad = again.grad.reshape(-1, 3, 3)
    far = min_distance_to_segments(nodes, shipped.segments_m) >= 3 * shipped.meta["delta_m"]
    v_i, g_i, inside = shipped.interpolate(nodes[far])
    assert np.all(inside)
    dv = np.linalg.norm(v_i - vel[far], axis=1)
    dp = np.abs(g_i[:, 1, 2] - grad[far][:, 1, 2]) * 6.955
    assert np.percentile(dv, 95) <= 1e-3
    assert np.percentile(dp, 95) <= 5e-4
    assert np.allclose(again.x_m[[0, -1]], shipped.x_m[[0, -1]])


@pytest.mark.slow
def test_refinement_bands_follow_the_computed_wake(coarse):
    # the bands come from the wake itself: they hold the starboard circulation centroid in y
    # and the whole sheet in z over the table's x range
    _, table = coarse
    b = table.span_m
    seg = table.segments_m
    pts = seg[:, 0]
    sel = (pts[:, 0] > -3 * b) & (pts[:, 0] < -0.5 * b)
    assert np.all(pts[sel, 2] > table.z_m[0]) and np.all(pts[sel, 2] < table.z_m[-1])
    dz = np.diff(table.z_m)
    z_mid = 0.5 * (table.z_m[1:] + table.z_m[:-1])
    fine = dz <= dz.min() * 1.001
    assert z_mid[fine].min() <= pts[sel, 2].min() and z_mid[fine].max() >= pts[sel, 2].max()


@pytest.mark.slow
def test_bands_move_with_the_wake_for_another_tanker():
    from aarwake.tanker.tablegen import compute_wake, read_settings, read_tanker

    small = read_tanker(default_tanker_path(), {"planform": {"span_m": 30.0, "area_m2": 125.0, "kink_y_m": 5.0}})
    ws, gs = read_settings(small)
    model = compute_wake(small, ws, progress=False)
    yb, zb = wake_bands(model.wake, (-3 * 30.0, -0.5 * 30.0), gs.band_margin_m)
    p = model.wake.points_T_m
    st = p[0, :, 1] > 0
    yc = (p[:, st, 1] * model.wake.gamma_m2ps[st]).sum(axis=1) / model.wake.gamma_m2ps[st].sum()
    (a, c) = yb[-1]
    assert a < yc.mean() < c
    assert c < 0.5 * 30.0 + gs.band_margin_m + 1.0
    x, y, z = design_grid(model.wake, 30.0, gs)
    assert x[0] == pytest.approx(-90.0) and x[-1] == pytest.approx(-15.0)
    assert np.allclose(y, -y[::-1])


@pytest.mark.slow
def test_failed_regeneration_leaves_an_existing_table_untouched(tmp_path, coarse):
    out, _ = coarse
    target = tmp_path / "t.npz"
    target.write_bytes(out.read_bytes())
    before = target.read_bytes()
    with pytest.raises(TankerError, match="delta_spans"):
        regenerate(default_tanker_path(), target, overrides={"wake": {"delta_spans": -1.0}}, progress=False)
    with pytest.raises(TankerError, match="x_spans"):
        regenerate(default_tanker_path(), target, overrides={"grid": {"x_spans": [-6.0, -0.5]}}, progress=False)
    assert target.read_bytes() == before
    assert not list(tmp_path.glob("*.part"))


def test_command_line_reports_bad_input_and_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(default_tanker_path().read_text().replace("n_chord = 2", "n_chord = 0"))
    out = tmp_path / "t.npz"
    from aarwake.cli import main

    assert main(["regenerate", "--tanker", str(bad), "-o", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "n_chord" in err and str(bad) in err
    assert not out.exists()


def test_command_line_help_runs(capsys):
    from aarwake.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["regenerate", "--help"])
    assert exc.value.code == 0
    assert "tanker" in capsys.readouterr().out


@pytest.mark.slow
def test_meta_is_json_with_the_settings(coarse):
    out, _ = coarse
    with np.load(out) as npz:
        meta = json.loads(str(npz["meta"][()]))
    assert meta["settings"]["wake"]["delta_spans"] == 0.01
    assert meta["settings"]["grid"]["h_fine_y_m"] == COARSE["grid"]["h_fine_y_m"]


def test_atomic_output_writes_whole_files_or_nothing(tmp_path):
    """The one atomic writer of the package: a complete file with a plain file's mode, or the old one."""
    import os

    from aarwake.files import atomic_output

    target = tmp_path / "sub" / "f.bin"
    with atomic_output(target) as fh:
        fh.write(b"first")
    assert target.read_bytes() == b"first"
    umask = os.umask(0)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask
    with pytest.raises(RuntimeError, match="boom"):
        with atomic_output(target) as fh:
            fh.write(b"second, half-written")
            raise RuntimeError("boom")
    assert target.read_bytes() == b"first"
    assert sorted(p.name for p in target.parent.iterdir()) == ["f.bin"]  # no temporary file left


def test_line_vortices_follow_the_generator_layout(shipped):
    """The marched line vortices read back from the shipped table's segments (meta 'segments_layout')."""
    from dataclasses import replace

    from aarwake.runtime.table import WakeTableError

    m = shipped.meta
    lines = line_vortices(shipped)
    assert lines.first_segment == 3 * m["n_spanwise"] * m["n_chordwise"]  # the wing's legs come first
    assert lines.points_T_m.shape == (m["n_steps"] + 1, m["n_line_vortices"], 3)
    te = lines.points_T_m[0]
    assert np.all(np.diff(te[:, 1]) > 0)  # port to starboard at the trailing edge
    assert np.all(np.diff(lines.points_T_m[:, :, 0], axis=0) < 0)  # every row further downstream
    # the line vortices are the steps of the span loading: they sum to zero, the tips are the strongest
    assert abs(lines.gamma_m2ps.sum()) < 1e-9 * np.abs(lines.gamma_m2ps).max()
    assert lines.gamma_m2ps[-1] == np.abs(lines.gamma_m2ps).max()
    assert lines.gamma_m2ps[0] == pytest.approx(-lines.gamma_m2ps[-1], rel=1e-12)  # mirror image
    with pytest.raises(WakeTableError, match="meta lacks n_steps"):
        line_vortices(replace(shipped, meta={k: v for k, v in m.items() if k != "n_steps"}))


def test_a_file_that_is_not_a_zip_archive_is_named_as_such(tmp_path):
    """Not numpy's unpickling message: the table reader says the file is not an .npz (zip) archive."""
    from aarwake.runtime.table import WakeTableError, read_table_meta

    bad = tmp_path / "text.npz"
    bad.write_text("x,y,z\n1,2,3\n")
    for reader in (load_table, read_table_meta):
        with pytest.raises(WakeTableError, match="not a zip archive") as exc:
            reader(bad)
        assert str(bad) in str(exc.value) and "pickle" not in str(exc.value)


def test_the_default_table_is_found_without_the_installed_subpackage(tmp_path):
    """Run from a checkout with a non-editable install, the source aarwake/ shadows the installed
    one and 'aarwake.wake_tables' (a package-dir mapping of the install) cannot be imported: the
    shipped table, build_fmu.py's default, must still be found (it broke build_fmu.py --help)."""
    import subprocess
    import sys
    from pathlib import Path

    repo = Path(__file__).resolve().parent.parent
    blocker = (
        "import sys, importlib.abc\n"
        "class Block(importlib.abc.MetaPathFinder):\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name == 'aarwake.wake_tables':\n"
        "            raise ModuleNotFoundError(name)\n"
        "sys.meta_path.insert(0, Block())\n"
        f"sys.path.insert(0, {str(repo)!r})\n"
        "from aarwake.shipped import default_table_path\n"
        "print(default_table_path())\n"
        f"sys.argv = ['build_fmu.py', '--help']\n"
        f"exec(compile(open({str(repo / 'build_fmu.py')!r}).read(), 'build_fmu.py', 'exec'), {{'__name__': '__main__'}})\n"
    )
    done = subprocess.run([sys.executable, "-c", blocker], capture_output=True, text=True, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    first, rest = done.stdout.split("\n", 1)
    assert Path(first) == repo / "wake_tables" / "vc10_m0544_cl0335.npz" and Path(first).is_file()
    assert "--table" in rest


def test_both_interpolation_paths_reproduce_a_trilinear_field_exactly_and_clamp_outside():
    """Trilinear interpolation is exact for any field a + b x + c y + d z + e xy + f yz + g zx + h xyz
    in each cell; on a non-uniform grid, inside and (clamped) outside, for the array path and for
    the one-point path the FMU runs (whose cached cell is exercised by repeats)."""
    from aarwake.runtime.table import WakeTable

    rng = np.random.default_rng(5)
    axes = [np.cumsum(rng.uniform(0.5, 3.0, n)) - 10.0 for n in (6, 9, 7)]
    coef = rng.normal(size=(8, 12))

    def field(x, y, z):
        terms = np.stack(np.broadcast_arrays(np.ones_like(x), x, y, z, x * y, y * z, z * x, x * y * z), axis=-1)
        return terms @ coef

    X, Y, Z = np.meshgrid(*axes, indexing="ij")
    values = field(X, Y, Z)
    table = WakeTable(
        x_m=axes[0],
        y_m=axes[1],
        z_m=axes[2],
        vel=values[..., :3],
        grad=values[..., 3:].reshape(X.shape + (3, 3)),
        segments_m=np.zeros((1, 2, 3)),
        gamma_m=np.zeros(1),
        meta={"V_ref_mps": 100.0, "span_m": 10.0},
    )
    lo, hi = np.array([a[0] for a in axes]), np.array([a[-1] for a in axes])
    inside_pts = lo + (hi - lo) * rng.random((200, 3))
    outside_pts = lo - 4.0 + (hi - lo + 8.0) * rng.random((200, 3))
    pts = np.concatenate([inside_pts, np.repeat(inside_pts[:3], 3, axis=0), outside_pts])
    exact = field(*np.clip(pts, lo, hi).T)
    scale = np.abs(values).max()
    vel, grad, inside = table.interpolate(pts)
    np.testing.assert_allclose(np.concatenate([vel, grad.reshape(-1, 9)], axis=1), exact, rtol=0, atol=1e-12 * scale)
    assert np.array_equal(inside, np.all((pts >= lo) & (pts <= hi), axis=1))
    for p, e, ins in zip(pts, exact, inside):
        got, got_inside = table.interpolate_point(*p.tolist(), scale=2.0)
        np.testing.assert_allclose(got, 2.0 * e, rtol=0, atol=2e-12 * scale)
        assert got_inside == ins
