"""The lattice: horseshoe vortices on the panels of the surfaces, in body axes.

Body axes: x forward, y starboard, z down, metres, origin at the geometry origin (the wing
apex); a file point (x, y, z) in AVL's axes becomes (-x, y, -z), a proper rotation, so cross
products and circulation signs carry over unchanged.

Each panel carries one horseshoe (Tornado's and VortexLattice.jl's layout):

    far_a -> te_a -> a -> b -> te_b -> far_b

with the bound leg a -> b on the panel's quarter-chord line, trailing legs along the panel's
side edges to the trailing edge (te_a, te_b) and from there straight aft (-x body) to far
points. Bound legs run port to starboard on a wing (and root to tip on a fin), so a positive
circulation lifts along the panel normal. The control point is at the panel's three-quarter
chord, mid-span. The on-surface legs (te_a -> a, a -> b, b -> te_b) carry the loads.

As in AVL, a section's incidence tilts the panels' normals (the boundary condition) and
leaves the geometry in the plane of the leading edges and the x axis: chords and trailing
legs run parallel to x. This keeps the lattice planar where the surface is, and makes the
wake legs of a wing pass a tailplane where AVL's do. The normal is AVL's: square to the bound
leg and to the chord line turned nose up by the incidence. On a swept panel with incidence it
therefore has a small spanwise component, through which sideslip changes the circulation.
Without that component the simple wing's Clb was 4.6 % below AVL's; with it, it agrees to
0.01 % (docs/lattice.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import GeometryError

__all__ = ["Lattice", "build_lattice", "FILE_TO_BODY"]

#: geometry-file (AVL) axes -> body axes
FILE_TO_BODY = np.diag([-1.0, 1.0, -1.0])


#: the x axis of the geometry files (AVL axes: aft), along which every chord line lies
_X_AFT = np.array([1.0, 0.0, 0.0])


@dataclass(frozen=True)
class Lattice:
    """Horseshoe-vortex lattice in body axes (m). Arrays are over the n panels."""

    bound_a_m: np.ndarray  # (n, 3) start of the bound leg
    bound_b_m: np.ndarray  # (n, 3) end of the bound leg
    te_a_m: np.ndarray  # (n, 3) trailing-edge point of the a-side edge
    te_b_m: np.ndarray  # (n, 3) trailing-edge point of the b-side edge
    control_m: np.ndarray  # (n, 3) control point
    normal: np.ndarray  # (n, 3) unit normal (lift direction for positive circulation)
    area_m2: np.ndarray  # (n,) panel area
    surface_index: np.ndarray  # (n,) index into ``surface_names``
    strip_index: np.ndarray  # (n,) spanwise strip, numbered per lattice (port to starboard per surface)
    chord_index: np.ndarray  # (n,) chordwise position, 0 at the leading edge
    surface_names: tuple
    surface_kinds: tuple
    strip_chord_m: np.ndarray  # (n_strips,) local chord of each strip (mean of its edges)
    strip_centre_m: np.ndarray  # (n_strips, 3) quarter-chord mid-point of each strip
    strip_width_m: np.ndarray  # (n_strips,) span-wise width of each strip (y-z plane)

    @property
    def n(self) -> int:
        return self.control_m.shape[0]

    @property
    def n_strips(self) -> int:
        return self.strip_chord_m.shape[0]

    def surface_segments(self):
        """On-surface legs (n, 3, 2, 3): te_a -> a, a -> b, b -> te_b of every horseshoe."""
        return np.stack(
            (
                np.stack((self.te_a_m, self.bound_a_m), axis=1),
                np.stack((self.bound_a_m, self.bound_b_m), axis=1),
                np.stack((self.bound_b_m, self.te_b_m), axis=1),
            ),
            axis=1,
        )

    def horseshoe_segments(self, far_m):
        """All five legs (n, 5, 2, 3), the free legs running ``far_m`` aft (-x) of the trailing edge."""
        aft = np.array([-float(far_m), 0.0, 0.0])
        far_a = self.te_a_m + aft
        far_b = self.te_b_m + aft
        on = self.surface_segments()
        return np.concatenate(
            (
                np.stack((far_a, self.te_a_m), axis=1)[:, None],
                on,
                np.stack((self.te_b_m, far_b), axis=1)[:, None],
            ),
            axis=1,
        )

    @property
    def force_points_m(self):
        """Mid-points (n, 3, 3) of the on-surface legs, where the loads act."""
        return self.surface_segments().mean(axis=2)

    def strip_sum(self, per_panel):
        """Sum a per-panel quantity (n, ...) over the chordwise panels of each strip."""
        out = np.zeros((self.n_strips,) + np.shape(per_panel)[1:])
        np.add.at(out, self.strip_index, per_panel)
        return out

    def mask(self, kinds):
        """Boolean (n,) selecting the panels on surfaces of the given kinds."""
        kinds = (kinds,) if isinstance(kinds, str) else tuple(kinds)
        wanted = [i for i, k in enumerate(self.surface_kinds) if k in kinds]
        return np.isin(self.surface_index, wanted)


def _stations(surface):
    """Leading edges (m+1, 3), chord vectors (m+1, 3) and (chord sin(incidence), chord cos(incidence))
    (m+1, 2) at the strip edges, each interpolated linearly along the span between sections.

    The incidence goes in as its chord-weighted sine and cosine, as AVL interpolates it, so that
    on a tapered, twisted surface a strip's incidence is AVL's (atan2 of the two at its centre).
    """
    le = np.array([s.le_m for s in surface.sections], float)
    chord = np.array([s.chord_m for s in surface.sections], float)
    inc = np.radians([s.incidence_deg for s in surface.sections])
    arc = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(le[:, 1]), np.diff(le[:, 2])))))
    s_edge = np.linspace(0.0, arc[-1], surface.n_span + 1)
    le_e = np.stack([np.interp(s_edge, arc, le[:, k]) for k in range(3)], axis=1)
    chord_vec = np.interp(s_edge, arc, chord)[:, None] * np.array([1.0, 0.0, 0.0])
    chord_sin_cos = np.stack(
        (np.interp(s_edge, arc, chord * np.sin(inc)), np.interp(s_edge, arc, chord * np.cos(inc))), axis=1
    )
    return le_e, chord_vec, chord_sin_cos


def build_lattice(surfaces) -> Lattice:
    """Panel the surfaces (objects of :class:`~aarwake.lattice.geometry.Surface`) into a lattice."""
    cols = {k: [] for k in ("a", "b", "ta", "tb", "cp", "nrm", "area", "surf", "strip", "chord")}
    strip_chord, strip_centre, strip_width = [], [], []
    names, kinds = [], []
    n_strip = 0
    for isurf, surface in enumerate(surfaces):
        surface.validate(f"surfaces[{isurf}] ({surface.name})")
        names.append(surface.name)
        kinds.append(surface.kind)
        le, cv, inc = _stations(surface)
        halves = [(le, cv, inc)]
        if surface.mirror:
            flip = np.array([1.0, -1.0, 1.0])
            # reversed so that the port half's strips also run port -> starboard
            halves.insert(0, (le[::-1] * flip, cv[::-1] * flip, inc[::-1]))
        nc = surface.n_chord
        for le_h, cv_h, inc_h in halves:
            for j in range(le_h.shape[0] - 1):
                if np.allclose(le_h[j], le_h[j + 1]):
                    raise GeometryError(
                        f"surface {surface.name}: zero-width strip at its root; "
                        "a mirrored surface must not start on the plane of symmetry twice"
                    )
                for k in range(nc):
                    f0, f1 = k / nc, (k + 1) / nc
                    fq, f3 = (k + 0.25) / nc, (k + 0.75) / nc
                    a = le_h[j] + fq * cv_h[j]
                    b = le_h[j + 1] + fq * cv_h[j + 1]
                    cp = 0.5 * (le_h[j] + f3 * cv_h[j] + le_h[j + 1] + f3 * cv_h[j + 1])
                    p00, p01 = le_h[j] + f0 * cv_h[j], le_h[j] + f1 * cv_h[j]
                    p10, p11 = le_h[j + 1] + f0 * cv_h[j + 1], le_h[j + 1] + f1 * cv_h[j + 1]
                    # the panel's plane: chordwise x spanwise (diagonals), AVL axes: up on a wing
                    up = np.cross(p11 - p00, p10 - p01)
                    area = 0.5 * np.linalg.norm(up)
                    up = up / (2.0 * area)
                    # incidence tilts the normal only (AVL's way): the normal is square to the bound
                    # leg and to the chord line turned nose up by the incidence (AVL's ENC = EC x EB),
                    # so on a swept leg it leans sideways too; nose up turns it aft
                    cs, cc = 0.5 * (inc_h[j] + inc_h[j + 1])
                    i_cp = np.arctan2(cs, cc)
                    chord_line = np.cos(i_cp) * _X_AFT - np.sin(i_cp) * up
                    nrm = np.cross(chord_line, b - a)
                    nrm = nrm * (np.sign(nrm @ up) / np.linalg.norm(nrm))
                    cols["a"].append(a)
                    cols["b"].append(b)
                    cols["ta"].append(le_h[j] + cv_h[j])
                    cols["tb"].append(le_h[j + 1] + cv_h[j + 1])
                    cols["cp"].append(cp)
                    cols["nrm"].append(nrm)
                    cols["area"].append(area)
                    cols["surf"].append(isurf)
                    cols["strip"].append(n_strip)
                    cols["chord"].append(k)
                c0, c1 = np.linalg.norm(cv_h[j]), np.linalg.norm(cv_h[j + 1])
                strip_chord.append(0.5 * (c0 + c1))
                strip_centre.append(0.5 * (le_h[j] + 0.25 * cv_h[j] + le_h[j + 1] + 0.25 * cv_h[j + 1]))
                strip_width.append(float(np.hypot(*(le_h[j + 1] - le_h[j])[1:])))
                n_strip += 1
    T = FILE_TO_BODY

    def body(key):
        return np.asarray(cols[key], float) @ T.T

    return Lattice(
        bound_a_m=body("a"),
        bound_b_m=body("b"),
        te_a_m=body("ta"),
        te_b_m=body("tb"),
        control_m=body("cp"),
        normal=body("nrm"),
        area_m2=np.asarray(cols["area"]),
        surface_index=np.asarray(cols["surf"], int),
        strip_index=np.asarray(cols["strip"], int),
        chord_index=np.asarray(cols["chord"], int),
        surface_names=tuple(names),
        surface_kinds=tuple(kinds),
        strip_chord_m=np.asarray(strip_chord),
        strip_centre_m=np.asarray(strip_centre) @ T.T,
        strip_width_m=np.asarray(strip_width),
    )
