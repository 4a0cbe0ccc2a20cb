"""Where the files shipped with aarwake are: the VC10 table, the aircraft files, the FMU slaves.

The one way of finding them. In a source checkout (``pip install -e .`` or run from the
checkout's root) ``wake_tables/`` and ``fmu_src/`` stand beside the package and are found
there first; an installed package carries them as the subpackages ``aarwake.wake_tables`` and
``aarwake.fmu_src`` (pyproject's package-dir), which a source ``aarwake/`` run from the root
shadows, so both places are looked in.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

__all__ = [
    "DEFAULT_TABLE_NAME",
    "WIDE_TABLE_NAME",
    "default_table_path",
    "wide_table_path",
    "aircraft_path",
    "default_tanker_path",
    "default_receiver_path",
    "fmu_source_path",
    "shipped_file",
]

#: file name of the shipped VC10 table inside ``wake_tables/``
DEFAULT_TABLE_NAME = "vc10_m0544_cl0335.npz"
#: the same wake on a grid wide enough for large receivers' lattices (to 1.5 tanker spans laterally)
WIDE_TABLE_NAME = "vc10_m0544_cl0335_wide.npz"
_CHECKOUT = Path(__file__).resolve().parent.parent


def shipped_file(folder: str, name: str) -> Path:
    """``folder/name`` of the source checkout if it is there, else of the installed ``aarwake.<folder>``."""
    path = _CHECKOUT / folder / name
    if path.is_file():
        return path
    return Path(str(files(f"aarwake.{folder}") / name))


def default_table_path() -> Path:
    """The shipped default table (VC10, M = 0.544, CL = 0.335)."""
    return shipped_file("wake_tables", DEFAULT_TABLE_NAME)


def wide_table_path() -> Path:
    """The shipped wide table: the default table's wake on a grid to 1.5 tanker spans laterally."""
    return shipped_file("wake_tables", WIDE_TABLE_NAME)


def aircraft_path(name: str) -> Path:
    """A shipped aircraft file, ``aarwake/aircraft/<name>`` (e.g. ``tornado.toml``)."""
    return Path(__file__).resolve().parent / "aircraft" / name


def default_tanker_path() -> Path:
    """The shipped VC10 file."""
    return aircraft_path("vc10.toml")


def default_receiver_path() -> Path:
    """The shipped Tornado file."""
    return aircraft_path("tornado.toml")


def fmu_source_path(name: str) -> Path:
    """A file of ``fmu_src/`` (an FMU's slave source, or a native source under ``native/``)."""
    return shipped_file("fmu_src", name)
