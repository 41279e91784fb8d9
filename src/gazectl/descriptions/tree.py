"""A robot file's kinematic tree, independent of the parser: joints (placement, axis, limits, the
inertia they carry) and frames, read through Pinocchio's URDF parser or MuJoCo's MJCF compiler."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Tuple, Union

import numpy as np

PathLike = Union[str, Path]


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
    armature: float = 0.0      # the rotor inertia at the joint [kg m^2] (MJCF joint armature; URDF has none)
    child: str = ""            # the link (MJCF body) the joint moves


@dataclass
class _Frame:
    name: str
    joint: Optional[str]       # the moving joint it is fixed to, None for the root
    placement: np.ndarray      # 4x4 in that joint's frame (or the root's)
    kind: str = "frame"        # "link", "joint" (a URDF fixed joint), "camera" (an MJCF <camera>: looks along -z), "site", "frame"


@dataclass
class _Tree:
    source: str
    root: str
    joints: Dict[str, _Joint]
    frames: Dict[str, _Frame]
    # MJCF: a root body's free joint is read as the moving base (not a joint of the tree): the
    # joints below such a body -> its name, and what the reader noted about it.
    base_of: Dict[str, str] = field(default_factory=dict)
    notes: List[str] = field(default_factory=list)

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
    child_link = {}
    for f in model.frames:  # the link a joint moves: the body frame right after the joint's own frame
        if f.type == pin.FrameType.BODY and f.parentJoint > 0 and f.parentJoint not in child_link:
            child_link[f.parentJoint] = f.name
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
            child=child_link.get(j, ""),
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
        kind = "link" if f.type == pin.FrameType.BODY else "joint" if f.type == pin.FrameType.FIXED_JOINT else "frame"
        frames.setdefault(f.name, _Frame(f.name, None if f.parentJoint == 0 else model.names[f.parentJoint],
                                         _se3_to_np(f.placement), kind))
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


#: MJCF has no joint velocity limit: a ``<custom><numeric name="velocity_limit:JOINT" data="v"/>`` [rad/s]
#: gives one (gazectl's own export writes them); without it the loaders use a placeholder and say so.
VELOCITY_LIMIT_NUMERIC = "velocity_limit:"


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


_MJ_JOINT_TYPES = {0: "free", 1: "ball", 2: "slide", 3: "hinge"}


def _tree_from_mujoco(m: Any, source: str) -> _Tree:
    """MuJoCo's compiled model as a tree: one moving joint per body at most (hinge / slide); a
    joint frame sits at the joint's anchor with the body's orientation. A free joint on a root
    body (a floating base: every MuJoCo Menagerie humanoid) is read as the moving base: the body
    is held at its pose in the file (qpos0), and the head below it is expressed in its frame."""
    import mujoco

    def name_of(obj: Any, i: int) -> str:
        return mujoco.mj_id2name(m, obj, i) or f"{'body' if obj == mujoco.mjtObj.mjOBJ_BODY else 'joint'}_{i}"

    def joint_label(j: int) -> str:  # a joint as the file has it: its name, or what it is and where
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        kind = _MJ_JOINT_TYPES.get(int(m.jnt_type[j]), "unknown")
        body = name_of(mujoco.mjtObj.mjOBJ_BODY, int(m.jnt_bodyid[j]))
        return f"{kind} joint {name!r} of body {body!r}" if name else f"the unnamed {kind} joint of body {body!r}"

    joints: Dict[str, _Joint] = {}
    frames: Dict[str, _Frame] = {}
    base_of: Dict[str, str] = {}
    notes: List[str] = []
    floating: Dict[int, str] = {}  # root body -> its name, for a body whose free joint is the moving base
    velocity: Dict[str, float] = {}  # the file's custom velocity limits (VELOCITY_LIMIT_NUMERIC)
    for k in range(m.nnumeric):
        nm = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_NUMERIC, k) or ""
        if nm.startswith(VELOCITY_LIMIT_NUMERIC) and int(m.numeric_size[k]) >= 1:
            v = float(m.numeric_data[int(m.numeric_adr[k])])
            if math.isfinite(v) and v > 0.0:
                velocity[nm[len(VELOCITY_LIMIT_NUMERIC):]] = v
    # body -> (moving joint it is carried by, pose of the body in that joint's frame)
    carried: Dict[int, Tuple[Optional[str], np.ndarray]] = {0: (None, np.eye(4))}
    for b in range(1, m.nbody):
        parent_joint, T_pj_parent = carried[int(m.body_parentid[b])]
        T_pj_body = T_pj_parent @ _pose(m.body_pos[b], m.body_quat[b])
        nj = int(m.body_jntnum[b])
        bname = name_of(mujoco.mjtObj.mjOBJ_BODY, b)
        if nj == 1 and int(m.jnt_type[int(m.body_jntadr[b])]) == int(mujoco.mjtJoint.mjJNT_FREE) \
                and int(m.body_parentid[b]) == 0:
            floating[b] = bname
            notes.append(f"{joint_label(int(m.body_jntadr[b]))} (a floating base) is read as the moving base: not a "
                         f"joint of the head; the body is held at its pose in the file")
            nj = 0
        if nj > 1:
            raise ValueError(f"{source}: body {bname!r} has {nj} joints "
                             f"({', '.join(joint_label(int(m.body_jntadr[b]) + k) for k in range(nj))}); "
                             "gazectl reads one joint per body")
        if nj == 1:
            j = int(m.body_jntadr[b])
            jtype = int(m.jnt_type[j])
            if jtype not in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
                where = ("a free joint is read as the moving base only on a root body (a child of the world)"
                         if jtype == int(mujoco.mjtJoint.mjJNT_FREE) else "gazectl reads chains of hinges and slides")
                raise ValueError(f"{source}: {joint_label(j)} is not a hinge or a slide; {where}")
            anchor = np.eye(4)
            anchor[:3, 3] = m.jnt_pos[j]
            jname = name_of(mujoco.mjtObj.mjOBJ_JOINT, j)
            limited = bool(m.jnt_limited[j])
            lo, hi = (float(m.jnt_range[j][0]), float(m.jnt_range[j][1])) if limited else (-math.pi, math.pi)
            act = [a for a in range(m.nu) if int(m.actuator_trnid[a][0]) == j]
            effort = float(max(abs(m.actuator_forcerange[a]).max() for a in act)) if act and any(
                m.actuator_forcelimited[a] for a in act) else 0.0
            if effort == 0.0 and bool(getattr(m, "jnt_actfrclimited", [False] * (j + 1))[j]):
                effort = float(abs(m.jnt_actfrcrange[j]).max())  # the joint's actuatorfrcrange (MuJoCo >= 3)
            T_j_body = _inv(anchor)
            # Body inertia: MuJoCo keeps the principal frame (body_ipos, body_iquat).
            R_i = _quat_to_R(m.body_iquat[b])
            I_body = R_i @ np.diag(m.body_inertia[b]) @ R_i.T
            joints[jname] = _Joint(
                name=jname, parent=parent_joint, placement=T_pj_body @ anchor,
                axis=np.asarray(m.jnt_axis[j], dtype=float) / np.linalg.norm(m.jnt_axis[j]),
                kind="revolute" if jtype == int(mujoco.mjtJoint.mjJNT_HINGE) else "prismatic",
                lower=lo, upper=hi, velocity=velocity.get(jname, 0.0), effort=effort,
                mass=float(m.body_mass[b]), com=np.asarray(m.body_ipos[b], dtype=float) - anchor[:3, 3],
                inertia=I_body, armature=float(m.dof_armature[int(m.jnt_dofadr[j])]), child=bname,
            )
            root = int(m.body_rootid[b])
            if root in floating:
                base_of[jname] = floating[root]
            carried[b] = (jname, T_j_body)
        else:
            carried[b] = (parent_joint, T_pj_body)
        owner, T_owner_body = carried[b]
        frames[bname] = _Frame(bname, owner, T_owner_body, "link")
    for c in range(m.ncam):
        owner, T_owner_body = carried[int(m.cam_bodyid[c])]
        cname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_CAMERA, c) or f"camera_{c}"
        frames[cname] = _Frame(cname, owner, T_owner_body @ _pose(m.cam_pos[c], m.cam_quat[c]), "camera")
    for s in range(m.nsite):
        owner, T_owner_body = carried[int(m.site_bodyid[s])]
        sname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SITE, s) or f"site_{s}"
        frames.setdefault(sname, _Frame(sname, owner, T_owner_body @ _pose(m.site_pos[s], m.site_quat[s]), "site"))
    frames["world"] = _Frame("world", None, np.eye(4), "link")
    return _Tree(source=source, root="world", joints=joints, frames=frames, base_of=base_of, notes=notes)


