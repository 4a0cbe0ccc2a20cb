"""How the FMUs and the binary table are packaged: zip entry modes and directory entries, the
``.awt`` checksum (zlib's CRC-32, the C reader's too) and a directory given as a table.

The C reader's answers to the same damaged files are tested through the FMU in
tests/test_native_fmu.py (its ``bad_tables``)."""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import zipfile
import zlib

import pytest

from aarwake.fmus import awt
from aarwake.fmus.build import DIRECTORY_MODE, FILE_MODE, write_fmu_zip
from aarwake.runtime.table import WakeTableError, load_table
from aarwake.shipped import default_table_path
from aarwake.tanker.horseshoe import horseshoe_table


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    if default_table_path().is_file():
        return load_table(default_table_path())
    path = tmp_path_factory.mktemp("pack") / "horseshoe.npz"
    horseshoe_table(path)
    return load_table(path)


def assert_packaged(fmu_path):
    """Every file 0644, every directory 0755 with its own entry before its files, Unix modes."""
    with zipfile.ZipFile(fmu_path) as zf:
        infos = zf.infolist()
    names = [i.filename for i in infos]
    for info in infos:
        mode = info.external_attr >> 16
        assert info.create_system == 3, info.filename
        if info.is_dir():
            assert stat.S_ISDIR(mode) and stat.S_IMODE(mode) == DIRECTORY_MODE, (info.filename, oct(mode))
        else:
            assert stat.S_ISREG(mode) and stat.S_IMODE(mode) == FILE_MODE, (info.filename, oct(mode))
        parts = info.filename.rstrip("/").split("/")
        for k in range(1, len(parts)):
            parent = "/".join(parts[:k]) + "/"
            assert parent in names and names.index(parent) < names.index(info.filename), (parent, info.filename)


def test_the_zip_writer_gives_modes_and_directory_entries(tmp_path):
    fmu = tmp_path / "x.fmu"
    write_fmu_zip(fmu, [("modelDescription.xml", b"<x/>"), ("resources/", b""), ("binaries/linux64/a.so", b"\0")])
    assert_packaged(fmu)
    with zipfile.ZipFile(fmu) as zf:
        assert zf.namelist() == [
            "binaries/",
            "binaries/linux64/",
            "resources/",
            "modelDescription.xml",
            "binaries/linux64/a.so",
        ]
        assert zf.read("binaries/linux64/a.so") == b"\0"


@pytest.mark.skipif(shutil.which("unzip") is None or os.name != "posix", reason="needs unzip (POSIX)")
def test_an_unzipped_fmu_is_readable_by_other_users(tmp_path):
    fmu = tmp_path / "x.fmu"
    write_fmu_zip(fmu, [("modelDescription.xml", b"<x/>"), ("sources/a.c", b"int a;\n")])
    out = tmp_path / "out"
    old = os.umask(0o077)  # the strictest umask a user has: unzip applies the archive's modes
    try:
        subprocess.run(["unzip", "-q", str(fmu), "-d", str(out)], check=True)
    finally:
        os.umask(old)
    for path in (out / "modelDescription.xml", out / "sources" / "a.c"):
        assert path.stat().st_mode & stat.S_IROTH, path
    assert (out / "sources").stat().st_mode & (stat.S_IROTH | stat.S_IXOTH) == stat.S_IROTH | stat.S_IXOTH


def test_the_awt_checksum_is_zlibs_crc32_and_a_flipped_bit_is_refused(table, tmp_path):
    path = awt.write_binary_table(table, tmp_path / "t.awt", landmarks=False)
    data = bytearray(path.read_bytes())
    at = awt.HEADER_OFFSETS["checksum"]
    stated = int.from_bytes(data[at : at + 4], "little")
    data[at : at + 4] = bytes(4)
    assert stated == zlib.crc32(data) != 0
    awt.read_binary_table(path)  # sound
    flipped = bytearray(path.read_bytes())
    flipped[awt.HEADER_BYTES + 8 * sum(table.shape) + 2] ^= 0x10  # one bit of a tabulated value
    bad = tmp_path / "flipped.awt"
    bad.write_bytes(bytes(flipped))
    with pytest.raises(WakeTableError, match=rf"wake table {bad}: checksum mismatch: .* the file is damaged"):
        awt.read_binary_table(bad)


def test_a_directory_given_as_a_table_is_named_as_one(tmp_path):
    with pytest.raises(WakeTableError, match=rf"wake table {tmp_path}: is a directory, not a table file"):
        awt.read_binary_table(tmp_path)
