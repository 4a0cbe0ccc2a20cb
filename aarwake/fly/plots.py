"""The flight's plots: bank, lateral and vertical position and the wake's roll input against time;
the trajectory over the wake's Oyz contour one span behind (drawn by :mod:`aarwake.plots`)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["plot_history", "plot_trajectory"]


def _title(flight):
    return f"{flight.aircraft}, model {flight.model}, scenario {flight.scenario}, {flight.rate_hz:g} Hz"


def plot_history(flight, path) -> Path:
    from .. import plots  # sets the Agg backend
    import matplotlib.pyplot as plt

    t = flight.column("t_s")
    fig, axes = plt.subplots(4, 1, figsize=(8.5, 9.0), sharex=True, constrained_layout=True)
    axes[0].plot(t, flight.column("phi_deg"))
    axes[0].set_ylabel("bank phi (deg)")
    axes[1].plot(t, flight.column("y_m"))
    axes[1].set_ylabel("y (m, starboard +)")
    axes[2].plot(t, flight.column("z_m"))
    axes[2].invert_yaxis()
    axes[2].set_ylabel("z (m, down +)")
    if "p_w_radps" in flight.columns:
        axes[3].plot(t, flight.column("p_w_radps"), label="P1w (rad/s)")
        axes[3].set_ylabel("wake roll rate P1w (rad/s)")
    elif "dC_l" in flight.columns:
        axes[3].plot(t, flight.column("dC_l"))
        axes[3].set_ylabel("wake dC_l")
    else:
        axes[3].plot(t, flight.column("p_degps"))
        axes[3].set_ylabel("roll rate p (deg/s)")
    on = flight.column("autopilot_on")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        if 0.0 in on and 1.0 in on:
            ax.axvline(t[on.index(0.0)], color="k", ls=":", lw=0.8)
    axes[-1].set_xlabel("time (s); dotted: the autopilot lets go")
    fig.suptitle("Receiver in the tanker's wake, tanker axes\n" + _title(flight), fontsize=10)
    return plots._save(fig, path)


def plot_trajectory(flight, path) -> Path:
    from .. import plots
    import matplotlib.pyplot as plt

    table = plots.load_or_default(flight.table_path)
    fig, ax = plt.subplots(figsize=(8.5, 5.0), constrained_layout=True)
    x = -table.span_m
    plots.draw_oyz_contour(fig, ax, table, x, component=2)
    ax.plot(flight.column("y_m"), flight.column("z_m"), "k-", lw=1.5, label="receiver CG")
    ax.plot(flight.column("y_m")[:1], flight.column("z_m")[:1], "go", label="start")
    ax.plot(flight.column("y_m")[-1:], flight.column("z_m")[-1:], "rs", label="end")
    ax.legend(fontsize=8, loc="lower left")
    ax.set_xlabel("y (m, starboard positive)")
    ax.set_title(
        f"Trajectory over the downwash W_w at x = {x:.1f} m (one span behind), seen from behind\n" + _title(flight),
        fontsize=10,
    )
    return plots._save(fig, path)
