#!/usr/bin/env python
"""Show that two revisions of aarwake compute the same numbers, to the project's parity tolerance.

Every compared number must satisfy ``|a - b| <= max(4 ulp(a), 1e-12 * scale)``: ``a`` the
before revision's value, ``b`` the after revision's, ``scale`` the quantity's scale, stated for
each quantity. The checks (``--checks``, default all):

1. ``fmu``: every FMU the project builds, each revision's ``build_fmu.py``: the single-point
   FMU (no options), the receiver-loads FMU of every receiver geometry file shipped in
   ``aarwake/aircraft/`` (``--receiver FILE``; a file with ``[[surfaces]]`` is a receiver, the
   tanker file is not) and the native FMU (``--native``). Each is driven with fmpy at N seeded
   random poses (``--points``), a third inside the table's grid, a third within 2 % of the
   grid's extent of one of its faces and a third outside (attitudes up to +-pi, pitch up to
   +-pi/2; the loads FMUs also with body rates p, q, r up to +-0.5 rad/s), one doStep per
   pose, every output compared. An output's scale is the ``parity_scale`` (any declared field
   whose name holds "scale") of the after revision's ``aarwake/runtime/variables.py`` when it
   declares one, else the largest |value| of that output over the before revision's poses;
2. ``study``: ``aarwake study -o DIR`` (the full default map): ``study.csv`` of the two runs
   (and ``span_ratio.csv``), and each run against its revision's committed
   ``docs/accuracy/study.csv``; a column's scale is its largest |value|;
3. ``regenerate``: ``aarwake regenerate -o PATH --quiet`` (default tanker): every array (scale:
   its largest |value|) and every numeric meta field (scale: its |value|); string fields that
   differ and meta keys the after revision adds are reported, not failed;
4. ``fly``: ``aarwake fly`` for the 18 cases (receivers f16 and A320, models none,
   single-point and loads, scenarios station, traverse and release; default duration), the
   histories (``flight.csv``) compared column by column (scale: the column's largest |value|).

Usage::

    python benchmarks/compare_commits.py [--before REV] [--after REV|PATH|WORKTREE]
        [--checks fmu,study,regenerate,fly] [--points 2000] [--json PATH] [--keep]

``--before`` defaults to b0730d1, ``--after`` to the working tree this script is run from, as
it is (uncommitted changes included). A revision is checked out into a temporary
``git worktree add --detach`` that is removed afterwards, also on failure or Ctrl-C. Each
revision is driven only through interfaces that stay stable while modules move: its
``build_fmu.py``, its ``aarwake.cli.main`` (``study``, ``regenerate``, ``fly``), fmpy and the
files they write; every run is a subprocess with the revision's root first on ``sys.path`` that
refuses to run if ``aarwake`` is imported from anywhere else. Each FMU is driven in its own
process (the two revisions' slave modules share names). Prints a table per check, then one
summary table (check, figure, largest difference / scale, tolerance, result); exits 0 if every
check passes, 1 if one fails, 2 on a usage or set-up error. docs/refactoring_check.md describes
the checks and the figures measured.
"""

from __future__ import annotations

import argparse
import csv
import datetime
import io
import json
import math
import os
import platform
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import tomllib
import zipfile
from pathlib import Path

import numpy as np

DEFAULT_BEFORE = "b0730d1"
WORKTREE = "WORKTREE"
ALL_CHECKS = ("fmu", "study", "regenerate", "fly")
ULPS = 4
REL_TOL = 1e-12
TOLERANCE = f"max({ULPS} ulp, {REL_TOL:g} scale)"
SPAN_M = 44.55  # the VC10's span b: the pose box if an FMU embeds no readable grid
NEAR_FRACTION = 0.02  # a "near" pose lies within this fraction of the grid's extent of a face
OUT_FRACTION = 0.5  # an "outside" pose lies up to this fraction of the extent beyond a face
RATE_MAX_RADPS = 0.5  # the loads FMUs' body rates p, q, r are drawn in +-this
TABLE_ARRAYS = ("x", "y", "z", "vel", "grad", "segments", "gamma")
#: csv columns left out of the comparison if present (run times differ from run to run)
TIMING_WORDS = ("time", "elapsed", "seconds", "wall")
FLY_AIRCRAFT = ("f16", "A320")
FLY_MODELS = ("none", "single-point", "loads")
FLY_SCENARIOS = ("station", "traverse", "release")

#: run in the revision's root: import aarwake from there or refuse, then hand over to a stable entry point
_PRELUDE = """\
import os, sys
root = os.path.realpath(sys.argv[1])
sys.path.insert(0, root)
import aarwake
where = os.path.realpath(aarwake.__file__)
print("aarwake imported from", where, flush=True)
if not where.startswith(root + os.sep):
    sys.exit("refusing: aarwake imported from %s, not from %s" % (where, root))
"""
_BUILD_FMU = (
    _PRELUDE
    + """\
import runpy
sys.argv = ["build_fmu.py"] + sys.argv[2:]
runpy.run_path(os.path.join(root, "build_fmu.py"), run_name="__main__")
"""
)
_CLI = (
    _PRELUDE
    + """\
from aarwake.cli import main
sys.exit(main(sys.argv[2:]))
"""
)
#: the per-output scales the revision declares beside its variables, if any, written as JSON to argv[2]
_SCALES = (
    _PRELUDE
    + """\
import dataclasses, json, numbers
found = {"models": {}, "ignored": [], "errors": []}
try:
    import aarwake.runtime.variables as declared
except ImportError as exc:
    declared = None
    found["errors"].append("aarwake.runtime.variables: %s" % exc)
def usable(value):
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and value > 0
if declared is not None:
    tables = {k: v for k, v in vars(declared).items() if "SCALE" in k.upper() and isinstance(v, dict)}
    for kind, attr in (("single", "SINGLE_POINT_MODEL"), ("loads", "LOADS_MODEL")):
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
                elif value is not None:
                    found["ignored"].append("%s.%s = %r (not a positive number)" % (var.name, field, value))
            for table_name, table in tables.items():
                if var.name not in scales and usable(table.get(var.name)):
                    scales[var.name] = [table_name, float(table[var.name])]
        found["models"][kind] = scales
with open(sys.argv[2], "w") as fh:
    json.dump(found, fh)
"""
)


class SetupError(Exception):
    """A revision could not be checked out or a stage could not run."""


# ----------------------------------------------------------------------------- the tolerance
def scale_of(values) -> float:
    """The largest finite |value| (0 if there is none)."""
    v = np.abs(np.asarray(values, dtype=float))
    v = v[np.isfinite(v)]
    return float(v.max()) if v.size else 0.0


def difference(a, b, scale: float):
    """(largest |a - b|, that / scale, count beyond max(4 ulp(a), 1e-12 scale)) of two equal-shape arrays.

    Equal values (infinities of one sign included) and NaN against NaN differ by 0; NaN against a
    number, or opposite infinities, differ by inf. With scale 0 the ratio is 0 or inf.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    with np.errstate(invalid="ignore", over="ignore"):
        same = (a == b) | (np.isnan(a) & np.isnan(b))
        d = np.where(same, 0.0, np.abs(a - b))
    d = np.where(np.isnan(d), np.inf, d)
    allowed = np.maximum(ULPS * np.spacing(np.abs(np.where(np.isfinite(a), a, 0.0))), REL_TOL * scale)
    largest = float(d.max()) if d.size else 0.0
    ratio = largest / scale if scale > 0 else (0.0 if largest == 0 else math.inf)
    return largest, ratio, int(np.count_nonzero(d > allowed))


# ----------------------------------------------------------------------------- the FMU driver
def drive_fmu(fmu_path: str, poses_npy: str, out_npy: str) -> None:
    """Drive one FMU at the poses of ``poses_npy`` (one doStep each); save every output as (N, n_out) float64.

    Runs in its own process (``--drive-fmu``): never import two AARWake FMUs in one process. The
    pose columns are named in ``<poses stem>.json``; writes ``out_npy`` and ``<out stem>.json``
    (output names, count of non-OK steps).
    """
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    poses = np.load(poses_npy)
    in_names = json.loads(Path(poses_npy).with_suffix(".json").read_text())["names"]
    md = read_model_description(fmu_path)
    var = {v.name: v for v in md.modelVariables}
    missing = [n for n in in_names if n not in var]
    if missing:
        raise SystemExit(f"{fmu_path} has no input(s) {missing}")
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    reals = [v for v in outputs if v.type == "Real"]
    bools = [v for v in outputs if v.type == "Boolean"]
    others = [v.name for v in outputs if v.type not in ("Real", "Boolean")]
    if others:
        raise SystemExit(f"outputs of an unexpected type: {others}")
    names = [v.name for v in reals] + [v.name for v in bools]
    unzip = extract(fmu_path)
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzip,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="compare_commits",
    )
    n_points = len(poses)
    result = np.empty((n_points, len(names)))
    statuses = 0
    step = 0.01
    try:
        fmu.instantiate(loggingOn=False)
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        in_vr = [var[n].valueReference for n in in_names]
        fmu.setReal(in_vr, [float(v) for v in poses[0]])
        fmu.exitInitializationMode()
        real_vr = [v.valueReference for v in reals]
        bool_vr = [v.valueReference for v in bools]
        for k in range(n_points):
            fmu.setReal(in_vr, [float(v) for v in poses[k]])
            status = fmu.doStep(currentCommunicationPoint=k * step, communicationStepSize=step)
            statuses += int(status != 0) if status is not None else 0
            result[k, : len(reals)] = fmu.getReal(real_vr)
            result[k, len(reals) :] = [float(bool(v)) for v in fmu.getBoolean(bool_vr)] if bool_vr else []
        fmu.terminate()
    finally:
        fmu.freeInstance()
        shutil.rmtree(unzip, ignore_errors=True)
    np.save(out_npy, result)
    Path(out_npy).with_suffix(".json").write_text(json.dumps({"names": names, "non_ok_steps": statuses}))
    print(f"drove {fmu_path}: {n_points} steps, {len(names)} outputs, {statuses} non-OK steps", flush=True)


def grid_box(fmu_path: Path):
    """(lower, upper) corners of the grid of the table embedded in an FMU (a resources/*.npz with x, y, z), or None."""
    with zipfile.ZipFile(fmu_path) as zf:
        tables = sorted(
            (n for n in zf.namelist() if n.startswith("resources/") and n.endswith(".npz")),
            key=lambda n: "table" not in n,
        )
        for name in tables:
            with np.load(io.BytesIO(zf.read(name))) as t:
                if all(k in t.files for k in "xyz"):
                    return np.array([t[k].min() for k in "xyz"]), np.array([t[k].max() for k in "xyz"])
    return None


def sample_poses(box, n: int, seed: int, rates: bool):
    """(poses (n, 6 or 9), column names): a third inside ``box``, a third near one of its faces, a third outside."""
    lo, hi = box
    extent = hi - lo
    rng = np.random.default_rng(seed)
    pos = rng.uniform(lo, hi, (n, 3))
    kind = np.arange(n) % 3  # 0 inside, 1 near a face, 2 outside
    axis = rng.integers(0, 3, n)
    upper = rng.integers(0, 2, n) == 1
    face = np.where(upper, hi[axis], lo[axis])
    span = extent[axis]
    near = face + rng.uniform(-NEAR_FRACTION, NEAR_FRACTION, n) * span
    beyond = face + np.where(upper, 1.0, -1.0) * rng.uniform(NEAR_FRACTION, OUT_FRACTION, n) * span
    rows = np.arange(n)
    pos[rows[kind == 1], axis[kind == 1]] = near[kind == 1]
    pos[rows[kind == 2], axis[kind == 2]] = beyond[kind == 2]
    attitude = np.column_stack(
        [
            rng.uniform(-math.pi, math.pi, n),  # phi
            rng.uniform(-math.pi / 2, math.pi / 2, n),  # theta
            rng.uniform(-math.pi, math.pi, n),  # psi
        ]
    )
    columns, names = [pos, attitude], ["x", "y", "z", "phi", "theta", "psi"]
    if rates:
        columns.append(rng.uniform(-RATE_MAX_RADPS, RATE_MAX_RADPS, (n, 3)))
        names += ["p", "q", "r"]
    return np.column_stack(columns), names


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


# ----------------------------------------------------------------------------- the report
def _fmt(x) -> str:
    if isinstance(x, str):
        return x
    return str(x) if isinstance(x, int) else f"{x:.3g}"


def print_table(columns, rows) -> None:
    cells = [[str(c) for c in columns]] + [[_fmt(c) for c in r] for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(columns))]
    line = "  ".join("-" * w for w in widths)
    print(line)
    for k, r in enumerate(cells):
        print("  ".join(x.ljust(w) for x, w in zip(r, widths)).rstrip())
        if k == 0:
            print(line)
    print(line, flush=True)


class Report:
    """The summary rows, the per-check tables (printed as they come) and the run times."""

    def __init__(self):
        self.summary = []
        self.tables = []
        self.seconds = {}

    def add(self, check, figure, largest="", tolerance="", ok=None):
        """One summary row; ``largest`` is the largest difference / scale (a number) or a text."""
        self.summary.append({"check": check, "figure": figure, "largest": largest, "tolerance": tolerance, "ok": ok})

    def table(self, check, title, columns, rows) -> None:
        self.tables.append({"check": check, "title": title, "columns": list(columns), "rows": rows})
        print(f"\n{check}: {title}")
        print_table(columns, rows)

    @property
    def failed(self):
        return any(r["ok"] is False for r in self.summary)

    def print(self):
        head = ("check", "figure", "largest difference / scale", "tolerance", "result")
        word = {True: "pass", False: "FAIL", None: "info"}
        print_table(
            head, [(r["check"], r["figure"], r["largest"], r["tolerance"], word[r["ok"]]) for r in self.summary]
        )

    def write_json(self, path: Path, revs: dict, args, load_start) -> None:
        record = {
            "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "machine": f"{platform.node()}, {platform.machine()}, {os.cpu_count()} CPUs",
            "load_average_start": load_start,
            "load_average_end": list(os.getloadavg()),
            "revisions": {k: {"commit": r.commit, "note": r.note} for k, r in revs.items()},
            "checks": args.checks,
            "points": args.points,
            "seed": args.seed,
            "tolerance": f"|a - b| <= {TOLERANCE}",
            "failed": self.failed,
            "seconds": self.seconds,
            "summary": self.summary,
            "tables": self.tables,
        }
        path.write_text(json.dumps(record, indent=1, default=float) + "\n")
        print(f"wrote {path}")


def _largest(worst: float, name: str) -> str:
    return f" (largest: {name})" if worst > 0 else ""


def _verdict(n_bad: int) -> str:
    return "pass" if n_bad == 0 else "FAIL"


def compare_columns(a, a_names, b, b_names, scales=None):
    """Per column of ``a`` (rows of the before run): (table rows, worst ratio, its column, values beyond).

    ``scales``: name -> (scale, where it comes from); a column not in it is scaled by its largest
    |value| in ``a``. A column only in ``a`` fails; columns only in ``b`` are the caller's to report.
    """
    rows, worst, worst_name, bad = [], 0.0, "", 0
    for j, name in enumerate(a_names):
        if name not in b_names:
            rows.append([name, "", "", "", "missing in after", "FAIL"])
            bad += len(a)
            worst, worst_name = math.inf, name
            continue
        x, y = a[:, j], b[:, b_names.index(name)]
        scale, source = (scales or {}).get(name) or (scale_of(x), "max |before|")
        largest, ratio, n_bad = difference(x, y, scale)
        rows.append([name, f"{scale:.6g}", source, largest, ratio, n_bad, _verdict(n_bad)])
        if ratio >= worst and (ratio > worst or not worst_name):
            worst, worst_name = ratio, name
        bad += n_bad
    return rows, worst, worst_name, bad


COLUMN_HEAD = ("output", "scale", "scale from", "largest |a - b|", "/ scale", "beyond", "result")


def compare_fmu(key: str, a_npy: Path, b_npy: Path, scales: dict, report: Report) -> None:
    a, b = np.load(a_npy), np.load(b_npy)
    ma = json.loads(a_npy.with_suffix(".json").read_text())
    mb = json.loads(b_npy.with_suffix(".json").read_text())
    if len(a) != len(b):
        report.add("fmu", f"{key}: poses", f"{len(a)} vs {len(b)} rows", "same poses", False)
        return
    rows, worst, worst_name, bad = compare_columns(a, ma["names"], b, mb["names"], scales)
    added = [n for n in mb["names"] if n not in ma["names"]]
    inside = f"{int(a[:, ma['names'].index('in_table')].sum())} in_table" if "in_table" in ma["names"] else ""
    title = (
        f"{key}.fmu, {len(a)} poses ({inside}; non-OK steps {ma['non_ok_steps']} before, "
        f"{mb['non_ok_steps']} after)" + (f"; outputs only in after, not compared: {added}" if added else "")
    )
    report.table("fmu", title, COLUMN_HEAD, rows)
    report.add(
        "fmu",
        f"{key}: {len(ma['names'])} outputs x {len(a)} poses{_largest(worst, worst_name)}",
        worst,
        TOLERANCE,
        bad == 0,
    )


def read_numeric_csv(path: Path):
    """(column names, float array) of a csv whose every cell is a number."""
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array([[float(v) for v in r] for r in rows[1:]], dtype=float).reshape(len(rows) - 1, -1)


def compare_csv(a_path: Path, b_path: Path):
    """(ok, summary text, worst ratio, worst column, table rows): columns by name, numbers within the
    tolerance (scale: the column's largest |value| in ``a_path``), other cells exactly."""
    with open(a_path, newline="") as fh:
        ha, *ra = list(csv.reader(fh))
    with open(b_path, newline="") as fh:
        hb, *rb = list(csv.reader(fh))
    if sorted(ha) != sorted(hb) or len(ra) != len(rb):
        text = f"columns only in first {sorted(set(ha) - set(hb))}, only in second {sorted(set(hb) - set(ha))}"
        return False, f"{len(ra)} vs {len(rb)} rows; {text}", math.inf, "", []
    skipped = [h for h in ha if any(w in h.lower() for w in TIMING_WORDS)]
    rows, worst, worst_name, n_bad = [], 0.0, "", 0
    for j, name in enumerate(ha):
        if name in skipped:
            continue
        k = hb.index(name)
        pairs = [(r1[j], r2[k]) for r1, r2 in zip(ra, rb)]
        numbers = [(float(x), float(y)) for x, y in pairs if _is_number(x) and _is_number(y)]
        text_bad = sum(x != y for x, y in pairs if not (_is_number(x) and _is_number(y)))
        x = np.array([p[0] for p in numbers])
        y = np.array([p[1] for p in numbers])
        scale = scale_of(x)
        largest, ratio, beyond = difference(x, y, scale)
        beyond += text_bad
        if text_bad:
            ratio = math.inf
        rows.append([name, f"{scale:.6g}", "max |before|", largest, ratio, beyond, _verdict(beyond)])
        if ratio > worst or not worst_name:
            worst, worst_name = ratio, name
        n_bad += beyond
    same_bytes = a_path.read_bytes() == b_path.read_bytes()
    summary = (
        f"{len(ha) - len(skipped)} cols x {len(ra)} rows"
        + (", byte-identical" if same_bytes else "")
        + (f"; timing columns left out: {skipped}" if skipped else "")
    )
    return n_bad == 0, summary, worst, worst_name, rows


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def compare_study(out: dict, revs: dict, report: Report) -> None:
    pairs = [("study.csv before vs after", out["before"] / "study.csv", out["after"] / "study.csv")]
    for label in ("before", "after"):
        committed = revs[label].root / "docs" / "accuracy" / "study.csv"
        if committed.exists():
            pairs.append(
                (f"study.csv {label} vs its committed docs/accuracy/study.csv", out[label] / "study.csv", committed)
            )
        else:
            report.add("study", f"{label}: committed docs/accuracy/study.csv", "no such file", "", None)
    sa, sb = out["before"] / "span_ratio.csv", out["after"] / "span_ratio.csv"
    if sa.exists() and sb.exists():
        pairs.append(("span_ratio.csv before vs after", sa, sb))
    for figure, a, b in pairs:
        ok, summary, worst, worst_name, rows = compare_csv(a, b)
        shown = sorted(rows, key=lambda r: -r[4])[:10]
        report.table("study", f"{figure}: {summary}; the 10 columns that differ most", COLUMN_HEAD, shown)
        report.add("study", f"{figure}, {summary}{_largest(worst, worst_name)}", worst, TOLERANCE, ok)


def _flatten(meta, prefix=""):
    if isinstance(meta, dict):
        for k, v in meta.items():
            yield from _flatten(v, f"{prefix}{k}.")
    elif isinstance(meta, (list, tuple)):
        for i, v in enumerate(meta):
            yield from _flatten(v, f"{prefix}{i}.")
    else:
        yield prefix.rstrip("."), meta


def compare_tables(a_path: Path, b_path: Path, report: Report) -> None:
    with np.load(a_path) as fa, np.load(b_path) as fb:
        a = {k: fa[k] for k in fa.files}
        b = {k: fb[k] for k in fb.files}
    keys = sorted(set(a) | set(b))
    rows, worst, worst_name, bad = [], 0.0, "", 0
    for key in [k for k in TABLE_ARRAYS if k in keys] + [k for k in keys if k not in TABLE_ARRAYS and k != "meta"]:
        if key not in a or key not in b:
            rows.append([key, "", "", "", "", f"only in {'before' if key in a else 'after'}", "FAIL"])
            bad += 1
            continue
        x, y = a[key], b[key]
        if x.shape != y.shape:
            rows.append([key, "", "", "", "", f"shape {x.shape} vs {y.shape}", "FAIL"])
            bad += 1
            continue
        scale = scale_of(x)
        largest, ratio, n_bad = difference(x, y, scale)
        rows.append([f"{key} {x.shape}", f"{scale:.6g}", "max |before|", largest, ratio, n_bad, _verdict(n_bad)])
        if ratio > worst or not worst_name:
            worst, worst_name = ratio, key
        bad += n_bad
    report.table("regenerate", "the table's arrays", ("array",) + COLUMN_HEAD[1:], rows)
    report.add("regenerate", f"{len(rows)} arrays{_largest(worst, worst_name)}", worst, TOLERANCE, bad == 0)
    if "meta" not in a or "meta" not in b:
        report.add("regenerate", "meta", "missing", "present in both", False)
        return
    ma = dict(_flatten(json.loads(str(a["meta"][()]))))
    mb = dict(_flatten(json.loads(str(b["meta"][()]))))
    # the table contract allows more meta keys: a key only the after revision writes is reported,
    # a key it no longer writes is a difference
    added = sorted(set(mb) - set(ma))
    worst, worst_name, rows, info = 0.0, "", [], []
    for key in sorted(ma):
        x, y = ma[key], mb.get(key)
        numeric = [isinstance(v, (int, float)) and not isinstance(v, bool) for v in (x, y)]
        if all(numeric):
            largest, ratio, n_bad = difference([x], [y], abs(float(x)))
            if ratio > worst or not worst_name:
                worst, worst_name = ratio, key
            if n_bad:
                rows.append([key, f"{x!r}", f"{y!r}", ratio, "FAIL"])
        elif any(numeric) or key not in mb:
            rows.append([key, f"{x!r}", f"{y!r}", math.inf, "FAIL"])
            worst, worst_name = math.inf, key
        elif x != y:
            info.append([key, f"{x!r}"[:70], f"{y!r}"[:70], "", "reported only"])
    info += [[key, "", f"{mb[key]!r}"[:70], "", "added, reported only"] for key in added]
    report.table(
        "regenerate", "meta fields that differ", ("field", "before", "after", "/ scale", "result"), rows + info
    )
    n_num = sum(isinstance(v, (int, float)) and not isinstance(v, bool) for v in ma.values())
    failing = [r for r in rows if r[-1] == "FAIL"]
    report.add("regenerate", f"{n_num} numeric meta fields{_largest(worst, worst_name)}", worst, TOLERANCE, not failing)
    if info:
        report.add(
            "regenerate", f"{len(info)} other meta fields differ or were added (listed above)", "", "reported only"
        )


def compare_flights(cases: list, out: dict, report: Report) -> None:
    rows, worst, worst_case, bad = [], 0.0, "", 0
    for case in cases:
        paths = {label: out[label] / case / "flight.csv" for label in out}
        missing = [label for label, p in paths.items() if not p.exists()]
        if missing:
            rows.append([case, "", "", f"no flight.csv ({', '.join(missing)})", "", "FAIL"])
            bad += 1
            continue
        (ha, a), (hb, b) = read_numeric_csv(paths["before"]), read_numeric_csv(paths["after"])
        if a.shape[0] != b.shape[0]:
            rows.append([case, f"{a.shape[0]} vs {b.shape[0]} rows", "", "", "", "FAIL"])
            bad += 1
            continue
        col_rows, ratio, name, n_bad = compare_columns(a, ha, b, hb)
        added = [n for n in hb if n not in ha]
        rows.append(
            [
                case,
                f"{a.shape[0]} x {a.shape[1]}" + (f" (+{len(added)} after)" if added else ""),
                name if ratio > 0 else "-",
                ratio,
                n_bad,
                _verdict(n_bad),
            ]
        )
        if ratio > worst or not worst_case:
            worst, worst_case = ratio, case
        bad += n_bad
    report.table(
        "fly",
        "flight.csv per case",
        ("case", "rows x columns", "column differing most", "/ scale", "beyond", "result"),
        rows,
    )
    report.add("fly", f"{len(cases)} cases' flight.csv{_largest(worst, worst_case)}", worst, TOLERANCE, bad == 0)


# ----------------------------------------------------------------------------- the checks
def receiver_files(root: Path):
    """(receiver geometry files under aarwake/aircraft/ (those with [[surfaces]]), the others as notes)."""
    receivers, others = [], []
    for path in sorted((root / "aarwake" / "aircraft").glob("*.toml")):
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
        if isinstance(data.get("surfaces"), list):
            receivers.append(path.relative_to(root))
        else:
            others.append(f"{path.name}: no [[surfaces]], not a receiver")
    return receivers, others


def declared_scales(rev: Revision, work: Path) -> dict:
    """kind ("single", "loads") -> {output: (scale, where it is declared)} from ``rev``'s variables.py."""
    out = work / "declared_scales.json"
    run_stage(f"{rev.label}: declared output scales", in_revision(rev, _SCALES, out), rev.root, work / "scales.log")
    found = json.loads(out.read_text())
    for line in found["errors"] + found["ignored"]:
        print(f"    {line}")
    scales = {
        kind: {name: (value, f"declared {field}") for name, (field, value) in per.items()}
        for kind, per in found["models"].items()
    }
    for kind in ("single", "loads"):
        n = len(scales.get(kind, {}))
        print(
            f"    {kind}: {n} outputs with a declared scale"
            + ("" if n else " (none: each output's scale is its max |value| over the before run)")
        )
    return scales


def check_fmu(revs, work, args, report) -> None:
    receivers, others = receiver_files(revs["before"].root)
    for note in others:
        print(f"  {note}")
    # (FMU name, build_fmu.py options, whose declarations hold its scales, with body rates)
    specs = [("AARWake", [], "single", False)]
    specs += [(f"AARWakeLoads_{r.stem}", ["--receiver", r], "loads", True) for r in receivers]
    specs += [("AARWakeNative", ["--native"], "single", False)]
    built = {}
    for label, rev in revs.items():
        folder = work[label] / "fmu"
        folder.mkdir(exist_ok=True)
        for name, options, _, _ in specs:
            fmu = folder / f"{name}.fmu"
            opts = [rev.root / o if isinstance(o, Path) else o for o in options]
            shown = " ".join(str(o) for o in options)
            try:
                run_stage(
                    f"{label}: build_fmu.py {shown} -o {fmu.name}".replace("  ", " "),
                    in_revision(rev, _BUILD_FMU, *opts, "-o", fmu),
                    rev.root,
                    folder / f"build_{name}.log",
                    rev.root,
                )
                built[label, name] = fmu
            except SetupError as exc:
                last = [ln for ln in str(exc).splitlines() if ln.strip()][-1].strip()
                report.add("fmu", f"{label}: build_fmu.py {shown}", last[:100], "builds", False)
    scales = declared_scales(revs["after"], work["after"])
    box = grid_box(built[("before", "AARWake")]) if ("before", "AARWake") in built else None
    if box is None:
        b = SPAN_M
        box = (np.array([-3 * b, -1.2 * b, -0.5 * b]), np.array([0.0, 1.2 * b, 0.5 * b]))
        print(f"  no grid found in the before FMU: poses around the box {box[0]} .. {box[1]} m")
    else:
        print(f"  poses around the before table's grid: {box[0]} .. {box[1]} m (tanker axes)")
    poses = {}
    for rates in (False, True):
        path = work["before"] / f"poses_{'rates' if rates else 'still'}.npy"
        p, names = sample_poses(box, args.points, args.seed + int(rates), rates)
        np.save(path, p)
        path.with_suffix(".json").write_text(json.dumps({"names": names}))
        poses[rates] = path
    for name, _, kind, rates in specs:
        if ("before", name) not in built or ("after", name) not in built:
            continue
        npy = {}
        for label in revs:
            npy[label] = work[label] / "fmu" / f"{name}_outputs.npy"
            try:
                run_stage(
                    f"{label}: fmpy, {name}.fmu, {args.points} doSteps",
                    [
                        sys.executable,
                        str(Path(__file__).resolve()),
                        "--drive-fmu",
                        built[label, name],
                        poses[rates],
                        npy[label],
                    ],
                    work[label],
                    work[label] / "fmu" / f"drive_{name}.log",
                )
            except SetupError as exc:
                last = [ln for ln in str(exc).splitlines() if ln.strip()][-1].strip()
                report.add("fmu", f"{label}: {name}.fmu driven by fmpy", last[:100], "runs", False)
        if all(p.exists() for p in npy.values()):
            compare_fmu(name, npy["before"], npy["after"], scales.get(kind, {}), report)


def fly_cases():
    return [f"{a}_{m}_{s}" for a in FLY_AIRCRAFT for m in FLY_MODELS for s in FLY_SCENARIOS]


def check_fly(revs, work, args, report) -> None:
    cases = fly_cases()
    out = {}
    for label, rev in revs.items():
        out[label] = work[label] / "fly"
        folder = work[label] / "fmu"
        folder.mkdir(exist_ok=True)
        for case in cases:
            aircraft, model, scenario = case.split("_")
            argv = ["fly", "--aircraft", aircraft, "--model", model, "--scenario", scenario]
            # the FMUs the fmu check built are reused (fly rebuilds one that is missing or not current);
            # built here, in the run's own folder, never in the revision's build/
            argv += ["--out", out[label] / case, "--fmu", folder / "AARWake.fmu"]
            loads = folder / f"AARWakeLoads_{aircraft.lower()}.fmu"
            if model == "loads" and loads.exists():
                argv += ["--loads-fmu", loads]
            if args.fly_duration is not None:
                argv += ["--duration", f"{args.fly_duration:g}"]
            try:
                run_stage(
                    f"{label}: aarwake fly {case}",
                    in_revision(rev, _CLI, *argv),
                    work[label],
                    work[label] / f"fly_{case}.log",
                    rev.root,
                )
            except SetupError as exc:
                last = [ln for ln in str(exc).splitlines() if ln.strip()][-1].strip()
                report.add("fly", f"{label}: aarwake fly {case}", last[:100], "runs", False)
    compare_flights(cases, out, report)


def run_command_each(revs, work, command: str, output: str, *options) -> dict:
    """Run ``aarwake COMMAND -o WORK/OUTPUT OPTIONS`` in each revision; label -> the output path."""
    out = {}
    for label, rev in revs.items():
        out[label] = work[label] / output
        run_stage(
            f"{label}: aarwake {command} -o {output} {' '.join(options)}".rstrip(),
            in_revision(rev, _CLI, command, "-o", out[label], *options),
            rev.root,
            work[label] / f"{command}.log",
            rev.root,
        )
    return out


def check_study(revs, work, args, report) -> None:
    compare_study(run_command_each(revs, work, "study", "study"), revs, report)


def check_regenerate(revs, work, args, report) -> None:
    tables = run_command_each(revs, work, "regenerate", "table.npz", "--quiet")
    compare_tables(tables["before"], tables["after"], report)


CHECKS = {"fmu": check_fmu, "study": check_study, "regenerate": check_regenerate, "fly": check_fly}


# ----------------------------------------------------------------------------- main
def parse_args(argv):
    ap = argparse.ArgumentParser(
        description="Compare two revisions of aarwake: every FMU's outputs at random poses, the study map, a "
        f"regenerated table and the 18 fly histories, each number within {TOLERANCE} (scale stated per "
        "quantity). Each revision runs in a temporary git worktree (or the working tree as is), in its "
        "own subprocesses. Exit status 0: all pass; 1: a check failed; 2: set-up error."
    )
    ap.add_argument(
        "--before",
        default=DEFAULT_BEFORE,
        metavar="REV",
        help=f"the reference revision (default {DEFAULT_BEFORE}); a git revision, a checkout folder or {WORKTREE}",
    )
    ap.add_argument(
        "--after",
        default=WORKTREE,
        metavar="REV|WORKTREE",
        help=f"the revision to check (default {WORKTREE}: the working tree this script is in, "
        "uncommitted changes included); a git revision or a checkout folder",
    )
    ap.add_argument(
        "--checks",
        default=",".join(ALL_CHECKS),
        metavar="LIST",
        help=f"comma-separated subset of {','.join(ALL_CHECKS)} (default: all; docs/refactoring_check.md "
        "gives the measured run times)",
    )
    ap.add_argument("--points", type=int, default=2000, metavar="N", help="poses per FMU (default 2000)")
    ap.add_argument("--seed", type=int, default=20261216, help="seed of the poses (default 20261216)")
    ap.add_argument(
        "--fly-duration",
        type=float,
        metavar="S",
        help="simulated seconds of every fly case (default: each scenario's own; shorter only to try the script)",
    )
    ap.add_argument("--json", type=Path, metavar="PATH", help="also write the results (every table) as JSON")
    ap.add_argument("--keep", action="store_true", help="keep the temporary folder (logs, FMUs, outputs) and print it")
    ap.add_argument("--drive-fmu", nargs=3, metavar=("FMU", "POSES", "NPY"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    checks = [c.strip() for c in args.checks.split(",") if c.strip()]
    unknown = sorted(set(checks) - set(ALL_CHECKS))
    if unknown or not checks:
        ap.error(f"--checks: unknown {unknown}; choose from {','.join(ALL_CHECKS)}")
    args.checks = [c for c in ALL_CHECKS if c in checks]
    if args.points < 3:
        ap.error("--points must be at least 3 (inside, near and outside the grid)")
    if args.fly_duration is not None and not args.fly_duration > 0:
        ap.error("--fly-duration must be > 0 s")
    return args


def _terminate(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.drive_fmu:
        drive_fmu(*args.drive_fmu)
        return 0
    signal.signal(signal.SIGTERM, _terminate)
    here = Path(__file__).resolve().parent
    try:
        repo = Path(git(here, "rev-parse", "--show-toplevel"))
    except SetupError as exc:
        print(f"compare_commits.py: error: not in a git checkout: {exc}", file=sys.stderr)
        return 2
    load_start = list(os.getloadavg())
    tmp = Path(tempfile.mkdtemp(prefix="aarwake_compare_"))
    created: list = []
    report = Report()
    revs = {}
    t_start = time.perf_counter()
    try:
        for label, spec in (("before", args.before), ("after", args.after)):
            revs[label] = checkout(repo, label, spec, tmp, created)
            print(revs[label].describe(), flush=True)
        work = {label: tmp / label for label in revs}
        for d in work.values():
            d.mkdir()
        for check in args.checks:
            print(f"{check}:", flush=True)
            t0 = time.perf_counter()
            CHECKS[check](revs, work, args, report)
            report.seconds[check] = round(time.perf_counter() - t0, 1)
    except SetupError as exc:
        print(f"\ncompare_commits.py: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("\ncompare_commits.py: interrupted; removing the temporary worktrees", file=sys.stderr)
        return 130
    finally:
        remove_worktrees(repo, created)
        if args.keep:
            print(f"kept {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)

    print()
    for rev in revs.values():
        print(rev.describe().replace(f" ({rev.root})", "") if rev.temporary else rev.describe())
    print(f"tolerance of every number: |a - b| <= {TOLERANCE} (a: before, b: after)")
    report.print()
    total = time.perf_counter() - t_start
    times = ", ".join(f"{c} {s:.0f} s" for c, s in report.seconds.items())
    print(f"run times (both revisions): {times}; {total:.0f} s in all")
    print(f"{'FAILED' if report.failed else 'all checks pass'} ({', '.join(args.checks)})")
    if args.json:
        report.write_json(args.json, revs, args, load_start)
    return 1 if report.failed else 0


if __name__ == "__main__":
    sys.exit(main())
