"""The algebraic gaze IK from Python: properties on many seeded random targets.

Counts scale with ``--cases-scale``; the C++ suite (ctest) runs the same properties in C++.
"""

from __future__ import annotations

import os
import threading

import numpy as np
import pytest

import gazectl
from gazectl import Status

from conftest import scaled
from helpers import fk_errors, random_targets

TOL = 1e-9  # [rad]


@pytest.fixture(scope="module", params=["icub-right", "icub-left", "paper"])
def model(request) -> gazectl.HeadModel:
    return {
        "icub-right": lambda: gazectl.icub("right"),
        "icub-left": lambda: gazectl.icub("left"),
        "paper": lambda: gazectl.paper_head(),
    }[request.param]()


def _fk_errors_batch(model, Q, T):
    return np.array([fk_errors(model, q, t) for q, t in zip(Q, T)]).reshape(-1, 3)


def test_random_targets_batch(model, cases_scale):
    """>= 100,000 targets: status ok => gaze, face, side tilt <= 1e-9 rad; neck limited => gaze
    <= 1e-9; angles always within limits; nothing non-finite."""
    n = scaled(100_000, cases_scale)
    T = random_targets(model, n, seed=11)
    res = model.solve_batch(T)
    assert np.all(np.isfinite(res.q)) and np.all(np.isfinite(res.gaze_error))
    assert np.all(np.isfinite(res.face_error)) and np.all(np.isfinite(res.side_tilt))
    assert np.all(res.q >= model.lower) and np.all(res.q <= model.upper)
    ok = res.status == Status.OK
    reached = ok | (res.status == Status.NECK_LIMITED)
    assert ok.mean() > 0.3 and (res.status == Status.NECK_LIMITED).any() and (res.status == Status.GAZE_UNREACHABLE).any()
    assert res.gaze_error[reached].max() <= TOL
    assert res.face_error[ok].max() <= TOL
    assert np.abs(res.side_tilt[ok]).max() <= TOL
    assert np.all(res.limited[ok] == 0) and np.all(res.limited[~ok & (res.status <= 2)] != 0)
    # The reported residuals are the real ones: recompute through FK on a sample.
    idx = np.random.default_rng(0).choice(n, size=min(n, scaled(3000, cases_scale)), replace=False)
    E = _fk_errors_batch(model, res.q[idx], T[idx])
    np.testing.assert_allclose(E[:, 0], res.gaze_error[idx], atol=1e-12)
    np.testing.assert_allclose(E[:, 1], res.face_error[idx], atol=1e-12)
    np.testing.assert_allclose(E[:, 2], np.abs(res.side_tilt[idx]), atol=1e-12)


def test_batch_equals_single(cases_scale):
    m = gazectl.icub()
    T = random_targets(m, scaled(2000, cases_scale), seed=3)
    T[::97] = np.nan
    b = m.solve_batch(T)
    b1 = m.solve_batch(T, threads=1)
    np.testing.assert_array_equal(b.q, b1.q)
    for i in range(len(T)):
        r = m.solve(T[i])
        np.testing.assert_array_equal(r.q, b.q[i])
        bi = b[i]
        assert r.status == bi.status and r.limited == bi.limited
        assert (r.gaze_error, r.face_error, r.side_tilt) == (bi.gaze_error, bi.face_error, bi.side_tilt)


def test_measured_neck(cases_scale):
    """Eye_IK from a measured neck (the control loop): the gaze still hits, the neck part is the
    Neck_IK answer, unchanged by the measurement."""
    m = gazectl.icub()
    rng = np.random.default_rng(5)
    T = random_targets(m, scaled(20_000, cases_scale), seed=6, r=(0.2, 3.0), az_deg=60, el_deg=40)
    ideal = m.solve_batch(T)
    sel = ideal.status == Status.OK
    neck = ideal.q[sel, :3] + rng.uniform(-0.15, 0.15, size=(sel.sum(), 3))
    res = m.solve_batch(T[sel], neck)
    np.testing.assert_array_equal(res.q[:, :3], ideal.q[sel, :3])
    reached = (res.status == Status.OK) | (res.status == Status.NECK_LIMITED)
    assert reached.mean() > 0.5
    assert res.gaze_error[reached].max() <= TOL
    for k in np.flatnonzero(reached)[:500]:
        q = np.concatenate([neck[k], res.q[k, 3:]])
        g, _, _ = fk_errors(m, q, T[sel][k])
        assert abs(g - res.gaze_error[k]) < 1e-12


def test_fixed_roll_rule(cases_scale):
    m = gazectl.icub()
    T = random_targets(m, scaled(20_000, cases_scale), seed=8, r=(0.15, 3.0), az_deg=60, el_deg=40)
    for roll in (-0.3, 0.0, 0.25):
        res = m.solve_batch(T, rule="fixed_roll", roll=roll)
        ok = res.status == Status.OK
        assert ok.mean() > 0.5
        assert np.all(res.q[ok, 1] == roll)
        assert res.face_error[ok].max() <= TOL and res.gaze_error[ok].max() <= TOL


def test_continuity(cases_scale):
    """A small move of the target moves the angles by about |dt|/r: no branch jumps anywhere."""
    m = gazectl.icub()
    n = scaled(50_000, cases_scale)
    T = random_targets(m, n, seed=21, r=(0.15, 3.0))
    rng = np.random.default_rng(22)
    step = 1e-6
    d = rng.normal(size=(n, 3))
    d *= step / np.linalg.norm(d, axis=1, keepdims=True)
    a, b = m.solve_batch(T), m.solve_batch(T + d)
    keep = (a.status <= Status.GAZE_UNREACHABLE) & (b.status <= Status.GAZE_UNREACHABLE)
    r = np.linalg.norm(T - m.fk(np.zeros(5))["head_center"][:3, 3], axis=1)
    ratio = np.abs(b.q - a.q).max(axis=1)[keep] / (step / r[keep])
    assert ratio.max() < 50.0, ratio.max()


def test_paper_vs_icub_limits():
    """The paper profile is the same geometry with Table 2's limits."""
    a, b = gazectl.icub(), gazectl.paper_head()
    np.testing.assert_allclose(np.degrees(b.lower), [-50, -40, -55, -40, -50])
    np.testing.assert_allclose(np.degrees(b.upper), [40, 40, 55, 40, 50])
    q = np.radians([10, -5, 20, 3, -7])
    for k in ("eye", "head_center"):
        np.testing.assert_allclose(a.fk(q)[k], b.fk(q)[k], atol=0)


def _os_threads() -> int:
    return len(os.listdir("/proc/self/task")) if os.path.isdir("/proc/self/task") else -1


def test_batch_thread_pool_reused():
    """The batch IK runs on one pool of worker threads, created on first use and reused: repeated
    calls (one-eye and stereo, and from two Python threads at once) create no further OS threads
    and give the single-thread answer."""
    from gazectl import _core

    m, s = gazectl.icub(), gazectl.icub_stereo()
    T = random_targets(m, 20_000, seed=8)
    ref, sref = m.solve_batch(T, threads=1), s.solve_batch(T, threads=1)
    m.solve_batch(T, threads=3)  # the pool now holds (at least) 2 workers
    workers, os_threads = _core.thread_pool_size(), _os_threads()
    assert workers >= 2
    for _ in range(10):
        for th in (0, 2, 3):
            np.testing.assert_array_equal(m.solve_batch(T, threads=th).q, ref.q)
            np.testing.assert_array_equal(s.solve_batch(T, threads=th).q, sref.q)
            np.testing.assert_array_equal(m.solve_direction_batch(T, threads=th).q, m.solve_direction_batch(T, threads=1).q)
    assert _core.thread_pool_size() == workers
    assert _os_threads() == os_threads
    out = []
    callers = [threading.Thread(target=lambda: out.append(m.solve_batch(T, threads=2).q)) for _ in range(4)]
    for c in callers:
        c.start()
    for c in callers:
        c.join()
    assert len(out) == 4 and all(np.array_equal(q, ref.q) for q in out)
    assert _core.thread_pool_size() == workers
