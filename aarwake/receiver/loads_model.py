"""The loads model's build-time half: a receiver's lattice precomputed for :mod:`aarwake.runtime.loads`.

Everything of the receiver that does not depend on the inputs, at the wake table's Mach number
(Prandtl-Glauert on the lattice's own influence, :class:`aarwake.lattice.LatticeSystem`): the
points, normals, inverse influence matrix, bound-leg influence, leg vectors and arms, written
to one ``.npz`` resource that the loads FMU embeds, or held in memory for the package's own
exact-in-table model (:class:`aarwake.receiver.trim.TableWake`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .. import __version__
from ..files import write_npz_atomically
from ..runtime.loads import RESOURCE_FORMAT, ReceiverLattice, receiver_from_arrays
from .model import Receiver, flight_condition

__all__ = ["receiver_arrays", "receiver_lattice", "write_receiver_resource"]


def receiver_arrays(receiver: Receiver, source=""):
    """(arrays, meta) of :data:`aarwake.runtime.loads.RESOURCE_ARRAYS` for a :class:`Receiver`."""
    lat = receiver.lattice
    n = lat.n
    seg = lat.surface_segments()  # (n, 3, 2, 3)
    kinds = np.asarray(lat.surface_kinds)[lat.surface_index]
    arrays = {
        "points_B_m": receiver.sample_points_m(),
        "force_index": (receiver._force_inverse + n).reshape(n, 3).astype(np.int64),
        "normal_B": lat.normal,
        # the inverse rather than LU factors: one matrix product per step (110 x 110: 2 us)
        "solve": -np.linalg.inv(receiver.system.normalwash),
        "bound_influence": receiver.system.bound_force_influence,
        "legs_B_m": seg[:, :, 1] - seg[:, :, 0],
        "arms_B_m": receiver.force_m,
        "surface_kind": kinds.astype("U16"),
    }
    ac = receiver.aircraft
    meta = {
        "format": RESOURCE_FORMAT,
        "name": ac.name,
        "aircraft_file": str(source or ac.source),
        "S_ref_m2": float(ac.S_ref_m2),
        "b_ref_m": float(ac.b_ref_m),
        "c_ref_m": float(ac.c_ref_m),
        "mach": float(receiver.mach),
        "panels": int(n),
        "points": int(arrays["points_B_m"].shape[0]),
        "cg_body_m": receiver.cg_body_m.tolist(),
        "generator": f"aarwake.receiver.loads_model {__version__}",
    }
    return arrays, meta


def receiver_lattice(receiver: Receiver) -> ReceiverLattice:
    """The runtime's :class:`~aarwake.runtime.loads.ReceiverLattice` of a receiver, in memory."""
    arrays, meta = receiver_arrays(receiver)
    return receiver_from_arrays(arrays, meta, f"<{receiver.aircraft.name}>")


def write_receiver_resource(aircraft_path, table, path) -> dict:
    """Write the resource of the receiver file ``aircraft_path`` at ``table``'s Mach number; return its meta."""
    condition = flight_condition(table)
    receiver = Receiver.from_file(aircraft_path, condition.mach)
    arrays, meta = receiver_arrays(receiver, Path(aircraft_path).name)
    meta["table_mach"] = float(table.meta["mach"])
    write_npz_atomically(path, {**arrays, "meta": np.array(json.dumps(meta, sort_keys=True))})
    return meta
