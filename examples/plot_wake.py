"""Draw the tanker wake from a table: the note's Fig. 1, the wake's cross-sections, Oyz contours.

    python examples/plot_wake.py                    # the shipped VC10 table, PNGs into ./plots
    python examples/plot_wake.py --table my.npz --out-dir figs --x-spans 2

The same plots as ``aarwake plot``, called from Python, plus one of your own: the downwash the
table gives along a vertical line one span behind the tanker, through the tip vortex.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from aarwake import plots
from aarwake.files import atomic_output
from aarwake.shipped import default_table_path
from aarwake.runtime.table import load_table


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--table", type=Path, default=None, help="wake table (default: the shipped one)")
    parser.add_argument("--out-dir", type=Path, default=Path("plots"), help="folder for the PNGs (default: plots)")
    parser.add_argument("--x-spans", type=float, default=1.0, help="station behind the apex, tanker spans (default 1)")
    args = parser.parse_args(argv)
    table = load_table(args.table or default_table_path())

    for path in plots.plot_wake(table, args.out_dir, x_spans=-args.x_spans):
        print(f"wrote {path}")

    # your own plot: the table is an ordinary object, interpolate it anywhere in tanker axes
    import matplotlib.pyplot as plt

    b = table.span_m
    z = np.linspace(*table.bounds_m[2], 200)
    points = np.stack([np.full_like(z, -args.x_spans * b), np.full_like(z, 0.47 * b), z], axis=1)
    vel, _, _ = table.interpolate(points)
    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    ax.plot(vel[:, 2] * table.V_ref_mps, z)
    ax.invert_yaxis()  # z is down
    ax.set_xlabel("downwash W_w (m/s)")
    ax.set_ylabel("z (m, below the apex)")
    ax.set_title(f"Downwash along a vertical line at x = {-args.x_spans:g} b, y = 0.47 b")
    ax.grid(True, alpha=0.3)
    path = args.out_dir / "vertical_profile.png"
    with atomic_output(path) as fh:  # a complete PNG or none, as the package writes its own
        fig.savefig(fh, format="png", dpi=120)
    plt.close(fig)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
