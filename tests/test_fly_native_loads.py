"""aarwake fly with the native (C) loads FMU against the pythonfmu one: the same flights.

Each receiver (F-16, A320) flies the release near the starboard tip vortex (2 s at 120 Hz, the
autopilot letting go after 1 s: rolling, yawing, every column of the history moving) with the
pythonfmu AARWakeLoads FMU, the native AARWakeLoadsNative in FMI 2.0 and in FMI 3.0. Every column
of the histories agrees within the parity rule, max(4 ulp, 1e-12 of the column's largest |value|);
the two native builds fly identically. On the centreline (station keeping) the lateral loads are
a cancellation (dM_x tens of N m from terms of 1e4), so there the FMUs' outputs are compared open
loop along the pythonfmu flight's trajectory at the loads' declared scales (q S_ref, q S_ref b_ref).
Also: fly's choice of the loads FMU and its reuse. Skipped without jsbsim.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

pytest.importorskip("jsbsim")

from aarwake.fly import fly  # noqa: E402
from aarwake.fly.coupling import LOADS_OUTPUTS, WakeFMU  # noqa: E402
from aarwake.fly.jsbsim_model import receiver  # noqa: E402
from aarwake.fly.master import LOADS_FMU_KINDS, loads_fmu, native_build_possible, native_loads_fmu_is_current  # noqa: E402
from aarwake.fmus.loads import build_loads_fmu  # noqa: E402
from aarwake.fmus.native_loads import build_native_loads_fmu  # noqa: E402
from aarwake.lattice import load_aircraft  # noqa: E402
from aarwake.runtime import variables as declared  # noqa: E402
from aarwake.runtime.table import load_table  # noqa: E402
from aarwake.shipped import default_table_path  # noqa: E402

pytestmark = pytest.mark.skipif(not native_build_possible(), reason="no C compiler for the native loads FMU")

#: the history's columns the flight computes in degrees, and what the FMU takes them in (rad, rad/s)
POSE_COLUMNS = ("x_m", "y_m", "z_m", "phi_deg", "theta_deg", "psi_deg", "p_degps", "q_degps", "r_degps")


@pytest.fixture(scope="module", params=["f16", "A320"])
def fmus(request, tmp_path_factory):
    """(aircraft, {"pythonfmu", "native2", "native3": FMU path}) built for the receiver in the shipped table."""
    aircraft = request.param
    geometry, table = receiver(aircraft).geometry_path(), default_table_path()
    work = tmp_path_factory.mktemp(f"loads_{aircraft}")
    return aircraft, {
        "pythonfmu": build_loads_fmu(geometry, table, work / "AARWakeLoads.fmu"),
        "native2": build_native_loads_fmu(geometry, table, work / "AARWakeLoadsNative.fmu"),
        "native3": build_native_loads_fmu(geometry, table, work / "fmi3" / "AARWakeLoadsNative.fmu", fmi_version=3),
    }


def largest_differences(got, ref):
    """Column name -> (largest |got - ref|, allowed = max(4 ulp, 1e-12 of the column's largest |ref|))."""
    a, b = np.array(got.rows), np.array(ref.rows)
    out = {}
    for j, name in enumerate(ref.columns):
        scale = float(np.max(np.abs(b[:, j])))
        out[name] = (float(np.max(np.abs(a[:, j] - b[:, j]))), max(4.0 * math.ulp(scale), 1e-12 * scale))
    return out


@pytest.mark.slow
def test_the_native_loads_fmu_flies_the_release_as_the_pythonfmu_one(fmus):
    aircraft, paths = fmus
    flights = {kind: fly(aircraft, "loads", "release", duration_s=2.0, loads_fmu_path=p) for kind, p in paths.items()}
    ref = flights["pythonfmu"]
    assert np.ptp(ref.column("phi_deg")) > 0.01 and np.ptp(ref.column("dM_x_Nm")) > 1.0  # something happened
    for kind in ("native2", "native3"):
        assert flights[kind].columns == ref.columns
        beyond = {n: d for n, d in largest_differences(flights[kind], ref).items() if not d[0] <= d[1]}
        assert not beyond, (kind, beyond)
    assert flights["native3"].rows == flights["native2"].rows  # one model source, two glues


@pytest.mark.slow
def test_on_the_centreline_the_fmus_agree_open_loop_along_the_same_trajectory(fmus):
    aircraft, paths = fmus
    table = load_table(default_table_path())
    ref = fly(aircraft, "loads", "station", duration_s=1.0, loads_fmu_path=paths["pythonfmu"])
    k = [ref.columns.index(n) for n in POSE_COLUMNS]
    to_si = [1.0, 1.0, 1.0] + [math.pi / 180.0] * 6
    poses = [[row[j] * c for j, c in zip(k, to_si)] for row in ref.rows]
    start = {"V_tanker": table.V_ref_mps, "rho": float(table.meta["rho_kgpm3"])}
    inputs = declared.names(declared.LOADS_VARIABLES, "input")
    got = {}
    for kind in ("pythonfmu", "native2"):
        fmu = WakeFMU(paths[kind], inputs, LOADS_OUTPUTS, start, instance=f"open_loop_{kind}")
        try:
            got[kind] = [fmu.step(n / ref.rate_hz, 1.0 / ref.rate_hz, pose)[0] for n, pose in enumerate(poses)]
        finally:
            fmu.close()
    ac = load_aircraft(receiver(aircraft).geometry_path())
    qS = 0.5 * start["rho"] * table.V_ref_mps**2 * ac.S_ref_m2
    variables = [v for v in declared.LOADS_VARIABLES if v.name in LOADS_OUTPUTS]
    order = [LOADS_OUTPUTS.index(v.name) for v in variables]

    def beyond(got_rows, ref_rows):
        report = declared.parity_report(
            variables,
            [[row[i] for i in order] for row in got_rows],
            [[row[i] for i in order] for row in ref_rows],
            table.V_ref_mps,
            table.span_m,
            qS,
            ac.b_ref_m,
        )
        return {name: r for name, r in report.items() if not r[1] <= 1.0}

    # the replay is the flight (its poses through degrees and back: ulps apart), then native = pythonfmu
    assert not beyond(got["pythonfmu"], [row[-len(LOADS_OUTPUTS) :] for row in ref.rows])
    assert not beyond(got["native2"], got["pythonfmu"])


@pytest.mark.slow
def test_fly_builds_the_native_loads_fmu_and_reuses_it(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    spec, table = receiver("f16"), default_table_path()
    assert LOADS_FMU_KINDS[0] == "auto"
    path = loads_fmu(spec, table)
    assert path.resolve() == tmp_path / "build" / "AARWakeLoadsNative_f16.fmu"
    assert native_loads_fmu_is_current(path, table, spec.geometry_path())
    built = path.stat().st_mtime_ns
    assert loads_fmu(spec, table, kind="native") == path and path.stat().st_mtime_ns == built  # reused
    assert not native_loads_fmu_is_current(path, table, receiver("A320").geometry_path())  # another receiver
    os.utime(path, (0, 0))  # older than its sources (1970): stale
    assert not native_loads_fmu_is_current(path, table, spec.geometry_path())
