"""Both receiver models along a user's path: the loads model's and the single point's dC_l, dC_m, dC_n.

``aarwake compare`` reads a path (:func:`read_path`: a CSV of the receiver's CG and attitude in
tanker axes, optionally its body rates) and evaluates at every row (:func:`compare_path`):

- the **loads model**, what the receiver-loads FMU (AARWakeLoads) runs: the receiver file's
  lattice with the table's interpolated wake velocity at every one of its points
  (:func:`aarwake.runtime.loads.wake_increments`);
- the **single-point model's loads**: the single-point FMU gives only the wake velocity and
  Etkin's equivalent rates at the CG; the loads a simulator would get from them are estimated
  with the same receiver lattice, fed that uniform velocity and those rates (P1w, R1w on the
  wing and tailplane, P2w, R2w on the fin, Q_w on all) instead of the wake at each point
  (:func:`aarwake.receiver.loads_check.single_point_increments`, the study's single-point
  model): the lattice's own derivatives applied to the FMU's outputs, so the two differ by
  the wake's variation over the receiver alone;
- the single-point FMU's ``single_point_trusted`` flag for a receiver of the file's span
  (:func:`aarwake.runtime.landmarks.trusted_point` on the landmarks its build embeds,
  :func:`aarwake.tanker.landmarks.table_landmarks`).

:func:`write_comparison` writes the table (CSV) and the plot (:mod:`aarwake.compare_plots`);
:func:`summary` gives the figures the command prints.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from .errors import UsageError

__all__ = ["PATH_COLUMNS", "RATE_COLUMNS", "COEFFICIENTS", "read_path", "compare_path", "summary", "write_comparison"]

#: the path file's columns: time (s), the CG in tanker axes (m), the attitude relative to them (rad)
PATH_COLUMNS = ("t", "x", "y", "z", "phi", "theta", "psi")
#: optional columns: the receiver's body rates, rad/s (0 when absent)
RATE_COLUMNS = ("p", "q", "r")
#: the coefficients compared
COEFFICIENTS = ("dC_l", "dC_m", "dC_n")


def read_path(csv_path) -> dict:
    """The path file's columns as float arrays (n,), rates 0 where the file has none.

    A missing file or column, a value that is not a finite number or times that do not
    increase raise :class:`UsageError` naming the file, the row and the column.
    """
    csv_path = Path(csv_path)
    where = f"path file {csv_path}"
    try:
        with open(csv_path, newline="") as fh:
            reader = csv.DictReader(fh)
            names = [n.strip() for n in (reader.fieldnames or [])]
            raw = [[(v or "").strip() for v in row.values()] for row in reader]
    except OSError as exc:
        raise UsageError(
            f"cannot read {where}: {exc.strerror}; give a CSV with columns {', '.join(PATH_COLUMNS)}"
        ) from None
    missing = [c for c in PATH_COLUMNS if c not in names]
    if missing:
        raise UsageError(
            f"{where} has no column(s) {', '.join(missing)}; its header must name {', '.join(PATH_COLUMNS)} "
            f"(tanker axes, m and rad) and optionally {', '.join(RATE_COLUMNS)} (rad/s)"
        )
    if not raw:
        raise UsageError(f"{where} has a header but no rows; give at least one point of the path")
    wanted = [c for c in PATH_COLUMNS + RATE_COLUMNS if c in names]
    out = {}
    for column in wanted:
        k = names.index(column)
        values = np.empty(len(raw))
        for i, row in enumerate(raw):
            try:
                values[i] = float(row[k])
            except (ValueError, IndexError):
                values[i] = math.nan
            if not math.isfinite(values[i]):
                text = row[k] if k < len(row) else ""
                raise UsageError(f"{where}, row {i + 2}, column {column}: {text!r} is not a finite number")
        out[column] = values
    for column in RATE_COLUMNS:
        out.setdefault(column, np.zeros(len(raw)))
    if len(raw) > 1 and not np.all(np.diff(out["t"]) > 0):
        i = int(np.argmax(np.diff(out["t"]) <= 0))
        raise UsageError(f"{where}, row {i + 3}: the time t must increase from row to row")
    return out


def compare_path(table, receiver_path, path) -> dict:
    """Both models along ``path`` (:func:`read_path`'s dict) on ``table`` for the receiver file ``receiver_path``.

    Returns a dict of (n,) arrays: the path's columns; ``<c>_loads`` and ``<c>_sp`` for each
    ``c`` of :data:`COEFFICIENTS`, and ``<c>_diff`` = single point - loads; ``in_table_loads``
    (every lattice point inside the grid), ``in_table`` (the CG inside it) and
    ``single_point_trusted``. The tanker flies at the table's airspeed and density.
    """
    from .receiver.loads_check import single_point_increments
    from .receiver.loads_model import receiver_lattice
    from .receiver.model import Receiver, flight_condition
    from .runtime.landmarks import LandmarkError, distances_point, trusted_point
    from .runtime.loads import LOADS_OUTPUTS, VelocityLookup, wake_increments
    from .runtime.trust_regions import RULE
    from .tanker.landmarks import table_landmarks

    condition = flight_condition(table)
    receiver = Receiver.from_file(receiver_path, condition.mach)
    lattice = receiver_lattice(receiver)
    lookup = VelocityLookup(table)
    pos = np.column_stack([path[c] for c in ("x", "y", "z")])
    rates = np.column_stack([path[c] for c in RATE_COLUMNS])
    n = pos.shape[0]
    index = [LOADS_OUTPUTS.index(c) for c in COEFFICIENTS]
    loads = np.empty((n, len(COEFFICIENTS)))
    in_loads = np.empty(n, bool)
    for k in range(n):
        out, in_loads[k] = wake_increments(
            lattice,
            lookup,
            pos[k],
            path["phi"][k],
            path["theta"][k],
            path["psi"][k],
            rates[k],
            condition.V_mps,
            condition.rho_kgpm3,
        )
        loads[k] = [out[j] for j in index]
    sp = single_point_increments(
        table, receiver_path, pos, path["theta"], phi_rad=path["phi"], psi_rad=path["psi"], body_rate_radps=rates
    )
    inside = table.contains(pos)
    try:
        lm = table_landmarks(
            table
        )  # the record the FMU's build embeds (the compiled kernel's where the table has none)
    except LandmarkError:  # a table without a marched wake: the FMU trusts the single point nowhere
        lm = None
    trusted = np.array(
        [
            lm is not None and trusted_point(RULE, lm, x, distances_point(lm, x, y, z), receiver.span_m, bool(i))
            for (x, y, z), i in zip(pos.tolist(), inside)
        ],
        bool,
    )
    result = {c: path[c] for c in PATH_COLUMNS + RATE_COLUMNS}
    for j, c in enumerate(COEFFICIENTS):
        result[f"{c}_loads"] = loads[:, j]
        result[f"{c}_sp"] = np.asarray(sp[c], float)
        result[f"{c}_diff"] = result[f"{c}_sp"] - loads[:, j]
    result.update(in_table_loads=in_loads, in_table=inside, single_point_trusted=trusted)
    return result


def summary(result, criterion=None) -> dict:
    """The comparison's key figures: max |difference| of each coefficient, the share of points whose
    |dC_l difference| exceeds ``criterion`` (default the note's :data:`aarwake.receiver.study.CRITERION_CL`),
    among all and among the trusted ones, and the share of points where the single point is not trusted."""
    from .receiver.regions import CRITERION_CL

    criterion = CRITERION_CL if criterion is None else criterion
    over = np.abs(result["dC_l_diff"]) > criterion
    trusted = result["single_point_trusted"]
    return {
        "points": int(over.size),
        "criterion": criterion,
        "max_abs_diff": {c: float(np.max(np.abs(result[f"{c}_diff"]))) for c in COEFFICIENTS},
        "share_over_criterion": float(over.mean()),
        "share_over_criterion_trusted": float(over[trusted].mean()) if trusted.any() else math.nan,
        "share_untrusted": float(1.0 - trusted.mean()),
        "share_outside_grid_loads": float(1.0 - result["in_table_loads"].mean()),
    }


def write_comparison(result, out_dir, title, criterion=None):
    """Write ``compare.csv`` (one row per path point, the columns of :func:`compare_path`) and
    ``compare.png`` into ``out_dir``, each atomically; returns their paths."""
    import io

    from .compare_plots import plot_comparison
    from .files import atomic_output

    out_dir = Path(out_dir)
    columns = list(result)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in zip(*(result[c] for c in columns)):
        writer.writerow([str(bool(v)) if isinstance(v, (bool, np.bool_)) else repr(float(v)) for v in row])
    table_path = out_dir / "compare.csv"
    with atomic_output(table_path) as fh:
        fh.write(buf.getvalue().encode())
    from .receiver.regions import CRITERION_CL

    plot = plot_comparison(
        result, out_dir / "compare.png", title, CRITERION_CL if criterion is None else criterion, COEFFICIENTS
    )
    return [table_path, plot]
