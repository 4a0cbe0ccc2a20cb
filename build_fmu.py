#!/usr/bin/env python
"""Build the AARWake FMI 2.0 co-simulation FMU: ``python build_fmu.py [--table PATH] [-o PATH]``.

``--receiver FILE`` builds the receiver-loads FMU AARWakeLoads instead (:func:`aarwake.fmus.loads.build_loads_fmu`).

A thin command line over :func:`aarwake.fmus.build_fmu`; docs/fmu.md describes the FMU.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def main(argv=None) -> int:
    from aarwake.fmus.build import FmuBuildError, build_fmu, default_fmu_path
    from aarwake.runtime.table import WakeTableError
    from aarwake.shipped import default_table_path

    parser = argparse.ArgumentParser(
        description="Build the AARWake FMU (FMI 2.0 co-simulation, pythonfmu) from a wake table.")
    parser.add_argument("--table", type=Path, default=None, metavar="PATH",
                        help=f"wake table (.npz) to embed (default: the shipped {default_table_path().name})")
    parser.add_argument("--receiver", type=Path, default=None, metavar="FILE",
                        help="build the receiver-loads FMU AARWakeLoads for this receiver geometry file (.toml) "
                        "instead (default output build/AARWakeLoads.fmu)")
    parser.add_argument("-o", "--output", type=Path, default=None, metavar="PATH",
                        help=f"FMU file to write (default: {default_fmu_path()})")
    args = parser.parse_args(argv)
    from aarwake.lattice.geometry import GeometryError

    try:
        if args.receiver is not None:
            from aarwake.fmus.loads import build_loads_fmu

            build_loads_fmu(args.receiver, args.table, args.output, quiet=False)
        else:
            build_fmu(args.table, args.output or default_fmu_path(), quiet=False)
    except (WakeTableError, FmuBuildError, GeometryError) as exc:
        print(f"build_fmu.py: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
