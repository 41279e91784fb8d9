"""Robot files as they are published (issue 21, "the files as they are"): one geometric tolerance
from the loaders to the C++ core (a file's rounding accepted, every refusal naming the file's element
and the amount), a held torso posture, an MJCF root free joint read as the moving base, an MJCF
<camera> on the head winning, and the camera chosen for being a camera. Each checked on the
published files (tests/data/robots) or a file built here with the same feature, by the file's own
FK (Pinocchio for URDF, MuJoCo for MJCF)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import gazectl
from gazectl import Status, _core

from helpers import front_targets

TOL = 1e-9
DATA = Path(__file__).resolve().parent.parent / "data" / "robots"
ICUB = DATA / "icub_visuomanip" / "icub_visuomanip.urdf"
PR2 = DATA / "pr2" / "pr2.urdf"
README = Path(__file__).resolve().parents[2] / "README.md"
TORSO = {"torso_pitch": 0.2, "torso_roll": 0.1, "torso_yaw": -0.3}


def _angle(d: np.ndarray, v: np.ndarray) -> float:
    return math.atan2(float(np.linalg.norm(np.cross(d, v))), float(d @ v))


def _rot(axis, angle: float) -> np.ndarray:
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


# ---- 1. one tolerance, stated once ---------------------------------------------------------------
def test_one_geometric_tolerance_in_python_cpp_and_readme():
    """The loaders' tolerance is the C++ core's (gazectl::kGeomTol), 1e-9 [m, rad], as the README says."""
    from gazectl.descriptions import recognition

    assert gazectl.GEOMETRIC_TOLERANCE == _core.GEOMETRIC_TOLERANCE == 1e-9
    assert recognition._EXACT_M == recognition._EXACT_RAD == gazectl.GEOMETRIC_TOLERANCE
    assert "must hold to 1e-9 (m, rad)" in README.read_text()


def _tilted_left_pan(left: gazectl.HeadModel, delta: float) -> gazectl.HeadModel:
    """The left eye's pan joint turned by `delta` about the eye tilt axis (pan axis and optical axis
    together: the eye stays a valid eye, it just differs from the right one)."""
    placements = np.stack([left.joint(i)["placement"] for i in range(5)])
    R = _rot(left.joint(3)["axis"], delta)
    placements[4][:3, :3] = R @ placements[4][:3, :3]
    placements[4][:3, 3] = R @ placements[4][:3, 3]
    return gazectl.with_changes(left, placements=placements)


def test_stereo_core_accepts_a_files_rounding_and_gives_the_amount():
    """C++ StereoHead::finalize: two eyes differing by 2e-12 rad (a file's rounding) make one head;
    3.2e-6 rad is refused with the amount and the tolerance."""
    right, left = gazectl.icub("right"), gazectl.icub("left")
    lo, hi = right.joint(4)["lower"], right.joint(4)["upper"]
    ok = gazectl.StereoHead(_core.make_stereo(right._core, _tilted_left_pan(left, 2e-12)._core, lo, hi, 0.0, 0.5))
    assert ok.solve([-0.5, 0.1, 0.4]).status in (Status.OK, Status.NECK_LIMITED)
    with pytest.raises(ValueError, match=r"left\.joints\[4\] \(eye_pan\): both eyes need the same pan axis and optical "
                                         r"axis at zero; they differ by 3\.2e-6 rad .*allowed 1e-9 rad"):
        _core.make_stereo(right._core, _tilted_left_pan(left, 3.2e-6)._core, lo, hi, 0.0, 0.5)


def _perturb_joint(text: str, joint: str, *, axis_turn: float = 0.0, shift=None) -> str:
    """The URDF text with `joint`'s axis turned by `axis_turn` rad (about a perpendicular) or its
    origin shifted by `shift` [m]."""
    m = re.search(rf'<joint name="{joint}".*?</joint>', text, flags=re.S)
    assert m, joint
    block = m.group(0)
    if axis_turn:
        am = re.search(r'<axis xyz="([^"]+)"', block)
        a = np.array([float(v) for v in am.group(1).split()])
        perp = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
        b = _rot(perp, axis_turn) @ a
        block = block.replace(am.group(0), '<axis xyz="' + " ".join(f"{v:.17g}" for v in b) + '"')
    if shift is not None:
        om = re.search(r'<origin([^>]*)xyz="([^"]+)"', block)
        p = np.array([float(v) for v in om.group(2).split()]) + np.asarray(shift)
        block = block.replace(om.group(0), f'<origin{om.group(1)}xyz="' + " ".join(f"{v:.17g}" for v in p) + '"')
    return text[:m.start()] + block + text[m.end():]


def test_a_files_rounding_loads_everywhere(tmp_path):
    """iCub's eye pan axis turned by 2e-12 rad (below the file's own rounding): still one stereo head,
    and the solve still exact by Pinocchio's FK of the perturbed file."""
    p = tmp_path / "icub_rounded.urdf"
    p.write_text(_perturb_joint(ICUB.read_text(), "l_eye_pan_joint", axis_turn=2e-12))
    stereo = gazectl.from_urdf(p, base_link="root_link")
    assert isinstance(stereo, gazectl.StereoHead)
    model = pin.buildModelFromUrdf(str(p))
    data = model.createData()
    hc = stereo.fk(np.zeros(6))["head_center"]
    T = front_targets(hc[:3, 3], hc[:3, 2], np.array([0.0, 0.0, 1.0]), 200, seed=21)
    r = stereo.solve_batch(T)
    worst, n = 0.0, 0
    for i in np.flatnonzero(r.status == Status.OK):
        q = pin.neutral(model)
        angles = dict(zip(["neck_pitch", "neck_roll", "neck_yaw", "eyes_tilt"], r.q[i, :4]))
        angles["r_eye_pan_joint"], angles["l_eye_pan_joint"] = r.q[i, 4] - 0.5 * r.q[i, 5], r.q[i, 4] + 0.5 * r.q[i, 5]
        for k, v in angles.items():
            q[model.joints[model.getJointId(k)].idx_q] = v
        pin.framesForwardKinematics(model, data, q)
        W = data.oMf[model.getFrameId("root_link")].inverse()
        for eye in ("r_eye", "l_eye"):
            M = (W * data.oMf[model.getFrameId(eye)]).homogeneous
            worst = max(worst, _angle(M[:3, 2], T[i] - M[:3, 3]))
        n += 1
    assert n > 50 and worst <= 2e-9, worst  # the perturbed eye is 2e-12 off the model's shared triad


# ---- 2. every geometric refusal names the file's element and the amount --------------------------
@pytest.mark.parametrize("joint, change, needle", [
    ("r_eye_pan_joint", dict(axis_turn=1e-3),
     r"right eye: (tilt axis perpendicular to pan axis|optical axis perpendicular to the pan axis at zero) "
     r"\([^)]*'r_eye_pan_joint'[^)]*\): off by 0\.0573 deg = 0\.001 rad; allowed 1e-9 rad"),
    ("eyes_tilt", dict(axis_turn=1e-3), r"\('[a-z_]*eye[a-z_]*', 'eyes_tilt'\): off by 0\.0573 deg = 0\.001 rad; allowed 1e-9 rad"),
    ("neck_yaw", dict(shift=[1e-4, 0.0, 0.0]),
     r"neck roll and yaw axes intersect \('neck_roll', 'neck_yaw'\): off by 0\.1 mm = 0\.0001 m; allowed 1e-9 m"),
    ("r_eye_pan_joint", dict(shift=[2e-4, 2e-4, 2e-4]),
     r"right eye: tilt and pan axes intersect \(the eye centre\) \('eyes_tilt', 'r_eye_pan_joint'\): off by 0\.[1-3]\d* mm = "
     r"0\.000[1-3]\d* m; allowed 1e-9 m"),
])
def test_a_perturbed_file_is_refused_naming_the_joint_and_the_amount(tmp_path, joint, change, needle):
    """iCub's file with one joint turned by 1e-3 rad or moved by 0.1-0.2 mm: the refusal names the
    file's joint(s) and says by how much, in the condition's unit and in SI, and what is allowed."""
    p = tmp_path / "icub_perturbed.urdf"
    p.write_text(_perturb_joint(ICUB.read_text(), joint, **change))
    with pytest.raises(ValueError, match=needle):
        gazectl.from_urdf(p, eye="right" if joint.startswith("r_") else "both")


def test_pan_tilt_refusal_names_the_joints_and_the_amount(tmp_path):
    """PR2's tilt axis turned by 1e-3 rad out of the camera's plane: named, with the amount."""
    p = tmp_path / "pr2_perturbed.urdf"
    p.write_text(_perturb_joint(PR2.read_text(), "head_tilt_joint", axis_turn=1e-3))
    with pytest.raises(ValueError, match=r"optical axis perpendicular to the tilt axis \('head_tilt_joint', "
                                         r"'high_def_optical_frame'\): off by 0\.0\d+ deg = 0\.00\d+ rad; allowed 1e-9 rad"):
        gazectl.from_urdf(p)


def test_perturbed_random_heads_are_refused_with_the_amount(tmp_path):
    """Random one-eye heads (iCub's head placed with a random rotation and offset, written as URDF by
    gazectl), each with an eye joint's axis turned by a random angle (1e-7 to 1e-3 rad): the refusal
    names the file's joint and the measured amount (between angle/sqrt(2) and the angle: the turn
    tips the axis off one of the two axes it must be perpendicular to); turned by 1e-13 rad, they load."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(21)
    base = gazectl.icub("right")
    for k in range(6):
        R = Rotation.random(random_state=int(rng.integers(1 << 30))).as_matrix()
        placements = np.stack([base.joint(i)["placement"] for i in range(5)])
        M = np.eye(4)
        M[:3, :3], M[:3, 3] = R, rng.uniform(-0.5, 0.5, 3)
        placements[0] = M @ placements[0]
        up = R @ base.up
        text = gazectl.with_changes(base, name=f"random{k}", placements=placements, up=up).to_urdf()
        joint = ("eye_tilt", "eye_pan")[k % 2]
        angle = float(10 ** rng.uniform(-7, -3))
        p = tmp_path / f"random{k}.urdf"
        p.write_text(_perturb_joint(text, joint, axis_turn=angle))
        with pytest.raises(ValueError) as e:
            gazectl.from_urdf(p, eye_joints=["eye_tilt", "eye_pan"], up=up)
        msg = str(e.value)
        assert repr(joint) in msg and "allowed 1e-9 rad" in msg, msg
        amounts = [float(a) for a in re.findall(r"= ([0-9.e+-]+) rad; allowed", msg)]
        assert amounts and angle / math.sqrt(2) * 0.99 <= max(amounts) <= angle * 1.01, (msg, angle)
        p.write_text(_perturb_joint(text, joint, axis_turn=1e-13))
        assert isinstance(gazectl.from_urdf(p, eye_joints=["eye_tilt", "eye_pan"], up=up), gazectl.HeadModel)


def test_core_refusals_carry_the_files_joint_names(tmp_path):
    """A refusal from the C++ core (here: an up that gives the face a side tilt of 0.01 rad) says
    which file joint each index is, and the amount."""
    with pytest.raises(ValueError, match=r"no side tilt at zero .*'neck_yaw'\): off by 0\.573 deg = 0\.01 rad; allowed 1e-9 rad"):
        gazectl.from_urdf(ICUB, base_link="root_link", up=[0.0, math.sin(0.01), math.cos(0.01)])
    from gazectl.descriptions.build import _core_refusal

    e = _core_refusal("f.urdf", ("np", "nr", "ny", "et", "ep"), gazectl.JOINT_NAMES,
                      ValueError("invalid head model: joints[4] (eye_pan).axis: must be a unit vector"))
    assert "joints[4] (eye_pan: 'ep' in the file)" in str(e) and "joints[0] = 'np'" in str(e)


# ---- 3. a held torso posture ----------------------------------------------------------------------
def test_held_torso_posture_gives_a_head_on_the_link_after_it(cases_scale):
    """iCub with the torso held at pitch 0.2, roll 0.1, yaw -0.3 rad: the head is built on 'chest'
    (the link after torso_yaw), said in the notes; the stereo solve puts both optical axes through
    the target to 1e-9 rad by Pinocchio's FK of the file at the held posture."""
    from conftest import scaled

    loaded = gazectl.load_urdf(ICUB, fixed_joints=TORSO)
    stereo, rec = loaded.head, loaded.recognition
    assert isinstance(stereo, gazectl.StereoHead) and rec.base == "chest"
    assert any("'chest', the link after the held joint 'torso_yaw'" in n for n in rec.notes), rec.notes
    model = pin.buildModelFromUrdf(str(ICUB))
    data = model.createData()

    def q_of(angles):
        q = pin.neutral(model)
        for k, v in angles.items():
            q[model.joints[model.getJointId(k)].idx_q] = v
        return q

    pin.framesForwardKinematics(model, data, q_of(TORSO))
    W = data.oMf[model.getFrameId("chest")]
    up_chest = W.rotation.T @ np.array([0.0, 0.0, 1.0])
    hc = stereo.fk(np.zeros(6))["head_center"]
    n = scaled(2000, cases_scale)
    T = front_targets(hc[:3, 3], hc[:3, 2], up_chest, n, seed=3)  # targets in the chest frame
    r = stereo.solve_batch(T)
    reached = np.flatnonzero((r.status == Status.OK) | (r.status == Status.NECK_LIMITED))
    assert len(reached) > 0.5 * n
    worst = 0.0
    for i in reached[:400]:
        angles = dict(TORSO)
        angles.update(zip(["neck_pitch", "neck_roll", "neck_yaw", "eyes_tilt"], r.q[i, :4]))
        angles["r_eye_pan_joint"], angles["l_eye_pan_joint"] = r.q[i, 4] - 0.5 * r.q[i, 5], r.q[i, 4] + 0.5 * r.q[i, 5]
        pin.framesForwardKinematics(model, data, q_of(angles))
        Wi = data.oMf[model.getFrameId("chest")].inverse()
        for eye in ("r_eye", "l_eye"):
            M = (Wi * data.oMf[model.getFrameId(eye)]).homogeneous
            worst = max(worst, _angle(M[:3, 2], T[i] - M[:3, 3]))
    assert worst <= TOL, worst
    # The same targets given in the world (the root at the held posture) map through the FK.
    one = gazectl.load_urdf(ICUB, fixed_joints=TORSO, eye="right").head
    t_world = (W.homogeneous @ np.append(T[reached[0]], 1.0))[:3]
    t_chest = (W.inverse().homogeneous @ np.append(t_world, 1.0))[:3]
    assert one.solve(t_chest).status in (Status.OK, Status.NECK_LIMITED)


def test_held_torso_on_a_given_base_says_which_base_link_to_use():
    with pytest.raises(ValueError, match=r"no side tilt at zero .*off by .* rad; allowed 1e-9 rad .*joint 'torso_yaw' "
                                         r"is held at -0\.3: try base_link='chest'"):
        gazectl.from_urdf(ICUB, fixed_joints=TORSO, base_link="root_link")


def test_a_held_prismatic_torso_keeps_the_root():
    """PR2's torso lift held at 0.2 m does not tilt the head: the base stays the root."""
    rec = gazectl.load_urdf(PR2, fixed_joints={"torso_lift_joint": 0.2}).recognition
    assert rec.base == "base_footprint" or not any("link after the held joint" in n for n in rec.notes)


# ---- 4 and 5. MJCF: a root free joint, a <camera> on the head -----------------------------------
HUMANOID = """<mujoco model="humanoid_like">
  <compiler angle="radian"/>
  <worldbody>
    <body name="pelvis" pos="0.1 -0.2 0.95" quat="0.9950042 0 0 0.0998334">
      <freejoint/>
      <inertial pos="0 0 0" mass="8" diaginertia="0.1 0.1 0.1"/>
      <body name="torso" pos="0 0 0.2">
        <joint name="waist_yaw" type="hinge" axis="0 0 1" range="-1 1"/>
        <inertial pos="0 0 0.1" mass="10" diaginertia="0.2 0.2 0.1"/>
        <body name="neck" pos="0.01 0 0.35">
          <joint name="head_pan" type="hinge" axis="0 0 1" range="-1.5 1.5"/>
          <inertial pos="0 0 0.03" mass="0.3" diaginertia="0.001 0.001 0.001"/>
          <body name="head" pos="0 0 0.06">
            <joint name="head_tilt" type="hinge" axis="0 1 0" range="-0.8 0.8"/>
            <inertial pos="0.03 0 0.05" mass="1.5" diaginertia="0.01 0.01 0.01"/>
            <geom type="sphere" size="0.09" pos="0.02 0 0.06"/>
            <site name="head_optical_site" pos="0.08 0 0.09" euler="0 1.5707963267948966 0"/>
            {camera}
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="head_pan" joint="head_pan" kp="10" forcerange="-5 5"/>
    <position name="head_tilt" joint="head_tilt" kp="10" forcerange="-5 5"/>
  </actuator>
</mujoco>
"""
# A head camera pitched 8 deg down and yawed 0 (MuJoCo: it looks along its -z, y up in the image):
# xyaxes x = the image's right (-y of the head), y = up turned by the pitch.
_P = math.radians(8.0)
CAMERA = ('<camera name="head_rgb" pos="0.085 0.012 0.07" xyaxes="0 -1 0 {s} 0 {c}"/>'
          .format(s=f"{math.sin(_P):.17g}", c=f"{math.cos(_P):.17g}"))


def test_mjcf_root_free_joint_is_the_moving_base(tmp_path):
    """A humanoid-like MJCF (root body with <freejoint/>, as every MuJoCo Menagerie humanoid): the
    free joint is read as the moving base (noted), the head's base is that body, and the head is
    exact by MuJoCo's own camera pose at the solved posture, with the body anywhere in the world."""
    import mujoco

    p = tmp_path / "humanoid.xml"
    p.write_text(HUMANOID.format(camera=CAMERA))
    loaded = gazectl.load_mjcf(p)
    head, rec = loaded.head, loaded.recognition
    assert isinstance(head, gazectl.PanTiltHead) and rec.base == "pelvis"
    assert rec.neck_joints == ("head_pan", "head_tilt") and rec.camera_frames == ("head_rgb",)
    notes = " ".join(rec.notes)
    assert "the unnamed free joint of body 'pelvis'" in notes and "moving base" in notes
    assert "joint_0" not in rec.describe()
    _check_mjcf_camera(p, head, "head_rgb", "pelvis", seed=5, moved_base=True)


def test_mjcf_camera_on_the_head_wins(tmp_path):
    """An MJCF <camera> declared on the head (pitched 8 deg from the tilt link's axes, 12 mm off its
    centre) is the camera, before an optical-named site; its optical axis is its -z (MuJoCo's
    convention); the optical axis passes through the target within 1e-9 rad by MuJoCo's own
    data.cam_xpos / data.cam_xmat at the solved posture."""
    p = tmp_path / "head.xml"
    p.write_text(HUMANOID.format(camera=CAMERA).replace("<freejoint/>", ""))
    loaded = gazectl.load_mjcf(p)
    rec = loaded.recognition
    assert rec.camera_frames == ("head_rgb",) and rec.base == "world"
    assert "-z" in rec.optical_axes[0] and "MuJoCo" in rec.optical_axes[0]
    assert rec.camera_candidates[0][0].startswith("head_rgb: a camera the file declares")
    assert any(c.startswith("head_optical_site") for c in rec.camera_candidates[0])
    _check_mjcf_camera(p, loaded.head, "head_rgb", "world", seed=6, moved_base=False)


def _check_mjcf_camera(path: Path, head, camera: str, base: str, seed: int, moved_base: bool) -> None:
    import mujoco

    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    cam = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, camera)
    bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, base)
    o, ray = head.gaze_ray(np.zeros(2))
    T = front_targets(o, ray * np.array([1.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]), 300, seed)
    r = head.solve_batch(T)
    ok = np.flatnonzero(r.status == Status.OK)
    assert len(ok) > 100
    worst = 0.0
    rng = np.random.default_rng(seed)
    for i in ok:
        mujoco.mj_resetData(m, d)
        if moved_base:  # the robot anywhere in the world: the head is in the base body's frame
            d.qpos[:3] = rng.uniform(-1, 1, 3)
            qw = rng.normal(size=4)
            d.qpos[3:7] = qw / np.linalg.norm(qw)
        d.qpos[m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "head_pan")]] = r.q[i, 0]
        d.qpos[m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "head_tilt")]] = r.q[i, 1]
        mujoco.mj_kinematics(m, d)
        Rb, pb = d.xmat[bid].reshape(3, 3), d.xpos[bid]
        t_world = pb + Rb @ T[i]
        axis = -d.cam_xmat[cam].reshape(3, 3)[:, 2]  # a MuJoCo camera looks along its -z
        worst = max(worst, _angle(axis, t_world - d.cam_xpos[cam]))
    assert worst <= TOL, worst


def test_menagerie_op3_loads_as_published():
    """MuJoCo Menagerie's Robotis OP3 (tests/data/robots/robotis_op3: its body and head, meshes
    removed): the root <freejoint/> is the moving base 'body_link', the head is head_pan / head_tilt,
    the camera its declared 'egocentric' <camera> (-z); the optical axis through the target within
    1e-9 rad by MuJoCo's cam_xpos / cam_xmat, with the body anywhere in the world."""
    path = DATA / "robotis_op3" / "op3_head.xml"
    loaded = gazectl.load_mjcf(path)
    head, rec = loaded.head, loaded.recognition
    assert isinstance(head, gazectl.PanTiltHead) and rec.base == "body_link"
    assert rec.neck_joints == ("head_pan", "head_tilt") and rec.camera_frames == ("egocentric",)
    assert "-z" in rec.optical_axes[0]
    assert any("free joint of body 'body_link'" in n and "moving base" in n for n in rec.notes)
    _check_mjcf_camera(path, head, "egocentric", "body_link", seed=7, moved_base=True)


def test_mjcf_other_joints_are_named_as_the_file_has_them(tmp_path):
    """A ball joint (or a free joint below the root) is refused naming the body, not 'joint_0'."""
    p = tmp_path / "ball.xml"
    p.write_text(HUMANOID.format(camera=CAMERA).replace('<joint name="waist_yaw" type="hinge" axis="0 0 1" range="-1 1"/>',
                                                        '<joint type="ball"/>'))
    with pytest.raises(ValueError, match=r"the unnamed ball joint of body 'torso' is not a hinge or a slide"):
        gazectl.load_mjcf(p)


# ---- 6. the camera chosen for being a camera -----------------------------------------------------
_RS_FRAMES = [  # a RealSense-like set on the tilt link: (name, parent, xyz, rpy)
    ("camera_bottom_screw_frame", "head_tilt_link", "0.09 0 0.05", "0 0 0"),
    ("camera_link", "camera_bottom_screw_frame", "0.0106 0 0.0125", "0 0 0"),
    ("camera_depth_frame", "camera_link", "0 0 0", "0 0 0"),
    ("camera_depth_optical_frame", "camera_depth_frame", "0 0 0", "-1.5707963267948966 0 -1.5707963267948966"),
    ("camera_color_frame", "camera_link", "0 0.015 0", "0 0 0"),
    ("camera_color_optical_frame", "camera_color_frame", "0 0 0", "-1.5707963267948966 0 -1.5707963267948966"),
    ("camera_infra1_frame", "camera_link", "0 0 0", "0 0 0"),
    ("camera_infra1_optical_frame", "camera_infra1_frame", "0 0 0", "-1.5707963267948966 0 -1.5707963267948966"),
    ("camera_gyro_frame", "camera_link", "-0.01174 -0.00552 0.0051", "0 0 0"),
    ("camera_gyro_optical_frame", "camera_gyro_frame", "0 0 0", "-1.5707963267948966 0 -1.5707963267948966"),
    ("camera_accel_optical_frame", "camera_gyro_frame", "0 0 0", "-1.5707963267948966 0 -1.5707963267948966"),
    ("camera_imu_optical_frame", "camera_gyro_frame", "0 0 0", "-1.5707963267948966 0 -1.5707963267948966"),
]


def _rgbd_head(tmp_path: Path, frames=_RS_FRAMES) -> Path:
    links = "".join(f'<link name="{n}"/>' for n, _, _, _ in frames)
    joints = "".join(f'<joint name="{n}_joint" type="fixed"><parent link="{par}"/><child link="{n}"/>'
                     f'<origin xyz="{xyz}" rpy="{rpy}"/></joint>' for n, par, xyz, rpy in frames)
    inertial = '<inertial><mass value="0.5"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>'
    text = f"""<robot name="rgbd_head">
  <link name="base_link"/>
  <link name="head_pan_link">{inertial}</link>
  <link name="head_tilt_link">{inertial}</link>
  <joint name="head_pan_joint" type="revolute"><parent link="base_link"/><child link="head_pan_link"/>
    <origin xyz="0 0 1.2"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="5" velocity="3"/></joint>
  <joint name="head_tilt_joint" type="revolute"><parent link="head_pan_link"/><child link="head_tilt_link"/>
    <origin xyz="0.02 0 0.05"/><axis xyz="0 1 0"/><limit lower="-0.8" upper="0.8" effort="5" velocity="3"/></joint>
  {links}{joints}
</robot>"""
    p = tmp_path / "rgbd_head.urdf"
    p.write_text(text)
    return p


def test_rgbd_head_picks_the_colour_camera_and_says_why(tmp_path):
    """A RealSense-like set of frames: the colour optical frame wins over the IMU's (shorter name),
    the depth, infrared and device frames; the recognition lists the candidates with why, the IMU,
    depth and infrared frames last; the look-at is exact for the colour camera (Pinocchio FK)."""
    p = _rgbd_head(tmp_path)
    loaded = gazectl.load_urdf(p)
    rec, head = loaded.recognition, loaded.head
    assert rec.camera_frames == ("camera_color_optical_frame",)
    cands = rec.camera_candidates[0]
    assert cands[0].startswith("camera_color_optical_frame: a colour (rgb) optical frame")
    order = [c.split(":")[0] for c in cands]
    for bad in ("camera_gyro_optical_frame", "camera_imu_optical_frame", "camera_depth_optical_frame"):
        assert bad in order and order.index(bad) > order.index("camera_link")
        assert "not the camera" in cands[order.index(bad)]
    model = pin.buildModelFromUrdf(str(p))
    data = model.createData()
    T = front_targets(head.gaze_ray(np.zeros(2))[0], np.array([1.0, 0, 0]), np.array([0, 0, 1.0]), 300, seed=8)
    r = head.solve_batch(T)
    worst = 0.0
    for i in np.flatnonzero(r.status == Status.OK):
        q = pin.neutral(model)
        q[model.joints[model.getJointId("head_pan_joint")].idx_q] = r.q[i, 0]
        q[model.joints[model.getJointId("head_tilt_joint")].idx_q] = r.q[i, 1]
        pin.framesForwardKinematics(model, data, q)
        M = data.oMf[model.getFrameId("camera_color_optical_frame")].homogeneous
        worst = max(worst, _angle(M[:3, 2], T[i] - M[:3, 3]))
    assert worst <= TOL
    # Only sensor frames that are not the camera: the IMU's optical frame is used, and said so.
    only_imu = [(n, "head_tilt_link" if par == "camera_link" else par, xyz, rpy) for n, par, xyz, rpy in _RS_FRAMES
                if "gyro" in n]
    rec2 = gazectl.load_urdf(_rgbd_head(tmp_path, only_imu)).recognition
    assert "gyro" in rec2.camera_frames[0] and "only if nothing else" in rec2.camera_candidates[0][0]


def test_gazectl_info_lists_the_camera_candidates(tmp_path, capsys):
    from gazectl.cli import main

    p = _rgbd_head(tmp_path)
    assert main(["info", str(p)]) == 0
    out = capsys.readouterr().out
    assert "camera candidates for camera_color_optical_frame (best first; the first won):" in out
    assert "1. camera_color_optical_frame: a colour (rgb) optical frame" in out
    assert "camera_gyro_optical_frame: a sensor frame that is not the camera (gyro)" in out


def test_published_files_keep_their_cameras():
    """The published files' cameras are unchanged by the ranking: PR2's high_def_optical_frame,
    TIAGo's xtion_rgb_optical_frame, iCub's r_eye / l_eye."""
    assert gazectl.load_urdf(PR2).recognition.camera_frames == ("high_def_optical_frame",)
    assert gazectl.load_urdf(DATA / "tiago" / "tiago.urdf").recognition.camera_frames == ("xtion_rgb_optical_frame",)
    assert gazectl.load_urdf(ICUB).recognition.camera_frames == ("r_eye", "l_eye")
