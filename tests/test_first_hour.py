"""What a new user meets in the first hour: the docs' C host on every FMU it is offered for, the
plots of another tanker's table, ``plot --which all``, the study's Fig. 4, the flight's real-time
factor and plots, and ``aarwake compare`` of the two receiver models along a path."""

from __future__ import annotations

import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

from aarwake.cli import main
from aarwake.files import save_table
from aarwake.runtime.table import load_table
from aarwake.shipped import default_table_path, default_tanker_path

REPO = Path(__file__).resolve().parent.parent


def _error_line(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


# ---------------------------------------------------------------------- the docs' C host
def _docs_c_host(work):
    """The C host of docs/developer.md compiled (warnings are errors) against fmpy's FMI 2.0 headers."""
    import fmpy

    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        pytest.skip("needs a C compiler")
    text = (REPO / "docs" / "developer.md").read_text()
    (work / "host.c").write_text(re.search(r"<!-- c-host -->\n```c\n(.*?)```", text, flags=re.S).group(1))
    headers = Path(fmpy.__file__).parent / "c-code"
    subprocess.run(
        [compiler, "-std=c99", "-O1", "-Wall", "-Werror", "-Wno-unused-parameter", "-I", str(headers)]
        + [str(work / "host.c"), "-o", str(work / "host"), "-ldl"],
        check=True,
        capture_output=True,
        text=True,
    )
    return work / "host"


@pytest.mark.slow
def test_the_docs_c_host_runs_the_native_fmu(tmp_path):
    """The host of docs/developer.md against AARWakeNative: the GUID and the binary's name come from
    its model description, no libpython ('-'); the outputs are the package's single point."""
    from aarwake.fmus.native import build_native_fmu
    from aarwake.runtime.single_point import single_point_floats

    host = _docs_c_host(tmp_path)
    fmu = build_native_fmu(default_table_path(), tmp_path / "AARWakeNative.fmu")
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(tmp_path / "native")
    done = subprocess.run(
        [str(host), "-", str(tmp_path / "native")], capture_output=True, text=True, timeout=120, env={}
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "GUID" not in done.stdout and "instantiate failed" not in done.stdout
    rows = [line.split() for line in done.stdout.splitlines() if line.startswith("y ")]
    assert [float(r[1]) for r in rows] == [-10.0, 0.0, 10.0]
    table = load_table(default_table_path())
    for row in rows:
        ref, inside = single_point_floats(table, -44.55, float(row[1]), 4.0, 0.0, 0.0, 0.0, table.V_ref_mps)
        values = [float(row[k]) for k in (3, 5, 7)]
        # parity of the C model with the numpy one: 4 ulp or 1e-12 of the output's scale
        assert np.allclose(values, ref[:3], rtol=0, atol=1e-12 * max(1.0, max(abs(v) for v in ref[:3])))
        assert row[9] == str(int(inside))
    # a folder that is not an FMU: the host says what it could not read
    (tmp_path / "empty").mkdir()
    done = subprocess.run([str(host), "-", str(tmp_path / "empty")], capture_output=True, text=True, timeout=60)
    assert done.returncode == 1 and "modelDescription.xml" in done.stdout


# ---------------------------------------------------------------------- plots of another tanker's table
def _other_tanker(folder, name="KC-135 stand-in (the VC10 renamed)", span_m=None):
    """A tanker file in ``folder`` (the shipped VC10's, renamed, its span changed when given) and the
    shipped table with a meta saying it was made from that file."""
    text = default_tanker_path().read_text()
    text = text.replace('name = "Vickers VC10 (K.2/K.3 tanker)"', f'name = "{name}"')
    if span_m is not None:
        text = text.replace("span_m = 44.55", f"span_m = {span_m}")
    (folder / "kc135.toml").write_text(text)
    table = load_table(default_table_path())
    table.meta.update(tanker=name, tanker_file="kc135.toml", span_m=span_m or table.meta["span_m"])
    save_table(table, folder / "kc135.npz")
    return folder / "kc135.toml", folder / "kc135.npz"


@pytest.fixture
def drawn_tankers(monkeypatch):
    """The aircraft names whose span loading ``aarwake plot`` draws (the real plot, spied on)."""
    from aarwake import plots

    names = []
    real = plots.plot_span_loading

    def spy(tanker, path):
        names.append(tanker.tanker.aircraft.name)
        return real(tanker, path)

    monkeypatch.setattr(plots, "plot_span_loading", spy)
    return names


def test_plot_of_a_table_draws_the_span_loading_of_its_own_tanker(tmp_path, drawn_tankers, capsys):
    tanker, table = _other_tanker(tmp_path, span_m=40.0)
    out = tmp_path / "plots_kc"
    assert main(["plot", "--table", str(table), "--which", "span-loading", "--out-dir", str(out)]) == 0
    assert drawn_tankers == ["KC-135 stand-in (the VC10 renamed)"]
    assert (out / "span_loading.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the shipped table still draws the VC10
    assert main(["plot", "--which", "span-loading", "--out-dir", str(tmp_path / "vc10")]) == 0
    assert drawn_tankers[-1] == "Vickers VC10 (K.2/K.3 tanker)"
    # an explicit --tanker is the user's choice
    assert main(["plot", "--which", "span-loading", "--tanker", str(tanker), "--out-dir", str(tmp_path / "t")]) == 0
    assert drawn_tankers[-1] == "KC-135 stand-in (the VC10 renamed)"


def test_plot_of_a_table_whose_tanker_cannot_be_found_refuses_naming_the_option(tmp_path, monkeypatch, capsys):
    tanker, table = _other_tanker(tmp_path)
    monkeypatch.chdir(tmp_path)
    tanker.rename(tmp_path / "elsewhere.toml")
    argv = ["plot", "--table", str(table), "--which", "span-loading", "--out-dir", str(tmp_path / "p")]
    assert main(argv) == 2
    line = _error_line(capsys)
    assert "kc135.toml" in line and "--tanker FILE" in line
    # a file of that name that describes another tanker (edited since) is not taken for it
    (tmp_path / "kc135.toml").write_text(default_tanker_path().read_text())
    assert main(argv) == 2
    line = _error_line(capsys)
    assert "another aircraft or condition" in line and "--tanker FILE" in line
    # a table whose meta names no tanker file (the horseshoe stand-in's)
    loaded = load_table(table)
    del loaded.meta["tanker_file"]
    save_table(loaded, table)
    assert main(argv) == 2
    assert "does not name the tanker file" in _error_line(capsys)
    assert not (tmp_path / "p").exists()


def test_plot_of_a_regenerated_table_of_another_tanker_file(tmp_path, monkeypatch, drawn_tankers, capsys):
    """docs/other_aircraft.md's steps 2 and 3 at a coarse test grid, the tanker file in the current folder."""
    from test_settings_and_outputs import COARSE

    monkeypatch.chdir(tmp_path)
    text = default_tanker_path().read_text().replace('name = "Vickers VC10 (K.2/K.3 tanker)"', 'name = "KC-135"')
    Path("kc135.toml").write_text(text.replace("span_m = 44.55", "span_m = 39.88"))
    Path("tables").mkdir()
    assert main(["regenerate", "--tanker", "kc135.toml", "-o", "tables/kc135.npz", *COARSE]) == 0
    assert main(["plot", "--table", "tables/kc135.npz", "--which", "span-loading", "--out-dir", "plots_kc"]) == 0
    assert drawn_tankers == ["KC-135"] and Path("plots_kc/span_loading.png").is_file()


# ---------------------------------------------------------------------- plot --which all
def test_plot_all_means_every_figure(tmp_path):
    from aarwake.plot_sets import EVERY_PLOT, PLOT_CHOICES, expand_choices

    assert set(EVERY_PLOT) | {"study", "all"} == set(PLOT_CHOICES)
    (tmp_path / "study.csv").write_text("x_m\n")
    assert expand_choices(None, tmp_path) == [*EVERY_PLOT, "study"]
    assert expand_choices(["all"], tmp_path / "none") == list(EVERY_PLOT)


@pytest.mark.slow
def test_plot_all_writes_the_nine_figures(tmp_path, capsys):
    """--which all on the shipped table with a study folder: the eight figures and the study's."""
    study = tmp_path / "study"
    shutil.copytree(REPO / "docs" / "accuracy", study)
    out = tmp_path / "plots"
    assert main(["plot", "--which", "all", "--study-dir", str(study), "--out-dir", str(out)]) == 0
    names = {p.name for p in out.iterdir()}
    assert names >= {
        "fig1_spanwise_downwash.png",
        "wake_cross_sections.png",
        "tip_vortex_rollup.png",
        "oyz_contours.png",
        "span_loading.png",
        "axes_and_signs.png",
        "trust_region.png",
        "refuelling_positions.png",
        "fig4_rolling_moment.png",
        "dCl_map.png",
    }


# ---------------------------------------------------------------------- the study's Fig. 4
def test_fig4_draws_every_height_of_a_small_map():
    from aarwake.receiver.study_plots import fig4_heights

    # 'aarwake study --quick' computes -2 and 4 m; its recorded Fig. 4 heights keep only 4 m
    assert fig4_heights([-2.0, -2.0, 4.0, 4.0], [4.0]) == [-2.0, 4.0]
    many = [-6.0, -4.0, -2.0, 0.0, 2.0, 4.0, 6.0, 8.0]
    assert fig4_heights(many, [4.0, 6.0, 8.0, 12.0]) == [4.0, 6.0, 8.0]
    assert fig4_heights(many, [100.0]) == many[:4]


def test_fig4_title_fits_the_figure(tmp_path, monkeypatch):
    """The title's text lies inside the figure (a receiver's and a tanker's full names are long)."""
    import matplotlib.figure

    from aarwake.receiver.study_plots import plot_study

    study = tmp_path / "study"
    shutil.copytree(REPO / "docs" / "accuracy", study)
    extents = []
    real = matplotlib.figure.Figure.savefig

    def measure(fig, *args, **kwargs):
        real(fig, *args, **kwargs)  # drawn: the layout is done
        renderer = fig.canvas.get_renderer()
        box = fig.bbox
        for ax in fig.axes:
            t = ax.title.get_window_extent(renderer)
            extents.append((t.x0 >= box.x0, t.x1 <= box.x1, ax.title.get_text()))

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", measure)
    plot_study(study)
    assert extents and all(left and right for left, right, _ in extents), extents


# ---------------------------------------------------------------------- aarwake fly
def _flight(model="none", scenario="station", let_go_at=None, y=None, z=None, n=121):
    """A hand-made flight history (no JSBSim): round-off motion unless ``y``/``z`` are given."""
    from aarwake.fly.master import Flight

    t = np.arange(n) / 120.0
    y = 1e-5 * np.sin(t) if y is None else y
    z = 4.455 + 1e-4 * t if z is None else z
    on = np.ones(n) if let_go_at is None else (t < let_go_at).astype(float)
    columns = ("t_s", "y_m", "z_m", "phi_deg", "p_degps", "autopilot_on", "in_table")
    rows = list(zip(t, y + 0 * t, z + 0 * t, 1e-4 * t, 1e-4 * t, on, np.ones(n)))
    flight = Flight("f16", model, scenario, (-44.55, 0.0, 4.455), 120.0, columns, rows, str(default_table_path()))
    flight.timing_s = {"setup": 0.5, "loop": 0.25}
    return flight


@pytest.fixture
def saved_figures(monkeypatch):
    """The matplotlib figures the flight's plots save (still open)."""
    from aarwake import plots

    figures = []
    real = plots._save

    def keep(fig, path):
        figures.append(fig)
        fig.canvas.draw()
        return Path(path)

    monkeypatch.setattr(plots, "_save", keep)
    yield figures
    import matplotlib.pyplot as plt

    for fig in figures:
        plt.close(fig)
    del real


def test_the_real_time_factor():
    from aarwake.fly.master import realtime_factors

    rt = realtime_factors(_flight())  # 121 steps at 120 Hz in 0.25 s of loop, 0.75 s in all
    assert rt["simulated_s"] == pytest.approx(121 / 120)
    assert rt["loop"] == pytest.approx(121 / 120 / 0.25) and rt["run"] == pytest.approx(121 / 120 / 0.75)
    assert realtime_factors(_flight(), run_wall_s=2.0)["run"] == pytest.approx(121 / 120 / 2.0)


@pytest.mark.slow
def test_fly_prints_its_real_time_factor(tmp_path, capsys):
    pytest.importorskip("jsbsim")
    assert main(["fly", "--model", "none", "--duration", "0.5", "--out", str(tmp_path / "fly")]) == 0
    out = capsys.readouterr().out
    found = re.search(r"real-time factor ([\d.]+) in the loop \(0\.5 s simulated in ([\d.]+) s\), ([\d.]+) over", out)
    assert found, out
    loop_factor, loop_s, run_factor = (float(v) for v in found.groups())
    assert loop_factor > run_factor > 0 and loop_factor == pytest.approx(0.5 / loop_s, rel=0.2)


def test_history_axes_span_at_least_a_degree_and_a_metre(tmp_path, saved_figures):
    from aarwake.fly.plots import MIN_SPANS, plot_history

    plot_history(_flight(), tmp_path / "h.png")
    axes = saved_figures[0].axes
    for ax, name in zip(axes, ("phi_deg", "y_m", "z_m", "p_degps")):
        lo, hi = sorted(ax.get_ylim())
        assert hi - lo >= MIN_SPANS[name] * (1 - 1e-9), (name, lo, hi)
    assert axes[2].yaxis_inverted()  # z down stays down
    assert "lets go" not in axes[-1].get_xlabel()


def test_only_a_release_says_the_autopilot_lets_go(tmp_path, saved_figures):
    from aarwake.fly.plots import plot_history

    plot_history(_flight("single-point", "release", let_go_at=0.5), tmp_path / "r.png")
    plot_history(_flight("single-point", "traverse"), tmp_path / "t.png")
    release, traverse = saved_figures
    assert "dotted: the autopilot lets go" in release.axes[-1].get_xlabel()
    assert any(line.get_linestyle() == ":" for line in release.axes[0].get_lines())
    assert "lets go" not in traverse.axes[-1].get_xlabel()
    assert not any(line.get_linestyle() == ":" for line in traverse.axes[0].get_lines())


def test_a_trajectory_leaving_the_grid_ends_in_view(tmp_path, saved_figures):
    from aarwake.fly.plots import plot_trajectory

    n = 121
    (_, _), (y_lo, y_hi), (z_lo, z_hi) = load_table(default_table_path()).bounds_m
    y = np.linspace(19.0, y_lo - 5.0, n)
    z = np.linspace(0.3, z_lo - 4.0, n)  # up and out of the top of the grid
    plot_trajectory(_flight("loads", "release", 1.0, y=y, z=z, n=n), tmp_path / "o.png")
    ax = saved_figures[0].axes[0]
    (x0, x1), (z_bottom, z_top) = ax.get_xlim(), ax.get_ylim()
    assert x0 < y[-1] < x1 and z_top < z[-1] < z_bottom  # z down: the top is the smaller z
    assert "outside the table's grid" in ax.get_xlabel()


# ---------------------------------------------------------------------- aarwake compare
def _write_path(path, rows, columns=("t", "x", "y", "z", "phi", "theta", "psi", "p", "q", "r")):
    path.write_text(",".join(columns) + "\n" + "".join(",".join(repr(float(v)) for v in row) + "\n" for row in rows))
    return path


@pytest.fixture(scope="module")
def mirrored_path():
    """A short path across the starboard wake at one span behind, rolled, pitched, yawed and turning,
    then the same path mirrored in the tanker's plane of symmetry (y, phi, psi, p and r change sign)."""
    from aarwake.fly.scenarios import starboard_tip_vortex

    table = load_table(default_table_path())
    x = -table.span_m
    y_tip, z_tip = starboard_tip_vortex(table, x)
    rows = [
        (0.0, x, 2.0, 8.0, 0.05, 0.04, 0.02, 0.01, 0.005, -0.01),  # low, near the centreline: clear
        (0.1, x, 10.0, 6.0, 0.10, 0.05, -0.03, 0.02, 0.0, 0.01),
        (0.2, x, y_tip, z_tip, -0.05, 0.06, 0.01, 0.0, 0.01, 0.0),  # in the tip vortex's core
        (0.3, x, y_tip + 6.0, z_tip + 3.0, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0),
    ]
    mirrored = [(t + 0.4, x_, -y, z, -phi, theta, -psi, -p, q, -r) for t, x_, y, z, phi, theta, psi, p, q, r in rows]
    return table, rows + mirrored


@pytest.mark.slow
def test_compare_on_a_short_path(tmp_path, mirrored_path, capsys):
    """The command: its table (a row per point, the columns of compare_path), its plot and its summary."""
    import csv

    from aarwake.compare import compare_path, read_path

    table, rows = mirrored_path
    path = _write_path(tmp_path / "path.csv", rows)
    out = tmp_path / "cmp"
    receiver = REPO / "aarwake" / "aircraft" / "tornado.toml"
    assert main(["compare", "--path", str(path), "--receiver", str(receiver), "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "max |single point - loads| dC_l" in printed and "over 0.001" in printed and "not trusted at" in printed
    assert (out / "compare.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with open(out / "compare.csv", newline="") as fh:
        got = list(csv.DictReader(fh))
    want = compare_path(table, receiver, read_path(path))
    assert list(got[0]) == list(want) and len(got) == len(rows)
    for name, values in want.items():
        written = [r[name] for r in got]
        if values.dtype == bool:
            assert written == [str(v) for v in values.tolist()]
        else:
            assert [float(v) for v in written] == values.tolist()  # repr: the floats themselves
    # a second run is refused before any work, as every command's outputs are
    assert main(["compare", "--path", str(path), "--receiver", str(receiver), "-o", str(out)]) == 2
    assert "--force" in _error_line(capsys)


def test_both_models_along_a_path_mirror_and_the_trust_flag_holds(mirrored_path, tmp_path):
    from aarwake.compare import compare_path, read_path, summary
    from aarwake.receiver.loads_check import single_point_increments

    table, rows = mirrored_path
    receiver = REPO / "aarwake" / "aircraft" / "tornado.toml"
    result = compare_path(table, receiver, read_path(_write_path(tmp_path / "path.csv", rows)))
    trusted = result["single_point_trusted"]
    n = len(rows) // 2
    # both models mirror: dC_l and dC_n change sign with y, phi, psi, p and r, dC_m does not
    for c, sign in (("dC_l", -1.0), ("dC_m", 1.0), ("dC_n", -1.0)):
        for model in ("loads", "sp"):
            a, b = result[f"{c}_{model}"][:n], result[f"{c}_{model}"][n:]
            assert np.allclose(b, sign * a, rtol=1e-6, atol=1e-9 * np.abs(a).max()), (c, model, a, b)
        assert np.array_equal(result[f"{c}_diff"], result[f"{c}_sp"] - result[f"{c}_loads"])
    # in the clear the single point is trusted and meets the note's criterion; in the core it is not trusted
    assert trusted[0] and trusted[n] and abs(result["dC_l_diff"][0]) < 0.001
    assert not trusted[2] and not trusted[n + 2]
    s = summary(result)
    assert s["share_untrusted"] == 1.0 - trusted.mean() and s["points"] == len(rows)
    assert s["max_abs_diff"]["dC_l"] == np.abs(result["dC_l_diff"]).max()
    # the single point's loads are the demo's implementation's; the attitude and the rates count
    level = single_point_increments(table, receiver, [r[1:4] for r in rows], [r[5] for r in rows])
    assert not np.allclose(level["dC_l"], result["dC_l_sp"], rtol=1e-3, atol=0)
    same = single_point_increments(
        table,
        receiver,
        [r[1:4] for r in rows],
        [r[5] for r in rows],
        phi_rad=[r[4] for r in rows],
        psi_rad=[r[6] for r in rows],
        body_rate_radps=[r[7:10] for r in rows],
    )
    assert np.array_equal(same["dC_l"], result["dC_l_sp"])


@pytest.mark.parametrize(
    "text, message",
    [
        ("t,x,y,z,phi,theta\n0,-44,0,4,0,0\n", "no column(s) psi"),
        ("t,x,y,z,phi,theta,psi\n", "no rows"),
        ("t,x,y,z,phi,theta,psi\n0,-44,0,4,0,nan,0\n", "row 2, column theta"),
        ("t,x,y,z,phi,theta,psi\n0,-44,0,4,0,0,0\n0,-44,1,4,0,0,0\n", "row 3: the time t must increase"),
    ],
)
def test_compare_refuses_a_bad_path_naming_what_is_wrong(tmp_path, capsys, text, message):
    (tmp_path / "bad.csv").write_text(text)
    receiver = REPO / "aarwake" / "aircraft" / "tornado.toml"
    argv = ["compare", "--path", str(tmp_path / "bad.csv"), "--receiver", str(receiver), "-o", str(tmp_path / "o")]
    assert main(argv) == 2
    line = _error_line(capsys)
    assert message in line and "bad.csv" in line
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_compares_trust_flag_is_the_single_point_fmus(tmp_path, mirrored_path, pythonfmu_fmu):
    from aarwake.compare import compare_path, read_path
    from aarwake.fmus.drive import FmuSession
    from aarwake.lattice import load_aircraft

    table, rows = mirrored_path
    receiver = REPO / "aarwake" / "aircraft" / "tornado.toml"
    path = read_path(_write_path(tmp_path / "path.csv", rows))
    result = compare_path(table, receiver, path)
    fmu = pythonfmu_fmu
    span = load_aircraft(receiver).b_ref_m
    with FmuSession(fmu, start_values={"b_receiver": span}) as session:
        out = session.run({c: path[c] for c in ("x", "y", "z", "phi", "theta", "psi")}, 0.1)
    assert out["single_point_trusted"].tolist() == result["single_point_trusted"].tolist()
    assert out["in_table"].tolist() == result["in_table"].tolist()
