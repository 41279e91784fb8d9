"""The head drawn in a viser scene from the head model's forward kinematics.

Every frame of :meth:`gazectl.HeadModel.fk` (or :meth:`gazectl.StereoHead.fk`,
:meth:`gazectl.PanTiltHead.fk`) is drawn as a small axis triad (one batch); the links as segments
joining the frame origins; the face as a translucent sphere at the head centre (left out when the
robot's own shapes are drawn, :mod:`gazectl.view.robot`); each eye (a pan-tilt head's camera) as a
ball with a pupil on its optical axis; the gaze rays from each eye along its optical axis as far as
the target; the target as a red ball and, for two eyes, the fixation point as a green one. Units:
metres, in the head model's base frame (viser's world).
"""

from __future__ import annotations

from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np

from ..heads.model import HeadModel
from ..heads.pan_tilt import PanTiltHead
from ..heads.stereo import StereoHead

Head = Union[HeadModel, StereoHead, PanTiltHead]

#: The links of one eye and of two: (parent frame, child frame); "base" is the origin.
_LINKS_MONO = (("base", "neck_pitch"), ("neck_pitch", "neck_roll"), ("neck_roll", "neck_yaw"), ("neck_yaw", "eye_tilt"),
               ("eye_tilt", "eye_pan"), ("eye_tilt", "head_center"))
_LINKS_STEREO = (("base", "neck_pitch"), ("neck_pitch", "neck_roll"), ("neck_roll", "neck_yaw"),
                 ("neck_yaw", "eye_tilt"), ("eye_tilt", "eye_pan_right"), ("eye_tilt", "eye_pan_left"),
                 ("eye_tilt", "head_center"))
_LINKS_PAN_TILT = (("base", "pan"), ("pan", "tilt"), ("tilt", "camera"))
_RAY_COLOURS = {"eye": (40, 110, 255), "eye_right": (40, 110, 255), "eye_left": (255, 150, 20), "camera": (40, 110, 255)}


def wxyz(R: np.ndarray) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of a rotation matrix (3, 3) (Shepperd's method, w >= 0)."""
    m = np.asarray(R, dtype=np.float64)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = 2.0 * np.sqrt(1.0 + tr)
        q = np.array([0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s])
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
        q = np.empty(4)
        q[0] = (m[k, j] - m[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (m[j, i] + m[i, j]) / s
        q[1 + k] = (m[k, i] + m[i, k]) / s
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def gaze_segments(frames: Dict[str, np.ndarray], eyes: Tuple[str, ...], target: np.ndarray,
                  default_length: float = 1.0, axis: Any = (0.0, 0.0, 1.0)) -> np.ndarray:
    """Each eye's gaze ray as a segment (E, 2, 3) [m]: from the eye along its optical axis
    (``axis`` in the eye's frame: +z for a head's eyes) as far as the target's distance
    (``default_length`` without a finite target)."""
    out = np.empty((len(eyes), 2, 3))
    a = np.asarray(axis, dtype=np.float64)
    for i, e in enumerate(eyes):
        T = frames[e]
        o, z = T[:3, 3], T[:3, :3] @ a
        d = float(np.linalg.norm(target - o)) if np.all(np.isfinite(target)) else default_length
        out[i, 0], out[i, 1] = o, o + d * z
    return out


class HeadScene:
    """The head in a viser scene, updated by :meth:`update`.

    Args:
        server: a ``viser.ViserServer``.
        head: the head (one eye, both, or a pan-tilt head's camera).
        root: the scene-tree prefix.
        face: draw the face as a translucent sphere (not over the robot's own shapes).
    """

    def __init__(self, server: Any, head: Head, root: str = "/head", face: bool = True) -> None:
        self.server = server
        self.head = head
        self.stereo = isinstance(head, StereoHead)
        self.pan_tilt = isinstance(head, PanTiltHead)
        self.n = len(head.shape.joints)
        self.eyes: Tuple[str, ...] = (("eye_right", "eye_left") if self.stereo else ("camera",) if self.pan_tilt
                                      else ("eye",))
        self.links = _LINKS_STEREO if self.stereo else _LINKS_PAN_TILT if self.pan_tilt else _LINKS_MONO
        self.axis = np.asarray(head.optical_axis, dtype=np.float64) if self.pan_tilt else np.array([0.0, 0.0, 1.0])
        sc = server.scene
        frames = head.fk(np.zeros(self.n))
        self.frame_names: List[str] = list(frames)
        wx, pos = self._poses(frames)
        self._frames = sc.add_batched_axes(f"{root}/frames", batched_wxyzs=wx, batched_positions=pos,
                                           axes_length=0.025, axes_radius=0.0015)  # one message per update
        half = self._half_baseline(frames)
        self._face = sc.add_icosphere(f"{root}/face", radius=1.9 * half, color=(200, 200, 210), opacity=0.3,
                                      cast_shadow=False, receive_shadow=False,
                                      visible=face and "head_center" in frames)
        self._eyeballs = {e: sc.add_icosphere(f"{root}/{e}_ball", radius=0.35 * half, color=(250, 250, 250))
                          for e in self.eyes}
        self._pupils = {e: sc.add_icosphere(f"{root}/{e}_pupil", radius=0.15 * half, color=(20, 20, 20))
                        for e in self.eyes}
        self._pupil_offset = 0.3 * half
        self._links = sc.add_line_segments(f"{root}/links", points=self._link_points(frames), colors=(90, 90, 90),
                                           thickness=0.004)
        colours = np.array([[_RAY_COLOURS[e]] * 2 for e in self.eyes], dtype=np.uint8)
        self._rays = sc.add_line_segments("/gaze_rays", points=gaze_segments(frames, self.eyes, np.full(3, np.nan),
                                                                             axis=self.axis),
                                          colors=colours, thickness=0.0025)
        self._fixation = sc.add_icosphere("/fixation", radius=0.012, color=(30, 200, 60), visible=False)
        self.updates = 0

    def _poses(self, frames: Dict[str, np.ndarray]) -> Tuple[np.ndarray, np.ndarray]:
        """Every frame's orientation (F, 4) (w, x, y, z) and position (F, 3) [m]."""
        wx = np.array([wxyz(frames[n][:3, :3]) for n in self.frame_names], dtype=np.float32)
        pos = np.array([frames[n][:3, 3] for n in self.frame_names], dtype=np.float32)
        return wx, pos

    @staticmethod
    def _half_baseline(frames: Dict[str, np.ndarray]) -> float:
        if "eye_right" in frames:
            return max(0.5 * float(np.linalg.norm(frames["eye_right"][:3, 3] - frames["eye_left"][:3, 3])), 0.01)
        if "head_center" not in frames:  # a pan-tilt head: a camera of about 3 cm
            return 0.03
        return max(float(np.linalg.norm(frames["eye"][:3, 3] - frames["head_center"][:3, 3])), 0.01)

    def _link_points(self, frames: Dict[str, np.ndarray]) -> np.ndarray:
        def origin(name: str) -> np.ndarray:
            return np.zeros(3) if name == "base" else frames[name][:3, 3]

        return np.array([[origin(a), origin(b)] for a, b in self.links])

    def update(self, q: np.ndarray, target: np.ndarray, fixation: Optional[np.ndarray] = None) -> Dict[str, np.ndarray]:
        """Moves the head to joint angles ``q`` [rad] (the controller's coordinates), the gaze rays
        toward ``target`` [m]; shows ``fixation`` [m] if given and finite. Returns the FK frames."""
        frames = self.head.fk(q)
        with self.server.atomic():
            wx, pos = self._poses(frames)
            self._frames.batched_wxyzs = wx
            self._frames.batched_positions = pos
            if "head_center" in frames:
                self._face.position = frames["head_center"][:3, 3]
            for e in self.eyes:
                T = frames[e]
                self._eyeballs[e].position = T[:3, 3]
                self._pupils[e].position = T[:3, 3] + self._pupil_offset * (T[:3, :3] @ self.axis)
            self._links.points = self._link_points(frames)
            self._rays.points = gaze_segments(frames, self.eyes, np.asarray(target, dtype=np.float64), axis=self.axis)
            show = fixation is not None and bool(np.all(np.isfinite(fixation)))
            if show:
                self._fixation.position = np.asarray(fixation, dtype=np.float64)
            self._fixation.visible = show
        self.updates += 1
        return frames
