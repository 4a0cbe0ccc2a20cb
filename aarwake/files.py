"""Writing files: atomically (a complete file or none), never over a file the command did not make.

Every file the package writes goes through :func:`atomic_output`, so that a reader, or a
command that is interrupted, never sees a part of a file. A command checks every file it will
write with :func:`refuse_existing` before any work starts: a file that exists is replaced only
with ``--force`` (``force=True``), except the build outputs under the current directory's
``build/`` folder (the FMUs and the demo's plot), which the commands make and remake.
"""

from __future__ import annotations

import json
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np

__all__ = ["atomic_output", "write_npz_atomically", "save_table", "refuse_existing", "is_build_output", "BUILD_DIR"]

#: the folder (relative to the current directory) whose files are build outputs, replaced freely
BUILD_DIR = "build"


def is_build_output(path) -> bool:
    """True if ``path`` lies inside the current directory's ``build/`` folder."""
    try:
        Path(path).absolute().resolve().relative_to((Path.cwd() / BUILD_DIR).resolve())
    except ValueError:
        return False
    return True


def refuse_existing(paths, force=False, option="--force"):
    """Raise :class:`~aarwake.errors.UsageError` naming the first of ``paths`` that exists, unless ``force``.

    Build outputs (:func:`is_build_output`) may be replaced without ``force``. Called before a
    command does any work, so that a refused command leaves nothing behind.
    """
    from .errors import UsageError

    if force:
        return
    for path in paths:
        path = Path(path)
        if path.exists() and not is_build_output(path):
            raise UsageError(f"{path} already exists; give {option} to replace it, or choose another output path")


@contextmanager
def atomic_output(path, overwrite=True):
    """Write a file atomically: ``with atomic_output(path) as fh: fh.write(...)``.

    Yields a binary file open on a temporary file beside ``path`` (its folder is created). On a
    clean exit the data is flushed to disk, the file gets the mode a plain ``open()`` would give
    it (0666 & ~umask; mkstemp makes 0600) and is renamed over ``path``, so readers see the old
    file or the complete new one, never a part. On an exception the temporary file is removed
    and ``path`` is left as it was. Every file the package writes goes through here.

    ``overwrite=False`` puts the file in place only if ``path`` still does not exist then (a
    hard link, which fails on an existing name, instead of a rename), so a file made by
    someone else between the command's check and its end is not replaced either; it raises
    :class:`~aarwake.errors.UsageError` naming the file.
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
        if overwrite:
            os.replace(tmp, path)
        else:
            _place_new(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def _place_new(tmp, path):
    """Move ``tmp`` to ``path`` only if ``path`` does not exist (UsageError if it does)."""
    from .errors import UsageError

    try:
        os.link(tmp, path)
    except FileExistsError:
        raise UsageError(
            f"{path} appeared while this command ran; it is left as it was (give --force to replace it)"
        ) from None
    except OSError:
        # a file system without hard links: the check made before the work is all there is
        if Path(path).exists():
            raise UsageError(
                f"{path} appeared while this command ran; it is left as it was (give --force to replace it)"
            ) from None
        os.replace(tmp, path)
        return
    os.unlink(tmp)


def write_npz_atomically(path, arrays: dict, overwrite=True):
    """np.savez_compressed of ``arrays`` to ``path`` through :func:`atomic_output`."""
    with atomic_output(path, overwrite=overwrite) as fh:
        np.savez_compressed(fh, **arrays)


def save_table(table, path, overwrite=True) -> Path:
    """Write a :class:`~aarwake.runtime.table.WakeTable` to ``path`` (.npz) atomically, in the file
    contract's keys (docs/table_format.md) and its ``extra`` keys, and return the path."""
    path = Path(path)
    arrays = dict(
        x=np.asarray(table.x_m, float),
        y=np.asarray(table.y_m, float),
        z=np.asarray(table.z_m, float),
        vel=np.asarray(table.vel),
        grad=np.asarray(table.grad),
        segments=np.asarray(table.segments_m, float),
        gamma=np.asarray(table.gamma_m, float),
        meta=np.array(json.dumps(table.meta, sort_keys=True)),
    )
    arrays.update({k: np.asarray(v) for k, v in getattr(table, "extra", {}).items() if k not in arrays})
    write_npz_atomically(path, arrays, overwrite=overwrite)
    return path
