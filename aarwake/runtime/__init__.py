"""What a Python FMU embeds, numpy only: the table, the frames transform, the single-point model.

Read in this order (position -> table -> transform -> rates):

- :mod:`.table`         the wake-table file: load, validate, trilinear interpolation
- :mod:`.frames`        tanker axes T -> receiver axes R: L_RT and G_R = L G_T L^T, the note's eqs. (3), (4)
- :mod:`.single_point`  Etkin's equivalent rates P1w, P2w, Q_w, R1w, R2w and the single-point model
- :mod:`.variables`     each FMU's variables, declared once
- :mod:`.naming`        a table's file name and the condition it states (the default name, its check)
- :mod:`.errors`        the one error base, :class:`AarwakeError`

These modules import numpy, the standard library and each other, nothing else: the build copies
this folder verbatim into the FMU, and the C FMU mirrors it. A test holds it to that.
"""
