"""aarwake: the aerodynamic effect of a tanker's wake on a receiver in air-to-air refuelling.

The public API is re-exported here, lazily (``import aarwake`` loads nothing heavy; a name is
imported from its module when first used)::

    import aarwake
    table = aarwake.load_table(aarwake.default_table_path())
    sample = aarwake.single_point(table, [[-44.55, 8.0, 3.0]], 0.0, 0.05, 0.0)

The package is split by concern; read it in this order to follow a receiver's position to the
rates it feels (position -> table -> transform -> rates), then how the tables are made, how
accurate the single-point model is, and how it is shipped:

- :mod:`aarwake.runtime`   numpy only, what a Python FMU embeds: ``table`` (the table file,
  trilinear interpolation), ``frames`` (L_RT, the note's eqs. (3), (4)), ``single_point``
  (Etkin's equivalent rates), ``variables`` (each FMU's variables, declared once), ``errors``
- :mod:`aarwake.kernel`    the smoothed straight-segment Biot-Savart kernel (numba), velocity and analytic gradient
- :mod:`aarwake.lattice`   the vortex-lattice core (geometry files, panels, solve, loads, AVL cases)
- :mod:`aarwake.tanker`    the tanker file and its wing's solution, the roll-up, the table generator (``aarwake regenerate``)
- :mod:`aarwake.receiver`  the receiver's lattice in the wake, trim, the accuracy study (``aarwake study``)
- :mod:`aarwake.fmus`      building the FMUs (pythonfmu) and running them (fmpy)
- :mod:`aarwake.study_sources`  the study's single-point inputs: in-process numpy or an FMU (above both)
- :mod:`aarwake.plots`     PNG plots of the wake; :mod:`aarwake.plot_sets` the sets ``aarwake plot`` writes
- :mod:`aarwake.inspect`   what a table or an FMU holds, as text (``aarwake info``)
- :mod:`aarwake.demo`      a receiver flown across the wake through an FMU (``aarwake demo``), plots in :mod:`aarwake.demo_plots`
- :mod:`aarwake.cli`       the ``aarwake`` command, a module per subcommand, thin over the above
- :mod:`aarwake.errors`    :class:`AarwakeError` and its subclasses
- :mod:`aarwake.files`, :mod:`aarwake.shipped`   atomic writes; where the shipped files are
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

#: public name -> the module that defines it
_EXPORTS = {
    # the wake table and the single-point model (numpy only)
    "WakeTable": "aarwake.runtime.table",
    "load_table": "aarwake.runtime.table",
    "read_table_meta": "aarwake.runtime.table",
    "dcm_receiver_from_tanker": "aarwake.runtime.frames",
    "velocity_to_receiver": "aarwake.runtime.frames",
    "gradient_to_receiver": "aarwake.runtime.frames",
    "single_point": "aarwake.runtime.single_point",
    "equivalent_rates": "aarwake.runtime.single_point",
    "save_table": "aarwake.files",
    "atomic_output": "aarwake.files",
    "default_table_path": "aarwake.shipped",
    "default_tanker_path": "aarwake.shipped",
    "default_receiver_path": "aarwake.shipped",
    # errors
    "AarwakeError": "aarwake.errors",
    "WakeTableError": "aarwake.errors",
    "GeometryError": "aarwake.errors",
    "TankerError": "aarwake.errors",
    "ReceiverError": "aarwake.errors",
    "TrimError": "aarwake.errors",
    "FmuBuildError": "aarwake.errors",
    # the physics (numba)
    "induced_velocity": "aarwake.kernel",
    "induced_velocity_gradient": "aarwake.kernel",
    "load_aircraft": "aarwake.lattice",
    # making tables
    "load_tanker": "aarwake.tanker.model",
    "solve_tanker": "aarwake.tanker.model",
    "regenerate_table": "aarwake.tanker.tablegen:regenerate",
    "accuracy_report": "aarwake.tanker.accuracy",
    "horseshoe_table": "aarwake.tanker.horseshoe",
    # the receiver and the study
    "Receiver": "aarwake.receiver.model",
    "flight_condition": "aarwake.receiver.model",
    "trim": "aarwake.receiver.trim",
    "ExactWake": "aarwake.receiver.trim",
    "SinglePointWake": "aarwake.receiver.trim",
    "StudySettings": "aarwake.receiver.study",
    "run_study": "aarwake.study_sources",
    # FMUs
    "build_fmu": "aarwake.fmus.build",
    "FmuSession": "aarwake.fmus.drive",
    "traverse": "aarwake.fmus.drive",
    "simulate": "aarwake.fmus.drive",
    "input_signals": "aarwake.fmus.drive",
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name):
    try:
        where = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module 'aarwake' has no attribute {name!r}") from None
    module, _, attribute = where.partition(":")
    value = getattr(importlib.import_module(module), attribute or name)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
