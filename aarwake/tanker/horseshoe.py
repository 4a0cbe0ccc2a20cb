"""A stand-in wake table: one smoothed horseshoe vortex, no roll-up, in seconds.

For the tests, the benchmarks and the examples when a quick table will do: its field is the
package's own kernel summed over three segments, so every check that compares the table with
the kernel holds on it, and it is sampled on the table generator's graded grid.
"""

from __future__ import annotations

import numpy as np

from .. import __version__
from ..files import save_table
from ..kernel import induced_velocity_gradient
from ..runtime.table import WakeTable
from .grid import graded_axis

__all__ = ["horseshoe_table"]


def horseshoe_table(
    path,
    spacing_m=1.5,
    *,
    core_spacing_m=0.25,
    growth=0.05,
    V_ref_mps=179.0,
    span_m=44.55,
    CL=0.335,
    area_m2=272.0,
    delta_m=0.45,
    x_range_m=(-60.0, -30.0),
    y_range_m=(-30.0, 30.0),
    z_range_m=(-10.0, 10.0),
):
    """Write a wake table of one smoothed horseshoe vortex (no roll-up) and return it.

    For tests, the benchmark and the examples while the shipped VC10 table is absent: the field
    is the package's kernel on three segments (bound vortex at the apex, trailing vortices at
    +-pi/4 of the semi-span, 5 spans long) of the circulation an elliptic wing of this CL
    would have, sampled around one span behind the tanker. The grid is the table generator's
    graded one: ``core_spacing_m`` within 1 m of the trailing vortices in y and z, growing by
    ``growth`` per metre away from them up to ``spacing_m`` (x is uniform at ``spacing_m``).
    """
    semi_m = np.pi / 4 * span_m / 2
    length_m = 5 * span_m
    gamma_mps = 2 * CL * V_ref_mps * area_m2 / (np.pi * span_m)
    segments_m = np.array(
        [
            [[-length_m, -semi_m, 0.0], [0.0, -semi_m, 0.0]],
            [[0.0, -semi_m, 0.0], [0.0, semi_m, 0.0]],
            [[0.0, semi_m, 0.0], [-length_m, semi_m, 0.0]],
        ]
    )
    gamma_m = np.full(3, gamma_mps / V_ref_mps)
    axes = [
        graded_axis(*x_range_m, [], core_spacing_m, growth, spacing_m),
        graded_axis(
            *y_range_m, [(-semi_m - 1, -semi_m + 1), (semi_m - 1, semi_m + 1)], core_spacing_m, growth, spacing_m
        ),
        graded_axis(*z_range_m, [(-1.0, 1.0)], core_spacing_m, growth, spacing_m),
    ]
    points = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    vel, grad = induced_velocity_gradient(points, segments_m, gamma_m, delta_m)
    shape = tuple(len(a) for a in axes)
    result = WakeTable(
        x_m=axes[0],
        y_m=axes[1],
        z_m=axes[2],
        vel=vel.reshape(shape + (3,)),
        grad=grad.reshape(shape + (3, 3)),
        segments_m=segments_m,
        gamma_m=gamma_m,
        meta={
            "tanker": "horseshoe stand-in (not the VC10 table)",
            "V_ref_mps": V_ref_mps,
            "span_m": span_m,
            "area_m2": area_m2,
            "CL": CL,
            "delta_m": delta_m,
            "generator": f"aarwake.tanker.horseshoe {__version__}",
            "settings": {"spacing_m": spacing_m, "core_spacing_m": core_spacing_m, "growth": growth},
        },
        source=str(path),
    )
    save_table(result, path)
    return result
