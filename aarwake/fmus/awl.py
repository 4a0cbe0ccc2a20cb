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
    "mirror_map",
    "mirror_split",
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
    # the mirror-symmetric and antisymmetric blocks of response_T (mirror_split): the first n_plus
    # transformed onsets drive the first n_plus + m_plus transformed responses, the rest the rest
    ("n_plus", "I"),
    ("m_plus", "I"),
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
        "n x 3n: row j, the transformed circulations and induced velocity across the bound legs per unit "
        "transformed normal onset j (mirror_split: block-diagonal, the blocks' other entries 0 and not read)",
    ),
    ("onset_index", "int32_t", (0, 2, 0), "n x 2: the normal onsets each transformed onset is made of"),
    ("onset_coef", "double", (0, 2, 0), "n x 2: and their coefficients"),
    (
        "response_index",
        "int32_t",
        (0, 6, 0),
        "3n x 2: the transformed responses each circulation (n), then "
        "induced velocity across a bound leg (2n), is made of",
    ),
    ("response_coef", "double", (0, 6, 0), "3n x 2: and their coefficients"),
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


#: the mirror in the receiver's plane of symmetry, y -> -y (body axes)
_MIRROR = np.array([1.0, -1.0, 1.0])


def mirror_map(lattice: ReceiverLattice):
    """(m, s): panel m[p] is panel p's mirror image, its normal s[p] times the mirrored normal; None if the
    lattice is not mirror-symmetric (to 1e-9 of its size)."""
    n = lattice.n
    cp = lattice.points_B_m[:n]
    size = max(1.0, float(np.abs(cp).max()))
    distance = np.linalg.norm(cp[None, :, :] - (cp * _MIRROR)[:, None, :], axis=2)
    m = distance.argmin(axis=1)
    if distance[np.arange(n), m].max() > 1e-9 * size or not np.array_equal(m[m], np.arange(n)):
        return None
    s = np.einsum("ij,ij->i", lattice.normal_B[m], lattice.normal_B * _MIRROR)
    if np.abs(np.abs(s) - 1.0).max() > 1e-9 or not np.array_equal(np.sign(s), np.sign(s)[m]):
        return None
    return m, np.sign(s)


def across_bound_legs(lattice: ReceiverLattice, mirror=None) -> np.ndarray:
    """E (n, 3, 2): two unit vectors across each bound leg, body axes. Kutta-Joukowski's v x l has no part
    of v along the leg, so the induced velocity at a bound leg enters the loads only through its two
    components across it: the step computes those (2n rows) instead of all three (3n). With the lattice's
    mirror map, a mirror image's are the mirrored vectors and a leg in the plane of symmetry's lie in it
    and across it, so that the components mirror as the lattice does."""
    along = lattice.legs_B_m[:, 1]
    along = along / np.linalg.norm(along, axis=1, keepdims=True)
    least = np.eye(3)[np.argmin(np.abs(along), axis=1)]  # the axis least along the leg
    if mirror is not None:
        m = mirror[0]
        least[m == np.arange(lattice.n)] = (0.0, 1.0, 0.0)
    e1 = np.cross(along, least)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    E = np.stack([e1, np.cross(along, e1)], axis=-1)
    if mirror is not None:
        images = np.flatnonzero(mirror[0] < np.arange(lattice.n))
        E[images] = E[mirror[0][images]] * _MIRROR[None, :, None]
    return E


def _split(signed):
    """(forward rows, their coefficients, the inverse's rows and coefficients, the count of the +1 part) of
    the signed involution ``signed`` (m, s): the forward transform takes v to its mirror-symmetric parts
    v_p + s_p v_m(p) (and v_p alone for m(p) = p, s_p = 1), then its antisymmetric ones."""
    m, s = signed
    plus, minus = [], []
    for p in range(len(m)):
        q = int(m[p])
        if q == p:
            (plus if s[p] > 0 else minus).append(((p, 1.0), (p, 0.0)))
        elif p < q:
            plus.append(((p, 1.0), (q, float(s[p]))))
            minus.append(((p, 1.0), (q, -float(s[p]))))
    rows = plus + minus
    forward = np.zeros((len(m), len(m)))
    for r, ((a, ca), (b, cb)) in enumerate(rows):
        forward[r, a] += ca
        forward[r, b] += cb
    return forward, len(plus)


def _signed_match(R, RP, m2):
    """s2 with (R P)[r] = s2[r] R[m2[r]] for every row r (to rounding), or None."""
    scale = np.abs(R).max()
    s2 = np.sign(np.einsum("ij,ij->i", RP, R[m2]))
    if np.abs(RP - s2[:, None] * R[m2]).max() > 1e-9 * scale:
        return None
    return s2


def mirror_split(lattice: ReceiverLattice, E, response):
    """The response (3n x n: circulations, then induced velocity across the bound legs, per unit normal
    onset) in the lattice's mirror-symmetric and antisymmetric parts, where it is block-diagonal: a step's
    product then reads half the matrix. (transformed response (3n x n), onset transform (n x n), inverse
    response transform (3n x 3n), n_plus, m_plus); a lattice without the symmetry: the identity, n_plus = n."""
    n = lattice.n
    identity = (response, np.eye(n), np.eye(3 * n), n, 2 * n)
    mirror = mirror_map(lattice)
    if mirror is None:
        return identity
    m, s = mirror
    P = np.zeros((n, n))
    P[np.arange(n), m] = s
    m2 = (2 * m[:, None] + np.arange(2)).reshape(-1)
    s2 = _signed_match(response[n:], response[n:] @ P, m2)
    if s2 is None or np.abs(P @ response[:n] @ P - response[:n]).max() > 1e-9 * np.abs(response[:n]).max():
        return identity
    T, n_plus = _split((m, s))
    T2, m_plus = _split((m2, s2))
    # the responses' order: plus circulations, plus induced, minus circulations, minus induced
    order = np.concatenate(
        [np.arange(n_plus), n + np.arange(m_plus), np.arange(n_plus, n), n + np.arange(m_plus, 2 * n)]
    )
    out = np.zeros((3 * n, 3 * n))
    out[:n, :n], out[n:, n:] = T, T2
    out = out[order]
    transformed = out @ response @ np.linalg.inv(T)
    off = max(
        np.abs(transformed[: n_plus + m_plus, n_plus:]).max(), np.abs(transformed[n_plus + m_plus :, :n_plus]).max()
    )
    if off > 1e-9 * np.abs(transformed).max():
        return identity
    transformed[: n_plus + m_plus, n_plus:] = 0.0
    transformed[n_plus + m_plus :, :n_plus] = 0.0
    return transformed, T, np.linalg.inv(out), n_plus, m_plus


def _two_per_row(matrix):
    """(indices, coefficients), each (rows, 2), of a matrix with at most two nonzeros a row."""
    index = np.zeros((matrix.shape[0], 2), np.int64)
    coef = np.zeros((matrix.shape[0], 2))
    for r, row in enumerate(matrix):
        nz = np.flatnonzero(np.abs(row) > 1e-12)
        if nz.size > 2:  # pragma: no cover - mirror_split's transforms have at most two
            raise AssertionError("a transform row has more than two entries")
        index[r, : nz.size], coef[r, : nz.size] = nz, row[nz]
        index[r, nz.size :] = nz[0] if nz.size else 0
    return index, coef


def _body_arrays(lattice: ReceiverLattice) -> dict:
    n = lattice.n
    mirror = mirror_map(lattice)
    E = across_bound_legs(lattice, mirror)
    across = np.einsum("pce,pcj->pej", E, lattice.bound_influence.reshape(n, 3, n)).reshape(2 * n, n)
    # the circulation and the induced velocity across the bound legs, both one product with the normal onsets
    response, forward, inverse, n_plus, m_plus = mirror_split(
        lattice, E, np.vstack([lattice.solve, across @ lattice.solve])
    )
    onset_index, onset_coef = _two_per_row(forward)
    response_index, response_coef = _two_per_row(inverse)
    # the loads of the bound legs' induced velocity: the bound leg's columns of loads_matrix on E
    bound_columns = lattice.loads_matrix.reshape(9, n, 3, 3)[:, :, 1, :]
    induced_columns = np.einsum("rpc,pce->rpe", bound_columns, E).reshape(9, 2 * n)
    return {
        "points_B_m": lattice.points_B_m.T,
        "normal_B": lattice.normal_B.T,
        "response_T": response.T,
        "onset_index": onset_index,
        "onset_coef": onset_coef,
        "response_index": response_index,
        "response_coef": response_coef,
        "loads_matrix": np.hstack([lattice.loads_matrix, induced_columns])[:6],
        "no_wake_form": no_wake_loads_form(lattice),
        "force_index": lattice.force_index,
        "surface": np.array([SURFACES.index(kind) if kind in SURFACES else -1 for kind in lattice.surface_kind]),
        "n_plus": n_plus,
        "m_plus": m_plus,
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
        if ctype == "double" and len(body) % 8:  # pragma: no cover - the C reader casts its block
            raise AssertionError(f"{name}: a double array at an offset not a multiple of 8 (reorder BODY_ARRAYS)")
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
        "n_plus": int(arrays["n_plus"]),
        "m_plus": int(arrays["m_plus"]),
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
