"""The note a regeneration prints while its numba kernels compile (a cold cache), so that its
progress bars do not seem to sit still."""

from __future__ import annotations

import sys

__all__ = ["announce_compilation"]


def _cold_kernels():
    """The numba kernels of a regeneration that have no usable cached machine code (names), and the
    cache folder; a numba that hides its cache's layout gives (None, None): unknown."""
    from .. import kernel
    from .accuracy import _min_distance  # the accuracy report's kernel, also compiled by a regeneration

    try:
        cold, folder = [], None
        for disp in (
            kernel.influence_matrix,
            kernel.row_segment_velocity,
            kernel.segment_velocity,
            kernel.segment_velocity_gradient,
            _min_distance,
        ):
            cache_file = disp._cache._cache_file
            folder = folder or cache_file._cache_path
            # an index whose source stamp no longer matches loads as empty: that is cold too
            if not cache_file._load_index():
                cold.append(disp.__name__)
        return cold, folder
    except Exception:  # noqa: BLE001 - numba's private cache API moved: say so less precisely
        return None, None


def announce_compilation(stream=None):
    """Say on stderr that the numba kernels are being compiled, when their cache is cold.

    A first run (or a new numba, or NUMBA_CACHE_DIR pointing elsewhere) compiles them before its
    first steps, which adds tens of seconds to a run (docs/tanker_wake.md, "Speed"); without a
    word the progress bars would sit still. Returns the names of the cold kernels (None: unknown).
    """
    stream = sys.stderr if stream is None else stream
    cold, folder = _cold_kernels()
    if cold is None:
        print(
            "compiling the numba kernels if this is the first run (their code is cached afterwards)...",
            file=stream,
            flush=True,
        )
    elif cold:
        print(
            f"compiling the numba kernels (first run only; cached afterwards in {folder}): "
            f"{', '.join(cold)}; the first steps wait for it...",
            file=stream,
            flush=True,
        )
    return cold
