"""Where a study's single-point inputs come from: in-process numpy, or an FMU through fmpy.

:func:`single_point_source` gives the study (:func:`run_study`, which hands it to
:func:`aarwake.receiver.study.run_study`) either
:class:`aarwake.receiver.trim.DirectSinglePoint` or :class:`FmuSinglePoint`, the FMU's outputs one
co-simulation step per position. This module drives an FMU, so it lives above both the receiver
(:mod:`aarwake.receiver`, which never imports the FMUs) and :mod:`aarwake.fmus` (whose loads FMU
build imports the receiver's lattice).
"""

from __future__ import annotations

import shutil
import tempfile

import numpy as np

from .errors import ReceiverError, TrimError
from .fmus.build import build_fmu
from .fmus.drive import FmuSession
from .receiver.trim import DirectSinglePoint
from .runtime.single_point import POINT_FIELDS

__all__ = ["FmuSinglePoint", "single_point_source", "run_study"]


class FmuSinglePoint:
    """The single-point model from fmpy co-simulation of the FMU: one step per position
    (:class:`aarwake.fmus.drive.FmuSession`). ``table_path`` sets the FMU's ``table`` parameter;
    empty uses the embedded table."""

    name = "fmu"

    def __init__(self, fmu_path, V_tanker_mps, table_path=""):
        self.fmu_path = str(fmu_path)
        self.V_tanker_mps = float(V_tanker_mps)
        self.table_path = str(table_path or "")
        start = {"V_tanker": self.V_tanker_mps}
        if self.table_path:
            start["table"] = self.table_path
        self._session = FmuSession(self.fmu_path, start, instance_name="aarwake_study")
        self.owned_folder = None

    @property
    def runs(self) -> int:
        return self._session.runs

    def close(self):
        """Remove the extracted FMU (and the FMU itself if :func:`single_point_source` built it)."""
        self._session.close()
        if self.owned_folder:
            shutil.rmtree(self.owned_folder, ignore_errors=True)

    def sample(self, position_T_m, phi_rad, theta_rad, psi_rad):
        p = np.asarray(position_T_m, float).reshape(-1, 3)
        out = self._session.run(
            {"x": p[:, 0], "y": p[:, 1], "z": p[:, 2], "phi": phi_rad, "theta": theta_rad, "psi": psi_rad}
        )
        missing = set(POINT_FIELDS) - set(
            out
        )  # (the FMU's other outputs, e.g. its landmark distances, are not used here)
        if missing:
            raise TrimError(
                f"FMU {self.fmu_path} has outputs {sorted(out)}, without the single-point model's {sorted(missing)}"
            )
        return {name: out[name] for name in POINT_FIELDS}


def single_point_source(kind, table, fmu_path=None, table_path=""):
    """``"direct"`` (in-process numpy) or ``"fmu"`` (fmpy co-simulation of ``fmu_path``).

    For ``"fmu"`` without ``fmu_path`` the FMU is built from the table's file (``table.source``)
    into a temporary folder (:func:`aarwake.fmus.build_fmu`), so the single-point inputs
    come from the very table the exact model uses.
    """
    if kind == "direct":
        return DirectSinglePoint(table)
    if kind == "fmu":
        if fmu_path is None:
            folder = tempfile.mkdtemp(prefix="aarwake-study-fmu-")
            fmu_path = build_fmu(table.source, f"{folder}/AARWake.fmu")
            source = FmuSinglePoint(fmu_path, table.V_ref_mps, "")  # the FMU embeds this very table
            source.owned_folder = folder
            return source
        return FmuSinglePoint(fmu_path, table.V_ref_mps, table_path)
    raise ReceiverError(f"single-point source must be 'direct' or 'fmu', got {kind!r}")


def run_study(*args, **kwargs):
    """:func:`aarwake.receiver.study.run_study` with :func:`single_point_source`, so that its
    ``settings.single_point`` may be ``"fmu"`` (the default) as well as ``"direct"``."""
    from .receiver.study import run_study as run

    kwargs.setdefault("single_point_source", single_point_source)
    return run(*args, **kwargs)
