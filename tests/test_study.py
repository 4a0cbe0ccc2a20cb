"""The accuracy study on the shipped VC10 table: the note's findings, as measured here.

The findings asserted (the note's, about the Tornado one span behind the VC10), on a coarse map
computed live and on the committed full map (docs/accuracy/study.csv, study.json):

- |dCl| <= CRITERION_CL (the note's 0.001) everywhere except within one receiver span of the tip vortex's centre, near
  the kink's line vortex and with the CG in the vortex sheet, with larger errors inside them;
  a control table without the kink (docs/accuracy/no_kink/) fails only in its sheet band and
  tip disc, and the kink disc holds every position that the kink alone puts over;
- per-surface rates (fin: P2w, R2w) beat P1w and R1w on every surface for CY and Cn: in rms
  where the single point holds, in the maximum there once the CG is more than 0.3 receiver span
  from the sheet (just under it the fin reaches through the sheet and P1w-everywhere's maximum
  is smaller), in the median over the map, and in rms everywhere except near the tip vortex's
  centre and with the CG in a line vortex's core, where the fin leaves the range of the linear
  field and both variants are far off;
- the single-point error grows with the span ratio.

The regions come from the table's own segments (wake_features), the kink from the tanker file's
planform is only used to check that they were found where the geometry puts them.
"""

import csv
import json
from pathlib import Path

import numpy as np
import pytest

import aarwake
from aarwake.lattice.geometry import tomllib  # tomli on Python 3.10
from aarwake.receiver.model import Receiver, flight_condition
from aarwake.shipped import default_receiver_path
from aarwake.receiver.study import (
    CRITERION_CL,
    FIN_NEAR_FIELD_SPANS,
    KINK_RADIUS_SPANS,
    SHEET_HALF_THICKNESS_SPANS,
    StudySettings,
    WakeFeatures,
    classify,
    feature_distances,
    near_a_vortex,
    run_map,
    run_study,
    span_ratio_study,
    summarise,
    wake_features,
)
from aarwake.shipped import default_table_path
from aarwake.runtime.table import load_table
from aarwake.receiver.trim import DirectSinglePoint
from aarwake.errors import StudyError
from aarwake.study_sources import FmuSinglePoint

ROOT = Path(__file__).resolve().parents[1]
COMMITTED = ROOT / "docs/accuracy"
CONTROL = COMMITTED / "no_kink"


def _committed(folder):
    """A committed study: (the CSV's columns as arrays, the region column, study.json, its WakeFeatures)."""
    doc = json.loads((folder / "study.json").read_text())
    rows = list(csv.DictReader(open(folder / "study.csv", newline="")))
    col = {k: np.array([float(r[k]) for r in rows]) for k in rows[0] if k not in ("region", "in_table", "trimmed")}
    col["trimmed"] = np.array([r["trimmed"] == "True" for r in rows])
    f = doc["wake_features"]
    fil = np.asarray(f["line_vortices_yz_m"])
    feat = WakeFeatures(
        f["x_T_m"],
        fil,
        np.zeros(fil.shape[0]),
        tuple(f["tip_centre_yz_m"]),
        tuple(f["tip_line_vortex_yz_m"]),
        f["kink_te_y_m"],
        None if f["kink_yz_m"] is None else tuple(f["kink_yz_m"]),
        -1,
        f["delta_m"],
    )
    return col, np.array([r["region"] for r in rows]), doc, feat


@pytest.fixture(scope="module")
def table():
    return load_table(default_table_path())


@pytest.fixture(scope="module")
def features(table):
    return wake_features(table)


@pytest.fixture(scope="module")
def tornado(table):
    return Receiver.from_file(default_receiver_path(), flight_condition(table).mach)


# positions chosen to visit every region: the centreline, behind the kink (in and near the sheet),
# the tip vortex, and below and outboard of it (clear)
Y_M = (0.0, 3.0, 6.0, 7.5, 16.0, 21.7, 26.0, 33.0)
Z_M = (0.0, 1.5, 8.0, 16.0)


@pytest.fixture(scope="module")
def coarse(table, tornado):
    pos = np.array([(-table.span_m, y, z) for y in Y_M for z in Z_M])
    return run_map(tornado, table, pos, DirectSinglePoint(table), progress=False)


def test_wake_features_are_where_the_tanker_geometry_puts_them(table, features):
    planform = tomllib.loads((ROOT / "aarwake/aircraft/vc10.toml").read_text())["planform"]
    assert features.kink_te_y_m == pytest.approx(planform["kink_y_m"], abs=1e-6)
    semispan = 0.5 * table.span_m
    yc, zc = features.tip_centre_yz_m
    # one span behind, the tip vortex has moved inboard of the tip and lies near the wing's height
    assert 0.85 * semispan < yc < semispan and abs(zc) < 0.05 * table.span_m
    assert np.hypot(yc - features.tip_line_vortex_yz_m[0], zc - features.tip_line_vortex_yz_m[1]) < 1.0
    # the kink's line vortex has hardly moved sideways; the sheet has descended
    assert features.kink_yz_m[0] == pytest.approx(planform["kink_y_m"], abs=0.5)
    assert features.kink_yz_m[1] > 0


@pytest.mark.slow
def test_a_straight_trailing_edge_has_no_kink(tmp_path, tornado):
    """The control tanker (docs/accuracy/no_kink/): its trailing edge's slope changes by round-off
    only, so no kink is reported and no position is put in a kink region."""
    from aarwake.tanker.tablegen import regenerate

    coarse_grid = {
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
    straight = regenerate(
        CONTROL / "vc10_straight_trailing_edge.toml",
        tmp_path / "straight.npz",
        overrides=coarse_grid,
        progress=False,
        accuracy_points=0,
    )
    f = wake_features(straight)
    assert f.kink_te_y_m is None and f.kink_yz_m is None and f.kink_index == -1
    assert f.as_dict()["kink_yz_m"] is None
    y, z = np.meshgrid(np.linspace(0, 30, 16), np.linspace(-6, 14, 6))
    assert "kink" not in set(classify(y.ravel(), z.ravel(), f, tornado.span_m))


@pytest.mark.slow
def test_trim_balances_weight_in_every_model(coarse, tornado, table):
    fc = flight_condition(table)
    CL_w = tornado.weight_N / (fc.q_Pa * tornado.aircraft.S_ref_m2)
    assert coarse["trimmed"].all()
    for m in ("exact", "sp", "sp1"):
        assert np.allclose(coarse[f"CL_{m}"], CL_w, rtol=1e-9)
        assert np.all(np.abs(coarse[f"theta_deg_{m}"]) < 15)
    # the pitch differs between the models where the wake does (the trim is per model)
    assert np.abs(coarse["dtheta_deg_sp"]).max() > 0.05


@pytest.mark.slow
def test_rolling_moment_error_is_within_the_criterion_outside_the_regions(coarse, features, tornado):
    region = classify(coarse["y_m"], coarse["z_m"], features, tornado.span_m)
    err = np.abs(coarse["dCl_sp"])
    for name in ("clear", "tip", "kink"):
        assert (region == name).sum() >= 3, name
    assert (region == "sheet").sum() >= 1
    clear = region == "clear"
    # off the centreline too (where symmetry makes dCl vanish), and between the kink's disc and
    # the sheet band (y = 3, 6 m off the sheet): a real test of the criterion
    assert (clear & (coarse["y_m"] > 10)).sum() >= 2 and (clear & (coarse["y_m"] > 0) & (coarse["y_m"] < 10)).sum() >= 2
    assert err[clear].max() <= CRITERION_CL
    assert np.abs(coarse["Cl_exact"][clear & (coarse["y_m"] > 10)]).max() > CRITERION_CL
    # larger errors inside the tip disc and the kink disc
    assert err[region == "tip"].max() > 10 * CRITERION_CL
    assert err[region == "kink"].max() > 2 * CRITERION_CL
    assert err[region == "sheet"].max() > CRITERION_CL


@pytest.mark.slow
def test_per_surface_rates_beat_p1_everywhere_for_side_force_and_yaw(coarse, features, tornado):
    """On the live coarse map, what the committed full map supports (test_committed_map_side_force_rates):
    rms in the clear region, the maximum there away from the sheet, the median over the map."""
    bR = tornado.span_m
    s = summarise(coarse, features, bR)
    clear_stats = s["regions"]["clear"]
    region = classify(coarse["y_m"], coarse["z_m"], features, bR)
    off_sheet = (region == "clear") & (feature_distances(coarse["y_m"], coarse["z_m"], features)["sheet"] > 0.3 * bR)
    assert off_sheet.sum() >= 5
    for c in ("CY", "Cn"):
        assert clear_stats[f"d{c}_sp"]["rms"] < 0.5 * clear_stats[f"d{c}_sp1"]["rms"], c
        assert np.abs(coarse[f"d{c}_sp"][off_sheet]).max() < 0.5 * np.abs(coarse[f"d{c}_sp1"][off_sheet]).max(), c
        assert s["regions"]["all"][f"d{c}_sp"]["median"] < s["regions"]["all"][f"d{c}_sp1"]["median"], c
    # the note's "errors of up to 30 %" with P1w on the fin: tens of per cent here as well
    assert clear_stats["CY_max_rel_error_sp1"] > 0.1


def test_committed_map_holds_the_findings():
    """The committed full map (341 positions): its regions are the current rule's, the criterion
    holds in the clear region (which is not just the centreline), the errors are larger in the
    others, and every over-criterion position lies in the tip disc, the kink disc or the sheet band."""
    col, region, doc, feat = _committed(COMMITTED)
    bR = doc["receiver"]["span_m"]
    assert col["trimmed"].all() and region.size == doc["summary"]["regions"]["all"]["n_positions"]
    assert np.array_equal(region, classify(col["y_m"], col["z_m"], feat, bR))
    err = np.abs(col["dCl_sp"])
    clear = region == "clear"
    off_axis = clear & (col["y_m"] > 0.1 * bR)
    assert off_axis.sum() >= 50 and np.abs(col["Cl_exact"][off_axis]).max() > 3 * CRITERION_CL
    assert err[clear].max() <= CRITERION_CL
    assert err[region == "tip"].max() > 100 * CRITERION_CL and err[region == "kink"].max() > 10 * CRITERION_CL
    assert err[region == "sheet"].max() > 2 * CRITERION_CL
    # the summary in study.json is the CSV's
    for name in ("clear", "tip", "kink", "sheet"):
        r = doc["summary"]["regions"][name]
        m = region == name
        assert r["n_positions"] == m.sum() and r["n_over_criterion"] == (err[m] > CRITERION_CL).sum(), name


def test_committed_map_side_force_rates():
    """Per-surface against P1w everywhere for CY and Cn on the committed map: better in rms and
    maximum in the clear region and in the median over the map; worse in rms over the whole map
    only because of the positions near the tip vortex's centre or with the CG in a line
    vortex's core, which carry most of the squared error; better in rms everywhere else."""
    col, region, doc, feat = _committed(COMMITTED)
    bR = doc["receiver"]["span_m"]
    d = feature_distances(col["y_m"], col["z_m"], feat)
    near = near_a_vortex(d, feat, bR)
    rms = lambda a: np.sqrt(np.mean(a * a))  # noqa: E731
    for c in ("CY", "Cn"):
        sp, sp1 = col[f"d{c}_sp"], col[f"d{c}_sp1"]
        clear = region == "clear"
        assert rms(sp[clear]) < 0.6 * rms(sp1[clear]), c
        # the clear region's largest per-surface errors sit just below the sheet, where the fin
        # (up to 0.27 b_R above the CG) reaches through it; farther from the sheet the maximum is
        # per-surface's too
        far = clear & (d["sheet"] >= FIN_NEAR_FIELD_SPANS * bR)
        assert far.sum() >= 50 and np.abs(sp[far]).max() < 0.5 * np.abs(sp1[far]).max(), c
        worst = np.argmax(np.where(clear, np.abs(sp), 0))
        assert np.abs(sp[worst]) > np.abs(sp1[worst]) and d["sheet"][worst] < FIN_NEAR_FIELD_SPANS * bR, c
        assert np.median(np.abs(sp)) < 0.2 * np.median(np.abs(sp1)), c
        assert np.median(np.abs(sp[region == "tip"])) < np.median(np.abs(sp1[region == "tip"])), c
        # the exception: over the whole map the rms favours P1w everywhere ...
        assert rms(sp) > rms(sp1), c
        # ... because of the few positions near the vortices, which hold > 90 % of the squared error
        assert near.sum() < 0.15 * near.size and np.sum(sp[near] ** 2) > 0.9 * np.sum(sp**2), c
        assert rms(sp[near]) > rms(sp1[near]) and rms(sp[~near]) < rms(sp1[~near]), c
        sf = doc["summary"]["side_force_rates"][c]
        assert sf["elsewhere"]["sp"]["rms"] == pytest.approx(rms(sp[~near]), rel=1e-6), c


def test_committed_map_fin_part_of_the_side_force_error():
    """docs/accuracy.md, "Where the error sits": away from the vortices the fin's own rates halve
    the fin's error and the fin part's square is most of the squared CY error; near them the fin's
    part is larger with its own rates, the wing and tailplane part is the same in both variants
    position by position, and its square is most of Cn's squared error; study.json's split of
    the squared error is the CSV's and adds up to 1."""
    col, region, doc, feat = _committed(COMMITTED)
    bR = doc["receiver"]["span_m"]
    d = feature_distances(col["y_m"], col["z_m"], feat)
    near = near_a_vortex(d, feat, bR)
    rms = lambda a: np.sqrt(np.mean(a * a))  # noqa: E731
    for c in ("CY", "Cn"):
        tot, fin, fin1 = col[f"d{c}_sp"], col[f"d{c}_fin_sp"], col[f"d{c}_fin_sp1"]
        rest, rest1 = tot - fin, col[f"d{c}_sp1"] - fin1
        assert rms(fin[~near]) < 0.55 * rms(fin1[~near]), c
        assert rms(fin[near]) > 1.1 * rms(fin1[near]), c
        for m in (near, ~near):
            assert np.abs(rest[m] - rest1[m]).max() < 0.1 * rms(rest[m]), c
        sf = doc["summary"]["side_force_rates"][c]
        for side, m in (("near", near), ("elsewhere", ~near)):
            split = sf[side]["sp_squared_error_split"]
            sq = np.sum(tot[m] ** 2)
            assert split["fin"] == pytest.approx(np.sum(fin[m] ** 2) / sq, rel=1e-6), (c, side)
            assert split["rest"] == pytest.approx(np.sum(rest[m] ** 2) / sq, rel=1e-6), (c, side)
            assert split["fin"] + split["rest"] + split["cross"] == pytest.approx(1.0, abs=1e-9), (c, side)
            assert sf[side]["sp_fin"]["rms"] == pytest.approx(rms(fin[m]), rel=1e-6), (c, side)
    sf = doc["summary"]["side_force_rates"]
    assert sf["CY"]["elsewhere"]["sp_squared_error_split"]["fin"] > 0.7
    assert sf["Cn"]["near"]["sp_squared_error_split"]["rest"] > 0.5


def test_control_without_the_kink_supports_the_regions():
    """The control (docs/accuracy/no_kink/: the VC10 with a straight trailing edge, same span,
    area and CL) fails the criterion outside its tip disc only in its sheet band; the positions
    that only the kinked wing puts over the criterion, outside the tip disc, lie in the kink disc."""
    kc, kreg, kdoc, kfeat = _committed(COMMITTED)
    nc, nreg, ndoc, nfeat = _committed(CONTROL)
    bR = kdoc["receiver"]["span_m"]
    assert np.allclose(kc["y_m"], nc["y_m"]) and np.allclose(kc["z_m"], nc["z_m"])
    assert ndoc["table"]["span_m"] == pytest.approx(kdoc["table"]["span_m"])
    assert np.array_equal(nreg, classify(nc["y_m"], nc["z_m"], nfeat, bR))
    n_over = np.abs(nc["dCl_sp"]) > CRITERION_CL
    k_over = np.abs(kc["dCl_sp"]) > CRITERION_CL
    nd = feature_distances(nc["y_m"], nc["z_m"], nfeat)
    outside = nd["tip"] >= bR
    assert n_over[outside].sum() >= 3  # the sheet alone does break the criterion
    assert np.all(nd["sheet"][outside & n_over] < SHEET_HALF_THICKNESS_SPANS * bR)
    # ... and no wider than they need: the control's next passing positions out lie beyond it
    beyond = outside & ~n_over & (nd["sheet"] > nd["sheet"][outside & n_over].max())
    assert nd["sheet"][beyond].min() > SHEET_HALF_THICKNESS_SPANS * bR
    kink_only = k_over & ~n_over & (kreg != "tip")
    kd = feature_distances(kc["y_m"], kc["z_m"], kfeat)
    off_sheet = kink_only & (kd["sheet"] >= SHEET_HALF_THICKNESS_SPANS * bR)
    assert set(kreg[kink_only]) <= {"kink", "sheet"}
    assert off_sheet.sum() >= 3 and np.all(kd["kink"][off_sheet] < KINK_RADIUS_SPANS * bR)
    # the kink disc is no wider than the measurements need: the farthest such position is beyond 0.8 of it
    assert kd["kink"][off_sheet].max() > 0.8 * KINK_RADIUS_SPANS * bR


@pytest.mark.slow
def test_single_point_error_grows_with_span_ratio(table, features):
    settings = StudySettings(span_ratios=(0.3, 0.91), span_ratio_n_y=4, span_ratio_heights_m=(4.0, 12.0))
    rows = span_ratio_study(
        default_receiver_path(), table, features, DirectSinglePoint(table), settings, progress=False
    )
    small, large = rows
    assert large["span_m"] == pytest.approx(0.91 * table.span_m)
    assert large["median_abs_dCl"] > 3 * small["median_abs_dCl"]
    assert large["fraction_over_criterion"] > small["fraction_over_criterion"]


@pytest.mark.slow
def test_fmu_and_direct_single_point_agree(table, pythonfmu_fmu):
    fmu = pythonfmu_fmu
    rng = np.random.default_rng(7)
    n = 12
    pos = np.stack((rng.uniform(-60, -30, n), rng.uniform(-30, 30, n), rng.uniform(-5, 10, n)), axis=1)
    att = [rng.uniform(-0.2, 0.2, n) for _ in range(3)]
    source = FmuSinglePoint(fmu, table.V_ref_mps)
    try:
        got = source.sample(pos, *att)
    finally:
        source.close()
    want = DirectSinglePoint(table).sample(pos, *att)
    assert np.array_equal(got["in_table"], want["in_table"])
    for k, v in want.items():
        if k != "in_table":
            assert np.allclose(got[k], v, rtol=1e-12, atol=1e-12 * np.abs(v).max()), k


@pytest.mark.slow
def test_run_study_writes_results_and_plots(tmp_path):
    settings = StudySettings(
        n_y=4,
        heights_m=(2.0, 8.0),
        fig4_heights_m=(2.0, 8.0),
        span_ratios=(0.6,),
        span_ratio_n_y=2,
        span_ratio_heights_m=(4.0,),
        single_point="direct",
    )
    doc = run_study(None, None, tmp_path, settings, progress=False)
    for name in (
        "study.csv",
        "study.json",
        "span_ratio.csv",
        "fig4_rolling_moment.png",
        "dCl_map.png",
        "span_ratio.png",
    ):
        assert (tmp_path / name).stat().st_size > 100, name
    rows = list(csv.DictReader(open(tmp_path / "study.csv")))
    assert len(rows) == 8 and {"Cl_exact", "Cl_sp", "dCl_sp", "theta_deg_exact", "region"} <= set(rows[0])
    saved = json.loads((tmp_path / "study.json").read_text())
    assert saved["summary"]["regions"]["all"]["n_positions"] == 8
    assert saved["wake_features"]["kink_te_y_m"] == doc["wake_features"]["kink_te_y_m"]
    # the third model, the loads FMU's: every position and span ratio, beside study.csv
    loads_rows = list(csv.DictReader(open(tmp_path / "loads_model.csv")))
    assert [(r["y_m"], r["z_m"]) for r in loads_rows] == [(r["y_m"], r["z_m"]) for r in rows]
    assert saved["loads_model"]["regions"]["all"]["positions"] == 8
    assert [r["span_ratio"] for r in saved["loads_model"]["span_ratio"]] == [0.6]
    # the default files are recorded relative to the checkout (or package tree), not as this machine's path
    for what in ("table", "receiver"):
        assert not Path(saved[what]["path"]).is_absolute(), saved[what]["path"]
        assert (Path(aarwake.__file__).resolve().parents[1] / saved[what]["path"]).is_file()
    assert not list(tmp_path.glob("*.part"))


def test_command_line_help_and_bad_input(capsys, tmp_path):
    from aarwake.cli import main

    with pytest.raises(SystemExit) as exit_:
        main(["study", "--help"])
    assert exit_.value.code == 0 and "--single-point" in capsys.readouterr().out
    assert main(["study", "--table", str(tmp_path / "missing.npz"), "-o", str(tmp_path)]) == 2
    assert "missing.npz" in capsys.readouterr().err
    with pytest.raises(ValueError, match="span ratios"):
        StudySettings(span_ratios=(0.3, -1.0)).validate()


def test_documented_figures_are_the_committed_results():
    """docs/accuracy.md's region and span-ratio tables quote docs/accuracy/study.json (to their digits)."""
    doc = json.loads((ROOT / "docs/accuracy/study.json").read_text())
    text = (ROOT / "docs/accuracy.md").read_text()
    regions = doc["summary"]["regions"]
    for what in ("table", "receiver"):
        assert not Path(doc[what]["path"]).is_absolute(), doc[what]["path"]
    for name in ("clear", "tip", "kink", "sheet", "all"):
        r = regions[name]
        row = next(line for line in text.splitlines() if line.startswith(f"| {name} | {r['n_positions']} |"))
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert int(cells[2]) == r["n_over_criterion"], name
        for cell, value in zip(cells[3:5], (r["dCl_sp"]["max"], r["dCl_sp"]["rms"])):
            assert float(cell) == pytest.approx(value, rel=0.06), (name, cell)
    for sr in doc["span_ratio"]:
        row = next(line for line in text.splitlines() if line.startswith(f"| {sr['span_ratio']:g} "))
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert float(cells[1]) == pytest.approx(sr["span_m"], abs=0.01)
        assert float(cells[2].rstrip(" %")) == pytest.approx(100 * sr["fraction_over_criterion"], abs=0.5)
        assert float(cells[3]) == pytest.approx(sr["median_abs_dCl"], rel=0.06)
        assert float(cells[5]) == pytest.approx(sr["max_abs_dCl"], rel=0.06)


def test_documented_loads_model_figures_are_the_committed_results():
    """docs/accuracy.md's loads-FMU columns quote study.json's "loads_model" (the third model of the study)."""
    doc = json.loads((ROOT / "docs/accuracy/study.json").read_text())["loads_model"]
    text = (ROOT / "docs/accuracy.md").read_text()
    for name, r in doc["regions"].items():
        row = next(line for line in text.splitlines() if line.startswith(f"| {name} | {r['positions']} |"))
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert int(cells[5]) == r["over"], name
        assert float(cells[6]) == pytest.approx(r["max_abs_dCl"], rel=0.06), name
    for sr in doc["span_ratio"]:
        row = next(line for line in text.splitlines() if line.startswith(f"| {sr['span_ratio']:g} "))
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert cells[9] == f"{sr['over']} of {sr['positions']}"
        assert float(cells[10]) == pytest.approx(sr["max_abs_dCl"], rel=0.06)
        assert int(cells[11]) == sr["outside_grid"]
    with open(ROOT / "docs/accuracy/loads_model.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    with open(ROOT / "docs/accuracy/study.csv", newline="") as fh:
        study = list(csv.DictReader(fh))
    assert [(r["y_m"], r["z_m"]) for r in rows] == [(r["y_m"], r["z_m"]) for r in study]


@pytest.mark.slow
def test_the_differences_are_converged_in_the_receiver_lattice(table, tornado):
    """Four times the panels (twice spanwise and chordwise): dCl moves by < 5 % of itself and no
    position changes side of the criterion, so the study measures the model, not the lattice."""
    import dataclasses

    ac = tornado.aircraft
    fine = Receiver(
        dataclasses.replace(
            ac, surfaces=tuple(dataclasses.replace(s, n_span=2 * s.n_span, n_chord=2 * s.n_chord) for s in ac.surfaces)
        ),
        tornado.mach,
    )
    assert fine.n == 4 * tornado.n
    pos = np.array(
        [
            (-table.span_m, y, z)
            for y, z in ((3, 2), (6, 0), (6, 4), (10, 8), (16, 2), (21.7, 4), (26, 8), (33, 14), (16, 14))
        ]
    )
    coarse = run_map(tornado, table, pos, DirectSinglePoint(table), progress=False)
    refined = run_map(fine, table, pos, DirectSinglePoint(table), progress=False)
    d0, d1 = coarse["dCl_sp"], refined["dCl_sp"]
    assert np.all(np.abs(d1 - d0) < 0.05 * np.abs(d0) + 2e-5)
    assert np.array_equal(np.abs(d0) > CRITERION_CL, np.abs(d1) > CRITERION_CL)
    assert (np.abs(d0) > CRITERION_CL).sum() >= 3 and (np.abs(d0) <= CRITERION_CL).sum() >= 3


def test_the_receiver_study_alone_refuses_the_fmu_source_by_name(tmp_path):
    # the receiver package never drives an FMU: the FMU-backed source comes from above it
    with pytest.raises(StudyError, match="aarwake.study_sources.run_study"):
        run_study(None, None, tmp_path, StudySettings(n_y=2, heights_m=(4.0,), fig4_heights_m=(4.0,)), progress=False)
    assert not any(tmp_path.iterdir())
