"""The tanker's span loading from its lattice solution, and its plot (PNG)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .plot_support import plt, save_png as _save

__all__ = ["span_loading", "plot_span_loading"]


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
