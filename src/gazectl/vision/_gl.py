"""The OpenGL backend for MuJoCo's offscreen rendering (see :mod:`gazectl.vision`)."""

from __future__ import annotations

import os
import sys

#: The OpenGL backend chosen for MuJoCo's offscreen rendering when ``MUJOCO_GL`` is not set.
DEFAULT_MUJOCO_GL = "egl"


def set_default() -> None:
    """Set ``MUJOCO_GL`` (and PyOpenGL's platform) to the default if the user has not set it and
    MuJoCo is not imported yet; a value already set is never changed."""
    if "MUJOCO_GL" not in os.environ and "mujoco" not in sys.modules:
        os.environ["MUJOCO_GL"] = DEFAULT_MUJOCO_GL
        os.environ.setdefault("PYOPENGL_PLATFORM", DEFAULT_MUJOCO_GL)  # PyOpenGL must load the same platform


def backend() -> str:
    """The backend the eye cameras use: ``MUJOCO_GL`` if set, else :data:`DEFAULT_MUJOCO_GL`."""
    return os.environ.get("MUJOCO_GL", "").lower().strip() or DEFAULT_MUJOCO_GL
