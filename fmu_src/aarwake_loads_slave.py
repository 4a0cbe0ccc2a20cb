"""The AARWakeLoads FMU's slave: the receiver's vortex lattice in the tabulated tanker wake.

The FMU's entry point (pythonfmu copies it into the FMU's resources; its module name is unique
to this FMU, so that it collides neither with the single-point FMU's slave nor with another
pythonfmu FMU's in one process). It holds no physics: every step calls
``aarwake/runtime/loads.py`` (the package's numpy-only model, copied verbatim with the rest of
the runtime into ``resources/aarwake_fmu_runtime/`` and loaded under a name private to the
resources folder, as the single-point FMU does). Resources: the wake table
``wake_table.npz`` and the receiver's precomputed lattice ``receiver_lattice.npz``
(:mod:`aarwake.receiver.loads_model`).

Behaviour (docs/fmu.md), the single-point FMU's contract:

- outputs are computed in exitInitializationMode and in every doStep from the current inputs;
- ``table`` (empty = embedded), ``V_tanker`` (start 0: the table's V_ref) and ``rho`` (start 0: the
  table's meta density) are read at exitInitializationMode, the values in use reported as the
  calculated parameters ``V_tanker_used`` and ``rho_used``; a missing or corrupt table or
  receiver resource fails with one fmi2Fatal message naming the file
  (:func:`aarwake.runtime.slave_support.fail_initialization`); a table of another Mach number
  than the lattice was built for fails too (the lattice's Prandtl-Glauert factor is built in);
- a non-finite input, step size or output makes doStep return Discard with a logged reason, the
  outputs keeping their last finite values, and the FMU cannot go on (``slave_support``'s Discard
  contract: fmi2Terminated true); no Python exception escapes from a step; warnings are logged
  as fmi2Warning but the call returns fmi2OK (pythonfmu 0.7.0's binary cannot return another);
- a lattice point outside the grid is clamped to the grid's box, ``in_table`` is false, and one
  warning is logged per excursion;
- the CG's distances to the wake's landmarks (``distance_tip_m`` ... ``height_above_sheet_m``), the
  single-point FMU's outputs computed by the same ``aarwake/runtime/landmarks.py``; 0, with a warning
  at initialization, for a table without a marched wake. They are computed at the first fmi2GetReal
  of one of them after the step (from that step's CG: the same numbers), so that a host that reads
  none of them does not pay for them.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import math
import sys
from pathlib import Path

from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real, String
from pythonfmu.enums import Fmi2Status

RUNTIME_DIR = "aarwake_fmu_runtime"
TABLE_FILE = "wake_table.npz"
RECEIVER_FILE = "receiver_lattice.npz"
#: the embedded table's landmarks, computed at the build (as the single-point FMU's)
LANDMARKS_FILE = "wake_landmarks.npz"
_MODEL = "AARWakeLoads"
_MODULES = ("table", "loads", "variables", "slave_support", "landmarks")


def load_runtime(resources):
    """The embedded runtime modules (:data:`_MODULES`), imported under a name private to ``resources``."""
    # here, not in slave_support: nothing of the runtime imports before this, and a shared slave module would collide
    root = Path(resources) / RUNTIME_DIR
    init = root / "__init__.py"
    if not init.is_file():
        raise RuntimeError(
            f"{_MODEL} FMU resources are incomplete: {init} is missing (rebuild the FMU with "
            "'python build_fmu.py --receiver FILE')"
        )
    name = "_aarwake_fmu_rt_" + hashlib.sha1(str(root.resolve()).encode()).hexdigest()[:16]
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, init, submodule_search_locations=[str(root)])
        package = importlib.util.module_from_spec(spec)
        sys.modules[name] = package
        try:
            spec.loader.exec_module(package)
        except BaseException:
            del sys.modules[name]
            raise
    # slave_support imports the standard library only, so it loads where numpy does not
    support = importlib.import_module(f"{name}.slave_support")
    try:
        return tuple(importlib.import_module(f"{name}.{module}") for module in _MODULES)
    except ImportError as exc:
        raise support.MissingModule(support.missing_module_message(exc)) from exc


# not slave_support's FmuInitializationError: it is raised when the runtime could not be loaded
class _InstantiationError(RuntimeError):
    """Instantiation failed (its repr is its text: the binary logs the repr as the fmi2Fatal message)."""

    def __repr__(self):
        return str(self)


class AARWakeLoads(Fmi2Slave):
    """The tanker wake's increments of the receiver's force and moment, from its lattice in the table."""

    author = "aarwake developers"
    license = "MIT"
    # no class-level description: pythonfmu would prefer it to the instance's, which names the receiver
    _DESCRIPTION = (
        "Tanker wake for air-to-air refuelling: the increments of the receiver's aerodynamic force "
        "and moment from its vortex lattice in a tabulated free wake (aarwake); add them to your "
        "own aerodynamics and apply no single-point wake velocity or rates on top"
    )
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.01)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        try:
            self._table_module, self._loads, variables, support, self._landmarks_module = load_runtime(self.resources)
        except ImportError as exc:
            # numpy (or another module) missing from the host's Python: the FMU is fine
            raise _InstantiationError(f"{_MODEL} '{self.instance_name}': instantiation failed: {exc}") from exc
        except Exception as exc:
            raise _InstantiationError(
                f"{_MODEL} '{self.instance_name}': instantiation failed: {exc}; the FMU "
                "itself is damaged: rebuild it with 'python build_fmu.py --receiver FILE'"
            ) from exc
        self._support = support
        support.guard_python_host_exit(self.resources)
        resources = Path(self.resources)
        self._embedded_table = str(resources / TABLE_FILE)
        receiver_path = resources / RECEIVER_FILE
        try:
            meta = self._table_module.read_table_meta(self._embedded_table)
            # the lattice is input-independent: a broken receiver resource fails instantiation
            self._lattice = self._loads.load_receiver(receiver_path) if receiver_path.is_file() else None
        except Exception as exc:
            raise support.FmuInitializationError(
                f"{_MODEL} '{self.instance_name}': instantiation failed: {exc}; the FMU itself is damaged: "
                "rebuild it with 'python build_fmu.py --receiver FILE'"
            ) from exc
        self.description = self._DESCRIPTION
        if self._lattice is not None:
            receiver = self._lattice.meta
            self.description += (
                f". Receiver: {receiver.get('name', '?')} ({receiver.get('aircraft_file', '?')}, "
                f"{self._lattice.n} panels)"
            )
        declared = variables.variables_of(variables.LOADS_MODEL)
        starts = variables.start_values(declared, meta)
        support.register_declared(
            self, (Real, Boolean, String, Fmi2Causality, Fmi2Variability), variables, declared, starts
        )
        # the CG whose distances are still to be computed is _lm_pending: at the first read of one of them
        # (_settle_distances)
        support.landmark_block(self, variables, declared, self._loads.LOADS_OUTPUTS, _MODEL, "the loads'")
        support.init_step_state(self)
        vr = self._vr
        self._variables = variables
        self._vr_V, self._vr_rho = vr["V_tanker"], vr["rho"]
        self._vr_V_used, self._vr_rho_used = vr["V_tanker_used"], vr["rho_used"]
        self._in_table_vrs = [vr["in_table"]]
        self._table = None
        self._landmarks = None
        self._lookup = None
        self._was_inside = True
        self._receiver_path = str(receiver_path)

    # ------------------------------------------------------------------ the cycle's fast paths
    def set_real(self, vrs, values):
        if vrs == self._input_vrs:
            self._real[: self._n_in] = values
        else:
            super().set_real(vrs, values)

    def get_real(self, vrs):
        if self._lm_pending is not None and not self._lm_vrs.isdisjoint(vrs):
            self._settle_distances()
        if vrs == self._output_vrs:
            return self._real[self._n_in : self._n_in + self._n_out] + self._real[self._lm_slice]
        values = self._support.real_values(self, vrs)
        return super().get_real(vrs) if values is None else values

    def get_boolean(self, vrs):
        if vrs == self._in_table_vrs:
            return [self.in_table]
        return super().get_boolean(vrs)

    # ------------------------------------------------------------------ FMI calls
    def exit_initialization_mode(self):
        self._support.exit_initialization(self, _MODEL)

    def _initialize(self):
        """Load the table in use, settle V_tanker and rho, compute the outputs; None, or what is wrong."""
        if self._lattice is None:
            return (
                f"the receiver resource {self._receiver_path} is missing; rebuild the FMU with "
                "'python build_fmu.py --receiver FILE'"
            )
        path, problem = self._support.load_table_in_use(self)
        if problem is not None:
            return problem
        meta = self._table.meta
        built = self._lattice.mach
        try:
            mach = float(meta["mach"])
        except (KeyError, TypeError, ValueError):
            return f"wake table {path}: meta has no number 'mach' (the lattice needs the table's Mach number)"
        if abs(mach - built) > 1e-9:
            return (
                f"wake table {path} is at Mach {mach:g}, the receiver lattice was built at Mach {built:g} "
                "(its Prandtl-Glauert factor is built in); rebuild the FMU with --table for this table"
            )
        # V_tanker and rho keep what the host set (start 0: the table's); V_tanker_used and rho_used are in use
        real, in_use = self._real, self._variables.value_in_use
        if real[self._vr_rho] == self._variables.FROM_TABLE and "rho_kgpm3" not in meta:
            return f"wake table {path}: meta has no 'rho_kgpm3'; set the parameter rho (kg/m3)"
        try:
            V = real[self._vr_V_used] = in_use("V_tanker", real[self._vr_V], self._table.V_ref_mps)
            real[self._vr_rho_used] = in_use("rho", real[self._vr_rho], meta.get("rho_kgpm3", 0.0))
        except ValueError as exc:
            return str(exc)
        if abs(V / self._table.V_ref_mps - 1.0) > 0.01:
            self.log(
                f"{_MODEL} '{self.instance_name}': V_tanker = {V:g} m/s is not the table's V_ref "
                f"{self._table.V_ref_mps:g} m/s; the lattice keeps the table's Mach number {mach:g}",
                Fmi2Status.warning,
            )
        self._lookup = self._loads.VelocityLookup(self._table)
        problem = self._support.load_landmarks(
            self,
            _MODEL,
            None if self.table else Path(self.resources) / LANDMARKS_FILE,
            "the distance outputs are 0",
            Fmi2Status.warning,
        )
        if problem is not None:
            return problem
        problem = self._evaluate(None)
        if problem is not None:
            return f"{problem} (the initial inputs and outputs must be finite)"
        return None

    def _settle_distances(self):
        """The landmark distances of the last evaluated CG (:meth:`_evaluate`), into the outputs; NaN, with
        the reason logged, should their computation fail (an exception here would be fmi2Fatal)."""
        (x, y, z), self._lm_pending = self._lm_pending, None
        lm = self._landmarks
        try:
            distances = (0.0, 0.0, 0.0, 0.0) if lm is None else self._landmarks_module.distances_point(lm, x, y, z)
        except Exception as exc:
            distances = (math.nan,) * 4
            self.log(
                f"{_MODEL} '{self.instance_name}': the landmark distances of CG ({x:g}, {y:g}, {z:g}) m failed "
                f"({type(exc).__name__}: {exc}); they are NaN",
                Fmi2Status.error,
            )
        self._real[self._lm_slice] = distances

    def log(self, msg, status=Fmi2Status.ok, category=None, debug=None):
        # every message through slave_support, which works around the binary's per-message leak
        self._support.log_message(self, super().log, msg, status)

    def do_step(self, current_time, step_size):
        # the single-point FMU's Discard contract (slave_support's docstring); no exception may escape
        return self._support.do_step(self, _MODEL, current_time, step_size, Fmi2Status.discard)

    def _evaluate(self, step_start_s):
        """Outputs from the current inputs; None, or why not if an input or output is not finite."""
        real = self._real
        n_in = self._n_in
        inputs = real[:n_in]
        problem = self._support.nonfinite_inputs(self._input_names, inputs)
        if problem is not None:
            return problem
        x, y, z, phi, theta, psi, p, q, r = inputs
        outputs, inside = self._loads.wake_increments(
            self._lattice,
            self._lookup,
            (x, y, z),
            phi,
            theta,
            psi,
            (p, q, r),
            real[self._vr_V_used],
            real[self._vr_rho_used],
        )
        if not math.isfinite(sum(outputs)):
            return f"non-finite outputs {outputs}"
        real[n_in : n_in + self._n_out] = outputs
        # the distances (a fifth of a step) are computed when one is first read: a host that reads none, as
        # aarwake fly, does not pay for them; the numbers are those of this step's CG either way
        self._lm_pending = (x, y, z)
        self.in_table = inside
        if not inside and self._was_inside:
            when = self._support.when_text(step_start_s)
            self.log(
                f"{_MODEL} '{self.instance_name}' {when}: part of the receiver at CG ({x:g}, {y:g}, {z:g}) m "
                f"lies outside the table's grid {self._support.grid_box_text(self._table)}; "
                "those points use the nearest point of the grid's box until it returns (warned once per "
                "excursion)",
                Fmi2Status.warning,
            )
        self._was_inside = inside
        return None
