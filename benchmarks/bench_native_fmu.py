"""Benchmark: the native (C) AARWake FMU against the trivial pythonfmu FMU and the pythonfmu AARWake.

Run by hand (not part of the test suite): ``python benchmarks/bench_native_fmu.py [--table PATH]
[--cycles N] [--host-cycles N] [--no-record] [--record PATH]``. Needs a C compiler (``$CC`` or ``cc``).

What is measured, in one run:

- through fmpy's ``FMU2Slave`` (``FMU3Slave`` for the native FMU's FMI 3.0 build), side by side: one
  cycle = set the inputs (one fmi2SetReal), fmi2DoStep,
  get the outputs (fmi2GetReal of the 11 Reals and fmi2GetBoolean of in_table; the trivial FMU
  its one input and output), for the native FMU, the trivial pythonfmu FMU, the trivial pythonfmu
  FMU with AARWake's interface (every variable of the declaration, registered the plain pythonfmu
  way, a doStep that computes nothing: the same full cycle as the native FMU's, so the two
  compare like for like) and the pythonfmu AARWake. The cycles are interleaved (the order
  rotating every cycle) so that all see the same load; medians over all cycles. The trivial
  FMUs and the fmpy instance helper are those of benchmarks/bench_fmu.py (imported, not copied). The trajectory is bench_fmu.py's lateral
  traverse one span behind the tanker with the attitude varying.
- from the plain C host examples/c_host/aarwake_c_host.c (no Python in the process): the median
  cost per cycle over N cycles along a smooth trajectory and at random points (in and out of the
  grid, attitudes over +-pi), and the median instantiation + initialization time of 21.

The targets: native / trivial <= 1.0 through fmpy (reported for the same cycle, the full
one against the trivial interface FMU and the one-in-one-out one against the trivial FMU, and for
each FMU's own cycle); <= 1 us per cycle and <= 50 ms
initialization from the C host. The figures go to the record (benchmarks/figures.json, rendered
as docs/figures.md) unless ``--no-record``.
"""

from __future__ import annotations

import argparse
import re
import statistics
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_fmu import Instance, bench_table, build_trivial, build_trivial_interface, full_cycle  # noqa: E402  (the trivial FMUs, the fmpy helper)

from aarwake.fmus.build import INPUT_NAMES, build_fmu  # noqa: E402
from aarwake.runtime.variables import SINGLE_POINT_VARIABLES, names  # noqa: E402
from aarwake.fmus.native import build_native_fmu, compiler_command  # noqa: E402
from figures import add_record_options, publish, start  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


class Fmi3Instance(Instance):
    """bench_fmu.Instance over fmpy's FMU3Slave: the FMI 3.0 build's slave answers setReal and getReal
    (as setFloat64 and getFloat64), so that it runs the same cycle as the FMI 2.0 FMUs."""

    def start(self):
        from fmpy.fmi3 import FMU3Slave

        t0 = time.perf_counter()
        slave = FMU3Slave(
            guid=self.md.guid,
            unzipDirectory=self.unzipped,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=self.name,
        )
        slave.instantiate()
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        elapsed = time.perf_counter() - t0
        slave.setReal, slave.getReal = slave.setFloat64, slave.getFloat64
        return slave, elapsed


def fmpy_cycles(fmus: dict, n: int) -> dict:
    """name -> per-cycle seconds through fmpy for each entry of ``fmus`` (name -> (path, one_in_one_out)),
    interleaved. one_in_one_out: the trivial FMU's cycle (one Real set, doStep, one Real got; for
    AARWake y in, w_w out), else the full cycle (6 inputs, 11 Reals and in_table out)."""
    instances = {name: (Fmi3Instance if "fmi3" in name else Instance)(path, name) for name, (path, _) in fmus.items()}
    slaves = {name: inst.start()[0] for name, inst in instances.items()}
    span = 44.55
    y_m = np.linspace(-0.6 * span, 0.6 * span, n).tolist()
    phi_rad = (0.2 * np.sin(np.linspace(0.0, 20.0, n))).tolist()
    h = 0.01
    clock = time.perf_counter
    times = {name: [] for name in fmus}

    def make_cycle(name):
        inst, slave, out = instances[name], slaves[name], times[name]
        if fmus[name][1]:
            vr_u, vr_y = ([inst.vr["u"]], [inst.vr["y"]]) if "u" in inst.vr else ([inst.vr["y"]], [inst.vr["w_w"]])

            def cycle(k, t):
                a = clock()
                slave.setReal(vr_u, [y_m[k]])
                slave.doStep(t, h)
                slave.getReal(vr_y)
                out.append(clock() - a)
        else:
            vr_in = [inst.vr[v] for v in INPUT_NAMES]
            # every output, as the declaration types them (Reals in one call, Booleans in another)
            vr_real = [inst.vr[v] for v in names(SINGLE_POINT_VARIABLES, "output", "Real")]
            vr_bool = [inst.vr[v] for v in names(SINGLE_POINT_VARIABLES, "output", "Boolean")]
            cycle = full_cycle(slave, (vr_in, vr_real, vr_bool), out, y_m, phi_rad, span, h)

        return cycle

    cycles = [make_cycle(name) for name in fmus]
    for k in range(n):
        for j in range(len(cycles)):
            cycles[(k + j) % len(cycles)](k, k * h)
    for slave in slaves.values():
        slave.terminate()
        slave.freeInstance()
    return times


def c_host(native_fmu: Path, work: Path, cycles: int) -> str:
    """What the C host's bench mode prints for the native FMU."""
    folder = work / "native_unzipped"
    with zipfile.ZipFile(native_fmu) as zf:
        zf.extractall(folder)
    exe = work / "aarwake_c_host"
    subprocess.run(
        [
            *compiler_command(),
            "-std=c99",
            "-O2",
            f"-I{folder / 'sources'}",
            "-o",
            str(exe),
            str(ROOT / "examples" / "c_host" / "aarwake_c_host.c"),
            "-ldl",
            "-lpthread",
            "-lm",
        ],
        check=True,
    )
    done = subprocess.run([str(exe), str(folder), "bench", str(cycles)], capture_output=True, text=True, check=True)
    return done.stdout


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--table",
        type=Path,
        default=None,
        help="wake table (default: the shipped one, or a horseshoe stand-in when it is absent)",
    )
    parser.add_argument("--cycles", type=int, default=20000, help="cycles per FMU through fmpy (default 20000)")
    parser.add_argument(
        "--host-cycles", type=int, default=1_000_000, help="cycles of each kind from the C host (default 1000000)"
    )
    add_record_options(parser)
    args = parser.parse_args(argv)
    load = start("bench_native_fmu.py")
    with tempfile.TemporaryDirectory(prefix="aarwake_bench_native_") as work:
        work = Path(work)
        table_path = bench_table(args.table, work)
        native_fmu = build_native_fmu(table_path, work / "AARWakeNative.fmu")
        native_fmi3 = build_native_fmu(table_path, work / "fmi3" / "AARWakeNative.fmu", fmi_version=3)
        fmus = {
            "native": (native_fmu, False),
            "native_fmi3": (native_fmi3, False),
            "native_1": (native_fmu, True),
            "trivial": (build_trivial(work), True),
            "trivial_interface": (build_trivial_interface(work), False),
            "AARWake": (build_fmu(table_path, work / "AARWake.fmu"), False),
        }
        times = fmpy_cycles(fmus, args.cycles)
        print(f"table: {table_path.name}; {args.cycles} cycles per FMU through fmpy, interleaved")
        host = c_host(native_fmu, work, args.host_cycles)
        print(f"C host, {args.host_cycles} cycles of each kind:\n{host}", end="")
    figures = fmpy_figures({name: statistics.median(t) for name, t in times.items()}) + host_figures(host)
    publish("bench_native_fmu.py", figures, load, args)
    print("targets: native / trivial <= 1.0; from the C host <= 1 us per cycle, <= 50 ms initialization")


def fmpy_figures(med):
    """The figures of the cycles through fmpy (``med``: the FMU's name in ``main`` -> median seconds)."""
    return [
        ("native AARWake cycle through fmpy, median", round(med["native"] * 1e6, 1), "us"),
        ("native AARWake FMI 3.0 build, the same cycle through fmpy, median", round(med["native_fmi3"] * 1e6, 1), "us"),
        (
            "trivial pythonfmu FMU with AARWake's interface, the same full cycle, median",
            round(med["trivial_interface"] * 1e6, 1),
            "us",
        ),
        ("trivial pythonfmu FMU cycle (one in, one out) through fmpy, median", round(med["trivial"] * 1e6, 1), "us"),
        (
            "native AARWake doing the trivial FMU's cycle (y in, w_w out), median",
            round(med["native_1"] * 1e6, 1),
            "us",
        ),
        ("pythonfmu AARWake cycle through fmpy beside the native one, median", round(med["AARWake"] * 1e6, 1), "us"),
        ("ratio native / trivial, the same full cycle", round(med["native"] / med["trivial_interface"], 2), ""),
        ("ratio native / trivial, the same one-in-one-out cycle", round(med["native_1"] / med["trivial"], 2), ""),
        ("ratio native full cycle / trivial one-in-one-out cycle", round(med["native"] / med["trivial"], 2), ""),
        ("ratio native / pythonfmu AARWake", round(med["native"] / med["AARWake"], 2), ""),
    ]


#: the C host's bench lines (examples/c_host/aarwake_c_host.c, bench())
HOST_INIT = re.compile(r"instantiate \+ initialize: median (\S+) ms of (\d+)")
HOST_CYCLE = re.compile(r"cycle, (smooth trajectory|random points): median (\S+) us over (\d+) cycles \((\S+) warnings")


def host_figures(output: str):
    """The figures of the C host's bench mode, read from what it printed."""
    init = HOST_INIT.search(output)
    cycles = {m[1]: m for m in HOST_CYCLE.finditer(output)}
    if init is None or set(cycles) != {"smooth trajectory", "random points"}:
        raise RuntimeError(f"the C host's bench output is not what bench_native_fmu.py reads:\n{output}")
    smooth, random = cycles["smooth trajectory"], cycles["random points"]
    return [
        (f"C host, cycle along a smooth trajectory, median over {int(smooth[3]):,}", float(smooth[2]), "us"),
        (f"C host, cycle at random points, median over {int(random[3]):,}", float(random[2]), "us"),
        ("C host, warnings logged per cycle at random points", float(random[4]), ""),
        (f"C host, instantiation + initialization, median of {init[2]}", float(init[1]), "ms"),
    ]


if __name__ == "__main__":
    main()
