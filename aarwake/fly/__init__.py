"""Receiver in the loop: fly a JSBSim aircraft through the tanker's wake with the aarwake FMUs.

Rooms: :mod:`.jsbsim_model` (the receivers, their working copies, one trimmed JSBSim),
:mod:`.coupling` (axes and what goes where in JSBSim), :mod:`.autopilot` (station keeping),
:mod:`.scenarios` (station, traverse, release), :mod:`.master` (the co-simulation loop, CSV),
:mod:`.plots`. ``aarwake fly`` is the command line; docs/fly.md explains the coupling.
"""

from ..errors import FlyError
from .jsbsim_model import RECEIVERS
from .master import MODELS, Flight, fly, write_outputs
from .scenarios import SCENARIOS

__all__ = ["FlyError", "RECEIVERS", "MODELS", "SCENARIOS", "Flight", "fly", "write_outputs"]
