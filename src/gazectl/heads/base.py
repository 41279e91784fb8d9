"""What every head shares: the statuses of a solve, the argument checks, the one result type, the
shape descriptor and the head base class.

A head's :class:`Shape` is data: the roles of its joints, its cameras, the fields its solves report.
One eye, two eyes and pan-tilt heads differ only there (as the C++ core's ``shape::Mono``,
``shape::Stereo`` and ``shape::PanTilt``), so the result types, the solve methods and the joint
descriptions exist once, here.

Units: metres, radians, seconds, kilograms.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Any, Callable, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

__all__ = ["GRAVITY", "Status", "NeckRule", "Shape", "GazeResult", "BatchResult", "Head", "register_writer", "status_counts",
           "angle_between"]

ArrayLike = Union[Sequence[float], np.ndarray]

#: Standard gravity [m/s^2]; a head's gravity is ``-GRAVITY * head.up`` (the C++ tree's kGravity).
GRAVITY: float = 9.81


class Status(enum.IntEnum):
    """Outcome of one gaze solve."""

    OK = 0  #: gaze (and face) on target, within limits
    NECK_LIMITED = 1  #: a neck joint was clamped; the eyes compensate, the gaze is still on target
    GAZE_UNREACHABLE = 2  #: the eyes saturate too; the result is the closest gaze within limits
    TARGET_TOO_CLOSE = 3  #: inside the head or inside the neck's r_f radius; posture held
    INVALID_INPUT = 4  #: NaN or inf in the target or the neck angles

    @property
    def label(self) -> str:
        return self.name.lower()


class NeckRule(str, enum.Enum):
    """How the neck's redundancy is resolved."""

    NO_SIDE_TILT = "no_side_tilt"  #: the paper's virtual face: eye baseline horizontal
    FIXED_ROLL = "fixed_roll"  #: neck roll held at a given angle

    @classmethod
    def parse(cls, rule: Union[str, "NeckRule"]) -> "NeckRule":
        if isinstance(rule, NeckRule):
            return rule
        if not isinstance(rule, str):
            raise TypeError(f"rule must be a str or NeckRule, got {type(rule).__name__}")
        try:
            return cls(str(rule))
        except ValueError:
            allowed = ", ".join(repr(r.value) for r in cls)
            raise ValueError(f"rule must be one of {allowed}, got {rule!r}") from None


# ---- argument checks: TypeError for what is not numbers, ValueError for shapes and values ------


def as_array(x: Any, name: str, what: str) -> np.ndarray:
    """x as a float64 array; TypeError (naming ``name``) if it is not numbers at all."""
    if x is None or isinstance(x, (str, bytes, Mapping)):
        raise TypeError(f"{name} must be {what}, got {type(x).__name__}")
    try:
        return np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be {what}, got {x!r}") from None


def as_vector(x: Any, n: int, name: str, finite: bool = False) -> np.ndarray:
    """x as a contiguous (n,) float64 array; with ``finite``, NaN and inf are refused by index."""
    a = as_array(x, name, f"{n} numbers")
    if a.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got shape {a.shape}")
    if finite:
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise ValueError(f"{name}[{int(bad[0])}] must be finite, got {a[bad[0]]}")
    return np.ascontiguousarray(a)


def as_rows(x: Any, n: int, name: str, rows: Optional[int] = None) -> np.ndarray:
    """x as a contiguous (N, n) float64 array (one (n,) row becomes N = 1); with ``rows``, (n,) or
    (rows, n) are the shapes allowed and (n,) is returned as it is."""
    a = np.ascontiguousarray(as_array(x, name, f"an (N, {n}) array of numbers"))
    if rows is not None:
        if a.shape not in ((n,), (rows, n)):
            raise ValueError(f"{name} must have shape ({n},) or ({rows}, {n}), got {a.shape}")
        return a
    if a.shape == (n,):
        a = a.reshape(1, n)
    if a.ndim != 2 or a.shape[1] != n:
        raise ValueError(f"{name} must have shape (N, {n}), got {a.shape}")
    return a


def check_threads(threads: Any) -> int:
    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)):
        raise TypeError(f"threads must be an integer >= 0 (0: every core), got {type(threads).__name__}")
    if threads < 0:
        raise ValueError(f"threads must be an integer >= 0 (0: every core), got {threads!r}")
    return int(threads)


def angle_between(a: Any, b: Any) -> float:
    """The angle between two 3-vectors [rad], atan2(|a x b|, a . b): accurate near 0 and pi, any lengths."""
    return float(math.atan2(float(np.linalg.norm(np.cross(a, b))), float(np.dot(a, b))))


def status_counts(status: np.ndarray) -> Dict[str, int]:
    """Number of results per status label in an array of :class:`Status` codes."""
    return {s.label: int(np.count_nonzero(status == s)) for s in Status}


# ---- the shape descriptor and the one result type ----------------------------------------------


@dataclass(frozen=True)
class Shape:
    """What differs between head shapes, as data.

    Attributes:
        name: ``"mono"`` (one eye), ``"stereo"`` (two eyes) or ``"pan_tilt"``.
        joints: the solve's joint roles, in the order of ``q``.
        motors: the motor joints, in the order of the controller's measurements and torques (two eyes:
            each eye's pan instead of version and vergence).
        cameras: the FK frames of the cameras.
        gaze_errors: the result fields holding each camera's gaze error [rad], in camera order.
        fields: every field a solve reports besides ``q``, ``status`` and ``limited``.
        integer_fields: those of ``fields`` that are integers.
    """

    name: str
    joints: Tuple[str, ...]
    motors: Tuple[str, ...]
    cameras: Tuple[str, ...]
    gaze_errors: Tuple[str, ...]
    fields: Tuple[str, ...]
    integer_fields: Tuple[str, ...] = ()

    def limited_names(self, mask: int) -> Tuple[str, ...]:
        """The joints whose bits are set in a solve's ``limited`` mask."""
        return tuple(n for i, n in enumerate(self.joints) if mask & (1 << i))


class _Fields:
    """An immutable record whose shape-specific fields (held in ``_fields``) read as attributes."""

    __slots__ = ()

    def __getattr__(self, name: str) -> Any:
        try:
            return object.__getattribute__(self, "_fields")[name]
        except KeyError:
            raise AttributeError(f"a {self.shape.name} {type(self).__name__} has no field {name!r}") from None

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"{type(self).__name__} is immutable")


class GazeResult(_Fields):
    """One gaze solve, for any head shape.

    Attributes:
        q: joint angles [rad], in the order of ``shape.joints``; always within limits.
        status: the outcome (see :class:`Status`).
        limited: names of the joints clamped at a limit.
        shape: the head's :class:`Shape`; its ``fields`` are attributes too. One eye:
            ``gaze_error``, ``face_error``, ``side_tilt`` [rad]. Two eyes: ``gaze_error_right``,
            ``gaze_error_left``, ``face_error``, ``side_tilt`` [rad], ``fixation`` (the mid-point of
            the closest points of the two optical axes) [m] and ``fixation_error`` [m]. Pan-tilt:
            ``gaze_error`` [rad], ``distance`` (the target's distance along the optical axis) [m],
            ``branch`` (0 or 1, -1: none).
    """

    __slots__ = ("q", "status", "limited", "shape", "_fields")

    def __init__(self, shape: Shape, q: np.ndarray, status: Status, limited: Tuple[str, ...], **values: Any) -> None:
        missing = set(shape.fields) - set(values)
        if missing or len(values) != len(shape.fields):
            raise TypeError(f"a {shape.name} result has the fields {list(shape.fields)}, got {sorted(values)}")
        for k, v in (("q", q), ("status", Status(status)), ("limited", tuple(limited)), ("shape", shape),
                     ("_fields", values)):
            object.__setattr__(self, k, v)

    def __dir__(self) -> list:
        return sorted(set(super().__dir__()) | set(self.shape.fields))

    @property
    def reached(self) -> bool:
        """True when the gaze is on the target (status ok or neck_limited)."""
        return self.status in (Status.OK, Status.NECK_LIMITED)

    @property
    def gaze_errors(self) -> Tuple[float, ...]:
        """Each camera's gaze error [rad], in the order of ``shape.cameras``."""
        return tuple(self._fields[f] for f in self.shape.gaze_errors)

    def as_dict(self) -> Dict[str, Any]:
        """Every field by name (``status`` as its label)."""
        return {"q": self.q, "status": self.status.label, "limited": self.limited, **self._fields}

    def __repr__(self) -> str:
        vals = ", ".join(f"{k}={v!r}" for k, v in self._fields.items())
        return f"GazeResult({self.shape.name}, q={self.q!r}, status={self.status.label}, limited={self.limited}, {vals})"


class BatchResult(_Fields):
    """N gaze solves: ``q`` (N, joints), ``status`` (:class:`Status` codes), ``limited`` (bit i: joint
    i clamped) and the shape's fields as arrays of N rows; ``result[i]`` is the :class:`GazeResult`
    of row i."""

    __slots__ = ("shape", "_fields")

    def __init__(self, shape: Shape, arrays: Mapping[str, np.ndarray]) -> None:
        object.__setattr__(self, "shape", shape)
        object.__setattr__(self, "_fields", dict(arrays))

    def __len__(self) -> int:
        return int(self._fields["status"].shape[0])

    def __getitem__(self, i: int) -> GazeResult:
        a, ints = self._fields, self.shape.integer_fields
        values = {f: (int(a[f][i]) if f in ints else a[f][i].copy() if a[f].ndim > 1 else float(a[f][i]))
                  for f in self.shape.fields}
        return GazeResult(self.shape, a["q"][i].copy(), Status(int(a["status"][i])),
                          self.shape.limited_names(int(a["limited"][i])), **values)

    def counts(self) -> Dict[str, int]:
        """Number of results per status label."""
        return status_counts(self._fields["status"])


# ---- writers: the description formats register themselves; a head never imports them ---------

_WRITERS: Dict[str, Callable[..., str]] = {}


def register_writer(fmt: str, writer: Callable[..., str]) -> None:
    """Make ``writer(head, *args, **kwargs) -> str`` the head's ``to_<fmt>`` (``gazectl.descriptions``
    registers URDF and MJCF when it is imported, as ``import gazectl`` does)."""
    _WRITERS[fmt] = writer


def _write(fmt: str, head: "Head", *args: Any, **kwargs: Any) -> str:
    if fmt not in _WRITERS:
        raise RuntimeError(f"no {fmt.upper()} writer is registered; import gazectl.descriptions first")
    return _WRITERS[fmt](head, *args, **kwargs)


# ---- the head base -----------------------------------------------------------------------------


class core_value:  # noqa: N801 (used like @property)
    """A read-only attribute forwarded to the head's core object: ``head._core.<name>()`` (or the
    plain attribute with ``call=False``), documented by ``doc``."""

    def __init__(self, name: str, doc: str, call: bool = True) -> None:
        self.name, self.call, self.__doc__ = name, call, doc

    def __get__(self, head: Any, owner: Any = None) -> Any:
        if head is None:
            return self
        value = getattr(head._core, self.name)
        return value() if self.call else value


class Head:
    """The part of every head that its shape decides: limits, joints, solves, export.

    A subclass wraps a core object (``self._core``) and sets :attr:`shape`; it implements
    ``_solve_rows(T, neck, direction, threads, options)`` -> :class:`BatchResult` (and may override
    ``_solve_one`` with a faster single call) and ``_options(**options)`` for its solve options.
    """

    shape: Shape
    _core: Any

    # ---- description -------------------------------------------------------------------------
    name = core_value("name", "The model's name.", call=False)
    provenance = core_value("provenance", "Where the model's numbers come from (the source file, the frames chosen, "
                            "the estimates).", call=False)
    lower = core_value("lower", "Lower position limits of ``q`` [rad].")
    upper = core_value("upper", "Upper position limits of ``q`` [rad].")
    velocity_limit = core_value("velocity_limit", "Velocity limits [rad/s].")
    effort_limit = core_value("effort_limit", "Effort (torque) limits [N m].")
    armature = core_value("armature", "Each motor's rotor inertia seen at its joint, gear^2 x J_rotor [kg m^2] (0: "
                          "not modelled); M(q) has it on its diagonal, as MuJoCo's joint armature and Pinocchio's "
                          "model.armature.")
    up = core_value("up", "The vertical (opposite to gravity) in the base frame, unit (3,).")
    head_radius = core_value("head_radius", "Targets closer than this to the head's centre are inside the head [m].",
                             call=False)

    @property
    def joint_names(self) -> Tuple[str, ...]:
        return self.shape.joints

    def _joint_index(self, i: Union[int, str], roles: Sequence[str]) -> int:
        n = len(roles)
        allowed = f"0..{n - 1} or one of {list(roles)}"
        if isinstance(i, str):
            if i not in roles:
                raise ValueError(f"joint must be {allowed}, got {i!r}")
            return list(roles).index(i)
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)):
            raise TypeError(f"joint must be an int {allowed}, got {type(i).__name__}")
        if not 0 <= int(i) < n:
            raise ValueError(f"joint index must be {allowed}, got {i!r}")
        return int(i)

    def _joint(self, k: int, name: str) -> Dict[str, Any]:
        """Joint k of the core: placement (4x4, parent link -> joint frame at q = 0), axis (unit,
        joint frame), limits [rad], velocity [rad/s] and effort [N m] limits, the rotor inertia at
        the joint (``armature`` [kg m^2]), and its child link's
        mass [kg], COM [m] and inertia about the COM [kg m^2] in the link frame."""
        c = self._core
        return {"name": name, "placement": c.placement(k), "axis": c.axis(k), "lower": float(c.lower()[k]),
                "upper": float(c.upper()[k]), "velocity_limit": float(c.velocity_limit()[k]),
                "effort_limit": float(c.effort_limit()[k]), "armature": float(c.armature()[k]),
                "mass": c.link_mass(k), "com": c.link_com(k),
                "inertia": c.link_inertia(k)}

    def _limits_repr(self) -> str:
        return ", ".join(f"{n} [{math.degrees(lo):.0f}, {math.degrees(hi):.0f}] deg"
                         for n, lo, hi in zip(self.joint_names, self.lower, self.upper))

    def _q(self, q: ArrayLike) -> np.ndarray:
        qa = as_vector(q, len(self.shape.joints), "q")
        if not np.all(np.isfinite(qa)):
            raise ValueError(f"q must be finite, got {qa}")
        return qa

    # ---- solves ------------------------------------------------------------------------------
    def _options(self, **options: Any) -> Any:
        raise NotImplementedError

    def _solve_rows(self, T: np.ndarray, neck: Optional[np.ndarray], direction: bool, threads: int,
                    options: Any) -> BatchResult:
        raise NotImplementedError

    def _neck(self, neck: Any, rows: Optional[int], options: Dict[str, Any]) -> Optional[np.ndarray]:
        """The measured neck (a pan-tilt head: the measured pan, tilt, also as ``measured=``) the solve
        starts from: None, one for all or one per row."""
        pan_tilt = self.shape.name == "pan_tilt"
        name = "measured" if pan_tilt else "neck"
        if pan_tilt:
            measured = options.pop("measured", None)
            if measured is not None and neck is not None:
                raise TypeError("give the measured (pan, tilt) once: as the second argument or as measured=")
            neck = measured if neck is None else neck
        if neck is None:
            return None
        n = 2 if pan_tilt else 3
        if rows is None:
            return as_vector(neck, n, name)
        return as_rows(neck, n, name, rows)

    def _solve_one(self, t: np.ndarray, neck: Optional[np.ndarray], direction: bool, options: Any) -> GazeResult:
        return self._solve_rows(t.reshape(1, 3), neck, direction, 0, options)[0]

    def solve(self, target: ArrayLike, neck: Optional[ArrayLike] = None, **options: Any) -> GazeResult:
        """The gaze IK for one target [m, base frame], (3,): a :class:`GazeResult`.

        ``neck``: the measured neck angles [rad] (a pan-tilt head: the measured pan, tilt, which
        picks the nearer of the two exact solutions); ``options``: the head's solve options (one
        eye and two eyes: ``rule``, ``roll``, ``passes``, ``up``; see :class:`gazectl.HeadModel`).
        NaN or inf in the target or the neck gives ``Status.INVALID_INPUT``, never NaN angles."""
        t, n = as_vector(target, 3, "target"), self._neck(neck, None, options)
        return self._solve_one(t, n, False, self._options(**options))

    def solve_direction(self, direction: ArrayLike, neck: Optional[ArrayLike] = None, **options: Any) -> GazeResult:
        """Look along ``direction`` (base frame, any non-zero length): a target at infinity; the
        optical axis parallel to it. Arguments and statuses as :meth:`solve`, never
        ``TARGET_TOO_CLOSE``; the errors are the angles to the direction [rad]."""
        t, n = as_vector(direction, 3, "direction"), self._neck(neck, None, options)
        return self._solve_one(t, n, True, self._options(**options))

    def solve_batch(self, targets: ArrayLike, neck: Optional[ArrayLike] = None, *, threads: int = 0,
                    **options: Any) -> BatchResult:
        """:meth:`solve` for (N, 3) targets, looped in C++ on a reusable thread pool; ``neck``: None,
        one for all or one per target; ``threads``: 0 uses every core (batches below 4096 run on one)."""
        return self._batch(targets, neck, threads, options, False)

    def solve_direction_batch(self, directions: ArrayLike, neck: Optional[ArrayLike] = None, *, threads: int = 0,
                              **options: Any) -> BatchResult:
        """:meth:`solve_direction` for (N, 3) directions; arguments as :meth:`solve_batch`."""
        return self._batch(directions, neck, threads, options, True)

    def _batch(self, targets: Any, neck: Any, threads: Any, options: Dict[str, Any], direction: bool) -> BatchResult:
        T = as_rows(targets, 3, "directions" if direction else "targets")
        n = self._neck(neck, T.shape[0], options)
        return self._solve_rows(T, n, direction, check_threads(threads), self._options(**options))

    # ---- export ------------------------------------------------------------------------------
    def to_urdf(self, name: Optional[str] = None) -> str:
        """This head as URDF text (:func:`gazectl.descriptions.to_urdf`); :func:`gazectl.from_urdf`
        reads it back to the same kinematics."""
        return _write("urdf", self, name)

    def to_mjcf(self, actuator: str = "torque", **options: Any) -> str:
        """This head as a MuJoCo MJCF document (:func:`gazectl.descriptions.to_mjcf`: bodies,
        inertias, hinge joints and ranges, visual geoms, the cameras, actuators)."""
        return _write("mjcf", self, actuator, **options)
