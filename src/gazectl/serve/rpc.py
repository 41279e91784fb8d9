"""IGazeControl's semantics as named calls on a :class:`gazectl.serve.GazeServer`: one table every
front serves (the Zenoh front's queryable, the ROS 2 front's ``~/rpc`` service-by-topics) and that a
Python program can call in-process (:func:`call`).

Each method takes keyword arguments (JSON-able: numbers, strings, lists) and returns a JSON-able
result. A refused call raises :class:`gazectl.serve.InputRejected`, ``ValueError``, ``TypeError`` or
``KeyError`` with a message that says what was wrong; the fronts turn it into ``{"ok": false,
"error": ..., "reason": ...}``.

The IGazeControl method each call stands for is :data:`IGAZECONTROL` (the README prints it as a table).

Units: metres, radians, seconds, pixels. Points in the base frame unless a ``frame`` is given.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, Dict, Optional, Sequence, Tuple

import numpy as np

from .core import GazeServer
from .stereo_servo import vergence_error
from .types import InputRejected

__all__ = ["METHODS", "IGAZECONTROL", "call", "triangulate", "point_on_plane"]


def _arr(x: Any) -> Any:
    return None if x is None else np.asarray(x, dtype=np.float64).tolist()


def _q(s: GazeServer) -> np.ndarray:
    with s._lock:
        latest = s._latest
    if latest is None:
        raise InputRejected("no_state", "no joint state has arrived yet: this call needs the measured posture")
    return s.controller.to_control(latest[0])


def _ray(s: GazeServer, eye: str, u: float, v: float) -> Tuple[np.ndarray, np.ndarray]:
    """The camera centre and the unit direction of pixel (u, v) at the measured posture."""
    q = _q(s)
    c = s.controller
    p1, p2 = c.pixel_point(eye, u, v, 1.0, q), c.pixel_point(eye, u, v, 2.0, q)
    d = p2 - p1
    d /= np.linalg.norm(d)
    return p1 - d * float(np.dot(p2 - p1, d)), d


def triangulate(o1: np.ndarray, d1: np.ndarray, o2: np.ndarray, d2: np.ndarray) -> Optional[np.ndarray]:
    """The mid-point of the closest points of two rays (None if parallel or behind either camera)."""
    w = o1 - o2
    b = float(np.dot(d1, d2))
    den = 1.0 - b * b
    if den < 1e-12:
        return None
    t1 = (b * float(np.dot(d2, w)) - float(np.dot(d1, w))) / den
    t2 = (float(np.dot(d2, w)) - b * float(np.dot(d1, w))) / den
    if t1 <= 0 or t2 <= 0:
        return None
    return 0.5 * (o1 + t1 * d1 + o2 + t2 * d2)


def point_on_plane(o: np.ndarray, d: np.ndarray, plane: Sequence[float]) -> Optional[np.ndarray]:
    """Where the ray o + t d (t > 0) meets the plane a x + b y + c z + d = 0 (None if it does not)."""
    n, k = np.asarray(plane[:3], dtype=np.float64), float(plane[3])
    den = float(np.dot(n, d))
    if abs(den) < 1e-12:
        return None
    t = -(float(np.dot(n, o)) + k) / den
    return o + t * d if t > 0 else None


def _stereo(s: GazeServer, what: str) -> None:
    if not s.controller.stereo:
        raise ValueError(f"{what} needs a head with two eyes; this one has {', '.join(s.controller.eyes)}")


def _blocked_vergence(s: GazeServer, point: np.ndarray) -> np.ndarray:
    """The point moved along its direction to the blocked vergence (block_eyes)."""
    ver = s._blocked_vergence
    if ver is None:
        return point
    az, el, _ = s.controller.angles_of(point)
    return s.controller.point_of(az, el, ver)


def _look_point(s: GazeServer, point: Sequence[float], frame: str = "", sync: bool = False, timeout: float = 10.0) -> Any:
    p = s.resolve(point, frame)
    p = _blocked_vergence(s, p)
    _neck_tolerance(s, p)
    s.look_at_point(p)
    if sync:
        return {"point": _arr(p), "done": s.wait_motion_done(timeout)}
    return {"point": _arr(p)}


def _neck_tolerance(s: GazeServer, p: np.ndarray) -> None:
    """iCub's neck angle tolerance: a target within it of where the face points leaves the neck still."""
    tol = s.options.neck_tolerance
    n = 2 if s.controller.pan_tilt else 3
    if tol <= 0 or s.controller.pan_tilt:
        if s._neck_held:
            for j in range(n):
                s.clear_neck(j)
            s._neck_held = False
        return
    q = _q(s)
    T = s.head.fk(q)["head_center"]
    d = p - T[:3, 3]
    ang = math.acos(max(-1.0, min(1.0, float(np.dot(T[:3, 2], d) / np.linalg.norm(d)))))
    if ang <= tol:
        for j in range(n):
            s.block_neck(j, float(q[j]))
        s._neck_held = True
    elif s._neck_held:
        for j in range(n):
            s.clear_neck(j)
        s._neck_held = False


def _on_ray_with_vergence(s: GazeServer, o: np.ndarray, d: np.ndarray, vergence: float, clamp: bool) -> np.ndarray:
    """The point o + t d (t in [0.05, 100] m) whose vergence is ``vergence`` (bisection on the depth);
    beyond that range the nearer end with ``clamp``, else ValueError."""
    c = s.controller
    lo, hi = 0.05, 100.0
    if c.angles_of(o + hi * d)[2] > vergence or c.angles_of(o + lo * d)[2] < vergence:
        if not clamp:
            raise ValueError(f"no point on the pixel's ray between {lo} and {hi} m has vergence {math.degrees(vergence):.3g} deg")
        return o + (hi if c.angles_of(o + hi * d)[2] > vergence else lo) * d
    for _ in range(60):  # vergence falls with depth along the ray
        mid = 0.5 * (lo + hi)
        if c.angles_of(o + mid * d)[2] > vergence:
            lo = mid
        else:
            hi = mid
    return o + 0.5 * (lo + hi) * d


def _mono_pixel_vergence(s: GazeServer, eye: str, u: float, v: float, vergence: float) -> Any:
    """The point on pixel (u, v)'s ray whose vergence is ``vergence``."""
    _stereo(s, "look_at_mono_pixel_with_vergence")
    if not 0.0 < vergence < math.pi:
        raise ValueError(f"vergence must lie within (0, pi) [rad], got {vergence}")
    return _look_point(s, _on_ray_with_vergence(s, *_ray(s, eye, u, v), vergence, clamp=False))


def _look_stereo(s: GazeServer, ur: float, vr: float, ul: float, vl: float) -> Any:
    """lookAtStereoPixels, streamed (gazectl.serve.stereo_servo): along the dominant eye's pixel ray,
    at the vergence the PID on the pixels' disparity asks for."""
    _stereo(s, "look_at_stereo_pixels")
    q = _q(s)
    c = s.controller
    e = vergence_error(float(ul), float(ur), c.intrinsics("left"), c.intrinsics("right"))
    sv = s._stereo_servo
    ver = min(max(c.angles(q)[2] + sv.vergence_step(e), 1e-3), math.pi - 1e-3)
    eye = sv.options.dominant_eye
    u, v = (ul, vl) if eye == "left" else (ur, vr)
    r = _look_point(s, _on_ray_with_vergence(s, *_ray(s, eye, u, v), ver, clamp=True))
    return dict(r, vergence=ver, vergence_error=e)


def _stereo_pixels(s: GazeServer, ur: float, vr: float, ul: float, vl: float) -> Optional[np.ndarray]:
    _stereo(s, "a stereo pixel pair")
    p = triangulate(*_ray(s, "right", ur, vr), *_ray(s, "left", ul, vl))
    if p is None:
        raise InputRejected("value", "the two pixels' rays do not meet in front of the cameras")
    return p


def _block_eyes(s: GazeServer, vergence: Optional[float] = None) -> Any:
    _stereo(s, "block_eyes")
    ver = s.controller.angles()[2] if vergence is None else float(vergence)
    if not (math.isfinite(ver) and 0.0 < ver < math.pi):
        raise ValueError(f"vergence must lie within (0, pi) [rad], got {ver}")
    s._blocked_vergence = ver
    return {"vergence": ver}


def _clear_eyes(s: GazeServer) -> Any:
    s._blocked_vergence = None
    return None


def _pose(s: GazeServer, frame: str, time: Optional[float] = None) -> Any:
    """A frame's pose at the last published state, or at ``time`` (a camera's capture time: the
    posture interpolated between the joint states around it)."""
    if time is not None:
        stamp, q = s.posture_at(time)
        poses = s.head.fk(s.controller.to_control(q))
        if frame not in poses:
            raise KeyError(f"no pose {frame!r}; frames: {sorted(poses)}")
        return {"stamp": stamp, "pose": _arr(poses[frame])}
    st = s.state
    if st is None:
        raise InputRejected("no_state", "no tick has run yet")
    if frame not in st.poses:
        raise KeyError(f"no pose {frame!r}; poses: {sorted(st.poses)}")
    return {"stamp": st.stamp, "pose": _arr(st.poses[frame])}


#: A minimum-jerk move of duration T is at 95 % of its way at 0.812 T; a critically damped double
#: pole w at 4.744 / w: the servo tracker's bandwidth for a trajectory time T is 5.84 / T.
_TRACKER_PER_TIME = 4.744 / 0.812


def _trajectory_time(s: GazeServer, which: str, time: float) -> Any:
    """setNeckTrajTime / setEyesTrajTime: the minimum-jerk profile's time, or the servo profile's
    tracker bandwidth that reaches 95 % when a minimum-jerk move of that time does."""
    if not (isinstance(time, (int, float)) and math.isfinite(time) and time > 0):
        raise ValueError(f"the trajectory time must be a finite number > 0 [s], got {time!r}")
    c = s.config
    if c.reference == "minjerk":
        return s.reconfigure(**{f"{which}_time": float(time)})
    if c.servo_track:
        return s.reconfigure(**{f"servo_{which}_bandwidth": _TRACKER_PER_TIME / float(time)})
    raise ValueError(f"this profile (reference {c.reference!r}, no servo tracker) has no trajectory time: its "
                     f"motion is set by its gains (reconfigure {which}_lambda, {which}_k)")


def _state(s: GazeServer) -> Any:
    st = s.state
    return None if st is None else st.to_dict()


#: name -> (function(server, **kwargs), the IGazeControl method(s) it stands for)
METHODS: Dict[str, Tuple[Callable[..., Any], str]] = {
    "look_at_point": (lambda s, point, frame="": _look_point(s, point, frame), "lookAtFixationPoint"),
    "look_at_point_sync": (lambda s, point, frame="", timeout=10.0: _look_point(s, point, frame, True, timeout),
                           "lookAtFixationPointSync"),
    "look_at_direction": (lambda s, direction: s.look_at_direction(direction), "(a target at infinity)"),
    "look_at_angles": (lambda s, azimuth, elevation, vergence, relative=False:
                       s.look_at_angles(azimuth, elevation, vergence, relative), "lookAtAbsAngles / lookAtRelAngles"),
    "look_at_angles_sync": (lambda s, azimuth, elevation, vergence, relative=False, timeout=10.0:
                            (s.look_at_angles(azimuth, elevation, vergence, relative), s.wait_motion_done(timeout))[1],
                            "lookAtAbsAnglesSync / lookAtRelAnglesSync"),
    "look_at_mono_pixel": (lambda s, eye, u, v, depth: s.look_at_pixel(eye, u, v, depth), "lookAtMonoPixel"),
    "look_at_mono_pixel_with_vergence": (lambda s, eye, u, v, vergence: _mono_pixel_vergence(s, eye, u, v, vergence),
                                         "lookAtMonoPixelWithVergence"),
    "look_at_stereo_pixels": (_look_stereo, "lookAtStereoPixels (streamed: a PID on the disparity)"),
    "set_stereo_options": (lambda s, **options: s._stereo_servo.set_options(**options), "setStereoOptions"),
    "get_stereo_options": (lambda s: dataclasses.asdict(s._stereo_servo.options), "getStereoOptions"),
    "get_3d_point": (lambda s, eye, u, v, depth: _arr(s.controller.pixel_point(eye, u, v, depth, _q(s))), "get3DPoint"),
    "get_3d_point_on_plane": (lambda s, eye, u, v, plane: _arr(point_on_plane(*_ray(s, eye, u, v), plane)),
                              "get3DPointOnPlane"),
    "triangulate": (lambda s, ur, vr, ul, vl: _arr(_stereo_pixels(s, ur, vr, ul, vl)), "triangulate3DPoint"),
    "get_fixation_point": (lambda s: _arr(s.controller.fixation_point()), "getFixationPoint"),
    "get_angles": (lambda s: list(s.controller.angles()), "getAngles"),
    "get_head_pose": (lambda s, time=None: _pose(s, "head_center", time), "getHeadPose"),
    "get_eye_pose": (lambda s, eye="right", time=None: _pose(s, {"right": "eye_right", "left": "eye_left"}.get(eye, eye)
                                                             if s.controller.stereo else ("camera" if s.controller.pan_tilt else "eye"),
                                                             time),
                     "getLeftEyePose / getRightEyePose"),
    "get_state": (_state, "(getJointsDesired, getJointsVelocities, ...)"),
    "stop": (lambda s: s.stop(), "stopControl"),
    "block_neck": (lambda s, joint, value: s.block_neck(joint, value), "blockNeckPitch / Roll / Yaw"),
    "bind_neck": (lambda s, joint, lower, upper: s.bind_neck(joint, lower, upper), "bindNeckPitch / Roll / Yaw"),
    "clear_neck": (lambda s, joint: s.clear_neck(joint), "clearNeckPitch / Roll / Yaw"),
    "get_neck_range": (lambda s, joint: list(s.controller.neck_range(joint)), "getNeckPitchRange / Roll / Yaw"),
    "block_eyes": (_block_eyes, "blockEyes"),
    "clear_eyes": (_clear_eyes, "clearEyes"),
    "set_neck_trajectory_time": (lambda s, time: _trajectory_time(s, "neck", time), "setNeckTrajTime"),
    "set_eyes_trajectory_time": (lambda s, time: _trajectory_time(s, "eye", time), "setEyesTrajTime"),
    "reconfigure": (lambda s, **changes: s.reconfigure(**changes), "(the gains, the profile)"),
    "set_tracking_mode": (lambda s, on: s.set_options(tracking=on), "setTrackingMode"),
    "get_tracking_mode": (lambda s: s.options.tracking, "getTrackingMode"),
    "set_stabilization_mode": (lambda s, on: s.set_options(stabilization=on), "setStabilizationMode"),
    "get_stabilization_mode": (lambda s: s.options.stabilization, "getStabilizationMode"),
    "set_vor_gain": (lambda s, gain: s.set_options(vor_gain=gain), "setVORGain / setOCRGain (the gyro's gain)"),
    "set_saccades_mode": (lambda s, on: s.set_options(saccades=on), "setSaccadesMode"),
    "set_saccades_inhibition_period": (lambda s, period: s.set_options(saccade_inhibition=period),
                                       "setSaccadesInhibitionPeriod"),
    "set_saccades_activation_angle": (lambda s, angle: s.set_options(saccade_activation=angle),
                                      "setSaccadesActivationAngle"),
    "set_neck_tolerance": (lambda s, angle: s.set_options(neck_tolerance=angle), "setNeckAngleUserTolerance"),
    "set_gaze_tolerance": (lambda s, angle: s.set_options(gaze_tolerance=angle), "(motion-done's threshold)"),
    "register_checkpoint": (lambda s, fraction: s.register_checkpoint(fraction), "registerEvent(motion-ongoing)"),
    "check_motion_done": (lambda s: s.wait_motion_done(0.0), "checkMotionDone"),
    "check_saccade_done": (lambda s: s.wait_saccade_done(0.0), "checkSaccadeDone"),
    "wait_motion_done": (lambda s, timeout=10.0: s.wait_motion_done(timeout), "waitMotionDone"),
    "wait_saccade_done": (lambda s, timeout=10.0: s.wait_saccade_done(timeout), "waitSaccadeDone"),
    "store_context": (lambda s: s.store_context(), "storeContext"),
    "restore_context": (lambda s, id: s.restore_context(int(id)), "restoreContext"),
    "delete_context": (lambda s, id: s.delete_context(int(id)), "deleteContext"),
    "gyro": (lambda s, omega: s.gyro(omega), "(the stabilizer's gyro input)"),
    "activate": (lambda s: s.activate(), "(ros2_control's on_activate)"),
    "deactivate": (lambda s: s.deactivate(), "(on_deactivate)"),
    "reset": (lambda s: s.reset(), "(leave fault)"),
}

#: IGazeControl method -> the call here (the README's table).
IGAZECONTROL: Dict[str, str] = {v[1]: k for k, v in METHODS.items()}


def call(server: GazeServer, method: str, args: Optional[Dict[str, Any]] = None) -> Any:
    """Call ``method`` with keyword ``args``; raises what the method raises, or KeyError for an
    unknown method (the message lists them)."""
    entry = METHODS.get(method)
    if entry is None:
        raise KeyError(f"unknown method {method!r}; methods: {', '.join(sorted(METHODS))}")
    args = dict(args or {})
    try:
        return entry[0](server, **args)
    except TypeError as e:
        if "argument" in str(e):
            raise TypeError(f"{method}: {e}") from None
        raise
