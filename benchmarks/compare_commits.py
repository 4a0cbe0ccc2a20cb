#!/usr/bin/env python
"""Show that two revisions of aarwake behave the same: FMU outputs, study map, regenerated table.

The check issue 8 asks for ("What must not change"): a restructuring that changes no
behaviour must give

1. ``fmu``: bit for bit the same outputs from the FMU built from the shipped table
   (``python build_fmu.py -o PATH``), driven with fmpy at N seeded random positions and
   attitudes, inside and outside the table's grid (one doStep per point; every output: all
   Reals and ``in_table``);
2. ``study``: the same ``study.csv`` from ``aarwake study`` (the full default map) to 1e-12,
   and each revision's run equal to that revision's committed ``docs/accuracy/study.csv``;
3. ``regenerate``: the same table from ``aarwake regenerate -o PATH`` (default tanker), every
   array to 1e-12 relative (max |a - b| / max |a|) and every numeric meta field likewise
   (string fields that differ, e.g. the generator's name, are reported, not failed).

Usage::

    python benchmarks/compare_commits.py [--before REV] [--after REV|PATH|WORKTREE]
                                         [--checks fmu,study,regenerate] [--points 2000]

``--before`` defaults to 5606053 (the last commit before issue 8), ``--after`` to the working
tree this script is run from, used as it is (uncommitted changes included). A revision is
checked out into a temporary ``git worktree add --detach`` that is removed afterwards, also
on failure or Ctrl-C. Each revision is driven only through interfaces that stay stable
across the restructuring: its ``build_fmu.py``, its ``aarwake.cli.main`` (``study``,
``regenerate``), fmpy and the files they write; every run is a subprocess with the
revision's root first on ``sys.path``, and refuses to run if ``aarwake`` is imported from
anywhere else. The two FMUs are driven in separate processes (their slave modules share a
name). Prints a table (check, figure, tolerance, pass/fail) and exits 1 if anything fails,
2 on a usage or set-up error. docs/refactoring_check.md has the figures measured.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

DEFAULT_BEFORE = "5606053"
WORKTREE = "WORKTREE"
ALL_CHECKS = ("fmu", "study", "regenerate")
SPAN_M = 44.55  # the VC10's span b, for the sampling box
STUDY_TOL = 1e-12
TABLE_TOL = 1e-12
TABLE_ARRAYS = ("x", "y", "z", "vel", "grad", "segments", "gamma")
#: study.csv columns left out of the comparison if present (run times differ from run to run)
TIMING_WORDS = ("time", "elapsed", "seconds", "wall")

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


class SetupError(Exception):
    """A revision could not be checked out or a stage could not run."""


# ----------------------------------------------------------------------------- the FMU driver
def drive_fmu(fmu_path: str, out_npy: str, n_points: int, seed: int) -> None:
    """Drive one FMU at seeded random poses (one doStep each); save every output as (N, n_out) float64.

    Runs in its own process (``--drive-fmu``): never import two AARWake FMUs in one process.
    Writes ``out_npy`` and, next to it, ``<stem>.json`` with the output names and the inputs.
    """
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    b = SPAN_M
    rng = np.random.default_rng(seed)
    poses = np.column_stack(
        [
            rng.uniform(-3.0 * b, 0.0, n_points),  # x
            rng.uniform(-1.2 * b, 1.2 * b, n_points),  # y
            rng.uniform(-0.5 * b, 0.5 * b, n_points),  # z
            rng.uniform(-math.pi, math.pi, n_points),  # phi
            rng.uniform(-math.pi / 2, math.pi / 2, n_points),  # theta
            rng.uniform(-math.pi, math.pi, n_points),  # psi
        ]
    )
    md = read_model_description(fmu_path)
    var = {v.name: v for v in md.modelVariables}
    in_names = ["x", "y", "z", "phi", "theta", "psi"]
    missing = [n for n in in_names if n not in var]
    if missing:
        raise SystemExit(f"FMU has no input(s) {missing}")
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
    Path(out_npy).with_suffix(".json").write_text(
        json.dumps({"names": names, "inputs": in_names, "poses": poses.tolist(), "non_ok_steps": statuses})
    )
    print(f"drove {fmu_path}: {n_points} steps, {len(names)} outputs, {statuses} non-OK steps", flush=True)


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


# ----------------------------------------------------------------------------- comparisons
class Report:
    def __init__(self):
        self.rows = []  # (check, figure, value, tolerance, ok or None)

    def add(self, check, figure, value, tolerance="", ok=None):
        self.rows.append((check, figure, value, tolerance, ok))

    @property
    def failed(self):
        return any(ok is False for *_, ok in self.rows)

    def print(self):
        head = ("check", "figure", "value", "tolerance", "result")
        cells = [(c, f, v, t, {True: "pass", False: "FAIL", None: "info"}[ok]) for c, f, v, t, ok in self.rows]
        widths = [max(len(str(r[i])) for r in [head, *cells]) for i in range(5)]
        line = "  ".join("-" * w for w in widths)
        print(line)
        print("  ".join(str(h).ljust(w) for h, w in zip(head, widths)))
        print(line)
        for r in cells:
            print("  ".join(str(x).ljust(w) for x, w in zip(r, widths)))
        print(line)


def compare_fmu(a_npy: Path, b_npy: Path, report: Report) -> None:
    a, b = np.load(a_npy), np.load(b_npy)
    ma = json.loads(a_npy.with_suffix(".json").read_text())
    mb = json.loads(b_npy.with_suffix(".json").read_text())
    same_names = ma["names"] == mb["names"]
    report.add(
        "fmu",
        "output names",
        f"{len(ma['names'])} vs {len(mb['names'])}" + ("" if same_names else f" ({ma['names']} vs {mb['names']})"),
        "identical",
        same_names,
    )
    in_table = a[:, ma["names"].index("in_table")] if "in_table" in ma["names"] else None
    if in_table is not None:
        report.add("fmu", "points inside the grid (before)", f"{int(in_table.sum())} of {len(a)}")
    report.add("fmu", "non-OK doStep statuses", f"{ma['non_ok_steps']} / {mb['non_ok_steps']}")
    if not same_names or a.shape != b.shape:
        report.add("fmu", "outputs bit for bit", f"shapes {a.shape} vs {b.shape}", "identical", False)
        return
    bitwise = np.array_equal(a.view(np.uint64), b.view(np.uint64))
    diff = np.abs(a - b)
    n_diff = int(np.count_nonzero(a.view(np.uint64) != b.view(np.uint64)))
    report.add(
        "fmu",
        f"outputs bit for bit ({a.size} values)",
        "equal" if bitwise else f"{n_diff} differ",
        "identical",
        bitwise,
    )
    report.add("fmu", "max |difference|", f"{np.nanmax(diff) if diff.size else 0.0:.3g}", "0", bitwise)
    if not bitwise:
        for j, name in enumerate(ma["names"]):
            nd = int(np.count_nonzero(a[:, j].view(np.uint64) != b[:, j].view(np.uint64)))
            if nd:
                report.add("fmu", f"  {name} differs", f"{nd} values, max {np.nanmax(diff[:, j]):.3g}", "", False)


def read_csv(path: Path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


def _num(s):
    try:
        return float(s)
    except ValueError:
        return None


def compare_csv(a_path: Path, b_path: Path, tol: float):
    """(ok, summary, details): same columns and rows, numbers to ``tol`` absolute, other cells exactly."""
    ha, ra = read_csv(a_path)
    hb, rb = read_csv(b_path)
    if ha != hb:
        return (
            False,
            f"columns differ: only in first {sorted(set(ha) - set(hb))}, only in second {sorted(set(hb) - set(ha))}",
            [],
        )
    if len(ra) != len(rb):
        return False, f"{len(ra)} vs {len(rb)} rows", []
    skipped = [h for h in ha if any(w in h.lower() for w in TIMING_WORDS)]
    worst, n_bad, details = 0.0, 0, []
    for j, name in enumerate(ha):
        if name in skipped:
            continue
        col_max, col_bad = 0.0, 0
        for r1, r2 in zip(ra, rb):
            x, y = _num(r1[j]), _num(r2[j])
            if x is None or y is None:
                bad = r1[j] != r2[j]
            elif math.isnan(x) or math.isnan(y):
                bad = not (math.isnan(x) and math.isnan(y))
            else:
                d = abs(x - y)
                col_max = max(col_max, d)
                bad = d > tol
            col_bad += bad
        worst = max(worst, col_max)
        n_bad += col_bad
        if col_bad:
            details.append(f"{name}: {col_bad} rows, max {col_max:.3g}")
    text_same = a_path.read_bytes() == b_path.read_bytes()
    summary = (
        f"{len(ha) - len(skipped)} cols x {len(ra)} rows, max |diff| {worst:.3g}"
        + (", files byte-identical" if text_same else "")
        + (f"; {n_bad} cells differ" if n_bad else "")
        + (f"; timing columns left out: {skipped}" if skipped else "; no timing columns")
    )
    return n_bad == 0, summary, details


def compare_study(out: dict, revs: dict, report: Report) -> None:
    a, b = out["before"] / "study.csv", out["after"] / "study.csv"
    ok, summary, details = compare_csv(a, b, STUDY_TOL)
    report.add("study", "study.csv before vs after", summary, f"{STUDY_TOL:g} abs", ok)
    for d in details[:10]:
        report.add("study", "  differs", d, "", False)
    for label in ("before", "after"):
        committed = revs[label].root / "docs" / "accuracy" / "study.csv"
        if not committed.exists():
            report.add("study", f"{label} vs its committed docs/accuracy/study.csv", "no committed file", "", None)
            continue
        ok, summary, details = compare_csv(out[label] / "study.csv", committed, STUDY_TOL)
        report.add("study", f"{label} vs its committed docs/accuracy/study.csv", summary, f"{STUDY_TOL:g} abs", ok)
        for d in details[:10]:
            report.add("study", "  differs", d, "", False)
    sa, sb = out["before"] / "span_ratio.csv", out["after"] / "span_ratio.csv"
    if sa.exists() and sb.exists():
        ok, summary, details = compare_csv(sa, sb, STUDY_TOL)
        report.add("study", "span_ratio.csv before vs after", summary, f"{STUDY_TOL:g} abs", ok)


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
    for key in [k for k in TABLE_ARRAYS if k in keys] + [k for k in keys if k not in TABLE_ARRAYS and k != "meta"]:
        if key not in a or key not in b:
            report.add(
                "regenerate", f"array {key}", f"only in {'before' if key in a else 'after'}", "present in both", False
            )
            continue
        x, y = a[key], b[key]
        if x.shape != y.shape or x.dtype != y.dtype:
            report.add("regenerate", f"array {key}", f"{x.shape} {x.dtype} vs {y.shape} {y.dtype}", "same shape", False)
            continue
        scale = float(np.max(np.abs(x))) if x.size else 0.0
        dmax = float(np.max(np.abs(x.astype(float) - y.astype(float)))) if x.size else 0.0
        rel = dmax / scale if scale > 0 else dmax
        same = np.array_equal(x, y)
        report.add(
            "regenerate",
            f"array {key} {x.shape} {x.dtype}",
            f"rel {rel:.3g}" + (" (identical)" if same else f", {int(np.count_nonzero(x != y))} differ"),
            f"{TABLE_TOL:g} rel",
            rel <= TABLE_TOL,
        )
    if "meta" not in a or "meta" not in b:
        report.add("regenerate", "meta", "missing", "present in both", False)
        return
    ma = dict(_flatten(json.loads(str(a["meta"][()]))))
    mb = dict(_flatten(json.loads(str(b["meta"][()]))))
    worst, bad, strings, n_num = 0.0, [], [], 0
    # the table contract allows more meta keys: a key only the after revision writes is reported,
    # a key it no longer writes is a difference
    added = sorted(set(mb) - set(ma))
    for key in sorted(set(ma) | set(mb)):
        if key in added:
            continue
        x, y = ma.get(key), mb.get(key)
        numeric = [isinstance(v, (int, float)) and not isinstance(v, bool) for v in (x, y)]
        if any(numeric):
            n_num += 1
            if not all(numeric):
                bad.append(f"{key}: {x!r} vs {y!r}")
                continue
            rel = abs(x - y) / abs(x) if x else abs(y)
            worst = max(worst, rel)
            if rel > TABLE_TOL:
                bad.append(f"{key}: {x!r} vs {y!r}")
        elif x != y:
            strings.append(f"{key}: {x!r} vs {y!r}")
    report.add(
        "regenerate",
        f"meta numeric fields ({n_num})",
        f"max rel {worst:.3g}" + (f"; {len(bad)} differ" if bad else ""),
        f"{TABLE_TOL:g} rel",
        not bad,
    )
    for d in bad[:10]:
        report.add("regenerate", "  meta differs", d, "", False)
    for key in added:
        report.add("regenerate", "  meta key added", f"{key} = {mb[key]!r}", "reported only", None)
    if not strings:
        report.add("regenerate", "meta other fields", "identical", "reported only", None)
    for d in strings:
        report.add("regenerate", "  meta string differs", d if len(d) < 160 else d[:157] + "...", "reported only", None)


# ----------------------------------------------------------------------------- main
def parse_args(argv):
    ap = argparse.ArgumentParser(
        description="Compare two revisions of aarwake for identical behaviour: the FMU's outputs bit for bit at "
        "random poses, the study map (study.csv) to 1e-12 and a regenerated table to 1e-12 relative. "
        "Each revision runs in a temporary git worktree (or the working tree as is), in its own "
        "subprocesses. Exit status 0: all pass; 1: a check failed; 2: set-up error."
    )
    ap.add_argument(
        "--before",
        default=DEFAULT_BEFORE,
        metavar="REV",
        help=f"the reference revision (default {DEFAULT_BEFORE}, the last commit before issue 8); "
        f"a git revision, a checkout folder or {WORKTREE}",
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
        help=f"comma-separated subset of {','.join(ALL_CHECKS)} (default: all). Rough times on two "
        "cores: fmu 3 s, study 2 x 35-75 s, regenerate 2 x 20-35 s",
    )
    ap.add_argument("--points", type=int, default=2000, metavar="N", help="FMU sample poses (default 2000)")
    ap.add_argument("--seed", type=int, default=20261216, help="seed of the FMU sample poses (default 20261216)")
    ap.add_argument("--keep", action="store_true", help="keep the temporary folder (logs, FMUs, outputs) and print it")
    ap.add_argument("--drive-fmu", nargs=2, metavar=("FMU", "NPY"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    checks = [c.strip() for c in args.checks.split(",") if c.strip()]
    unknown = sorted(set(checks) - set(ALL_CHECKS))
    if unknown or not checks:
        ap.error(f"--checks: unknown {unknown}; choose from {','.join(ALL_CHECKS)}")
    args.checks = [c for c in ALL_CHECKS if c in checks]
    if args.points < 1:
        ap.error("--points must be at least 1")
    return args


def _terminate(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.drive_fmu:
        drive_fmu(args.drive_fmu[0], args.drive_fmu[1], args.points, args.seed)
        return 0
    signal.signal(signal.SIGTERM, _terminate)
    here = Path(__file__).resolve().parent
    try:
        repo = Path(git(here, "rev-parse", "--show-toplevel"))
    except SetupError as exc:
        print(f"compare_commits.py: error: not in a git checkout: {exc}", file=sys.stderr)
        return 2
    tmp = Path(tempfile.mkdtemp(prefix="aarwake_compare_"))
    created: list = []
    report = Report()
    timings = {}
    t_start = time.perf_counter()
    try:
        revs = {}
        for label, spec in (("before", args.before), ("after", args.after)):
            revs[label] = checkout(repo, label, spec, tmp, created)
            print(revs[label].describe(), flush=True)
        work = {label: tmp / label for label in revs}
        for d in work.values():
            d.mkdir()

        if "fmu" in args.checks:
            print("fmu:", flush=True)
            t0 = time.perf_counter()
            npy = {}
            for label, rev in revs.items():
                fmu = work[label] / "AARWake.fmu"
                try:
                    run_stage(
                        f"{label}: build_fmu.py -o {fmu.name}",
                        in_revision(rev, _BUILD_FMU, "-o", fmu),
                        rev.root,
                        work[label] / "build_fmu.log",
                        rev.root,
                    )
                    report.add("fmu", f"{label}: build_fmu.py -o (default table)", "built", "exit 0", True)
                except SetupError as exc:
                    # a broken default must not hide the comparison: name the shipped table explicitly
                    shipped = sorted((rev.root / "wake_tables").glob("*.npz"))
                    if len(shipped) != 1:
                        raise
                    last = [ln for ln in str(exc).splitlines() if ln.strip()][-1].strip()
                    report.add("fmu", f"{label}: build_fmu.py -o (default table)", last[:100], "exit 0", False)
                    run_stage(
                        f"{label}: build_fmu.py --table {shipped[0].relative_to(rev.root)} -o {fmu.name}",
                        in_revision(rev, _BUILD_FMU, "--table", shipped[0], "-o", fmu),
                        rev.root,
                        work[label] / "build_fmu_table.log",
                        rev.root,
                    )
                    report.add(
                        "fmu",
                        f"{label}: built instead with --table {shipped[0].relative_to(rev.root)}",
                        "built",
                        "",
                        None,
                    )
                npy[label] = work[label] / "fmu_outputs.npy"
                run_stage(
                    f"{label}: fmpy, {args.points} doSteps",
                    [
                        sys.executable,
                        str(Path(__file__).resolve()),
                        "--drive-fmu",
                        str(fmu),
                        str(npy[label]),
                        "--points",
                        str(args.points),
                        "--seed",
                        str(args.seed),
                    ],
                    work[label],
                    work[label] / "drive_fmu.log",
                )
            compare_fmu(npy["before"], npy["after"], report)
            timings["fmu"] = time.perf_counter() - t0

        if "study" in args.checks:
            print("study:", flush=True)
            t0 = time.perf_counter()
            out = {}
            for label, rev in revs.items():
                out[label] = work[label] / "study"
                run_stage(
                    f"{label}: aarwake study -o study",
                    in_revision(rev, _CLI, "study", "-o", out[label]),
                    rev.root,
                    work[label] / "study.log",
                    rev.root,
                )
            compare_study(out, revs, report)
            timings["study"] = time.perf_counter() - t0

        if "regenerate" in args.checks:
            print("regenerate:", flush=True)
            t0 = time.perf_counter()
            tables = {}
            for label, rev in revs.items():
                tables[label] = work[label] / "table.npz"
                run_stage(
                    f"{label}: aarwake regenerate -o table.npz --quiet",
                    in_revision(rev, _CLI, "regenerate", "-o", tables[label], "--quiet"),
                    rev.root,
                    work[label] / "regenerate.log",
                    rev.root,
                )
            compare_tables(tables["before"], tables["after"], report)
            timings["regenerate"] = time.perf_counter() - t0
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
    for check, seconds in timings.items():
        report.add(check, "run time (both revisions)", f"{seconds:.1f} s")
    report.print()
    total = time.perf_counter() - t_start
    print(f"{'FAILED' if report.failed else 'all checks pass'} ({', '.join(args.checks)}; {total:.0f} s in all)")
    return 1 if report.failed else 0


if __name__ == "__main__":
    sys.exit(main())
