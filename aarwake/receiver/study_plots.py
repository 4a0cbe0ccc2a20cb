"""The study's plots: the note's Fig. 4, the |dCl| map with the regions, and the span-ratio curve (PNG)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from ..files import atomic_output
from .regions import CRITERION_CL, region_rule

__all__ = ["plot_study", "fig4_heights"]

#: Fig. 4 draws every height of a map with at most this many (as the note's Fig. 4 does), else the chosen ones
FIG4_MAX_HEIGHTS = 4


def _savefig(fig, path):
    with atomic_output(path) as fh:
        fig.savefig(fh, format="png", dpi=130)
    return Path(path)


def _cell_edges(centres, single_width):
    """Edges (n + 1,) of cells around sorted centres (n,): midpoints inside, half a spacing outside.

    A single centre gets a cell ``single_width`` wide.
    """
    c = np.asarray(centres, float)
    if c.size == 1:
        return c[0] + np.array([-0.5, 0.5]) * single_width
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate(([c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]))


def fig4_heights(computed_m, chosen_m):
    """The heights, m, that Fig. 4 draws: every one of ``computed_m`` (the map's heights) when there
    are at most :data:`FIG4_MAX_HEIGHTS`, else those of ``chosen_m`` (the study's ``fig4_heights_m``)
    the map computed (or its first :data:`FIG4_MAX_HEIGHTS` when it computed none of them)."""
    computed = sorted({float(z) for z in computed_m})
    if len(computed) <= FIG4_MAX_HEIGHTS:
        return computed
    chosen = [float(h) for h in chosen_m if np.isclose(computed, h).any()]
    return chosen or computed[:FIG4_MAX_HEIGHTS]


def plot_study(out_dir, fig4_heights_m=None):
    """Draw the study's PNGs from ``study.csv``, ``study.json`` and ``span_ratio.csv`` in ``out_dir``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm
    from matplotlib.patches import Circle

    out_dir = Path(out_dir)
    doc = json.loads((out_dir / "study.json").read_text())
    with open(out_dir / "study.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    col = {}
    for k in rows[0]:
        try:
            col[k] = np.array([float(r[k]) for r in rows])
        except ValueError:  # the region names and the True/False flags
            continue
    trimmed = np.array([r["trimmed"] == "True" for r in rows])
    computed_z_m = col["z_m"]
    col = {k: v[trimmed] for k, v in col.items()}
    feat = doc["wake_features"]
    bR = doc["receiver"]["span_m"]
    yc, zc = feat["tip_centre_yz_m"]
    kink = feat.get("kink_yz_m")  # None: a trailing edge without a kink
    x_spans = float(doc["settings"].get("x_spans", 1.0))
    behind = "one span" if x_spans == 1.0 else f"{x_spans:g} spans"
    if fig4_heights_m is None:
        heights = fig4_heights(computed_z_m, doc["settings"]["fig4_heights_m"])
    else:
        heights = list(fig4_heights_m)
    paths = []
    # the third model, the receiver-loads FMU's, where the study ran it (loads_model.csv, same rows)
    loads = None
    if (out_dir / "loads_model.csv").is_file() and "loads_model" in doc:
        with open(out_dir / "loads_model.csv", newline="") as fh:
            loads = np.array([float(r["Cl_loads"]) for r in csv.DictReader(fh)])
        if loads.size != trimmed.size:
            loads = None  # a file of another run
        else:
            loads = loads[trimmed]

    # the note's Fig. 4: rolling moment against y, exact and single point, several heights
    fig, ax = plt.subplots(figsize=(7.5, 4.8), constrained_layout=True)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, zh in enumerate(heights):
        m = np.isclose(col["z_m"], zh)
        if not m.any():
            continue
        o = np.argsort(col["y_m"][m])
        c = colours[k % len(colours)]
        ax.plot(col["y_m"][m][o], col["Cl_exact"][m][o], "-", color=c, label=f"z = {zh:g} m, exact")
        ax.plot(col["y_m"][m][o], col["Cl_sp"][m][o], "o--", ms=3, color=c, label=f"z = {zh:g} m, single point")
        if loads is not None:
            ax.plot(col["y_m"][m][o], loads[m][o], "x", ms=5, color=c, label=f"z = {zh:g} m, loads FMU")
    ax.axvline(yc, color="0.4", lw=0.8, ls=":")
    ax.text(yc, ax.get_ylim()[1], " tip vortex", va="top", fontsize=8)
    if kink is not None:
        ax.axvline(kink[0], color="0.4", lw=0.8, ls="-.")
        ax.text(kink[0], ax.get_ylim()[1], " kink", va="top", fontsize=8)
    ax.set_xlabel("y, m (starboard of the tanker's centreline)")
    ax.set_ylabel("rolling moment coefficient Cl")
    # two lines: a receiver's and a tanker's full names do not fit one line of the figure's width
    ax.set_title(f"{doc['receiver']['name']}\n{behind} behind the {doc['table']['tanker']}", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    paths.append(_savefig(fig, out_dir / "fig4_rolling_moment.png"))
    plt.close(fig)

    # |dCl| over the Oyz plane against the criterion, with the regions
    ys, zs = np.unique(col["y_m"]), np.unique(col["z_m"])
    D = np.full((zs.size, ys.size), np.nan)
    iy, iz = np.searchsorted(ys, col["y_m"]), np.searchsorted(zs, col["z_m"])
    D[iz, iy] = np.abs(col["dCl_sp"])
    fig, ax = plt.subplots(figsize=(8, 4.8))
    floor = CRITERION_CL * 1e-2
    # cells centred on the positions (what shading="nearest" draws), built here so that a map of
    # one height or one y still has cells: one receiver span tall or wide
    y_edges, z_edges = _cell_edges(ys, bR), _cell_edges(zs, bR)
    pc = ax.pcolormesh(
        y_edges,
        z_edges,
        np.maximum(D, floor),
        shading="flat",
        cmap="viridis",
        norm=LogNorm(vmin=floor, vmax=max(np.nanmax(D), 10 * CRITERION_CL)),
    )
    fig.colorbar(pc, ax=ax, label="|Cl single point - Cl exact|")
    if min(D.shape) >= 2:  # a contour needs a 2-D map
        ax.contour(ys, zs, D, levels=[CRITERION_CL], colors="w", linewidths=1.5)
    rule = doc["summary"].get("region_rule_spans", region_rule())  # (results written before it was recorded)
    ax.add_patch(Circle((yc, zc), rule["tip_radius"] * bR, fill=False, ec="r", lw=1.2, ls="--"))
    if kink is not None:
        ax.add_patch(Circle(tuple(kink), rule["kink_radius"] * bR, fill=False, ec="orange", lw=1.2, ls="--"))
    fil = np.asarray(doc["wake_features"]["line_vortices_yz_m"])
    sheet = fil[fil.shape[0] // 2 :]
    # the sheet's band drawn where the sheet is still a sheet (y increasing), before the roll-up
    flat = sheet[: int(np.argmax(np.diff(sheet[:, 0]) <= 0)) + 1] if np.any(np.diff(sheet[:, 0]) <= 0) else sheet
    h = rule["sheet_half_thickness"] * bR
    for sign in (-1.0, 1.0):  # edges, not a fill: a fill vanishes on the colour map
        ax.plot(
            flat[:, 0],
            flat[:, 1] + sign * h,
            color="c",
            lw=1.0,
            ls="--",
            label=f"sheet band: +- {rule['sheet_half_thickness']:g} b_R" if sign > 0 else None,
        )
    st = fil[:, 0] >= 0
    ax.plot(fil[st, 0], fil[st, 1], "k.", ms=2, label="line vortices (table segments)")
    ax.plot([yc], [zc], "r+", ms=10, label=f"tip-vortex centre; circle: {rule['tip_radius']:g} b_R")
    if kink is not None:
        ax.plot(
            [kink[0]],
            [kink[1]],
            "x",
            color="orange",
            ms=8,
            label=f"kink's line vortex; circle: {rule['kink_radius']:g} b_R",
        )
    ax.plot([], [], "w-", label=f"|dCl| = {CRITERION_CL:g}")
    ax.set_xlim(*((y_edges[0], y_edges[-1]) if ys.size == 1 else (ys.min() - 0.5, ys.max() + 0.5)))
    z_lo, z_hi = (z_edges[0], z_edges[-1]) if zs.size == 1 else (zs.min() - 0.5, zs.max() + 0.5)
    ax.set_ylim(z_hi, z_lo)  # z down: keep down down
    ax.set_aspect("equal")
    ax.set_xlabel("y, m")
    ax.set_ylabel("z, m (below the wing apex)")
    ax.set_title(f"Single-point rolling-moment error, {behind} behind the tanker", fontsize=9)
    ax.legend(fontsize=7, loc="lower left", facecolor="0.85")
    fig.tight_layout()
    paths.append(_savefig(fig, out_dir / "dCl_map.png"))
    plt.close(fig)

    sr_path = out_dir / "span_ratio.csv"
    # a span_ratio.csv left by an earlier run in the folder is not this study's: study.json
    # records whether this one made it
    if sr_path.exists() and "span_ratio" in doc:
        with open(sr_path, newline="") as fh:
            sr = list(csv.DictReader(fh))
        r = np.array([float(x["span_ratio"]) for x in sr])
        fig, ax = plt.subplots(figsize=(6.5, 4.2))
        ax.semilogy(r, [float(x["max_abs_dCl"]) for x in sr], "o-", label="max |dCl| over the map")
        ax.semilogy(r, [float(x["p90_abs_dCl"]) for x in sr], "d-", label="90th percentile of |dCl|")
        ax.semilogy(r, [float(x["median_abs_dCl"]) for x in sr], "s-", label="median |dCl|")
        ax.axhline(CRITERION_CL, color="k", ls="--", lw=0.8, label=f"criterion {CRITERION_CL:g}")
        ax2 = ax.twinx()
        ax2.plot(r, [100 * float(x["fraction_over_criterion"]) for x in sr], "^:", color="C3")
        ax2.set_ylabel("positions over the criterion, %", color="C3")
        ax2.set_ylim(0, 100)
        ax.set_xlabel("span ratio b_receiver / b_tanker")
        ax.set_ylabel("|Cl single point - Cl exact|")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8, loc="upper left")
        fig.tight_layout()
        paths.append(_savefig(fig, out_dir / "span_ratio.png"))
        plt.close(fig)
    return paths
