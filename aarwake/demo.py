"""The demo: a receiver flown across the wake through an FMU (fmpy), beside the package's own model.

:func:`single_point_traverse` builds the single-point FMU from a table when it is missing or
stale (:func:`aarwake.fmus.build.fmu_is_current`), runs a lateral traverse through it and
evaluates the same positions with :func:`aarwake.runtime.single_point.single_point_floats`: the
two must agree to round-off. :func:`loads_traverse` does the same with the receiver-loads FMU of
a receiver file, beside the single-point model's prediction of the same increments. Both plot
the traverse (:mod:`aarwake.demo_plots`) and return what ``aarwake demo`` prints.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["Traverse", "LoadsTraverse", "traverse_line", "single_point_traverse", "loads_traverse"]

#: the largest relative difference between the FMU and the package that still counts as the same
#: code (both evaluate the same numpy model; a stale FMU differs by far more)
SAME_CODE_RTOL = 1e-9


@dataclass
class Traverse:
    """A lateral traverse through the single-point FMU and the package's model at the same inputs."""

    table: object
    fmu_path: Path
    x_m: float
    y_m: np.ndarray
    z_m: float
    step_s: float
    times_s: np.ndarray
    out: dict
    reference: np.ndarray
    plot_path: Path

    @property
    def max_difference(self) -> float:
        """Largest |FMU - package| over the traverse and the single-point outputs."""
        from .runtime.single_point import POINT_OUTPUTS

        fmu_values = np.stack([self.out[n] for n in POINT_OUTPUTS], axis=1)
        return float(np.max(np.abs(fmu_values - self.reference)))

    @property
    def agrees(self) -> bool:
        """The FMU runs the package's own code (to :data:`SAME_CODE_RTOL` of the outputs' scale)."""
        return self.max_difference <= SAME_CODE_RTOL * max(1.0, float(np.max(np.abs(self.reference))))


@dataclass
class LoadsTraverse:
    """A lateral traverse through the loads FMU, beside the single-point model's prediction."""

    table: object
    receiver_path: Path
    x_m: float
    y_m: np.ndarray
    z_m: float
    out: dict
    predicted: dict
    criterion: float
    plot_path: Path
    #: which loads FMU flew it: "native" (C) or "pythonfmu"
    fmu_kind: str = "pythonfmu"

    @property
    def n_over_criterion(self) -> int:
        """Positions where the single-point model misses the lattice's dC_l by more than the criterion."""
        return int(np.count_nonzero(np.abs(self.out["dC_l"] - self.predicted["dC_l"]) > self.criterion))


def traverse_line(table, x_spans, z_m, y_max_spans, points):
    """The traverse's x (m), y (points,) and z (m), tanker axes: ``x_spans`` tanker spans behind the
    apex, from -``y_max_spans`` to +``y_max_spans`` spans across, ``z_m`` below (None: 0.1 span)."""
    b = table.span_m
    y_max = abs(y_max_spans) * b
    x = -abs(x_spans) * b
    z = 0.1 * b if z_m is None else z_m
    return x, np.linspace(-y_max, y_max, points), z


def single_point_traverse(table_path, fmu_path, plot_path, *, line, step_s, rebuild=False, force=False, say=print):
    """Fly ``line`` (``(x_spans, z_m, y_max_spans, points)``, see :func:`traverse_line`) through the
    single-point FMU at ``fmu_path``, built from ``table_path`` when missing, stale or ``rebuild``.

    An existing plot, or an FMU to be rebuilt, is replaced only with ``force``
    (:func:`aarwake.files.refuse_existing`). ``say`` reports what is built or reused.
    """
    from .files import refuse_existing
    from .fmus.build import SLAVE_MODULE, build_fmu, fmu_is_current
    from .fmus.drive import traverse
    from .runtime.single_point import single_point_floats
    from .runtime.table import load_table

    table = load_table(table_path)
    x, y, z = traverse_line(table, *line)
    rebuild = rebuild or not fmu_is_current(fmu_path, table_path, slave_module=SLAVE_MODULE)
    refuse_existing([plot_path] + ([fmu_path] if rebuild else []), force)
    if rebuild:
        say(f"building {fmu_path} from {table_path} ...")
        build_fmu(table_path, fmu_path, quiet=False)
    else:
        say(f"using {fmu_path} (built from {table_path})")
    times, out = traverse(fmu_path, x, y, z, step_s=step_s)
    # the same positions through the package's own single-point model: the FMU must agree
    ref = np.array([single_point_floats(table, x, float(yk), z, 0.0, 0.0, 0.0, table.V_ref_mps)[0] for yk in y])
    run = Traverse(table, Path(fmu_path), x, y, z, step_s, times, out, ref, Path(plot_path))
    from .demo_plots import plot_traverse

    b = table.span_m
    title = (
        f"What a receiver sees flying across the wake at x = {x:.1f} m ({x / b:g} spans), z = {z:.1f} m "
        f"(FMU through fmpy)\n{table.meta.get('tanker', 'tanker')}, V = {table.V_ref_mps:.1f} m/s"
    )
    plot_traverse(y, out, title, plot_path)
    return run


def loads_traverse(
    table_path, receiver_path, fmu_path, plot_path, *, line, step_s, force=False, say=print, native=False
):
    """Fly ``line`` (see :func:`single_point_traverse`) through the loads FMU of ``receiver_path``,
    built from ``table_path`` into ``fmu_path`` for the run, beside the single-point prediction:
    the pythonfmu AARWakeLoads, or with ``native`` the C AARWakeLoadsNative (the same outputs to
    the parity rule; no Python in the FMU)."""
    from .files import refuse_existing
    from .fmus.drive import FmuSession
    from .fmus.loads import build_loads_fmu
    from .lattice import load_aircraft
    from .receiver.loads_check import single_point_increments
    from .receiver.study import CRITERION_CL
    from .runtime.table import load_table

    table = load_table(table_path)
    x, y, z = traverse_line(table, *line)
    refuse_existing([plot_path, fmu_path], force)
    say(f"building {fmu_path} for {receiver_path} from {table_path} ...")
    if native:
        from .fmus.native_loads import build_native_loads_fmu

        build_native_loads_fmu(receiver_path, table_path, fmu_path, quiet=False)
    else:
        build_loads_fmu(receiver_path, table_path, fmu_path, quiet=False)
    with FmuSession(fmu_path, instance_name="aarwake_demo_loads") as session:
        out = session.run({"x": x, "y": y, "z": z}, step_s)
    positions = np.column_stack((np.full_like(y, x), y, np.full_like(y, z)))
    predicted = single_point_increments(table, receiver_path, positions)
    kind = "native" if native else "pythonfmu"
    run = LoadsTraverse(table, Path(receiver_path), x, y, z, out, predicted, CRITERION_CL, Path(plot_path), kind)
    from .demo_plots import plot_loads_traverse

    b = table.span_m
    title = (
        f"The wake's rolling moment on the {load_aircraft(receiver_path).name} across the wake at x = {x:.1f} m "
        f"({x / b:g} spans), z = {z:.1f} m\n{table.meta.get('tanker', 'tanker')}, V = {table.V_ref_mps:.1f} m/s"
    )
    plot_loads_traverse(y, out, predicted, CRITERION_CL, title, plot_path)
    return run
