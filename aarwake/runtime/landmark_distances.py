"""The CG's distances to the wake's landmarks (:mod:`.landmark_record`), in the plane of its station. numpy only.

:func:`distances_point` is the distance rule (docs/table_format.md, "Landmarks", states it for the
native FMU, the one deliberate second implementation); :func:`polyline_distance` is the one
point-to-polyline distance, which the study's regions use too.
"""

from __future__ import annotations

import numpy as np

from .landmark_record import Landmarks

__all__ = [
    "NO_KINK_DISTANCE_M",
    "DISTANCE_NAMES",
    "segment_distances",
    "Polyline",
    "polyline_distance",
    "sheet_height",
    "Station",
    "station_at",
    "sheet_distance",
    "distances_point",
    "PointDistances",
    "distances",
]

#: distance_kink_m of a table whose trailing edge has no kink (outputs stay finite)
NO_KINK_DISTANCE_M = 1.0e9
#: the keys of :func:`distances`, in the order of :func:`distances_point`'s tuple
DISTANCE_NAMES = ("tip", "kink", "sheet", "height")


class Polyline:
    """The segments of a polyline through the complex array ``line`` (m,) (y + i z), with what every distance
    to them needs made once: the one point-to-segment rule (:meth:`segment_distances`) for a point or an
    array of points."""

    __slots__ = ("a", "ab", "ab_conj", "ab_norm2")

    def __init__(self, line):
        line = np.asarray(line)
        self.a = a = line[:-1]
        self.ab = ab = line[1:] - a
        self.ab_conj = ab_conj = ab.conjugate()
        self.ab_norm2 = np.maximum((ab * ab_conj).real, 1e-300)

    def segment_distances(self, points):
        """Distances (..., m - 1) of the complex ``points`` (...) to each segment, the projection parameter
        clamped to [0, 1]."""
        ap = (points if isinstance(points, complex) else np.asarray(points)[..., None]) - self.a
        t = (ap * self.ab_conj).real / self.ab_norm2
        np.minimum(np.maximum(t, 0.0, out=t), 1.0, out=t)  # (np.clip costs twice as much on 60 numbers)
        return np.abs(ap - t * self.ab)

    def distance(self, points, skip=-1):
        """Distance (...) of the complex ``points`` (...) to the polyline, leaving out segment ``skip`` (none if
        negative): :meth:`segment_distances`' least."""
        d = self.segment_distances(points)
        if skip >= 0:
            d[..., skip] = np.inf
        return d.min(axis=-1)


def segment_distances(points, line):
    """Distances (..., m - 1) of the complex ``points`` (..., y + i z) to each segment of the polyline
    through the complex array ``line`` (m,), the projection parameter clamped to [0, 1]."""
    return Polyline(line).segment_distances(points)


def polyline_distance(points, line, skip=-1):
    """Distance (...) of the complex ``points`` (...) to the polyline through the complex array ``line``,
    leaving out segment ``skip`` (none if negative): :func:`segment_distances`' least."""
    return Polyline(line).distance(points, skip)


def sheet_height(py, pz, half):
    """z_sheet(|y|) - z on ``half`` (an iterable of complex y + i z, centre outward), over its part where
    |y| keeps increasing, held constant beyond its ends."""
    half = iter(half)
    v = next(half)
    ay, az = abs(v.real), v.imag
    if py <= ay:
        return az - pz
    for v in half:
        by, bz = abs(v.real), v.imag
        if by <= ay:  # the sheet turns inward: it rolls into the tip; the height stops here
            break
        if py <= by:
            return az + (bz - az) * (py - ay) / (by - ay) - pz
        ay, az = by, bz
    return az - pz


def _centre_skip(n):
    """The sheet segment between the two centre line vortices of an even n_f (it belongs to neither half)."""
    return n // 2 - 1 if n % 2 == 0 else -1


class Station:
    """The landmarks in the plane x = ``x_m`` (:meth:`Landmarks.packed_at`'s row), with what every distance
    from a CG in that plane needs, made once: a step and the reads after it share one (:func:`station_at`)."""

    __slots__ = ("lm", "x_m", "row", "tips", "kinks", "_sheet", "_halves")

    def __init__(self, lm: Landmarks, x_m):
        self.lm, self.x_m = lm, x_m
        self.row = row = lm.packed_at(x_m)
        t0, t1, k0, k1 = row[:4].tolist()
        self.tips = (t0, t1)
        self.kinks = (k0, k1) if lm.has_kink else None
        self._sheet = self._halves = None

    def sheet_distance(self, q):
        """distance_sheet_m of the complex CG ``q`` (y + i z)."""
        if self._sheet is None:
            sheet = self.row[4:]
            # the two halves, each from the centre outward, are the whole polyline in order (port tip to
            # starboard tip)
            self._sheet = (Polyline(sheet), _centre_skip(sheet.shape[0]))
        polyline, skip = self._sheet
        return float(polyline.distance(q, skip))

    def height(self, y_m, z_m):
        """height_above_sheet_m of a CG at y_m, z_m: :func:`sheet_height` on the half of its side."""
        if self._halves is None:
            sheet = self.row[4:]
            n = sheet.shape[0]
            self._halves = (sheet[n // 2 :].tolist(), sheet[n - n // 2 - 1 :: -1].tolist())
        return sheet_height(abs(y_m), z_m, self._halves[0 if y_m >= 0.0 else 1])


def station_at(lm: Landmarks, x_m, last=None):
    """The :class:`Station` of ``lm`` at ``x_m``: ``last`` if it is that one (a receiver often keeps its
    station: the row and its segments are not made again), else a new one."""
    if last is not None and last.x_m == x_m and last.lm is lm:
        return last
    return Station(lm, x_m)


def sheet_distance(row, q):
    """distance_sheet_m of the complex CG ``q`` (y + i z) to the sheet of a station row (:meth:`Landmarks.packed_at`)."""
    sheet = row[4:]
    return float(polyline_distance(q, sheet, _centre_skip(sheet.shape[0])))


def distances_point(lm: Landmarks, x_m, y_m, z_m, station=None):
    """(distance_tip_m, distance_kink_m, distance_sheet_m, height_above_sheet_m) of one CG position, m.

    distance_tip_m: to the nearer tip-vortex centre; distance_kink_m: to the nearer of the two
    kink line vortices (:data:`NO_KINK_DISTANCE_M` without a kink); distance_sheet_m: to the
    nearer half of the sheet, the polyline of the crossings from the centre line vortex outward
    (the study's rule); height_above_sheet_m: z_sheet(y) - z, positive above the sheet (z down),
    on the CG's side. All in the plane x = x_m, the landmarks interpolated there (``station``: its
    :class:`Station`, if the caller has it).
    """
    return PointDistances(lm, x_m, y_m, z_m, station).values()


class PointDistances:
    """:func:`distances_point` of one CG, each distance computed when first read (``d[j]``, j in 0 to 3, or
    :meth:`values`): a step that needs only whether the region rule trusts the point
    (:func:`.trust_rule.untrusted_cause` reads them in order, up to the first region it is in) skips the
    sheet's polyline where the CG is near a tip or the kink, and the height until an output is read.
    ``station``: the :class:`Station` at x_m if the caller has it (:func:`station_at`)."""

    __slots__ = ("station", "_q", "_y", "_z", "_d")

    def __init__(self, lm: Landmarks, x_m, y_m, z_m, station=None):
        self.station = st = Station(lm, x_m) if station is None else station
        self._q = q = complex(y_m, z_m)
        self._y, self._z = y_m, z_m
        t0, t1 = st.tips
        kinks = st.kinks
        self._d = [
            min(abs(q - t0), abs(q - t1)),
            NO_KINK_DISTANCE_M if kinks is None else min(abs(q - kinks[0]), abs(q - kinks[1])),
            None,
            None,
        ]

    def __getitem__(self, j):
        d = self._d[j]
        if d is None:
            st = self.station
            d = self._d[j] = st.sheet_distance(self._q) if j == 2 else st.height(self._y, self._z)
        return d

    def values(self):
        """The four distances (:func:`distances_point`'s tuple)."""
        d = self._d
        if d[2] is None:
            self[2]
        if d[3] is None:
            self[3]
        return tuple(d)


def distances(lm: Landmarks, positions_T_m):
    """:func:`distances_point` over positions (..., 3): a dict of arrays :data:`DISTANCE_NAMES`."""
    p = np.asarray(positions_T_m, float).reshape(-1, 3)
    out = np.array([distances_point(lm, *q) for q in p.tolist()]).reshape(-1, 4)
    lead = np.shape(positions_T_m)[:-1]
    return {k: out[:, i].reshape(lead) for i, k in enumerate(DISTANCE_NAMES)}
