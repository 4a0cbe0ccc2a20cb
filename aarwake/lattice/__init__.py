"""Vortex-lattice core shared by the tanker and the receiver models.

Split by concern, as VortexLattice.jl is:

- :mod:`.geometry`  sections, surfaces and aircraft, and the TOML file that holds them
- :mod:`.panels`    the lattice of horseshoe vortices built from the surfaces (body axes)
- :mod:`.system`    onset velocities, the influence matrix with Prandtl-Glauert, the solve
- :mod:`.forces`    Kutta-Joukowski loads on the on-surface vortex legs, coefficients
- :mod:`.stability` stability-axis derivatives by central differences of the solved lattice

Body axes throughout: x forward, y starboard, z down, metres; geometry files use AVL's
axes (x aft, y starboard, z up) and are converted on reading the lattice.
"""

from .geometry import Aircraft, GeometryError, Section, Surface, load_aircraft
from .panels import Lattice, build_lattice
from .system import SolvedLattice, freestream_onset, rotation_onset, solve_circulation, LatticeSystem
from .forces import Loads, batch_loads, compute_loads, stability_coefficients

__all__ = [
    "Aircraft",
    "GeometryError",
    "Section",
    "Surface",
    "load_aircraft",
    "Lattice",
    "build_lattice",
    "LatticeSystem",
    "SolvedLattice",
    "freestream_onset",
    "rotation_onset",
    "solve_circulation",
    "Loads",
    "batch_loads",
    "compute_loads",
    "stability_coefficients",
]
