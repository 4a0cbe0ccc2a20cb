"""aarwake: the aerodynamic effect of a tanker's wake on a receiver in air-to-air refuelling.

The package is split by concern. Read it in this order to follow a receiver's position to the
rates it feels (position -> table -> transform -> rates), then how the tables are made, how
accurate the single-point model is, and how it is shipped:

What the FMU runs every step (numpy only, embedded in the FMU verbatim):

- :mod:`aarwake.runtime.table`         the wake-table file: load, validate, trilinear interpolation, atomic writes
- :mod:`aarwake.runtime.frames`        tanker axes T -> receiver axes R: L_RT and G_R = L G_T L^T, the note's eqs. (3), (4)
- :mod:`aarwake.runtime.single_point`  Etkin's equivalent rates P1w, P2w, Q_w, R1w, R2w and the single-point model

The vortex physics (numba):

- :mod:`aarwake.kernel`        smoothed straight-segment Biot-Savart kernel, velocity and analytic gradient
- :mod:`aarwake.lattice`       the vortex-lattice core (geometry files, panels, solve, loads) of tanker and receiver

Making a table (``aarwake regenerate``):

- :mod:`aarwake.tanker`        the tanker file, its flight condition and its wing's lattice solution
- :mod:`aarwake.tanker.rollup`        the free-wake roll-up of the tanker's trailing line vortices
- :mod:`aarwake.tanker.tablegen`      the table's grid from the computed wake, its sampling and accuracy report

How accurate the single-point model is (``aarwake study``):

- :mod:`aarwake.receiver`      the receiver's lattice in the wake: the exact and the single-point models
- :mod:`aarwake.receiver.trim`          pitch trim (lift = weight) in either model; the direct and the FMU sources
- :mod:`aarwake.receiver.study`         the note's Fig. 4, the |dCl| error map and the span-ratio study

Shipping and using it:

- :mod:`aarwake.fmus.build`           builds the FMI 2.0 co-simulation FMU from a table (pythonfmu) and runs it (fmpy)
- :mod:`aarwake.cli`           the ``aarwake`` command: regenerate, build-fmu, study, plot, info, demo
- :mod:`aarwake.plots`         PNG plots: the note's Fig. 1, the wake's cross-sections, Oyz contours, span loading, axes

Importing :mod:`aarwake` itself loads nothing heavy: the FMU embeds the numpy-only
modules above and must not pull in numba.
"""

__version__ = "0.1.0"
