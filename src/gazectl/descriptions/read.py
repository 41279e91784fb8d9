"""Robot descriptions in: a head from a URDF (Pinocchio's parser) or an MJCF file (MuJoCo's
parser), with the geometric conditions the algebraic IK relies on measured on it.

The chain is read from the file's own joint placements and axes (no DH step): the neck joints
(two: a pan-tilt head; three: pitch, roll, yaw), the eye joints (a shared tilt and one pan per
eye), each eye's camera frame and optical axis. Every other joint is held at a given angle (0 by
default). Limits, velocities, efforts and inertias come from the file.

Units: metres, radians, kilograms; reported deviations in mm and degrees.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from .build import _build_eye_head, _build_pan_tilt
from .chains import _check_joint, _match, _names, _rotational
from .recognition import Condition, LoadedHead, Recognition, _EYE_PAN, _EYE_PAN_ONE, _EYE_TILT, _NECK3, _PAN_TILT
from .tree import PathLike, _Tree, _read_mjcf, _read_urdf
from .urdf_export import head_to_urdf, pan_tilt_to_urdf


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
            raise ValueError(f"neck_joints must name 2 (pan, tilt) or 3 (pitch, roll, yaw) joints, got {len(neck)}"
                             + (f": {_ONE_JOINT}" if len(neck) == 1 else
                                "; a neck of more joints: name the 2 or 3 that turn the gaze and hold the others "
                                "with fixed_joints={joint: angle}" if len(neck) > 3 else ""))
    else:
        found3 = {role: _match(tree, pats, role) for role, pats in _NECK3.items()}
        if all(found3.values()):  # a 3-joint neck: it needs eyes (checked below)
            neck = tuple(found3[r] for r in _NECK3)  # type: ignore[misc]
        else:
            found2 = {role: _match(tree, pats, role) for role, pats in _PAN_TILT.items()}
            one = [j for j in found2.values() if j]  # a pan or a tilt, the other missing
            if not all(found2.values()) and len(one) == 1:
                other = _next_rotational(tree, one[0])
                if other is not None:  # e.g. Booster T1's 'AAHead_yaw' above its 'Head_pitch'
                    pair = [other, one[0]] if other in tree.ancestors(one[0]) else [one[0], other]
                    raise ValueError(f"{tree.source}: one head joint recognised by its name ({one[0]!r}); the joint "
                                     f"next to it on the chain, {other!r}, turns about another axis and may be the "
                                     f"head's other one (a gaze needs a pan and a tilt): if so, load it with "
                                     f"neck_joints={pair!r}; available revolute joints: {_rotational(tree)}")
                raise ValueError(f"{tree.source}: one joint ({one[0]!r}) for the head: {_ONE_JOINT}; if the file has "
                                 f"another, name both with neck_joints=[pan, tilt]; available revolute joints: "
                                 f"{_rotational(tree)}")
            if not all(found2.values()):
                raise ValueError(
                    f"{tree.source}: no neck recognised (looked for {list(_NECK3)} with eye joints, or a pan and a "
                    f"tilt joint: head_pan/head_tilt, head_1/head_2, HeadYaw/HeadPitch, ...); name them with "
                    f"neck_joints=[...]; available revolute joints: {_rotational(tree)}")
            neck = (found2["pan"], found2["tilt"])  # type: ignore[assignment]
    below = _moving_below(tree, neck[-1], fixed_joints) if len(neck) == 3 and not eye_joints else None
    if below == []:
        return _no_eyes(tree, neck, base_link, camera_frames, optical_axis, fixed_joints, u, max_optical_skew, name)
    if below is not None and len(below) == 1 and _match(tree, _EYE_PAN_ONE, "eye pan") is None and not any(
            _match(tree, pats, f"{side} eye pan") for side, pats in _EYE_PAN.items()):
        return _camera_tilt(tree, neck, below[0], base_link, camera_frames, optical_axis, fixed_joints, u,
                            max_optical_skew, name)
    if len(neck) == 2:
        if eye_joints:
            raise ValueError("a 2-joint (pan-tilt) neck takes no eye_joints")
        if camera_frames is not None and len(camera_frames) != 1:
            raise ValueError(f"a pan-tilt head has one camera; camera_frames names {len(camera_frames)}")
        def build(base: Optional[str], up_: np.ndarray) -> LoadedHead:
            return _build_pan_tilt(tree, neck[0], neck[1], base, camera_frames[0] if camera_frames else None,
                                   optical_axis, fixed_joints, up_, max_optical_skew, name)
        return _with_base(tree, neck[0], base_link, fixed_joints, u, build)
    if eye_joints is not None:
        eyes = tuple(_check_joint(tree, n, f"eye_joints[{i}]") for i, n in enumerate(_names(eye_joints, "eye_joints")))
        if len(eyes) not in (2, 3):
            raise ValueError(f"eye_joints must be (tilt, pan) or (tilt, right pan, left pan), got {len(eyes)} names")
    else:
        tilt_eye = _match(tree, _EYE_TILT, "eye tilt")
        pans = {side: _match(tree, pats, f"{side} eye pan") for side, pats in _EYE_PAN.items()}
        if not any(pans.values()):  # one eye whose pan names no side: the eye asked for (right unless "left")
            pans["left" if eye == "left" else "right"] = _match(tree, _EYE_PAN_ONE, "eye pan")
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

    def build_eyes(base: Optional[str], up_: np.ndarray) -> LoadedHead:
        return _build_eye_head(tree, neck, eyes[0], eyes[1:], cams, optical_axis, base, fixed_joints, up_,
                               head_radius, face_frame, name, vergence_max)
    return _with_base(tree, neck[0], base_link, fixed_joints, u, build_eyes)


def _no_eyes(tree: _Tree, neck: Tuple[str, ...], base_link: Optional[str], camera_frames: Optional[Sequence[str]],
             optical_axis: Any, fixed_joints: Optional[Mapping[str, float]], up: np.ndarray, max_optical_skew: float,
             name: Optional[str]) -> LoadedHead:
    """A 3-joint neck without eyes (the cameras fixed to the head): one joint held and the gaze turned by
    the other two in closed form, as a pan-tilt head (the first of them the "pan"). Held: the joint
    ``fixed_joints`` names, else the middle one (iCub's roll: no side tilt, the paper's virtual face),
    else, where the other two cannot turn the gaze in closed form (parallel axes: a pitch-yaw-pitch neck),
    the last, then the first."""
    if camera_frames is not None and len(camera_frames) != 1:
        raise ValueError(f"a neck without eyes has one camera; camera_frames names {len(camera_frames)}")
    chosen = [k for k in range(3) if neck[k] in (fixed_joints or {})]
    if len(chosen) > 1:
        raise ValueError(f"a 3-joint neck without eyes turns the gaze with two of its joints; fixed_joints holds "
                         f"{[neck[k] for k in chosen]}: hold one")
    errors: List[str] = []
    for k in chosen or [1, 2, 0]:
        held = dict(fixed_joints or {})
        at = float(held.setdefault(neck[k], 0.0))
        pair = tuple(n for i, n in enumerate(neck) if i != k)

        def build(base: Optional[str], up_: np.ndarray, pair: Tuple[str, ...] = pair,
                  held: Dict[str, float] = held) -> LoadedHead:
            return _build_pan_tilt(tree, pair[0], pair[1], base, camera_frames[0] if camera_frames else None,
                                   optical_axis, held, up_, max_optical_skew, name)
        try:
            loaded = _with_base(tree, pair[0], base_link, held, up, build)
        except ValueError as e:
            errors.append(f"with {neck[k]!r} held: {e}")
            continue
        why = ("as fixed_joints says" if chosen else "no side tilt: the virtual face the paper uses for iCub" if k == 1
               else "the other two would not turn the gaze in closed form")
        note = (f"a 3-joint neck without eyes ({', '.join(neck)}): {neck[k]!r} is held at {at:.6g} rad ({why}) and "
                f"the gaze is turned by {pair[0]!r} and {pair[1]!r} in closed form, as a pan-tilt head; hold "
                f"another with fixed_joints={{joint: angle}}" + (f" [tried first: {'; '.join(errors)}]" if errors else ""))
        return LoadedHead(loaded.head, replace(loaded.recognition, notes=(note,) + loaded.recognition.notes))
    raise ValueError(f"{tree.source}: a 3-joint neck without eyes ({', '.join(neck)}): no two of its joints turn the "
                     f"gaze in closed form with the third held: {'; '.join(errors)}")


#: Why a head with one joint is refused.
_ONE_JOINT = ("a single joint turns the camera about one axis only, so its gaze sweeps one cone and cannot reach a "
              "target off it; a gaze needs two joints (a pan and a tilt) or a 3-joint neck")


def _next_rotational(tree: _Tree, joint: str) -> Optional[str]:
    """The revolute joint just before `joint` on its chain (else the only one just after it) whose
    axis is not parallel to its axis at zero, or None."""
    def axis(j: str) -> np.ndarray:
        return tree.joint_pose(j, {})[:3, :3] @ tree.joints[j].axis
    rot = ("revolute", "continuous")
    before = [tree.joints[joint].parent] if tree.joints[joint].parent else []
    after = [n for n, j in tree.joints.items() if j.parent == joint and j.kind in rot]
    for cands in (before, after if len(after) == 1 else []):
        for c in cands:
            if tree.joints[c].kind in rot and np.linalg.norm(np.cross(axis(c), axis(joint))) > 1e-6:
                return c
    return None


def _moving_below(tree: _Tree, last: str, fixed_joints: Optional[Mapping[str, float]]) -> List[str]:
    """The joints that move (revolute or prismatic, not held by ``fixed_joints``) carried by the neck's
    last joint: eyes, or a camera joint. A neck with none is a neck without eyes; one with a single one
    and no eye pan a neck with a camera-tilt joint; otherwise its eyes are looked for."""
    held = set(fixed_joints or {})
    return [n for n in tree.joints if n != last and n not in held and last in tree.ancestors(n)]


def _camera_tilt(tree: _Tree, neck: Tuple[str, ...], tilt: str, base_link: Optional[str],
                 camera_frames: Optional[Sequence[str]], optical_axis: Any, fixed_joints: Optional[Mapping[str, float]],
                 up: np.ndarray, max_optical_skew: float, name: Optional[str]) -> LoadedHead:
    """A 3-joint neck with a camera-tilt joint (one joint below the neck, no eye pan): the gaze turned by
    the neck's last joint (its yaw) and the camera's tilt in closed form, as a pan-tilt head, the neck's
    first two joints held (``fixed_joints``, 0 by default). To turn it otherwise, name neck_joints=[a, b]
    and hold the rest."""
    if camera_frames is not None and len(camera_frames) != 1:
        raise ValueError(f"a neck with a camera-tilt joint has one camera; camera_frames names {len(camera_frames)}")
    held = dict(fixed_joints or {})
    for j in neck[:2]:
        held.setdefault(j, 0.0)

    def build(base: Optional[str], up_: np.ndarray) -> LoadedHead:
        return _build_pan_tilt(tree, neck[2], tilt, base, camera_frames[0] if camera_frames else None, optical_axis,
                               held, up_, max_optical_skew, name)
    loaded = _with_base(tree, neck[2], base_link, held, up, build)
    note = (f"a 3-joint neck ({', '.join(neck)}) with a camera-tilt joint ({tilt!r}) and no eye pan: the gaze is turned "
            f"by {neck[2]!r} and {tilt!r} in closed form, as a pan-tilt head; {neck[0]!r} and {neck[1]!r} are held at "
            f"{held[neck[0]]:.6g} and {held[neck[1]]:.6g} rad (fixed_joints; or name neck_joints=[a, b] and hold the rest)")
    return LoadedHead(loaded.head, replace(loaded.recognition, notes=(note,) + loaded.recognition.notes))


def _held_link(tree: _Tree, first: str, fixed_joints: Optional[Mapping[str, float]]) -> Optional[Tuple[str, str]]:
    """(the link after the last joint held away from zero above the head, that joint), or None."""
    held = {k: float(v) for k, v in (fixed_joints or {}).items()
            if isinstance(v, (int, float, np.floating)) and not isinstance(v, bool)}
    for j in tree.ancestors(tree.joints[first].parent):  # nearest the head first
        if held.get(j, 0.0) != 0.0 and tree.joints[j].child:
            return tree.joints[j].child, j
    return None


def _with_base(tree: _Tree, first: str, base_link: Optional[str], fixed_joints: Optional[Mapping[str, float]],
               up: np.ndarray, build: Callable[[Optional[str], np.ndarray], LoadedHead]) -> LoadedHead:
    """Build the head on the right base. Default: the root link, or (MJCF) the root body whose free
    joint is the moving base. If joints above the head are held away from zero and the head cannot
    be solved exactly on the root (a held torso tilts the neck against the root's vertical), it is
    built on the link after the last held joint, with ``up`` (the root's vertical) carried into that
    link at the upright posture (every joint at zero), and the recognition says so."""
    extra = list(tree.notes)
    floating = tree.base_of.get(first)
    if base_link is None and floating is not None:
        base_link = floating
        extra.append(f"base: {floating!r}, the floating base (its free joint is the robot's motion in the world): "
                     "targets and poses are in its frame")
    after = _held_link(tree, first, fixed_joints)
    try:
        loaded = build(base_link, up)
    except ValueError as e:
        if after is None or after[0] == base_link or base_link not in (None, floating):
            if after is not None and after[0] != base_link:
                raise ValueError(f"{e} (joint {after[1]!r} is held at {float(fixed_joints[after[1]]):.6g}: "  # type: ignore[index]
                                 f"try base_link={after[0]!r}, the link after it)") from None
            raise
        link, joint = after
        R0 = tree.frame_pose(link, {})[:3, :3]
        if base_link is not None:
            R0 = tree.frame_pose(base_link, {})[:3, :3].T @ R0
        up_link = R0.T @ up
        try:
            loaded = build(link, up_link)
        except ValueError as e2:
            raise ValueError(f"{e} (joint {joint!r} is held at {float(fixed_joints[joint]):.6g}; on "  # type: ignore[index]
                             f"base_link={link!r}, the link after it, the head is refused too: {e2})") from None
        root = base_link or tree.root
        why = str(e).split("cannot solve this chain: ", 1)[-1].split("invalid head model: ", 1)[-1]
        extra.append(f"base: {link!r}, the link after the held joint {joint!r} (= {float(fixed_joints[joint]):.6g}): "  # type: ignore[index]
                     f"on {root!r} the held posture tilts the head ({why}); targets and poses are in {link!r}'s frame, "
                     f"and up there is {(np.round(up_link, 9) + 0.0).tolist()} ({root!r}'s vertical at the upright posture, "
                     "every joint at 0)")
    if extra:
        loaded = LoadedHead(loaded.head, replace(loaded.recognition, notes=tuple(extra) + loaded.recognition.notes))
    return loaded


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
        base_link: the link poses are expressed in (default: the root link; with joints above the
            head held away from zero where the root cannot take the head, the link after the last
            held joint, said in the recognition's notes).
        neck_joints: 2 names (pan, tilt) or 3 (pitch, roll, yaw); default: recognised by name.
        eye_joints: (tilt, pan) for one eye or (tilt, right pan, left pan); default: recognised.
        camera_frames: one frame per eye (or the pan-tilt camera); default: among the frames carried
            by the last joint, a colour (rgb) optical frame, then another camera optical frame, then
            a camera frame; IMU, depth and infrared frames only if nothing else; else the eye link.
            The recognition lists the candidates and why the first won.
        optical_axis: ``"+x"`` ... ``"-z"`` or a 3-vector in the camera frame, or one per eye;
            default: +z for ROS optical frames, else the frame axis pointing forward at zero.
        fixed_joints: angles [rad] (or positions [m]) at which other joints are held (default 0).
        up: the vertical in the base frame (default +z; given in the root's frame when the base is
            chosen after held joints).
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
    Links are MuJoCo bodies (the base defaults to ``world``, or to the root body whose ``<freejoint/>``
    is the floating base: that joint is read as the robot's motion in the world, not a head joint);
    cameras and sites are frames too. A ``<camera>`` the file declares on the head is the camera
    (before any optical or camera-named frame); a MuJoCo camera looks along its -z axis (y up in
    the image), which is the default optical axis of camera frames."""
    tree = _read_mjcf(path)
    return _load(tree, base_link, neck_joints, eye_joints, camera_frames, optical_axis, fixed_joints, **options)


def from_mjcf(path: PathLike, base_link: Optional[str] = None, neck_joints: Optional[Sequence[str]] = None,
              eye_joints: Optional[Sequence[str]] = None, camera_frames: Optional[Sequence[str]] = None,
              optical_axis: Any = None, fixed_joints: Optional[Mapping[str, float]] = None, **options: Any) -> Any:
    """A gazectl head from an MJCF file (MuJoCo's parser); as :func:`from_urdf`."""
    return load_mjcf(path, base_link, neck_joints, eye_joints, camera_frames, optical_axis, fixed_joints,
                     **options).head




ROBOT_SUFFIXES = (".urdf", ".xml", ".mjcf")


def load_robot_config(path: PathLike) -> Tuple[LoadedHead, Any]:
    """(the head a head config describes, the config: a
    :class:`gazectl.descriptions.robot_config.RobotConfig`): its robot file read with its choices
    and its limit overrides."""
    from .robot_config import read_robot_config

    cfg = read_robot_config(path)
    try:
        if not cfg.path.is_file():
            raise ValueError(f"the robot file {cfg.file!r} does not exist (looked for {cfg.path}); [robot] file is "
                             f"relative to the config's folder")
        tree = _read_urdf(cfg.path) if cfg.path.suffix.lower() == ".urdf" else _read_mjcf(cfg.path)
        cfg.apply_limits(tree)
        kw = cfg.loader_args()
        return _load(tree, kw.pop("base_link", None), kw.pop("neck_joints", None), kw.pop("eye_joints", None),
                     kw.pop("camera_frames", None), kw.pop("optical_axis", None), kw.pop("fixed_joints", None),
                     **kw), cfg
    except ValueError as e:
        raise ValueError(f"{path}: {e}") from None


def is_robot_file(spec: Any) -> bool:
    """True for a path ending in .urdf, .xml or .mjcf, or a head config (a .toml whose ``[robot]``
    table names the robot file, as ``gazectl adopt`` writes it)."""
    from .robot_config import is_robot_config

    return isinstance(spec, str) and (Path(spec).suffix.lower() in ROBOT_SUFFIXES or is_robot_config(spec))


def load_robot_file(spec: str, eye: str) -> Any:
    """The LoadedHead of a URDF (or MJCF, by its .xml/.mjcf suffix) file, one eye; of a head config
    (.toml), the head it describes (its own eye)."""
    if Path(spec).suffix.lower() == ".toml":
        return load_robot_config(spec)[0]
    loader = load_urdf if Path(spec).suffix.lower() == ".urdf" else load_mjcf
    return loader(spec, eye=eye)
