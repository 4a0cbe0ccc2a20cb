"""The comparisons of benchmarks/compare_commits.py: the parity tolerance, the tables and the report.

Every compared number ``a`` (before) against ``b`` (after) must satisfy
``|a - b| <= max(4 ulp(a), 1e-12 * scale)``, ``scale`` the quantity's scale; each function here
compares one kind of output the two revisions wrote (FMU outputs at poses, csv files, tables,
flight histories) and adds its per-quantity table and its summary rows to a :class:`Report`.
"""

from __future__ import annotations

import csv
import datetime
import json
import math
import os
import platform
from pathlib import Path

import numpy as np

ULPS = 4
REL_TOL = 1e-12
TOLERANCE = f"max({ULPS} ulp, {REL_TOL:g} scale)"
TABLE_ARRAYS = ("x", "y", "z", "vel", "grad", "segments", "gamma")
#: csv columns left out of the comparison if present (run times differ from run to run)
TIMING_WORDS = ("time", "elapsed", "seconds", "wall")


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
        if rows:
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
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(_finite(record), indent=1, allow_nan=False) + "\n")
        print(f"wrote {path}")


def _finite(value):
    """``value`` with every non-finite float as its text ("inf", "nan"): JSON has no such numbers."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else str(float(value))
    if isinstance(value, np.integer):
        return int(value)
    return value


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
        f"{key}, {len(a)} poses ({inside}; steps not fmi2OK {ma['non_ok_steps']} before, "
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


def _column_scales(header, rows) -> dict:
    """name -> (scale, where from) of the numeric columns of a csv: the column's largest |value|, and
    for a difference column ``dQ_m`` (``Q_m - Q_exact``, the study's naming) at least that of ``Q_m``
    and ``Q_exact``: a difference carries the scale of what it differences (the study's dCL_sp is
    round-off around 1e-15, its own largest value no scale at all)."""
    own = {}
    for j, name in enumerate(header):
        own[name] = scale_of([float(r[j]) for r in rows if _is_number(r[j])])
    scales = {}
    for name in header:
        related = []
        if name.startswith("d") and name[1:] in own:
            base = name[1:]
            related = [n for n in (base, base.rsplit("_", 1)[0] + "_exact") if n in own and n != name]
        scale = max([own[name]] + [own[n] for n in related])
        scales[name] = (scale, "max |before| of " + ", ".join([name, *related]) if related else "max |before|")
    return scales


def compare_csv(a_path: Path, b_path: Path):
    """(ok, summary text, worst ratio, worst column, table rows): columns by name, numbers within the
    tolerance (scale: :func:`_column_scales` of ``a_path``), other cells exactly."""
    with open(a_path, newline="") as fh:
        ha, *ra = list(csv.reader(fh))
    with open(b_path, newline="") as fh:
        hb, *rb = list(csv.reader(fh))
    if sorted(ha) != sorted(hb) or len(ra) != len(rb):
        text = f"columns only in first {sorted(set(ha) - set(hb))}, only in second {sorted(set(hb) - set(ha))}"
        return False, f"{len(ra)} vs {len(rb)} rows; {text}", math.inf, "", []
    skipped = [h for h in ha if any(w in h.lower() for w in TIMING_WORDS)]
    rows, worst, worst_name, n_bad = [], 0.0, "", 0
    scales = _column_scales(ha, ra)
    for j, name in enumerate(ha):
        if name in skipped:
            continue
        k = hb.index(name)
        pairs = [(r1[j], r2[k]) for r1, r2 in zip(ra, rb)]
        numbers = [(float(x), float(y)) for x, y in pairs if _is_number(x) and _is_number(y)]
        text_bad = sum(x != y for x, y in pairs if not (_is_number(x) and _is_number(y)))
        x = np.array([p[0] for p in numbers])
        y = np.array([p[1] for p in numbers])
        scale, source = scales[name]
        largest, ratio, beyond = difference(x, y, scale)
        beyond += text_bad
        if text_bad:
            ratio = math.inf
        rows.append([name, f"{scale:.6g}", source, largest, ratio, beyond, _verdict(beyond)])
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
        shown = sorted((r for r in rows if r[4] != 0 or r[5] != 0), key=lambda r: -r[4])[:10]
        title = f"{figure}: {summary}; " + (
            "the columns that differ most" if shown else f"all {len(rows)} columns equal"
        )
        report.table("study", title, COLUMN_HEAD, shown)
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
            worst, worst_name = math.inf, key
            continue
        x, y = a[key], b[key]
        if x.shape != y.shape:
            rows.append([key, "", "", "", "", f"shape {x.shape} vs {y.shape}", "FAIL"])
            bad += 1
            worst, worst_name = math.inf, key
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
