"""The eye cameras of the live view, rendered offscreen with the target in view.

The images come from :class:`gazectl.vision.EyeCameras` (the vision module's cameras: the head's
MJCF cameras in its scene, with the ball at the commanded target), posed at the plant's TRUE
joint angles. ``gazectl view --plant mujoco`` sets ``MUJOCO_GL=egl`` (headless) unless it is set;
the cameras make their own OpenGL context, on the thread that first renders.
"""

from __future__ import annotations

from typing import Any, Dict, List, Optional

import numpy as np


def eye_camera_names(model: Any) -> List[str]:
    """The names of the cameras in a MuJoCo model (the MJCF's eye cameras)."""
    return [model.camera(i).name for i in range(int(model.ncam))]


def eye_of_camera(name: str, eyes: tuple) -> str:
    """Which eye ("right" / "left") an MJCF camera name belongs to (one eye: that eye)."""
    if len(eyes) == 1:
        return eyes[0]
    for e in eyes:
        if e in name:
            return e
    raise ValueError(f"camera {name!r} names neither eye of {eyes}")


def render_eye_images(cameras: Any, plant: Any, target: Optional[np.ndarray]) -> Dict[str, np.ndarray]:
    """Each eye's image (H, W, 3) uint8, by the plant's camera name, at the plant's true posture
    with the ball at ``target`` [m] (None or NaN: no ball).

    Args:
        cameras: a :class:`gazectl.vision.EyeCameras` of the plant's head.
        plant: a :class:`gazectl.sim.mujoco_plant.MujocoPlant`.
    """
    images = cameras.render(plant.truth()[0], target)
    return {name: images[eye_of_camera(name, cameras.eyes)] for name in eye_camera_names(plant.model)}
