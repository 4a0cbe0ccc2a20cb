"""Benchmark: the AARWake FMU's co-simulation cycle against a trivial pythonfmu FMU, through fmpy.

Run by hand (not part of the test suite): ``python benchmarks/bench_fmu.py [--table PATH] [--cycles N]``.

What is measured, in one process, side by side:

- one cycle = set inputs (one fmi2SetReal call), fmi2DoStep, get outputs (fmi2GetReal, plus
  fmi2GetBoolean for AARWake's in_table and single_point_trusted) through fmpy's ``FMU2Slave``. The trivial FMU (one Real
  input, one Real output, y = u), which this script builds, runs the same cycle with its one
  input and output. A second trivial FMU with AARWake's interface (every declared variable,
  registered the plain pythonfmu way, a doStep that computes nothing) runs AARWake's own cycle,
  which shows what the interface alone costs. A second AARWake instance runs the cycle of a host that
  reads the wake outputs alone (the single point's Real outputs and the two Booleans: the landmark
  distances are then never computed beyond what the region rule needs). The four cycles are interleaved (the order
  rotating every cycle) so that all see the same machine load; the figures are medians over all cycles. AARWake moves the
  receiver along a lateral traverse one span behind the tanker (a new position every cycle,
  attitude varying too), so the table lookup does its full work each step.
- the model's step alone: the package's ``single_point_floats`` (what doStep runs) on the same
  trajectory, outside FMI.
- instantiation + initialization (fmi2Instantiate, SetupExperiment, Enter/ExitInitializationMode,
  which loads the table and computes the first outputs): the first instance in the process
  and the median of later instances.

The targets: cycle ratio <= 3.0 with every output read, <= 2.5 with the wake outputs alone,
instantiation + initialization <= 0.5 s. The figures go to the record (benchmarks/figures.json,
rendered as docs/figures.md) unless ``--no-record``.

Where the time goes (measured on a 2-core machine shared by other work, load 1.6 to 4; the per-call
figures time each FMI call of a shorter pass one by one: compare them with the trivial FMU's calls of
the same pass, not with the cycle). What the host and pythonfmu's binary cost whatever the model does
(fmpy's ctypes calls, the binary building a Python list of value references per call and reading the
returned list, the GIL taken and given back) is about 1.6 to 1.8 times the trivial cycle for AARWake's
four calls, as the trivial FMU with AARWake's interface shows; the slave's own get/set are one list
comparison and one slice each (under 1 us). The step, about 8.5 us in process (warm) and 1.3 to 1.8
times that under the binary (Python's work there runs with caches the host and the other FMUs have
cooled): ``single_point_floats`` about 6.5 us (the trilinear lookup 2.2 us, of which one numpy dot
of the 8 weights by the cell's 8 x 12 values 1.4 us: plain floats take 3 us for the same sums; the
DCM 0.7 us; the rotation of the velocity and the gradient, 63 products on floats, 1.9 us; the outputs
list and the calls between the pieces the rest), the region rule about 0.5 us (``trust_rule.KeptCause``
evaluates it only where the CG may have left its region: a step 2.7 mm from the last on this path
compares one distance with one margin), the bookkeeping of ``do_step`` about 1 us. Reading the
distances adds about 3 us in process (the sheet about 1.3 us: the last nearest segment answers while
no other can have come nearer, else a search of a few segments; the height 0.7 us by bisection; the
tips and kinks 1 us), 2 to 3 times that under the binary.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

from aarwake.fmus.build import INPUT_NAMES, VARIABLES, build_fmu
from aarwake.runtime.single_point import POINT_OUTPUTS
from aarwake.runtime.variables import names
from aarwake.tanker.horseshoe import horseshoe_table
from aarwake.shipped import default_table_path
from figures import add_record_options, publish, start

TRIVIAL_SLAVE = textwrap.dedent('''
    """Trivial pythonfmu FMU for aarwake's benchmark: one input, one output, y = u."""
    from pythonfmu import Fmi2Causality, Fmi2Slave, Real


    class AARWakeBenchTrivial(Fmi2Slave):
        def __init__(self, **kwargs):
            super().__init__(**kwargs)
            self.u = 0.0
            self.y = 0.0
            self.register_variable(Real("u", causality=Fmi2Causality.input))
            self.register_variable(Real("y", causality=Fmi2Causality.output))

        def do_step(self, current_time, step_size):
            self.y = self.u
            return True
''')


def trivial_interface_slave(declared=VARIABLES) -> str:
    """Source of a trivial pythonfmu slave with AARWake's interface: every variable of ``declared``
    (same names, causalities, types and order, so the same value references), registered the
    plain pythonfmu way (an attribute each), and a do_step that computes nothing. Generated from the
    declaration, so it follows the FMU's variables without being typed again."""
    lines = [
        '"""Trivial pythonfmu FMU for aarwake\'s benchmarks: the AARWake interface, no model."""',
        "from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real, String",
        "",
        "",
        "class AARWakeBenchTrivialInterface(Fmi2Slave):",
        "    def __init__(self, **kwargs):",
        "        super().__init__(**kwargs)",
    ]
    for var in declared:
        start = {"Real": 0.0, "Boolean": False, "String": ""}[var.type]
        if var.type == "Real" and isinstance(var.start, float):
            start = var.start
        variability = "None" if var.variability == "continuous" else f"Fmi2Variability.{var.variability}"
        lines.append(f"        self.{var.name} = {start!r}")
        lines.append(
            f"        self.register_variable({var.type}({var.name!r}, causality=Fmi2Causality.{var.causality}, "
            f"variability={variability}))"
        )
    lines += ["", "    def do_step(self, current_time, step_size):", "        return True", ""]
    return "\n".join(lines)


def _build_slave(folder: Path, module: str, text: str, fmu_name: str) -> Path:
    from pythonfmu import FmuBuilder

    source = folder / f"{module}.py"
    source.write_text(text)
    saved = list(sys.path)
    try:
        return Path(FmuBuilder.build_FMU(source, dest=folder / fmu_name))
    finally:
        sys.path[:] = saved


def build_trivial(folder: Path) -> Path:
    """The trivial FMU: one Real input, one Real output, y = u."""
    return _build_slave(folder, "aarwake_bench_trivial_slave", TRIVIAL_SLAVE, "AARWakeBenchTrivial.fmu")


def build_trivial_interface(folder: Path) -> Path:
    """The trivial FMU with AARWake's interface (:func:`trivial_interface_slave`)."""
    return _build_slave(
        folder, "aarwake_bench_trivial_interface_slave", trivial_interface_slave(), "AARWakeBenchTrivialInterface.fmu"
    )


def bench_table(table_path, work: Path) -> Path:
    """``table_path``, or by default the shipped table, or a horseshoe stand-in written into ``work``
    when the shipped one is absent (a checkout without its LFS data)."""
    if table_path is not None:
        return Path(table_path)
    if default_table_path().is_file():
        return default_table_path()
    horseshoe_table(work / "horseshoe.npz")
    return work / "horseshoe.npz"


def full_cycle(slave, vrs, times, y_m, phi_rad, span_m, step_s):
    """AARWake's co-simulation cycle on ``slave`` (an fmpy FMU2Slave): cycle(k, t) sets the 6 inputs
    (one fmi2SetReal: the traverse's y_m[k] one span behind, bank phi_rad[k]), steps from t by step_s,
    gets every Real and Boolean output (one call each) and appends its seconds to ``times``.
    ``vrs``: (input, Real output, Boolean output) value references."""
    vr_in, vr_real_out, vr_bool_out = vrs
    clock = time.perf_counter

    def cycle(k, t):
        a = clock()
        slave.setReal(vr_in, [-span_m, y_m[k], 3.0, phi_rad[k], 0.03, -0.01])
        slave.doStep(t, step_s)
        slave.getReal(vr_real_out)
        slave.getBoolean(vr_bool_out)
        times.append(clock() - a)

    return cycle


class Instance:
    """An fmpy FMU2Slave of one FMU, instantiated and initialized; value references by name."""

    def __init__(self, fmu_path: Path, name: str):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.md = read_model_description(str(fmu_path))
        self.unzipped = extract(str(fmu_path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        variables = self.md.modelVariables
        # every input, every Real output (model-description order) and in_table, for a full cycle
        self.inputs = [v.valueReference for v in variables if v.causality == "input"]
        self.reals = [v.valueReference for v in variables if v.causality == "output" and v.type == "Real"]
        self.boolean = [self.vr["in_table"]] if "in_table" in self.vr else []
        self._FMU2Slave = FMU2Slave
        self.name = name

    def start(self):
        """Instantiate and initialize a new slave; returns the seconds that took."""
        t0 = time.perf_counter()
        slave = self._FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.unzipped,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=self.name,
        )
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        elapsed = time.perf_counter() - t0
        return slave, elapsed


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--table",
        type=Path,
        default=None,
        help="wake table to build the FMU from (default: the shipped table, or a horseshoe stand-in when it is absent)",
    )
    parser.add_argument("--cycles", type=int, default=20000, help="cycles per FMU (default 20000)")
    parser.add_argument("--instances", type=int, default=10, help="instantiations timed (default 10)")
    add_record_options(parser)
    args = parser.parse_args(argv)
    load = start("bench_fmu.py")

    with tempfile.TemporaryDirectory(prefix="aarwake_bench_") as work:
        work = Path(work)
        table_path = bench_table(args.table, work)
        size_mb = table_path.stat().st_size / 1e6
        aar_fmu = build_fmu(table_path, work / "AARWake.fmu")
        trivial_fmu = build_trivial(work)
        interface_fmu = build_trivial_interface(work)

        aar = Instance(aar_fmu, "aarwake")
        trivial = Instance(trivial_fmu, "trivial")
        interface = Instance(interface_fmu, "trivial_interface")
        init_times = []
        for _ in range(args.instances):
            slave, elapsed = aar.start()
            init_times.append(elapsed)
            slave.terminate()
            slave.freeInstance()
        aar_slave, _ = aar.start()
        wake_slave, _ = aar.start()
        trivial_slave, trivial_init = trivial.start()
        interface_slave, _ = interface.start()

        vr_in = [aar.vr[n] for n in INPUT_NAMES]
        vr_real_out = [aar.vr[n] for n in names(VARIABLES, "output", "Real")]
        vr_bool_out = [aar.vr[n] for n in names(VARIABLES, "output", "Boolean")]
        vr_wake_out = [aar.vr[n] for n in POINT_OUTPUTS]
        vr_u, vr_y = [trivial.vr["u"]], [trivial.vr["y"]]
        span = 44.55
        n = args.cycles
        y_m = np.linspace(-0.6 * span, 0.6 * span, n).tolist()
        phi_rad = (0.2 * np.sin(np.linspace(0.0, 20.0, n))).tolist()
        h = 0.01
        t_aar, t_trivial, t_interface, t_wake = [], [], [], []
        clock = time.perf_counter

        cycle_aar = full_cycle(aar_slave, (vr_in, vr_real_out, vr_bool_out), t_aar, y_m, phi_rad, span, h)
        cycle_wake = full_cycle(wake_slave, (vr_in, vr_wake_out, vr_bool_out), t_wake, y_m, phi_rad, span, h)
        cycle_interface = full_cycle(
            interface_slave, (vr_in, vr_real_out, vr_bool_out), t_interface, y_m, phi_rad, span, h
        )

        def cycle_trivial(k, t):
            a = clock()
            trivial_slave.setReal(vr_u, [y_m[k]])
            trivial_slave.doStep(t, h)
            trivial_slave.getReal(vr_y)
            t_trivial.append(clock() - a)

        cycles = (cycle_aar, cycle_trivial, cycle_interface, cycle_wake)
        for k in range(n):
            t = k * h
            for j in range(len(cycles)):  # the order rotates every cycle: all three see the same load
                cycles[(k + j) % len(cycles)](k, t)

        # where the time goes: AARWake's and the trivial FMU's calls timed one by one (a shorter pass,
        # interleaved the same way; the clock between calls costs each a little, so these do not sum to the cycle)
        calls = {
            key: [] for key in ("set", "step", "get_wake", "get_distances", "get_boolean", "t_set", "t_step", "t_get")
        }
        for k in range(min(n, 5000)):
            t = k * h
            a = clock()
            wake_slave.setReal(vr_in, [-span, y_m[k], 3.0, phi_rad[k], 0.03, -0.01])
            b = clock()
            wake_slave.doStep(t, h)
            c = clock()
            wake_slave.getReal(vr_wake_out)
            d = clock()
            wake_slave.getReal(vr_real_out[len(vr_wake_out) :])  # the distances alone: computed at this read
            e = clock()
            wake_slave.getBoolean(vr_bool_out)
            f = clock()
            trivial_slave.setReal(vr_u, [y_m[k]])
            g = clock()
            trivial_slave.doStep(t, h)
            i = clock()
            trivial_slave.getReal(vr_y)
            j = clock()
            for key, dt in zip(calls, (b - a, c - b, d - c, e - d, f - e, g - f, i - g, j - i)):
                calls[key].append(dt)
        per_call = {key: round(statistics.median(v) * 1e6, 1) for key, v in calls.items()}

        # the model's own step outside FMI: the package's one-point path on the same trajectory
        from aarwake.runtime.single_point import single_point_floats
        from aarwake.runtime.table import load_table

        table = load_table(table_path)
        t_model = []
        for k in range(n):
            a = clock()
            single_point_floats(table, -span, y_m[k], 3.0, phi_rad[k], 0.03, -0.01, table.V_ref_mps)
            t_model.append(clock() - a)

        med_aar = statistics.median(t_aar)
        med_trivial = statistics.median(t_trivial)
        print(f"table: {table_path.name} ({size_mb:.1f} MB)")
        print(f"cycles: {n} per FMU, interleaved")
        med_wake = statistics.median(t_wake)
        med_interface = statistics.median(t_interface)
        figures = [
            ("trivial FMU cycle (one in, one out), median", round(med_trivial * 1e6, 1), "us"),
            ("AARWake cycle, median", round(med_aar * 1e6, 1), "us"),
            ("ratio AARWake / trivial", round(med_aar / med_trivial, 2), ""),
            ("AARWake cycle reading the wake outputs alone, median", round(med_wake * 1e6, 1), "us"),
            ("ratio AARWake wake outputs alone / trivial", round(med_wake / med_trivial, 2), ""),
            ("trivial FMU with AARWake's interface, AARWake's cycle, median", round(med_interface * 1e6, 1), "us"),
            ("ratio AARWake / trivial with AARWake's interface", round(med_aar / med_interface, 2), ""),
            (
                "the model's step alone (single_point_floats, no FMI), median",
                round(statistics.median(t_model) * 1e6, 1),
                "us",
            ),
            ("AARWake fmi2SetReal (6 inputs), median of a call", per_call["set"], "us"),
            ("AARWake fmi2DoStep, median of a call", per_call["step"], "us"),
            ("AARWake fmi2GetReal of the 11 wake outputs, median of a call", per_call["get_wake"], "us"),
            (
                "AARWake fmi2GetReal of the 4 distance outputs (computed there), median of a call",
                per_call["get_distances"],
                "us",
            ),
            ("AARWake fmi2GetBoolean (2 flags), median of a call", per_call["get_boolean"], "us"),
            ("trivial FMU fmi2SetReal, median of a call", per_call["t_set"], "us"),
            ("trivial FMU fmi2DoStep, median of a call", per_call["t_step"], "us"),
            ("trivial FMU fmi2GetReal, median of a call", per_call["t_get"], "us"),
            ("AARWake instantiation + initialization, first in process", round(init_times[0], 3), "s"),
            (
                f"AARWake instantiation + initialization, median of the next {len(init_times) - 1}",
                round(statistics.median(init_times[1:]), 3),
                "s",
            ),
        ]
        print(
            f"(trivial FMU instantiation + initialization {trivial_init:.3f} s; targets: ratio <= 3.0 every output read, <= 2.5 the wake outputs alone, initialization <= 0.5 s)"
        )
        publish("bench_fmu.py", figures, load, args)
        for slave in (aar_slave, wake_slave, trivial_slave, interface_slave):
            slave.terminate()
            slave.freeInstance()


if __name__ == "__main__":
    main()
