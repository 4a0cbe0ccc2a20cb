"""The AARWake FMU's slave: a pythonfmu FMI 2.0 co-simulation model of the tanker wake.

This file is the FMU's entry point (pythonfmu copies it into the FMU's resources and the FMU's
binary imports it by its module name, which is unique to this project so that it cannot collide
with another pythonfmu FMU's slave in one process). It holds no physics: every step calls the
package's own numpy-only modules ``aarwake/runtime/table.py``, ``aarwake/runtime/frames.py`` and
``aarwake/runtime/single_point.py``, which the build (:func:`aarwake.fmus.build_fmu`) copies verbatim into
``resources/aarwake_fmu_runtime/``. They are loaded from there under a private package name
derived from the resources path, so an ``aarwake`` installed in the host, or a second AARWake FMU
built from another table, never shadows them. The embedded table is ``resources/wake_table.npz``.

Behaviour (docs/fmu.md has the full account):

- outputs are computed in exitInitializationMode and in every doStep from the current inputs;
- the ``table`` parameter (a path; empty = the embedded table) and ``V_tanker`` (default: the
  table's V_ref) are read at exitInitializationMode; a missing or corrupt table fails there
  (a missing or corrupt embedded table fails instantiation) with fmi2Fatal and one logged
  fmi2Fatal message naming the file and the problem (the text of the exception raised, see
  :meth:`AARWake._fail_initialization` for why nothing is queued in the log before it);
- a non-finite input makes doStep return Discard with a logged reason, the outputs keeping
  their last (finite) values; no Python exception escapes from a step;
- outside the table's grid the position is clamped to the grid's box, ``in_table`` is false,
  and one warning is logged per excursion (at its first step), not one per step;
- the distances to the wake's landmarks and ``single_point_trusted`` (``aarwake/runtime/landmarks.py``,
  with the sizes of ``trust_regions.py``); one warning per excursion into an untrusted region.
"""

from __future__ import annotations

import atexit
import ctypes
import hashlib
import importlib
import importlib.util
import math
import os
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

_KEEP_ALIVE_AFTER_FATAL = []
#: the FMU binaries (resolved paths) to reset at exit if they are still loaded then
_EXIT_GUARDED_BINARIES = []


def guard_python_host_exit(resources):
    """Keep pythonfmu 0.7.0's binary from corrupting a Python host's heap when the process exits.

    The binary holds its interpreter state in a namespace-scope ``std::shared_ptr`` and resets
    it from an ``__attribute__((destructor))`` function, ``finalizePythonInterpreter``. When
    the library is unloaded by dlclose, the reset runs before the static destructor, which is
    safe. But the first copy of the binary that a process loads carries C++ unique symbols,
    which make it undeletable, so that copy is still loaded at ``exit()``, where the order is
    the other way round: the exit handlers run the shared_ptr's static destructor (it frees the
    state's 128-byte block), then the reset decrements a count inside the freed block
    (valgrind: "Invalid read ... finalizePythonInterpreter ... block free'd in
    __run_exit_handlers"). Usually the write lands on a free-list key and nothing shows;
    sometimes glibc aborts the host after all its work is done ("corrupted double-linked
    list", seen once in this project's CI).

    The binary exports the reset. This records the path of this FMU's binary, and one
    callback registered with Python's atexit (which a Python host runs before the C exit
    handlers) calls the reset of every recorded binary that is still loaded then, so that
    the static destructor finds an empty pointer. No handle is held in between: a copy the
    host unloads (fmpy unloads it in freeInstance) is really unloaded and then skipped.
    Instances still alive keep their own reference to the state, so nothing they use is
    freed. Only on Linux, in a Python executable whose interpreter runs on the process's
    main thread: where pythonfmu started the interpreter itself (a C host), it did so on a
    worker thread, Python's atexit runs inside that very static destructor, and such a host
    calls the reset itself before it exits, or ends with ``_exit`` (docs/fmu.md's C host). Never raises: the guard is an aid, and
    instantiation must not fail for it.
    """
    try:
        import threading

        if not (sys.platform.startswith("linux") and getattr(sys, "orig_argv", None)
                and threading.main_thread().native_id == os.getpid()):
            return
        for binary in (Path(resources).parent / "binaries" / "linux64").glob("*.so"):
            path = str(binary.resolve())
            if path not in _EXIT_GUARDED_BINARIES:
                if not _EXIT_GUARDED_BINARIES:
                    atexit.register(_reset_loaded_binaries)
                _EXIT_GUARDED_BINARIES.append(path)
    except Exception:  # noqa: BLE001 - see the docstring
        pass


def _reset_loaded_binaries():
    """At exit: call finalizePythonInterpreter of each recorded binary still loaded (see above)."""
    import _ctypes

    for path in _EXIT_GUARDED_BINARIES:
        try:
            # RTLD_NOLOAD: a reference to a copy still loaded, never a fresh load
            library = ctypes.CDLL(path, mode=os.RTLD_NOLOAD | os.RTLD_NOW)
        except OSError:
            continue  # unloaded by the host: its dlclose already ran the reset safely
        try:
            reset = library.finalizePythonInterpreter
            reset.argtypes, reset.restype = [], None
            reset()
        except Exception:  # noqa: BLE001 - not a pythonfmu binary: nothing to reset
            pass
        finally:
            _ctypes.dlclose(library._handle)  # give back the reference RTLD_NOLOAD took


def load_runtime(resources):
    """The embedded numpy modules (table, single_point, variables, landmarks, trust_regions) of the FMU whose resources folder is given.

    They are imported as a package under a name private to this resources folder, so nothing
    installed in the host (an ``aarwake`` of another version) nor another FMU's copy is used.
    """
    root = Path(resources) / RUNTIME_DIR
    init = root / "__init__.py"
    if not init.is_file():
        raise RuntimeError(f"AARWake FMU resources are incomplete: {init} is missing (rebuild the FMU "
                           "with 'python build_fmu.py')")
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
    return tuple(importlib.import_module(f"{name}.{module}")
                 for module in ("table", "single_point", "variables", "landmarks", "trust_regions"))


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
    description = ("Tanker wake for air-to-air refuelling: wake velocity and Etkin's equivalent rates "
                   "at the receiver CG, from a tabulated vortex-lattice free wake (aarwake)")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.01)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        guard_python_host_exit(self.resources)
        try:
            (self._table_module, self._single_point, variables, self._landmarks_module,
             trust_regions) = load_runtime(self.resources)
            self._rule = trust_regions.RULE
            self._embedded_table = str(Path(self.resources) / TABLE_FILE)
            # a broken embedded table fails instantiation: read its meta now (cheap, no grid arrays)
            meta = self._table_module.read_table_meta(self._embedded_table)
        except Exception as exc:
            # the binary logs this exception's repr as the fmi2Fatal message (see _fail_initialization)
            raise AARWakeInitializationError(
                f"AARWake '{self.instance_name}': instantiation failed: {exc}; the FMU itself is damaged: "
                "rebuild it with 'python build_fmu.py'") from exc
        declared = variables.variables_of(variables.SINGLE_POINT_MODEL)
        starts = variables.start_values(declared, meta)
        vr = variables.value_references(declared)
        self._input_names = variables.names(declared, "input")
        n_in, n_out = len(self._input_names), len(self._single_point.POINT_OUTPUTS)
        landmark_outputs = variables.LANDMARK_OUTPUTS
        lm0 = vr[landmark_outputs[0]]
        # the step reads inputs and writes outputs as slices of one list: its layout must be the
        # declaration's (inputs, then the single point's Real outputs; later, after the contract's
        # variables, the landmark outputs in a block of their own)
        if ([vr[n] for n in self._input_names + self._single_point.POINT_OUTPUTS] != list(range(n_in + n_out))
                or [vr[n] for n in landmark_outputs] != list(range(lm0, lm0 + len(landmark_outputs)))
                or variables.names(declared, "output", "Real") != self._single_point.POINT_OUTPUTS + landmark_outputs):
            raise AARWakeInitializationError("AARWake: the declared variables are not inputs, then the single "
                                             "point's Real outputs, and the landmark outputs in one block")
        self._n_in, self._n_out = n_in, n_out
        self._lm_slice = slice(lm0, lm0 + len(landmark_outputs))
        self._vr_in_table, self._vr_V_tanker = vr["in_table"], vr["V_tanker"]
        self._vr_trusted, self._vr_b_receiver = vr["single_point_trusted"], vr["b_receiver"]
        # every Real lives in this list at its value reference: one slice serves get/set of all
        # inputs or all outputs, which keeps a co-simulation cycle a few microseconds
        self._real = [None] * len(declared)
        self.in_table = False
        self.single_point_trusted = False
        self.table = ""
        self._V_tanker_set = False
        for var in declared:
            self._register(var, starts.get(var.name, 0.0))
        self._input_vrs = list(range(n_in))
        self._output_vrs = list(range(n_in, n_in + n_out)) + list(range(lm0, lm0 + len(landmark_outputs)))
        self._table = None
        self._landmarks = None
        self._was_inside = True
        self._was_trusted = True

    # ------------------------------------------------------------------ variables
    _CAUSALITY = {"input": Fmi2Causality.input, "output": Fmi2Causality.output,
                  "parameter": Fmi2Causality.parameter}
    # continuous is FMI's default: left unwritten, as pythonfmu does
    _VARIABILITY = {"continuous": None, "discrete": Fmi2Variability.discrete, "fixed": Fmi2Variability.fixed}

    def _register(self, var, start):
        """Register one declared variable; Reals live in ``self._real`` at their value reference."""
        causality, variability = self._CAUSALITY[var.causality], self._VARIABILITY[var.variability]
        if var.type == "Boolean":
            self.register_variable(Boolean(var.name, causality=causality, variability=variability,
                                           description=var.description))
            return
        if var.type == "String":
            self.register_variable(String(var.name, causality=causality, variability=variability,
                                          description=var.description))
            return
        vr = len(self.vars)
        real = self._real
        real[vr] = start
        on_set = self._mark_V_tanker_set if var.name == "V_tanker" else None

        def setter(value, vr=vr):
            real[vr] = value
            if on_set is not None:
                on_set()

        self.register_variable(Real(var.name, causality=causality, description=var.description,
                                    variability=variability, getter=lambda vr=vr: real[vr], setter=setter))

    def _mark_V_tanker_set(self):
        self._V_tanker_set = True

    def set_real(self, vrs, values):
        if vrs == self._input_vrs:  # the host's every-step call: one slice
            self._real[:self._n_in] = values
        else:
            super().set_real(vrs, values)

    def get_boolean(self, vrs):
        if vrs == [self._vr_in_table]:
            return [self.in_table]
        if vrs == [self._vr_in_table, self._vr_trusted]:
            return [self.in_table, self.single_point_trusted]
        return super().get_boolean(vrs)

    def get_real(self, vrs):
        if vrs == self._output_vrs:
            return self._real[self._n_in:self._n_in + self._n_out] + self._real[self._lm_slice]
        return super().get_real(vrs)

    # ------------------------------------------------------------------ FMI calls
    def exit_initialization_mode(self):
        try:
            problem = self._initialize()
        except Exception as exc:  # anything unforeseen still reaches the host with its message
            problem = f"{type(exc).__name__}: {exc}"
        if problem is not None:
            self._fail_initialization(problem)

    def _initialize(self):
        """Load the table in use, settle V_tanker and compute the outputs; None, or what is wrong."""
        path = self.table if self.table else self._embedded_table
        try:
            self._table = self._table_module.load_table(path)
        except Exception as exc:
            return f"cannot use the wake table: {exc}"
        if not self._V_tanker_set:
            self._real[self._vr_V_tanker] = self._table.V_ref_mps
        V = self._real[self._vr_V_tanker]
        if not (isinstance(V, float) and math.isfinite(V) and V > 0.0):
            return f"V_tanker must be a positive finite speed in m/s, got {V!r}"
        b_R = self._real[self._vr_b_receiver]
        if not (isinstance(b_R, float) and math.isfinite(b_R) and b_R > 0.0):
            return f"b_receiver must be the receiver's wing span, a positive finite length in m, got {b_R!r}"
        problem = self._load_landmarks(path)
        if problem is not None:
            return problem
        problem = self._evaluate(None)
        if problem is not None:
            return f"{problem} (the initial inputs and outputs must be finite)"
        return None

    def _load_landmarks(self, path):
        """The landmarks of the table in use: the build's record for the embedded table, the table's own
        keys, or computed from its segments (numpy, seconds); a table without a marched wake has none
        (a warning; single_point_trusted is then false and the distances 0). None, or what is wrong."""
        lm_module = self._landmarks_module
        try:
            embedded_record = Path(self.resources) / LANDMARKS_FILE
            if not self.table and embedded_record.is_file():
                self._landmarks = lm_module.read_landmarks(embedded_record, self._table)
            else:
                self._landmarks = lm_module.landmarks_of(self._table)
        except lm_module.LandmarkError as exc:
            self._landmarks = None
            self.log(f"AARWake '{self.instance_name}' at initialization: {exc}; the table has no wake landmarks, "
                     "so single_point_trusted is false everywhere and the distance outputs are 0", Fmi2Status.warning)
        except Exception as exc:
            return f"cannot read the wake landmarks: {type(exc).__name__}: {exc}"
        return None

    def _fail_initialization(self, problem):
        """Raise the problem, which pythonfmu's binary reports as the fmi2Fatal message.

        pythonfmu 0.7.0's binary, when a call raises, first forwards the log queue to the host's
        logger with the exception still set (calling the Python C API with an exception set,
        which the API does not allow), then fetches the exception and logs its repr as the
        fmi2Fatal message. What survives depends on the Python version (measured, C and fmpy
        hosts): on 3.10 to 3.12 the queued messages arrive but the exception is gone by the
        time it is fetched (the fmi2Fatal message says "unknown error"); on 3.13 a C logger gets
        both, but a logger that runs Python (fmpy's, any ctypes callback) fails with SystemError
        on the first message, ctypes clears the error, and the host gets only "unknown error".
        With the queue empty the exception is fetched intact on every version and with either
        logger, so every message queued in this call moves into the exception's text, the
        queue is left empty, and the host gets one fmi2Fatal message with the whole reason.
        """
        earlier = [message.msg for message in self.log_queue]
        self.log_queue.clear()
        text = f"AARWake '{self.instance_name}': initialization failed: {problem}"
        if earlier:
            text += " (logged before it in this call: " + "; ".join(earlier) + ")"
        # pythonfmu 0.7.0's binary releases the instance, its class and its log queue once when an
        # exception escapes and again in fmi2FreeInstance; one extra reference each keeps a host
        # that frees the failed instance from crashing later (a few objects leak, on failure only)
        _KEEP_ALIVE_AFTER_FATAL.extend((self, type(self), self.log_queue))
        raise AARWakeInitializationError(text)

    def do_step(self, current_time, step_size):
        # The Reference-FMUs answer a step size <= 0 with an error; pythonfmu's do_step can only
        # say OK or Discard, so such a call is discarded with its reason logged.
        if not (isinstance(step_size, (int, float)) and math.isfinite(step_size) and step_size > 0.0):
            self.log(f"AARWake '{self.instance_name}' in the step from t = {current_time!r} s: the communication "
                     f"step size must be a finite number > 0 s, got {step_size!r}; step discarded, outputs keep "
                     "their last values", Fmi2Status.discard)
            return False
        try:
            problem = self._evaluate(current_time)
        except Exception as exc:  # an exception here would be fmi2Fatal with its message lost
            problem = f"{type(exc).__name__}: {exc}"
        if problem is None:
            return True
        self.log(f"AARWake '{self.instance_name}' in the step from t = {current_time!r} s: {problem}; "
                 "step discarded, outputs keep their last values", Fmi2Status.discard)
        return False

    def _evaluate(self, step_start_s):
        """Outputs from the current inputs; None, or the reason why not if an input or output is not finite.

        ``step_start_s`` is the start of the step (None at initialization), for the log only.
        """
        real = self._real
        n_in = self._n_in
        x, y, z, phi, theta, psi = real[:n_in]
        if not math.isfinite(x + y + z + phi + theta + psi):
            bad = [f"{name} = {value!r}" for name, value in zip(self._input_names, real[:n_in])
                   if not math.isfinite(value)]
            if bad:  # (else the sum of finite inputs overflowed: they are usable)
                return f"non-finite input {', '.join(bad)}"
        outputs, inside = self._single_point.single_point_floats(
            self._table, x, y, z, phi, theta, psi, real[self._vr_V_tanker])
        if not math.isfinite(sum(outputs)):
            return f"non-finite outputs {outputs} (is V_tanker = {real[self._vr_V_tanker]!r} m/s sane?)"
        real[n_in:n_in + self._n_out] = outputs
        self.in_table = inside
        lm = self._landmarks
        if lm is None:
            real[self._lm_slice] = (0.0, 0.0, 0.0, 0.0)
            reason = "the table has no wake landmarks"
        else:
            dist = self._landmarks_module.distances_point(lm, x, y, z)
            real[self._lm_slice] = dist
            reason = self._landmarks_module.untrusted_reason(self._rule, lm, x, dist, real[self._vr_b_receiver],
                                                              inside)
        self.single_point_trusted = reason is None
        if reason is not None and self._was_trusted:
            self.log(f"AARWake '{self.instance_name}' {self._when(step_start_s)}: receiver CG ({x:g}, {y:g}, {z:g}) m: "
                     f"the single-point model is not trusted here ({reason}; docs/accuracy.md); "
                     "single_point_trusted is false until it leaves (warned once per excursion)", Fmi2Status.warning)
        self._was_trusted = reason is None
        if not inside and self._was_inside:
            (xr, xs), (yr, ys), (zr, zs) = self._table.bounds_m
            self.log(f"AARWake '{self.instance_name}' {self._when(step_start_s)}: receiver CG ({x:g}, {y:g}, {z:g}) m "
                     f"is outside the table's grid x [{xr:g}, {xs:g}], y [{yr:g}, {ys:g}], z [{zr:g}, {zs:g}] m; "
                     "outputs use the nearest point of the grid's box until it returns (warned once "
                     "per excursion)", Fmi2Status.warning)
        self._was_inside = inside
        return None

    @staticmethod
    def _when(step_start_s):
        return "at initialization" if step_start_s is None else f"in the step from t = {step_start_s!r} s"
