"""More head shapes from robot files (issue 21, item 2): a 3-joint neck without eyes, and a head
with one joint.

* A 3-joint neck whose cameras are fixed to the head (iCub's published file with its eye joints made
  fixed, as icub-models' own iCub files have them): it loads as a head with the middle joint held (no
  side tilt: the virtual face the paper uses for iCub's roll), the gaze turned by the other two in
  closed form, and the recognition says so. On seeded random targets the solved joint angles, put
  into Pinocchio's FK of the file itself (the roll at its held angle), send the camera's optical axis
  through the target within 1e-9 rad: with the roll at 0 and held at 0.1 rad. The camera is the eye's
  frame, not the head's IMU.
* Valkyrie's neck structure (pitch, yaw, pitch) without eyes, on seeded random heads: the middle
  joint cannot be the one held (two parallel pitches would be left), so the last is, said in the notes;
  exact by the file's FK.
* A 4-joint neck: the user chooses the two joints that turn the gaze and holds the others; exact by
  the file's FK; four named joints and a held angle that breaks the closed form are refused clearly.
* A head with one joint is refused with what a gaze needs and what to do.
* A 3-joint neck with a camera-tilt joint and no eye pan: the neck's yaw and the camera's tilt turn the gaze
  in closed form, the pitch and roll held; exact by the file's FK on seeded random heads.
* A one-eye head from a file carries the file's joint names, gazectl's roles as aliases.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Tuple

import numpy as np
import pinocchio as pin
import pytest

import gazectl
from gazectl import Status

from helpers import targets_ahead

TOL = 1e-9
ICUB = Path(__file__).resolve().parent.parent / "data" / "robots" / "icub_visuomanip" / "icub_visuomanip.urdf"
EYE_JOINTS = ("eyes_tilt", "r_eye_pan_joint", "l_eye_pan_joint")


def _no_eyes(tmp_path: Path) -> Path:
    text = ICUB.read_text()
    for j in EYE_JOINTS:
        text, n = re.subn(rf'<joint name="{j}" type="revolute">', f'<joint name="{j}" type="fixed">', text)
        assert n == 1, j
    p = tmp_path / "icub_no_eyes.urdf"
    p.write_text(text)
    return p


@pytest.mark.parametrize("roll", [0.0, 0.1])
def test_a_3_joint_neck_without_eyes_solves_exactly_by_the_files_own_fk(tmp_path, roll, cases_scale):
    from conftest import scaled

    path = _no_eyes(tmp_path)
    loaded = gazectl.load_urdf(path, fixed_joints=None if roll == 0.0 else {"neck_roll": roll})
    head, rec = loaded.head, loaded.recognition
    assert isinstance(head, gazectl.PanTiltHead)
    assert rec.neck_joints == ("neck_pitch", "neck_yaw") and rec.held["neck_roll"] == roll
    assert any("3-joint neck without eyes" in n and "'neck_roll' is held at" in n for n in rec.notes), rec.notes
    cam = rec.camera_frames[0]
    assert cam in ("r_eye", "l_eye"), rec.camera_candidates  # an eye's frame, not head_imu_0
    assert rec.optical_axes[0].startswith(f"{cam}: +z"), rec.optical_axes

    n = scaled(1000, cases_scale)
    worst, solved = _check_by_fk(path, head, rec, lambda q: {"neck_pitch": q[0], "neck_roll": roll, "neck_yaw": q[1]},
                                 n, int(roll * 100) + 5, camera=cam, axis=2, share=0.5, checked=400)
    print(f"\n  iCub without eyes, roll held at {roll}: {solved} of {n} targets solved, worst axis error by the "
          f"file's FK {worst:.2e} rad")
    assert worst <= TOL, worst


def test_a_head_with_one_joint_is_refused_with_what_a_gaze_needs(tmp_path):
    urdf = """<robot name="one"><link name="base"/><link name="head"/><link name="camera_link"/>
      <joint name="head_pan" type="revolute"><parent link="base"/><child link="head"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="cam" type="fixed"><parent link="head"/><child link="camera_link"/>
        <origin xyz="0.05 0 0.1"/></joint></robot>"""
    p = tmp_path / "one.urdf"
    p.write_text(urdf)
    with pytest.raises(ValueError, match=r"one joint .*turns the camera about one axis.*two joints"):
        gazectl.load_urdf(p)
    with pytest.raises(ValueError, match=r"neck_joints must name 2 .* got 1.*one axis"):
        gazectl.load_urdf(p, neck_joints=["head_pan"])


def _neck_urdf(rng, axes, names) -> str:
    """A neck of len(axes) revolute joints (axes "x"/"y"/"z", seeded random offsets of a few cm between
    them) carrying a camera frame looking along +x, without eyes."""
    vec = {"x": "1 0 0", "y": "0 1 0", "z": "0 0 1"}
    inertial = ('<inertial><mass value="0.2"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" '
                'iyz="0"/></inertial>')
    links = ['<link name="base_link">' + inertial + '</link>']
    joints = []
    parent = "base_link"
    for i, (a, n) in enumerate(zip(axes, names)):
        child = f"link_{i}"
        off = rng.uniform(-0.02, 0.02, 3) + np.array([0.0, 0.0, 0.05 if i else 0.3])
        links.append(f'<link name="{child}">{inertial}</link>')
        joints.append(f'<joint name="{n}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
                      f'<origin xyz="{off[0]:.6f} {off[1]:.6f} {off[2]:.6f}"/><axis xyz="{vec[a]}"/>'
                      f'<limit lower="-0.8" upper="0.8" effort="5" velocity="3"/></joint>')
        parent = child
    cam = rng.uniform(-0.01, 0.01, 3) + np.array([0.08, 0.0, 0.06])
    links.append('<link name="camera_link"/>')
    joints.append(f'<joint name="camera_joint" type="fixed"><parent link="{parent}"/><child link="camera_link"/>'
                  f'<origin xyz="{cam[0]:.6f} {cam[1]:.6f} {cam[2]:.6f}"/></joint>')
    return '<robot name="neck">' + "".join(links) + "".join(joints) + "</robot>"


def _check_by_fk(path: Path, head, rec, angles_of, n: int, seed: int, camera: str = "camera_link", axis: int = 0,
                 share: float = 0.3, checked: int = 300) -> Tuple[float, int]:
    """(the worst angle [rad] between the camera's optical axis (column ``axis`` of frame ``camera``, in
    the recognition's base frame) and the target by Pinocchio's FK of the file over the first ``checked``
    solved of n seeded targets, how many were solved); asserts at least ``share`` of them are."""
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    T = targets_ahead(head, n, seed)
    r = head.solve_batch(T)
    ok = np.flatnonzero(r.status == Status.OK)
    assert len(ok) > share * n, np.unique(r.status, return_counts=True)
    worst = 0.0
    for i in ok[:checked]:
        q = pin.neutral(model)
        for name, v in angles_of(r.q[i]).items():
            q[model.joints[model.getJointId(name)].idx_q] = v
        pin.framesForwardKinematics(model, data, q)
        M = data.oMf[model.getFrameId(camera)]
        if rec.base not in ("world", model.frames[0].name):
            M = data.oMf[model.getFrameId(rec.base)].inverse() * M
        H = M.homogeneous
        v = T[i] - H[:3, 3]
        worst = max(worst, math.atan2(float(np.linalg.norm(np.cross(H[:3, axis], v))), float(H[:3, axis] @ v)))
    return worst, len(ok)


@pytest.mark.parametrize("seed", range(4))
def test_a_pitch_yaw_pitch_neck_without_eyes_holds_a_pitch(tmp_path, seed):
    """Valkyrie's neck structure (lower pitch, yaw, upper pitch) on seeded random heads: holding the
    middle joint would leave two parallel pitches, so the last is held; exact by the file's FK."""
    rng = np.random.default_rng(seed)
    names = ("lower_neck_pitch", "neck_yaw_joint", "upper_neck_pitch")
    path = tmp_path / "pyp.urdf"
    path.write_text(_neck_urdf(rng, "yzy", names))
    loaded = gazectl.load_urdf(path, neck_joints=list(names), camera_frames=["camera_link"], optical_axis="+x")
    head, rec = loaded.head, loaded.recognition
    assert isinstance(head, gazectl.PanTiltHead) and rec.neck_joints == names[:2]
    note = next(n for n in rec.notes if "3-joint neck without eyes" in n)
    assert "'upper_neck_pitch' is held at 0 rad (the other two would not turn the gaze in closed form)" in note
    assert "with 'neck_yaw_joint' held" in note  # what was tried first, and why it failed
    worst, _ = _check_by_fk(path, head, rec, lambda q: {names[0]: q[0], names[1]: q[1]}, 600, seed)
    assert worst <= TOL, worst


@pytest.mark.parametrize("seed", range(3))
def test_a_4_joint_neck_turns_the_gaze_with_the_joints_chosen(tmp_path, seed):
    """A 4-joint neck (pitch, roll, yaw, upper pitch) without eyes: the user chooses the two joints that
    turn the gaze (neck_joints) and holds the others (fixed_joints, the roll away from zero); exact by
    the file's FK at the held angles. Naming four joints is refused with what to do; an upper pitch
    held where it tips the camera out of the closed form's plane is refused with the amount."""
    rng = np.random.default_rng(10 + seed)
    names = ("neck_pitch_a", "neck_roll_a", "neck_yaw_a", "head_pitch_a")
    path = tmp_path / "four.urdf"
    path.write_text(_neck_urdf(rng, "yxzy", names))
    held = {"neck_roll_a": 0.05, "head_pitch_a": 0.0}
    loaded = gazectl.load_urdf(path, neck_joints=["neck_pitch_a", "neck_yaw_a"], fixed_joints=held,
                               camera_frames=["camera_link"], optical_axis="+x")
    worst, _ = _check_by_fk(path, loaded.head, loaded.recognition,
                         lambda q: {"neck_pitch_a": q[0], "neck_yaw_a": q[1], **held}, 600, seed)
    assert worst <= TOL, worst
    with pytest.raises(ValueError, match=r"neck_joints must name 2 .* or 3 .* got 4"):
        gazectl.load_urdf(path, neck_joints=list(names))
    # the upper pitch held at -0.1 rad tips the camera out of the plane the closed form needs: refused by how much
    with pytest.raises(ValueError, match=r"optical axis perpendicular to the tilt axis \('neck_yaw_a', 'camera_link'\): "
                                         r"off by 5.73 deg = 0.1 rad; allowed 1e-9 rad"):
        gazectl.load_urdf(path, neck_joints=["neck_pitch_a", "neck_yaw_a"], fixed_joints={**held, "head_pitch_a": -0.1},
                          camera_frames=["camera_link"], optical_axis="+x")


def test_a_file_head_carries_the_files_joint_names_with_the_roles_as_aliases():
    """iCub's file, one eye: the head's joint names are the file's, its roles gazectl's; a joint is found
    by either (the same joint); a controller's motors and a run's columns follow; a copy with changes keeps
    them; names that clash with another joint's role, or too few, are refused."""
    from gazectl.heads.model import with_changes
    from gazectl.sim import SimConfig, simulate

    head = gazectl.load_urdf(ICUB, eye="right").head
    names = ("neck_pitch", "neck_roll", "neck_yaw", "eyes_tilt", "r_eye_pan_joint")
    assert head.joint_names == names and head.roles == gazectl.JOINT_NAMES
    for k, (n, role) in enumerate(zip(names, gazectl.JOINT_NAMES)):
        a, b, c = head.joint(n), head.joint(role), head.joint(k)
        assert a["name"] == b["name"] == c["name"] == n and a["role"] == role
        np.testing.assert_array_equal(a["placement"], b["placement"])
    with pytest.raises(ValueError, match="one of .*'eyes_tilt'.* or a role"):
        head.joint("l_eye_pan_joint")
    assert gazectl.GazeController(head, gazectl.ControllerConfig.tuned(), 1000.0).motor_names == names
    r = simulate(head, head.fk(np.zeros(5))["eye"][:3, 3] + [-1.0, 0.1, 0.1], gazectl.ControllerConfig.paper(),
                 SimConfig(duration=0.01))
    assert r.joint_names == names
    assert with_changes(head, head_radius=0.08).joint_names == names
    assert gazectl.icub().joint_names == gazectl.JOINT_NAMES  # built-in heads: the roles
    core = head._core
    with pytest.raises(ValueError, match="roles of other joints"):
        gazectl.HeadModel(core, joint_names=("eye_pan", "b", "c", "d", "e"))
    with pytest.raises(ValueError, match="5 different non-empty names"):
        gazectl.HeadModel(core, joint_names=("a", "b"))


@pytest.mark.parametrize("seed", range(4))
def test_a_3_joint_neck_with_a_camera_tilt_joint(tmp_path, seed):
    """A 3-joint neck (pitch, roll, yaw) carrying a camera-tilt joint and no eye pan, seeded random heads,
    loaded as they are: the gaze is turned by the neck's yaw and the camera's tilt in closed form, the
    pitch and roll held (here the pitch at 0.1 rad on odd seeds), said in the notes; exact by the file's
    FK. Held too (fixed_joints), the camera tilt leaves a neck without eyes."""
    rng = np.random.default_rng(20 + seed)
    names = ("neck_pitch", "neck_roll", "neck_yaw", "camera_tilt_joint")
    path = tmp_path / "camtilt.urdf"
    path.write_text(_neck_urdf(rng, "yxzy", names))
    pitch = 0.1 if seed % 2 else 0.0
    loaded = gazectl.load_urdf(path, camera_frames=["camera_link"], optical_axis="+x",
                               fixed_joints={"neck_pitch": pitch} if pitch else None)
    head, rec = loaded.head, loaded.recognition
    assert isinstance(head, gazectl.PanTiltHead) and rec.neck_joints == ("neck_yaw", "camera_tilt_joint")
    assert any("camera-tilt joint ('camera_tilt_joint')" in n for n in rec.notes), rec.notes
    worst, _ = _check_by_fk(path, head, rec, lambda q: {"neck_yaw": q[0], "camera_tilt_joint": q[1],
                                                     "neck_pitch": pitch}, 600, seed)
    assert worst <= TOL, worst
    held = gazectl.load_urdf(path, camera_frames=["camera_link"], optical_axis="+x",
                             fixed_joints={"camera_tilt_joint": 0.0})
    assert held.recognition.neck_joints == ("neck_pitch", "neck_yaw")  # no eyes: the roll held


def test_a_stereo_file_head_names_its_motors_as_the_file_does():
    """iCub's file, both eyes: the 6 motors carry the file's names (the controller's motors follow),
    the control coordinates stay version/vergence, each eye's head carries its own pan's name, and the
    built-in stereo head keeps the roles; clashing or too few names are refused."""
    head = gazectl.load_urdf(ICUB).head
    names = ("neck_pitch", "neck_roll", "neck_yaw", "eyes_tilt", "r_eye_pan_joint", "l_eye_pan_joint")
    assert isinstance(head, gazectl.StereoHead) and head.motor_names == names
    assert head.joint_names == gazectl.icub_stereo().joint_names  # control coordinates: version, vergence
    assert head.right.joint_names == names[:5] and head.left.joint_names == names[:4] + names[5:]
    assert gazectl.GazeController(head, gazectl.ControllerConfig.tuned(), 1000.0).motor_names == names
    assert gazectl.icub_stereo().motor_names == gazectl.icub_stereo().shape.motors
    with pytest.raises(ValueError, match="roles of other motors"):
        gazectl.StereoHead(head._core, motor_names=("eye_pan_left", "b", "c", "d", "e", "f"))
    with pytest.raises(ValueError, match="6 different non-empty names"):
        gazectl.StereoHead(head._core, motor_names=("a",) * 6)
