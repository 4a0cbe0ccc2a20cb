"""The one base of every error aarwake reports to a user: :class:`AarwakeError`. No imports.

It lives in the runtime, the innermost room, so that the FMU's embedded code and the whole
package raise the same family; :mod:`aarwake.errors` re-exports it with the package's
subclasses. ``aarwake``'s command line turns an :class:`AarwakeError` into one line on stderr
and exit status 2; any other exception is a bug and keeps its traceback.
"""

__all__ = ["AarwakeError"]


class AarwakeError(ValueError):
    """A user's input (a file, a setting, a value) cannot be used; the message says why and how to fix it.

    A subclass of ValueError, so that code written against the earlier classes (each a
    ValueError or a RuntimeError) and ``except ValueError`` keep working for input errors.
    """
