"""Benchmark: the native receiver-loads model's step from a C host, Tornado and C-130, where its time goes.

Run by hand (not part of the test suite): ``python benchmarks/bench_native_loads.py [--table PATH]
[--steps N] [--repeats R] [--fmpy-cycles N]``. Needs a C compiler (``$CC`` or ``cc``).

What is measured, in one run:

- from a plain C host of the model's functions (tests/c/aw_loads_harness.c compiled at -O3 with the
  FMU's own model sources and generated headers: the step the FMU's fmi2DoStep calls, no Python in
  the process), the median cost of a step over N steps along a smooth trajectory at 100 Hz through
  the refuelling box and at random points in it, for each receiver; the runs interleaved (receiver
  by receiver, mode by mode, R times) and the median of the R medians reported;
- the mean time of each phase of a step (a second build with -DAW_LOADS_PHASES=5: the cells, the
  velocity lookup and onsets, the one product giving the circulation and the induced velocity across
  the bound legs, the legs' loads, the no-wake form), smooth trajectory;
- the loading time (the table, the lattice resource and the step's state: what instantiation and
  initialization do besides the FMI bookkeeping); the built FMU's instantiation + initialization
  (alone, the embedded table loaded, and beside an instance holding it) and its full cycle (9
  inputs set, doStep, 15 Reals and in_table got) from the plain C host tests/c/aw_loads_fmi_host.c,
  and through fmpy;
- through fmpy, the native loads FMU's full cycle (every input set, doStep, every Real output and
  in_table got: one call each) beside the trivial pythonfmu FMU with the same interface (made from the
  loads declaration by benchmarks/bench_fmu.py's generator: every variable, a do_step that computes
  nothing), the two interleaved cycle by cycle on the same trajectory.

The targets: at most 10 us a step (Tornado) and 15 us (C-130) along the smooth trajectory, twice that at
random points; instantiation + initialization at most 50 ms; through fmpy, a cycle at most the trivial
pythonfmu FMU's.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from aarwake.fmus import awt, native, native_loads  # noqa: E402
from aarwake.fmus.native import compiler_command  # noqa: E402
from aarwake.runtime import variables as declared  # noqa: E402
from aarwake.runtime.loads import LOADS_OUTPUTS  # noqa: E402
from aarwake.runtime.table import load_table  # noqa: E402
from aarwake.shipped import default_table_path  # noqa: E402

RECEIVERS = {"Tornado": ROOT / "aarwake/aircraft/tornado.toml", "C-130": ROOT / "aarwake/aircraft/c130.toml"}
PHASES = ("cells", "lookup + onsets", "circulation + induced (3n x n)", "loads", "no-wake form")


def build_harness(work: Path, table, phases: bool) -> Path:
    header = native.variables_header(
        declared.variables_of(declared.LOADS_MODEL),
        table.meta,
        "bench",
        model_identifier=native_loads.LOADS_NATIVE_MODEL_IDENTIFIER,
    )
    src = native_loads.stage_model_sources(work / "src", table, header)
    exe = work / ("harness_phases" if phases else "harness")
    c_files = [str(src / n) for n in native_loads.MODEL_SOURCES if n.endswith(".c")]
    flags = ["-DAW_LOADS_PHASES=5"] if phases else []
    subprocess.run(
        [*compiler_command(), "-std=c99", "-O3", *flags, f"-I{src}", "-o", str(exe)]
        + [str(ROOT / "tests/c/aw_loads_harness.c"), *c_files, "-lm"],
        check=True,
    )
    return exe


def run_bench(exe, table_awt, lattice, mode, steps):
    out = subprocess.run(
        [str(exe), "bench", str(table_awt), str(lattice), mode, str(steps)], capture_output=True, text=True, check=True
    ).stdout.split()
    values = {out[i]: out[i + 1] for i in range(1, len(out) - 1)}
    phases = None
    if "phases" in out:
        at = out.index("phases")
        phases = [float(v) for v in out[at + 1 : at + 1 + len(PHASES)]]
    return float(values["median"]), float(values["table"]), float(values["lattice"]), phases


def fmpy_figures(fmu, cycles):
    """(median instantiation + initialization, s; median full cycle, s) through fmpy, the FMU unzipped once."""
    from fmpy import extract
    from test_native_loads_fmu import INPUTS, Slave

    folder = extract(str(fmu))
    init = []
    for k in range(11):
        t0 = time.perf_counter()
        s = Slave(fmu, f"i{k}", unzipped=folder).start([-44.55, 2.0, 3.0, 0, 0, 0, 0, 0, 0])
        init.append(time.perf_counter() - t0)
        s.close()
    s = Slave(fmu, "cycle", unzipped=folder).start([-44.55, 2.0, 3.0, 0, 0, 0, 0, 0, 0])
    vr_in = [s.vr[n] for n in INPUTS]
    vr_out = [s.vr[n] for n in LOADS_OUTPUTS]
    vr_b = [s.vr["in_table"]]
    times = []
    for k in range(cycles):
        state = [-44.55 + 0.001 * k, 2.0, 3.0, 0.01, 0.0, 0.0, 0.02, 0.0, 0.0]
        t0 = time.perf_counter()
        s.fmu.setReal(vr_in, state)
        s.fmu.doStep(0.01 * k, 0.01)
        s.fmu.getReal(vr_out)
        s.fmu.getBoolean(vr_b)
        times.append(time.perf_counter() - t0)
    s.close()
    return statistics.median(init), statistics.median(times)


def against_trivial(fmu, work: Path, cycles: int):
    """(median full cycle of ``fmu``, of the trivial pythonfmu FMU with the loads interface), s, through
    fmpy, the two interleaved (the order alternating) on a traverse one span behind, the bank varying."""
    from bench_fmu import Instance, _build_slave, trivial_interface_slave

    folder = work / "trivial_loads"
    folder.mkdir(exist_ok=True)
    trivial = _build_slave(
        folder,
        "aarwake_bench_trivial_loads_slave",
        trivial_interface_slave(declared.variables_of(declared.LOADS_MODEL)),
        "AARWakeBenchTrivialLoads.fmu",
    )
    slaves = []
    for path in (fmu, trivial):
        instance = Instance(Path(path), "cycle")
        slave, _ = instance.start()
        slaves.append((slave, instance.inputs, instance.reals, instance.boolean))
    times = ([], [])
    clock = time.perf_counter
    for k in range(cycles):
        state = [-44.55, -5.0 + 10.0 * k / cycles, 3.0, 0.05 * ((k % 200) / 100.0 - 1.0), 0.02, 0.0, 0.01, 0.0, 0.0]
        for j in (0, 1) if k % 2 == 0 else (1, 0):
            slave, vr_in, vr_real, vr_bool = slaves[j]
            a = clock()
            slave.setReal(vr_in, state)
            slave.doStep(0.01 * k, 0.01)
            slave.getReal(vr_real)
            slave.getBoolean(vr_bool)
            times[j].append(clock() - a)
    for slave, *_ in slaves:
        slave.terminate()
        slave.freeInstance()
    return statistics.median(times[0]), statistics.median(times[1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--table", default=str(default_table_path()))
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--fmpy-cycles", type=int, default=5000)
    args = ap.parse_args(argv)
    table = load_table(args.table)
    print(f"load average {' / '.join(f'{v:.2f}' for v in os.getloadavg())} at start, {os.cpu_count()} cores")
    with tempfile.TemporaryDirectory(prefix="bench_native_loads_") as work:
        work = Path(work)
        table_awt = awt.write_binary_table(table, work / "wake_table.awt", landmarks=False)
        lattices = {}
        for name, toml in RECEIVERS.items():
            lattices[name] = work / f"{name}.awl"
            native_loads.write_lattice_resource(toml, table, lattices[name])
        exe, exe_phases = build_harness(work, table, False), build_harness(work, table, True)
        medians = {(r, m): [] for r in RECEIVERS for m in ("smooth", "random")}
        loading = {r: [] for r in RECEIVERS}
        for _ in range(args.repeats):
            for r in RECEIVERS:
                for m in ("smooth", "random"):
                    step, t_table, t_lattice, _ = run_bench(exe, table_awt, lattices[r], m, args.steps)
                    medians[(r, m)].append(step)
                    loading[r].append(t_table + t_lattice)
        print(f"\nstep from a C host (median of {args.repeats} medians of {args.steps} steps), us:")
        for r in RECEIVERS:
            s, q = statistics.median(medians[(r, "smooth")]), statistics.median(medians[(r, "random")])
            print(
                f"  {r:8s} smooth {s:6.2f}   random {q:6.2f}   loading (table + lattice) {statistics.median(loading[r]):.1f} ms"
            )
        print("\nwhere a smooth step's time goes (median us of each phase; the phase clocks add ~0.1 us):")
        for r in RECEIVERS:
            _, _, _, phases = run_bench(exe_phases, table_awt, lattices[r], "smooth", args.steps)
            total = sum(phases)
            parts = ", ".join(f"{name} {t:.2f} ({100 * t / total:.0f} %)" for name, t in zip(PHASES, phases))
            print(f"  {r:8s} {parts}")
        print("\nthe built FMU, from the plain C host tests/c/aw_loads_fmi_host.c (FMI 2.0, dlopen) and through fmpy:")
        for r, toml in RECEIVERS.items():
            fmu = native_loads.build_native_loads_fmu(toml, args.table, work / r / "AARWakeLoadsNative.fmu")
            folder = work / r / "unzipped"
            with zipfile.ZipFile(fmu) as zf:
                zf.extractall(folder)
            host = work / r / "fmi_host"
            subprocess.run(
                [*compiler_command(), "-std=c99", "-O2", f"-I{folder / 'sources'}", "-o", str(host)]
                + [str(ROOT / "tests/c/aw_loads_fmi_host.c"), "-ldl", "-lm"],
                check=True,
            )
            words = subprocess.run(
                [str(host), str(folder), "bench", str(args.steps)], capture_output=True, text=True, check=True
            ).stdout.split()
            print(
                f"  {r:8s} C host: instantiation + initialization {words[1]} ms alone (the table loaded), "
                f"{words[4]} ms beside an instance holding it; full cycle {words[7]} us"
            )
            if args.fmpy_cycles:
                init, cycle = fmpy_figures(fmu, args.fmpy_cycles)
                print(
                    f"  {r:8s} fmpy: instantiation + initialization {1e3 * init:.1f} ms, full cycle {1e6 * cycle:.1f} us"
                )
                native_s, trivial_s = against_trivial(fmu, work / r, args.fmpy_cycles)
                print(
                    f"  {r:8s} fmpy, interleaved: native loads FMU cycle {1e6 * native_s:.1f} us, trivial pythonfmu "
                    f"FMU with its interface {1e6 * trivial_s:.1f} us (ratio {native_s / trivial_s:.2f}; target <= 1)"
                )
    return 0


if __name__ == "__main__":
    sys.exit(main())
