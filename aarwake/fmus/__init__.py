"""Building and running the FMUs: the pythonfmu builder, the model description, the drivers.

- :mod:`.build`  builds the AARWake FMI 2.0 co-simulation FMU from a table (pythonfmu) and completes
  its model description from :mod:`aarwake.runtime.variables`

The FMUs' variables are declared once, in :mod:`aarwake.runtime.variables`; their slaves are
under ``fmu_src/``.
"""
