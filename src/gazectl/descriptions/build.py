"""Building a head from the chain chosen in a robot file: a pan-tilt head, or a neck with one or
two eyes, with the conditions of the closed forms measured and checked."""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any, List, Mapping, Optional, Sequence

import numpy as np

from .. import _core
from ..heads.model import JOINT_NAMES, HeadModel
from ..heads.pan_tilt import make_pan_tilt
from ..heads.stereo import StereoHead
from ..heads.base import angle_between
from .chains import _base_pose, _camera_default, _camera_frame, _check_chain, _closest_points, _cond_deg, _cond_mm, _forward, _frame_with_z, _held_angles, _limits, _line_distance, _optical_axis, _perp_dev_deg, _raise_violated
from .recognition import Condition, LoadedHead, Recognition, _EXACT_RAD, _FACE_FRAME
from .tree import _Tree, _inv


def _core_refusal(source: str, chain: Sequence[str], roles: Sequence[str], e: Exception) -> ValueError:
    """The C++ core's refusal, with the file's joint names put beside gazectl's indices and roles."""
    msg = str(e)
    for i, (name, role) in enumerate(zip(chain, roles)):
        msg = msg.replace(f"joints[{i}] ({role})", f"joints[{i}] ({role}: {name!r} in the file)")
    legend = ", ".join(f"joints[{i}] = {n!r}" for i, n in enumerate(chain))
    return ValueError(f"{source}: {msg} [{legend}]")


# ---- pan-tilt heads ----------------------------------------------------------------------------
def _build_pan_tilt(tree: _Tree, pan: str, tilt: str, base: Optional[str], camera: Optional[str],
                    optical_axis: Any, fixed_joints: Optional[Mapping[str, float]], up: np.ndarray,
                    max_optical_skew: float, name: Optional[str]) -> LoadedHead:
    _check_chain(tree, [pan, tilt])
    held = _held_angles(tree, fixed_joints, (pan, tilt))
    q = dict(held)
    q[pan] = q[tilt] = 0.0
    base_name, T_wb = _base_pose(tree, base, q)
    if pan in tree.ancestors(tree.frames[base_name].joint):
        raise ValueError(f"{tree.source}: base_link {base_name!r} moves with the head; choose a link before {pan!r}")
    cam, cands = (_camera_frame(tree, camera, tilt, "pan-tilt"), (f"{camera}: given (camera_frames)",)) \
        if camera is not None else _camera_default(tree, tilt)
    Wb = _inv(T_wb)
    T_pan = tree.joint_pose(pan, q)  # pan joint frame at pan = 0 (= its link frame)
    T_tilt = tree.joint_pose(tilt, q)
    T_cam = tree.frame_pose(cam, q)
    placements = np.stack([Wb @ T_pan, _inv(T_pan) @ T_tilt])
    T_tilt_cam = _inv(T_tilt) @ T_cam
    # the lateral axis is the more horizontal of the two (the tilt's on a pan-tilt head; the first
    # joint's when it is the one that pitches, as on a 3-joint neck without eyes held at its roll)
    def _vertical(j: str) -> float:
        a = (Wb @ tree.joint_pose(j, q))[:3, :3] @ tree.joints[j].axis
        return abs(float(a @ up)) / float(np.linalg.norm(a))
    lateral = pan if _vertical(pan) < _vertical(tilt) - 1e-9 else tilt
    fwd = _forward(tree, q, Wb, pan, lateral, (Wb @ T_cam)[:3, 3], up)
    axis, axis_note = _optical_axis(optical_axis, cam, Wb @ T_cam, fwd, tree.frames[cam].kind)
    notes: List[str] = []
    inner = [j for j in tree.ancestors(tree.frames[cam].joint) if j not in (pan, tilt)
             and pan in tree.ancestors(j) and tree.joints[j].kind in ("revolute", "continuous", "prismatic")]
    if inner:  # a neck of more joints (e.g. Romeo's NeckYaw, NeckPitch, HeadPitch, HeadRoll)
        notes.append(f"the head's chain from {pan!r} to the camera also has {', '.join(repr(j) for j in reversed(inner))}, "
                     f"held at {', '.join(f'{held[j]:.6g}' for j in reversed(inner))}: the gaze is turned by {pan!r} "
                     f"and {tilt!r} only; to aim with others, name them with neck_joints=[pan, tilt] and hold the "
                     f"rest with fixed_joints={{joint: angle}}")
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
                  if max_optical_skew > _EXACT_RAD else "", tol, (tilt, cam)),
        Condition("angle between the pan and tilt axes", math.degrees(min(angle_between(jp.axis, u), angle_between(jp.axis, -u))), "deg",
                  0.0, angle_between(jp.axis, u) > 1e-6 and angle_between(jp.axis, -u) > 1e-6, "", (pan, tilt)),
        Condition("distance between the pan and tilt axes", _line_distance(np.zeros(3), jp.axis, placements[1][:3, 3], u) * 1e3,
                  "mm", math.inf, True, "", (pan, tilt)),
    )
    _raise_violated(tree.source, "pan-tilt head", conditions)
    try:
        head = make_pan_tilt(
            placements, np.stack([jp.axis, jt.axis]), [lim[0][0], lim[1][0]], [lim[0][1], lim[1][1]], T_tilt_cam,
            optical_axis=axis, velocity_limit=[lim[0][2], lim[1][2]], effort_limit=[lim[0][3], lim[1][3]],
            masses=[jp.mass, jt.mass], coms=np.stack([jp.com, jt.com]), inertias=np.stack([jp.inertia, jt.inertia]),
            joint_names=(pan, tilt), max_optical_skew=max(float(max_optical_skew), _EXACT_RAD), up=up,
            name=name or Path(tree.source).stem,
            provenance=f"{Path(tree.source).name}: joints {pan!r}, {tilt!r}, camera {cam!r}, base {base_name!r}",
        )
    except ValueError as e:
        raise _core_refusal(tree.source, (pan, tilt), ("pan", "tilt"), e) from None
    c = head.conditions
    conditions = conditions + (
        Condition("distance from the tilt axis to the optical line (targets nearer the tilt axis are too close)",
                  c.line_offset * 1e3, "mm", math.inf, True, "", (tilt, cam)),
    )
    rec = Recognition(tree.source, "pan_tilt", base_name, (pan, tilt), (), (cam,), (axis_note,), held, conditions,
                      tuple(notes), (cands,))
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
    chosen = [
        (_camera_frame(tree, c, p, sides[i]), (f"{c}: given (camera_frames)",)) if c is not None
        else _camera_default(tree, p, hint=sides[i][0])
        for i, (c, p) in enumerate(zip(cams, pans))
    ]
    cam_names = [c for c, _ in chosen]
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
        a, note = _optical_axis(spec, c, T_cams[i], fwd, tree.frames[c].kind)
        fwd_axes.append(a)
        axis_notes.append(note)
    conditions: List[Condition] = []
    conditions.append(Condition("angle between the neck pitch and roll axes",
                                math.degrees(min(angle_between(w[0], w[1]), angle_between(w[0], -w[1]))), "deg", 0.0,
                                angle_between(w[0], w[1]) > 1e-6 and angle_between(w[0], -w[1]) > 1e-6, "", (neck[0], neck[1])))
    conditions.append(_cond_mm("neck roll and yaw axes intersect", _line_distance(Tn[1][:3, 3], w[1], Tn[2][:3, 3], w[2]),
                               elements=(neck[1], neck[2])))
    conditions.append(_cond_deg("neck-yaw axis not horizontal at zero (deviation from vertical)", math.degrees(angle_between(w[2], up if w[2] @ up > 0 else -up)),
                                "", math.radians(89.9), (neck[2],)))
    eu = T_tilt[:3, :3] @ tree.joints[tilt].axis
    centres, opt = [], []
    for i, p in enumerate(pans):
        ew = T_pans[i][:3, :3] @ tree.joints[p].axis
        side = sides[i]
        conditions.append(_cond_mm(f"{side} eye: tilt and pan axes intersect (the eye centre)",
                                   _line_distance(T_tilt[:3, 3], eu, T_pans[i][:3, 3], ew), elements=(tilt, p)))
        a, b = _closest_points(T_tilt[:3, 3], eu, T_pans[i][:3, 3], ew)
        c0 = 0.5 * (a + b)
        centres.append(c0)
        conditions.append(_cond_mm(f"{side} eye: camera origin at the eye centre", float(np.linalg.norm(T_cams[i][:3, 3] - c0)),
                                   elements=(cam_names[i], tilt, p)))
        ef = T_cams[i][:3, :3] @ fwd_axes[i]
        opt.append(ef)
        conditions.append(_cond_deg(f"{side} eye: tilt axis perpendicular to pan axis", _perp_dev_deg(eu, ew), elements=(tilt, p)))
        conditions.append(_cond_deg(f"{side} eye: optical axis perpendicular to the tilt axis", _perp_dev_deg(eu, ef),
                                    elements=(cam_names[i], tilt)))
        conditions.append(_cond_deg(f"{side} eye: optical axis perpendicular to the pan axis at zero", _perp_dev_deg(ew, ef),
                                    elements=(cam_names[i], p)))
    if len(pans) == 2:
        conditions.append(_cond_mm("both eye centres on the common tilt axis",
                                   max(float(np.linalg.norm(np.cross(c - T_tilt[:3, 3], eu))) for c in centres),
                                   elements=(tilt, pans[0], pans[1])))
        ew0 = T_pans[0][:3, :3] @ tree.joints[pans[0]].axis
        ew1 = T_pans[1][:3, :3] @ tree.joints[pans[1]].axis
        conditions.append(_cond_deg("both eyes: the same pan axis and optical axis at zero",
                                    max(math.degrees(angle_between(ew0, ew1)), math.degrees(angle_between(opt[0], opt[1]))),
                                    elements=(pans[0], pans[1], cam_names[0], cam_names[1])))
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
        turned = math.degrees(angle_between(np.mean(opt, axis=0) / np.linalg.norm(np.mean(opt, axis=0)), z))
        what = "their mid-point" if len(pans) == 2 else "the eye centre"
        face_note = (f"face frame built from the eyes: {what} moved {abs(moved) * 1e3:.3g} mm onto the "
                     f"yaw-axis plane, the face direction turned {turned:.3g} deg to be perpendicular to the yaw axis")
    notes.append(face_note)
    side_tilt = math.asin(min(1.0, abs(float(T_face[:3, 0] @ up))))
    conditions.append(_cond_deg("the face has no side tilt at zero (its lateral axis horizontal)", math.degrees(side_tilt),
                                elements=(face_name or "the face frame built from the eyes", neck[2])))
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
        try:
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
                np.ascontiguousarray(np.array([j.armature for j in js], dtype=np.float64)),
            )
        except ValueError as e:
            raise _core_refusal(tree.source, chain, JOINT_NAMES, e) from None
        models.append(HeadModel(core, joint_names=chain))
    if len(models) == 1:
        head: Any = models[0]
        kind = "head"
    else:
        right, left = (models[0], models[1]) if sides[0] == "right" else (models[1], models[0])
        rl, ll = right.joint(4), left.joint(4)
        v_lo, v_hi = max(rl["lower"], ll["lower"]), min(rl["upper"], ll["upper"])
        g_hi = min(ll["upper"] - rl["lower"], rl["upper"] - rl["lower"], ll["upper"] - ll["lower"])
        if vergence_max is not None:
            g_hi = min(g_hi, float(vergence_max))
        notes.append(f"stereo: version within [{math.degrees(v_lo):.4g}, {math.degrees(v_hi):.4g}] deg (both pans' "
                     f"common range), vergence within [0, {math.degrees(g_hi):.4g}] deg")
        try:
            r_pan, l_pan = (pans[0], pans[1]) if sides[0] == "right" else (pans[1], pans[0])
            head = StereoHead(_core.make_stereo(right._core, left._core, v_lo, v_hi, 0.0, g_hi),
                              motor_names=tuple(neck) + (tilt, r_pan, l_pan))
        except ValueError as e:
            r_chain = list(neck) + [tilt, pans[0] if sides[0] == "right" else pans[1]]
            l_chain = list(neck) + [tilt, pans[1] if sides[0] == "right" else pans[0]]
            raise _core_refusal(tree.source, l_chain, JOINT_NAMES, ValueError(str(e).replace("left.joints[4] (eye_pan)",
                                f"left.joints[4] (eye_pan: {l_chain[4]!r} in the file, the right's {r_chain[4]!r})"))) from None
        kind = "stereo"
    rec = Recognition(tree.source, kind, base_name, tuple(neck), (tilt,) + tuple(pans), tuple(cam_names),
                      tuple(axis_notes), held, tuple(conditions), tuple(notes), tuple(c for _, c in chosen))
    return LoadedHead(head, rec)


