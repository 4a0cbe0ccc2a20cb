"""Writing files: atomically (a complete file or none), and the wake table's ``.npz``.

Every file the package writes goes through :func:`atomic_output`, so that a reader, or a
command that is interrupted, never sees a part of a file.
"""

from __future__ import annotations

import json
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np

__all__ = ["atomic_output", "write_npz_atomically", "save_table"]

@contextmanager
def atomic_output(path):
    """Write a file atomically: ``with atomic_output(path) as fh: fh.write(...)``.

    Yields a binary file open on a temporary file beside ``path`` (its folder is created). On a
    clean exit the data is flushed to disk, the file gets the mode a plain ``open()`` would give
    it (0666 & ~umask; mkstemp makes 0600) and is renamed over ``path``, so readers see the old
    file or the complete new one, never a part. On an exception the temporary file is removed
    and ``path`` is left as it was. Every file the package writes goes through here.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".part", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise

def write_npz_atomically(path, arrays: dict):
    """np.savez_compressed of ``arrays`` to ``path`` through :func:`atomic_output`."""
    with atomic_output(path) as fh:
        np.savez_compressed(fh, **arrays)

def save_table(table, path) -> Path:
    """Write a :class:`~aarwake.runtime.table.WakeTable` to ``path`` (.npz) atomically, in the file
    contract's keys (docs/table_format.md) and its ``extra`` keys, and return the path."""
    path = Path(path)
    arrays = dict(
        x=np.asarray(table.x_m, float), y=np.asarray(table.y_m, float), z=np.asarray(table.z_m, float),
        vel=np.asarray(table.vel), grad=np.asarray(table.grad),
        segments=np.asarray(table.segments_m, float), gamma=np.asarray(table.gamma_m, float),
        meta=np.array(json.dumps(table.meta, sort_keys=True)),
    )
    arrays.update({k: np.asarray(v) for k, v in getattr(table, "extra", {}).items() if k not in arrays})
    write_npz_atomically(path, arrays)
    return path
