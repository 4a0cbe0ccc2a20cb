"""The native (C) single-point FMU: held to the Python one, valid FMI 2.0, never crashing its host.

Parity is against ``aarwake.runtime.single_point.single_point_floats`` and the landmark functions
(``aarwake.runtime.landmarks.distances_point``, ``untrusted_reason``: what the pythonfmu FMU runs
every step) at 10,000 points through a plain C host, and against the pythonfmu FMU itself
through fmpy on a subset and a traverse, by the parity rule (max(4 ulp, 1e-12 x each output's
scale declared in aarwake/runtime/variables.py; tests/parity.py); log messages are held to the
same facts, not the same bytes. The C host (examples/c_host/aarwake_c_host.c) is compiled here
with cc; the tests that need a compiler, cmake or valgrind skip, saying so, without one.
"""

from __future__ import annotations

import importlib.util
import math
import re
import os
import shutil
import shlex
import struct
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import (  # noqa: E402
    FMU2Slave,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2LastSuccessfulTime,
    fmi2Terminated,
)
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from aarwake.fmus import awt, cbuild, native  # noqa: E402
from parity import assert_outputs_agree, assert_same_facts  # noqa: E402
from test_fmu_packaging import assert_packaged  # noqa: E402
from aarwake.errors import FmuBuildError  # noqa: E402
from aarwake.fmus.build import build_fmu  # noqa: E402
from aarwake.fmus.drive import input_signals, simulate  # noqa: E402
from aarwake.tanker.horseshoe import horseshoe_table  # noqa: E402
from aarwake.runtime import variables as declared  # noqa: E402
from aarwake.runtime.landmarks import distances_point, untrusted_reason  # noqa: E402
from aarwake.runtime.trust_regions import RULE  # noqa: E402
from aarwake.tanker.landmarks import table_landmarks  # noqa: E402
from aarwake.runtime.single_point import POINT_OUTPUTS, single_point_floats  # noqa: E402
from aarwake.runtime.table import load_table  # noqa: E402
from aarwake.shipped import default_table_path  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
HOST_SOURCE = ROOT / "examples" / "c_host" / "aarwake_c_host.c"
VARIABLES = declared.variables_of(declared.SINGLE_POINT_MODEL)
REAL_OUTPUTS = declared.names(VARIABLES, "output", "Real")
REAL_OUTPUT_VARIABLES = tuple(v for v in VARIABLES if v.name in REAL_OUTPUTS)
INPUTS = declared.names(VARIABLES, "input")
needs_cc = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler 'cc' on PATH")
needs_cmake = pytest.mark.skipif(cbuild.cmake_executable() is None, reason="cmake is not installed")
needs_nm = pytest.mark.skipif(shutil.which("nm") is None, reason="no nm to list the binary's symbols")


# ---------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("native")


@pytest.fixture(scope="module")
def table_path(work):
    """The shipped table when it is there (the parity that matters), else the horseshoe stand-in."""
    if default_table_path().is_file():
        return default_table_path()
    return horseshoe_table(work / "horseshoe.npz") and work / "horseshoe.npz"


@pytest.fixture(scope="module")
def table(table_path):
    return load_table(table_path)


@pytest.fixture(scope="module")
def landmarks(table):
    """The table's landmarks as both builds embed them."""
    return table_landmarks(table)


@pytest.fixture(scope="module")
def native_fmu(work, table_path, native_point_fmu):
    if shutil.which("cc") is None:
        pytest.skip("no C compiler 'cc' on PATH: the native FMU cannot be built")
    if table_path == default_table_path():
        return native_point_fmu(2)  # the session's shared build
    return native.build_native_fmu(table_path, work / "AARWakeNative.fmu")


@pytest.fixture(scope="module")
def python_fmu(work, table_path, pythonfmu_fmu):
    if table_path == default_table_path():
        return pythonfmu_fmu
    return build_fmu(table_path, work / "AARWake.fmu")


@pytest.fixture(scope="module")
def unzipped(native_fmu, work):
    folder = work / "unzipped"
    with zipfile.ZipFile(native_fmu) as zf:
        zf.extractall(folder)
    return folder


def compile_program(exe, sources, unzipped, libraries):
    """Compile a C program against the unzipped FMU's headers (warnings are errors); returns exe."""
    subprocess.run(
        ["cc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{unzipped / 'sources'}", "-o", str(exe)]
        + [str(source) for source in sources]
        + libraries,
        check=True,
        capture_output=True,
        text=True,
    )
    return exe


@pytest.fixture(scope="module")
def host(unzipped, work):
    """The C host example, compiled against the FMU's own headers."""
    return compile_program(work / "aarwake_c_host", [HOST_SOURCE], unzipped, ["-ldl", "-lpthread", "-lm"])


@pytest.fixture(scope="module")
def bad_tables(work, table):
    """name -> a table file the native FMU must refuse, and a word its message must contain."""
    good = native.write_binary_table(table, work / "good.awt")
    data = good.read_bytes()
    out = {}

    def write(name, payload, word, seal=True):
        """The damaged file with its checksum made to match (seal), so that the check it is for is reached."""
        payload = bytearray(payload)
        if seal and len(payload) >= awt.HEADER_BYTES and payload.startswith(awt.TABLE_MAGIC):
            at = awt.HEADER_OFFSETS["checksum"]
            payload[at : at + 4] = awt.file_checksum(payload).to_bytes(4, "little")
        path = work / f"bad_{name}.awt"
        path.write_bytes(bytes(payload))
        out[name] = (path, word)

    write("truncated", data[: len(data) // 2], "truncated")
    write("header_only", data[:40], "truncated")
    misshaped = bytearray(data)
    at = awt.HEADER_OFFSETS
    misshaped[at["nx"] : at["nx"] + 4] = (table.shape[0] + 1).to_bytes(4, "little")
    write("misshaped", bytes(misshaped), "mis-shaped")
    nonfinite = bytearray(data)
    first_value = native.HEADER_BYTES + 8 * sum(table.shape)
    nonfinite[first_value : first_value + 4] = np.float32(np.nan).tobytes()
    write("nonfinite", bytes(nonfinite), "non-finite")
    write("not_a_table", b"just some text, no table here" * 10, "AARWAKET")
    old = bytearray(data)
    old[at["version"] : at["version"] + 4] = (1).to_bytes(4, "little")
    write("old_version", bytes(old), "format version 1")
    # a NaN tip-vortex centre in the landmark record (after the grid and the stations)
    back = native.read_binary_table(good)
    tip = first_value + back["vel"].nbytes + back["grad"].nbytes + 8 * back["landmark_x_m"].size
    bad_tip = bytearray(data)
    bad_tip[tip : tip + 8] = np.float64(np.nan).tobytes()
    write("nonfinite_landmark", bytes(bad_tip), "landmark record")
    # one bit of one tabulated value flipped: only the checksum sees it
    flipped = bytearray(data)
    flipped[first_value + 1] ^= 0x04
    write("bit_flipped", bytes(flipped), "checksum mismatch", seal=False)
    out["directory"] = (work, "is a directory")
    out["missing"] = (work / "no_such_table.awt", "cannot open")
    # the .npz itself: refused, with the command that converts it
    out["npz"] = (table.source, f"'aarwake export-table {table.source} -o TABLE.awt'")
    out["npz_embed"] = (table.source, f"'python build_fmu.py --native --table {table.source}'")
    return out


# ---------------------------------------------------------------------- helpers
class Slave:
    """An fmpy FMU2Slave whose logger keeps (status, message); loggingOn is true."""

    def __init__(self, fmu_path, name="wake", unzipped=None):
        self.md = read_model_description(str(fmu_path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.logs = []

        def logger(env, instance, status, category, message):
            self.logs.append((int(status), message.decode()))

        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=str(unzipped or extract(str(fmu_path))),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate(callbacks=self._callbacks, loggingOn=True)

    def start(self, inputs=None, **parameters):
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for name, value in parameters.items():
            if isinstance(value, str):
                self.fmu.setString([self.vr[name]], [value])
            else:
                self.fmu.setReal([self.vr[name]], [float(value)])
        if inputs is not None:
            self.fmu.setReal([self.vr[n] for n in INPUTS], [float(v) for v in inputs])
        self.fmu.exitInitializationMode()
        return self

    def step(self, inputs, t=0.0, h=0.01):
        self.fmu.setReal([self.vr[n] for n in INPUTS], [float(v) for v in inputs])
        self.fmu.doStep(t, h)
        return self.outputs()

    def outputs(self):
        reals = np.array(self.fmu.getReal([self.vr[n] for n in REAL_OUTPUTS]))
        return reals, bool(self.fmu.getBoolean([self.vr["in_table"]])[0])

    def trusted(self):
        return bool(self.fmu.getBoolean([self.vr["single_point_trusted"]])[0])

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def failed_initialization(fmu_path, table, name="bad"):
    """An instance given the ``table`` parameter whose exitInitializationMode must answer fmi2Error:
    the slave (now in the error state) and the errors it logged."""
    s = Slave(fmu_path, name)
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    s.fmu.setString([s.vr["table"]], [str(table)])
    with pytest.raises(FMICallException) as failed:
        s.fmu.exitInitializationMode()
    assert failed.value.status == 3  # fmi2Error
    return s, [m for status, m in s.logs if status == 3]


def sample_points(table, n, seed=10):
    """n positions and attitudes: inside the grid, outside it, near the vortex segments, on grid
    nodes and faces (cell edges), attitudes over +-pi."""
    rng = np.random.default_rng(seed)
    lo, hi = np.array([b[0] for b in table.bounds_m]), np.array([b[1] for b in table.bounds_m])
    kinds = rng.choice(4, n, p=[0.4, 0.2, 0.3, 0.1])
    pos = lo + (hi - lo) * rng.random((n, 3))
    outside = kinds == 1
    pos[outside] = lo - 0.3 * (hi - lo) + 1.6 * (hi - lo) * rng.random((outside.sum(), 3))
    near = np.flatnonzero(kinds == 2)
    seg = table.segments_m
    mids = seg.mean(axis=1)
    in_box = np.all((mids >= lo) & (mids <= hi), axis=1)
    if in_box.any():
        chosen = seg[in_box][rng.integers(0, in_box.sum(), near.size)]
        s = rng.random((near.size, 1))
        delta = float(table.meta.get("delta_m", 0.45))
        pos[near] = chosen[:, 0] + s * (chosen[:, 1] - chosen[:, 0]) + rng.normal(0.0, 2 * delta, (near.size, 3))
    on_grid = np.flatnonzero(kinds == 3)
    axes = (table.x_m, table.y_m, table.z_m)
    for k in range(3):
        pos[on_grid, k] = np.asarray(axes[k])[rng.integers(0, len(axes[k]), on_grid.size)]
    ang = rng.uniform(-np.pi, np.pi, (n, 3))
    ang[:5] = [
        [np.pi, -np.pi, np.pi],
        [-np.pi, np.pi / 2, 0.0],
        [0.0, -np.pi / 2, np.pi],
        [0.0, 0.0, 0.0],
        [1e-300, 0, 0],
    ]
    return np.column_stack([pos, ang])


def reference(table, points, V, landmarks=None, b_receiver=13.91, with_trusted=False):
    """The Python runtime's outputs at ``points``: single_point_floats, then the landmark distances
    (zeros without ``landmarks``, as the slave's), and in_table; with_trusted: also single_point_trusted."""
    rows, inside, trusted = [], [], []
    for x, y, z, phi, theta, psi in points:
        out, ins = single_point_floats(table, x, y, z, phi, theta, psi, V)
        dist = (0.0, 0.0, 0.0, 0.0) if landmarks is None else distances_point(landmarks, x, y, z)
        rows.append(list(out) + list(dist))
        inside.append(ins)
        trusted.append(landmarks is not None and untrusted_reason(RULE, landmarks, x, dist, b_receiver, ins) is None)
    if with_trusted:
        return np.array(rows), np.array(inside), np.array(trusted)
    return np.array(rows), np.array(inside)


def assert_parity(got, ref, got_inside, ref_inside, V_mps, span_m, variables=REAL_OUTPUT_VARIABLES):
    """Every output within the parity rule (its scale declared beside it, at V_mps and span_m); in_table
    equal. Returns each output's largest difference relative to its scale."""
    worst = assert_outputs_agree(variables, got, ref, V_mps, span_m)
    assert np.array_equal(got_inside, ref_inside)
    return worst


def run_host(host, unzipped, *args, stdin=None, timeout=300):
    return subprocess.run(
        [str(host), str(unzipped), *map(str, args)], input=stdin, capture_output=True, text=True, timeout=timeout
    )


def host_outputs(host, unzipped, points):
    done = run_host(host, unzipped, "stdin", stdin="".join(" ".join(repr(float(v)) for v in p) + "\n" for p in points))
    assert done.returncode == 0, done.stderr
    rows = np.array([[float(v) for v in line.split()] for line in done.stdout.splitlines()])
    assert rows.shape == (len(points), 3 + len(REAL_OUTPUTS))
    assert np.all((rows[:, 0] == 0) | (rows[:, 0] == 1))  # fmi2OK, or fmi2Warning for a step that warned
    return rows[:, 3:], rows[:, 1] == 1, rows[:, 2] == 1


# ---------------------------------------------------------------------- the FMU as a file
def test_validate_fmu_reports_nothing_and_the_variables_are_the_pythonfmu_fmus(native_fmu, python_fmu):
    assert validate_fmu(str(native_fmu)) == []
    ours, theirs = (ET.fromstring(zipfile.ZipFile(f).read("modelDescription.xml")) for f in (native_fmu, python_fmu))

    def variables(root):
        rows = []
        for sv in root.find("ModelVariables"):
            typed = sv[0]
            start = typed.get("start")
            if start is not None and typed.tag == "Real":
                start = float(start)
            rows.append(
                (
                    sv.get("name"),
                    sv.get("valueReference"),
                    sv.get("causality"),
                    sv.get("variability"),
                    typed.tag,
                    typed.get("unit"),
                    start,
                    sv.get("description") if sv.get("name") != "table" else None,
                )
            )
        return rows

    assert variables(ours) == variables(theirs)
    assert [v[0] for v in variables(ours)] == [v.name for v in VARIABLES]
    units = {u.get("name") for u in ours.find("UnitDefinitions")}
    assert units == set(declared.UNITS)
    listed = [f.get("name") for f in ours.find("CoSimulation").find("SourceFiles")]
    with zipfile.ZipFile(native_fmu) as zf:
        shipped_c = sorted(n[len("sources/") :] for n in zf.namelist() if n.startswith("sources/") and n.endswith(".c"))
    assert listed == shipped_c and "aarwake_fmi2.c" in listed


def test_both_fmus_are_zipped_with_modes_and_directory_entries(native_fmu, python_fmu):
    for fmu in (native_fmu, python_fmu):
        assert_packaged(fmu)


def test_generated_header_holds_the_declared_value_references(unzipped):
    header = (unzipped / "sources" / native.GENERATED_HEADER).read_text()
    found = {name: int(vr) for name, vr in re.findall(r"#define AW_VR_(\w+) (\d+)", header)}
    assert found == declared.value_references(VARIABLES)
    guid = read_model_description(str(unzipped)).guid
    assert f'#define AW_GUID "{guid}"' in header


@needs_cc
@pytest.mark.parametrize("with_cmake", [False, True])
def test_an_output_added_to_the_declaration_is_a_compile_error_not_a_misalignment(unzipped, table, work, with_cmake):
    if with_cmake and cbuild.cmake_executable() is None:
        pytest.skip("cmake is not installed")
    grown = list(VARIABLES)
    at = [v.name for v in grown].index("in_table")
    grown.insert(at, declared.Variable("d_tip", "output", "continuous", "Real", "m", "distance to the tip vortex, m"))
    src = work / f"grown_sources_{with_cmake}"
    shutil.copytree(unzipped / "sources", src)
    (src / native.GENERATED_HEADER).write_text(native.variables_header(tuple(grown), table.meta, "guid"))
    with pytest.raises(FmuBuildError, match="declared_real_outputs_differ_from_the_computed_ones"):
        native.compile_binary(src, work / "grown.so", cmake=with_cmake)


def test_the_c_readers_offsets_are_generated_from_the_one_layout(unzipped):
    header = (unzipped / "sources" / awt.LAYOUT_HEADER).read_text()
    assert header == awt.layout_header()
    found = {name: int(at) for name, at in re.findall(r"#define AW_AWT_AT_(\w+) (\d+)", header)}
    assert found == awt.HEADER_OFFSETS and set(found) == {name for name, _ in awt.HEADER_FIELDS}
    limits = {name: int(v) for name, v in re.findall(r"#define AW_AWT_(MAX_\w+) (\d+)u", header)}
    assert limits == awt.LIMITS
    # the reader takes every header field through the generated names, no offset typed in the C
    reader = (unzipped / "sources" / "aarwake_model.c").read_text()
    assert not re.search(r"rd_(?:u32|u64|f64)\(h \+ \d", reader)
    assert all(f"AW_AWT_AT_{name}" in reader for name in found if name != "magic")


def test_binary_table_holds_the_npz_values_exactly(table, landmarks, work):
    path = native.export_table(table.source, work / "exported.awt")
    back = native.read_binary_table(path)
    for key, arr in (("x", table.x_m), ("y", table.y_m), ("z", table.z_m), ("vel", table.vel), ("grad", table.grad)):
        assert back[key].dtype.itemsize == np.asarray(arr).dtype.itemsize or key in "xyz"
        assert np.array_equal(back[key].astype(float), np.asarray(arr, dtype=float)), key
    assert (back["V_ref_mps"], back["span_m"]) == (table.V_ref_mps, table.span_m)
    assert (back["mach"], back["CL"]) == (float(table.meta["mach"]), float(table.meta["CL"]))
    # the landmarks the pythonfmu build embeds, and the region rule, bit for bit
    for key, arr in (
        ("landmark_x_m", landmarks.x_m),
        ("landmark_tip_yz_m", landmarks.tip_yz_m),
        ("landmark_kink_yz_m", landmarks.kink_yz_m),
        ("landmark_sheet_yz_m", landmarks.sheet_yz_m),
    ):
        assert np.array_equal(back[key], arr, equal_nan=True), key
    for key in ("x_spans", "tip_radius_spans", "kink_radius_spans", "sheet_half_thickness_spans"):
        assert back[f"rule_{key}"].tolist() == list(RULE[key]), key
    assert back["span_ratio_limit"] == RULE["span_ratio_limit"] and back["no_landmarks_reason"] == ""


def test_export_table_command_line(table_path, work):
    from aarwake.cli import main

    out = work / "cli" / "t.awt"
    assert main(["export-table", str(table_path), "-o", str(out)]) == 0
    assert native.read_binary_table(out)["x"].size == len(load_table(table_path).x_m)
    assert main(["export-table", str(table_path), "-o", str(work / "cli" / "t.bin")]) == 2
    assert not (work / "cli" / "t.bin").exists()


# ---------------------------------------------------------------------- parity
@needs_cc
def test_parity_at_10000_points_through_the_c_host(host, unzipped, table, landmarks):
    points = sample_points(table, 10_000)
    got, got_inside, got_trusted = host_outputs(host, unzipped, points)
    ref, ref_inside, ref_trusted = reference(table, points, table.V_ref_mps, landmarks, with_trusted=True)
    assert 0 < ref_inside.sum() < len(points)  # both sides of the grid's box were visited
    assert 0 < ref_trusted.sum() < len(points)  # trusted and untrusted points both
    worst = assert_parity(got, ref, got_inside, ref_inside, table.V_ref_mps, table.span_m)
    assert np.array_equal(got_trusted, ref_trusted)
    print("largest difference / scale:", {k: f"{v:.2g}" for k, v in worst.items()})


def test_parity_with_the_pythonfmu_fmu_through_fmpy(native_fmu, python_fmu, table, landmarks):
    points = sample_points(table, 400, seed=3)
    # mostly near the wake one span behind: many excursions into and out of the untrusted regions
    near = np.random.default_rng(4).normal(0.0, 1.0, (200, 3)) * [8.0, 10.0, 3.0] + [-table.span_m, 8.0, 1.0]
    points[::2, :3] = near
    rows = {}
    for name, fmu in (("native", native_fmu), ("python", python_fmu)):
        s = Slave(fmu, "wake").start(points[0], V_tanker=151.5, b_receiver=11.0)
        # times like 100.0 and 0.30000000000000004: the warnings state them to 6 significant figures
        outs = []
        for k, p in enumerate(points):
            outs.append(s.step(p, 2.5 * k + 0.1 * (k % 3), 2.5) + (s.trusted(),))
        rows[name] = (
            np.array([o[0] for o in outs]),
            np.array([o[1] for o in outs]),
            s.logs,
            np.array([o[2] for o in outs]),
        )
        s.close()
    assert_parity(rows["native"][0], rows["python"][0], rows["native"][1], rows["python"][1], 151.5, table.span_m)
    assert np.array_equal(rows["native"][3], rows["python"][3])
    ref, _, trusted = reference(table, points, 151.5, landmarks, b_receiver=11.0, with_trusted=True)
    assert_parity(rows["native"][0], ref, rows["native"][1], rows["python"][1], 151.5, table.span_m)
    assert np.array_equal(rows["native"][3], trusted) and 0 < trusted.sum() < len(trusted)
    # every warning the same, at the same steps: V_tanker = 151.5 m/s more than 10 percent from V_ref
    # (at initialization), one per excursion out of the grid, one per excursion into an untrusted region
    warnings = {name: [m for status, m in rows[name][2] if status == 1] for name in rows}
    assert_same_facts([w.replace("AARWakeNative", "AARWake") for w in warnings["native"]], warnings["python"])
    inside = rows["python"][1]
    excursions = int(np.sum(~inside[1:] & inside[:-1])) + int(not inside[0])
    untrusted = int(np.sum(~trusted[1:] & trusted[:-1])) + int(not trusted[0])
    grid = [w for w in warnings["python"] if "outside the table's grid" in w]
    regions = [w for w in warnings["python"] if "the single-point model is not trusted here" in w]
    assert len(grid) == excursions > 0 and len(regions) == untrusted > 1
    assert sum("V_tanker = 151.5 m/s is 0.848 times" in w for w in warnings["python"]) == 1
    assert len(warnings["python"]) == len(grid) + len(regions) + 1


def test_traverse_by_simulate_fmu_equals_the_pythonfmu_fmu(native_fmu, python_fmu, table):
    b = table.span_m
    y_lo, y_hi = table.bounds_m[1]
    t = np.arange(401) * 0.01
    signals = input_signals(t, x_m=-b, y_m=np.linspace(1.1 * y_lo, 1.1 * y_hi, t.size), z_m=4.0, phi_rad=0.2)
    ours, theirs = simulate(native_fmu, signals, 0.01), simulate(python_fmu, signals, 0.01)
    got = np.column_stack([ours[n] for n in REAL_OUTPUTS])
    ref = np.column_stack([theirs[n] for n in REAL_OUTPUTS])
    assert_parity(got, ref, ours["in_table"], theirs["in_table"], table.V_ref_mps, table.span_m)
    assert ours["in_table"].any() and not ours["in_table"].all()


def test_libcosim_runs_it_and_matches_fmpy(native_fmu, table):
    pytest.importorskip("libcosimpy")
    spec = importlib.util.spec_from_file_location("libcosim_example", ROOT / "examples" / "libcosim_cosim.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    b = table.span_m
    y = np.linspace(-0.6 * b, 0.6 * b, 9)
    out = example.traverse(native_fmu, -b, y, 3.0)
    s = Slave(native_fmu, "fmpy").start([-b, y[0], 3.0, 0, 0, 0])
    for k, yk in enumerate(y):
        reals, inside = s.step([-b, yk, 3.0, 0, 0, 0], 0.1 * k, 0.1)
        assert np.array_equal(reals[: len(POINT_OUTPUTS)], [out[n][k] for n in POINT_OUTPUTS])
        assert inside == out["in_table"][k]
    s.close()


# ---------------------------------------------------------------------- building from sources/
DOCS_BUILD = ROOT / "docs" / "native_build.md"
BINARY = Path("binaries") / cbuild.platform_folder() / (native.NATIVE_MODEL_IDENTIFIER + cbuild.shared_suffix())


def docs_commands(program):
    """The shell lines of docs/native_build.md's code blocks that run ``program``, split as a shell would."""
    lines, inside = [], False
    for line in DOCS_BUILD.read_text().splitlines():
        if line.startswith("```"):
            inside = not inside
        elif inside and line.split("#")[0].strip().startswith(program + " "):
            lines.append(shlex.split(line.split("  #")[0]))
    return lines


def rebuilt_fmu(unzipped, work, name, commands):
    """The unzipped FMU copied, its binary removed and built again by ``commands`` (run in the copy's
    folder), zipped: (the .fmu, the copy's folder)."""
    folder = work / name
    shutil.copytree(unzipped, folder)
    (folder / BINARY).unlink()
    for command in commands:
        done = subprocess.run(command, cwd=folder, capture_output=True, text=True)
        assert done.returncode == 0, (command, done.stdout[-3000:], done.stderr[-3000:])
    shutil.rmtree(folder / "build", ignore_errors=True)
    fmu = work / f"{name}.fmu"
    with zipfile.ZipFile(fmu, "w") as zf:
        for path in sorted(folder.rglob("*")):
            if path.is_file():
                zf.write(path, path.relative_to(folder).as_posix())
    return fmu, folder


def assert_a_working_fmu(fmu, table, landmarks):
    assert validate_fmu(str(fmu)) == []
    points = sample_points(table, 300, seed=5)
    s = Slave(fmu, "rebuilt").start(points[0])
    outs = [s.step(p, 0.01 * k) for k, p in enumerate(points)]
    s.close()
    ref, inside = reference(table, points, table.V_ref_mps, landmarks)
    got = np.array([o[0] for o in outs])
    assert_parity(got, ref, np.array([o[1] for o in outs]), inside, table.V_ref_mps, table.span_m)


def symbols(binary, *options):
    return subprocess.run(["nm", "-D", *options, str(binary)], capture_output=True, text=True, check=True).stdout


def assert_links_libm(binary):
    """A binary calling libm (sin and cos become sincos, hypot) must name libm among its libraries."""
    undefined = {line.split()[-1].split("@")[0] for line in symbols(binary, "--undefined-only").splitlines()}
    assert undefined & {"sincos", "sin", "cos", "hypot"}, undefined
    needed = subprocess.run(["readelf", "-d", str(binary)], capture_output=True, text=True, check=True).stdout
    assert re.search(r"NEEDED.*\[libm\.so", needed), needed


def test_the_docs_build_commands_are_the_builds_own(unzipped):
    """docs/native_build.md's cmake commands and compiler line are those aarwake.fmus.cbuild runs."""
    assert docs_commands("cmake") == cbuild.cmake_commands("sources", "build", ".")
    (cc,) = docs_commands("cc")
    real = cbuild.compiler_line(unzipped / "sources", BINARY.as_posix(), ["cc"])
    assert cc == [arg.replace(str(unzipped / "sources"), "sources") for arg in real]
    assert sorted(a for a in cc if a.endswith(".c")) == [f"sources/{p.name}" for p in native_sources_c()]


def native_sources_c():
    return sorted(p for p in native.native_sources() if p.suffix == ".c")


@needs_cc
@pytest.mark.skipif(sys.platform != "linux", reason="the docs' commands are checked on Linux")
@pytest.mark.parametrize("program", ["cmake", "cc"])
def test_the_fmus_sources_build_by_the_docs_commands_into_a_working_fmu(unzipped, table, landmarks, work, program):
    """docs/native_build.md's cmake commands, and its one compiler call (where there is no cmake), run
    as written in the unzipped FMU's folder: a valid FMU within the parity rule, linked to libm."""
    if program == "cmake" and shutil.which("cmake") is None:
        pytest.skip("cmake is not on PATH")
    fmu, folder = rebuilt_fmu(unzipped, work, f"{program}_built", docs_commands(program))
    assert_a_working_fmu(fmu, table, landmarks)
    if shutil.which("readelf") and shutil.which("nm"):
        assert_links_libm(folder / BINARY)


@needs_cmake
@needs_nm
def test_a_prefixed_build_exports_only_prefixed_fmi_names(unzipped, work):
    options = ("-DAARWAKE_FUNCTION_PREFIX=AARWakeNative_",)
    commands = cbuild.cmake_commands("sources", "build", ".", options, cbuild.cmake_executable())
    _, folder = rebuilt_fmu(unzipped, work, "prefixed", commands)
    exported = set(symbols(folder / BINARY, "--defined-only").split())
    plain = set(symbols(unzipped / BINARY, "--defined-only").split())
    assert "fmi2DoStep" in plain and "AARWakeNative_fmi2DoStep" not in plain
    assert {"AARWakeNative_fmi2DoStep", "AARWakeNative_fmi2Instantiate", "AARWakeNative_fmi2GetReal"} <= exported
    assert not {name for name in exported if name.startswith("fmi2")}, exported


@pytest.fixture(scope="module")
def test_build(unzipped, work):
    """The unzipped FMU with a test build of its binary (cmake -DAARWAKE_TEST_HOOKS=ON: the shared-table counts)."""
    if cbuild.cmake_executable() is None:
        pytest.skip("cmake is not installed: no test build of the binary")
    options = ("-DAARWAKE_TEST_HOOKS=ON",)
    commands = cbuild.cmake_commands("sources", "build", ".", options, cbuild.cmake_executable())
    return rebuilt_fmu(unzipped, work, "test_build", commands)[1]


@needs_nm
def test_the_production_binary_exports_no_test_hook(unzipped, test_build):
    hook = "AARWakeNative_sharedTableCounts"
    assert hook not in symbols(unzipped / BINARY, "--defined-only").split()
    assert hook in symbols(test_build / BINARY, "--defined-only").split()


@needs_cc
def test_without_cmake_the_build_falls_back_to_the_compiler_call(table_path, table, landmarks, work, monkeypatch):
    monkeypatch.setattr(cbuild, "cmake_executable", lambda: None)
    fmu = native.build_native_fmu(table_path, work / "no_cmake" / "AARWakeNative.fmu")
    assert_a_working_fmu(fmu, table, landmarks)


# ---------------------------------------------------------------------- behaviour
def test_a_non_finite_input_is_discarded_with_the_reason_and_ends_the_run(native_fmu, table):
    s = Slave(native_fmu).start([-table.span_m, 1.0, 3.0, 0, 0, 0])
    before = s.step([-table.span_m, 2.0, 3.0, 0.1, 0, 0], 0.0)
    s.fmu.setReal([s.vr["y"], s.vr["psi"]], [math.nan, -math.inf])
    with pytest.raises(FMICallException) as discarded:
        s.fmu.doStep(0.01, 0.01)
    assert discarded.value.status == 2  # fmi2Discard
    assert s.outputs() == (pytest.approx(before[0], abs=0), before[1])
    assert s.logs[-1][0] == 2 and "non-finite input y = nan, psi = -inf" in s.logs[-1][1]
    # FMI 2.0's stepFailed: the slave says it cannot go on and where the last good step ended
    assert s.fmu.getBooleanStatus(fmi2Terminated) is True
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == 0.01
    for call in (lambda: s.fmu.doStep(0.01, 0.01), lambda: s.fmu.setReal([s.vr["y"]], [2.0])):
        with pytest.raises(FMICallException, match=r"status 3 \(error\)"):
            call()
    assert "not allowed in state step failed" in s.logs[-1][1]
    s.fmu.reset()  # and starts again
    s.start([-table.span_m, 1.0, 3.0, 0, 0, 0])
    assert s.step([-table.span_m, 2.0, 3.0, 0.1, 0, 0], 0.0)[0] == pytest.approx(before[0], abs=0)
    assert s.fmu.getBooleanStatus(fmi2Terminated) is False
    s.close()


@pytest.mark.parametrize("h", [0.0, -0.01, math.nan, math.inf])
def test_a_bad_step_size_is_discarded_with_the_reason_and_ends_the_run(native_fmu, table, h):
    s = Slave(native_fmu).start([-table.span_m, 1.0, 3.0, 0, 0, 0])
    with pytest.raises(FMICallException) as discarded:
        s.fmu.doStep(0.0, h)
    assert discarded.value.status == 2
    assert s.logs[-1][0] == 2 and "step size must be a finite number > 0 s" in s.logs[-1][1]
    assert s.fmu.getBooleanStatus(fmi2Terminated) is True and s.fmu.getRealStatus(fmi2LastSuccessfulTime) == 0.0
    s.close()  # fmi2Terminate is allowed in stepFailed


@pytest.mark.parametrize(
    "kind",
    [
        "truncated",
        "header_only",
        "misshaped",
        "nonfinite",
        "not_a_table",
        "old_version",
        "nonfinite_landmark",
        "bit_flipped",
        "directory",
        "missing",
        "npz",
        "npz_embed",
    ],
)
def test_a_bad_table_fails_initialization_naming_file_and_problem(native_fmu, bad_tables, kind):
    path, word = bad_tables[kind]
    s, errors = failed_initialization(native_fmu, path)
    assert len(errors) == 1 and str(path) in errors[0] and word in errors[0], errors
    with pytest.raises(FMICallException):  # the instance is in the error state now
        s.fmu.doStep(0.0, 0.01)
    s.fmu.freeInstance()


def test_a_converted_table_works_through_the_table_parameter(native_fmu, table, work):
    path = native.export_table(table.source, work / "param table.awt")  # a space: the path is used verbatim
    a = Slave(native_fmu, "param").start([-table.span_m, 3.0, 2.0, 0, 0, 0], table=str(path))
    b = Slave(native_fmu, "embedded").start([-table.span_m, 3.0, 2.0, 0, 0, 0])
    assert np.array_equal(a.outputs()[0], b.outputs()[0])
    a.close()
    b.close()


def test_a_table_without_landmarks_warns_gives_zeros_and_untrusted_as_the_pythonfmu_fmu(native_fmu, python_fmu, work):
    npz = horseshoe_table(work / "no_marched_wake.npz") and work / "no_marched_wake.npz"
    awt = native.export_table(npz)
    assert native.read_binary_table(awt)["no_landmarks_reason"].startswith(f"wake table {npz}:")
    table = load_table(npz)
    points = sample_points(table, 40, seed=7)
    got = {}
    for name, fmu, path in (("native", native_fmu, awt), ("python", python_fmu, npz)):
        s = Slave(fmu, "bare").start(points[0], table=str(path))
        outs = [s.step(p, 0.5 * k, 0.5) + (s.trusted(),) for k, p in enumerate(points)]
        got[name] = (
            np.array([o[0] for o in outs]),
            [o[1] for o in outs],
            [o[2] for o in outs],
            [m for status, m in s.logs if status == 1],
        )
        s.close()
    reals, inside, trusted, warnings = got["native"]
    assert np.all(reals[:, len(POINT_OUTPUTS) :] == 0.0) and not any(trusted)
    theirs = got["python"][0]
    assert np.all(theirs[:, len(POINT_OUTPUTS) :] == 0.0)
    assert_parity(reals, theirs, inside, got["python"][1], table.V_ref_mps, table.span_m)
    assert inside == got["python"][1] and trusted == got["python"][2] and 0 < sum(inside) < len(inside)
    assert_same_facts([w.replace("AARWakeNative", "AARWake") for w in warnings], got["python"][3])
    assert "the table has no wake landmarks, so single_point_trusted is false everywhere" in warnings[0]
    assert sum("not trusted here (the table has no wake landmarks;" in w for w in warnings) == 1


@pytest.mark.parametrize("span", [0.0, -13.91, math.nan, math.inf])
def test_a_bad_b_receiver_fails_initialization_with_a_message(native_fmu, table, span):
    s = Slave(native_fmu, "span")
    with pytest.raises(FMICallException) as failed:
        s.start([-table.span_m, 3.0, 2.0, 0, 0, 0], b_receiver=span)
    assert failed.value.status == 3  # fmi2Error, not fatal
    errors = [m for status, m in s.logs if status == 3]
    assert (
        len(errors) == 1 and "b_receiver must be the receiver's wing span, a positive finite length in m" in errors[0]
    )
    s.fmu.freeInstance()


def test_wrong_calls_are_errors_with_a_message_never_fatal(native_fmu):
    s = Slave(native_fmu, "calls")
    for call in (lambda: s.fmu.doStep(0.0, 0.01), lambda: s.fmu.getReal([6]), lambda: s.fmu.exitInitializationMode()):
        with pytest.raises(FMICallException, match=r"status 3 \(error\)"):
            call()
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    for call in (
        lambda: s.fmu.setReal([9999], [1.0]),
        lambda: s.fmu.setReal([s.vr["u_w"]], [1.0]),
        lambda: s.fmu.getInteger([0]),
        lambda: s.fmu.getFMUstate(),
        lambda: s.fmu.setRealInputDerivatives([0], [1], [0.0]),
        lambda: s.fmu.getDirectionalDerivative([6], [0], [1.0]),
    ):
        with pytest.raises(FMICallException, match=r"status 3 \(error\)"):
            call()
    s.fmu.exitInitializationMode()
    with pytest.raises(FMICallException, match=r"status 3 \(error\)"):
        s.fmu.setReal([s.vr["V_tanker"]], [100.0])  # a fixed parameter after initialization
    errors = [m for status, m in s.logs if status == 3]
    assert len(errors) == 10 and all(m.startswith("AARWakeNative 'calls': fmi2") for m in errors)
    assert "value reference 9999 is unknown" in errors[3]
    assert not [m for status, m in s.logs if status == 4]
    s.close()


# ---------------------------------------------------------------------- a plain C host
@needs_cc
def test_c_host_runs_it_and_exits_cleanly_20_of_20(host, unzipped):
    results = [run_host(host, unzipped, "run", 2000) for _ in range(20)]
    assert [r.returncode for r in results] == [0] * 20, [r.stderr for r in results if r.returncode]
    assert len({r.stdout for r in results}) == 1 and results[0].stdout.startswith("after 2000 steps: in_table 1")


@needs_cc
def test_threads_give_the_results_of_one_instance_alone(host, unzipped):
    # 4 threads, each making, stepping and freeing 3 instances one after the other, the even
    # threads' on the shared embedded table, the odd ones' on their own copy of its file
    done = run_host(host, unzipped, "threads", 4, 20000)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "4 threads x 3 instances x 20000 steps: identical to one instance alone" in done.stdout


@pytest.fixture(scope="module")
def other_folder(unzipped, work):
    """A copy of the unzipped FMU whose embedded table is another one (a horseshoe wake of another CL)."""
    folder = work / "other_folder"
    shutil.copytree(unzipped, folder)
    npz = work / "other_cl.npz"
    horseshoe_table(npz, CL=0.5)
    native.export_table(npz, folder / "resources" / "wake_table.awt")
    return folder


@needs_cc
def test_instances_on_the_embedded_table_share_one_copy_of_it(host, unzipped, test_build, other_folder):
    done = run_host(host, test_build, "share", 16, other_folder)
    assert done.returncode == 0, done.stdout + done.stderr
    # the test build's own counts: one copy for 16 instances, none left when they are freed; an
    # instance given the table's file as its parameter has a copy of its own, outside the count
    m = re.search(
        r"share 16: before: 0 copies, 0 users; 16 instances initialised: 1 copies, 16 users, resident memory grew "
        r"([0-9.]+) MB; with one on its own table: 1 copies, 16 users; half freed: 1 copies, 8 users; all freed: "
        r"0 copies, 0 users; 0 steps that differ from the own table's",
        done.stdout,
    )
    assert m, done.stdout
    # and the memory says so: 16 copies would be 16 x the table
    table_mb = (unzipped / "resources" / "wake_table.awt").stat().st_size / 1e6
    assert float(m[1]) < 3 * table_mb, (m[1], table_mb)
    # the same binary given another FMU folder's resources reads that folder's table, not the shared one
    other = re.search(
        r"other folder: 2 copies, 17 users; of 1000 steps 1000 equal its table's own copy's, (\d+) differ", done.stdout
    )
    assert other and int(other[1]) > 0, done.stdout


def test_a_bad_embedded_table_fails_each_initialization_and_is_not_kept(unzipped, native_fmu, bad_tables, work):
    folder = work / "bad_embedded"
    shutil.copytree(unzipped, folder)
    embedded = folder / "resources" / "wake_table.awt"
    shutil.copy(bad_tables["nonfinite"][0], embedded)  # a sound header: instantiation passes, loading fails
    for name in ("first", "second"):
        s = Slave(native_fmu, name, unzipped=folder)
        with pytest.raises(FMICallException) as failed:
            s.start([-44.55, 3.0, 2.0, 0, 0, 0])
        assert failed.value.status == 3
        errors = [m for status, m in s.logs if status == 3]
        assert len(errors) == 1 and str(embedded) in errors[0] and "'vel' has non-finite values" in errors[0], errors
        s.fmu.freeInstance()
    # repaired on disk, the next instance loads it (nothing of the bad one was kept)
    shutil.copy(unzipped / "resources" / "wake_table.awt", embedded)
    s = Slave(native_fmu, "repaired", unzipped=folder).start([-44.55, 3.0, 2.0, 0, 0, 0])
    assert s.outputs()[1]
    s.close()


def test_an_embedded_table_rewritten_on_disk_is_read_anew_while_the_old_copy_is_held(unzipped, native_fmu, work):
    """The same size and, put back, the same modification time: the shared copy must still not be reused."""
    folder = work / "rewritten_embedded"
    shutil.copytree(unzipped, folder)
    embedded = folder / "resources" / "wake_table.awt"
    point = [-44.55, 3.0, 2.0, 0.0, 0.0, 0.0]
    old = Slave(native_fmu, "old", unzipped=folder).start(point)
    before = old.outputs()[0]
    stat = embedded.stat()
    data = bytearray(embedded.read_bytes())
    n = struct.unpack_from("<3I", data, awt.HEADER_OFFSETS["nx"])
    start = awt.HEADER_BYTES + 8 * sum(n)
    vel = np.frombuffer(data, "<f4", count=3 * n[0] * n[1] * n[2], offset=start) * np.float32(2.0)
    data[start : start + vel.nbytes] = vel.astype("<f4").tobytes()
    at = awt.HEADER_OFFSETS["checksum"]
    data[at : at + 4] = awt.file_checksum(data).to_bytes(4, "little")  # a sound table, not a damaged one
    embedded.write_bytes(bytes(data))  # in place: the same inode and size
    os.utime(embedded, ns=(stat.st_atime_ns, stat.st_mtime_ns))  # and the same modification time
    new = Slave(native_fmu, "new", unzipped=folder).start(point)
    after = new.outputs()[0]
    assert np.allclose(after[:3], 2.0 * before[:3], rtol=1e-12)  # the rewritten file's wake, twice as strong
    assert np.array_equal(old.step(point)[0], before)  # the old instance keeps the copy it had
    old.close()
    new.close()


@needs_cc
def test_c_host_bad_calls_and_inputs_get_the_documented_answers(host, unzipped, bad_tables):
    done = run_host(host, unzipped, "abuse", bad_tables["truncated"][0])
    assert done.returncode == 0 and "0 unexpected answers" in done.stdout, done.stdout + done.stderr


@needs_cc
@pytest.mark.sanitizer
@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed: memcheck not run")
@pytest.mark.parametrize("mode", ["abuse", "share", "threads"])
def test_valgrind_memcheck_is_clean_with_no_leak(host, unzipped, test_build, bad_tables, other_folder, mode):
    args = {
        "abuse": ["abuse", str(bad_tables["misshaped"][0])],
        "share": ["share", "4", str(other_folder)],
        "threads": ["threads", "3", "300"],
    }[mode]
    done = subprocess.run(
        [
            "valgrind",
            "--tool=memcheck",
            "--leak-check=full",
            "--errors-for-leak-kinds=definite,indirect",
            "--error-exitcode=99",
            str(host),
            str(test_build if mode == "share" else unzipped),  # share mode reads the test build's counts
            *args,
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stdout + done.stderr[-3000:]
    assert "ERROR SUMMARY: 0 errors" in done.stderr
    assert re.search(r"definitely lost: 0 bytes|All heap blocks were freed", done.stderr), done.stderr[-2000:]


@needs_cc
@pytest.mark.sanitizer
@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed: helgrind not run")
@pytest.mark.parametrize("args", [["threads", "3", "200"], ["share", "4"]])
def test_helgrind_finds_no_race_in_the_shared_table(host, unzipped, test_build, args):
    """Instances made, stepped and freed on several threads at once: helgrind (valgrind's race
    detector) sees every access to the shared table's list under its mutex."""
    done = subprocess.run(
        [
            "valgrind",
            "--tool=helgrind",
            "--error-exitcode=99",
            str(host),
            str(test_build if args[0] == "share" else unzipped),
            *args,
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stdout + done.stderr[-3000:]
    assert "ERROR SUMMARY: 0 errors" in done.stderr


def test_a_missing_compiler_is_named(table_path, work, monkeypatch):
    monkeypatch.setenv("CC", str(work / "no-such-cc"))
    with pytest.raises(FmuBuildError, match="no C compiler: CC=.*no-such-cc.* was not found"):
        native.build_native_fmu(table_path, work / "never.fmu")
    assert not (work / "never.fmu").exists()


def test_a_percent_encoded_resource_uri_is_decoded_and_reset_starts_again(unzipped, native_fmu, work, table):
    odd = work / "a folder with space and %41"  # fmpy hands the FMU file:///...%20...%2541
    shutil.copytree(unzipped, odd)
    inputs = [-table.span_m, 5.0, 2.0, 0.1, 0.0, 0.0]
    s = Slave(native_fmu, "odd", unzipped=odd).start(inputs)
    first = s.outputs()
    s.fmu.reset()
    s.start(inputs, V_tanker=2 * table.V_ref_mps)
    again = s.outputs()
    n = len(POINT_OUTPUTS)  # the velocities and rates scale with V_tanker, the distances do not
    assert np.allclose(again[0][:n], 2 * first[0][:n], rtol=1e-14, atol=0) and again[1] == first[1]
    assert np.array_equal(again[0][n:], first[0][n:])
    s.close()


def test_info_describes_the_native_fmu_and_its_binary_table(native_fmu, table, capsys):
    from aarwake.cli import main

    assert main(["info", str(native_fmu)]) == 0
    out = capsys.readouterr().out
    nx, ny, nz = table.shape
    assert "fmpy.validate_fmu: no problems" in out
    assert f"resources/wake_table.awt (binary, float32): grid {nx} x {ny} x {nz}, V_ref {table.V_ref_mps:g} m/s" in out
    assert f"landmarks   {nx} stations, " in out or "landmarks   none (" in out


@pytest.mark.skipif(shutil.which("ldd") is None, reason="no ldd to list the binary's libraries")
def test_the_binary_needs_only_libc_and_libm(unzipped):
    listed = subprocess.run(
        ["ldd", str(unzipped / "binaries" / "linux64" / "AARWakeNative.so")], capture_output=True, text=True, check=True
    ).stdout
    libraries = {line.split()[0] for line in listed.splitlines() if line.strip()}
    # (libpthread: part of libc since glibc 2.34; the mutex of the shared table links it before)
    extra = {lib for lib in libraries if not re.match(r"(linux-vdso|libc\.|libm\.|libpthread\.|/lib.*/ld-linux)", lib)}
    assert not extra, extra
