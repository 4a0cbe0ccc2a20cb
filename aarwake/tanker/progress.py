"""The progress bars a regeneration shows while it works (tqdm on stderr)."""

from __future__ import annotations

import sys

__all__ = ["bar"]


def bar(total, desc, progress):
    """A tqdm bar on stderr of ``total`` items, or None without ``progress``."""
    if not progress:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="", leave=False, file=sys.stderr)
