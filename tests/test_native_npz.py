"""The native FMU reads the .npz tables ``aarwake regenerate`` writes (fmu_src/native/aarwake_npz.c).

Held to three things: the table it loads from a ``.npz`` is the one it loads from the ``.awt``
``aarwake export-table`` writes of the same file, bit for bit (every field, through a harness
compiled here from the FMU's own sources, tests/c/aw_table_harness.c, and through the FMU's
outputs); the pythonfmu FMU given the same ``.npz`` gives the same outputs and warnings; and
every table the Python reader refuses it refuses too, with fmi2Error and a message naming the
file and the problem, never a crash (also under valgrind and on a few hundred corrupted copies).
Its DEFLATE decoder is checked against Python's zlib on every block type.
"""

from __future__ import annotations

import json
import random
import shutil
import struct
import subprocess
import zipfile
import zlib
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy.fmi1 import FMICallException  # noqa: E402

from aarwake.files import save_table  # noqa: E402
from aarwake.fmus import native  # noqa: E402
from aarwake.fmus.build import build_fmu  # noqa: E402
from aarwake.runtime.landmarks import LANDMARK_KEYS, landmark_arrays  # noqa: E402
from aarwake.runtime.naming import name_disagreement  # noqa: E402
from aarwake.runtime.single_point import POINT_OUTPUTS  # noqa: E402
from aarwake.runtime.table import WakeTableError, load_table  # noqa: E402
from aarwake.shipped import default_table_path  # noqa: E402
from aarwake.tanker.landmarks import table_landmarks  # noqa: E402
from test_native_fmu import Slave, assert_parity, failed_initialization, sample_points  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
HARNESS_SOURCE = ROOT / "tests" / "c" / "aw_table_harness.c"
pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler 'cc' on PATH")
has_valgrind = pytest.mark.skipif(
    shutil.which("valgrind") is None, reason="valgrind is not installed: memcheck not run"
)


# ---------------------------------------------------------------------- tables
def _tiny(small_table_path, dtype=np.float32) -> dict:
    """A few hundred nodes cut from the stand-in table, with a landmark record of the right shapes
    (numbers of no physical meaning: the readers only carry them), meta stating M and CL."""
    t = load_table(small_table_path)
    ix, iy, iz = np.arange(0, 5), np.arange(40, 84, 4), np.arange(10, 40, 5)
    n = ix.size
    meta = dict(t.meta, mach=0.544, CL=0.335)
    sheet_y = np.linspace(-20.0, 20.0, 7)
    arrays = dict(
        x=t.x_m[ix],
        y=t.y_m[iy],
        z=t.z_m[iz],
        vel=np.ascontiguousarray(t.vel[np.ix_(ix, iy, iz)], dtype=dtype),
        grad=np.ascontiguousarray(t.grad[np.ix_(ix, iy, iz)], dtype=dtype),
        segments=t.segments_m,
        gamma=t.gamma_m,
        meta=np.array(json.dumps(meta, sort_keys=True)),
        landmark_x_m=t.x_m[ix],
        landmark_tip_yz_m=np.tile([[-21.0, 0.8], [21.0, 0.8]], (n, 1, 1)) + 0.01 * np.arange(n)[:, None, None],
        landmark_kink_yz_m=np.tile([[-8.0, 0.3], [8.0, 0.3]], (n, 1, 1)),
        landmark_sheet_yz_m=np.stack(
            [np.column_stack([sheet_y, 0.5 + 0.02 * k + 0.001 * sheet_y**2]) for k in range(n)]
        ),
    )
    return arrays


def write_npz(path, arrays, compressed=True) -> Path:
    (np.savez_compressed if compressed else np.savez)(path, **arrays)
    return Path(path)


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("native_npz")


@pytest.fixture(scope="module")
def tiny(work, small_table):
    """A tiny valid .npz with landmarks (float32 values, as the generator writes)."""
    return write_npz(work / "tiny_m0544_cl0335.npz", _tiny(small_table))


@pytest.fixture(scope="module")
def shipped_with_landmarks(work):
    """The shipped table with its landmark record stored, as 'aarwake regenerate' writes tables now."""
    table = load_table(default_table_path())
    table.extra.update(landmark_arrays(table_landmarks(table)))
    return save_table(table, work / "vc10_m0544_cl0335.npz")


@pytest.fixture(scope="module")
def native_fmu(work):
    return native.build_native_fmu(default_table_path(), work / "AARWakeNative.fmu")


@pytest.fixture(scope="module")
def python_fmu(work):
    return build_fmu(default_table_path(), work / "AARWake.fmu")


@pytest.fixture(scope="module")
def harness(native_fmu, work):
    """tests/c/aw_table_harness.c compiled with the FMU's own sources/ (the generated header included)."""
    src = work / "unzipped"
    with zipfile.ZipFile(native_fmu) as zf:
        zf.extractall(src)
    exe = work / "aw_table_harness"
    c_files = [str(p) for p in sorted((src / "sources").glob("*.c")) if p.name != "aarwake_fmi2.c"]
    subprocess.run(
        ["cc", "-std=c99", "-O1", "-g", "-Wall", "-Wextra", "-Werror", "-ffp-contract=off"]
        + [f"-I{src / 'sources'}", "-o", str(exe), str(HARNESS_SOURCE), *c_files, "-lm"],
        check=True,
        capture_output=True,
        text=True,
    )
    return exe


def dump(harness, path, out):
    done = subprocess.run([str(harness), "dump", str(path), str(out)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    return Path(out).read_bytes()


def load_many(harness, paths, valgrind=False):
    """harness 'many': one answer a path, "OK <hash>" or "ERR <reason>"."""
    command = [str(harness), "many"]
    if valgrind:
        command = ["valgrind", "--tool=memcheck", "--leak-check=full", "--errors-for-leak-kinds=definite,indirect"]
        command += ["--error-exitcode=99", "-q", str(harness), "many"]
    done = subprocess.run(
        command,
        input="".join(f"{p}\n" for p in paths),
        capture_output=True,
        text=True,
        timeout=900 if valgrind else 120,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    lines = done.stdout.splitlines()
    assert len(lines) == len(paths), done.stdout[-2000:]
    return lines, done.stderr


# ---------------------------------------------------------------------- DEFLATE and CRC-32
def _data(kind, n, rng):
    if kind == "random":
        return rng.bytes(n)
    if kind == "text":
        return rng.choice(np.frombuffer(b"abcdefgh \n", np.uint8), n).tobytes()
    if kind == "runs":
        return b"".join(bytes([int(b)]) * int(k) for b, k in zip(rng.integers(0, 256, n), rng.integers(1, 300, n)))[:n]
    return rng.normal(size=n // 4).astype("<f4").tobytes()  # what a table's entries hold


def test_inflate_matches_zlib_on_every_block_type(harness):
    rng = np.random.default_rng(15)
    settings = [
        (0, zlib.Z_DEFAULT_STRATEGY),  # stored blocks
        (1, zlib.Z_DEFAULT_STRATEGY),  # fixed and dynamic
        (9, zlib.Z_DEFAULT_STRATEGY),
        (6, zlib.Z_FIXED),
        (6, zlib.Z_HUFFMAN_ONLY),
        (6, zlib.Z_RLE),
    ]
    checked = 0
    for kind in ("random", "text", "runs", "floats"):
        for n in (0, 1, 258, 65535, 65536 + 17, 300_000):
            data = _data(kind, n, rng)
            for level, strategy in settings:
                c = zlib.compressobj(level, zlib.DEFLATED, -15, 9, strategy)
                # a full flush in the middle: an empty stored block between two others
                stream = (
                    c.compress(data[: n // 2]) + c.flush(zlib.Z_FULL_FLUSH) + c.compress(data[n // 2 :]) + c.flush()
                )
                done = subprocess.run(
                    [str(harness), "inflate", str(len(data))], input=stream, capture_output=True, timeout=60
                )
                assert done.returncode == 0 and done.stdout == data, (kind, n, level, strategy, done.stderr)
                checked += 1
            crc = subprocess.run([str(harness), "crc"], input=data, capture_output=True, timeout=60).stdout
            assert int(crc, 16) == zlib.crc32(data)
    assert checked == 4 * 6 * 6


def test_inflate_agrees_with_zlib_on_damaged_and_random_streams(harness):
    """Accepted or refused as zlib does, and the same bytes where both accept."""
    rng = random.Random(29)
    data = rng.randbytes(3000) + b"abc" * 3000
    outcomes = {True: 0, False: 0}
    for k in range(400):
        if k % 3 == 0:
            stream = rng.randbytes(rng.randint(0, 300))
        else:
            strategy = rng.choice([zlib.Z_DEFAULT_STRATEGY, zlib.Z_FIXED, zlib.Z_HUFFMAN_ONLY])
            c = zlib.compressobj(rng.choice([0, 1, 9]), zlib.DEFLATED, -15, 9, strategy)
            damaged = bytearray(c.compress(data[: rng.randint(0, len(data))]) + c.flush())
            for _ in range(rng.randint(1, 5)):
                if damaged:
                    damaged[rng.randrange(len(damaged))] ^= 1 << rng.randrange(8)
            stream = bytes(damaged)
        done = subprocess.run([str(harness), "inflate", "100000"], input=stream, capture_output=True, timeout=60)
        d = zlib.decompressobj(-15)
        try:
            out, ok = d.decompress(stream), d.eof
        except zlib.error:
            out, ok = b"", False
        assert (done.returncode == 0) == ok and done.returncode in (0, 2), (k, done.stderr)
        assert not ok or done.stdout == out
        outcomes[ok] += 1
    assert min(outcomes.values()) > 50, outcomes


@pytest.mark.parametrize(
    "stream, size, reason",
    [
        (b"\x07", 10, "invalid block type"),
        (zlib.compress(b"x" * 1000)[2:-4][:5], 1000, "truncated"),  # cut short
        (b"\x01\x05\x00\xfa\xff" + b"abc", 5, "truncated"),  # a stored block of 5 bytes holding 3
        (b"\x01\x05\x00\x00\x00abcde", 5, "invalid stored block lengths"),
        (zlib.compressobj(9, zlib.DEFLATED, -15).compress(b"y" * 500) + b"", 500, "truncated"),  # no final block
        (b"\x03\x00", 0, None),  # an empty fixed block: nothing, fine
        (zlib.compress(b"z" * 100)[2:-4], 99, "more bytes than the zip directory declares"),
    ],
)
def test_inflate_refuses_bad_streams_with_the_reason(harness, stream, size, reason):
    done = subprocess.run([str(harness), "inflate", str(size)], input=stream, capture_output=True, timeout=60)
    if reason is None:
        assert done.returncode == 0 and done.stdout == b""
    else:
        assert done.returncode == 2 and reason in done.stderr.decode(), done.stderr


# ---------------------------------------------------------------------- the same table as the .awt's
def test_a_npz_loads_bit_for_bit_as_the_awt_exported_from_it(harness, shipped_with_landmarks, tiny, small_table, work):
    cases = [shipped_with_landmarks, tiny]
    # float64 values (the stand-in writes them) and a mixed one (float32 vel, float64 grad: float64 in memory)
    mixed = _tiny(small_table)
    mixed["grad"] = mixed["grad"].astype(np.float64)
    cases += [write_npz(work / "tiny64.npz", _tiny(small_table, np.float64)), write_npz(work / "mixed.npz", mixed)]
    cases.append(write_npz(work / "stored.npz", _tiny(small_table), compressed=False))  # np.savez: stored entries
    for npz in cases:
        awt = native.export_table(npz, work / (npz.stem + ".awt"))
        assert native.read_binary_table(awt)["no_landmarks_reason"] == ""
        a, b = dump(harness, npz, work / "a.dump"), dump(harness, awt, work / "b.dump")
        assert a == b, npz


def _zip64_everywhere(data: bytes) -> bytes:
    """The zip ``data`` with every size and offset of its central directory in zip64 extra fields
    and a zip64 end record (what a table over 4 GB gets): the same archive to zipfile."""
    end = data.rindex(b"PK\x05\x06")
    count, cd_size, cd_offset = struct.unpack_from("<HII", data, end + 10)
    cd, at = b"", cd_offset
    for _ in range(count):
        fixed = bytearray(data[at : at + 46])
        n, m, k = struct.unpack_from("<HHH", fixed, 28)
        csize, usize = struct.unpack_from("<II", fixed, 20)
        offset = struct.unpack_from("<I", fixed, 42)[0]
        fixed[20:28] = b"\xff" * 8
        fixed[42:46] = b"\xff" * 4
        extra = struct.pack("<HHQQQ", 1, 24, usize, csize, offset) + data[at + 46 + n : at + 46 + n + m]
        struct.pack_into("<H", fixed, 30, len(extra))
        cd += bytes(fixed) + data[at + 46 : at + 46 + n] + extra + data[at + 46 + n + m : at + 46 + n + m + k]
        at += 46 + n + m + k
    record_at = cd_offset + len(cd)
    record = struct.pack("<IQHHIIQQQQ", 0x06064B50, 44, 45, 45, 0, 0, count, count, len(cd), cd_offset)
    locator = struct.pack("<IIQI", 0x07064B50, 0, record_at, 1)
    eocd = struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, 0xFFFF, 0xFFFF, 0xFFFFFFFF, 0xFFFFFFFF, 0)
    return data[:cd_offset] + cd + record + locator + eocd


def test_zip64_directory_fields_and_end_record_are_read(harness, tiny, work):
    path = work / "zip64.npz"
    path.write_bytes(_zip64_everywhere(tiny.read_bytes()))
    with zipfile.ZipFile(path) as zf:  # Python's zipfile takes it: the same archive
        assert zf.getinfo("vel.npy").file_size == zipfile.ZipFile(tiny).getinfo("vel.npy").file_size
    assert np.array_equal(load_table(path).vel, load_table(tiny).vel)
    assert dump(harness, path, work / "a.dump") == dump(harness, tiny, work / "b.dump")
    # a zip64 field that lacks what its 32-bit fields promise
    short = bytearray(path.read_bytes())
    at = short.index(struct.pack("<HH", 1, 24))
    short[at + 2 : at + 4] = struct.pack("<H", 8)  # only the file size: the extra field parse then breaks
    bad = work / "zip64_short.npz"
    bad.write_bytes(bytes(short))
    (line,), _ = load_many(harness, [bad])
    assert line.startswith(f"ERR wake table {bad}: not a readable .npz archive"), line
    with pytest.raises(WakeTableError):
        load_table(bad)


def test_a_npz_without_landmarks_loads_the_awts_grid_and_says_what_to_run(harness, small_table, work):
    """The shipped table has no landmark record: everything but the landmarks is the .awt's; the
    reason names 'aarwake export-table', which computes them."""
    for npz in (default_table_path(), small_table):
        awt = native.export_table(npz, work / "bare.awt")
        a, b = dump(harness, npz, work / "a.dump"), dump(harness, awt, work / "b.dump")
        # the layout of tests/c/aw_table_harness.c's dump: up to n_lm, then rule and the reason
        t = load_table(npz)
        nx, ny, nz = t.shape
        value_bytes = 4 if t.vel.dtype == np.float32 and t.grad.dtype == np.float32 else 8
        grid = 8 * 4 + 8 * (nx + ny + nz) + value_bytes * 12 * nx * ny * nz + 8 * 4
        assert a[:grid] == b[:grid]
        n_lm, n_f = struct.unpack_from("<qq", a, grid)
        assert n_lm == 0 and n_f == 0
        reason = a[grid + 24 + 8 + 8 * 4 * 4 + 8 + 8 :].decode()
        assert reason.startswith(f"the table {npz} carries no landmark record") and "aarwake export-table" in reason


def test_peek_reads_v_ref_and_span_of_a_npz_from_its_meta_alone(harness, tiny, bad_npz):
    meta = load_table(tiny).meta
    done = subprocess.run([str(harness), "peek", str(tiny)], capture_output=True, text=True)
    assert done.returncode == 0 and [float(v) for v in done.stdout.split()] == [meta["V_ref_mps"], meta["span_m"]]
    path = bad_npz["meta_missing_key"][0]
    done = subprocess.run([str(harness), "peek", str(path)], capture_output=True, text=True)
    assert done.returncode == 2 and done.stdout.startswith(f"wake table {path}: 'meta' lacks the field 'V_ref_mps'")


# ---------------------------------------------------------------------- through the FMU
def _run(fmu, points, name="npz", **parameters):
    s = Slave(fmu, name).start(points[0], **parameters)
    outs = [s.step(p, 0.5 * k, 0.5) + (s.trusted(),) for k, p in enumerate(points)]
    s.close()
    return (
        np.array([o[0] for o in outs]),
        np.array([o[1] for o in outs]),
        np.array([o[2] for o in outs]),
        [m for status, m in s.logs if status == 1],
    )


def test_native_fmu_given_a_npz_equals_the_pythonfmu_fmu_and_its_awt(
    native_fmu, python_fmu, shipped_with_landmarks, work
):
    table = load_table(shipped_with_landmarks)
    points = sample_points(table, 300, seed=21)
    near = np.random.default_rng(22).normal(0.0, 1.0, (150, 3)) * [8.0, 10.0, 3.0] + [-table.span_m, 8.0, 1.0]
    points[::2, :3] = near
    awt = native.export_table(shipped_with_landmarks, work / "vc10_m0544_cl0335.awt")
    ours = _run(native_fmu, points, table=str(shipped_with_landmarks), b_receiver=11.0)
    theirs = _run(python_fmu, points, table=str(shipped_with_landmarks), b_receiver=11.0)
    binary = _run(native_fmu, points, table=str(awt), b_receiver=11.0)
    assert_parity(ours[0], theirs[0], ours[1], theirs[1])
    assert np.array_equal(ours[2], theirs[2]) and 0 < ours[2].sum() < len(points)
    assert [w.replace("AARWakeNative", "AARWake") for w in ours[3]] == theirs[3] and theirs[3]
    # the .npz and its .awt: the same outputs, bit for bit, the same warnings but the file's name
    assert (
        np.array_equal(ours[0], binary[0]) and np.array_equal(ours[1], binary[1]) and np.array_equal(ours[2], binary[2])
    )
    assert [w.replace(str(awt), str(shipped_with_landmarks)) for w in binary[3]] == ours[3]


def test_native_fmu_given_a_stand_in_npz_equals_the_pythonfmu_fmu(native_fmu, python_fmu, small_table, tiny):
    for path in (small_table, tiny):
        points = sample_points(load_table(path), 200, seed=23)
        ours, theirs = (_run(fmu, points, table=str(path)) for fmu in (native_fmu, python_fmu))
        # the stand-in has no landmarks (no marched wake): both give zeros for the distances
        n = len(ours[0][0]) if path == tiny else len(POINT_OUTPUTS)
        assert_parity(ours[0][:, :n], theirs[0][:, :n], ours[1], theirs[1])
        assert np.array_equal(ours[0][:, n:], theirs[0][:, n:]) and np.array_equal(ours[2], theirs[2])
        mine = [w.replace("AARWakeNative", "AARWake") for w in ours[3]]
        if path != tiny:  # why there are no landmarks: Python computed and found none, C says what computes them
            no_landmarks = "the table has no wake landmarks, so single_point_trusted is false everywhere"
            assert no_landmarks in mine[0] and no_landmarks in theirs[3][0] and "aarwake export-table" in mine[0]
            mine, theirs = mine[1:], (None, None, None, theirs[3][1:])
        assert mine == theirs[3] and mine


def test_a_npz_without_landmarks_runs_with_a_loud_warning_naming_the_fix(native_fmu):
    path = default_table_path()
    table = load_table(path)
    reals, inside, trusted, warnings = _run(native_fmu, sample_points(table, 20, seed=24), table=str(path))
    assert np.all(reals[:, len(POINT_OUTPUTS) :] == 0.0) and not trusted.any() and inside.any()
    first = warnings[0]
    assert "carries no landmark record" in first and f"'aarwake export-table {path} -o TABLE.awt'" in first
    assert "single_point_trusted is false everywhere and the distance outputs are 0" in first


def test_broken_landmark_keys_warn_as_the_pythonfmu_fmu(native_fmu, python_fmu, small_table, work):
    arrays = _tiny(small_table)
    arrays["landmark_tip_yz_m"] = arrays["landmark_tip_yz_m"][:, 0]  # (n, 2): not the record's shape
    path = write_npz(work / "broken_landmarks.npz", arrays)
    table = load_table(path)
    points = sample_points(table, 10, seed=25)
    ours, theirs = (_run(fmu, points, table=str(path)) for fmu in (native_fmu, python_fmu))
    assert np.all(ours[0][:, len(POINT_OUTPUTS) :] == 0.0) and not ours[2].any()
    assert_parity(ours[0][:, : len(POINT_OUTPUTS)], theirs[0][:, : len(POINT_OUTPUTS)], ours[1], theirs[1])
    for w in (ours[3][0], theirs[3][0]):
        assert f"{path}: the landmark keys {', '.join(LANDMARK_KEYS)} break docs/table_format.md's shapes" in w


# ---------------------------------------------------------------------- refusals
def _central(data: bytes, name: bytes) -> int:
    """Offset of the central-directory entry of ``name`` in the zip ``data``."""
    at = 0
    while True:
        at = data.index(b"PK\x01\x02", at)
        n = struct.unpack_from("<H", data, at + 28)[0]
        if data[at + 46 : at + 46 + n] == name:
            return at
        at += 4


def _member_data(path, name):
    """(start, end) of a member's compressed bytes in the file."""
    with zipfile.ZipFile(path) as zf:
        info = zf.getinfo(name)
    raw = Path(path).read_bytes()
    n, m = struct.unpack_from("<HH", raw, info.header_offset + 26)
    start = info.header_offset + 30 + n + m
    return start, start + info.compress_size


@pytest.fixture(scope="module")
def bad_npz(work, small_table, tiny):
    """name -> (path, a phrase its message must hold, whether numpy's reader refuses it too)."""
    out = {}
    good = tiny.read_bytes()

    def raw(name, payload, phrase, python_refuses=True):
        path = work / f"bad_{name}.npz"
        path.write_bytes(payload)
        out[name] = (path, phrase, python_refuses)

    def arrays(name, phrase, python_refuses=True, drop=(), **changes):
        a = _tiny(small_table)
        a.update(changes)
        for k in drop:
            del a[k]
        out[name] = (write_npz(work / f"bad_{name}.npz", a), phrase, python_refuses)

    def meta(**fields):
        m = json.loads(str(_tiny(small_table)["meta"][()]))
        m.update(fields)
        return np.array(json.dumps({k: v for k, v in m.items() if v is not None}))

    raw("truncated", good[: len(good) // 2], "truncated")
    raw("header_only", good[:100], "truncated")
    raw("not_zip_but_PK", b"PK" + b"\0" * 200, "no zip end-of-central-directory record")
    start, end = _member_data(tiny, "vel.npy")
    corrupt = bytearray(good)
    corrupt[(start + end) // 2 : (start + end) // 2 + 8] = b"\xff\x00\xff\x00\x13\x37\x99\x01"
    raw("corrupt_deflate", bytes(corrupt), "'vel.npy'")
    bad_crc = bytearray(good)
    at = _central(good, b"vel.npy")
    bad_crc[at + 16 : at + 20] = (struct.unpack_from("<I", good, at + 16)[0] ^ 1).to_bytes(4, "little")
    raw("bad_crc", bytes(bad_crc), "bad CRC-32 for 'vel.npy'")
    bomb = bytearray(good)
    at = _central(good, b"grad.npy")
    bomb[at + 24 : at + 28] = (0xFFFFFFF0).to_bytes(4, "little")  # 4 GB from a few kB
    raw("zip_bomb_size", bytes(bomb), "more than DEFLATE can make", python_refuses=False)
    encrypted = bytearray(good)
    at = _central(good, b"x.npy")
    encrypted[at + 8] |= 1
    raw("encrypted", bytes(encrypted), "encrypted")
    renamed = bytearray(good)
    with zipfile.ZipFile(tiny) as zf:
        local = zf.getinfo("z.npy").header_offset
    renamed[local + 30] = ord("q")
    raw("header_name_differs", bytes(renamed), "in the zip directory and its header differ")
    bz = work / "bad_bzip2.npz"
    with zipfile.ZipFile(tiny) as src, zipfile.ZipFile(bz, "w", zipfile.ZIP_BZIP2) as dst:
        for info in src.infolist():
            dst.writestr(info.filename, src.read(info.filename))
    out["bzip2"] = (bz, "zip method 12", False)

    t = _tiny(small_table)
    arrays("missing_key", "missing key(s) grad", drop=("grad",))
    arrays("wrong_shape", "'vel' has shape (5, 11, 5, 3), expected (5, 11, 6, 3) from the grid", vel=t["vel"][:, :, 1:])
    arrays("fortran_order", "Fortran order", False, vel=np.asfortranarray(t["vel"]))
    arrays("big_endian", "big-endian ('>f4')", False, vel=t["vel"].astype(">f4"))
    arrays("integer_axis", "the dtype '<i8'", False, z=np.arange(6, dtype="<i8"))
    nan = t["grad"].copy()
    nan[1, 2, 3, 0, 1] = np.nan
    arrays("non_finite", "'grad' has non-finite values", grad=nan)
    arrays("non_increasing_axis", "grid axis 'y' is not strictly increasing", y=t["y"][::-1].copy())
    arrays("one_point_axis", "grid axis 'x' must be 1-D with at least 2 points, got shape (1,)", x=t["x"][:1])
    arrays("segments_shape", "'segments' has shape", segments=t["segments"][:, 0])
    arrays("meta_not_json", "'meta' is not valid JSON", meta=np.array("{'V_ref_mps': 179}"))
    arrays("meta_not_object", "'meta' must be a JSON object", meta=np.array("[179, 44.55]"))
    arrays("meta_missing_key", "'meta' lacks the field 'V_ref_mps'", meta=meta(V_ref_mps=None))
    arrays("meta_not_a_number", "meta field 'span_m' is not a number", meta=meta(span_m=[44.55]))
    arrays("meta_negative", "meta field 'V_ref_mps' must be positive and finite", meta=meta(V_ref_mps=-179.0))
    arrays("meta_bytes", "'meta' is not valid JSON", meta=np.array(b'{"V_ref_mps": 179}'))
    return out


BAD = [
    "truncated",
    "header_only",
    "not_zip_but_PK",
    "corrupt_deflate",
    "bad_crc",
    "zip_bomb_size",
    "encrypted",
    "header_name_differs",
    "bzip2",
    "missing_key",
    "wrong_shape",
    "fortran_order",
    "big_endian",
    "integer_axis",
    "non_finite",
    "non_increasing_axis",
    "one_point_axis",
    "segments_shape",
    "meta_not_json",
    "meta_not_object",
    "meta_missing_key",
    "meta_not_a_number",
    "meta_negative",
    "meta_bytes",
]


@pytest.mark.parametrize("kind", BAD)
def test_a_bad_npz_fails_initialization_naming_file_and_problem(native_fmu, bad_npz, kind):
    path, phrase, python_refuses = bad_npz[kind]
    if python_refuses:  # what the Python reader refuses, the C one refuses
        with pytest.raises(WakeTableError):
            load_table(path)
    s, errors = failed_initialization(native_fmu, path)
    assert len(errors) == 1 and f"wake table {path}: " in errors[0] and phrase in errors[0], errors
    if not python_refuses and kind != "zip_bomb_size":
        load_table(path)  # numpy reads it: the message says how to convert it for the native FMU
        assert f"'aarwake export-table {path} -o TABLE.awt'" in errors[0]
    s.fmu.freeInstance()


@has_valgrind
def test_valgrind_memcheck_is_clean_over_every_refusal_and_a_good_table(harness, bad_npz, tiny):
    paths = [bad_npz[k][0] for k in BAD] + [tiny]
    lines, stderr = load_many(harness, paths, valgrind=True)
    assert [line.startswith("ERR ") for line in lines] == [True] * len(BAD) + [False], lines
    assert "definitely lost" not in stderr and "Invalid" not in stderr, stderr[-2000:]


@has_valgrind
def test_valgrind_memcheck_is_clean_for_the_fmu_given_a_bad_npz(harness, native_fmu, bad_npz, work):
    """The C host's abuse run (instantiate, 100,000 steps, bad calls, a bad table, free) with a .npz
    whose DEFLATE data is corrupt: exitInitializationMode refuses it, nothing leaks."""
    host = work / "aarwake_c_host"
    sources = work / "unzipped" / "sources"  # the harness fixture unzipped the FMU
    subprocess.run(
        ["cc", "-std=c99", "-O1", "-g", f"-I{sources}", "-o", str(host), str(ROOT / "examples/c_host/aarwake_c_host.c")]
        + ["-ldl", "-lpthread", "-lm"],
        check=True,
        capture_output=True,
    )
    done = subprocess.run(
        ["valgrind", "--tool=memcheck", "--leak-check=full", "--errors-for-leak-kinds=definite,indirect"]
        + ["--error-exitcode=99", str(host), str(work / "unzipped"), "abuse", str(bad_npz["corrupt_deflate"][0])],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert done.returncode == 0 and "0 unexpected answers" in done.stdout, done.stdout + done.stderr[-3000:]
    assert "ERROR SUMMARY: 0 errors" in done.stderr


# ---------------------------------------------------------------------- fuzzing
def _corrupt(data: bytes, rng: random.Random) -> bytes:
    b = bytearray(data)
    how = rng.randrange(5)
    if how == 0:  # a few bytes flipped anywhere
        for _ in range(rng.randint(1, 4)):
            b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
    elif how == 1:  # cut short
        del b[rng.randrange(len(b)) :]
    elif how == 2:  # a zip or .npy field overwritten with a large or small number, near a structure
        marks = [m for m in range(len(b) - 4) if b[m : m + 2] == b"PK"] or [0]
        at = min(rng.choice(marks) + rng.randrange(46), len(b) - 4)
        b[at : at + 4] = rng.choice([0xFFFFFFFF, 0x7FFFFFFF, 0, 1, rng.getrandbits(32)]).to_bytes(4, "little")
    elif how == 3:  # bytes inserted
        at = rng.randrange(len(b))
        b[at:at] = rng.randbytes(rng.randint(1, 16))
    else:  # a run of bytes replaced in the compressed data or the directory
        at = rng.randrange(len(b))
        b[at : at + 32] = rng.randbytes(32)[: len(b) - at]
    return bytes(b)


def _python_refusal(path):
    """Why the Python reader refuses the table at ``path``, or None if it reads it."""
    try:
        load_table(path)
    except WakeTableError as exc:
        return str(exc)
    return None


def test_corrupted_copies_load_identically_or_are_refused_cleanly(harness, native_fmu, tiny, work):
    """400 corrupted copies of a small table: each is the good table, or refused with a message
    naming the file. One more outcome is clean too: a corrupted directory name that loses a
    landmark key leaves the good grid without landmarks, with the warning (numpy's reader sees
    the same keys; the pythonfmu FMU then computes the record)."""
    rng = random.Random(26)
    good = tiny.read_bytes()
    folder = work / "fuzz"
    folder.mkdir()
    paths = []
    for k in range(400):
        path = folder / f"fuzz{k:03d}.npz"
        path.write_bytes(_corrupt(good, rng))
        paths.append(path)
    (base,), _ = load_many(harness, [tiny])
    base_dump = dump(harness, tiny, work / "base.dump")
    grid = base_dump.index(struct.pack("<q", 5) + struct.pack("<q", 7))  # n_lm 5, n_f 7 follow the grid
    lines, _ = load_many(harness, paths)
    outcomes = {"identical": 0, "refused": 0, "without landmarks": 0}
    for path, line in zip(paths, lines):
        if line.startswith("ERR "):
            assert line.startswith(f"ERR wake table {path}: "), line
            outcomes["refused"] += 1
            continue
        if line != base:
            got = dump(harness, path, work / "fuzz.dump")
            assert got[:grid] == base_dump[:grid] and got[grid : grid + 16] == bytes(16), path
            assert b"has only some of the landmark record's keys" in got, path
            outcomes["without landmarks"] += 1
        else:
            outcomes["identical"] += 1
        # numpy refuses it only for what the native FMU does not read: the segments' or gamma's data
        why = _python_refusal(path)
        assert why is None or "'segments.npy'" in why or "'gamma.npy'" in why, why
    assert outcomes["refused"] > 200 and outcomes["identical"] > 10, outcomes
    # and through the FMU (fmi2 and its logger): no crash, only OK or fmi2Error
    for path in paths[:40]:
        s = Slave(native_fmu, "fuzz")
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        s.fmu.setString([s.vr["table"]], [str(path)])
        try:
            s.fmu.exitInitializationMode()
            s.fmu.terminate()
        except FMICallException as exc:
            assert exc.status == 3
        s.fmu.freeInstance()


# ---------------------------------------------------------------------- the table-naming warning
def test_the_naming_rule_is_naming_pys(harness):
    names = [
        "vc10_m0544_cl0335.npz",
        "vc10_m0600_cl0335.npz",
        "vc10_m0544_cl0400.awt",
        "VC10_M0544_CL0400.NPZ",
        "t_m0544_cl0336",
        "t_m0544_cl0335.npz.bak",
        "t_m544_cl0335.npz",
        "t_m0544_cl03350.npz",
        "m0544_cl0335.npz",
        "x_m0545_cl0335.awt",
        "a_m0000_cl9999.npz",
    ]
    conditions = [(0.544, 0.335), (0.5445, 0.3355), (0.5435, 0.3345), (0.6, 0.1), (float("nan"), 0.3)]
    for name in names:
        for mach, CL in conditions:
            done = subprocess.run([str(harness), "name", name, repr(mach), repr(CL)], capture_output=True, text=True)
            expected = name_disagreement(name, {"mach": mach, "CL": CL}) if mach == mach else None
            assert done.stdout.strip() == (expected or ""), (name, mach, CL)


def test_a_misnamed_table_warns_at_initialization_as_the_pythonfmu_fmu(native_fmu, python_fmu, tiny, work):
    misnamed = work / "tiny_m0600_cl0335.npz"
    shutil.copy(tiny, misnamed)
    awt = native.export_table(misnamed)
    table = load_table(misnamed)
    points = sample_points(table, 5, seed=27)
    ours, theirs = (_run(fmu, points, table=str(misnamed)) for fmu in (native_fmu, python_fmu))
    mine = [w for w in ours[3] if "its file name" in w]
    assert [w.replace("AARWakeNative", "AARWake") for w in mine] == [w for w in theirs[3] if "its file name" in w]
    assert (
        len(mine) == 1 and "tiny_m0600_cl0335.npz says M 0.600, CL 0.335, but the table was made at M 0.544" in mine[0]
    )
    binary = _run(native_fmu, points, table=str(awt))[3]
    assert sum("tiny_m0600_cl0335.awt says M 0.600" in w for w in binary) == 1
    assert not [w for w in _run(native_fmu, points, table=str(tiny))[3] if "its file name" in w]


def test_the_embedded_table_is_checked_under_the_name_it_was_built_from(tiny, work):
    misnamed = work / "embedded_m0544_cl0400.npz"
    shutil.copy(tiny, misnamed)
    fmus = {
        "native": native.build_native_fmu(misnamed, work / "misnamed" / "AARWakeNative.fmu"),
        "python": build_fmu(misnamed, work / "misnamed" / "AARWake.fmu"),
    }
    table = load_table(misnamed)
    warned = {}
    for name, fmu in fmus.items():
        warned[name] = [w for w in _run(fmu, sample_points(table, 5, seed=28))[3] if "its file name" in w]
    assert len(warned["native"]) == 1 and "embedded_m0544_cl0400.npz says M 0.544, CL 0.400" in warned["native"][0]
    assert "resources/wake_table.awt" in warned["native"][0]
    # the same sentence, the embedded file's own name aside (wake_table.npz and wake_table.awt)
    assert (
        warned["native"][0].replace("AARWakeNative", "AARWake").replace(".awt:", ".npz:").split("resources/")[1]
        == (warned["python"][0].split("resources/")[1])
    )


def test_the_fmus_sources_list_the_reader(native_fmu):
    with zipfile.ZipFile(native_fmu) as zf:
        names = set(zf.namelist())
        listed = zf.read("modelDescription.xml").decode()
    for name in ("aarwake_npz.c", "aarwake_npz.h", "aarwake_naming.c", "aarwake_naming.h"):
        assert f"sources/{name}" in names
    assert '<File name="aarwake_npz.c"' in listed and '<File name="aarwake_naming.c"' in listed


# ---------------------------------------------------------------------- the JSON meta, edge by edge
_META = '"CL": 0.335, "mach": 0.544, "span_m": 44.55'


@pytest.mark.parametrize(
    "text",
    [
        '{"V_ref_mps": "179.0", ' + _META + "}",  # a number in a string: float() reads it
        '{"V_ref_mps": " 1_79 ", ' + _META + "}",  # float()'s whitespace and digit grouping
        '{"settings": {"V_ref_mps": -1, "x": [1, {"span_m": 0}]}, "V_ref_mps": 179, ' + _META + "}",  # nested keys
        '{"V_ref_mps": 1, "V_ref_mps": 179, ' + _META + "}",  # repeated: the last wins, as in a dict
        '{"V\\u005fref_mps": 1.79e2, ' + _META + "}",  # an escaped key, an exponent
        '{"V_ref_mps": 179, "span_m": 44.55, "mach": NaN, "CL": true}',  # json's NaN; float(True) is 1.0
        '{"tanker": "VC10 \\u2013 K.3 \\ud83d\\ude00 \u00e9", "V_ref_mps": 179, ' + _META + "}",  # non-ASCII text
        ' \n\t{"V_ref_mps": 179.000000000000000000001, ' + _META + ', "big": 123456789012345678901234567890}\r\n',
        '{"V_ref_mps": 179, "span_m": 44.55, "mach": "fast", "CL": null}',  # mach, CL not numbers: NaN
    ],
)
def test_meta_that_python_reads_loads_as_its_awt(harness, small_table, work, text):
    arrays = _tiny(small_table)
    arrays["meta"] = np.array(text)
    npz = write_npz(work / "meta_edge.npz", arrays)
    awt = native.export_table(npz, work / "meta_edge.awt")
    assert dump(harness, npz, work / "a.dump") == dump(harness, awt, work / "b.dump")


@pytest.mark.parametrize(
    "text, phrase",
    [
        ('{"V_ref_mps": 179, ' + _META + "} x", "'meta' is not valid JSON (extra data"),
        ("\ufeff{" + '"V_ref_mps": 179, ' + _META + "}", "'meta' is not valid JSON"),
        ('{"V_ref_mps": 179, ' + _META + ",}", "'meta' is not valid JSON (expecting property name"),
        ('{"V_ref_mps": "17 9", ' + _META + "}", "meta field 'V_ref_mps' is not a number"),
        ('{"V_ref_mps": "tab\there", ' + _META + "}", "'meta' is not valid JSON (invalid control character"),
        ('{"V_ref_mps": ' + "1" * 4301 + ", " + _META + "}", "'meta' is not valid JSON (an integer of more digits"),
        ('{"V_ref_mps": 179, "span_m": Infinity, "CL": 0.3}', "meta field 'span_m' must be positive and finite"),
        ('{"V_ref_mps": 0179, ' + _META + "}", "'meta' is not valid JSON"),
        ("[" * 2000 + "]" * 2000, "'meta' is not valid JSON (nested too deeply"),
    ],
)
def test_meta_that_python_refuses_is_refused(harness, small_table, work, text, phrase):
    arrays = _tiny(small_table)
    arrays["meta"] = np.array(text)
    npz = write_npz(work / "meta_bad.npz", arrays)
    with pytest.raises((WakeTableError, RecursionError)):  # json's recursion limit is not a ValueError
        load_table(npz)
    (line,), _ = load_many(harness, [npz])
    assert line.startswith(f"ERR wake table {npz}: ") and phrase in line, line
