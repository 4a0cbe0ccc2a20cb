"""The one record of measured figures (benchmarks/figures.json) and the page that renders it.

Every benchmark that measures a figure the docs quote writes it here with ``record``: its name
(unique over the record), value, unit, when it was measured, the machine's load average at the
start, and the machine. ``docs/figures.md`` is generated from the record
(``python benchmarks/figures.py`` rewrites it; the tests check that it is current) and the other
docs quote that page through ``<!-- figures-from: figures.md -->`` blocks, which the tests hold
to the page row by row. So a re-measurement changes one file, and a stale copy fails a test.
"""

from __future__ import annotations

import datetime
import json
import math
import os
import platform
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RECORD = ROOT / "benchmarks" / "figures.json"
PAGE = ROOT / "docs" / "figures.md"
#: the environment variable naming another record to write (a trial run's copy), as ``--record`` does
RECORD_ENV = "AARWAKE_FIGURES"

#: the benchmarks in the order the page shows them, with what each measures (the page's headings)
BENCHMARKS = {
    "bench_fmu.py": "The single-point FMU (AARWake) through fmpy",
    "bench_native_fmu.py": "The native FMU (AARWakeNative)",
    "bench_loads_fmu.py": "The receiver-loads FMU (AARWakeLoads) beside the single-point FMU",
    "bench_regenerate.py": "Regenerating the shipped table",
    "bench_kernel.py": "The vortex kernel",
    "bench_study.py": "The accuracy study",
    "bench_fly.py": "Flights (aarwake fly)",
    "manual": "Measured by hand (no benchmark records these yet)",
}


def this_machine() -> str:
    """A short description of the machine: CPU model, cores, system."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores, {platform.system()}"


def load_average() -> float | None:
    """The 1-minute load average now (None where the system has none, e.g. Windows)."""
    try:
        return round(os.getloadavg()[0], 2)
    except (AttributeError, OSError):
        return None


def read_record(path: Path = RECORD) -> list[dict]:
    return json.loads(path.read_text())["figures"] if path.is_file() else []


def record(benchmark: str, figures, load: float | None, path: Path = RECORD, when=None) -> None:
    """Write ``figures`` (``(name, value, unit)`` triples) measured by ``benchmark`` now.

    ``load`` is the load average taken before the measurement (``load_average()``). A figure of
    the same benchmark and name replaces the old one; the rest of the record stays.
    """
    if benchmark not in BENCHMARKS:
        raise ValueError(f"unknown benchmark {benchmark!r}: add it to BENCHMARKS in {__file__}")
    when = when or datetime.datetime.now(datetime.timezone.utc)
    stamp = when.strftime("%Y-%m-%d %H:%M UTC")
    rows = read_record(path)
    new = {name: (value, unit) for name, value, unit in figures}
    for name, (value, unit) in new.items():
        if not (name and isinstance(name, str) and isinstance(unit, str)):
            raise ValueError(f"{benchmark}: a figure needs a name and a unit (text), got {name!r}, {unit!r}")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ValueError(f"{benchmark}: figure {name!r} is {value!r}, not a finite int or float")
    rows = [r for r in rows if not (r["benchmark"] == benchmark and r["figure"] in new)]
    machine = this_machine()
    for name, (value, unit) in new.items():
        rows.append(
            {
                "benchmark": benchmark,
                "figure": name,
                "value": value,
                "unit": unit,
                "date": stamp,
                "load": load,
                "machine": machine,
            }
        )
    taken = [r["figure"] for r in rows]
    twice = sorted({n for n in taken if taken.count(n) > 1})
    if twice:
        raise ValueError(f"figure names must be unique over the record, {twice} appear twice")
    path.write_text(json.dumps({"figures": rows}, indent=1) + "\n")
    print(f"recorded {len(new)} figures of {benchmark} in {path}; 'python benchmarks/figures.py' renders them")
    older = [r["figure"] for r in rows if r["benchmark"] == benchmark and r["figure"] not in new]
    if older:
        # a run with other options (fewer positions, a shorter flight) names some figures differently
        print(f"{len(older)} older figures of {benchmark} were not measured by this run and stay as they were:")
        print("".join(f"  {name}\n" for name in older), end="")


def add_record_options(parser) -> None:
    """The options every benchmark shares: ``--no-record`` and ``--record PATH``."""
    parser.add_argument("--no-record", action="store_true", help="print the figures only, leave the record as it is")
    parser.add_argument(
        "--record",
        type=Path,
        default=None,
        metavar="PATH",
        help=f"the record to write (default: ${RECORD_ENV} if set, else benchmarks/figures.json)",
    )


def record_path(path: Path | None = None) -> Path:
    """The record a run writes: ``path``, else the file ``$AARWAKE_FIGURES`` names, else RECORD."""
    return Path(path or os.environ.get(RECORD_ENV) or RECORD)


def start(benchmark: str) -> float | None:
    """Print when, where and at what load ``benchmark`` starts; returns the load (for ``publish``)."""
    load = load_average()
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    print(f"{benchmark}: {now}, {this_machine()}, load average (1 min) {load} at start")
    return load


def publish(benchmark: str, figures, load: float | None, args) -> None:
    """Print ``figures`` (``(name, value, unit)`` triples) as a table and record them, unless
    ``args.no_record``, in ``record_path(args.record)`` (``args``: parsed with ``add_record_options``)."""
    print("| figure | value | unit |\n| --- | --- | --- |")
    for name, value, unit in figures:
        print(f"| {name} | {format_value(value)} | {unit} |")
    print(f"load average (1 min) at the end: {load_average()}")
    if not args.no_record:
        record(benchmark, figures, load, record_path(args.record))


def format_value(value) -> str:
    """A figure as the page prints it: integers with thousands separators, others as recorded."""
    return f"{value:,}" if isinstance(value, int) else repr(value)


def render(rows: list[dict]) -> str:
    """The text of docs/figures.md for the record's rows."""
    out = [
        "# Measured figures",
        "",
        "<!-- generated by 'python benchmarks/figures.py' from benchmarks/figures.json: do not edit -->",
        "",
        "Every figure the project measures (times, rates, memory), as the benchmarks last recorded it,",
        "with the date, the 1-minute load average before the run (2 cores: 2.0 is a busy machine) and",
        "the machine. The other documents quote this page; `.venv/bin/python benchmarks/<name>.py` measures",
        "again and updates the record, `.venv/bin/python benchmarks/figures.py` this page. A load above about",
        "1 means the machine was shared: compare such figures only with figures measured beside them.",
        "",
    ]
    machines = sorted({r["machine"] for r in rows})
    for bench in sorted({r["benchmark"] for r in rows}, key=list(BENCHMARKS).index):
        command = "no command" if bench == "manual" else f"`.venv/bin/python benchmarks/{bench}`"
        out += [f"## {BENCHMARKS[bench]}", "", command, ""]
        out += ["| figure | value | unit | measured | load | machine |", "| --- | --- | --- | --- | --- | --- |"]
        for r in (r for r in rows if r["benchmark"] == bench):
            load = "" if r["load"] is None else f"{r['load']:.2f}"
            out.append(
                f"| {r['figure']} | {format_value(r['value'])} | {r['unit']} | {r['date']} | {load} | "
                f"{machines.index(r['machine']) + 1} |"
            )
        out.append("")
    out += ["## Machines", "", "| machine | description |", "| --- | --- |"]
    out += [f"| {k} | {m} |" for k, m in enumerate(machines, 1)]
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    args = sys.argv[1:] if argv is None else argv
    text = render(read_record())
    if args == ["--check"]:
        current = PAGE.read_text() if PAGE.is_file() else ""
        print("docs/figures.md is current" if current == text else "docs/figures.md is stale")
        return 0 if current == text else 1
    if args:
        print("usage: python benchmarks/figures.py [--check]   (rewrites docs/figures.md from the record)")
        return 2
    PAGE.write_text(text)
    print(f"wrote {PAGE.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
