"""The eye cameras of the MuJoCo plant, rendered offscreen for the viewer.

One function, :func:`render_eye_images`, so that a camera model with latency and its own rate
can stand in for it later. MuJoCo picks its OpenGL back end from ``MUJOCO_GL`` when it is first
imported; ``gazectl view --plant mujoco`` sets ``MUJOCO_GL=egl`` (headless) unless it is set.
"""

from __future__ import annotations

from typing import Any, Dict, List

import numpy as np


def eye_camera_names(model: Any) -> List[str]:
    """The names of the cameras in a MuJoCo model (the MJCF's eye cameras)."""
    return [model.camera(i).name for i in range(int(model.ncam))]


def render_eye_images(renderer: Any, plant: Any) -> Dict[str, np.ndarray]:
    """Each eye camera's image (H, W, 3) uint8 at the plant's current state, by camera name.

    Args:
        renderer: a ``mujoco.Renderer(plant.model, height, width)``, made on the thread that calls
            this (its OpenGL context belongs to that thread).
        plant: a :class:`gazectl.sim.mujoco_plant.MujocoPlant`.
    """
    out: Dict[str, np.ndarray] = {}
    for name in eye_camera_names(plant.model):
        renderer.update_scene(plant.data, camera=name)
        out[name] = np.array(renderer.render(), copy=True)
    return out
