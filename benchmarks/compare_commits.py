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
   pose, every output compared. An output's scale is the one the after revision's
   ``aarwake/runtime/variables.py`` declares (a number, or a name its ``parity_scale()`` turns
   into one for the table's airspeed and span and the receiver's q S_ref and b_ref), else the
   largest |value| of that output over the before revision's poses;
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
check passes, 1 if one fails, 2 on a usage or set-up error. The comparisons and the report are
in compare_results.py, the FMU driver and the poses in compare_drive.py; docs/refactoring_check.md
describes the checks and the figures measured.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from compare_drive import embedded_grid, sample_poses
from compare_results import TOLERANCE, Report, compare_flights, compare_fmu, compare_study, compare_tables
from compare_revisions import (
    BUILD_FMU_CODE,
    CLI_CODE,
    WORKTREE,
    Revision,
    SetupError,
    last_line,
    checkout,
    declared_scales,
    git,
    in_revision,
    remove_worktrees,
    run_stage,
)

try:
    import tomllib
except ImportError:  # Python 3.10: the package's own dependency tomli
    import tomli as tomllib

DEFAULT_BEFORE = "b0730d1"
ALL_CHECKS = ("fmu", "study", "regenerate", "fly")
SPAN_M = 44.55  # the VC10's span b: the pose box if an FMU embeds no readable grid
FLY_AIRCRAFT = ("f16", "A320")
FLY_MODELS = ("none", "single-point", "loads")
FLY_SCENARIOS = ("station", "traverse", "release")


# ----------------------------------------------------------------------------- the checks
def receiver_files(root: Path):
    """(receiver geometry files under aarwake/aircraft/ (those with [[surfaces]]) -> their [aircraft]
    table, the other files as notes)."""
    receivers, others = {}, []
    for path in sorted((root / "aarwake" / "aircraft").glob("*.toml")):
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
        if isinstance(data.get("surfaces"), list):
            receivers[path.relative_to(root)] = data.get("aircraft", {})
        else:
            others.append(f"{path.name}: no [[surfaces]], not a receiver")
    return receivers, others


def scale_spec(meta: dict, specs, receivers: dict) -> dict:
    """What the declared scales depend on: the table's airspeed and span, each loads FMU's q S_ref and b_ref."""
    V, span, rho = (meta.get(k) for k in ("V_ref_mps", "span_m", "rho_kgpm3"))
    fmus = {}
    for name, options, kind, _ in specs:
        fmus[name] = {"kind": kind}
        if kind == "loads" and V and rho:
            aircraft = receivers[options[1]]
            if "S_ref_m2" in aircraft:
                fmus[name]["qS_N"] = 0.5 * rho * V**2 * float(aircraft["S_ref_m2"])
            fmus[name]["b_ref_m"] = aircraft.get("b_ref_m")
    return {"V_mps": V, "span_m": span, "fmus": fmus}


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
                    in_revision(rev, BUILD_FMU_CODE, *opts, "-o", fmu),
                    rev.root,
                    folder / f"build_{name}.log",
                    rev.root,
                )
                built[label, name] = fmu
            except SetupError as exc:
                report.add("fmu", f"{label}: build_fmu.py {shown}", last_line(exc), "builds", False)
    box, meta = embedded_grid(built["before", "AARWake"]) if ("before", "AARWake") in built else (None, {})
    scales = declared_scales(revs["after"], work["after"], scale_spec(meta, specs, receivers))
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
    for name, _, _, rates in specs:
        if ("before", name) not in built or ("after", name) not in built:
            continue
        npy = {label: drive(label, built[label, name], poses[rates], work, args, report) for label in revs}
        if all(p is not None for p in npy.values()):
            compare_fmu(name, npy["before"], npy["after"], scales.get(name, {}), report)
    # the two implementations of the single-point model: the after revision's C FMU against the before's Python one
    python_npy, native_npy = (
        work["before"] / "fmu" / "AARWake_outputs.npy",
        work["after"] / "fmu" / "AARWakeNative_outputs.npy",
    )
    if python_npy.exists() and native_npy.exists():
        name = "AARWakeNative (after) vs AARWake (before)"
        compare_fmu(name, python_npy, native_npy, scales.get("AARWakeNative", {}), report)
    native_loads_against_python(revs["after"], work, receivers, poses[True], scales, args, report)


def drive(label: str, fmu: Path, poses: Path, work: dict, args, report):
    """Drive ``fmu`` at ``poses`` in a process of its own; the outputs' .npy, or None if it failed."""
    npy = work[label] / "fmu" / f"{fmu.stem}_outputs.npy"
    try:
        run_stage(
            f"{label}: fmpy, {fmu.name}, {args.points} doSteps",
            [sys.executable, str(Path(__file__).resolve().with_name("compare_drive.py")), fmu, poses, npy],
            work[label],
            work[label] / "fmu" / f"drive_{fmu.stem}.log",
        )
    except SetupError as exc:
        report.add("fmu", f"{label}: {fmu.name} driven by fmpy", last_line(exc), "runs", False)
        return None
    return npy


def native_loads_against_python(after: Revision, work: dict, receivers, poses: Path, scales, args, report) -> None:
    """The after revision's native loads FMU (``--native --receiver``), if it builds one, against the before
    revision's pythonfmu loads FMU of the same receiver at the same poses: two implementations, one tolerance."""
    for receiver in receivers:
        python_npy = work["before"] / "fmu" / f"AARWakeLoads_{receiver.stem}_outputs.npy"
        if not python_npy.exists():
            continue
        fmu = work["after"] / "fmu" / f"AARWakeLoadsNative_{receiver.stem}.fmu"
        try:
            run_stage(
                f"after: build_fmu.py --native --receiver {receiver} -o {fmu.name}",
                in_revision(after, BUILD_FMU_CODE, "--native", "--receiver", after.root / receiver, "-o", fmu),
                after.root,
                fmu.with_suffix(".log"),
                after.root,
            )
        except SetupError as exc:
            # a revision without a native loads FMU (b0730d1 has none) is not a failure: it is said
            report.add("fmu", "after: no native loads FMU (build_fmu.py --native --receiver)", "not compared", "", None)
            print(f"    not built: {last_line(exc)}")
            return
        npy = drive("after", fmu, poses, work, args, report)
        if npy is not None:
            name = f"AARWakeLoadsNative_{receiver.stem} (after) vs AARWakeLoads_{receiver.stem} (before)"
            compare_fmu(name, python_npy, npy, scales.get(f"AARWakeLoads_{receiver.stem}", {}), report)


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
                    in_revision(rev, CLI_CODE, *argv),
                    work[label],
                    work[label] / f"fly_{case}.log",
                    rev.root,
                )
            except SetupError as exc:
                report.add("fly", f"{label}: aarwake fly {case}", last_line(exc), "runs", False)
    compare_flights(cases, out, report)


def run_command_each(revs, work, command: str, output: str, *options) -> dict:
    """Run ``aarwake COMMAND -o WORK/OUTPUT OPTIONS`` in each revision; label -> the output path."""
    out = {}
    for label, rev in revs.items():
        out[label] = work[label] / output
        run_stage(
            f"{label}: aarwake {command} -o {output} {' '.join(options)}".rstrip(),
            in_revision(rev, CLI_CODE, command, "-o", out[label], *options),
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
