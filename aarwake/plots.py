"""Plots of a tanker wake table (matplotlib, Agg backend, PNG files).

Each ``plot_*`` function reads a :class:`aarwake.runtime.table.WakeTable` (the shipped one by default,
:func:`aarwake.shipped.default_table_path`), writes one PNG atomically and returns its path:

- :func:`plot_spanwise_downwash`: the note's Fig. 1, spanwise downwash one span behind the
  tanker at several heights. Solid lines are the kernel summed over the table's own segments
  (the wake model itself), dots the table's trilinear interpolation (what the FMU returns);
  where they part, the grid is too coarse for the local gradient.
- :func:`plot_wake_cross_sections`: where the table's vortex segments cross planes x = const
  at several stations downstream: the sheet rolling up into the tip vortices;
  :func:`plot_tip_vortex_rollup` the starboard tip at those stations, true to scale.
- :func:`plot_oyz_contours`: downwash W_w and sidewash V_w contours in an Oyz plane, from the
  table's interpolation, with the wake's crossing points on top.
- :func:`plot_span_loading` (:mod:`aarwake.span_loading_plot`): the tanker's span loading
  c cl / c_mean (and Gamma / (V b)) against 2y/b from its lattice solution, the trailing-edge kink
  marked, with the elliptic loading of the same CL (needs the tanker file, not the table).
- :func:`plot_axes_drawing` (:mod:`aarwake.axes_drawing`): the tanker and receiver axes, the Euler
  angles and the sign of the wake velocity (the drawing of docs/conventions.md).

The note's Fig. 4 and the error map of the single-point model come from
:mod:`aarwake.receiver.study`; :func:`plot_study` calls it.

Axes everywhere are the tanker axes T of docs/conventions.md: x forward, y starboard, z down,
origin at the wing apex; plots of the Oyz plane keep "down" down (z axis inverted).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .axes_drawing import plot_axes_drawing
from .errors import PlotError
from .plot_support import condition_line as _condition
from .plot_support import load_or_default, plt
from .plot_support import save_png as _save
from .plot_support import filled_velocity_contours, oyz_velocity_mps
from .runtime.landmarks import LandmarkError, line_vortex_crossings
from .runtime.table import WakeTable, WakeTableError
from .span_loading_plot import plot_span_loading, span_loading
from .tanker.layout import line_vortices, row_layout

__all__ = [
    "WAKE_PLOTS",
    "load_or_default",
    "spanwise_downwash",
    "wake_crossings",
    "plot_spanwise_downwash",
    "plot_wake_cross_sections",
    "plot_tip_vortex_rollup",
    "plot_oyz_contours",
    "draw_oyz_contour",
    "plot_axes_drawing",
    "plot_wake",
    "plot_study",
    "span_loading",
    "plot_span_loading",
]

#: name -> (function, file name) of the plots that need only a table
WAKE_PLOTS = {}


def _direct(table: WakeTable, points_T_m):
    """Wake velocity (n, 3), m/s, of the table's segments at points, by the kernel (no grid)."""
    from .kernel import induced_velocity  # lazy: numba is only needed for this reference curve

    delta = float(table.meta.get("delta_m", 0.01 * table.span_m))
    return induced_velocity(
        points_T_m, table.segments_m, table.gamma_m * table.V_ref_mps, delta, rows=row_layout(table)
    )


# ---------------------------------------------------------------------------------- Fig. 1
def spanwise_downwash(table: WakeTable, x_m, z_m, n_points=801):
    """Downwash along y at (x_m, z) for each z in ``z_m``: dict of arrays, m/s and m.

    Keys: ``y_m`` (n,), ``z_m`` (k,), ``w_direct_mps`` (k, n) from the kernel over the table's
    segments, ``w_table_mps`` (k, n) from the table's interpolation (NaN outside its grid).
    """
    (y_lo, y_hi) = table.bounds_m[1]
    y = np.linspace(y_lo, y_hi, n_points)
    z_m = np.atleast_1d(np.asarray(z_m, float))
    pts = np.zeros((z_m.size, n_points, 3))
    pts[..., 0] = x_m
    pts[..., 1] = y
    pts[..., 2] = z_m[:, None]
    direct = _direct(table, pts.reshape(-1, 3))[:, 2].reshape(z_m.size, n_points)
    vel, _, inside = table.interpolate(pts)
    interp = np.where(inside, vel[..., 2] * table.V_ref_mps, np.nan)
    return {"y_m": y, "z_m": z_m, "w_direct_mps": direct, "w_table_mps": interp}


def _station_in_grid(table, x_spans):
    """x = x_spans * b (m), or ValueError if that station is outside the table's grid: there the
    table has nothing to show (and behind the marched wake the kernel sees only its straight
    far-wake extension, no roll-up)."""
    (x_lo, x_hi) = table.bounds_m[0]
    b = table.span_m
    x = x_spans * b
    if not x_lo <= x <= x_hi:
        raise PlotError(
            f"the station {-x_spans:g} spans behind the apex (x = {x:.1f} m) is outside the table's "
            f"grid, which runs from {-x_hi / b:.2f} to {-x_lo / b:.2f} spans behind the apex (x from "
            f"{x_lo:.1f} to {x_hi:.1f} m); choose a station inside it (on the command line: --x-spans)"
        )
    return x


def plot_spanwise_downwash(table=None, path="fig1_spanwise_downwash.png", x_spans=-1.0, z_m=None) -> Path:
    """The note's Fig. 1: spanwise downwash at x = ``x_spans`` spans (default one span behind).

    ``z_m``: heights below the wing apex, m (default 0, 0.05, 0.1 and 0.2 spans).
    """
    table = load_or_default(table)
    b = table.span_m
    x = _station_in_grid(table, x_spans)
    if z_m is None:
        z_m = [0.0, 0.05 * b, 0.1 * b, 0.2 * b]
    data = spanwise_downwash(table, x, z_m)
    fig, ax = plt.subplots(figsize=(8.5, 5.0), constrained_layout=True)
    every = max(1, data["y_m"].size // 60)
    for k, z in enumerate(data["z_m"]):
        (line,) = ax.plot(
            data["y_m"], data["w_direct_mps"][k], lw=1.6, label=f"z = {z:.1f} m ({z / b:+.2f} b) below apex"
        )
        ax.plot(data["y_m"][::every], data["w_table_mps"][k][::every], "o", ms=3, color=line.get_color(), mfc="none")
    ax.axhline(0.0, color="0.5", lw=0.8)
    for s in (-0.5 * b, 0.5 * b):
        ax.axvline(s, color="0.6", lw=0.8, ls=":")
    ax.plot([], [], "o", color="0.3", mfc="none", ms=3, label="table interpolation (FMU)")
    ax.plot([], [], "-", color="0.3", label="kernel over the table's segments")
    ax.set_xlabel("y, spanwise position (m, starboard positive); dotted: tanker wing tips")
    ax.set_ylabel("downwash W_w (m/s, positive down)")
    ax.set_title(f"Spanwise downwash at x = {x:.1f} m ({x_spans:g} spans, behind the apex)\n{_condition(table)}")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="lower center", ncol=2)
    sec = ax.secondary_xaxis("top", functions=(lambda y: y / (0.5 * b), lambda s: s * 0.5 * b))
    sec.set_xlabel("y / (b/2)")
    return _save(fig, path)


# ---------------------------------------------------------------------------------- cross-sections
def wake_crossings(table: WakeTable, x_m, free_wake_only=True):
    """Where the table's wake crosses the plane x = ``x_m``: (y_m (k,), z_m (k,), gamma_m2ps (k,)).

    gamma_m2ps is each crossing's circulation, positive by the right-hand rule about the
    downstream direction -x (so the starboard tip vortex is positive). When meta gives the
    generator's segment layout (:func:`aarwake.tanker.layout.line_vortices`) and ``free_wake_only``,
    these are the line vortices' crossings (the runtime's
    :func:`~aarwake.runtime.landmark_record.line_vortex_crossings`, over the marched wake and its
    far-wake extension), port to starboard at the trailing edge, so that joining them traces the
    sheet; otherwise every segment crossing the plane, in the file's segment order (sorted by line
    vortex with the layout).
    """
    try:
        lines = line_vortices(table)
    except WakeTableError:  # not a generator's table (e.g. a stand-in): the file's order
        lines = None
    seg = np.asarray(table.segments_m, float)
    if lines is not None and free_wake_only:
        n_rows, n_f = lines.points_T_m.shape[:2]
        far_end = seg[lines.first_segment + (n_rows - 1) * n_f :][:n_f, 1]  # each extension's end
        try:
            yz = line_vortex_crossings(np.concatenate((lines.points_T_m, far_end[None])), x_m)
            return yz[:, 0], yz[:, 1], lines.gamma_m2ps
        except LandmarkError:  # the plane misses some line vortex (ahead of its trailing edge, or beyond the wake)
            pass
    xa, xb = seg[:, 0, 0], seg[:, 1, 0]
    lo, hi = np.minimum(xa, xb), np.maximum(xa, xb)
    hit = (lo <= x_m) & (x_m < hi) & (hi > lo)
    index = np.nonzero(hit)[0]
    if lines is not None:
        first, n_f = lines.first_segment, lines.n
        if free_wake_only:
            index = index[index >= first]
        index = index[np.argsort((index - first) % n_f, kind="stable")]
    a, c = seg[index, 0], seg[index, 1]
    t = (x_m - a[:, 0]) / (c[:, 0] - a[:, 0])
    p = a + t[:, None] * (c - a)
    # strength about the downstream direction (-x), whichever way the segment is stored
    sense = np.sign(a[:, 0] - c[:, 0])
    return p[:, 1], p[:, 2], sense * table.gamma_m[index] * table.V_ref_mps


def _vortex_centroid(y, z, gamma):
    """Circulation-weighted centroid (y, z) of the starboard line vortices, or None."""
    st = (y > 0) & (gamma != 0)
    if not np.any(st) or abs(gamma[st].sum()) == 0:
        return None
    w = gamma[st]
    return float((w * y[st]).sum() / w.sum()), float((w * z[st]).sum() / w.sum())


def plot_wake_cross_sections(table=None, path="wake_cross_sections.png", stations_spans=None) -> Path:
    """The rolled-up wake (the table's segments) crossing planes x = const behind the tanker.

    ``stations_spans``: distances behind the apex in spans (default 0.5, 1, 2, 3, 4, 5;
    those the table's segments reach are drawn).
    """
    table = load_or_default(table)
    b = table.span_m
    if stations_spans is None:
        stations_spans = (0.5, 1.0, 2.0, 3.0, 4.0, 5.0)
    data = []
    for s in stations_spans:
        y, z, g = wake_crossings(table, -abs(s) * b)
        if y.size:
            data.append((abs(s), y, z, g))
    if not data:
        raise PlotError("none of the stations crosses the table's segments; choose stations inside the wake")
    ncol = min(3, len(data))
    nrow = math.ceil(len(data) / ncol)
    fig, axes = plt.subplots(
        nrow,
        ncol,
        figsize=(4.2 * ncol, 3.3 * nrow + 0.6),
        sharex=True,
        sharey=True,
        squeeze=False,
        constrained_layout=True,
    )
    z_all = np.concatenate([d[2] for d in data])
    pad = max(0.02 * b, 0.1 * (z_all.max() - z_all.min()))
    for ax, (s, y, z, g) in zip(axes.flat, data):
        sheet = g != 0
        ax.plot(y[sheet] / b, z[sheet], "-", color="tab:blue", lw=0.8)
        ax.plot(y[sheet] / b, z[sheet], ".", color="tab:blue", ms=3)
        c = _vortex_centroid(y, z, g)
        if c is not None:
            for sign in (1, -1):
                ax.plot(sign * c[0] / b, c[1], "x", color="tab:red", ms=8, mew=2)
        ax.set_title(f"x = {-s * b:.1f} m ({s:g} spans behind)", fontsize=9)
        ax.grid(True, alpha=0.3)
    for ax in axes.flat[len(data) :]:
        ax.set_visible(False)
    axes[0, 0].set_ylim(z_all.max() + pad, z_all.min() - pad)  # z down: "down" is down
    for ax in axes[-1]:
        ax.set_xlabel("y / b (starboard positive)")
    for ax in axes[:, 0]:
        ax.set_ylabel("z (m, down positive)")
    axes.flat[0].plot([], [], ".-", color="tab:blue", label="line vortices (sheet)")
    axes.flat[0].plot([], [], "x", color="tab:red", label="centroid of each side's circulation")
    axes.flat[0].legend(fontsize=7, loc="lower left")
    fig.suptitle(
        f"Wake cross-sections behind the tanker (vertical scale exaggerated)\n{_condition(table)}", fontsize=10
    )
    return _save(fig, path)


def plot_tip_vortex_rollup(
    table=None, path="tip_vortex_rollup.png", stations_spans=None, half_width_spans=0.08
) -> Path:
    """The starboard tip of the sheet at the same stations, true to scale: the tip vortex rolling up.

    Each panel is a square of half-width ``half_width_spans`` spans (equal scales) centred on
    the strongest starboard line vortex (the one shed at the tip, where the loading falls
    fastest); the line joins the line vortices in order, so the spiral of the roll-up shows.
    """
    table = load_or_default(table)
    b = table.span_m
    if stations_spans is None:
        stations_spans = (0.5, 1.0, 2.0, 3.0, 4.0, 5.0)
    data = [(abs(s),) + wake_crossings(table, -abs(s) * b) for s in stations_spans]
    data = [d for d in data if d[1].size]
    if not data:
        raise PlotError("none of the stations crosses the table's segments; choose stations inside the wake")
    h = half_width_spans * b
    ncol = min(3, len(data))
    nrow = math.ceil(len(data) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.0 * ncol, 4.0 * nrow + 0.6), squeeze=False, constrained_layout=True)
    for ax, (s, y, z, g) in zip(axes.flat, data):
        tip = int(np.argmax(np.where(y > 0, g, -np.inf)))
        cy, cz = y[tip], z[tip]
        near = (np.abs(y - cy) <= 1.5 * h) & (np.abs(z - cz) <= 1.5 * h) & (y > 0)
        ax.plot(y[near], z[near], "-", color="tab:blue", lw=0.8)
        sc = ax.scatter(y[near], z[near], c=g[near], cmap="viridis", s=12, zorder=3)
        ax.plot(cy, cz, "o", mfc="none", mec="tab:red", ms=9, label="strongest line vortex (the tip's)")
        ax.set_xlim(cy - h, cy + h)
        ax.set_ylim(cz + h, cz - h)  # z down: "down" is down
        ax.set_aspect("equal")
        ax.set_title(f"x = {-s * b:.1f} m ({s:g} spans behind)", fontsize=9)
        ax.set_xlabel("y (m, starboard)")
        ax.set_ylabel("z (m, down)")
        ax.grid(True, alpha=0.3)
    for ax in axes.flat[len(data) :]:
        ax.set_visible(False)
    fig.colorbar(sc, ax=axes, label="line-vortex strength (m^2/s, right-hand about -x)", shrink=0.8)
    axes.flat[0].legend(fontsize=7, loc="lower left")
    fig.suptitle(
        f"Roll-up of the starboard tip vortex, true to scale ({2 * h:.1f} m squares)\n{_condition(table)}", fontsize=10
    )
    return _save(fig, path)


# ---------------------------------------------------------------------------------- Oyz contours


def draw_oyz_contour(fig, ax, table, x_m, component=2, n_y=241, n_z=161):
    """Draw the wake velocity component ``component`` (1: sidewash V_w, 2: downwash W_w; m/s) of
    ``table`` in the Oyz plane at x = ``x_m`` onto ``ax``, seen from behind (z down, tips dotted)."""
    b = table.span_m
    (_, _), _, (z_lo, z_hi) = table.bounds_m
    Y, Z, values = oyz_velocity_mps(table, x_m, component, n_y, n_z)
    name = {2: "downwash W_w (m/s, positive down)", 1: "sidewash V_w (m/s, positive to starboard)"}[component]
    cy, cz, cg = wake_crossings(table, x_m)
    filled_velocity_contours(fig, ax, Y, Z, values, name.split(" (")[0] + " (m/s)")
    ax.contour(Y, Z, values, levels=[0.0], colors="k", linewidths=0.6)
    if cy.size:
        ax.plot(cy[cg != 0], cz[cg != 0], ".", color="k", ms=2, label="wake line vortices")
        ax.legend(fontsize=8, loc="lower left")
    for s in (-0.5 * b, 0.5 * b):
        ax.axvline(s, color="0.4", lw=0.8, ls=":")
    ax.set_ylim(z_hi, z_lo)  # z down: "down" is down
    ax.set_ylabel("z (m, below apex positive)")
    ax.set_title(name + "; black line: zero", fontsize=10)
    ax.set_aspect("equal")


def plot_oyz_contours(table=None, path="oyz_contours.png", x_spans=-1.0, n_y=241, n_z=161) -> Path:
    """Downwash W_w and sidewash V_w (m/s) in the Oyz plane at x = ``x_spans`` spans, from the table."""
    table = load_or_default(table)
    x = _station_in_grid(table, x_spans)
    fig, axes = plt.subplots(2, 1, figsize=(8.5, 8.0), sharex=True, constrained_layout=True)
    for ax, comp in ((axes[0], 2), (axes[1], 1)):
        draw_oyz_contour(fig, ax, table, x, comp, n_y, n_z)
    axes[1].set_xlabel("y (m, starboard positive); dotted: tanker wing tips")
    fig.suptitle(
        f"Wake velocity in the Oyz plane at x = {x:.1f} m ({x_spans:g} spans), seen from behind\n"
        f"{_condition(table)}; colour scale clipped at the 99th percentile",
        fontsize=10,
    )
    return _save(fig, path)


# ---------------------------------------------------------------------------------- all of them
WAKE_PLOTS.update(
    {
        "fig1": (plot_spanwise_downwash, "fig1_spanwise_downwash.png"),
        "sections": (plot_wake_cross_sections, "wake_cross_sections.png"),
        "tip": (plot_tip_vortex_rollup, "tip_vortex_rollup.png"),
        "oyz": (plot_oyz_contours, "oyz_contours.png"),
    }
)


def plot_wake(table=None, out_dir=".", which=None, x_spans=-1.0):
    """Write the wake plots named in ``which`` (default all of :data:`WAKE_PLOTS`) into ``out_dir``."""
    table = load_or_default(table)
    out_dir = Path(out_dir)
    which = list(WAKE_PLOTS) if which is None else list(which)
    unknown = [w for w in which if w not in WAKE_PLOTS]
    if unknown:
        raise PlotError(f"unknown plot(s) {', '.join(unknown)}; choose from {', '.join(WAKE_PLOTS)}")
    written = []
    for name in which:
        func, file_name = WAKE_PLOTS[name]
        kwargs = {"x_spans": x_spans} if name in ("fig1", "oyz") else {}
        written.append(func(table, out_dir / file_name, **kwargs))
    return written


def plot_study(study_dir="study"):
    """The note's Fig. 4 and the |dCl| error map, redrawn from a study folder (:func:`aarwake.receiver.study.plot_study`).

    ``study_dir`` holds the results of ``aarwake study`` (study.csv, study.json); the PNGs are
    written there. Returns their paths.
    """
    from .receiver import study  # lazy: the study needs the receiver model and numba

    return study.plot_study(study_dir)
