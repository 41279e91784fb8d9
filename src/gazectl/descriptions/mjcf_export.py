"""The head model as a MuJoCo MJCF: bodies, inertias, hinge joints, actuators, eye cameras.

Everything is read from the one head model (:class:`gazectl.HeadModel` for one eye, 5 joints;
:class:`gazectl.StereoHead` for both eyes, 6 physical joints ``neck_pitch, neck_roll, neck_yaw,
eye_tilt, eye_pan_right, eye_pan_left``: the neck and the tilt of the right eye's model, then the
two pan joints on the tilt link, as the stereo simulator builds its Pinocchio tree).

* One body per joint, posed by the joint's placement (parent link -> joint frame at q = 0); a
  hinge about the joint's axis with its position limits; the child link's mass, COM and full
  inertia (``fullinertia``). Geoms are visual only (no mass, no contacts): a sphere of the head's
  radius around the face's point on the yaw axis, and each eye ball with a pupil on the optical
  axis.
* A camera in each eye: MuJoCo cameras look along their -z with +y up in the image, so the
  camera frame is the eye frame (optical axis +z, image x right, y down) turned by pi about x.
  Intrinsics like iCub's: ``fx = fy = 257 px`` at 320 x 240, i.e. ``fovy = 2 atan(120 / 257)``.
* Gravity ``-9.81 * up``. MuJoCo's own time step and integrator: RK4 at 1 ms by default (see
  :data:`DEFAULT_TIMESTEP`).
* Actuators (one per joint): ``torque`` motors (gear ratio, force range = the effort limit at the
  joint), ``position`` servos (``kp (q_ref - q) - kv qd``, force range the effort limit) or
  ``velocity`` servos (``kv (qd_ref - qd)``). The servos' gains and their integral terms are the
  plant's (:mod:`gazectl.sim.mujoco_plant`).

Needs nothing but numpy to write the text; MuJoCo (``pip install gazectl[mujoco]``) to load it.
Units: metres, radians, kilograms, seconds (MJCF's ``fovy`` is in degrees by MuJoCo's rule).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, replace
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from ..heads.base import GRAVITY
from ..heads.model import JOINT_NAMES, HeadModel
from ..heads.stereo import StereoHead
from .tree import VELOCITY_LIMIT_NUMERIC

__all__ = [
    "ACTUATORS",
    "DEFAULT_TIMESTEP",
    "DEFAULT_INTEGRATOR",
    "CAMERA_FX",
    "CAMERA_WIDTH",
    "CAMERA_HEIGHT",
    "STEREO_PHYSICAL_JOINTS",
    "ServoGains",
    "physical_joint_names",
    "to_mjcf",
    "write_mjcf",
]

ACTUATORS: Tuple[str, ...] = ("torque", "position", "velocity")
#: MuJoCo's step [s], with RK4. Against a 0.05 ms RK4 of Pinocchio's dynamics under the same held
#: torques, the iCub head's joint trajectories over 0.5 s differ by ~4e-10 rad at 1 ms and
#: ~3e-11 rad at 0.5 ms; MuJoCo's semi-implicit Euler is off by ~1e-2 rad at 0.5 ms (first order,
#: on an open-loop unstable motion). ``benchmarks/bench_mujoco.py`` measures this convergence.
#: 1 ms is the default: a 1 kHz loop then costs one RK4 step per tick. The explicit RK4 needs
#: ``timestep * (damping + kv) / J`` below ~2 on every joint (the plant checks it); stiffer
#: plants need a shorter step.
DEFAULT_TIMESTEP: float = 0.001
DEFAULT_INTEGRATOR: str = "RK4"
_INTEGRATORS = ("Euler", "RK4", "implicit", "implicitfast")
#: iCub-like camera intrinsics: focal length [px] and image size [px].
CAMERA_FX: float = 257.0
CAMERA_WIDTH: int = 320
CAMERA_HEIGHT: int = 240
#: The stereo head's physical joints (the MuJoCo joints, in order).
STEREO_PHYSICAL_JOINTS: Tuple[str, ...] = JOINT_NAMES[:4] + ("eye_pan_right", "eye_pan_left")
#: Visual sizes [m] (no dynamic effect): eye-ball radius, pupil radius.
EYE_RADIUS: float = 0.012
PUPIL_RADIUS: float = 0.004

Head = Union[HeadModel, StereoHead]


@dataclass(frozen=True)
class ServoGains:
    """Per-joint servo gains (physical joint order). ``kp`` [N m/rad], ``kv`` [N m s/rad] (the
    position servo's damping, or the velocity servo's gain), ``ki`` [N m/(rad s)] for the position
    servo's integral of the position error, [N m/rad] for the velocity servo's integral of the
    velocity error."""

    kp: Tuple[float, ...]
    kv: Tuple[float, ...]
    ki: Tuple[float, ...]

    def __post_init__(self) -> None:
        n = len(self.kp)
        for name in ("kp", "kv", "ki"):
            v = getattr(self, name)
            if len(v) != n:
                raise ValueError(f"servo gains {name} must have {n} entries (one per joint), got {len(v)}")
            for i, x in enumerate(v):
                if not (isinstance(x, (int, float)) and math.isfinite(x) and x >= 0):
                    raise ValueError(f"servo gain {name}[{i}] must be a finite number >= 0, got {x!r}")


@dataclass(frozen=True)
class _Link:
    """One physical joint and its child link, as the MJCF needs them."""

    name: str
    parent: int  # index of the parent joint, -1 for the base
    placement: np.ndarray  # 4x4, parent link -> joint frame at q = 0
    axis: np.ndarray
    lower: float
    upper: float
    effort_limit: float
    velocity_limit: float
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    armature: float = 0.0  # the head's own rotor inertia at the joint [kg m^2]


def _links_of(model: HeadModel, names: Sequence[str], pan_of: Optional[HeadModel] = None) -> List[_Link]:
    out = []
    for i, name in enumerate(names):
        j = (pan_of if (pan_of is not None and i == 4) else model).joint(min(i, 4))
        out.append(
            _Link(name, i - 1, np.asarray(j["placement"], float), np.asarray(j["axis"], float), j["lower"], j["upper"],
                  j["effort_limit"], float(j["velocity_limit"]), float(j["mass"]), np.asarray(j["com"], float), np.asarray(j["inertia"], float),
                  float(j.get("armature", 0.0)))
        )
    return out


def _structure(head: Head) -> Tuple[List[_Link], List[Tuple[str, int, np.ndarray]], HeadModel]:
    """(links, cameras (name, link index, T_link_eye), the model whose neck and tilt are used)."""
    if isinstance(head, StereoHead):
        right, left = head.right, head.left
        links = _links_of(right, STEREO_PHYSICAL_JOINTS[:5])
        links.append(replace(_links_of(left, JOINT_NAMES)[4], name="eye_pan_left", parent=3))
        cams = [("eye_right", 4, right.T_pan_eye), ("eye_left", 5, left.T_pan_eye)]
        return links, cams, right
    if isinstance(head, HeadModel):
        return _links_of(head, JOINT_NAMES), [("eye", 4, head.T_pan_eye)], head
    raise TypeError(f"head must be a gazectl.HeadModel or gazectl.StereoHead, got {type(head).__name__}")


def physical_joint_names(head: Head) -> Tuple[str, ...]:
    """The MJCF's joints, in order: :data:`gazectl.JOINT_NAMES` or :data:`STEREO_PHYSICAL_JOINTS`."""
    _structure(head)  # type check
    return STEREO_PHYSICAL_JOINTS if isinstance(head, StereoHead) else JOINT_NAMES


def _f(x: float) -> str:
    return repr(float(x))


def _v(xs: Sequence[float]) -> str:
    return " ".join(_f(x) for x in xs)


def _xyaxes(R: np.ndarray) -> str:
    return _v(list(R[:, 0]) + list(R[:, 1]))


#: The physical parameters the document takes from a plant's imperfections, and their ideal values
#: (those of an ideal ``gazectl.sim.Imperfections()``; a test checks that the two agree).
PHYSICAL_PARAMETERS: Dict[str, float] = {"mass_scale": 1.0, "inertia_scale": 1.0, "com_offset": 0.0, "friction": 0.0,
                                         "damping": 0.0, "joint_armature": 0.0, "gear": 1.0}


def _physical(imperfections: Any) -> Any:
    """The plant's physical departures from the model: a ``gazectl.sim.Imperfections`` (or any
    object with the attributes of :data:`PHYSICAL_PARAMETERS`); None: the ideal plant."""
    if imperfections is None:
        return SimpleNamespace(**PHYSICAL_PARAMETERS)
    missing = [a for a in PHYSICAL_PARAMETERS if not hasattr(imperfections, a)]
    if missing:
        raise TypeError(f"imperfections must be a gazectl.sim.Imperfections (with {', '.join(PHYSICAL_PARAMETERS)}), "
                        f"got {type(imperfections).__name__} without {', '.join(missing)}")
    return imperfections


def _unit_vectors(n: int, seed: int) -> np.ndarray:
    g = np.random.default_rng(seed).normal(size=(n, 3))
    return g / np.linalg.norm(g, axis=1, keepdims=True)


def to_mjcf(
    head: Head,
    actuator: str = "torque",
    imperfections: Any = None,
    *,
    gains: Optional[ServoGains] = None,
    timestep: float = DEFAULT_TIMESTEP,
    integrator: str = DEFAULT_INTEGRATOR,
    seed: int = 0,
    torso: bool = False,
) -> str:
    """The MJCF text of ``head``.

    Args:
        head: a one-eye :class:`HeadModel` (5 joints) or a :class:`StereoHead` (6 physical joints).
        actuator: ``"torque"`` (motors, ``ctrl`` = motor torque [N m] = joint torque / gear),
            ``"position"`` (``ctrl`` = q_ref [rad]) or ``"velocity"`` (``ctrl`` = qd_ref [rad/s]).
        imperfections: the plant's physical departures from the model (mass, inertia, COM,
            friction, damping, armature, gear); the measurement ones are the plant's. None: ideal.
        gains: the servos' kp and kv (position/velocity modes); None: no servo (torque) or the
            plant's defaults, :func:`default_servo_gains`.
        timestep: MuJoCo's integration step [s], in (0, 0.01].
        integrator: MuJoCo's integrator: Euler, RK4, implicit or implicitfast.
        seed: picks the direction of each link's COM offset (``imperfections.com_offset``).
        torso: put the head on iCub's torso (one-eye heads): three hinges ``torso_pitch``,
            ``torso_roll``, ``torso_yaw`` (the first joints: ``qpos[:3]``, ``qvel[:3]``) with the
            kinematics of ``gazectl.heads.torso`` (the Pinocchio plant's tree, ``with_torso``), no
            actuator, and :data:`TORSO_ARMATURE` on each so that a torque ``TORSO_ARMATURE * a``
            gives them the acceleration ``a`` whatever the head does (``gazectl.sim.MujocoPlant``
            prescribes their motion). At zero torso the head's base is the world, as without.
    Returns:
        the MJCF document as a string.
    """
    links, cams, model = _structure(head)
    if actuator not in ACTUATORS:
        raise ValueError(f"actuator must be one of {list(ACTUATORS)}, got {actuator!r}")
    imp = _physical(imperfections)
    if isinstance(timestep, bool) or not isinstance(timestep, (int, float)) or not (0 < timestep <= 0.01):
        raise ValueError(f"timestep must be a number in (0, 0.01] s, got {timestep!r}")
    if integrator not in _INTEGRATORS:
        raise ValueError(f"integrator must be one of {list(_INTEGRATORS)}, got {integrator!r}")
    if actuator != "torque" and gains is None:

        gains = default_servo_gains(head, actuator, imp)
    if gains is not None and len(gains.kp) != len(links):
        raise ValueError(f"gains must have {len(links)} entries per gain (one per joint), got {len(gains.kp)}")

    root = ET.Element("mujoco", model=f"gazectl-{model.name}")
    ET.SubElement(root, "compiler", angle="radian", autolimits="true", inertiafromgeom="false")
    opt = ET.SubElement(root, "option", timestep=_f(timestep), integrator=integrator,
                        gravity=_v(-GRAVITY * np.asarray(model.up, float)))
    ET.SubElement(opt, "flag", contact="disable")
    ET.SubElement(ET.SubElement(root, "visual"), "global", offwidth=str(CAMERA_WIDTH), offheight=str(CAMERA_HEIGHT))
    assets = ET.SubElement(root, "default")
    ET.SubElement(assets, "geom", contype="0", conaffinity="0", group="1")
    world = ET.SubElement(root, "worldbody")
    ET.SubElement(world, "light", name="key", pos="-1 0 1.5", dir="1 0 -1", directional="true")

    offsets = _unit_vectors(len(links), seed) * imp.com_offset
    bodies: List[ET.Element] = []
    base, base_placement = world, None
    if not isinstance(torso, bool):
        raise TypeError(f"torso must be True or False, got {type(torso).__name__}")
    if torso:
        base, base_placement = _torso_bodies(world, head, timestep)
    for i, L in enumerate(links):
        parent = base if L.parent < 0 else bodies[L.parent]
        P = base_placement if (L.parent < 0 and base_placement is not None) else L.placement
        b = ET.SubElement(parent, "body", name=L.name, pos=_v(P[:3, 3]), xyaxes=_xyaxes(P[:3, :3]))
        bodies.append(b)
        I = L.inertia * imp.mass_scale * imp.inertia_scale
        ET.SubElement(b, "inertial", pos=_v(L.com + offsets[i]), mass=_f(L.mass * imp.mass_scale),
                      fullinertia=_v([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]))
        ET.SubElement(b, "joint", name=L.name, type="hinge", pos="0 0 0", axis=_v(L.axis), limited="true",
                      range=_v([L.lower, L.upper]), damping=_f(imp.damping), frictionloss=_f(imp.friction),
                      armature=_f(L.armature + imp.joint_armature), solreflimit=_v([4 * timestep, 1.0]))
    # The head sphere on the neck-yaw link, around the face's point on the yaw axis.
    ET.SubElement(bodies[2], "geom", name="head", type="sphere", size=_f(model.head_radius),
                  pos=_v(model.head_sphere_center), rgba="0.85 0.85 0.8 0.35")
    fovy = math.degrees(2.0 * math.atan(0.5 * CAMERA_HEIGHT / CAMERA_FX))
    for name, li, T in cams:
        T = np.asarray(T, float)
        p, R = T[:3, 3], T[:3, :3]
        ET.SubElement(bodies[li], "geom", name=f"{name}_ball", type="sphere", size=_f(EYE_RADIUS), pos=_v(p), rgba="1 1 1 1")
        ET.SubElement(bodies[li], "geom", name=f"{name}_pupil", type="sphere", size=_f(PUPIL_RADIUS),
                      pos=_v(p + EYE_RADIUS * R[:, 2]), rgba="0.05 0.05 0.05 1")
        # MuJoCo's camera: looks along -z, image y up  ->  (x, -y, -z) of the eye frame.
        ET.SubElement(bodies[li], "camera", name=name, mode="fixed", pos=_v(p), xyaxes=_v(list(R[:, 0]) + list(-R[:, 1])),
                      fovy=_f(fovy), resolution=f"{CAMERA_WIDTH} {CAMERA_HEIGHT}")

    # MJCF has no joint velocity limit: each is a custom numeric the loaders read back
    # (descriptions/tree.py, VELOCITY_LIMIT_NUMERIC), so a head survives the round trip with its limits
    custom = ET.SubElement(root, "custom")
    for L in links:
        ET.SubElement(custom, "numeric", name=VELOCITY_LIMIT_NUMERIC + L.name, data=_f(L.velocity_limit))
    act = ET.SubElement(root, "actuator")
    for i, L in enumerate(links):
        if actuator == "torque":
            lim = L.effort_limit / imp.gear
            ET.SubElement(act, "motor", name=L.name, joint=L.name, gear=_f(imp.gear), forcelimited="true",
                          forcerange=_v([-lim, lim]))
        else:
            assert gains is not None
            kp, kv = gains.kp[i], gains.kv[i]
            bias = [0.0, -kp, -kv] if actuator == "position" else [0.0, 0.0, -kv]
            ET.SubElement(act, "general", name=L.name, joint=L.name, gaintype="fixed",
                          gainprm=_f(kp if actuator == "position" else kv), biastype="affine", biasprm=_v(bias),
                          forcelimited="true", forcerange=_v([-L.effort_limit, L.effort_limit]))
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"


#: The torso hinges' armature [kg m^2]: so large that the head's reaction on the torso (its weight,
#: the neck's torques: ~10 N m) changes the torso's acceleration by ~1e-5 rad/s^2, against the
#: ~1-10 rad/s^2 of a sway; the plant re-sets the torso's exact angle and rate every step.
TORSO_ARMATURE: float = 1e6
#: The joints ``to_mjcf(..., torso=True)`` adds, in order (the first of qpos / qvel).
TORSO_JOINT_NAMES: Tuple[str, ...] = ("torso_pitch", "torso_roll", "torso_yaw")


def _torso_bodies(world: ET.Element, head: Head, timestep: float) -> Tuple[ET.Element, np.ndarray]:
    """iCub's torso under ``world``: (the last torso body, the head's root placement in it)."""
    if not isinstance(head, HeadModel):
        raise ValueError("torso: the moving torso is modelled for the one-eye head only (a gazectl.HeadModel), "
                         f"got a {type(head).__name__}")
    from .. import _core  # the tree the Pinocchio plant is built from (gazectl/tree.hpp with_torso)

    joints = _core.tree(head._core, True)["joints"]
    parent = world
    for i, name in enumerate(TORSO_JOINT_NAMES):
        j = joints[i]
        if j["name"] != name:  # pragma: no cover - the C++ tree's order
            raise RuntimeError(f"the torso tree's joint {i} is {j['name']!r}, expected {name!r}")
        P = np.asarray(j["placement"], float)
        parent = ET.SubElement(parent, "body", name=name, pos=_v(P[:3, 3]), xyaxes=_xyaxes(P[:3, :3]))
        # massless in the Pinocchio tree; MuJoCo wants some inertia on a moving body (no effect: the
        # motion is prescribed)
        ET.SubElement(parent, "inertial", pos="0 0 0", mass="1e-6", diaginertia="1e-9 1e-9 1e-9")
        ET.SubElement(parent, "joint", name=name, type="hinge", pos="0 0 0", axis=_v(j["axis"]), limited="false",
                      armature=_f(TORSO_ARMATURE))
    return parent, np.asarray(joints[len(TORSO_JOINT_NAMES)]["placement"], float)


def write_mjcf(head: Head, path: Union[str, Path], actuator: str = "torque",
               imperfections: Any = None, **kwargs) -> Path:
    """Write :func:`to_mjcf` to ``path`` (options as there); returns the path."""
    p = Path(path)
    text = to_mjcf(head, actuator, imperfections, **kwargs)
    if p.parent and not p.parent.exists():
        raise ValueError(f"cannot write {str(p)!r}: folder {str(p.parent)!r} does not exist")
    p.write_text(text)
    return p


#: Default closed-loop bandwidths of the servos [rad/s]: the neck's and the eyes' joints.
NECK_BANDWIDTH: float = 30.0
EYE_BANDWIDTH: float = 100.0
#: The highest pole default_servo_gains moves a heavily damped joint's servo to [rad/s].
MAX_SERVO_BANDWIDTH: float = 300.0

def _import_mujoco() -> Any:
    try:
        import mujoco
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("the MuJoCo plant needs MuJoCo; install the extra with `pip install gazectl[mujoco]`") from e
    return mujoco


def full_mass_matrix(model: Any, data: Any) -> np.ndarray:
    """The dense joint-space mass matrix M(q) [kg m^2] of a MuJoCo model at ``data``'s state
    (after ``mj_forward`` or a step), armature included."""
    mujoco = _import_mujoco()
    M = np.zeros((model.nv, model.nv))
    try:  # MuJoCo >= 4: mj_fullM(m, d, dst)
        mujoco.mj_fullM(model, data, M)
    except TypeError:  # MuJoCo 3.x: mj_fullM(m, dst, qM)
        mujoco.mj_fullM(model, M, data.qM)
    return M


def default_servo_gains(head: Union[HeadModel, StereoHead], actuator: str, imperfections: Any = None,
                        neck_bandwidth: float = NECK_BANDWIDTH, eye_bandwidth: float = EYE_BANDWIDTH) -> ServoGains:
    """Servo gains that place each joint's closed loop, taken alone with the inertia J = M_ii at
    the zero pose (clipped into the limits; armature included), at a repeated real pole -w:

    * position (PID): ``J s^3 + kv s^2 + kp s + ki = J (s + w)^3``: kp = 3 J w^2, kv = 3 J w, ki = J w^3;
    * velocity (PI): ``J s^2 + kv s + ki = J (s + w)^2``: kv = 2 J w, ki = J w^2 (kp = 0).

    w is ``neck_bandwidth`` for the neck's joints, ``eye_bandwidth`` for the eyes' [rad/s]. The
    joint's viscous damping c (``imperfections.damping``) is part of the kv coefficient (the servo
    is tuned on the head it drives): kv = 3 J w - c (position) or 2 J w - c (velocity); when c
    exceeds 3 J w (2 J w), w rises to c / (3 J) (c / (2 J)), at most :data:`MAX_SERVO_BANDWIDTH`,
    and kv keeps a quarter of 3 J w (2 J w).
    """
    if actuator not in ("position", "velocity"):
        raise ValueError(f"servo gains exist for the position and velocity actuators, got {actuator!r}")
    for name, w in (("neck_bandwidth", neck_bandwidth), ("eye_bandwidth", eye_bandwidth)):
        if not (isinstance(w, (int, float)) and math.isfinite(w) and w > 0):
            raise ValueError(f"{name} must be a positive number [rad/s], got {w!r}")
    mujoco = _import_mujoco()
    m = mujoco.MjModel.from_xml_string(to_mjcf(head, "torque", imperfections))
    d = mujoco.MjData(m)
    d.qpos[:] = np.clip(0.0, m.jnt_range[:, 0], m.jnt_range[:, 1])
    mujoco.mj_forward(m, d)
    J = np.diag(full_mass_matrix(m, d))
    w = np.where(np.arange(m.nv) < 3, float(neck_bandwidth), float(eye_bandwidth))
    # A servo is tuned on the head it drives: the joint's own viscous damping c counts toward the
    # s^2 (position) / s (velocity) coefficient. When c alone exceeds it, the pole moves up to where
    # c is the whole coefficient, at most MAX_SERVO_BANDWIDTH; kv keeps at least a quarter of n J w.
    c = float(getattr(imperfections, "damping", 0.0) or 0.0) if imperfections is not None else 0.0
    n = 3.0 if actuator == "position" else 2.0
    w = np.minimum(np.maximum(w, c / (n * J)), np.maximum(w, MAX_SERVO_BANDWIDTH))
    kv = np.maximum(n * J * w - c, 0.25 * n * J * w)  # a servo keeps a quarter of its own damping
    if actuator == "position":
        return ServoGains(tuple(3 * J * w**2), tuple(kv), tuple(J * w**3))
    return ServoGains(tuple(np.zeros(m.nv)), tuple(kv), tuple(J * w**2))
