"""Robot descriptions in and out: a head from a URDF (Pinocchio's parser) or an MJCF file (MuJoCo's
parser), the geometric conditions the algebraic IK relies on measured on it, and URDF export.

The chain is read from the file's own joint placements and axes (no DH step): the neck joints
(two: a pan-tilt head; three: pitch, roll, yaw), the eye joints (a shared tilt and one pan per
eye), each eye's camera frame and optical axis. Every other joint is held at a given angle (0 by
default). Limits, velocities, efforts and inertias come from the file.

Units: metres, radians, kilograms; reported deviations in mm and degrees.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

__all__ = [
    "Condition",
    "Recognition",
    "LoadedHead",
    "from_urdf",
    "from_mjcf",
    "load_urdf",
    "load_mjcf",
    "head_to_urdf",
    "pan_tilt_to_urdf",
]

PathLike = Union[str, Path]

# Geometric tolerance of the closed forms (as the C++ core's finalize): [m] and [rad].
_EXACT_M = 1e-9
_EXACT_RAD = 1e-9

# Joint-name patterns common in robot descriptions, full match, case-insensitive, in priority order.
_NECK3 = {
    "neck_pitch": (r"neck_?pitch(_joint)?", r"neck_?tilt(_joint)?", r"neck_?1(_joint)?"),
    "neck_roll": (r"neck_?roll(_joint)?", r"neck_?swing(_joint)?", r"neck_?2(_joint)?"),
    "neck_yaw": (r"neck_?yaw(_joint)?", r"neck_?pan(_joint)?", r"neck_?3(_joint)?"),
}
_PAN_TILT = {
    "pan": (r"head_?pan(_joint)?", r"head_?1(_joint)?", r"head_?yaw(_joint)?", r"neck_?yaw(_joint)?",
            r"neck_?pan(_joint)?", r"pan(_joint)?"),
    "tilt": (r"head_?tilt(_joint)?", r"head_?2(_joint)?", r"head_?pitch(_joint)?", r"neck_?pitch(_joint)?",
             r"neck_?tilt(_joint)?", r"tilt(_joint)?"),
}
_EYE_TILT = (r"eyes?_?tilt(_joint)?", r"eyes?_?pitch(_joint)?")
_EYE_PAN = {
    "right": (r"r(ight)?_?eye(_?pan|_?yaw|_?version)?(_joint)?", r"eye_?r(ight)?(_?pan)?(_joint)?"),
    "left": (r"l(eft)?_?eye(_?pan|_?yaw|_?version)?(_joint)?", r"eye_?l(eft)?(_?pan)?(_joint)?"),
}
_FACE_FRAME = r"head_?cent(er|re)(_frame)?"


@dataclass(frozen=True)
class Condition:
    """One geometric condition of the closed form, measured on a loaded model.

    Attributes:
        name: what must hold (e.g. "neck roll and yaw axes intersect").
        value: the measured deviation, in ``unit`` (0 when it holds exactly).
        unit: ``"mm"`` or ``"deg"``.
        tolerance: the largest deviation accepted, in ``unit``.
        holds: value <= tolerance.
        note: how a deviation within the tolerance is handled (or "" when it must be exact).
    """

    name: str
    value: float
    unit: str
    tolerance: float
    holds: bool
    note: str = ""

    def describe(self) -> str:
        mark = "ok" if self.holds else "VIOLATED"
        if math.isinf(self.tolerance):
            bound = "any value is handled"
        elif self.tolerance == 0.0:
            bound = "must not be 0"
        else:
            bound = f"tolerance {self.tolerance:.3g} {self.unit}"
        return f"{self.name}: {self.value:.3g} {self.unit} ({bound}) {mark}"


@dataclass(frozen=True)
class Recognition:
    """What :func:`load_urdf` / :func:`load_mjcf` recognised in a file.

    Attributes:
        source: the file.
        kind: ``"pan_tilt"``, ``"head"`` (3-joint neck, one eye) or ``"stereo"`` (two eyes).
        base: the base link (body) poses are expressed in.
        neck_joints: the neck joints, in gazectl's order (pan, tilt / pitch, roll, yaw).
        eye_joints: eye tilt, then the eye pan joint(s) (right, left), or empty.
        camera_frames: the camera frame of each eye (or the pan-tilt camera).
        optical_axes: each camera's optical axis in its frame and why it was chosen.
        held: every other joint and the angle it is held at [rad or m].
        conditions: the geometric conditions measured.
        notes: anything else worth knowing (placeholder limits, a constructed face frame, ...).
    """

    source: str
    kind: str
    base: str
    neck_joints: Tuple[str, ...]
    eye_joints: Tuple[str, ...]
    camera_frames: Tuple[str, ...]
    optical_axes: Tuple[str, ...]
    held: Dict[str, float]
    conditions: Tuple[Condition, ...]
    notes: Tuple[str, ...]

    def describe(self) -> str:
        lines = [
            f"source: {self.source}",
            f"structure: {self.kind}",
            f"base: {self.base}",
            f"neck joints: {', '.join(self.neck_joints)}",
            f"eye joints: {', '.join(self.eye_joints) if self.eye_joints else '(none)'}",
            f"camera frames: {', '.join(self.camera_frames)}",
            f"optical axes: {'; '.join(self.optical_axes)}",
            f"held joints: {len(self.held)} (at {self._held_summary()})",
            "conditions of the closed form:",
        ]
        lines += [f"  - {c.describe()}" + (f" [{c.note}]" if c.note else "") for c in self.conditions]
        lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines)

    def _held_summary(self) -> str:
        nonzero = {k: v for k, v in self.held.items() if v != 0.0}
        if not nonzero:
            return "0"
        return "0, except " + ", ".join(f"{k} = {v:.6g}" for k, v in nonzero.items())


@dataclass(frozen=True)
class LoadedHead:
    """A head read from a robot description: ``head`` (a :class:`gazectl.PanTiltHead`,
    :class:`gazectl.HeadModel` or :class:`gazectl.StereoHead`) and what was recognised."""

    head: Any
    recognition: Recognition


# ---- the kinematic tree, independent of the parser ---------------------------------------------
@dataclass
class _Joint:
    name: str
    parent: Optional[str]      # parent moving joint, None for the root
    placement: np.ndarray      # 4x4, parent joint frame -> this joint frame at q = 0
    axis: np.ndarray           # unit, joint frame (revolute / continuous / prismatic)
    kind: str                  # "revolute", "continuous", "prismatic" or "other"
    lower: float
    upper: float
    velocity: float
    effort: float
    mass: float = 0.0
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))


@dataclass
class _Frame:
    name: str
    joint: Optional[str]       # the moving joint it is fixed to, None for the root
    placement: np.ndarray      # 4x4 in that joint's frame (or the root's)


@dataclass
class _Tree:
    source: str
    root: str
    joints: Dict[str, _Joint]
    frames: Dict[str, _Frame]

    def ancestors(self, joint: Optional[str]) -> List[str]:
        out: List[str] = []
        while joint is not None:
            out.append(joint)
            joint = self.joints[joint].parent
        return out

    def joint_pose(self, name: Optional[str], q: Mapping[str, float]) -> np.ndarray:
        """T_root_link of joint `name` (its frame moved by its angle), root frame."""
        T = np.eye(4)
        for j in reversed(self.ancestors(name)):
            jt = self.joints[j]
            T = T @ jt.placement @ _motion(jt, q.get(j, 0.0))
        return T

    def frame_pose(self, name: str, q: Mapping[str, float]) -> np.ndarray:
        f = self.frames[name]
        return self.joint_pose(f.joint, q) @ f.placement


def _motion(j: _Joint, value: float) -> np.ndarray:
    T = np.eye(4)
    if j.kind in ("revolute", "continuous"):
        T[:3, :3] = _rodrigues(j.axis, value)
    elif j.kind == "prismatic":
        T[:3, 3] = j.axis * value
    return T


def _rodrigues(a: np.ndarray, angle: float) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def _inv(T: np.ndarray) -> np.ndarray:
    R, p = T[:3, :3], T[:3, 3]
    out = np.eye(4)
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ p
    return out


def _se3_to_np(M: Any) -> np.ndarray:
    return np.array(M.homogeneous, dtype=float)


def _tree_from_pinocchio(model: Any, source: str) -> _Tree:
    import pinocchio as pin

    joints: Dict[str, _Joint] = {}
    for j in range(1, model.njoints):
        jm = model.joints[j]
        name = model.names[j]
        jd = jm.createData()
        q0 = pin.neutral(model)[jm.idx_q: jm.idx_q + jm.nq]
        jm.calc(jd, q0)
        S = np.array(jd.S, dtype=float).reshape(6, -1)
        if jm.nv != 1:
            kind, axis = "other", np.zeros(3)
        elif np.linalg.norm(S[3:, 0]) > 0.5:  # angular part
            kind = "continuous" if jm.nq == 2 else "revolute"
            axis = S[3:, 0] / np.linalg.norm(S[3:, 0])
        else:
            kind, axis = "prismatic", S[:3, 0] / np.linalg.norm(S[:3, 0])
        if kind == "continuous":
            lower, upper = -math.pi, math.pi
        elif kind in ("revolute", "prismatic"):
            lower, upper = float(model.lowerPositionLimit[jm.idx_q]), float(model.upperPositionLimit[jm.idx_q])
        else:
            lower = upper = 0.0
        vel = float(model.velocityLimit[jm.idx_v]) if jm.nv >= 1 else 0.0
        eff = float(model.effortLimit[jm.idx_v]) if jm.nv >= 1 else 0.0
        inertia = model.inertias[j]
        parent = model.parents[j]
        joints[name] = _Joint(
            name=name,
            parent=None if parent == 0 else model.names[parent],
            placement=_se3_to_np(model.jointPlacements[j]),
            axis=axis,
            kind=kind,
            lower=lower,
            upper=upper,
            velocity=vel,
            effort=eff,
            mass=float(inertia.mass),
            com=np.array(inertia.lever, dtype=float),
            inertia=np.array(inertia.inertia, dtype=float),
        )
    frames: Dict[str, _Frame] = {}
    root = ""
    for f in model.frames:
        if f.name == "universe":
            continue
        if not root and f.parentJoint == 0 and f.type == pin.FrameType.BODY:
            root = f.name
        if f.name in joints and f.type == pin.FrameType.JOINT:
            continue
        frames.setdefault(f.name, _Frame(f.name, None if f.parentJoint == 0 else model.names[f.parentJoint],
                                         _se3_to_np(f.placement)))
    return _Tree(source=source, root=root or "universe", joints=joints, frames=frames)


def _read_urdf(path: PathLike) -> _Tree:
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"URDF file {str(p)!r} does not exist")
    import pinocchio as pin

    try:
        model = pin.buildModelFromUrdf(str(p))
    except Exception as e:  # noqa: BLE001 - the parser's message, without its build-tree line
        msg = str(e).split("\n")[0].strip()
        raise ValueError(f"URDF file {str(p)!r} does not parse: {msg}") from None
    return _tree_from_pinocchio(model, str(p))


def _read_mjcf(path: PathLike) -> _Tree:
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"MJCF file {str(p)!r} does not exist")
    try:
        import mujoco
    except ImportError:
        raise ImportError("from_mjcf needs MuJoCo: pip install 'gazectl[mjcf]'") from None
    try:
        m = mujoco.MjModel.from_xml_path(str(p))
    except Exception as e:  # noqa: BLE001
        raise ValueError(f"MJCF file {str(p)!r} does not parse: {str(e).strip()}") from None
    return _tree_from_mujoco(m, str(p))


def _quat_to_R(q: np.ndarray) -> np.ndarray:
    w, x, y, z = (float(v) for v in q / np.linalg.norm(q))
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def _pose(pos: np.ndarray, quat: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = _quat_to_R(np.asarray(quat, dtype=float))
    T[:3, 3] = np.asarray(pos, dtype=float)
    return T


def _tree_from_mujoco(m: Any, source: str) -> _Tree:
    """MuJoCo's compiled model as a tree: one moving joint per body at most (hinge / slide); a
    joint frame sits at the joint's anchor with the body's orientation."""
    import mujoco

    def name_of(obj: Any, i: int) -> str:
        return mujoco.mj_id2name(m, obj, i) or f"{'body' if obj == mujoco.mjtObj.mjOBJ_BODY else 'joint'}_{i}"

    joints: Dict[str, _Joint] = {}
    frames: Dict[str, _Frame] = {}
    # body -> (moving joint it is carried by, pose of the body in that joint's frame)
    carried: Dict[int, Tuple[Optional[str], np.ndarray]] = {0: (None, np.eye(4))}
    for b in range(1, m.nbody):
        parent_joint, T_pj_parent = carried[int(m.body_parentid[b])]
        T_pj_body = T_pj_parent @ _pose(m.body_pos[b], m.body_quat[b])
        nj = int(m.body_jntnum[b])
        if nj > 1:
            raise ValueError(f"{source}: body {name_of(mujoco.mjtObj.mjOBJ_BODY, b)!r} has {nj} joints; "
                             "gazectl reads one joint per body")
        if nj == 1:
            j = int(m.body_jntadr[b])
            jtype = int(m.jnt_type[j])
            if jtype not in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
                raise ValueError(f"{source}: joint {name_of(mujoco.mjtObj.mjOBJ_JOINT, j)!r} is not a hinge or a "
                                 "slide; gazectl reads fixed-base chains of hinges")
            anchor = np.eye(4)
            anchor[:3, 3] = m.jnt_pos[j]
            jname = name_of(mujoco.mjtObj.mjOBJ_JOINT, j)
            limited = bool(m.jnt_limited[j])
            lo, hi = (float(m.jnt_range[j][0]), float(m.jnt_range[j][1])) if limited else (-math.pi, math.pi)
            act = [a for a in range(m.nu) if int(m.actuator_trnid[a][0]) == j]
            effort = float(max(abs(m.actuator_forcerange[a]).max() for a in act)) if act and any(
                m.actuator_forcelimited[a] for a in act) else 0.0
            T_j_body = _inv(anchor)
            # Body inertia: MuJoCo keeps the principal frame (body_ipos, body_iquat).
            R_i = _quat_to_R(m.body_iquat[b])
            I_body = R_i @ np.diag(m.body_inertia[b]) @ R_i.T
            joints[jname] = _Joint(
                name=jname, parent=parent_joint, placement=T_pj_body @ anchor,
                axis=np.asarray(m.jnt_axis[j], dtype=float) / np.linalg.norm(m.jnt_axis[j]),
                kind="revolute" if jtype == int(mujoco.mjtJoint.mjJNT_HINGE) else "prismatic",
                lower=lo, upper=hi, velocity=0.0, effort=effort,
                mass=float(m.body_mass[b]), com=np.asarray(m.body_ipos[b], dtype=float) - anchor[:3, 3],
                inertia=I_body,
            )
            carried[b] = (jname, T_j_body)
        else:
            carried[b] = (parent_joint, T_pj_body)
        owner, T_owner_body = carried[b]
        frames[name_of(mujoco.mjtObj.mjOBJ_BODY, b)] = _Frame(name_of(mujoco.mjtObj.mjOBJ_BODY, b), owner, T_owner_body)
    for c in range(m.ncam):
        owner, T_owner_body = carried[int(m.cam_bodyid[c])]
        cname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_CAMERA, c) or f"camera_{c}"
        frames[cname] = _Frame(cname, owner, T_owner_body @ _pose(m.cam_pos[c], m.cam_quat[c]))
    for s in range(m.nsite):
        owner, T_owner_body = carried[int(m.site_bodyid[s])]
        sname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SITE, s) or f"site_{s}"
        frames.setdefault(sname, _Frame(sname, owner, T_owner_body @ _pose(m.site_pos[s], m.site_quat[s])))
    frames["world"] = _Frame("world", None, np.eye(4))
    return _Tree(source=source, root="world", joints=joints, frames=frames)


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


def _camera_default(tree: _Tree, last_joint: str, hint: str = "") -> str:
    """A frame carried by `last_joint` (or its descendants): an optical frame (rgb first), a camera
    frame, else the joint's child link."""
    below = [f for f in tree.frames.values() if f.joint is not None and last_joint in tree.ancestors(f.joint)]
    def rank(f: _Frame) -> Tuple[int, int, int, str]:
        n = f.name.lower()
        return (0 if "optical" in n else 1, 0 if hint and hint in n else 1, 0 if "rgb" in n else 1,
                f"{len(n):04d}{n}")
    optical = [f for f in below if "optical" in f.name.lower() or "camera" in f.name.lower() or "cam" in f.name.lower()]
    if optical:
        return min(optical, key=rank).name
    own = [f for f in below if f.joint == last_joint and np.allclose(f.placement, np.eye(4), atol=1e-12)]
    if own:
        return min(own, key=lambda f: len(f.name)).name
    if below:
        return min(below, key=rank).name
    raise ValueError(f"{tree.source}: no frame is carried by joint {last_joint!r}; name the camera frame")


_AXES = {"+x": (0, 1.0), "-x": (0, -1.0), "+y": (1, 1.0), "-y": (1, -1.0), "+z": (2, 1.0), "-z": (2, -1.0)}


def _optical_axis(spec: Any, frame: str, T_base_cam: np.ndarray, forward: np.ndarray) -> Tuple[np.ndarray, str]:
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


def _angle(u: np.ndarray, v: np.ndarray) -> float:
    return float(math.atan2(np.linalg.norm(np.cross(u, v)), u @ v))


def _perp_dev_deg(u: np.ndarray, v: np.ndarray) -> float:
    """How far from perpendicular two unit vectors are [deg]."""
    return abs(90.0 - math.degrees(_angle(u, v)))


def _cond_mm(name: str, metres: float, note: str = "", tol_m: float = _EXACT_M) -> Condition:
    return Condition(name, metres * 1e3, "mm", tol_m * 1e3, metres <= tol_m, note)


def _cond_deg(name: str, deg: float, note: str = "", tol_rad: float = _EXACT_RAD) -> Condition:
    return Condition(name, deg, "deg", math.degrees(tol_rad), deg <= math.degrees(tol_rad), note)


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
        detail = "; ".join(f"{c.name}: off by {c.value:.4g} {c.unit} (allowed {c.tolerance:.3g} {c.unit})" for c in bad)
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


# ---- pan-tilt heads ----------------------------------------------------------------------------
def _build_pan_tilt(tree: _Tree, pan: str, tilt: str, base: Optional[str], camera: Optional[str],
                    optical_axis: Any, fixed_joints: Optional[Mapping[str, float]], up: np.ndarray,
                    max_optical_skew: float, name: Optional[str]) -> LoadedHead:
    from .pan_tilt import make_pan_tilt

    _check_chain(tree, [pan, tilt])
    held = _held_angles(tree, fixed_joints, (pan, tilt))
    q = dict(held)
    q[pan] = q[tilt] = 0.0
    base_name, T_wb = _base_pose(tree, base, q)
    if pan in tree.ancestors(tree.frames[base_name].joint):
        raise ValueError(f"{tree.source}: base_link {base_name!r} moves with the head; choose a link before {pan!r}")
    cam = _camera_frame(tree, camera, tilt, "pan-tilt") if camera is not None else _camera_default(tree, tilt)
    Wb = _inv(T_wb)
    T_pan = tree.joint_pose(pan, q)  # pan joint frame at pan = 0 (= its link frame)
    T_tilt = tree.joint_pose(tilt, q)
    T_cam = tree.frame_pose(cam, q)
    placements = np.stack([Wb @ T_pan, _inv(T_pan) @ T_tilt])
    T_tilt_cam = _inv(T_tilt) @ T_cam
    fwd = _forward(tree, q, Wb, pan, tilt, (Wb @ T_cam)[:3, 3], up)
    axis, axis_note = _optical_axis(optical_axis, cam, Wb @ T_cam, fwd)
    notes: List[str] = []
    lim = [_limits(tree, j, notes) for j in (pan, tilt)]
    jp, jt = tree.joints[pan], tree.joints[tilt]
    # Conditions of the closed form (measured here so that an error can say by how much).
    u = placements[1][:3, :3] @ jt.axis
    dc = T_tilt_cam[:3, :3] @ axis
    skew = math.degrees(math.asin(min(1.0, abs(float(jt.axis @ dc)))))
    tol = max(float(max_optical_skew), _EXACT_RAD)
    conditions = (
        _cond_deg("optical axis perpendicular to the tilt axis", skew,
                  "within the tolerance the look-at solves the projected axis and reports its residual"
                  if max_optical_skew > _EXACT_RAD else "", tol),
        Condition("angle between the pan and tilt axes", math.degrees(_angle(jp.axis, u)), "deg",
                  0.0, _angle(jp.axis, u) > 1e-6 and _angle(jp.axis, -u) > 1e-6),
        Condition("distance between the pan and tilt axes", _line_distance(np.zeros(3), jp.axis, placements[1][:3, 3], u) * 1e3,
                  "mm", math.inf, True),
    )
    _raise_violated(tree.source, "pan-tilt head", conditions)
    head = make_pan_tilt(
        placements, np.stack([jp.axis, jt.axis]), [lim[0][0], lim[1][0]], [lim[0][1], lim[1][1]], T_tilt_cam,
        optical_axis=axis, velocity_limit=[lim[0][2], lim[1][2]], effort_limit=[lim[0][3], lim[1][3]],
        masses=[jp.mass, jt.mass], coms=np.stack([jp.com, jt.com]), inertias=np.stack([jp.inertia, jt.inertia]),
        joint_names=(pan, tilt), max_optical_skew=max(float(max_optical_skew), _EXACT_RAD), up=up,
        name=name or Path(tree.source).stem,
        provenance=f"{Path(tree.source).name}: joints {pan!r}, {tilt!r}, camera {cam!r}, base {base_name!r}",
    )
    c = head.conditions
    conditions = conditions + (
        Condition("distance from the tilt axis to the optical line (targets nearer the tilt axis are too close)",
                  c.line_offset * 1e3, "mm", math.inf, True),
    )
    rec = Recognition(tree.source, "pan_tilt", base_name, (pan, tilt), (), (cam,), (axis_note,), held, conditions,
                      tuple(notes))
    return LoadedHead(head, rec)


# ---- heads with eyes ---------------------------------------------------------------------------
def _eye_side(name: str) -> str:
    n = name.lower()
    if re.search(r"(^|_)(r|right)(_|$)|^r_|right|^r(?=eye)", n):
        return "right"
    if re.search(r"(^|_)(l|left)(_|$)|^l_|left|^l(?=eye)", n):
        return "left"
    return "right"


def _build_eye_head(tree: _Tree, neck: Sequence[str], tilt: str, pans: Sequence[str], cams: Sequence[Optional[str]],
                    optical_axis: Any, base: Optional[str], fixed_joints: Optional[Mapping[str, float]],
                    up: np.ndarray, head_radius: float, face_frame: Optional[str], name: Optional[str],
                    vergence_max: Optional[float]) -> LoadedHead:
    from . import _core
    from .model import HeadModel

    for p in pans:
        _check_chain(tree, list(neck) + [tilt, p])
    held = _held_angles(tree, fixed_joints, tuple(neck) + (tilt,) + tuple(pans))
    q = dict(held)
    for j in tuple(neck) + (tilt,) + tuple(pans):
        q[j] = 0.0
    base_name, T_wb = _base_pose(tree, base, q)
    if neck[0] in tree.ancestors(tree.frames[base_name].joint):
        raise ValueError(f"{tree.source}: base_link {base_name!r} moves with the head; choose a link before {neck[0]!r}")
    Wb = _inv(T_wb)
    notes: List[str] = []
    sides = [_eye_side(p) for p in pans]
    if len(pans) == 2 and sides[0] == sides[1]:
        raise ValueError(f"{tree.source}: eye joints {list(pans)} look like the same side; give (tilt, right, left)")
    cam_names = [
        _camera_frame(tree, c, p, sides[i]) if c is not None else _camera_default(tree, p, hint=sides[i][0])
        for i, (c, p) in enumerate(zip(cams, pans))
    ]
    Tn = [Wb @ tree.joint_pose(j, q) for j in neck]           # neck joint frames, base, zero posture
    T_tilt = Wb @ tree.joint_pose(tilt, q)
    T_pans = [Wb @ tree.joint_pose(p, q) for p in pans]
    T_cams = [Wb @ tree.frame_pose(c, q) for c in cam_names]
    w = [T[:3, :3] @ tree.joints[j].axis for T, j in zip(Tn, neck)]
    fwd_axes, axis_notes = [], []
    for i, c in enumerate(cam_names):
        spec = optical_axis[i] if isinstance(optical_axis, (list, tuple)) and len(optical_axis) == len(pans) and \
            not isinstance(optical_axis[0], (int, float)) else optical_axis
        fwd = _forward(tree, q, Wb, neck[2], tilt, T_cams[i][:3, 3], up)
        a, note = _optical_axis(spec, c, T_cams[i], fwd)
        fwd_axes.append(a)
        axis_notes.append(note)
    conditions: List[Condition] = []
    conditions.append(Condition("angle between the neck pitch and roll axes", math.degrees(_angle(w[0], w[1])), "deg", 0.0,
                                _angle(w[0], w[1]) > 1e-6 and _angle(w[0], -w[1]) > 1e-6))
    conditions.append(_cond_mm("neck roll and yaw axes intersect", _line_distance(Tn[1][:3, 3], w[1], Tn[2][:3, 3], w[2])))
    conditions.append(_cond_deg("neck-yaw axis not horizontal at zero (deviation from vertical)", math.degrees(_angle(w[2], up if w[2] @ up > 0 else -up)),
                                "", math.radians(89.9)))
    eu = T_tilt[:3, :3] @ tree.joints[tilt].axis
    centres, opt = [], []
    for i, p in enumerate(pans):
        ew = T_pans[i][:3, :3] @ tree.joints[p].axis
        side = sides[i]
        conditions.append(_cond_mm(f"{side} eye: tilt and pan axes intersect (the eye centre)",
                                   _line_distance(T_tilt[:3, 3], eu, T_pans[i][:3, 3], ew)))
        a, b = _closest_points(T_tilt[:3, 3], eu, T_pans[i][:3, 3], ew)
        c0 = 0.5 * (a + b)
        centres.append(c0)
        conditions.append(_cond_mm(f"{side} eye: camera origin at the eye centre", float(np.linalg.norm(T_cams[i][:3, 3] - c0))))
        ef = T_cams[i][:3, :3] @ fwd_axes[i]
        opt.append(ef)
        conditions.append(_cond_deg(f"{side} eye: tilt axis perpendicular to pan axis", _perp_dev_deg(eu, ew)))
        conditions.append(_cond_deg(f"{side} eye: optical axis perpendicular to the tilt axis", _perp_dev_deg(eu, ef)))
        conditions.append(_cond_deg(f"{side} eye: optical axis perpendicular to the pan axis at zero", _perp_dev_deg(ew, ef)))
    if len(pans) == 2:
        conditions.append(_cond_mm("both eye centres on the common tilt axis",
                                   max(float(np.linalg.norm(np.cross(c - T_tilt[:3, 3], eu))) for c in centres)))
        ew0 = T_pans[0][:3, :3] @ tree.joints[pans[0]].axis
        ew1 = T_pans[1][:3, :3] @ tree.joints[pans[1]].axis
        conditions.append(_cond_deg("both eyes: the same pan axis and optical axis at zero",
                                    max(math.degrees(_angle(ew0, ew1)), math.degrees(_angle(opt[0], opt[1])))))
    # The face (head-centre) frame on the neck-yaw link: a named frame if there is one, else built
    # from the eyes: z the optical axis at zero made perpendicular to the yaw axis, x the baseline,
    # origin the eyes' mid-point moved onto the plane of the yaw axis and z.
    T_yaw = Tn[2]
    face_name = face_frame
    if face_name is None:
        for f in tree.frames.values():
            if f.joint == neck[2] and re.fullmatch(_FACE_FRAME, f.name, flags=re.IGNORECASE):
                face_name = f.name
    if face_name is not None:
        if face_name not in tree.frames or tree.frames[face_name].joint != neck[2]:
            raise ValueError(f"{tree.source}: face frame {face_name!r} must be a frame fixed to the neck-yaw joint {neck[2]!r}")
        T_face = Wb @ tree.frame_pose(face_name, q)
        face_note = f"face frame: {face_name!r} from the file"
    else:
        z = np.mean(opt, axis=0)
        z = z - (z @ w[2]) * w[2]
        z /= np.linalg.norm(z)
        mid = np.mean(centres, axis=0)
        lateral = centres[0] - mid if len(pans) == 2 else np.cross(w[2], z) * (1.0 if sides[0] == "right" else -1.0)
        if len(pans) == 1:
            # iKin's convention: x toward the right eye. With one eye, its side of the yaw-axis plane.
            s = float((centres[0] - T_yaw[:3, 3]) @ np.cross(w[2], z))
            lateral = np.cross(w[2], z) * (1.0 if s >= 0 else -1.0)
        x = lateral - (lateral @ z) * z - (lateral @ w[2]) * w[2]
        x /= np.linalg.norm(x)
        plane_n = np.cross(w[2], z)
        moved = float((mid - T_yaw[:3, 3]) @ plane_n)
        origin = mid - moved * plane_n
        T_face = np.eye(4)
        T_face[:3, :3] = np.column_stack([x, np.cross(z, x), z])
        T_face[:3, 3] = origin
        turned = math.degrees(_angle(np.mean(opt, axis=0) / np.linalg.norm(np.mean(opt, axis=0)), z))
        what = "their mid-point" if len(pans) == 2 else "the eye centre"
        face_note = (f"face frame built from the eyes: {what} moved {abs(moved) * 1e3:.3g} mm onto the "
                     f"yaw-axis plane, the face direction turned {turned:.3g} deg to be perpendicular to the yaw axis")
    notes.append(face_note)
    _raise_violated(tree.source, "head with eyes", conditions)
    lims = [_limits(tree, j, notes) for j in tuple(neck) + (tilt,) + tuple(pans)]
    models = []
    for i, p in enumerate(pans):
        chain = list(neck) + [tilt, p]
        Ts = Tn + [T_tilt, T_pans[i]]
        placements = [Ts[0]] + [_inv(Ts[k - 1]) @ Ts[k] for k in range(1, 5)]
        T_pan_eye = _inv(T_pans[i]) @ T_cams[i]
        T_pan_eye[:3, :3] = _frame_with_z(T_pan_eye[:3, :3], fwd_axes[i])
        li = lims[:4] + [lims[4 + i]]
        js = [tree.joints[j] for j in chain]
        core = _core.make_model(
            name or Path(tree.source).stem, sides[i],
            np.ascontiguousarray(np.stack(placements)), np.ascontiguousarray(np.stack([j.axis for j in js])),
            np.ascontiguousarray(np.array([[l[0], l[1], l[2], l[3]] for l in li])),
            np.ascontiguousarray(np.array([j.mass for j in js])), np.ascontiguousarray(np.stack([j.com for j in js])),
            np.ascontiguousarray(np.stack([j.inertia for j in js])), np.zeros(5, dtype=bool),
            np.ascontiguousarray(T_pan_eye), np.ascontiguousarray(_inv(T_yaw) @ T_face), np.ascontiguousarray(up),
            float(head_radius),
            f"{Path(tree.source).name}: joints {chain}, camera {cam_names[i]!r}, base {base_name!r}; "
            "limits, efforts, speeds and inertias from the file",
        )
        models.append(HeadModel(core))
    if len(models) == 1:
        head: Any = models[0]
        kind = "head"
    else:
        from .stereo import StereoHead

        right, left = (models[0], models[1]) if sides[0] == "right" else (models[1], models[0])
        rl, ll = right.joint(4), left.joint(4)
        v_lo, v_hi = max(rl["lower"], ll["lower"]), min(rl["upper"], ll["upper"])
        g_hi = min(ll["upper"] - rl["lower"], rl["upper"] - rl["lower"], ll["upper"] - ll["lower"])
        if vergence_max is not None:
            g_hi = min(g_hi, float(vergence_max))
        notes.append(f"stereo: version within [{math.degrees(v_lo):.4g}, {math.degrees(v_hi):.4g}] deg (both pans' "
                     f"common range), vergence within [0, {math.degrees(g_hi):.4g}] deg")
        head = StereoHead(_core.make_stereo(right._core, left._core, v_lo, v_hi, 0.0, g_hi))
        kind = "stereo"
    rec = Recognition(tree.source, kind, base_name, tuple(neck), (tilt,) + tuple(pans), tuple(cam_names),
                      tuple(axis_notes), held, tuple(conditions), tuple(notes))
    return LoadedHead(head, rec)


# ---- the public loaders ------------------------------------------------------------------------
def _up(up: Any) -> np.ndarray:
    u = np.asarray([0.0, 0.0, 1.0] if up is None else up, dtype=float)
    if u.shape != (3,) or not np.all(np.isfinite(u)) or np.linalg.norm(u) < 1e-12:
        raise ValueError(f"up must be a finite non-zero 3-vector (base frame), got {up!r}")
    return u / np.linalg.norm(u)


def _load(tree: _Tree, base_link: Optional[str], neck_joints: Optional[Sequence[str]],
          eye_joints: Optional[Sequence[str]], camera_frames: Optional[Sequence[str]], optical_axis: Any,
          fixed_joints: Optional[Mapping[str, float]], up: Any = None, eye: str = "both",
          max_optical_skew: float = 1e-9, head_radius: float = 0.07, face_frame: Optional[str] = None,
          name: Optional[str] = None, vergence_max: Optional[float] = None) -> LoadedHead:
    if eye not in ("right", "left", "both"):
        raise ValueError(f"eye must be 'right', 'left' or 'both', got {eye!r}")
    u = _up(up)
    if camera_frames is not None:
        if isinstance(camera_frames, str):
            camera_frames = (camera_frames,)
        camera_frames = _names(camera_frames, "camera_frames")
    if neck_joints is not None:
        neck = tuple(_check_joint(tree, n, f"neck_joints[{i}]") for i, n in enumerate(_names(neck_joints, "neck_joints")))
        if len(neck) not in (2, 3):
            raise ValueError(f"neck_joints must name 2 (pan, tilt) or 3 (pitch, roll, yaw) joints, got {len(neck)}")
    else:
        found3 = {role: _match(tree, pats, role) for role, pats in _NECK3.items()}
        if all(found3.values()):  # a 3-joint neck: it needs eyes (checked below)
            neck = tuple(found3[r] for r in _NECK3)  # type: ignore[misc]
        else:
            found2 = {role: _match(tree, pats, role) for role, pats in _PAN_TILT.items()}
            if not all(found2.values()):
                raise ValueError(
                    f"{tree.source}: no neck recognised (looked for {list(_NECK3)} with eye joints, or a pan and a "
                    f"tilt joint: head_pan/head_tilt, head_1/head_2, HeadYaw/HeadPitch, ...); name them with "
                    f"neck_joints=[...]; available revolute joints: {_rotational(tree)}")
            neck = (found2["pan"], found2["tilt"])  # type: ignore[assignment]
    if len(neck) == 2:
        if eye_joints:
            raise ValueError("a 2-joint (pan-tilt) neck takes no eye_joints")
        if camera_frames is not None and len(camera_frames) != 1:
            raise ValueError(f"a pan-tilt head has one camera; camera_frames names {len(camera_frames)}")
        return _build_pan_tilt(tree, neck[0], neck[1], base_link, camera_frames[0] if camera_frames else None,
                               optical_axis, fixed_joints, u, max_optical_skew, name)
    if eye_joints is not None:
        eyes = tuple(_check_joint(tree, n, f"eye_joints[{i}]") for i, n in enumerate(_names(eye_joints, "eye_joints")))
        if len(eyes) not in (2, 3):
            raise ValueError(f"eye_joints must be (tilt, pan) or (tilt, right pan, left pan), got {len(eyes)} names")
    else:
        tilt_eye = _match(tree, _EYE_TILT, "eye tilt")
        pans = {side: _match(tree, pats, f"{side} eye pan") for side, pats in _EYE_PAN.items()}
        if tilt_eye is None or not any(pans.values()):
            raise ValueError(
                f"{tree.source}: a 3-joint neck ({', '.join(neck)}) needs eye joints (a tilt and a pan per eye: "
                f"eyes_tilt, r_eye/l_eye, *_eye_pan*); none recognised. Name them with eye_joints=[tilt, pan], or "
                f"treat the head as pan-tilt with neck_joints=[pan, tilt]; available revolute joints: {_rotational(tree)}")
        if eye == "both" and pans["right"] and pans["left"]:
            eyes = (tilt_eye, pans["right"], pans["left"])
        else:
            side = eye if eye != "both" else ("right" if pans["right"] else "left")
            if pans[side] is None:
                raise ValueError(f"{tree.source}: no {side} eye pan joint recognised; available: {_rotational(tree)}")
            eyes = (tilt_eye, pans[side])  # type: ignore[assignment]
    cams: List[Optional[str]] = [None] * (len(eyes) - 1)
    if camera_frames is not None:
        if len(camera_frames) != len(cams):
            raise ValueError(f"camera_frames must name one frame per eye ({len(cams)}), got {len(camera_frames)}")
        cams = list(camera_frames)
    return _build_eye_head(tree, neck, eyes[0], eyes[1:], cams, optical_axis, base_link, fixed_joints, u,
                           head_radius, face_frame, name, vergence_max)


def load_urdf(
    path: PathLike,
    base_link: Optional[str] = None,
    neck_joints: Optional[Sequence[str]] = None,
    eye_joints: Optional[Sequence[str]] = None,
    camera_frames: Optional[Sequence[str]] = None,
    optical_axis: Any = None,
    fixed_joints: Optional[Mapping[str, float]] = None,
    *,
    up: Any = None,
    eye: str = "both",
    max_optical_skew: float = 1e-9,
    head_radius: float = 0.07,
    face_frame: Optional[str] = None,
    name: Optional[str] = None,
    vergence_max: Optional[float] = None,
) -> LoadedHead:
    """Read a head from a URDF file (Pinocchio's parser) and say what was recognised.

    Args:
        path: the URDF file.
        base_link: the link poses are expressed in (default: the root link).
        neck_joints: 2 names (pan, tilt) or 3 (pitch, roll, yaw); default: recognised by name.
        eye_joints: (tilt, pan) for one eye or (tilt, right pan, left pan); default: recognised.
        camera_frames: one frame per eye (or the pan-tilt camera); default: an optical / camera
            frame carried by the last joint (rgb first), else the eye link.
        optical_axis: ``"+x"`` ... ``"-z"`` or a 3-vector in the camera frame, or one per eye;
            default: +z for ROS optical frames, else the frame axis pointing forward at zero.
        fixed_joints: angles [rad] (or positions [m]) at which other joints are held (default 0).
        up: the vertical in the base frame (default +z).
        eye: with two eyes and no eye_joints: ``"both"`` (a StereoHead), ``"right"`` or ``"left"``.
        max_optical_skew: pan-tilt: the largest angle [rad] of the optical axis out of the plane
            normal to the tilt axis accepted (beyond 1e-9 the look-at is approximate and reports
            its residual).
        head_radius: targets closer than this to the face point are inside the head [m].
        face_frame: a frame on the neck-yaw link to use as the head centre (default: one named
            head_center, else built from the eyes).
        vergence_max: cap on the stereo vergence [rad] (default: what the pan limits allow).
    Raises:
        ValueError: the file does not parse; a joint or frame is missing or misnamed (the available
            ones are listed); the chain is not a chain; a condition of the closed form is violated
            (named, with the deviation in mm or degrees).
    """
    return _load(_read_urdf(path), base_link, neck_joints, eye_joints, camera_frames, optical_axis, fixed_joints,
                 up, eye, max_optical_skew, head_radius, face_frame, name, vergence_max)


def from_urdf(path: PathLike, base_link: Optional[str] = None, neck_joints: Optional[Sequence[str]] = None,
              eye_joints: Optional[Sequence[str]] = None, camera_frames: Optional[Sequence[str]] = None,
              optical_axis: Any = None, fixed_joints: Optional[Mapping[str, float]] = None, **options: Any) -> Any:
    """A gazectl head from a URDF file: a :class:`gazectl.PanTiltHead` (2-joint neck), a
    :class:`gazectl.HeadModel` (3-joint neck, one eye) or a :class:`gazectl.StereoHead` (two eyes
    with a shared tilt). Arguments as :func:`load_urdf` (which also says what was recognised)."""
    return load_urdf(path, base_link, neck_joints, eye_joints, camera_frames, optical_axis, fixed_joints,
                     **options).head


def load_mjcf(
    path: PathLike,
    base_link: Optional[str] = None,
    neck_joints: Optional[Sequence[str]] = None,
    eye_joints: Optional[Sequence[str]] = None,
    camera_frames: Optional[Sequence[str]] = None,
    optical_axis: Any = None,
    fixed_joints: Optional[Mapping[str, float]] = None,
    **options: Any,
) -> LoadedHead:
    """:func:`load_urdf` for an MJCF file, through MuJoCo's parser (``pip install 'gazectl[mjcf]'``).
    Links are MuJoCo bodies (the base defaults to ``world``); cameras and sites are frames too. A
    MuJoCo camera looks along its -z axis, which is the default optical axis of camera frames."""
    tree = _read_mjcf(path)
    if optical_axis is None and camera_frames is not None:
        cams = (camera_frames,) if isinstance(camera_frames, str) else tuple(camera_frames)
        if all(_is_mujoco_camera(path, c) for c in cams):
            optical_axis = "-z"  # MuJoCo's camera convention
    return _load(tree, base_link, neck_joints, eye_joints, camera_frames, optical_axis, fixed_joints, **options)


def _is_mujoco_camera(path: PathLike, name: str) -> bool:
    import mujoco

    m = mujoco.MjModel.from_xml_path(str(path))
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, name) >= 0


def from_mjcf(path: PathLike, base_link: Optional[str] = None, neck_joints: Optional[Sequence[str]] = None,
              eye_joints: Optional[Sequence[str]] = None, camera_frames: Optional[Sequence[str]] = None,
              optical_axis: Any = None, fixed_joints: Optional[Mapping[str, float]] = None, **options: Any) -> Any:
    """A gazectl head from an MJCF file (MuJoCo's parser); as :func:`from_urdf`."""
    return load_mjcf(path, base_link, neck_joints, eye_joints, camera_frames, optical_axis, fixed_joints,
                     **options).head


# ---- export ------------------------------------------------------------------------------------
def _fmt(x: float) -> str:
    return repr(float(x))


def _origin(T: np.ndarray) -> str:
    import pinocchio as pin

    rpy = pin.rpy.matrixToRpy(np.asarray(T[:3, :3], dtype=float))
    return (f'<origin xyz="{" ".join(_fmt(v) for v in T[:3, 3])}" '
            f'rpy="{" ".join(_fmt(v) for v in rpy)}"/>')


def _link(name: str, mass: float = 0.0, com: Optional[np.ndarray] = None, inertia: Optional[np.ndarray] = None) -> str:
    if mass <= 0.0 or inertia is None:
        return f'  <link name="{name}"/>'
    c = np.zeros(3) if com is None else com
    I = inertia
    return (f'  <link name="{name}">\n    <inertial>\n      <origin xyz="{" ".join(_fmt(v) for v in c)}" rpy="0 0 0"/>\n'
            f'      <mass value="{_fmt(mass)}"/>\n'
            f'      <inertia ixx="{_fmt(I[0, 0])}" ixy="{_fmt(I[0, 1])}" ixz="{_fmt(I[0, 2])}" iyy="{_fmt(I[1, 1])}" '
            f'iyz="{_fmt(I[1, 2])}" izz="{_fmt(I[2, 2])}"/>\n    </inertial>\n  </link>')


def _revolute(name: str, parent: str, child: str, j: Mapping[str, Any]) -> str:
    return (f'  <joint name="{name}" type="revolute">\n    {_origin(j["placement"])}\n'
            f'    <axis xyz="{" ".join(_fmt(v) for v in j["axis"])}"/>\n'
            f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
            f'    <limit lower="{_fmt(j["lower"])}" upper="{_fmt(j["upper"])}" velocity="{_fmt(j["velocity_limit"])}" '
            f'effort="{_fmt(j["effort_limit"])}"/>\n  </joint>')


def _fixed(name: str, parent: str, child: str, T: np.ndarray) -> str:
    return (f'  <joint name="{name}" type="fixed">\n    {_origin(T)}\n    <parent link="{parent}"/>\n'
            f'    <child link="{child}"/>\n  </joint>')


def head_to_urdf(model: Any, name: Optional[str] = None) -> str:
    """A :class:`gazectl.HeadModel` as URDF text: base, the five joints (neck_pitch ... eye_pan,
    each with its link and inertia), the camera frame ``eye_optical_frame`` (optical axis +z) and
    the face frame ``head_center`` on the neck-yaw link."""
    from .model import JOINT_NAMES

    parts = [f'<?xml version="1.0"?>\n<robot name="{name or model.name}">', _link("base")]
    parent = "base"
    for i, jn in enumerate(JOINT_NAMES):
        j = model.joint(i)
        parts.append(_link(f"{jn}_link", j["mass"], j["com"], j["inertia"]))
        parts.append(_revolute(jn, parent, f"{jn}_link", j))
        parent = f"{jn}_link"
    parts.append(_link("eye_optical_frame"))
    parts.append(_fixed("eye_optical_frame_joint", "eye_pan_link", "eye_optical_frame", model.T_pan_eye))
    parts.append(_link("head_center"))
    parts.append(_fixed("head_center_joint", "neck_yaw_link", "head_center", model.T_yaw_head_center))
    parts.append("</robot>\n")
    return "\n".join(parts)


def pan_tilt_to_urdf(head: Any, name: Optional[str] = None) -> str:
    """A :class:`gazectl.PanTiltHead` as URDF text: base, the pan and tilt joints (with the file's
    names) and links, and the camera frame ``camera_optical_frame`` whose +z is the optical axis."""
    pan, tilt = head.joint(0), head.joint(1)
    T = head.T_tilt_camera.copy()
    T[:3, :3] = _frame_with_z(T[:3, :3], head.optical_axis)
    parts = [
        f'<?xml version="1.0"?>\n<robot name="{name or head.name}">', _link("base"),
        _link("pan_link", pan["mass"], pan["com"], pan["inertia"]), _revolute(pan["name"], "base", "pan_link", pan),
        _link("tilt_link", tilt["mass"], tilt["com"], tilt["inertia"]), _revolute(tilt["name"], "pan_link", "tilt_link", tilt),
        _link("camera_optical_frame"), _fixed("camera_optical_frame_joint", "tilt_link", "camera_optical_frame", T),
        "</robot>\n",
    ]
    return "\n".join(parts)
