#!/usr/bin/env python
"""Build the AARWake FMI 2.0 co-simulation FMU: ``python build_fmu.py [--table PATH] [-o PATH]``.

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
    parser.add_argument("-o", "--output", type=Path, default=default_fmu_path(), metavar="PATH",
                        help=f"FMU file to write (default: {default_fmu_path()})")
    parser.add_argument("--force", action="store_true",
                        help="replace the output FMU if it exists (files under build/ are build outputs and are "
                        "replaced without it)")
    args = parser.parse_args(argv)
    from aarwake.errors import UsageError
    from aarwake.files import refuse_existing

    try:
        refuse_existing([args.output], args.force)
        build_fmu(args.table, args.output, quiet=False)
    except (WakeTableError, FmuBuildError, UsageError) as exc:
        print(f"build_fmu.py: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
