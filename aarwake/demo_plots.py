"""The demo's plots (:mod:`aarwake.demo`): a lateral traverse as the FMU saw it, PNG files."""

from __future__ import annotations

import numpy as np

from . import plots  # sets the Agg backend
import matplotlib.pyplot as plt  # noqa: E402

__all__ = ["plot_traverse", "plot_loads_traverse"]


def plot_traverse(y_m, out, title, path):
    """The single-point FMU's outputs along the traverse: wake velocity and equivalent rates."""
    step_y = float(np.mean(np.diff(y_m))) if len(y_m) > 1 else 1.0

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8.5, 7.0), sharex=True, constrained_layout=True)
    for name, label in (
        ("w_w", "w_w: downwash (down +)"),
        ("v_w", "v_w: sidewash (starboard +)"),
        ("u_w", "u_w: along x_R (forward +)"),
    ):
        ax1.plot(y_m, out[name], ".-", ms=4, label=label)
    ax1.set_ylabel("wake velocity, receiver axes (m/s)")
    ax1.legend(fontsize=8)
    ax1.grid(True, alpha=0.3)
    for name, label in (
        ("p_w", "p_w = P1w = dW_w/dy (wing, tail)"),
        ("p2_w", "p2_w = P2w = -dV_w/dz (fin)"),
        ("q_w", "q_w = Q_w = -dW_w/dx"),
        ("r_w", "r_w = R1w = -dU_w/dy"),
        ("r2_w", "r2_w = R2w = dV_w/dx"),
    ):
        ax2.plot(y_m, out[name], ".-", ms=4, label=label)
    ax2.set_ylabel("equivalent wake rates (rad/s)")
    outside = ~np.asarray(out["in_table"], bool)
    for ax in (ax1, ax2):
        for yk in np.asarray(y_m)[outside]:
            ax.axvspan(yk - 0.5 * step_y, yk + 0.5 * step_y, color="0.9", zorder=0)
    if outside.any():
        ax1.plot([], [], "s", color="0.9", label="outside the table (clamped, in_table false)")
        ax1.legend(fontsize=8)
    ax2.set_xlabel("receiver CG y (m, starboard positive), tanker axes")
    ax2.legend(fontsize=8)
    ax2.grid(True, alpha=0.3)
    fig.suptitle(title, fontsize=10)
    return plots._save(fig, path)


def plot_loads_traverse(y_m, out, predicted, criterion, title, path):
    """dC_l along the traverse: the loads FMU's (the lattice in the wake) beside the single-point prediction."""
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8.5, 7.0), sharex=True, constrained_layout=True)
    ax1.plot(y_m, out["dC_l"], ".-", ms=4, label="loads FMU: the receiver's lattice in the tabulated wake")
    ax1.plot(y_m, predicted["dC_l"], "--", label="single-point model (wake velocity and rates at the CG)")
    ax1.set_ylabel("wake's rolling-moment increment dC_l")
    ax1.legend(fontsize=8)
    ax1.grid(True, alpha=0.3)
    for name in ("dC_l_wing", "dC_l_tail", "dC_l_fin"):
        ax2.plot(y_m, out[name], ".-", ms=4, label=name)
    ax2.plot(y_m, np.abs(out["dC_l"] - predicted["dC_l"]), "k:", label="|loads - single point|")
    ax2.axhline(criterion, color="tab:red", lw=1.0, label=f"the note's criterion {criterion:g}")
    ax2.set_ylabel("dC_l by surface (loads FMU)")
    ax2.set_xlabel("receiver CG y (m, starboard positive), tanker axes")
    ax2.legend(fontsize=8)
    ax2.grid(True, alpha=0.3)
    for ax in (ax1, ax2):
        for yk in np.asarray(y_m)[~np.asarray(out["in_table"], bool)]:
            ax.axvline(yk, color="0.85", lw=3.0, zorder=0)
    fig.suptitle(title, fontsize=10)
    return plots._save(fig, path)
