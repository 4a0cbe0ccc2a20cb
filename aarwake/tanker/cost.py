"""The cost of a regeneration, counted from its settings before any work, and the refusal of a runaway.

:func:`estimate_cost` counts each stage's work (the lattice's panels, the roll-up's and the grid's
point-segment pairs, the accuracy check's) and peak memory from the tanker file's settings alone;
:func:`check_cost` refuses, naming the fields that drive it, a run beyond :class:`CostLimits`.

**The refusal is by a count of work, not by a measurement of this machine.** Work is counted in
point-segment pairs of the grid's kernel (the other stages converted by ratios of the kernels'
rates, which depend on the code rather than on the machine), and a limit in minutes is a fixed
number of pairs: minutes of the reference two-core machine. Counting rather than calibrating was
chosen because (1) the same settings are then refused, or not, on every machine and under any
load, so a tanker file and a test behave alike everywhere; (2) a calibration would run (and on a
cold cache compile) the numba kernels before a run is refused, which is exactly what the check
avoids; and (3) on a shared machine a short calibration measures the other processes' load as
much as the machine. The price: on a machine much faster or slower than the reference one the
real time differs from the minutes stated (the message says "on two cores", the reference).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..lattice.system import SYSTEM_BYTES_PER_PANEL2
from .model import TankerFile, TankerError
from .settings import GridSettings, WakeSettings

__all__ = [
    "REFERENCE_PAIRS_PER_S",
    "CostLimits",
    "CostEstimate",
    "estimate_cost",
    "check_cost",
]


#: The unit of work: one point-segment pair of the grid's kernel (velocity and gradient). Every
#: stage's work is counted in these pairs from the settings (see the module's docstring), and a
#: "minute" of --max-minutes is a fixed number of them: what the reference machine (two idle
#: cores, docs/tanker_wake.md "Speed") does in a minute, 0.39 G pairs/s on two threads.
REFERENCE_PAIRS_PER_S = 0.39e9
#: The other stages' work in grid-kernel pairs, ratios of rates measured on the reference
#: machine (which depend on the code more than on the machine): a roll-up pair (velocity only,
#: one thread, 0.37 G pairs/s with the general kernel; the march's row kernel is faster, so the
#: roll-up's count errs high, on the side of refusing); a panel^2 of the tanker's lattice solve
#: (influence matrices and the root finding for CL, 1.0e-6 s per panel^2 at 600 and 1,200
#: panels); a flop of its LU factorisation (scipy.linalg.lu_factor, 30 G flop/s).
MARCH_PAIR_WORK = REFERENCE_PAIRS_PER_S / 0.37e9
LATTICE_WORK_PER_PANEL2 = REFERENCE_PAIRS_PER_S * 1.0e-6
LU_WORK_PER_FLOP = REFERENCE_PAIRS_PER_S / 30e9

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
    #: each stage's work in seconds of the reference machine (a count of work, not a timing)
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
    """Counts, work (in reference seconds: grid-kernel pairs / :data:`REFERENCE_PAIRS_PER_S`) and peak
    memory of each stage of a regeneration.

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
    work = {
        "lattice": LATTICE_WORK_PER_PANEL2 * n2 + LU_WORK_PER_FLOP * 2.0 / 3.0 * n2 * n_panels,
        "roll-up": MARCH_PAIR_WORK * march_pairs,
        "grid": grid_pairs,
        "accuracy": accuracy_pairs,
    }
    seconds = {stage: pairs / REFERENCE_PAIRS_PER_S for stage, pairs in work.items()}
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
