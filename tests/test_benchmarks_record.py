"""The benchmarks' figures reach the record (benchmarks/figures.json) under the names it holds.

Each benchmark turns what it measured into ``(name, value, unit)`` figures in a function of its
own; these tests feed those functions made-up measurements (no timing) and check that every
figure the committed record holds for that benchmark comes out under the same name, so that a
re-measurement replaces the row the docs quote instead of adding one beside it. And the shared
helper (``figures.publish``) writes well-formed rows to the record it is pointed at, or none.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
BENCHMARKS = ROOT / "benchmarks"


@pytest.fixture
def bench(monkeypatch):
    """Import a module of benchmarks/ by name."""
    monkeypatch.syspath_prepend(str(BENCHMARKS))

    def load(name):
        __import__(name)
        return sys.modules[name]

    return load


def seeded_names(figures, benchmark):
    return {r["figure"] for r in figures.read_record() if r["benchmark"] == benchmark}


def check_names(bench, benchmark, produced):
    """Every figure the committed record holds for ``benchmark`` is among ``produced``."""
    figures = bench("figures")
    names = [name for name, _, _ in produced]
    assert len(names) == len(set(names)), f"{benchmark} produces a figure name twice"
    missing = seeded_names(figures, benchmark) - set(names)
    assert not missing, f"{benchmark} no longer produces the record's figures {sorted(missing)}"


def test_bench_kernel_names(bench):
    mod = bench("bench_kernel")
    res = {"velocity": {"pairs_per_s": 8e8}, "velocity + gradient": {"pairs_per_s": 4e8}}
    wake = {"velocity, general kernel": {"pairs_per_s": 8e8}, "velocity, row kernel": {"pairs_per_s": 1.2e9}}
    rows = mod.recorded_figures(2, res, wake)
    check_names(bench, "bench_kernel.py", rows)
    assert dict((n, v) for n, v, _ in rows)["kernel, velocity / velocity + gradient"] == 2.0


def test_bench_fly_names(bench):
    mod = bench("bench_fly")
    runs = [{"loop": 0.1, "setup": 0.05}, {"loop": 0.2, "setup": 0.07}, {"loop": 0.3, "setup": 0.06}]
    rows = mod.recorded_figures(20.0, {(a, m): runs for a in mod.AIRCRAFT for m in mod.COUPLINGS})
    check_names(bench, "bench_fly.py", rows)
    values = dict((n, v) for n, v, _ in rows)
    assert values["A320, loads: loop real-time factor"] == 100  # 20 s over the median loop of 0.2 s
    assert values["A320, loads: per step"] == round(0.2 / (20 * mod.RATE_HZ) * 1e6, 1)


def test_bench_study_names(bench):
    mod = bench("bench_study")
    median_runs = {"fmu": (9.6, {"exact": 7.6}, {}), "direct": (8.0, {"exact": 7.0}, {})}
    rows = mod.recorded_figures(341, median_runs)
    check_names(bench, "bench_study.py", rows)
    assert dict((n, v) for n, v, _ in rows)["study map, FMU / in-process"] == 1.2


def test_bench_regenerate_names(bench):
    from aarwake.runtime.table import load_table
    from aarwake.shipped import default_table_path

    mod = bench("bench_regenerate")
    table = load_table(default_table_path())  # the default regeneration's table: its sizes name the stages
    stages = dict.fromkeys(("lattice", "rollup", "grid", "landmarks", "accuracy", "write", "total"), 1.0)
    n_f, n_steps = table.meta["n_line_vortices"], table.meta["n_steps"]
    # bench_scaling's cases: 10 to 40 strips per side at the default steps, 1.25 and 2.5 spans at 61
    scaling = [("line vortices", nf, n_steps, 0.5) for nf in (21, 41, 61, 81)]
    scaling += [("steps", n_f, ns, 0.1) for ns in (n_steps // 4, n_steps // 2)]
    rows = mod.default_figures(stages, table) + mod.rollup_figures(
        scaling, {"1 thread": 0.5, "2 threads": 0.4}, table.meta
    )
    check_names(bench, "bench_regenerate.py", rows)
    with pytest.raises(ValueError, match="no figure name"):
        mod.default_figures({**stages, "new stage": 1.0}, table)


def test_bench_native_fmu_names_and_the_c_hosts_output(bench):
    mod = bench("bench_native_fmu")
    med = dict.fromkeys(("native", "native_fmi3", "native_1", "trivial", "trivial_interface", "AARWake"), 1e-5)
    # what the C host prints, from its own printf formats (a change of them fails here)
    source = (ROOT / "examples" / "c_host" / "aarwake_c_host.c").read_text()
    formats = re.findall(r'printf\("((?:instantiate|cycle, )[^"]*?)\\n"', source)
    assert len(formats) == 3, formats
    init, smooth, random = (f.replace("%ld", "%d") for f in formats)
    output = "\n".join([init % 5.38, smooth % (0.276, 1_000_000, 0.0), random % (0.654, 1_000_000, 0.216)]) + "\n"
    rows = mod.fmpy_figures(med) + mod.host_figures(output)
    check_names(bench, "bench_native_fmu.py", rows)
    values = dict((n, v) for n, v, _ in rows)
    assert values["C host, cycle at random points, median over 1,000,000"] == 0.654
    assert values["C host, warnings logged per cycle at random points"] == 0.216
    with pytest.raises(RuntimeError, match="C host"):
        mod.host_figures("instantiate + initialize: median 5.38 ms of 21\n")


def parse(figures, argv):
    parser = argparse.ArgumentParser()
    figures.add_record_options(parser)
    return parser.parse_args(argv)


def test_publish_writes_well_formed_rows_where_it_is_told_and_none_with_no_record(bench, tmp_path, monkeypatch):
    figures = bench("figures")
    rows = [("cycle, median", 41.6, "us"), ("ratio", 2, "")]
    committed = figures.RECORD.read_text()
    path = tmp_path / "trial.json"
    figures.publish("bench_kernel.py", rows, 0.5, parse(figures, ["--record", str(path)]))
    written = json.loads(path.read_text())["figures"]
    assert [(r["figure"], r["value"], r["unit"], r["load"]) for r in written] == [
        ("cycle, median", 41.6, "us", 0.5),
        ("ratio", 2, "", 0.5),
    ]
    assert all(set(r) == {"benchmark", "figure", "value", "unit", "date", "load", "machine"} for r in written)
    assert re.fullmatch(r"\d{4}-\d\d-\d\d \d\d:\d\d UTC", written[0]["date"])

    other = tmp_path / "from_env.json"
    monkeypatch.setenv(figures.RECORD_ENV, str(other))
    figures.publish("bench_kernel.py", rows, None, parse(figures, []))
    assert len(figures.read_record(other)) == 2
    figures.publish("bench_kernel.py", [("ratio", 3, "")], None, parse(figures, ["--no-record"]))
    assert [r["value"] for r in figures.read_record(other)] == [41.6, 2]
    assert figures.RECORD.read_text() == committed


@pytest.mark.parametrize("value", [float("nan"), float("inf"), "1.0", None, True])
def test_the_record_refuses_a_value_that_is_not_a_number(bench, tmp_path, value):
    figures = bench("figures")
    with pytest.raises(ValueError, match="not a finite"):
        figures.record("bench_kernel.py", [("x", value, "s")], None, tmp_path / "r.json")
    assert not (tmp_path / "r.json").exists()
