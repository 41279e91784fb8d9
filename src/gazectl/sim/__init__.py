"""Closed-loop simulation: the plant interface, the one loop and the plants.

* :func:`simulate` runs the one loop (``src/sim/loop.hpp``: read -> update -> write, as
  ros2_control) with a :class:`gazectl.GazeController` (the same object a robot's loop drives)
  against a plant, and returns a :class:`SimResult`.
* A plant is either the Pinocchio rigid-body plant (:class:`RigidPlant`, RK4 with joint stops,
  optionally a different head than the controller's, optionally on iCub's moving torso) or any
  Python object with the :class:`Plant` interface (``read``, ``write``, ``advance``, ``truth``),
  such as the MuJoCo plant.

Units: metres, radians, seconds, newton-metres; targets in the world frame (the base frame when the
base does not move).
"""

from .config import MAX_TICKS, SimConfig
from .plants import Plant, RigidPlant
from .results import SimResult
from .run import simulate

__all__ = ["MAX_TICKS", "Plant", "RigidPlant", "SimConfig", "SimResult", "simulate"]
