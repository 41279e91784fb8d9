"""More head shapes from robot files (issue 21, item 2): a 3-joint neck without eyes, and a head
with one joint.

* A 3-joint neck whose cameras are fixed to the head (iCub's published file with its eye joints made
  fixed, as icub-models' own iCub files have them): it loads as a head with the middle joint held (no
  side tilt: the virtual face the paper uses for iCub's roll), the gaze turned by the other two in
  closed form, and the recognition says so. On seeded random targets the solved joint angles, put
  into Pinocchio's FK of the file itself (the roll at its held angle), send the camera's optical axis
  through the target within 1e-9 rad: with the roll at 0 and held at 0.1 rad. The camera is the eye's
  frame, not the head's IMU.
* A head with one joint is refused with what a gaze needs and what to do.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import gazectl
from gazectl import Status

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


def _targets(head, n: int, seed: int) -> np.ndarray:
    """n targets 0.5-3 m ahead of the head's camera at zero, within +-40 deg azimuth and +-25 deg elevation."""
    rng = np.random.default_rng(seed)
    o, d = head.gaze_ray(np.zeros(2))
    up = np.array([0.0, 0.0, 1.0])
    left = np.cross(up, d)
    left /= np.linalg.norm(left)
    u = np.cross(d, left)
    az, el = np.radians(rng.uniform(-40, 40, n)), np.radians(rng.uniform(-25, 25, n))
    dirs = (np.cos(el) * np.cos(az))[:, None] * d + (np.cos(el) * np.sin(az))[:, None] * left + np.sin(el)[:, None] * u
    return o + rng.uniform(0.5, 3.0, n)[:, None] * dirs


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

    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    root = model.frames[model.getFrameId(rec.base)] if rec.base != "world" else None
    n = scaled(1000, cases_scale)
    T = _targets(head, n, seed=int(roll * 100) + 5)
    r = head.solve_batch(T)
    ok = np.flatnonzero(r.status == Status.OK)
    assert len(ok) > 0.5 * n, np.unique(r.status, return_counts=True)
    worst = 0.0
    for i in ok[:400]:
        q = pin.neutral(model)
        for name, v in (("neck_pitch", r.q[i, 0]), ("neck_roll", roll), ("neck_yaw", r.q[i, 1])):
            q[model.joints[model.getJointId(name)].idx_q] = v
        pin.framesForwardKinematics(model, data, q)
        M = data.oMf[model.getFrameId(cam)]
        if root is not None:
            M = data.oMf[model.getFrameId(rec.base)].inverse() * M
        H = M.homogeneous
        v = T[i] - H[:3, 3]
        worst = max(worst, math.atan2(float(np.linalg.norm(np.cross(H[:3, 2], v))), float(H[:3, 2] @ v)))
    print(f"\n  iCub without eyes, roll held at {roll}: {len(ok)} of {n} targets solved, worst axis error by the "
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
