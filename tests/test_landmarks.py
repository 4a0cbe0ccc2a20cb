"""The wake landmarks, the CG's distances to them and the trusted flag (aarwake/runtime/landmarks.py and the
modules it re-exports), in the study, the generator and the FMU."""

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from aarwake.receiver.study import classify, wake_features
from aarwake.runtime import landmark_record
from aarwake.runtime.landmarks import distances, distances_point, trusted_point, untrusted_reason
from aarwake.runtime.table import load_table
from aarwake.runtime.trust_regions import RULE
from aarwake.shipped import default_receiver_path, default_table_path
from aarwake.tanker.landmarks import kernel_vorticity, table_landmarks

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def shipped():
    table = load_table(default_table_path())
    return table, table_landmarks(table)


def _spacing_at(axis, value):
    i = int(np.clip(np.searchsorted(axis, value) - 1, 0, axis.size - 2))
    return float(axis[i + 1] - axis[i])


@pytest.mark.parametrize("station", [0, 17, 27])
def test_shipped_landmarks_agree_with_the_centroid_and_sheet_found_from_the_segments(shipped, station):
    table, lm = shipped
    x0 = float(table.x_m[station])
    f = wake_features(table, x0)  # the study's own rule, the compiled kernel over every segment
    tol_y, tol_z = _spacing_at(table.y_m, f.tip_centre_yz_m[0]), _spacing_at(table.z_m, f.tip_centre_yz_m[1])
    tip, kink, sheet = lm.at(x0)
    assert abs(tip[1, 0] - f.tip_centre_yz_m[0]) <= tol_y and abs(tip[1, 1] - f.tip_centre_yz_m[1]) <= tol_z
    assert abs(tip[0, 0] + f.tip_centre_yz_m[0]) <= tol_y and abs(tip[0, 1] - f.tip_centre_yz_m[1]) <= tol_z
    np.testing.assert_allclose(sheet, f.line_vortices_yz_m, atol=1e-9)
    np.testing.assert_allclose(kink[1], f.kink_yz_m, atol=1e-9)


def test_the_runtime_numpy_vorticity_is_the_compiled_kernel_sum(shipped):
    table, _ = shipped
    pts = landmark_record._marched_points(table)
    x0 = -table.span_m
    tip = landmark_record.line_vortex_crossings(pts, x0)[-1]
    P = np.stack((np.full(5, x0), tip[0] + np.linspace(-1, 1, 5), tip[1] + np.linspace(-0.5, 0.5, 5)), axis=1)
    seg, gamma = np.asarray(table.segments_m), np.asarray(table.gamma_m) * table.V_ref_mps
    delta = float(table.meta["delta_m"])
    np.testing.assert_allclose(
        landmark_record.streamwise_vorticity(P, seg, gamma, delta),
        kernel_vorticity(P, seg, gamma, delta),
        rtol=1e-9,
        atol=1e-9,
    )


def test_distances_are_zero_on_the_landmarks_and_continuous(shipped):
    _, lm = shipped
    rng = np.random.default_rng(7)
    for x in (-130.0, -44.55, -25.0):
        tip, kink, sheet = lm.at(x)
        assert distances_point(lm, x, *tip[1])[0] == pytest.approx(0.0, abs=1e-12)
        assert distances_point(lm, x, *tip[0])[0] == pytest.approx(0.0, abs=1e-12)
        assert distances_point(lm, x, *kink[1])[1] == pytest.approx(0.0, abs=1e-12)
        inboard = sheet[sheet.shape[0] // 2 + 5]  # a crossing on the flat part of the sheet, starboard
        d = distances_point(lm, x, *inboard)
        assert d[2] == pytest.approx(0.0, abs=1e-12) and d[3] == pytest.approx(0.0, abs=1e-12)
    # a distance to a set is 1-Lipschitz in y and z; along x the landmarks move at a bounded slope
    p = np.column_stack((rng.uniform(-130, -25, 300), rng.uniform(-30, 30, 300), rng.uniform(-10, 15, 300)))
    e = rng.normal(size=(300, 3)) * 1e-3
    a, b = distances(lm, p), distances(lm, p + e)
    for k in ("tip", "kink", "sheet"):
        assert np.all(np.abs(b[k] - a[k]) <= 3.0 * np.linalg.norm(e, axis=1) + 1e-12), k
    assert np.max(np.abs(b["height"] - a["height"])) < 0.05  # continuous, not 1-Lipschitz (it follows the sheet)


def test_trusted_flag_reproduces_the_study_regions_at_one_span(shipped):
    table, lm = shipped
    with open(ROOT / "docs" / "accuracy" / "study.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 341
    b_R = json.loads((ROOT / "docs" / "accuracy" / "study.json").read_text())["receiver"]["span_m"]
    for r in rows:
        x, y, z = float(r["x_m"]), float(r["y_m"]), float(r["z_m"])
        d = distances_point(lm, x, y, z)
        assert trusted_point(RULE, lm, x, d, b_R, r["in_table"] == "True") == (r["region"] == "clear"), r
    # the same positions classed by the study's own features give the same regions
    f = wake_features(table, -table.span_m)
    regions = classify([float(r["y_m"]) for r in rows], [float(r["z_m"]) for r in rows], f, b_R)
    assert regions.tolist() == [r["region"] for r in rows]


def test_trusted_is_false_outside_the_measured_range_and_above_the_span_ratio_limit(shipped):
    table, lm = shipped
    x, y, z = -table.span_m, 4.5, 6.0  # a clear position of the map
    d = distances_point(lm, x, y, z)
    assert trusted_point(RULE, lm, x, d, 13.91)
    assert "span ratio" in untrusted_reason(RULE, lm, x, d, 40.4)
    assert not trusted_point(RULE, lm, x, d, 13.91, in_table=False)
    far = -(RULE["x_spans"][-1] + 0.01) * table.span_m
    assert "outside the measured" in untrusted_reason(RULE, lm, far, distances_point(lm, far, y, z), 13.91)
    assert math.isfinite(sum(d))


def test_b_receiver_defaults_to_the_shipped_receivers_span():
    from aarwake.runtime.variables import SINGLE_POINT_VARIABLES

    start = {v.name: v.start for v in SINGLE_POINT_VARIABLES}["b_receiver"]
    from aarwake.lattice.geometry import read_toml

    assert start == read_toml(default_receiver_path())["aircraft"]["b_ref_m"]


@pytest.fixture(scope="module")
def shipped_fmu(pythonfmu_fmu):
    return pythonfmu_fmu


def test_a_traverse_across_the_sheet_warns_once_and_reports_the_landmark_distances(shipped_fmu, shipped):
    from test_fmu import LoggedSlave

    table, lm = shipped
    b = table.span_m
    s = LoggedSlave(shipped_fmu).start(inputs=[-3.0 * b, 10.0, 3.0, 0.0, 0.0, 0.0])
    vr = s.vr
    names = ("distance_tip_m", "distance_kink_m", "distance_sheet_m", "height_above_sheet_m")
    heights, trusted = [], []
    for k, x in enumerate(np.linspace(-3.0 * b, -0.5 * b, 120)):
        s.slave.setReal([vr["x"]], [float(x)])
        s.slave.doStep(0.1 * k, 0.1)
        got = s.slave.getReal([vr[n] for n in names])
        # within the parity tolerance, max(4 ulp, 1e-12 of the tanker span)
        assert got == pytest.approx(list(distances_point(lm, float(x), 10.0, 3.0)), rel=4e-16, abs=1e-12 * b)
        heights.append(got[3])
        trusted.append(s.slave.getBoolean([vr["single_point_trusted"]])[0])
    assert min(heights) < 0.0 < max(heights)  # the CG crosses the sheet
    assert not any(trusted)  # near the sheet and the kink's vortex all the way (the study's rule)
    warned = [m for status, m in s.logs if status == 1 and "not trusted" in m]
    assert len(warned) == 1, s.logs
    # back into a trusted position and out again: a second excursion, a second warning
    for k, (y, z) in enumerate(((4.5, 6.0), (10.0, 3.0))):
        s.slave.setReal([vr["x"], vr["y"], vr["z"]], [-b, y, z])
        s.slave.doStep(20.0 + k, 0.1)
    assert len([m for status, m in s.logs if status == 1 and "not trusted" in m]) == 2
    s.close()


@pytest.mark.slow
def test_the_generator_writes_the_landmarks_and_a_reader_gets_them_back(tmp_path):
    from aarwake.runtime.landmarks import LANDMARK_KEYS, Landmarks, NO_KINK_DISTANCE_M, landmarks_of
    from aarwake.shipped import default_tanker_path
    from aarwake.tanker.tablegen import regenerate

    coarse = {
        "grid": {
            "h_fine_y_m": 2.0,
            "h_fine_z_m": 2.0,
            "growth_y": 0.5,
            "growth_z": 0.5,
            "h_max_y_m": 8.0,
            "h_max_z_m": 8.0,
            "h_x_upstream_m": 15.0,
            "h_x_downstream_m": 30.0,
        }
    }
    path = tmp_path / "coarse.npz"
    regenerate(default_tanker_path(), path, overrides=coarse, progress=False, accuracy_points=0)
    with np.load(path) as npz:
        assert set(LANDMARK_KEYS) <= set(npz.files)
    table = load_table(path)
    stored, again = landmarks_of(table), table_landmarks(table, recompute=True)
    for name in ("x_m", "tip_yz_m", "kink_yz_m", "sheet_yz_m"):
        np.testing.assert_array_equal(getattr(stored, name), getattr(again, name))
    # a wake without a kink: the kink's distance is the documented stand-in, and finite
    no_kink = Landmarks(
        stored.x_m, stored.tip_yz_m, np.full_like(stored.kink_yz_m, np.nan), stored.sheet_yz_m, stored.span_m
    )
    assert distances_point(no_kink, -50.0, 5.0, 2.0)[1] == NO_KINK_DISTANCE_M


def test_cli_trust_plot_and_its_bad_arguments(tmp_path, capsys):
    from aarwake.cli import main

    assert main(["plot", "--which", "trust", "--x-spans", "2", "--b-receiver", "10", "--out-dir", str(tmp_path)]) == 0
    assert (tmp_path / "trust_region.png").stat().st_size > 0
    capsys.readouterr()
    for argv, needle in (
        (["plot", "--which", "trust", "--b-receiver", "0", "--out-dir", str(tmp_path)], "--b-receiver"),
        (["plot", "--which", "trust", "--x-spans", "4", "--out-dir", str(tmp_path)], "outside the table"),
        (["study", "--x-spans", "0", "-o", str(tmp_path)], "--x-spans"),
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and needle in err[0], err


def test_the_sheet_landmark_is_where_the_tables_sidewash_jumps(shipped):
    """Physics, not bookkeeping: on a traverse across the sheet (y = 10 m, z = 3 m) the table's -dV/dz (P2w, the
    sheet's vorticity) peaks where the landmark says the CG crosses the sheet, within one grid cell in x."""
    from aarwake.runtime.single_point import single_point_floats

    table, lm = shipped
    b = table.span_m
    xs = np.linspace(-3.0 * b, -0.5 * b, 1001)
    p2 = np.array([single_point_floats(table, x, 10.0, 3.0, 0.0, 0.0, 0.0, table.V_ref_mps)[0][4] for x in xs])
    height = np.array([distances_point(lm, x, 10.0, 3.0)[3] for x in xs])
    crossings = xs[np.flatnonzero(np.diff(np.sign(height)))]
    assert crossings.size == 1
    x_peak = xs[np.argmax(np.abs(p2))]
    assert abs(x_peak - crossings[0]) <= _spacing_at(table.x_m, crossings[0])


def test_the_fmu_embeds_the_rule_data_and_the_distances_are_read_when_asked(shipped_fmu, shipped):
    import zipfile

    from aarwake.runtime.trust_rule import RULE_FILE

    from test_fmu import LoggedSlave

    with zipfile.ZipFile(shipped_fmu) as zf:
        assert zf.read(f"resources/aarwake_fmu_runtime/{RULE_FILE.name}") == RULE_FILE.read_bytes()
    table, lm = shipped
    s = LoggedSlave(shipped_fmu).start(inputs=[-table.span_m, 4.5, 6.0, 0.0, 0.0, 0.0])
    vr = s.vr
    # several steps before a read: the outputs are the last step's CG's
    for k, y in enumerate((4.5, -3.0, 12.0)):
        s.slave.setReal([vr["y"]], [y])
        s.slave.doStep(0.1 * k, 0.1)
    got = s.slave.getReal([vr["height_above_sheet_m"], vr["distance_tip_m"]])
    want = distances_point(lm, -table.span_m, 12.0, 6.0)
    assert got == pytest.approx([want[3], want[0]], rel=4e-16, abs=1e-12 * table.span_m)
    s.close()


def test_the_rule_data_is_what_the_committed_study_runs_give(shipped, monkeypatch):
    from aarwake.receiver.trust import write_trust_regions

    monkeypatch.chdir(ROOT)  # the rule records each run's folder as given, relative to the checkout
    runs = ["docs/accuracy/x_spans_0.5", "docs/accuracy", "docs/accuracy/x_spans_2", "docs/accuracy/x_spans_3"]
    rule = write_trust_regions(runs, shipped[1], check=True)
    assert rule == RULE


def test_trust_regions_command_checks_and_writes_the_rule_file(tmp_path, monkeypatch, capsys):
    from aarwake.cli import main
    from aarwake.receiver.trust import TRUST_REGIONS_PATH

    monkeypatch.chdir(ROOT)
    runs = ["docs/accuracy/x_spans_0.5", "docs/accuracy", "docs/accuracy/x_spans_2", "docs/accuracy/x_spans_3"]
    assert main(["trust-regions", "--check", *runs]) == 0
    assert "is what these study runs give" in capsys.readouterr().out
    out = tmp_path / "rule.json"
    out.write_text("{}")
    assert main(["trust-regions", "--check", "-o", str(out), *runs]) == 2
    assert "is not what these study runs give" in capsys.readouterr().err
    assert out.read_text() == "{}"  # --check writes nothing
    assert main(["trust-regions", "-o", str(out), *runs]) == 0
    assert out.read_text(encoding="utf-8") == TRUST_REGIONS_PATH.read_text(encoding="utf-8")
