"""Choosing a head's chain in a robot file's tree: the joints by role (names or given), the camera
frame and its optical axis, held joints, limits, and the geometry measured on the chain."""

from __future__ import annotations

import math
import re
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from ..heads.base import angle_between
from .recognition import Condition, _EXACT_M, _EXACT_RAD
from .tree import _Frame, _Tree


# ---- choosing the chain ----------------------------------------------------------------------
def _rotational(tree: _Tree) -> List[str]:
    return [n for n, j in tree.joints.items() if j.kind in ("revolute", "continuous")]


def _match(tree: _Tree, patterns: Sequence[str], role: str) -> Optional[str]:
    names = _rotational(tree)
    for pat in patterns:
        hits = [n for n in names if re.fullmatch(pat, n, flags=re.IGNORECASE)]
        if len(hits) == 1:
            return hits[0]
        if len(hits) > 1:
            raise ValueError(f"{tree.source}: the {role} joint is ambiguous: {hits} all match {pat!r}; "
                             "name it explicitly")
    return None


def _check_joint(tree: _Tree, name: Any, role: str) -> str:
    if not isinstance(name, str):
        raise TypeError(f"{role} must be a joint name (str), got {type(name).__name__}")
    if name not in tree.joints:
        raise ValueError(f"{tree.source}: no joint named {name!r} ({role}); available revolute joints: "
                         f"{_rotational(tree)}")
    if tree.joints[name].kind not in ("revolute", "continuous"):
        raise ValueError(f"{tree.source}: joint {name!r} ({role}) is {tree.joints[name].kind}, not revolute")
    return name


def _names(value: Any, what: str) -> Tuple[str, ...]:
    if isinstance(value, str) or not isinstance(value, (list, tuple)):
        raise TypeError(f"{what} must be a list of joint names, got {value!r}")
    return tuple(value)


def _check_chain(tree: _Tree, chain: Sequence[str]) -> None:
    """Each joint must be a descendant of the one before it."""
    for a, b in zip(chain, chain[1:]):
        if a not in tree.ancestors(tree.joints[b].parent):
            raise ValueError(f"{tree.source}: joint {b!r} is not on the chain after {a!r} "
                             f"(its ancestors: {tree.ancestors(tree.joints[b].parent)})")


# Sensor frames that are not the camera a head aims: an IMU inside a depth camera, the depth or
# infrared imagers of an RGB-D unit. Used only when nothing else is carried by the head.
_NOT_THE_CAMERA = re.compile(r"imu|gyro|accel|depth|infra|(^|_)ir(\d|_|$)|laser|lidar|sonar", re.IGNORECASE)
# "rgbd" names an RGB-D unit (its device frame, 12 mm from its colour imager on TALOS), not the colour imager
_COLOUR = re.compile(r"rgb(?!d)|colou?r", re.IGNORECASE)
_CAMERA_WORD = re.compile(r"camera|cam|optical", re.IGNORECASE)
_EYE_WORD = re.compile(r"(^|_)eyes?(_|$)", re.IGNORECASE)


def _camera_rank(f: _Frame) -> Tuple[int, str]:
    """(tier, why): 0 a camera the file declares (an MJCF <camera>), 1 a colour optical frame, 2
    another camera optical frame, 3 a camera frame that is not optical or an eye's frame (``r_eye``:
    a head whose eyes are fixed), 4 a sensor frame that is not
    the camera (IMU, depth, infrared), 5 any other frame."""
    n = f.name
    if f.kind == "camera":
        return 0, "a camera the file declares (MJCF <camera>: looks along its -z)"
    if _NOT_THE_CAMERA.search(n):
        return 4, f"a sensor frame that is not the camera ({_NOT_THE_CAMERA.search(n).group(0)}): only if nothing else"
    if "optical" in n.lower():
        if _COLOUR.search(n):
            return 1, "a colour (rgb) optical frame"
        return 2, "a camera optical frame"
    if _CAMERA_WORD.search(n):
        return 3, "a camera frame, not an optical one (the optical axis is then the axis pointing forward)"
    if _EYE_WORD.search(n):
        return 3, "an eye's frame (its camera; the optical axis is the axis pointing forward)"
    return 5, "a frame on the head, not named as a camera"


def _camera_candidates(tree: _Tree, last_joint: str, hint: str = "") -> List[Tuple[str, str]]:
    """The frames carried by `last_joint` (or its descendants) that could be its camera, best first,
    each with why: by tier (:func:`_camera_rank`), then the eye's side (`hint`: "r" / "l"), then the
    shorter name."""
    below = [f for f in tree.frames.values() if f.joint is not None and last_joint in tree.ancestors(f.joint)
             and f.kind != "joint"]  # a URDF fixed joint's frame is its child link's
    def side(f: _Frame) -> int:
        n = f.name.lower()
        return 0 if hint and re.search(rf"(^|_){hint}(_|$)|^{hint}(?=[a-z]*eye)|{'right' if hint == 'r' else 'left'}", n) else 1
    ranked = sorted(below, key=lambda f: (_camera_rank(f)[0], side(f), len(f.name), f.name))
    out = []
    for f in ranked:
        tier, why = _camera_rank(f)
        if tier <= 4:
            out.append((f.name, why))
    if not out:
        own = [f for f in below if f.joint == last_joint and np.allclose(f.placement, np.eye(4), atol=1e-12)]
        pool = own or ranked
        for f in sorted(pool, key=lambda f: (len(f.name), f.name))[:5]:
            out.append((f.name, "no camera frame on the head: the joint's own link, aimed along its forward axis"
                        if f in own else _camera_rank(f)[1]))
    return out


def _camera_default(tree: _Tree, last_joint: str, hint: str = "") -> Tuple[str, Tuple[str, ...]]:
    """The camera frame carried by `last_joint` (or its descendants), and the candidates with why one
    won (``"name: reason"``, best first): a declared camera, a colour optical frame, another optical
    frame, a camera frame; IMU, depth and infrared frames only if nothing else; else the joint's
    child link."""
    cands = _camera_candidates(tree, last_joint, hint)
    if not cands:
        raise ValueError(f"{tree.source}: no frame is carried by joint {last_joint!r}; name the camera frame")
    return cands[0][0], tuple(f"{n}: {why}" for n, why in cands[:16])


_AXES = {"+x": (0, 1.0), "-x": (0, -1.0), "+y": (1, 1.0), "-y": (1, -1.0), "+z": (2, 1.0), "-z": (2, -1.0)}


def _optical_axis(spec: Any, frame: str, T_base_cam: np.ndarray, forward: np.ndarray,
                  kind: str = "frame") -> Tuple[np.ndarray, str]:
    """The optical axis in the camera frame and why: given; -z of an MJCF <camera> (MuJoCo's
    convention: a camera looks along its -z, y up in the image); +z of a ROS optical frame (REP 103:
    z forward, x right, y down); else the frame axis pointing forward at zero."""
    if spec is not None:
        if isinstance(spec, str):
            if spec not in _AXES:
                raise ValueError(f"optical_axis must be one of {list(_AXES)} or 3 numbers, got {spec!r}")
            k, s = _AXES[spec]
            v = np.zeros(3)
            v[k] = s
            return v, f"{frame}: {spec} (given)"
        v = np.asarray(spec, dtype=float)
        if v.shape != (3,) or not np.all(np.isfinite(v)) or np.linalg.norm(v) < 1e-12:
            raise ValueError(f"optical_axis must be a finite non-zero 3-vector (camera frame), got {spec!r}")
        return v / np.linalg.norm(v), f"{frame}: {np.round(v / np.linalg.norm(v), 6).tolist()} (given)"
    if kind == "camera":
        return np.array([0.0, 0.0, -1.0]), f"{frame}: -z (an MJCF <camera>: MuJoCo's cameras look along their -z)"
    if "optical" in frame.lower():
        return np.array([0.0, 0.0, 1.0]), f"{frame}: +z (ROS optical-frame convention)"
    # The frame axis that points forward at the zero posture.
    R = T_base_cam[:3, :3]
    scores = {name: s * float(R[:, k] @ forward) for name, (k, s) in _AXES.items()}
    best = max(scores, key=lambda n: scores[n])
    k, s = _AXES[best]
    v = np.zeros(3)
    v[k] = s
    return v, (f"{frame}: {best} (the frame axis pointing forward at the zero posture; "
               f"{math.degrees(math.acos(min(1.0, scores[best]))):.2f} deg from forward)")


def _line_distance(p: np.ndarray, u: np.ndarray, q: np.ndarray, v: np.ndarray) -> float:
    n = np.cross(u, v)
    if np.linalg.norm(n) < 1e-12:
        return float(np.linalg.norm(np.cross(q - p, u)))
    return float(abs((q - p) @ n) / np.linalg.norm(n))


def _closest_points(p: np.ndarray, u: np.ndarray, q: np.ndarray, v: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    r = p - q
    b, d, e = u @ v, u @ r, v @ r
    den = 1.0 - b * b
    s, t = (b * e - d) / den, (e - b * d) / den
    return p + s * u, q + t * v


def _perp_dev_deg(u: np.ndarray, v: np.ndarray) -> float:
    """How far from perpendicular two unit vectors are [deg]."""
    return abs(90.0 - math.degrees(angle_between(u, v)))


def _cond_mm(name: str, metres: float, note: str = "", tol_m: float = _EXACT_M, elements: Sequence[str] = ()) -> Condition:
    return Condition(name, metres * 1e3, "mm", tol_m * 1e3, metres <= tol_m, note, tuple(elements))


def _cond_deg(name: str, deg: float, note: str = "", tol_rad: float = _EXACT_RAD, elements: Sequence[str] = ()) -> Condition:
    return Condition(name, deg, "deg", math.degrees(tol_rad), deg <= math.degrees(tol_rad), note, tuple(elements))


def _frame_with_z(R: np.ndarray, axis_in_frame: np.ndarray) -> np.ndarray:
    """A rotation R' = R C whose z column is R @ axis_in_frame (C a fixed rotation of the frame)."""
    z = axis_in_frame / np.linalg.norm(axis_in_frame)
    if np.allclose(z, [0.0, 0.0, 1.0], atol=0.0):
        return R.copy()
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = helper - (helper @ z) * z
    x /= np.linalg.norm(x)
    C = np.column_stack([x, np.cross(z, x), z])
    return R @ C


def _violations(conditions: Sequence[Condition]) -> List[Condition]:
    return [c for c in conditions if not c.holds]


def _raise_violated(source: str, structure: str, conditions: Sequence[Condition]) -> None:
    bad = _violations(conditions)
    if bad:
        detail = "; ".join(f"{c.where()}: {c.amount()}" for c in bad)
        raise ValueError(f"{source}: the algebraic IK of a {structure} cannot solve this chain: {detail}")


def _held_angles(tree: _Tree, fixed_joints: Optional[Mapping[str, float]], head: Sequence[str]) -> Dict[str, float]:
    held: Dict[str, float] = {n: 0.0 for n, j in tree.joints.items() if n not in head}
    if fixed_joints is None:
        return held
    if not isinstance(fixed_joints, Mapping):
        raise TypeError(f"fixed_joints must be a mapping joint name -> angle [rad or m], got {type(fixed_joints).__name__}")
    for k, v in fixed_joints.items():
        if k not in tree.joints:
            raise ValueError(f"{tree.source}: fixed_joints names no joint {k!r}; available: {list(tree.joints)}")
        if k in head:
            raise ValueError(f"{tree.source}: fixed_joints holds {k!r}, which is a head joint")
        if isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) or not math.isfinite(float(v)):
            raise ValueError(f"fixed_joints[{k!r}] must be a finite number, got {v!r}")
        held[k] = float(v)
    return held


def _limits(tree: _Tree, name: str, notes: List[str]) -> Tuple[float, float, float, float]:
    j = tree.joints[name]
    lo, hi = j.lower, j.upper
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo >= hi:
        notes.append(f"joint {name!r}: position limits [{lo}, {hi}] unusable; [-pi, pi] used")
        lo, hi = -math.pi, math.pi
    vel, eff = j.velocity, j.effort
    if not (math.isfinite(vel) and vel > 0.0):
        notes.append(f"joint {name!r}: no velocity limit in the file; 1 rad/s used (a placeholder)")
        vel = 1.0
    if not (math.isfinite(eff) and eff > 0.0):
        notes.append(f"joint {name!r}: no effort limit in the file; 1 N m used (a placeholder)")
        eff = 1.0
    return lo, hi, vel, eff


def _base_pose(tree: _Tree, base: Optional[str], q: Mapping[str, float]) -> Tuple[str, np.ndarray]:
    name = tree.root if base is None else base
    if not isinstance(name, str):
        raise TypeError(f"base_link must be a link name (str), got {type(name).__name__}")
    if name not in tree.frames:
        links = [f for f in tree.frames if f not in tree.joints]
        raise ValueError(f"{tree.source}: no link named {name!r} (base_link); available: {links[:60]}"
                         + (" ..." if len(links) > 60 else ""))
    return name, tree.frame_pose(name, q)


def _forward(tree: _Tree, q: Mapping[str, float], T_base_inv: np.ndarray, axis_joint: str, lateral_joint: str,
             cam: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Forward, base frame: horizontal, normal to the lateral (tilt) axis, pointing from the last
    neck axis toward the camera; +x if that is undefined."""
    T = T_base_inv @ tree.joint_pose(axis_joint, q)
    Tl = T_base_inv @ tree.joint_pose(lateral_joint, q)
    lat = Tl[:3, :3] @ tree.joints[lateral_joint].axis
    f = np.cross(lat, up)
    if np.linalg.norm(f) < 1e-6:
        return np.array([1.0, 0.0, 0.0])
    f /= np.linalg.norm(f)
    r = cam - T[:3, 3]
    return f if r @ f >= 0 else -f


def _camera_frame(tree: _Tree, name: Any, last_joint: str, role: str) -> str:
    if not isinstance(name, str):
        raise TypeError(f"camera frame must be a frame name (str), got {type(name).__name__}")
    if name not in tree.frames:
        raise ValueError(f"{tree.source}: no frame named {name!r} ({role} camera); frames carried by "
                         f"{last_joint!r}: {[f.name for f in tree.frames.values() if f.joint and last_joint in tree.ancestors(f.joint)]}")
    f = tree.frames[name]
    if f.joint is None or last_joint not in tree.ancestors(f.joint):
        raise ValueError(f"{tree.source}: camera frame {name!r} ({role}) is not on the chain: it is not carried by "
                         f"joint {last_joint!r} (it hangs off {f.joint or tree.root!r})")
    return name


