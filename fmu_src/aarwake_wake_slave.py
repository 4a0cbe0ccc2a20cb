"""The AARWake FMU's slave: a pythonfmu FMI 2.0 co-simulation model of the tanker wake.

This file is the FMU's entry point (pythonfmu copies it into the FMU's resources and the FMU's
binary imports it by its module name, which is unique to this project so that it cannot collide
with another pythonfmu FMU's slave in one process). It holds no physics and declares no
variables: every step calls the package's own numpy-only runtime (``aarwake/runtime/``: the
table, the frames, the single-point model), and the variables it registers are those declared in
``aarwake/runtime/variables.py``; the build (:func:`aarwake.fmus.build.build_fmu`) copies that folder
verbatim into ``resources/aarwake_fmu_runtime/``. They are loaded from there under a private package name
derived from the resources path, so an ``aarwake`` installed in the host, or a second AARWake FMU
built from another table, never shadows them. The embedded table is ``resources/wake_table.npz``.

Behaviour (docs/fmu.md has the full account):

- outputs are computed in exitInitializationMode and in every doStep from the current inputs;
- the ``table`` parameter (a path; empty = the embedded table) and ``V_tanker`` (start 0: the V_ref of
  the table in use; the value in use is the calculated parameter ``V_tanker_used``, so that a host that
  writes the start values back changes nothing) are read at exitInitializationMode; a missing or corrupt table fails there
  (a missing or corrupt embedded table fails instantiation) with fmi2Fatal and one logged
  fmi2Fatal message naming the file and the problem (the text of the exception raised, see
  :func:`aarwake.runtime.slave_support.fail_initialization` for why nothing is queued in the log before it);
- a non-finite input or step size makes doStep return Discard with a logged reason, the outputs
  keeping their last (finite) values, and the FMU cannot go on (fmi2Terminated true, the last
  good time as fmi2LastSuccessfulTime: ``slave_support``'s Discard contract); no Python exception
  escapes from a step;
- a warning is logged with status fmi2Warning, but the call returns fmi2OK: pythonfmu 0.7.0's
  binary returns fmi2OK from every call that does not raise (do_step can only say OK or Discard);
- every message goes through ``slave_support.log_message``, which works around the binary's
  per-message leak;
- outside the table's grid the position is clamped to the grid's box, ``in_table`` is false,
  and one warning is logged per excursion (at its first step), not one per step;
- a Python without numpy fails instantiation with a message naming that Python and the fix
  (``slave_support.missing_module_message``), not with advice to rebuild an FMU that is fine;
- at initialization a V_tanker more than 10 % from the table's V_ref, and a table whose file
  name states another condition than its meta, are logged as warnings (:func:`speed_warning`).
- the distances to the wake's landmarks and ``single_point_trusted`` (``aarwake/runtime/landmarks.py``,
  with the sizes of ``trust_regions.json``); one warning per excursion into an untrusted region. A step
  computes only the distances the region rule needs; the others when a distance output is read.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import json
import math
import sys
from pathlib import Path

from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real, String
from pythonfmu.enums import Fmi2Status

#: folder in the FMU's resources that holds the embedded copies of the package's numpy modules
RUNTIME_DIR = "aarwake_fmu_runtime"
#: the embedded table in the FMU's resources
TABLE_FILE = "wake_table.npz"
#: the embedded table's landmarks, computed at the build (docs/table_format.md, "Landmarks")
LANDMARKS_FILE = "wake_landmarks.npz"


def load_runtime(resources):
    """The embedded numpy modules (table, single_point, variables, landmarks, trust_regions) of the FMU whose resources folder is given.

    They are imported as a package under a name private to this resources folder, so nothing
    installed in the host (an ``aarwake`` of another version) nor another FMU's copy is used.
    """
    # here, not in slave_support: nothing of the runtime imports before this, and a shared slave module would collide
    root = Path(resources) / RUNTIME_DIR
    init = root / "__init__.py"
    if not init.is_file():
        raise RuntimeError(
            f"AARWake FMU resources are incomplete: {init} is missing (rebuild the FMU with 'python build_fmu.py')"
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
        return tuple(
            importlib.import_module(f"{name}.{module}")
            for module in ("table", "single_point", "variables", "slave_support", "landmarks", "trust_regions")
        )
    except ImportError as exc:
        raise support.MissingModule(support.missing_module_message(exc)) from exc


#: how far (fraction) V_tanker may be from the table's V_ref before the Mach mismatch is warned about
SPEED_TOLERANCE = 0.10


def speed_warning(instance_name, V_mps, meta):
    """A warning when V_tanker is more than :data:`SPEED_TOLERANCE` from the table's V_ref, else None.

    Velocities scale with V_tanker / V_ref exactly only at the table's Mach and CL; far from
    V_ref the table's wake belongs to another flight condition (V_tanker = 320 typed in knots
    would put an M 0.544 table at about M 0.97).
    """
    V_ref = float(meta["V_ref_mps"])
    ratio = V_mps / V_ref
    if abs(ratio - 1.0) <= SPEED_TOLERANCE:
        return None
    # no per-cent sign: the FMI logger takes the message as a printf format
    text = (
        f"AARWake '{instance_name}' at initialization: V_tanker = {V_mps:g} m/s is {V_mps / V_ref:.3g} times "
        f"the table's V_ref = {V_ref:g} m/s (more than {100 * SPEED_TOLERANCE:g} percent away; is it in m/s, not "
        "knots?)"
    )
    try:
        mach, CL = float(meta["mach"]), float(meta["CL"])
    except (KeyError, TypeError, ValueError):
        return text + ": the table's Mach no longer matches the speed; regenerate a table for this speed"
    mach_now, CL_now = mach * ratio, CL / (ratio * ratio)
    text += (
        f": the table's Mach no longer matches. The table was made at M {mach:g}, CL {CL:g}; at this speed and "
        f"the table's altitude the tanker flies at M {mach_now:.3f} (CL {CL_now:.3f} at the same weight), "
        "while the outputs keep the table's Mach and CL, scaled by V_tanker / V_ref. "
    )
    if mach_now < 0.95:
        text += (
            f"For this speed regenerate a table (aarwake regenerate --set flight.mach={mach_now:.3f} "
            f"--set flight.CL={CL_now:.3f}) and give it as the 'table' parameter"
        )
    else:
        text += "No table can be made there (the model needs M < 0.95): check the value and its unit"
    return text


# not slave_support's FmuInitializationError: it is raised too when the runtime could not be loaded
class AARWakeInitializationError(RuntimeError):
    """Instantiation or initialization failed; the message names the file or value and the problem.

    Its repr is the message itself: pythonfmu 0.7.0's binary logs the repr of the exception that
    escapes a call as the fmi2Fatal message, and the default repr would quote the text (doubling
    every backslash of a Windows path).
    """

    def __repr__(self):
        return str(self)


class AARWake(Fmi2Slave):
    """Tanker wake at the receiver's CG: wake velocity (receiver and tanker axes) and Etkin's rates."""

    author = "aarwake developers"
    license = "MIT"
    description = (
        "Tanker wake for air-to-air refuelling: wake velocity and Etkin's equivalent rates "
        "at the receiver CG, from a tabulated vortex-lattice free wake (aarwake)"
    )
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.01)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        try:
            (self._table_module, self._single_point, variables, support, self._landmarks_module, trust_regions) = (
                load_runtime(self.resources)
            )
            self._rule = trust_regions.RULE
            package = self._table_module.__name__.rpartition(".")[0]
            self._naming = importlib.import_module(package + ".naming")
            # the region rule's answer kept while the CG cannot have left its region (trust_rule.KeptCause)
            self._kept_cause = importlib.import_module(package + ".trust_rule").KeptCause()
        except ImportError as exc:
            # numpy (or another module) missing from the host's Python: the FMU is fine
            raise AARWakeInitializationError(f"AARWake '{self.instance_name}': instantiation failed: {exc}") from exc
        except Exception as exc:
            raise AARWakeInitializationError(
                f"AARWake '{self.instance_name}': instantiation failed: {exc}; the FMU's runtime could not be "
                "loaded: rebuild it with 'python build_fmu.py'"
            ) from exc
        # shared with the loads FMU's slave: the exit guard, the registration, the failure paths
        self._support = support
        support.guard_python_host_exit(self.resources)
        try:
            self._embedded_table = str(Path(self.resources) / TABLE_FILE)
            # a broken embedded table fails instantiation: read its meta now (cheap, no grid arrays)
            meta = self._table_module.read_table_meta(self._embedded_table)
        except Exception as exc:
            # the binary logs this exception's repr as the fmi2Fatal message (see slave_support.fail_initialization)
            raise AARWakeInitializationError(
                f"AARWake '{self.instance_name}': instantiation failed: {exc}; the FMU itself is damaged: "
                "rebuild it with 'python build_fmu.py'"
            ) from exc
        declared = variables.variables_of(variables.SINGLE_POINT_MODEL)
        starts = variables.start_values(declared, meta)
        # every Real lives in one list at its value reference (inputs, then the single point's Real
        # outputs, later the landmark outputs in a block of their own): a slice each serves get/set of
        # all inputs or all outputs, which keeps a cycle a few microseconds
        support.register_declared(
            self, (Real, Boolean, String, Fmi2Causality, Fmi2Variability), variables, declared, starts
        )
        # the last evaluated CG (x, y, z, its Station) is _lm_pending: its distances go into the outputs at
        # their first read
        support.landmark_block(
            self,
            variables,
            declared,
            self._single_point.POINT_OUTPUTS,
            "AARWake",
            "the single point's",
            AARWakeInitializationError,
        )
        self._wake_vrs = self._output_vrs[: self._n_out]
        self._station = None
        support.init_step_state(self)
        vr = self._vr
        self._variables = variables
        self._vr_in_table, self._vr_V_tanker, self._vr_V_used = vr["in_table"], vr["V_tanker"], vr["V_tanker_used"]
        self._vr_trusted, self._vr_b_receiver = vr["single_point_trusted"], vr["b_receiver"]
        self._in_table_vrs, self._both_flag_vrs = [self._vr_in_table], [self._vr_in_table, self._vr_trusted]
        self._table = None
        self._landmarks = None
        self._was_inside = True
        self._was_trusted = True

    # ------------------------------------------------------------------ variables
    def set_real(self, vrs, values):
        if vrs == self._input_vrs:  # the host's every-step call: one slice
            self._real[: self._n_in] = values
        else:
            super().set_real(vrs, values)

    def get_boolean(self, vrs):
        if vrs == self._both_flag_vrs:  # the host's every-step call (the lists compared, none built)
            return [self.in_table, self.single_point_trusted]
        if vrs == self._in_table_vrs:
            return [self.in_table]
        return super().get_boolean(vrs)

    def get_real(self, vrs):
        if vrs == self._wake_vrs:  # a host that reads the single point's outputs alone: one slice
            return self._real[self._n_in : self._n_in + self._n_out]
        if vrs == self._output_vrs:  # every output: two slices
            if self._lm_pending is not None:
                self._settle_distances()
            return self._real[self._n_in : self._n_in + self._n_out] + self._real[self._lm_slice]
        if self._lm_pending is not None and not self._lm_vrs.isdisjoint(vrs):
            self._settle_distances()
        values = self._support.real_values(self, vrs)
        return super().get_real(vrs) if values is None else values

    # ------------------------------------------------------------------ FMI calls
    def exit_initialization_mode(self):
        self._support.exit_initialization(self, "AARWake", AARWakeInitializationError)

    def _initialize(self):
        """Load the table in use, settle V_tanker and compute the outputs; None, or what is wrong."""
        path, problem = self._support.load_table_in_use(self)
        if problem is not None:
            return problem
        # V_tanker keeps what the host set (its start 0: the table's V_ref); V_tanker_used is the value in use
        try:
            V = self._variables.value_in_use("V_tanker", self._real[self._vr_V_tanker], self._table.V_ref_mps)
        except ValueError as exc:
            return f"{exc} (a speed in m/s)"
        self._real[self._vr_V_used] = V
        for warning in (speed_warning(self.instance_name, V, self._table.meta), self._name_warning(path)):
            if warning is not None:
                self.log(warning, Fmi2Status.warning)
        b_R = self._real[self._vr_b_receiver]
        if not (isinstance(b_R, float) and math.isfinite(b_R) and b_R > 0.0):
            return f"b_receiver must be the receiver's wing span, a positive finite length in m, got {b_R!r}"
        # the build's record for the embedded table, else the table's own keys or its segments (numpy, seconds);
        # a table without a marched wake has none: single_point_trusted is then false and the distances 0
        problem = self._support.load_landmarks(
            self,
            "AARWake",
            None if self.table else Path(self.resources) / LANDMARKS_FILE,
            "single_point_trusted is false everywhere and the distance outputs are 0",
            Fmi2Status.warning,
        )
        if problem is not None:
            return problem
        problem = self._evaluate(None)
        if problem is not None:
            return f"{problem} (the initial inputs and outputs must be finite)"
        return None

    def _name_warning(self, path):
        """A warning if the table's file name states another condition than its meta (None if not).

        The embedded table is named wake_table.npz; its name is the one it had when the FMU was
        built (resources/aarwake_fmu_build.json).
        """
        try:
            name = Path(path).name
            if not self.table:
                record = Path(self.resources) / "aarwake_fmu_build.json"
                name = Path(json.loads(record.read_text(encoding="utf-8"))["table_source"]).name
            problem = self._naming.name_disagreement(name, self._table.meta)
        except Exception:  # noqa: BLE001 - an aid: a build record of another shape is no reason to fail
            return None
        if problem is None:
            return None
        return f"AARWake '{self.instance_name}' at initialization: the wake table {path}: {problem}"

    def log(self, msg, status=Fmi2Status.ok, category=None, debug=None):
        # every message through slave_support, which works around the binary's per-message leak
        self._support.log_message(self, super().log, msg, status)

    def do_step(self, current_time, step_size):
        # the one Discard contract (slave_support's docstring): a bad step is Discard with its reason logged
        return self._support.do_step(self, "AARWake", current_time, step_size, Fmi2Status.discard)

    def _evaluate(self, step_start_s):
        """Outputs from the current inputs; None, or the reason why not if an input or output is not finite.

        ``step_start_s`` is the start of the step (None at initialization), for the log only.
        """
        real = self._real
        n_in = self._n_in
        x, y, z, phi, theta, psi = real[:n_in]
        if not math.isfinite(x + y + z + phi + theta + psi):
            problem = self._support.nonfinite_inputs(self._input_names, real[:n_in])
            if problem is not None:  # (else the sum of finite inputs overflowed: they are usable)
                return problem
        outputs, inside = self._single_point.single_point_floats(
            self._table, x, y, z, phi, theta, psi, real[self._vr_V_used]
        )
        if not math.isfinite(sum(outputs)):
            return f"non-finite outputs {outputs} (is V_tanker_used = {real[self._vr_V_used]!r} m/s sane?)"
        real[n_in : n_in + self._n_out] = outputs
        self.in_table = inside
        lm = self._landmarks
        if lm is None:
            real[self._lm_slice] = (0.0, 0.0, 0.0, 0.0)
            self._lm_pending = None
            cause = "the table has no wake landmarks"
        else:
            # the station (the landmarks in the CG's plane) is kept while x stays, for the steps and reads after
            station = self._station
            if station is None or station.x_m != x or station.lm is not lm:
                self._station = station = self._landmarks_module.station_at(lm, x, station)
            # the distances the outputs need, at their first read (_settle_distances); the rule's answer
            # unformatted (its phrase is made only for the warning), computing distances only where it may change
            self._lm_pending = (x, y, z, station)
            cause = self._kept_cause.cause(self._rule, lm, station, y, z, real[self._vr_b_receiver], inside)
        self.single_point_trusted = cause is None
        if cause is not None and self._was_trusted:
            reason = cause if lm is None else self._landmarks_module.untrusted_text(self._rule, cause)
            when = self._support.when_text(step_start_s)
            self.log(
                f"AARWake '{self.instance_name}' {when}: receiver CG ({x:g}, {y:g}, {z:g}) m: "
                f"the single-point model is not trusted here ({reason}; docs/accuracy.md); "
                "single_point_trusted is false until it leaves (warned once per excursion)",
                Fmi2Status.warning,
            )
        self._was_trusted = cause is None
        if not inside and self._was_inside:
            when = self._support.when_text(step_start_s)
            self.log(
                f"AARWake '{self.instance_name}' {when}: receiver CG ({x:g}, {y:g}, {z:g}) m "
                f"is outside the table's grid {self._support.grid_box_text(self._table)}; "
                "outputs use the nearest point of the grid's box until it returns (warned once "
                "per excursion)",
                Fmi2Status.warning,
            )
        self._was_inside = inside
        return None

    def _settle_distances(self):
        """The last evaluated CG's landmark distances (:meth:`_evaluate`) into the outputs; NaN, with the
        reason logged, should their computation fail (an exception here would be fmi2Fatal)."""
        (_, y, z, station), self._lm_pending = self._lm_pending, None
        try:
            values = station.distances(y, z)
        except Exception as exc:
            values = (math.nan,) * 4
            self.log(
                f"AARWake '{self.instance_name}': the landmark distances failed ({type(exc).__name__}: {exc}); "
                "they are NaN",
                Fmi2Status.error,
            )
        self._real[self._lm_slice] = values
