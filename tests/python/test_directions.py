"""Look along a direction (a target at infinity) and huge finite targets, from Python: seeded
directions over the whole sphere, checked through FK and against the point solve far along them."""

from __future__ import annotations

import numpy as np
import pytest

import gazectl
from gazectl import Status

from conftest import scaled
from helpers import angle

TOL = 1e-9


@pytest.fixture(scope="module")
def model():
    return gazectl.icub()


@pytest.fixture(scope="module")
def stereo():
    return gazectl.icub_stereo()


def _dirs(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    return d * 10.0 ** rng.uniform(-3, 3, size=(n, 1))  # any length


def _reached(status: np.ndarray) -> np.ndarray:
    return (status == Status.OK) | (status == Status.NECK_LIMITED)


def test_directions_one_eye(model, cases_scale):
    """>= 100,000 directions: never NaN, within limits; reached => the optical axis (by FK, on a
    sample; the reported error on all) parallel to d within 1e-9 rad; ok => the face too; and the
    point solve of hc + 1e12 d (the independent route) gives the same status and angles."""
    n = scaled(100_000, cases_scale)
    D = _dirs(n, seed=5)
    U = D / np.linalg.norm(D, axis=1, keepdims=True)
    res = model.solve_direction_batch(D)
    assert np.all(np.isfinite(res.q)) and np.all(np.isfinite(res.gaze_error)) and np.all(np.isfinite(res.face_error))
    assert np.all(res.q >= model.lower) and np.all(res.q <= model.upper)
    assert not np.any((res.status == Status.TARGET_TOO_CLOSE) | (res.status == Status.INVALID_INPUT))
    reached = _reached(res.status)
    ok = res.status == Status.OK
    assert ok.mean() > 0.05 and reached.mean() > 0.3
    assert res.gaze_error[reached].max() <= TOL
    assert res.face_error[ok].max() <= TOL and np.abs(res.side_tilt[ok]).max() <= TOL
    for i in np.flatnonzero(reached)[: scaled(2000, cases_scale)]:
        f = model.fk(res.q[i])
        assert angle(f["eye"][:3, 2], U[i]) <= TOL
        if res.status[i] == Status.OK:
            assert angle(f["head_center"][:3, 2], U[i]) <= TOL
    hc = model.fk(np.zeros(5))["head_center"][:3, 3]
    far = model.solve_batch(hc + 1e12 * U)
    assert np.mean(far.status == res.status) > 0.999
    assert np.abs(far.q[reached] - res.q[reached]).max() <= TOL
    # single call == batch row
    for i in range(0, n, max(1, n // 50)):
        r = model.solve_direction(D[i])
        assert np.array_equal(r.q, res.q[i]) and r.status == res.status[i]


def test_directions_stereo(stereo, cases_scale):
    """Both eyes: reached => both optical axes parallel to d (FK) and vergence 0; the same as the
    stereo point solve far along d."""
    n = scaled(100_000, cases_scale)
    D = _dirs(n, seed=6)
    U = D / np.linalg.norm(D, axis=1, keepdims=True)
    res = stereo.solve_direction_batch(D)
    assert np.all(np.isfinite(res.q)) and np.all(res.q >= stereo.lower) and np.all(res.q <= stereo.upper)
    reached = _reached(res.status)
    assert reached.mean() > 0.3
    assert np.all(res.q[reached, 5] == 0.0)
    assert res.gaze_error_right[reached].max() <= TOL and res.gaze_error_left[reached].max() <= TOL
    for i in np.flatnonzero(reached)[: scaled(1000, cases_scale)]:
        f = stereo.fk(res.q[i])
        assert angle(f["eye_right"][:3, 2], U[i]) <= TOL and angle(f["eye_left"][:3, 2], U[i]) <= TOL
    hc = stereo.fk(np.zeros(6))["head_center"][:3, 3]
    far = stereo.solve_batch(hc + 1e12 * U)
    assert np.mean(far.status == res.status) > 0.999
    assert np.abs(far.q[reached] - res.q[reached]).max() <= TOL
    one = stereo.solve_direction(D[0])
    assert np.array_equal(one.q, res.q[0])


@pytest.mark.parametrize("which", ["one", "stereo"])
def test_huge_targets(model, stereo, which, cases_scale):
    """|p| from 1e154 m (squares overflow) to 1e308 m: never NaN, and the direction solve's answer."""
    n = scaled(50_000, cases_scale)
    rng = np.random.default_rng(154)
    U = rng.normal(size=(n, 3))
    U /= np.linalg.norm(U, axis=1, keepdims=True)
    P = U * 10.0 ** rng.uniform(154, 308, size=(n, 1))
    head = model if which == "one" else stereo
    res, ref = head.solve_batch(P), head.solve_direction_batch(P)
    assert np.all(np.isfinite(res.q))
    assert np.array_equal(res.q, ref.q) and np.array_equal(res.status, ref.status)
    errs = [res.gaze_error] if which == "one" else [res.gaze_error_right, res.gaze_error_left]
    for e in errs:
        assert np.all(np.isfinite(e))
        assert e[_reached(res.status)].max() <= TOL


@pytest.mark.parametrize("d", [[0, 0, 0], [np.nan, 1, 0], [0, np.inf, 0]])
def test_bad_directions(model, stereo, d):
    r = model.solve_direction(d)
    assert r.status == Status.INVALID_INPUT and np.all(np.isfinite(r.q))
    s = stereo.solve_direction(d)
    assert s.status == Status.INVALID_INPUT and np.all(np.isfinite(s.q))
