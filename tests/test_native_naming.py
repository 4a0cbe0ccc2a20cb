"""The native FMU's table-naming warning (fmu_src/native/aarwake_naming.c) against naming.py's rule.

The rule (a file named ``<stem>_m<1000 M>_cl<1000 CL>`` states a flight condition) is held to
``aarwake.runtime.naming.name_disagreement`` through a harness compiled here from the FMU's own
sources (tests/c/aw_table_harness.c), and the warning at initialization to the pythonfmu FMU's
(the same facts). The harness's ``peek`` also shows the refusal of a ``.npz`` at instantiation;
its ``crc`` holds the C CRC-32 of the tables to zlib's and its ``log`` shows that a silenced
warning is recorded (the call returns Warning) but never formatted.
"""

from __future__ import annotations

import shutil
import subprocess
import zipfile
import zlib
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("fmpy")

from aarwake.files import save_table  # noqa: E402
from aarwake.fmus import native  # noqa: E402
from aarwake.fmus.build import build_fmu  # noqa: E402
from aarwake.runtime.naming import name_disagreement  # noqa: E402
from aarwake.runtime.table import load_table  # noqa: E402
from parity import assert_same_facts  # noqa: E402
from test_native_fmu import Slave, sample_points  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
HARNESS_SOURCE = ROOT / "tests" / "c" / "aw_table_harness.c"
pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler 'cc' on PATH")


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("native_naming")


@pytest.fixture(scope="module")
def tiny(work, small_table):
    """The stand-in table with M 0.544 and CL 0.335 in its meta, under the name that states them."""
    table = load_table(small_table)
    table.meta.update(mach=0.544, CL=0.335)
    return save_table(table, work / "tiny_m0544_cl0335.npz")


@pytest.fixture(scope="module")
def native_fmu(work, tiny):
    return native.build_native_fmu(tiny, work / "AARWakeNative.fmu")


@pytest.fixture(scope="module")
def python_fmu(work, tiny):
    return build_fmu(tiny, work / "AARWake.fmu")


@pytest.fixture(scope="module")
def harness(native_fmu, work):
    """tests/c/aw_table_harness.c compiled with the FMU's own sources/ (the generated headers included)."""
    src = work / "unzipped"
    with zipfile.ZipFile(native_fmu) as zf:
        zf.extractall(src)
    exe = work / "aw_table_harness"
    c_files = [str(p) for p in sorted((src / "sources").glob("*.c")) if p.name != "aarwake_fmi2.c"]
    subprocess.run(
        ["cc", "-std=c99", "-O1", "-g", "-Wall", "-Wextra", "-Werror", "-pthread"]
        + [f"-I{src / 'sources'}", "-o", str(exe), str(HARNESS_SOURCE), *c_files, "-lm"],
        check=True,
        capture_output=True,
        text=True,
    )
    return exe


def _warnings(fmu, points, name="named", **parameters):
    s = Slave(fmu, name).start(points[0], **parameters)
    for k, p in enumerate(points):
        s.step(p, 0.5 * k, 0.5)
    s.close()
    return [m for status, m in s.logs if status == 1]


def test_the_naming_rule_is_naming_pys(harness):
    names = [
        "vc10_m0544_cl0335.npz",
        "vc10_m0600_cl0335.npz",
        "vc10_m0544_cl0400.awt",
        "VC10_M0544_CL0400.NPZ",
        "t_m0544_cl0336",
        "t_m0544_cl0335.npz.bak",
        "t_m544_cl0335.npz",
        "t_m0544_cl03350.npz",
        "m0544_cl0335.npz",
        "x_m0545_cl0335.awt",
        "a_m0000_cl9999.npz",
    ]
    conditions = [(0.544, 0.335), (0.5445, 0.3355), (0.5435, 0.3345), (0.6, 0.1), (float("nan"), 0.3)]
    said = 0
    for name in names:
        for mach, CL in conditions:
            done = subprocess.run([str(harness), "name", name, repr(mach), repr(CL)], capture_output=True, text=True)
            expected = name_disagreement(name, {"mach": mach, "CL": CL}) if mach == mach else None
            assert done.stdout.strip() == (expected or ""), (name, mach, CL)
            said += expected is not None
    assert said > 5  # the rule spoke, and was held to Python's, more than a few times


def test_peek_refuses_a_npz_naming_the_command_that_converts_it(harness, tiny, work):
    done = subprocess.run([str(harness), "peek", str(tiny)], capture_output=True, text=True)
    assert done.returncode == 2
    assert str(tiny) in done.stdout and f"'aarwake export-table {tiny} -o TABLE.awt'" in done.stdout
    awt = native.export_table(tiny, work / "peek.awt")
    done = subprocess.run([str(harness), "peek", str(awt)], capture_output=True, text=True, check=True)
    table = load_table(tiny)
    assert [float(v) for v in done.stdout.split()] == [table.V_ref_mps, table.span_m]


def test_a_misnamed_table_warns_at_initialization_as_the_pythonfmu_fmu(native_fmu, python_fmu, tiny, work):
    table = load_table(tiny)
    mach, CL = float(table.meta["mach"]), float(table.meta["CL"])
    misnamed = work / f"tiny_m{round(1000 * mach) + 56:04d}_cl{round(1000 * CL):04d}.npz"
    shutil.copy(tiny, misnamed)
    awt = native.export_table(misnamed)
    points = sample_points(table, 5, seed=27)
    ours = [w for w in _warnings(native_fmu, points, table=str(awt)) if "its file name" in w]
    theirs = [w for w in _warnings(python_fmu, points, table=str(misnamed)) if "its file name" in w]
    assert len(ours) == 1 and f"{awt.name} says M {(round(1000 * mach) + 56) / 1000:.3f}" in ours[0], ours
    assert_same_facts(
        [
            w.replace("AARWakeNative", "AARWake").replace(str(awt), str(misnamed)).replace(awt.name, misnamed.name)
            for w in ours
        ],
        theirs,
    )
    assert not [w for w in _warnings(native_fmu, points, table=str(native.export_table(tiny))) if "its file name" in w]


@pytest.mark.slow  # two builds of a table of its own; the other naming tests stay in the fast tier
def test_the_embedded_table_is_checked_under_the_name_it_was_built_from(tiny, work):
    table = load_table(tiny)
    misnamed = work / f"embedded_m{round(1000 * float(table.meta['mach'])):04d}_cl0999.npz"
    shutil.copy(tiny, misnamed)
    fmus = {
        "native": native.build_native_fmu(misnamed, work / "misnamed" / "AARWakeNative.fmu"),
        "python": build_fmu(misnamed, work / "misnamed" / "AARWake.fmu"),
    }
    points = sample_points(table, 5, seed=28)
    warned = {name: [w for w in _warnings(fmu, points) if "its file name" in w] for name, fmu in fmus.items()}
    assert len(warned["native"]) == 1 and f"{misnamed.name} says M" in warned["native"][0]
    assert "resources/wake_table.awt" in warned["native"][0]
    # the same facts, the embedded file's own name aside (wake_table.npz and wake_table.awt)
    ours = warned["native"][0].replace("AARWakeNative", "AARWake").replace(".awt:", ".npz:").split("resources/")[1]
    assert_same_facts([ours], [warned["python"][0].split("resources/")[1]])
    assert np.isfinite(float(table.meta["CL"]))


@pytest.mark.parametrize("size", [0, 1, 7, 8, 9, 63, 1000, 4099])
def test_the_c_crc32_is_zlibs_at_every_length_and_split(harness, work, size):
    data = bytes((37 * k + 11) % 256 for k in range(size))
    path = work / f"crc_{size}.bin"
    path.write_bytes(data)
    cut = size // 3
    done = subprocess.run([str(harness), "crc", str(path), str(cut)], capture_output=True, text=True, check=True)
    assert done.stdout.split() == [str(zlib.crc32(data))] * 2


def test_a_silenced_warning_is_recorded_but_never_formatted(harness):
    # the harness hands aw_logf an argument that crashes the formatting: silenced, it must not be touched
    done = subprocess.run([str(harness), "log"], capture_output=True, text=True, timeout=30)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == [
        "silenced: sent 0, worst 1",
        "sent 1 logStatusWarning a warning 7",
        "enabled: sent 1, worst 1",
    ]
