"""The native receiver-loads FMU (AARWakeLoadsNative) against the package's loads model.

The C model (fmu_src/native/aarwake_loads_model_lattice.c) is held to aarwake/runtime/loads.py, the
pythonfmu AARWakeLoads FMU's one implementation, through a harness compiled here from the model's
own sources (tests/c/aw_loads_harness.c: no FMI), at 10,000 states per receiver within the parity
rule (max(4 ulp, 1e-12 of each output's scale): forces q S_ref, moments q S_ref b_ref,
coefficients 1); the FMU itself through fmpy: its model description is the declaration's, it
validates and simulates, a NaN input is discarded as in the single-point native FMU, broken
tables and lattice resources are refused naming the file. The tests that need a compiler skip
without one; valgrind's are marked sanitizer.
"""

from __future__ import annotations

import math
import shutil
import struct
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from aarwake.fmus import awl, awt, native, native_loads
from aarwake.receiver.loads_model import receiver_lattice
from aarwake.receiver.model import Receiver, flight_condition
from aarwake.runtime import variables as declared
from aarwake.runtime.frames import dcm_one
from aarwake.runtime.loads import LOADS_OUTPUTS, VelocityLookup, _onset_work, lattice_loads, wake_increments
from aarwake.runtime.table import load_table
from aarwake.shipped import default_table_path
from parity import assert_outputs_agree

ROOT = Path(__file__).resolve().parent.parent
HARNESS = ROOT / "tests" / "c" / "aw_loads_harness.c"
RECEIVERS = {"tornado": ROOT / "aarwake/aircraft/tornado.toml", "c130": ROOT / "aarwake/aircraft/c130.toml"}
VARIABLES = declared.variables_of(declared.LOADS_MODEL)
LOADS_VARIABLES = [v for v in VARIABLES if v.name in LOADS_OUTPUTS]
pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler 'cc' on PATH")


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("native_loads")


@pytest.fixture(scope="module")
def shipped():
    return load_table(default_table_path())


@pytest.fixture(scope="module")
def table_awt(shipped, work):
    return awt.write_binary_table(shipped, work / "wake_table.awt", landmarks=False)


@pytest.fixture(scope="module")
def lattices(shipped, work):
    """name -> (the .awl file, the runtime's ReceiverLattice) of both receivers."""
    mach = flight_condition(shipped).mach
    out = {}
    for name, toml in RECEIVERS.items():
        path = work / f"{name}.awl"
        native_loads.write_lattice_resource(toml, shipped, path)
        out[name] = (path, receiver_lattice(Receiver.from_file(toml, mach)))
    return out


@pytest.fixture(scope="module")
def harness(shipped, work):
    """tests/c/aw_loads_harness.c compiled with the model's sources and generated headers."""
    header = native.variables_header(
        VARIABLES, shipped.meta, "test", model_identifier=native_loads.LOADS_NATIVE_MODEL_IDENTIFIER
    )
    src = native_loads.stage_model_sources(work / "src", shipped, header)
    exe = work / "aw_loads_harness"
    c_files = [str(src / name) for name in native_loads.MODEL_SOURCES if name.endswith(".c")]
    subprocess.run(
        ["cc", "-std=c99", "-O2", "-g", "-Wall", "-Wextra", "-Werror", f"-I{src}", "-o", str(exe), str(HARNESS)]
        + c_files
        + ["-lm"],
        check=True,
        capture_output=True,
        text=True,
    )
    return exe


def states(table, n, seed):
    """n states (x y z phi theta psi p q r), in runs of 20 steps along a smooth path (the kept cells) from
    a start inside the grid, near the wake's vortices, or partly or wholly outside the grid."""
    rng = np.random.default_rng(seed)
    lo, hi = np.array([b[0] for b in table.bounds_m]), np.array([b[1] for b in table.bounds_m])
    seg = table.segments_m
    mids = seg.mean(axis=1)
    near = seg[np.all((mids >= lo) & (mids <= hi), axis=1)]
    rows = []
    while len(rows) < n:
        kind = rng.choice(3, p=[0.4, 0.35, 0.25])
        if kind == 0:
            start = lo + (hi - lo) * rng.random(3)
        elif kind == 1:
            s = near[rng.integers(near.shape[0])]
            start = s[0] + rng.random() * (s[1] - s[0]) + rng.normal(0.0, 1.0, 3)
        else:
            start = lo - 0.2 * (hi - lo) + 1.4 * (hi - lo) * rng.random(3)
        attitude = rng.uniform(-0.6, 0.6, 3)
        rates = rng.uniform(-0.3, 0.3, 3)
        velocity = rng.normal(0.0, 2.0, 3)  # m/s relative to the tanker
        for k in range(20):
            t = 0.01 * k
            rows.append([*(start + velocity * t), *(attitude + rates * t), *rates])
    return np.array(rows[:n])


def runtime_rows(lattice, table, rows, V, rho):
    """loads.py's wake_increments along ``rows`` with one VelocityLookup (its kept cells, as the FMU's)."""
    lookup = VelocityLookup(table)
    out, inside = [], []
    for s in rows:
        values, ins = wake_increments(lattice, lookup, s[:3], s[3], s[4], s[5], s[6:9], V, rho)
        out.append(values)
        inside.append(ins)
    return np.array(out), np.array(inside)


def harness_rows(harness, table_path, lattice_path, rows, V, rho):
    text = "".join(" ".join(repr(float(v)) for v in (*s, V, rho)) + "\n" for s in rows)
    done = subprocess.run(
        [str(harness), "eval", str(table_path), str(lattice_path)], input=text, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    got = np.array([[float(v) for v in line.split()] for line in done.stdout.splitlines()])
    assert got.shape == (len(rows), len(LOADS_OUTPUTS) + 1)
    return got[:, :-1], got[:, -1] == 1


@pytest.mark.parametrize("receiver", sorted(RECEIVERS))
def test_the_c_model_agrees_with_the_runtime_at_10000_states(receiver, harness, lattices, shipped, table_awt):
    """Every output within the parity rule, in_table equal, inside, near and outside the grid, rates non-zero."""
    path, lattice = lattices[receiver]
    V, rho = shipped.V_ref_mps, float(shipped.meta["rho_kgpm3"])
    rows = states(shipped, 10_000, seed=len(receiver))
    ref, ref_inside = runtime_rows(lattice, shipped, rows, V, rho)
    got, got_inside = harness_rows(harness, table_awt, path, rows, V, rho)
    qS = 0.5 * rho * V * V * lattice.meta["S_ref_m2"]
    worst = assert_outputs_agree(LOADS_VARIABLES, got, ref, V, shipped.span_m, qS, lattice.meta["b_ref_m"])
    assert np.array_equal(got_inside, ref_inside)
    assert 0.2 < ref_inside.mean() < 0.9  # the states do lie inside and outside the grid
    assert np.abs(ref[:, 2]).max() > 1e-3 * qS  # and the wake's loads are not small there
    print(receiver, {name: f"{w:.1e}" for name, w in worst.items()})


def test_the_lattice_file_holds_the_runtimes_arrays_and_loads_form(lattices):
    """The .awl arrays are the runtime's (transposed as the layout says); the induced velocity across the
    bound legs gives the loads of all of it; the no-wake form gives lattice_loads' without the wake."""
    path, lattice = lattices["tornado"]
    got = awl.read_lattice(path)
    n, k = lattice.n, lattice.points_B_m.shape[0]
    assert (got["n_panels"], got["n_points"]) == (n, k)
    response = got["response_T"].reshape(n, 3 * n).T
    assert np.array_equal(response[:n], lattice.solve)
    assert np.array_equal(got["points_B_m"].reshape(3, k), lattice.points_B_m.T)
    assert np.array_equal(got["force_index"].reshape(n, 3), lattice.force_index)
    rng = np.random.default_rng(5)
    b = rng.normal(0.0, 10.0, n)  # normal onsets, m/s
    gamma = lattice.solve @ b
    induced = (lattice.bound_influence @ gamma).reshape(n, 3)
    bound = lattice.loads_matrix.reshape(9, n, 3, 3)[:, :, 1, :]
    want = np.einsum("rpc,pc->r", bound, induced * gamma[:, None])
    across = (response[n:] @ b).reshape(n, 2) * gamma[:, None]
    loads = got["loads_matrix"].reshape(6, 11 * n)[:, 9 * n :] @ across.reshape(-1)
    assert np.abs(loads - want[:6]).max() < 1e-12 * np.abs(want).max()
    kinds = np.array(awl.SURFACES + ("",))[got["surface"]]
    assert np.array_equal(kinds, lattice.surface_kind) and set(kinds) == set(awl.SURFACES)
    # without the wake, at an attitude and rates
    L, V, omega = dcm_one(0.1, 0.05, -0.2), 179.0, np.array([0.1, -0.2, 0.05])
    work, onset = _onset_work(lattice, 1)
    onset[0] = -V * L[:, 0] + np.cross(lattice.points_B_m, omega)
    direct = np.concatenate(lattice_loads(lattice, work, 1.0), axis=1)[0]
    s = np.concatenate([-V * L[:, 0], omega])
    form = np.einsum("a,rab,b->r", s, got["no_wake_form"].reshape(9, 6, 6), s)
    assert np.abs(form - direct).max() < 1e-14 * 0.5 * V * V * lattice.meta["S_ref_m2"]


def test_the_c_readers_offsets_and_arrays_are_generated_from_the_one_layout():
    text = awl.layout_header()
    for name, at in awl.HEADER_OFFSETS.items():
        assert f"#define AW_AWL_AT_{name} {at}\n" in text
    for name, ctype, _, _ in awl.BODY_ARRAYS:
        assert f"X({name}, {ctype}," in text


def damaged(path, out, how):
    data = bytearray(Path(path).read_bytes())
    if how == "flipped":
        data[len(data) // 2] ^= 0x10
    elif how == "truncated":
        data = data[: len(data) - 100]
    elif how == "magic":
        data[:8] = b"NOTALATT"
    elif how == "panels":
        struct.pack_into("<I", data, awl.HEADER_OFFSETS["n_panels"], 10**6)
    Path(out).write_bytes(bytes(data))
    return out


@pytest.mark.parametrize(
    "how, words",
    [
        ("flipped", "damaged: its CRC-32"),
        ("truncated", "truncated"),
        ("magic", "not an aarwake binary lattice"),
        ("panels", "panels"),
        ("missing", "cannot open it"),
    ],
)
def test_a_broken_lattice_is_refused_naming_the_file(how, words, harness, lattices, work):
    bad = work / f"bad_{how}.awl"
    if how != "missing":
        damaged(lattices["tornado"][0], bad, how)
    done = subprocess.run([str(harness), "load", str(bad)], capture_output=True, text=True)
    assert done.returncode == 2
    assert f"receiver lattice {bad}:" in done.stdout and words in done.stdout, done.stdout


def test_twenty_instances_of_two_receivers_share_nothing_they_write(harness, lattices, table_awt):
    """20 instances alternating Tornado and C-130, stepped in turn: each gives a lone instance's numbers."""
    done = subprocess.run(
        [str(harness), "instances", str(table_awt), str(lattices["tornado"][0]), str(lattices["c130"][0]), "20"],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stdout + done.stderr


@pytest.mark.sanitizer
@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
def test_valgrind_memcheck_is_clean_over_a_short_run(harness, lattices, shipped, table_awt):
    rows = states(shipped, 60, seed=3)
    text = "".join(" ".join(repr(float(v)) for v in (*s, 179.0, 0.9)) + "\n" for s in rows)
    done = subprocess.run(
        ["valgrind", "--error-exitcode=9", "--leak-check=full", "--errors-for-leak-kinds=definite,indirect", "-q"]
        + [str(harness), "eval", str(table_awt), str(lattices["c130"][0])],
        input=text,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert len(done.stdout.splitlines()) == len(rows)


# ---------------------------------------------------------------------- the FMU
pytest.importorskip("fmpy")
from test_native_fmu import Slave as PointSlave  # noqa: E402

INPUTS = ("x", "y", "z", "phi", "theta", "psi", "p", "q", "r")


@pytest.fixture(scope="module")
def tornado_fmu(work):
    return native_loads.build_native_loads_fmu(RECEIVERS["tornado"], output_path=work / "AARWakeLoadsNative.fmu")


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


def test_the_distances_are_the_single_point_native_fmus(tornado_fmu, shipped, work):
    point = native.build_native_fmu(output_path=work / "AARWakeNative.fmu")
    cg = [-40.0, 5.0, 2.0]
    a = Slave(tornado_fmu).start(cg + [0.0] * 6)
    b = PointSlave(point).start(cg + [0.0] * 3)  # the single point's inputs
    names = declared.LANDMARK_OUTPUTS
    got = a.fmu.getReal([a.vr[n] for n in names])
    assert got == b.fmu.getReal([b.vr[n] for n in names]) and got[0] > 0
    a.close()
    b.close()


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
def test_twenty_fmu_instances_of_two_receivers_in_one_process(tornado_fmu, unzipped, shipped, lattices, work):
    """10 Tornado and 10 C-130 instances through fmpy, stepped in turn along one path: every instance of a
    receiver gives the same numbers, and those are the runtime's."""
    c130 = native_loads.build_native_loads_fmu(RECEIVERS["c130"], output_path=work / "c130" / "AARWakeLoadsNative.fmu")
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
def tornado_fmu3(work):
    return native_loads.build_native_loads_fmu(
        RECEIVERS["tornado"], output_path=work / "fmi3" / "AARWakeLoadsNative.fmu", fmi_version=3
    )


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
