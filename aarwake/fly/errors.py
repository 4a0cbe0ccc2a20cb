"""The error of the ``fly`` package: :class:`FlyError`, one line that says what is wrong and how to fix it."""

from ..runtime.errors import AarwakeError

__all__ = ["FlyError"]


class FlyError(AarwakeError):
    """A flight cannot be set up or run: unknown aircraft, missing geometry, position off the table, no trim."""
