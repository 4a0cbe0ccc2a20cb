"""The co-simulation master: JSBSim and one wake FMU stepped together, then the CSV and the plots.

:func:`fly` runs one flight and returns a :class:`Flight` (the time history, one row per step);
:func:`write_outputs` writes ``flight.csv`` and the PNGs atomically. Every argument is checked
before anything runs or is written (FlyError, one line). Per step k, at t_k = k dt:

1. the receiver's state relative to the tanker is read from JSBSim (:class:`TankerFrame`);
2. the coupling steps its FMU from t_k with that state and hands the outputs to JSBSim
   (wind and wake rates, or external force and moment);
3. the autopilot sets the controls (or, once it has let go, the trim controls);
4. JSBSim integrates one step of dt (the same rate as the FMU's communication step).

Row k of the history holds the state at t_k and what acted over [t_k, t_k + dt].
"""

from __future__ import annotations

import csv
import io
import math
import tempfile
import time
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import FlyError
from .jsbsim_model import CONTROL_PROPERTIES, FT_M, JSBSimAircraft, receiver
from .coupling import LoadsCoupling, NoWake, SinglePointCoupling, TankerFrame
from .autopilot import StationKeeper
from .scenarios import make_scenario

__all__ = [
    "MODELS",
    "Flight",
    "fly",
    "write_outputs",
    "summary",
    "realtime_factors",
    "single_point_fmu",
    "loads_fmu",
    "LOADS_FMU_KINDS",
    "native_build_possible",
    "native_loads_fmu_is_current",
]

MODELS = ("none", "single-point", "loads")
STATE_COLUMNS = (
    "t_s",
    "x_m",
    "y_m",
    "z_m",
    "phi_deg",
    "theta_deg",
    "psi_deg",
    "p_degps",
    "q_degps",
    "r_degps",
    "pdot_degps2",
    "rdot_degps2",
    "alpha_deg",
    "beta_deg",
    "vt_mps",
    "qbar_Pa",
    "altitude_m",
    "aileron_cmd",
    "elevator_cmd",
    "rudder_cmd",
    "throttle_cmd",
    "autopilot_on",
    "in_table",
)
D = 180.0 / math.pi
PSF_PA = 47.88025898033584  # Pa per lbf/ft^2


@dataclass
class Flight:
    """One flight's history (``columns``: names with units; ``rows``: one tuple of floats per step)."""

    aircraft: str
    model: str
    scenario: str
    start_T_m: tuple
    rate_hz: float
    columns: tuple
    rows: list = field(default_factory=list)
    table_path: str = ""
    #: the wake FMU flown ("" for the no-wake baseline)
    fmu_path: str = ""
    #: JSBSim's (Ixx, Iyy, Izz, Ixz) at the start, kg m^2 (Ixz: the inertia matrix's x-z entry)
    inertia_kgm2: tuple = ()
    #: wall-clock seconds: 'setup' (table, FMU, JSBSim load and trim) and 'loop' (the steps); measured, for benchmarks
    timing_s: dict = field(default_factory=dict)

    def column(self, name):
        k = self.columns.index(name)
        return [row[k] for row in self.rows]

    def csv_text(self):
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.columns)
        for row in self.rows:
            w.writerow([repr(float(v)) for v in row])
        return buf.getvalue()


def single_point_fmu(table_path, fmu_path=None):
    """The single-point FMU for ``table_path``: ``fmu_path`` (default build/AARWake.fmu), built if it is
    missing or was built from another table."""
    from ..fmus.build import SLAVE_MODULE, build_fmu, default_fmu_path, fmu_is_current

    fmu_path = Path(fmu_path or default_fmu_path())
    if not fmu_is_current(fmu_path, table_path, slave_module=SLAVE_MODULE):
        build_fmu(table_path, fmu_path)
    return fmu_path


#: which receiver-loads FMU ``--model loads`` builds when no ``--loads-fmu`` is given: the native (C) one
#: where a C compiler is found ("auto"), or the one named
LOADS_FMU_KINDS = ("auto", "native", "pythonfmu")


def loads_fmu(spec, table_path, fmu_path=None, kind="auto"):
    """The receiver-loads FMU for ``spec``: ``fmu_path`` if given (any FMU with the AARWakeLoads
    variables of CONVENTIONS.md, FMI 2.0 or 3.0), else one built from the receiver's geometry, reused
    while current: ``kind`` "native" (build/AARWakeLoadsNative_<name>.fmu, :mod:`aarwake.fmus.native_loads`),
    "pythonfmu" (build/AARWakeLoads_<name>.fmu, :mod:`aarwake.fmus.loads`) or "auto" (native where a
    C compiler is found, else pythonfmu)."""
    geometry = spec.geometry_path()
    if geometry is None or not geometry.is_file():
        raise FlyError(
            f"--model loads needs a lattice geometry file for {spec.name}, and aarwake has none "
            f"(aarwake/aircraft/); write one (docs/other_aircraft.md) or use --model single-point"
        )
    if fmu_path is not None:
        if not Path(fmu_path).is_file():
            raise FlyError(
                f"the loads FMU {fmu_path} does not exist; build it with 'python build_fmu.py "
                f"[--native] --receiver {geometry}'"
            )
        return Path(fmu_path)
    if kind not in LOADS_FMU_KINDS:
        raise FlyError(f"unknown loads FMU kind {kind!r}; available: {', '.join(LOADS_FMU_KINDS)}")
    if kind == "auto":
        kind = "native" if native_build_possible() else "pythonfmu"
    if kind == "native":
        from ..fmus.native_loads import build_native_loads_fmu

        path = Path("build") / f"AARWakeLoadsNative_{spec.name}.fmu"
        if not native_loads_fmu_is_current(path, table_path, geometry):
            build_native_loads_fmu(geometry, table_path, path)
        return path
    from ..fmus.build import fmu_is_current
    from ..fmus.loads import LOADS_SLAVE_MODULE, build_loads_fmu

    path = Path("build") / f"AARWakeLoads_{spec.name}.fmu"
    if not fmu_is_current(path, table_path, geometry, LOADS_SLAVE_MODULE):
        build_loads_fmu(geometry, table_path, path)
    return path


def native_build_possible() -> bool:
    """Whether a native FMU can be built here: a C compiler (``$CC`` or ``cc``) is found."""
    from ..errors import FmuBuildError
    from ..fmus.cbuild import compiler_command

    try:
        compiler_command()
    except FmuBuildError:
        return False
    return True


#: the modules a native loads FMU's content comes from besides its C sources: a change to any makes it stale
_NATIVE_BUILDERS = (
    "fmus/native.py",
    "fmus/native_loads.py",
    "fmus/awl.py",
    "fmus/awt.py",
    "runtime/variables.py",
    "receiver/loads_model.py",
)


def native_loads_fmu_is_current(fmu_path, table_path, geometry_path) -> bool:
    """Whether the native loads FMU at ``fmu_path`` is what a build now would make (so that a flight may
    use it instead of building it again): it exists, is newer than the table, the geometry file, its C
    sources and the modules that write it, and embeds a table and a receiver of those file names.

    The native FMU carries no build record (its GUID digests its content, which would take the build
    itself to recompute): the dates and names are the check, as make's."""
    from fmpy import read_model_description

    from ..fmus.native import GENERATED_HEADER, native_sources

    fmu_path = Path(fmu_path)
    package = Path(__file__).resolve().parent.parent
    sources = [Path(table_path), Path(geometry_path), *native_sources("loads", 2)]
    sources += [package / name for name in _NATIVE_BUILDERS]
    try:
        built = fmu_path.stat().st_mtime
        if any(built < source.stat().st_mtime for source in sources):
            return False
        with zipfile.ZipFile(fmu_path) as zf:
            header = zf.read(f"sources/{GENERATED_HEADER}").decode()
        description = read_model_description(str(fmu_path)).description or ""
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return False
    return f'"{Path(table_path).name}"' in header and f"{Path(geometry_path).name}, " in description


def fly(
    aircraft="f16",
    model="single-point",
    scenario="station",
    position_T_m=None,
    duration_s=None,
    rate_hz=120.0,
    table_path=None,
    fmu_path=None,
    loads_fmu_path=None,
    hold_s=None,
    loads_kind="auto",
    progress=False,
    coupling_options=None,
):
    """Fly one scenario; returns a :class:`Flight`. Nothing is written (see :func:`write_outputs`).

    ``loads_kind``: which loads FMU ``model="loads"`` builds without ``loads_fmu_path`` (:func:`loads_fmu`)."""
    from ..runtime.table import load_table
    from ..shipped import default_table_path

    t_start = time.perf_counter()
    spec = receiver(aircraft)
    if model not in MODELS:
        raise FlyError(f"unknown model {model!r}; available: {', '.join(MODELS)}")
    if not (rate_hz > 0 and math.isfinite(rate_hz)):
        raise FlyError(f"--rate must be a positive number of steps per second, got {rate_hz:g}")
    table_path = Path(table_path or default_table_path())
    table = load_table(table_path)
    sc = make_scenario(scenario, table, position_T_m, duration_s, hold_s)
    V_T = table.V_ref_mps
    if model == "loads":
        fmu = loads_fmu(spec, table_path, loads_fmu_path, loads_kind)
    elif model == "single-point":
        fmu = single_point_fmu(table_path, fmu_path)
    x0, y0, z0 = sc.start_T_m
    altitude_m = float(table.meta["altitude_m"]) - z0
    dt = 1.0 / rate_hz
    n_steps = int(round(sc.duration_s * rate_hz))
    with tempfile.TemporaryDirectory(prefix="aarwake_fly_") as work:
        ac = JSBSimAircraft(spec, work, altitude_m, V_T, rate_hz)
        fdm = ac.fdm
        if model == "none":
            coupling = NoWake()
        elif model == "single-point":
            coupling = SinglePointCoupling(fmu, V_T, **(coupling_options or {}))
        else:
            coupling = LoadsCoupling(fmu, V_T, float(table.meta["rho_kgpm3"]))
        frame = TankerFrame.at_start(fdm, sc.start_T_m, V_T)
        pilot = StationKeeper(ac.trim_controls, fdm["attitude/theta-rad"], spec.gains)
        trim_cmd = tuple(ac.trim_controls[name] for name in CONTROL_PROPERTIES)
        cols = STATE_COLUMNS + coupling.columns
        flight = Flight(
            aircraft,
            model,
            scenario,
            sc.start_T_m,
            rate_hz,
            cols,
            table_path=str(table_path),
            inertia_kgm2=ac.inertia_kgm2,
            fmu_path="" if model == "none" else str(fmu),
        )
        bar = None
        if progress and n_steps > 1200:
            from tqdm import tqdm

            bar = tqdm(total=n_steps, unit="step", desc=f"fly {aircraft} {model} {scenario}", leave=False)
        try:
            # the FMU starts from the state of the first step (its table is loaded here, in the set-up)
            coupling.start(frame.relative(fdm, 0.0), _body_rates(fdm))
            t_loop = time.perf_counter()
            for k in range(n_steps):
                t = k * dt
                rel = frame.relative(fdm, t)
                rates = _body_rates(fdm)
                wake, inside = coupling.step(ac, t, dt, rel, rates)
                target = sc.target(t)
                if target is None:
                    cmd = trim_cmd
                else:
                    cmd = pilot.command(target, rel, rates, dt)
                ac.set_controls(*cmd)
                if not fdm.run():
                    raise FlyError(f"JSBSim stopped at t = {t:.3f} s")
                # pdot is the acceleration of the step just taken, from the state at t_k
                flight.rows.append(
                    (
                        t,
                        rel[0],
                        rel[1],
                        rel[2],
                        rel[3] * D,
                        rel[4] * D,
                        rel[5] * D,
                        rates[0] * D,
                        rates[1] * D,
                        rates[2] * D,
                        fdm["accelerations/pdot-rad_sec2"] * D,
                        fdm["accelerations/rdot-rad_sec2"] * D,
                        fdm["aero/alpha-deg"],
                        fdm["aero/beta-deg"],
                        fdm["velocities/vt-fps"] * FT_M,
                        fdm["aero/qbar-psf"] * PSF_PA,
                        fdm["position/h-sl-ft"] * FT_M,
                        *cmd,
                        float(target is not None),
                        float(inside),
                        *wake,
                    )
                )
                if bar is not None and k % 120 == 0:
                    bar.update(min(120, n_steps - bar.n))
            flight.timing_s = {"setup": t_loop - t_start, "loop": time.perf_counter() - t_loop}
        finally:
            if bar is not None:
                bar.close()
            coupling.close()
            del fdm, ac
    return flight


def _body_rates(fdm):
    """JSBSim's body rates (p, q, r), rad/s."""
    return fdm["velocities/p-rad_sec"], fdm["velocities/q-rad_sec"], fdm["velocities/r-rad_sec"]


def write_outputs(flight, out_dir, plots=True):
    """Write ``flight.csv`` and (``plots``) ``flight_history.png`` and ``flight_oyz.png`` into ``out_dir``,
    each atomically; returns the paths."""
    from ..files import atomic_output

    out = Path(out_dir)
    paths = [out / "flight.csv"]
    text = flight.csv_text().encode()
    if plots:
        from .plots import plot_history, plot_trajectory

        paths.append(plot_history(flight, out / "flight_history.png"))
        paths.append(plot_trajectory(flight, out / "flight_oyz.png"))
    with atomic_output(paths[0]) as fh:
        fh.write(text)
    return paths


def summary(flight):
    """The key figures of a flight (computed from its history): a dict with units in the keys."""
    phi = flight.column("phi_deg")
    y = flight.column("y_m")
    z = flight.column("z_m")
    p = flight.column("p_degps")
    k_bank = max(range(len(phi)), key=lambda k: abs(phi[k]))
    k_p = max(range(len(p)), key=lambda k: abs(p[k]))
    return {
        "duration_s": len(flight.rows) / flight.rate_hz,
        "peak_bank_deg": phi[k_bank],
        "peak_bank_t_s": flight.rows[k_bank][0],
        "peak_roll_rate_degps": p[k_p],
        "lateral_displacement_m": y[-1] - y[0],
        "max_lateral_excursion_m": max(abs(v - y[0]) for v in y),
        "vertical_displacement_m": z[-1] - z[0],
        "end_T_m": (flight.rows[-1][1], y[-1], z[-1]),
        "left_table": 0.0 in flight.column("in_table"),
    }


def realtime_factors(flight, run_wall_s=None):
    """Simulated time over wall time: ``loop`` (the steps alone) and ``run`` (``run_wall_s``, the wall
    time of the whole run, e.g. a command's from its start to its last file; default :func:`fly`'s
    set-up and loop). Above 1 the flight runs faster than real time."""
    simulated_s = len(flight.rows) / flight.rate_hz
    timing = flight.timing_s
    run_s = timing["setup"] + timing["loop"] if run_wall_s is None else run_wall_s
    return {
        "simulated_s": simulated_s,
        "loop_s": timing["loop"],
        "run_s": run_s,
        "loop": simulated_s / timing["loop"],
        "run": simulated_s / run_s,
    }
