"""What every aarwake pythonfmu slave shares: declared variables, failure paths, the exit guard.

Standard library only (pythonfmu's classes are handed in by the slave, so this module stays
importable without pythonfmu and the runtime folder stays numpy-only). Each FMU embeds this
file with the rest of :mod:`aarwake.runtime`; the slaves (``fmu_src/aarwake_*_slave.py``)
import it from their own private copy.

- :func:`register_declared`: registers an FMU's variables from their one declaration
  (:mod:`.variables`), every Real in one list at its value reference, so that a co-simulation
  cycle's get/set of all inputs or all outputs is one slice, and :func:`real_values` reads any
  other set of Reals from that list;
- :func:`fail_initialization`: the one way an instantiation or initialization failure reaches
  the host with its whole reason (pythonfmu 0.7.0 loses queued messages on its fatal path);
  :func:`exit_initialization`: the slaves' exitInitializationMode through it;
- :func:`load_table_in_use`, :func:`load_landmarks`: the table and landmarks an initialization takes;
- :func:`step_size_problem`, :func:`nonfinite_inputs`: the step's input checks;
  :func:`refused_step` and :func:`discard_step`: the one Discard contract (below), and
  :func:`do_step`, the slaves' doStep under it (:func:`init_step_state` its state);
- :func:`landmark_block`: the declared landmark outputs' block;
- :func:`when_text`, :func:`grid_box_text`: the words the slaves' warnings share;
- :func:`log_message` and :func:`release_delivered_logs`: logging without the per-message leak of
  pythonfmu 0.7.0's binary (below);
- :func:`guard_python_host_exit`: keeps pythonfmu 0.7.0's binary from corrupting a Python
  host's heap at exit;
- :func:`table_landmarks_for`: the landmarks of the table in use, for the distance outputs.

The Discard contract (every aarwake FMU answers alike, the native one included). A non-finite
input or step size, or a step whose outputs would not be finite, makes fmi2DoStep return
fmi2Discard with the reason logged (status fmi2Discard), the outputs keeping their last good
finite values. The slave cannot go on: FMI 2.0 puts a slave that returned fmi2Discard in the
stepFailed state, where fmi2SetReal and fmi2DoStep are not allowed, and ends a simulation that
cannot go on through ``fmi2GetBooleanStatus(fmi2Terminated)`` = true, with
``fmi2GetRealStatus(fmi2LastSuccessfulTime)`` the last good time. pythonfmu 0.7.0's binary gives
both answers itself after a do_step that returned False (its ``wantsToTerminate`` flag, and the
failed step's start as the last successful time: the end of the last good step). So a master
that retries while not terminated (fmusim) and ``fmpy.simulate_fmu`` stop at once. A doStep
after that (outside the standard) is refused alike: Discard again, its reason logged, nothing
computed. Measured facts of that binary a host meets (it cannot be changed from Python):
``fmi2GetStatus`` answers fmi2Error ("not supported") in every state; ``fmi2GetRealStatus``
answers NaN before the first step; the terminated flag is never cleared, not by fmi2Reset.

The binary's leak. After every call it forwards the slave's log queue to the host's logger and
empties the queue, but keeps one reference to each message's ``msg`` and ``category`` strings
(``PyObject_GetAttr`` without the matching ``Py_DECREF``, in its ``clearLogBuffer``): 0.4 kB a
message, forever (a soak of 50,000 steps with 13,050 warnings grew its host by 5.5 MB). The
queue itself is pythonfmu's list and is emptied. :func:`log_message` queues each message with
strings of its own, and :func:`release_delivered_logs` (at the next step) gives back the one
reference the binary kept, for a string whose reference count shows exactly that one extra
reference, so that the workaround does nothing with a binary that does not leak.
"""

from __future__ import annotations

import atexit
import ctypes
import math
import os
import sys
from pathlib import Path

__all__ = [
    "FmuInitializationError",
    "register_declared",
    "real_values",
    "table_landmarks_for",
    "fail_initialization",
    "exit_initialization",
    "load_table_in_use",
    "load_landmarks",
    "landmark_block",
    "init_step_state",
    "do_step",
    "when_text",
    "grid_box_text",
    "step_size_problem",
    "nonfinite_inputs",
    "refused_step",
    "discard_step",
    "log_message",
    "release_delivered_logs",
    "guard_python_host_exit",
]

_KEEP_ALIVE_AFTER_FATAL = []
#: the FMU binaries (resolved paths) to reset at exit if they are still loaded then
_EXIT_GUARDED_BINARIES = []


class FmuInitializationError(RuntimeError):
    """Instantiation or initialization failed; the message names the file or value and the problem.

    Its repr is the message itself: pythonfmu 0.7.0's binary logs the repr of the exception that
    escapes a call as the fmi2Fatal message, and the default repr would quote the text (doubling
    every backslash of a Windows path).
    """

    def __repr__(self):
        return str(self)


def fail_initialization(slave, model, problem, error=FmuInitializationError):
    """Raise ``problem`` as the fmi2Fatal message of ``slave`` (an FMU named ``model``), whole, as ``error``.

    pythonfmu 0.7.0's binary, when a call raises, first forwards the log queue to the host's logger with
    the exception still set (which the Python C API does not allow), then fetches the exception and logs its
    repr as the fmi2Fatal message. Measured with C and fmpy hosts: on Python 3.10 to 3.12 the queued messages
    arrive but the exception is gone (the fmi2Fatal message says "unknown error"); on 3.13 a C logger gets
    both, but a logger that runs Python (fmpy's, any ctypes callback) fails with SystemError on the first
    message and the host gets only "unknown error". With the queue empty the exception arrives intact on
    every version and with either logger, so every message queued in this call moves into its text.
    """
    earlier = [message.msg for message in slave.log_queue]
    slave.log_queue.clear()
    text = f"{model} '{slave.instance_name}': initialization failed: {problem}"
    if earlier:
        text += " (logged before it in this call: " + "; ".join(earlier) + ")"
    # the binary releases the instance, its class and its log queue once when an exception escapes
    # and again in fmi2FreeInstance; one extra reference each keeps the host from crashing later
    _KEEP_ALIVE_AFTER_FATAL.extend((slave, type(slave), slave.log_queue))
    raise error(text)


def exit_initialization(slave, model, error=FmuInitializationError):
    """The slaves' exit_initialization_mode: ``slave._initialize()`` (None, or what is wrong); a problem,
    or any exception (it still reaches the host with its message), raised by :func:`fail_initialization`."""
    try:
        problem = slave._initialize()
    except Exception as exc:
        problem = f"{type(exc).__name__}: {exc}"
    if problem is not None:
        fail_initialization(slave, model, problem, error)


def load_table_in_use(slave):
    """The table in use (the ``table`` parameter's file, empty: the embedded ``slave._embedded_table``) into
    ``slave._table``, read by the FMU's embedded table module ``slave._table_module``: (path, None), or
    (path, what is wrong)."""
    path = slave.table if slave.table else slave._embedded_table
    try:
        slave._table = slave._table_module.load_table(path)
    except Exception as exc:
        return path, f"cannot use the wake table: {exc}"
    return path, None


def load_landmarks(slave, model, record_path, consequence, warning_status):
    """The landmarks of ``slave._table`` into ``slave._landmarks`` (:func:`table_landmarks_for`, with
    ``slave._landmarks_module``); a table without a marched wake is warned about (status
    ``warning_status``; ``consequence`` says what it means for the outputs). None, or what is wrong."""
    try:
        slave._landmarks, missing = table_landmarks_for(slave._landmarks_module, slave._table, record_path)
    except Exception as exc:
        return f"cannot read the wake landmarks: {type(exc).__name__}: {exc}"
    if missing is not None:
        slave.log(
            f"{model} '{slave.instance_name}' at initialization: {missing}; the table has no wake landmarks, "
            f"so {consequence}",
            warning_status,
        )
    return None


def landmark_block(
    slave, variables_module, declared, computed_outputs, model, computed_by, error=FmuInitializationError
):
    """Check that the declared Real outputs are ``computed_outputs`` (the step's block) and then the landmark
    outputs in one block of their own; set ``slave._lm_slice``, ``_lm_vrs`` and ``_lm_pending`` (None: no
    CG awaits its distances). ``computed_by`` names the block's model in the error ("the loads'")."""
    vr = slave._vr
    landmark_outputs = variables_module.LANDMARK_OUTPUTS
    lm0 = vr[landmark_outputs[0]]
    block = range(lm0, lm0 + len(landmark_outputs))
    if (
        slave._n_out != len(computed_outputs)
        or [vr[n] for n in landmark_outputs] != list(block)
        or variables_module.names(declared, "output", "Real") != computed_outputs + landmark_outputs
    ):
        raise error(
            f"{model}: the declared variables are not inputs, then {computed_by} Real outputs, and the landmark "
            "outputs in one block"
        )
    slave._lm_slice = slice(lm0, lm0 + len(landmark_outputs))
    slave._lm_vrs = frozenset(block)
    slave._lm_pending = None


def when_text(step_start_s):
    """ "at initialization" (``step_start_s`` None) or "in the step from t = T s", for the log."""
    return "at initialization" if step_start_s is None else f"in the step from t = {step_start_s!r} s"


def grid_box_text(table):
    """The table's grid box as the outside-the-grid warnings print it."""
    (xr, xs), (yr, ys), (zr, zs) = table.bounds_m
    return f"x [{xr:g}, {xs:g}], y [{yr:g}, {ys:g}], z [{zr:g}, {zs:g}] m"


def step_size_problem(step_size):
    """None, or why a communication step size is unusable (the Reference-FMUs reject <= 0)."""
    if isinstance(step_size, (int, float)) and math.isfinite(step_size) and step_size > 0.0:
        return None
    return f"the communication step size must be a finite number > 0 s, got {step_size!r}"


def refused_step(slave, step_size):
    """None, or why a doStep is refused before anything is computed: the slave already discarded a step
    (:func:`discard_step`: it cannot go on), or the step size is unusable (:func:`step_size_problem`)."""
    done = getattr(slave, "_terminated_at_s", None)
    if done is not None:
        return (
            f"the FMU cannot go on: it discarded the step from t = {done!r} s ({slave._terminated_reason}) and "
            "answers fmi2Terminated = true; after fmi2Discard FMI 2.0 allows no further fmi2DoStep (call "
            "fmi2Terminate and fmi2FreeInstance, and instantiate anew)"
        )
    return step_size_problem(step_size)


def discard_step(slave, model, current_time, problem, status):
    """Log why the step from ``current_time`` is discarded (status ``status``, pythonfmu's Fmi2Status.discard),
    mark ``slave`` terminated at its first discarded step, and return False (do_step's Discard)."""
    slave.log(
        f"{model} '{slave.instance_name}' in the step from t = {current_time!r} s: {problem}; step discarded, "
        "outputs keep their last values; the simulation ends at the last good time (fmi2Terminated)",
        status,
    )
    if getattr(slave, "_terminated_at_s", None) is None:
        slave._terminated_at_s, slave._terminated_reason = current_time, problem
    return False


def init_step_state(slave):
    """The state :func:`do_step` keeps: not terminated (:func:`discard_step`), no message to release yet
    (:func:`log_message`; one logged before this is kept)."""
    slave._terminated_at_s = None
    slave.__dict__.setdefault("_sent_logs", [])


def do_step(slave, model, current_time, step_size, discard_status):
    """The slaves' do_step under the one Discard contract: ``slave._evaluate(current_time)`` (None, or why the
    step is unusable); True, or False (Discard, status ``discard_status``) with the reason logged. No
    exception escapes (it would be fmi2Fatal)."""
    if slave._sent_logs:
        release_delivered_logs(slave)
    problem = None
    # the whole checks only when the quick ones fail: a step costs a few microseconds
    if slave._terminated_at_s is not None or not (type(step_size) is float and 0.0 < step_size < math.inf):
        problem = refused_step(slave, step_size)
    if problem is None:
        try:
            problem = slave._evaluate(current_time)
        except Exception as exc:
            problem = f"{type(exc).__name__}: {exc}"
        if problem is None:
            return True
    return discard_step(slave, model, current_time, problem, discard_status)


#: the log category of each FMI status (pythonfmu's names, declared in the model description)
_CATEGORIES = {1: "logStatusWarning", 2: "logStatusDiscard", 3: "logStatusError", 4: "logStatusFatal"}


def _own_copy(text):
    # a new string object (never a shared constant, an interned or a one-character one), so that its
    # reference count tells the binary's kept reference apart from every other
    text = text if len(text) > 1 else text + " "
    return (text + "_")[:-1]


def log_message(slave, pythonfmu_log, msg, status):
    """Queue ``msg`` with FMI status ``status`` through ``pythonfmu_log`` (the slave's ``Fmi2Slave.log``) with
    strings of its own, and remember it for :func:`release_delivered_logs` (see the module docstring).

    The slaves' ``log`` is this, so every message they log goes this way."""
    category = _CATEGORIES.get(int(status), "logAll")
    pythonfmu_log(_own_copy(str(msg)), status, _own_copy(category))
    slave.__dict__.setdefault("_sent_logs", []).append(slave.log_queue[-1])


def _references(entry):
    return sys.getrefcount(entry.msg), sys.getrefcount(entry.category)


_DECREF = ctypes.pythonapi.Py_DecRef
_DECREF.argtypes, _DECREF.restype = [ctypes.py_object], None


def release_delivered_logs(slave):
    """Give back the reference pythonfmu 0.7.0's binary keeps to each delivered message's strings.

    Called at the start of a step, when the binary has delivered and emptied the queue (a queue that
    is not empty is left alone). A string is released only if it has exactly one reference more than
    a string that only its message holds (a control measured here the same way), so nothing is
    released with a binary that keeps none.
    """
    sent = slave.__dict__.get("_sent_logs")
    if not sent or slave.log_queue:
        return
    control = type(sent[0])(0, _own_copy("control"), _own_copy("control"))
    base_msg, base_category = _references(control)
    for entry in sent:
        n_msg, n_category = _references(entry)
        if n_msg == base_msg + 1:
            _DECREF(entry.msg)
        if n_category == base_category + 1:
            _DECREF(entry.category)
    sent.clear()


def nonfinite_inputs(names, values):
    """None, or "non-finite input a = nan, ..." for the inputs that are not finite numbers."""
    if math.isfinite(sum(values)):
        return None
    bad = [f"{name} = {value!r}" for name, value in zip(names, values) if not math.isfinite(value)]
    return f"non-finite input {', '.join(bad)}" if bad else None


def register_declared(slave, pythonfmu_classes, variables_module, declared, starts):
    """Register an FMU's declared variables on ``slave``; every Real lives in ``slave._real`` at its vr.

    ``pythonfmu_classes`` is (Real, Boolean, String, Fmi2Causality, Fmi2Variability) (handed in:
    this module does not import pythonfmu). The declaration's layout must be inputs, then a block
    of Real outputs (later Real outputs may follow in blocks of their own), so that the step
    reads all inputs and writes that block as one slice each; sets ``_input_names``, ``_n_in``,
    ``_n_out`` (the length of the first block), ``_vr``, ``_input_vrs``, ``_output_vrs`` (every Real
    output, in declaration order).
    """
    vr = variables_module.value_references(declared)
    slave._input_names = variables_module.names(declared, "input")
    real_outputs = variables_module.names(declared, "output", "Real")
    n_in = len(slave._input_names)
    output_vrs = [vr[n] for n in real_outputs]
    n_out = next((k for k, v in enumerate(output_vrs) if v != n_in + k), len(output_vrs))
    if [vr[n] for n in slave._input_names] != list(range(n_in)) or n_out == 0:
        raise FmuInitializationError(
            f"{type(slave).__name__}: the declared variables are not inputs, then Real outputs"
        )
    slave._n_in, slave._n_out, slave._vr = n_in, n_out, vr
    slave._real = [None] * len(declared)
    Real, Boolean, String, Causality, Variability = pythonfmu_classes
    for var in declared:
        causality = getattr(Causality, var.causality)
        # continuous is FMI's default: left unwritten, as pythonfmu does
        variability = None if var.variability == "continuous" else getattr(Variability, var.variability)
        if var.type in ("Boolean", "String"):
            kind = Boolean if var.type == "Boolean" else String
            setattr(slave, var.name, False if var.type == "Boolean" else (var.start or ""))
            slave.register_variable(
                kind(var.name, causality=causality, variability=variability, description=var.description)
            )
            continue
        index = len(slave.vars)
        slave._real[index] = starts.get(var.name, 0.0)
        slave.register_variable(
            Real(
                var.name,
                causality=causality,
                description=var.description,
                variability=variability,
                getter=_getter(slave._real, index),
                setter=_setter(slave._real, index),
            )
        )
    slave._input_vrs = list(range(n_in))
    slave._output_vrs = output_vrs
    slave._real_vrs = frozenset(vr[var.name] for var in declared if var.type == "Real")


def real_values(slave, vrs):
    """The values of the Real variables ``vrs`` (value references) of a slave set up by :func:`register_declared`,
    read from ``slave._real``; None if one of them is not a Real, so that pythonfmu's get_real raises its error.

    A host's fmi2GetReal of some of the outputs (``aarwake fly`` reads seven of the loads FMU's) costs
    about a microsecond this way, against one getter call per variable in pythonfmu's.
    """
    if not slave._real_vrs.issuperset(vrs):
        return None
    real = slave._real
    return [real[vr] for vr in vrs]


def table_landmarks_for(landmarks_module, table, record_path=None):
    """The landmarks of the table in use, for the distance outputs: (landmarks, None), or (None, why) for a
    table without a marched wake (a LandmarkError: then the distances are 0); other errors raise.

    ``landmarks_module`` is the FMU's embedded :mod:`.landmarks` (handed in: this module imports no
    numpy); ``record_path``, for the embedded table, is the record the build computed, read if
    present; else the table's own keys, or for an older table the record computed from its
    segments (numpy, seconds).
    """
    try:
        if record_path is not None and Path(record_path).is_file():
            return landmarks_module.read_landmarks(record_path, table), None
        return landmarks_module.landmarks_of(table), None
    except landmarks_module.LandmarkError as exc:
        return None, str(exc)


def _getter(real, index):
    return lambda: real[index]


def _setter(real, index):
    def setter(value):
        real[index] = value

    return setter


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
    calls the reset itself before it exits, or ends with ``_exit`` (docs/developer.md's C host). Never raises: the guard is an aid, and
    instantiation must not fail for it.
    """
    try:
        import threading

        if not (
            sys.platform.startswith("linux")
            and getattr(sys, "orig_argv", None)
            and threading.main_thread().native_id == os.getpid()
        ):
            return
        for binary in (Path(resources).parent / "binaries" / "linux64").glob("*.so"):
            path = str(binary.resolve())
            if path not in _EXIT_GUARDED_BINARIES:
                if not _EXIT_GUARDED_BINARIES:
                    atexit.register(_reset_loaded_binaries)
                _EXIT_GUARDED_BINARIES.append(path)
    except Exception:  # noqa: BLE001 - an aid: instantiation must not fail for it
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


class MissingModule(ImportError):
    """The host's Python lacks a module the runtime needs (numpy): the FMU is fine; the message says which
    Python it runs in and the fix (:func:`missing_module_message`)."""


def missing_module_message(exc):
    """What to say when the runtime cannot import a module: which Python the FMU runs in, and the fix.

    The FMU's binary runs whatever Python the host process provides (the host's own, or the
    libpython it loaded with PYTHONHOME); when that one lacks numpy the FMU is fine and the
    fix is the host's Python, so the message names it as the slave sees it.
    """
    module = getattr(exc, "name", None) or "a module"
    return (
        f"the Python this FMU runs in cannot import {module} "
        f"({exc}); the FMU is not damaged. That Python is sys.executable = {sys.executable!r}, "
        f"Python {sys.version.split()[0]}, sys.prefix = {sys.prefix!r}. Install {module} into it "
        f"('{sys.executable or 'python3'} -m pip install {module if module != 'a module' else 'numpy'}'), or "
        "start the host with PYTHONHOME set to a Python installation that has numpy and, when numpy lives in "
        "a virtual environment, PYTHONPATH set to that environment's site-packages folder (docs/fmu.md, "
        "'Troubleshooting')"
    )
