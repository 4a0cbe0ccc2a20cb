"""The example C host (examples/c_host/aarwake_c_host.c) runs the native loads FMU: no Python.

The host is compiled (warnings are errors) with the FMU's own sources/ headers, runs
``loads N`` on an unzipped AARWakeLoadsNative.fmu of the Tornado, and prints the 15 loads after
N steps; they are aarwake/runtime/loads.py's at the trajectory's last pose and rates (the host's
formulas, restated here) to the 6 significant figures printed. The single-point modes refuse the
loads FMU, and ``loads`` the single-point FMU, with a message naming the mode to use.
"""

from __future__ import annotations

import math
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

from aarwake.fly.master import native_build_possible
from aarwake.fmus.cbuild import compiler_command
from aarwake.receiver.loads_model import receiver_lattice
from aarwake.receiver.model import Receiver, flight_condition
from aarwake.runtime.loads import LOADS_OUTPUTS, VelocityLookup, wake_increments
from aarwake.runtime.table import load_table
from aarwake.shipped import default_receiver_path, default_table_path

HOST = Path(__file__).resolve().parent.parent / "examples" / "c_host" / "aarwake_c_host.c"

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not native_build_possible(), reason="no C compiler for the native loads FMU and the host"),
]


def host_pose(i):
    """The host's trajectory at step i of 0.01 s (x, y, z, phi, theta, psi; p, q, r): its formulas."""
    t = 1e-2 * i
    pose = (
        -44.55 + 5.0 * math.sin(0.05 * t),
        15.0 * math.sin(0.2 * t),
        3.0 + 2.0 * math.cos(0.13 * t),
        0.3 * math.sin(0.7 * t),
        0.05 * math.sin(0.3 * t),
        0.1 * math.cos(0.4 * t),
    )
    return pose, (0.21 * math.cos(0.7 * t), 0.015 * math.cos(0.3 * t), -0.04 * math.sin(0.4 * t))


@pytest.fixture(scope="module")
def unzipped(tmp_path_factory, native_loads_fmu):
    work = tmp_path_factory.mktemp("c_host_loads")
    fmu = native_loads_fmu("tornado", 2)  # default_receiver_path() in default_table_path(): the shared build
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(work / "fmu")
    exe = work / "aarwake_c_host"
    subprocess.run(
        [*compiler_command(), "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-I", str(work / "fmu" / "sources")]
        + [str(HOST), "-o", str(exe), "-ldl", "-lpthread", "-lm"],
        check=True,
    )
    return exe, work / "fmu"


def test_the_example_host_runs_the_loads_fmu(unzipped):
    exe, folder = unzipped
    n = 500
    done = subprocess.run([str(exe), str(folder), "loads", str(n)], capture_output=True, text=True, timeout=120, env={})
    assert done.returncode == 0, done.stdout + done.stderr
    words = done.stdout.split()
    assert words[:4] == ["after", str(n), "steps:", "in_table"]
    printed = dict(zip(words[5::2], (float(v) for v in words[6::2])))
    assert list(printed) == list(LOADS_OUTPUTS)
    table = load_table(default_table_path())
    condition = flight_condition(table)
    lattice = receiver_lattice(Receiver.from_file(default_receiver_path(), condition.mach))
    pose, rates = host_pose(n)
    ref, inside = wake_increments(
        lattice, VelocityLookup(table), pose[:3], *pose[3:], rates, table.V_ref_mps, float(table.meta["rho_kgpm3"])
    )
    assert words[4] == str(int(inside))
    got = np.array([printed[name] for name in LOADS_OUTPUTS])
    # %.6g: within half a unit of the 6th digit
    assert np.all(np.abs(got - np.asarray(ref)) <= 5e-6 * np.abs(np.asarray(ref)) + 1e-300)


def test_the_modes_name_the_fmu_they_are_for(unzipped):
    exe, folder = unzipped
    done = subprocess.run([str(exe), str(folder), "run", "10"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 1 and "its mode is 'loads N'" in done.stderr
