"""Robots' published description files, loaded as they are (issue 21, "Done when": published files
of at least 8 robots, across humanoids, service robots and MJCF models, each load or are refused
with a message that tells the user what to do).

tests/data/robots holds each file with its LICENSE and ATTRIBUTION.md: PR2, TIAGo (service robots),
NAO, Pepper, TALOS, Romeo (humanoids), iCub with eyes (tested as a stereo head in
test_descriptions_as_published.py), Baxter (refused: one head joint), and two MuJoCo Menagerie models,
Robotis OP3 (test_descriptions_as_published.py) and Booster T1 (its head joints' names are not ones
the loader knows: the refusal gives the one-line naming, which loads it).

For every head loaded here: seeded random targets in front of its camera are solved
(``head.solve_batch``) and the solved joint angles put into the file's own forward kinematics
(Pinocchio's ``buildModelFromUrdf`` of the file; MuJoCo's ``mj_kinematics`` for MJCF, the body
anywhere in the world); the camera frame's optical axis (as ``recognition.optical_axes`` states it)
must pass through each solved target within 1e-9 rad.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import gazectl
from gazectl import Status

from helpers import targets_ahead

TOL = 1e-9
DATA = Path(__file__).resolve().parent.parent / "data" / "robots"
_AXIS = {"x": 0, "y": 1, "z": 2}


def _angle(d: np.ndarray, v: np.ndarray) -> float:
    return math.atan2(float(np.linalg.norm(np.cross(d, v))), float(d @ v))


def _axis_of(optical_axis: str) -> np.ndarray:
    """The optical axis in the camera frame from the recognition's "frame: +z (why)"."""
    spec = optical_axis.split(": ", 1)[1].split()[0]
    assert spec[0] in "+-" and spec[1] in _AXIS, optical_axis
    v = np.zeros(3)
    v[_AXIS[spec[1]]] = 1.0 if spec[0] == "+" else -1.0
    return v


def _solve(head, n: int, seed: int):
    T = targets_ahead(head, n, seed)
    r = head.solve_batch(T)
    ok = np.flatnonzero(r.status == Status.OK)
    assert len(ok) > 0.5 * n, np.unique(r.status, return_counts=True)
    return T, r, ok


# ---- URDF heads that load as they are --------------------------------------------------------------
# (folder/file, pan, tilt, the robot's camera frame, the held joints the recognition must name)
LOADED = [
    ("pr2/pr2.urdf", "head_pan_joint", "head_tilt_joint", "high_def_optical_frame", ()),
    ("tiago/tiago.urdf", "head_1_joint", "head_2_joint", "xtion_rgb_optical_frame", ()),
    ("nao/nao.urdf", "HeadYaw", "HeadPitch", "CameraTop_optical_frame", ()),
    ("pepper/pepper.urdf", "HeadYaw", "HeadPitch", "CameraTop_optical_frame", ()),
    # the colour imager of the Orbbec unit, not the unit's own rgbd_optical_frame (12.5 mm aside)
    ("talos/talos_reduced.urdf", "head_1_joint", "head_2_joint", "rgbd_rgb_optical_frame", ()),
    # a 4-joint neck (NeckYaw, NeckPitch, HeadPitch, HeadRoll): yaw and head pitch turn the gaze
    ("romeo/romeo.urdf", "NeckYaw", "HeadPitch", "CameraLeft_frame", ("NeckPitch", "HeadRoll")),
]


@pytest.mark.parametrize("rel, pan, tilt, camera, inner", LOADED, ids=[c[0].split("/")[0] for c in LOADED])
def test_published_urdf_loads_and_solves_exactly_by_its_own_fk(rel, pan, tilt, camera, inner, cases_scale):
    from conftest import scaled

    path = DATA / rel
    loaded = gazectl.load_urdf(path)  # as published: no names given
    head, rec = loaded.head, loaded.recognition
    assert isinstance(head, gazectl.PanTiltHead)
    assert rec.neck_joints == (pan, tilt) and rec.camera_frames == (camera,), rec.describe()
    if inner:
        notes = " ".join(rec.notes)
        assert all(repr(j) in notes for j in inner) and "neck_joints=[pan, tilt]" in notes, rec.notes
    axis = _axis_of(rec.optical_axes[0])

    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    n = scaled(400, cases_scale)
    T, r, ok = _solve(head, n, seed=sum(map(ord, rel)))
    iq = {j: model.joints[model.getJointId(j)].idx_q for j in (pan, tilt)}
    worst = 0.0
    for i in ok:
        q = pin.neutral(model)  # every other joint at 0, as the head holds them
        q[iq[pan]], q[iq[tilt]] = r.q[i, 0], r.q[i, 1]
        pin.framesForwardKinematics(model, data, q)
        M = (data.oMf[model.getFrameId(rec.base)].inverse() * data.oMf[model.getFrameId(camera)]).homogeneous
        worst = max(worst, _angle(M[:3, :3] @ axis, T[i] - M[:3, 3]))
    print(f"\n  {rel}: {len(ok)} of {n} targets solved, worst optical-axis error by the file's Pinocchio FK "
          f"{worst:.2e} rad")
    assert worst <= TOL, worst


def test_rgbd_unit_frame_is_not_its_colour_camera():
    """TALOS's Orbbec unit: 'rgbd_optical_frame' (the unit) ranks after 'rgbd_rgb_optical_frame'
    (its colour imager); "rgbd" is not read as "rgb"."""
    cands = gazectl.load_urdf(DATA / "talos" / "talos_reduced.urdf").recognition.camera_candidates[0]
    order = [c.split(":")[0] for c in cands]
    assert cands[0].startswith("rgbd_rgb_optical_frame: a colour (rgb) optical frame")
    assert order.index("rgbd_optical_frame") > 0 and "colour" not in cands[order.index("rgbd_optical_frame")]


# ---- refused: what the message says, and what to do ---------------------------------------------------
def test_baxter_single_head_joint_is_refused_with_why_and_what_to_do():
    """Baxter's head has one joint (head_pan; head_nod is fixed in the published file): refused,
    saying why one joint cannot aim a gaze and what a gaze needs; naming it alone is refused too."""
    path = DATA / "baxter" / "baxter.urdf"
    with pytest.raises(ValueError) as e:
        gazectl.load_urdf(path)
    msg = str(e.value)
    assert "one joint ('head_pan') for the head" in msg
    assert "turns the camera about one axis only" in msg and "a gaze needs two joints (a pan and a tilt)" in msg
    assert "neck_joints=[pan, tilt]" in msg and "available revolute joints: ['head_pan'," in msg
    with pytest.raises(ValueError, match=r"neck_joints must name 2 .* got 1.*one axis"):
        gazectl.load_urdf(path, neck_joints=["head_pan"])


T1 = DATA / "booster_t1" / "t1.xml"
T1_NECK = ["AAHead_yaw", "Head_pitch"]


def test_booster_t1_refusal_gives_the_naming_that_loads_it():
    """Booster T1 (MuJoCo Menagerie): 'AAHead_yaw' is not a name the loader knows, 'Head_pitch' is.
    The refusal says so and gives the one line that loads it, which does."""
    with pytest.raises(ValueError) as e:
        gazectl.load_mjcf(T1)
    msg = str(e.value)
    assert "one head joint recognised by its name ('Head_pitch')" in msg and "'AAHead_yaw'" in msg
    assert f"load it with neck_joints={T1_NECK!r}" in msg, msg
    assert "turns the camera about one axis only" not in msg  # it is not a one-joint head
    loaded = gazectl.load_mjcf(T1, neck_joints=T1_NECK)
    assert isinstance(loaded.head, gazectl.PanTiltHead) and loaded.recognition.neck_joints == tuple(T1_NECK)
    # its effort limits are the joints' actuatorfrcrange (7 N m; read by MuJoCo itself), not placeholders
    import mujoco

    m = mujoco.MjModel.from_xml_path(str(T1))
    want = [float(abs(m.jnt_actfrcrange[m.joint(n).id]).max()) for n in T1_NECK]
    assert np.allclose(loaded.head.effort_limit, want) and min(want) > 0
    assert not any("no effort limit" in n for n in loaded.recognition.notes), loaded.recognition.notes


def test_booster_t1_with_its_names_solves_exactly_by_mujoco():
    """Booster T1 with neck_joints=['AAHead_yaw', 'Head_pitch']: the root <freejoint/> is the moving
    base 'Trunk'; the file declares no camera, so the head body 'H2' is aimed along its forward axis
    (+x) and the recognition says so. MuJoCo's mj_kinematics of the file, the trunk anywhere in the
    world: H2's +x passes through each solved target within 1e-9 rad."""
    import mujoco

    loaded = gazectl.load_mjcf(T1, neck_joints=T1_NECK)
    head, rec = loaded.head, loaded.recognition
    assert rec.base == "Trunk" and rec.camera_frames == ("H2",)
    assert rec.camera_candidates[0][0].startswith("H2: no camera frame on the head")
    axis = _axis_of(rec.optical_axes[0])
    m = mujoco.MjModel.from_xml_path(str(T1))
    d = mujoco.MjData(m)
    base = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "Trunk")
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "H2")
    adr = [m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)] for j in T1_NECK]
    T, r, ok = _solve(head, 300, seed=11)
    rng = np.random.default_rng(11)
    worst = 0.0
    for i in ok:
        mujoco.mj_resetData(m, d)
        d.qpos[:3] = rng.uniform(-1, 1, 3)
        qw = rng.normal(size=4)
        d.qpos[3:7] = qw / np.linalg.norm(qw)
        d.qpos[adr[0]], d.qpos[adr[1]] = r.q[i, 0], r.q[i, 1]
        mujoco.mj_kinematics(m, d)
        t_world = d.xpos[base] + d.xmat[base].reshape(3, 3) @ T[i]
        worst = max(worst, _angle(d.xmat[body].reshape(3, 3) @ axis, t_world - d.xpos[body]))
    print(f"\n  booster_t1: {len(ok)} of 300 targets solved, worst axis error by MuJoCo's FK {worst:.2e} rad")
    assert worst <= TOL, worst


def test_every_published_folder_has_its_licence_and_attribution():
    """Each robot folder ships its file(s), LICENSE and ATTRIBUTION.md naming the source and licence."""
    folders = sorted(p for p in DATA.iterdir() if p.is_dir())
    assert len(folders) >= 10
    for f in folders:
        assert (f / "LICENSE").is_file() and (f / "ATTRIBUTION.md").is_file(), f
        text = (f / "ATTRIBUTION.md").read_text()
        assert "Licence" in text and "commit" in text, f
        assert any(p.suffix in (".urdf", ".xml") for p in f.iterdir()), f
