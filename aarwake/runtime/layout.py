"""The generator's segment layout read back from a table: its marched line vortices. numpy only.

``aarwake regenerate`` stores the wing's on-surface legs, then the marched wake row by row
(``n_line_vortices`` segments a row, ``n_steps`` rows), then one far-wake extension per line
vortex (meta 'segments_layout'). :func:`line_vortices` reads that layout back: for the wake's
landmarks (which the FMU computes on load for a table that does not store them), the plots and
the study. The chained rows for the row kernel are :func:`aarwake.tanker.layout.row_layout`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .table import WakeTable, WakeTableError

__all__ = ["LineVortices", "line_vortices"]


@dataclass(frozen=True)
class LineVortices:
    """A table's marched line vortices (:func:`line_vortices`), tanker axes.

    first_segment: index in ``segments`` of the first marched segment (those before it are the
    wing's on-surface legs); points_T_m (n_steps + 1, n_f, 3), m: row 0 at the trailing edge,
    row k k steps downstream, line vortices in the generator's order (port to starboard at the
    trailing edge); gamma_m2ps (n_f,): each one's circulation, positive by the right-hand rule
    about the downstream direction -x.
    """

    first_segment: int
    points_T_m: np.ndarray
    gamma_m2ps: np.ndarray

    @property
    def n(self) -> int:
        return self.points_T_m.shape[1]


def _fail(table, problem):
    raise WakeTableError(f"wake table {table.source}: {problem}")


def line_vortices(table: WakeTable) -> LineVortices:
    """The marched line vortices of ``table``, read back from its segments by the generator's layout.

    :class:`~aarwake.runtime.table.WakeTableError` if meta lacks 'n_line_vortices' or 'n_steps'
    or the segments do not follow the layout.
    """
    meta = table.meta
    missing = [k for k in ("n_line_vortices", "n_steps") if k not in meta]
    if missing:
        _fail(
            table,
            f"meta lacks {', '.join(missing)}: the line vortices are read from the segment "
            "layout of 'aarwake regenerate' (meta 'segments_layout'), which this table does not record",
        )
    try:
        n_f, n_steps = int(meta["n_line_vortices"]), int(meta["n_steps"])
    except (TypeError, ValueError):
        _fail(table, "meta 'n_line_vortices' and 'n_steps' must be whole numbers")
    seg = np.asarray(table.segments_m, float)
    first = seg.shape[0] - n_f * (n_steps + 1)
    if n_f < 1 or n_steps < 1 or first < 0:
        _fail(
            table,
            f"{seg.shape[0]} segments, fewer than the layout in meta needs "
            f"({n_f} line vortices x ({n_steps} steps + 1 extension))",
        )
    rows = seg[first : first + n_steps * n_f].reshape(n_steps, n_f, 2, 3)
    if not np.allclose(rows[1:, :, 0], rows[:-1, :, 1], atol=1e-9):
        _fail(table, "the marched segments are not chained row by row as meta 'segments_layout' says")
    points = np.concatenate((rows[:, :, 0], rows[-1:, :, 1]), axis=0)
    gamma = np.asarray(table.gamma_m, float)[first : first + n_f] * table.V_ref_mps
    return LineVortices(first, points, gamma)
