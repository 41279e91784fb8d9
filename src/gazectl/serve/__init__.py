"""Serve: the controller as one process a robot's stack talks to (``gazectl serve``).

This package owns the network side of gazectl: :class:`GazeServer` (the transport-independent core:
the controller's tick on its own thread, the robot's joint states in, references or torques out,
the state and IGazeControl's events published, commands checked before they reach the tick's
real-time-safe mailbox), the frames targets are given in, and the thin fronts over it (ROS 2 with
rclpy, Zenoh; each needs its optional extra). It needs the control, dynamics and heads layers; the
fronts import their middleware lazily.
"""

from .core import ACTUATORS, EVENTS, GazeServer
from .types import Command, Event, InputRejected, ServeError, ServeState
from .frames import DescriptionFrames, FrameError, HeadFrames

__all__ = ["GazeServer", "Command", "Event", "ServeState", "InputRejected", "ServeError", "ACTUATORS", "EVENTS",
           "HeadFrames", "DescriptionFrames", "FrameError"]
