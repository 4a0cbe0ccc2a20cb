"""Every script in examples/ runs as a user would run it (a subprocess), at small settings.

Each example takes ``--table`` so that the tests hand it a small horseshoe table in tmp_path;
an example missing from SMALL_SETTINGS runs with no arguments (on the shipped table).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))

#: example file name -> (arguments, a line its output must contain); {table} and {out} are filled in
SMALL_SETTINGS = {
    "fmpy_traverse.py": (["--table", "{table}", "--rows", "3"], "lateral traverse"),
    # on the shipped table: the loads FMU needs the table's Mach number and density, which the stand-in lacks
    "fmpy_loads.py": (["--rows", "3"], "the FMU's coefficients equal aarwake.runtime.loads"),
    # the example itself fails unless libcosim's outputs equal the package's to 1e-9
    "libcosim_cosim.py": (
        ["--table", "{table}", "--points", "3"],
        "largest difference from aarwake.runtime.single_point",
    ),
    "plot_wake.py": (["--table", "{table}", "--out-dir", "{out}"], "vertical_profile.png"),
    "single_point_in_python.py": (["--table", "{table}"], "gives the same numbers"),
}


def test_the_examples_are_there():
    names = {p.name for p in EXAMPLES}
    assert {"libcosim_cosim.py", "plot_wake.py", "single_point_in_python.py"} <= names


def _needs(script):
    """The optional packages an example imports (libcosimpy is absent on Python 3.10)."""
    return [m for m in ("libcosimpy",) if f"from {m}" in script.read_text() or f"import {m}" in script.read_text()]


#: examples that draw many figures, build a loads FMU or fly a JSBSim receiver (several seconds each)
SLOW = {"plot_wake.py", "fly_release.py", "fmpy_loads.py"}


@pytest.mark.parametrize(
    "script",
    [pytest.param(p, marks=[pytest.mark.slow] if p.name in SLOW else []) for p in EXAMPLES],
    ids=lambda p: p.name,
)
def test_example_runs(script, small_table, tmp_path):
    for module in _needs(script):
        pytest.importorskip(module)
    args, expected = SMALL_SETTINGS.get(script.name, ([], ""))
    args = [a.format(table=small_table, out=tmp_path / "out") for a in args]
    proc = subprocess.run(
        [sys.executable, str(script), *args], cwd=tmp_path, capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, f"{script.name} failed:\n{proc.stdout}\n{proc.stderr}"
    assert expected in proc.stdout
    assert "Traceback" not in proc.stderr


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_has_a_docstring_and_help(script):
    for module in _needs(script):
        pytest.importorskip(module)
    proc = subprocess.run([sys.executable, str(script), "--help"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and "usage:" in proc.stdout
    assert script.read_text().lstrip().startswith('"""')
