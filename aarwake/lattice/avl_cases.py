"""The AVL reference cases of docs/conventions.md, as data, and a comparison table.

AVL 3.x results as pinned in VortexLattice.jl's public test suite: one chordwise panel,
uniform spacing, finite core off; stability-axis forces and derivatives about Xref. The
geometries are in AVL's axes (x aft, y starboard, z up), the frame of aarwake's geometry
files. ``aarwake lattice-check`` prints the comparison that docs/lattice.md shows (:func:`comparison_table`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["SIMPLE_WING", "WING_TAIL_FIN", "AVL_REFERENCE", "comparison_rows"]

SIMPLE_WING = {
    "aircraft": {
        "name": "simple wing",
        "S_ref_m2": 30.0,
        "c_ref_m": 2.0,
        "b_ref_m": 15.0,
        "ref_point_m": [0.5, 0.0, 0.0],
    },
    "surfaces": [
        {
            "name": "wing",
            "kind": "wing",
            "n_span": 12,
            "n_chord": 1,
            "mirror": True,
            "sections": [
                {"le_m": [0.0, 0.0, 0.0], "chord_m": 2.2, "incidence_deg": 2.0},
                {"le_m": [0.4, 7.5, 0.0], "chord_m": 1.8, "incidence_deg": 2.0},
            ],
        }
    ],
}

WING_TAIL_FIN = {
    "aircraft": {
        "name": "wing, tailplane and fin",
        "S_ref_m2": 9.0,
        "c_ref_m": 0.9,
        "b_ref_m": 10.0,
        "ref_point_m": [0.5, 0.0, 0.0],
    },
    "surfaces": [
        {
            "name": "wing",
            "kind": "wing",
            "n_span": 12,
            "n_chord": 1,
            "mirror": True,
            "sections": [
                {"le_m": [0.0, 0.0, 0.0], "chord_m": 1.0, "incidence_deg": 2.0},
                {"le_m": [0.2, 5.0, 1.0], "chord_m": 0.6, "incidence_deg": 2.0},
            ],
        },
        {
            "name": "tailplane",
            "kind": "tailplane",
            "n_span": 6,
            "n_chord": 1,
            "mirror": True,
            "sections": [{"le_m": [4.0, 0.0, 0.0], "chord_m": 0.7}, {"le_m": [4.14, 1.25, 0.0], "chord_m": 0.42}],
        },
        {
            "name": "fin",
            "kind": "fin",
            "n_span": 5,
            "n_chord": 1,
            "mirror": False,
            "sections": [{"le_m": [4.0, 0.0, 0.0], "chord_m": 0.7}, {"le_m": [4.14, 0.0, 1.0], "chord_m": 0.42}],
        },
    ],
}

#: (case, condition, quantity) -> AVL value; alpha and beta in degrees
AVL_REFERENCE = {
    ("simple wing", "alpha 1", "CL"): 0.24324,
    ("simple wing", "alpha 1", "CD"): 0.00243,
    ("simple wing", "alpha 1", "Cm"): -0.02252,
    ("simple wing", "alpha 1", "CLa"): 4.638,
    ("simple wing", "alpha 1", "Cma"): -0.4292,
    ("simple wing", "alpha 1", "Clb"): -0.02575,
    ("simple wing", "alpha 1", "Clp"): -0.5187,
    ("simple wing", "alpha 1", "Clr"): 0.06424,
    ("simple wing", "alpha 1", "Cmq"): -0.5171,
    ("simple wing", "alpha 1", "Cnp"): -0.01985,
    ("simple wing", "alpha 1", "Cnr"): -0.000898,
    ("simple wing", "alpha 1, beta 15", "CL"): 0.22695,
    ("simple wing", "alpha 1, beta 15", "Cl"): -0.00644,
    ("simple wing", "alpha 1, beta 15", "Cn"): 0.00012,
    ("wing, tailplane and fin", "alpha 5", "CL"): 0.60408,
    ("wing, tailplane and fin", "alpha 5", "CD"): 0.01058,
    ("wing, tailplane and fin", "alpha 5", "Cm"): -0.02778,
}


def computed_values():
    """The same quantities computed by aarwake's lattice: {(case, condition, quantity): value}."""
    from .geometry import aircraft_from_dict
    from .panels import build_lattice
    from .stability import flight_coefficients, stability_derivatives
    from .system import LatticeSystem

    out = {}
    sw = aircraft_from_dict(SIMPLE_WING)
    sys_sw = LatticeSystem(build_lattice(sw.surfaces))
    c = flight_coefficients(sys_sw, sw, np.radians(1.0))
    d = stability_derivatives(sys_sw, sw, np.radians(1.0))
    cb = flight_coefficients(sys_sw, sw, np.radians(1.0), np.radians(15.0))
    wtf = aircraft_from_dict(WING_TAIL_FIN)
    c5 = flight_coefficients(LatticeSystem(build_lattice(wtf.surfaces)), wtf, np.radians(5.0))
    for case, cond, q in AVL_REFERENCE:
        if case == "simple wing" and cond == "alpha 1":
            out[(case, cond, q)] = c[q] if q in c else d[q]
        elif case == "simple wing":
            out[(case, cond, q)] = cb[q]
        else:
            out[(case, cond, q)] = c5[q]
    return out


def comparison_rows():
    """Rows (case, condition, quantity, AVL, aarwake, relative difference)."""
    ours = computed_values()
    return [
        (case, cond, q, avl, ours[(case, cond, q)], ours[(case, cond, q)] / avl - 1.0)
        for (case, cond, q), avl in AVL_REFERENCE.items()
    ]


def comparison_table() -> str:
    """The comparison as the Markdown table docs/lattice.md shows."""
    lines = ["| case | condition | quantity | AVL | aarwake | difference |", "| --- | --- | --- | ---: | ---: | ---: |"]
    for case, cond, q, avl, ours, rel in comparison_rows():
        lines.append(f"| {case} | {cond} | {q} | {avl:.5g} | {ours:.5g} | {100 * rel:+.2f} % |")
    return "\n".join(lines)
