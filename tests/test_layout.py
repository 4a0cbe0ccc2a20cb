"""The package's shape holds: one declaration of each FMU's variables, every reader agreeing with it;
the runtime room numpy only; no command line outside the CLI; the public API importable; style.
"""

import ast
import importlib
import inspect
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import aarwake
from aarwake.runtime import variables as declared

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "aarwake"

#: the single-point FMU's contract as docs/conventions.md (and the project's CONVENTIONS) fix it:
#: name -> (causality, type, unit); value references are the project's own and checked below
CONVENTION = {
    "x": ("input", "Real", "m"),
    "y": ("input", "Real", "m"),
    "z": ("input", "Real", "m"),
    "phi": ("input", "Real", "rad"),
    "theta": ("input", "Real", "rad"),
    "psi": ("input", "Real", "rad"),
    "V_tanker": ("parameter", "Real", "m/s"),
    "table": ("parameter", "String", None),
    "u_w": ("output", "Real", "m/s"),
    "v_w": ("output", "Real", "m/s"),
    "w_w": ("output", "Real", "m/s"),
    "p_w": ("output", "Real", "rad/s"),
    "p2_w": ("output", "Real", "rad/s"),
    "q_w": ("output", "Real", "rad/s"),
    "r_w": ("output", "Real", "rad/s"),
    "r2_w": ("output", "Real", "rad/s"),
    "u_wT": ("output", "Real", "m/s"),
    "v_wT": ("output", "Real", "m/s"),
    "w_wT": ("output", "Real", "m/s"),
    "in_table": ("output", "Boolean", None),
}


def test_the_declaration_meets_the_convention():
    seen = {v.name: (v.causality, v.type, v.unit) for v in declared.SINGLE_POINT_VARIABLES}
    for name, expected in CONVENTION.items():
        assert seen.get(name) == expected, name
    assert len({v.name for v in declared.SINGLE_POINT_VARIABLES}) == len(declared.SINGLE_POINT_VARIABLES)
    for v in declared.SINGLE_POINT_VARIABLES:
        assert v.description, v.name
        if v.causality in ("input", "parameter"):
            assert v.start is not None or v.start_from is not None, f"{v.name} has no start"


def _markdown_rows(text, first_header):
    """The rows (lists of cells) of the Markdown table whose header starts with ``first_header``."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"| {first_header} |"))
    rows = []
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        rows.append([cell.strip() for cell in line.strip("|").split("|")])
    return rows


def test_docs_fmu_variable_table_is_the_declaration():
    rows = _markdown_rows((ROOT / "docs" / "fmu.md").read_text(), "name | value reference")
    table = [(r[0].strip("`"), int(r[1]), r[2], r[3]) for r in rows]
    expected = [
        (v.name, vr, v.causality, v.type + (f", {v.unit}" if v.unit else ""))
        for vr, v in enumerate(declared.SINGLE_POINT_VARIABLES)
    ]
    assert table == expected


def test_readme_variable_table_is_the_declaration():
    rows = _markdown_rows((ROOT / "README.md").read_text(), "name | causality")
    by_name = {v.name: v for v in declared.SINGLE_POINT_VARIABLES}
    listed = []
    for names, causality, unit, _ in rows:
        for name in re.findall(r"`(\w+)`", names):
            v = by_name[name]
            assert (causality, unit) == (v.causality, v.unit or ""), name
            listed.append(name)
    assert sorted(listed) == sorted(by_name)


def test_the_loads_guides_variable_table_is_the_declaration():
    rows = _markdown_rows((ROOT / "docs" / "fmu_loads.md").read_text(), "name | causality")
    by_name = {v.name: v for v in declared.LOADS_VARIABLES}
    listed = []
    for names, causality, type_unit, _ in rows:
        for name in re.findall(r"`(\w+)`", names):
            v = by_name[name]
            assert (causality, type_unit) == (v.causality, v.type + (f", {v.unit}" if v.unit else "")), name
            listed.append(name)
    assert sorted(listed) == sorted(by_name)


def test_the_fmu_is_built_from_the_declaration(small_table, tmp_path):
    from fmpy import read_model_description

    from aarwake.fmus.build import build_fmu

    fmu = build_fmu(small_table, tmp_path / "AARWake.fmu")
    md = read_model_description(str(fmu))
    assert [(v.name, v.valueReference, v.causality, v.type, v.unit, v.description) for v in md.modelVariables] == [
        (v.name, vr, v.causality, v.type, v.unit, v.description) for vr, v in enumerate(declared.SINGLE_POINT_VARIABLES)
    ]


def _imports(path):
    tree = ast.parse(path.read_text())
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {(0, alias.name) for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            found.add((node.level, node.module or ""))
    return found


def test_the_runtime_imports_numpy_the_standard_library_and_itself_only():
    allowed = set(sys.stdlib_module_names) | {"numpy"}
    for path in sorted((PACKAGE / "runtime").glob("*.py")):
        for level, module in _imports(path):
            if level == 0:
                assert module.split(".")[0] in allowed, f"{path.name} imports {module}"
            else:
                assert level == 1, f"{path.name} imports from outside the runtime ({'.' * level}{module})"


def test_no_library_module_has_a_command_line():
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.relative_to(PACKAGE).parts[0] == "cli":  # the command line's own package
            continue
        tree = ast.parse(path.read_text())
        assert (0, "argparse") not in _imports(path), f"{path.relative_to(ROOT)} imports argparse"
        names = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
        assert "main" not in names, f"{path.relative_to(ROOT)} defines main()"
        assert "__main__" not in path.read_text(), f"{path.relative_to(ROOT)} runs as a script"


def test_every_module_says_its_job():
    for path in sorted(PACKAGE.rglob("*.py")):
        doc = ast.get_docstring(ast.parse(path.read_text()))
        assert doc and doc.strip(), f"{path.relative_to(ROOT)} has no module docstring"


@pytest.mark.parametrize("name", sorted(set(aarwake.__all__) - {"__version__"}))
def test_the_public_api_is_the_packages_own_documented_objects(name):
    """Each name of ``aarwake.__all__`` is a class or function the package defines (not a
    re-export of numpy's or a placeholder), documented, and found where its module says."""
    obj = getattr(aarwake, name)
    assert inspect.isclass(obj) or inspect.isfunction(obj), f"aarwake.{name} is a {type(obj).__name__}"
    assert obj.__module__.split(".")[0] == "aarwake", f"aarwake.{name} comes from {obj.__module__}"
    assert getattr(importlib.import_module(obj.__module__), obj.__name__) is obj, f"aarwake.{name}"
    assert inspect.getdoc(obj), f"aarwake.{name} has no docstring"


def test_the_version_is_the_installed_distributions():
    from importlib.metadata import version

    assert aarwake.__version__ == version("aarwake")


def test_importing_the_package_and_its_runtime_loads_no_numba():
    code = (
        "import sys, aarwake, aarwake.runtime.table, aarwake.runtime.single_point, aarwake.runtime.variables; "
        "aarwake.load_table; aarwake.single_point; "
        "print('numba' in sys.modules, 'scipy' in sys.modules, 'matplotlib' in sys.modules)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert done.stdout.split() == ["False", "False", "False"]


@pytest.mark.skipif(
    shutil.which("ruff") is None and not (Path(sys.executable).parent / "ruff").exists(),
    reason="ruff is in the test extra; install it with pip install -e '.[test]'",
)
def test_ruff_check_and_format_pass():
    """The linter and the formatter the project configures in pyproject.toml find nothing to change."""
    ruff = shutil.which("ruff") or str(Path(sys.executable).parent / "ruff")
    for command in (["check", "."], ["format", "--check", "."]):
        done = subprocess.run([ruff, *command], capture_output=True, text=True, cwd=ROOT)
        assert done.returncode == 0, f"ruff {' '.join(command)}:\n" + done.stdout + done.stderr
