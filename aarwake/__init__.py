"""aarwake: the aerodynamic effect of a tanker's wake on a receiver in air-to-air refuelling.

The package is split by concern; read it in this order to follow a position to the rates:

- :mod:`aarwake.table`         the wake-table file: load, validate, interpolate (numpy only)
- :mod:`aarwake.frames`        tanker axes T -> receiver axes R, the note's eqs. (3) and (4) (numpy only)
- :mod:`aarwake.single_point`  Etkin's equivalent rates and the single-point model (numpy only)

The lattice side (numba) generates the tables and the "exact" receiver loads:

- :mod:`aarwake.kernel`        smoothed straight-segment Biot-Savart kernel, velocity and gradient

Importing :mod:`aarwake` itself loads nothing heavy: the FMU embeds the numpy-only
modules above and must not pull in numba.
"""

__version__ = "0.1.0"
