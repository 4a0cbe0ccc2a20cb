"""The JSBSim side of a flight: the receivers, their working copies and one trimmed JSBSim instance.

A receiver is flown from a *working copy* of the JSBSim aircraft folder (written under the run's
working folder; the installed ``jsbsim`` package is only read). The copy differs from the stock
aircraft in two places, both inert when the wake is off:

- in ``<aerodynamics>``, every read of ``velocities/{p,q,r}-aero-rad_sec`` is replaced by a
  property of ours that is that rate minus an equivalent wake rate (JSBSim's own rate
  properties are read-only). Functions of the ROLL, PITCH, LIFT and DRAG axes see
  P - P1w, Q - Q_w, R - R1w (the wing's and tailplane's rates); functions of the SIDE and YAW
  axes see P - P2w, Q - Q_w, R - R2w (the fin's), the nearest an aircraft whose damping data
  is given per axis, not per surface, can come to Etkin's split. The flight-control system is
  not touched: it keeps reading ``velocities/*-aero-rad_sec``, which with no turbulence is the
  inertial body rate, what a rate gyro measures;
- ``<external_reactions>`` gets a force ``aarwake_wake_force`` and a moment
  ``aarwake_wake_moment`` in body axes, which the ``loads`` coupling writes each step (the
  force's point of action is moved to the CG each step, so it adds no moment of its own).
"""

from __future__ import annotations

import os
import shutil
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from ..shipped import aircraft_path
from ..errors import FlyError
from .autopilot import Gains

__all__ = [
    "Receiver",
    "RECEIVERS",
    "receiver",
    "jsbsim_root",
    "write_working_copy",
    "JSBSimAircraft",
    "WAKE_RATE_PROPERTIES",
    "FT_M",
    "LBF_N",
    "SLUGFT2_KGM2",
]

FT_M = 0.3048  # m per ft
LBF_N = 4.4482216152605  # N per lbf
SLUGFT2_KGM2 = 1.3558179483314004  # kg m^2 per slug ft^2

#: the properties of ours that carry the equivalent wake rates (rad/s), receiver body axes
WAKE_RATE_PROPERTIES = {
    "p1": "aarwake/wake-p1-rad_sec",
    "p2": "aarwake/wake-p2-rad_sec",
    "q": "aarwake/wake-q-rad_sec",
    "r1": "aarwake/wake-r1-rad_sec",
    "r2": "aarwake/wake-r2-rad_sec",
}
#: axes whose aerodynamics see the fin's rates (P2w, R2w); every other axis sees the wing's
_FIN_AXES = ("SIDE", "YAW")
#: the controls the autopilot writes every step, in the order of its commands
CONTROL_PROPERTIES = ("fcs/aileron-cmd-norm", "fcs/elevator-cmd-norm", "fcs/rudder-cmd-norm", "fcs/throttle-cmd-norm")
FORCE_NAME = "aarwake_wake_force"
MOMENT_NAME = "aarwake_wake_moment"


@dataclass(frozen=True)
class Receiver:
    """A receiver the project can fly: its JSBSim model and its lattice geometry file (None: none yet)."""

    name: str
    jsbsim_model: str
    geometry_file: str | None
    description: str
    gains: Gains = field(default_factory=Gains)  # the station keeper's (autopilot.Gains)

    def geometry_path(self) -> Path | None:
        return None if self.geometry_file is None else aircraft_path(self.geometry_file)


#: name -> Receiver. The stock C130 is not here: it does not trim at 120-180 m/s (docs/fly.md)
RECEIVERS = {
    "f16": Receiver("f16", "f16", "f16.toml", "General Dynamics F-16 (JSBSim f16), span 9.14 m"),
    "A320": Receiver(
        "A320",
        "A320",
        "a320.toml",
        "Airbus A320 (JSBSim A320), span 33.9 m: the large receiver (the stock C130 does not trim)",
        # on the centreline in the wake its heading drifts (0.1 deg in 15 s) and the lateral
        # loop banks 0.67 deg to correct it; holding the heading keeps it within 0.33 deg (docs/fly.md)
        Gains(k_psi=10.0),
    ),
}


def receiver(name: str) -> Receiver:
    """The :class:`Receiver` called ``name``, or a FlyError that lists the available ones."""
    try:
        return RECEIVERS[name]
    except KeyError:
        raise FlyError(
            f"unknown aircraft {name!r}; available: {', '.join(sorted(RECEIVERS))} (give one with --aircraft)"
        ) from None


def jsbsim_root() -> Path:
    """The installed jsbsim package's data folder (aircraft/, engine/, systems/), only ever read."""
    import jsbsim

    return Path(jsbsim.get_default_root_dir())


def _substitute_rates(aero: ET.Element):
    """Point every rate read of the aerodynamics at our rate-minus-wake properties (see the module doc)."""

    def walk(elem, fin):
        for child in elem:
            if child.tag == "axis":
                walk(child, child.get("name", "").upper() in _FIN_AXES)
                continue
            if child.tag in ("property", "independentVar") and child.text:
                text = child.text.strip()
                for axis in "pqr":
                    if text == f"velocities/{axis}-aero-rad_sec":
                        child.text = _effective_property(axis, fin)
            walk(child, fin)

    walk(aero, False)


def _effective_property(axis: str, fin: bool) -> str:
    which = "q" if axis == "q" else f"{axis}{2 if fin else 1}"
    return f"aarwake/{which}-aero-minus-wake-rad_sec"


def _definitions(aero: ET.Element):
    """Declare the wake rates (0 until written) and the rate-minus-wake functions, first in <aerodynamics>
    so that they are evaluated before the axes read them."""
    new = []
    for prop in WAKE_RATE_PROPERTIES.values():
        el = ET.Element("property", value="0")
        el.text = prop
        new.append(el)
    for key, prop in WAKE_RATE_PROPERTIES.items():
        axis = key[0]
        fn = ET.Element("function", name=_effective_property(axis, key.endswith("2")))
        diff = ET.SubElement(fn, "difference")
        ET.SubElement(diff, "property").text = f"velocities/{axis}-aero-rad_sec"
        ET.SubElement(diff, "property").text = prop
        new.append(fn)
    for k, el in enumerate(new):
        aero.insert(k, el)


def _external_reactions(root: ET.Element):
    section = root.find("external_reactions")
    if section is None:
        section = ET.Element("external_reactions")
        aero_at = list(root).index(root.find("aerodynamics"))
        root.insert(aero_at + 1, section)
    force = ET.SubElement(section, "force", name=FORCE_NAME, frame="BODY")
    loc = ET.SubElement(force, "location", unit="IN")
    for c in "xyz":
        ET.SubElement(loc, c).text = "0"
    direction = ET.SubElement(force, "direction")
    for c in "xyz":
        ET.SubElement(direction, c).text = "1" if c == "x" else "0"
    moment = ET.SubElement(section, "moment", name=MOMENT_NAME, frame="BODY")
    direction = ET.SubElement(moment, "direction")
    for c in "xyz":
        ET.SubElement(direction, c).text = "1" if c == "x" else "0"


def write_working_copy(model: str, work_dir) -> Path:
    """Copy JSBSim's aircraft folder ``model`` into ``work_dir/aircraft/model`` with the two changes of
    the module's docstring; return the aircraft folder root (``work_dir/aircraft``)."""
    src = jsbsim_root() / "aircraft" / model
    if not (src / f"{model}.xml").is_file():
        raise FlyError(f"JSBSim has no aircraft {model!r} in {src.parent}; check the jsbsim installation")
    dst_root = Path(work_dir) / "aircraft"
    dst = dst_root / model
    if dst.exists():
        shutil.rmtree(dst)
    shutil.copytree(src, dst)
    os.chmod(dst, 0o755)
    tree = ET.parse(src / f"{model}.xml", parser=ET.XMLParser(target=ET.TreeBuilder(insert_comments=True)))
    root = tree.getroot()
    aero = root.find("aerodynamics")
    if aero is None or aero.get("file"):
        raise FlyError(
            f"JSBSim aircraft {model!r} keeps its aerodynamics outside {model}.xml; aarwake fly cannot couple it"
        )
    _substitute_rates(aero)
    _definitions(aero)
    _external_reactions(root)
    xml_path = dst / f"{model}.xml"
    xml_path.chmod(0o644)
    tree.write(xml_path, encoding="utf-8", xml_declaration=True)
    return dst_root


class JSBSimAircraft:
    """One JSBSim instance flying the working copy of a receiver, trimmed straight and level.

    Starts on the equator heading north (so local NED axes are the tanker's axes and the Earth's
    rotation adds no Coriolis drift to a northbound flight; docs/fly.md), at ``altitude_m``
    and true airspeed ``speed_mps``, engines running, gear up, then trimmed by JSBSim's
    ``simulation/do_simple_trim`` with the wake off. A trim failure is a FlyError.
    """

    def __init__(self, spec: Receiver, work_dir, altitude_m: float, speed_mps: float, rate_hz: float):
        import jsbsim

        aircraft_dir = write_working_copy(spec.jsbsim_model, work_dir)
        # JSBSim prints its banner and trim chatter on stdout unless this is 0 when an instance is
        # made (set_debug_level comes too late for the banner); a user's own setting wins
        os.environ.setdefault("JSBSIM_DEBUG", "0")
        fdm = jsbsim.FGFDMExec(str(jsbsim_root()), None)
        fdm.set_debug_level(0)
        fdm.set_aircraft_path(str(aircraft_dir))
        fdm.set_engine_path(str(jsbsim_root() / "engine"))
        fdm.set_systems_path(str(jsbsim_root() / "systems"))
        if not fdm.load_model(spec.jsbsim_model):
            raise FlyError(f"JSBSim could not load the working copy of {spec.jsbsim_model!r} in {aircraft_dir}")
        fdm.set_dt(1.0 / rate_hz)
        fdm["ic/lat-geod-deg"] = 0.0
        fdm["ic/long-gc-deg"] = 0.0
        fdm["ic/h-sl-ft"] = altitude_m / FT_M
        fdm["ic/vt-fps"] = speed_mps / FT_M
        fdm["ic/gamma-deg"] = 0.0
        fdm["ic/psi-true-deg"] = 0.0
        fdm.run_ic()
        fdm["propulsion/set-running"] = -1
        fdm["gear/gear-cmd-norm"] = 0.0
        fdm["gear/gear-pos-norm"] = 0.0
        try:
            fdm["simulation/do_simple_trim"] = 1
        except Exception as exc:  # jsbsim.TrimFailureError; its type is not exported by every version
            raise FlyError(
                f"JSBSim cannot trim {spec.name} straight and level at {speed_mps:.1f} m/s, "
                f"{altitude_m:.0f} m ({exc}); choose another aircraft"
            ) from None
        fdm[f"external_reactions/{FORCE_NAME}/magnitude"] = 1.0
        fdm[f"external_reactions/{MOMENT_NAME}/magnitude-lbsft"] = 1.0
        self.fdm = fdm
        # the properties written every step, as bound setters of their nodes: fdm[name] = value looks the
        # path up on every call (0.8 us), a node's set_double_value does not (0.1 us); the same write
        pm = fdm.get_property_manager()
        setters = {
            name: pm.get_node(name, True).set_double_value
            for name in (
                *CONTROL_PROPERTIES,
                *WAKE_RATE_PROPERTIES.values(),
                *(f"atmosphere/wind-{d}-fps" for d in ("north", "east", "down")),
                *(f"external_reactions/{FORCE_NAME}/{c}" for c in ("location-x-in", "location-y-in", "location-z-in")),
                *(f"external_reactions/{FORCE_NAME}/{c}" for c in "xyz"),
                *(f"external_reactions/{MOMENT_NAME}/{c}" for c in "lmn"),
            )
        }
        self._set_controls = tuple(setters[name] for name in CONTROL_PROPERTIES)
        self._set_wake_rates = tuple(setters[WAKE_RATE_PROPERTIES[k]] for k in ("p1", "p2", "q", "r1", "r2"))
        self._set_wind = tuple(setters[f"atmosphere/wind-{d}-fps"] for d in ("north", "east", "down"))
        self._set_force_location = tuple(setters[f"external_reactions/{FORCE_NAME}/location-{c}-in"] for c in "xyz")
        self._set_force = tuple(setters[f"external_reactions/{FORCE_NAME}/{c}"] for c in "xyz")
        self._set_moment = tuple(setters[f"external_reactions/{MOMENT_NAME}/{c}"] for c in "lmn")
        self._get_cg = tuple(pm.get_node(f"inertia/cg-{c}-in").get_double_value for c in "xyz")
        self.spec = spec
        self.dt_s = 1.0 / rate_hz
        self.trim_controls = {k: fdm[k] for k in CONTROL_PROPERTIES}
        self.inertia_kgm2 = self.inertia()

    def inertia(self):
        """(Ixx, Iyy, Izz, Ixz) in kg m^2, body axes, JSBSim's current values (Ixz as in
        L = Ixx pdot - Ixz rdot + ...)."""
        f = self.fdm
        return tuple(f[f"inertia/{n}-slugs_ft2"] * SLUGFT2_KGM2 for n in ("ixx", "iyy", "izz", "ixz"))

    def set_controls(self, aileron, elevator, rudder, throttle):
        """The controls of :data:`CONTROL_PROPERTIES` (normalised commands)."""
        a, e, r, t = self._set_controls
        a(aileron)
        e(elevator)
        r(rudder)
        t(throttle)

    def set_wake_rates(self, p1, p2, q, r1, r2):
        for setter, value in zip(self._set_wake_rates, (p1, p2, q, r1, r2)):
            setter(value)

    def set_wind_NED(self, north_mps, east_mps, down_mps):
        n, e, d = self._set_wind
        n(north_mps / FT_M)
        e(east_mps / FT_M)
        d(down_mps / FT_M)

    def set_body_loads(self, force_R_N, moment_R_Nm):
        """Force (N) and moment about the CG (N m), body axes x forward, y starboard, z down."""
        # JSBSim's structural frame (x aft, z up) locates the force: put it on the CG
        for setter, getter in zip(self._set_force_location, self._get_cg):
            setter(getter())
        for setter, value in zip(self._set_force, force_R_N):
            setter(value / LBF_N)
        k = 1.0 / (LBF_N * FT_M)
        for setter, value in zip(self._set_moment, moment_R_Nm):
            setter(value * k)
