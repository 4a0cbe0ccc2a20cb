"""aarwake fly: a JSBSim receiver in the tanker's wake, proved against physics.

The flights are short (seconds of simulated time, well under a second of wall time each) and
use the shipped VC10 table, since the tip vortex is what they are about. Skipped without jsbsim
(pip install -e ".[fly]").
"""

from __future__ import annotations

import hashlib
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

jsbsim = pytest.importorskip("jsbsim")

from aarwake.fly import FlyError, fly  # noqa: E402
from aarwake.fly import jsbsim_model  # noqa: E402
from aarwake.fly.checks import roll_acceleration_check  # noqa: E402
from aarwake.fly.coupling import wind_NED_from_tanker  # noqa: E402
from aarwake.fly.jsbsim_model import JSBSimAircraft, jsbsim_root, receiver, write_working_copy  # noqa: E402
from aarwake.fly.scenarios import RELEASE_INBOARD_M, starboard_tip_vortex  # noqa: E402
from aarwake.receiver.study import CRITERION_CL  # noqa: E402
from aarwake.runtime.table import load_table  # noqa: E402
from aarwake.shipped import default_table_path  # noqa: E402


@pytest.fixture(scope="module")
def table():
    return load_table(default_table_path())


@pytest.fixture(scope="module")
def fmu(pythonfmu_fmu):
    return pythonfmu_fmu  # the shipped table's, shared by the session


def col(flight, name):
    return np.array(flight.column(name))


# ---------------------------------------------------------------------- the aircraft files
def test_working_copy_reads_our_rates_and_leaves_the_package_alone(tmp_path):
    stock = jsbsim_root() / "aircraft" / "f16" / "f16.xml"
    before = hashlib.sha256(stock.read_bytes()).hexdigest()
    copy = write_working_copy("f16", tmp_path) / "f16" / "f16.xml"
    root = ET.parse(copy).getroot()
    rates = {f"velocities/{a}-aero-rad_sec" for a in "pqr"}

    def reads(elem):
        return [e.text.strip() for e in elem.iter() if e.tag in ("property", "input") and e.text]

    for axis in root.find("aerodynamics").findall("axis"):
        assert not rates & set(reads(axis)), axis.get("name")  # every axis reads ours
    roll = root.find("aerodynamics/axis[@name='ROLL']")
    yaw = root.find("aerodynamics/axis[@name='YAW']")
    assert "aarwake/p1-aero-minus-wake-rad_sec" in reads(roll)  # Clp: the wing's rate
    assert "aarwake/p2-aero-minus-wake-rad_sec" in reads(yaw)  # Cnp: the fin's rate
    assert "velocities/p-aero-rad_sec" in reads(root.find("flight_control"))  # the FCS: the body rate
    names = [f.get("name") for f in root.find("external_reactions")]
    assert "aarwake_wake_force" in names and "aarwake_wake_moment" in names
    assert hashlib.sha256(stock.read_bytes()).hexdigest() == before


def test_wind_rotation_from_tanker_axes():
    # heading north: tanker axes are NED
    assert wind_NED_from_tanker(1.0, 2.0, 3.0) == (1.0, 2.0, 3.0)
    # heading east: the tanker's forward is east, its starboard south
    n, e, d = wind_NED_from_tanker(1.0, 2.0, 3.0, math.radians(90.0))
    assert (n, e, d) == pytest.approx((-2.0, 1.0, 3.0), abs=1e-12)


# ---------------------------------------------------------------------- baseline and symmetry
@pytest.mark.slow
@pytest.mark.parametrize("aircraft", ["f16", "A320"])
def test_baseline_hands_off_flies_straight_for_30_s(aircraft, table):
    b = table.span_m
    f = fly(aircraft, "none", "release", position_T_m=(-b, 0.0, 0.1 * b), hold_s=0.0, duration_s=30.0)
    assert len(f.rows) == 3600 and set(col(f, "autopilot_on")) == {0.0}
    assert np.max(np.abs(col(f, "phi_deg"))) < 0.5
    y = col(f, "y_m")
    assert np.max(np.abs(y - y[0])) < 2.0


@pytest.mark.slow
@pytest.mark.parametrize("aircraft", ["f16", "A320"])
def test_station_on_the_centreline_stays_wings_level(aircraft, table, fmu):
    b = table.span_m
    f = fly(aircraft, "single-point", "station", duration_s=30.0, fmu_path=fmu)
    assert f.start_T_m == pytest.approx((-b, 0.0, 0.1 * b))
    assert np.min(col(f, "w_w_mps")) > 1.0  # the receiver is in the tanker's downwash
    assert np.max(np.abs(col(f, "phi_deg"))) < 0.5
    z = col(f, "z_m")
    assert np.max(np.abs(z - z[0])) < 3.0  # and the autopilot holds its height against it


@pytest.mark.slow
def test_the_large_receiver_with_the_loads_model_stays_wings_level_on_the_centreline(tmp_path):
    from aarwake.fmus import loads
    from aarwake.shipped import aircraft_path

    fmu = loads.build_loads_fmu(aircraft_path("a320.toml"), default_table_path(), tmp_path / "AARWakeLoads_A320.fmu")
    f = fly("A320", "loads", "station", duration_s=30.0, loads_fmu_path=fmu)
    assert np.max(np.abs(col(f, "phi_deg"))) < 0.5
    assert np.max(np.abs(col(f, "y_m"))) < 1.0


@pytest.mark.slow
def test_the_heading_hold_turns_the_receiver_back():
    from aarwake.fly.autopilot import Gains, StationKeeper

    trim = dict.fromkeys(("fcs/aileron-cmd-norm", "fcs/elevator-cmd-norm", "fcs/rudder-cmd-norm"), 0.0)
    trim["fcs/throttle-cmd-norm"] = 0.5
    pilot = StationKeeper(trim, 0.0, Gains(k_psi=10.0))
    # yawed to starboard (psi > 0): positive rudder, JSBSim's nose-left (Cndr < 0 in both aircraft)
    assert pilot.command((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0, 0.0, 0.01), (0.0, 0.0, 0.0), 1 / 120)[2] > 0.0


# ---------------------------------------------------------------------- the note's upset
@pytest.mark.slow
def test_release_near_the_tip_vortex_rolls_as_the_rates_say_and_is_pushed_away(table, fmu):
    b = table.span_m
    y_v, z_v = starboard_tip_vortex(table, -b)
    f = fly("f16", "single-point", "release", duration_s=8.0, fmu_path=fmu)
    assert f.start_T_m == pytest.approx((-b, y_v - RELEASE_INBOARD_M, z_v))
    p_w = col(f, "p_w_radps")
    phi, pdot = col(f, "phi_deg"), col(f, "pdot_degps2")
    # just inboard of the starboard vortex the downwash grows outboard: P1w > 0, and with the
    # aircraft's roll damping (P - P1w) the wake rolls it to starboard at once
    assert p_w[0] > 0.0 and pdot[0] > 0.0
    assert phi[int(0.5 * f.rate_hz)] > 1.0
    # and it ends further from the vortex than it started
    y = col(f, "y_m")
    assert abs(y[-1] - y_v) > abs(y[0] - y_v) + 1.0


@pytest.mark.slow
def test_initial_roll_acceleration_is_the_roll_damping_of_the_wake_rate(fmu):
    check = roll_acceleration_check(fmu_path=fmu)
    assert abs(check["p_w_radps"]) > 0.1  # a real wake rate, not noise
    assert check["relative_error"] < 0.10


@pytest.mark.slow
def test_an_external_moment_goes_through_jsbsims_inertia(tmp_path):
    """The loads coupling's path into JSBSim (external reactions), with a known moment in place of
    the loads FMU: the roll acceleration it adds is J^-1 M, the cross product included."""

    def first_accelerations(force_N, moment_Nm, folder):
        ac = JSBSimAircraft(receiver("f16"), folder, 3048.0, 178.64, 120.0)
        ac.fdm.run()
        ac.set_body_loads(force_N, moment_Nm)
        ac.fdm.run()
        return ac, np.array([ac.fdm[f"accelerations/{c}dot-rad_sec2"] for c in "pqr"])

    _, base = first_accelerations((0, 0, 0), (0, 0, 0), tmp_path / "a")
    moment = np.array([20000.0, 0.0, 8000.0])
    ac, loaded = first_accelerations((0, 0, 0), moment, tmp_path / "b")
    Ixx, Iyy, Izz, Ixz = ac.inertia()
    J = np.array([[Ixx, 0, Ixz], [0, Iyy, 0], [Ixz, 0, Izz]])
    expected = np.linalg.solve(J, moment)
    assert abs(Ixz) > 0.05 * Ixx  # the cross product matters here
    assert (loaded - base)[0] == pytest.approx(expected[0], rel=0.10)
    assert (loaded - base)[2] == pytest.approx(expected[2], rel=0.10)
    # a force applied at the CG adds no roll acceleration
    _, forced = first_accelerations((0, 30000.0, -30000.0), (0, 0, 0), tmp_path / "c")
    assert abs((forced - base)[0]) < 0.01 * abs(expected[0])


@pytest.fixture(scope="module")
def loads_fmu(tmp_path_factory):
    from aarwake.fmus import loads
    from aarwake.shipped import aircraft_path

    return loads.build_loads_fmu(
        aircraft_path("f16.toml"), default_table_path(), tmp_path_factory.mktemp("loads") / "AARWakeLoads_f16.fmu"
    )


@pytest.mark.slow
def test_loads_coupling_roll_acceleration_is_dM_x_through_the_inertia(loads_fmu):
    kw = dict(hold_s=0.0, duration_s=1.0 / 120.0)
    f = fly("f16", "loads", "release", loads_fmu_path=loads_fmu, **kw)
    g = fly("f16", "none", "release", **kw)
    row, base = dict(zip(f.columns, f.rows[0])), dict(zip(g.columns, g.rows[0]))
    Ixx, Iyy, Izz, Ixz = f.inertia_kgm2
    J = np.array([[Ixx, 0, Ixz], [0, Iyy, 0], [Ixz, 0, Izz]])
    expected = np.linalg.solve(J, [row["dM_x_Nm"], row["dM_y_Nm"], row["dM_z_Nm"]])[0]
    assert abs(row["dM_x_Nm"]) > 1000.0  # a real wake moment
    assert math.radians(row["pdot_degps2"] - base["pdot_degps2"]) == pytest.approx(expected, rel=0.10)


@pytest.mark.slow
def test_loads_release_rolls_as_dC_l_says_and_is_pushed_away(table, loads_fmu):
    y_v, _ = starboard_tip_vortex(table, -table.span_m)
    f = fly("f16", "loads", "release", loads_fmu_path=loads_fmu)
    dC_l, pdot, y = col(f, "dC_l"), col(f, "pdot_degps2"), col(f, "y_m")
    assert abs(dC_l[0]) > CRITERION_CL and np.sign(pdot[0]) == np.sign(dC_l[0])
    assert abs(y[-1] - y_v) > abs(y[0] - y_v) + 1.0


@pytest.mark.slow
def test_the_two_models_agree_in_the_clear_and_differ_at_the_vortex(table, fmu, loads_fmu):
    b = table.span_m
    clear = (-b, 8.0, 0.1 * b)
    peaks = {}
    for model in ("single-point", "loads"):
        f = fly("f16", model, "release", position_T_m=clear, fmu_path=fmu, loads_fmu_path=loads_fmu)
        phi = col(f, "phi_deg")
        peaks[model] = phi[np.argmax(np.abs(phi))]
    assert np.sign(peaks["single-point"]) == np.sign(peaks["loads"])
    assert peaks["single-point"] == pytest.approx(peaks["loads"], rel=0.3)
    # 2.5 m inboard of the vortex the single point's gradient and the lattice roll it opposite ways
    kw = dict(hold_s=0.0, duration_s=1.0 / 120.0, fmu_path=fmu, loads_fmu_path=loads_fmu)
    first = {m: fly("f16", m, "release", **kw).rows[0] for m in ("single-point", "loads")}
    k = fly("f16", "none", "release", duration_s=1.0 / 120.0).columns.index("pdot_degps2")
    assert np.sign(first["single-point"][k]) == -np.sign(first["loads"][k])


# ---------------------------------------------------------------------- repeatability
@pytest.mark.slow
def test_the_same_flight_twice_is_the_same_bit_for_bit(fmu):
    a = fly("f16", "single-point", "traverse", duration_s=2.0, fmu_path=fmu)
    b = fly("f16", "single-point", "traverse", duration_s=2.0, fmu_path=fmu)
    assert a.csv_text() == b.csv_text()
    assert np.ptp(col(a, "y_m")) > 0.0  # something happened


# ---------------------------------------------------------------------- the FMUs it builds
def test_an_fmu_built_by_other_code_is_built_anew(fmu, tmp_path):
    """fly reuses build/*.fmu only if this code built it: an older checkout's FMU would fly its older runtime."""
    import json
    import zipfile

    from aarwake.fly.master import single_point_fmu
    from aarwake.fmus.build import SLAVE_MODULE, embedded_code_digest, fmu_is_current

    record = "resources/aarwake_fmu_build.json"
    assert fmu_is_current(fmu, default_table_path(), slave_module=SLAVE_MODULE)
    older = tmp_path / "AARWake.fmu"
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(older, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == record:
                info = json.loads(data)
                assert info["code_sha256"] == embedded_code_digest(SLAVE_MODULE)
                data = json.dumps(dict(info, code_sha256="0" * 64)).encode()
            dst.writestr(item, data)
    assert fmu_is_current(older, default_table_path()) and not fmu_is_current(
        older, default_table_path(), slave_module=SLAVE_MODULE
    )
    assert single_point_fmu(default_table_path(), older) == older
    assert fmu_is_current(older, default_table_path(), slave_module=SLAVE_MODULE)


# ---------------------------------------------------------------------- bad input
def test_unknown_aircraft_lists_the_available_ones():
    with pytest.raises(FlyError, match=r"unknown aircraft 'c172'; available: A320, f16"):
        fly("c172", "none", "station")


def test_loads_without_a_geometry_file(monkeypatch):
    monkeypatch.setitem(jsbsim_model.RECEIVERS, "B747", jsbsim_model.Receiver("B747", "B747", None, "no geometry"))
    with pytest.raises(FlyError, match="needs a lattice geometry file for B747"):
        fly("B747", "loads", "station")


def test_both_receivers_have_a_geometry_file_that_loads():
    from aarwake.lattice.geometry import load_aircraft

    for spec in jsbsim_model.RECEIVERS.values():
        assert load_aircraft(spec.geometry_path()).surfaces


def test_position_outside_the_table(table):
    with pytest.raises(FlyError, match=r"y = 50 m lies outside the wake table"):
        fly("f16", "none", "station", position_T_m=(-table.span_m, 50.0, 0.0))


def test_a_trim_failure_is_one_line(monkeypatch):
    # JSBSim's stock C130 does not trim at the table's 178.6 m/s (docs/fly.md)
    monkeypatch.setitem(jsbsim_model.RECEIVERS, "C130", jsbsim_model.Receiver("C130", "C130", None, "stock C130"))
    with pytest.raises(FlyError, match=r"JSBSim cannot trim C130 straight and level at 178.6 m/s") as info:
        fly("C130", "none", "station", duration_s=0.1)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    "args, message",
    [
        (["--aircraft", "c172"], "unknown aircraft 'c172'"),
        (["--model", "loads", "--loads-fmu", "missing.fmu"], "the loads FMU missing.fmu does not exist"),
        (["--position=-44.55,50,0"], "lies outside the wake table"),
        (["--position", "-44.55,50,0"], "lies outside the wake table"),
        (["--duration", "-1"], "--duration must be > 0"),
    ],
)
def test_command_line_errors_write_nothing(tmp_path, capsys, args, message):
    from aarwake.cli import main

    out = tmp_path / "out"
    assert main(["fly", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not out.exists()


def test_a_negative_position_needs_no_equals_sign():
    from aarwake.cli import _attach_negative_values, build_parser

    parser = build_parser()
    for argv in (["fly", "--position", "-44.55,0,4"], ["fly", "--position=-44.55,0,4"], ["fly", "--pos", "-44.55,0,4"]):
        assert parser.parse_args(_attach_negative_values(argv)).position == "-44.55,0,4"
    # a following option is still an option, not the position's value
    assert _attach_negative_values(["fly", "--position", "--duration", "1"]) == ["fly", "--position", "--duration", "1"]


@pytest.mark.slow
def test_command_line_writes_the_csv_and_plots(tmp_path, capsys, fmu):
    from aarwake.cli import main

    out = tmp_path / "out"
    assert main(["fly", "--scenario", "release", "--duration", "0.5", "--fmu", str(fmu), "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["flight.csv", "flight_history.png", "flight_oyz.png"]
    header = (out / "flight.csv").read_text().splitlines()[0].split(",")
    assert {"t_s", "x_m", "y_m", "z_m", "phi_deg", "p_degps", "p_w_radps", "aileron_cmd"} <= set(header)
    assert len((out / "flight.csv").read_text().splitlines()) == 61
    assert "peak bank" in capsys.readouterr().out
