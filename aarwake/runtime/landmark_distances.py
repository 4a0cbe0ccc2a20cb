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
    "polyline_distance",
    "sheet_height",
    "sheet_distance",
    "distances_point",
    "PointDistances",
    "distances",
]

#: distance_kink_m of a table whose trailing edge has no kink (outputs stay finite)
NO_KINK_DISTANCE_M = 1.0e9
#: the keys of :func:`distances`, in the order of :func:`distances_point`'s tuple
DISTANCE_NAMES = ("tip", "kink", "sheet", "height")


def segment_distances(points, line):
    """Distances (..., m - 1) of the complex ``points`` (..., y + i z) to each segment of the polyline
    through the complex array ``line`` (m,), the projection parameter clamped to [0, 1]."""
    a = line[:-1]
    ab = line[1:] - a
    ap = (np.asarray(points)[..., None] if np.ndim(points) else points) - a
    ab_conj = ab.conjugate()
    t = (ap * ab_conj).real / np.maximum((ab * ab_conj).real, 1e-300)
    np.minimum(np.maximum(t, 0.0, out=t), 1.0, out=t)  # (np.clip costs twice as much on 60 numbers)
    return np.abs(ap - t * ab)


def polyline_distance(points, line, skip=-1):
    """Distance (...) of the complex ``points`` (...) to the polyline through the complex array ``line``,
    leaving out segment ``skip`` (none if negative): :func:`segment_distances`' least."""
    d = segment_distances(points, line)
    if skip >= 0:
        d[..., skip] = np.inf
    return d.min(axis=-1)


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


def sheet_distance(row, q):
    """distance_sheet_m of the complex CG ``q`` (y + i z) to the sheet of a station row (:meth:`Landmarks.packed_at`)."""
    sheet = row[4:]
    # the two halves, each from the centre outward, are the whole polyline in order (port tip to
    # starboard tip)
    return float(polyline_distance(q, sheet, _centre_skip(sheet.shape[0])))


def distances_point(lm: Landmarks, x_m, y_m, z_m):
    """(distance_tip_m, distance_kink_m, distance_sheet_m, height_above_sheet_m) of one CG position, m.

    distance_tip_m: to the nearer tip-vortex centre; distance_kink_m: to the nearer of the two
    kink line vortices (:data:`NO_KINK_DISTANCE_M` without a kink); distance_sheet_m: to the
    nearer half of the sheet, the polyline of the crossings from the centre line vortex outward
    (the study's rule); height_above_sheet_m: z_sheet(y) - z, positive above the sheet (z down),
    on the CG's side. All in the plane x = x_m, the landmarks interpolated there.
    """
    row = lm.packed_at(x_m)
    q = complex(y_m, z_m)
    t0, t1, k0, k1 = row[:4].tolist()
    d_tip = min(abs(q - t0), abs(q - t1))
    d_kink = min(abs(q - k0), abs(q - k1)) if lm.has_kink else NO_KINK_DISTANCE_M
    return d_tip, d_kink, sheet_distance(row, q), _height(row, y_m, z_m)


class PointDistances:
    """:func:`distances_point` of one CG, each distance computed when first read (``d[j]``, j in 0 to 3, or
    :meth:`values`): a step that needs only whether the region rule trusts the point
    (:func:`.trust_rule.untrusted_cause` reads them in order, up to the first region it is in) skips the
    sheet's polyline where the CG is near a tip or the kink, and the height until an output is read."""

    __slots__ = ("_row", "_q", "_y", "_z", "_d")

    def __init__(self, lm: Landmarks, x_m, y_m, z_m):
        self._row = row = lm.packed_at(x_m)
        self._q = q = complex(y_m, z_m)
        self._y, self._z = y_m, z_m
        t0, t1, k0, k1 = row[:4].tolist()
        self._d = [
            min(abs(q - t0), abs(q - t1)),
            min(abs(q - k0), abs(q - k1)) if lm.has_kink else NO_KINK_DISTANCE_M,
            None,
            None,
        ]

    def __getitem__(self, j):
        d = self._d[j]
        if d is None:
            d = self._d[j] = sheet_distance(self._row, self._q) if j == 2 else _height(self._row, self._y, self._z)
        return d

    def values(self):
        """The four distances (:func:`distances_point`'s tuple)."""
        return tuple(self[j] for j in range(4))


def _height(row, y_m, z_m):
    sheet = row[4:]
    n = sheet.shape[0]
    half = sheet[n // 2 :] if y_m >= 0.0 else sheet[n - n // 2 - 1 :: -1]
    return sheet_height(abs(y_m), z_m, half.tolist())


def distances(lm: Landmarks, positions_T_m):
    """:func:`distances_point` over positions (..., 3): a dict of arrays :data:`DISTANCE_NAMES`."""
    p = np.asarray(positions_T_m, float).reshape(-1, 3)
    out = np.array([distances_point(lm, *q) for q in p.tolist()]).reshape(-1, 4)
    lead = np.shape(positions_T_m)[:-1]
    return {k: out[:, i].reshape(lead) for i, k in enumerate(DISTANCE_NAMES)}
