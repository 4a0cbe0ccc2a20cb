"""``aarwake lattice-check``: the vortex-lattice core against AVL's reference numbers."""

from __future__ import annotations

HELP = "the vortex-lattice core against AVL's reference numbers"


def add_parser(sub):
    p = sub.add_parser(
        "lattice-check",
        help=HELP,
        description="Solve the AVL reference cases pinned in VortexLattice.jl's tests (a simple "
        "wing; wing, tailplane and fin) on the lattice core and print the comparison table "
        "of docs/lattice.md.",
    )
    p.set_defaults(func=run)


def run(args):
    from ..lattice.avl_cases import comparison_table  # numba

    print(comparison_table())
    return 0
