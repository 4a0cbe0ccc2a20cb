"""The single-point model in plain Python, without the FMU: position -> table -> transform -> rates.

    python examples/single_point_in_python.py
    python examples/single_point_in_python.py --table my.npz --y 10 --z 3 --bank-deg 5

The four steps the FMU takes every step, written out with the package's numpy-only modules
(aarwake/runtime/table.py, aarwake/runtime/frames.py, aarwake/runtime/single_point.py), then the same through
:func:`aarwake.runtime.single_point.single_point` in one call, to show they agree.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from aarwake.runtime.frames import dcm_receiver_from_tanker, gradient_to_receiver, velocity_to_receiver
from aarwake.runtime.single_point import equivalent_rates, single_point
from aarwake.shipped import default_table_path
from aarwake.runtime.table import load_table


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--table", type=Path, default=None, help="wake table (default: the shipped one)")
    parser.add_argument("--x-spans", type=float, default=1.0, help="distance behind the apex, tanker spans (default 1)")
    parser.add_argument("--y", type=float, default=8.0, help="receiver CG y, m, starboard (default 8)")
    parser.add_argument("--z", type=float, default=4.0, help="receiver CG z, m, below the apex (default 4)")
    parser.add_argument("--bank-deg", type=float, default=0.0, help="receiver bank phi, deg (default 0)")
    parser.add_argument("--pitch-deg", type=float, default=2.0, help="receiver pitch theta, deg (default 2)")
    parser.add_argument("--yaw-deg", type=float, default=0.0, help="receiver yaw psi, deg (default 0)")
    args = parser.parse_args(argv)
    table = load_table(args.table or default_table_path())
    V = table.V_ref_mps
    position_T_m = np.array([-args.x_spans * table.span_m, args.y, args.z])
    phi, theta, psi = (math.radians(a) for a in (args.bank_deg, args.pitch_deg, args.yaw_deg))

    # 1. table: velocity / V_ref and gradient / V_ref at the CG, tanker axes (trilinear)
    vel_over_V, grad_over_V, inside = table.interpolate(position_T_m)
    velocity_T_mps, gradient_T_per_s = vel_over_V * V, grad_over_V * V
    # 2. transform: the note's eq. (3) and (4), tanker axes -> receiver axes
    L_RT = dcm_receiver_from_tanker(phi, theta, psi)
    velocity_R_mps = velocity_to_receiver(L_RT, velocity_T_mps)
    gradient_R_per_s = gradient_to_receiver(L_RT, gradient_T_per_s)
    # 3. rates: Etkin's equivalent rates from the gradient in receiver axes
    rates = equivalent_rates(gradient_R_per_s)

    print(f"receiver CG at {position_T_m.round(3).tolist()} m (tanker axes), inside the table: {bool(inside)}")
    print(f"attitude phi {args.bank_deg:g}, theta {args.pitch_deg:g}, psi {args.yaw_deg:g} deg; V_tanker {V:.2f} m/s")
    print("wake velocity, tanker axes   (U, V, W) m/s:", np.round(velocity_T_mps, 4).tolist())
    print("wake velocity, receiver axes (u_w, v_w, w_w) m/s:", np.round(velocity_R_mps, 4).tolist())
    for name, value in (
        ("P1w = dW_w/dy ", rates.p1_radps),
        ("P2w = -dV_w/dz", rates.p2_radps),
        ("Q_w = -dW_w/dx", rates.q_radps),
        ("R1w = -dU_w/dy", rates.r1_radps),
        ("R2w = dV_w/dx ", rates.r2_radps),
    ):
        print(f"  {name}  {float(value):+.5f} rad/s  ({math.degrees(float(value)):+.3f} deg/s)")

    # 4. the same in one call: what the FMU runs
    sample = single_point(table, position_T_m, phi, theta, psi)
    assert np.allclose(sample.velocity_R_mps, velocity_R_mps, rtol=0, atol=1e-12)
    assert np.isclose(sample.rates.p1_radps, rates.p1_radps, rtol=0, atol=1e-12)
    print("aarwake.runtime.single_point.single_point gives the same numbers")
    return sample


if __name__ == "__main__":
    main()
