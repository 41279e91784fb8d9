"""The rendered eye cameras and the ball detector, against the camera model's ground truth."""

import math

import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("cv2")

import gazectl  # noqa: E402
from gazectl.vision import BallDetector, Scene, TargetKalman, triangulate  # noqa: E402
from gazectl.vision.cameras import EyeCameras  # noqa: E402


@pytest.fixture(scope="module")
def stereo_cams():
    with EyeCameras(gazectl.icub_stereo(), Scene(clutter=6, seed=3)) as c:
        yield c


def _random_posture(ctl, rng):
    lo, hi = np.asarray(ctl.lower), np.asarray(ctl.upper)
    q = rng.uniform(0.5 * lo, 0.5 * hi)
    if ctl.stereo:
        q[5] = rng.uniform(0.0, 0.3)  # vergence
    return q


def test_camera_pose_is_the_models_eye_pose(stereo_cams):
    """MuJoCo's camera (the MJCF) and gazectl's FK put a point at the same pixel (1e-6 px), on random
    postures and points: the ground truth the detector is checked against is the camera model."""
    rng = np.random.default_rng(0)
    ctl = gazectl.GazeController(gazectl.icub_stereo())
    for e in ctl.eyes:
        ctl.set_intrinsics(e, stereo_cams.intrinsics(e))
    for _ in range(50):
        q = _random_posture(ctl, rng)
        stereo_cams.pose(ctl.to_motors(q))
        p = ctl.pixel_point("right", rng.uniform(0, 320), rng.uniform(0, 240), rng.uniform(0.3, 2.0), q)
        for e in ctl.eyes:
            a, b = np.array(stereo_cams.project(e, p)), np.array(ctl.project(e, p, q))
            assert np.max(np.abs(a - b)) < 1e-6, (e, a, b)


@pytest.mark.parametrize("seed", range(3))
def test_detector_within_one_pixel_of_the_projected_centre(stereo_cams, seed):
    """On rendered frames (both eyes, clutter), the ball at random pixels (whole in the image) of a
    random posture, at the scenarios' distances (0.4-1.2 m), above the floor: the detected centre lies within 1 px
    of the ball centre's projection, and the distance from its size within 4 %."""
    rng = np.random.default_rng(100 + seed)
    ctl = gazectl.GazeController(gazectl.icub_stereo())
    det = BallDetector(stereo_cams.scene.ball_rgb)
    R = stereo_cams.scene.ball_radius
    errs, derr, plain = [], [], []
    for _ in range(14):
        q = _random_posture(ctl, rng)
        z = rng.uniform(0.4, 1.2)
        r_px = 257.0 * R / z
        m = r_px + 3
        u, v = rng.uniform(m, 320 - m), rng.uniform(m, 240 - m)
        for e in ctl.eyes:
            ctl.set_intrinsics(e, stereo_cams.intrinsics(e))
        ball = ctl.pixel_point("right", u, v, z, q)
        up = -np.asarray(ctl.gaze_frame)[:, 1]
        if (ball - np.asarray(ctl.gaze_origin)) @ up < -stereo_cams.scene.floor_below + 2 * R:
            continue  # in the floor
        imgs = stereo_cams.render(ctl.to_motors(q), ball)
        for e in ctl.eyes:
            tu, tv, tz = stereo_cams.project(e, ball)
            if not (m < tu < 320 - m and m < tv < 240 - m and tz > 0):
                continue  # the other eye may not see all of it
            d = det.detect(imgs[e], stereo_cams.intrinsics(e))
            assert d.seen, (e, d.reason)
            errs.append(math.hypot(d.u - tu, d.v - tv))
            plain.append(math.hypot(d.centroid_u - tu, d.centroid_v - tv))
            p_cam, _ = stereo_cams.camera_pose(e)
            derr.append(abs(d.distance(R) / np.linalg.norm(ball - p_cam) - 1.0))
    assert len(errs) >= 12
    assert max(errs) < 1.0, max(errs)
    assert max(derr) < 0.04, max(derr)
    print(f"detector error: median {np.median(errs):.3f} px, max {max(errs):.3f} px (blob centroid: max "
          f"{max(plain):.3f} px); distance from size: max {100 * max(derr):.2f} %")


def test_detector_bad_input():
    det = BallDetector()
    assert not det.detect(None).seen and "no image" in det.detect(None).reason
    black = det.detect(np.zeros((120, 160, 3), np.uint8))
    assert not black.seen and "black frame" in black.reason
    grey = det.detect(np.full((120, 160, 3), 128, np.uint8))
    assert not grey.seen and "colour" in grey.reason
    with pytest.raises(TypeError, match="numpy array"):
        det.detect([[1, 2, 3]])
    with pytest.raises(ValueError, match="uint8"):
        det.detect(np.zeros((12, 16, 3), np.float32))
    with pytest.raises(ValueError, match=r"\(H, W, 3\)"):
        det.detect(np.zeros((12, 16), np.uint8))
    with pytest.raises(ValueError, match="saturation"):
        BallDetector((0.5, 0.5, 0.5))
    with pytest.raises(ValueError, match="min_area"):
        BallDetector(min_area=0)


def test_detector_on_drawn_discs_and_border():
    """Discs at random sub-pixel centres (a pixel is coloured when its centre is inside): the
    centroid within 0.2 px (the pixel grid's own quantisation of a disc of radius >= 6 px); a disc cut by the border is flagged and its confidence halved."""
    rng = np.random.default_rng(5)
    det = BallDetector((1.0, 0.0, 0.0), sphere_correction=False)
    jj, ii = np.meshgrid(np.arange(160) + 0.5, np.arange(120) + 0.5)

    def disc(cu, cv, r):
        img = np.full((120, 160, 3), 90, np.uint8)
        img[(jj - cu) ** 2 + (ii - cv) ** 2 <= r * r] = (230, 20, 20)
        return img

    for _ in range(30):
        cu, cv, r = rng.uniform(30, 130), rng.uniform(30, 90), rng.uniform(6, 20)
        d = det.detect(disc(cu, cv, r))
        assert d.seen and math.hypot(d.u - cu, d.v - cv) < 0.2 and not d.truncated
        assert abs(d.radius / r - 1) < 0.05
    d = det.detect(disc(2.0, 60.0, 10.0))
    assert d.truncated and d.confidence <= 0.5


def test_triangulate_random_rays():
    rng = np.random.default_rng(1)
    for _ in range(200):
        p = rng.normal(size=3)
        o1, o2 = p + rng.normal(size=3) * 2, p + rng.normal(size=3) * 2
        got, gap = triangulate(o1, (p - o1) * rng.uniform(0.1, 3), o2, (p - o2) * rng.uniform(0.1, 3))
        assert np.linalg.norm(got - p) < 1e-9 and gap < 1e-9
    assert triangulate(np.zeros(3), [1, 0, 0], [0, 1, 0], [1, 0, 0]) is None  # parallel
    assert triangulate(np.zeros(3), [1, 0, 0], [2, 1, 0], [0, 1, 0]) is None  # meet behind the second


def _numpy_kalman(ts, zs, R, q, s0):
    """An independent constant-velocity Kalman filter (plain numpy)."""
    x = np.r_[zs[0], np.zeros(3)]
    P = np.zeros((6, 6))
    P[:3, :3] = R
    P[3:, 3:] = s0 ** 2 * np.eye(3)
    H = np.hstack([np.eye(3), np.zeros((3, 3))])
    for i in range(1, len(ts)):
        dt = ts[i] - ts[i - 1]
        F = np.eye(6)
        F[:3, 3:] = dt * np.eye(3)
        Q = np.block([[dt ** 3 / 3 * np.eye(3), dt ** 2 / 2 * np.eye(3)], [dt ** 2 / 2 * np.eye(3), dt * np.eye(3)]]) * q
        x, P = F @ x, F @ P @ F.T + Q
        K = P @ H.T @ np.linalg.inv(H @ P @ H.T + R)
        x, P = x + K @ (zs[i] - H @ x), (np.eye(6) - K @ H) @ P
    return x


@pytest.mark.parametrize("seed", range(5))
def test_kalman_agrees_with_an_independent_filter_and_predicts(seed):
    rng = np.random.default_rng(seed)
    p0, v = rng.normal(size=3), rng.normal(size=3)
    ts = np.cumsum(rng.uniform(0.02, 0.05, 40))
    R = np.diag(rng.uniform(1e-6, 1e-4, 3))
    zs = p0 + np.outer(ts, v) + rng.multivariate_normal(np.zeros(3), R, len(ts))
    kf = TargetKalman(accel_psd=0.5, initial_speed_sigma=2.0)
    for t, z in zip(ts, zs):
        kf.update(t, z, R)
    x = _numpy_kalman(ts, zs, R, 0.5, 2.0)
    assert np.allclose(kf.predict(ts[-1]), x[:3], atol=1e-9) and np.allclose(kf.velocity, x[3:], atol=1e-9)
    # the prediction 0.1 s ahead: where the target is then, within the noise
    assert np.linalg.norm(kf.predict(ts[-1] + 0.1) - (p0 + (ts[-1] + 0.1) * v)) < 0.05
    with pytest.raises(RuntimeError, match="no measurement"):
        TargetKalman().predict(0.0)
    with pytest.raises(ValueError, match="finite"):
        kf.update(ts[-1] + 1, [np.nan, 0, 0], R)
