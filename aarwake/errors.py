"""Every error aarwake reports to a user: :class:`AarwakeError` and its subclasses, in one place.

``aarwake``'s command line catches :class:`AarwakeError` alone: it prints the message (which
names the file, the field and the fix) on one line and exits with status 2. Any other
exception is a bug and keeps its traceback. The base and the table's error live in the
numpy-only runtime (the FMU embeds them); the rest are defined here.
"""

from __future__ import annotations

from .runtime.errors import AarwakeError
from .runtime.table import WakeTableError

__all__ = [
    "AarwakeError",
    "WakeTableError",
    "GeometryError",
    "TankerError",
    "LatticeTooLargeError",
    "ReceiverError",
    "TrimError",
    "StudyError",
    "PlotError",
    "FmuBuildError",
    "FlyError",
    "UsageError",
]


class GeometryError(AarwakeError):
    """An aircraft geometry file (or dict) has a missing, unknown or impossible field."""


class TankerError(GeometryError):
    """A tanker file has a missing or impossible field (the message names the field and file)."""


class LatticeTooLargeError(GeometryError):
    """A lattice would need more memory than the limit allows (the message says how much and why)."""


class ReceiverError(AarwakeError):
    """A receiver file or a receiver model setting cannot be used."""


class TrimError(AarwakeError):
    """The receiver cannot be trimmed at a position (the message says where and why)."""


class StudyError(AarwakeError):
    """A setting of the accuracy study cannot be used."""


class PlotError(AarwakeError):
    """A plot cannot be drawn with the settings given (a station outside the table, an unknown plot)."""


class FmuBuildError(AarwakeError):
    """The FMU could not be built (the message says what is wrong and how to fix it)."""


class FlyError(AarwakeError):
    """A flight cannot be set up or run: unknown aircraft, missing geometry, position off the table, no trim."""


class UsageError(AarwakeError):
    """A command-line argument cannot be used (the message names the option and the fix)."""
