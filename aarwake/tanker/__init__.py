"""The tanker and its wake: the tanker file, its wing's lattice solution, the roll-up, the table.

- :mod:`.model`     the tanker file (planform, flight condition) and its wing's lattice solution
- :mod:`.rollup`    the free-wake roll-up of the wing's trailing line vortices
- :mod:`.settings`  the tanker file's [wake] and [grid] settings, read and checked
- :mod:`.tablegen`  the table's grid from the computed wake, its sampling and accuracy report
- :mod:`.layout`    the generator's segment layout, read back from a table (line vortices, rows)
- :mod:`.landmarks` the wake's landmarks through the compiled kernel, for the generator and the FMU build
- :mod:`.horseshoe` a stand-in table of one horseshoe vortex, for tests, benchmarks and examples

``aarwake regenerate`` runs :func:`aarwake.tanker.tablegen.regenerate`.
"""
