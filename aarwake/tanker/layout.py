"""The generator's segment layout: the marched wake's chained rows for the row kernel.

The line vortices themselves are read back by :func:`aarwake.runtime.layout.line_vortices`
(numpy only, the FMU's runtime needs it for the wake's landmarks), re-exported here for the
generator's side; :func:`row_layout` adds the check that the rows are exactly chained, which the
row kernel relies on.
"""

from __future__ import annotations

from ..kernel import segment_rows
from ..runtime.layout import LineVortices, line_vortices
from ..runtime.table import WakeTable, WakeTableError

__all__ = ["LineVortices", "line_vortices", "row_layout"]


def row_layout(table: WakeTable):
    """(first, n_rows, n_f) of the marched wake's chained rows in ``table.segments_m`` (the ``rows``
    argument of :func:`aarwake.kernel.induced_velocity`), or None for a table whose meta does
    not record the layout or whose segments do not follow it (then every segment goes
    through the general kernel)."""
    try:
        lines = line_vortices(table)
        layout = (lines.first_segment, lines.points_T_m.shape[0] - 1, lines.n)
        segment_rows(table.segments_m, table.gamma_m, *layout)  # chained exactly, gamma constant
    except (WakeTableError, ValueError):
        return None
    return layout
