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
- :func:`plot_span_loading`: the tanker's span loading c cl / c_mean (and Gamma / (V b))
  against 2y/b from its lattice solution, the trailing-edge kink marked, with the elliptic
  loading of the same CL (needs the tanker file, not the table).
- :func:`plot_axes_drawing`: the tanker and receiver axes, the Euler angles and the sign of the
  wake velocity (the drawing of docs/conventions.md).

The note's Fig. 4 and the error map of the single-point model come from
:mod:`aarwake.receiver.study`; :func:`plot_study` calls it.

Axes everywhere are the tanker axes T of docs/conventions.md: x forward, y starboard, z down,
origin at the wing apex; plots of the Oyz plane keep "down" down (z axis inverted).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

import matplotlib

matplotlib.use("Agg")  # PNG only: no display needed, works on a headless CI machine
import matplotlib.pyplot as plt  # noqa: E402

from .runtime.table import WakeTable, WakeTableError, load_table  # noqa: E402
from .files import atomic_output
from .shipped import default_table_path
from .tanker.layout import line_vortices, row_layout
from .errors import PlotError  # noqa: E402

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

_DPI = 150


def load_or_default(table=None) -> WakeTable:
    """A WakeTable as given, or loaded from a path, or the shipped table when None."""
    if isinstance(table, WakeTable):
        return table
    return load_table(default_table_path() if table is None else table)


def _save(fig, path) -> Path:
    """Write a figure to ``path`` as PNG atomically (:func:`aarwake.files.atomic_output`) and close it."""
    path = Path(path)
    try:
        with atomic_output(path) as fh:
            fig.savefig(fh, format="png", dpi=_DPI)
    finally:
        plt.close(fig)
    return path


def _condition(table: WakeTable) -> str:
    """One line naming the tanker and flight condition, for titles."""
    m = table.meta
    parts = [str(m.get("tanker", "tanker"))]
    if "mach" in m:
        parts.append(f"M = {float(m['mach']):g}")
    if "CL" in m:
        parts.append(f"CL = {float(m['CL']):g}")
    parts.append(f"V = {table.V_ref_mps:.1f} m/s")
    return ", ".join(parts)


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
    """Where the table's segments cross the plane x = ``x_m``: (y_m (k,), z_m (k,), gamma_m2ps (k,)).

    gamma_m2ps is each crossing segment's circulation, positive by the right-hand rule about
    the downstream direction -x (so the starboard tip vortex is positive). When meta gives the
    generator's segment layout (:func:`aarwake.tanker.layout.line_vortices`), only the free
    (marched) wake is used with ``free_wake_only`` and the crossings are sorted by line vortex,
    port to starboard at the trailing edge, so that joining them traces the sheet; otherwise
    they come in the file's segment order.
    """
    seg = table.segments_m
    xa, xb = seg[:, 0, 0], seg[:, 1, 0]
    lo, hi = np.minimum(xa, xb), np.maximum(xa, xb)
    hit = (lo <= x_m) & (x_m < hi) & (hi > lo)
    index = np.nonzero(hit)[0]
    try:
        lines = line_vortices(table)
    except WakeTableError:  # not a generator's table (e.g. a stand-in): the file's order
        lines = None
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
def _symmetric_levels(values, percentile=99.0):
    """Levels symmetric about 0 up to the ``percentile`` of |values|, at a round step."""
    from matplotlib.ticker import MaxNLocator

    top = float(np.nanpercentile(np.abs(values), percentile))
    if not top > 0:
        top = 1.0
    levels = MaxNLocator(nbins=20, steps=[1, 2, 2.5, 5, 10], symmetric=True).tick_values(-top, top)
    return levels[(levels >= -top * 1.2) & (levels <= top * 1.2)]


def draw_oyz_contour(fig, ax, table, x_m, component=2, n_y=241, n_z=161):
    """Draw the wake velocity component ``component`` (1: sidewash V_w, 2: downwash W_w; m/s) of
    ``table`` in the Oyz plane at x = ``x_m`` onto ``ax``, seen from behind (z down, tips dotted)."""
    b = table.span_m
    (_, _), (y_lo, y_hi), (z_lo, z_hi) = table.bounds_m
    y = np.linspace(y_lo, y_hi, n_y)
    z = np.linspace(z_lo, z_hi, n_z)
    Y, Z = np.meshgrid(y, z, indexing="xy")
    pts = np.stack((np.full_like(Y, x_m), Y, Z), axis=-1)
    vel, _, _ = table.interpolate(pts)
    values = vel[..., component] * table.V_ref_mps
    name = {2: "downwash W_w (m/s, positive down)", 1: "sidewash V_w (m/s, positive to starboard)"}[component]
    cy, cz, cg = wake_crossings(table, x_m)
    levels = _symmetric_levels(values)
    cs = ax.contourf(Y, Z, np.clip(values, levels[0], levels[-1]), levels=levels, cmap="RdBu_r", extend="both")
    ax.contour(Y, Z, values, levels=[0.0], colors="k", linewidths=0.6)
    fig.colorbar(cs, ax=ax, label=name.split(" (")[0] + " (m/s)")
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


# ---------------------------------------------------------------------------------- span loading
def span_loading(solution):
    """The tanker's span loading from its lattice solution (:func:`aarwake.tanker.model.solve_tanker`), a dict.

    Keys: ``eta`` (n_strips,) = 2y/b at the strip centres, port to starboard; ``ccl_over_cmean``
    = c cl / c_mean = 2 Gamma / (V c_mean); ``gamma_over_Vb`` = Gamma / (V b); ``width_eta`` each
    strip's width in 2y/b; ``elliptic`` the elliptic loading of the same CL at ``eta``,
    (4 CL / pi) sqrt(1 - eta^2); ``breaks_eta`` the wing's interior sections (the trailing-edge kink
    of a [planform] file) at +-2y/b; ``CL`` the lattice's lift coefficient.
    """
    t = solution.tanker
    b, V = t.span_m, t.flight.V_mps
    y, gamma, ccl = solution.span_loading()
    lat = solution.lattice
    width = lat.strip_width_m[np.argsort(lat.strip_centre_m[:, 1])]
    eta = 2.0 * y / b
    CL = float(solution.coefficients["CL"])
    wing = next((s for s in t.aircraft.surfaces if s.kind == "wing"), t.aircraft.surfaces[0])
    breaks = sorted({abs(float(sec.le_m[1])) for sec in wing.sections[1:-1]})
    return {
        "eta": eta,
        "ccl_over_cmean": ccl,
        "gamma_over_Vb": gamma / (V * b),
        "width_eta": 2.0 * width / b,
        "elliptic": 4.0 * CL / math.pi * np.sqrt(np.clip(1.0 - eta * eta, 0.0, None)),
        "breaks_eta": [2.0 * yb / b for yb in breaks],
        "CL": CL,
    }


def plot_span_loading(tanker=None, path="span_loading.png") -> Path:
    """The tanker's spanwise loading c cl / c_mean (and Gamma / (V b)) against 2y/b, kink marked.

    ``tanker``: a tanker TOML path (default the shipped VC10 file) or a solved
    :class:`aarwake.tanker.model.TankerSolution`. The wing is solved as for the table (lattice core,
    Prandtl-Glauert, alpha for the file's CL); the elliptic loading of the same CL is drawn
    for comparison.
    """
    from .tanker.model import TankerSolution, load_tanker, solve_tanker  # the lattice core
    from .shipped import default_tanker_path

    if isinstance(tanker, TankerSolution):
        sol = tanker
    else:
        sol = solve_tanker(load_tanker(default_tanker_path() if tanker is None else tanker))
    data = span_loading(sol)
    t = sol.tanker
    b, c_mean = t.span_m, t.mean_chord_m
    fig, ax = plt.subplots(figsize=(8.5, 5.0), constrained_layout=True)
    # each strip's value drawn across the strip (the strips tile the span, port to starboard)
    edges = np.concatenate(([data["eta"][0] - 0.5 * data["width_eta"][0]], data["eta"] + 0.5 * data["width_eta"]))
    ax.stairs(
        data["ccl_over_cmean"],
        edges,
        color="tab:blue",
        lw=1.4,
        label=f"lattice, {data['eta'].size} strips (Prandtl-Glauert at M = {t.flight.mach:g})",
    )
    ax.plot(data["eta"], data["ccl_over_cmean"], ".", color="tab:blue", ms=3)
    fine = np.linspace(-1.0, 1.0, 401)
    ax.plot(
        fine,
        4.0 * data["CL"] / math.pi * np.sqrt(1.0 - fine * fine),
        "--",
        color="0.45",
        label="elliptic loading of the same CL",
    )
    for e in data["breaks_eta"]:
        for sign in (-1, 1):
            ax.axvline(
                sign * e,
                color="tab:red",
                lw=1.0,
                ls="-.",
                label=f"section break (trailing-edge kink), 2y/b = +-{e:.3f}" if sign == 1 else None,
            )
    ax.set_xlim(-1.02, 1.02)
    ax.set_ylim(0.0, None)
    ax.set_xlabel("2y/b (starboard positive)")
    ax.set_ylabel("c cl / c_mean = 2 Gamma / (V c_mean)")
    # Gamma / (V b) = (c cl / c_mean) c_mean / (2 b): the same curve on a second scale
    k = c_mean / (2.0 * b)
    ax.secondary_yaxis("right", functions=(lambda v: v * k, lambda g: g / k)).set_ylabel("Gamma / (V b)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="lower center")
    ax.set_title(
        f"Span loading of the {t.aircraft.name}\nM = {t.flight.mach:g}, CL = {data['CL']:.3f}, "
        f"alpha = {math.degrees(sol.alpha_rad):.3f} deg, b = {b:g} m, c_mean = {c_mean:.3f} m",
        fontsize=10,
    )
    return _save(fig, path)


# ---------------------------------------------------------------------------------- axes drawing
def _arrow(ax, origin, vec, label, color, offset=(0.0, 0.0)):
    ox, oy = origin
    ax.annotate(
        "",
        xy=(ox + vec[0], oy + vec[1]),
        xytext=(ox, oy),
        arrowprops=dict(arrowstyle="-|>", color=color, lw=1.8, mutation_scale=14),
    )
    ax.text(
        ox + 1.12 * vec[0] + offset[0],
        oy + 1.12 * vec[1] + offset[1],
        label,
        color=color,
        fontsize=10,
        ha="center",
        va="center",
        fontweight="bold",
    )


def _out_of_page(ax, origin, label, color, into=True, size=1.0):
    """The usual symbols for an axis normal to the page: a cross (into) or a dot (out of it)."""
    ox, oy = origin
    ax.add_patch(plt.Circle((ox, oy), 0.9 * size, fill=False, color=color, lw=1.5))
    if into:
        d = 0.6 * size
        ax.plot([ox - d, ox + d], [oy - d, oy + d], color=color, lw=1.5)
        ax.plot([ox - d, ox + d], [oy + d, oy - d], color=color, lw=1.5)
    else:
        ax.plot(ox, oy, "o", color=color, ms=3)
    ax.text(ox + 1.6 * size, oy - 1.6 * size, label, color=color, fontsize=10, fontweight="bold")


def _view(ax, title, xlabel, ylabel, xlim, ylim):
    """Limits (a reversed ylim keeps z down), equal scales, title and labels of one view."""
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=11)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)


def _plan_outlines(aircraft, kinds=("wing",), x_origin_m=0.0):
    """Plan-view outlines [(y, x), ...] in tanker-axis directions (x forward), m, of the surfaces
    of ``aircraft`` (AVL axes, x aft) of the given kinds, mirrored ones drawn on both sides, with
    x measured forward of ``x_origin_m`` (AVL x): the drawing shows the modelled planform."""
    outlines = []
    for surface in aircraft.surfaces:
        if surface.kind not in kinds:
            continue
        le = [(sec.le_m[1], x_origin_m - sec.le_m[0]) for sec in surface.sections]
        te = [(sec.le_m[1], x_origin_m - sec.le_m[0] - sec.chord_m) for sec in surface.sections]
        ring = le + te[::-1]
        if surface.mirror:
            ring = ring + [(-yy, xx) for yy, xx in te + le[::-1]]
        ring.append(ring[0])
        y, x = np.array(ring).T
        outlines.append((y, x))
    return outlines


def _rotate(y, x, angle_rad):
    """Rotate plan-view points (y right, x up) by a yaw angle (nose to starboard positive)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return c * y + s * x, -s * y + c * x


def plot_axes_drawing(path="axes_and_signs.png", tanker=None, receiver=None) -> Path:
    """Tanker axes T, receiver axes R, the Euler angles and the wake-velocity signs (3 views).

    The planforms are those of the tanker and receiver files (default the shipped VC10 and
    Tornado), the tanker's wing apex at the origin and the receiver's CG one span behind. The
    receiver's attitude is exaggerated (psi 12, theta 8, phi 15 deg) so the angles show; every
    arrow is drawn from the rows of L_RT (:func:`aarwake.runtime.frames.dcm_receiver_from_tanker`), so
    the drawing cannot disagree with the code.
    """
    from .runtime.frames import dcm_receiver_from_tanker
    from .lattice.geometry import load_aircraft
    from .shipped import default_receiver_path
    from .shipped import default_tanker_path
    from .tanker.model import load_tanker

    tanker_aircraft = load_tanker(default_tanker_path() if tanker is None else tanker).aircraft
    receiver_aircraft = load_aircraft(default_receiver_path() if receiver is None else receiver)
    b, br = tanker_aircraft.b_ref_m, receiver_aircraft.b_ref_m
    cg_x_avl_m = (receiver_aircraft.cg_m or receiver_aircraft.ref_point_m)[0]
    L = 0.2 * b
    xr, zr = -b, 0.15 * b  # the receiver one span behind, below the apex
    fig = plt.figure(figsize=(15.0, 9.0), constrained_layout=True)
    grid = fig.add_gridspec(2, 2, width_ratios=[1.0, 1.25])
    top, side, rear = fig.add_subplot(grid[:, 0]), fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[1, 1])
    blue, red, green = "tab:blue", "tab:red", "tab:green"

    # top view: x forward up the page, y starboard to the right, z down into the page
    ax = top
    psi = math.radians(12.0)
    R = dcm_receiver_from_tanker(0.0, 0.0, psi)  # rows: x_R, y_R, z_R in tanker components
    for y, x in _plan_outlines(tanker_aircraft):
        ax.fill(y, x, color="0.85", ec="0.4")
    for y, x in _plan_outlines(receiver_aircraft, ("wing", "tailplane"), x_origin_m=cg_x_avl_m):
        yr, xr_ = _rotate(y, x, psi)
        ax.fill(yr, xr_ + xr, color="#cfe0f5", ec=blue)
    _arrow(ax, (0, 0), (0, L), "x_T", "k", (3.0, 0))
    _arrow(ax, (0, 0), (L, 0), "y_T", "k", (0, -2.5))
    _out_of_page(ax, (-9, 4), "z_T: down,\ninto the page", "k", into=True)
    _arrow(ax, (0, xr), (L * R[0, 1], L * R[0, 0]), "x_R", blue, (3.0, 0))
    _arrow(ax, (0, xr), (L * R[1, 1], L * R[1, 0]), "y_R", blue, (0, -2.5))
    ax.plot([0, 0], [xr, xr + 1.15 * L], color=blue, ls=":", lw=1)
    ax.text(-1.0, xr + 1.25 * L, "psi > 0: nose to starboard", color=blue, fontsize=9, ha="right")
    ax.annotate(
        "",
        xy=(-0.45 * b, -0.95 * b),
        xytext=(-0.45 * b, -0.45 * b),
        arrowprops=dict(arrowstyle="-|>", color=green, lw=1.5),
    )
    ax.text(-0.43 * b, -0.7 * b, "air streams\nalong -x_T\nat V_T", color=green, fontsize=9, ha="left")
    ax.text(
        0.0, xr - 0.22 * b, "receiver CG at x = -b\n(one span behind the apex)", color=blue, fontsize=9, ha="center"
    )
    ax.annotate(
        "tanker wing apex:\norigin of T",
        xy=(0.5, 0.5),
        xytext=(0.22 * b, 0.22 * b),
        fontsize=9,
        arrowprops=dict(arrowstyle="->", color="0.3"),
    )
    _view(
        ax, "Top view (from above)", "y_T (m, starboard)", "x_T (m, forward)", (-0.6 * b, 0.6 * b), (-1.35 * b, 0.4 * b)
    )

    # side view from starboard: x forward to the right, z down (axis inverted), y out of the page
    ax = side
    theta = math.radians(8.0)
    R = dcm_receiver_from_tanker(0.0, theta, 0.0)
    ax.plot([-10.0, 0.0], [0.0, 0.0], color="0.4", lw=5, solid_capstyle="round")
    chord = 6.0
    ax.plot(
        [xr - 0.6 * chord * R[0, 0], xr + 0.4 * chord * R[0, 0]],
        [zr - 0.6 * chord * R[0, 2], zr + 0.4 * chord * R[0, 2]],
        color=blue,
        lw=5,
        solid_capstyle="round",
    )
    _arrow(ax, (0, 0), (L, 0), "x_T", "k", (0, 2.0))
    _arrow(ax, (0, 0), (0, L), "z_T", "k", (3.0, 0))
    _out_of_page(ax, (-8, -5), "y_T: starboard, out of the page", "k", into=False)
    _arrow(ax, (xr, zr), (L * R[0, 0], L * R[0, 2]), "x_R", blue, (0, -2.0))
    _arrow(ax, (xr, zr), (L * R[2, 0], L * R[2, 2]), "z_R", blue, (3.0, 0))
    ax.plot([xr, xr + 1.15 * L], [zr, zr], color=blue, ls=":", lw=1)
    ax.text(xr + 1.2 * L, zr + 0.5, "theta > 0: nose up", color=blue, fontsize=9, va="center")
    _arrow(ax, (-0.55 * b, -0.05 * b), (0, 0.15 * b), "", red)
    ax.text(-0.53 * b, 0.03 * b, "W_w > 0:\ndownwash", color=red, fontsize=9, ha="left", va="center")
    ax.text(xr, zr + 0.12 * b, "receiver below the apex: z > 0", color=blue, fontsize=9, ha="center")
    _view(
        ax,
        "Side view (from starboard)",
        "x_T (m, forward)",
        "z_T (m, down)",
        (-1.35 * b, 0.45 * b),
        (0.42 * b, -0.2 * b),
    )

    # rear view (looking forward): y starboard to the right, z down (inverted), x into the page
    ax = rear
    phi = math.radians(15.0)
    R = dcm_receiver_from_tanker(phi, 0.0, 0.0)
    dz_tip = 0.5 * b * math.tan(math.radians(3.0))  # the tanker's dihedral: tips up (z < 0)
    ax.plot([-0.5 * b, 0, 0.5 * b], [-dz_tip, 0, -dz_tip], color="0.4", lw=5, solid_capstyle="round")
    half = 0.5 * br
    yc = 0.25 * b  # drawn off the centre line so that its axes stay clear of the tanker's
    ax.plot(
        [yc - half * R[1, 1], yc + half * R[1, 1]],
        [zr - half * R[1, 2], zr + half * R[1, 2]],
        color=blue,
        lw=5,
        solid_capstyle="round",
    )
    _arrow(ax, (0, 0), (L, 0), "y_T", "k", (0, -2.0))
    _arrow(ax, (0, 0), (0, L), "z_T", "k", (3.0, 0))
    _out_of_page(ax, (-8, -5), "x_T: forward, into the page", "k", into=True)
    _arrow(ax, (yc, zr), (L * R[1, 1], L * R[1, 2]), "y_R", blue, (0, 2.0))
    _arrow(ax, (yc, zr), (L * R[2, 1], L * R[2, 2]), "z_R", blue, (-3.0, 0))
    ax.plot([yc, yc + 1.15 * L], [zr, zr], color=blue, ls=":", lw=1)
    ax.text(yc, zr + 0.17 * b, "phi > 0: starboard wing down", color=blue, fontsize=9, ha="center")
    # P1w = dW_w/dy > 0: downwash growing to starboard, the flow an aircraft rolling to starboard feels
    ys = np.linspace(-0.45 * b, -0.15 * b, 4)
    for k, yy in enumerate(ys):
        ax.annotate(
            "",
            xy=(yy, 0.12 * b + (k + 1) * 0.025 * b),
            xytext=(yy, 0.12 * b),
            arrowprops=dict(arrowstyle="-|>", color=red, lw=1.3),
        )
    ax.text(-0.3 * b, 0.07 * b, "P1w = dW_w/dy > 0", color=red, fontsize=9, ha="center")
    _view(
        ax,
        "Rear view (from behind, looking forward)",
        "y_T (m, starboard)",
        "z_T (m, down)",
        (-0.6 * b, 0.6 * b),
        (0.42 * b, -0.2 * b),
    )
    fig.suptitle(
        "aarwake axes. Black: tanker axes T, origin at the wing apex, x along the flight path. "
        "Blue: receiver body axes R at its CG.\nEuler angles psi (yaw), theta (pitch), phi (bank), "
        "applied in that order (attitudes exaggerated).",
        fontsize=12,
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
