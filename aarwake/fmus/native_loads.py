"""Build the native (C) receiver-loads FMU, ``AARWakeLoadsNative.fmu``.

:func:`build_native_loads_fmu` is what ``python build_fmu.py --native --receiver FILE`` runs:

1. the table is loaded and validated and must state the flight condition (meta ``mach`` and
   ``rho_kgpm3``), as for the pythonfmu loads FMU (:mod:`aarwake.fmus.loads`);
2. the receiver file's lattice is precomputed at the table's Mach number
   (:mod:`aarwake.receiver.loads_model`, the arrays :mod:`aarwake.runtime.loads` steps with) and
   written as ``resources/receiver_lattice.awl`` (:mod:`aarwake.fmus.awl`, with its CRC-32); the
   table as ``resources/wake_table.awt`` with its landmarks (:mod:`aarwake.fmus.awt`, the
   single-point native FMU's form and reader);
3. the C sources (fmu_src/native/: the table reader, aarwake_loads_model.c, the FMI glue) and the
   generated headers (variables from :mod:`aarwake.runtime.variables`, the two file layouts) go
   into ``sources/`` and are built with the project's CMake (:mod:`aarwake.fmus.cbuild`).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from ..errors import FmuBuildError
from ..files import atomic_output
from ..runtime import variables as declared
from ..runtime.table import load_table
from ..shipped import default_table_path, fmu_source_path
from .awl import LATTICE_LAYOUT_HEADER, lattice_bytes
from .awl import layout_header as lattice_layout_header
from .awt import LAYOUT_HEADER, landmark_section, layout_header, table_bytes

__all__ = [
    "LOADS_NATIVE_MODEL_IDENTIFIER",
    "EMBEDDED_LATTICE_FILE",
    "MODEL_SOURCES",
    "default_native_loads_fmu_path",
    "lattice_resource",
    "write_lattice_resource",
    "stage_model_sources",
    "build_native_loads_fmu",
]

LOADS_NATIVE_MODEL_IDENTIFIER = "AARWakeLoadsNative"
EMBEDDED_LATTICE_FILE = "receiver_lattice.awl"
#: the model's C sources without FMI (the table reader and the loads step), in fmu_src/native/
MODEL_SOURCES = (
    "aarwake_model.c",
    "aarwake_model.h",
    "aarwake_landmarks.c",
    "aarwake_file.c",
    "aarwake_file.h",
    "aarwake_loads_model_lattice.c",
    "aarwake_loads_model_lattice.h",
    "aarwake_loads_model_read.c",
)


def default_native_loads_fmu_path(fmi_version: int = 2) -> Path:
    """``build/AARWakeLoadsNative.fmu`` in the current directory (FMI 3.0: ``build/fmi3/AARWakeLoadsNative.fmu``)."""
    folder = Path("build") if fmi_version == 2 else Path("build") / f"fmi{fmi_version}"
    return folder / f"{LOADS_NATIVE_MODEL_IDENTIFIER}.fmu"


def _checked_table(table_path):
    table = load_table(table_path)
    for key in ("mach", "rho_kgpm3"):
        if key not in table.meta:
            raise FmuBuildError(
                f"wake table {table_path}: meta has no '{key}', which the loads FMU needs (the "
                "lattice's Mach number and the default density); regenerate the table"
            )
    return table


def lattice_resource(receiver_path, table):
    """(the ``.awl`` bytes, the meta) of the receiver file ``receiver_path`` at ``table``'s Mach number."""
    from ..receiver.loads_model import receiver_arrays
    from ..receiver.model import Receiver, ReceiverError, flight_condition
    from ..runtime.loads import receiver_from_arrays

    receiver_path = Path(receiver_path)
    if not receiver_path.is_file():
        raise FmuBuildError(
            f"receiver file {receiver_path}: no such file (give a receiver geometry .toml, e.g. "
            "aarwake/aircraft/tornado.toml)"
        )
    try:
        receiver = Receiver.from_file(receiver_path, flight_condition(table).mach)
    except ReceiverError as exc:  # names the file and the field already
        raise FmuBuildError(str(exc)) from None
    arrays, meta = receiver_arrays(receiver, receiver_path.name)
    meta["table_mach"] = float(table.meta["mach"])
    lattice = receiver_from_arrays(arrays, json.loads(json.dumps(meta)), receiver_path)
    return lattice_bytes(lattice), meta


def write_lattice_resource(receiver_path, table, path) -> dict:
    """Write the ``.awl`` resource of ``receiver_path`` in ``table`` atomically; return its meta."""
    data, meta = lattice_resource(receiver_path, table)
    with atomic_output(Path(path)) as fh:
        fh.write(data)
    return meta


def stage_model_sources(folder, table, variables_header_text: str) -> Path:
    """The model's C sources (:data:`MODEL_SOURCES`) and generated headers (the variables header
    ``variables_header_text``, the two layouts) copied into ``folder``; returns it."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    native = fmu_source_path("native/aarwake_model.c").parent
    for name in MODEL_SOURCES:
        shutil.copy2(native / name, folder / name)
    (folder / "aarwake_native_variables.h").write_text(variables_header_text)
    (folder / LAYOUT_HEADER).write_text(layout_header())
    (folder / LATTICE_LAYOUT_HEADER).write_text(lattice_layout_header())
    return folder


def loads_variables():
    """The loads FMU's declared variables (the pythonfmu ``AARWakeLoads``'s)."""
    return declared.variables_of(declared.LOADS_MODEL)


_DESCRIPTION = (
    "Tanker wake for air-to-air refuelling: the increments of the receiver's aerodynamic force and moment from "
    "its vortex lattice in a tabulated free wake (aarwake; native C, no Python); add them to your own "
    "aerodynamics and apply no single-point wake velocity or rates on top"
)


def build_native_loads_fmu(
    receiver_path, table_path=None, output_path=None, *, quiet=True, cmake=None, fmi_version: int = 2
) -> Path:
    """Build ``AARWakeLoadsNative.fmu`` for the receiver file ``receiver_path`` in a ``.npz`` wake table.

    table_path: default the shipped table; output_path: default :func:`default_native_loads_fmu_path`
    (written atomically); cmake, fmi_version (2 or 3): as :func:`aarwake.fmus.native.build_native_fmu`.
    A bad table or receiver file, a missing compiler or a compile error raises and leaves the output
    as it was.
    """
    from .native import EMBEDDED_TABLE_FILE, package_native_fmu

    table_path = Path(default_table_path() if table_path is None else table_path)
    output_path = Path(default_native_loads_fmu_path(fmi_version) if output_path is None else output_path)
    if output_path.suffix != ".fmu":
        raise FmuBuildError(f"output path {output_path} must end in .fmu")
    table = _checked_table(table_path)
    lattice_data, receiver_meta = lattice_resource(receiver_path, table)
    package_native_fmu(
        model="loads",
        model_identifier=LOADS_NATIVE_MODEL_IDENTIFIER,
        variables=loads_variables(),
        meta=table.meta,
        table_source=table_path,
        resources=[
            (EMBEDDED_TABLE_FILE, table_bytes(table, *landmark_section(table))),
            (EMBEDDED_LATTICE_FILE, lattice_data),
        ],
        output_path=output_path,
        description=f"{_DESCRIPTION}. Receiver: {receiver_meta.get('name', '?')} "
        f"({receiver_meta.get('aircraft_file', '?')}, {receiver_meta['panels']} panels)",
        fmi_version=fmi_version,
        cmake=cmake,
        generated=[(LATTICE_LAYOUT_HEADER, lattice_layout_header())],
    )
    if not quiet:
        print(
            f"wrote {output_path}: receiver {receiver_meta['name']} ({receiver_meta['panels']} panels, "
            f"{receiver_meta['points']} sample points) in {table_path} (native C, FMI {fmi_version}.0, "
            f"Mach {receiver_meta['mach']:g})"
        )
    return output_path
