"""The pythonfmu FMUs' host-facing contract (docs/conventions.md, "FMU contract"), through real hosts.

- The Discard contract (``aarwake/runtime/slave_support.py``): an input with a NaN row makes
  ``fmpy.simulate_fmu`` end at the last good time with the reason logged, and a host that
  retries a discarded step while the FMU does not say it terminated (as fmusim does) ends too;
  each run in a subprocess with a hang guard, for the single-point and the receiver-loads FMU.
- Parameters that mean one thing: a host that writes every parameter's start value back gets
  the outputs of a host that writes none, with the embedded table and with another one.
- No retained messages: the host's memory stays flat over steps that log a warning every
  fourth step (pythonfmu 0.7.0's binary keeps a reference to each message's strings; the
  slaves give it back).
- The FMU's one-point paths (table lookup, frames, rates; the landmark distances through a kept
  station) equal the array implementations within the parity rule at 10,000 poses.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from aarwake.runtime.table import load_table
from aarwake.shipped import default_table_path
from aarwake.tanker.horseshoe import horseshoe_table

pytestmark = pytest.mark.skipif(not default_table_path().is_file(), reason="the shipped table is not checked out")

#: the hang guard of one host run in the child process, s: a host that ends cleanly takes a few seconds
HOST_TIMEOUT_S = 10.0
STEP_S = 0.01


@pytest.fixture(scope="module")
def fmus(pythonfmu_fmu, pythonfmu_loads_fmu):
    """Both pythonfmu FMUs, from the shipped table (and the Tornado for the loads FMU): the session's builds."""
    return {"AARWake": pythonfmu_fmu, "AARWakeLoads": pythonfmu_loads_fmu("tornado")}


@pytest.fixture(scope="module")
def other_table(tmp_path_factory):
    """Another table at the shipped table's Mach number (the loads FMU's lattice needs it) with another V_ref
    and density: a coarse horseshoe stand-in (quick to load; no marched wake, so no landmarks)."""
    path = tmp_path_factory.mktemp("other") / "other.npz"
    shipped = load_table(default_table_path()).meta
    horseshoe_table(path, spacing_m=2.5, V_ref_mps=0.97 * shipped["V_ref_mps"])
    with np.load(path, allow_pickle=False) as npz:
        data = {k: npz[k] for k in npz.files}
    meta = json.loads(str(data["meta"][()]))
    meta.update(mach=shipped["mach"], rho_kgpm3=1.1 * shipped["rho_kgpm3"])
    data["meta"] = np.array(json.dumps(meta))
    np.savez(path, **data)
    return path


# ---------------------------------------------------------------------- hosts in a child process
_CHILD_PRELUDE = textwrap.dedent(
    """
    import ctypes, json, math, signal, sys
    import numpy as np
    from fmpy import extract, read_model_description, simulate_fmu
    from fmpy.fmi2 import FMU2Slave, fmi2Terminated, fmi2LastSuccessfulTime

    fmu, mode = sys.argv[1], sys.argv[2]
    md = read_model_description(fmu)
    names = [v.name for v in md.modelVariables if v.causality == "input"]
    vr = {v.name: v.valueReference for v in md.modelVariables}
    x0 = float(next(v.start for v in md.modelVariables if v.name == "x"))
    # a traverse one span behind, y from -5 to 5 m; the row at t = 0.5 s is NaN (a gap in a recording)
    t = np.round(np.arange(0.0, 1.0 + 1e-9, 0.01), 12)
    rows = np.zeros((t.size, len(names)))
    rows[:, 0] = x0
    rows[:, 1] = np.linspace(-5.0, 5.0, t.size)
    rows[:, 2] = 3.0
    rows[np.flatnonzero(np.isclose(t, 0.5)), 1] = math.nan
    log = []

    def on_timeout(signum, frame):
        raise TimeoutError("the host did not end within %g s" % float(sys.argv[3]))

    signal.signal(signal.SIGALRM, on_timeout)
    signal.setitimer(signal.ITIMER_REAL, float(sys.argv[3]))
    """
)

_SIMULATE = textwrap.dedent(
    """
    signals = np.zeros(t.size, dtype=[("time", float)] + [(n, float) for n in names])
    signals["time"] = t
    for k, n in enumerate(names):
        signals[n] = rows[:, k]

    def logger(env, instance, status, category, message):
        log.append((int(status), message.decode()))

    try:
        result = simulate_fmu(fmu, step_size=0.01, stop_time=1.0, input=signals, logger=logger, debug_logging=True)
        out = {"time": result["time"].tolist(), "in_table": result["in_table"].tolist()}
        out["finite"] = all(bool(np.all(np.isfinite(result[n]))) for n in result.dtype.names if n != "in_table")
    except Exception as exc:
        out = {"exception": f"{type(exc).__name__}: {exc}"}
    signal.setitimer(signal.ITIMER_REAL, 0)
    out["log"] = log
    print(json.dumps(out))
    """
)

# the loop of the Reference-FMUs' fmusim: after fmi2Discard, retry the step unless the FMU says it terminated
_RETRY_LOOP = textwrap.dedent(
    """
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu), modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="loop")

    def logger(env, instance, status, category, message):
        log.append((int(status), message.decode()))

    from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE
    from fmpy.fmi2 import fmi2CallbackFreeMemoryTYPE, calloc, free
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    s.instantiate(loggingOn=True, callbacks=callbacks)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([vr[n] for n in names], rows[0].tolist())
    s.exitInitializationMode()
    dll, c = s.dll, s.component
    out_vrs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    n_out = len(out_vrs)
    out_array = (ctypes.c_uint * n_out)(*out_vrs)
    in_array = (ctypes.c_uint * len(names))(*[vr[n] for n in names])

    def outputs():
        values = (ctypes.c_double * n_out)()
        assert dll.fmi2GetReal(c, out_array, n_out, values) == 0
        return list(values)

    k, tries, last_good, status = 0, 0, None, None
    terminated, last_successful = ctypes.c_int(0), ctypes.c_double(math.nan)
    while k < t.size - 1 and tries < 1000:
        dll.fmi2SetReal(c, in_array, len(names), (ctypes.c_double * len(names))(*rows[k].tolist()))
        status = dll.fmi2DoStep(c, ctypes.c_double(t[k]), ctypes.c_double(0.01), 1)
        if status == 0:
            last_good, k = outputs(), k + 1
            continue
        tries += 1
        if status != 2:
            break
        assert dll.fmi2GetBooleanStatus(c, fmi2Terminated, ctypes.byref(terminated)) == 0
        if terminated.value:
            assert dll.fmi2GetRealStatus(c, fmi2LastSuccessfulTime, ctypes.byref(last_successful)) == 0
            break
    signal.setitimer(signal.ITIMER_REAL, 0)
    print(json.dumps({"status": status, "tries": tries, "terminated": terminated.value, "k": k,
                      "t_failed": float(t[k]), "last_successful": last_successful.value,
                      "kept": outputs() == last_good, "log": log}))
    s.terminate()
    s.freeInstance()
    """
)


def run_host(fmu_path, program):
    """Run ``program`` (the prelude's variables, then a host) on the FMU in a child; its JSON answer."""
    done = subprocess.run(
        [sys.executable, "-c", _CHILD_PRELUDE + program, str(fmu_path), "-", str(HOST_TIMEOUT_S)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("model", ["AARWake", "AARWakeLoads"])
def test_simulate_fmu_with_a_nan_input_row_ends_at_the_last_good_time_with_the_reason_logged(fmus, model):
    out = run_host(fmus[model], _SIMULATE)
    assert "exception" not in out, out
    time = out["time"]
    # fmpy interpolates the inputs: the first step whose input holds the NaN starts at 0.49 or 0.5 s
    assert 0.49 - 1e-9 <= time[-1] <= 0.5 + 1e-9
    assert time == sorted(time) and len(time) >= 49 and out["finite"]
    discards = [m for status, m in out["log"] if status == 2]
    assert len(discards) == 1 and "non-finite input y = nan" in discards[0] and "fmi2Terminated" in discards[0]


@pytest.mark.parametrize("model", ["AARWake", "AARWakeLoads"])
def test_a_host_that_retries_while_not_terminated_ends_at_the_discarded_step(fmus, model):
    out = run_host(fmus[model], _RETRY_LOOP)
    assert out["status"] == 2 and out["tries"] == 1 and out["terminated"] == 1
    assert abs(out["t_failed"] - 0.5) < 1e-9 and out["last_successful"] == out["t_failed"]
    assert out["kept"]  # the outputs keep the last good step's values
    discards = [m for status, m in out["log"] if status == 2]
    assert len(discards) == 1 and "non-finite input y = nan" in discards[0]


class LoggedInstance:
    """An fmpy FMU2Slave of an FMU with a logger that keeps (status, message); value references by name."""

    def __init__(self, fmu_path, name="contract"):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import (
            FMU2Slave,
            calloc,
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
            free,
        )

        self.md = read_model_description(str(fmu_path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.inputs = [v.valueReference for v in self.md.modelVariables if v.causality == "input"]
        self.outputs = [
            v.valueReference for v in self.md.modelVariables if v.causality == "output" and v.type == "Real"
        ]
        self.calculated = [v.valueReference for v in self.md.modelVariables if v.causality == "calculatedParameter"]
        self.log = []
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=extract(str(fmu_path)),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self._callbacks = callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(self._logger)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)

    def _logger(self, env, instance, status, category, message):
        self.log.append((int(status), message.decode()))

    def start(self, parameters=()):
        """Instantiate and initialize, setting ``parameters`` ((variable, value) pairs) in between."""
        self.fmu.instantiate(loggingOn=True, callbacks=self._callbacks)
        self.fmu.setupExperiment(startTime=0.0)
        for var, value in parameters:
            setter = {"Real": self.fmu.setReal, "String": self.fmu.setString, "Boolean": self.fmu.setBoolean}
            setter[var.type]([var.valueReference], [value])
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        return self

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def test_a_step_after_the_discard_is_refused_with_its_reason(fmus):
    from fmpy.fmi1 import FMICallException

    s = LoggedInstance(fmus["AARWake"]).start()
    s.fmu.setReal([s.vr["y"]], [float("nan")])
    with pytest.raises(FMICallException, match="discard"):
        s.fmu.doStep(0.0, STEP_S)
    s.fmu.setReal([s.vr["y"]], [0.0])
    with pytest.raises(FMICallException, match="discard"):
        s.fmu.doStep(0.0, STEP_S)
    assert "the FMU cannot go on: it discarded the step from t = 0.0 s (non-finite input y = nan)" in s.log[-1][1]
    assert all(np.isfinite(s.fmu.getReal(s.outputs)))
    s.close()


# ---------------------------------------------------------------------- parameters that mean one thing
def _run_poses(fmu_path, parameters, name):
    """Outputs and calculated parameters at a few poses, the FMU started with ``parameters``."""
    s = LoggedInstance(fmu_path, name).start(parameters)
    rows = [s.fmu.getReal(s.calculated)]
    for k, y in enumerate((-6.0, 0.5, 4.0)):
        s.fmu.setReal(s.inputs[:3], [-44.0, y, 2.5])
        s.fmu.doStep(k * STEP_S, STEP_S)
        rows.append(s.fmu.getReal(s.outputs))
    s.close()
    return rows


@pytest.mark.parametrize("model", ["AARWake", "AARWakeLoads"])
@pytest.mark.parametrize("which", ["embedded", "other"])
def test_writing_every_parameter_start_value_back_changes_nothing(fmus, other_table, model, which):
    from fmpy import read_model_description

    md = read_model_description(str(fmus[model]))
    parameters = [v for v in md.modelVariables if v.causality == "parameter"]
    table = [] if which == "embedded" else [(next(v for v in parameters if v.name == "table"), str(other_table))]
    starts = [
        (v, {"Real": float, "String": str, "Boolean": lambda b: b in (True, "true")}[v.type](v.start))
        for v in parameters
        if v.name != "table" or which == "embedded"
    ]
    assert {v.name for v, _ in starts} >= {"V_tanker"} and all(v.start is not None for v, _ in starts)
    untouched = _run_poses(fmus[model], table, "untouched")
    written_back = _run_poses(fmus[model], starts + table, "written_back")
    assert written_back == untouched
    # the values in use are the table's, reported as calculated parameters
    used = load_table(default_table_path() if which == "embedded" else other_table)
    names = [v.name for v in md.modelVariables if v.causality == "calculatedParameter"]
    want = {"V_tanker_used": used.V_ref_mps, "rho_used": used.meta["rho_kgpm3"]}
    assert dict(zip(names, untouched[0])) == {n: want[n] for n in names}


# ---------------------------------------------------------------------- no retained messages
_SOAK = textwrap.dedent(
    """
    import resource, sys
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, calloc, free

    fmu, n = sys.argv[1], int(sys.argv[2])
    md = read_model_description(fmu)
    count = [0]

    def logger(env, instance, status, category, message):
        count[0] += status == 1

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu), modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="soak")
    s.instantiate(loggingOn=True, callbacks=callbacks)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    inputs = [v.valueReference for v in md.modelVariables if v.causality == "input"]
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    x0 = float(next(v.start for v in md.modelVariables if v.name == "x"))
    # every fourth step off the grid: one warning per excursion, a warning every fourth step
    inside = [x0, 0.0, 3.0] + [0.0] * (len(inputs) - 3)
    outside = [x0, 1000.0, 3.0] + [0.0] * (len(inputs) - 3)

    def rss_bytes():
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * resource.getpagesize()

    warm = n // 10
    for k in range(n):
        if k == warm:
            rss0, count0 = rss_bytes(), count[0]
        s.setReal(inputs, outside if k % 4 == 0 else inside)
        s.doStep(k * 0.01, 0.01)
        s.getReal(outputs)
    print(rss_bytes() - rss0, count[0] - count0)
    s.terminate()
    s.freeInstance()
    """
)


def soak(fmu_path, steps):
    """(RSS growth in bytes, warnings logged) over ``steps`` steps after a tenth of them as warm-up."""
    done = subprocess.run(
        [sys.executable, "-c", _SOAK, str(fmu_path), str(steps)], capture_output=True, text=True, timeout=3600
    )
    assert done.returncode == 0, done.stderr[-3000:]
    growth, warnings = done.stdout.split()
    return int(growth), int(warnings)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/statm")
# the single-point FMU's run stays in the fast tier; the loads FMU's (seconds of its own) is slow
@pytest.mark.parametrize(
    ("model", "steps"), [("AARWake", 12_000), pytest.param("AARWakeLoads", 6_000, marks=pytest.mark.slow)]
)
def test_memory_stays_flat_over_steps_that_log_a_warning_every_fourth(fmus, model, steps):
    # measured: about 0.1 MB whatever the number of messages (the allocator's pages); without the slaves'
    # release of the binary's references the host grew besides by 0.43 (single point) and 0.48 (loads) kB a
    # warning, 1.2 and 0.65 MB here
    growth, warnings = soak(fmus[model], steps)
    assert warnings >= 0.2 * steps
    assert growth < 150_000 + 100 * warnings


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/statm")
# the single-point FMU a million steps; the loads FMU (6 times the step's cost) 150,000, whose 37,500
# warnings would grow the host by 18 MB at the binary's 0.48 kB a message: far over the 1 MB bound
@pytest.mark.parametrize(("model", "steps"), [("AARWake", 1_000_000), ("AARWakeLoads", 150_000)])
def test_memory_stays_flat_over_many_steps_that_log_a_warning_every_fourth(fmus, model, steps):
    growth, warnings = soak(fmus[model], steps)
    assert warnings >= 0.2 * steps
    assert growth < 1_000_000


# ---------------------------------------------------------------------- the one-point paths
@pytest.fixture(scope="module")
def shipped_landmarks(tmp_path_factory):
    from aarwake.fmus.build import embed_landmarks
    from aarwake.runtime.landmarks import read_landmarks

    table = load_table(default_table_path())
    work = tmp_path_factory.mktemp("landmarks")
    (record,) = embed_landmarks(table, work)
    return table, read_landmarks(record, table)


def _poses(table, n, seed):
    rng = np.random.default_rng(seed)
    (x0, x1), (y0, y1), (z0, z1) = table.bounds_m
    # a few stations, as a receiver keeps one for many steps, and positions across the grid and beyond it
    x = rng.choice(np.linspace(x0 + 1.0, x1 - 1.0, 7), n)
    return x, rng.uniform(1.2 * y0, 1.2 * y1, n), rng.uniform(z0 - 2.0, z1 + 2.0, n), rng.uniform(-0.6, 0.6, (n, 3))


def test_the_one_point_step_equals_the_array_model_at_10000_poses(shipped_landmarks):
    from aarwake.runtime.single_point import POINT_OUTPUTS, single_point, single_point_floats
    from aarwake.runtime.variables import SINGLE_POINT_VARIABLES, parity_report

    table, _ = shipped_landmarks
    x, y, z, att = _poses(table, 10_000, 18)
    V = 1.02 * table.V_ref_mps
    got = [single_point_floats(table, *p, *a, V)[0] for p, a in zip(zip(x, y, z), att.tolist())]
    ref = single_point(table, np.stack((x, y, z), axis=-1), att[:, 0], att[:, 1], att[:, 2], V)
    r = ref.rates
    ref_rows = np.column_stack(
        (ref.velocity_R_mps, r.p1_radps, r.p2_radps, r.q_radps, r.r1_radps, r.r2_radps, ref.velocity_T_mps)
    )
    by_name = {v.name: v for v in SINGLE_POINT_VARIABLES}
    report = parity_report([by_name[n] for n in POINT_OUTPUTS], got, ref_rows, V, table.span_m)
    assert max(worst for _, worst in report.values()) <= 1.0, report


def test_the_distances_through_a_kept_station_equal_the_array_rule_at_10000_poses(shipped_landmarks):
    from aarwake.runtime.landmark_distances import (
        NO_KINK_DISTANCE_M,
        PointDistances,
        _centre_skip,
        polyline_distance,
        sheet_height,
        station_at,
    )
    from aarwake.runtime.variables import PARITY_RELATIVE

    table, lm = shipped_landmarks
    x, y, z, _ = _poses(table, 10_000, 19)
    station, got = None, []
    for p in zip(x.tolist(), y.tolist(), z.tolist()):
        station = station_at(lm, p[0], station)  # the FMU's way: the station kept while x stays
        got.append(PointDistances(lm, *p, station).values())
    got = np.array(got)
    # the array rule: each station's row, the tips, kinks and sheet polyline over all its points at once
    q = y + 1j * z
    want = np.empty_like(got)
    for xs in np.unique(x):
        at = x == xs
        row = lm.packed_at(xs)
        want[at, 0] = np.abs(q[at, None] - row[None, :2]).min(axis=1)
        want[at, 1] = np.abs(q[at, None] - row[None, 2:4]).min(axis=1) if lm.has_kink else NO_KINK_DISTANCE_M
        sheet = row[4:]
        want[at, 2] = polyline_distance(q[at], sheet, _centre_skip(sheet.shape[0]))
        n = sheet.shape[0]
        halves = (sheet[n // 2 :].tolist(), sheet[n - n // 2 - 1 :: -1].tolist())
        want[at, 3] = [sheet_height(abs(b), c, halves[int(b < 0.0)]) for b, c in zip(y[at].tolist(), z[at].tolist())]
    allowed = np.maximum(4 * np.spacing(np.abs(want)), PARITY_RELATIVE * table.span_m)
    assert np.all(np.abs(got - want) <= allowed)
