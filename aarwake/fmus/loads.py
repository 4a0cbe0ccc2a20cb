"""Build the AARWakeLoads FMU: one receiver geometry file's lattice in a wake table.

:func:`build_loads_fmu` is what ``python build_fmu.py --receiver FILE`` and
``aarwake build-fmu --receiver FILE`` run:

1. the table is loaded and validated, and must give the flight condition (meta ``mach`` and
   ``rho_kgpm3``): the lattice's Prandtl-Glauert factor is the table's Mach number;
2. the receiver file is read and its lattice precomputed (:mod:`aarwake.receiver.loads_model`)
   into ``resources/receiver_lattice.npz``; a bad file fails here, naming it;
3. the runtime folder (every ``.py`` of :mod:`aarwake.runtime`), the table and its landmarks (for the
   distance outputs) are embedded as for the single-point FMU, and pythonfmu builds the FMU from
   ``fmu_src/aarwake_loads_slave.py`` (:func:`aarwake.fmus.build.embed_landmarks` and
   :func:`aarwake.fmus.build.package_fmu`, shared with the single-point FMU's build).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from ..runtime import variables as declared
from ..runtime.table import load_table
from ..shipped import default_table_path
from .build import FmuBuildError, embed_landmarks, package_fmu, stage_runtime_and_table, write_build_record

__all__ = ["LOADS_MODEL_NAME", "LOADS_VARIABLES", "RECEIVER_FILE", "default_loads_fmu_path", "build_loads_fmu"]

LOADS_MODEL_NAME = declared.LOADS_MODEL
LOADS_VARIABLES = declared.variables_of(LOADS_MODEL_NAME)
LOADS_SLAVE_MODULE = "aarwake_loads_slave"
RECEIVER_FILE = "receiver_lattice.npz"


def default_loads_fmu_path() -> Path:
    """``build/AARWakeLoads.fmu`` in the current directory."""
    return Path("build") / f"{LOADS_MODEL_NAME}.fmu"


def build_loads_fmu(receiver_path, table_path=None, output_path=None, *, quiet=True) -> Path:
    """Build the loads FMU of the receiver file ``receiver_path`` in a wake table; return the FMU's path.

    table_path: the ``.npz`` table to embed (default the shipped VC10 table); output_path: the FMU
    to write (default ``build/AARWakeLoads.fmu``), atomically.
    """
    from ..receiver.loads_model import write_receiver_resource
    from ..receiver.model import ReceiverError

    table_path = Path(default_table_path() if table_path is None else table_path)
    output_path = Path(default_loads_fmu_path() if output_path is None else output_path)
    if output_path.suffix != ".fmu":
        raise FmuBuildError(f"output path {output_path} must end in .fmu")
    receiver_path = Path(receiver_path)
    if not receiver_path.is_file():
        raise FmuBuildError(
            f"receiver file {receiver_path}: no such file (give a receiver geometry .toml, e.g. "
            "aarwake/aircraft/tornado.toml)"
        )
    loaded = load_table(table_path)
    for key in ("mach", "rho_kgpm3"):
        if key not in loaded.meta:
            raise FmuBuildError(
                f"wake table {table_path}: meta has no '{key}', which the loads FMU needs (the "
                "lattice's Mach number and the default density); regenerate the table"
            )
    with tempfile.TemporaryDirectory(prefix="aarwake_loads_fmu_") as work:
        work = Path(work)
        runtime_copy, embedded_table = stage_runtime_and_table(work, table_path)
        try:
            receiver_meta = write_receiver_resource(receiver_path, loaded, work / RECEIVER_FILE)
        except ReceiverError as exc:  # names the file and the field already
            raise FmuBuildError(str(exc)) from None
        info = write_build_record(
            work,
            table_path,
            loaded,
            LOADS_SLAVE_MODULE,
            receiver_source=str(Path(receiver_path).resolve()),
            receiver=receiver_meta,
        )
        package_fmu(
            work,
            LOADS_SLAVE_MODULE,
            LOADS_MODEL_NAME,
            [runtime_copy, embedded_table, work / RECEIVER_FILE, info] + embed_landmarks(loaded, work),
            LOADS_VARIABLES,
            loaded.meta,
            output_path,
        )
    if not quiet:
        print(
            f"wrote {output_path}: receiver {receiver_meta['name']} ({receiver_meta['panels']} panels, "
            f"{receiver_meta['points']} sample points) in {table_path} (Mach {receiver_meta['mach']:g})"
        )
    return output_path
