"""The revisions of benchmarks/compare_commits.py and what runs in them.

A revision is a checkout: this working tree as it is, another folder, or a git revision put in a
temporary ``git worktree add --detach``. Everything runs in a subprocess of its own with the
revision's root first on ``sys.path`` and refuses to run if ``aarwake`` comes from anywhere else;
it hands over to an entry point that stays stable while modules move (``build_fmu.py``,
``aarwake.cli.main``, ``aarwake.runtime.variables`` for the declared output scales).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

#: the --after (or --before) that names the working tree this script is in, as it is
WORKTREE = "WORKTREE"
#: run in the revision's root: import aarwake from there or refuse, then hand over to a stable entry point
PRELUDE_CODE = """\
import os, sys
root = os.path.realpath(sys.argv[1])
sys.path.insert(0, root)
import aarwake
where = os.path.realpath(aarwake.__file__)
print("aarwake imported from", where, flush=True)
if not where.startswith(root + os.sep):
    sys.exit("refusing: aarwake imported from %s, not from %s" % (where, root))
"""
BUILD_FMU_CODE = (
    PRELUDE_CODE
    + """\
import runpy
sys.argv = ["build_fmu.py"] + sys.argv[2:]
runpy.run_path(os.path.join(root, "build_fmu.py"), run_name="__main__")
"""
)
CLI_CODE = (
    PRELUDE_CODE
    + """\
from aarwake.cli import main
sys.exit(main(sys.argv[2:]))
"""
)
#: the per-output scales the revision declares beside its variables, if any, written as JSON to argv[2]
#: the per-output scales the revision declares beside its variables, for each FMU of the JSON spec argv[3]
#: (the flight's V_mps and span_m; per FMU its kind and, for a loads FMU, the receiver's qS_N and b_ref_m):
#: a number, or a name its parity_scale(variable, V_mps, span_m[, qS_N, b_ref_m]) turns into one
SCALES_CODE = (
    PRELUDE_CODE
    + """\
import dataclasses, inspect, json, numbers
spec = json.loads(sys.argv[3])
found = {"fmus": {}, "ignored": [], "errors": []}
try:
    import aarwake.runtime.variables as declared
except ImportError as exc:
    declared = None
    found["errors"].append("aarwake.runtime.variables: %s" % exc)
def usable(value):
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and value > 0
if declared is not None:
    tables = {k: v for k, v in vars(declared).items() if "SCALE" in k.upper() and isinstance(v, dict)}
    size = getattr(declared, "parity_scale", None)
    takes = set(inspect.signature(size).parameters) if callable(size) else set()
    for key, fmu in spec["fmus"].items():
        attr = {"single": "SINGLE_POINT_MODEL", "loads": "LOADS_MODEL"}[fmu["kind"]]
        try:
            variables = declared.variables_of(getattr(declared, attr))
        except Exception as exc:
            found["errors"].append("%s: %s" % (attr, exc))
            continue
        scales = {}
        for var in variables:
            fields = {f.name for f in dataclasses.fields(var)} if dataclasses.is_dataclass(var) else set()
            for field in sorted(f for f in fields | {"parity_scale"} if "scale" in f and hasattr(var, f)):
                value = getattr(var, field)
                if usable(value):
                    scales[var.name] = [field, float(value)]
                elif value is not None and callable(size) and spec["V_mps"] and spec["span_m"]:
                    extra = {k: fmu[k] for k in ("qS_N", "b_ref_m") if k in takes and fmu.get(k)}
                    try:
                        number = size(var, spec["V_mps"], spec["span_m"], **extra)
                    except Exception as exc:
                        found["ignored"].append("%s: %s.%s = %r: %s" % (key, var.name, field, value, exc))
                        continue
                    if usable(number):
                        scales[var.name] = ["%s %s" % (field, value), float(number)]
                elif value is not None:
                    found["ignored"].append("%s: %s.%s = %r (not a positive number)" % (key, var.name, field, value))
            for table_name, table in tables.items():
                if var.name not in scales and usable(table.get(var.name)):
                    scales[var.name] = [table_name, float(table[var.name])]
        found["fmus"][key] = scales
with open(sys.argv[2], "w") as fh:
    json.dump(found, fh)
"""
)


class SetupError(Exception):
    """A revision could not be checked out or a stage could not run."""


# ----------------------------------------------------------------------------- revisions
class Revision:
    """One side of the comparison: a folder holding a checkout, and how to describe it."""

    def __init__(self, label: str, root: Path, commit: str, note: str, temporary: bool):
        self.label, self.root, self.commit, self.note, self.temporary = label, root, commit, note, temporary

    def describe(self) -> str:
        return f"{self.label}: {self.commit[:12]} {self.note} ({self.root})"


def git(repo: Path, *args: str) -> str:
    done = subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True)
    if done.returncode != 0:
        raise SetupError(f"git {' '.join(args)}: {done.stderr.strip()}")
    return done.stdout.strip()


def checkout(repo: Path, label: str, spec: str, tmp: Path, created: list) -> Revision:
    """A Revision for ``spec``: WORKTREE (this checkout as is), an existing folder, or a git revision."""
    if spec == WORKTREE or Path(spec).is_dir():
        root = repo if spec == WORKTREE else Path(spec).resolve()
        root = Path(git(root, "rev-parse", "--show-toplevel"))
        commit = git(root, "rev-parse", "HEAD")
        dirty = git(root, "status", "--porcelain", "--untracked-files=no")
        note = "working tree" + (" with uncommitted changes" if dirty else ", clean")
        return Revision(label, root, commit, note, temporary=False)
    commit = git(repo, "rev-parse", "--verify", f"{spec}^{{commit}}")
    root = tmp / f"wt-{label}"
    created.append(root)
    git(repo, "worktree", "add", "--detach", str(root), commit)
    subject = git(repo, "log", "-1", "--format=%s", commit)
    return Revision(label, root, commit, f"({spec}: {subject[:60]})", temporary=True)


def remove_worktrees(repo: Path, created: list) -> None:
    for root in created:
        subprocess.run(
            ["git", "-C", str(repo), "worktree", "remove", "--force", str(root)], capture_output=True, text=True
        )
        shutil.rmtree(root, ignore_errors=True)
    if created:
        subprocess.run(["git", "-C", str(repo), "worktree", "prune"], capture_output=True, text=True)


def run_stage(title: str, argv: list, cwd: Path, log: Path, python_path: Path | None = None) -> float:
    """Run one subprocess, output to ``log``; one progress line with the elapsed seconds. Returns them."""
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    env.pop("PYTHONPATH", None)
    if python_path is not None:
        env["PYTHONPATH"] = str(python_path)  # for any process the stage starts itself
    print(f"  {title} ...", end="", flush=True)
    t0 = time.perf_counter()
    with open(log, "w") as fh:
        done = subprocess.run(argv, cwd=cwd, stdout=fh, stderr=subprocess.STDOUT, env=env)
    elapsed = time.perf_counter() - t0
    print(f" {elapsed:.1f} s" + ("" if done.returncode == 0 else f"  FAILED (exit {done.returncode})"), flush=True)
    if done.returncode != 0:
        tail = "".join(log.read_text(errors="replace").splitlines(keepends=True)[-15:])
        raise SetupError(f"{title} failed (exit {done.returncode}); end of {log.name}:\n{tail}")
    return elapsed


def in_revision(rev: Revision, code: str, *args) -> list:
    return [sys.executable, "-c", code, str(rev.root), *map(str, args)]


def declared_scales(rev: Revision, work: Path, spec: dict) -> dict:
    """FMU name -> {output: (scale, where it is declared)} from ``rev``'s variables.py (see SCALES_CODE)."""
    out = work / "declared_scales.json"
    argv = in_revision(rev, SCALES_CODE, out, json.dumps(spec))
    run_stage(f"{rev.label}: declared output scales", argv, rev.root, work / "scales.log")
    found = json.loads(out.read_text())
    for line in found["errors"] + found["ignored"]:
        print(f"    {line}")
    scales = {
        key: {name: (value, f"declared {field}") for name, (field, value) in per.items()}
        for key, per in found["fmus"].items()
    }
    for key in spec["fmus"]:
        n = len(scales.get(key, {}))
        print(
            f"    {key}: {n} outputs with a declared scale"
            + ("" if n else " (none: each output's scale is its max |value| over the before run)")
        )
    return scales


def last_line(exc: Exception) -> str:
    return [ln for ln in str(exc).splitlines() if ln.strip()][-1].strip()[:100]
