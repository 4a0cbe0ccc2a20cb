"""The one check of known keys: every table of a tanker or receiver file, and every ``--set``.

A setting the program does not know is refused, never ignored: a misspelt ``flight.cl`` would
otherwise leave the default CL in force while the table's meta records the override. Every
reader of the project's TOML files (the lattice core's geometry reader, the tanker's planform
and flight, the table generator's ``[wake]`` and ``[grid]``, the receiver's extras) and the
command line's overrides call :func:`check_keys` with the keys it knows, so the message is the
same everywhere: the file, the key, the keys known there and the closest match.
"""

from __future__ import annotations

import difflib

__all__ = ["check_keys", "closest"]


def closest(key, known):
    """The known key nearest to ``key`` (difflib, case-insensitive first), or None if none is near."""
    known = list(known)
    by_case = [k for k in known if k.lower() == str(key).lower()]
    if by_case:
        return by_case[0]
    lowered = {k.lower(): k for k in known}
    match = difflib.get_close_matches(str(key).lower(), list(lowered), n=1, cutoff=0.6)
    return lowered[match[0]] if match else None


def check_keys(table, known, where, error, what="field"):
    """Raise ``error`` if ``table`` (a dict) has a key outside ``known``.

    ``where`` names the file and table (e.g. ``"tanker file vc10.toml: [flight]"``), ``what``
    the kind of key ("field", or "table" for a file's top-level sections). The message names the
    first unknown key, the closest known one ("did you mean 'CL'?"), every known key, and the fix.
    """
    known = list(known)
    unknown = [k for k in table if k not in known]
    if not unknown:
        return
    key = unknown[0]
    if what == "table" and not isinstance(table[key], (dict, list)):
        # a field written above the first [table] header belongs to no table
        raise error(
            f"{where}: field '{key}' stands outside any table (above the first [table] header); move it "
            f"into its table, one of: {', '.join(known)}"
        )
    near = closest(key, known)
    hint = f"did you mean '{near}'? " if near is not None else ""
    others = f" (also unknown: {', '.join(repr(k) for k in unknown[1:])})" if len(unknown) > 1 else ""
    label = f"[{key}]" if what == "table" else f"'{key}'"
    raise error(
        f"{where}: unknown {what} {label}{others}; {hint}known {what}s: {', '.join(known)}; "
        "a setting that is not known would be ignored, so it is refused: correct or remove it"
    )
