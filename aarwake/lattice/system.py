"""Onset velocities, the influence matrix with Prandtl-Glauert, and the circulation solve.

Boundary condition: no flow through each panel at its control point,

    n_i . (onset_i + sum_j A_ij Gamma_j) = 0,

where onset is the velocity of the air relative to the aircraft (body axes, m/s): the
freestream, minus the rotation Omega x r, plus any wake velocity, as the caller composes it.

Compressibility (Prandtl-Glauert, as AVL does): the linearised compressible potential is
phi(x, y, z) = Phi(x / beta, y, z) with Phi harmonic, so the influence of the vortices is the
incompressible Biot-Savart kernel evaluated with every x stretched by 1/beta, and the
perturbation velocity is (u' / beta, v', w'). Circulation is the same in both spaces, so
loads follow from Kutta-Joukowski with the physical velocities. Only the lattice's own
vortices are corrected; onset (freestream, rotation, wake) is taken as given.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.linalg

from ..kernel import influence_matrix as _influence_kernel, segment_velocity
from .panels import Lattice
from ..errors import LatticeTooLargeError

__all__ = [
    "prandtl_glauert_beta",
    "freestream_onset",
    "rotation_onset",
    "LatticeSystem",
    "SolvedLattice",
    "solve_circulation",
    "LatticeTooLargeError",
    "MAX_SYSTEM_BYTES",
    "SYSTEM_BYTES_PER_PANEL2",
]

#: the free trailing legs run this many lattice extents aft: the semi-infinite legs' stand-in
FAR_FACTOR = 1.0e4

#: memory a lattice may take, bytes. Its peak is that of the loads: the n x n normalwash matrix
#: and its LU factors (16 n^2 bytes) beside :meth:`LatticeSystem.bound_force_influence`, an
#: (n, n, 3) float64 array and its contiguous copy (48 n^2); during the set-up, the (n, n, 3)
#: influence array, the normalwash and the LU take 40 n^2. 64 n^2 bytes over 8 GB: about
#: 11,000 panels. (``aarwake.tanker.tablegen``'s cost check uses the same figure.)
MAX_SYSTEM_BYTES = 8.0e9
SYSTEM_BYTES_PER_PANEL2 = 64


def prandtl_glauert_beta(mach):
    """beta = sqrt(1 - M^2); subsonic only."""
    mach = float(mach)
    if not (0.0 <= mach < 0.95):
        raise ValueError(f"Mach number must be in [0, 0.95) for Prandtl-Glauert, got {mach}")
    return float(np.sqrt(1.0 - mach * mach))


def freestream_onset(V_mps, alpha_rad, beta_rad=0.0):
    """Velocity of the air relative to the aircraft, body axes (3,), for flight at alpha, beta."""
    ca, sa = np.cos(alpha_rad), np.sin(alpha_rad)
    cb, sb = np.cos(beta_rad), np.sin(beta_rad)
    return -float(V_mps) * np.array([ca * cb, sb, sa * cb])


def rotation_onset(omega_body_radps, points_m, about_m):
    """Air velocity relative to an aircraft rotating at Omega about ``about_m``: -Omega x r."""
    r = np.asarray(points_m, float) - np.asarray(about_m, float)
    return -np.cross(np.asarray(omega_body_radps, float), r)


def _columns(points):
    p = np.asarray(points, float).reshape(-1, 3)
    return [np.ascontiguousarray(p[:, k]) for k in range(3)]


class LatticeSystem:
    """A lattice with its factorised influence matrix at one Mach number (reuse it for many onsets)."""

    def __init__(self, lattice: Lattice, mach=0.0):
        need = SYSTEM_BYTES_PER_PANEL2 * float(lattice.n) ** 2
        if need > MAX_SYSTEM_BYTES:
            most = int((MAX_SYSTEM_BYTES / SYSTEM_BYTES_PER_PANEL2) ** 0.5)
            raise LatticeTooLargeError(
                f"a lattice of {lattice.n:,} panels needs about {need / 1e9:,.0f} GB for its influence and loads "
                f"(limit {MAX_SYSTEM_BYTES / 1e9:g} GB, about {most:,} panels); use fewer spanwise or chordwise "
                "panels (n_span, n_chord or n_span_per_side in the aircraft file)"
            )
        self.lattice = lattice
        self.mach = float(mach)
        self.beta = prandtl_glauert_beta(mach)
        extent = float(np.ptp(np.concatenate((lattice.te_a_m, lattice.te_b_m, lattice.control_m)), axis=0).max())
        self.far_m = FAR_FACTOR * max(extent, 1e-3)
        seg = lattice.horseshoe_segments(self.far_m)  # (n, 5, 2, 3)
        self._seg_flat = seg.reshape(-1, 2, 3)
        self._owner = np.repeat(np.arange(lattice.n), seg.shape[1])
        A = self.influence(lattice.control_m)  # (n, n, 3)
        self.normalwash = np.einsum("ik,ijk->ij", lattice.normal, A)
        self._lu = scipy.linalg.lu_factor(self.normalwash)

    def _stretched(self, points):
        p = np.array(points, float).reshape(-1, 3)
        p[:, 0] /= self.beta
        return p

    def influence(self, points_m):
        """Physical velocity (npts, n, 3) at points per unit circulation of each horseshoe."""
        p = _columns(self._stretched(points_m))
        s = self._seg_flat.copy()
        s[:, :, 0] /= self.beta
        a, b = _columns(s[:, 0]), _columns(s[:, 1])
        out = _influence_kernel(*p, *a, *b, self._owner, self.lattice.n, 0.0)
        out[:, :, 0] /= self.beta
        return out

    def induced_velocity(self, points_m, gamma_m2ps):
        """Physical velocity (npts, 3) induced at points by the lattice's horseshoes."""
        pts = np.asarray(points_m, float)
        p = _columns(self._stretched(pts))
        s = self._seg_flat.copy()
        s[:, :, 0] /= self.beta
        a, b = _columns(s[:, 0]), _columns(s[:, 1])
        g = np.ascontiguousarray(np.repeat(np.asarray(gamma_m2ps, float), 5))
        u, v, w = segment_velocity(*p, *a, *b, g, 0.0)
        return np.stack((u / self.beta, v, w), axis=1).reshape(pts.shape)

    def circulation(self, onset_mps):
        """Circulation (..., n), m^2/s, for onsets (..., n, 3) (or one (3,) for all) at the control points.

        Any number of onsets share the one LU factorisation: a receiver at 300 positions is one solve.
        """
        n = self.lattice.n
        onset = np.asarray(onset_mps, float)
        if onset.shape == (3,):
            onset = np.broadcast_to(onset, (n, 3))
        if onset.shape[-2:] != (n, 3):
            raise ValueError(f"onset velocities must have shape (..., {n}, 3) for this lattice, got {onset.shape}")
        if not np.all(np.isfinite(onset)):
            raise ValueError("onset velocities must be finite")
        rhs = -np.einsum("ik,...ik->...i", self.lattice.normal, onset)
        lead = rhs.shape[:-1]
        gamma = scipy.linalg.lu_solve(self._lu, rhs.reshape(-1, n).T, check_finite=False).T
        return gamma.reshape(lead + (n,))

    def solve(self, onset_mps):
        """The solved lattice for one onset (n, 3) or (3,) at the control points."""
        onset = np.asarray(onset_mps, float)
        if onset.ndim > 2:
            raise ValueError("solve takes one onset; use circulation() for a batch of onsets")
        return SolvedLattice(self, self.circulation(onset))

    @cached_property
    def bound_force_influence(self):
        """(n * 3, n): physical velocity at the bound legs' mid-points per unit circulation.

        Rows are (panel, component) flattened; the lattice's own velocity at the bound legs for
        circulations gamma (..., n) is ``(gamma @ M.T).reshape(..., n, 3)``. Only the bound legs
        feel it in the loads (``forces`` says why the trailing legs do not).
        """
        n = self.lattice.n
        A = self.influence(self.lattice.force_points_m[:, 1])  # (n, n, 3)
        return np.ascontiguousarray(A.transpose(0, 2, 1).reshape(-1, n))


@dataclass(frozen=True)
class SolvedLattice:
    """A lattice system with its solved circulation (m^2/s, one value per horseshoe)."""

    system: LatticeSystem
    gamma_m2ps: np.ndarray

    @property
    def lattice(self):
        return self.system.lattice

    def strip_circulation(self):
        """Circulation of each spanwise strip (sum over its chordwise horseshoes), m^2/s."""
        return self.lattice.strip_sum(self.gamma_m2ps)


def solve_circulation(lattice: Lattice, onset_mps, mach=0.0) -> SolvedLattice:
    """One-off solve; build a :class:`LatticeSystem` yourself to reuse the factorisation."""
    return LatticeSystem(lattice, mach).solve(onset_mps)
