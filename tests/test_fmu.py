"""The AARWake FMU: build, model description, behaviour, and validation by co-simulation.

The FMUs are built once per session into a temporary folder. The validation tables are the
shipped VC10 table (when wake_tables/vc10_m0544_cl0335.npz exists) and a smoothed-horseshoe
stand-in sampled from the package's kernel; on both, every FMU output is compared with the
lattice model evaluated directly (the kernel on the table's own segments and circulations,
times V_tanker, transformed with L_RT), with the tables' accuracy thresholds (|dv|/V <= 0.001 at the 95th percentile) on points at least
3 delta from every segment, and with the package's own single_point to round-off everywhere.
"""

from __future__ import annotations

import ast
import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import (  # noqa: E402
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.validation import validate_fmu  # noqa: E402

from aarwake.runtime import frames, single_point as single_point_module, table as table_module  # noqa: E402
from aarwake.fmus.build import INPUT_NAMES, build_fmu  # noqa: E402
from aarwake.fmus.drive import input_signals, simulate  # noqa: E402
from aarwake.runtime.frames import dcm_receiver_from_tanker, gradient_to_receiver, velocity_to_receiver  # noqa: E402
from aarwake.kernel import induced_velocity, induced_velocity_gradient  # noqa: E402
from aarwake.runtime.single_point import equivalent_rates, single_point, single_point_floats  # noqa: E402
from aarwake.runtime.table import WakeTable, load_table  # noqa: E402
from aarwake.shipped import default_table_path  # noqa: E402
from aarwake.tanker.tablegen import default_roll_arm_m, min_distance_to_segments  # noqa: E402

ROLL_ARM_M = default_roll_arm_m()  # the Tornado's semispan
from aarwake.files import save_table  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
STEP_S = 0.01
#: the contract's variables: name -> (causality, unit or type)
CONTRACT = {
    "x": ("input", "m"),
    "y": ("input", "m"),
    "z": ("input", "m"),
    "phi": ("input", "rad"),
    "theta": ("input", "rad"),
    "psi": ("input", "rad"),
    "V_tanker": ("parameter", "m/s"),
    "table": ("parameter", "String"),
    "u_w": ("output", "m/s"),
    "v_w": ("output", "m/s"),
    "w_w": ("output", "m/s"),
    "p_w": ("output", "rad/s"),
    "p2_w": ("output", "rad/s"),
    "q_w": ("output", "rad/s"),
    "r_w": ("output", "rad/s"),
    "r2_w": ("output", "rad/s"),
    "u_wT": ("output", "m/s"),
    "v_wT": ("output", "m/s"),
    "w_wT": ("output", "m/s"),
    "in_table": ("output", "Boolean"),
}
RATE_NAMES = ("p_w", "p2_w", "q_w", "r_w", "r2_w")
RATE_FIELDS = ("p1_radps", "p2_radps", "q_radps", "r1_radps", "r2_radps")
#: solid-body rotation of the synthetic table, rad/s, tanker axes
OMEGA_T = np.array([0.031, -0.017, 0.023])


# ---------------------------------------------------------------------- session fixtures
@pytest.fixture(scope="session")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("fmu")


def solid_body_table(path, omega_T, V_ref_mps=150.0):
    """A table of the air turning as a solid body, v = Omega x r (nothing of a wake in it)."""
    x, y, z = np.linspace(-80.0, -10.0, 8), np.linspace(-30.0, 30.0, 7), np.linspace(-10.0, 15.0, 6)
    r = np.stack(np.meshgrid(x, y, z, indexing="ij"), axis=-1)
    vel = np.cross(omega_T, r) / V_ref_mps
    grad_row = np.cross(omega_T, np.eye(3)) / V_ref_mps  # row i = d(Omega x r)/dx_i
    grad = np.broadcast_to(grad_row, r.shape[:3] + (3, 3)).copy()
    save_table(
        WakeTable(
            x_m=x,
            y_m=y,
            z_m=z,
            vel=vel,
            grad=grad,
            segments_m=np.zeros((0, 2, 3)),
            gamma_m=np.zeros(0),
            source=str(path),
            meta={"V_ref_mps": V_ref_mps, "span_m": 44.55, "tanker": "solid-body rotation (test)"},
        ),
        path,
    )
    return path


@pytest.fixture(scope="session")
def solid_body_path(work):
    return solid_body_table(work / "solid_body.npz", OMEGA_T)


@pytest.fixture(scope="session")
def tables(horseshoe_path):
    """name -> table path of the validation tables: the shipped one (if present) and the stand-in."""
    found = {"horseshoe": horseshoe_path}
    if default_table_path().is_file():
        found["shipped"] = default_table_path()
    return found


@pytest.fixture(scope="session")
def fmus(work, tables, solid_body_path, pythonfmu_fmu, native_point_fmu):
    """name -> FMU built from that table, built on first use (the shipped table's: the session's shared builds)."""
    built = {}
    sources = dict(tables, solid_body=solid_body_path)

    class Builder(dict):
        def __missing__(self, name):
            table, _, kind = name.partition(":")  # "NAME:native": the native C FMU of that table
            if kind == "native":
                if shutil.which(os.environ.get("CC") or "cc") is None:
                    pytest.skip("no C compiler (CC or cc): the native FMU cannot be built")
                from aarwake.fmus.native import build_native_fmu

                if table == "shipped":
                    built[name] = native_point_fmu(2)
                else:
                    built[name] = build_native_fmu(sources[table], work / table / "AARWakeNative.fmu")
            elif name == "shipped":
                built[name] = pythonfmu_fmu
            else:
                built[name] = build_fmu(sources[name], work / name / "AARWake.fmu")
            return built[name]

    return Builder()


@pytest.fixture(scope="session")
def main_name(tables):
    """The table the behaviour tests use: the shipped one when it exists."""
    return "shipped" if "shipped" in tables else "horseshoe"


@pytest.fixture(scope="session")
def main_fmu(fmus, main_name):
    return fmus[main_name]


@pytest.fixture(scope="session")
def main_table(tables, main_name):
    return load_table(tables[main_name])


#: the validation runs on both FMUs of each table: the pythonfmu one and the native C one (each native
#: build compiles the C sources, several seconds: slow; the native FMU's own tests hold it to this one)
BOTH_FMUS = [
    pytest.param(f"{table}{kind}", id=f"{table}{kind}", marks=[pytest.mark.slow] if kind else [])
    for table in ("shipped", "horseshoe")
    for kind in ("", ":native")
]


@pytest.fixture(params=BOTH_FMUS)
def validation(request, tables, fmus):
    """(table, FMU path) for each validation table and FMU; the shipped one is skipped while it is absent."""
    if request.param.partition(":")[0] not in tables:
        pytest.skip("the shipped table wake_tables/vc10_m0544_cl0335.npz is not generated yet")
    return load_table(tables[request.param.partition(":")[0]]), fmus[request.param]


# ---------------------------------------------------------------------- helpers
class LoggedSlave:
    """An fmpy FMU2Slave with a logger that keeps (status, message) pairs; loggingOn is true."""

    def __init__(self, fmu_path, instance_name="wake", unzipped=None):
        self.md = read_model_description(str(fmu_path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.logs = []

        def logger(env, instance, status, category, message):
            self.logs.append((int(status), message.decode()))

        self._callbacks = fmi2CallbackFunctions()  # kept alive: the FMU calls back through it
        self._callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
        self.slave = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=unzipped or extract(str(fmu_path)),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )

    def instantiate(self):
        self.slave.instantiate(callbacks=self._callbacks, loggingOn=True)
        return self

    def start(self, inputs=None, **parameters):
        self.instantiate()
        self.slave.setupExperiment(startTime=0.0)
        for name, value in parameters.items():
            if isinstance(value, str):
                self.slave.setString([self.vr[name]], [value])
            else:
                self.slave.setReal([self.vr[name]], [float(value)])
        self.slave.enterInitializationMode()
        if inputs is not None:
            self.set_inputs(inputs)
        self.slave.exitInitializationMode()
        return self

    def set_inputs(self, values):
        self.slave.setReal([self.vr[n] for n in INPUT_NAMES], [float(v) for v in values])

    def outputs(self):
        reals = self.slave.getReal([self.vr[n] for n in single_point_module.POINT_OUTPUTS])
        return np.array(reals), bool(self.slave.getBoolean([self.vr["in_table"]])[0])

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()


def reference_outputs(table, positions_T_m, phi, theta, psi, V_mps):
    """The package's single_point as an (N, 11) array in the FMU's output order, and in_table."""
    sp = single_point(table, positions_T_m, phi, theta, psi, V_mps)
    rates = [getattr(sp.rates, f) for f in RATE_FIELDS]
    return np.column_stack([sp.velocity_R_mps, *rates, sp.velocity_T_mps]), sp.in_table


def result_array(result):
    return np.column_stack([result[n] for n in single_point_module.POINT_OUTPUTS])


def applied_inputs(signals, result):
    """The inputs each result row came from: row k + 1 from the input at the start of step k."""
    idx = np.maximum(np.arange(len(result)) - 1, 0)
    assert np.allclose(result["time"][1:] - STEP_S, signals["time"][:-1], atol=1e-9)
    return {n: signals[n][idx] for n in INPUT_NAMES}


def lattice_direct(table, positions_T_m, phi, theta, psi, V_mps):
    """The lattice model itself: kernel on the table's segments (times V), then L_RT."""
    v_T, G_T = induced_velocity_gradient(
        positions_T_m, table.segments_m, table.gamma_m * V_mps, float(table.meta["delta_m"])
    )
    L = dcm_receiver_from_tanker(phi, theta, psi)
    rates = equivalent_rates(gradient_to_receiver(L, G_T))
    return v_T, velocity_to_receiver(L, v_T), np.column_stack([getattr(rates, f) for f in RATE_FIELDS])


def clear_of_segments(table, positions_T_m, deltas=3.0):
    return min_distance_to_segments(positions_T_m, table.segments_m) >= deltas * float(table.meta["delta_m"])


def assert_table_accuracy(table, result, positions, phi, theta, psi):
    """The tables' accuracy thresholds through the FMU on the positions at least 3 delta from every segment."""
    V = table.V_ref_mps
    keep = clear_of_segments(table, positions)
    assert keep.sum() >= 0.5 * len(keep), "too few clear points for percentiles"
    v_T, v_R, rates = lattice_direct(table, positions[keep], phi[keep], theta[keep], psi[keep], V)
    out = result_array(result)[keep]
    dv = np.linalg.norm(out[:, :3] - v_R, axis=1) / V
    assert np.percentile(dv, 95) <= 0.001 and np.percentile(dv, 99) <= 0.005, np.percentile(dv, [95, 99])
    dv_T = np.linalg.norm(out[:, 8:11] - v_T, axis=1) / V
    assert np.percentile(dv_T, 95) <= 0.001 and np.percentile(dv_T, 99) <= 0.005
    # every equivalent rate against the lattice's own analytic gradient, as the rolling-rate
    # term dW/dy * 6.955 m / V the tables are held to (the others scaled the same way, with the same bound)
    for k, name in enumerate(RATE_NAMES):
        err = np.abs(out[:, 3 + k] - rates[:, k]) * ROLL_ARM_M / V
        assert np.percentile(err, 95) <= 0.0005, (name, np.percentile(err, [95, 99]))
        assert np.percentile(err, 99) <= 0.005, (name, np.percentile(err, [95, 99]))
    return keep


# ---------------------------------------------------------------------- the one-point path
def test_one_point_path_equals_the_array_path_to_round_off(horseshoe_path):
    table = load_table(horseshoe_path)
    rng = np.random.default_rng(3)
    lo, hi = np.array([b[0] for b in table.bounds_m]), np.array([b[1] for b in table.bounds_m])
    # inside, outside (clamped), on grid nodes, and repeats in one cell (the cached path)
    pts = np.concatenate(
        [
            lo + (hi - lo) * rng.random((300, 3)),
            lo - 5 + (hi - lo + 10) * rng.random((100, 3)),
            np.stack([table.x_m[[0, 3, -1]], table.y_m[[0, 7, -1]], table.z_m[[0, 2, -1]]], axis=1),
            np.repeat(lo[None] + 0.3, 5, axis=0) + 0.01 * np.arange(5)[:, None],
        ]
    )
    ang = rng.uniform(-1.2, 1.2, (len(pts), 3))
    V = 171.3
    ref, inside = reference_outputs(table, pts, ang[:, 0], ang[:, 1], ang[:, 2], V)
    got = [single_point_floats(table, *p.tolist(), *a.tolist(), V) for p, a in zip(pts, ang)]
    assert np.allclose(np.array([g[0] for g in got]), ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
    assert [g[1] for g in got] == inside.tolist()
    vel, grad, _ = table.interpolate(pts)
    point = np.array([table.interpolate_point(*p.tolist())[0] for p in pts])
    assert np.allclose(point, np.concatenate([vel, grad.reshape(-1, 9)], axis=1), rtol=1e-12, atol=1e-15)
    L = dcm_receiver_from_tanker(ang[:, 0], ang[:, 1], ang[:, 2])
    for k in range(20):
        v_R, G_R = frames.to_receiver_point(frames.dcm_rows(*ang[k].tolist()), point[k].tolist())
        assert np.allclose(v_R, velocity_to_receiver(L[k], point[k, :3]), rtol=1e-13, atol=1e-16)
        assert np.allclose(
            np.reshape(G_R, (3, 3)), gradient_to_receiver(L[k], point[k, 3:].reshape(3, 3)), rtol=1e-13, atol=1e-16
        )
    with pytest.raises(ValueError, match="finite"):
        table.interpolate_point(float("nan"), 0.0, 0.0)


def test_horseshoe_stand_in_gives_downwash_between_its_trailing_vortices(horseshoe_path):
    table = load_table(horseshoe_path)
    vel, _, inside = table.interpolate(np.array([[-44.55, 0.0, 0.0], [-44.55, 25.0, 0.0]]))
    assert inside.all()
    assert vel[0, 2] > 0.01 and vel[1, 2] < 0.0  # downwash inboard, upwash outboard of the tip vortex


# ---------------------------------------------------------------------- build and model description
def test_model_description_is_complete_and_valid(main_fmu, main_table):
    assert validate_fmu(str(main_fmu)) == []
    with zipfile.ZipFile(main_fmu) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
    units = {u.get("name") for u in root.find("UnitDefinitions")}
    assert units == {"m", "rad", "m/s", "rad/s"}
    assert root.find("DefaultExperiment") is not None
    cosim = root.find("CoSimulation")
    assert cosim.get("modelIdentifier") == "AARWake"
    assert cosim.get("canHandleVariableCommunicationStepSize") == "true"
    assert cosim.get("canBeInstantiatedOnlyOncePerProcess") == "false"
    variables = list(root.find("ModelVariables"))
    seen = {}
    for var in variables:
        assert var.get("description"), var.get("name")
        kind = var[0]
        seen[var.get("name")] = (var.get("causality"), kind.get("unit") if kind.tag == "Real" else kind.tag)
        if kind.tag == "Real":
            assert kind.get("unit") in units
        if var.get("causality") in ("input", "parameter"):
            assert kind.get("start") is not None
    # the contract's variables keep their names, units and value references; more may follow them
    assert {name: seen[name] for name in CONTRACT} == CONTRACT
    assert list(seen)[: len(CONTRACT)] == [
        "x",
        "y",
        "z",
        "phi",
        "theta",
        "psi",
        "u_w",
        "v_w",
        "w_w",
        "p_w",
        "p2_w",
        "q_w",
        "r_w",
        "r2_w",
        "u_wT",
        "v_wT",
        "w_wT",
        "in_table",
        "V_tanker",
        "table",
    ]
    outputs = [i for i, v in enumerate(variables, 1) if v.get("causality") == "output"]
    structure = root.find("ModelStructure")
    assert [int(u.get("index")) for u in structure.find("Outputs")] == outputs
    # FMI 2.0: the initial unknowns are the outputs and the calculated parameters (V_tanker_used)
    initial = [i for i, v in enumerate(variables, 1) if v.get("causality") in ("output", "calculatedParameter")]
    assert [int(u.get("index")) for u in structure.find("InitialUnknowns")] == initial
    md = read_model_description(str(main_fmu))
    starts = {v.name: v.start for v in md.modelVariables}
    assert float(starts["V_tanker"]) == 0.0  # V_tanker's start: 0, the V_ref of the table in use
    assert float(starts["x"]) == -main_table.span_m  # inputs start one span behind the apex
    assert starts["table"] == ""


def test_fmu_embeds_verbatim_copies_of_the_numpy_modules_and_the_table(main_fmu, tables, main_name):
    with zipfile.ZipFile(main_fmu) as zf:
        names = set(zf.namelist())
        for module in (table_module, frames, single_point_module):
            embedded = zf.read(f"resources/aarwake_fmu_runtime/{Path(module.__file__).name}")
            assert embedded == Path(module.__file__).read_bytes()
            imported = {
                alias.name.split(".")[0]
                for node in ast.walk(ast.parse(embedded))
                if isinstance(node, (ast.Import, ast.ImportFrom))
                for alias in node.names
            }
            imported |= {
                node.module.split(".")[0]
                for node in ast.walk(ast.parse(embedded))
                if isinstance(node, ast.ImportFrom) and node.module
            }
            assert "numba" not in imported and "aarwake" not in imported
        assert zf.read("resources/wake_table.npz") == Path(tables[main_name]).read_bytes()
        assert zf.read("resources/slavemodule.txt").decode().strip() == "aarwake_wake_slave"
    assert "binaries/linux64/AARWake.so" in names


@pytest.mark.slow
def test_a_build_after_an_fmu_imported_pythonfmu_fails_instead_of_writing_no_binaries(
    main_fmu, tables, main_name, tmp_path
):
    """A process that ran a Python FMU before importing pythonfmu holds the FMU's copy, without binaries:
    pythonfmu's builder would write an FMU no host can load; the build says why instead."""
    script = (
        "import sys\n"
        "from fmpy import simulate_fmu\n"
        "from aarwake.errors import FmuBuildError\n"
        "from aarwake.fmus.build import build_fmu\n"
        f"simulate_fmu({str(main_fmu)!r}, stop_time=0.02)\n"
        "try:\n"
        f"    build_fmu({str(tables[main_name])!r}, {str(tmp_path / 'AARWake.fmu')!r})\n"
        "except FmuBuildError as exc:\n"
        "    print(exc)\n"
    )
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert "which holds no FMU binaries" in run.stdout, run.stdout + run.stderr
    assert not (tmp_path / "AARWake.fmu").exists()


@pytest.mark.slow
def test_build_fmu_command_line(work, horseshoe_path):
    script = REPO / "build_fmu.py"
    helped = subprocess.run([sys.executable, str(script), "--help"], capture_output=True, text=True, check=True)
    assert "--table" in helped.stdout and "-o" in helped.stdout
    out = work / "cli" / "Other.fmu"
    done = subprocess.run(
        [sys.executable, str(script), "--table", str(horseshoe_path), "-o", str(out)],
        capture_output=True,
        text=True,
        cwd=work,
    )
    assert done.returncode == 0, done.stderr
    assert out.is_file() and validate_fmu(str(out)) == []
    bad = work / "cli" / "missing.npz"
    failed = subprocess.run(
        [sys.executable, str(script), "--table", str(bad), "-o", str(work / "cli" / "Bad.fmu")],
        capture_output=True,
        text=True,
        cwd=work,
    )
    assert failed.returncode == 2
    assert str(bad) in failed.stderr and "no such file" in failed.stderr
    assert not (work / "cli" / "Bad.fmu").exists()
    assert not list((work / "cli").glob("*.part"))


# ---------------------------------------------------------------------- validation by co-simulation
def test_lateral_traverse_one_span_behind_matches_the_lattice_model(validation):
    table, fmu_path = validation
    b = table.span_m
    (y_lo, y_hi) = table.bounds_m[1]
    t = np.arange(801) * STEP_S
    # 4 m below the apex: under the wake sheet, as the note's receivers fly
    signals = input_signals(t, x_m=-b, y_m=np.linspace(0.95 * y_lo, 0.95 * y_hi, t.size), z_m=4.0)
    result = simulate(fmu_path, signals, STEP_S)
    applied = applied_inputs(signals, result)
    pos = np.column_stack([applied["x"], applied["y"], applied["z"]])
    zeros = np.zeros(len(pos))
    ref, inside = reference_outputs(table, pos, zeros, zeros, zeros, table.V_ref_mps)
    assert inside.all() and result["in_table"].all()
    assert np.allclose(result_array(result), ref, rtol=1e-10, atol=1e-10 * np.abs(ref).max())
    keep = assert_table_accuracy(table, result, pos, zeros, zeros, zeros)
    # the traverse sees the wake: downwash inboard, and the rolling term changes sign across it
    assert result["w_w"][np.argmin(np.abs(pos[:, 1]))] > 0.0
    p1 = result["p_w"][keep]
    assert p1.max() > 0.0 > p1.min()


@pytest.fixture(scope="module", params=BOTH_FMUS)
def random_run(request, tables, fmus):
    """A trajectory of random positions (inside the grid) and attitudes, simulated once per table and FMU."""
    if request.param.partition(":")[0] not in tables:
        pytest.skip("the shipped table is not generated yet")
    table = load_table(tables[request.param.partition(":")[0]])
    rng = np.random.default_rng(11)
    lo, hi = np.array([b[0] for b in table.bounds_m]), np.array([b[1] for b in table.bounds_m])
    n = 1500
    pos = lo + 0.02 * (hi - lo) + 0.96 * (hi - lo) * rng.random((n, 3))
    ang = rng.uniform([-0.6, -0.3, -0.5], [0.6, 0.3, 0.5], (n, 3))
    signals = input_signals(np.arange(n) * STEP_S, pos[:, 0], pos[:, 1], pos[:, 2], ang[:, 0], ang[:, 1], ang[:, 2])
    result = simulate(fmus[request.param], signals, STEP_S)
    applied = applied_inputs(signals, result)
    return table, result, applied


def test_random_positions_and_attitudes_match_the_lattice_model(random_run):
    table, result, a = random_run
    pos = np.column_stack([a["x"], a["y"], a["z"]])
    ref, inside = reference_outputs(table, pos, a["phi"], a["theta"], a["psi"], table.V_ref_mps)
    assert inside.all() and result["in_table"].all()
    assert np.allclose(result_array(result), ref, rtol=1e-10, atol=1e-10 * np.abs(ref).max())
    assert_table_accuracy(table, result, pos, a["phi"], a["theta"], a["psi"])


def test_each_rate_equals_finite_differences_of_the_lattice_velocity_along_receiver_axes(random_run):
    table, result, a = random_run
    V = table.V_ref_mps
    h = 0.02  # m
    pos = np.column_stack([a["x"], a["y"], a["z"]])
    keep = clear_of_segments(table, pos, deltas=3.0 + h / float(table.meta["delta_m"]))
    pos, L = pos[keep], dcm_receiver_from_tanker(a["phi"][keep], a["theta"][keep], a["psi"][keep])
    delta, gam = float(table.meta["delta_m"]), table.gamma_m * V

    def v_R(points_T):  # lattice velocity in receiver axes
        return np.einsum("nij,nj->ni", L, induced_velocity(points_T, table.segments_m, gam, delta))

    # d v_R_j / d x_R_i: step along receiver axis i, which is row i of L_RT in tanker axes
    dv = np.stack([(v_R(pos + h * L[:, i]) - v_R(pos - h * L[:, i])) / (2 * h) for i in range(3)], axis=1)
    fd = {"p_w": dv[:, 1, 2], "p2_w": -dv[:, 2, 1], "q_w": -dv[:, 0, 2], "r_w": -dv[:, 1, 0], "r2_w": dv[:, 0, 1]}
    for name in RATE_NAMES:
        err = np.abs(result[name][keep] - fd[name]) * ROLL_ARM_M / V
        assert np.percentile(err, 95) <= 0.0005, (name, np.percentile(err, 95))
        assert np.percentile(err, 99) <= 0.005, (name, np.percentile(err, 99))
    # and the rates are not trivially small: the comparison means something
    assert np.abs(fd["p_w"]).max() * ROLL_ARM_M / V > 0.01


def test_attitude_change_alone_rotates_the_tanker_axes_velocity(main_fmu, main_table):
    n = 400
    t = np.arange(n) * STEP_S
    phi, theta, psi = 0.8 * np.sin(3 * t), 0.3 * np.sin(5 * t + 1), -0.6 * np.sin(2 * t + 2)
    signals = input_signals(t, -main_table.span_m, 6.0, 2.5, phi, theta, psi)
    result = simulate(main_fmu, signals, STEP_S)
    a = applied_inputs(signals, result)
    v_T = np.column_stack([result["u_wT"], result["v_wT"], result["w_wT"]])
    assert np.ptp(v_T, axis=0).max() <= 1e-12 * np.abs(v_T).max()  # the position never moved
    L = dcm_receiver_from_tanker(a["phi"], a["theta"], a["psi"])
    v_R = np.column_stack([result["u_w"], result["v_w"], result["w_w"]])
    assert np.allclose(v_R, np.einsum("nij,nj->ni", L, v_T), rtol=1e-12, atol=1e-12 * np.abs(v_T).max())
    assert np.linalg.norm(v_R, axis=1) == pytest.approx(np.linalg.norm(v_T, axis=1), rel=1e-12)


def test_solid_body_rotation_table_gives_every_rate_equal_to_the_rotation(main_fmu, solid_body_path):
    t = np.arange(300) * STEP_S
    still = input_signals(t, np.linspace(-70, -20, t.size), np.linspace(-20, 25, t.size), np.linspace(-5, 10, t.size))
    # the table parameter loads the solid-body file; V_tanker unset = that table's V_ref
    result = simulate(main_fmu, still, STEP_S, start_values={"table": str(solid_body_path)})
    wx, wy, wz = OMEGA_T
    for name, expected in zip(RATE_NAMES, (wx, wx, wy, wz, wz)):
        assert result[name] == pytest.approx(np.full(len(result), expected), rel=1e-12, abs=1e-15)
    a = applied_inputs(still, result)
    r = np.column_stack([a["x"], a["y"], a["z"]])
    v = np.column_stack([result["u_wT"], result["v_wT"], result["w_wT"]])
    assert np.allclose(v, np.cross(OMEGA_T, r), rtol=1e-12, atol=1e-12)
    # with an attitude, the rates are Omega's components in receiver axes, L_RT Omega
    turning = input_signals(t, -40.0, 3.0, 2.0, 0.7 * np.sin(4 * t), 0.25 * np.cos(3 * t), -0.5 + t)
    result = simulate(main_fmu, turning, STEP_S, start_values={"table": str(solid_body_path)})
    a = applied_inputs(turning, result)
    omega_R = np.einsum("nij,j->ni", dcm_receiver_from_tanker(a["phi"], a["theta"], a["psi"]), OMEGA_T)
    for name, k in zip(RATE_NAMES, (0, 0, 1, 2, 2)):
        assert np.allclose(result[name], omega_R[:, k], rtol=1e-12, atol=1e-15)


def test_V_tanker_scales_every_velocity_and_rate(main_fmu, main_table):
    t = np.arange(50) * STEP_S
    signals = input_signals(t, -main_table.span_m, np.linspace(-10, 10, t.size), 2.0, 0.1, 0.05, -0.02)
    base = result_array(simulate(main_fmu, signals, STEP_S))
    faster = result_array(simulate(main_fmu, signals, STEP_S, start_values={"V_tanker": 1.25 * main_table.V_ref_mps}))
    assert np.allclose(faster, 1.25 * base, rtol=1e-12, atol=1e-13)


# ---------------------------------------------------------------------- behaviour
def test_outputs_follow_inputs_after_initialization_and_every_step_of_any_size(main_fmu, main_table):
    s = LoggedSlave(main_fmu).start(inputs=[-50.0, 4.0, 1.5, 0.2, 0.05, -0.1])
    V = main_table.V_ref_mps
    got, inside = s.outputs()
    ref, ref_in = reference_outputs(main_table, np.array([[-50.0, 4.0, 1.5]]), 0.2, 0.05, -0.1, V)
    assert np.allclose(got, ref[0], rtol=1e-12, atol=1e-14) and inside == ref_in[0]
    t = 0.0
    rng = np.random.default_rng(5)
    for h in (0.01, 0.05, 0.003, 0.2, 1e-4):
        u = [-60 + 30 * rng.random(), -20 + 40 * rng.random(), -5 + 10 * rng.random(), *rng.uniform(-0.5, 0.5, 3)]
        s.set_inputs(u)
        s.slave.doStep(t, h)
        t += h
        got, inside = s.outputs()
        ref, ref_in = reference_outputs(main_table, np.array([u[:3]]), *u[3:], V)
        assert np.allclose(got, ref[0], rtol=1e-12, atol=1e-14) and inside == ref_in[0]
    assert s.slave.getReal([s.vr["V_tanker"], s.vr["V_tanker_used"]]) == [0.0, V]  # set, and in use
    s.close()


def test_several_instances_and_a_second_fmu_in_one_process(main_fmu, main_table, fmus):
    first = LoggedSlave(main_fmu, "first").start(inputs=[-45.0, -8.0, 2.0, 0, 0, 0])
    second = LoggedSlave(main_fmu, "second").start(inputs=[-45.0, 8.0, 2.0, 0, 0, 0])
    # another AARWake FMU, built from another table, with the same slave module name
    other = LoggedSlave(fmus["solid_body"], "other").start(inputs=[-45.0, 8.0, 2.0, 0, 0, 0])
    for k in range(5):
        y = 2.0 * k
        first.set_inputs([-45.0, -y, 2.0, 0, 0, 0])
        second.set_inputs([-45.0, y, 2.0, 0, 0, 0])
        other.set_inputs([-45.0, y, 2.0, 0, 0, 0])
        for s in (first, second, other):
            s.slave.doStep(k * STEP_S, STEP_S)
        a, b, c = first.outputs()[0], second.outputs()[0], other.outputs()[0]
        # mirror symmetry of the tanker wake: W equal, V opposite at +-y
        assert a[2] == pytest.approx(b[2], rel=1e-6) and a[1] == pytest.approx(-b[1], rel=1e-6, abs=1e-9)
        assert np.allclose(
            b,
            reference_outputs(main_table, np.array([[-45.0, y, 2.0]]), 0, 0, 0, main_table.V_ref_mps)[0][0],
            rtol=1e-12,
            atol=1e-14,
        )
        assert c[3] == pytest.approx(OMEGA_T[0], rel=1e-12)  # the solid-body FMU's own table
    for s in (first, second, other):
        s.close()


#: run in a child process: after fmi2Fatal the FMI standard (and pythonfmu 0.7.0's binary, which
#: then releases Python objects twice) leave the process unfit for more FMU calls
FATAL_CASE = """
import json, sys
import fmpy
from fmpy import extract, read_model_description
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
fmu, case = sys.argv[1], json.loads(sys.argv[2])
md = read_model_description(fmu)
vr = {v.name: v.valueReference for v in md.modelVariables}
logs = []
callbacks = fmi2CallbackFunctions()
callbacks.logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: logs.append((status, msg.decode())))
callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu), modelIdentifier="AARWake", instanceName="bad")
slave.instantiate(callbacks=callbacks, loggingOn=True)
slave.setupExperiment(startTime=0.0)
for name, value in case.items():
    if isinstance(value, str):
        slave.setString([vr[name]], [value])
    else:
        slave.setReal([vr[name]], [float(value)])
slave.enterInitializationMode()
try:
    slave.exitInitializationMode()
    failed = False
except Exception:
    failed = True
print(json.dumps({"failed": failed, "logs": logs}))
"""


def run_fatal_case(fmu_path, case):
    """Outcome of one failing initialization in a child process; the host must not crash."""
    done = subprocess.run(
        [sys.executable, "-c", FATAL_CASE, str(fmu_path), json.dumps(case)], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    # pythonfmu 0.7.0 lost the message this way on Python 3.13 (docs/developer.md, "pythonfmu 0.7.0's limits")
    assert "exception set" not in done.stderr, done.stderr
    outcome = json.loads(done.stdout.strip().splitlines()[-1])
    assert not any("unknown error" in m for _, m in outcome["logs"]), outcome["logs"]
    return outcome


EXITING_HOST = """
import runpy, sys
import fmpy
result = fmpy.simulate_fmu(sys.argv[1], stop_time=0.02, step_size=0.01, output=["w_w"])
print("STEPS", len(result))
fatal_case = sys.argv[2]
sys.argv[2:] = ['{"V_tanker": -5.0}']  # then an instance that fails, left alive as FMI requires
runpy.run_path(fatal_case, run_name="__main__")
"""


@pytest.mark.sanitizer
def test_a_python_host_exits_without_touching_freed_memory(main_fmu, work):
    """pythonfmu 0.7.0's binary resets a freed shared_ptr at exit unless the slave's guard ran
    (fmu_src/aarwake_wake_slave.py, guard_python_host_exit); valgrind sees every such access."""
    import shutil

    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.skip("needs valgrind")
    fatal = work / "fatal_case.py"
    fatal.write_text(FATAL_CASE)
    done = subprocess.run(
        [valgrind, "--error-exitcode=0", sys.executable, "-c", EXITING_HOST, str(main_fmu), str(fatal)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert "STEPS 3" in done.stdout and '"failed": true' in done.stdout, done.stdout
    assert "finalizePythonInterpreter" not in done.stderr, done.stderr[-3000:]


REPEATED_HOST = """
import sys
import fmpy
for k in range(4):  # each call extracts the FMU afresh and unloads its binary at the end
    fmpy.simulate_fmu(sys.argv[1], stop_time=0.02, step_size=0.01, output=["w_w"])
copies = {line.split()[5] for line in open("/proc/self/maps") if "/AARWake.so" in line}  # "(deleted)" may follow
print("COPIES", len(copies))
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/maps")
def test_the_exit_guard_keeps_no_unloaded_copy_of_the_binary_in_memory(main_fmu):
    """At most the first copy, which the loader never unloads, stays mapped after four runs."""
    done = subprocess.run(
        [sys.executable, "-c", REPEATED_HOST, str(main_fmu)], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    copies = int(done.stdout.split("COPIES")[1])
    assert copies <= 1, done.stdout  # 1 here: the first copy, which the loader never unloads


def test_missing_or_corrupt_table_parameter_fails_initialization_naming_the_file(main_fmu, work):
    corrupt = work / "corrupt.npz"
    corrupt.write_bytes(b"this is not an npz archive")
    incomplete = work / "incomplete.npz"
    np.savez(incomplete, x=np.arange(3.0))
    for path, problem in (
        (work / "nowhere.npz", "no such file"),
        (corrupt, "not a readable .npz"),
        (incomplete, "missing key"),
    ):
        outcome = run_fatal_case(main_fmu, {"table": str(path)})
        assert outcome["failed"]
        errors = [m for status, m in outcome["logs"] if status >= 3]
        assert any(str(path) in m and problem in m for m in errors), outcome["logs"]


@pytest.mark.parametrize(
    "case, problem",
    [
        ({"V_tanker": -5.0}, "V_tanker must be 0 (the start: the table's value) or a positive finite number"),
        ({"y": float("nan")}, "non-finite input y"),
    ],
)
def test_bad_parameter_or_initial_input_fails_initialization_with_the_reason(main_fmu, case, problem):
    outcome = run_fatal_case(main_fmu, case)
    assert outcome["failed"]
    assert any(status >= 3 and problem in m for status, m in outcome["logs"]), outcome["logs"]


def test_corrupt_embedded_table_fails_instantiation_naming_the_file(main_fmu):
    unzipped = Path(extract(str(main_fmu)))
    embedded = unzipped / "resources" / "wake_table.npz"
    embedded.write_bytes(b"\0" * 64)
    s = LoggedSlave(main_fmu, unzipped=str(unzipped))
    with pytest.raises(Exception, match="instantiate"):
        s.instantiate()
    assert any(str(embedded) in m and "not a readable .npz" in m for _, m in s.logs), s.logs


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_input_discards_the_step_with_a_logged_reason_and_finite_outputs(main_fmu, bad):
    s = LoggedSlave(main_fmu).start(inputs=[-45.0, 3.0, 2.0, 0.1, 0.0, 0.0])
    before, _ = s.outputs()
    s.set_inputs([-45.0, 3.0, 2.0, bad, 0.0, 0.0])
    with pytest.raises(FMICallException, match="discard"):
        s.slave.doStep(0.0, STEP_S)
    after, _ = s.outputs()
    assert np.all(np.isfinite(after)) and np.array_equal(after, before)
    assert any(status == 2 and "non-finite input phi" in m for status, m in s.logs), s.logs
    s.set_inputs([-45.0, 3.0, 2.0, 0.2, 0.0, 0.0])  # it cannot go on (fmi2Terminated): a later step is refused
    with pytest.raises(FMICallException, match="discard"):
        s.slave.doStep(0.0, STEP_S)
    assert np.array_equal(s.outputs()[0], before)
    s.close()


@pytest.mark.parametrize("step_s", [0.0, -STEP_S, float("nan")])
def test_a_step_size_that_is_not_positive_is_discarded_with_a_logged_reason(main_fmu, step_s):
    s = LoggedSlave(main_fmu).start(inputs=[-45.0, 3.0, 2.0, 0.1, 0.0, 0.0])
    before, _ = s.outputs()
    s.set_inputs([-45.0, 5.0, 2.0, 0.1, 0.0, 0.0])
    with pytest.raises(FMICallException, match="discard"):
        s.slave.doStep(0.0, step_s)
    assert np.array_equal(s.outputs()[0], before)
    assert any(
        status == 2 and "step size must be a finite number > 0" in m and repr(step_s) in m for status, m in s.logs
    ), s.logs
    with pytest.raises(FMICallException, match="discard"):  # terminated: a proper step is refused too
        s.slave.doStep(0.0, STEP_S)
    assert np.array_equal(s.outputs()[0], before)
    s.close()


def test_outside_the_grid_outputs_follow_the_clamp_rule_with_one_warning_per_excursion(main_fmu, main_table):
    (x_lo, x_hi), (y_lo, y_hi), (z_lo, z_hi) = main_table.bounds_m
    s = LoggedSlave(main_fmu).start(inputs=[0.5 * (x_lo + x_hi), 0.0, 1.0, 0, 0, 0])
    path = (
        [(0.5 * (x_lo + x_hi), y, 1.0) for y in np.linspace(0, 1.5 * y_hi, 30)]  # out to starboard
        + [(0.5 * (x_lo + x_hi), y, 1.0) for y in np.linspace(1.5 * y_hi, 0, 30)]  # back in
        + [(x, 0.0, z) for x, z in zip(np.linspace(x_lo, x_lo - 50, 20), np.linspace(1, z_hi + 20, 20))]
    )
    for k, p in enumerate(path):
        s.set_inputs([*p, 0.1, 0.0, 0.0])
        s.slave.doStep(k * STEP_S, STEP_S)
        got, inside = s.outputs()
        assert np.all(np.isfinite(got))
        assert inside == bool(main_table.contains(np.array(p)))
        clamped = np.clip(p, [x_lo, y_lo, z_lo], [x_hi, y_hi, z_hi])
        ref, _ = reference_outputs(main_table, clamped[None], 0.1, 0.0, 0.0, main_table.V_ref_mps)
        assert np.allclose(got, ref[0], rtol=1e-12, atol=1e-14)
    warnings = [m for status, m in s.logs if status == 1 and "not trusted" not in m]  # (the trusted flag warns too)
    assert len(warnings) == 2 and all("outside the table's grid" in m for m in warnings), s.logs
    s.close()


def direct_slave(fmu_path):
    """(slave module, resources folder, AARWake instance 'direct') of an unzipped FMU, in-process, no binary."""
    resources = Path(extract(str(fmu_path))) / "resources"
    spec = importlib.util.spec_from_file_location("_aarwake_slave_under_test", resources / "aarwake_wake_slave.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module, resources, module.AARWake(instance_name="direct", resources=str(resources))


def test_no_python_exception_escapes_from_a_step(main_fmu):
    """In-process, on the slave class itself: a failure inside the model becomes Discard + a log."""
    _, _, slave = direct_slave(main_fmu)
    slave.exit_initialization_mode()
    good = slave.get_real(slave._output_vrs)
    slave._table = object()  # anything that makes the model raise
    assert slave.do_step(0.0, STEP_S) is False
    assert slave.get_real(slave._output_vrs) == good
    message = slave.log_queue[-1]
    assert message.status == 2 and "AttributeError" in message.msg


def test_a_failing_initialization_raises_with_the_log_queue_empty(main_fmu):
    """What the binary forwards with the exception set must be nothing: queued messages move into its text."""
    module, resources, slave = direct_slave(main_fmu)
    slave.table = str(resources / "no_table_here.npz")
    slave.log("an earlier message of this call", module.Fmi2Status.warning)
    with pytest.raises(module.AARWakeInitializationError) as caught:
        slave.exit_initialization_mode()
    assert slave.log_queue == []
    text = str(caught.value)
    assert text.startswith("AARWake 'direct': initialization failed: cannot use the wake table: wake table ")
    assert str(resources / "no_table_here.npz") in text and "no such file" in text
    assert text.endswith("(logged before it in this call: an earlier message of this call)")
    assert repr(caught.value) == text  # the binary logs the repr: the path must appear as written


# ---------------------------------------------------------------------- a second importer
def test_libcosim_runs_the_fmu_with_outputs_equal_to_fmpys(main_fmu, main_table):
    cosim = pytest.importorskip("libcosimpy.CosimExecution")
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    n = 200
    t = np.arange(n) * STEP_S
    b = main_table.span_m
    signals = input_signals(
        t, -b + 3 * np.sin(t), np.linspace(-25, 25, n), 2.0 + np.cos(3 * t), 0.3 * np.sin(2 * t), 0.05, -0.1 * t
    )
    via_fmpy = result_array(simulate(main_fmu, signals, STEP_S))

    vr = {v.name: v.valueReference for v in read_model_description(str(main_fmu)).modelVariables}
    execution = cosim.CosimExecution.from_step_size(step_size=int(round(STEP_S * 1e9)))
    index = execution.add_local_slave(local_slave=CosimLocalSlave(fmu_path=str(main_fmu), instance_name="wake"))
    manipulator = CosimManipulator.create_override()
    observer = CosimObserver.create_last_value()
    assert execution.add_manipulator(manipulator=manipulator) and execution.add_observer(observer=observer)
    vr_in = [vr[name] for name in INPUT_NAMES]
    vr_out = [vr[name] for name in single_point_module.POINT_OUTPUTS]
    for name in INPUT_NAMES:
        assert execution.real_initial_value(index, vr[name], float(signals[name][0]))
    via_libcosim = []
    for k in range(n - 1):
        # libcosim applies the override before step k, as fmpy applies the input at t_k
        assert manipulator.slave_real_values(index, vr_in, [float(signals[name][k]) for name in INPUT_NAMES])
        assert execution.step()
        via_libcosim.append(observer.last_real_values(index, vr_out))
    assert np.allclose(np.array(via_libcosim), via_fmpy[1:], rtol=1e-13, atol=1e-13)


# ---------------------------------------------------------------------- example and docs
def test_example_fmpy_traverse_prints_the_traverse(main_fmu):
    done = subprocess.run(
        [sys.executable, str(REPO / "examples" / "fmpy_traverse.py"), "--fmu", str(main_fmu), "--rows", "5"],
        capture_output=True,
        text=True,
        check=True,
    )
    lines = done.stdout.strip().splitlines()
    assert lines[0].startswith("lateral traverse at x = -")
    rows = [line.split() for line in lines[3:]]
    assert len(rows) == 5 and all(r[-1] == "True" for r in rows)
    y = [float(r[0]) for r in rows]
    assert y == sorted(y) and y[0] < 0 < y[-1]
    w = [float(r[3]) for r in rows]
    assert w[2] > 0  # downwash behind the middle of the tanker


@pytest.fixture(scope="session")
def c_host(work):
    """(command prefix, environment) of the C host of docs/developer.md, compiled; skips without cc or libpython.so."""
    import shutil
    import sysconfig

    compiler = shutil.which("cc") or shutil.which("gcc")
    libpython = Path(sysconfig.get_config_var("LIBDIR") or "") / (sysconfig.get_config_var("LDLIBRARY") or "")
    if compiler is None or not libpython.name.endswith(".so") or not libpython.is_file():
        pytest.skip("needs a C compiler and a shared libpython")
    text = (REPO / "docs" / "developer.md").read_text()
    source = re.search(r"<!-- c-host -->\n```c\n(.*?)```", text, flags=re.S).group(1)
    (work / "host.c").write_text(source)
    headers = Path(fmpy.__file__).parent / "c-code"
    subprocess.run(
        [compiler, "-O1", "-I", str(headers), str(work / "host.c"), "-o", str(work / "host"), "-ldl"],
        check=True,
        capture_output=True,
    )
    # the embedded interpreter finds its standard library and numpy through these
    env = {"PYTHONHOME": sys.base_prefix, "PYTHONPATH": ":".join(p for p in sys.path if p), "PATH": "/usr/bin:/bin"}
    return [str(work / "host"), str(libpython)], env


def test_the_c_hosts_value_references_are_the_fmus(main_fmu):
    vr = {v.name: v.valueReference for v in read_model_description(str(main_fmu)).modelVariables}
    assert [vr[n] for n in INPUT_NAMES] == list(range(6))
    assert [vr[n] for n in ("u_w", "v_w", "w_w")] == [6, 7, 8]
    assert (vr["in_table"], vr["table"]) == (17, 19)


def test_a_non_python_host_runs_the_fmu_with_libpython_preloaded(main_fmu, main_table, c_host):
    """The C host of docs/developer.md, compiled and run: no Python in the process until it loads libpython."""
    command, env = c_host
    done = subprocess.run(command + [extract(str(main_fmu))], capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    rows = [line.split() for line in done.stdout.splitlines() if line.startswith("y ")]
    assert len(rows) == 3
    for row in rows:
        y, values = float(row[1]), [float(row[k]) for k in (3, 5, 7)]
        ref, inside = reference_outputs(main_table, np.array([[-44.55, y, 4.0]]), 0.0, 0.0, 0.0, main_table.V_ref_mps)
        assert np.allclose(values, ref[0, :3], rtol=1e-15, atol=1e-15) and row[9] == str(int(inside[0]))


def test_a_non_python_host_gets_the_reason_of_a_failed_initialization(main_fmu, work, c_host):
    """A C logger, which runs no Python, gets the one fmi2Fatal message naming the file, and the host exits cleanly."""
    command, env = c_host
    missing = work / "no such dir" / "t.npz"
    done = subprocess.run(
        command + [extract(str(main_fmu)), str(missing)], capture_output=True, text=True, env=env, timeout=120
    )
    assert done.returncode == 1, done.stdout + done.stderr
    lines = done.stdout.splitlines()
    assert lines[-1] == "initialization failed with status 4"
    logged = done.stdout[: done.stdout.rindex("initialization failed with status")]
    messages = [m for m in re.split(r"^log ", logged, flags=re.M) if m]
    assert len(messages) == 1 and messages[0].startswith("4 "), lines
    assert str(missing) in messages[0] and "no such file" in messages[0] and "unknown error" not in messages[0]


CLEAN_HOST = """
import sys
sys.path.insert(0, sys.argv[2])  # a broken 'aarwake' package first on the path, as a clashing install
import fmpy
import numpy as np
signals = np.zeros(11, dtype=[(n, float) for n in ("time", "x", "y", "z", "phi", "theta", "psi")])
signals["time"] = np.arange(11) * 0.01
signals["x"], signals["y"], signals["z"] = -44.55, np.linspace(-5, 5, 11), 4.0
result = fmpy.simulate_fmu(sys.argv[1], stop_time=0.1, step_size=0.01, input=signals, output=["w_w"])
assert np.all(np.isfinite(result["w_w"])) and result["w_w"].max() > 0
loaded = sorted(m for m in sys.modules if m.split(".")[0] in ("numba", "aarwake", "scipy"))
print("LOADED", loaded)
"""


def test_the_fmu_needs_no_aarwake_and_no_numba_in_the_host(main_fmu, work):
    fake = work / "clashing_install"
    (fake / "aarwake").mkdir(parents=True, exist_ok=True)
    (fake / "aarwake" / "__init__.py").write_text("raise ImportError('not the FMU runtime')\n")
    done = subprocess.run(
        [sys.executable, "-c", CLEAN_HOST, str(main_fmu), str(fake)], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert "LOADED []" in done.stdout
