#!/usr/bin/env python
"""Build the AARWake FMI 2.0 co-simulation FMU: ``python build_fmu.py [--native] [--table PATH] [-o PATH]``.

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
    parser.add_argument("-o", "--output", type=Path, default=None, metavar="PATH",
                        help=f"FMU file to write (default: {default_fmu_path()}, with --native "
                             "build/AARWakeNative.fmu)")
    parser.add_argument("--native", action="store_true",
                        help="build the native C FMU (AARWakeNative, no Python in the host; needs $CC or cc)")
    args = parser.parse_args(argv)
    try:
        if args.native:
            from aarwake.fmus.native import build_native_fmu

            build_native_fmu(args.table, args.output, quiet=False)
        else:
            build_fmu(args.table if args.table is not None else default_table_path(),
                      args.output if args.output is not None else default_fmu_path(), quiet=False)
    except (WakeTableError, FmuBuildError) as exc:
        print(f"build_fmu.py: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
