"""The drawing of docs/conventions.md: the tanker and receiver axes, the Euler angles and the wake-velocity signs (PNG)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .plot_support import plt, save_png as _save

__all__ = ["plot_axes_drawing"]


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
