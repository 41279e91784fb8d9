"""Rigid-body dynamics of a gazectl head, through Pinocchio.

The Pinocchio model is built in code from the :class:`gazectl.HeadModel` alone (placements, axes,
limits, inertias, ``up``), so the head model stays the one source of truth: no URDF is read.

Frames of the Pinocchio model (names as in :func:`gazectl.HeadModel.fk`):

* ``neck_pitch`` .. ``eye_pan``: JOINT frames. A Pinocchio joint frame moves with the joint, so
  its pose is gazectl's *link* frame (the joint frame rotated by q about the axis). The BODY frames
  ``<joint>_link`` sit at the same pose.
* ``eye``: on the eye-pan joint, placement ``model.T_pan_eye`` (optical axis +z).
* ``head_center``: on the neck-yaw joint, placement ``model.T_yaw_head_center`` (z forward).

Needs the ``dynamics`` extra: ``pip install gazectl[dynamics]`` (Pinocchio, PyPI name ``pin``).
Units: metres, radians, kilograms, seconds, newton-metres.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Dict, Tuple

import numpy as np

from .model import JOINT_NAMES, HeadModel

if TYPE_CHECKING:  # pragma: no cover
    import pinocchio as pin

__all__ = ["to_pinocchio", "Dynamics", "GRAVITY"]

#: Standard gravity [m/s^2]; the Pinocchio model's gravity is ``-GRAVITY * model.up``.
GRAVITY: float = 9.81

_N = len(JOINT_NAMES)


def _import_pinocchio() -> Any:
    try:
        import pinocchio
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "gazectl.dynamics needs Pinocchio (PyPI package 'pin'); install the extra with "
            "`pip install gazectl[dynamics]`"
        ) from e
    return pinocchio


def _joint_model(pin: Any, axis: np.ndarray) -> Any:
    """Aligned RX/RY/RZ when ``axis`` is a (positive) unit basis vector, else RevoluteUnaligned."""
    aligned = (pin.JointModelRX, pin.JointModelRY, pin.JointModelRZ)
    for k in range(3):
        e = np.zeros(3)
        e[k] = 1.0
        if np.array_equal(axis, e):
            return aligned[k]()
    return pin.JointModelRevoluteUnaligned(np.ascontiguousarray(axis, dtype=np.float64))


def _se3(pin: Any, T: np.ndarray) -> Any:
    T = np.asarray(T, dtype=np.float64)
    return pin.SE3(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


def to_pinocchio(model: HeadModel) -> Tuple["pin.Model", Dict[str, int]]:
    """A Pinocchio model of ``model``, built from the HeadModel's data alone.

    Args:
        model: a gazectl head.
    Returns:
        ``(pin_model, frames)``: ``frames`` maps ``"eye"``, ``"head_center"``, the joint names
        (their JOINT frames, posed as gazectl's link frames) and ``"<joint>_link"`` (the BODY
        frames, same pose) to Pinocchio frame ids. Joint i of gazectl is Pinocchio joint i + 1,
        with ``idx_q = idx_v = i``.
    Raises:
        ImportError: Pinocchio is not installed (``pip install gazectl[dynamics]``).
    """
    pin = _import_pinocchio()
    if not isinstance(model, HeadModel):
        raise TypeError(f"model must be a gazectl.HeadModel, got {type(model).__name__}")
    pm = pin.Model()
    pm.name = model.name
    frames: Dict[str, int] = {}
    parent_joint = 0
    parent_frame = 0  # the universe frame
    eff = np.empty(_N)
    vel = np.empty(_N)
    for i, name in enumerate(JOINT_NAMES):
        j = model.joint(i)
        eff[i] = j["effort_limit"]
        vel[i] = j["velocity_limit"]
        jid = pm.addJoint(
            parent_joint,
            _joint_model(pin, np.asarray(j["axis"], dtype=np.float64)),
            _se3(pin, j["placement"]),
            name,
            np.array([j["effort_limit"]]),
            np.array([j["velocity_limit"]]),
            np.array([j["lower"]]),
            np.array([j["upper"]]),
        )
        # Inertia about the COM, link-frame axes; the body sits at the joint (= link) frame.
        inertia = pin.Inertia(
            float(j["mass"]),
            np.ascontiguousarray(j["com"], dtype=np.float64),
            np.ascontiguousarray(j["inertia"], dtype=np.float64),
        )
        pm.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        jf = pm.addJointFrame(jid, parent_frame)
        bf = pm.addBodyFrame(name + "_link", jid, pin.SE3.Identity(), jf)
        frames[name] = jf
        frames[name + "_link"] = bf
        parent_joint, parent_frame = jid, bf
    yaw_joint = pm.getJointId("neck_yaw")
    pan_joint = pm.getJointId("eye_pan")
    frames["eye"] = pm.addFrame(
        pin.Frame("eye", pan_joint, frames["eye_pan_link"], _se3(pin, model.T_pan_eye), pin.FrameType.OP_FRAME)
    )
    frames["head_center"] = pm.addFrame(
        pin.Frame(
            "head_center",
            yaw_joint,
            frames["neck_yaw_link"],
            _se3(pin, model.T_yaw_head_center),
            pin.FrameType.OP_FRAME,
        )
    )
    # Limits: set both the symmetric (Pinocchio 3) and the lower/upper (Pinocchio >= 4) forms.
    pm.lowerPositionLimit = np.ascontiguousarray(model.lower, dtype=np.float64)
    pm.upperPositionLimit = np.ascontiguousarray(model.upper, dtype=np.float64)
    pm.velocityLimit = vel.copy()
    pm.effortLimit = eff.copy()
    if hasattr(pm, "lowerVelocityLimit"):
        pm.lowerVelocityLimit = -vel
        pm.upperVelocityLimit = vel.copy()
    if hasattr(pm, "lowerEffortLimit"):
        pm.lowerEffortLimit = -eff
        pm.upperEffortLimit = eff.copy()
    up = np.asarray(model.up, dtype=np.float64)
    pm.gravity = pin.Motion(-GRAVITY * up, np.zeros(3))
    return pm, frames


class Dynamics:
    """Inverse dynamics, mass matrix and bias forces of a head, on one reused ``pin.Data``.

    Not thread-safe (one Data); make one ``Dynamics`` per thread. Every method returns a fresh
    array (Pinocchio copies its results out of the Data).

    Attributes:
        head: the gazectl model.
        model: the Pinocchio model (from :func:`to_pinocchio`).
        data: the Pinocchio data, reused by every call.
        frames: frame ids by name (see :func:`to_pinocchio`).
    """

    __slots__ = ("head", "model", "data", "frames", "_pin")

    def __init__(self, head: HeadModel) -> None:
        self._pin = _import_pinocchio()
        self.head = head
        self.model, self.frames = to_pinocchio(head)
        self.data = self.model.createData()

    @staticmethod
    def _vec(x: Any, name: str) -> np.ndarray:
        a = np.asarray(x, dtype=np.float64)
        if a.shape != (_N,):
            raise ValueError(f"{name} must have shape ({_N},), got shape {a.shape}")
        return a if a.flags.c_contiguous else np.ascontiguousarray(a)

    @property
    def nv(self) -> int:
        return _N

    def inverse_dynamics(self, q: Any, v: Any, a: Any) -> np.ndarray:
        """Joint torques [N m] for accelerations ``a`` at (q, v): M(q) a + C(q, v) v + G(q) (RNEA)."""
        return self._pin.rnea(self.model, self.data, self._vec(q, "q"), self._vec(v, "v"), self._vec(a, "a"))

    def forward_dynamics(self, q: Any, v: Any, tau: Any) -> np.ndarray:
        """Joint accelerations [rad/s^2] under torques ``tau`` at (q, v) (ABA)."""
        return self._pin.aba(self.model, self.data, self._vec(q, "q"), self._vec(v, "v"), self._vec(tau, "tau"))

    def mass_matrix(self, q: Any) -> np.ndarray:
        """The joint-space mass matrix M(q) [kg m^2], (5, 5), symmetric (both triangles filled)."""
        M = self._pin.crba(self.model, self.data, self._vec(q, "q"))
        iu = np.triu_indices(_N, 1)
        M[(iu[1], iu[0])] = M[iu]  # CRBA fills the upper triangle only
        return M

    def bias(self, q: Any, v: Any) -> np.ndarray:
        """C(q, v) v + G(q) [N m]: the torques at zero acceleration."""
        return self._pin.nonLinearEffects(self.model, self.data, self._vec(q, "q"), self._vec(v, "v"))

    def gravity(self, q: Any) -> np.ndarray:
        """G(q) [N m]: the torques that hold the head still against gravity."""
        return self._pin.computeGeneralizedGravity(self.model, self.data, self._vec(q, "q"))

    def __repr__(self) -> str:
        return f"Dynamics({self.head.name!r}, mass={sum(self.head.joint(i)['mass'] for i in range(_N)):.6g} kg)"
