"""The stateful gaze controller (gazectl.GazeController): each command checked through FK."""

import math

import numpy as np
import pytest

import gazectl
from gazectl import GazeController, Intrinsics, Status

TOL = 1e-9
REACHED = (Status.OK, Status.NECK_LIMITED)


@pytest.fixture(scope="module")
def stereo():
    return gazectl.icub_stereo()


def _errors(stereo, q, t):
    F = stereo.fk(q)
    out = []
    for k in ("eye_right", "eye_left"):
        H = F[k]
        d = np.asarray(t) - H[:3, 3]
        z = H[:3, 2]
        out.append(math.atan2(np.linalg.norm(np.cross(z, d)), float(z @ d)))
    return out


def _targets(c, rng, n, r=(0.3, 2.5), az=60, el=40):
    o, R = c.gaze_origin, c.gaze_frame
    for _ in range(n):
        a, e = np.radians(rng.uniform(-az, az)), np.radians(rng.uniform(-el, el))
        d = rng.uniform(*r)
        yield o + d * (R @ np.array([math.cos(e) * math.sin(a), -math.sin(e), math.cos(e) * math.cos(a)]))


def _settle(c):
    for _ in range(2):
        c.update(c.goal["q"], np.zeros(6))


def test_module_and_defaults(stereo):
    c = GazeController(stereo=stereo, rate=1000.0)
    assert c.rate == 1000.0
    assert c.intrinsics("right") == Intrinsics(257.0, 257.0, 160.0, 120.0)
    # iCub: gaze frame z ahead (-x root), x right (+y root), y down (-z root)
    assert np.allclose(c.gaze_frame, [[0, 0, -1], [1, 0, 0], [0, -1, 0]], atol=1e-12)
    assert c.half_baseline == pytest.approx(0.034, abs=1e-3)
    # No command: holds the measured posture.
    q = np.array([0.1, 0.0, -0.2, 0.05, 0.1, 0.2])
    assert np.array_equal(c.update(q, np.zeros(6)), q)


def test_look_at_point(stereo):
    c = GazeController(stereo)
    rng = np.random.default_rng(1)
    n_ok = 0
    for t in _targets(c, rng, 300):
        c.look_at_point(t)
        q = c.update(c.goal["q"], np.zeros(6))
        if c.goal["status"] not in REACHED:
            continue
        n_ok += 1
        assert max(_errors(stereo, q, t)) <= TOL
        assert np.linalg.norm(c.fixation_point() - t) < 1e-9
    assert n_ok > 250


def test_look_at_angles_absolute_and_relative(stereo):
    c = GazeController(stereo)
    rng = np.random.default_rng(2)
    n_ok = 0
    for _ in range(200):
        cmd = np.radians([rng.uniform(-30, 30), rng.uniform(-25, 25), rng.uniform(4, 25)])
        c.look_at_angles(*cmd)
        _settle(c)
        if c.goal["status"] not in REACHED:
            continue
        n_ok += 1
        cur = np.array(c.angles())
        assert np.max(np.abs(cur - cmd)) <= TOL
        rel = np.radians([rng.uniform(-8, 8), rng.uniform(-6, 6), rng.uniform(-3, 3)])
        c.look_at_angles(*rel, relative=True)
        t_rel = c.target
        c.look_at_angles(*(cur + rel))
        assert np.linalg.norm(t_rel - c.target) < 1e-12
        _settle(c)
        if c.goal["status"] in REACHED:
            assert np.max(np.abs(np.array(c.angles()) - (cur + rel))) <= TOL
    assert n_ok > 150


def test_look_at_pixel(stereo):
    c = GazeController(stereo)
    c.set_intrinsics("left", Intrinsics(fx=300.0, fy=280.0, cx=150.0, cy=130.0))
    rng = np.random.default_rng(3)
    n_fix = 0
    for k in range(300):
        q = np.concatenate([rng.uniform(-0.4, 0.4, 5), [rng.uniform(0, 0.3)]])
        c.set_state(q)
        eye = ("right", "left")[k % 2]
        K = c.intrinsics(eye)
        u, v, z = rng.uniform(0, 320), rng.uniform(0, 240), rng.uniform(0.3, 2.3)
        c.look_at_pixel(eye, u, v, z)
        # Project through that eye's FK at the posture the pixel was seen from.
        H = stereo.fk(q)[f"eye_{eye}"]
        p = H[:3, :3].T @ (c.target - H[:3, 3])
        assert p[2] == pytest.approx(z, abs=1e-12)
        assert math.hypot(K.fx * p[0] / p[2] + K.cx - u, K.fy * p[1] / p[2] + K.cy - v) <= 1e-6
        if c.goal["status"] in REACHED:  # at the goal both axes pass through it: the principal point
            n_fix += 1
            assert max(_errors(stereo, c.goal["q"], c.target)) <= TOL
            pu, pv, _ = c.project(eye, c.target, c.goal["q"])
            assert math.hypot(pu - K.cx, pv - K.cy) <= 1e-6
        c.look_at_pixel(eye, K.cx, K.cy, z)  # the principal point is the optical axis
        assert np.linalg.norm(c.target - (H[:3, 3] + z * H[:3, 2])) < 1e-12
    assert n_fix > 100
    # u right, v down (iCub root: y right, z up), zero posture, right eye
    c.set_state(np.zeros(6))
    c.look_at_pixel("right", 300, 120, 1.0)
    assert c.target[1] > 0.13
    c.look_at_pixel("right", 160, 230, 1.0)
    assert c.target[2] < 0.25


@pytest.mark.parametrize("joint", ["neck_pitch", "neck_roll", "neck_yaw"])
def test_block_and_bind_neck(stereo, joint):
    j = ("neck_pitch", "neck_roll", "neck_yaw").index(joint)
    c = GazeController(stereo)
    lo, hi = stereo.lower[j], stereo.upper[j]
    value = lo + 0.6 * (hi - lo)
    c.block_neck(joint, value)
    assert c.neck_range(j) == (value, value)
    rng = np.random.default_rng(10 + j)
    fixated = 0
    for t in _targets(c, rng, 300, az=70, el=50):
        c.look_at_point(t)
        qm = np.concatenate([rng.uniform(-0.3, 0.3, 5), [rng.uniform(0, 0.2)]])
        qm[j] = value
        q1 = c.update(qm, np.zeros(6))
        q2 = c.update(c.goal["q"], np.zeros(6))
        assert q1[j] == value and q2[j] == value
        if c.goal["status"] in REACHED:  # within the eyes' range from the blocked neck
            fixated += 1
            assert max(_errors(stereo, q2, t)) <= TOL
    assert fixated > 60
    blo, bhi = lo + 0.4 * (hi - lo), lo + 0.6 * (hi - lo)
    c.bind_neck(j, blo, bhi)
    for t in _targets(c, rng, 200, az=70, el=50):
        c.look_at_point(t)
        q = c.update(c.goal["q"], np.zeros(6))
        assert blo <= q[j] <= bhi
    c.clear_neck(j)
    assert c.neck_range(j) == (lo, hi)


def test_motion_done(stereo):
    c = GazeController(stereo)
    c.set_state(np.zeros(6))
    assert c.motion_done()
    c.look_at_angles(math.radians(20), math.radians(10), math.radians(10))
    assert not c.motion_done(1e-3, 1e-2)
    c.update(c.goal["q"], np.full(6, 0.1))
    assert not c.motion_done(1e-3, 1e-2)
    c.update(c.goal["q"], np.zeros(6))
    assert c.motion_done(1e-9, 0.0)


def test_update_torques(stereo):
    law = gazectl.ControllerConfig.paper()
    c = GazeController(stereo, law=law)
    c.look_at_point([-1.0, 0.2, 0.4])
    M = 0.01 * np.eye(5)
    out = c.update_torques("right", np.zeros(5), np.zeros(5), M, np.zeros(5))
    assert out["tau"].shape == (5,) and np.all(np.isfinite(out["tau"]))
    assert np.allclose(out["q_des"][:3], c.goal["q"][:3], atol=1e-12)
    neck, eye, switch = law._law_args()
    tau, _, _ = gazectl._core.smc_law(np.zeros(5), np.zeros(5), out["q_des"], M, np.zeros(5),
                                      stereo.right.effort_limit, neck, eye, switch)
    assert np.array_equal(tau, out["tau"])


def test_bad_input(stereo):
    c = GazeController(stereo)
    nan = float("nan")
    cases = [
        (lambda: c.look_at_point([0.0, nan, 0.0]), "point"),
        (lambda: c.look_at_angles(nan, 0.0, 0.1), "azimuth"),
        (lambda: c.look_at_angles(0.0, nan, 0.1), "elevation"),
        (lambda: c.look_at_angles(0.0, 0.0, nan), "vergence"),
        (lambda: c.look_at_angles(0.0, 0.0, 0.0), "vergence"),
        (lambda: c.look_at_pixel("right", nan, 1.0, 1.0), "u"),
        (lambda: c.look_at_pixel("right", 1.0, nan, 1.0), "v"),
        (lambda: c.look_at_pixel("right", 1.0, 1.0, 0.0), "depth"),
        (lambda: c.look_at_pixel("right", 1.0, 1.0, -2.0), "depth"),
        (lambda: c.look_at_pixel("middle", 1.0, 1.0, 1.0), "eye"),
        (lambda: c.block_neck("neck_pitch", float(stereo.upper[0]) + 0.1), "value"),
        (lambda: c.block_neck(2, nan), "value"),
        (lambda: c.block_neck("nose", 0.0), "joint"),
        (lambda: c.bind_neck(1, 0.2, 0.1), "lower"),
        (lambda: c.bind_neck(1, 0.0, float(stereo.upper[1]) + 0.1), "upper"),
        (lambda: c.set_intrinsics("left", Intrinsics(fx=0.0)), "fx"),
        (lambda: c.update(np.full(6, nan), np.zeros(6)), "q[0]"),
        (lambda: c.update(np.zeros(5), np.zeros(6)), "q"),
        (lambda: c.motion_done(nan, 0.1), "gaze_tol"),
        (lambda: GazeController(stereo, rate=0.0), "rate"),
    ]
    for f, field in cases:
        with pytest.raises(ValueError, match=field.replace("[", r"\[").replace("]", r"\]")):
            f()
