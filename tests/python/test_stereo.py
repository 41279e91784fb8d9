"""Both eyes from Python: the stereo IK on many seeded targets, checked through FK."""

from __future__ import annotations

import math

import numpy as np
import pytest

import gazectl
from gazectl import Status

from conftest import scaled
from helpers import angle, random_targets

TOL = 1e-9


@pytest.fixture(scope="module")
def stereo():
    return gazectl.icub_stereo()


def _closest_mid(p, u, q, v):
    r = p - q
    b, d, e = u @ v, u @ r, v @ r
    den = 1 - b * b
    return 0.5 * ((p + (b * e - d) / den * u) + (q + (e - b * d) / den * v))


def test_random_targets(stereo, cases_scale):
    """>= 100,000 targets at 0.2-3 m: ok => both gaze errors <= 1e-9 rad and the fixation point
    within 1e-9 m of the target; all joints and both eye pans within limits."""
    n = scaled(100_000, cases_scale)
    T = random_targets(stereo.right, n, seed=77, r=(0.2, 3.0))
    res = stereo.solve_batch(T)
    assert np.all(np.isfinite(res.q))
    assert np.all(res.q >= stereo.lower) and np.all(res.q <= stereo.upper)
    pan_r, pan_l = res.q[:, 4] - 0.5 * res.q[:, 5], res.q[:, 4] + 0.5 * res.q[:, 5]
    assert np.all(np.abs(pan_r) <= stereo.right.upper[4] + 1e-15) and np.all(np.abs(pan_l) <= stereo.left.upper[4] + 1e-15)
    reached = (res.status == Status.OK) | (res.status == Status.NECK_LIMITED)
    assert reached.mean() > 0.5
    assert res.gaze_error_right[reached].max() <= TOL and res.gaze_error_left[reached].max() <= TOL
    assert res.fixation_error[reached].max() <= 1e-9
    assert np.all(res.q[reached, 5] > 0)  # converging
    # Independent check through FK on a sample.
    for i in np.flatnonzero(reached)[: scaled(2000, cases_scale)]:
        f = stereo.fk(res.q[i])
        er, el = f["eye_right"], f["eye_left"]
        assert angle(er[:3, 2], T[i] - er[:3, 3]) <= TOL and angle(el[:3, 2], T[i] - el[:3, 3]) <= TOL
        mid = _closest_mid(er[:3, 3], er[:3, 2], el[:3, 3], el[:3, 2])
        assert np.linalg.norm(mid - T[i]) <= 1e-9


def test_symmetric_vergence_and_too_close(stereo):
    f0 = stereo.fk(np.zeros(6))
    hc, fwd = f0["head_center"][:3, 3], f0["head_center"][:3, 2]
    half_baseline = 0.5 * np.linalg.norm(f0["eye_right"][:3, 3] - f0["eye_left"][:3, 3])
    assert math.isclose(half_baseline, 0.034, rel_tol=1e-12)
    for d in (2.0, 0.5, 0.2, 0.1):
        r = stereo.solve(hc + d * fwd)
        assert r.status is Status.OK
        assert abs(r.q[4]) < 1e-12 and math.isclose(r.q[5], 2 * math.atan(0.034 / d), rel_tol=1e-12)
    r = stereo.solve(hc + 0.05 * fwd)  # would need more than iCub's 45 deg of vergence
    assert r.status is Status.TARGET_TOO_CLOSE and "eye_vergence" in r.limited
    assert math.isclose(r.q[5], math.radians(45), rel_tol=1e-12)
    assert stereo.solve([math.nan, 0, 0]).status is Status.INVALID_INPUT


def test_measured_neck(stereo):
    T = random_targets(stereo.right, 2000, seed=5, r=(0.3, 2.0), az_deg=40, el_deg=25)
    neck = np.random.default_rng(1).uniform(-0.1, 0.1, size=(2000, 3))
    res = stereo.solve_batch(T, neck)
    reached = (res.status == Status.OK) | (res.status == Status.NECK_LIMITED)
    assert reached.mean() > 0.5  # the rest: the eyes cannot reach from that neck (tilt tops out at 15 deg)
    assert np.all(res.status[~reached] == Status.GAZE_UNREACHABLE)
    for i in np.flatnonzero(reached)[:300]:
        q = res.q[i].copy()
        q[:3] = neck[i]
        f = stereo.fk(q)
        assert angle(f["eye_right"][:3, 2], T[i] - f["eye_right"][:3, 3]) <= TOL


def test_level_against_another_vertical():
    """`up`: the eye baseline is levelled against the given vertical (e.g. gravity on a tilted torso)."""
    m = gazectl.icub()
    up = np.array([0.2, -0.15, 1.0])
    up /= np.linalg.norm(up)
    T = random_targets(m, 5000, seed=9, r=(0.3, 2.5), az_deg=40, el_deg=25)
    res = m.solve_batch(T, up=up)
    ok = res.status == Status.OK
    assert ok.mean() > 0.5 and np.abs(res.side_tilt[ok]).max() <= TOL and res.face_error[ok].max() <= TOL
    for i in np.flatnonzero(ok)[:200]:
        lateral = m.fk(res.q[i])["head_center"][:3, 0]
        assert abs(lateral @ up) <= TOL
    with pytest.raises(ValueError, match="up must be a finite, non-zero vector"):
        m.solve([-1, 0, 0.4], up=[0, 0, 0])


def test_batch_threads_and_shapes(stereo):
    T = random_targets(stereo.right, 20_000, seed=12, r=(0.2, 3.0))
    T[::501] = math.nan
    a, b = stereo.solve_batch(T), stereo.solve_batch(T, threads=1)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.status, b.status)
    np.testing.assert_array_equal(a.fixation_error, b.fixation_error)
    assert np.all(a.status[::501] == Status.INVALID_INPUT)
    with pytest.raises(ValueError, match=r"neck must have shape \(3,\) or \(20000, 3\)"):
        stereo.solve_batch(T, neck=np.zeros((2, 3)))
    with pytest.raises(ValueError, match="threads must be an integer >= 0"):
        stereo.solve_batch(T, threads=-2)
