"""Heads from published robot descriptions (tests/data/robots, and the icub-models package):
recognition, the look-at checked with Pinocchio's FK of the file itself, iCub against the built-in
head, export round trips, MJCF through MuJoCo, and bad input."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import gazectl
from gazectl import Status

from conftest import scaled

TOL = 1e-9
DATA = Path(__file__).resolve().parent.parent / "data" / "robots"
PR2 = DATA / "pr2" / "pr2.urdf"
TIAGO = DATA / "tiago" / "tiago.urdf"
ICUB = DATA / "icub_visuomanip" / "icub_visuomanip.urdf"


def _angles(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.einsum("ij,ij->i", a, b))


class FileFK:
    """Pinocchio's FK of the URDF file itself: joint angles by name -> a frame's pose (world)."""

    def __init__(self, path: Path) -> None:
        self.model = pin.buildModelFromUrdf(str(path))
        self.data = self.model.createData()

    def q(self, angles: dict) -> np.ndarray:
        q = pin.neutral(self.model)
        for name, v in angles.items():
            jm = self.model.joints[self.model.getJointId(name)]
            assert jm.nq == 1
            q[jm.idx_q] = v
        return q

    def frame(self, name: str, angles: dict) -> np.ndarray:
        pin.framesForwardKinematics(self.model, self.data, self.q(angles))
        return self.data.oMf[self.model.getFrameId(name)].homogeneous.copy()

    def limits(self, name: str):
        jm = self.model.joints[self.model.getJointId(name)]
        return self.model.lowerPositionLimit[jm.idx_q], self.model.upperPositionLimit[jm.idx_q]


def _targets(centre: np.ndarray, n: int, seed: int, r=(0.1, 4.0)) -> np.ndarray:
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return centre + rng.uniform(*r, size=(n, 1)) * d


@pytest.mark.parametrize("path, pan, tilt, camera", [
    (PR2, "head_pan_joint", "head_tilt_joint", "high_def_optical_frame"),
    (TIAGO, "head_1_joint", "head_2_joint", "xtion_rgb_optical_frame"),
])
def test_pan_tilt_robot(path, pan, tilt, camera, cases_scale):
    """>= 100,000 targets around each robot's head: status ok => the optical axis (+z of the
    camera's optical frame) through the target to 1e-9 rad by Pinocchio's FK of the file; angles
    within the file's limits; statuses as for iCub; never NaN."""
    loaded = gazectl.load_urdf(path)
    head, rec = loaded.head, loaded.recognition
    assert isinstance(head, gazectl.PanTiltHead)
    assert rec.neck_joints == (pan, tilt) and rec.camera_frames == (camera,)
    assert "+z" in rec.optical_axes[0]
    assert all(c.holds for c in rec.conditions)
    fk = FileFK(path)
    n = scaled(100_000, cases_scale)
    T = _targets(fk.frame(rec.camera_frames[0], {})[:3, 3], n, seed=hash(pan) % 1000)
    r = head.solve_batch(T)
    assert np.all(np.isfinite(r.q)) and np.all(np.isfinite(r.gaze_error))
    for k, name in enumerate((pan, tilt)):
        lo, hi = fk.limits(name)
        assert np.all(r.q[:, k] >= lo) and np.all(r.q[:, k] <= hi)
    counts = r.counts()
    assert counts["ok"] > 0.3 * n and counts["gaze_unreachable"] > 0 and counts["target_too_close"] > 0
    assert counts["invalid_input"] == 0 and counts["neck_limited"] == 0
    ok = np.flatnonzero(r.status == Status.OK)
    O, D = np.empty((len(ok), 3)), np.empty((len(ok), 3))
    for row, i in enumerate(ok):
        M = fk.frame(camera, {pan: r.q[i, 0], tilt: r.q[i, 1]})
        O[row], D[row] = M[:3, 3], M[:3, 2]
    e = _angles(D, T[ok] - O)
    assert e.max() <= TOL, e.max()
    assert np.allclose(e, r.gaze_error[ok], atol=1e-11)
    assert np.all(np.einsum("ij,ij->i", D, T[ok] - O) > 0)  # in front of the camera


def test_icub_with_eyes_from_urdf(cases_scale):
    """iCub (icub-models' model with eyes): recognised as a stereo head; >= 100,000 targets: ok =>
    both optical axes (+z of r_eye / l_eye) through the target to 1e-9 rad by Pinocchio's FK of the
    file (every reached target); angles within the file's limits."""
    loaded = gazectl.load_urdf(ICUB, base_link="root_link")
    stereo, rec = loaded.head, loaded.recognition
    assert isinstance(stereo, gazectl.StereoHead) and rec.kind == "stereo"
    assert rec.neck_joints == ("neck_pitch", "neck_roll", "neck_yaw")
    assert rec.eye_joints == ("eyes_tilt", "r_eye_pan_joint", "l_eye_pan_joint")
    assert rec.camera_frames == ("r_eye", "l_eye")
    assert all("+z" in a for a in rec.optical_axes)
    assert all(c.holds for c in rec.conditions)
    fk = FileFK(ICUB)
    W = fk.frame("root_link", {})
    n = scaled(100_000, cases_scale)
    T = _front_targets(stereo.fk(np.zeros(6))["head_center"], n, seed=4)
    r = stereo.solve_batch(T)
    assert np.all(np.isfinite(r.q))
    assert np.all(r.q >= stereo.lower - 1e-15) and np.all(r.q <= stereo.upper + 1e-15)
    counts = r.counts()
    assert counts["ok"] + counts["neck_limited"] > 0.3 * n and counts["invalid_input"] == 0
    reached = np.flatnonzero((r.status == Status.OK) | (r.status == Status.NECK_LIMITED))
    names = ["neck_pitch", "neck_roll", "neck_yaw", "eyes_tilt"]
    worst = 0.0
    for i in reached:
        q = r.q[i]
        angles = dict(zip(names, q[:4]))
        angles["r_eye_pan_joint"], angles["l_eye_pan_joint"] = q[4] - 0.5 * q[5], q[4] + 0.5 * q[5]
        for name in ("r_eye_pan_joint", "l_eye_pan_joint"):
            lo, hi = fk.limits(name)
            assert lo - 1e-15 <= angles[name] <= hi + 1e-15
        for eye in ("r_eye", "l_eye"):
            M = np.linalg.inv(W) @ fk.frame(eye, angles)
            v = T[i] - M[:3, 3]
            worst = max(worst, math.atan2(np.linalg.norm(np.cross(M[:3, 2], v)), M[:3, 2] @ v))
    assert worst <= TOL, worst


def test_icub_urdf_against_builtin(cases_scale):
    """The file's right eye against gazectl.icub(): the zero pose, the eye axes and the neck-yaw
    axis coincide (<= 1e-4 mm, 1e-8 deg), so Eye_IK from the same neck gives the same angles
    (<= 1e-9 rad); the neck pitch and roll axes sit 0.50 mm and 0.36 mm from iKin's DH, r_f differs
    by 0.50 mm, and the full solve differs accordingly (bounded here, printed)."""
    from gazectl.descriptions.chains import _line_distance
    from gazectl.heads.base import angle_between as _angle

    u = gazectl.from_urdf(ICUB, eye="right", base_link="root_link")
    k = gazectl.icub("right")

    def axes(m):
        T, out = np.eye(4), []
        for i in range(5):
            j = m.joint(i)
            T = T @ j["placement"]
            out.append((T[:3, 3].copy(), T[:3, :3] @ j["axis"]))
        return out

    dist_mm = [_line_distance(a[0], a[1], b[0], b[1]) * 1e3 for a, b in zip(axes(u), axes(k))]
    ang_deg = [math.degrees(_angle(a[1], b[1])) for a, b in zip(axes(u), axes(k))]
    print("iCub URDF vs iKin DH, axis lines [mm]:", dict(zip(gazectl.JOINT_NAMES, np.round(dist_mm, 4))))
    assert max(ang_deg) < 1e-8
    assert 0.4 < dist_mm[0] < 0.6 and 0.3 < dist_mm[1] < 0.4 and max(dist_mm[2:]) < 1e-4
    fu, fk_ = u.fk(np.zeros(5)), k.fk(np.zeros(5))
    # equal to the file's rounding: rpy 1.57079632679 for pi/2 (5e-12 rad), an offset of 1.9e-10 m
    assert np.allclose(fu["eye"], fk_["eye"], atol=1e-9) and np.allclose(fu["head_center"], fk_["head_center"], atol=1e-9)
    n = scaled(100_000, cases_scale)
    T = _front_targets(k.fk(np.zeros(5))["head_center"], n, seed=9)
    # Eye_IK from the zero neck, where the two neck-yaw frames coincide.
    worst = 0.0
    for t in T[:2000]:
        qa, sa, _, _ = u.eye_ik(t, np.zeros(3))
        qb, sb, _, _ = k.eye_ik(t, np.zeros(3))
        if sa == sb == Status.OK:
            worst = max(worst, float(np.abs(qa - qb).max()))
    assert worst <= 1e-9
    # The full solve, within both models' limits: the answers differ only by the mm-level offsets.
    ru, rk = u.solve_batch(T), k.solve_batch(T)
    both = np.flatnonzero((ru.status == Status.OK) & (rk.status == Status.OK))
    dq = np.degrees(np.abs(ru.q[both] - rk.q[both]))
    errs = []
    for i in both[:5000]:  # the built-in head's answer, applied to the file's head
        o, d = u.gaze_ray(rk.q[i])
        v = T[i] - o
        errs.append(math.degrees(math.atan2(np.linalg.norm(np.cross(d, v)), d @ v)))
    print(f"iCub URDF vs built-in over {len(both)} targets 0.3-3 m: |dq| median {np.round(np.median(dq, axis=0), 4)}, "
          f"max {np.round(dq.max(axis=0), 3)} deg; the built-in's angles on the file's head miss by "
          f"median {np.median(errs):.4f}, max {max(errs):.4f} deg")
    assert len(both) > 0.5 * n
    assert np.median(dq) < 0.05 and dq.max() < 1.0 and dq[:, 3].max() < 1e-8  # the eye tilt: same geometry
    assert np.median(errs) < 0.2 and max(errs) < 1.5


def _front_targets(hc: np.ndarray, n: int, seed: int) -> np.ndarray:
    """n targets 0.3-3 m in front of a head-centre frame hc (4x4): azimuth +-60, elevation +-40 deg."""
    rng = np.random.default_rng(seed)
    d = rng.uniform(0.3, 3.0, n)
    az, el = np.radians(rng.uniform(-60, 60, n)), np.radians(rng.uniform(-40, 40, n))
    dirs = (np.cos(el) * np.cos(az))[:, None] * hc[:3, 2] + (np.cos(el) * np.sin(az))[:, None] * hc[:3, 0] \
        + np.sin(el)[:, None] * np.array([0.0, 0.0, 1.0])
    return hc[:3, 3] + d[:, None] * dirs


def test_icub_models_package_neck():
    """The installed icub-models package (iCubGenova04, no eye joints): the neck axes are 0.5-5.3 mm
    from iKin's DH lines and parallel; loaded as it is, a 3-joint neck without eyes (the roll held)."""
    import icub_models
    from gazectl.descriptions.chains import _line_distance
    from gazectl.heads.base import angle_between as _angle
    from gazectl.descriptions.tree import _inv, _read_urdf

    path = icub_models.get_model_file("iCubGenova04")
    tree = _read_urdf(path)
    W = _inv(tree.frame_pose("root_link", {}))
    k = gazectl.icub()
    T = np.eye(4)
    dists, angles = [], []
    for i, name in enumerate(("neck_pitch", "neck_roll", "neck_yaw")):
        T = T @ k.joint(i)["placement"]
        M = W @ tree.joint_pose(name, {})
        a_file = M[:3, :3] @ tree.joints[name].axis
        a_dh = T[:3, :3] @ k.joint(i)["axis"]
        dists.append(_line_distance(M[:3, 3], a_file, T[:3, 3], a_dh) * 1e3)
        angles.append(min(_angle(a_file, a_dh), _angle(a_file, -a_dh)))
    print("iCubGenova04 neck vs iKin DH [mm]:", np.round(dists, 3))
    assert max(angles) < 1e-6 and 0.4 < min(dists) and max(dists) < 5.5
    # Loaded as it is (no eye joints): a 3-joint neck without eyes, the roll held (no side tilt),
    # looking forward (iCub's face is along -x of root_link), and the recognition says so.
    auto = gazectl.load_urdf(path)
    assert isinstance(auto.head, gazectl.PanTiltHead) and auto.recognition.held["neck_roll"] == 0.0
    assert any("3-joint neck without eyes" in n for n in auto.recognition.notes), auto.recognition.notes
    assert np.allclose(auto.head.gaze_ray(np.zeros(2))[1], [-1.0, 0.0, 0.0], atol=1e-9)
    # As a two-joint head (neck pitch then yaw, roll held): the look-at works on the file's geometry,
    # checked with Pinocchio's FK of the installed file.
    loaded = gazectl.load_urdf(path, neck_joints=["neck_pitch", "neck_yaw"], camera_frames=["head"],
                               base_link="root_link")
    head = loaded.head
    fk = FileFK(Path(path))
    W = np.linalg.inv(fk.frame("root_link", {}))
    axis = head.optical_axis
    T = _targets(head.gaze_ray(np.zeros(2))[0], 2000, seed=6, r=(0.5, 3.0))
    r = head.solve_batch(T)
    ok = np.flatnonzero(r.status == Status.OK)
    assert len(ok) > 100
    for i in ok:
        M = W @ fk.frame("head", {"neck_pitch": r.q[i, 0], "neck_yaw": r.q[i, 1]})
        d, v = M[:3, :3] @ axis, T[i] - M[:3, 3]
        assert math.atan2(np.linalg.norm(np.cross(d, v)), d @ v) <= TOL


def test_round_trip_head_model(tmp_path, cases_scale):
    """HeadModel.to_urdf -> from_urdf: the same FK (every frame) to 1e-12 on seeded postures, the
    same limits, efforts, speeds and inertias."""
    for model in (gazectl.icub("right"), gazectl.icub("left"), gazectl.paper_head()):
        p = tmp_path / f"{model.name}_{model.eye_side}.urdf"
        p.write_text(model.to_urdf())
        named = gazectl.from_urdf(p, base_link="base", eye_joints=["eye_tilt", "eye_pan"])
        # recognised as it is (the one eye's pan "eye_pan" names no side): what gazectl serve reads
        # from a robot_description gazectl wrote
        back = gazectl.from_urdf(p, eye=model.eye_side)
        assert isinstance(back, gazectl.HeadModel) and isinstance(named, gazectl.HeadModel)
        for frame in ("eye", "head_center", "eye_pan"):
            assert np.abs(named.fk(np.zeros(5))[frame] - back.fk(np.zeros(5))[frame]).max() <= 1e-15
        for name in ("lower", "upper", "velocity_limit", "effort_limit"):
            assert np.allclose(getattr(back, name), getattr(model, name), rtol=0, atol=1e-15)
        for i in range(5):
            a, b = model.joint(i), back.joint(i)
            assert math.isclose(a["mass"], b["mass"], abs_tol=1e-15)
            assert np.allclose(a["com"], b["com"], atol=1e-15) and np.allclose(a["inertia"], b["inertia"], atol=1e-15)
        rng = np.random.default_rng(3)
        worst = 0.0
        for _ in range(scaled(2000, cases_scale)):
            q = rng.uniform(model.lower, model.upper)
            fa, fb = model.fk(q), back.fk(q)
            worst = max(worst, max(np.abs(fa[k] - fb[k]).max() for k in fa))
        assert worst <= 1e-12, worst


def test_round_trip_pan_tilt(tmp_path, cases_scale):
    """PanTiltHead.to_urdf -> from_urdf (PR2, TIAGo): the same camera ray and link frames to 1e-12."""
    for path in (PR2, TIAGO):
        head = gazectl.from_urdf(path)
        p = tmp_path / "pt.urdf"
        p.write_text(head.to_urdf())
        back = gazectl.from_urdf(p, base_link="base")
        assert back.joint_names == head.joint_names
        rng = np.random.default_rng(1)
        worst = 0.0
        for _ in range(scaled(2000, cases_scale)):
            q = rng.uniform(head.lower, head.upper)
            fa, fb = head.fk(q), back.fk(q)
            worst = max(worst, np.abs(fa["pan"] - fb["pan"]).max(), np.abs(fa["tilt"] - fb["tilt"]).max())
            (oa, da), (ob, db) = head.gaze_ray(q), back.gaze_ray(q)
            worst = max(worst, np.abs(oa - ob).max(), np.abs(da - db).max())
        assert worst <= 1e-12, worst
        assert np.allclose(back.joint(1)["inertia"], head.joint(1)["inertia"], atol=1e-15)


@pytest.mark.parametrize("make", [lambda: gazectl.icub("right"), lambda: gazectl.icub("left"), gazectl.paper_head])
def test_mjcf_round_trip_gives_the_same_fk(make, tmp_path, cases_scale):
    """HeadModel.to_mjcf -> file -> from_mjcf (MuJoCo's parser): the optical axis and the face
    ray are the same to 1e-12 on seeded postures, limits and masses carried over."""
    pytest.importorskip("mujoco")
    head = make()
    path = tmp_path / "head.xml"
    path.write_text(head.to_mjcf())
    back = gazectl.from_mjcf(path, neck_joints=["neck_pitch", "neck_roll", "neck_yaw"],
                             eye_joints=["eye_tilt", "eye_pan"], camera_frames=["eye"])
    assert isinstance(back, gazectl.HeadModel)
    np.testing.assert_allclose(back.lower, head.lower, atol=1e-12)
    np.testing.assert_allclose(back.upper, head.upper, atol=1e-12)
    assert all(abs(back.joint(i)["mass"] - head.joint(i)["mass"]) < 1e-12 for i in range(5))
    rng = np.random.default_rng(31)
    worst = 0.0
    for _ in range(scaled(500, cases_scale)):
        q = rng.uniform(head.lower, head.upper)
        (o1, d1), (o2, d2) = head.gaze_ray(q), back.gaze_ray(q)
        f1, f2 = head.fk(q)["head_center"], back.fk(q)["head_center"]
        worst = max(worst, np.abs(o1 - o2).max(), np.abs(d1 - d2).max(), np.abs(f1[:3, 3] - f2[:3, 3]).max(),
                    np.abs(f1[:3, 2] - f2[:3, 2]).max())
    assert worst <= 1e-12, worst


MJCF_PAN_TILT = """
<mujoco model="pan_tilt">
  <compiler angle="radian"/>
  <worldbody>
    <body name="torso" pos="0.1 -0.05 1.1" quat="0.9659258 0 0 0.2588190">
      <body name="pan_link" pos="0.02 0 0.3">
        <joint name="head_pan" type="hinge" axis="0 0 1" range="-2.5 2.5" pos="0 0 0"/>
        <inertial pos="0 0 0.02" mass="0.5" diaginertia="0.001 0.001 0.001"/>
        <body name="tilt_link" pos="0.05 0.01 0.06" euler="0.1 0 0">
          <joint name="head_tilt" type="hinge" axis="0 1 0" range="-0.8 1.2" pos="0.01 0 0"/>
          <inertial pos="0.03 0 0" mass="0.8" diaginertia="0.002 0.003 0.002"/>
          <camera name="eye_cam" pos="0.08 0.02 0.05" xyaxes="0 -1 0 0 0 1"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def test_from_mjcf_against_mujoco(tmp_path):
    """An MJCF pan-tilt head through MuJoCo's parser: the camera (MuJoCo's -z optical axis) through
    10,000 seeded targets to 1e-9 rad by MuJoCo's own kinematics (mj_kinematics, mj_camlight)."""
    mujoco = pytest.importorskip("mujoco")
    p = tmp_path / "pt.xml"
    p.write_text(MJCF_PAN_TILT)
    loaded = gazectl.load_mjcf(p, camera_frames=["eye_cam"])
    head = loaded.head
    assert loaded.recognition.neck_joints == ("head_pan", "head_tilt")
    m = mujoco.MjModel.from_xml_path(str(p))
    d = mujoco.MjData(m)
    T = _targets(np.array([0.1, -0.05, 1.45]), 10_000, seed=2, r=(0.3, 3.0))
    r = head.solve_batch(T)
    ok = np.flatnonzero(r.status == Status.OK)
    assert len(ok) > 3000
    cam = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, "eye_cam")
    worst = 0.0
    for i in ok:
        d.qpos[:] = r.q[i]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_camlight(m, d)
        o, R = d.cam_xpos[cam], d.cam_xmat[cam].reshape(3, 3)
        v = T[i] - o
        worst = max(worst, math.atan2(np.linalg.norm(np.cross(-R[:, 2], v)), -R[:, 2] @ v))
    assert worst <= TOL, worst
    assert np.allclose(head.lower, [-2.5, -0.8]) and np.allclose(head.upper, [2.5, 1.2])
    assert math.isclose(head.joint(1)["mass"], 0.8)


def test_bad_input(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/><joint name='j' type='revolute'>")
    with pytest.raises(ValueError, match="does not parse"):
        gazectl.from_urdf(bad)
    with pytest.raises(ValueError, match="does not exist"):
        gazectl.from_urdf(tmp_path / "missing.urdf")
    with pytest.raises(ValueError, match=r"no joint named 'head_pan'.*available revolute joints: \[.*'head_pan_joint'"):
        gazectl.from_urdf(PR2, neck_joints=["head_pan", "head_tilt_joint"])
    with pytest.raises(ValueError, match="'head_pan_joint' is not on the chain after 'head_tilt_joint'"):
        gazectl.from_urdf(PR2, neck_joints=["head_tilt_joint", "head_pan_joint"])
    with pytest.raises(ValueError, match="camera frame 'base_link' .* is not on the chain"):
        gazectl.from_urdf(PR2, camera_frames=["base_link"])
    with pytest.raises(ValueError, match="no frame named 'nope'"):
        gazectl.from_urdf(PR2, camera_frames=["nope"])
    with pytest.raises(ValueError, match=r"cannot solve this chain: optical axis perpendicular to the tilt axis "
                       r"\('head_tilt_joint', 'head_plate_frame'\): off by 90 deg = 1\.571 rad; allowed 1e-9 rad"):
        gazectl.from_urdf(PR2, optical_axis="+y", camera_frames=["head_plate_frame"])
    with pytest.raises(ValueError, match=r"right eye: optical axis perpendicular to the (tilt|pan) axis.*\('r_eye', "
                       r"'(eyes_tilt|r_eye_pan_joint)'\): off by 90 deg"):
        gazectl.from_urdf(ICUB, eye="right", optical_axis="+x")
    with pytest.raises(ValueError, match="camera frame 'eyes_tilt_frame' \\(right\\) is not on the chain"):
        gazectl.from_urdf(ICUB, eye="right", camera_frames=["eyes_tilt_frame"])
    with pytest.raises(ValueError, match="base_link 'head_tilt_link' moves with the head"):
        gazectl.from_urdf(PR2, base_link="head_tilt_link")
    with pytest.raises(ValueError, match="base_link 'head' moves with the head"):
        gazectl.from_urdf(ICUB, eye="right", base_link="head")
    with pytest.raises(ValueError, match="no link named 'nowhere'"):
        gazectl.from_urdf(PR2, base_link="nowhere")
    with pytest.raises(ValueError, match="fixed_joints names no joint 'elbow'"):
        gazectl.from_urdf(PR2, fixed_joints={"elbow": 0.1})
    with pytest.raises(ValueError, match="no neck recognised"):
        gazectl.from_urdf(_no_head_urdf(tmp_path))
    with pytest.raises(TypeError, match="neck_joints must be a list"):
        gazectl.from_urdf(PR2, neck_joints="head_pan_joint")
    with pytest.raises(ValueError, match="optical_axis must be one of"):
        gazectl.from_urdf(PR2, optical_axis="forward")


def _no_head_urdf(tmp_path: Path) -> Path:
    p = tmp_path / "arm.urdf"
    p.write_text("""<robot name="arm"><link name="base"/><link name="l1"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
  <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>""")
    return p


def test_fixed_joints_move_the_head():
    """Holding PR2's torso lift at 0.2 m raises the head's base placement by 0.2 m."""
    a = gazectl.from_urdf(PR2)
    b = gazectl.from_urdf(PR2, fixed_joints={"torso_lift_joint": 0.2})
    dz = b.joint(0)["placement"][:3, 3] - a.joint(0)["placement"][:3, 3]
    assert np.allclose(dz, [0, 0, 0.2], atol=1e-12)
