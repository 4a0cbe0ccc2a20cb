"""The receiver-loads model's every step: the receiver lattice in the tabulated wake. numpy only.

What the ``AARWakeLoads`` FMU runs and the package's exact-in-table model uses (one
implementation). Everything that does not depend on the inputs was computed when the FMU was
built (:mod:`aarwake.receiver.loads_model` writes it, :func:`load_receiver` reads it): the
lattice's points relative to the CG in body axes, its normals, the inverse of its
Prandtl-Glauert influence matrix (normalwash), the influence of the circulations on the bound
legs' mid-points, the on-surface leg vectors and their moment arms.

A step, for the receiver's CG at ``position_T_m`` with attitude L_RT, body rates omega,
tanker speed V and density rho:

1. the tanker-axes positions of the control points and the distinct force points;
2. the wake velocity there: trilinear interpolation of the table's velocity only (the
   table's clamp rule and corner weights, :mod:`.table`), times V (:class:`VelocityLookup`, which
   keeps the last step's cells and searches again only where a point left its cell);
3. the onset in body axes: L_RT (-V x_T + v_w) - omega x r (and the same without v_w);
4. the circulation (one matrix product) and the Kutta-Joukowski force on every on-surface
   leg, the bound leg's velocity adding what the lattice induces there, the trailing legs
   feeling the onset only (the lattice core's rule, :mod:`aarwake.lattice.forces`);
5. the increments: loads with the wake minus loads without it, body axes, about the CG.

Outside the table's grid a point is clamped to the grid's box (the table's rule) and
``in_table`` is False unless every lattice point is inside.

Every arrangement for speed here (the kept cells, the points' transpose, the weights from
broadcast factors, the onsets taken in one gather) performs the same IEEE operations in the same
order as the plain formulas, so the numbers are the same bit for bit; the tests hold it.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import AarwakeError
from .frames import dcm_one
from .velocity_lookup import VelocityLookup

__all__ = [
    "ReceiverLattice",
    "ReceiverResourceError",
    "VelocityLookup",
    "load_receiver",
    "receiver_from_arrays",
    "wake_increments",
    "LOADS_OUTPUTS",
    "RESOURCE_ARRAYS",
    "RESOURCE_FORMAT",
]

#: the order of :func:`wake_increments`' outputs (the FMU's Real output names)
LOADS_OUTPUTS = (
    "dF_x",
    "dF_y",
    "dF_z",
    "dM_x",
    "dM_y",
    "dM_z",
    "dC_X",
    "dC_Y",
    "dC_Z",
    "dC_l",
    "dC_m",
    "dC_n",
    "dC_l_wing",
    "dC_l_tail",
    "dC_l_fin",
)

#: the receiver resource's arrays: name -> (shape with n panels and k sample points, dtype kind)
RESOURCE_ARRAYS = {
    "points_B_m": ("k3", "f"),  # control points, then the distinct force points, body axes, from the CG
    "force_index": ("n3", "i"),  # row of points_B_m of every on-surface leg's mid-point
    "normal_B": ("n3", "f"),  # unit normals, body axes
    "solve": ("nn", "f"),  # -inverse(normalwash): circulation = solve @ (normal . onset)
    "bound_influence": ("3nn", "f"),  # lattice velocity at the bound legs' mid-points per unit circulation
    "legs_B_m": ("n33", "f"),  # on-surface leg vectors (te_a -> a, a -> b, b -> te_b)
    "arms_B_m": ("n33", "f"),  # their mid-points from the CG (moment arms)
    "surface_kind": ("n", "U"),  # wing | tailplane | fin of every panel
}
#: the resource file's format version (meta ``format``)
RESOURCE_FORMAT = 1
_BOUND_LEG = 1


class ReceiverResourceError(AarwakeError):
    """The receiver resource of a loads FMU is missing, unreadable or inconsistent."""


@dataclass
class ReceiverLattice:
    """A receiver lattice ready for :func:`wake_increments` (the arrays of :data:`RESOURCE_ARRAYS`)."""

    points_B_m: np.ndarray
    force_index: np.ndarray
    normal_B: np.ndarray
    solve: np.ndarray
    bound_influence: np.ndarray
    legs_B_m: np.ndarray
    arms_B_m: np.ndarray
    surface_kind: np.ndarray
    meta: dict
    source: str = "<memory>"

    def __post_init__(self):
        self.masks = {kind: self.surface_kind == kind for kind in ("wing", "tailplane", "fin")}
        for key in ("S_ref_m2", "b_ref_m", "c_ref_m", "mach"):
            self.meta[key] = float(self.meta[key])
        # Kutta-Joukowski, rho Gamma (v x l), as a matrix on v: v x l = -[l]x v; its moment about the
        # CG [r]x (v x l). Rows: force (3), moment (3), the rolling moment of wing, tailplane, fin;
        # columns: (panel, leg, component) of Gamma v. The loads are then one matrix product.
        force = -_skew(self.legs_B_m)  # (n, 3, 3, 3)
        moment = np.einsum("nlab,nlbc->nlac", _skew(self.arms_B_m), force)
        rows = [force[..., a, :] for a in range(3)] + [moment[..., a, :] for a in range(3)]
        rows += [
            np.where(self.masks[kind][:, None, None], moment[..., 0, :], 0.0) for kind in ("wing", "tailplane", "fin")
        ]
        self.loads_matrix = np.ascontiguousarray(np.stack([r.reshape(-1) for r in rows]))  # (9, 9 n)
        self.bound_influence_T = np.ascontiguousarray(self.bound_influence.T)
        self.solve_T = np.ascontiguousarray(self.solve.T)
        # lattice_loads' work rows hold the onsets at the points (3 k), then the bound legs' onsets
        # plus the induced velocity (3 n); every leg's onset is then one np.take from them, in the
        # order (panel, leg, component) of loads_matrix' columns
        k3 = self.points_B_m.size
        self.bound_take = (self.force_index[:, _BOUND_LEG, None] * 3 + np.arange(3)).reshape(-1)
        take = self.force_index[:, :, None] * 3 + np.arange(3)
        take[:, _BOUND_LEG] = k3 + 3 * np.arange(self.n)[:, None] + np.arange(3)
        self.force_take = take.reshape(-1)
        # omega x r = omega_120 r_201 - omega_201 r_120 (the components' indices rotated): both products in
        # one, on the points' transpose whose rows are contiguous
        self.points_201_120_T = np.ascontiguousarray(self.points_B_m.T[[2, 0, 1, 1, 2, 0]])  # (6, k)

    @property
    def n(self) -> int:
        return self.normal_B.shape[0]

    @property
    def mach(self) -> float:
        return self.meta["mach"]


def _fail(source, problem):
    raise ReceiverResourceError(
        f"receiver resource {source}: {problem} (rebuild the loads FMU with 'python build_fmu.py --receiver FILE')"
    )


def receiver_from_arrays(arrays: dict, meta: dict, source="<memory>") -> ReceiverLattice:
    """A :class:`ReceiverLattice` from its arrays, checked for shape and finiteness."""
    try:
        n = int(np.shape(arrays["normal_B"])[0])
        k = int(np.shape(arrays["points_B_m"])[0])
    except (KeyError, IndexError):
        _fail(source, "'normal_B' or 'points_B_m' is missing or empty")
    shapes = {"k3": (k, 3), "n33": (n, 3, 3), "n3": (n, 3), "nn": (n, n), "3nn": (3 * n, n), "n": (n,)}
    out = {}
    for name, (shape, kind) in RESOURCE_ARRAYS.items():
        if name not in arrays:
            _fail(source, f"missing array '{name}'")
        a = np.asarray(arrays[name])
        if a.shape != shapes[shape]:
            _fail(source, f"'{name}' has shape {a.shape}, expected {shapes[shape]}")
        if kind == "f":
            a = np.ascontiguousarray(a, dtype=np.float64)
            if not np.all(np.isfinite(a)):
                _fail(source, f"'{name}' has non-finite values")
        elif kind == "i":
            if a.dtype.kind not in "iu" or (a.size and (a.min() < n or a.max() >= k)):
                _fail(source, f"'{name}' must hold integer rows of the force points ({n} to {k - 1})")
            a = a.astype(np.intp)
        else:
            a = a.astype(str)
        out[name] = a
    for key in ("S_ref_m2", "b_ref_m", "c_ref_m", "mach"):
        try:
            value = float(meta[key])
        except (KeyError, TypeError, ValueError):
            _fail(source, f"meta lacks a number '{key}'")
        if not (np.isfinite(value) and value >= 0 and (key == "mach" or value > 0)):
            _fail(source, f"meta '{key}' must be a positive finite number, got {value}")
    if meta.get("format") != RESOURCE_FORMAT:
        _fail(source, f"format {meta.get('format')!r}, this runtime reads format {RESOURCE_FORMAT}")
    return ReceiverLattice(**out, meta=dict(meta), source=str(source))


def load_receiver(path) -> ReceiverLattice:
    """Read a receiver resource (``.npz``: :data:`RESOURCE_ARRAYS` and a JSON ``meta``); errors name the file."""
    path = Path(path)
    if not path.is_file():
        _fail(path, "no such file")
    if not zipfile.is_zipfile(path):
        _fail(path, "not a readable .npz archive")
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {key: npz[key] for key in npz.files}
        meta = json.loads(str(arrays.pop("meta")[()]))
    except KeyError:
        _fail(path, "missing 'meta'")
    except Exception as exc:  # zip, format and JSON errors alike
        _fail(path, f"not readable ({type(exc).__name__}: {exc})")
    if not isinstance(meta, dict):
        _fail(path, "'meta' must be a JSON object")
    return receiver_from_arrays(arrays, meta, path)


def sample_points_T(lattice: ReceiverLattice, position_T_m, L_RT):
    """Tanker-axes positions (k, 3) of the lattice's points for one CG position (3,) and L_RT (3, 3)."""
    return np.ascontiguousarray(_sample_points_columns(lattice, position_T_m, L_RT).T)


def _sample_points_columns(lattice, position_T_m, L_RT):
    """:func:`sample_points_T`'s transpose (3, k)."""
    # r_T = L_RT^T r_B, i.e. r_B @ L_RT row by row
    return np.add((lattice.points_B_m @ L_RT).T, np.asarray(position_T_m, float)[:, None])


def _skew(a):
    """[a]x (..., 3, 3) of vectors (..., 3): [a]x b = a x b."""
    z = np.zeros(a.shape[:-1])
    x, y, w = a[..., 0], a[..., 1], a[..., 2]
    return np.stack((np.stack((z, -w, y), -1), np.stack((w, z, -x), -1), np.stack((-y, x, z), -1)), -2)


def _onset_work(lattice: ReceiverLattice, m):
    """(work (m, 3 k + 3 n), its onsets (m, k, 3) view): :func:`lattice_loads`' input, the onsets to be written."""
    work = np.empty((m, lattice.points_B_m.size + 3 * lattice.n))
    return work, work[:, : lattice.points_B_m.size].reshape(m, -1, 3)


def lattice_loads(lattice: ReceiverLattice, work, rho_kgpm3):
    """Force (m, 3), N, moment about the CG (m, 3), N m, body axes, and the rolling moments of wing,
    tailplane and fin (m, 3), N m, for m onsets (m, k, 3) at :attr:`ReceiverLattice.points_B_m`,
    written in the view :func:`_onset_work` gives with ``work``.

    The lattice core's Kutta-Joukowski (:func:`aarwake.lattice.forces.leg_forces`): rho Gamma (V x l)
    on every on-surface leg, V the onset plus, on the bound leg only, the velocity the lattice
    induces there; here summed by :attr:`ReceiverLattice.loads_matrix`.
    """
    n = lattice.n
    m, k3 = work.shape[0], lattice.points_B_m.size
    onset = work[:, :k3].reshape(m, -1, 3)
    gamma = np.einsum("ik,mik->mi", lattice.normal_B, onset[:, :n]) @ lattice.solve_T  # (m, n)
    np.add(np.take(work[:, :k3], lattice.bound_take, axis=1), gamma @ lattice.bound_influence_T, out=work[:, k3:])
    v = np.take(work, lattice.force_take, axis=1)  # (m, 9 n): (panel, leg, component)
    v.reshape(m, n, 9)[...] *= gamma[:, :, None]
    loads = v @ lattice.loads_matrix.T  # (m, 9)
    loads *= rho_kgpm3
    return loads[:, :3], loads[:, 3:6], loads[:, 6:]


def wake_increments(
    lattice: ReceiverLattice,
    lookup: VelocityLookup,
    position_T_m,
    phi_rad,
    theta_rad,
    psi_rad,
    rate_B_radps,
    V_tanker_mps,
    rho_kgpm3,
):
    """The wake's load increments for one state: (list of floats in :data:`LOADS_OUTPUTS`' order, in_table).

    ``position_T_m`` (3,) the CG in tanker axes, m; the attitude relative to tanker axes, rad;
    ``rate_B_radps`` (3,) the receiver's body rates p, q, r; the tanker's true airspeed, m/s; the
    air density, kg/m^3. Forces N, moments N m about the CG, body axes; coefficients on
    0.5 rho V^2, S_ref, b_ref (rolling and yawing) and c_ref (pitching).
    """
    L = dcm_one(phi_rad, theta_rad, psi_rad)
    wake, inside = lookup.velocity_columns(_sample_points_columns(lattice, position_T_m, L))
    # (k, 3) in C order: the matrix product that follows is then the very one of VelocityLookup.velocity's
    wake_T_mps = np.multiply(wake.T, V_tanker_mps, order="C")
    return _increments(lattice, wake_T_mps, L, rate_B_radps, V_tanker_mps, rho_kgpm3), inside


def _increments(lattice, wake_T_mps, L_RT, rate_B_radps, V_tanker_mps, rho_kgpm3):
    """:func:`wake_increments` from the wake velocity (k, 3), m/s, tanker axes, at the lattice's points."""
    w = rate_B_radps
    work, onset = _onset_work(lattice, 2)
    # the freestream L_RT (-V, 0, 0), and the air seen from a receiver turning at omega: -omega x r
    freestream = (-V_tanker_mps * L_RT[:, 0])[:, None]
    if w[0] or w[1] or w[2]:
        products = np.multiply(
            np.array(((w[1],), (w[2],), (w[0],), (w[2],), (w[0],), (w[1],)), float), lattice.points_201_120_T
        )
        np.subtract(freestream, np.subtract(products[:3], products[3:]), out=onset[1].T)
    else:
        onset[1].T[...] = freestream
    np.add(onset[1], wake_T_mps @ L_RT.T, out=onset[0])
    force, moment, rolling = lattice_loads(lattice, work, rho_kgpm3)
    d = (force[0] - force[1]).tolist() + (moment[0] - moment[1]).tolist() + (rolling[0] - rolling[1]).tolist()
    dF, dM, dl = d[:3], d[3:6], d[6:]
    meta = lattice.meta
    qS = 0.5 * rho_kgpm3 * V_tanker_mps * V_tanker_mps * meta["S_ref_m2"]
    qSb, qSc = qS * meta["b_ref_m"], qS * meta["c_ref_m"]
    return [
        *dF,
        *dM,
        dF[0] / qS,
        dF[1] / qS,
        dF[2] / qS,
        dM[0] / qSb,
        dM[1] / qSc,
        dM[2] / qSb,
        dl[0] / qSb,
        dl[1] / qSb,
        dl[2] / qSb,
    ]
