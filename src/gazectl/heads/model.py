"""The head model and the gaze IK, over the C++ core.

Units: metres, radians, seconds, kilograms. Frames: every pose is expressed in the model's base
frame (for iCub, the robot's root frame: x backward, y to the robot's right, z up).
"""

from __future__ import annotations

import math
from typing import Any, Dict, Optional, Sequence, Tuple, Union

import numpy as np

from .. import _core
from .base import ArrayLike, BatchResult, GazeResult, Head, NeckRule, Shape, Status, as_array, as_vector, core_value

__all__ = [
    "JOINT_NAMES",
    "Status",
    "NeckRule",
    "GazeResult",
    "BatchResult",
    "HeadModel",
    "icub",
    "ICUB_ROTOR_INERTIA",
    "paper_head",
    "from_dh",
]

JOINT_NAMES: Tuple[str, ...] = ("neck_pitch", "neck_roll", "neck_yaw", "eye_tilt", "eye_pan")
FRAME_NAMES: Tuple[str, ...] = JOINT_NAMES + ("eye", "head_center")
DEFAULT_NECK_PASSES: int = _core.DEFAULT_NECK_PASSES
MAX_NECK_PASSES: int = _core.MAX_NECK_PASSES
#: The error reported where it is undefined (invalid input, target at the eye centre) [rad].
UNDEFINED_ERROR: float = _core.UNDEFINED_ERROR

MONO = Shape("mono", JOINT_NAMES, JOINT_NAMES, ("eye",), ("gaze_error",), ("gaze_error", "face_error", "side_tilt"))


def _limited_names(mask: int) -> Tuple[str, ...]:
    return MONO.limited_names(mask)


class HeadModel(Head):
    """A five-joint head (neck pitch, roll, yaw, eye tilt, eye pan): kinematics, limits, inertia.

    Build one with :func:`icub`, :func:`paper_head`, :func:`from_dh` or :func:`load_model`.

    A head read from a robot file (:func:`gazectl.load_urdf`) carries the file's joint names
    (``joint_names``: what a controller's ticks, commands and a run's CSV columns are named by), with
    gazectl's roles (``roles``: neck_pitch, ..., eye_pan) as aliases wherever a joint is named
    (:meth:`joint`).
    """

    def __init__(self, core: "_core.HeadModel", joint_names: Optional[Sequence[str]] = None) -> None:
        if not isinstance(core, _core.HeadModel):
            raise TypeError(
                f"HeadModel wraps a core model; build one with icub(), paper_head(), from_dh() or load_model(), "
                f"got {type(core).__name__}"
            )
        if not core.finalized:
            raise ValueError("HeadModel: the core model is not finalised (its IK geometry is not derived)")
        self._core = core
        self._names: Optional[Tuple[str, ...]] = None
        if joint_names is not None:
            names = tuple(joint_names)
            if len(names) != 5 or not all(isinstance(n, str) and n for n in names) or len(set(names)) != 5:
                raise ValueError(f"joint_names must be 5 different non-empty names (neck pitch, roll, yaw, eye tilt, "
                                 f"eye pan), got {joint_names!r}")
            clash = [n for n in names if n in JOINT_NAMES and names.index(n) != JOINT_NAMES.index(n)]
            if clash:
                raise ValueError(f"joint_names {clash} are gazectl's roles of other joints (a role names its own "
                                 f"joint only: {list(JOINT_NAMES)})")
            self._names = None if names == JOINT_NAMES else names

    shape = MONO

    eye_side = core_value("eye_side", "The modelled eye: 'right' or 'left'.", call=False)
    r_f = core_value("r_f", "Distance from the neck roll/yaw intersection to the face line (the paper's r_f) [m].",
                     call=False)

    @property
    def joint_names(self) -> Tuple[str, ...]:
        """The joints' names: the robot file's for a head read from one, else gazectl's roles."""
        return self._names or JOINT_NAMES

    @property
    def roles(self) -> Tuple[str, ...]:
        """gazectl's name of each joint's role (neck_pitch, neck_roll, neck_yaw, eye_tilt, eye_pan)."""
        return JOINT_NAMES

    def joint(self, i: Union[int, str]) -> Dict[str, Any]:
        """One joint's description (see :meth:`gazectl.heads.base.Head._joint`; ``i`` an index, the
        joint's name or its role), its ``role``, and whether its link's inertia is an estimate
        (``inertia_estimated``)."""
        if isinstance(i, str) and self._names is not None and i in self._names:
            k = self._names.index(i)
        elif isinstance(i, str) and self._names is not None and i not in JOINT_NAMES:
            raise ValueError(f"joint must be 0..4, one of {list(self._names)} or a role {list(JOINT_NAMES)}, got {i!r}")
        else:
            k = self._joint_index(i, JOINT_NAMES)
        return {**self._joint(k, self.joint_names[k]), "role": JOINT_NAMES[k],
                "inertia_estimated": self._core.link_estimated(k)}

    @property
    def head_sphere_center(self) -> np.ndarray:
        """Centre of the head sphere (radius :attr:`head_radius`): P, where the face line crosses
        the neck-yaw axis, in the neck-yaw link frame [m], (3,)."""
        T = self.T_yaw_head_center
        a = np.asarray(self._core.axis(2), dtype=np.float64)  # the yaw axis, through the link origin
        c, f = T[:3, 3], T[:3, 2]
        # closest point of the line {s a} to the line {c + t f} (they intersect: finalize checks it)
        s, _t = np.linalg.lstsq(np.column_stack([a, -f]), c, rcond=None)[0]
        return s * a

    T_pan_eye = core_value("T_pan_eye", "Eye-pan link -> eye (camera) frame, 4x4; optical axis +z.")
    T_yaw_head_center = core_value("T_yaw_head_center", "Neck-yaw link -> head-centre (face) frame, 4x4; z forward, "
                                   "x toward the eye.")

    def __repr__(self) -> str:
        return f"HeadModel({self.name!r}, eye={self.eye_side!r}, {self._limits_repr()})"

    # ---- kinematics --------------------------------------------------------------------------
    def fk(self, q: ArrayLike) -> Dict[str, np.ndarray]:
        """Forward kinematics: every frame as a 4x4 array T_base_frame.

        Args:
            q: joint angles [rad], (5,).
        Returns:
            dict with the link frames ``neck_pitch`` .. ``eye_pan``, ``eye`` (camera, optical axis
            +z) and ``head_center`` (face, z forward).
        """
        return _core.fk(self._core, self._q(q))

    def fk_batch(self, q: ArrayLike, frame: str = "eye") -> np.ndarray:
        """One frame's pose at many postures: ``fk(q[i])[frame]`` for each row, looped in C++.

        Args:
            q: joint angles [rad], (N, 5), finite.
            frame: a key of :meth:`fk` (``"eye"``, ``"head_center"``, a link name).
        Returns:
            T_base_frame, (N, 4, 4).
        """
        if not isinstance(frame, str):
            raise TypeError(f"frame must be a str, got {type(frame).__name__}")
        qa = np.ascontiguousarray(np.asarray(q, dtype=np.float64))
        if qa.ndim != 2 or qa.shape[1] != 5:
            raise ValueError(f"q must have shape (N, 5), got {qa.shape}")
        return _core.fk_batch(self._core, qa, frame)

    def gaze_ray(self, q: ArrayLike) -> Tuple[np.ndarray, np.ndarray]:
        """The gaze ray at q: (origin [m], unit direction), base frame."""
        T = self.fk(q)["eye"]
        return T[:3, 3].copy(), T[:3, 2].copy()

    def face_ray(self, q: ArrayLike) -> Tuple[np.ndarray, np.ndarray]:
        """The face ray at q: (head-centre origin [m], unit face direction), base frame."""
        T = self.fk(q)["head_center"]
        return T[:3, 3].copy(), T[:3, 2].copy()

    # ---- gaze IK -----------------------------------------------------------------------------
    @staticmethod
    def _up(up: Optional[ArrayLike]) -> Optional[np.ndarray]:
        if up is None:
            return None
        u = as_vector(up, 3, "up")
        if not np.all(np.isfinite(u)) or np.linalg.norm(u) < 1e-12:
            raise ValueError(f"up must be a finite, non-zero vector (base frame), got {u}")
        return u / np.linalg.norm(u)

    def _rule(self, rule: Union[str, NeckRule], roll: float, passes: int) -> Tuple[int, float, int]:
        r = NeckRule.parse(rule)
        if isinstance(roll, bool) or not isinstance(roll, (int, float, np.integer, np.floating)):
            raise TypeError(f"roll must be a number [rad], got {type(roll).__name__}")
        roll = float(roll)
        if r is NeckRule.FIXED_ROLL:
            lo, hi = float(self.lower[1]), float(self.upper[1])
            if not (math.isfinite(roll) and lo <= roll <= hi):
                raise ValueError(
                    f"roll must lie within the neck roll limits [{lo:.6g}, {hi:.6g}] rad, got {roll!r}"
                )
        if isinstance(passes, bool) or not isinstance(passes, (int, np.integer)):
            raise TypeError(f"passes must be an integer in [1, {MAX_NECK_PASSES}], got {passes!r}")
        if not 1 <= int(passes) <= MAX_NECK_PASSES:
            raise ValueError(f"passes must be in [1, {MAX_NECK_PASSES}], got {passes}")
        return (0 if r is NeckRule.NO_SIDE_TILT else 1), roll, int(passes)

    def _options(self, rule: Union[str, NeckRule] = NeckRule.NO_SIDE_TILT, roll: float = 0.0,
                 passes: int = DEFAULT_NECK_PASSES, up: Optional[ArrayLike] = None) -> Tuple[int, float, int, Any]:
        """The solve options, checked: ``rule`` (``"no_side_tilt"``, the paper's virtual face, or
        ``"fixed_roll"``), ``roll`` (the held neck roll [rad] for ``"fixed_roll"``), ``passes`` (at most
        this many closed-form passes of Neck_IK) and ``up`` (the vertical the eye baseline is levelled
        against, base frame; default the model's up, level with the torso; pass the measured gravity
        direction, negated, to level with respect to gravity on a tilted base)."""
        return (*self._rule(rule, roll, passes), self._up(up))

    def _solve_one(self, t: np.ndarray, neck: Optional[np.ndarray], direction: bool, options: Any) -> GazeResult:
        r, roll, p, up = options
        q, status, limited, ge, fe, st = _core.solve(self._core, t, neck, r, roll, p, up, direction)
        return GazeResult(MONO, q, Status(status), _limited_names(limited), gaze_error=ge, face_error=fe, side_tilt=st)

    def _solve_rows(self, T: np.ndarray, neck: Optional[np.ndarray], direction: bool, threads: int,
                    options: Any) -> BatchResult:
        r, roll, p, up = options
        Q, S, L, G, F, ST = _core.solve_batch(self._core, T, neck, r, roll, p, threads, up, direction)
        return BatchResult(MONO, {"q": Q, "status": S, "limited": L, "gaze_error": G, "face_error": F, "side_tilt": ST})

    def neck_ik(
        self,
        target: ArrayLike,
        *,
        rule: Union[str, NeckRule] = NeckRule.NO_SIDE_TILT,
        roll: float = 0.0,
        passes: int = DEFAULT_NECK_PASSES,
        up: Optional[ArrayLike] = None,
    ) -> Tuple[np.ndarray, Status, Tuple[str, ...]]:
        """Neck_IK alone: (neck angles [rad] (3,), status, clamped joints)."""
        r, roll_f, p = self._rule(rule, roll, passes)
        q, status, limited = _core.neck_ik(self._core, as_vector(target, 3, "target"), r, roll_f, p, self._up(up))
        return q, Status(status), _limited_names(limited)

    def eye_ik(self, target: ArrayLike, neck: ArrayLike) -> Tuple[np.ndarray, Status, Tuple[str, ...], float]:
        """Eye_IK alone from given neck angles: (eye angles [rad] (2,), status, clamped joints,
        gaze error [rad])."""
        q, status, limited, ge = _core.eye_ik(self._core, as_vector(target, 3, "target"), as_vector(neck, 3, "neck"))
        return q, Status(status), _limited_names(limited), ge


def _eye(eye: str) -> str:
    if not isinstance(eye, str):
        raise TypeError(f"eye must be 'right' or 'left' (a str), got {type(eye).__name__}")
    if eye not in ("right", "left"):
        raise ValueError(f"eye must be 'right' or 'left', got {eye!r}")
    return eye


#: The rotor inertia of iCub's head motors seen at each joint, gear^2 x J_rotor [kg m^2] (neck pitch,
#: roll, yaw, eye tilt, eye pan): an ESTIMATE. Gears from the iCub 3 joint specifications
#: (icub-tech-iit.github.io/documentation/icub3/icub3-joints): neck pitch and roll 28/18 x 100 (harmonic
#: drive) x 31.7/30.5 (cables) = 161.7, yaw 100, eye tilt 100, eye pans 50. Rotor: the eye-tilt motor of
#: ergoCub 1, a Faulhaber 1524 SR, 0.56 g cm^2 (Faulhaber's 1524 SR datasheet); the neck's larger motors
#: (Faulhaber 2342 CR, 2224 SR on ergoCub 1) are given the same rotor, a lower bound (their datasheet
#: values were not at hand), and the harmonic drives' wave generators are not counted.
ICUB_ROTOR_INERTIA: Tuple[float, ...] = tuple(0.56e-7 * g**2 for g in (100 * 28 / 18 * 31.7 / 30.5,) * 2 + (100.0, 100.0, 50.0))


def icub(eye: str = "right", rotors: bool = False) -> HeadModel:
    """The built-in iCub v2 head (iKin DH and limits; icub-models inertias; estimated eye inertia).

    Args:
        eye: ``"right"`` (default) or ``"left"``.
        rotors: with the motors' rotor inertia at the joints (:data:`ICUB_ROTOR_INERTIA`, an
            estimate, as ``armature``): on a geared head it dominates the eyes' inertia (~1.5e-6
            kg m^2 of eye against 1.4e-4 to 5.6e-4 of rotor). Default off (the paper's rigid bodies).
    """
    h = HeadModel(_core.icub(_eye(eye)))
    if not isinstance(rotors, bool):
        raise TypeError(f"rotors must be True or False, got {type(rotors).__name__}")
    return _rebuild(h, armature=ICUB_ROTOR_INERTIA) if rotors else h


def paper_head(eye: str = "right") -> HeadModel:
    """iCub's geometry with the limits of Alshakhs et al. 2023, Table 2 (tilt = pitch, swing =
    roll, pan = yaw)."""
    return HeadModel(_core.paper_head(_eye(eye)))


def from_dh(
    rows: ArrayLike,
    *,
    H0: Optional[ArrayLike] = None,
    fixed_rows: Optional[ArrayLike] = None,
    fixed_angles: Optional[ArrayLike] = None,
    velocity_limit: Optional[ArrayLike] = None,
    effort_limit: Optional[ArrayLike] = None,
    name: str = "dh",
) -> HeadModel:
    """A head from an iKin-style DH table, ``H_i = Rz(theta_i + offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``.

    Args:
        rows: (5, 6): a [m], d [m], alpha [rad], offset [rad], lower [rad], upper [rad] for neck
            pitch, roll, yaw, eye tilt, eye pan.
        H0: root -> first DH frame, 4x4 (default identity).
        fixed_rows: (k, 4) links before the neck (e.g. a torso), a, d, alpha, offset.
        fixed_angles: (k,) angles of the fixed rows [rad] (default zeros).
        velocity_limit: (5,) [rad/s] (default 1 rad/s each, a placeholder).
        effort_limit: (5,) [N m] (default 1 N m each, a placeholder).
    Raises:
        ValueError naming the malformed field (shape, non-finite value, inverted limits, or a
        geometry the algebraic IK cannot handle).
    """
    if not isinstance(name, str):
        raise TypeError(f"name must be a str, got {type(name).__name__}")
    R = as_array(rows, "rows", "a (5, 6) array of numbers")
    if R.shape != (5, 6):
        raise ValueError(f"rows must have shape (5, 6) (a, d, alpha, offset, lower, upper), got {R.shape}")
    H = np.eye(4) if H0 is None else as_array(H0, "H0", "a 4x4 array of numbers")
    if H.shape != (4, 4):
        raise ValueError(f"H0 must have shape (4, 4), got {H.shape}")
    F = np.zeros((0, 4)) if fixed_rows is None else as_array(fixed_rows, "fixed_rows", "a (k, 4) array of numbers")
    if F.size % 4 != 0:
        raise ValueError(f"fixed_rows must have shape (k, 4): a, d, alpha, offset; got {F.shape}")
    F = F.reshape(-1, 4)
    A = np.zeros(F.shape[0]) if fixed_angles is None else as_array(fixed_angles, "fixed_angles", "numbers [rad]").reshape(-1)
    core = _core.from_dh(
        np.ascontiguousarray(H), np.ascontiguousarray(F), np.ascontiguousarray(A), np.ascontiguousarray(R), name
    )
    vel = np.ones(5) if velocity_limit is None else as_vector(velocity_limit, 5, "velocity_limit")
    eff = np.ones(5) if effort_limit is None else as_vector(effort_limit, 5, "effort_limit")
    return _rebuild(HeadModel(core), velocity_limit=vel, effort_limit=eff)


def _rebuild(model: HeadModel, **changes: Any) -> HeadModel:
    """A copy of `model` with some parts changed, validated again by the core."""
    j = [model.joint(i) for i in range(5)]
    parts: Dict[str, Any] = dict(
        name=model.name,
        eye_side=model.eye_side,
        placements=np.stack([x["placement"] for x in j]),
        axes=np.stack([x["axis"] for x in j]),
        lower=np.array([x["lower"] for x in j]),
        upper=np.array([x["upper"] for x in j]),
        velocity_limit=np.array([x["velocity_limit"] for x in j]),
        effort_limit=np.array([x["effort_limit"] for x in j]),
        armature=np.array([x["armature"] for x in j]),
        masses=np.array([x["mass"] for x in j]),
        coms=np.stack([x["com"] for x in j]),
        inertias=np.stack([x["inertia"] for x in j]),
        estimated=np.array([x["inertia_estimated"] for x in j], dtype=bool),
        T_pan_eye=model.T_pan_eye,
        T_yaw_head_center=model.T_yaw_head_center,
        up=model.up,
        head_radius=model.head_radius,
        provenance=model.provenance,
    )
    unknown = set(changes) - set(parts)
    if unknown:
        raise ValueError(f"unknown model fields {sorted(unknown)}; allowed: {sorted(parts)}")
    parts.update(changes)
    limits = np.stack(
        [
            as_vector(parts["lower"], 5, "lower"),
            as_vector(parts["upper"], 5, "upper"),
            as_vector(parts["velocity_limit"], 5, "velocity_limit"),
            as_vector(parts["effort_limit"], 5, "effort_limit"),
        ],
        axis=1,
    )
    c = lambda a: np.ascontiguousarray(np.asarray(a, dtype=np.float64))  # noqa: E731
    core = _core.make_model(
        str(parts["name"]),
        str(parts["eye_side"]),
        c(parts["placements"]).reshape(5, 4, 4),
        c(parts["axes"]).reshape(5, 3),
        np.ascontiguousarray(limits),
        c(parts["masses"]).reshape(5),
        c(parts["coms"]).reshape(5, 3),
        c(parts["inertias"]).reshape(5, 3, 3),
        np.ascontiguousarray(np.asarray(parts["estimated"], dtype=bool).reshape(5)),
        c(parts["T_pan_eye"]).reshape(4, 4),
        c(parts["T_yaw_head_center"]).reshape(4, 4),
        c(parts["up"]).reshape(3),
        float(parts["head_radius"]),
        str(parts["provenance"]),
        np.ascontiguousarray(_armature(parts["armature"], 5)),
    )
    return HeadModel(core, joint_names=model.joint_names)


def _armature(value: Any, n: int) -> np.ndarray:
    """The rotor inertias at the joints, (n,) finite and >= 0 [kg m^2], or a ValueError saying so."""
    a = as_vector(value, n, "armature")
    bad = ~(np.isfinite(a) & (a >= 0.0))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"armature[{i}] must be a finite number >= 0 [kg m^2] (the rotor inertia at the joint, "
                         f"gear^2 x J_rotor), got {a[i]!r}")
    return a


def with_changes(model: HeadModel, **changes: Any) -> HeadModel:
    """A validated copy of ``model`` with named parts replaced, e.g. ``lower=...``, ``upper=...``,
    ``effort_limit=...``, ``head_radius=...``, ``armature=...`` (the rotor inertias at the joints)."""
    return _rebuild(model, **changes)

