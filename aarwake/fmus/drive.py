"""Running an FMU from Python through fmpy: the one driver the package, its examples and tests use.

- :class:`FmuSession` extracts an FMU once and runs it point by point: the inputs of sample k
  are set, one doStep is taken, the outputs are read, so every row pairs the outputs with the
  inputs that made them. It reads the variables from the FMU's own model description, so it
  drives any of the project's FMUs (and any other co-simulation FMU) alike.
- :func:`traverse` is one such run along a path of positions and attitudes (``aarwake demo``).
- :func:`input_signals` and :func:`simulate` hand an input signal to ``fmpy.simulate_fmu`` for
  those who want fmpy's own loop (it interpolates the inputs linearly between the given times).

fmpy is imported lazily: nothing else of the package needs it.
"""

from __future__ import annotations

import shutil

import numpy as np

from ..runtime import variables as declared

__all__ = ["FmuSession", "traverse", "input_signals", "simulate"]

#: the single-point FMU's inputs and outputs, in declaration order
INPUT_NAMES = declared.names(declared.SINGLE_POINT_VARIABLES, "input")
OUTPUT_NAMES = declared.names(declared.SINGLE_POINT_VARIABLES, "output")


class FmuSession:
    """An FMU extracted once and run point by point through fmpy's ``FMU2Slave``.

    ``start_values`` (name -> value) sets parameters (e.g. {"V_tanker": 170.0, "table": "t.npz"})
    before initialization. Use as a context manager, or call :meth:`close`, to remove the
    extracted folder (fmpy's ``extract`` leaves one per call).
    """

    def __init__(self, fmu_path, start_values=None, instance_name="aarwake"):
        from fmpy import extract, read_model_description

        self.fmu_path = str(fmu_path)
        self.start_values = dict(start_values or {})
        self.instance_name = instance_name
        self.model_description = read_model_description(self.fmu_path)
        variables = self.model_description.modelVariables
        self._vr = {v.name: v.valueReference for v in variables}
        self._type = {v.name: v.type for v in variables}
        self.input_names = tuple(v.name for v in variables if v.causality == "input")
        self.output_names = tuple(v.name for v in variables if v.causality == "output")
        unknown = sorted(set(self.start_values) - set(self._vr))
        if unknown:
            raise KeyError(f"{self.fmu_path} has no variable(s) {', '.join(unknown)}")
        self._unzipped = extract(self.fmu_path)
        self.runs = 0

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        """Remove the extracted FMU."""
        shutil.rmtree(self._unzipped, ignore_errors=True)

    def _set(self, fmu, name, value):
        vr, kind = [self._vr[name]], self._type[name]
        if kind == "String":
            fmu.setString(vr, [str(value)])
        elif kind == "Boolean":
            fmu.setBoolean(vr, [bool(value)])
        elif kind == "Integer":
            fmu.setInteger(vr, [int(value)])
        else:
            fmu.setReal(vr, [float(value)])

    def run(self, inputs: dict, step_s=1.0):
        """One instance, initialised at the first sample, one doStep per sample.

        ``inputs``: name -> value or (N,) array, broadcast together (inputs not given keep their
        start values). Returns a dict of (N,) arrays, one per output (Booleans as bool arrays).
        """
        from fmpy.fmi2 import FMU2Slave

        unknown = sorted(set(inputs) - set(self.input_names))
        if unknown:
            raise KeyError(
                f"{self.fmu_path} has no input(s) {', '.join(unknown)}; inputs: {', '.join(self.input_names)}"
            )
        names = [n for n in self.input_names if n in inputs]
        columns = np.broadcast_arrays(*(np.asarray(inputs[n], float) for n in names))
        n = columns[0].size if columns else 1
        columns = [c.reshape(-1) for c in columns]
        reals = [o for o in self.output_names if self._type[o] == "Real"]
        booleans = [o for o in self.output_names if self._type[o] == "Boolean"]
        out = {o: np.empty(n) for o in reals} | {o: np.empty(n, dtype=bool) for o in booleans}
        md = self.model_description
        fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=self._unzipped,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=self.instance_name,
        )
        try:
            fmu.instantiate()
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            for name, value in self.start_values.items():
                self._set(fmu, name, value)
            in_vr = [self._vr[name] for name in names]
            fmu.setReal(in_vr, [float(c[0]) for c in columns])
            fmu.exitInitializationMode()
            real_vr = [self._vr[o] for o in reals]
            bool_vr = [self._vr[o] for o in booleans]
            for k in range(n):
                fmu.setReal(in_vr, [float(c[k]) for c in columns])
                fmu.doStep(currentCommunicationPoint=k * step_s, communicationStepSize=step_s)
                for name, value in zip(reals, fmu.getReal(real_vr)):
                    out[name][k] = value
                for name, value in zip(booleans, fmu.getBoolean(bool_vr) if bool_vr else ()):
                    out[name][k] = value
            fmu.terminate()
        finally:
            fmu.freeInstance()
        self.runs += 1
        return out


def traverse(fmu_path, x_m, y_m, z_m, phi_rad=0.0, theta_rad=0.0, psi_rad=0.0, step_s=0.1, start_values=None):
    """Fly the single-point FMU through positions (m, tanker axes) and attitudes (rad), one step each.

    Returns (times_s, a dict of the FMU's outputs, name -> array); sample k's outputs are read at
    the end of the step from (k) to (k + 1) steps, at times_s[k].
    """
    with FmuSession(fmu_path, start_values, instance_name="aarwake_demo") as session:
        out = session.run(dict(zip(INPUT_NAMES, (x_m, y_m, z_m, phi_rad, theta_rad, psi_rad))), step_s)
    n = next(iter(out.values())).size
    return np.arange(1, n + 1) * step_s, out


def input_signals(time_s, x_m, y_m, z_m, phi_rad=0.0, theta_rad=0.0, psi_rad=0.0) -> np.ndarray:
    """The structured array (fields 'time' and the six inputs) that ``fmpy.simulate_fmu`` takes.

    Every argument broadcasts against ``time_s`` (s, increasing). fmpy interpolates the inputs
    linearly between the given times; to hold each value over a step, give each time twice.
    """
    time_s = np.asarray(time_s, dtype=float)
    columns = np.broadcast_arrays(time_s, x_m, y_m, z_m, phi_rad, theta_rad, psi_rad)
    signal = np.zeros(time_s.shape, dtype=[(name, np.float64) for name in ("time",) + INPUT_NAMES])
    for name, column in zip(("time",) + INPUT_NAMES, columns):
        signal[name] = column
    return signal


def simulate(fmu_path, signals: np.ndarray, step_size_s: float, *, start_values=None, **fmpy_options):
    """Run the FMU through ``fmpy.simulate_fmu`` over the span of ``signals`` (see :func:`input_signals`).

    Returns fmpy's structured result with 'time' and every output. ``start_values`` sets
    parameters (e.g. {"V_tanker": 170.0, "table": "other.npz"}); other keywords go to fmpy.
    """
    import fmpy

    return fmpy.simulate_fmu(
        str(fmu_path),
        start_time=float(signals["time"][0]),
        stop_time=float(signals["time"][-1]),
        step_size=step_size_s,
        output_interval=step_size_s,
        input=signals,
        output=list(OUTPUT_NAMES),
        start_values=dict(start_values or {}),
        **fmpy_options,
    )
