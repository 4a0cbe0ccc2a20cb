"""The flights: station keeping, a traverse across the starboard tip vortex, and the release (the note's upset).

A :class:`Scenario` gives the start position (tanker axes), the autopilot's target at each time
(None: hands off, controls back at their trim positions) and a default duration. Positions not
given are found from the wake table, never typed in: the starboard tip vortex one span behind
is where the single-point roll rate P1w is largest in magnitude (:func:`starboard_tip_vortex`).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import FlyError

__all__ = ["SCENARIOS", "Scenario", "starboard_tip_vortex", "make_scenario", "check_position", "RELEASE_INBOARD_M"]

SCENARIOS = ("station", "traverse", "release")
#: how far inboard of the starboard tip vortex's centre the release starts, m
RELEASE_INBOARD_M = 2.5
#: the contact position's depth below the wing apex, in tanker spans (the demo's default too)
CONTACT_Z_SPANS = 0.1


def starboard_tip_vortex(table, x_m, step_m=0.1):
    """(y, z) in tanker axes, m, of the largest |P1w| at ``x_m`` on the starboard side: the tip vortex's core."""
    from ..runtime.single_point import single_point_floats

    b = table.span_m
    best = (-1.0, 0.0, 0.0)
    n_y, n_z = int(0.3 * b / step_m), int(0.2 * b / step_m)
    for i in range(n_y + 1):
        y = 0.3 * b + i * step_m
        for k in range(n_z + 1):
            z = -0.1 * b + k * step_m
            out, inside = single_point_floats(table, x_m, y, z, 0.0, 0.0, 0.0, table.V_ref_mps)
            if inside and abs(out[3]) > best[0]:
                best = (abs(out[3]), y, z)
    return best[1], best[2]


def check_position(table, position_T_m, what="position"):
    """A FlyError unless ``position_T_m`` lies inside the table's grid."""
    bounds = table.bounds_m
    for value, (lo, hi), axis in zip(position_T_m, bounds, "xyz"):
        if not lo <= value <= hi:
            box = ", ".join(f"{a} {low:.1f} .. {high:.1f}" for a, (low, high) in zip("xyz", bounds))
            raise FlyError(
                f"the {what} {axis} = {value:g} m lies outside the wake table ({box} m, tanker "
                "axes); choose one inside with --position x,y,z"
            )


@dataclass
class Scenario:
    """``start_T_m``: where the receiver starts; ``hold_s``: how long the autopilot flies (None: always);
    ``target(t)`` the autopilot's target position (tanker axes, m), None once it has let go."""

    name: str
    start_T_m: tuple
    duration_s: float
    hold_s: float | None = None
    sweep_mps: float = 0.0  # traverse: the target's lateral speed

    def target(self, t_s):
        if self.hold_s is not None and t_s >= self.hold_s:
            return None
        x, y, z = self.start_T_m
        return (x, y + self.sweep_mps * t_s, z)


def make_scenario(name, table, position_T_m=None, duration_s=None, hold_s=None):
    """The scenario ``name`` on ``table``, its positions checked against the grid (FlyError if outside)."""
    if name not in SCENARIOS:
        raise FlyError(f"unknown scenario {name!r}; available: {', '.join(SCENARIOS)}")
    b = table.span_m
    x = -b
    if name == "station":
        start = position_T_m or (x, 0.0, CONTACT_Z_SPANS * b)
        sc = Scenario(name, tuple(start), 30.0 if duration_s is None else duration_s)
    elif name == "traverse":
        if position_T_m is None:
            yv, zv = starboard_tip_vortex(table, x)
            position_T_m = (x, yv - 8.0, zv)
        dur = 16.0 if duration_s is None else duration_s
        # sweep 16 m across (8 m either side of the start's vortex offset) in the duration
        sc = Scenario(name, tuple(position_T_m), dur, sweep_mps=16.0 / dur)
        check_position(
            table, (sc.start_T_m[0], sc.start_T_m[1] + sc.sweep_mps * dur, sc.start_T_m[2]), "traverse's end"
        )
    else:
        if position_T_m is None:
            yv, zv = starboard_tip_vortex(table, x)
            position_T_m = (x, yv - RELEASE_INBOARD_M, zv)
        sc = Scenario(
            name,
            tuple(position_T_m),
            8.0 if duration_s is None else duration_s,
            hold_s=1.0 if hold_s is None else hold_s,
        )
    if not sc.duration_s > 0:
        raise FlyError(f"--duration must be > 0 s, got {sc.duration_s:g}")
    check_position(table, sc.start_T_m)
    return sc
