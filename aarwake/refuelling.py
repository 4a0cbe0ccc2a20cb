"""The VC10's refuelling stations and the receivers' pre-contact and contact positions, tanker axes: the one place they are written.

docs/refuelling_positions.md, its plot (:func:`aarwake.plots.plot_refuelling_positions`) and
``aarwake info --positions`` read these tables. Every length carries its source or the word
"estimate" (no public drawing with the VC10's pod and hose-drum positions, nor the receivers'
probe positions, was found; see the doc).

Tanker axes (docs/conventions.md): x forward, y starboard, z down, origin at the wing apex. A
drogue trails behind and below its station: the hose at ``HOSE_ANGLE_DEG`` below the flight
path, drogue at hose length L: (x - L cos a, y, z + L sin a). A receiver's CG at contact is its
probe tip's offset behind the drogue; at pre-contact a further ``PRE_CONTACT_BEHIND_M``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = [
    "Station",
    "Receiver",
    "STATIONS",
    "RECEIVERS",
    "HOSE_ANGLE_DEG",
    "PRE_CONTACT_BEHIND_M",
    "drogue_T_m",
    "positions",
    "trust_at_positions",
]


@dataclass(frozen=True)
class Station:
    """A hose's exit on the tanker, tanker axes (m), and its trailed hose length (m)."""

    name: str
    exit_T_m: tuple
    hose_m: float
    source: str


@dataclass(frozen=True)
class Receiver:
    """A receiver: its span (m) and its probe tip relative to its CG (forward, starboard, down; m)."""

    name: str
    span_m: float
    probe_from_cg_m: tuple
    stations: tuple
    source: str


#: the hose below the flight path (estimate: a drogue trails a few degrees below the exit in photographs)
HOSE_ANGLE_DEG = 10.0
#: how far behind the contact position a receiver waits at pre-contact (estimate: "a few metres" in AAR usage)
PRE_CONTACT_BEHIND_M = 3.0

STATIONS = (
    Station(
        "HDU (centreline)",
        (-14.0, 0.0, 2.5),
        24.4,
        "centreline hose of the K3s and the K4 (published: FlightGlobal 2012, the C1Ks have wing-pod hoses "
        "only); a hose drum unit in the rear fuselage, its exit 14 m aft of the apex and 2.5 m below it, "
        "and the 24.4 m (80 ft) hose: estimates",
    ),
    Station(
        "port pod",
        (-11.0, -14.5, 1.8),
        15.2,
        "Mk 32 wing pod under the outboard section of each wing (published: 'a refuelling pod under the "
        "outboard section of each wing'); spanwise 14.5 m (65 % of the semispan), 11 m aft of the apex, "
        "1.8 m below it and the 15.2 m (50 ft) hose: estimates",
    ),
    Station("starboard pod", (-11.0, 14.5, 1.8), 15.2, "as the port pod, mirrored"),
)

RECEIVERS = (
    Receiver(
        "Tornado",
        13.91,
        (9.0, 1.0, -1.0),
        ("HDU (centreline)", "port pod", "starboard pod"),
        "span 13.91 m at 25 deg sweep (docs/conventions.md); the retractable probe on the starboard side of "
        "the nose, its tip 9 m ahead of, 1 m to starboard of and 1 m above the CG: estimates",
    ),
    Receiver(
        "Hercules-class",
        40.4,
        (15.5, 1.0, -3.0),
        ("HDU (centreline)",),
        "span 40.4 m (C-130); the probe above the cockpit on the starboard side, its tip 15.5 m "
        "ahead of, 1 m to starboard of and 3 m above the CG: estimates; behind the centreline hose only",
    ),
)


def drogue_T_m(station: Station):
    """The drogue's position behind ``station``, tanker axes, m."""
    a = math.radians(HOSE_ANGLE_DEG)
    x, y, z = station.exit_T_m
    return (x - station.hose_m * math.cos(a), y, z + station.hose_m * math.sin(a))


def positions():
    """Rows (receiver, station, what, (x, y, z) m tanker axes) of every drogue, contact and pre-contact CG position."""
    stations = {s.name: s for s in STATIONS}
    rows = [("-", s.name, "drogue", drogue_T_m(s)) for s in STATIONS]
    for r in RECEIVERS:
        for name in r.stations:
            dx, dy, dz = drogue_T_m(stations[name])
            px, py, pz = r.probe_from_cg_m  # receiver at zero attitude: body axes parallel to tanker axes
            contact = (dx - px, dy - py, dz - pz)
            rows.append((r.name, name, "contact", contact))
            rows.append((r.name, name, "pre-contact", (contact[0] - PRE_CONTACT_BEHIND_M, contact[1], contact[2])))
    return rows


def trust_at_positions(table=None):
    """Rows (receiver, station, what, reason) for every receiver position: the FMU's reason not to trust the
    single point there with b_receiver the receiver's span, or "trusted" (the table: the shipped one by default)."""
    from .plots import load_or_default
    from .runtime.landmarks import distances_point, untrusted_reason
    from .runtime.trust_regions import RULE
    from .tanker.landmarks import table_landmarks

    table = load_or_default(table)
    lm = table_landmarks(table)
    span = {r.name: r.span_m for r in RECEIVERS}
    rows = []
    for receiver, station, what, (x, y, z) in positions():
        if receiver in span:
            reason = untrusted_reason(
                RULE, lm, x, distances_point(lm, x, y, z), span[receiver], bool(table.contains([x, y, z]))
            )
            rows.append((receiver, station, what, reason or "trusted"))
    return rows
