"""The server's tick in C++ on its own thread (``gazectl._core.MonoTickLoop`` etc., the C++
``gazectl::TickLoop`` of include/gazectl/tick_loop.hpp): the controller ticked at the control rate
with the GIL released, the joint states from a triple buffer, the robot's silence detected and the
controller deactivated there, each tick's output in a bounded ring for :func:`gazectl.serve.tick.run_ticks`.
A Python thread that stalls (the GIL held by another, a slow front) stalls neither the rate nor the
fail-safe.
"""

from __future__ import annotations

from contextlib import contextmanager
from typing import Any, Iterator

import numpy as np

from .. import _core
from ..control import GazeController

__all__ = ["tick_loop", "exclusive"]

_LOOPS = {"MonoGazeController": _core.MonoTickLoop, "StereoGazeController": _core.StereoTickLoop,
          "PanTiltGazeController": _core.PanTiltTickLoop}


def tick_loop(controller: GazeController, rate: float, comm_timeout: float, torque: bool, ring: int = 1024) -> Any:
    """A (not yet started) loop ticking ``controller`` at ``rate`` [Hz]; ``torque``: update_torques
    with the head's motor dynamics (``gazectl.dynamics.Dynamics``' M and bias, computed in C++).
    A joint state older than the controller's jump_margin / the fastest motor's velocity limit is
    not ticked again at the rate: the loop waits for the next one (tick_loop.hpp says why)."""
    cls = _LOOPS[type(controller._c).__name__]
    stale_after = controller.safety.jump_margin / float(np.max(controller.head.velocity_limit))
    return cls(controller._c, rate, comm_timeout, controller.head._core if torque else None, ring, stale_after)


@contextmanager
def exclusive(loop: Any) -> Iterator[None]:
    """The controller between two ticks (its direct methods, a swap): the C++ tick waits until the
    block ends, so keep it short."""
    loop.acquire()
    try:
        yield
    finally:
        loop.release()
