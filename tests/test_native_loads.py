"""The native receiver-loads model (C) against the package's loads model, without FMI.

The C model (fmu_src/native/aarwake_loads_model_lattice.c, its reader aarwake_loads_model_read.c) is
held to aarwake/runtime/loads.py, the pythonfmu AARWakeLoads FMU's one implementation, through a
harness compiled here from the model's own sources (tests/c/aw_loads_harness.c), at 10,000 states
per receiver within the parity rule (max(4 ulp, 1e-12 of each output's scale): forces q S_ref,
moments q S_ref b_ref, coefficients 1); the lattice file holds the runtime's arrays; broken
lattices are refused naming the file; instances share nothing they write; valgrind's run is marked
sanitizer. The FMU itself: tests/test_native_loads_fmu.py.
"""

from __future__ import annotations

import shutil
import struct
import subprocess
from pathlib import Path

import numpy as np
import pytest

from aarwake.fmus import awl, native, native_loads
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
def table_awt(shipped_awt):
    return shipped_awt(False)  # the shipped table without landmarks, shared by the session


def write_lattices(shipped, folder):
    """name -> (the .awl file written in folder, the runtime's ReceiverLattice) of both receivers."""
    mach = flight_condition(shipped).mach
    out = {}
    for name, toml in RECEIVERS.items():
        path = folder / f"{name}.awl"
        native_loads.write_lattice_resource(toml, shipped, path)
        out[name] = (path, receiver_lattice(Receiver.from_file(toml, mach)))
    return out


@pytest.fixture(scope="module")
def lattices(receiver_lattices):
    return receiver_lattices  # write_lattices of the shipped table, once per session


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


# the Tornado's 10,000 states stay in the fast tier; the C-130's (seconds more of the same check) are slow
@pytest.mark.parametrize("receiver", [pytest.param("c130", marks=pytest.mark.slow), "tornado"])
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
    assert np.array_equal(got["points_B_m"].reshape(3, k), lattice.points_B_m.T)
    assert np.array_equal(got["force_index"].reshape(n, 3), lattice.force_index)
    # the response through its mirror transforms: the circulations, and the loads of the induced velocity
    rng = np.random.default_rng(5)
    b = rng.normal(0.0, 10.0, n)  # normal onsets, m/s
    n_plus, m_plus = got["n_plus"], got["m_plus"]
    assert 0 < n_plus < n  # the receiver is mirror-symmetric: two blocks
    onset = (got["onset_coef"].reshape(n, 2) * b[got["onset_index"].reshape(n, 2)]).sum(axis=1)
    blocks = got["response_T"].reshape(n, 3 * n)
    y = np.concatenate(
        [blocks[:n_plus, : n_plus + m_plus].T @ onset[:n_plus], blocks[n_plus:, n_plus + m_plus :].T @ onset[n_plus:]]
    )
    response = (got["response_coef"].reshape(3 * n, 2) * y[got["response_index"].reshape(3 * n, 2)]).sum(axis=1)
    gamma = lattice.solve @ b
    assert np.abs(response[:n] - gamma).max() < 1e-13 * np.abs(gamma).max()
    induced = (lattice.bound_influence @ gamma).reshape(n, 3)
    bound = lattice.loads_matrix.reshape(9, n, 3, 3)[:, :, 1, :]
    want = np.einsum("rpc,pc->r", bound, induced * gamma[:, None])
    across = response[n:].reshape(n, 2) * gamma[:, None]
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


def test_a_lattice_without_the_mirror_symmetry_is_stepped_whole(
    harness, lattices, shipped, table_awt, work, monkeypatch
):
    """A receiver that is not mirror-symmetric (here: the symmetry not looked for) gets one block, n_plus = n,
    and the same loads within the parity rule."""
    _, lattice = lattices["tornado"]
    monkeypatch.setattr(awl, "mirror_map", lambda lattice: None)
    path = work / "whole.awl"
    native_loads.write_lattice_resource(RECEIVERS["tornado"], shipped, path)
    assert awl.read_lattice(path)["n_plus"] == lattice.n
    V, rho = shipped.V_ref_mps, float(shipped.meta["rho_kgpm3"])
    rows = states(shipped, 400, seed=9)
    ref, _ = runtime_rows(lattice, shipped, rows, V, rho)
    got, _ = harness_rows(harness, table_awt, path, rows, V, rho)
    qS = 0.5 * rho * V * V * lattice.meta["S_ref_m2"]
    assert_outputs_agree(LOADS_VARIABLES, got, ref, V, shipped.span_m, qS, lattice.meta["b_ref_m"])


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
