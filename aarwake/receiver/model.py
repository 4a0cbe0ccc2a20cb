"""The receiver in the tanker's wake: its vortex lattice, the exact and the single-point models.

The receiver (wing, tailplane, fin; :mod:`aarwake.lattice`) flies in formation with the tanker:
it is at rest in tanker axes T, its CG at ``position_T_m``, its attitude (phi, theta, psi)
relative to T. The air's velocity relative to it, in tanker axes, is

    -V_T x_T + v_w(p)

and in receiver (body) axes L_RT times that (:mod:`aarwake.runtime.frames`). Two models give v_w at
the lattice's points (the control points, where the boundary condition holds, and the
mid-points of the on-surface vortex legs, where the Kutta-Joukowski forces act):

- **exact**: every point's own wake velocity, all three components, from the kernel summed
  over the table's ``segments`` / ``gamma`` with the table's smoothing length ``delta_m``,
  times V_tanker (:meth:`Receiver.exact_wake_T`). No table interpolation is involved.
- **single point** (Etkin, the note): the wake velocity at the CG, uniform over the aircraft,
  plus the equivalent rates applied as a rotation of the air, v = Omega_w x r about the CG:
  wing and tailplane Omega_w = (P1w, Q_w, R1w), fin Omega_w = (P2w, Q_w, R2w)
  (``variant="per_surface"``), or (P1w, Q_w, R1w) on every surface (``variant="p1_everywhere"``).
  The inputs are the FMU's outputs (:data:`aarwake.runtime.single_point.POINT_FIELDS`), whichever source
  gives them (:mod:`aarwake.receiver.trim` has the direct and the FMU source).

If the air turns as a solid body, v = Omega x r, both the exact model and the single-point
rates give the same onset Omega x r, and a receiver turning at Omega (``body_rate_radps``)
feels no load: the tests check this.

Loads: the lattice core's Kutta-Joukowski on the on-surface legs (:func:`aarwake.lattice.batch_loads`,
the batched form of :func:`aarwake.lattice.compute_loads`), over many positions at once: the receiver's influence matrix is
constant in body axes, so it is factorised once per receiver and Mach number, and the velocity
the lattice induces at its bound legs (the trailing legs feel the onset only, AVL's rule) is one
matrix product for all positions. Prandtl-Glauert
at the flight Mach number corrects the lattice's own influence (as in the tanker solution); the
onset (freestream and wake) is taken as given.

Coefficients (:func:`coefficients`): forces in tanker axes (the undisturbed stream's stability
axes: lift CL along -z_T, opposing the weight; induced drag CDi along -x_T; side force CY along
y_T), moments about the CG in receiver body axes (Cl, Cm, Cn), all on the receiver's reference
area, span and chord and the tanker's dynamic pressure.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..runtime.frames import dcm_receiver_from_tanker
from ..kernel import induced_velocity
from ..lattice import LatticeSystem, batch_loads, build_lattice, load_aircraft
from ..lattice.forces import cross3
from ..lattice.geometry import Aircraft
from ..lattice.panels import FILE_TO_BODY
from ..lattice.system import LatticeTooLargeError
from ..tanker.layout import row_layout
from ..errors import ReceiverError

__all__ = [
    "Receiver",
    "FormationFlight",
    "flight_condition",
    "coefficients",
    "SINGLE_POINT_VARIANTS",
    "GRAVITY_MPS2",
    "ReceiverError",
    "attitude_dcm",
]

#: standard gravity, m/s^2
GRAVITY_MPS2 = 9.80665

#: how the equivalent rates reach the surfaces (see the module docstring)
SINGLE_POINT_VARIANTS = ("per_surface", "p1_everywhere")


@dataclass(frozen=True)
class FormationFlight:
    """The formation's flight condition: the tanker's true airspeed, air density and Mach number."""

    V_mps: float
    rho_kgpm3: float
    mach: float

    @property
    def q_Pa(self) -> float:
        return 0.5 * self.rho_kgpm3 * self.V_mps**2


def flight_condition(table, V_tanker_mps=None) -> FormationFlight:
    """The tanker's condition from a wake table's meta: V_ref (or ``V_tanker_mps``), density, Mach.

    The density is meta ``rho_kgpm3`` or, failing that, ISA at meta ``altitude_m``.
    """
    meta = table.meta
    V = table.V_ref_mps if V_tanker_mps is None else float(V_tanker_mps)
    if not (np.isfinite(V) and V > 0):
        raise ReceiverError(f"V_tanker must be a positive speed in m/s, got {V_tanker_mps!r}")
    if "mach" not in meta:
        raise ReceiverError(f"wake table {table.source}: meta has no 'mach'; regenerate the table")
    if "rho_kgpm3" in meta:
        rho = float(meta["rho_kgpm3"])
    elif "altitude_m" in meta:
        from ..tanker.model import isa_atmosphere

        rho = isa_atmosphere(float(meta["altitude_m"]))[2]
    else:
        raise ReceiverError(f"wake table {table.source}: meta has neither 'rho_kgpm3' nor 'altitude_m'")
    # at another speed than V_ref the Mach number follows the speed (same altitude)
    mach = float(meta["mach"]) * V / table.V_ref_mps
    return FormationFlight(float(V), rho, mach)


class Receiver:
    """A receiver's lattice at one Mach number, ready for batched loads at many positions.

    Points are body axes (x forward, y starboard, z down), m, relative to the CG unless named
    otherwise. ``aircraft`` is an :class:`aarwake.lattice.geometry.Aircraft` (its ``mass_kg`` and
    ``cg_m`` are required); ``mass_kg`` overrides the file's mass.
    """

    def __init__(self, aircraft: Aircraft, mach, mass_kg=None):
        if aircraft.cg_m is None:
            raise ReceiverError(
                f"aircraft file {aircraft.source}: [aircraft] needs cg_m (the centre of "
                "gravity, AVL axes, m): the receiver's loads are taken about it"
            )
        mass = aircraft.mass_kg if mass_kg is None else float(mass_kg)
        if mass is None or not (np.isfinite(mass) and mass > 0):
            raise ReceiverError(
                f"aircraft file {aircraft.source}: [aircraft] needs mass_kg > 0 (the trim balances lift against weight)"
            )
        self.aircraft = aircraft
        self.mass_kg = float(mass)
        self.lattice = lat = build_lattice(aircraft.surfaces)
        try:
            self.system = LatticeSystem(lat, mach)
        except LatticeTooLargeError as exc:
            raise LatticeTooLargeError(f"aircraft file {aircraft.source}: {exc}") from None
        self.mach = self.system.mach
        self.cg_body_m = FILE_TO_BODY @ np.asarray(aircraft.cg_m, float)
        self.control_m = lat.control_m - self.cg_body_m  # (n, 3)
        self.force_m = lat.force_points_m - self.cg_body_m  # (n, 3, 3)
        # neighbouring strips share their side legs: sample the wake once per distinct point
        flat = self.force_m.reshape(-1, 3)
        _, first, inverse = np.unique(np.round(flat, 9), axis=0, return_index=True, return_inverse=True)
        self.force_unique_m = flat[first]
        self._force_inverse = inverse.reshape(-1)
        _ = self.system.bound_force_influence  # computed once here rather than at the first loads
        kinds = np.asarray(lat.surface_kinds)[lat.surface_index]
        self.is_fin = kinds == "fin"  # (n,)

    @classmethod
    def from_file(cls, path, mach, scale=1.0, keep_wing_loading=True):
        """Load a receiver file; ``scale`` multiplies every length (a geometrically similar receiver).

        With ``keep_wing_loading`` the mass scales with the area (scale^2), so that the trimmed
        lift coefficient, and with it the pitch, is the same as the original's.
        """
        ac = load_aircraft(path)
        scale = float(scale)
        if not (np.isfinite(scale) and scale > 0):
            raise ReceiverError(f"receiver scale must be a positive number, got {scale!r}")
        mass = None
        if scale != 1.0:
            ac = ac.scaled(scale)
            if keep_wing_loading and ac.mass_kg is not None:
                mass = ac.mass_kg * scale * scale
        return cls(ac, mach, mass)

    # ------------------------------------------------------------------ geometry
    @property
    def n(self) -> int:
        return self.lattice.n

    @property
    def span_m(self) -> float:
        return float(self.aircraft.b_ref_m)

    @property
    def weight_N(self) -> float:
        return self.mass_kg * GRAVITY_MPS2

    def sample_points_m(self):
        """The points where the exact model needs the wake (k, 3): control points, then force points."""
        return np.concatenate((self.control_m, self.force_unique_m))

    def points_T_m(self, position_T_m, L_RT):
        """Tanker-axes positions (N, k, 3) of :meth:`sample_points_m` for CG positions (N, 3), DCMs (N, 3, 3)."""
        r = self.sample_points_m()
        # r_T = L_RT^T r_B, i.e. r_B @ L_RT row by row
        return np.asarray(position_T_m, float)[:, None, :] + np.einsum("kj,Nji->Nki", r, L_RT)

    # ------------------------------------------------------------------ exact model
    def exact_wake_T(self, table, position_T_m, L_RT, V_tanker_mps):
        """Wake velocity (N, k, 3), m/s, tanker axes, at :meth:`points_T_m` from the table's segments.

        One kernel call for all positions: sum over the table's segments of the smoothed
        kernel with the table's delta, scaled by V_tanker (the table stores gamma / V_ref); the
        marched wake's rows through the row kernel (the table's row_layout), the same sum.
        """
        pts = self.points_T_m(position_T_m, L_RT)
        v = induced_velocity(
            pts.reshape(-1, 3),
            table.segments_m,
            np.asarray(table.gamma_m, float) * V_tanker_mps,
            float(table.meta["delta_m"]),
            rows=row_layout(table),
        )
        return v.reshape(pts.shape)

    def exact_onset(self, wake_T_mps, L_RT, V_tanker_mps, body_rate_radps=None):
        """Onset (control (N, n, 3), force (N, n, 3, 3)), body axes, from :meth:`exact_wake_T`'s output."""
        air_T = np.array(wake_T_mps, float)
        air_T[..., 0] -= V_tanker_mps
        air_B = np.einsum("Nij,Nkj->Nki", L_RT, air_T)
        n = self.n
        cp = air_B[:, :n]
        fp = air_B[:, n:][:, self._force_inverse].reshape(-1, n, 3, 3)
        return self._add_body_rate(cp, fp, body_rate_radps)

    # ------------------------------------------------------------------ single-point model
    def single_point_onset(self, sample, L_RT, V_tanker_mps, variant="per_surface", body_rate_radps=None):
        """Onset (control (N, n, 3), force (N, n, 3, 3)), body axes, of the single-point model.

        ``sample`` maps the FMU's output names to (N,) arrays: ``u_wT, v_wT, w_wT`` (wake velocity,
        tanker axes, m/s) and ``p_w, p2_w, q_w, r_w, r2_w`` (rad/s, receiver axes). The wake
        velocity is turned into receiver axes with ``L_RT`` (so a trim may change the pitch
        without resampling it); the rates are taken as given.
        """
        if variant not in SINGLE_POINT_VARIANTS:
            raise ReceiverError(f"single-point variant must be one of {SINGLE_POINT_VARIANTS}, got {variant!r}")
        wT = np.stack([np.asarray(sample[k], float) for k in ("u_wT", "v_wT", "w_wT")], axis=-1)
        air_T = wT - np.array([V_tanker_mps, 0.0, 0.0])
        uniform_B = np.einsum("Nij,Nj->Ni", L_RT, air_T)  # (N, 3)
        p1, p2, q = (np.asarray(sample[k], float) for k in ("p_w", "p2_w", "q_w"))
        r1, r2 = (np.asarray(sample[k], float) for k in ("r_w", "r2_w"))
        omega_wt = np.stack((p1, q, r1), axis=-1)  # wing, tailplane
        omega_fin = np.stack((p2, q, r2), axis=-1) if variant == "per_surface" else omega_wt
        # (N, n, 3): each panel's rotation of the air
        omega = np.where(self.is_fin[None, :, None], omega_fin[:, None, :], omega_wt[:, None, :])
        cp = uniform_B[:, None, :] + cross3(omega, self.control_m[None])
        fp = uniform_B[:, None, None, :] + cross3(omega[:, :, None, :], self.force_m[None])
        return self._add_body_rate(cp, fp, body_rate_radps)

    def _add_body_rate(self, cp, fp, body_rate_radps):
        if body_rate_radps is None:
            return cp, fp
        w = np.broadcast_to(np.asarray(body_rate_radps, float), (cp.shape[0], 3))
        # the receiver turning at omega about its CG sees the air at -omega x r
        cp = cp - cross3(w[:, None, :], self.control_m[None])
        fp = fp - cross3(w[:, None, None, :], self.force_m[None])
        return cp, fp

    # ------------------------------------------------------------------ loads
    def solve(self, onset_control_mps):
        """Circulation (N, n), m^2/s, for onsets (N, n, 3) at the control points."""
        return self.system.circulation(onset_control_mps)

    def loads(self, onset_control_mps, onset_force_mps, rho_kgpm3, panels=None):
        """Force (N, 3), N, moment about the CG (N, 3), N m, body axes, and circulation (N, n), for N onsets.

        The lattice core's Kutta-Joukowski loads on every on-surface leg (:func:`batch_loads`);
        ``panels`` (a boolean (n,) mask, e.g. :attr:`is_fin`) keeps those panels' loads only.
        """
        return batch_loads(self.system, onset_control_mps, onset_force_mps, rho_kgpm3, self.cg_body_m, panels)


def coefficients(force_B_N, moment_B_Nm, L_RT, receiver: Receiver, q_Pa):
    """CL, CDi, CY (tanker axes), Cl, Cm, Cn (body axes about the CG) as (N,) arrays.

    Lift is the force component opposing the weight (-z_T), induced drag the component along
    the undisturbed stream (-x_T), side force along y_T.
    """
    F_T = np.einsum("Nji,Nj->Ni", L_RT, force_B_N)  # L_RT^T F_B
    ac = receiver.aircraft
    qS = q_Pa * ac.S_ref_m2
    M = np.asarray(moment_B_Nm)
    return {
        "CL": -F_T[:, 2] / qS,
        "CDi": -F_T[:, 0] / qS,
        "CY": F_T[:, 1] / qS,
        "Cl": M[:, 0] / (qS * ac.b_ref_m),
        "Cm": M[:, 1] / (qS * ac.c_ref_m),
        "Cn": M[:, 2] / (qS * ac.b_ref_m),
    }


def attitude_dcm(phi_rad, theta_rad, psi_rad, n):
    """L_RT (n, 3, 3) for attitudes given as scalars or (n,) arrays."""
    phi, theta, psi = (np.broadcast_to(np.asarray(a, float), (n,)) for a in (phi_rad, theta_rad, psi_rad))
    return dcm_receiver_from_tanker(phi, theta, psi)
