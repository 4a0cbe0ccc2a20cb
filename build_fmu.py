#!/usr/bin/env python
"""Build an aarwake FMU: ``python build_fmu.py [--table PATH] [--native | --receiver FILE] [-o PATH]``.

The design card's build command, a thin wrapper of ``aarwake build-fmu`` (:mod:`aarwake.cli`): the
same options, the same messages, the same exit status (0 built, 2 a user error). Without
options it builds ``build/AARWake.fmu``, the single-point FMU, from the shipped table;
``--native`` builds the C FMU ``build/AARWakeNative.fmu``, ``--receiver FILE`` the receiver-loads
FMU ``build/AARWakeLoads.fmu``. docs/fmu.md describes them.
"""

from __future__ import annotations

import sys


def main(argv=None) -> int:
    from aarwake.cli import main as aarwake_main

    return aarwake_main(["build-fmu", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    sys.exit(main())
