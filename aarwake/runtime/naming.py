"""A wake table's file name and the flight condition it states: the naming rule and its check.

The rule (``aarwake regenerate`` without ``-o``): ``<tanker file stem>_m<MMMM>_cl<CCCC>.npz``,
MMMM and CCCC the Mach number and the lift coefficient times 1000, rounded, four digits; the
shipped VC10 table at M 0.544, CL 0.335 is ``vc10_m0544_cl0335.npz`` (and ``aarwake export-table``
makes ``vc10_m0544_cl0335.awt`` of it: the rule reads either suffix). A name that states a
condition other than the table's meta would tell its user the wrong Mach or CL, so ``aarwake
info`` and the FMU warn about it (:func:`name_disagreement`). No import beyond the standard
library: the FMU embeds this file.
"""

from __future__ import annotations

import re

__all__ = ["table_file_name", "condition_in_name", "name_disagreement"]

#: the condition at the name's end, before a table suffix (.npz, or the native FMU's .awt) or none
_CONDITION = re.compile(r"_m(\d{4})_cl(\d{4})(?:\.npz|\.awt)?$", re.IGNORECASE)


def table_file_name(tanker_stem, mach, CL) -> str:
    """``<stem>_m<1000 M>_cl<1000 CL>.npz`` (four digits each, rounded): the default table name."""
    return f"{tanker_stem}_m{round(1000 * float(mach)):04d}_cl{round(1000 * float(CL)):04d}.npz"


def condition_in_name(file_name):
    """(Mach, CL) stated by a file name that follows the rule, or None if it states none."""
    match = _CONDITION.search(str(file_name))
    if match is None:
        return None
    return int(match.group(1)) / 1000.0, int(match.group(2)) / 1000.0


def name_disagreement(file_name, meta):
    """A sentence saying how ``file_name``'s condition differs from ``meta``'s Mach and CL, or None.

    None when the name states no condition, or meta lacks the numbers, or they agree to the
    name's three decimals.
    """
    stated = condition_in_name(file_name)
    if stated is None:
        return None
    try:
        mach, CL = float(meta["mach"]), float(meta["CL"])
    except (KeyError, TypeError, ValueError):
        return None
    if round(1000 * mach) == round(1000 * stated[0]) and round(1000 * CL) == round(1000 * stated[1]):
        return None
    return (
        f"its file name {file_name} says M {stated[0]:.3f}, CL {stated[1]:.3f}, but the table was made at "
        f"M {mach:.4g}, CL {CL:.4g} (its meta): the name is wrong, the numbers are the meta's; rename the "
        "file or regenerate it"
    )
