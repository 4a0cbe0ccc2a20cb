"""A station-keeping autopilot for the receiver: wings level, height, lateral and longitudinal position by PID.

Cascaded loops on the tanker-relative state (tanker axes, z down): lateral position error ->
bank command -> aileron; height error -> pitch command -> elevator; longitudinal error ->
throttle; a yaw damper and a heading hold on the rudder. Commands are increments on the trim
controls JSBSim found, clipped to +-1 (throttle to 0..1). The gains are set for the F-16's
rate-command flight controls; each receiver may set its own (``jsbsim_model.Receiver.gains``:
the A320 holds its heading, docs/fly.md). They are an engineering choice, not data.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ["Gains", "StationKeeper"]


def _clip(v, lo, hi):
    return lo if v < lo else hi if v > hi else v


@dataclass
class Gains:
    """PID gains (SI units: m, rad, s)."""

    k_y: float = 0.02  # rad of bank per m of lateral error
    k_vy: float = 0.06  # rad of bank per m/s of lateral speed
    bank_max: float = math.radians(15.0)
    k_phi: float = 2.0  # aileron per rad of bank error
    k_p: float = 0.5  # aileron per rad/s of roll rate
    i_phi: float = 0.5  # aileron per rad s of bank error
    k_z: float = 0.01  # rad of pitch per m of height error
    k_vz: float = 0.04  # rad of pitch per m/s of vertical speed
    i_z: float = 0.002  # rad of pitch per m s
    pitch_max: float = math.radians(8.0)
    k_theta: float = 3.0  # elevator per rad of pitch error (positive elevator: nose down)
    k_q: float = 1.0  # elevator per rad/s of pitch rate
    k_x: float = 0.01  # throttle per m of longitudinal error
    k_vx: float = 0.05  # throttle per m/s
    i_x: float = 0.002  # throttle per m s
    k_r: float = 0.5  # rudder per rad/s of yaw rate
    # rudder per rad of heading off the tanker's. JSBSim's rudder: positive = nose left (Cndr < 0
    # in both aircraft files; the A320's own yaw damper adds +2 r), so +k_psi psi turns it back
    k_psi: float = 0.0


@dataclass
class StationKeeper:
    """Holds the receiver at a target (x, y, z) in tanker axes; ``command`` gives control increments."""

    trim: dict
    theta_trim_rad: float
    gains: Gains = field(default_factory=Gains)
    int_phi: float = 0.0
    int_z: float = 0.0
    int_x: float = 0.0
    _prev: tuple | None = None

    def command(self, target_T_m, rel, rates, dt_s):
        """Control positions (aileron, elevator, rudder, throttle) for the state ``rel`` = (x, y, z, phi,
        theta, psi) and body ``rates`` = (p, q, r); speeds come from the change since the last call."""
        g = self.gains
        x, y, z, phi, theta, psi = rel
        p, q, r = rates
        if self._prev is None:
            vx = vy = vz = 0.0
        else:
            vx, vy, vz = ((a - b) / dt_s for a, b in zip((x, y, z), self._prev))
        self._prev = (x, y, z)
        xt, yt, zt = target_T_m
        # to move to starboard (y below target) bank right (phi > 0)
        phi_cmd = _clip(g.k_y * (yt - y) - g.k_vy * vy, -g.bank_max, g.bank_max)
        e_phi = phi_cmd - phi
        self.int_phi = _clip(self.int_phi + e_phi * dt_s, -0.5, 0.5)
        aileron = g.k_phi * e_phi - g.k_p * p + g.i_phi * self.int_phi
        # below the target (z > zt) pitch up
        e_z = z - zt
        self.int_z = _clip(self.int_z + e_z * dt_s, -20.0, 20.0)
        theta_cmd = self.theta_trim_rad + _clip(
            g.k_z * e_z + g.k_vz * vz + g.i_z * self.int_z, -g.pitch_max, g.pitch_max
        )
        elevator = -(g.k_theta * (theta_cmd - theta) - g.k_q * q)
        e_x = xt - x
        self.int_x = _clip(self.int_x + e_x * dt_s, -100.0, 100.0)
        throttle = g.k_x * e_x - g.k_vx * vx + g.i_x * self.int_x
        rudder = -g.k_r * r + g.k_psi * psi
        t = self.trim
        return (
            _clip(t["fcs/aileron-cmd-norm"] + aileron, -1.0, 1.0),
            _clip(t["fcs/elevator-cmd-norm"] + elevator, -1.0, 1.0),
            _clip(t["fcs/rudder-cmd-norm"] + rudder, -1.0, 1.0),
            _clip(t["fcs/throttle-cmd-norm"] + throttle, 0.0, 1.0),
        )
