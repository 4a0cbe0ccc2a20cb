"""Benchmark: the AARWakeLoads FMU's co-simulation cycle beside the single-point AARWake FMU's, through fmpy.

Run by hand (not part of the test suite): ``python benchmarks/bench_loads_fmu.py [--cycles N]``.

What is measured, in one process, side by side:

- the builds: the single-point FMU, the loads FMU of the Tornado and of the C-130 (the large
  receiver), each timed once;
- one cycle = set inputs (one fmi2SetReal), fmi2DoStep, get the Real outputs (one fmi2GetReal)
  and in_table (fmi2GetBoolean), through fmpy's ``FMU2Slave``. The three FMUs' cycles are
  interleaved (the order rotating every cycle) so that all see the same machine load, on the
  same trajectory: a lateral traverse one tanker span behind at 1.5 m/s, the bank varying, so
  that points leave their cells every step and the lookup searches again (it keeps the cells of
  the last step, docs/developer.md). Figures are medians over all cycles;
- the loads model's step alone (``aarwake.runtime.loads.wake_increments``, no FMI) split into
  its parts: the lattice's points in tanker axes, the velocity lookup, the loads (each part and
  the whole step on a lookup of its own, so that each sees the trajectory's every other step);
- instantiation + initialization (fmi2Instantiate to ExitInitializationMode): the first instance
  of each FMU in the process and the median of the next ones.

Targets: loads cycle <= 10 x the single-point cycle; <= 1 ms for the large receiver;
instantiation + initialization <= 1 s; build <= 30 s. The figures go to the record
(benchmarks/figures.json, rendered as docs/figures.md) unless ``--no-record``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_fmu import Instance  # noqa: E402  (the fmpy instance helper of the FMU benchmarks)
from figures import add_record_options, publish, start  # noqa: E402

from aarwake.fmus.build import build_fmu  # noqa: E402
from aarwake.fmus.loads import build_loads_fmu  # noqa: E402
from aarwake.shipped import aircraft_path, default_receiver_path, default_table_path  # noqa: E402


def timed(seconds_s, fn):
    clock = time.perf_counter
    a = clock()
    fn()
    seconds_s.append(clock() - a)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=5000, help="cycles per FMU (default 5000)")
    parser.add_argument("--instances", type=int, default=5, help="instantiations timed per FMU (default 5)")
    add_record_options(parser)
    args = parser.parse_args(argv)
    start_load = start("bench_loads_fmu.py")
    table_path = default_table_path()
    with tempfile.TemporaryDirectory(prefix="aarwake_bench_loads_") as work:
        work = Path(work)
        builds = {}
        t0 = time.perf_counter()
        fmus = {"single point": build_fmu(table_path, work / "sp" / "AARWake.fmu")}
        builds["single point"] = time.perf_counter() - t0
        for name, receiver in (
            ("loads, Tornado", default_receiver_path()),
            ("loads, C-130", aircraft_path("c130.toml")),
        ):
            t0 = time.perf_counter()
            fmus[name] = build_loads_fmu(receiver, table_path, work / name.split()[-1] / "AARWakeLoads.fmu")
            builds[name] = time.perf_counter() - t0

        instances = {name: Instance(path, name.replace(" ", "_").replace(",", "")) for name, path in fmus.items()}
        init = {name: [] for name in fmus}
        for _ in range(args.instances):
            for name, inst in instances.items():
                slave, seconds = inst.start()
                init[name].append(seconds)
                slave.terminate()
                slave.freeInstance()
        slaves = {name: inst.start()[0] for name, inst in instances.items()}

        span, n, h = 44.55, args.cycles, 0.01
        y_m = np.linspace(-0.5 * span, 0.5 * span, n).tolist()
        phi_rad = (0.2 * np.sin(np.linspace(0.0, 20.0, n))).tolist()
        cycle = {name: [] for name in fmus}
        names = list(fmus)
        for k in range(n):
            state = [-span, y_m[k], 3.0, phi_rad[k], 0.05, -0.01]
            for j in range(len(names)):
                name = names[(j + k) % len(names)]
                slave, inst = slaves[name], instances[name]
                values = state if name == "single point" else state + [0.0, 0.01, 0.0]

                def one_cycle():
                    slave.setReal(inst.inputs, values)
                    slave.doStep(k * h, h)
                    slave.getReal(inst.reals)
                    slave.getBoolean(inst.boolean)

                timed(cycle[name], one_cycle)
        for slave in slaves.values():
            slave.terminate()
            slave.freeInstance()

        # the step's parts, outside FMI, on the same trajectory (Tornado and C-130)
        from aarwake.receiver.loads_model import receiver_lattice
        from aarwake.receiver.model import Receiver, flight_condition
        from aarwake.runtime import loads
        from aarwake.runtime.frames import dcm_receiver_from_tanker
        from aarwake.runtime.table import load_table

        table = load_table(table_path)
        condition = flight_condition(table)
        parts = {}
        for name, receiver in (("Tornado", default_receiver_path()), ("C-130", aircraft_path("c130.toml"))):
            lattice = receiver_lattice(Receiver.from_file(receiver, condition.mach))
            lookup, whole_lookup = loads.VelocityLookup(table), loads.VelocityLookup(table)
            split = {"points": [], "lookup": [], "loads": [], "whole step": []}
            rate = np.array([0.0, 0.01, 0.0])
            for k in range(0, n, 2):
                L = dcm_receiver_from_tanker(phi_rad[k], 0.05, -0.01)
                position = np.array([-span, y_m[k], 3.0])
                out = {}
                timed(split["points"], lambda: out.update(p=loads.sample_points_T(lattice, position, L)))
                timed(split["lookup"], lambda: out.update(v=lookup.velocity(out["p"])[0]))
                timed(
                    split["loads"],
                    lambda: loads._increments(
                        lattice, out["v"] * condition.V_mps, L, rate, condition.V_mps, condition.rho_kgpm3
                    ),
                )
                timed(
                    split["whole step"],
                    lambda: loads.wake_increments(
                        lattice,
                        whole_lookup,
                        position,
                        phi_rad[k],
                        0.05,
                        -0.01,
                        rate,
                        condition.V_mps,
                        condition.rho_kgpm3,
                    ),
                )
            parts[name] = (lattice.n, lattice.points_B_m.shape[0], {k: statistics.median(v) for k, v in split.items()})

    med = {name: statistics.median(v) for name, v in cycle.items()}
    base = med["single point"]
    print(f"cycles: {n} per FMU, interleaved; table {table_path.name}")
    print("| quantity | single point | loads, Tornado | loads, C-130 | target |")
    print("| --- | --- | --- | --- | --- |")
    print("| cycle, median (us) | " + " | ".join(f"{med[k] * 1e6:.0f}" for k in names) + " | |")
    print("| cycle / single-point cycle | " + " | ".join(f"{med[k] / base:.1f}" for k in names) + " | <= 10 |")
    print(
        "| instantiation + initialization, first (s) | " + " | ".join(f"{init[k][0]:.3f}" for k in names) + " | <= 1 |"
    )
    print(
        "| instantiation + initialization, median of the next (s) | "
        + " | ".join(f"{statistics.median(init[k][1:]):.3f}" for k in names)
        + " | <= 1 |"
    )
    print("| build (s) | " + " | ".join(f"{builds[k]:.2f}" for k in names) + " | <= 30 |")
    print()
    print("| step outside FMI, median (us) | panels | points | points in T | lookup | loads | whole step |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for name, (n_panels, n_points, split) in parts.items():
        print(f"| {name} | {n_panels} | {n_points} | " + " | ".join(f"{split[k] * 1e6:.0f}" for k in split) + " |")
    publish("bench_loads_fmu.py", recorded_figures(names, med, init, builds, parts), start_load, args)


def recorded_figures(names, med, init, builds, parts):
    """The figures this benchmark records, under the names docs/figures.md shows."""

    def label(name, what):  # "single point" -> "single-point FMU WHAT"; "loads, Tornado" -> "loads FMU WHAT, Tornado"
        return f"single-point FMU {what}" if name == "single point" else f"loads FMU {what}, {name.split()[-1]}"

    base = med["single point"]
    rows = [("single-point FMU cycle beside the loads FMUs, median", round(base * 1e6), "us")]
    for name in names[1:]:
        receiver = name.split()[-1]
        rows.append((f"loads FMU cycle, {receiver}, median", round(med[name] * 1e6), "us"))
        rows.append((f"loads cycle / single-point cycle, {receiver}", round(med[name] / base, 1), ""))
    rows += [(label(k, "instantiation + initialization, first"), round(init[k][0], 3), "s") for k in names]
    rows += [
        (label(k, "instantiation + initialization, median of the next"), round(statistics.median(init[k][1:]), 3), "s")
        for k in names
    ]
    rows += [(label(k, "build"), round(builds[k], 2), "s") for k in names]
    for receiver, (_, n_points, split) in parts.items():
        rows.append(
            (
                f"loads step outside FMI, {receiver} ({n_points} points): lookup, median",
                round(split["lookup"] * 1e6),
                "us",
            )
        )
        rows.append((f"loads step outside FMI, {receiver}: loads, median", round(split["loads"] * 1e6), "us"))
        rows.append((f"loads step outside FMI, {receiver}: whole step, median", round(split["whole step"] * 1e6), "us"))
    return rows


if __name__ == "__main__":
    main()
