"""Plots of where the single-point model is trusted: the region rule over the Oyz plane, and the refuelling positions on it.

Both draw the downwash contours of :func:`aarwake.plots.plot_oyz_contours` (the table's interpolation) and shade where :func:`aarwake.runtime.landmarks.untrusted_reason` finds a
reason (the FMU's ``single_point_trusted`` false), with the landmarks marked. Commands:
``aarwake plot --which trust`` and ``aarwake plot --which positions``.
"""

from __future__ import annotations

import numpy as np

from pathlib import Path

from .plot_support import condition_line as _condition
from .plot_support import load_or_default, plt
from .plot_support import save_png as _save
from .plot_support import filled_velocity_contours, oyz_velocity_mps
from .runtime.landmarks import distances_point, untrusted_reason

__all__ = ["trusted_grid", "plot_trust_region", "plot_refuelling_positions"]


def trusted_grid(table, lm, rule, x_m, b_receiver_m, n_y=121, n_z=81):
    """(Y, Z, trusted) over the table's y-z box at x = ``x_m``: the FMU's single_point_trusted at each node."""
    (_, _), (y_lo, y_hi), (z_lo, z_hi) = table.bounds_m
    Y, Z = np.meshgrid(np.linspace(y_lo, y_hi, n_y), np.linspace(z_lo, z_hi, n_z), indexing="xy")
    ok = np.array(
        [
            untrusted_reason(rule, lm, x_m, distances_point(lm, x_m, y, z), b_receiver_m) is None
            for y, z in zip(Y.ravel().tolist(), Z.ravel().tolist())
        ]
    ).reshape(Y.shape)
    return Y, Z, ok


def _panel(ax, fig, table, lm, rule, x_m, b_receiver_m, title):
    (_, _), _, (z_lo, z_hi) = table.bounds_m
    filled_velocity_contours(fig, ax, *oyz_velocity_mps(table, x_m, 2), "downwash W_w (m/s)")
    TY, TZ, ok = trusted_grid(table, lm, rule, x_m, b_receiver_m)
    ax.contourf(TY, TZ, (~ok).astype(float), levels=[0.5, 1.5], colors="none", hatches=["///"])
    ax.contour(TY, TZ, ok.astype(float), levels=[0.5], colors="k", linewidths=1.0)
    tip, kink, sheet = lm.at(x_m)
    ax.plot(sheet[:, 0], sheet[:, 1], "-", color="0.2", lw=0.8, label="vortex sheet (line vortices' crossings)")
    ax.plot(tip[:, 0], tip[:, 1], "x", color="k", ms=7, label="tip-vortex centres")
    if lm.has_kink:
        ax.plot(kink[:, 0], kink[:, 1], "+", color="k", ms=8, label="kink's line vortices")
    ax.plot([], [], "s", color="none", markeredgecolor="k", label="hatched: single_point_trusted false")
    ax.set_ylim(z_hi, z_lo)  # z down: "down" is down
    ax.set_aspect("equal")
    ax.set_xlabel("y (m, starboard positive)")
    ax.set_ylabel("z (m, below apex positive)")
    ax.set_title(title, fontsize=9)


def plot_trust_region(
    table=None, path="trust_region.png", x_spans=-1.0, b_receiver_m=13.91, lm=None, rule=None
) -> Path:
    """Where the FMU trusts the single point (receiver span ``b_receiver_m``) at x = ``x_spans`` tanker spans."""
    from .runtime.trust_regions import RULE
    from .tanker.landmarks import table_landmarks

    table = load_or_default(table)
    lm = table_landmarks(table) if lm is None else lm
    x = float(x_spans) * table.span_m
    fig, ax = plt.subplots(figsize=(9.0, 5.0), constrained_layout=True)
    _panel(
        ax,
        fig,
        table,
        lm,
        RULE if rule is None else rule,
        x,
        b_receiver_m,
        f"Single point trusted (unhatched) for a receiver of span {b_receiver_m:g} m at x = {x:.1f} m "
        f"({x_spans:g} spans), seen from behind\n{_condition(table)}",
    )
    ax.legend(fontsize=7, loc="lower left")
    return _save(fig, path)


def plot_refuelling_positions(table=None, path="refuelling_positions.png", lm=None) -> Path:
    """The drogues, contact and pre-contact positions of :mod:`aarwake.refuelling` over the trust map of each receiver."""
    from .refuelling import RECEIVERS, positions
    from .runtime.trust_regions import RULE
    from .tanker.landmarks import table_landmarks

    table = load_or_default(table)
    lm = table_landmarks(table) if lm is None else lm
    rows = positions()
    fig, axes = plt.subplots(len(RECEIVERS), 1, figsize=(9.0, 4.6 * len(RECEIVERS)), constrained_layout=True)
    for ax, receiver in zip(np.atleast_1d(axes), RECEIVERS):
        mine = [r for r in rows if r[0] == receiver.name]
        x = next(p for _, station, what, p in mine if what == "contact" and station.startswith("HDU"))[0]
        _panel(
            ax,
            fig,
            table,
            lm,
            RULE,
            x,
            receiver.span_m,
            f"{receiver.name} (span {receiver.span_m:g} m): trust map at its centreline contact plane "
            f"x = {x:.1f} m ({x / table.span_m:.2f} spans)",
        )
        for _, _, what, (px, py, pz) in [r for r in rows if r[0] == "-"] + mine:
            marker = {"drogue": "o", "contact": "*", "pre-contact": "^"}[what]
            ax.plot(py, pz, marker, color="gold", markeredgecolor="k", ms=9)
            offset = {"drogue": (6, 4), "contact": (6, -4), "pre-contact": (6, -12)}[what]
            ax.annotate(f"{what}, x {px:.1f} m", (py, pz), textcoords="offset points", xytext=offset, fontsize=6)
        ax.legend(fontsize=7, loc="lower left")
    fig.suptitle(
        f"VC10 refuelling positions (aarwake/refuelling.py; markers at their own x, projected)\n{_condition(table)}",
        fontsize=9,
    )
    return _save(fig, path)
