"""A stateful gaze controller with the commands of iCub's IGazeControl (the C++ class
``gazectl::GazeController`` in include/gazectl/controller.hpp).

A robot's loop calls one object every tick::

    c = gazectl.GazeController(stereo=gazectl.icub_stereo(), rate=1000.0)
    c.look_at_point([-1.0, 0.2, 0.4])          # any time; ValueError naming the field if bad
    q_des = c.update(q, qd)                     # each tick: measured 6 joints in, 6 references out

Supported now: joint references for the 6-joint stereo head (neck pitch, roll, yaw, eye tilt,
version, vergence [rad]); torques by the sliding-mode law for the 6-joint stereo head
(:meth:`GazeController.update_stereo_torques`, given the plant's 6x6 M and bias in the stereo
coordinates) and for a 5-joint one-eye plant (:meth:`GazeController.update_torques`).
:func:`gazectl.simulate.simulate_stereo` runs this object (the one you pass, blocks and binds
included) against the stereo plant (Pinocchio); :func:`gazectl.simulate.simulate` (one eye) does not.

Units: metres, radians, seconds, pixels; points in the model's base frame.

Conventions:

* Gaze frame A (fixed in the base frame): origin at the mid-point of the eye centres with all joints
  at zero (the cyclopean point), z straight ahead (the face direction at zero), x toward the right
  eye, y = z x x (down). On iCub: z = -x_root, x = +y_root, y = -z_root.
* Angles of a point, v = R_A^T (p - o_A): azimuth = atan2(v_x, v_z) (> 0 toward the right eye),
  elevation = atan2(-v_y, hypot(v_x, v_z)) (> 0 up), vergence = 2 atan2(b, |v|) with b half the
  eye baseline (iCub's distance-equivalent vergence; it equals the vergence joint only straight
  ahead). Relative angles are added to the current ones (those of the measured fixation point).
* Cameras: pinhole; the camera frame is the eye frame (optical axis +z); u grows along the eye
  frame's +x (right on iCub), v along +y (down). A pixel (u, v) at depth z (the camera-frame z of
  the point) is ``eye.p + z R ((u - cx)/fx, (v - cy)/fy, 1)``. Default intrinsics, per eye and
  settable: iCub's 320 x 240 cameras, fx = fy = 257 px, cx = 160 px, cy = 120 px (a default, not a
  calibration).
* Block / bind a neck joint (0 or "neck_pitch", 1 "neck_roll", 2 "neck_yaw"): its range is narrowed
  in the controller's copy of the head at command time; the IK clamps it and the eyes take over.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple, Union

import numpy as np

from . import _core
from .model import ArrayLike, Status, _as_vec
from .stereo import STEREO_JOINT_NAMES, StereoHead, icub_stereo

__all__ = ["GazeController", "Intrinsics", "NECK_JOINTS"]

NECK_JOINTS: Tuple[str, ...] = ("neck_pitch", "neck_roll", "neck_yaw")


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics of one camera [px]. The default is iCub's 320 x 240 cameras
    (fx = fy = 257 px, principal point at the image centre): a default, not a calibration."""

    fx: float = 257.0
    fy: float = 257.0
    cx: float = 160.0
    cy: float = 120.0


def _number(name: str, x: Any) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a number, got {x!r}")
    return float(x)


def _eye(eye: Any) -> str:
    if eye not in ("right", "left"):
        raise ValueError(f"eye must be 'right' or 'left', got {eye!r}")
    return str(eye)


def _joint(joint: Union[int, str]) -> int:
    if isinstance(joint, str):
        if joint not in NECK_JOINTS:
            raise ValueError(f"joint must be one of {NECK_JOINTS} or 0, 1, 2, got {joint!r}")
        return NECK_JOINTS.index(joint)
    if isinstance(joint, bool) or not isinstance(joint, (int, np.integer)) or not 0 <= int(joint) <= 2:
        raise ValueError(f"joint must be one of {NECK_JOINTS} or 0, 1, 2, got {joint!r}")
    return int(joint)


def _finite_vec(x: ArrayLike, n: int, name: str) -> np.ndarray:
    a = _as_vec(x, n, name)
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise ValueError(f"{name}[{int(bad[0])}] must be finite, got {a[bad[0]]}")
    return a


class GazeController:
    """Gaze control of a stereo head, stateful, one object per control loop.

    Args:
        stereo: the head (default :func:`gazectl.icub_stereo`).
        rate: control rate [Hz] (the torque feedforward's time step is 1 / rate).
        law: sliding-mode gains and switching function, a :class:`gazectl.simulate.ControllerConfig`
            (default: the paper's, ``ControllerConfig.paper()``); its ``feedforward`` is used by
            :meth:`update_torques`, its ``rule`` / ``roll`` are not (the controller keeps the
            eye baseline level and holds the roll only when you narrow the roll's range).
        eyes_on_measured_neck: per tick, solve the eyes from the measured neck (the paper's loop:
            the eyes make up for a neck still on its way) rather than from the neck reference.
    """

    def __init__(
        self,
        stereo: Optional[StereoHead] = None,
        rate: float = 1000.0,
        law: Optional[Any] = None,
        *,
        eyes_on_measured_neck: bool = True,
    ) -> None:
        from .simulate import ControllerConfig  # lazy: simulate imports the simulator

        self.stereo = icub_stereo() if stereo is None else stereo
        if not isinstance(self.stereo, StereoHead):
            raise ValueError(f"stereo must be a gazectl.StereoHead, got {type(stereo).__name__}")
        rate = _number("rate", rate)
        if not (math.isfinite(rate) and rate > 0):
            raise ValueError(f"rate must be a finite number > 0 [Hz], got {rate}")
        self.law = ControllerConfig.paper() if law is None else law
        if not isinstance(self.law, ControllerConfig):
            raise ValueError(f"law must be a gazectl.simulate.ControllerConfig, got {type(law).__name__}")
        self.law.validate()
        if not isinstance(eyes_on_measured_neck, bool):
            raise ValueError(f"eyes_on_measured_neck must be a bool, got {eyes_on_measured_neck!r}")
        neck, eye, switch = self.law._law_args()
        self._c = _core.GazeController(
            self.stereo._core, neck, eye, switch, rate, eyes_on_measured_neck, bool(self.law.feedforward)
        )

    # ---- commands -------------------------------------------------------------------------------

    def look_at_point(self, point: ArrayLike) -> None:
        """Look at a 3D point [m, base frame] (iCub: lookAtFixationPoint)."""
        self._c.look_at_point(_finite_vec(point, 3, "point"))

    def look_at_angles(self, azimuth: float, elevation: float, vergence: float, relative: bool = False) -> None:
        """Look at gaze angles [rad] (iCub: lookAtAbsAngles / lookAtRelAngles).

        Absolute: in the gaze frame A (module docstring). Relative: added to the current angles
        (:meth:`angles`). The resulting elevation must lie in [-pi/2, pi/2] and the vergence in
        (0, pi) (the distance is b / tan(vergence / 2) from the cyclopean point); the azimuth wraps.
        """
        if not isinstance(relative, bool):
            raise ValueError(f"relative must be a bool, got {relative!r}")
        self._c.look_at_angles(
            _number("azimuth", azimuth), _number("elevation", elevation), _number("vergence", vergence), relative
        )

    def look_at_pixel(self, eye: str, u: float, v: float, depth: float) -> None:
        """Look at pixel (u, v) [px] of the "right" or "left" camera, at depth [m] (the camera-frame
        z of the point), as seen from the measured posture (iCub: lookAtMonoPixel)."""
        self._c.look_at_pixel(_eye(eye), _number("u", u), _number("v", v), _number("depth", depth))

    def block_neck(self, joint: Union[int, str], value: float) -> None:
        """Hold a neck joint at ``value`` [rad] (within its limits); the eyes take over
        (iCub: blockNeckPitch / Roll / Yaw)."""
        self._c.block_neck(_joint(joint), _number("value", value))

    def bind_neck(self, joint: Union[int, str], lower: float, upper: float) -> None:
        """Keep a neck joint within [lower, upper] [rad], inside its limits (iCub: bindNeckPitch / ...)."""
        self._c.bind_neck(_joint(joint), _number("lower", lower), _number("upper", upper))

    def clear_neck(self, joint: Union[int, str]) -> None:
        """Give a neck joint its full range back (iCub: clearNeckPitch / ...)."""
        self._c.clear_neck(_joint(joint))

    def neck_range(self, joint: Union[int, str]) -> Tuple[float, float]:
        """The current range [rad] of a neck joint: its limits, or the block / bind."""
        return tuple(self._c.neck_range(_joint(joint)))

    def set_intrinsics(self, eye: str, intrinsics: Intrinsics) -> None:
        """Set one camera's pinhole intrinsics [px] (fx, fy > 0)."""
        if not isinstance(intrinsics, Intrinsics):
            raise ValueError(f"intrinsics must be a gazectl.Intrinsics, got {type(intrinsics).__name__}")
        k = intrinsics
        self._c.set_intrinsics(
            _eye(eye), _number("fx", k.fx), _number("fy", k.fy), _number("cx", k.cx), _number("cy", k.cy)
        )

    def intrinsics(self, eye: str) -> Intrinsics:
        """One camera's pinhole intrinsics [px]."""
        return Intrinsics(*self._c.intrinsics(_eye(eye)))

    def stop(self) -> None:
        """Forget the command: :meth:`update` then holds the measured posture."""
        self._c.stop()

    def set_state(self, q: ArrayLike, qd: Optional[ArrayLike] = None) -> None:
        """Set the measured joints q [rad] (6,) and speeds qd [rad/s] (6,) without a tick."""
        self._c.set_state(_finite_vec(q, 6, "q"), np.zeros(6) if qd is None else _finite_vec(qd, 6, "qd"))

    # ---- the tick -------------------------------------------------------------------------------

    def update(self, q: ArrayLike, qd: ArrayLike) -> np.ndarray:
        """One tick: measured stereo joints q [rad] (6,) and speeds qd [rad/s] (6,) in, the joint
        references q_des [rad] (6,) out. Without a command it holds q. Raises ValueError on a
        non-finite q or qd (the C++ tick instead holds the last references)."""
        q_des, _ = self._c.update(_finite_vec(q, 6, "q"), _finite_vec(qd, 6, "qd"))
        return q_des

    def update_torques(
        self, eye: str, q: ArrayLike, qd: ArrayLike, M: ArrayLike, bias: ArrayLike
    ) -> Dict[str, Any]:
        """One tick for a 5-joint one-eye plant (neck pitch, roll, yaw, eye tilt, that eye's pan):
        q [rad], qd [rad/s], the plant's mass matrix M (5, 5) [kg m^2] and bias C qd + G [N m].
        Returns ``tau`` [N m] (5,), ``S`` [rad/s], ``saturated`` (bit mask), ``q_des`` [rad],
        ``qd_des`` [rad/s], ``qdd_des`` [rad/s^2] (zero without feedforward). Does not change the
        stereo state used by :meth:`motion_done` and :meth:`fixation_point`."""
        Mm = np.ascontiguousarray(np.asarray(M, dtype=np.float64))
        if Mm.shape != (5, 5):
            raise ValueError(f"M must have shape (5, 5), got {Mm.shape}")
        if not np.all(np.isfinite(Mm)):
            raise ValueError("M must be finite")
        return self._c.update_torques(
            _eye(eye), _finite_vec(q, 5, "q"), _finite_vec(qd, 5, "qd"), Mm, _finite_vec(bias, 5, "bias")
        )

    def update_stereo_torques(self, q: ArrayLike, qd: ArrayLike, M: ArrayLike, bias: ArrayLike) -> Dict[str, Any]:
        """One tick for the 6-joint stereo head: :meth:`update` (q [rad], qd [rad/s], (6,)), then
        the sliding-mode law with the plant's mass matrix M (6, 6) and bias C qd + G (6,) in the
        stereo coordinates [N m] (e.g. ``gazectl._sim.stereo_terms``). Returns ``tau`` [N m] (6,)
        (version: the sum of the two pan torques, vergence: half their difference; bounded by the
        smaller pan effort limit), ``S``, ``saturated`` (bit mask), ``q_des``, ``qd_des``,
        ``qdd_des`` (zero without feedforward)."""
        Mm = np.ascontiguousarray(np.asarray(M, dtype=np.float64))
        if Mm.shape != (6, 6):
            raise ValueError(f"M must have shape (6, 6), got {Mm.shape}")
        if not np.all(np.isfinite(Mm)):
            raise ValueError("M must be finite")
        return self._c.update_stereo_torques(_finite_vec(q, 6, "q"), _finite_vec(qd, 6, "qd"), Mm,
                                             _finite_vec(bias, 6, "bias"))

    @property
    def stereo_effort_limits(self) -> np.ndarray:
        """Effort limits of the 6 stereo joints [N m] (version, vergence: the smaller pan's)."""
        return self._c.stereo_effort_limits()

    # ---- outputs --------------------------------------------------------------------------------

    def motion_done(self, gaze_tol: float = 1e-3, speed_tol: float = 1e-2) -> bool:
        """True when both eyes' gaze errors at the measured posture are within ``gaze_tol`` [rad] of
        what the goal posture achieves (0 when reachable) and every measured joint speed is below
        ``speed_tol`` [rad/s] (iCub: checkMotionDone). Without a command: the joints are still."""
        return bool(self._c.motion_done(_number("gaze_tol", gaze_tol), _number("speed_tol", speed_tol)))

    def gaze_errors(self, q: Optional[ArrayLike] = None) -> Tuple[float, float]:
        """(right, left) gaze errors [rad] at posture q (default: measured) w.r.t. the target."""
        qa = self._c.measured_q() if q is None else _finite_vec(q, 6, "q")
        return tuple(self._c.gaze_errors(qa))

    def fixation_point(self, q: Optional[ArrayLike] = None) -> Optional[np.ndarray]:
        """The fixation point [m, base frame] at posture q (default: measured): the mid-point of the
        closest points of the two optical axes; None if they are parallel or diverge
        (iCub: getFixationPoint)."""
        p, _, valid = self._c.fixation(None if q is None else _finite_vec(q, 6, "q"))
        return p if valid else None

    def angles(self, q: Optional[ArrayLike] = None) -> Tuple[float, float, float]:
        """(azimuth, elevation, vergence) [rad] of the fixation point at posture q (default:
        measured); vergence 0 with parallel axes (iCub: getAngles)."""
        _, a, _ = self._c.fixation(None if q is None else _finite_vec(q, 6, "q"))
        return tuple(a)

    def angles_of(self, point: ArrayLike) -> Tuple[float, float, float]:
        """(azimuth, elevation, vergence) [rad] of a point [m, base frame]."""
        return tuple(self._c.angles_of(_finite_vec(point, 3, "point")))

    def point_of(self, azimuth: float, elevation: float, vergence: float) -> np.ndarray:
        """The point [m, base frame] with the given angles [rad] (vergence in (0, pi))."""
        v = _number("vergence", vergence)
        if not 0 < v < math.pi:
            raise ValueError(f"vergence must lie within (0, pi) [rad], got {v}")
        return self._c.point_of(_number("azimuth", azimuth), _number("elevation", elevation), v)

    def pixel_point(self, eye: str, u: float, v: float, depth: float, q: ArrayLike) -> np.ndarray:
        """The point [m, base frame] at pixel (u, v) [px] and depth [m] of a camera at posture q."""
        return self._c.pixel_point(_eye(eye), _number("u", u), _number("v", v), _number("depth", depth),
                                   _finite_vec(q, 6, "q"))

    def project(self, eye: str, point: ArrayLike, q: ArrayLike) -> Tuple[float, float, float]:
        """(u [px], v [px], depth [m]) of a point in a camera at posture q (depth <= 0: behind)."""
        return tuple(self._c.project(_eye(eye), _finite_vec(point, 3, "point"), _finite_vec(q, 6, "q")))

    # ---- state ----------------------------------------------------------------------------------

    @property
    def has_target(self) -> bool:
        return bool(self._c.has_target)

    @property
    def target(self) -> np.ndarray:
        """The commanded fixation point [m, base frame]."""
        return self._c.target()

    @property
    def goal(self) -> Dict[str, Any]:
        """The posture the motion ends in: ``q`` [rad] (6,), ``status`` (:class:`Status`),
        ``limited`` (names of clamped joints), ``gaze_error_right`` / ``_left`` [rad]."""
        g = dict(self._c.goal)
        g["status"] = Status(g["status"])
        g["limited"] = tuple(n for j, n in enumerate(STEREO_JOINT_NAMES) if g["limited"] & (1 << j))
        return g

    @property
    def reference(self) -> np.ndarray:
        """The last tick's references q_des [rad] (6,)."""
        return self._c.reference()

    @property
    def measured_q(self) -> np.ndarray:
        return self._c.measured_q()

    @property
    def measured_qd(self) -> np.ndarray:
        return self._c.measured_qd()

    @property
    def rate(self) -> float:
        """Control rate [Hz]."""
        return float(self._c.rate)

    @property
    def gaze_origin(self) -> np.ndarray:
        """o_A, the cyclopean point at the zero posture [m, base frame]."""
        return self._c.gaze_origin()

    @property
    def gaze_frame(self) -> np.ndarray:
        """R_A (3, 3): columns x_A (right), y_A (down), z_A (ahead) in the base frame."""
        return self._c.gaze_frame()

    @property
    def half_baseline(self) -> float:
        """b, half the distance between the eye centres [m]."""
        return float(self._c.half_baseline)
