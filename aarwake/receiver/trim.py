"""Trim of the receiver in the wake: pitch adjusted, controls neutral, until lift equals weight.

The note's procedure: at every position the receiver's pitch angle theta is adjusted (bank and
yaw as given, controls fixed neutral) until its lift equals its weight, for the exact and for
the single-point model separately; the trimmed pitch is reported. Lift is the aerodynamic force
opposing the weight, -z in tanker axes (the tanker flies level); the pitching moment is not
trimmed (the note does not, and the tailerons stay neutral).

Each model is a *wake model*: ``sample(positions, L_RT)`` gives the wake at a set of attitudes
(expensive: the kernel over the table's segments, or a co-simulation of the FMU) and
``onset(frozen, L_RT)`` the onset for another pitch with that sample frozen (cheap). The trim
alternates the two:

    outer: sample the wake at the current pitches (one batched kernel call, or one FMU run);
    inner: Newton on theta with the sample frozen, all positions at once, until lift = weight;

and stops when the outer pitches change by less than ``tol_rad``: then the sampled wake belongs
to the trimmed attitude. Freezing keeps tanker-axes wake velocities (turned with the new pitch)
and, for the single-point model, the body-axes rates; the dependence left out is that of the
sample points' positions (and of the rates) on the pitch, which the outer loop restores.

Single-point sources (the one-line switch of the study, :func:`aarwake.study_sources.single_point_source`):

- :class:`DirectSinglePoint`: :func:`aarwake.runtime.single_point.single_point` on the table, the same
  numpy code the FMU runs;
- :class:`aarwake.study_sources.FmuSinglePoint` (above the receiver, since it drives an FMU): fmpy co-simulation of the FMU, one communication step per
  position and attitude (the tests check that both agree to round-off).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .model import Receiver, attitude_dcm, coefficients
from ..runtime.single_point import POINT_FIELDS, POINT_OUTPUTS, single_point
from ..errors import TrimError

__all__ = [
    "TrimResult",
    "ExactWake",
    "SinglePointWake",
    "TableWake",
    "DirectSinglePoint",
    "trim",
    "free_flight_trim",
    "TrimError",
    "POINT_FIELDS",
]


# ---------------------------------------------------------------------------- single-point sources
class DirectSinglePoint:
    """The single-point model evaluated in-process (numpy), as the FMU evaluates it."""

    name = "direct"

    def __init__(self, table, V_tanker_mps=None):
        self.table = table
        self.V_tanker_mps = table.V_ref_mps if V_tanker_mps is None else float(V_tanker_mps)

    def sample(self, position_T_m, phi_rad, theta_rad, psi_rad):
        """The FMU's outputs (dict of (N,) arrays, :data:`POINT_FIELDS`) at positions and attitudes."""
        s = single_point(self.table, position_T_m, phi_rad, theta_rad, psi_rad, self.V_tanker_mps)
        r = s.rates
        # the order of POINT_OUTPUTS: receiver-axes velocity, P1w, P2w, Q_w, R1w, R2w, tanker-axes velocity
        out = dict(
            zip(
                POINT_OUTPUTS,
                (*s.velocity_R_mps.T, r.p1_radps, r.p2_radps, r.q_radps, r.r1_radps, r.r2_radps, *s.velocity_T_mps.T),
            )
        )
        out["in_table"] = np.asarray(s.in_table, bool)
        return out


# ---------------------------------------------------------------------------- wake models
class ExactWake:
    """The exact model: the kernel over the table's segments at every lattice point."""

    name = "exact"

    def __init__(self, receiver: Receiver, table, V_tanker_mps):
        self.receiver, self.table, self.V = receiver, table, float(V_tanker_mps)
        self.samples = 0

    def sample(self, position_T_m, L_RT, attitude):
        self.samples += 1
        return self.receiver.exact_wake_T(self.table, position_T_m, L_RT, self.V)

    def onset(self, frozen, L_RT, body_rate_radps=None):
        return self.receiver.exact_onset(frozen, L_RT, self.V, body_rate_radps)


class SinglePointWake:
    """The single-point model fed by a source (direct numpy or the FMU), in one of its variants."""

    def __init__(self, receiver: Receiver, source, V_tanker_mps, variant="per_surface"):
        self.receiver, self.source, self.V, self.variant = receiver, source, float(V_tanker_mps), variant
        self.name = f"single_point_{variant}"
        self.samples = 0

    def sample(self, position_T_m, L_RT, attitude):
        self.samples += 1
        return self.source.sample(position_T_m, *attitude)

    def onset(self, frozen, L_RT, body_rate_radps=None):
        return self.receiver.single_point_onset(frozen, L_RT, self.V, self.variant, body_rate_radps)


class TableWake:
    """The exact-in-table model: every lattice point's wake velocity interpolated from the table.

    The lookup of :mod:`aarwake.runtime.loads` (what the loads FMU runs): trilinear
    interpolation of the tabulated velocity at the control and force points, times V_tanker.
    ``inside`` holds, per position of the last sample, whether every point was in the grid.
    """

    name = "exact_in_table"

    def __init__(self, receiver: Receiver, table, V_tanker_mps):
        from ..runtime.loads import VelocityLookup

        self.receiver, self.table, self.V = receiver, table, float(V_tanker_mps)
        self.lookup = VelocityLookup(table)
        self.samples = 0
        self.inside = None

    def sample(self, position_T_m, L_RT, attitude):
        self.samples += 1
        pts = self.receiver.points_T_m(position_T_m, L_RT)
        vel, _ = self.lookup.velocity(pts.reshape(-1, 3))
        self.inside = self.table.contains(pts).all(axis=-1)
        return vel.reshape(pts.shape) * self.V

    def onset(self, frozen, L_RT, body_rate_radps=None):
        return self.receiver.exact_onset(frozen, L_RT, self.V, body_rate_radps)


class NoWake:
    """Free flight: the undisturbed stream only (for the first guess and the references)."""

    name = "free_flight"

    def __init__(self, receiver: Receiver, V_tanker_mps):
        self.receiver, self.V = receiver, float(V_tanker_mps)
        self.samples = 0

    def sample(self, position_T_m, L_RT, attitude):
        return np.zeros((np.shape(position_T_m)[0], self.receiver.sample_points_m().shape[0], 3))

    def onset(self, frozen, L_RT, body_rate_radps=None):
        return self.receiver.exact_onset(frozen, L_RT, self.V, body_rate_radps)


# ---------------------------------------------------------------------------- trim
@dataclass
class TrimResult:
    """Trimmed pitch (N,), rad, the coefficients there (dict of (N,) arrays) and the loads."""

    model: str
    theta_rad: np.ndarray
    coefficients: dict
    force_B_N: np.ndarray
    moment_B_Nm: np.ndarray
    lift_residual_N: np.ndarray
    outer_iterations: int
    converged: np.ndarray
    sample: object = field(repr=False, default=None)
    phi_rad: np.ndarray = None  # (N,) the bank and yaw the trim held
    psi_rad: np.ndarray = None


def _lift_and_loads(receiver, model, frozen, phi, theta, psi, rho):
    n = theta.shape[0]
    L = attitude_dcm(phi, theta, psi, n)
    cp, fp = model.onset(frozen, L)
    F, M, _ = receiver.loads(cp, fp, rho)
    lift = -np.einsum("Nj,Nj->N", L[:, :, 2], F)  # -(L_RT^T F)_z
    return lift, F, M, L


def _inner_trim(receiver, model, frozen, phi, theta0, psi, rho, tol_N, max_iter=30, h_rad=1e-5):
    """Newton on theta (all positions at once) with the wake sample frozen."""
    W = receiver.weight_N
    theta = np.array(theta0, float)
    for _ in range(max_iter):
        lift, F, M, L = _lift_and_loads(receiver, model, frozen, phi, theta, psi, rho)
        res = lift - W
        if np.max(np.abs(res)) <= tol_N:
            return theta, F, M, L, res
        lp = _lift_and_loads(receiver, model, frozen, phi, theta + h_rad, psi, rho)[0]
        lm = _lift_and_loads(receiver, model, frozen, phi, theta - h_rad, psi, rho)[0]
        slope = (lp - lm) / (2.0 * h_rad)
        if not np.all(slope > 0):
            bad = np.flatnonzero(~(slope > 0))
            raise TrimError(
                f"lift does not grow with pitch at {bad.size} position(s) (first: index {bad[0]}); "
                "the receiver cannot be trimmed there"
            )
        # a step of at most 5 deg keeps Newton inside the lattice's linear range
        theta = theta - np.clip(res / slope, -0.087, 0.087)
    raise TrimError(f"inner trim did not converge: max |lift - weight| = {np.max(np.abs(res)):.3g} N")


def trim(
    receiver: Receiver,
    model,
    position_T_m,
    rho_kgpm3,
    q_Pa,
    phi_rad=0.0,
    psi_rad=0.0,
    theta0_rad=None,
    tol_rad=1e-8,
    max_outer=30,
    rel_tol_lift=1e-10,
    progress=None,
    allow_unconverged=False,
) -> TrimResult:
    """Trim the receiver at each position (N, 3) in the wake ``model`` (see the module docstring).

    ``theta0_rad`` is the first guess (scalar or (N,)); default the free-flight trim pitch.
    ``progress`` (a tqdm bar or None) is advanced once per outer iteration. Positions whose pitch
    has not settled to ``tol_rad`` after ``max_outer`` resamplings raise :class:`TrimError`, or with
    ``allow_unconverged`` are flagged False in ``TrimResult.converged``.
    """
    pos = np.asarray(position_T_m, float).reshape(-1, 3)
    n = pos.shape[0]
    phi = np.broadcast_to(np.asarray(phi_rad, float), (n,)).copy()
    psi = np.broadcast_to(np.asarray(psi_rad, float), (n,)).copy()
    if theta0_rad is None:
        theta0_rad = free_flight_trim(receiver, model.V, rho_kgpm3)
    theta = np.broadcast_to(np.asarray(theta0_rad, float), (n,)).copy()
    tol_N = rel_tol_lift * receiver.weight_N
    # per position a 1-D root of h(theta) = g(theta) - theta, g the inner trim at the wake sampled
    # at theta: the plain iteration theta <- g converges linearly (slowly where the single-point
    # rates depend strongly on the pitch, as in a vortex core); a secant step, kept inside a
    # bracket once h has changed sign (then bisection if the secant leaves it), converges fast
    lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
    prev = None
    for outer in range(1, max_outer + 1):  # noqa: B007 (read after the loop)
        L = attitude_dcm(phi, theta, psi, n)
        frozen = model.sample(pos, L, (phi, theta, psi))
        g, F, M, L, res = _inner_trim(receiver, model, frozen, phi, theta, psi, rho_kgpm3, tol_N)
        h = g - theta
        done = np.abs(h) < tol_rad
        if progress is not None:
            progress.update(1)
        if np.all(done):
            break
        lo = np.where(h > 0, np.maximum(lo, theta), lo)
        hi = np.where(h < 0, np.minimum(hi, theta), hi)
        new = g
        if prev is not None:
            dth, dh = theta - prev[0], h - prev[1]
            ok = np.abs(dh) > 1e-12
            new = np.where(ok, theta - h * dth / np.where(ok, dh, 1.0), g)
        bracketed = np.isfinite(lo) & np.isfinite(hi)
        outside = bracketed & ~((new > lo) & (new < hi))
        new = np.where(outside, 0.5 * (lo + hi), new)
        # no bracket yet: never step further than the plain iteration would by 10 times
        new = np.where(~bracketed, theta + np.clip(new - theta, -10 * np.abs(h), 10 * np.abs(h)), new)
        prev = (theta, h)
        # converged positions keep their pitch (and the sample that goes with it)
        theta = np.where(done, theta, new)
    converged = np.abs(h) < tol_rad
    if not np.all(converged) and not allow_unconverged:
        raise TrimError(
            f"{model.name}: the pitch still changed by {np.max(np.abs(h)):.3g} rad after {max_outer} "
            f"resamplings of the wake at {int((~converged).sum())} position(s)"
        )
    coeffs = coefficients(F, M, L, receiver, q_Pa)
    return TrimResult(model.name, g, coeffs, F, M, res, outer, converged, frozen, phi, psi)


def panel_coefficients(receiver: Receiver, model, result: TrimResult, rho_kgpm3, q_Pa, panels):
    """The coefficients (:func:`coefficients`) of some panels' loads alone, at a trimmed state.

    ``result`` is what :func:`trim` returned for ``model`` (its pitch, bank and yaw, and its last
    wake sample); ``panels`` is a boolean (n,) mask, e.g. ``receiver.is_fin``. The circulation is
    the whole lattice's, so the panels' parts of all surfaces add up to the trim's coefficients.
    """
    n = result.theta_rad.shape[0]
    L = attitude_dcm(result.phi_rad, result.theta_rad, result.psi_rad, n)
    cp, fp = model.onset(result.sample, L)
    F, M, _ = receiver.loads(cp, fp, rho_kgpm3, panels=panels)
    return coefficients(F, M, L, receiver, q_Pa)


def free_flight_trim(receiver: Receiver, V_mps, rho_kgpm3):
    """Pitch (rad) at which the receiver's lift equals its weight in the undisturbed stream."""
    model = NoWake(receiver, V_mps)
    pos = np.zeros((1, 3))
    zero = np.zeros(1)
    frozen = model.sample(pos, None, None)
    theta, *_ = _inner_trim(receiver, model, frozen, zero, np.full(1, 0.05), zero, rho_kgpm3, 1e-10 * receiver.weight_N)
    return float(theta[0])
