"""The tanker and its wake: the tanker file, its wing's lattice solution, the roll-up, the table.

- :mod:`.model`     the tanker file (planform, flight condition) and its wing's lattice solution
- :mod:`.rollup`    the free-wake roll-up of the wing's trailing line vortices
- :mod:`.settings`  the tanker file's [wake] and [grid] settings, read and checked
- :mod:`.tablegen`  a regeneration's stages in order: tanker file -> lattice -> roll-up -> grid -> table file
- :mod:`.cost`      the cost of a regeneration counted from its settings, and the refusal of a runaway
- :mod:`.grid`      the table's grid, refined where the computed wake is
- :mod:`.sampling`  the kernel's velocity and gradient at the grid's nodes
- :mod:`.accuracy`  the table's accuracy report against the direct kernel sum
- :mod:`.progress`  progress bars and the note that the numba kernels compile
- :mod:`.layout`    the generator's segment layout, read back from a table (line vortices, rows)
- :mod:`.landmarks` the wake's landmarks through the compiled kernel, for the generator and the FMU build
- :mod:`.horseshoe` a stand-in table of one horseshoe vortex, for tests, benchmarks and examples

``aarwake regenerate`` runs :func:`aarwake.tanker.tablegen.regenerate`.
"""
