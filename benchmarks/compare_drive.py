"""Drive one FMU with fmpy at given poses, for benchmarks/compare_commits.py; and draw those poses.

``python benchmarks/compare_drive.py FMU POSES.npy OUT.npy`` runs one FMU (one doStep per pose)
in a process of its own: two revisions' FMUs share slave module names and must never be
imported into one process.
"""

from __future__ import annotations

import io
import json
import math
import shutil
import sys
import zipfile
from pathlib import Path

import numpy as np

NEAR_FRACTION = 0.02  # a "near" pose lies within this fraction of the grid's extent of a face
OUT_FRACTION = 0.5  # an "outside" pose lies up to this fraction of the extent beyond a face
RATE_MAX_RADPS = 0.5  # the loads FMUs' body rates p, q, r are drawn in +-this


# ----------------------------------------------------------------------------- the FMU driver
def drive_fmu(fmu_path: str, poses_npy: str, out_npy: str) -> None:
    """Drive one FMU at the poses of ``poses_npy`` (one doStep each); save every output as (N, n_out) float64.

    Runs in its own process (``--drive-fmu``): never import two AARWake FMUs in one process. The
    pose columns are named in ``<poses stem>.json``; writes ``out_npy`` and ``<out stem>.json``
    (output names, count of non-OK steps).
    """
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave, fmi2OK, fmi2True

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
            # the raw call: FMU2Slave.doStep drops the status (fmi2Warning, say, outside the grid)
            status = fmu.fmi2DoStep(fmu.component, k * step, step, fmi2True)
            statuses += int(status != fmi2OK)
            result[k, : len(reals)] = fmu.getReal(real_vr)
            result[k, len(reals) :] = [float(bool(v)) for v in fmu.getBoolean(bool_vr)] if bool_vr else []
        fmu.terminate()
    finally:
        fmu.freeInstance()
        shutil.rmtree(unzip, ignore_errors=True)
    np.save(out_npy, result)
    Path(out_npy).with_suffix(".json").write_text(json.dumps({"names": names, "non_ok_steps": statuses}))
    print(f"drove {fmu_path}: {n_points} steps, {len(names)} outputs, {statuses} non-OK steps", flush=True)


def embedded_grid(fmu_path: Path):
    """(box, meta) of the table embedded in an FMU (a resources/*.npz with x, y, z): box the grid's
    (lower, upper) corners, meta its meta record (a dict, empty if it has none); (None, {}) without one."""
    with zipfile.ZipFile(fmu_path) as zf:
        tables = sorted(
            (n for n in zf.namelist() if n.startswith("resources/") and n.endswith(".npz")),
            key=lambda n: "table" not in n,
        )
        for name in tables:
            with np.load(io.BytesIO(zf.read(name))) as t:
                if all(k in t.files for k in "xyz"):
                    box = np.array([t[k].min() for k in "xyz"]), np.array([t[k].max() for k in "xyz"])
                    return box, json.loads(str(t["meta"][()])) if "meta" in t.files else {}
    return None, {}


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


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit("usage: compare_drive.py FMU POSES.npy OUT.npy")
    drive_fmu(*sys.argv[1:])
