"""Benchmark: how long the native FMU's initialization takes with a .npz table, against its .awt.

Run by hand (not part of the test suite): ``python benchmarks/bench_native_npz.py [--repeats N]``.
Needs a C compiler (``$CC`` or ``cc``).

What is measured, in one run: fmi2ExitInitializationMode (where the table is read and checked)
of the native FMU given, through its ``table`` parameter, the shipped table with its landmark
record stored (as ``aarwake regenerate`` writes tables: a .npz, read by fmu_src/native/aarwake_npz.c),
the same table's .awt (``aarwake export-table``), and no table (the embedded .awt); and, for
scale, the pythonfmu FMU given the same .npz (numpy's np.load). The kinds are interleaved, the
order rotating every repeat, so that all see the same load; medians over the repeats. The
machine, the date and the load average are printed with the figures (docs/fmu.md quotes them).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_native_fmu import machine  # noqa: E402  (the machine line every benchmark prints)

from aarwake.files import save_table  # noqa: E402
from aarwake.fmus.build import build_fmu  # noqa: E402
from aarwake.fmus.native import build_native_fmu, export_table  # noqa: E402
from aarwake.runtime.landmarks import landmark_arrays  # noqa: E402
from aarwake.runtime.table import load_table  # noqa: E402
from aarwake.shipped import default_table_path  # noqa: E402
from aarwake.tanker.landmarks import table_landmarks  # noqa: E402


def initialization_seconds(fmu_path: Path, table: str) -> float:
    """Seconds of one fmi2ExitInitializationMode of a fresh instance given ``table`` ("" = embedded)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    key = (fmu_path, table)
    if key not in _unzipped:
        _unzipped[key] = (read_model_description(str(fmu_path)), extract(str(fmu_path)))
    md, folder = _unzipped[key]
    slave = FMU2Slave(
        guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench"
    )
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    if table:
        vr = next(v.valueReference for v in md.modelVariables if v.name == "table")
        slave.setString([vr], [table])
    t0 = time.perf_counter()
    slave.exitInitializationMode()
    elapsed = time.perf_counter() - t0
    slave.terminate()
    slave.freeInstance()
    return elapsed


_unzipped: dict = {}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=41, help="initializations per kind (default 41)")
    parser.add_argument("--python-repeats", type=int, default=11, help="of the pythonfmu FMU (default 11)")
    args = parser.parse_args(argv)
    print(machine())
    with tempfile.TemporaryDirectory(prefix="aarwake_bench_npz_") as work:
        work = Path(work)
        table = load_table(default_table_path())
        table.extra.update(landmark_arrays(table_landmarks(table)))
        npz = save_table(table, work / "vc10_m0544_cl0335.npz")
        awt = export_table(npz, work / "vc10_m0544_cl0335.awt")
        native_fmu = build_native_fmu(default_table_path(), work / "AARWakeNative.fmu")
        python_fmu = build_fmu(default_table_path(), work / "AARWake.fmu")
        kinds = {
            "native, .npz": (native_fmu, str(npz)),
            "native, .awt": (native_fmu, str(awt)),
            "native, embedded .awt": (native_fmu, ""),
        }
        times = {name: [] for name in kinds}
        times["pythonfmu, .npz"] = []
        for r in range(args.repeats):
            names = list(kinds)
            for name in names[r % len(names) :] + names[: r % len(names)]:
                times[name].append(initialization_seconds(*kinds[name]))
            if r < args.python_repeats:
                times["pythonfmu, .npz"].append(initialization_seconds(python_fmu, str(npz)))
        nx, ny, nz = table.shape
        print(f"shipped table {nx} x {ny} x {nz} float32, landmark record stored; fmi2ExitInitializationMode, medians:")
        medians = {name: statistics.median(t) for name, t in times.items()}
        for name, m in medians.items():
            print(f"  {name:24s} {1e3 * m:8.1f} ms  ({len(times[name])} runs)")
        print(f"  ratio native .npz / native .awt: {medians['native, .npz'] / medians['native, .awt']:.1f}")


if __name__ == "__main__":
    main()
