"""The native receiver-loads FMU (AARWakeLoadsNative) itself, through FMI: fmpy and a plain C host.

Its model description is the declaration's (aarwake/runtime/variables.py, the pythonfmu AARWakeLoads
FMU's); it validates and simulates; its outputs after initialization and every step are
aarwake/runtime/loads.py's within the parity rule (tests/test_native_loads.py holds the C model to
it at 10,000 states per receiver); a NaN input is discarded as in the single-point native FMU;
broken lattice resources and tables are refused naming the file; the FMI 3.0 build gives the FMI
2.0 build's outputs; a plain C host (tests/c/aw_loads_fmi_host.c) runs it, under valgrind too.
"""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest

pytest.importorskip("fmpy")

from aarwake.fmus import awt, native_loads  # noqa: E402
from aarwake.runtime import variables as declared  # noqa: E402
from aarwake.runtime.loads import LOADS_OUTPUTS  # noqa: E402
from aarwake.runtime.table import load_table  # noqa: E402
from aarwake.shipped import default_table_path  # noqa: E402
from parity import assert_outputs_agree  # noqa: E402
from test_native_fmu import Slave as PointSlave  # noqa: E402
from test_native_loads import (  # noqa: E402  (the helpers of the model's tests)
    LOADS_VARIABLES,
    RECEIVERS,
    ROOT,
    VARIABLES,
    damaged,
    runtime_rows,
    states,
)

pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler 'cc' on PATH")


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("native_loads_fmu")


@pytest.fixture(scope="module")
def shipped():
    return load_table(default_table_path())


@pytest.fixture(scope="module")
def lattices(receiver_lattices):
    return receiver_lattices  # write_lattices of the shipped table, once per session


INPUTS = ("x", "y", "z", "phi", "theta", "psi", "p", "q", "r")


@pytest.fixture(scope="module")
def tornado_fmu(native_loads_fmu):
    return native_loads_fmu("tornado", 2)


@pytest.fixture(scope="module")
def unzipped(tornado_fmu, work):
    folder = work / "unzipped"
    with zipfile.ZipFile(tornado_fmu) as zf:
        zf.extractall(folder)
    return folder


class Slave(PointSlave):
    """The single-point native FMU's test slave (its logger keeps (status, message)) with the loads' inputs and outputs."""

    def start(self, state, **parameters):
        self.fmu.setReal([self.vr[n] for n in INPUTS], [float(v) for v in state])  # settable before initialization
        return super().start(None, **parameters)

    def step(self, state, t=0.0, h=0.01):
        self.fmu.setReal([self.vr[n] for n in INPUTS], [float(v) for v in state])
        self.fmu.doStep(t, h)
        return self.outputs()

    def outputs(self):
        reals = np.array(self.fmu.getReal([self.vr[n] for n in LOADS_OUTPUTS]))
        return reals, bool(self.fmu.getBoolean([self.vr["in_table"]])[0])


def assert_runtime_outputs(rows, got, shipped, lattice, V=None, rho=None):
    V = shipped.V_ref_mps if V is None else V
    rho = float(shipped.meta["rho_kgpm3"]) if rho is None else rho
    ref, inside = runtime_rows(lattice, shipped, rows, V, rho)
    qS = 0.5 * rho * V * V * lattice.meta["S_ref_m2"]
    assert_outputs_agree(LOADS_VARIABLES, got, ref, V, shipped.span_m, qS, lattice.meta["b_ref_m"])
    return inside


def test_the_model_description_is_the_declarations_and_validates(tornado_fmu):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(tornado_fmu)) == []
    md = read_model_description(str(tornado_fmu))
    assert md.coSimulation.modelIdentifier == native_loads.LOADS_NATIVE_MODEL_IDENTIFIER
    assert "Tornado" in md.description and "110 panels" in md.description
    got = [(v.name, v.valueReference, v.causality, v.unit, v.description) for v in md.modelVariables]
    want = [(v.name, vr, v.causality, v.unit, v.description) for vr, v in enumerate(VARIABLES)]
    assert [g[:4] for g in got] == [w[:4] for w in want]
    assert [g[4] for g in got if g[0] != "table"] == [w[4] for w in want if w[0] != "table"]


def test_simulate_fmu_runs_it(tornado_fmu):
    import fmpy

    start = {"x": -44.55, "y": 3.0, "z": 3.5, "phi": 0.05, "p": 0.1, "q": -0.02, "r": 0.03}
    result = fmpy.simulate_fmu(str(tornado_fmu), stop_time=0.1, output_interval=0.05, start_values=start)
    assert len(result) == 3 and all(np.isfinite(result[-1][name]) for name in LOADS_OUTPUTS)
    assert result[-1]["in_table"]


def test_the_fmus_steps_are_the_runtimes(tornado_fmu, shipped, lattices):
    """After initialization and every step, with rho and V_tanker set (the coefficients keep their meaning)."""
    rows = states(shipped, 200, seed=11)
    for parameters in ({}, {"rho": 0.5, "V_tanker": 150.0}):
        s = Slave(tornado_fmu).start(rows[0], **parameters)
        got = [s.outputs()[0]] + [s.step(r, 0.01 * k)[0] for k, r in enumerate(rows[1:])]
        s.close()
        assert_runtime_outputs(
            rows, got, shipped, lattices["tornado"][1], parameters.get("V_tanker"), parameters.get("rho")
        )


def test_a_non_finite_input_is_discarded_as_in_the_single_point_native_fmu(tornado_fmu):
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Terminated

    start = [-44.55, 1.0, 3.0, 0, 0, 0, 0.1, 0, 0]
    s = Slave(tornado_fmu).start(start)
    before = s.step([-44.55, 2.0, 3.0, 0.1, 0, 0, 0.1, 0, 0], 0.0)
    s.fmu.setReal([s.vr["y"], s.vr["q"]], [math.nan, -math.inf])
    with pytest.raises(FMICallException) as discarded:
        s.fmu.doStep(0.01, 0.01)
    assert discarded.value.status == 2  # fmi2Discard
    after = s.outputs()
    assert np.array_equal(after[0], before[0]) and after[1] == before[1]
    assert s.logs[-1][0] == 2 and "non-finite input y = nan, q = -inf" in s.logs[-1][1]
    assert s.fmu.getBooleanStatus(fmi2Terminated) is True
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == 0.01
    s.fmu.reset()
    s.start(start)
    assert np.all(np.isfinite(s.outputs()[0]))
    s.close()


def test_partly_outside_the_grid_warns_once_and_gives_finite_outputs(tornado_fmu, shipped):
    (x0, _), _, _ = shipped.bounds_m
    s = Slave(tornado_fmu).start([x0 + 2.0, 0.0, 2.0, 0, 0, 0, 0, 0, 0])  # the tail behind the grid
    outputs, inside = s.outputs()
    assert not inside and np.all(np.isfinite(outputs))
    s.step([x0 + 2.1, 0.0, 2.0, 0, 0, 0, 0, 0, 0])
    warned = [m for status, m in s.logs if status == 1 and "outside the table's grid" in m]
    assert len(warned) == 1 and "part of the receiver at CG" in warned[0]
    s.close()


def test_the_distances_are_the_single_point_fmus_when_read(tornado_fmu, shipped):
    """landmarks.py's distances_point of the CG (what the single-point FMUs give), computed at the first read."""
    from aarwake.runtime.landmarks import distances_point
    from aarwake.tanker.landmarks import table_landmarks

    cg = [-40.0, 5.0, 2.0]
    s = Slave(tornado_fmu).start(cg + [0.0] * 6)
    s.step([-41.0, 4.0, 2.5] + [0.0] * 6)
    names = declared.LANDMARK_OUTPUTS
    got = s.fmu.getReal([s.vr[n] for n in names])
    s.close()
    ref = distances_point(table_landmarks(shipped), -41.0, 4.0, 2.5)
    variables = [v for v in VARIABLES if v.name in names]
    assert_outputs_agree(variables, [got], [ref], shipped.V_ref_mps, shipped.span_m)
    assert got[0] > 0


@pytest.mark.parametrize(
    "how, words",
    [("flipped", "damaged: its CRC-32"), ("truncated", "truncated"), ("missing", "cannot open it")],
)
def test_a_broken_lattice_resource_fails_instantiation_naming_the_file(how, words, unzipped, work):

    folder = work / f"broken_{how}"
    shutil.copytree(unzipped, folder)
    resource = folder / "resources" / native_loads.EMBEDDED_LATTICE_FILE
    if how == "missing":
        resource.unlink()
    else:
        damaged(unzipped / "resources" / native_loads.EMBEDDED_LATTICE_FILE, resource, how)
    s = Slave.__new__(Slave)  # its log outlives the failed instantiation
    with pytest.raises(Exception, match="instantiate"):
        s.__init__(folder, "broken", unzipped=folder)
    errors = [m for status, m in s.logs if status == 3]
    assert len(errors) == 1 and f"receiver lattice {resource}:" in errors[0] and words in errors[0], errors
    assert "python build_fmu.py --native --receiver FILE" in errors[0]


def test_a_bad_table_parameter_fails_initialization_naming_the_file(tornado_fmu, shipped, work):
    from fmpy.fmi1 import FMICallException

    bad = work / "bad table.awt"
    bad.write_bytes(b"not a table" * 20)
    other = work / "other_mach.awt"
    table = load_table(default_table_path())
    table.meta["mach"] = 0.6
    awt.write_binary_table(table, other, landmarks=False)
    for path, words in ((bad, "AARWAKET"), (other, "is at Mach 0.6")):
        s = Slave(tornado_fmu, "bad")
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        s.fmu.setString([s.vr["table"]], [str(path)])
        with pytest.raises(FMICallException) as failed:
            s.fmu.exitInitializationMode()
        assert failed.value.status == 3
        errors = [m for status, m in s.logs if status == 3]
        assert len(errors) == 1 and str(path) in errors[0] and words in errors[0], errors
        s.fmu.freeInstance()


@pytest.fixture(scope="module")
def fmi_host(unzipped, work):
    """tests/c/aw_loads_fmi_host.c: a plain C host of the FMU through FMI 2.0 (dlopen, no Python)."""
    exe = work / "aw_loads_fmi_host"
    subprocess.run(
        ["cc", "-std=c99", "-O2", "-g", "-Wall", "-Wextra", "-Werror", f"-I{unzipped / 'sources'}", "-o", str(exe)]
        + [str(ROOT / "tests/c/aw_loads_fmi_host.c"), "-ldl", "-lm"],
        check=True,
        capture_output=True,
        text=True,
    )
    return exe


def fmi_host_rows(done):
    assert done.returncode == 0, done.stderr[-3000:]
    rows = np.array([[float(v) for v in line.split()] for line in done.stdout.splitlines()])
    assert rows.shape == (2, len(INPUTS) + len(LOADS_OUTPUTS) + 2)
    return rows


def test_a_plain_c_host_runs_two_instances_with_the_runtimes_loads(fmi_host, unzipped, shipped, lattices):
    rows = fmi_host_rows(subprocess.run([str(fmi_host), str(unzipped), "run", "50"], capture_output=True, text=True))
    states_now = rows[:, : len(INPUTS)]
    got = rows[:, len(INPUTS) : len(INPUTS) + len(LOADS_OUTPUTS)]
    inside = assert_runtime_outputs(states_now, got, shipped, lattices["tornado"][1])
    assert np.array_equal(rows[:, -2] == 1, inside)
    assert np.all(rows[:, -1] > 0)  # the tip-vortex distance, computed when read


@pytest.mark.sanitizer
@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
def test_valgrind_memcheck_is_clean_through_fmi(fmi_host, unzipped):
    done = subprocess.run(
        ["valgrind", "--error-exitcode=9", "--leak-check=full", "--errors-for-leak-kinds=definite,indirect", "-q"]
        + [str(fmi_host), str(unzipped), "run", "20"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    fmi_host_rows(done)


@pytest.mark.slow
def test_twenty_fmu_instances_of_two_receivers_in_one_process(
    tornado_fmu, unzipped, shipped, lattices, native_loads_fmu
):
    """10 Tornado and 10 C-130 instances through fmpy, stepped in turn along one path: every instance of a
    receiver gives the same numbers, and those are the runtime's."""
    c130 = native_loads_fmu("c130", 2)
    fmus = {"tornado": (tornado_fmu, unzipped), "c130": (c130, None)}
    slaves = [(name, Slave(fmus[name][0], f"{name}{k}", fmus[name][1])) for k in range(10) for name in fmus]
    rows = states(shipped, 30, seed=21)
    got = {name: [] for name in fmus}
    for _, s in slaves:
        s.start(rows[0])
    for k, r in enumerate(rows[1:]):
        outputs = {}
        for name, s in slaves:
            out = s.step(r, 0.01 * k)[0]
            assert np.array_equal(outputs.setdefault(name, out), out)
        for name in fmus:
            got[name].append(outputs[name])
    for _, s in slaves:
        s.close()
    for name in fmus:
        assert_runtime_outputs(rows[1:], got[name], shipped, lattices[name][1])


@pytest.fixture(scope="module")
def tornado_fmu3(native_loads_fmu):
    return native_loads_fmu("tornado", 3)


def test_the_fmi3_build_validates_and_gives_the_fmi2_builds_outputs(tornado_fmu, tornado_fmu3, shipped):
    import fmpy
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(tornado_fmu3)) == []
    md = read_model_description(str(tornado_fmu3))
    assert md.fmiVersion == "3.0" and md.coSimulation.modelIdentifier == native_loads.LOADS_NATIVE_MODEL_IDENTIFIER
    assert [v.name for v in md.modelVariables if v.name != "time"] == [
        v.name for v in VARIABLES
    ]  # FMI 3.0 declares time
    outputs = list(LOADS_OUTPUTS) + ["in_table", "distance_tip_m"]
    for state in states(shipped, 100, seed=4)[::20]:
        start = dict(zip(INPUTS, map(float, state)))
        runs = [
            fmpy.simulate_fmu(str(fmu), stop_time=0.02, output_interval=0.01, start_values=start, output=outputs)
            for fmu in (tornado_fmu, tornado_fmu3)
        ]
        for name in outputs:
            assert np.array_equal(runs[0][name], runs[1][name]), name


@pytest.mark.slow
def test_build_fmu_command_line_builds_the_native_loads_fmu(tmp_path):
    out = tmp_path / "L.fmu"
    done = subprocess.run(
        [
            sys.executable,
            str(ROOT / "build_fmu.py"),
            "--native",
            "--receiver",
            str(RECEIVERS["tornado"]),
            "-o",
            str(out),
        ],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    assert "receiver Panavia Tornado" in done.stdout and out.is_file()
    with zipfile.ZipFile(out) as zf:
        names = zf.namelist()
    assert f"resources/{native_loads.EMBEDDED_LATTICE_FILE}" in names
    assert "binaries/linux64/AARWakeLoadsNative.so" in names or sys.platform != "linux"
