"""Regenerate a wake table: tanker lattice, free-wake roll-up, grid design, sampling, file.

``regenerate(tanker_path, out_path)`` is the one command behind the shipped table
``wake_tables/vc10_m0544_cl0335.npz``:

1. read the tanker file (planform, flight condition, ``[wake]`` and ``[grid]`` settings;
   a bad field stops here with an error naming it and the file, before anything is written),
   and estimate the run's time and memory from the settings (:func:`check_cost`): a run beyond
   :class:`CostLimits` (30 min, 8 GB by default) stops here too, naming the fields that drive it;
2. solve the wing on the lattice core (:func:`aarwake.tanker.model.solve_tanker`);
3. march the free wake (:func:`aarwake.tanker.rollup.march_wake`);
4. design a non-uniform tensor grid from the computed wake (:func:`design_grid`);
5. sample the induced velocity and its analytic gradient at every node with the kernel of
   docs/conventions.md summed over exactly the segments stored in the file (wing on-surface legs,
   marched wake, far-wake extension), divided by V_ref;
6. write the table atomically (:func:`aarwake.files.save_table`), every setting in meta.

The run is deterministic: no random numbers, and the kernel sums each point's segments in a
fixed order, so the same code, machine and software give the same file bit for bit; a
refactoring that reorders arithmetic, or another CPU or numpy/numba/LLVM build, agrees to
round-off (docs/tanker_wake.md). Velocities are stored in float32 (relative rounding 6e-8, far below the grid's
interpolation error); grid coordinates, segments and circulations in float64.

Compressibility: Prandtl-Glauert is applied in the wing's lifting-surface solution only. The
wake's field in the table is the plain (incompressible) kernel sum over the physical
segments, as the table contract says; far downstream the cross-flow obeys a 2-D Laplace
equation independent of Mach, and the Prandtl-Glauert stretching of x by 1/beta changes only
the field's streamwise variation near the wing, well upstream of the table's domain.

Its command line is ``aarwake regenerate`` (:mod:`aarwake.cli`).
"""

from __future__ import annotations

import copy
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit, prange

from .. import __version__
from ..kernel import segment_velocity_gradient
from ..lattice.system import SYSTEM_BYTES_PER_PANEL2
from .rollup import RolledUpWake, line_vortex_strengths, march_wake
from ..runtime.table import WakeTable
from ..shipped import default_table_path
from .model import (
    FLIGHT_FIELDS,
    PLANFORM_FIELDS,
    TANKER_TABLES,
    TankerError,
    TankerFile,
    TankerSolution,
    load_tanker,
    read_toml_document,
    solve_tanker,
    tanker_from_dict,
)
from ..shipped import default_tanker_path
from ..files import refuse_existing, save_table
from ..runtime.naming import table_file_name
from ..settings_check import check_keys
from .settings import GridSettings, WakeSettings, read_settings

__all__ = [
    "WakeSettings",
    "GridSettings",
    "read_settings",
    "CostLimits",
    "CostEstimate",
    "estimate_cost",
    "check_cost",
    "compute_wake",
    "design_grid",
    "sample_grid",
    "build_table",
    "regenerate",
    "accuracy_report",
    "min_distance_to_segments",
    "parse_overrides",
    "graded_axis",
    "default_roll_arm_m",
    "default_output_path",
    "override_schema",
    "announce_compilation",
]


# ---------------------------------------------------------------------------------- cost

#: Kernel rates measured by benchmarks/ on the project's two-core machine (docs/tanker_wake.md,
#: "Speed"): the grid's velocity + gradient on two threads (the kernel benchmark's 0.388 G
#: pairs/s), and the march's velocity on one thread with the general kernel (0.37 to 0.41 G
#: pairs/s, idle); the march goes through the row kernel (0.46 to 0.63 G pairs/s on one
#: thread), so the roll-up's estimate errs high, on the side of refusing.
GRID_PAIRS_PER_S = 0.39e9
MARCH_PAIRS_PER_S = 0.37e9
#: The tanker's lattice solve (influence matrices, the root finding for CL), seconds per
#: panel^2, and its LU factorisation's rate, flop/s: measured once on the same machine (load
#: average about 1) by solve_tanker at n_chord = 10 and 20 (600 and 1,200 panels: 1.0e-6 and
#: 0.72e-6 s per panel^2) and scipy.linalg.lu_factor of a 3,000 x 3,000 matrix (2/3 n^3 flops
#: in 0.55 s).
LATTICE_S_PER_PANEL2 = 1.0e-6
LU_FLOPS_PER_S = 30e9

#: Peak bytes held per item, counted from the arrays the code allocates (and checked with
#: tracemalloc: 141 B per segment on a 38,403-segment wake, 293 B per node on a 102,030-node
#: grid): per panel^2 of the lattice, the lattice core's own figure (the bound legs'
#: force-influence array, (n, n, 3) float64, and its contiguous copy beside the n x n
#: normalwash and LU, aarwake.lattice.system.SYSTEM_BYTES_PER_PANEL2); per segment, the marched rows, the
#: wake's segments stacked and then concatenated with the wing's; per grid node, the sampler's
#: float64 velocity and gradient (96 B), their float32 copies (48 B), and the table's
#: interpolation array, concatenated in float32 (48 B) and stored in float64 (96 B).
SEGMENT_BYTES = 144
NODE_BYTES = 288


@dataclass(frozen=True)
class CostLimits:
    """What :func:`regenerate` may spend: estimated minutes on the machine and peak memory (GB)."""

    max_minutes: float = 30.0
    max_memory_gb: float = 8.0


@dataclass(frozen=True)
class CostEstimate:
    """The work of a regeneration, estimated from its settings before anything is computed.

    ``grid_shape`` is an upper bound: each axis at its finest spacing over its whole length (the
    refinement bands come from the wake, which is not known yet), so ``grid_pairs`` and the
    grid's time and memory are upper bounds too; the roll-up's counts are exact.
    """

    n_panels: int
    n_line_vortices: int
    n_steps: float
    n_segments: float
    grid_shape: tuple
    march_pairs: float
    grid_pairs: float
    accuracy_pairs: float
    stage_seconds: dict
    stage_bytes: dict

    @property
    def n_nodes(self) -> float:
        nx, ny, nz = self.grid_shape
        return float(nx) * ny * nz

    @property
    def seconds(self) -> float:
        return sum(self.stage_seconds.values())

    @property
    def memory_bytes(self) -> float:
        return sum(self.stage_bytes.values())


def _finite_ceil(value):
    return float(math.ceil(value)) if math.isfinite(value) else math.inf


def _axis_bound(length_m, h_fine, h_max):
    """Most nodes :func:`graded_axis` can place on ``length_m``: every step is >= min(h_fine, h_max)."""
    return _finite_ceil(length_m / min(h_fine, h_max)) + 1.0


def _x_axis_bound(length_m, h0, h1):
    """Most nodes of :func:`design_grid`'s x axis: steps growing linearly from h0 to h1 over the length.

    The integral of ds / h is L ln(h1 / h0) / (h1 - h0); the step taken at its start point is
    shorter than the integral's mean when h grows, by at most the factor 1 + (h1 - h0) / L.
    """
    if abs(h1 - h0) <= 1e-12 * max(h0, h1):
        steps = length_m / h0
    else:
        steps = length_m * math.log(h1 / h0) / (h1 - h0) * max(1.0, 1.0 + (h1 - h0) / length_m)
    return _finite_ceil(steps) + 2.0


def estimate_cost(
    tanker: TankerFile, wake_settings: WakeSettings, grid: GridSettings, accuracy_points=10_000
) -> CostEstimate:
    """Counts, time (s, at the measured rates above) and peak memory of each stage of a regeneration.

    Made from the settings alone (nothing is solved or marched), so it is cheap for any input.
    """
    surfaces = tanker.aircraft.surfaces
    n_panels = sum(s.n_span * s.n_chord * (2 if s.mirror else 1) for s in surfaces)
    # one line vortex per strip edge of the trailing edge; a mirrored surface shares its root's
    n_f = sum(2 * s.n_span + 1 if s.mirror else s.n_span + 1 for s in surfaces)
    n_w = 3 * n_panels
    b = tanker.span_m
    n_steps = _finite_ceil(
        wake_settings.rollup_spans * b / (wake_settings.step_mean_chords * tanker.mean_chord_m) - 1e-9
    )
    n_seg = n_w + n_f * n_steps + n_f
    # step k: n_f points against n_w + k n_f segments + n_f continuations (predictor) and
    # against one row more (corrector), summed over k < n_steps (rollup.py's module doc)
    march_pairs = n_f * n_steps * (2.0 * n_w + n_f * (n_steps + 2.0))
    shape = (
        _x_axis_bound((grid.x_spans[1] - grid.x_spans[0]) * b, grid.h_x_upstream_m, grid.h_x_downstream_m),
        _axis_bound(2.0 * grid.y_max_spans * b, grid.h_fine_y_m, grid.h_max_y_m),
        _axis_bound((grid.z_spans[1] - grid.z_spans[0]) * b, grid.h_fine_z_m, grid.h_max_z_m),
    )
    n_nodes = shape[0] * shape[1] * shape[2]
    grid_pairs = n_nodes * n_seg
    # the accuracy check: about 2 candidates per point against every segment (clearance),
    # then the direct kernel sum with the gradient at each point
    accuracy_pairs = 3.0 * accuracy_points * n_seg
    n2 = float(n_panels) ** 2
    seconds = {
        "lattice": LATTICE_S_PER_PANEL2 * n2 + 2.0 / 3.0 * n2 * n_panels / LU_FLOPS_PER_S,
        "roll-up": march_pairs / MARCH_PAIRS_PER_S,
        "grid": grid_pairs / GRID_PAIRS_PER_S,
        "accuracy": accuracy_pairs / GRID_PAIRS_PER_S,
    }
    memory = {
        "lattice": SYSTEM_BYTES_PER_PANEL2 * n2,
        "roll-up": SEGMENT_BYTES * n_seg,
        "grid": NODE_BYTES * n_nodes,
        "accuracy": 0.0,
    }
    return CostEstimate(n_panels, n_f, n_steps, n_seg, shape, march_pairs, grid_pairs, accuracy_pairs, seconds, memory)


def _stage_causes(tanker, wake_settings, grid, est, accuracy_points):
    """What drives each stage's cost, naming its fields and values, and how to make it cheaper."""
    w, g = wake_settings, grid
    nx, ny, nz = (int(n) if math.isfinite(n) else n for n in est.grid_shape)
    panels = (
        f"{est.n_panels:,} lattice panels ([planform] n_span_per_side x 2 x n_chord, or [[surfaces]] "
        f"n_span x n_chord: {', '.join(f'{s.name} {s.n_span} x {s.n_chord}' for s in tanker.aircraft.surfaces)})"
    )
    steps = (
        f"{est.n_steps:,.0f} roll-up steps ([wake] step_mean_chords = {w.step_mean_chords:g} mean chords of "
        f"{tanker.mean_chord_m:.3g} m over rollup_spans = {w.rollup_spans:g} spans) of {est.n_line_vortices} "
        f"line vortices"
    )
    return {
        "lattice": (
            f"{panels}: a {est.n_panels:,} x {est.n_panels:,} influence system",
            "use fewer panels (the note's lattice is n_span_per_side = 30, n_chord = 2)",
        ),
        "roll-up": (
            f"{steps}: {est.march_pairs:.3g} point-segment pairs, {est.n_segments:.3g} segments",
            f"make [wake] step_mean_chords larger or rollup_spans shorter (the note's step is "
            f"{WakeSettings().step_mean_chords:g}), or use fewer line vortices (n_span_per_side)",
        ),
        "grid": (
            f"up to {nx:,} x {ny:,} x {nz:,} grid nodes ([grid] x_spans = {list(g.x_spans)}, "
            f"h_x_upstream_m = {g.h_x_upstream_m:g}, h_x_downstream_m = {g.h_x_downstream_m:g}; "
            f"y_max_spans = {g.y_max_spans:g}, h_fine_y_m = {g.h_fine_y_m:g}, h_max_y_m = {g.h_max_y_m:g}; "
            f"z_spans = {list(g.z_spans)}, h_fine_z_m = {g.h_fine_z_m:g}, h_max_z_m = {g.h_max_z_m:g}) "
            f"against {est.n_segments:.3g} segments from the {steps}: {est.grid_pairs:.3g} point-segment pairs",
            "make the [grid] spacings (h_*) coarser or the domain smaller, or [wake] step_mean_chords "
            "larger (fewer segments)",
        ),
        "accuracy": (
            f"the accuracy check at {accuracy_points:,} points against {est.n_segments:.3g} segments",
            "check fewer points (--accuracy N, 0 skips)",
        ),
    }


def check_cost(
    tanker: TankerFile, wake_settings: WakeSettings, grid: GridSettings, limits=CostLimits(), accuracy_points=10_000
) -> CostEstimate:
    """:func:`estimate_cost`, refused with a :class:`TankerError` if it exceeds ``limits``.

    The message names the file, the estimate and the limit, the stage that costs most with the
    fields that drive it, and how to proceed. ``limits=None`` checks nothing (and returns the
    estimate).
    """
    est = estimate_cost(tanker, wake_settings, grid, accuracy_points)
    if limits is None:
        return est
    minutes, gb = est.seconds / 60.0, est.memory_bytes / 1e9
    over = []
    if not minutes <= limits.max_minutes:
        over.append((f"about {minutes:.3g} min on two cores (limit {limits.max_minutes:g} min)", est.stage_seconds))
    if not gb <= limits.max_memory_gb:
        over.append((f"about {gb:.3g} GB of memory (limit {limits.max_memory_gb:g} GB)", est.stage_bytes))
    if not over:
        return est
    causes = _stage_causes(tanker, wake_settings, grid, est, accuracy_points)
    stages = []
    for _, by_stage in over:
        stage = max(by_stage, key=by_stage.get)
        if stage not in stages:
            stages.append(stage)
    detail = "; ".join(f"the {s} stage costs most, from {causes[s][0]}; {causes[s][1]}" for s in stages)
    raise TankerError(
        f"tanker file {tanker.source}: this regeneration would take "
        f"{' and '.join(text for text, _ in over)}, estimated from the settings before "
        f"starting: {detail}. For a deliberate big run raise the limits "
        f"(aarwake regenerate --max-minutes M --max-memory-gb G)"
    )


# ---------------------------------------------------------------------------------- wake
@dataclass
class WakeModel:
    """A solved tanker and its rolled-up wake, with the settings that made them."""

    solution: TankerSolution
    wake: RolledUpWake
    wake_settings: WakeSettings
    timings_s: dict

    @property
    def tanker(self) -> TankerFile:
        return self.solution.tanker

    def segments(self):
        """All segments (N, 2, 3), m, tanker axes, and their circulations (N,), m^2/s."""
        return self.wake.all_segments()


def compute_wake(tanker: TankerFile, wake_settings: WakeSettings, progress=True) -> WakeModel:
    """Solve the tanker wing and march its free wake."""
    t0 = time.perf_counter()
    sol = solve_tanker(tanker)
    t1 = time.perf_counter()
    lat = sol.lattice
    te = sol.trailing_edge_points_T_m()
    gam = line_vortex_strengths(sol.to_T(lat.te_a_m), sol.to_T(lat.te_b_m), sol.gamma_m2ps, te)
    wing_seg, wing_gam = sol.wing_segments_T_m()
    b = tanker.span_m
    step = wake_settings.step_mean_chords * tanker.mean_chord_m
    n_steps = int(math.ceil(wake_settings.rollup_spans * b / step - 1e-9))
    bar = _bar(n_steps, "roll-up (steps)", progress)
    try:
        wake = march_wake(
            te,
            gam,
            wing_seg,
            wing_gam,
            tanker.flight.V_mps,
            step,
            n_steps,
            wake_settings.delta_spans * b,
            wake_settings.extension_spans * b,
            progress=bar.update if bar else None,
        )
    finally:
        if bar:
            bar.close()
    t2 = time.perf_counter()
    return WakeModel(sol, wake, wake_settings, {"lattice": t1 - t0, "rollup": t2 - t1})


def _cold_kernels():
    """The numba kernels of a regeneration that have no usable cached machine code (names), and the
    cache folder; a numba that hides its cache's layout gives (None, None): unknown."""
    from .. import kernel

    try:
        cold, folder = [], None
        for disp in (
            kernel.influence_matrix,
            kernel.row_segment_velocity,
            kernel.segment_velocity,
            kernel.segment_velocity_gradient,
            _min_distance,
        ):
            cache_file = disp._cache._cache_file
            folder = folder or cache_file._cache_path
            # an index whose source stamp no longer matches loads as empty: that is cold too
            if not cache_file._load_index():
                cold.append(disp.__name__)
        return cold, folder
    except Exception:  # noqa: BLE001 - numba's private cache API moved: say so less precisely
        return None, None


def announce_compilation(stream=None):
    """Say on stderr that the numba kernels are being compiled, when their cache is cold.

    A first run (or a new numba, or NUMBA_CACHE_DIR pointing elsewhere) compiles them before its
    first steps, which adds tens of seconds to a run (docs/tanker_wake.md, "Speed"); without a
    word the progress bars would sit still. Returns the names of the cold kernels (None: unknown).
    """
    stream = sys.stderr if stream is None else stream
    cold, folder = _cold_kernels()
    if cold is None:
        print(
            "compiling the numba kernels if this is the first run (their code is cached afterwards)...",
            file=stream,
            flush=True,
        )
    elif cold:
        print(
            f"compiling the numba kernels (first run only; cached afterwards in {folder}): "
            f"{', '.join(cold)}; the first steps wait for it...",
            file=stream,
            flush=True,
        )
    return cold


def _bar(total, desc, progress):
    if not progress:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="", leave=False, file=sys.stderr)


# ---------------------------------------------------------------------------------- grid
def graded_axis(lo, hi, bands, h_fine, growth, h_max):
    """Nodes from lo to hi (both included) with spacing h(s) = min(h_max, h_fine + growth * d(s)),
    d the distance of s from the nearest band [a, b]; no bands means h_max everywhere."""

    def h(s):
        if not bands:
            return h_max
        d = min(max(a - s, 0.0, s - b2) for a, b2 in bands)
        return min(h_max, h_fine + growth * d)

    nodes = [lo]
    s = lo
    while s < hi:
        # midpoint rule for the step: h evaluated half a step ahead
        step = h(s + 0.5 * h(s))
        s = s + step
        nodes.append(s)
    nodes = np.asarray(nodes)
    # stretch so that the last node lands on hi exactly
    nodes = lo + (nodes - lo) * (hi - lo) / (nodes[-1] - lo)
    if nodes.size >= 3 and nodes[-1] - nodes[-2] < 0.25 * (nodes[-2] - nodes[-3]):
        nodes = np.delete(nodes, -2)
    return nodes


def _merge(bands):
    out = []
    for a, b in sorted(bands):
        if out and a <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], b))
        else:
            out.append((a, b))
    return out


def wake_bands(wake: RolledUpWake, x_range_m, margin_m):
    """Refinement bands from the computed wake over ``x_range_m`` (lo, hi) of tanker x.

    y: where the starboard tip vortex rolls up, i.e. the y range (over the domain's x range)
    of the line vortices outboard of the starboard circulation centroid, mirrored to port;
    z: the z range of every line vortex over the domain's x range (sheet and vortices).
    Each band is widened by ``margin_m`` on both sides. Returns (y_bands, z_bands) as lists
    of (lo, hi) in m.
    """
    p = wake.points_T_m
    x = p[..., 0]
    sel = (x >= x_range_m[0] - margin_m) & (x <= x_range_m[1] + margin_m)
    if not np.any(sel):
        raise TankerError("the wake does not reach the grid's x range; march it further")
    gam = wake.gamma_m2ps
    y_lo, y_hi = np.inf, -np.inf
    for k in np.unique(np.nonzero(sel)[0]):
        row = p[k]
        st = row[:, 1] > 0
        w = gam * st
        yc = float((w * row[:, 1]).sum() / w.sum())
        outer = st & (row[:, 1] >= yc) & sel[k]
        # the centroid itself belongs to the band: the core forms around it
        y_lo = min(y_lo, yc, float(row[outer, 1].min()) if np.any(outer) else yc)
        y_hi = max(y_hi, yc, float(row[outer, 1].max()) if np.any(outer) else yc)
    z = p[..., 2][sel]
    yb = _merge([(-y_hi - margin_m, -y_lo + margin_m), (y_lo - margin_m, y_hi + margin_m)])
    zb = [(float(z.min()) - margin_m, float(z.max()) + margin_m)]
    return yb, zb


def design_grid(wake: RolledUpWake, span_m, grid: GridSettings):
    """The table's x, y, z nodes (m, tanker axes), refined where the computed wake is."""
    b = float(span_m)
    x_lo, x_hi = grid.x_spans[0] * b, grid.x_spans[1] * b
    y_max = grid.y_max_spans * b
    z_lo, z_hi = grid.z_spans[0] * b, grid.z_spans[1] * b
    yb, zb = wake_bands(wake, (x_lo, x_hi), grid.band_margin_m)
    # x: the roll-up changes fastest just behind the wing, so the spacing grows linearly from
    # h_x_upstream at the upstream end to h_x_downstream at the downstream end
    h0, h1 = grid.h_x_upstream_m, grid.h_x_downstream_m
    xs = [x_hi]
    while xs[-1] > x_lo:
        f = (x_hi - xs[-1]) / (x_hi - x_lo)
        xs.append(xs[-1] - (h0 + (h1 - h0) * f))
    xs = np.asarray(xs)
    xs = x_hi + (xs - x_hi) * (x_hi - x_lo) / (x_hi - xs[-1])
    x = np.sort(xs)
    y = graded_axis(-y_max, y_max, yb, grid.h_fine_y_m, grid.growth_y, grid.h_max_y_m)
    # exact symmetry about y = 0 keeps V, W's symmetry properties in the table
    y = 0.5 * (y - y[::-1])
    z = graded_axis(z_lo, z_hi, zb, grid.h_fine_z_m, grid.growth_z, grid.h_max_z_m)
    return x, y, z


def sample_grid(x_m, y_m, z_m, segments_m, gamma_m2ps, delta_m, progress=True):
    """Velocity (nx, ny, nz, 3) and gradient (nx, ny, nz, 3, 3) of the segments at the nodes, float64."""
    seg = np.asarray(segments_m, float)
    g = np.ascontiguousarray(np.asarray(gamma_m2ps, float))
    cols = [np.ascontiguousarray(seg[:, e, k]) for e in range(2) for k in range(3)]
    Y, Z = np.meshgrid(y_m, z_m, indexing="ij")
    py, pz = np.ascontiguousarray(Y.ravel()), np.ascontiguousarray(Z.ravel())
    nx, ny, nz = len(x_m), len(y_m), len(z_m)
    vel = np.empty((nx, ny, nz, 3))
    grad = np.empty((nx, ny, nz, 3, 3))
    bar = _bar(nx, "grid (x planes)", progress)
    try:
        for i, xi in enumerate(x_m):
            px = np.full(py.size, float(xi))
            u, v, w, G = segment_velocity_gradient(px, py, pz, *cols, g, float(delta_m))
            vel[i] = np.stack((u, v, w), axis=1).reshape(ny, nz, 3)
            grad[i] = G.reshape(ny, nz, 3, 3)
            if bar:
                bar.update(1)
    finally:
        if bar:
            bar.close()
    return vel, grad


# ---------------------------------------------------------------------------------- table
def build_table(
    tanker: TankerFile, wake_settings: WakeSettings, grid: GridSettings, progress=True, source="<memory>"
) -> WakeTable:
    """Everything but the file: the :class:`WakeTable` for a tanker and settings."""
    model = compute_wake(tanker, wake_settings, progress)
    t0 = time.perf_counter()
    x, y, z = design_grid(model.wake, tanker.span_m, grid)
    seg, gam = model.segments()
    delta = model.wake.delta_m
    V = tanker.flight.V_mps
    vel, grad = sample_grid(x, y, z, seg, gam, delta, progress)
    t1 = time.perf_counter()
    sol = model.solution
    a = tanker.aircraft
    meta = {
        "tanker": a.name,
        "tanker_file": Path(str(tanker.source)).name,
        "span_m": tanker.span_m,
        "area_m2": a.S_ref_m2,
        "mean_chord_m": tanker.mean_chord_m,
        "mach": tanker.flight.mach,
        "CL": tanker.flight.CL,
        "CL_lattice": float(sol.coefficients["CL"]),
        "alpha_deg": math.degrees(sol.alpha_rad),
        "altitude_m": tanker.flight.altitude_m,
        "rho_kgpm3": tanker.flight.rho_kgpm3,
        "V_ref_mps": V,
        "delta_m": delta,
        "n_spanwise": int(sum(s.n_span * (2 if s.mirror else 1) for s in a.surfaces)),
        "n_chordwise": int(a.surfaces[0].n_chord),
        "n_line_vortices": model.wake.n_line_vortices,
        "n_steps": model.wake.n_steps,
        "step_m": model.wake.step_m,
        "rollup_length_m": model.wake.n_steps * model.wake.step_m,
        "extension_m": wake_settings.extension_spans * tanker.span_m,
        "n_segments": int(seg.shape[0]),
        "segments_layout": "wing on-surface legs (3 per horseshoe), then the marched wake row by row, "
        "then one far-wake extension per line vortex",
        "compressibility": "Prandtl-Glauert in the wing solution only; the table is the incompressible "
        "kernel sum over the physical segments",
        "generator": f"aarwake.tanker.tablegen {__version__}",
        "settings": {
            "wake": wake_settings.__dict__,
            "grid": {k: (list(v) if isinstance(v, tuple) else v) for k, v in grid.__dict__.items()},
        },
        "grid_shape": [len(x), len(y), len(z)],
    }
    table = WakeTable(
        x_m=x,
        y_m=y,
        z_m=z,
        vel=(vel / V).astype(np.float32),
        grad=(grad / V).astype(np.float32),
        segments_m=seg,
        gamma_m=gam / V,
        meta=meta,
        source=str(source),
    )
    t2 = time.perf_counter()
    # the wake's landmarks (docs/table_format.md): the FMU reads them instead of computing them on load
    from .landmarks import table_landmarks
    from ..runtime.landmarks import landmark_arrays

    table.extra.update(landmark_arrays(table_landmarks(table)))
    table.timings_s = dict(model.timings_s, grid=t1 - t0, landmarks=time.perf_counter() - t2)
    return table


def override_schema() -> dict:
    """The tables ``--set`` may change and their known fields (a list of surfaces cannot be overridden)."""
    from ..lattice.geometry import AIRCRAFT_FIELDS

    return {
        "planform": PLANFORM_FIELDS,
        "flight": FLIGHT_FIELDS,
        "wake": tuple(WakeSettings.__dataclass_fields__),
        "grid": tuple(GridSettings.__dataclass_fields__),
        "aircraft": AIRCRAFT_FIELDS,
    }


def read_tanker(path, overrides=None) -> TankerFile:
    """Load a tanker file with ``overrides`` ({table: {field: value}}) merged over its tables."""
    path = Path(path)
    if not overrides:
        return load_tanker(path)
    load_tanker(path)  # the file itself must be valid (same errors as without overrides)
    doc = copy.deepcopy(read_toml_document(path))
    schema = override_schema()
    where = f"--set for tanker file {path}"
    check_keys(overrides, [k for k in TANKER_TABLES if k in schema], where, TankerError, "table")
    for section, values in overrides.items():
        if not isinstance(values, dict):
            raise TankerError(f"override for [{section}] must be a table of field = value, got {values!r}")
        check_keys(values, schema[section], f"{where}: [{section}]", TankerError)
        doc.setdefault(section, {}).update(values)
    return tanker_from_dict(doc, f"{path} (with overrides {json.dumps(overrides, sort_keys=True)})")


def default_output_path(geometry_path, tanker: TankerFile) -> Path:
    """Where :func:`regenerate` writes without ``out_path``: the current directory, under the name
    :func:`aarwake.runtime.naming.table_file_name` makes from the tanker file's stem and the
    condition used (overrides included), e.g. ``vc10_m0500_cl0420.npz``.

    Never the shipped table's folder nor the package: run from there, it raises
    :class:`TankerError` asking for an explicit path.
    """
    out = Path.cwd() / table_file_name(Path(geometry_path).stem, tanker.flight.mach, tanker.flight.CL)
    here = Path.cwd().resolve()
    for protected in (default_table_path().resolve().parent, Path(__file__).resolve().parents[1]):
        if here == protected or protected in here.parents:
            raise TankerError(
                f"the current directory {here} is inside {protected}, where a regeneration without "
                "-o would add a table to the shipped files; run it from another folder or give -o "
                "PATH (and --force to replace an existing table)"
            )
    return out


def regenerate(
    geometry_path=None,
    out_path=None,
    overrides=None,
    progress=True,
    accuracy_points=10_000,
    roll_arm_m=None,
    limits=CostLimits(),
    force=False,
) -> WakeTable:
    """Regenerate a wake table from a tanker file and write it atomically to ``out_path``.

    ``geometry_path`` defaults to the shipped VC10 file; ``out_path`` to
    :func:`default_output_path` (the current directory, a name stating the tanker file and
    the condition). A file already at the output path is replaced only with ``force``
    (:class:`~aarwake.errors.UsageError` otherwise, before any work): the shipped table is
    updated by ``aarwake regenerate -o wake_tables/vc10_m0544_cl0335.npz --force``.
    The table's ``source`` is the path written.
    ``overrides`` ({"wake": {...}, "grid": {...}, "planform": {...}, "flight": {...}}) replace fields of the file for this run (e.g. a coarser grid in tests); they are recorded
    in meta. ``accuracy_points`` random points (0: none) check the interpolated table against
    the direct kernel sum (:func:`accuracy_report`); the report goes into meta["accuracy"].
    Every input is checked before any work starts, and so is the run's estimated time and
    memory against ``limits`` (:func:`check_cost`; None for no limit); the file is written only
    at the end, complete (a temporary file renamed over the target).
    """
    geometry_path = default_tanker_path() if geometry_path is None else Path(geometry_path)
    tanker = read_tanker(geometry_path, overrides)
    wake_settings, grid = read_settings(tanker)
    out_path = default_output_path(geometry_path, tanker) if out_path is None else Path(out_path)
    refuse_existing([out_path], force)
    check_cost(tanker, wake_settings, grid, limits, accuracy_points)
    if progress:
        announce_compilation()
    t0 = time.perf_counter()
    table = build_table(tanker, wake_settings, grid, progress, source=str(out_path))
    table.meta["overrides"] = overrides or {}
    if accuracy_points:
        ta = time.perf_counter()
        table.meta["accuracy"], _ = accuracy_report(table, accuracy_points, roll_arm_m=roll_arm_m, progress=progress)
        table.timings_s["accuracy"] = time.perf_counter() - ta
    t1 = time.perf_counter()
    save_table(table, out_path, overwrite=force)
    table.timings_s["write"] = time.perf_counter() - t1
    table.timings_s["total"] = time.perf_counter() - t0
    return table


# ---------------------------------------------------------------------------------- accuracy
@njit(parallel=True, cache=True)
def _min_distance(px, py, pz, ax, ay, az, bx, by, bz):
    n = px.size
    out = np.empty(n)
    for i in prange(n):
        best = np.inf
        for j in range(ax.size):
            dx = bx[j] - ax[j]
            dy = by[j] - ay[j]
            dz = bz[j] - az[j]
            rx = px[i] - ax[j]
            ry = py[i] - ay[j]
            rz = pz[i] - az[j]
            ll = dx * dx + dy * dy + dz * dz
            t = (rx * dx + ry * dy + rz * dz) / ll if ll > 0 else 0.0
            t = min(1.0, max(0.0, t))
            ex = rx - t * dx
            ey = ry - t * dy
            ez = rz - t * dz
            d = ex * ex + ey * ey + ez * ez
            if d < best:
                best = d
        out[i] = math.sqrt(best)
    return out


def min_distance_to_segments(points_m, segments_m):
    """Distance (n,) from each point to the nearest segment, m."""
    p = np.asarray(points_m, float).reshape(-1, 3)
    s = np.asarray(segments_m, float)
    cols = [np.ascontiguousarray(p[:, k]) for k in range(3)]
    cols += [np.ascontiguousarray(s[:, e, k]) for e in range(2) for k in range(3)]
    return _min_distance(*cols)


def accuracy_points(table: WakeTable, n_points, seed=20240611, clearance_deltas=3.0):
    """``n_points`` random points of the accuracy domain at least ``clearance_deltas`` delta from every segment.

    The domain is the grid settings' box (x, y, z spans) recorded in meta; points are drawn
    uniformly (seeded, so the set is reproducible) and those too close to a segment redrawn.
    """
    b = table.span_m
    g = table.meta["settings"]["grid"]
    lo = np.array([g["x_spans"][0] * b, -g["y_max_spans"] * b, g["z_spans"][0] * b])
    hi = np.array([g["x_spans"][1] * b, g["y_max_spans"] * b, g["z_spans"][1] * b])
    clearance = clearance_deltas * float(table.meta["delta_m"])
    rng = np.random.default_rng(seed)
    kept = []
    n_kept = 0
    while n_kept < n_points:
        cand = lo + (hi - lo) * rng.random((max(2 * (n_points - n_kept), 64), 3))
        ok = min_distance_to_segments(cand, table.segments_m) >= clearance
        kept.append(cand[ok])
        n_kept += int(ok.sum())
    return np.concatenate(kept)[:n_points]


def default_roll_arm_m() -> float:
    """The semispan of the shipped receiver file (the Tornado's, 6.955 m): the default arm of the
    table's accuracy report, read from that file rather than typed here."""
    from ..lattice.geometry import load_aircraft
    from ..shipped import default_receiver_path

    return load_aircraft(default_receiver_path()).b_ref_m / 2.0


def accuracy_report(table: WakeTable, n_points=10_000, seed=20240611, roll_arm_m=None, progress=False):
    """Interpolated table against the direct kernel sum at random points (see :func:`accuracy_points`).

    ``roll_arm_m`` (m, default :func:`default_roll_arm_m`) turns a gradient error into a rate
    error as a receiver of that semispan feels it. Returns a dict of percentiles (50, 95, 99,
    max) of |dv| / V and of |d(dW/dy)| * roll_arm_m / V, the same for every gradient component,
    and ``roll_arm_m``; plus the points used. ``progress``: a bar over the points (sampled in
    chunks; each point's sum is the same whatever the chunk).
    """
    roll_arm_m = default_roll_arm_m() if roll_arm_m is None else float(roll_arm_m)
    pts = accuracy_points(table, n_points, seed)
    V = table.V_ref_mps
    delta = float(table.meta["delta_m"])
    chunk = 500
    bar = _bar(len(pts), "accuracy (points)", progress)
    v_ex, g_ex = [], []
    try:
        for start in range(0, len(pts), chunk):
            v, g = _direct(pts[start : start + chunk], table.segments_m, table.gamma_m * V, delta)
            v_ex.append(v)
            g_ex.append(g)
            if bar:
                bar.update(len(v))
    finally:
        if bar:
            bar.close()
    v_ex, g_ex = np.concatenate(v_ex), np.concatenate(g_ex)
    v_in, g_in, inside = table.interpolate(pts)
    assert np.all(inside)
    dv = np.linalg.norm(v_in * V - v_ex, axis=1) / V
    dg = np.abs(g_in * V - g_ex) * roll_arm_m / V
    q = (50, 95, 99, 100)
    report = {
        "n_points": int(len(pts)),
        "seed": seed,
        "roll_arm_m": roll_arm_m,
        "velocity": dict(zip(("p50", "p95", "p99", "max"), map(float, np.percentile(dv, q)))),
        "dWdy": dict(zip(("p50", "p95", "p99", "max"), map(float, np.percentile(dg[:, 1, 2], q)))),
    }
    names = "xyz"
    comp = "UVW"
    for i in range(3):
        for j in range(3):
            report[f"d{comp[j]}d{names[i]}"] = dict(
                zip(("p50", "p95", "p99", "max"), map(float, np.percentile(dg[:, i, j], q)))
            )
    return report, pts


def _direct(points, segments, gamma_m2ps, delta):
    p = np.asarray(points, float)
    s = np.asarray(segments, float)
    cols = [np.ascontiguousarray(p[:, k]) for k in range(3)]
    cols += [np.ascontiguousarray(s[:, e, k]) for e in range(2) for k in range(3)]
    u, v, w, G = segment_velocity_gradient(*cols, np.ascontiguousarray(gamma_m2ps, dtype=float), float(delta))
    return np.stack((u, v, w), axis=1), G


# ---------------------------------------------------------------------------------- overrides
def parse_overrides(items) -> dict:
    """``{table: {field: value}}`` from ``--set`` items ``TABLE.FIELD=VALUE`` (VALUE in TOML syntax).

    For :func:`regenerate`'s ``overrides``; a malformed item raises :class:`TankerError` saying
    what is wrong and how to write it.
    """
    from ..lattice.geometry import tomllib

    out = {}
    for item in items or ():
        key, sep, value = item.partition("=")
        section, dot, name = key.strip().partition(".")
        if not (sep and dot and section and name):
            raise TankerError(
                f"--set expects TABLE.FIELD=VALUE, got {item!r}; write it as TABLE.FIELD=VALUE, "
                "e.g. --set grid.h_fine_y_m=0.6"
            )
        try:
            parsed = tomllib.loads(f"v = {value.strip()}")["v"]
        except tomllib.TOMLDecodeError as exc:
            raise TankerError(
                f"--set {item!r}: the value is not a TOML value ({exc}); write a number as 0.6, "
                "a string in quotes, a list as [a, b]"
            ) from None
        values = out.setdefault(section, {})
        if name in values and values[name] != parsed:
            # the later one would win without a word
            raise TankerError(
                f"--set {section}.{name} is given twice, as {values[name]!r} and {parsed!r}; give it once"
            )
        values[name] = parsed
    return out
