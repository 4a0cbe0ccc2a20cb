"""The receiver-loads model (aarwake.runtime.loads) and its FMU AARWakeLoads.

The model against the package: the exact-in-table model (trim.TableWake and the package's
batched Kutta-Joukowski) to 1e-12, the lattice fed the kernel-sum wake within the table's
interpolation error. Its limits, on synthetic tables whose trilinear interpolation is exact: a
uniform wake gives the lattice's alpha and beta derivatives, a solid-body rotation minus its
rate derivatives; far from the wake the increments vanish; a mirrored state mirrors them. The
FMU: its model description, its outputs equal to the runtime's, several instances of two
receivers beside the single-point FMU, and the failure paths of the single-point FMU's contract.
"""

from __future__ import annotations

import json
import re
import math
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from aarwake.lattice.forces import stability_axes
from aarwake.lattice.stability import stability_derivatives
from aarwake.receiver.loads_model import receiver_lattice
from aarwake.receiver.model import Receiver, attitude_dcm, flight_condition
from aarwake.receiver.trim import ExactWake, NoWake, TableWake
from aarwake.runtime.loads import LOADS_OUTPUTS, VelocityLookup, wake_increments
from aarwake.runtime.table import WakeTable, load_table
from aarwake.shipped import default_receiver_path, default_table_path
from aarwake.tanker.landmarks import table_landmarks
from aarwake.tanker.tablegen import min_distance_to_segments

fmpy = pytest.importorskip("fmpy")
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import (  # noqa: E402
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.validation import validate_fmu  # noqa: E402

from aarwake.fmus.loads import LOADS_VARIABLES  # noqa: E402
from aarwake.runtime import variables as declared  # noqa: E402

INPUTS = declared.names(LOADS_VARIABLES, "input")
REAL_OUTPUTS = declared.names(LOADS_VARIABLES, "output", "Real")
STEP_S = 0.01
#: the states of the model checks: CG (tanker axes, m), attitude (rad), body rates (rad/s)
STATES = [
    ((-44.55, 12.0, 2.0), (0.02, 0.06, -0.01), (0.0, 0.0, 0.0)),
    ((-40.0, -6.0, 4.5), (-0.05, 0.04, 0.03), (0.02, -0.01, 0.015)),
    ((-60.0, 20.0, -1.0), (0.1, 0.08, 0.0), (-0.01, 0.02, 0.0)),
]


@pytest.fixture(scope="module")
def shipped():
    if not default_table_path().is_file():
        pytest.skip("the shipped table is not generated")
    return load_table(default_table_path())


@pytest.fixture(scope="module")
def condition(shipped):
    return flight_condition(shipped)


@pytest.fixture(scope="module")
def tornado(condition):
    return Receiver.from_file(default_receiver_path(), condition.mach)


@pytest.fixture(scope="module")
def tornado_lattice(tornado):
    return receiver_lattice(tornado)


def package_increments(receiver, model, position, attitude, rate, condition):
    """(dF (3,), dM (3,)) of the package: batched loads with the wake model minus with none."""
    pos = np.asarray(position, float)[None]
    L = attitude_dcm(*attitude, 1)
    frozen = model.sample(pos, L, attitude)
    with_wake = receiver.loads(*model.onset(frozen, L, rate), condition.rho_kgpm3)
    free = NoWake(receiver, condition.V_mps)
    without = receiver.loads(*free.onset(free.sample(pos, L, attitude), L, rate), condition.rho_kgpm3)
    return with_wake[0][0] - without[0][0], with_wake[1][0] - without[1][0]


def runtime_increments(lattice, table, position, attitude, rate, V, rho):
    out, inside = wake_increments(
        lattice, VelocityLookup(table), np.asarray(position, float), *attitude, np.asarray(rate, float), V, rho
    )
    return dict(zip(LOADS_OUTPUTS, out)), inside


# ---------------------------------------------------------------------- the model against the package
def test_velocity_lookup_is_the_tables_interpolation(shipped):
    """Inside, outside (clamped) and on grid lines, where the cell search decides between two cells."""
    rng = np.random.default_rng(3)
    (x0, x1), (y0, y1), (z0, z1) = shipped.bounds_m
    q = np.column_stack(
        (rng.uniform(x0 - 5, x1 + 5, 6000), rng.uniform(y0 - 5, y1 + 5, 6000), rng.uniform(z0 - 5, z1 + 5, 6000))
    )
    for c, axis in enumerate((shipped.x_m, shipped.y_m, shipped.z_m)):
        q[2000 * c : 2000 * c + 500, c] = axis[rng.integers(0, len(axis), 500)]
    got, inside = VelocityLookup(shipped).velocity(q)
    want, _, contained = shipped.interpolate(q)
    assert np.max(np.abs(got - want)) <= 1e-15
    assert inside == bool(contained.all()) and not inside
    assert VelocityLookup(shipped).velocity(q[contained])[1]


def test_the_lookup_of_no_points_is_empty_every_time(shipped):
    lookup = VelocityLookup(shipped)
    for _ in range(3):  # the second call once found kept cells of no points and failed
        v, inside = lookup.velocity(np.empty((0, 3)))
        assert v.shape == (0, 3) and inside


def test_the_lookup_is_the_plain_trilinear_formula_bit_for_bit(shipped):
    """The lookup's arrangement (points' transpose, weights from broadcast factors, corners gathered from the
    node velocities) gives the numbers of the plain formula: _corner_weights times the 8 corners, summed in
    order, at the cells the search finds."""
    from aarwake.runtime.table import _CORNERS, _corner_weights

    rng = np.random.default_rng(11)
    (x0, x1), (y0, y1), (z0, z1) = shipped.bounds_m
    q = np.column_stack(
        (rng.uniform(x0 - 3, x1 + 3, 4000), rng.uniform(y0 - 3, y1 + 3, 4000), rng.uniform(z0, z1, 4000))
    )
    q[:300, 1] = shipped.y_m[rng.integers(0, len(shipped.y_m), 300)]  # on grid lines
    lookup = VelocityLookup(shipped)
    i, t = lookup.cells(q)
    vel = np.asarray(shipped.vel, float)
    corners = np.stack([vel[i[:, 0] + a, i[:, 1] + b, i[:, 2] + c] for a, b, c in _CORNERS])  # (8, k, 3)
    want = np.einsum("ck,ckj->kj", np.array(_corner_weights(t[:, 0], t[:, 1], t[:, 2])), corners)
    got, _ = lookup.velocity(q)
    assert np.array_equal(got, want)


def test_the_kept_cells_give_the_searchs_numbers_bit_for_bit(shipped, tornado_lattice, condition):
    """Along a flight the lookup keeps its cells and searches again only where points left them (a few on
    floats, more with numpy, most: the whole search): every step's velocity, in_table and increments equal
    those of a fresh lookup, which searches every point."""
    from aarwake.runtime.frames import dcm_one
    from aarwake.runtime.loads import _sample_points_columns

    rng = np.random.default_rng(5)
    kept = VelocityLookup(shipped)
    used = {"_refresh_few": 0, "_refresh": 0, "_search": 0}
    for name in used:
        method = getattr(kept, name)

        def counted(*args, _method=method, _name=name):
            used[_name] += 1
            return _method(*args)

        setattr(kept, name, counted)
    position, attitude = np.array([-44.55, 0.0, 4.0]), np.array([0.0, 0.05, 0.0])
    y_edge = shipped.bounds_m[1][1]
    for k in range(400):
        # drifts of 1 mm to 20 cm a step, rolls, a jump now and then, and the wing tip out of the grid
        position = position + rng.normal(0.0, (0.001, 0.004, 0.002) if k % 50 else (0.5, 2.0, 0.5))
        attitude = attitude + rng.normal(0.0, 0.0005 if k % 7 else 0.01, 3)
        if 200 <= k < 220:
            position[1] = y_edge - 3.0 + 0.05 * (k - 200)
        L = dcm_one(*attitude)
        qT = _sample_points_columns(tornado_lattice, position, L)
        got, inside = kept.velocity_columns(qT)
        want, want_inside = VelocityLookup(shipped).velocity_columns(qT)
        assert np.array_equal(got, want) and inside == want_inside, k
        rate = rng.normal(0.0, 0.02, 3) if k % 3 else np.zeros(3)
        args = (position, *attitude, rate, condition.V_mps, condition.rho_kgpm3)
        assert wake_increments(tornado_lattice, kept, *args) == wake_increments(
            tornado_lattice, VelocityLookup(shipped), *args
        )
    assert min(used.values()) > 10, used  # every path ran


def test_the_loads_are_the_plain_kutta_joukowski_sum_bit_for_bit(tornado_lattice, condition):
    """lattice_loads' arrangement (one np.take of every leg's onset, the bound legs' induced velocity added
    in its work rows) gives the numbers of the plain formula on the same matrices."""
    from aarwake.runtime.loads import _onset_work, lattice_loads

    lat, n = tornado_lattice, tornado_lattice.n
    work, onset = _onset_work(lat, 2)
    onset[...] = np.random.default_rng(2).normal(0.0, 50.0, onset.shape) + np.array([-178.0, 0.0, 0.0])
    gamma = np.einsum("ik,mik->mi", lat.normal_B, onset[:, :n]) @ lat.solve_T
    v = onset[:, lat.force_index]
    v[:, :, 1] += (gamma @ lat.bound_influence_T).reshape(2, n, 3)
    want = (gamma[:, :, None, None] * v).reshape(2, -1) @ lat.loads_matrix.T * condition.rho_kgpm3
    got = np.concatenate(lattice_loads(lat, work, condition.rho_kgpm3), axis=1)
    assert np.array_equal(got, want)


@pytest.mark.parametrize("state", STATES)
def test_runtime_equals_the_packages_exact_in_table_model(state, shipped, condition, tornado, tornado_lattice):
    position, attitude, rate = state
    out, inside = runtime_increments(
        tornado_lattice, shipped, position, attitude, rate, condition.V_mps, condition.rho_kgpm3
    )
    assert inside
    dF, dM = package_increments(
        tornado, TableWake(tornado, shipped, condition.V_mps), position, attitude, rate, condition
    )
    qS = condition.q_Pa * tornado.aircraft.S_ref_m2
    ac = tornado.aircraft
    got = np.array([out[k] for k in ("dC_X", "dC_Y", "dC_Z", "dC_l", "dC_m", "dC_n")])
    want = np.concatenate((dF / qS, dM / (qS * np.array([ac.b_ref_m, ac.c_ref_m, ac.b_ref_m]))))
    assert np.max(np.abs(got)) > 1e-3  # a state with a wake effect to compare
    assert np.max(np.abs(got - want)) <= 1e-12, got - want
    assert np.allclose([out["dF_x"], out["dF_y"], out["dF_z"]], dF, rtol=1e-11, atol=1e-8)
    parts = out["dC_l_wing"] + out["dC_l_tail"] + out["dC_l_fin"]
    assert parts == pytest.approx(out["dC_l"], rel=1e-12, abs=1e-15)


def test_runtime_agrees_with_the_kernel_sum_lattice_within_interpolation_error(
    shipped, condition, tornado, tornado_lattice
):
    """Positions one span behind, across the tip vortex's side, every lattice point >= 2 delta clear."""
    rng = np.random.default_rng(9)
    positions = np.column_stack(
        (rng.uniform(-60.0, -35.0, 24), rng.uniform(-20.0, 20.0, 24), rng.uniform(-4.0, 8.0, 24))
    )
    delta = float(shipped.meta["delta_m"])
    ac = tornado.aircraft
    scale = np.array([ac.b_ref_m, ac.c_ref_m, ac.b_ref_m])
    qS = condition.q_Pa * ac.S_ref_m2
    exact = ExactWake(tornado, shipped, condition.V_mps)
    errors, sizes = [], []
    for position in positions:
        attitude = (0.0, 0.06, 0.0)
        pts = tornado.points_T_m(position[None], attitude_dcm(*attitude, 1))[0]
        if min_distance_to_segments(pts, shipped.segments_m).min() < 2 * delta:
            continue
        out, inside = runtime_increments(
            tornado_lattice, shipped, position, attitude, (0, 0, 0), condition.V_mps, condition.rho_kgpm3
        )
        assert inside
        dF, dM = package_increments(tornado, exact, position, attitude, None, condition)
        want = np.concatenate(([dF[1] / qS], dM / (qS * scale)))
        got = np.array([out["dC_Y"], out["dC_l"], out["dC_m"], out["dC_n"]])
        errors.append(np.abs(got - want))
        sizes.append(np.abs(want))
    errors, sizes = np.array(errors), np.array(sizes)
    assert len(errors) >= 8
    assert np.max(errors) <= 5e-4, np.max(errors, axis=0)
    assert np.max(sizes[:, 1]) >= 10 * np.max(errors[:, 1])  # the rolling moments compared are not all noise


# ---------------------------------------------------------------------- limits
def linear_table(field, centre, V_ref, mach, rho=0.9, half=(25.0, 25.0, 12.0)):
    """A table of a linear field v(r) (m/s, tanker axes) around ``centre``: trilinear interpolation is exact."""
    axes = [np.linspace(c - h, c + h, 3) for c, h in zip(centre, half)]
    r = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    vel = field(r) / V_ref
    return WakeTable(
        x_m=axes[0],
        y_m=axes[1],
        z_m=axes[2],
        vel=vel,
        grad=np.zeros(vel.shape + (3,)),
        segments_m=np.zeros((0, 2, 3)),
        gamma_m=np.zeros(0),
        meta={"V_ref_mps": V_ref, "span_m": 44.55, "mach": mach, "rho_kgpm3": rho},
    )


def body_moments(receiver, derivative_sums, alpha, qS):
    """Body-axes moments (3,), N m, of stability-axes coefficient increments (Cl, Cm, Cn)."""
    ac = receiver.aircraft
    M_s = qS * np.array([ac.b_ref_m, ac.c_ref_m, ac.b_ref_m]) * derivative_sums
    return stability_axes(alpha).T @ M_s


@pytest.mark.parametrize("wake_T", [(0.0, 0.6, 0.0), (0.0, 0.0, 0.8), (0.0, -0.4, 0.5)])
def test_a_uniform_wake_gives_the_lattices_alpha_and_beta_derivatives(wake_T, condition, tornado, tornado_lattice):
    V, rho, theta = condition.V_mps, condition.rho_kgpm3, 0.05
    position = np.array([-40.0, 5.0, 2.0])
    table = linear_table(lambda r: np.broadcast_to(np.array(wake_T), r.shape), position, V, condition.mach)
    out, inside = runtime_increments(tornado_lattice, table, position, (0.0, theta, 0.0), (0, 0, 0), V, rho)
    assert inside
    # the receiver at pitch theta in the stream -V x_T flies at alpha = theta; the wake turns the onset
    onset = attitude_dcm(0.0, theta, 0.0, 1)[0] @ (np.array([-V, 0.0, 0.0]) + np.array(wake_T))
    d_alpha = math.atan2(-onset[2], -onset[0]) - theta
    d_beta = math.asin(-onset[1] / np.linalg.norm(onset))
    der = stability_derivatives(tornado.system, tornado.aircraft, theta)
    qS = condition.q_Pa * tornado.aircraft.S_ref_m2
    sums = np.array([der[f"{c}a"] * d_alpha + der[f"{c}b"] * d_beta for c in ("Cl", "Cm", "Cn")])
    want_M = body_moments(tornado, sums, theta, qS)
    got_M = np.array([out["dM_x"], out["dM_y"], out["dM_z"]])
    scale = np.max(np.abs(want_M))
    assert scale > 0
    assert np.allclose(got_M, want_M, rtol=0.02, atol=0.02 * scale), (got_M, want_M)
    want_CY = der["CYa"] * d_alpha + der["CYb"] * d_beta
    assert out["dC_Y"] == pytest.approx(want_CY, rel=0.02, abs=0.02 * abs(der["CYb"] * d_beta) + 1e-9)
    want_CL = der["CLa"] * d_alpha + der["CLb"] * d_beta
    lift = -(stability_axes(theta) @ np.array([out["dF_x"], out["dF_y"], out["dF_z"]]))[2] / qS
    # lift changes in second order with the sideslip: a bound of that order besides 2 %
    assert lift == pytest.approx(want_CL, rel=0.02, abs=0.02 * abs(der["CLa"] * d_alpha) + d_alpha**2 + d_beta**2)


@pytest.mark.parametrize("omega_T", [(0.004, 0.0, 0.0), (0.0, 0.003, 0.0), (0.0, 0.0, 0.003), (0.002, -0.002, 0.003)])
def test_a_solid_body_rotation_gives_minus_the_rate_derivatives(omega_T, condition, tornado, tornado_lattice):
    V, rho, theta = condition.V_mps, condition.rho_kgpm3, 0.05
    position = np.array([-40.0, 5.0, 2.0])
    omega_T = np.array(omega_T)
    table = linear_table(lambda r: np.cross(omega_T, r - position), position, V, condition.mach)
    L = attitude_dcm(0.0, theta, 0.0, 1)[0]
    omega_B = L @ omega_T
    ac = tornado.aircraft
    omega_s = stability_axes(theta) @ omega_B
    hat = omega_s * np.array([ac.b_ref_m, ac.c_ref_m, ac.b_ref_m]) / (2 * V)
    der = stability_derivatives(tornado.system, ac, theta)
    sums = np.array([sum(der[f"{c}{k}"] * h for k, h in zip("pqr", hat)) for c in ("Cl", "Cm", "Cn")])
    qS = condition.q_Pa * ac.S_ref_m2
    want_M = -body_moments(tornado, sums, theta, qS)
    for rate in (np.zeros(3), omega_B):  # at rest, and turning with the air: the same increment
        out, inside = runtime_increments(tornado_lattice, table, position, (0.0, theta, 0.0), rate, V, rho)
        assert inside
        got_M = np.array([out["dM_x"], out["dM_y"], out["dM_z"]])
        scale = np.max(np.abs(want_M))
        assert np.allclose(got_M, want_M, rtol=0.01, atol=0.01 * scale), (rate, got_M, want_M)


def test_far_from_the_wake_the_increments_vanish(tmp_path, condition, tornado_lattice):
    try:  # main moves the stand-in to aarwake.tanker.horseshoe
        from aarwake.tanker.horseshoe import horseshoe_table
    except ImportError:
        from aarwake.fmus.build import horseshoe_table

    table = horseshoe_table(
        tmp_path / "wide.npz",
        spacing_m=4.0,
        y_range_m=(-400.0, 400.0),
        z_range_m=(-40.0, 40.0),
        V_ref_mps=condition.V_mps,
    )
    table.meta.update(mach=tornado_lattice.mach, rho_kgpm3=condition.rho_kgpm3)
    size = []
    for y in (25.0, 60.0, 150.0, 350.0):
        out, inside = runtime_increments(
            tornado_lattice, table, (-45.0, y, 0.0), (0.0, 0.06, 0.0), (0, 0, 0), condition.V_mps, condition.rho_kgpm3
        )
        assert inside
        size.append(max(abs(out[k]) for k in ("dC_Y", "dC_Z", "dC_l", "dC_m", "dC_n")))
    assert all(a > b for a, b in zip(size, size[1:])), size
    assert size[-1] < 0.01 * size[0], size


def test_a_mirrored_state_mirrors_the_lateral_outputs(shipped, condition, tornado_lattice):
    position, (phi, theta, psi), (p, q, r) = STATES[1]
    a, _ = runtime_increments(
        tornado_lattice, shipped, position, (phi, theta, psi), (p, q, r), condition.V_mps, condition.rho_kgpm3
    )
    x, y, z = position
    b, _ = runtime_increments(
        tornado_lattice, shipped, (x, -y, z), (-phi, theta, -psi), (-p, q, -r), condition.V_mps, condition.rho_kgpm3
    )
    lateral = {"dF_y", "dM_x", "dM_z", "dC_Y", "dC_l", "dC_n", "dC_l_wing", "dC_l_tail", "dC_l_fin"}
    for name in LOADS_OUTPUTS:
        sign = -1.0 if name in lateral else 1.0
        scale = 1e-6 * max(abs(a[name]), abs(a["dF_z"]) if name.startswith("dF") or name.startswith("dM") else 1e-2)
        assert sign * b[name] == pytest.approx(a[name], abs=scale), name


# ---------------------------------------------------------------------- the FMU
class Slave:
    """An fmpy FMU2Slave of a loads (or single-point) FMU with a logger keeping (status, message)."""

    def __init__(self, fmu_path, name="loads", unzipped=None):
        self.md = read_model_description(str(fmu_path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.logs = []
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(
            lambda env, inst, status, cat, msg: self.logs.append((int(status), msg.decode()))
        )
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
        self.inputs = [v.name for v in self.md.modelVariables if v.causality == "input"]
        self.reals = [v.name for v in self.md.modelVariables if v.causality == "output" and v.type == "Real"]
        self.slave = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=unzipped or extract(str(fmu_path)),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )

    def start(self, inputs, **parameters):
        self.slave.instantiate(callbacks=self._callbacks, loggingOn=True)
        self.slave.setupExperiment(startTime=0.0)
        for name, value in parameters.items():
            if isinstance(value, str):
                self.slave.setString([self.vr[name]], [value])
            else:
                self.slave.setReal([self.vr[name]], [float(value)])
        self.slave.enterInitializationMode()
        self.set(inputs)
        self.slave.exitInitializationMode()
        return self

    def set(self, values):
        self.slave.setReal([self.vr[n] for n in self.inputs[: len(values)]], [float(v) for v in values])

    def outputs(self):
        values = self.slave.getReal([self.vr[n] for n in self.reals])
        return dict(zip(self.reals, values)), bool(self.slave.getBoolean([self.vr["in_table"]])[0])

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()


@pytest.fixture(scope="module")
def fmus(tmp_path_factory, shipped, pythonfmu_loads_fmu, pythonfmu_fmu):
    """The session's pythonfmu builds in the shipped table, and a work folder of this module's own."""
    return {
        "tornado": pythonfmu_loads_fmu("tornado"),
        "c130": pythonfmu_loads_fmu("c130"),
        "single_point": pythonfmu_fmu,
        "work": tmp_path_factory.mktemp("loads_fmu"),
    }


def test_model_description_is_valid_and_complete(fmus, shipped):
    for name in ("tornado", "c130"):
        assert validate_fmu(str(fmus[name])) == []
        md = read_model_description(str(fmus[name]))
        assert md.coSimulation.modelIdentifier == "AARWakeLoads"
        seen = [(v.name, v.causality, v.unit if v.type == "Real" else v.type) for v in md.modelVariables]
        assert seen == [(v.name, v.causality, v.unit if v.type == "Real" else v.type) for v in LOADS_VARIABLES]
        assert all(v.description for v in md.modelVariables)
        for v in md.modelVariables:
            if v.name in LOADS_OUTPUTS:  # the increments (not the distances, which are the single point's)
                assert "do not also apply the single-point wake" in v.description
        starts = {v.name: v.start for v in md.modelVariables}
        assert float(starts["rho"]) == 0.0 and float(starts["V_tanker"]) == 0.0  # 0 = from the table in use
        assert float(starts["p"]) == 0.0
    assert "Tornado" in read_model_description(str(fmus["tornado"])).description
    assert "Hercules" in read_model_description(str(fmus["c130"])).description


def test_outputs_equal_the_runtime_after_initialization_and_every_step(fmus, shipped, condition, tornado_lattice):
    (position, attitude, rate) = STATES[0]
    s = Slave(fmus["tornado"]).start([*position, *attitude, *rate])
    for k, (position, attitude, rate) in enumerate([STATES[0]] + STATES[1:]):
        if k:
            s.set([*position, *attitude, *rate])
            s.slave.doStep((k - 1) * STEP_S, STEP_S)
        out, inside = s.outputs()
        want, want_inside = runtime_increments(
            tornado_lattice, shipped, position, attitude, rate, condition.V_mps, condition.rho_kgpm3
        )
        assert inside == want_inside
        assert [out[n] for n in LOADS_OUTPUTS] == pytest.approx([want[n] for n in LOADS_OUTPUTS], rel=1e-12, abs=1e-12)
    s.close()


def test_two_receivers_and_the_single_point_fmu_run_side_by_side(fmus):
    a = Slave(fmus["tornado"], "a").start([-44.55, 10.0, 2.0, 0, 0.06, 0])
    b = Slave(fmus["tornado"], "b").start([-44.55, -10.0, 2.0, 0, 0.06, 0])
    c = Slave(fmus["c130"], "c").start([-80.0, 0.0, 6.0, 0, 0.05, 0])
    sp = Slave(fmus["single_point"], "sp").start([-44.55, 10.0, 2.0, 0, 0.06, 0])
    for k in range(3):
        for s in (a, b, c, sp):
            s.slave.doStep(k * STEP_S, STEP_S)
        oa, ob, oc = a.outputs()[0], b.outputs()[0], c.outputs()[0]
        assert oa["dC_l"] == pytest.approx(-ob["dC_l"], rel=1e-6) and oa["dC_Z"] == pytest.approx(ob["dC_Z"], rel=1e-6)
        assert oc["dC_l"] != oa["dC_l"] and math.isfinite(oc["dC_Z"])
        assert math.isfinite(sp.outputs()[0]["w_w"])
    for s in (a, b, c, sp):
        s.close()


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_a_non_finite_input_discards_the_step_and_keeps_the_outputs(fmus, bad):
    s = Slave(fmus["tornado"]).start([-44.55, 10.0, 2.0, 0, 0.06, 0])
    before, _ = s.outputs()
    s.set([-44.55, 10.0, 2.0, 0, 0.06, 0, 0, bad, 0])
    with pytest.raises(FMICallException, match="discard"):
        s.slave.doStep(0.0, STEP_S)
    assert s.outputs()[0] == before
    assert any(status == 2 and "non-finite input q" in m for status, m in s.logs), s.logs
    s.set([-44.55, 11.0, 2.0, 0, 0.06, 0, 0, 0, 0])  # it cannot go on (fmi2Terminated): a later step is refused
    with pytest.raises(FMICallException, match="discard"):
        s.slave.doStep(0.0, STEP_S)
    assert s.outputs()[0] == before
    s.close()


def test_partly_outside_the_grid_gives_finite_outputs_and_in_table_false(fmus, shipped):
    y_edge = shipped.bounds_m[1][1]
    s = Slave(fmus["tornado"]).start([-44.55, y_edge - 3.0, 2.0, 0, 0.06, 0])  # the starboard wing tip pokes out
    out, inside = s.outputs()
    assert not inside and all(math.isfinite(v) for v in out.values())
    assert sum("outside the table's grid" in m for _, m in s.logs) == 1
    s.set([-44.55, 0.0, 2.0, 0, 0.06, 0])
    s.slave.doStep(0.0, STEP_S)
    assert s.outputs()[1]
    s.close()


def test_the_distances_are_the_single_point_fmus_at_the_same_positions(fmus, shipped):
    """The loads FMU reports the CG's landmark distances, the single-point FMU's outputs of the same names,
    at every step of a path through both halves of the wake, its sheet, a tip and beyond the grid."""
    names = declared.LANDMARK_OUTPUTS
    single = {v.name: v for v in declared.SINGLE_POINT_VARIABLES}
    assert [v for v in LOADS_VARIABLES if v.name in names] == [single[n] for n in names]
    # appended (only the calculated parameters after them): the others' vrs stay
    assert [v.name for v in LOADS_VARIABLES if v.causality != "calculatedParameter"][-len(names) :] == list(names)
    tip, _, sheet = table_landmarks(shipped).at(-44.55)
    positions = [
        (-44.55, float(tip[1, 0]), float(tip[1, 1])),
        (-44.55, *map(float, sheet[40])),
        (-44.55, -float(tip[1, 0]) + 0.3, 2.0),
        (-44.55, shipped.bounds_m[1][1] + 5.0, 3.0),
    ] + [
        (x, y, z)
        for x, y, z in zip(np.linspace(-30.0, -120.0, 12), np.linspace(-25.0, 25.0, 12), np.linspace(-2.0, 6.0, 12))
    ]
    loads = Slave(fmus["tornado"], "loads").start([*positions[0], 0.0, 0.05, 0.0])
    sp = Slave(fmus["single_point"], "sp").start([*positions[0], 0.0, 0.05, 0.0])
    seen = []
    for k, position in enumerate(positions):
        if k:
            for s in (loads, sp):
                s.set([*position, 0.0, 0.05, 0.0])
                s.slave.doStep((k - 1) * STEP_S, STEP_S)
        a, b = loads.outputs()[0], sp.outputs()[0]
        assert [a[n] for n in names] == [b[n] for n in names], position
        seen.append([a[n] for n in names])
    seen = np.array(seen)
    assert seen[0, 0] < 1e-9 and seen[1, 2] < 1e-9 and np.all(seen[:, :3] >= 0.0)  # on the tip, on the sheet
    assert np.ptp(seen, axis=0).min() > 1.0  # the path moves through the wake: the distances change
    for s in (loads, sp):
        s.close()

    # computed at their first read after a step: read at every third step only, or with the increments
    # alone read in between, they are still those of the step's CG
    lazy = Slave(fmus["tornado"], "lazy").start([*positions[0], 0.0, 0.05, 0.0])
    increments = [lazy.vr[n] for n in LOADS_OUTPUTS]
    for k, position in enumerate(positions[1:], 1):
        lazy.set([*position, 0.0, 0.05, 0.0])
        lazy.slave.doStep((k - 1) * STEP_S, STEP_S)
        lazy.slave.getReal(increments)
        if k % 3 == 0:
            assert lazy.slave.getReal([lazy.vr[n] for n in names]) == seen[k].tolist(), position
    lazy.close()


FATAL_CASE = """
import json, sys
import fmpy
from fmpy import read_model_description
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
fmu, unzipped, case = sys.argv[1], sys.argv[2], json.loads(sys.argv[3])
md = read_model_description(fmu)
vr = {v.name: v.valueReference for v in md.modelVariables}
logs = []
callbacks = fmi2CallbackFunctions()
callbacks.logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: logs.append((status, msg.decode())))
callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="AARWakeLoads", instanceName="bad")
failed = "none"
try:
    slave.instantiate(callbacks=callbacks, loggingOn=True)
    slave.setupExperiment(startTime=0.0)
    for name, value in case.items():
        if isinstance(value, str):
            slave.setString([vr[name]], [value])
        else:
            slave.setReal([vr[name]], [float(value)])
    slave.enterInitializationMode()
    failed = "initialization"
    slave.exitInitializationMode()
    failed = "none"
except Exception:
    failed = failed if failed == "initialization" else "instantiation"
print(json.dumps({"failed": failed, "logs": logs}))
"""


def run_fatal_case(fmu_path, case, unzipped=None):
    """One failing start in a child process (after fmi2Fatal the process is unfit for more FMU calls)."""
    done = subprocess.run(
        [sys.executable, "-c", FATAL_CASE, str(fmu_path), str(unzipped or extract(str(fmu_path))), json.dumps(case)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    outcome = json.loads(done.stdout.strip().splitlines()[-1])
    assert not any("unknown error" in m for _, m in outcome["logs"]), outcome["logs"]
    return outcome


def test_a_bad_table_parameter_fails_initialization_naming_the_file(fmus):
    work = fmus["work"]
    corrupt = work / "corrupt.npz"
    corrupt.write_bytes(b"not an npz")
    for path, problem in ((work / "nowhere.npz", "no such file"), (corrupt, "not a readable .npz")):
        outcome = run_fatal_case(fmus["tornado"], {"table": str(path)})
        assert outcome["failed"] == "initialization"
        assert any(status >= 3 and str(path) in m and problem in m for status, m in outcome["logs"]), outcome["logs"]


def test_a_table_of_another_mach_number_fails_initialization(fmus, shipped):
    other = fmus["work"] / "other_mach.npz"
    from aarwake.files import save_table

    save_table(
        WakeTable(
            x_m=shipped.x_m,
            y_m=shipped.y_m,
            z_m=shipped.z_m,
            vel=shipped.vel,
            grad=shipped.grad,
            segments_m=shipped.segments_m,
            gamma_m=shipped.gamma_m,
            meta=dict(shipped.meta, mach=0.3),
        ),
        other,
    )
    outcome = run_fatal_case(fmus["tornado"], {"table": str(other)})
    assert outcome["failed"] == "initialization"
    assert any(str(other) in m and "Mach 0.3" in m for _, m in outcome["logs"]), outcome["logs"]


def test_a_broken_receiver_resource_fails_instantiation_naming_the_file(fmus):
    unzipped = Path(extract(str(fmus["tornado"])))
    resource = unzipped / "resources" / "receiver_lattice.npz"
    with zipfile.ZipFile(resource) as zf:  # a resource that lost an array
        kept = {name: zf.read(name) for name in zf.namelist() if name != "solve.npy"}
    with zipfile.ZipFile(resource, "w") as zf:
        for name, data in kept.items():
            zf.writestr(name, data)
    outcome = run_fatal_case(fmus["tornado"], {}, unzipped)
    assert outcome["failed"] == "instantiation"
    assert any(str(resource) in m and "missing array 'solve'" in m for _, m in outcome["logs"]), outcome["logs"]


@pytest.mark.slow
def test_build_fmu_command_line_builds_the_loads_fmu(tmp_path):
    out = tmp_path / "cli" / "AARWakeLoads.fmu"
    script = Path(__file__).resolve().parent.parent / "build_fmu.py"
    done = subprocess.run(
        [sys.executable, str(script), "--receiver", str(default_receiver_path()), "-o", str(out)],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    assert validate_fmu(str(out)) == []
    bad = subprocess.run(
        [sys.executable, str(script), "--receiver", str(tmp_path / "none.toml"), "-o", str(out)],
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 2 and "none.toml" in bad.stderr and "no such file" in bad.stderr


def test_aarwake_info_names_the_receiver_of_a_loads_fmu(fmus):
    from aarwake.cli import describe_fmu

    lines = describe_fmu(fmus["c130"])
    receiver = [line for line in lines if line.startswith("receiver")]
    assert receiver and "Hercules" in receiver[0] and "c130.toml, 142 panels" in receiver[0]
    assert any("fmpy.validate_fmu: no problems" in line for line in lines)


def test_rho_and_V_tanker_scale_the_loads_and_keep_the_coefficients(fmus, shipped):
    state = [-44.55, 12.0, 2.0, 0.02, 0.06, -0.01, 0.0, 0.0, 0.0]
    base = Slave(fmus["tornado"], "base").start(state)
    rho0 = shipped.meta["rho_kgpm3"]
    denser = Slave(fmus["tornado"], "denser").start(state, rho=2.0 * rho0)
    faster = Slave(fmus["tornado"], "faster").start(state, V_tanker=1.005 * shipped.V_ref_mps)
    a, b, c = base.outputs()[0], denser.outputs()[0], faster.outputs()[0]
    for name in ("dF_x", "dF_y", "dF_z", "dM_x", "dM_y", "dM_z"):
        assert b[name] == pytest.approx(2.0 * a[name], rel=1e-12)
        # the wake's velocities scale with V_tanker like the stream's: the loads with V^2
        assert c[name] == pytest.approx(1.005**2 * a[name], rel=1e-10)
    for name in ("dC_X", "dC_Y", "dC_Z", "dC_l", "dC_m", "dC_n", "dC_l_fin"):
        assert b[name] == pytest.approx(a[name], rel=1e-12, abs=1e-15)
        assert c[name] == pytest.approx(a[name], rel=1e-10, abs=1e-15)
    assert not any("is not the table's V_ref" in m for _, m in faster.logs)
    far = Slave(fmus["tornado"], "far").start(state, V_tanker=1.1 * shipped.V_ref_mps)
    assert any(status == 1 and "is not the table's V_ref" in m for status, m in far.logs), far.logs
    for s in (base, denser, faster, far):
        s.close()


def test_the_fmu_embeds_the_runtime_verbatim_and_its_slave_module_is_its_own(fmus):
    import ast

    from aarwake.fmus.build import runtime_modules

    with zipfile.ZipFile(fmus["tornado"]) as zf:
        assert zf.read("resources/slavemodule.txt").decode().strip() == "aarwake_loads_slave"
        for module in runtime_modules():
            embedded = zf.read(f"resources/aarwake_fmu_runtime/{module.name}")
            assert embedded == module.read_bytes()
            tree = ast.parse(embedded)
            imported = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
            imported |= {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
            assert not imported & {"numba", "aarwake", "scipy", "pythonfmu"}, (module.name, imported)
        assert {"resources/receiver_lattice.npz", "resources/wake_table.npz"} <= set(zf.namelist())


@pytest.mark.slow
def test_demo_with_a_receiver_flies_the_loads_fmu_beside_the_single_point_prediction(tmp_path, monkeypatch, capsys):
    """``aarwake demo --receiver``: the loads FMU's dC_l along the traverse, equal to the package's loads
    model, printed beside the single-point model's prediction, and a plot."""
    from aarwake.cli import main
    from aarwake.receiver.loads_check import single_point_increments

    monkeypatch.chdir(tmp_path)
    assert main(["demo", "--receiver", str(default_receiver_path()), "--points", "5", "-o", "build/loads.png"]) == 0
    text = capsys.readouterr().out
    assert (tmp_path / "build" / "loads.png").stat().st_size > 10_000
    rows = [line.split() for line in text.splitlines() if re.match(r"^\s*-?\d+\.\d+\s+-?\d", line)]
    assert len(rows) == 5
    table = load_table(default_table_path())
    y = np.array([float(r[0]) for r in rows])
    positions = np.column_stack((np.full(5, -table.span_m), y, np.full(5, 0.1 * table.span_m)))
    predicted = single_point_increments(table, default_receiver_path(), positions)["dC_l"]
    assert np.allclose([float(r[2]) for r in rows], predicted, atol=1e-5)  # printed to 5 decimals
    assert "more than the note's 0.001 at" in text
