"""The receiver in the wake: its lattice, the wake models, trim, and the accuracy study.

- :mod:`.model`  the receiver's lattice in the wake: the exact and the single-point models
- :mod:`.trim`   pitch trim (lift = weight) in either model; the direct and the FMU sources
- :mod:`.study`  the note's Fig. 4, the |dCl| error map and the span-ratio study

``aarwake study`` runs :func:`aarwake.receiver.study.run_study`.
"""
