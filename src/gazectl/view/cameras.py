"""The eye cameras of the live view, rendered offscreen with the target in view.

The images come from :class:`gazectl.vision.EyeCameras` (the vision module's cameras: the head's
MJCF cameras in its scene, with the ball at the commanded target), posed at the plant's TRUE
joint angles. ``gazectl view --plant mujoco`` sets ``MUJOCO_GL=egl`` (headless) unless it is set;
the cameras make their own OpenGL context, on the thread that first renders.
"""

from __future__ import annotations

from typing import Any, Dict, Optional

import numpy as np


def render_eye_images(cameras: Any, plant: Any, target: Optional[np.ndarray]) -> Dict[str, np.ndarray]:
    """Each eye's image (H, W, 3) uint8, by eye ("right" / "left"), at the plant's true posture
    with the ball at ``target`` [m] (None or NaN: no ball).

    Args:
        cameras: a :class:`gazectl.vision.EyeCameras` of the plant's head.
        plant: a :class:`gazectl.sim.mujoco_plant.MujocoPlant`.
    """
    return cameras.render(plant.truth()[0], target)
