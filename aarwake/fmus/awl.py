"""The native loads FMU's binary receiver lattice (``.awl``): its one layout declaration.

What :mod:`aarwake.runtime.loads` precomputes for a receiver (:class:`~aarwake.runtime.loads.ReceiverLattice`),
in the arrangement the C step (fmu_src/native/aarwake_loads_model.c) reads without copying:
structure of arrays for the points and normals; the circulation and the induced velocity at the
bound legs as one response to the normal onsets, transposed so that its product is a sequence of
contiguous multiply-adds (``y += A[:, j] x_j``), the induced velocity only across each leg (the
part along it gives no load: :func:`across_bound_legs`); and the loads of the air seen without the
wake as a quadratic form in the six numbers that decide them (the freestream in body axes and the
body rates: :func:`no_wake_loads_form`), so that a step computes the lattice's loads once, with
the wake.

:data:`HEADER_FIELDS`, :data:`BODY_ARRAYS` and :data:`LIMITS` are the format: :func:`lattice_bytes`
packs with them, :func:`read_lattice` unpacks with them, and :func:`layout_header` writes the C
reader's offsets, array list and limits from the same tuples into ``aarwake_awl_layout.h``. A
CRC-32 (zlib's) of the whole file, its own field read as zero, guards against a damaged file.
"""

from __future__ import annotations

import json
import struct
import zlib
from pathlib import Path

import numpy as np

from ..errors import FmuBuildError
from ..runtime.loads import ReceiverLattice, ReceiverResourceError, _skew

__all__ = [
    "LATTICE_MAGIC",
    "LATTICE_VERSION",
    "LATTICE_SUFFIX",
    "LATTICE_LAYOUT_HEADER",
    "HEADER_FIELDS",
    "HEADER_OFFSETS",
    "BODY_ARRAYS",
    "LIMITS",
    "SURFACES",
    "lattice_bytes",
    "read_lattice",
    "layout_header",
    "no_wake_loads_form",
    "across_bound_legs",
]

LATTICE_MAGIC = b"AARWAKEL"
LATTICE_VERSION = 1
LATTICE_SUFFIX = ".awl"
#: 0x01020304 read little-endian: a file written with another byte order is refused
BYTE_ORDER_MARK = 0x01020304
HEADER_BYTES = 128
LATTICE_LAYOUT_HEADER = "aarwake_awl_layout.h"

#: the header's fields in file order, little-endian: (name, struct code); zero padding to HEADER_BYTES
HEADER_FIELDS = (
    ("magic", "8s"),
    ("version", "I"),
    ("byte_order_mark", "I"),
    ("n_panels", "I"),
    ("n_points", "I"),  # control points (n_panels), then the distinct force points
    ("header_bytes", "I"),
    ("crc32", "I"),  # zlib.crc32 of the whole file with these 4 bytes read as zero
    ("file_bytes", "Q"),
    ("S_ref_m2", "d"),
    ("b_ref_m", "d"),
    ("c_ref_m", "d"),
    ("mach", "d"),  # the Mach number of the lattice's Prandtl-Glauert factor
    ("n_meta_bytes", "I"),  # the JSON meta (receiver name and file, generator) after the arrays
    ("reserved", "I"),
)

#: the body's arrays in file order: (name, C type, element count as (n^2, n, k) coefficients, meaning);
#: n panels, k points. Float64 for "double", int32 for "int32_t".
BODY_ARRAYS = (
    ("points_B_m", "double", (0, 0, 3), "points, body axes from the CG, m: the x row, y row, z row (3 x k)"),
    ("normal_B", "double", (0, 3, 0), "unit normals of the control points: the x, y, z rows (3 x n)"),
    (
        "response_T",
        "double",
        (3, 0, 0),
        "n x 3n: row j, the circulations (n), then the bound legs' induced velocity across each leg (2n), per "
        "unit normal onset j",
    ),
    (
        "loads_matrix",
        "double",
        (0, 66, 0),
        "6 x 11n: force and moment per unit Gamma v of each (panel, leg, component), then per unit Gamma times "
        "each across-leg induced component (the rolling moment of a surface: its panels' part of row 3)",
    ),
    (
        "no_wake_form",
        "double",
        (0, 0, 0),
        "9 x 6 x 6: the loads without the wake, s^T Q_r s / rho, s = (freestream, rates), body axes",
    ),
    ("force_index", "int32_t", (0, 3, 0), "row of points_B_m of each on-surface leg's mid-point, (panel, leg)"),
    ("surface", "int32_t", (0, 1, 0), "each panel's surface: 0 wing, 1 tailplane, 2 fin (SURFACES), -1 another"),
)
#: the surfaces whose rolling moments the loads FMU gives, in its order (dC_l_wing, dC_l_tail, dC_l_fin)
SURFACES = ("wing", "tailplane", "fin")
#: the fixed part of an array's element count (no_wake_form: 9 x 6 x 6)
BODY_FIXED = {"no_wake_form": 9 * 6 * 6}

#: what both sides accept: far beyond any receiver this project makes, and small enough that no size
#: computation of the C reader overflows
LIMITS = {"MAX_PANELS": 4_000, "MAX_META_BYTES": 65_536}

_STRUCT = struct.Struct("<" + "".join(code for _, code in HEADER_FIELDS))
_HEADER = struct.Struct(_STRUCT.format + f"{HEADER_BYTES - _STRUCT.size}x")
_BYTES = {"double": 8, "int32_t": 4}
_DTYPES = {"double": "<f8", "int32_t": "<i4"}


def _offsets() -> dict:
    out, at = {}, 0
    for name, code in HEADER_FIELDS:
        out[name] = at
        at += struct.calcsize("<" + code)
    return out


#: name -> byte offset of each header field
HEADER_OFFSETS = _offsets()


def _count(name, counts, n, k):
    a, b, c = counts
    return a * n * n + b * n + c * k + BODY_FIXED.get(name, 0)


def layout_header() -> str:
    """The C header ``aarwake_awl_layout.h``: the header's offsets, the body's arrays (an X-macro) and the limits."""
    lines = [
        "/* Generated by aarwake.fmus.awl (the .awl layout, declared once there) at FMU build time:",
        " * do not edit; edit HEADER_FIELDS, BODY_ARRAYS or LIMITS and rebuild. */",
        "#ifndef AARWAKE_AWL_LAYOUT_H",
        "#define AARWAKE_AWL_LAYOUT_H",
        "",
        f'#define AW_AWL_MAGIC "{LATTICE_MAGIC.decode("ascii")}"',
        f"#define AW_AWL_MAGIC_BYTES {len(LATTICE_MAGIC)}",
        f"#define AW_AWL_VERSION {LATTICE_VERSION}u",
        f"#define AW_AWL_BYTE_ORDER_MARK 0x{BYTE_ORDER_MARK:08x}u",
        f"#define AW_AWL_HEADER_BYTES {HEADER_BYTES}u",
        "",
        "/* byte offset of each header field (little-endian) */",
    ]
    lines += [f"#define AW_AWL_AT_{name} {at}" for name, at in HEADER_OFFSETS.items()]
    lines += [
        "",
        "/* the body's arrays in file order: X(name, C type, coefficients of n^2, n and k, fixed count) */",
        "#define AW_AWL_ARRAYS(X) \\",
    ]
    lines += [
        f"    X({name}, {ctype}, {a}, {b}, {c}, {BODY_FIXED.get(name, 0)}) \\"
        for name, ctype, (a, b, c), _ in BODY_ARRAYS
    ]
    lines += ["", "/* limits the Python writer and this reader share */"]
    lines += [f"#define AW_AWL_{name} {value}u" for name, value in LIMITS.items()]
    lines += ["", "#endif", ""]
    return "\n".join(lines)


# ---------------------------------------------------------------------- the arrays
def _onset_basis(points_B_m):
    """E (k, 3, 6): the onset at each point without the wake is E s, s = (freestream (3), rates (3)):
    freestream - omega x r = freestream + [r]x omega."""
    k = points_B_m.shape[0]
    E = np.zeros((k, 3, 6))
    E[:, :, :3] = np.eye(3)
    E[:, :, 3:] = _skew(points_B_m)
    return E


def no_wake_loads_form(lattice: ReceiverLattice) -> np.ndarray:
    """Q (9, 6, 6): :func:`aarwake.runtime.loads.lattice_loads` of the air seen without the wake, per unit
    density, as s^T Q_r s for each of the 9 loads r, s = (L_RT (-V, 0, 0), (p, q, r)).

    Without the wake the onset is linear in s, so the circulation and every leg's velocity are too, and
    each load (rho Gamma times a velocity, summed) is a quadratic form in s; the step evaluates these 9
    forms instead of a second pass of the lattice's matrix products (the same loads within rounding)."""
    n = lattice.n
    E = _onset_basis(lattice.points_B_m)  # (k, 3, 6)
    normal_onset = np.einsum("ic,icm->im", lattice.normal_B, E[:n])  # (n, 6)
    G = lattice.solve @ normal_onset  # circulation per unit s, (n, 6)
    bound = lattice.force_index[:, 1]
    vb = E[bound] + (lattice.bound_influence @ G).reshape(n, 3, 6)  # bound legs' velocity, (n, 3, 6)
    W = E[lattice.force_index].copy()  # (n, 3 legs, 3, 6)
    W[:, 1] = vb
    W = W.reshape(9 * n, 6)
    Gj = np.repeat(G, 9, axis=0)  # the circulation of each column's panel, (9 n, 6)
    Q = np.einsum("rj,ja,jb->rab", lattice.loads_matrix, Gj, W)
    return 0.5 * (Q + Q.transpose(0, 2, 1))  # the symmetric part: the same form


def across_bound_legs(lattice: ReceiverLattice) -> np.ndarray:
    """E (n, 3, 2): two unit vectors across each bound leg, body axes. Kutta-Joukowski's v x l has no part
    of v along the leg, so the induced velocity at a bound leg enters the loads only through its two
    components across it: the step computes those (2n rows) instead of all three (3n)."""
    along = lattice.legs_B_m[:, 1]
    along = along / np.linalg.norm(along, axis=1, keepdims=True)
    least = np.eye(3)[np.argmin(np.abs(along), axis=1)]  # the axis least along the leg
    e1 = np.cross(along, least)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    return np.stack([e1, np.cross(along, e1)], axis=-1)


def _body_arrays(lattice: ReceiverLattice) -> dict:
    n = lattice.n
    E = across_bound_legs(lattice)
    across = np.einsum("pce,pcj->pej", E, lattice.bound_influence.reshape(n, 3, n)).reshape(2 * n, n)
    # the circulation and the induced velocity across the bound legs, both one product with the normal onsets
    response = np.vstack([lattice.solve, across @ lattice.solve])
    # the loads of the bound legs' induced velocity: the bound leg's columns of loads_matrix on E
    bound_columns = lattice.loads_matrix.reshape(9, n, 3, 3)[:, :, 1, :]
    induced_columns = np.einsum("rpc,pce->rpe", bound_columns, E).reshape(9, 2 * n)
    return {
        "points_B_m": lattice.points_B_m.T,
        "normal_B": lattice.normal_B.T,
        "response_T": response.T,
        "loads_matrix": np.hstack([lattice.loads_matrix, induced_columns])[:6],
        "surface": np.array([SURFACES.index(kind) if kind in SURFACES else -1 for kind in lattice.surface_kind]),
        "no_wake_form": no_wake_loads_form(lattice),
        "force_index": lattice.force_index,
    }


def lattice_bytes(lattice: ReceiverLattice) -> bytes:
    """The ``.awl`` form of a receiver lattice (its meta as JSON after the arrays)."""
    n, k = lattice.n, lattice.points_B_m.shape[0]
    if n > LIMITS["MAX_PANELS"]:
        raise FmuBuildError(
            f"receiver {lattice.source}: {n} panels, beyond the binary lattice's {LIMITS['MAX_PANELS']}"
        )
    arrays = _body_arrays(lattice)
    body = b""
    for name, ctype, counts, _ in BODY_ARRAYS:
        a = np.ascontiguousarray(arrays[name], dtype=_DTYPES[ctype])
        if a.size != _count(name, counts, n, k):  # pragma: no cover - a layout error
            raise AssertionError(f"{name}: {a.size} values, the layout says {_count(name, counts, n, k)}")
        body += a.tobytes()
    meta = json.dumps(lattice.meta, sort_keys=True).encode("utf-8")
    if len(meta) > LIMITS["MAX_META_BYTES"]:
        raise FmuBuildError(f"receiver {lattice.source}: its meta is over {LIMITS['MAX_META_BYTES']} bytes")
    body += meta
    m = lattice.meta
    fields = {
        "magic": LATTICE_MAGIC,
        "version": LATTICE_VERSION,
        "byte_order_mark": BYTE_ORDER_MARK,
        "n_panels": n,
        "n_points": k,
        "header_bytes": HEADER_BYTES,
        "crc32": 0,
        "file_bytes": HEADER_BYTES + len(body),
        "S_ref_m2": m["S_ref_m2"],
        "b_ref_m": m["b_ref_m"],
        "c_ref_m": m["c_ref_m"],
        "mach": m["mach"],
        "n_meta_bytes": len(meta),
        "reserved": 0,
    }
    data = bytearray(_HEADER.pack(*(fields[name] for name, _ in HEADER_FIELDS)) + body)
    struct.pack_into("<I", data, HEADER_OFFSETS["crc32"], zlib.crc32(data))
    return bytes(data)


def read_lattice(path) -> dict:
    """The header fields and arrays of a ``.awl`` file (for checks and tests); raises
    :class:`~aarwake.runtime.loads.ReceiverResourceError` naming the file if it is not one."""
    path = Path(path)
    data = bytearray(path.read_bytes())
    if len(data) < HEADER_BYTES or data[: len(LATTICE_MAGIC)] != LATTICE_MAGIC:
        raise ReceiverResourceError(f"receiver lattice {path}: not an aarwake binary lattice (no AARWAKEL header)")
    h = dict(zip((name for name, _ in HEADER_FIELDS), _HEADER.unpack_from(data)))
    struct.pack_into("<I", data, HEADER_OFFSETS["crc32"], 0)
    if h["version"] != LATTICE_VERSION or h["file_bytes"] != len(data) or zlib.crc32(data) != h["crc32"]:
        raise ReceiverResourceError(f"receiver lattice {path}: damaged (version, size or checksum do not match)")
    n, k = h["n_panels"], h["n_points"]
    offset, out = HEADER_BYTES, dict(h)
    for name, ctype, counts, _ in BODY_ARRAYS:
        count = _count(name, counts, n, k)
        out[name] = np.frombuffer(bytes(data), _DTYPES[ctype], count, offset)
        offset += _BYTES[ctype] * count
    out["meta"] = json.loads(bytes(data[offset : offset + h["n_meta_bytes"]]).decode("utf-8"))
    return out
