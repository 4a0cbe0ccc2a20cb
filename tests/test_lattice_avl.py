"""The vortex-lattice core against AVL 3.x (numbers pinned in VortexLattice.jl's test suite).

Geometries and reference values are those of docs/conventions.md: one chordwise panel, uniform
spacing, finite core off; stability-axis coefficients and derivatives about Xref.
"""

import numpy as np
import pytest

from aarwake.lattice import LatticeSystem, build_lattice
from aarwake.lattice.avl_cases import SIMPLE_WING, WING_TAIL_FIN
from aarwake.lattice.geometry import aircraft_from_dict
from aarwake.lattice.forces import compute_loads, stability_axes
from aarwake.lattice.stability import flight_coefficients, stability_derivatives
from aarwake.lattice.system import freestream_onset


@pytest.fixture(scope="module")
def simple_wing():
    ac = aircraft_from_dict(SIMPLE_WING)
    return ac, LatticeSystem(build_lattice(ac.surfaces), mach=0.0)


def test_simple_wing_coefficients_match_avl(simple_wing):
    ac, system = simple_wing
    c = flight_coefficients(system, ac, np.radians(1.0))
    assert c["CL"] == pytest.approx(0.24324, rel=2e-3)
    assert c["CD"] == pytest.approx(0.00243, rel=1e-2)
    assert c["Cm"] == pytest.approx(-0.02252, rel=5e-3)
    assert abs(c["CY"]) < 1e-12 and abs(c["Cl"]) < 1e-12 and abs(c["Cn"]) < 1e-12


def test_simple_wing_derivatives_match_avl(simple_wing):
    ac, system = simple_wing
    d = stability_derivatives(system, ac, np.radians(1.0))
    close = {
        "CLa": 4.638,
        "Cma": -0.4292,
        "Clp": -0.5187,
        "Cmq": -0.5171,
        "Clr": 0.06424,
        "Cnp": -0.01985,
        "Clb": -0.02575,
    }
    for name, avl in close.items():
        assert d[name] == pytest.approx(avl, rel=1e-3), name
    assert d["Cnr"] == pytest.approx(-0.000898, rel=2e-3)


def test_simple_wing_strip_lift_matches_avl():
    """AVL's strip cl of the half wing at alpha = 1 deg, as VortexLattice.jl's tests pin them."""
    cl_avl = [0.2618, 0.2646, 0.2661, 0.2664, 0.2654, 0.2628, 0.2584, 0.2513, 0.2404, 0.2233, 0.1952, 0.1434]
    ac = aircraft_from_dict(SIMPLE_WING)
    lat = build_lattice(ac.surfaces)
    alpha = np.radians(1.0)
    onset = freestream_onset(1.0, alpha)
    loads = compute_loads(LatticeSystem(lat).solve(onset), onset, 1.0, np.zeros(3))
    lift_N = -(loads.panel_force_N @ stability_axes(alpha).T)[:, 2]
    cl = lift_N / (0.5 * lat.strip_chord_m[lat.strip_index] * lat.strip_width_m[lat.strip_index])
    y = lat.strip_centre_m[lat.strip_index, 1]
    starboard = np.argsort(y)[y[np.argsort(y)] > 0]
    assert np.abs(cl[starboard] - cl_avl).max() <= 6e-5


def test_normals_are_avls_square_to_the_bound_leg_and_the_inclined_chord():
    """AVL's ENC: the normal is square to the bound leg and to the chord line turned nose up by
    the incidence; with no incidence it is the panel plane's normal."""
    ac = aircraft_from_dict(SIMPLE_WING)
    lat = build_lattice(ac.surfaces)
    leg = lat.bound_b_m - lat.bound_a_m
    assert np.abs(np.einsum("nk,nk->n", lat.normal, leg)).max() < 1e-14
    assert np.allclose(np.linalg.norm(lat.normal, axis=1), 1.0, atol=1e-15)
    # 2 deg of incidence on the swept quarter-chord line: the normal leans aft and sideways
    starboard = lat.control_m[:, 1] > 0
    assert np.allclose(np.degrees(np.arcsin(-lat.normal[:, 0])), 2.0, atol=2e-3)  # body x forward: aft is -x
    assert np.all(lat.normal[starboard, 1] * lat.normal[~starboard, 1].mean() < 0)
    flat = aircraft_from_dict(
        {
            **SIMPLE_WING,
            "surfaces": [
                {
                    **SIMPLE_WING["surfaces"][0],
                    "sections": [{**sec, "incidence_deg": 0.0} for sec in SIMPLE_WING["surfaces"][0]["sections"]],
                }
            ],
        }
    )
    assert np.allclose(build_lattice(flat.surfaces).normal, [0.0, 0.0, -1.0], atol=1e-15)  # body z down


def test_normals_on_dihedral_tail_fin_and_twist_follow_avl():
    """On the wing-tail-fin case (dihedral wing with 2 deg, tailplane, fin) every normal is a unit
    vector square to its bound leg, tilted from its panel's plane by the incidence; on a tapered,
    twisted wing a strip's incidence is AVL's chord-weighted one, atan2(c sin i, c cos i)."""
    lat = build_lattice(aircraft_from_dict(WING_TAIL_FIN).surfaces)
    leg = lat.bound_b_m - lat.bound_a_m
    assert np.abs(np.einsum("nk,nk->n", lat.normal, leg)).max() < 1e-14
    assert np.allclose(np.linalg.norm(lat.normal, axis=1), 1.0, atol=1e-15)
    up = np.cross(lat.te_b_m - lat.bound_a_m, lat.bound_b_m - lat.te_a_m)  # the panels' planes (diagonals)
    up /= np.linalg.norm(up, axis=1)[:, None]
    tilt = np.degrees(np.arccos(np.clip(np.abs(np.einsum("nk,nk->n", lat.normal, up)), 0.0, 1.0)))
    wing = lat.mask("wing")
    # 2 deg, plus 4e-4 deg of AVL's lean towards the swept bound leg; the tail and fin have none
    assert np.allclose(tilt[wing], 2.0, atol=1e-3) and np.allclose(tilt[~wing], 0.0, atol=1e-6)
    twisted = aircraft_from_dict(
        {
            "aircraft": {"name": "t", "S_ref_m2": 10.0, "c_ref_m": 2.0, "b_ref_m": 10.0},
            "surfaces": [
                {
                    "name": "w",
                    "kind": "wing",
                    "n_span": 5,
                    "n_chord": 1,
                    "sections": [
                        {"le_m": [0.0, 0.0, 0.0], "chord_m": 3.0, "incidence_deg": 4.0},
                        {"le_m": [0.0, 5.0, 0.0], "chord_m": 1.0, "incidence_deg": -1.0},
                    ],
                }
            ],
        }
    )
    lat = build_lattice(twisted.surfaces)
    f = np.abs(lat.control_m[:, 1]) / 5.0  # fraction of the span at the strip centres
    i0, i1 = np.radians(4.0), np.radians(-1.0)
    c = 3.0 + (1.0 - 3.0) * f
    avl = np.arctan2((1 - f) * 3.0 * np.sin(i0) + f * 1.0 * np.sin(i1), (1 - f) * 3.0 * np.cos(i0) + f * np.cos(i1))
    # the incidence is the normal's angle in the x-z plane (its lean towards the tapered, hence
    # swept, quarter-chord line is sideways); body axes: -x aft, -z up
    assert c.min() > 0 and np.allclose(np.arctan2(-lat.normal[:, 0], -lat.normal[:, 2]), avl, atol=1e-12)


def test_simple_wing_in_sideslip_matches_avl(simple_wing):
    ac, system = simple_wing
    c = flight_coefficients(system, ac, np.radians(1.0), np.radians(15.0))
    assert c["CL"] == pytest.approx(0.22695, rel=2e-3)
    assert c["Cl"] == pytest.approx(-0.00644, rel=2e-3)
    assert c["Cn"] == pytest.approx(0.00012, abs=5e-6)  # AVL prints it to 1e-5


def test_wing_tail_fin_matches_avl():
    ac = aircraft_from_dict(WING_TAIL_FIN)
    system = LatticeSystem(build_lattice(ac.surfaces))
    c = flight_coefficients(system, ac, np.radians(5.0))
    assert c["CL"] == pytest.approx(0.60408, rel=2e-4)
    assert c["CD"] == pytest.approx(0.01058, rel=1e-3)
    assert c["Cm"] == pytest.approx(-0.02778, rel=5e-4)
    # the fin is not mirrored but sits on the plane of symmetry: no lateral load
    assert abs(c["CY"]) < 1e-12 and abs(c["Cl"]) < 1e-12 and abs(c["Cn"]) < 1e-12


def test_solid_body_rotation_gives_no_load():
    """Air turning as a solid body at Omega and the aircraft turning at Omega: no load."""
    from aarwake.lattice import compute_loads, rotation_onset

    ac = aircraft_from_dict(WING_TAIL_FIN)
    lat = build_lattice(ac.surfaces)
    system = LatticeSystem(lat, mach=0.5)
    omega = np.array([0.3, -0.2, 0.25])
    about = np.array([-0.5, 0.0, 0.0])
    # relative air velocity: air's own rotation Omega x r minus the aircraft's Omega x r
    wake_cp = np.cross(omega, lat.control_m - about)
    wake_fp = np.cross(omega, lat.force_points_m - about)
    solved = system.solve(wake_cp + rotation_onset(omega, lat.control_m, about))
    assert np.allclose(solved.gamma_m2ps, 0.0, atol=1e-13)
    loads = compute_loads(solved, wake_fp + rotation_onset(omega, lat.force_points_m, about), 1.2, about)
    assert np.allclose(loads.force_N, 0.0, atol=1e-12) and np.allclose(loads.moment_Nm, 0.0, atol=1e-12)
    # and each half alone does load the aircraft (the check is not vacuous)
    alone = system.solve(wake_cp)
    assert np.abs(alone.gamma_m2ps).max() > 1e-3


def test_prandtl_glauert_raises_lift_slope_of_a_high_aspect_ratio_wing():
    # lifting-line limit: a_c / a_i -> 1 / beta for a high aspect-ratio wing; Gothert rule holds exactly
    doc = {
        "aircraft": {"name": "AR 20", "S_ref_m2": 20.0, "c_ref_m": 1.0, "b_ref_m": 20.0},
        "surfaces": [
            {
                "name": "w",
                "kind": "wing",
                "n_span": 20,
                "n_chord": 2,
                "sections": [{"le_m": [0, 0, 0], "chord_m": 1.0}, {"le_m": [0, 10, 0], "chord_m": 1.0}],
            }
        ],
    }
    stretched = {
        "aircraft": dict(doc["aircraft"], S_ref_m2=20.0 / 0.8, c_ref_m=1 / 0.8),
        "surfaces": [
            dict(
                doc["surfaces"][0],
                sections=[{"le_m": [0, 0, 0], "chord_m": 1.0 / 0.8}, {"le_m": [0, 10, 0], "chord_m": 1.0 / 0.8}],
            )
        ],
    }
    ac, ac_s = aircraft_from_dict(doc), aircraft_from_dict(stretched)
    a = np.radians(2.0)
    cl_c = flight_coefficients(LatticeSystem(build_lattice(ac.surfaces), mach=0.6), ac, a)["CL"]
    cl_i = flight_coefficients(LatticeSystem(build_lattice(ac.surfaces), mach=0.0), ac, a)["CL"]
    # Gothert: the compressible wing carries the lift of the incompressible x-stretched wing
    # (to linear order: the Kutta-Joukowski force sees u' / beta on the compressible wing)
    lift_stretched = flight_coefficients(LatticeSystem(build_lattice(ac_s.surfaces)), ac_s, a)["CL"] * ac_s.S_ref_m2
    assert cl_c * ac.S_ref_m2 == pytest.approx(lift_stretched, rel=1e-3)
    assert 1.0 < cl_c / cl_i < 1 / 0.8


def test_weber_brebner_swept_wing_matches_the_converged_lattice_and_the_experiment():
    """docs/conventions.md's Weber and Brebner wing (AR 5, 45 deg sweep, untapered): a converged VLM
    gives about 3.20 per rad; the wind tunnel measured CL 0.238 at alpha 4.2 deg."""

    def cl_at(alpha_deg, n_span, n_chord):
        ac = aircraft_from_dict(
            {
                "aircraft": {"name": "Weber-Brebner", "S_ref_m2": 5.0, "c_ref_m": 1.0, "b_ref_m": 5.0},
                "surfaces": [
                    {
                        "name": "w",
                        "kind": "wing",
                        "n_span": n_span,
                        "n_chord": n_chord,
                        "sections": [{"le_m": [0, 0, 0], "chord_m": 1.0}, {"le_m": [2.5, 2.5, 0], "chord_m": 1.0}],
                    }
                ],
            }
        )
        return flight_coefficients(LatticeSystem(build_lattice(ac.surfaces), mach=0.0), ac, np.radians(alpha_deg))["CL"]

    coarse, fine = cl_at(4.2, 20, 4), cl_at(4.2, 40, 8)
    assert fine < coarse  # converging from above as the lattice is refined
    assert fine / np.radians(4.2) == pytest.approx(3.20, rel=0.01)
    assert fine == pytest.approx(0.238, rel=0.03)


def test_lattice_check_prints_the_comparison_table(capsys):
    """``aarwake lattice-check`` prints one row per AVL reference value, each computed now."""
    from aarwake.cli import main
    from aarwake.lattice.avl_cases import AVL_REFERENCE

    assert main(["lattice-check"]) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| ") and " % |" in line]
    assert len(rows) == len(AVL_REFERENCE)
