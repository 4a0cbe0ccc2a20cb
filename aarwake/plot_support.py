"""What every plot module shares: the Agg backend, the table a plot draws, the PNG writer, the title line, contour levels.

PNG only: matplotlib is put on its Agg backend when this module loads (no display needed, works on
a headless CI machine).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import matplotlib

matplotlib.use("Agg")  # PNG only: no display needed, works on a headless CI machine
import matplotlib.pyplot as plt  # noqa: E402

from .files import atomic_output  # noqa: E402
from .runtime.table import WakeTable, load_table  # noqa: E402
from .shipped import default_table_path  # noqa: E402

__all__ = [
    "plt",
    "load_or_default",
    "save_png",
    "condition_line",
    "symmetric_levels",
    "oyz_velocity_mps",
    "filled_velocity_contours",
    "DPI",
]

#: the PNGs' resolution
DPI = 150


def load_or_default(table=None) -> WakeTable:
    """A WakeTable as given, or loaded from a path, or the shipped table when None."""
    if isinstance(table, WakeTable):
        return table
    return load_table(default_table_path() if table is None else table)


def save_png(fig, path) -> Path:
    """Write a figure to ``path`` as PNG atomically (:func:`aarwake.files.atomic_output`) and close it."""
    path = Path(path)
    try:
        with atomic_output(path) as fh:
            fig.savefig(fh, format="png", dpi=DPI)
    finally:
        plt.close(fig)
    return path


def condition_line(table: WakeTable) -> str:
    """One line naming the tanker and flight condition, for titles."""
    m = table.meta
    parts = [str(m.get("tanker", "tanker"))]
    if "mach" in m:
        parts.append(f"M = {float(m['mach']):g}")
    if "CL" in m:
        parts.append(f"CL = {float(m['CL']):g}")
    parts.append(f"V = {table.V_ref_mps:.1f} m/s")
    return ", ".join(parts)


def symmetric_levels(values, percentile=99.0):
    """Levels symmetric about 0 up to the ``percentile`` of |values|, at a round step."""
    from matplotlib.ticker import MaxNLocator

    top = float(np.nanpercentile(np.abs(values), percentile))
    if not top > 0:
        top = 1.0
    levels = MaxNLocator(nbins=20, steps=[1, 2, 2.5, 5, 10], symmetric=True).tick_values(-top, top)
    return levels[(levels >= -top * 1.2) & (levels <= top * 1.2)]


def oyz_velocity_mps(table, x_m, component, n_y=241, n_z=161):
    """(Y, Z, values): the wake velocity component ``component`` (0 U_w, 1 V_w, 2 W_w; m/s) from the table's
    interpolation on an n_y x n_z mesh over its y-z box in the plane x = ``x_m`` (tanker axes, m)."""
    (_, _), (y_lo, y_hi), (z_lo, z_hi) = table.bounds_m
    Y, Z = np.meshgrid(np.linspace(y_lo, y_hi, n_y), np.linspace(z_lo, z_hi, n_z), indexing="xy")
    vel, _, _ = table.interpolate(np.stack((np.full_like(Y, x_m), Y, Z), axis=-1))
    return Y, Z, vel[..., component] * table.V_ref_mps


def filled_velocity_contours(fig, ax, Y, Z, values, label):
    """Filled contours of ``values`` (m/s) at :func:`symmetric_levels`, clipped there, with a colour bar
    labelled ``label``; returns the contour set."""
    levels = symmetric_levels(values)
    cs = ax.contourf(Y, Z, np.clip(values, levels[0], levels[-1]), levels=levels, cmap="RdBu_r", extend="both")
    fig.colorbar(cs, ax=ax, label=label)
    return cs
