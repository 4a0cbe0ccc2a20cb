"""The wake-table file: load, validate, interpolate (what the FMU needs). numpy only.

File contract (docs/table_format.md, docs/conventions.md), an ``.npz`` archive:

    x, y, z     (n,) each        strictly increasing grid coordinates, m, tanker axes
    vel         (nx, ny, nz, 3)  induced (U, V, W) / V_ref, tanker axes
    grad        (nx, ny, nz, 3, 3)  grad[..., i, j] = d(v_j / V_ref) / d x_i, 1/m
    segments    (N, 2, 3)        the straight vortex segments (start, end), m, tanker axes
    gamma       (N,)             segment circulation / V_ref, m
    meta        scalar string    JSON: flight condition, geometry, generator settings

Interpolation is trilinear on the (possibly non-uniform) tensor grid, velocity and gradient
alike. Outside the grid the position is clamped to the nearest point of the grid's box (the
values there are used), so the outputs stay finite and continuous; ``in_table`` is False.
Velocities scale with V_tanker / V_ref (exact at fixed CL and Mach).
"""

from __future__ import annotations

import json
import math
import zipfile
from bisect import bisect_right
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import AarwakeError

__all__ = ["WakeTableError", "WakeTable", "load_table", "read_table_meta", "REQUIRED_META", "TABLE_KEYS"]

#: meta fields every table must carry (more are allowed)
REQUIRED_META = ("V_ref_mps", "span_m")


class WakeTableError(AarwakeError):
    """A wake-table file is missing, unreadable or breaks the file contract."""


def _fail(path, problem):
    raise WakeTableError(f"wake table {path}: {problem}")


@dataclass
class WakeTable:
    """A tabulated tanker wake (see the module docstring for the arrays and their units)."""

    x_m: np.ndarray
    y_m: np.ndarray
    z_m: np.ndarray
    vel: np.ndarray
    grad: np.ndarray
    segments_m: np.ndarray
    gamma_m: np.ndarray
    meta: dict
    source: str = "<memory>"
    #: the file's keys beyond the contract's (e.g. the landmarks, docs/table_format.md), kept as read
    extra: dict = field(default_factory=dict, repr=False)

    def __post_init__(self):
        self.validate()
        self._values_array = None
        self._axes = (np.asarray(self.x_m, float), np.asarray(self.y_m, float), np.asarray(self.z_m, float))
        self._lo = np.array([a[0] for a in self._axes])
        self._hi = np.array([a[-1] for a in self._axes])
        # Python lists for the one-point path: bisect on a list costs ~0.1 us, searchsorted ~1 us
        self._axes_list = tuple(a.tolist() for a in self._axes)
        self._last_cell = None

    # ------------------------------------------------------------------ properties
    @property
    def _values(self):
        """Velocity and gradient at the nodes, one (nx, ny, nz, 12) float64 array (a single gather serves
        both), made at the first interpolation: 16 MB and 50 ms that the loads FMU, which interpolates
        the velocity alone (:mod:`.loads`), never spends."""
        if self._values_array is None:
            nx, ny, nz = self.shape
            self._values_array = np.ascontiguousarray(
                np.concatenate((self.vel.reshape(nx, ny, nz, 3), self.grad.reshape(nx, ny, nz, 9)), axis=3),
                dtype=np.float64,
            )
        return self._values_array

    @property
    def shape(self):
        return (len(self.x_m), len(self.y_m), len(self.z_m))

    @property
    def V_ref_mps(self) -> float:
        return float(self.meta["V_ref_mps"])

    @property
    def span_m(self) -> float:
        return float(self.meta["span_m"])

    @property
    def bounds_m(self):
        """((x_min, x_max), (y_min, y_max), (z_min, z_max)) of the grid, m, tanker axes."""
        return tuple((float(a[0]), float(a[-1])) for a in self._axes)

    # ------------------------------------------------------------------ checks
    def validate(self):
        """Raise :class:`WakeTableError` naming the problem if the arrays break the contract."""
        src = self.source
        for name in ("x_m", "y_m", "z_m"):
            a = np.asarray(getattr(self, name))
            key = name[0]
            if a.ndim != 1 or a.size < 2:
                _fail(src, f"grid axis '{key}' must be 1-D with at least 2 points, got shape {a.shape}")
            if not np.all(np.isfinite(a)):
                _fail(src, f"grid axis '{key}' has non-finite values")
            if not np.all(np.diff(a) > 0):
                _fail(src, f"grid axis '{key}' is not strictly increasing")
        nx, ny, nz = self.shape
        if np.shape(self.vel) != (nx, ny, nz, 3):
            _fail(src, f"'vel' has shape {np.shape(self.vel)}, expected {(nx, ny, nz, 3)} from the grid")
        if np.shape(self.grad) != (nx, ny, nz, 3, 3):
            _fail(src, f"'grad' has shape {np.shape(self.grad)}, expected {(nx, ny, nz, 3, 3)} from the grid")
        for key, arr in (("vel", self.vel), ("grad", self.grad)):
            if not np.all(np.isfinite(arr)):
                _fail(src, f"'{key}' has non-finite values")
        seg = np.asarray(self.segments_m)
        if seg.ndim != 3 or seg.shape[1:] != (2, 3):
            _fail(src, f"'segments' has shape {seg.shape}, expected (N, 2, 3)")
        if np.shape(self.gamma_m) != (seg.shape[0],):
            _fail(src, f"'gamma' has shape {np.shape(self.gamma_m)}, expected ({seg.shape[0]},) to match 'segments'")
        _check_meta(src, self.meta)

    # ------------------------------------------------------------------ sampling
    def contains(self, position_T_m):
        """True where a position (..., 3), m, tanker axes, lies inside the grid's box."""
        p = np.asarray(position_T_m, dtype=float)
        return np.all((p >= self._lo) & (p <= self._hi), axis=-1)

    def interpolate(self, position_T_m):
        """Trilinear interpolation at positions (..., 3), m, tanker axes.

        Returns (vel (..., 3), grad (..., 3, 3), inside (...)): velocity / V_ref and
        gradient / V_ref (1/m) in tanker axes, and whether each position was inside the grid.
        Positions outside are clamped to the grid's box (documented rule); NaN positions
        raise ValueError (the caller decides what a bad input means).
        """
        p = np.asarray(position_T_m, dtype=float)
        if p.shape[-1:] != (3,):
            raise ValueError(f"positions must have shape (..., 3), got {p.shape}")
        if not np.all(np.isfinite(p)):
            raise ValueError("positions must be finite")
        lead = p.shape[:-1]
        q = p.reshape(-1, 3)
        inside = np.all((q >= self._lo) & (q <= self._hi), axis=1)
        (ix, tx), (iy, ty), (iz, tz) = (_cells(axis, q[:, k]) for k, axis in enumerate(self._axes))
        # the 8 corners in the one-point path's order (z fastest, then y, then x) and its weights
        di, dj, dk = (np.array(c)[:, None] for c in zip(*_CORNERS))
        corners = self._values[ix + di, iy + dj, iz + dk]  # (8, n, 12)
        c = np.einsum("kn,knc->nc", np.array(_corner_weights(tx, ty, tz)), corners)
        vel = c[:, :3].reshape(lead + (3,))
        grad = c[:, 3:].reshape(lead + (3, 3))
        return vel, grad, inside.reshape(lead)

    def interpolate_point(self, x_m, y_m, z_m, scale=1.0):
        """:meth:`interpolate` for one position given as three floats, m, tanker axes: the fast path.

        The same clamp rule and the same weights (:func:`_corner_weights`) as :meth:`interpolate`,
        evaluated on floats for one point so that a co-simulation step costs a few microseconds (the FMU
        calls it every step). Returns (values (12,), inside): values[:3] is velocity / V_ref,
        values[3:] the gradient / V_ref flattened row by row (grad[i, j] at 3 + 3 i + j), 1/m,
        both times ``scale`` (pass V_tanker to get m/s and 1/s). Non-finite coordinates raise
        ValueError.

        The cell of the last inside position and its 8 corner values are kept: a receiver moves
        centimetres per step, so most steps reuse them and skip the search and the gather.
        """
        cell = self._last_cell
        if cell is not None:
            x0, x1, y0, y1, z0, z1, rx, ry, rz, block = cell
        # (a non-finite coordinate fails these comparisons: it is refused below)
        if cell is not None and x0 <= x_m <= x1 and y0 <= y_m <= y1 and z0 <= z_m <= z1:
            tx = (x_m - x0) * rx
            ty = (y_m - y0) * ry
            tz = (z_m - z0) * rz
            inside = True
        else:
            if not (math.isfinite(x_m) and math.isfinite(y_m) and math.isfinite(z_m)):
                raise ValueError("positions must be finite")
            ax, ay, az = self._axes_list
            inside = ax[0] <= x_m <= ax[-1] and ay[0] <= y_m <= ay[-1] and az[0] <= z_m <= az[-1]
            ix, tx = _cell(ax, x_m)
            iy, ty = _cell(ay, y_m)
            iz, tz = _cell(az, z_m)
            # corner order z fastest, then y, then x (the weights below follow it)
            block = self._values[ix : ix + 2, iy : iy + 2, iz : iz + 2].reshape(8, 12)
            if inside:
                self._last_cell = (
                    ax[ix],
                    ax[ix + 1],
                    ay[iy],
                    ay[iy + 1],
                    az[iz],
                    az[iz + 1],
                    1.0 / (ax[ix + 1] - ax[ix]),
                    1.0 / (ay[iy + 1] - ay[iy]),
                    1.0 / (az[iz + 1] - az[iz]),
                    block,
                )
        return np.dot(_corner_weights(tx, ty, tz, scale), block), inside

    @classmethod
    def load(cls, path) -> "WakeTable":
        return load_table(path)


#: the corners (di, dj, dk) of a grid cell in the order both interpolation paths use: z fastest,
#: then y, then x (that of ``values[ix:ix + 2, iy:iy + 2, iz:iz + 2].reshape(8, 12)``)
_CORNERS = tuple((i, j, k) for i in (0, 1) for j in (0, 1) for k in (0, 1))


def _corner_weights(tx, ty, tz, scale=1.0):
    """The trilinear weights of the 8 corners (order :data:`_CORNERS`) at fractions tx, ty, tz of
    a cell, times ``scale``: the one interpolation formula, for floats (the FMU's step) or arrays."""
    sx, sy, sz = 1.0 - tx, 1.0 - ty, 1.0 - tz
    sxy, sxty, txsy, txty = scale * sx * sy, scale * sx * ty, scale * tx * sy, scale * tx * ty
    return (sxy * sz, sxy * tz, sxty * sz, sxty * tz, txsy * sz, txsy * tz, txty * sz, txty * tz)


def _cells(axis, q):
    """:func:`_cell` for an array of coordinates: (cell indices, fractions), the same clamp rule."""
    last = axis.size - 2
    i = np.clip(np.searchsorted(axis, q, side="right") - 1, 0, last)
    t = np.clip((q - axis[i]) / (axis[i + 1] - axis[i]), 0.0, 1.0)
    return i, t


def _cell(axis, q):
    """(index i of the cell [axis[i], axis[i+1]] holding q clamped to the axis, fraction in it)."""
    last = len(axis) - 2
    if q <= axis[0]:
        return 0, 0.0
    if q >= axis[-1]:
        return last, 1.0
    i = min(bisect_right(axis, q) - 1, last)
    a = axis[i]
    return i, (q - a) / (axis[i + 1] - a)


TABLE_KEYS = ("x", "y", "z", "vel", "grad", "segments", "gamma", "meta")


def _check_meta(src, meta):
    if not isinstance(meta, dict):
        _fail(src, "'meta' must be a JSON object")
    for key in REQUIRED_META:
        if key not in meta:
            _fail(src, f"'meta' lacks the field '{key}'")
        try:
            value = float(meta[key])
        except (TypeError, ValueError):
            _fail(src, f"meta field '{key}' is not a number: {meta[key]!r}")
        if not (np.isfinite(value) and value > 0):
            _fail(src, f"meta field '{key}' must be positive and finite, got {value}")


def _parse_meta(path, meta_array) -> dict:
    try:
        meta = json.loads(str(meta_array[()]))
    except (ValueError, TypeError) as exc:
        _fail(path, f"'meta' is not valid JSON ({exc})")
    return meta


def _readable_archive(path) -> Path:
    """``path`` as a Path if it is a zip archive (every .npz is one), else :class:`WakeTableError`.

    Checked before numpy opens it: numpy takes any other file for a pickle and says so.
    """
    path = Path(path)
    if not path.is_file():
        _fail(path, "no such file (give the path of a .npz table written by 'aarwake regenerate')")
    if not zipfile.is_zipfile(path):
        _fail(
            path,
            "not a readable .npz archive: the file is not a zip archive, which every .npz is "
            "(give the path of a .npz table written by 'aarwake regenerate')",
        )
    return path


def read_table_meta(path) -> dict:
    """The meta dict of a table file, checked for the required fields, without reading the grid.

    Cheap (only the 'meta' member of the archive is decompressed): the FMU uses it at
    instantiation to check its embedded table and take the starts that depend on it (x: one span behind).
    """
    path = _readable_archive(path)
    try:
        with np.load(path, allow_pickle=False) as npz:
            missing = [k for k in TABLE_KEYS if k not in npz.files]
            if missing:
                _fail(path, f"missing key(s) {', '.join(missing)}")
            meta_array = npz["meta"]
    except WakeTableError:
        raise
    except Exception as exc:  # zipfile, pickle and format errors alike
        _fail(path, f"not a readable .npz archive ({type(exc).__name__}: {exc})")
    meta = _parse_meta(path, meta_array)
    _check_meta(path, meta)
    return meta


def load_table(path) -> WakeTable:
    """Load and validate a wake-table file; :class:`WakeTableError` names the file and problem."""
    path = _readable_archive(path)
    try:
        with np.load(path, allow_pickle=False) as npz:
            data = {k: npz[k] for k in npz.files}
    except Exception as exc:  # zipfile, pickle and format errors alike
        _fail(path, f"not a readable .npz archive ({type(exc).__name__}: {exc})")
    missing = [k for k in TABLE_KEYS if k not in data]
    if missing:
        _fail(path, f"missing key(s) {', '.join(missing)}")
    meta = _parse_meta(path, data["meta"])
    return WakeTable(
        x_m=data["x"],
        y_m=data["y"],
        z_m=data["z"],
        vel=data["vel"],
        grad=data["grad"],
        segments_m=data["segments"],
        gamma_m=data["gamma"],
        meta=meta,
        source=str(path),
        extra={k: v for k, v in data.items() if k not in TABLE_KEYS},
    )
