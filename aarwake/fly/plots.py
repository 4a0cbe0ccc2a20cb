"""The flight's plots: bank, lateral and vertical position and the wake's roll input against time;
the trajectory over the wake's Oyz contour one span behind (drawn by :mod:`aarwake.plots`).

The history's axes span at least :data:`MIN_SPANS` (a flight without the wake moves by round-off,
which autoscaling would blow up into what looks like motion); the trajectory's axes hold the whole
trajectory, also where it leaves the table's grid (outside it there is no contour).
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["plot_history", "plot_trajectory", "MIN_SPANS"]

#: the smallest span of each history axis, in the column's unit
MIN_SPANS = {
    "phi_deg": 1.0,
    "y_m": 1.0,
    "z_m": 1.0,
    "p_w_radps": 0.01,
    "dC_l": 1e-3,  # the note's rolling-moment criterion
    "p_degps": 1.0,
}


def _title(flight):
    return f"{flight.aircraft}, model {flight.model}, scenario {flight.scenario}, {flight.rate_hz:g} Hz"


def _at_least(ax, values, span):
    """Widen ``ax``'s y range about the middle of ``values`` to at least ``span`` (an inverted axis stays inverted)."""
    lo, hi = min(values), max(values)
    if hi - lo >= span:
        return
    mid = 0.5 * (lo + hi)
    limits = (mid - 0.5 * span, mid + 0.5 * span)
    ax.set_ylim(limits[::-1] if ax.yaxis_inverted() else limits)


def plot_history(flight, path) -> Path:
    from .. import plots  # sets the Agg backend
    import matplotlib.pyplot as plt

    t = flight.column("t_s")
    fig, axes = plt.subplots(4, 1, figsize=(8.5, 9.0), sharex=True, constrained_layout=True)
    if "p_w_radps" in flight.columns:
        last = ("p_w_radps", "wake roll rate P1w (rad/s)")
    elif "dC_l" in flight.columns:
        last = ("dC_l", "wake dC_l")
    else:
        last = ("p_degps", "roll rate p (deg/s)")
    shown = (("phi_deg", "bank phi (deg)"), ("y_m", "y (m, starboard +)"), ("z_m", "z (m, down +)"), last)
    on = flight.column("autopilot_on")
    # the autopilot lets go in the flight (the release), not at all (station, traverse) or never held
    lets_go = 1.0 in on and 0.0 in on
    for ax, (name, label) in zip(axes, shown):
        values = flight.column(name)
        ax.plot(t, values)
        if name == "z_m":
            ax.invert_yaxis()
        ax.set_ylabel(label)
        _at_least(ax, values, MIN_SPANS[name])
        ax.grid(True, alpha=0.3)
        if lets_go:
            ax.axvline(t[on.index(0.0)], color="k", ls=":", lw=0.8)
    if lets_go:
        axes[-1].set_xlabel("time (s); dotted: the autopilot lets go")
    elif 1.0 not in on:
        axes[-1].set_xlabel("time (s); hands off throughout")
    else:
        axes[-1].set_xlabel("time (s)")
    where = "Receiver without the wake (baseline)" if flight.model == "none" else "Receiver in the tanker's wake"
    fig.suptitle(f"{where}, tanker axes\n" + _title(flight), fontsize=10)
    return plots._save(fig, path)


def plot_trajectory(flight, path) -> Path:
    from .. import plots
    import matplotlib.pyplot as plt

    table = plots.load_or_default(flight.table_path)
    fig, ax = plt.subplots(figsize=(8.5, 5.0), constrained_layout=True)
    x = -table.span_m
    plots.draw_oyz_contour(fig, ax, table, x, component=2)
    y, z = flight.column("y_m"), flight.column("z_m")
    ax.plot(y, z, "k-", lw=1.5, label="receiver CG")
    ax.plot(y[:1], z[:1], "go", label="start")
    ax.plot(y[-1:], z[-1:], "rs", label="end")
    # the axes hold the whole trajectory: a receiver thrown out of the grid ends in view
    (y_lo, y_hi), (z_lo, z_hi) = ax.get_xlim(), sorted(ax.get_ylim())
    margin = 0.02 * table.span_m
    beyond_y = min(y) < y_lo or max(y) > y_hi
    beyond_z = min(z) < z_lo or max(z) > z_hi
    if beyond_y:
        ax.set_xlim(min(y_lo, min(y) - margin), max(y_hi, max(y) + margin))
    if beyond_z:
        ax.set_ylim(max(z_hi, max(z) + margin), min(z_lo, min(z) - margin))  # z down: "down" is down
    ax.legend(fontsize=8, loc="lower left")
    ax.set_xlabel("y (m, starboard positive)" + ("; white: outside the table's grid" if beyond_y or beyond_z else ""))
    ax.set_title(
        f"Trajectory over the downwash W_w at x = {x:.1f} m (one span behind), seen from behind\n" + _title(flight),
        fontsize=10,
    )
    return plots._save(fig, path)
