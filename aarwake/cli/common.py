"""What every ``aarwake`` subcommand shares: the one-line-error parser, the argument checks and the
parent parsers of the common options (--table, --force, --quiet, -o/--output).

The checks only look: none creates a folder or a file, so a command refused for one argument
leaves nothing behind (the library's writers, :func:`aarwake.files.atomic_output`, create what
they write).
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

from ..errors import UsageError

PROG = "aarwake"


class Parser(argparse.ArgumentParser):
    """argparse with its errors on one line (and the hint to ask for --help) instead of usage + error."""

    def error(self, message):
        raise UsageError(f"{message} (see '{self.prog} --help')")


# ---------------------------------------------------------------------------------- parents
def table_parent(what="wake table"):
    """The --table option of every subcommand that reads a table (checked by :func:`table_path`)."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--table", metavar="NPZ", help=f"{what} (default: the shipped table)")
    return p


def force_parent(what, plural=False, build_outputs=False):
    """The --force option: replace ``what`` if it exists, else refuse before any work.

    ``build_outputs``: say that files under the current directory's build/ folder are replaced
    without it (:func:`aarwake.files.refuse_existing`'s rule).
    """
    exist = "they exist" if plural else "it exists"
    one = "an existing one" if plural else "an existing file"
    text = f"replace {what} if {exist} (without it {one} is refused before any work"
    if build_outputs:
        text += "; FMUs and plots under the current directory's build/ folder are build outputs, replaced without it"
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--force", action="store_true", help=text + ")")
    return p


def quiet_parent():
    """The --quiet option of a command with progress bars."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    return p


def output_parent(metavar, help, default=None):
    """The -o/--output option of a command that writes one file."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("-o", "--output", metavar=metavar, default=default, help=help)
    return p


# ---------------------------------------------------------------------------------- checks
def existing_file(path, what, hint):
    """``path`` as a Path if it is a file, else a UsageError naming it and how to get one."""
    p = Path(path)
    if not p.is_file():
        raise UsageError(f"{what} {p} does not exist (no such file); {hint}")
    return p


def table_path(arg):
    """The --table argument as the path of an existing .npz (None: the shipped table)."""
    from ..shipped import default_table_path

    if arg is None:
        return existing_file(
            default_table_path(), "the shipped table", "regenerate it with 'aarwake regenerate' or give --table PATH"
        )
    path = existing_file(arg, "table", "give the path of a .npz table written by 'aarwake regenerate'")
    if path.suffix != ".npz":
        raise UsageError(
            f"table {path} is not a .npz file; give the path of a .npz table written by 'aarwake regenerate'"
        )
    return path


def receiver_file(arg, default=False):
    """The --receiver argument as the path of an existing file; ``default``: None is the shipped one."""
    if default:
        from ..shipped import default_receiver_path

        return existing_file(
            arg or default_receiver_path(),
            "receiver file",
            "copy aarwake/aircraft/tornado.toml, edit it and give its path with --receiver",
        )
    return existing_file(arg, "receiver file", "give a receiver geometry .toml such as aarwake/aircraft/tornado.toml")


def tanker_file(arg, hint):
    """The --tanker argument as the path of an existing file (None: the shipped VC10)."""
    from ..shipped import default_tanker_path

    return existing_file(arg or default_tanker_path(), "tanker file", hint)


def writable_dir(path, what):
    """``path`` as a folder the command can write into, checked but not created."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise UsageError(f"{what} {p} is a file, not a folder; give a folder path")
    existing = p.absolute()
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise UsageError(f"cannot create {what} {p}: {existing} is a file, not a folder; choose another path")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise UsageError(f"cannot create {what} {p}: {existing} is not writable; choose a folder you can write")
    return p


def out_file(path, suffix, what):
    """``path`` as a file ending in ``suffix`` whose folder can be written, checked but not created."""
    p = Path(path)
    if p.suffix != suffix:
        raise UsageError(f"{what} {p} must end in {suffix}; give a path like {p.with_suffix(suffix).name}")
    if p.is_dir():
        raise UsageError(f"{what} {p} is a folder; give a file path ending in {suffix}")
    writable_dir(p.parent if str(p.parent) else ".", f"the folder of {what}")
    return p


def finite(value, what):
    """``value`` if it is a finite number, else a UsageError naming ``what``."""
    if not math.isfinite(value):
        raise UsageError(f"{what} must be a finite number, got {value}")
    return value


def floats(text):
    """A comma list of finite numbers, kept as text (argparse's type): '-2,0,4'."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers like -2,0,4, got {text!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"expected finite numbers, got {text!r}")
    return text


def listed(values):
    """1.0, -2.5 -> '1,-2.5': a default as the comma list the option takes."""
    return ",".join(f"{v:g}" for v in values)
