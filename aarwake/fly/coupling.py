"""Axes and couplings: the receiver's state relative to the tanker, and how a wake FMU's outputs enter JSBSim.

Axes (docs/fly.md): the tanker flies north, straight and level, at the table's airspeed and
altitude, so the local north-east-down axes at the receiver are the tanker axes T (x forward,
y starboard, z down) up to the Earth's curvature over the distance flown (under 1e-6 rad for
the runs here). Receiver body axes R are JSBSim's body axes. The receiver's attitude relative
to T is JSBSim's (psi, theta, phi), psi wrapped to (-pi, pi].

Couplings, chosen by ``--model``:

- :class:`NoWake`: nothing (the baseline);
- :class:`SinglePointCoupling`: the single-point FMU's wake velocity in tanker axes becomes
  JSBSim's wind (NED, velocity of the air; with the tanker heading north the components map
  one to one), its equivalent rates go to the aircraft's aerodynamics through the working
  copy's rate properties (:mod:`aarwake.fly.jsbsim_model`);
- :class:`LoadsCoupling`: the receiver-loads FMU's dF, dM (body axes, about the CG) become
  JSBSim external reactions; no wind, no rates (the loads already contain the whole wake).

Each coupling's ``step(state)`` is called with the state at the start of a step, before JSBSim
integrates it: the FMU's outputs then act over the step whose start they describe.
"""

from __future__ import annotations

import math
import shutil
from dataclasses import dataclass

from ..errors import FlyError
from ..runtime.variables import LANDMARK_OUTPUTS, LOADS_VARIABLES, SINGLE_POINT_VARIABLES, names
from .jsbsim_model import FT_M

__all__ = [
    "TANKER_HEADING_DEG",
    "wind_NED_from_tanker",
    "TankerFrame",
    "WakeFMU",
    "NoWake",
    "SinglePointCoupling",
    "LoadsCoupling",
    "LOADS_OUTPUTS",
]

#: the tanker's true heading: north, so NED axes are tanker axes (and no Coriolis drift on the equator)
TANKER_HEADING_DEG = 0.0
#: the loads FMU's outputs a flight uses: the force and moment increments JSBSim applies, and dC_l for the record
LOADS_OUTPUTS = ("dF_x", "dF_y", "dF_z", "dM_x", "dM_y", "dM_z", "dC_l")
#: a declared unit as the suffix of a history column's name (the unit "1" has none)
_COLUMN_SUFFIX = {"m/s": "_mps", "rad/s": "_radps", "N": "_N", "N.m": "_Nm", "1": ""}


def _columns(variables, wanted):
    """The history's column names (name and unit) of the declared ``variables`` named ``wanted``, in that order."""
    unit = {v.name: v.unit for v in variables}
    return tuple(name + _COLUMN_SUFFIX[unit[name]] for name in wanted)


#: the tanker's heading in radians (the default of wind_NED_from_tanker)
_TANKER_HEADING_RAD = math.radians(TANKER_HEADING_DEG)


def wind_NED_from_tanker(u_wT, v_wT, w_wT, heading_rad=_TANKER_HEADING_RAD):
    """The wake velocity (tanker axes, m/s) as a wind (NED, m/s): a rotation by the tanker's heading
    about the common down axis (the tanker is level: its z axis is local down)."""
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    return c * u_wT - s * v_wT, s * u_wT + c * v_wT, w_wT


def _wrap(angle_rad):
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


@dataclass
class TankerFrame:
    """Where the tanker is: it started with the receiver's CG at ``start_T_m`` in tanker axes and flies
    north at ``speed_mps`` at a constant altitude. ``relative(fdm, t)`` -> (x, y, z, phi, theta, psi)."""

    start_T_m: tuple
    speed_mps: float
    lat0_rad: float = 0.0
    lon0_rad: float = 0.0
    radius0_m: float = 0.0
    h0_m: float = 0.0

    @classmethod
    def at_start(cls, fdm, start_T_m, speed_mps):
        return cls(
            tuple(float(v) for v in start_T_m),
            float(speed_mps),
            fdm["position/lat-gc-rad"],
            fdm["position/long-gc-rad"],
            fdm["position/radius-to-vehicle-ft"] * FT_M,
            fdm["position/h-sl-ft"] * FT_M,
        )

    def relative(self, fdm, t_s):
        x0, y0, z0 = self.start_T_m
        r0 = self.radius0_m
        # the tanker flies z0 above the receiver's start, at its own radius: its arc at r0 is shorter
        tanker_north_m = self.speed_mps * t_s * r0 / (r0 + z0)
        north = (fdm["position/lat-gc-rad"] - self.lat0_rad) * r0
        east = (fdm["position/long-gc-rad"] - self.lon0_rad) * r0 * math.cos(self.lat0_rad)
        up = fdm["position/h-sl-ft"] * FT_M - self.h0_m
        return (
            x0 + north - tanker_north_m,
            y0 + east,
            z0 - up,
            fdm["attitude/phi-rad"],
            fdm["attitude/theta-rad"],
            _wrap(fdm["attitude/psi-rad"] - math.radians(TANKER_HEADING_DEG)),
        )


class WakeFMU:
    """One wake FMU (the single-point or the loads FMU, FMI 2.0 or 3.0) through fmpy, stepped by hand."""

    def __init__(self, fmu_path, inputs, real_outputs, start_values=None, instance="aarwake_fly"):
        from fmpy import extract, read_model_description

        try:  # the installed pythonfmu first: else the FMU's slave imports its own copy, and a later build
            import pythonfmu  # noqa: F401 - in this process (aarwake.fmus.build) would find no binaries
        except ImportError:
            pass

        md = read_model_description(str(fmu_path))
        vr = {v.name: v.valueReference for v in md.modelVariables}
        missing = [n for n in (*inputs, *real_outputs, "in_table") if n not in vr]
        if missing:
            raise FlyError(
                f"the FMU {fmu_path} has no variable(s) {', '.join(missing)}; rebuild it (aarwake build-fmu)"
            )
        self.fmi3 = md.fmiVersion.startswith("3")
        if self.fmi3:
            from fmpy.fmi3 import FMU3Slave as Slave
        else:
            from fmpy.fmi2 import FMU2Slave as Slave
        self._unzip = extract(str(fmu_path))
        self._fmu = Slave(
            guid=md.guid,
            unzipDirectory=self._unzip,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=instance,
        )
        self._in = [vr[n] for n in inputs]
        self._out = [vr[n] for n in real_outputs]
        self._in_table = [vr["in_table"]]
        self.output_names = tuple(real_outputs)
        self._fmu.instantiate()
        if self.fmi3:
            self._fmu.enterInitializationMode(startTime=0.0)
            self._set_reals = self._fmu.setFloat64
        else:
            self._fmu.setupExperiment(startTime=0.0)
            self._fmu.enterInitializationMode()
            self._set_reals = self._fmu.setReal
        for name, value in (start_values or {}).items():
            self._set_reals([vr[name]], [float(value)])
        self._started = False

    def start(self, values):
        """Set the initial inputs and leave initialization mode (the FMU loads its table and computes its
        outputs from them): part of a flight's set-up, before its first step."""
        self._set_reals(self._in, list(values))
        self._fmu.exitInitializationMode()
        self._started = True
        self._prepare()

    def step(self, t_s, dt_s, values):
        """Set the inputs, take one doStep from ``t_s`` over ``dt_s``; returns (outputs list, in_table).

        The first call starts the FMU with these inputs if :meth:`start` has not. The step calls the
        FMU's set, doStep and get functions (fmi2SetReal, fmi2DoStep, fmi2GetReal, fmi2GetBoolean, or
        FMI 3.0's Float64 and Boolean ones) through the ctypes functions fmpy loaded, with arrays made
        once: fmpy's per-call wrapper costs four times the FMU's own work (docs/fly.md). Any status
        other than OK or Warning stops the flight with a FlyError.
        """
        if not self._started:
            self.start(values)
        self._in_values[:] = values
        if (
            self._set(self._c, self._in_vr, self._n_in, self._in_values, *self._set_sizes) > 1
            or self._do(self._c, t_s, dt_s, 1, *self._do_flags) > 1
            or self._get(self._c, self._out_vr, self._n_out, self._out_values, *self._get_sizes) > 1
            or self._get_bool(self._c, self._in_table_vr, 1, self._in_table_value, *self._bool_sizes) > 1
        ):
            raise FlyError(
                f"the wake FMU refused a step at t = {t_s:.4f} s with inputs "
                f"{', '.join(f'{v:.6g}' for v in values)} (see its log above)"
            )
        return self._out_values[:], bool(self._in_table_value[0])

    def _prepare(self):
        import ctypes

        dll = self._fmu.dll
        self._n_in, self._n_out = len(self._in), len(self._out)
        self._in_vr = (ctypes.c_uint * self._n_in)(*self._in)
        self._in_values = (ctypes.c_double * self._n_in)()
        self._out_vr = (ctypes.c_uint * self._n_out)(*self._out)
        self._out_values = (ctypes.c_double * self._n_out)()
        self._in_table_vr = (ctypes.c_uint * 1)(*self._in_table)
        self._c = self._fmu.component
        if self.fmi3:
            self._set, self._do = dll.fmi3SetFloat64, dll.fmi3DoStep
            self._get, self._get_bool = dll.fmi3GetFloat64, dll.fmi3GetBoolean
            self._in_table_value = (ctypes.c_bool * 1)()
            # FMI 3.0's calls take the values' count after the array, and doStep four results back
            self._set_sizes, self._get_sizes = (self._n_in,), (self._n_out,)
            self._bool_sizes = (1,)
            self._do_results = (ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(), ctypes.c_double())
            self._do_flags = tuple(ctypes.byref(v) for v in self._do_results)
        else:
            self._set, self._do = dll.fmi2SetReal, dll.fmi2DoStep
            self._get, self._get_bool = dll.fmi2GetReal, dll.fmi2GetBoolean
            self._in_table_value = (ctypes.c_int * 1)()
            self._set_sizes = self._get_sizes = self._bool_sizes = self._do_flags = ()

    def close(self):
        try:
            if self._started:
                self._fmu.terminate()
            self._fmu.freeInstance()
        finally:
            shutil.rmtree(self._unzip, ignore_errors=True)


class NoWake:
    """The baseline: no wake."""

    name = "none"
    columns = ()

    def start(self, rel, rates):
        pass

    def step(self, aircraft, t_s, dt_s, rel, rates):
        return (), True

    def close(self):
        pass


class SinglePointCoupling:
    """Single point: wake velocity -> JSBSim wind (NED); equivalent rates -> the aerodynamics' rates.

    ``wind`` and ``rates`` switch the two parts (both on for ``--model single-point``; the roll
    acceleration check turns the rates off to see what they alone do)."""

    name = "single-point"
    #: the single-point FMU's wake outputs as declared: its Real outputs but the landmark distances
    OUTPUTS = tuple(n for n in names(SINGLE_POINT_VARIABLES, "output", "Real") if n not in LANDMARK_OUTPUTS)
    columns = _columns(SINGLE_POINT_VARIABLES, OUTPUTS)

    def __init__(self, fmu_path, V_tanker_mps, wind=True, rates=True):
        inputs = names(SINGLE_POINT_VARIABLES, "input")
        self.fmu = WakeFMU(fmu_path, inputs, self.OUTPUTS, {"V_tanker": V_tanker_mps})
        self.wind, self.rates = wind, rates

    def start(self, rel, rates):
        """Initialize the FMU with the flight's first state (set-up, not a step)."""
        self.fmu.start(rel)

    def step(self, aircraft, t_s, dt_s, rel, rates):
        out, inside = self.fmu.step(t_s, dt_s, rel)
        o = dict(zip(self.OUTPUTS, out))
        if self.wind:
            aircraft.set_wind_NED(*wind_NED_from_tanker(o["u_wT"], o["v_wT"], o["w_wT"]))
        if self.rates:
            aircraft.set_wake_rates(o["p_w"], o["p2_w"], o["q_w"], o["r_w"], o["r2_w"])
        return out, inside

    def close(self):
        self.fmu.close()


class LoadsCoupling:
    """Receiver loads: the loads FMU's dF (N) and dM (N m, about the CG), body axes -> external reactions."""

    name = "loads"
    OUTPUTS = LOADS_OUTPUTS
    columns = _columns(LOADS_VARIABLES, LOADS_OUTPUTS)

    def __init__(self, fmu_path, V_tanker_mps, rho_kgpm3):
        self.fmu = WakeFMU(
            fmu_path,
            names(LOADS_VARIABLES, "input"),
            self.OUTPUTS,
            {"V_tanker": V_tanker_mps, "rho": rho_kgpm3},
        )

    def start(self, rel, rates):
        """Initialize the FMU with the flight's first state (set-up, not a step)."""
        self.fmu.start((*rel, *rates))

    def step(self, aircraft, t_s, dt_s, rel, rates):
        out, inside = self.fmu.step(t_s, dt_s, (*rel, *rates))
        aircraft.set_body_loads(out[0:3], out[3:6])
        return out, inside

    def close(self):
        self.fmu.close()
