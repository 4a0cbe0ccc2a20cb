"""The tanker: its planform file, flight condition, and wing solution on the lattice core.

A tanker file (``aarwake/aircraft/vc10.toml`` is the example to copy) holds

- ``[planform]``: span, area, quarter-chord sweep, taper, dihedral, the spanwise position of
  the trailing-edge kink (unswept trailing edge inboard of it), incidence, panel counts. The
  sections of the wing follow from these (:func:`planform_sections`). A tanker whose wing is
  not of this shape may instead give ``[aircraft]`` and ``[[surfaces]]`` in the lattice core's
  format (:mod:`aarwake.lattice.geometry`).
- ``[flight]``: Mach number, lift coefficient and pressure altitude (ISA).
- ``[wake]`` and ``[grid]``: the roll-up and table settings, read by :mod:`aarwake.tanker.tablegen`.

The wing is solved by the shared lattice core (Prandtl-Glauert at the flight Mach number,
AVL's way) with its angle of attack found by root finding so that the lift coefficient from
the Kutta-Joukowski loads equals the file's CL. Tanker axes T are the trimmed tanker's
stability axes (x along the flight path), so the lattice's body axes are turned by alpha
about y into T; the origin (the wing apex) is common to both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.optimize

from ..lattice import Aircraft, LatticeSystem, Section, Surface, build_lattice, compute_loads
from ..lattice.forces import stability_axes, stability_coefficients
from ..lattice.geometry import aircraft_from_dict, read_toml, tomllib  # noqa: F401 (tomllib: tomli on 3.10)
from ..lattice.system import LatticeTooLargeError, freestream_onset
from ..errors import TankerError
from ..settings_check import check_keys

__all__ = [
    "TankerError",
    "TankerFile",
    "TankerFlight",
    "TankerSolution",
    "load_tanker",
    "planform_sections",
    "isa_atmosphere",
    "solve_tanker",
]


# ---------------------------------------------------------------------------------- file
#: the keys a tanker file may hold, table by table (checked by aarwake.settings_check); [wake]
#: and [grid] have their fields in aarwake.tanker.tablegen's settings classes
TANKER_TABLES = ("planform", "flight", "wake", "grid", "aircraft", "surfaces")
PLANFORM_FIELDS = (
    "name",
    "span_m",
    "area_m2",
    "sweep_quarter_chord_deg",
    "taper",
    "dihedral_deg",
    "kink_y_m",
    "root_incidence_deg",
    "tip_incidence_deg",
    "n_span_per_side",
    "n_chord",
)
FLIGHT_FIELDS = ("mach", "CL", "altitude_m")


def _number(table, key, where, *, positive=False, minimum=None, maximum=None, default=...):
    if key not in table:
        if default is not ...:
            return default
        raise TankerError(f"{where}: missing field '{key}'")
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise TankerError(f"{where}: field '{key}' must be a finite number, got {value!r}")
    value = float(value)
    if positive and not value > 0:
        raise TankerError(f"{where}: field '{key}' must be > 0, got {value!r}")
    if minimum is not None and value < minimum:
        raise TankerError(f"{where}: field '{key}' must be >= {minimum}, got {value!r}")
    if maximum is not None and value > maximum:
        raise TankerError(f"{where}: field '{key}' must be <= {maximum}, got {value!r}")
    return value


def _whole(table, key, where, *, minimum=1):
    if key not in table:
        raise TankerError(f"{where}: missing field '{key}'")
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise TankerError(f"{where}: field '{key}' must be a whole number >= {minimum}, got {value!r}")
    return value


def _table(doc, key, where):
    if key not in doc or not isinstance(doc[key], dict):
        raise TankerError(f"{where}: missing table [{key}]")
    return doc[key]


@dataclass(frozen=True)
class TankerFlight:
    """The tanker's steady flight: Mach, CL, altitude (m), and the ISA values there."""

    mach: float
    CL: float
    altitude_m: float
    V_mps: float
    rho_kgpm3: float
    a_mps: float


def isa_atmosphere(altitude_m):
    """ISA troposphere (below 11 km): temperature (K), pressure (Pa), density (kg/m^3), sound speed (m/s)."""
    h = float(altitude_m)
    if not (-500.0 <= h <= 11000.0):
        raise TankerError(f"ISA troposphere only: altitude must be in [-500, 11000] m, got {h}")
    T0, p0, L, R, g, gam = 288.15, 101325.0, 0.0065, 287.05287, 9.80665, 1.4
    T = T0 - L * h
    p = p0 * (T / T0) ** (g / (R * L))
    return T, p, p / (R * T), math.sqrt(gam * R * T)


def planform_sections(
    span_m,
    area_m2,
    sweep_quarter_chord_deg,
    taper,
    dihedral_deg,
    kink_y_m,
    root_incidence_deg=0.0,
    tip_incidence_deg=0.0,
):
    """Root, kink and tip sections (AVL axes) of a wing with a straight leading edge, an unswept
    trailing edge from the root to the kink and a straight trailing edge from the kink to the tip.

    ``taper`` is tip chord / root chord, ``sweep_quarter_chord_deg`` that of the outer panel
    (kink to tip), ``area_m2`` the whole wing's (both halves, to the plane of symmetry).
    Returns (sections, leading-edge sweep in degrees).
    """
    s = 0.5 * span_m
    yk = kink_y_m
    T = math.tan(math.radians(sweep_quarter_chord_deg))
    # unknowns: root chord c_r and t = tan(leading-edge sweep); the kink chord c_k = c_r - yk t
    #   outer quarter-chord sweep: c_k - taper c_r = 4 (s - yk) (t - T)
    #   area: S/2 = (c_r + c_k)/2 yk + (c_k + taper c_r)/2 (s - yk)
    A = np.array(
        [
            [1.0 - taper, -(yk + 4.0 * (s - yk))],
            [yk + 0.5 * (1.0 + taper) * (s - yk), -0.5 * yk * yk - 0.5 * yk * (s - yk)],
        ]
    )
    rhs = np.array([-4.0 * (s - yk) * T, 0.5 * area_m2])
    c_r, t = np.linalg.solve(A, rhs)
    c_k = c_r - yk * t
    c_t = taper * c_r
    dz = math.tan(math.radians(dihedral_deg))
    inc_k = root_incidence_deg + (tip_incidence_deg - root_incidence_deg) * yk / s
    sections = (
        Section((0.0, 0.0, 0.0), float(c_r), float(root_incidence_deg)),
        Section((float(yk * t), float(yk), float(yk * dz)), float(c_k), float(inc_k)),
        Section((float(s * t), float(s), float(s * dz)), float(c_t), float(tip_incidence_deg)),
    )
    return sections, math.degrees(math.atan(t))


def _planform_aircraft(doc, where, source):
    p = _table(doc, "planform", where)
    wp = f"{where}: [planform]"
    check_keys(p, PLANFORM_FIELDS, wp, TankerError)
    name = p.get("name", "tanker")
    if not isinstance(name, str):
        raise TankerError(f"{wp}: field 'name' must be a string, got {name!r}")
    span = _number(p, "span_m", wp, positive=True)
    area = _number(p, "area_m2", wp, positive=True)
    sweep = _number(p, "sweep_quarter_chord_deg", wp, minimum=-60.0, maximum=60.0)
    taper = _number(p, "taper", wp, positive=True, maximum=1.0)
    dihedral = _number(p, "dihedral_deg", wp, minimum=-15.0, maximum=15.0)
    kink = _number(p, "kink_y_m", wp)
    if not 0.0 < kink < 0.5 * span:
        raise TankerError(
            f"{wp}: field 'kink_y_m' = {kink} lies outside the semispan: it must be "
            f"between 0 and span_m / 2 = {0.5 * span}"
        )
    inc_r = _number(p, "root_incidence_deg", wp, minimum=-15.0, maximum=15.0, default=0.0)
    inc_t = _number(p, "tip_incidence_deg", wp, minimum=-15.0, maximum=15.0, default=0.0)
    n_span = _whole(p, "n_span_per_side", wp)
    n_chord = _whole(p, "n_chord", wp)
    sections, _ = planform_sections(span, area, sweep, taper, dihedral, kink, inc_r, inc_t)
    chords = [sec.chord_m for sec in sections]
    if min(chords) <= 0:
        raise TankerError(
            f"{wp}: span_m, area_m2, sweep_quarter_chord_deg, taper and kink_y_m give a "
            f"non-positive chord (root, kink, tip = {chords}); check these fields"
        )
    wing = Surface("wing", "wing", sections, n_span, n_chord, True)
    return Aircraft(
        name=name,
        surfaces=(wing,),
        S_ref_m2=area,
        c_ref_m=area / span,
        b_ref_m=span,
        ref_point_m=(0.0, 0.0, 0.0),
        extra={k: v for k, v in doc.items() if k != "planform"},
        source=str(source),
    ).validate()


@dataclass(frozen=True)
class TankerFile:
    """A parsed tanker file: the aircraft, its flight condition and the raw settings tables."""

    aircraft: Aircraft
    flight: TankerFlight
    settings: dict = field(default_factory=dict)
    source: str = "<memory>"

    @property
    def span_m(self) -> float:
        return self.aircraft.b_ref_m

    @property
    def mean_chord_m(self) -> float:
        """Geometric mean chord S / b (the note's 'wing mean chord')."""
        return self.aircraft.S_ref_m2 / self.aircraft.b_ref_m


def tanker_from_dict(doc: dict, source="<memory>") -> TankerFile:
    """Build a :class:`TankerFile` from a parsed TOML document (errors name field and file)."""
    where = f"tanker file {source}"
    check_keys(doc, TANKER_TABLES, where, TankerError, "table")
    if "planform" in doc and ("surfaces" in doc or "aircraft" in doc):
        # one of the two wings would be ignored without a word
        raise TankerError(
            f"{where}: gives both [planform] and [aircraft]/[[surfaces]]; give one wing: "
            "remove [planform] or remove [aircraft] and [[surfaces]]"
        )
    if "planform" in doc:
        aircraft = _planform_aircraft(doc, where, source)
    elif "surfaces" in doc:
        aircraft = aircraft_from_dict(doc, source, extra_tables=("flight", "wake", "grid"), what="tanker file")
    else:
        raise TankerError(f"{where}: missing table [planform] (or [aircraft] with [[surfaces]])")
    f = _table(doc, "flight", where)
    wf = f"{where}: [flight]"
    check_keys(f, FLIGHT_FIELDS, wf, TankerError)
    mach = _number(f, "mach", wf, minimum=0.0)
    if not mach < 0.95:
        raise TankerError(f"{wf}: field 'mach' must be below 0.95 (Prandtl-Glauert), got {mach}")
    CL = _number(f, "CL", wf, positive=True, maximum=1.5)
    alt = _number(f, "altitude_m", wf, minimum=-500.0, maximum=11000.0)
    _, _, rho, a = isa_atmosphere(alt)
    flight = TankerFlight(mach, CL, alt, mach * a, rho, a)
    if flight.V_mps <= 0:
        raise TankerError(f"{wf}: field 'mach' must be > 0 for a wake to exist, got {mach}")
    settings = {k: v for k, v in doc.items() if k in ("wake", "grid")}
    tanker = TankerFile(aircraft, flight, settings, str(source))
    # [wake] and [grid] are checked here too (their fields are the table generator's settings
    # classes), so that no reader of a tanker file passes over a misspelt setting
    from .settings import read_settings

    read_settings(tanker)
    return tanker


def read_toml_document(path) -> dict:
    """Parse a tanker TOML file; :class:`TankerError` names the file if it is absent or not TOML."""
    return read_toml(path, "tanker file", "copy aarwake/aircraft/vc10.toml and edit it", TankerError)


def load_tanker(path) -> TankerFile:
    """Read a tanker TOML file; :class:`TankerError` names the file and the field."""
    return tanker_from_dict(read_toml_document(path), Path(path))


# ---------------------------------------------------------------------------------- solution
@dataclass
class TankerSolution:
    """The solved tanker wing. Points in tanker axes T (stability axes), m; circulation m^2/s."""

    tanker: TankerFile
    system: LatticeSystem
    alpha_rad: float
    gamma_m2ps: np.ndarray  # (n,) per horseshoe
    coefficients: dict  # CL, CD, Cm, ... from the Kutta-Joukowski loads
    body_to_T: np.ndarray  # (3, 3)

    @property
    def lattice(self):
        return self.system.lattice

    def to_T(self, points_body_m):
        return np.asarray(points_body_m, float) @ self.body_to_T.T

    def span_loading(self):
        """(y_m, strip circulation m^2/s, c*cl / c_mean) at the strip centres, port to starboard.

        c cl / c_mean = 2 Gamma / (V c_mean), the usual span-loading plot's ordinate.
        """
        lat = self.lattice
        gam = lat.strip_sum(self.gamma_m2ps)
        y = lat.strip_centre_m[:, 1]
        order = np.argsort(y)
        V = self.tanker.flight.V_mps
        return y[order], gam[order], (2.0 * gam / (V * self.tanker.mean_chord_m))[order]

    def trailing_edge_points_T_m(self):
        """The distinct strip-edge trailing-edge points (n_strips + 1, 3), sorted by y, tanker axes."""
        lat = self.lattice
        pts = np.concatenate((lat.te_a_m, lat.te_b_m))
        key = np.round(pts, 9)
        _, first = np.unique(key, axis=0, return_index=True)
        uniq = pts[np.sort(first)]
        uniq = uniq[np.argsort(uniq[:, 1], kind="stable")]
        return self.to_T(uniq)

    def wing_segments_T_m(self):
        """The on-surface legs (3 n, 2, 3) of the horseshoes in tanker axes, and their circulations."""
        seg = self.lattice.surface_segments().reshape(-1, 2, 3)
        return self.to_T(seg), np.repeat(self.gamma_m2ps, 3)


def _lift_coefficient(system, tanker, alpha):
    V, rho = tanker.flight.V_mps, tanker.flight.rho_kgpm3
    onset = freestream_onset(V, alpha)
    solved = system.solve(onset)
    loads = compute_loads(solved, onset, rho, np.zeros(3))
    q = 0.5 * rho * V * V
    a = tanker.aircraft
    return solved, stability_coefficients(loads, q, a.S_ref_m2, a.b_ref_m, a.c_ref_m, alpha)


def solve_tanker(tanker: TankerFile) -> TankerSolution:
    """Solve the wing at the flight Mach number with alpha found so that CL = the file's CL."""
    lattice = build_lattice(tanker.aircraft.surfaces)
    try:
        system = LatticeSystem(lattice, tanker.flight.mach)
    except LatticeTooLargeError as exc:
        raise TankerError(f"tanker file {tanker.source}: {exc}") from None
    target = tanker.flight.CL

    def residual(alpha):
        return _lift_coefficient(system, tanker, alpha)[1]["CL"] - target

    lo, hi = math.radians(-10.0), math.radians(20.0)
    if residual(lo) * residual(hi) > 0:
        raise TankerError(
            f"tanker file {tanker.source}: no angle of attack in [-10, 20] deg gives "
            f"[flight] CL = {target}; check the planform and CL"
        )
    alpha = scipy.optimize.brentq(residual, lo, hi, xtol=1e-12, rtol=1e-12)
    solved, coeffs = _lift_coefficient(system, tanker, alpha)
    return TankerSolution(tanker, system, float(alpha), solved.gamma_m2ps, coeffs, stability_axes(alpha))
