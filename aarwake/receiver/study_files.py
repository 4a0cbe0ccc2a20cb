"""The study's files: CSV rows of the map, atomic writes, and the paths study.json records."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from ..files import atomic_output

__all__ = ["atomic_write", "csv_bytes", "map_rows", "recorded_path"]


def atomic_write(path, data: bytes):
    """Write ``data`` to ``path`` atomically (:func:`aarwake.files.atomic_output`); returns the path."""
    with atomic_output(path) as fh:
        fh.write(data)
    return Path(path)


def csv_bytes(rows, columns):
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([("" if r[c] is None else (f"{r[c]:.10g}" if isinstance(r[c], float) else r[c])) for c in columns])
    return buf.getvalue().encode()


def map_rows(res, region):
    keys = [k for k, v in res.items() if isinstance(v, np.ndarray)]
    n = res["y_m"].shape[0]
    rows = []
    for i in range(n):
        row = {k: (bool(res[k][i]) if res[k].dtype == bool else float(res[k][i])) for k in keys}
        row["region"] = str(region[i])
        rows.append(row)
    return rows, keys + ["region"]


def recorded_path(given, default):
    """The path study.json records: a file inside the checkout (or the installed package's
    parent folder) relative to it, any other as given; so committed results carry no machine's
    folder, whether the path was the default, forwarded by the CLI as absolute, or typed."""
    path = Path(default if given is None else given)
    root = Path(__file__).resolve().parents[2]
    try:
        return path.resolve().relative_to(root).as_posix()
    except ValueError:
        return str(path)
