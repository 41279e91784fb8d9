"""The head a server controls, from a built-in name, a file, or a ``robot_description`` string: the
head model, the robot's names of its motors (a file's own joint names) and the frames targets can be
given in (every link of a URDF description)."""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Tuple

from ..descriptions.read import is_robot_file, load_mjcf, load_urdf
from ..heads.model import icub, paper_head
from ..heads.stereo import icub_stereo
from .frames import DescriptionFrames, HeadFrames

__all__ = ["ServedHead", "served_head", "served_head_from_urdf", "BUILT_IN"]

BUILT_IN = ("icub", "icub-left", "icub-stereo", "paper")


@dataclass(frozen=True)
class ServedHead:
    head: Any
    joint_names: Tuple[str, ...]
    frames: HeadFrames
    source: str


def _built_in(spec: str) -> ServedHead:
    # iCub's motors: the rotors' inertia at the joints (icub(rotors=True)), as a torque-driven robot
    # (and gazectl sim-robot) has them; the kinematics and limits are those of icub()
    head = {"icub": lambda: icub("right", rotors=True), "icub-left": lambda: icub("left", rotors=True), "icub-stereo": icub_stereo,
            "paper": lambda: paper_head("right")}[spec]()
    motors = head.motor_names if head.shape.name == "stereo" else head.joint_names
    return ServedHead(head, tuple(motors), HeadFrames(head), spec)


def _from_loaded(loaded: Any, frames: HeadFrames, source: str) -> ServedHead:
    r = loaded.recognition
    head = loaded.head
    names = tuple(r.neck_joints) + tuple(r.eye_joints)
    eyes = ("eye_right", "eye_left") if head.shape.name == "stereo" else (
        ("camera",) if head.shape.name == "pan_tilt" else ("eye",))
    frames.aliases.update({cam: e for cam, e in zip(r.camera_frames, eyes)})
    return ServedHead(head, names, frames, source)


def served_head_from_urdf(urdf_text: str, eye: str = "both") -> ServedHead:
    """The head in a URDF string (a ``robot_description``): every link a frame (Pinocchio FK)."""
    if not isinstance(urdf_text, str) or "<robot" not in urdf_text:
        raise ValueError("robot_description must be a URDF document (a string holding <robot ...>)")
    fd, path = tempfile.mkstemp(suffix=".urdf", prefix="gazectl-description-")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(urdf_text)
        loaded = load_urdf(path, eye=eye)
    finally:
        os.unlink(path)
    return _from_loaded(loaded, DescriptionFrames(loaded.head, urdf_text, loaded.recognition.base), "robot_description")


def served_head(spec: str = "icub", eye: str = "both") -> ServedHead:
    """``icub`` (right eye), ``icub-left``, ``icub-stereo``, ``paper``, or a .urdf / MJCF file."""
    if spec in BUILT_IN:
        return _built_in(spec)
    if not is_robot_file(spec):
        raise ValueError(f"the head must be one of {', '.join(BUILT_IN)} or a .urdf / .xml robot file, got {spec!r}")
    if Path(spec).suffix.lower() == ".urdf":
        return served_head_from_urdf(Path(spec).read_text(), eye)
    loaded = load_mjcf(spec, eye=eye)
    return _from_loaded(loaded, HeadFrames(loaded.head, loaded.recognition.base), spec)
