"""The CG's distances to the wake's landmarks (:mod:`.landmark_record`), in the plane of its station. numpy only.

:func:`distances_point` is the distance rule (docs/table_format.md, "Landmarks", states it for the
native FMU, the one deliberate second implementation); :func:`polyline_distance` is the one
point-to-polyline distance, which the study's regions use too.
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right

import numpy as np

from .landmark_record import Landmarks
from .table import _cell

__all__ = [
    "NO_KINK_DISTANCE_M",
    "DISTANCE_NAMES",
    "segment_distances",
    "Polyline",
    "polyline_distance",
    "sheet_height",
    "SheetHalf",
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
    |y| keeps increasing, held constant beyond its ends: :class:`SheetHalf`'s rule, the half prepared for
    this one call."""
    return SheetHalf(half).height(py, pz)


class SheetHalf:
    """One half of a plane's sheet as :func:`sheet_height` reads it: the |y| and z of its points from the centre
    outward, as far as |y| keeps increasing (beyond, the sheet turns inward: it rolls into the tip), as lists,
    so that every height in the plane finds its segment by bisection."""

    __slots__ = ("ys", "zs")

    def __init__(self, half):
        half = iter(half)
        v = next(half)
        self.ys, self.zs = ys, zs = [abs(v.real)], [v.imag]
        for v in half:
            by = abs(v.real)
            if by <= ys[-1]:
                break
            ys.append(by)
            zs.append(v.imag)

    def height(self, py, pz):
        """z_sheet(py) - pz, py >= 0: linear between the two points around py, the end's z beyond the ends."""
        ys, zs = self.ys, self.zs
        i = bisect_left(ys, py)
        if i == 0:
            return zs[0] - pz
        if i == len(ys):
            return zs[-1] - pz
        ay, az = ys[i - 1], zs[i - 1]
        return az + (zs[i] - az) * (py - ay) / (ys[i] - ay) - pz


def _centre_skip(n):
    """The sheet segment between the two centre line vortices of an even n_f (it belongs to neither half)."""
    return n // 2 - 1 if n % 2 == 0 else -1


class _SheetPair:
    """Two neighbouring stations of a landmark record, as every CG between their planes needs them: their rows
    (:meth:`Landmarks.packed_at`'s layout) as Python lists, the sheet points' y and z as floats, and a box
    around each sheet segment that holds it in every plane between them (its ends' y and z at both
    stations), the segments sorted by the boxes' least y.

    A distance to the sheet then measures only the segments whose box is nearer than the nearest segment
    found so far: the segments of a plane are interpolated between the two rows as
    :meth:`Landmarks.packed_at` does, and each is measured by :meth:`Polyline.segment_distances`' rule,
    written out on floats (the same operations, so the same numbers to round-off: a few segments instead
    of sixty numpy element-wise passes).
    """

    __slots__ = (
        "row0",
        "row1",
        "y0",
        "z0",
        "y1",
        "z1",
        "order",
        "order_ylo",
        "boxes",
        "valid",
        "reach",
        "speed",
    )

    def __init__(self, row0, row1, dx_m):
        self.row0, self.row1 = row0.tolist(), row1.tolist()
        # how far (m) a landmark point moves in its plane per metre of x between the two stations, at most
        # (the points move linearly in x between them): bounds how a distance changes with x (.trust_rule)
        self.speed = float(np.nanmax(np.abs(row1 - row0))) / dx_m
        s0, s1 = row0[4:], row1[4:]
        self.y0, self.z0, self.y1, self.z1 = s0.real.tolist(), s0.imag.tolist(), s1.real.tolist(), s1.imag.tolist()
        n = s0.shape[0]
        ends = np.stack((s0[:-1], s0[1:], s1[:-1], s1[1:]))
        ylo, yhi = ends.real.min(axis=0).tolist(), ends.real.max(axis=0).tolist()
        zlo, zhi = ends.imag.min(axis=0).tolist(), ends.imag.max(axis=0).tolist()
        skip = _centre_skip(n)
        self.order = sorted((i for i in range(n - 1) if i != skip), key=ylo.__getitem__)
        self.order_ylo = [ylo[i] for i in self.order]
        # (the boxes in that order, each with its segment, one tuple a segment: the search's loop unpacks them)
        self.boxes = [(ylo[i], yhi[i], zlo[i], zhi[i], i) for i in self.order]
        self.valid = frozenset(self.order)
        self.reach = max((yhi[i] - ylo[i] for i in self.order), default=0.0)

    def point(self, j, u, w):
        """Row entry ``j`` in the plane at weights u = 1 - w, w (:meth:`Landmarks.packed_at`'s arithmetic)."""
        return u * self.row0[j] + w * self.row1[j]

    def segment(self, i, u, w):
        """Sheet segment ``i`` in the plane u, w: (ay, az, aby, abz, |ab|^2 held above 1e-300), its start and
        its vector (:meth:`Landmarks.packed_at`'s interpolation, :class:`Polyline`'s quantities)."""
        y0, z0, y1, z1 = self.y0, self.z0, self.y1, self.z1
        ay = u * y0[i] + w * y1[i]
        az = u * z0[i] + w * z1[i]
        aby = (u * y0[i + 1] + w * y1[i + 1]) - ay
        abz = (u * z0[i + 1] + w * z1[i + 1]) - az
        n2 = aby * aby + abz * abz
        return ay, az, aby, abz, n2 if n2 > 1e-300 else 1e-300

    @staticmethod
    def segment_distance(segment, qy, qz):
        """Distance of the CG (qy, qz) to a :meth:`segment`: :meth:`Polyline.segment_distances`' complex arithmetic
        on the components (the real part of ap conj(ab) is apy aby + apz abz; abs is hypot)."""
        ay, az, aby, abz, n2 = segment
        apy, apz = qy - ay, qz - az
        t = (apy * aby + apz * abz) / n2
        if t < 0.0:
            t = 0.0
        elif t > 1.0:
            t = 1.0
        return abs(complex(apy - t * aby, apz - t * abz))

    def sheet_search(self, qy, qz, segments, hint=-1):
        """(distance_sheet_m, the nearest segment, the least distance of the others) of the CG (qy, qz) in a
        plane whose :meth:`segment` i is ``segments[i]`` (a mapping that makes them when first asked): the least
        segment distance, the centre segment of an even n_f left out (as :func:`polyline_distance` with
        ``skip``). ``hint``: a segment likely nearest (the last CG's; -1 for none), measured first with its
        neighbours so that the boxes rule out more: the least is the same whichever segments are measured first.
        """
        order, order_ylo, distance = self.order, self.order_ylo, self.segment_distance
        if hint >= 0:
            first = [i for i in (hint, hint - 1, hint + 1) if i in self.valid]
        else:  # the segments whose boxes start either side of the CG's y
            start = bisect_right(order_ylo, qy)
            first = [order[j] for j in (start - 1, start) if 0 <= j < len(order)]
        best = second = math.inf
        best_i = -1
        for i in first:
            d = distance(segments[i], qy, qz)
            if d < best:
                best, second, best_i = d, best, i
            elif d < second:
                second = d
        # every segment that could be nearer than the second found so far
        second2 = second * second
        boxes = self.boxes[bisect_left(order_ylo, qy - second - self.reach) : bisect_right(order_ylo, qy + second)]
        for ylo, yhi, zlo, zhi, i in boxes:
            # the box's distance bounds the segment's from below in every plane between the stations
            dy = ylo - qy
            if dy < 0.0:
                dy = qy - yhi
                if dy < 0.0:
                    dy = 0.0
            dz = zlo - qz
            if dz < 0.0:
                dz = qz - zhi
                if dz < 0.0:
                    dz = 0.0
            if dy * dy + dz * dz < second2 and i not in first:
                d = distance(segments[i], qy, qz)
                if d < best:
                    best, second, best_i = d, best, i
                    second2 = second * second
                elif d < second:
                    second, second2 = d, d * d
        return best, best_i, second


class _PlaneSegments(dict):
    """The sheet segments of one plane (:meth:`_SheetPair.segment`), each made when first asked and kept."""

    __slots__ = ("_pair", "_u", "_w")

    def __init__(self, pair, u, w):
        super().__init__()
        self._pair, self._u, self._w = pair, u, w

    def __missing__(self, i):
        segment = self[i] = self._pair.segment(i, self._u, self._w)
        return segment


def _sheet_pair(lm: Landmarks, k):
    """The :class:`_SheetPair` of stations k, k + 1 of ``lm``, made at its first use and kept with the record."""
    pairs = lm.__dict__.get("_sheet_pairs")
    if pairs is None:
        pairs = {}
        object.__setattr__(lm, "_sheet_pairs", pairs)  # (the record is a frozen dataclass)
    pair = pairs.get(k)
    if pair is None:
        pair = pairs[k] = _SheetPair(lm._packed[k], lm._packed[k + 1], lm._x_list[k + 1] - lm._x_list[k])
    return pair


class Station:
    """The landmarks in the plane x = ``x_m``, interpolated between the record's two neighbouring stations by
    :meth:`Landmarks.packed_at`'s rule, with what every distance from a CG in that plane needs.

    ``pair`` is the two stations' :class:`_SheetPair` (the same object for every plane between them);
    ``pair.speed`` bounds how fast (m per m of x) any landmark, so any distance to them, moves with x there."""

    __slots__ = ("lm", "x_m", "tips", "kinks", "pair", "_pair", "_u", "_w", "_halves", "_segments", "_near")

    def __init__(self, lm: Landmarks, x_m):
        self.lm, self.x_m = lm, x_m
        k, w = _cell(lm._x_list, float(x_m))
        self.pair = self._pair = pair = _sheet_pair(lm, k)
        self._u, self._w = u, w = 1.0 - w, w
        self.tips = (pair.point(0, u, w), pair.point(1, u, w))
        self.kinks = (pair.point(2, u, w), pair.point(3, u, w)) if lm.has_kink else None
        self._halves = self._segments = None
        # the last full sheet search in this pair of stations: (y, z, x of the CG, its nearest segment, the
        # least distance of the others), handed on by station_at
        self._near = None

    def tip_distance(self, q):
        """distance_tip_m of the complex CG ``q`` (y + i z): to the nearer tip-vortex centre."""
        t0, t1 = self.tips
        return min(abs(q - t0), abs(q - t1))

    def kink_distance(self, q):
        """distance_kink_m of the complex CG ``q``: to the nearer kink vortex (:data:`NO_KINK_DISTANCE_M` without)."""
        kinks = self.kinks
        return NO_KINK_DISTANCE_M if kinks is None else min(abs(q - kinks[0]), abs(q - kinks[1]))

    def distances(self, y_m, z_m):
        """:func:`distances_point`'s tuple of a CG at y_m, z_m in this plane, all four at once."""
        q = complex(y_m, z_m)
        return self.tip_distance(q), self.kink_distance(q), self.sheet_distance(q), self.height(y_m, z_m)

    def sheet_distance(self, q):
        """distance_sheet_m of the complex CG ``q`` (y + i z)."""
        if self._segments is None:
            self._segments = _PlaneSegments(self._pair, self._u, self._w)
        qy, qz, pair, near = q.real, q.imag, self._pair, self._near
        if near is not None:
            # a receiver moves little between steps: while the last search's nearest segment stays nearer than
            # every other could have come (each distance changes by at most the CG's move relative to the
            # landmarks, pair.speed per m of x), it is the nearest, and its distance the sheet's
            y0, z0, x0, i, second = near
            d = pair.segment_distance(self._segments[i], qy, qz)
            move = abs(complex(qy - y0, qz - z0)) + pair.speed * abs(self.x_m - x0)
            if d + move < second - 1e-9 * (second + move):
                return d
        d, i, second = pair.sheet_search(qy, qz, self._segments, -1 if near is None else near[3])
        self._near = (qy, qz, self.x_m, i, second)
        return d

    def height(self, y_m, z_m):
        """height_above_sheet_m of a CG at y_m, z_m: :func:`sheet_height` on the half of its side (the plane's
        row, :meth:`Landmarks.packed_at`, made at the first height asked in this plane)."""
        if self._halves is None:
            sheet = self.lm.packed_at(self.x_m)[4:]
            n = sheet.shape[0]
            self._halves = (SheetHalf(sheet[n // 2 :].tolist()), SheetHalf(sheet[n - n // 2 - 1 :: -1].tolist()))
        return self._halves[0 if y_m >= 0.0 else 1].height(abs(y_m), z_m)


def station_at(lm: Landmarks, x_m, last=None):
    """The :class:`Station` of ``lm`` at ``x_m``: ``last`` if it is that one (a receiver often keeps its
    station), else a new one."""
    if last is not None and last.lm is lm:
        if last.x_m == x_m:
            return last
        station = Station(lm, x_m)
        if station._pair is last._pair:
            station._near = last._near
        return station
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
    sheet's polyline where the CG is near a tip or the kink, and the height until an output is read (a step
    whose answer :class:`.trust_rule.KeptCause` keeps reads none). ``station``: the :class:`Station` at x_m if the caller has it (:func:`station_at`)."""

    __slots__ = ("station", "_q", "_y", "_z", "_d")

    def __init__(self, lm: Landmarks, x_m, y_m, z_m, station=None):
        self.station = Station(lm, x_m) if station is None else station
        self._q = complex(y_m, z_m)
        self._y, self._z = y_m, z_m
        self._d = [None, None, None, None]

    def __getitem__(self, j):
        d = self._d[j]
        if d is None:
            st = self.station
            if j == 0:
                d = st.tip_distance(self._q)
            elif j == 1:
                d = st.kink_distance(self._q)
            elif j == 2:
                d = st.sheet_distance(self._q)
            else:
                d = st.height(self._y, self._z)
            self._d[j] = d
        return d

    def values(self):
        """The four distances (:func:`distances_point`'s tuple)."""
        return self[0], self[1], self[2], self[3]


def distances(lm: Landmarks, positions_T_m):
    """:func:`distances_point` over positions (..., 3): a dict of arrays :data:`DISTANCE_NAMES`."""
    p = np.asarray(positions_T_m, float).reshape(-1, 3)
    out = np.array([distances_point(lm, *q) for q in p.tolist()]).reshape(-1, 4)
    lead = np.shape(positions_T_m)[:-1]
    return {k: out[:, i].reshape(lead) for i, k in enumerate(DISTANCE_NAMES)}
