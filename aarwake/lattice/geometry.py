"""Lifting-surface geometry: sections, surfaces, aircraft, and the TOML file that holds them.

Coordinates here are in the geometry-file frame, which is AVL's: x aft, y starboard, z up,
metres, origin at the wing apex (leading edge of the root chord). The lattice converts them
to body axes (x forward, y starboard, z down) with (x, y, z) -> (-x, y, -z).

A file looks like this (a tanker file adds [flight], [wake] and [grid], which the tanker's
modules read and pass as ``extra_tables``; they are kept in ``Aircraft.extra``). Every table,
surface and section is checked for keys it does not know (:func:`aarwake.settings_check.check_keys`):
a misspelt field is refused with the closest known name, never ignored::

    [aircraft]
    name = "Simple wing"
    S_ref_m2 = 30.0          # reference area
    c_ref_m = 2.0            # reference (mean) chord
    b_ref_m = 15.0           # reference span
    ref_point_m = [0.5, 0.0, 0.0]   # moment reference, AVL axes
    mass_kg = 1000.0         # optional
    cg_m = [0.5, 0.0, 0.0]   # optional, AVL axes; defaults to ref_point_m

    [[surfaces]]
    name = "wing"
    kind = "wing"            # wing | tailplane | fin
    n_span = 12              # spanwise panels (per side when mirrored)
    n_chord = 1
    mirror = true            # add the port half (y -> -y)
    sections = [
      { le_m = [0.0, 0.0, 0.0], chord_m = 2.2, incidence_deg = 2.0 },
      { le_m = [0.4, 7.5, 0.0], chord_m = 1.8, incidence_deg = 2.0 },
    ]
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from ..errors import GeometryError
from ..settings_check import check_keys

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["GeometryError", "Section", "Surface", "Aircraft", "load_aircraft", "read_toml", "SURFACE_KINDS"]

SURFACE_KINDS = ("wing", "tailplane", "fin")
#: the keys an aircraft file may hold, table by table (what :func:`aircraft_from_dict` reads)
AIRCRAFT_TABLES = ("aircraft", "surfaces")
AIRCRAFT_FIELDS = ("name", "S_ref_m2", "c_ref_m", "b_ref_m", "ref_point_m", "mass_kg", "cg_m")
SURFACE_FIELDS = ("name", "kind", "n_span", "n_chord", "mirror", "sections")
SECTION_FIELDS = ("le_m", "chord_m", "incidence_deg")


@dataclass(frozen=True)
class Section:
    """A chord line: leading-edge point (AVL axes, m), chord (m), incidence (deg, nose up)."""

    le_m: tuple
    chord_m: float
    incidence_deg: float = 0.0


@dataclass(frozen=True)
class Surface:
    """A lifting surface through two or more sections, panelled uniformly along its span.

    ``n_span`` spanwise panels are spaced equally along the surface's span-wise arc length
    (in the y-z plane) over all sections together; ``n_chord`` chordwise panels are spaced
    equally along the chord. ``mirror`` adds the port half (y -> -y) with as many panels.
    """

    name: str
    kind: str
    sections: tuple
    n_span: int
    n_chord: int
    mirror: bool = True

    def validate(self, where="surface"):
        if self.kind not in SURFACE_KINDS:
            raise GeometryError(f"{where}: kind must be one of {SURFACE_KINDS}, got {self.kind!r}")
        for key in ("n_span", "n_chord"):
            value = getattr(self, key)
            if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < 1:
                raise GeometryError(f"{where}: {key} must be a whole number >= 1, got {value!r}")
        if len(self.sections) < 2:
            raise GeometryError(f"{where}: sections needs at least 2 sections, got {len(self.sections)}")
        for k, s in enumerate(self.sections):
            if np.shape(s.le_m) != (3,) or not np.all(np.isfinite(s.le_m)):
                raise GeometryError(f"{where}: sections[{k}].le_m must be 3 finite numbers, got {s.le_m!r}")
            if not (np.isfinite(s.chord_m) and s.chord_m > 0):
                raise GeometryError(f"{where}: sections[{k}].chord_m must be > 0, got {s.chord_m!r}")
            if not (np.isfinite(s.incidence_deg) and abs(s.incidence_deg) < 45):
                raise GeometryError(
                    f"{where}: sections[{k}].incidence_deg must be within +-45, got {s.incidence_deg!r}"
                )
        le = np.array([s.le_m for s in self.sections], float)
        steps = np.hypot(np.diff(le[:, 1]), np.diff(le[:, 2]))
        if not np.all(steps > 0):
            k = int(np.argmin(steps))
            raise GeometryError(
                f"{where}: sections[{k}] and sections[{k + 1}] are at the same span-wise station "
                "(their y-z positions coincide); sections must advance along the span"
            )
        if self.mirror and np.any(le[:, 1] < -1e-9):
            raise GeometryError(
                f"{where}: a mirrored surface is given by its starboard half (y >= 0), "
                f"but a section has y = {le[:, 1].min()}"
            )
        return self

    def scaled(self, factor):
        """The surface with every length multiplied by ``factor`` (same panel counts)."""
        return replace(
            self,
            sections=tuple(
                Section(tuple(float(factor) * np.asarray(s.le_m)), float(factor) * s.chord_m, s.incidence_deg)
                for s in self.sections
            ),
        )


@dataclass(frozen=True)
class Aircraft:
    """Surfaces plus reference values. Points are in AVL axes (x aft, y starboard, z up), m."""

    name: str
    surfaces: tuple
    S_ref_m2: float
    c_ref_m: float
    b_ref_m: float
    ref_point_m: tuple = (0.0, 0.0, 0.0)
    mass_kg: float | None = None
    cg_m: tuple | None = None
    extra: dict = field(default_factory=dict, compare=False)
    source: str = "<memory>"

    def validate(self):
        where = f"aircraft file {self.source}"
        for key in ("S_ref_m2", "c_ref_m", "b_ref_m"):
            value = getattr(self, key)
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value > 0):
                raise GeometryError(f"{where}: [aircraft] {key} must be a positive number, got {value!r}")
        if self.mass_kg is not None and not (np.isfinite(self.mass_kg) and self.mass_kg > 0):
            raise GeometryError(f"{where}: [aircraft] mass_kg must be positive, got {self.mass_kg!r}")
        for key in ("ref_point_m", "cg_m"):
            value = getattr(self, key)
            if value is not None and (np.shape(value) != (3,) or not np.all(np.isfinite(value))):
                raise GeometryError(f"{where}: [aircraft] {key} must be 3 finite numbers, got {value!r}")
        if not self.surfaces:
            raise GeometryError(f"{where}: no [[surfaces]] given")
        for k, s in enumerate(self.surfaces):
            s.validate(f"{where}: surfaces[{k}] ({s.name})")
        return self

    @property
    def cg_or_ref_m(self):
        return self.ref_point_m if self.cg_m is None else self.cg_m

    def scaled(self, factor):
        """Geometrically similar aircraft: lengths x factor, areas x factor^2 (mass unchanged)."""
        f = float(factor)
        return replace(
            self,
            name=f"{self.name} x{f:g}",
            surfaces=tuple(s.scaled(f) for s in self.surfaces),
            S_ref_m2=self.S_ref_m2 * f * f,
            c_ref_m=self.c_ref_m * f,
            b_ref_m=self.b_ref_m * f,
            ref_point_m=tuple(f * np.asarray(self.ref_point_m)),
            cg_m=None if self.cg_m is None else tuple(f * np.asarray(self.cg_m)),
        )


def _get(table, key, where, kind=None, default=...):
    if key not in table:
        if default is not ...:
            return default
        raise GeometryError(f"{where}: missing field '{key}'")
    value = table[key]
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise GeometryError(f"{where}: field '{key}' must be a number, got {value!r}")
        return float(value)
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise GeometryError(f"{where}: field '{key}' must be a whole number, got {value!r}")
        return value
    if kind == "vec3":
        if not (
            isinstance(value, list)
            and len(value) == 3
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        ):
            raise GeometryError(f"{where}: field '{key}' must be a list of 3 numbers, got {value!r}")
        return tuple(float(v) for v in value)
    if kind is str and not isinstance(value, str):
        raise GeometryError(f"{where}: field '{key}' must be a string, got {value!r}")
    if kind is bool and not isinstance(value, bool):
        raise GeometryError(f"{where}: field '{key}' must be true or false, got {value!r}")
    return value


def aircraft_from_dict(doc: dict, source="<memory>", extra_tables=(), what="aircraft file") -> Aircraft:
    """Build and validate an :class:`Aircraft` from a parsed TOML document.

    ``extra_tables``: the top-level tables besides [aircraft] and [[surfaces]] that the caller
    reads itself (a tanker's [flight], [wake], [grid]); any other is refused as unknown.
    """
    where = f"{what} {source}"
    check_keys(doc, AIRCRAFT_TABLES + tuple(extra_tables), where, GeometryError, "table")
    if not isinstance(doc.get("aircraft"), dict):
        raise GeometryError(f"{where}: missing table [aircraft]")
    a = doc["aircraft"]
    wa = f"{where}: [aircraft]"
    check_keys(a, AIRCRAFT_FIELDS, wa, GeometryError)
    surfaces = []
    raw_surfaces = doc.get("surfaces")
    if not isinstance(raw_surfaces, list) or not raw_surfaces:
        raise GeometryError(f"{where}: missing [[surfaces]] (at least one lifting surface)")
    for k, s in enumerate(raw_surfaces):
        ws = f"{where}: surfaces[{k}]"
        if not isinstance(s, dict):
            raise GeometryError(f"{ws}: must be a table ([[surfaces]]), got {s!r}")
        check_keys(s, SURFACE_FIELDS, ws, GeometryError)
        raw_sections = _get(s, "sections", ws)
        if not isinstance(raw_sections, list):
            raise GeometryError(f"{ws}: field 'sections' must be a list of sections")
        for j, sec in enumerate(raw_sections):
            if not isinstance(sec, dict):
                raise GeometryError(f"{ws}.sections[{j}]: must be a table {{le_m = ..., chord_m = ...}}, got {sec!r}")
            check_keys(sec, SECTION_FIELDS, f"{ws}.sections[{j}]", GeometryError)
        sections = tuple(
            Section(
                _get(sec, "le_m", f"{ws}.sections[{j}]", "vec3"),
                _get(sec, "chord_m", f"{ws}.sections[{j}]", float),
                _get(sec, "incidence_deg", f"{ws}.sections[{j}]", float, 0.0),
            )
            for j, sec in enumerate(raw_sections)
        )
        surfaces.append(
            Surface(
                name=_get(s, "name", ws, str),
                kind=_get(s, "kind", ws, str),
                sections=sections,
                n_span=_get(s, "n_span", ws, int),
                n_chord=_get(s, "n_chord", ws, int),
                mirror=_get(s, "mirror", ws, bool, True),
            )
        )
    extra = {k: v for k, v in doc.items() if k not in ("aircraft", "surfaces")}
    mass = _get(a, "mass_kg", wa, float, None)
    cg = _get(a, "cg_m", wa, "vec3", None)
    return Aircraft(
        name=_get(a, "name", wa, str),
        surfaces=tuple(surfaces),
        S_ref_m2=_get(a, "S_ref_m2", wa, float),
        c_ref_m=_get(a, "c_ref_m", wa, float),
        b_ref_m=_get(a, "b_ref_m", wa, float),
        ref_point_m=_get(a, "ref_point_m", wa, "vec3", (0.0, 0.0, 0.0)),
        mass_kg=mass,
        cg_m=cg,
        extra=extra,
        source=str(source),
    ).validate()


def read_toml(
    path, what="aircraft file", hint="copy one of aarwake/aircraft/*.toml and edit it", error=GeometryError
) -> dict:
    """The parsed TOML document at ``path``; ``error`` names the file (as ``what``) if it is absent or not TOML.

    The one reader of the project's geometry files: aircraft files here, tanker files in
    :func:`aarwake.tanker.model.read_toml_document` (with ``TankerError``). ``hint`` says how to get a
    file when there is none.
    """
    path = Path(path)
    if not path.is_file():
        raise error(f"{what} {path}: no such file ({hint})")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise error(f"{what} {path}: not valid TOML ({exc}); fix the line it names") from None


def load_aircraft(path) -> Aircraft:
    """Read an aircraft TOML file; :class:`GeometryError` names the file and the field."""
    return aircraft_from_dict(read_toml(path), source=Path(path))
