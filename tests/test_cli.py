"""The ``aarwake`` command line: help everywhere, one-line errors with exit 2, info, plot, demo.

Every test works on a small horseshoe table written into tmp_path (aarwake.tanker.horseshoe, the shared fixture of conftest.py),
so none needs the shipped table; the FMU built from it takes about a second.
"""

from __future__ import annotations

import re
import subprocess
import sys

import numpy as np
import pytest

from aarwake.cli import build_parser, main
from aarwake.tanker.horseshoe import horseshoe_table
from aarwake.runtime.table import load_table

SUBCOMMANDS = (
    "regenerate",
    "build-fmu",
    "export-table",
    "study",
    "plot",
    "info",
    "demo",
    "lattice-check",
    "fly",
    "trust-regions",
    "compare",
)


@pytest.fixture(scope="module")
def small_fmu(small_table, tmp_path_factory):
    out = tmp_path_factory.mktemp("fmu") / "Small.fmu"
    assert main(["build-fmu", "--table", str(small_table), "-o", str(out)]) == 0
    return out


def _error_line(capsys):
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, f"expected a one-line error, got:\n{err}"
    assert "Traceback" not in err
    return lines[0]


def test_every_subcommand_is_registered():
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    assert set(sub.choices) == set(SUBCOMMANDS)


@pytest.mark.parametrize("command", SUBCOMMANDS)
def test_help_of_every_subcommand(command, capsys):
    with pytest.raises(SystemExit) as exc:
        main([command, "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: aarwake {command}")
    assert "--help" in out


def test_study_help_states_the_study_defaults(capsys):
    """The CLI's study help quotes aarwake.receiver.study's own defaults, which apply when an option is left out."""
    from aarwake.receiver.study import StudySettings

    d = StudySettings()
    with pytest.raises(SystemExit):
        main(["study", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert f"(default {d.n_y})" in out
    assert "(default " + ",".join(f"{h:g}" for h in d.heights_m) + ";" in out
    assert "(default " + ",".join(f"{r:g}" for r in d.span_ratios) + ")" in out
    assert f"(default {d.single_point})" in out and d.single_point == "fmu"


def test_top_level_help_lists_every_subcommand(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for command in SUBCOMMANDS:
        assert command in out


@pytest.mark.parametrize(
    "argv",
    [
        ["info", "{missing}"],
        ["build-fmu", "--table", "{missing}"],
        ["plot", "--table", "{missing}", "--which", "fig1"],
        ["demo", "--table", "{missing}"],
        ["study", "--table", "{missing}"],
    ],
)
def test_missing_table_is_a_one_line_error_naming_the_path(argv, tmp_path, capsys):
    missing = tmp_path / "no_such_table.npz"
    code = main([a.format(missing=missing) for a in argv])
    assert code == 2
    line = _error_line(capsys)
    assert str(missing) in line
    assert "give" in line or "regenerate" in line  # says how to fix it


def test_missing_tanker_file(tmp_path, capsys):
    missing = tmp_path / "my_tanker.toml"
    assert main(["regenerate", "--tanker", str(missing), "-o", str(tmp_path / "t.npz")]) == 2
    line = _error_line(capsys)
    assert str(missing) in line and "vc10.toml" in line


def test_regenerate_refuses_a_runaway_setting_and_takes_raised_limits(tmp_path, capsys, monkeypatch):
    from aarwake.tanker import tablegen

    out = tmp_path / "t.npz"
    assert main(["regenerate", "--set", "planform.n_chord=1000", "-o", str(out)]) == 2
    line = _error_line(capsys)
    assert "n_chord" in line and "limit 30 min" in line and "--max-minutes" in line
    assert not out.exists() and not list(tmp_path.glob("*.part"))
    assert main(["regenerate", "--max-minutes", "0", "-o", str(out)]) == 2
    assert "--max-minutes must be a positive number" in _error_line(capsys)
    # raised limits reach tablegen: the check passes and the run would start (stopped here)
    seen = {}

    def fake_regenerate(*args, limits=None, **kwargs):
        seen["limits"] = limits
        tanker = tablegen.read_tanker(args[0], args[2])
        tablegen.check_cost(tanker, *tablegen.read_settings(tanker), limits)
        raise tablegen.TankerError("stopped by the test after the cost check")

    monkeypatch.setattr(tablegen, "regenerate", fake_regenerate)
    assert (
        main(
            [
                "regenerate",
                "--set",
                "planform.n_chord=1000",
                "--max-minutes",
                "1e4",
                "--max-memory-gb",
                "1e4",
                "-o",
                str(out),
            ]
        )
        == 2
    )
    assert "stopped by the test" in _error_line(capsys)
    assert seen["limits"] == tablegen.CostLimits(1e4, 1e4)


def test_malformed_override(tmp_path, capsys):
    assert main(["regenerate", "--set", "nonsense", "-o", str(tmp_path / "t.npz")]) == 2
    assert "TABLE.FIELD=VALUE" in _error_line(capsys)


@pytest.mark.slow
def test_regenerate_stores_and_prints_one_accuracy_report(tmp_path, capsys):
    """--accuracy N: the report printed is the one stored in meta (measured once, at N points)."""
    out = tmp_path / "coarse.npz"
    coarse = [
        "--set=planform.n_span_per_side=6",
        "--set=wake.step_mean_chords=2.0",
        "--set=wake.rollup_spans=3.5",
        "--set=grid.x_spans=[-3.0, -0.5]",
        "--set=grid.h_fine_y_m=3.0",
        "--set=grid.h_fine_z_m=3.0",
        "--set=grid.h_x_upstream_m=20.0",
        "--set=grid.h_x_downstream_m=30.0",
    ]
    assert main(["regenerate", "--quiet", "-o", str(out), "--accuracy", "40", *coarse]) == 0
    printed = capsys.readouterr().out
    report = load_table(out).meta["accuracy"]
    assert report["n_points"] == 40
    assert "at 40 random points" in printed
    assert " / ".join(f"{report['velocity'][q]:.2e}" for q in ("p50", "p95", "p99", "max")) in printed


def test_override_parser_names_the_problem():
    from aarwake.tanker.tablegen import parse_overrides
    from aarwake.tanker.model import TankerError

    assert parse_overrides(["grid.h_fine_y_m=0.6", "grid.x_spans=[-2, -1]", 'planform.name="x"']) == {
        "grid": {"h_fine_y_m": 0.6, "x_spans": [-2, -1]},
        "planform": {"name": "x"},
    }
    with pytest.raises(TankerError, match="TABLE.FIELD=VALUE"):
        parse_overrides(["h_fine_y_m=0.6"])
    with pytest.raises(TankerError, match="not a TOML value"):
        parse_overrides(["grid.h_fine_y_m=0.6.1"])


def test_corrupt_table_names_the_file(tmp_path, capsys):
    bad = tmp_path / "corrupt.npz"
    bad.write_bytes(b"this is not a zip archive")
    assert main(["info", str(bad)]) == 2
    line = _error_line(capsys)
    assert str(bad) in line and "not a readable .npz" in line


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["plot", "--which", "bogus"], "invalid choice"),
        (["demo", "--points", "many"], "invalid int value"),
        (["frobnicate"], "invalid choice"),
        (["info"], "required"),
    ],
)
def test_bad_arguments_are_one_line_errors(argv, needle, capsys):
    assert main(argv) == 2
    line = _error_line(capsys)
    assert needle in line and "--help" in line


@pytest.mark.parametrize("argv", [["study", "--quik"], ["info", "--posit1ons"], ["regenerate", "--max-minutes-x", "1"]])
def test_an_unknown_option_of_a_subcommand_points_to_its_own_help(argv, capsys):
    assert main(argv) == 2
    line = _error_line(capsys)
    assert f"unrecognized arguments: {argv[1]}" in line and f"(see 'aarwake {argv[0]} --help')" in line


def test_an_unknown_option_before_the_subcommand_points_to_the_top_level_help(capsys):
    assert main(["--quik", "study"]) == 2
    assert "(see 'aarwake --help')" in _error_line(capsys)


@pytest.mark.parametrize("step", ["0", "-1", "nan"])
def test_demo_refuses_a_step_that_is_not_positive(step, tmp_path, capsys):
    out = tmp_path / "new" / "t.png"
    assert main(["demo", "--step", step, "-o", str(out), "--fmu", str(tmp_path / "fmus" / "A.fmu")]) == 2
    line = _error_line(capsys)
    assert "--step" in line
    assert not (tmp_path / "new").exists() and not (tmp_path / "fmus").exists()  # a refused run leaves nothing


def test_an_output_folder_under_a_file_is_refused_by_name(tmp_path, capsys):
    blocker = tmp_path / "notes.txt"
    blocker.write_text("x")
    assert main(["plot", "--which", "axes", "--out-dir", str(blocker / "plots")]) == 2
    line = _error_line(capsys)
    assert str(blocker) in line and "is a file, not a folder" in line


def test_wrong_suffixes(small_table, tmp_path, capsys):
    assert main(["build-fmu", "--table", str(small_table), "-o", str(tmp_path / "x.zip")]) == 2
    assert ".fmu" in _error_line(capsys)
    other = tmp_path / "notes.txt"
    other.write_text("hello")
    assert main(["info", str(other)]) == 2
    assert ".npz" in _error_line(capsys)
    assert main(["build-fmu", "--table", str(other)]) == 2
    line = _error_line(capsys)
    assert str(other) in line and "not a .npz file" in line


def test_no_traceback_from_the_console_script(tmp_path):
    """The installed entry point behaves as main() does: exit 2, one line, no traceback."""
    missing = tmp_path / "absent.fmu"
    proc = subprocess.run(
        [sys.executable, "-m", "aarwake.cli", "info", str(missing)], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert str(missing) in proc.stderr


def test_info_on_a_table(small_table, capsys):
    assert main(["info", str(small_table)]) == 0
    out = capsys.readouterr().out
    t = load_table(small_table)
    nx, ny, nz = t.shape
    assert f"grid        {nx} x {ny} x {nz} = {nx * ny * nz} nodes" in out
    assert f"V_ref {t.V_ref_mps:.2f} m/s" in out
    assert f"{t.x_m[0]:9.2f} .. {t.x_m[-1]:8.2f} m" in out
    assert "accuracy" in out and "size" in out


def test_info_on_an_fmu(small_fmu, small_table, capsys):
    assert main(["info", str(small_fmu)]) == 0
    out = capsys.readouterr().out
    for name in ("x", "phi", "V_tanker", "table", "u_w", "p2_w", "in_table"):
        assert f"\n  {name} " in out
    assert "embedded table" in out
    assert "validation  fmpy.validate_fmu: no problems" in out
    nx, ny, nz = load_table(small_table).shape
    assert f"{nx} x {ny} x {nz}" in out


@pytest.mark.slow  # draws all five figures; test_first_hour's plots keep the command in the fast tier
def test_plot_writes_pngs(small_table, tmp_path, capsys):
    out_dir = tmp_path / "plots"
    argv = ["plot", "--table", str(small_table), "--out-dir", str(out_dir)]
    for which in ("fig1", "sections", "tip", "oyz", "axes"):
        argv += ["--which", which]
    assert main(argv) == 0
    names = sorted(p.name for p in out_dir.iterdir())
    assert names == [
        "axes_and_signs.png",
        "fig1_spanwise_downwash.png",
        "oyz_contours.png",
        "tip_vortex_rollup.png",
        "wake_cross_sections.png",
    ]
    for p in out_dir.iterdir():
        data = p.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000  # a real, non-trivial PNG
    assert capsys.readouterr().out.count("wrote ") == 5


def test_plot_span_loading_from_a_tanker_file(tmp_path, capsys):
    from aarwake.cli import _PLOT_CHOICES

    assert main(["plot", "--which", "span-loading", "--out-dir", str(tmp_path)]) == 0
    data = (tmp_path / "span_loading.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    assert capsys.readouterr().out.strip() == f"wrote {tmp_path / 'span_loading.png'}"
    assert "span-loading" in _PLOT_CHOICES
    missing = tmp_path / "nowhere.toml"
    assert main(["plot", "--which", "span-loading", "--tanker", str(missing), "--out-dir", str(tmp_path)]) == 2
    assert str(missing) in _error_line(capsys)


@pytest.mark.parametrize("which", ["oyz", "fig1"])
def test_plot_station_outside_the_table(which, small_table, tmp_path, capsys):
    assert (
        main(["plot", "--table", str(small_table), "--out-dir", str(tmp_path), "--which", which, "--x-spans", "10"])
        == 2
    )
    assert "outside the table's grid" in _error_line(capsys)
    assert not list(tmp_path.glob("*.png"))


@pytest.mark.slow
def test_demo_runs_and_agrees_with_the_package(small_table, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["demo", "--table", str(small_table), "--points", "7", "-o", "traverse.png"]) == 0
    out = capsys.readouterr().out
    assert "building build/AARWake.fmu" in out
    assert (tmp_path / "build" / "AARWake.fmu").is_file()
    assert (tmp_path / "traverse.png").stat().st_size > 20_000
    rows = [line for line in out.splitlines() if line.strip().endswith(("True", "False"))]
    assert len(rows) == 7
    # the small table spans y = -30 .. 30 m; the traverse's ends (+-33.4 m) are outside it
    assert sum(r.strip().endswith("False") for r in rows) == 2
    assert "2 of 7 positions lie outside the table's grid" in out
    # the FMU runs the package's own code: equal to round-off
    diff = float(re.search(r"max \|difference\| = (\S+)", out).group(1))
    assert diff <= 1e-12
    # second run: the FMU is current and reused; the plot outside build/ is replaced only with --force
    assert main(["demo", "--table", str(small_table), "--points", "3", "-o", "traverse.png"]) == 2
    assert "traverse.png already exists" in capsys.readouterr().err
    assert main(["demo", "--table", str(small_table), "--points", "3", "-o", "traverse.png", "--force"]) == 0
    assert "using build/AARWake.fmu" in capsys.readouterr().out
    # another table: the FMU is rebuilt from it
    other = tmp_path / "other.npz"
    horseshoe_table(other, spacing_m=2.5, V_ref_mps=150.0)
    assert main(["demo", "--table", str(other), "--points", "3", "-o", "build/traverse.png"]) == 0
    out = capsys.readouterr().out
    assert "building build/AARWake.fmu" in out and "V_tanker = 150.00 m/s" in out


def test_demo_traverse_matches_single_point(small_fmu, small_table):
    """The rows of the demo's fmpy run are the package's single-point model at the same inputs."""
    from aarwake.fmus.drive import traverse as run_traverse
    from aarwake.runtime.single_point import POINT_OUTPUTS, single_point_floats

    t = load_table(small_table)
    y = np.linspace(-25.0, 25.0, 9)
    _, out = run_traverse(small_fmu, -44.55, y, 3.0, phi_rad=0.1, theta_rad=0.05, psi_rad=-0.02)
    for k, yk in enumerate(y):
        ref, inside = single_point_floats(t, -44.55, float(yk), 3.0, 0.1, 0.05, -0.02, t.V_ref_mps)
        got = [out[n][k] for n in POINT_OUTPUTS]
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)
        assert bool(out["in_table"][k]) == inside


@pytest.mark.slow
def test_study_and_its_plots(tmp_path, capsys):
    """A two-position study on the shipped table, then its Fig. 4 and |dCl| map redrawn by 'plot'."""
    from aarwake.shipped import default_table_path

    if not default_table_path().is_file():
        pytest.skip("the shipped table is not there (aarwake regenerate makes it)")
    study_dir = tmp_path / "study"
    assert main(["study", "-o", str(study_dir), "--n-y", "2", "--heights=-2,4", "--no-span-ratio"]) == 0
    assert "wrote" in capsys.readouterr().out
    assert (study_dir / "study.csv").is_file() and (study_dir / "study.json").is_file()
    assert main(["plot", "--which", "study", "--study-dir", str(study_dir), "--out-dir", str(tmp_path / "p")]) == 0
    assert sorted(p.name for p in (tmp_path / "p").iterdir()) == ["dCl_map.png", "fig4_rolling_moment.png"]
    assert main(["plot", "--which", "study", "--study-dir", str(tmp_path / "none")]) == 2
    assert "run 'aarwake study" in _error_line(capsys)
    # one height is a map of one row: the study and its plots still work (no contour of the criterion)
    one = tmp_path / "one_height"
    assert main(["study", "-o", str(one), "--n-y", "2", "--heights=4", "--no-span-ratio"]) == 0
    assert sorted(p.name for p in one.glob("*.png")) == ["dCl_map.png", "fig4_rolling_moment.png"]
