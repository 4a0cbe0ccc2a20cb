"""Fly a receiver across the tanker's wake with the receiver-loads FMU (AARWakeLoads), step by step in fmpy.

Builds the loads FMU for a receiver geometry file (default the Tornado) in a temporary folder
(or uses ``--fmu``), steps it along a lateral traverse one tanker span behind and 3 m below the
apex, and prints the wake's rolling-moment increment and its parts (wing, tailplane, fin).
These increments are added to the simulator's own aerodynamics (body axes, about the CG);
the single-point wake velocity and rates are not applied on top. Checks every step against
the package's own numpy model (``aarwake.runtime.loads``) and fails if they differ.

    python examples/fmpy_loads.py [--receiver FILE] [--table PATH] [--fmu PATH] [--rows N]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from aarwake.fmus.loads import build_loads_fmu
from aarwake.receiver.loads_model import receiver_lattice
from aarwake.receiver.model import Receiver, flight_condition
from aarwake.runtime.loads import LOADS_OUTPUTS, VelocityLookup, wake_increments
from aarwake.runtime.table import load_table
from aarwake.shipped import default_receiver_path, default_table_path


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--receiver", type=Path, default=default_receiver_path(), help="receiver geometry .toml")
    parser.add_argument("--table", type=Path, default=default_table_path(), help="wake table (.npz)")
    parser.add_argument("--fmu", type=Path, default=None, help="an AARWakeLoads FMU built for these files")
    parser.add_argument("--rows", type=int, default=9, help="positions of the traverse printed (default 9)")
    args = parser.parse_args(argv)

    with tempfile.TemporaryDirectory(prefix="aarwake_example_") as work:
        fmu_path = str(args.fmu or build_loads_fmu(args.receiver, args.table, Path(work) / "AARWakeLoads.fmu"))
        md = read_model_description(fmu_path)
        vr = {v.name: v.valueReference for v in md.modelVariables}
        slave = FMU2Slave(
            guid=md.guid,
            unzipDirectory=extract(fmu_path, unzipdir=Path(work) / "unzipped"),
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="loads",
        )
        inputs = [vr[n] for n in ("x", "y", "z", "phi", "theta", "psi", "p", "q", "r")]
        outputs = [vr[n] for n in LOADS_OUTPUTS]
        span_m = 44.55
        y_m = np.linspace(-0.5 * span_m, 0.5 * span_m, args.rows)
        state = lambda y: [-span_m, float(y), 3.0, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0]  # noqa: E731
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.setReal(inputs, state(y_m[0]))
        slave.exitInitializationMode()

        # the package's own model, for the check
        table = load_table(args.table)
        condition = flight_condition(table)
        lattice = receiver_lattice(Receiver.from_file(args.receiver, condition.mach))
        lookup = VelocityLookup(table)

        print(f"{md.description}")
        print("lateral traverse one span behind, 3 m below the apex, pitch 0.05 rad:")
        print(f"{'y (m)':>8} {'dC_l':>10} {'wing':>10} {'tail':>10} {'fin':>10} {'dC_Z':>9} in_table")
        worst = 0.0
        for k, y in enumerate(y_m):
            if k:
                slave.setReal(inputs, state(y))
                slave.doStep(0.01 * (k - 1), 0.01)
            got = dict(zip(LOADS_OUTPUTS, slave.getReal(outputs)))
            inside = bool(slave.getBoolean([vr["in_table"]])[0])
            x, y_, z, phi, theta, psi, *rate = state(y)
            want, want_inside = wake_increments(
                lattice,
                lookup,
                np.array([x, y_, z]),
                phi,
                theta,
                psi,
                np.array(rate),
                condition.V_mps,
                condition.rho_kgpm3,
            )
            worst = max(worst, max(abs(got[n] - w) for n, w in zip(LOADS_OUTPUTS[6:], want[6:])))
            if inside != want_inside:
                raise SystemExit(f"in_table differs at y = {y:g} m")
            print(
                f"{y:8.2f} {got['dC_l']:10.5f} {got['dC_l_wing']:10.5f} {got['dC_l_tail']:10.5f} "
                f"{got['dC_l_fin']:10.5f} {got['dC_Z']:9.4f} {inside}"
            )
        slave.terminate()
        slave.freeInstance()
    if worst > 1e-12:
        raise SystemExit(f"the FMU's coefficients differ from aarwake.runtime.loads by {worst:.3g}")
    print(f"the FMU's coefficients equal aarwake.runtime.loads (largest difference {worst:.1e})")


if __name__ == "__main__":
    main()
