"""The plot of ``aarwake compare``: both receiver models' dC_l, dC_m, dC_n along the path, and their
rolling-moment difference against the note's criterion, where the single point is not trusted shaded."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_comparison"]


def _shade(ax, t, flag, **style):
    """Shade the time spans where ``flag`` is true (each point covers half a step either side)."""
    t = np.asarray(t, float)
    if t.size == 1:
        edges = np.array([t[0] - 0.5, t[0] + 0.5])
    else:
        mid = 0.5 * (t[1:] + t[:-1])
        edges = np.concatenate(([t[0] - (mid[0] - t[0])], mid, [t[-1] + (t[-1] - mid[-1])]))
    k = 0
    while k < flag.size:
        if flag[k]:
            j = k
            while j + 1 < flag.size and flag[j + 1]:
                j += 1
            ax.axvspan(edges[k], edges[j + 1], **style)
            k = j + 1
        else:
            k += 1


def plot_comparison(result, path, title, criterion, coefficients=("dC_l", "dC_m", "dC_n")) -> Path:
    """Four panels against t: the ``coefficients`` (:data:`aarwake.compare.COEFFICIENTS`) of the
    loads model (line) and of the single point (dashed), then |single point - loads| of the first
    on a log scale with ``criterion``; grey where ``single_point_trusted`` is false. Returns ``path``."""
    from .plot_support import plt, save_png

    t = result["t"]
    untrusted = ~np.asarray(result["single_point_trusted"], bool)
    fig, axes = plt.subplots(4, 1, figsize=(8.5, 9.0), sharex=True, constrained_layout=True)
    marker = "o" if t.size < 40 else None
    for ax, c in zip(axes, coefficients):
        ax.plot(t, result[f"{c}_loads"], "-", marker=marker, ms=3, color="tab:blue", label="loads model (lattice)")
        ax.plot(t, result[f"{c}_sp"], "--", marker=marker, ms=3, color="tab:orange", label="single point")
        ax.set_ylabel(f"wake {c}")
    diff = np.abs(result["dC_l_diff"])
    floor = 1e-2 * criterion  # a log scale needs a floor: agreement to round-off is drawn there
    axes[3].semilogy(t, np.maximum(diff, floor), "-", marker=marker, ms=3, color="k", label="|difference of dC_l|")
    axes[3].axhline(criterion, color="tab:red", ls="--", lw=1.0, label=f"criterion {criterion:g}")
    axes[3].set_ylim(floor / 2, max(10 * criterion, 2 * float(diff.max())))
    axes[3].set_ylabel("|dC_l single point - loads|")
    for ax in axes:
        _shade(ax, t, untrusted, color="0.85", lw=0)
        ax.grid(True, alpha=0.3)
    axes[0].plot([], [], "s", color="0.85", label="single_point_trusted false")
    axes[0].legend(fontsize=8, loc="best")
    axes[3].legend(fontsize=8, loc="best")
    axes[-1].set_xlabel("time t (s)")
    fig.suptitle(title, fontsize=10)
    return save_png(fig, path)
