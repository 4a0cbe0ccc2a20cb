"""The native single-point FMU in FMI 3.0 (``build_fmu.py --native --fmi-version 3``).

The same C model as the FMI 2.0 build behind the FMI 3.0 glue (aarwake_fmi3.c): the FMI 3.0
model description generated from the same declaration, its outputs identical to the FMI 2.0
build's, every caller's mistake fmi3Error, and the step contract in FMI 3.0's terms (fmi3Discard
with terminateSimulation true and lastSuccessfulTime the last good time).
"""

from __future__ import annotations

import math
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path
from ctypes import byref

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import extract, read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from fmpy.fmi3 import FMU3Slave, fmi3Boolean, fmi3Float64  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from aarwake.fmus import cbuild, native  # noqa: E402
from aarwake.runtime import variables as declared  # noqa: E402
from aarwake.runtime.table import load_table  # noqa: E402

import test_native_contract as contract  # noqa: E402
from test_native_contract import nan_row_csv, simulate_with_a_nan_row  # noqa: E402

#: the contract tests' fixtures: the work folder, the table
work, table_path = contract.work, contract.table_path

VARIABLES = declared.variables_of(declared.SINGLE_POINT_MODEL)
INPUTS = declared.names(VARIABLES, "input")
REAL_OUTPUTS = declared.names(VARIABLES, "output", "Real")
BOOLEAN_OUTPUTS = declared.names(VARIABLES, "output", "Boolean")
ERROR = r"status 3 \(error\)"
HOST3_SOURCE = Path(__file__).parent / "c" / "aw_fmi3_host.c"


@pytest.fixture(scope="module")
def fmus(work, table_path, native_point_fmu):
    """(the FMI 2.0 build, the FMI 3.0 build) of the same table (the session's shared builds of the shipped one)."""
    if shutil.which("cc") is None:
        pytest.skip("no C compiler 'cc' on PATH: the native FMU cannot be built")
    if table_path == contract.default_table_path():
        return native_point_fmu(2), native_point_fmu(3)
    return (
        native.build_native_fmu(table_path, work / "fmi2" / "AARWakeNative.fmu"),
        native.build_native_fmu(table_path, work / "fmi3" / "AARWakeNative.fmu", fmi_version=3),
    )


class Slave3:
    """An fmpy FMU3Slave whose logger keeps (status, message)."""

    def __init__(self, fmu_path, name="wake3"):
        self.md = read_model_description(str(fmu_path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.logs = []
        self.fmu = FMU3Slave(
            guid=self.md.guid,
            unzipDirectory=extract(str(fmu_path)),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate(
            logMessage=lambda env, status, category, message: self.logs.append((status, message.decode()))
        )

    def start(self, inputs):
        self.fmu.enterInitializationMode(startTime=0.0)
        self.fmu.setFloat64([self.vr[n] for n in INPUTS], [float(v) for v in inputs])
        self.fmu.exitInitializationMode()
        return self

    def raw_step(self, t, h):
        """fmi3DoStep called directly: (status, eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime)."""
        flags = [fmi3Boolean(), fmi3Boolean(), fmi3Boolean()]
        last = fmi3Float64(-1.0)
        status = 0
        try:
            self.fmu.fmi3DoStep(self.fmu.component, t, h, fmi3Boolean(True), *map(byref, flags), byref(last))
        except FMICallException as exc:
            status = exc.status
        return (status, *(bool(f.value) for f in flags), last.value)


def poses(table, n, seed=19):
    """n poses inside the grid, near it and outside it, attitudes up to +-1 rad."""
    rng = np.random.default_rng(seed)
    (x0, x1), (y0, y1), (z0, z1) = ((a[0], a[-1]) for a in (table.x_m, table.y_m, table.z_m))
    margin = np.array([0.2 * (x1 - x0), 0.2 * (y1 - y0), 0.2 * (z1 - z0)])
    lo, hi = np.array([x0, y0, z0]) - margin, np.array([x1, y1, z1]) + margin
    positions = lo + (hi - lo) * rng.random((n, 3))
    return np.hstack([positions, rng.uniform(-1.0, 1.0, (n, 3))])


def test_validate_fmu_reports_nothing_and_the_variables_are_the_fmi2_builds(fmus):
    fmu2, fmu3 = fmus
    assert validate_fmu(str(fmu3)) == []
    md2, md3 = read_model_description(str(fmu2)), read_model_description(str(fmu3))
    assert md3.fmiVersion == "3.0" and md3.coSimulation.modelIdentifier == "AARWakeNative"
    by_name3 = {v.name: v for v in md3.modelVariables}
    assert by_name3.pop("time").causality == "independent"
    types = {"Real": "Float64", "Boolean": "Boolean", "String": "String"}
    for v2 in md2.modelVariables:
        v3 = by_name3.pop(v2.name)
        assert (v3.valueReference, v3.causality, v3.variability, v3.unit, v3.description, v3.type) == (
            v2.valueReference,
            v2.causality,
            v2.variability,
            v2.unit,
            v2.description,
            types[v2.type],
        ), v2.name
        assert v3.start == v2.start or float(v3.start) == float(v2.start), v2.name
    assert not by_name3
    assert [c.name for c in md3.logCategories] == ["logStatusWarning", "logStatusDiscard", "logStatusError"]
    with zipfile.ZipFile(fmu3) as zf:
        names = zf.namelist()
    binary = f"binaries/{cbuild.platform_folder(3)}/AARWakeNative{cbuild.shared_suffix()}"
    assert binary in names and not any(n.startswith("binaries/") and n != binary and not n.endswith("/") for n in names)
    assert "sources/buildDescription.xml" in names and "sources/aarwake_fmi3.c" in names
    assert not any(n.startswith("sources/fmi2") or n == "sources/aarwake_fmi2.c" for n in names)


def test_simulate_fmu_runs_it_as_the_fmi2_build(fmus):
    got = [simulate_fmu(str(f), stop_time=0.2, output=list(REAL_OUTPUTS) + list(BOOLEAN_OUTPUTS)) for f in fmus]
    assert got[0].dtype.names == got[1].dtype.names and len(got[0]) == len(got[1]) > 10
    for name in got[0].dtype.names:
        assert np.array_equal(got[0][name], got[1][name]), name


def test_outputs_are_identical_to_the_fmi2_builds_at_1000_poses(fmus, table_path):
    fmu2, fmu3 = fmus
    points = poses(load_table(table_path), 1000)
    md = read_model_description(str(fmu2))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    a = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu2)), modelIdentifier="AARWakeNative", instanceName="a")
    a.instantiate()
    a.setupExperiment(startTime=0.0)
    a.enterInitializationMode()
    a.setReal([vr[n] for n in INPUTS], list(points[0]))
    a.exitInitializationMode()
    b = Slave3(fmu3).start(points[0])
    reals, flags = [vr[n] for n in REAL_OUTPUTS], [vr[n] for n in BOOLEAN_OUTPUTS]
    for k, p in enumerate(points):
        a.setReal([vr[n] for n in INPUTS], list(p))
        a.doStep(0.01 * k, 0.01)
        b.fmu.setFloat64([vr[n] for n in INPUTS], list(p))
        b.fmu.doStep(0.01 * k, 0.01)
        assert a.getReal(reals) == b.fmu.getFloat64(reals), (k, p)
        assert [bool(x) for x in a.getBoolean(flags)] == [bool(x) for x in b.fmu.getBoolean(flags)], (k, p)
    assert b.fmu.getFloat64([len(VARIABLES)]) == [pytest.approx(10.0)]  # time, the independent variable
    a.terminate()
    a.freeInstance()
    b.fmu.terminate()
    b.fmu.freeInstance()


def test_every_callers_mistake_is_fmi3error_with_a_message(fmus, table_path):
    s = Slave3(fmus[1], "calls")
    vr = s.vr
    assert s.raw_step(0.0, 0.01)[0] == 3  # doStep before initialization
    before_init = (
        lambda: s.fmu.getFloat64([vr["u_w"]]),
        lambda: s.fmu.exitInitializationMode(),
        lambda: s.fmu.terminate(),
    )
    for call in before_init:
        with pytest.raises(FMICallException, match=ERROR):
            call()
    s.fmu.enterInitializationMode(startTime=0.0)
    span = load_table(table_path).span_m
    s.fmu.setFloat64([vr[n] for n in INPUTS], [-span, 1.0, 3.0, 0.0, 0.0, 0.0])
    mistakes = (
        lambda: s.fmu.setFloat64([9999], [1.0]),  # unknown value reference
        lambda: s.fmu.setFloat64([vr["u_w"]], [1.0]),  # an output
        lambda: s.fmu.setFloat64([vr["time"]], [1.0]),  # the independent variable
        lambda: s.fmu.setFloat64([vr["table"]], [1.0]),  # a String as a Float64
        lambda: s.fmu.getFloat64([vr["x"]], nValues=2),  # nValues not the number of scalars
        lambda: s.fmu.getInt32([vr["x"]]),
        lambda: s.fmu.getBoolean([vr["u_w"]]),
        lambda: s.fmu.getFMUState(),
        lambda: s.fmu.enterEventMode(),
        lambda: s.fmu.enterStepMode(),
    )
    for call in mistakes:
        with pytest.raises(FMICallException, match=ERROR):
            call()
    s.fmu.exitInitializationMode()
    with pytest.raises(FMICallException, match=ERROR):
        s.fmu.setFloat64([vr["V_tanker"]], [100.0])  # a fixed parameter after initialization
    errors = [m for status, m in s.logs if status == 3]
    assert len(errors) == 1 + len(before_init) + len(mistakes) + 1, errors
    assert all(m.startswith("AARWakeNative 'calls': fmi3") for m in errors), errors
    assert "value reference 9999 is unknown" in errors[1 + len(before_init)]
    assert not [m for status, m in s.logs if status == 4]
    s.fmu.terminate()
    s.fmu.freeInstance()
    bad = FMU3Slave(guid="not-the-token", unzipDirectory=extract(str(fmus[1])), modelIdentifier="AARWakeNative")
    with pytest.raises(Exception, match="Failed to instantiate"):  # an instantiationToken of another build
        bad.instantiate()


def test_a_non_finite_input_is_discarded_with_terminate_simulation_and_the_last_good_time(fmus, table_path):
    span = load_table(table_path).span_m
    s = Slave3(fmus[1]).start([-span, 1.0, 3.0, 0.0, 0.0, 0.0])
    assert s.raw_step(0.0, 0.01) == (0, False, False, False, 0.01)
    before = s.fmu.getFloat64([s.vr[n] for n in REAL_OUTPUTS])
    s.fmu.setFloat64([s.vr["y"]], [math.nan])
    assert s.raw_step(0.01, 0.01) == (2, False, True, False, 0.01)  # fmi3Discard, terminateSimulation
    assert s.fmu.getFloat64([s.vr[n] for n in REAL_OUTPUTS]) == before
    assert s.logs[-1][0] == 2 and "non-finite input y = nan" in s.logs[-1][1]
    assert s.raw_step(0.01, 0.01)[0] == 3 and "asked to terminate" in s.logs[-1][1]
    with pytest.raises(FMICallException, match=ERROR):
        s.fmu.setFloat64([s.vr["y"]], [1.0])
    s.fmu.terminate()
    s.fmu.reset()  # and starts again
    s.start([-span, 1.0, 3.0, 0.0, 0.0, 0.0])
    assert s.raw_step(0.0, 0.01)[:3] == (0, False, False)
    for h in (0.0, -0.01, math.nan):
        s.fmu.reset()
        s.start([-span, 1.0, 3.0, 0.0, 0.0, 0.0])
        assert s.raw_step(0.0, h) == (2, False, True, False, 0.0), h
        assert "step size must be a finite number > 0 s" in s.logs[-1][1]
    s.fmu.terminate()
    s.fmu.freeInstance()


def test_simulate_fmu_with_a_nan_row_ends_within_10_s_with_the_reason(fmus, work, table_path):
    got = simulate_with_a_nan_row(fmus[1], nan_row_csv(work / "nan_row.csv", load_table(table_path).span_m))
    discards = [m for status, m in got["logs"] if status == 2]
    assert len(discards) == 1 and "non-finite input x = nan" in discards[0], got["logs"]
    if "exception" in got:  # fmpy raises for an FMI 3.0 fmi3Discard, naming the call
        assert "fmi3DoStep failed with status 2 (discard)" in got["exception"]
    else:
        assert max(got["time"]) == pytest.approx(0.5)


@pytest.mark.slow  # a third build of the FMU, about 6 s
def test_build_fmu_fmi_version_3_needs_native_and_builds_it(work, table_path, capsys):
    from aarwake.cli import main

    assert main(["build-fmu", "--fmi-version", "3", "-o", str(work / "py3.fmu")]) == 2
    assert "--fmi-version 3 builds the native FMUs only: add --native" in capsys.readouterr().err
    out = work / "cli" / "AARWakeNative.fmu"
    assert main(["build-fmu", "--native", "--fmi-version", "3", "--table", str(table_path), "-o", str(out)]) == 0
    assert "FMI 3.0" in capsys.readouterr().out and read_model_description(str(out)).fmiVersion == "3.0"


# ---------------------------------------------------------------------- a plain C host of FMI 3.0
@pytest.fixture(scope="module")
def host3(fmus, work):
    """tests/c/aw_fmi3_host.c compiled against the FMI 3.0 build's headers, and the build unzipped."""
    if cbuild.platform_folder(3) != "x86_64-linux":
        pytest.skip("the C host loads binaries/x86_64-linux/")
    folder = work / "fmi3_unzipped"
    with zipfile.ZipFile(fmus[1]) as zf:
        zf.extractall(folder)
    exe = contract.compile_c_host(HOST3_SOURCE, folder / "sources", work / "aw_fmi3_host")
    return exe, folder


def run_host3(host3, *args, prefix=(), timeout=120):
    exe, folder = host3
    done = subprocess.run(
        [*prefix, str(exe), str(folder), *map(str, args)], capture_output=True, text=True, timeout=timeout
    )
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def test_a_c_host_retrying_while_not_terminated_ends_at_the_nan(host3):
    out = run_host3(host3, "loop", timeout=30)
    assert "loop: 50 steps, 0 retries, last status 2, terminateSimulation 1, earlyReturn 0" in out, out
    assert "lastSuccessfulTime 0.500000, discards logged 1" in out and "terminate 0" in out


def test_a_c_host_gets_fmi3error_for_every_mistake(host3):
    assert "abuse: 0 unexpected answers" in run_host3(host3, "abuse", 20000)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/statm")
def test_a_million_steps_logging_warnings_keep_memory_flat_in_fmi3(host3):
    out = run_host3(host3, "soak", 1_000_000)
    got = re.search(r"(\d+) warnings logged, resident memory (\d+) kB -> (\d+) kB", out)
    warnings, before, after = map(int, got.groups())
    assert warnings > 100_000 and after - before < 1024, out


@pytest.mark.sanitizer
@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed: memcheck not run")
def test_valgrind_memcheck_is_clean_with_no_leak_in_fmi3(host3):
    out = run_host3(
        host3,
        "abuse",
        2000,
        prefix=[
            "valgrind",
            "--error-exitcode=9",
            "--leak-check=full",
            "--errors-for-leak-kinds=definite,indirect,possible",
            "-q",
        ],
        timeout=600,
    )
    assert "abuse: 0 unexpected answers" in out
