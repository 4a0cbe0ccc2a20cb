"""The receiver lattice in the wake: batched loads, AVL numbers, the solid-body check, the models' limits."""

import math

import numpy as np
import pytest

from aarwake.runtime.frames import dcm_receiver_from_tanker, gradient_to_receiver
from aarwake.kernel import induced_velocity_gradient
from aarwake.lattice import batch_loads, compute_loads, freestream_onset
from aarwake.lattice.forces import stability_axes
from aarwake.lattice.geometry import aircraft_from_dict
from aarwake.receiver.model import Receiver, ReceiverError, attitude_dcm, coefficients
from aarwake.shipped import default_receiver_path
from aarwake.runtime.single_point import equivalent_rates
from aarwake.runtime.table import WakeTable, load_table
from aarwake.shipped import default_table_path
from aarwake.receiver.trim import DirectSinglePoint, ExactWake, SinglePointWake, free_flight_trim, trim

V = 178.6
RHO = 0.9046


def wing_tail_fin(cg):
    """docs/conventions.md's AVL wing-tailplane-fin case, with a CG (= the moment reference) and a mass."""
    return {
        "aircraft": {
            "name": "wing tail fin",
            "S_ref_m2": 9.0,
            "c_ref_m": 0.9,
            "b_ref_m": 10.0,
            "ref_point_m": list(cg),
            "cg_m": list(cg),
            "mass_kg": 100.0,
        },
        "surfaces": [
            {
                "name": "wing",
                "kind": "wing",
                "n_span": 12,
                "n_chord": 1,
                "sections": [
                    {"le_m": [0.0, 0.0, 0.0], "chord_m": 1.0, "incidence_deg": 2.0},
                    {"le_m": [0.2, 5.0, 1.0], "chord_m": 0.6, "incidence_deg": 2.0},
                ],
            },
            {
                "name": "tailplane",
                "kind": "tailplane",
                "n_span": 6,
                "n_chord": 1,
                "sections": [{"le_m": [4.0, 0.0, 0.0], "chord_m": 0.7}, {"le_m": [4.14, 1.25, 0.0], "chord_m": 0.42}],
            },
            {
                "name": "fin",
                "kind": "fin",
                "n_span": 5,
                "n_chord": 1,
                "mirror": False,
                "sections": [{"le_m": [4.0, 0.0, 0.0], "chord_m": 0.7}, {"le_m": [4.14, 0.0, 1.0], "chord_m": 0.42}],
            },
        ],
    }


SIMPLE_WING = {
    "aircraft": {
        "name": "simple wing",
        "S_ref_m2": 30.0,
        "c_ref_m": 2.0,
        "b_ref_m": 15.0,
        "ref_point_m": [0.5, 0, 0],
        "cg_m": [0.5, 0, 0],
        "mass_kg": 1000.0,
    },
    "surfaces": [
        {
            "name": "wing",
            "kind": "wing",
            "n_span": 12,
            "n_chord": 1,
            "sections": [
                {"le_m": [0.0, 0.0, 0.0], "chord_m": 2.2, "incidence_deg": 2.0},
                {"le_m": [0.4, 7.5, 0.0], "chord_m": 1.8, "incidence_deg": 2.0},
            ],
        }
    ],
}


@pytest.fixture(scope="module")
def tornado():
    return Receiver.from_file(default_receiver_path(), 0.544)


@pytest.fixture(scope="module")
def table():
    return load_table(default_table_path())


def stability_coeffs(rec, F, M, alpha, q):
    """AVL's stability-axis coefficients from body-axis loads about the CG."""
    R = stability_axes(alpha)
    Fs, Ms = F @ R.T, M @ R.T
    ac = rec.aircraft
    qS = q * ac.S_ref_m2
    return {
        "CL": -Fs[:, 2] / qS,
        "CD": -Fs[:, 0] / qS,
        "Cl": Ms[:, 0] / (qS * ac.b_ref_m),
        "Cm": Ms[:, 1] / (qS * ac.c_ref_m),
        "Cn": Ms[:, 2] / (qS * ac.b_ref_m),
    }


def uniform_onsets(rec, alpha_rad, beta_rad=0.0):
    v = freestream_onset(V, alpha_rad, beta_rad)
    return (np.broadcast_to(v, (1, rec.n, 3)).copy(), np.broadcast_to(v, (1, rec.n, 3, 3)).copy())


def test_tornado_file_is_the_note_s_lattice(tornado):
    lat = tornado.lattice
    counts = {k: int(lat.mask(k).sum()) for k in ("wing", "tailplane", "fin")}
    assert counts == {"wing": 32 * 2, "tailplane": 18 * 2, "fin": 10}
    ac = tornado.aircraft
    assert ac.b_ref_m == 13.91 and ac.S_ref_m2 == 26.6 and tornado.mass_kg == 20000.0
    # the panels' areas add up to the stated wing area; the fin is not mirrored (all at y = 0)
    assert lat.area_m2[lat.mask("wing")].sum() == pytest.approx(26.6, rel=1e-3)
    assert np.allclose(lat.control_m[lat.mask("fin"), 1], 0.0)


def test_batched_loads_match_the_lattice_core(tornado):
    rng = np.random.default_rng(3)
    cp = freestream_onset(V, 0.08) + rng.normal(scale=5.0, size=(3, tornado.n, 3))
    fp = freestream_onset(V, 0.08) + rng.normal(scale=5.0, size=(3, tornado.n, 3, 3))
    F, M, _ = tornado.loads(cp, fp, RHO)
    for i in range(3):
        ref = compute_loads(tornado.system.solve(cp[i]), fp[i], RHO, tornado.cg_body_m)
        assert np.allclose(F[i], ref.force_N, rtol=1e-12, atol=1e-9 * np.abs(ref.force_N).max())
        assert np.allclose(M[i], ref.moment_Nm, rtol=1e-12, atol=1e-9 * np.abs(ref.moment_Nm).max())


def test_batched_loads_broadcast_one_circulation_over_many_force_onsets(tornado):
    """One control onset (one circulation) against N force onsets: the shapes broadcast."""
    rng = np.random.default_rng(4)
    cp = freestream_onset(V, 0.08) + rng.normal(scale=5.0, size=(tornado.n, 3))
    fp = freestream_onset(V, 0.08) + rng.normal(scale=5.0, size=(2, tornado.n, 3, 3))
    F, M, gamma = batch_loads(tornado.system, cp, fp, RHO, tornado.cg_body_m)
    assert F.shape == M.shape == (2, 3) and gamma.shape == (tornado.n,)
    for i in range(2):
        ref = compute_loads(tornado.system.solve(cp), fp[i], RHO, tornado.cg_body_m)
        assert np.allclose(F[i], ref.force_N, rtol=1e-12, atol=1e-9 * np.abs(ref.force_N).max())


def test_the_surfaces_parts_add_up_to_the_trimmed_coefficients(tornado, table):
    """panel_coefficients: the fin's part plus the other surfaces' is the trim's CY and Cn, at the
    trim's own bank and yaw."""
    from aarwake.receiver.model import flight_condition
    from aarwake.receiver.trim import panel_coefficients

    fc = flight_condition(table)
    model = ExactWake(tornado, table, fc.V_mps)
    pos = np.array([[-table.span_m, 6.0, 2.0], [-table.span_m, 20.0, 0.0]])
    result = trim(tornado, model, pos, fc.rho_kgpm3, fc.q_Pa, phi_rad=0.05, psi_rad=-0.02)  # held, and read back
    fin = panel_coefficients(tornado, model, result, fc.rho_kgpm3, fc.q_Pa, tornado.is_fin)
    rest = panel_coefficients(tornado, model, result, fc.rho_kgpm3, fc.q_Pa, ~tornado.is_fin)
    for c in ("CY", "Cn", "Cl", "CL"):
        assert np.allclose(fin[c] + rest[c], result.coefficients[c], rtol=1e-12, atol=1e-14), c
    assert np.all(np.abs(fin["CY"]) > 0.1 * np.abs(result.coefficients["CY"]))  # the fin carries side force


def test_wing_tail_fin_matches_avl_through_the_receiver_path():
    rec = Receiver(aircraft_from_dict(wing_tail_fin([0.5, 0, 0])), mach=0.0)
    a = math.radians(5.0)
    F, M, _ = rec.loads(*uniform_onsets(rec, a), RHO)
    c = stability_coeffs(rec, F, M, a, 0.5 * RHO * V * V)
    assert c["CL"][0] == pytest.approx(0.60408, rel=5e-3)
    assert c["CD"][0] == pytest.approx(0.01058, rel=2e-2)
    assert c["Cm"][0] == pytest.approx(-0.02778, rel=3e-2)


def test_rate_derivatives_match_avl_through_the_receiver_path():
    """Clp, Cmq, Cnp, Clr of AVL from the receiver's own body-rate onset and CG moments."""
    rec = Receiver(aircraft_from_dict(SIMPLE_WING), mach=0.0)
    a = math.radians(1.0)
    q = 0.5 * RHO * V * V
    ac = rec.aircraft
    R = stability_axes(a)
    h = 1e-4
    derivs = {}
    for k, (name, ref_len) in enumerate((("p", ac.b_ref_m), ("q", ac.c_ref_m), ("r", ac.b_ref_m))):
        out = []
        for sign in (1, -1):
            omega_s = np.zeros(3)
            omega_s[k] = sign * h * 2 * V / ref_len
            cp, fp = rec._add_body_rate(*uniform_onsets(rec, a), R.T @ omega_s)
            F, M, _ = rec.loads(cp, fp, RHO)
            out.append(stability_coeffs(rec, F, M, a, q))
        for c in ("Cl", "Cm", "Cn"):
            derivs[c + name] = (out[0][c][0] - out[1][c][0]) / (2 * h)
    for name, avl in {"Clp": -0.5187, "Cmq": -0.5171, "Clr": 0.06424, "Cnp": -0.01985}.items():
        assert derivs[name] == pytest.approx(avl, rel=1.5e-2), name


def test_alpha_and_sideslip_match_avl_through_the_receiver_path():
    """CLa, Cma, and the 15 deg sideslip case of AVL's simple wing, from the receiver's batched loads."""
    rec = Receiver(aircraft_from_dict(SIMPLE_WING), mach=0.0)
    q = 0.5 * RHO * V * V
    a, h = math.radians(1.0), 1e-4

    def coeffs(alpha, beta=0.0):
        F, M, _ = rec.loads(*uniform_onsets(rec, alpha, beta), RHO)
        return stability_coeffs(rec, F, M, alpha, q)

    up, down = coeffs(a + h), coeffs(a - h)
    assert (up["CL"][0] - down["CL"][0]) / (2 * h) == pytest.approx(4.638, rel=1.5e-2)
    assert (up["Cm"][0] - down["Cm"][0]) / (2 * h) == pytest.approx(-0.4292, rel=1.5e-2)
    slip = coeffs(a, math.radians(15.0))
    assert slip["CL"][0] == pytest.approx(0.22695, rel=2e-3)
    # the lattice core's known 4.6 % shortfall on the sideslip roll (docs/lattice.md)
    assert slip["Cl"][0] == pytest.approx(-0.00644, rel=6e-2)
    assert slip["Cn"][0] == pytest.approx(0.00012, abs=3e-5)


def solid_body(omega_T, L):
    """Single-point sample (the FMU's outputs) for air turning as v = Omega x r, and Omega in R."""
    grad_T = np.cross(omega_T, np.eye(3))  # row i = d(Omega x r)/dx_i
    rates = equivalent_rates(gradient_to_receiver(L, grad_T))
    sample = {
        "u_wT": np.zeros(1),
        "v_wT": np.zeros(1),
        "w_wT": np.zeros(1),
        "p_w": np.atleast_1d(rates.p1_radps),
        "p2_w": np.atleast_1d(rates.p2_radps),
        "q_w": np.atleast_1d(rates.q_radps),
        "r_w": np.atleast_1d(rates.r1_radps),
        "r2_w": np.atleast_1d(rates.r2_radps),
    }
    return sample, L @ omega_T


@pytest.mark.parametrize("variant", ["per_surface", "p1_everywhere"])
def test_solid_body_rotation_gives_no_load_in_both_models(tornado, variant):
    """Air turning as a solid body at Omega and the receiver turning at Omega: no load."""
    omega_T = np.array([0.21, -0.13, 0.17])
    L = dcm_receiver_from_tanker(0.3, 0.1, -0.2)
    Ls = L[None]
    sample, omega_R = solid_body(omega_T, L)
    # every equivalent rate equals Omega's component (docs/conventions.md's sign check)
    assert np.allclose([sample["p_w"][0], sample["q_w"][0], sample["r_w"][0]], omega_R, atol=1e-15)
    assert np.allclose([sample["p2_w"][0], sample["q_w"][0], sample["r2_w"][0]], omega_R, atol=1e-15)
    for V_T in (0.0, V):
        cp, fp = tornado.single_point_onset(sample, Ls, V_T, variant, body_rate_radps=omega_R)
        still = tornado.single_point_onset({k: np.zeros(1) for k in sample}, Ls, V_T, variant)
        assert np.allclose(cp, still[0], atol=1e-12) and np.allclose(fp, still[1], atol=1e-12)
    # the exact model: the field Omega x r (about the CG) at the receiver's points in tanker axes
    pos = np.array([[-40.0, 5.0, 3.0]])
    pts = tornado.points_T_m(pos, Ls)
    cp, fp = tornado.exact_onset(np.cross(omega_T, pts - pos[:, None]), Ls, 0.0, body_rate_radps=omega_R)
    assert np.abs(cp).max() < 1e-12 and np.abs(fp).max() < 1e-12
    F, M, gamma = tornado.loads(cp, fp, RHO)
    assert np.abs(gamma).max() < 1e-12 and np.abs(F).max() < 1e-9 and np.abs(M).max() < 1e-9
    # each half alone loads the receiver: the check is not vacuous
    cp, fp = tornado.single_point_onset(sample, Ls, 0.0, variant)
    assert np.abs(tornado.loads(cp, fp, RHO)[2]).max() > 1e-2


def test_fin_sees_the_sidewash_gradient_through_p2w(tornado):
    """A sidewash growing downwards, V_w = c z (tanker = receiver axes): the fin's onset is exact with P2w."""
    c = 0.05
    sample = {k: np.zeros(1) for k in ("u_wT", "v_wT", "w_wT", "p_w", "q_w", "r_w", "r2_w")}
    grad = np.zeros((3, 3))
    grad[2, 1] = c  # d V / d z
    sample["p2_w"] = np.atleast_1d(equivalent_rates(grad).p2_radps)
    L = np.eye(3)[None]
    cp, _ = tornado.single_point_onset(sample, L, 0.0, "per_surface")
    fin = tornado.is_fin
    assert np.allclose(cp[0, fin, 1], c * tornado.control_m[fin, 2], atol=1e-14)
    assert np.abs(cp[0, fin, 1]).max() > 0.1  # the fin spans 3 m of height
    # with P1w = dW/dy = 0 on every surface the variant leaves the fin without sidewash
    cp1, _ = tornado.single_point_onset(sample, L, 0.0, "p1_everywhere")
    assert np.abs(cp1[0, fin, 1]).max() == 0.0


def one_vortex_table(y0_m, z0_m, gamma_m2ps=300.0, V_ref=V):
    """A table of one straight smoothed line vortex along x at (y0, z0), sampled around the receiver."""
    seg = np.array([[[100.0, y0_m, z0_m], [-3000.0, y0_m, z0_m]]])
    g = np.array([gamma_m2ps])
    x = np.linspace(-60.0, -30.0, 4)
    y = np.linspace(-12.0, 12.0, 49)
    z = np.linspace(-10.0, 10.0, 41)
    P = np.stack(np.meshgrid(x, y, z, indexing="ij"), axis=-1).reshape(-1, 3)
    vel, grad = induced_velocity_gradient(P, seg, g, 0.4)
    shape = (x.size, y.size, z.size)
    return WakeTable(
        x,
        y,
        z,
        (vel / V_ref).reshape(shape + (3,)),
        (grad / V_ref).reshape(shape + (3, 3)),
        seg,
        g / V_ref,
        {"V_ref_mps": V_ref, "span_m": 44.55, "delta_m": 0.4, "mach": 0.544, "rho_kgpm3": RHO},
    )


def test_single_point_error_falls_as_the_wake_gets_smoother(tornado):
    """A line vortex ever further away at the same P1w = dW/dy at the CG: the field over the receiver
    gets ever more linear and the single-point rolling moment approaches the exact one.

    The difference does not vanish: the rotation P1w applied to the tailplane (0.5 m below the CG)
    gives it the sidewash -P1w z where the irrotational wake has +P1w z (dV/dz = dW/dy), the
    sidewash the note says the single-point model cannot represent on the wing and tailplane.
    """
    pos = np.array([[-45.0, 0.0, 0.0]])
    q = 0.5 * RHO * V * V
    theta0 = free_flight_trim(tornado, V, RHO)
    errs = []
    for d in (25.0, 50.0, 100.0):
        table = one_vortex_table(d, 0.0, 1500.0 * (d / 25.0) ** 2)  # the same P1w = dW/dy at the CG
        ex = trim(tornado, ExactWake(tornado, table, V), pos, RHO, q, theta0_rad=theta0)
        sp = trim(tornado, SinglePointWake(tornado, DirectSinglePoint(table), V), pos, RHO, q, theta0_rad=theta0)
        assert ex.coefficients["CL"][0] == pytest.approx(tornado.weight_N / (q * 26.6), rel=1e-9)
        assert abs(ex.coefficients["Cl"][0]) > 5e-3
        errs.append(abs(sp.coefficients["Cl"][0] - ex.coefficients["Cl"][0]) / abs(ex.coefficients["Cl"][0]))
    assert errs[0] > errs[1] > errs[2]
    assert errs[0] > 0.04 and errs[2] < 0.03


def test_coefficients_split_lift_from_the_weight_direction(tornado):
    F = np.array([[-100.0, 20.0, -5000.0]])
    M = np.array([[10.0, -20.0, 30.0]])
    th = 0.1
    L = attitude_dcm(0.0, th, 0.0, 1)
    c = coefficients(F, M, L, tornado, 1000.0)
    F_T = L[0].T @ F[0]
    assert c["CL"][0] == pytest.approx(-F_T[2] / 26600.0)
    assert c["CDi"][0] == pytest.approx(-F_T[0] / 26600.0)
    assert c["Cl"][0] == pytest.approx(10.0 / (26600.0 * 13.91))


def test_receiver_file_without_cg_or_mass_is_refused():
    doc = wing_tail_fin([0.5, 0, 0])
    del doc["aircraft"]["cg_m"]
    with pytest.raises(ReceiverError, match="cg_m"):
        Receiver(aircraft_from_dict(doc), 0.5)
    doc = wing_tail_fin([0.5, 0, 0])
    del doc["aircraft"]["mass_kg"]
    with pytest.raises(ReceiverError, match="mass_kg"):
        Receiver(aircraft_from_dict(doc), 0.5)
    with pytest.raises(ReceiverError, match="scale"):
        Receiver.from_file(default_receiver_path(), 0.5, scale=-1.0)
