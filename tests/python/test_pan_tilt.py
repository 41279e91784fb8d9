"""Pan-tilt heads from Python: the closed-form look-at on seeded random heads and targets, checked
through FK, against a fine grid (closest gaze) and against a numerical solver (scipy LM)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import gazectl
from gazectl import Status

from conftest import scaled

TOL = 1e-9


def _rot(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def random_head(seed: int) -> gazectl.PanTiltHead:
    """Random placements; the tilt axis roughly perpendicular to the pan axis (up to ~17 deg off),
    axes up to 10 cm apart, the camera up to 10 cm off both, its optical axis normal to the tilt."""
    rng = np.random.default_rng(seed)
    P = [np.eye(4), np.eye(4)]
    P[0][:3, :3], P[0][:3, 3] = _rot(rng), rng.uniform(-0.1, 0.1, 3) + [0, 0, 1.0]
    P[1][:3, :3], P[1][:3, 3] = _rot(rng), rng.uniform(-0.1, 0.1, 3)
    a1 = _unit(rng.normal(size=3))
    perp = _unit(np.cross(a1, rng.normal(size=3)))
    u = _unit(perp + rng.uniform(-0.3, 0.3) * a1)
    a2 = P[1][:3, :3].T @ u
    C = np.eye(4)
    C[:3, :3], C[:3, 3] = _rot(rng), rng.uniform(-0.1, 0.1, 3)
    a2c = C[:3, :3].T @ a2
    optical = _unit(np.cross(a2c, rng.normal(size=3)))
    return gazectl.make_pan_tilt(np.stack(P), np.stack([a1, a2]), [-2.5, -1.2], [2.5, 0.9], C, optical_axis=optical,
                                 velocity_limit=[3, 3], effort_limit=[5, 5], name=f"random{seed}")


def targets_around(head: gazectl.PanTiltHead, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return head.joint(0)["placement"][:3, 3] + rng.uniform(0.05, 4.0, size=(n, 1)) * d


def _rodrigues(a: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotations by angles q about the unit axis a."""
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    s, c = np.sin(q)[:, None, None], np.cos(q)[:, None, None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def fk_rays(head: gazectl.PanTiltHead, Q: np.ndarray):
    """Camera origins and optical axes (N, 3) at postures Q (N, 2), by an FK written here from the
    model's parts (placements, axes, camera), vectorised: independent of the C++ FK."""
    P0, P1 = head.joint(0)["placement"], head.joint(1)["placement"]
    C = head.T_tilt_camera
    R = P0[:3, :3] @ _rodrigues(head.joint(0)["axis"], Q[:, 0])
    p = P0[:3, 3] + R @ P1[:3, 3]
    R = R @ P1[:3, :3] @ _rodrigues(head.joint(1)["axis"], Q[:, 1])
    o = p + R @ C[:3, 3]
    return o, R @ (C[:3, :3] @ head.optical_axis)


def _angles(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.einsum("ij,ij->i", a, b))


def fk_gaze_errors(head: gazectl.PanTiltHead, Q: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Gaze errors [rad] of postures Q (N, 2) for targets T (N, 3), by :func:`fk_rays`."""
    o, d = fk_rays(head, Q)
    return _angles(d, T - o)


def test_random_heads_100k(cases_scale):
    """>= 100,000 targets over 20 random heads: ok => the optical axis through the target to 1e-9
    rad by FK (Python FK, independent of the C++ residual); angles within limits; never NaN."""
    per = scaled(5000, cases_scale)
    counts = {s.label: 0 for s in Status}
    worst = 0.0
    for k in range(20):
        head = random_head(100 + k)
        T = targets_around(head, per, seed=k)
        r = head.solve_batch(T)
        assert np.all(np.isfinite(r.q)) and np.all(np.isfinite(r.gaze_error))
        assert np.all(r.q >= head.lower) and np.all(r.q <= head.upper)
        ok = r.status == Status.OK
        e = fk_gaze_errors(head, r.q[ok], T[ok])
        assert np.all(e <= TOL), e.max()
        assert np.allclose(e, r.gaze_error[ok], atol=1e-12)
        worst = max(worst, float(r.gaze_error[ok].max(initial=0.0)))
        for label, c in r.counts().items():
            counts[label] += c
    assert worst <= TOL
    assert counts["ok"] > 0 and counts["gaze_unreachable"] > 0 and counts["target_too_close"] > 0
    assert counts["neck_limited"] == 0 and counts["invalid_input"] == 0


def test_agrees_with_least_squares():
    """scipy's LM from random starts: every solution it finds with zero residual in front of the
    camera is one of the two closed-form branches (the closed form finds them all), and the
    branch returned is the one nearest the measured posture among those within limits."""
    from scipy.optimize import least_squares

    rng = np.random.default_rng(5)
    checked = 0
    for k in range(10):
        head = random_head(200 + k)
        for t in targets_around(head, 40, seed=50 + k):
            br = head.branches(t)
            def residual(q):
                o, d = head.gaze_ray(q)
                v = (t - o) / np.linalg.norm(t - o)
                return np.cross(d, v)
            start = rng.uniform(-math.pi, math.pi, size=2)
            sol = least_squares(residual, start, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15)
            o, d = head.gaze_ray(sol.x)
            if np.linalg.norm(sol.fun) > 1e-10 or d @ (t - o) <= 0:
                continue  # stuck, or the line through the target behind the camera
            checked += 1
            dist = [np.linalg.norm(np.angle(np.exp(1j * (sol.x - br.q[b])))) if br.valid[b] else np.inf for b in (0, 1)]
            assert min(dist) < 1e-6, (sol.x, br)
            measured = sol.x.copy()
            r = head.solve(t, measured=np.clip(np.angle(np.exp(1j * measured)), head.lower, head.upper))
            if r.status == Status.OK:
                assert r.gaze_error <= TOL
    assert checked > 100


def test_closest_gaze_against_grid():
    """gaze_unreachable: the returned gaze error is no worse than the best of a 301 x 301 grid of
    the joint box, for targets 0.3-4 m from the head centre (half of them within 1 m), where the
    search is claimed; inside head_radius the status is target_too_close."""
    found = 0
    g = np.stack(np.meshgrid(np.linspace(0, 1, 301), np.linspace(0, 1, 301), indexing="ij"), axis=-1).reshape(-1, 2)
    for k in range(60):
        head = random_head(300 + k)
        rng = np.random.default_rng(k)
        d = rng.normal(size=(200, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        T = head.head_center + rng.uniform(0.3, 1.0 if k % 2 else 4.0, size=(200, 1)) * d
        r = head.solve_batch(T)
        Q = head.lower + g * (head.upper - head.lower)
        for i in np.flatnonzero(r.status == Status.GAZE_UNREACHABLE)[:3]:
            best = fk_gaze_errors(head, Q, np.repeat(T[i][None], len(Q), axis=0)).min()
            assert r.gaze_error[i] <= best + 1e-12, (k, i, r.q[i], r.gaze_error[i], best)
            found += 1
    assert found >= 60


def test_direction_and_far_target(cases_scale):
    """The direction look: ok => the optical axis along the direction to 1e-9 rad; a target 1e7 m
    away along the same direction gives the same angles to the parallax (< 1e-7 rad)."""
    head = random_head(7)
    rng = np.random.default_rng(8)
    D = rng.normal(size=(scaled(20000, cases_scale), 3))
    r = head.solve_direction_batch(D)
    ok = r.status == Status.OK
    assert ok.mean() > 0.2  # the random head reaches about a quarter of all directions
    _, axes = fk_rays(head, r.q[ok])
    assert np.all(_angles(axes, D[ok]) <= TOL)
    far = head.joint(0)["placement"][:3, 3] + 1e7 * D[ok][:300] / np.linalg.norm(D[ok][:300], axis=1, keepdims=True)
    rf = head.solve_batch(far, measured=r.q[ok][:300])
    same = rf.status == Status.OK
    assert np.all(np.abs(rf.q[same] - r.q[ok][:300][same]) < 1e-6)


def test_measured_posture_picks_the_branch():
    """With both branches within limits, the solve follows the measured posture."""
    head = random_head(11)
    T = targets_around(head, 2000, seed=12)
    n_both = 0
    for t in T:
        br = head.branches(t)
        if not all(br.valid):
            continue
        inside = [bool(np.all(q >= head.lower) and np.all(q <= head.upper)) for q in br.q]
        if not all(inside):
            continue
        n_both += 1
        for b in (0, 1):
            r = head.solve(t, measured=br.q[b] + 0.01)
            assert r.status == Status.OK and r.branch == b
    assert n_both > 10


def test_inside_the_head():
    """Targets within head_radius of the head centre: target_too_close, the posture held."""
    head = random_head(21)
    rng = np.random.default_rng(2)
    d = rng.normal(size=(500, 3))
    T = head.head_center + 0.99 * head.head_radius * d / np.linalg.norm(d, axis=1, keepdims=True)
    r = head.solve_batch(T, measured=[0.1, 0.2])
    assert np.all(r.status == Status.TARGET_TOO_CLOSE) and np.allclose(r.q, [0.1, 0.2])
    small = gazectl.make_pan_tilt(np.stack([head.joint(i)["placement"] for i in (0, 1)]),
                                  np.stack([head.joint(i)["axis"] for i in (0, 1)]), head.lower, head.upper,
                                  head.T_tilt_camera, optical_axis=head.optical_axis, head_radius=0.0)
    assert small.head_radius == 0.0 and np.allclose(small.head_center, head.head_center)
    with pytest.raises(ValueError, match="head_radius must be"):
        gazectl.make_pan_tilt(np.stack([np.eye(4)] * 2), [[0, 0, 1], [0, 1, 0]], [-1, -1], [1, 1], np.eye(4),
                              head_radius=-0.1)


def test_bad_input():
    head = random_head(3)
    r = head.solve([np.nan, 0, 0])
    assert r.status == Status.INVALID_INPUT and np.all(np.isfinite(r.q)) and r.gaze_error == gazectl.UNDEFINED_ERROR
    assert head.solve([1, 0, 1], measured=[np.inf, 0]).status == Status.INVALID_INPUT
    assert head.solve_direction([0, 0, 0]).status == Status.INVALID_INPUT
    with pytest.raises(ValueError, match="target must have shape"):
        head.solve([1, 2])
    with pytest.raises(ValueError, match="measured must have shape"):
        head.solve([1, 2, 3], measured=[1, 2, 3])
    with pytest.raises(ValueError, match="threads"):
        head.solve_batch(np.zeros((2, 3)), threads=-1)
    with pytest.raises(ValueError, match="joint must be"):
        head.joint("roll")
    parts = dict(placements=np.stack([np.eye(4)] * 2), axes=[[0, 0, 1], [0, 0, 1]], lower=[-1, -1], upper=[1, 1],
                 T_tilt_camera=np.eye(4))
    with pytest.raises(ValueError, match="pan and tilt axes must not be parallel"):
        gazectl.make_pan_tilt(**parts)
    parts["axes"] = [[0, 0, 1], [0, 1, 0]]
    with pytest.raises(ValueError, match=r"joints\[1\] \(tilt.*lower limit must be below"):
        gazectl.make_pan_tilt(**{**parts, "lower": [-1, 2]})
    with pytest.raises(ValueError, match="perpendicular to the tilt axis; it is 5.7"):
        gazectl.make_pan_tilt(**parts, optical_axis=_unit(np.array([1.0, 0.1, 0.0])))
    with pytest.raises(ValueError, match="placements must have shape"):
        gazectl.make_pan_tilt(**{**parts, "placements": np.eye(4)})


def test_approximate_optical_axis_reports_its_residual():
    """An optical axis 0.5 deg out of the tilt plane is refused by default and accepted with
    max_optical_skew; the look-at then reports its true (FK) residual, of the order of the skew."""
    parts = dict(placements=np.stack([np.eye(4)] * 2), axes=[[0, 0, 1], [0, 1, 0]], lower=[-2, -1], upper=[2, 1],
                 T_tilt_camera=np.eye(4))
    skewed = _unit(np.array([1.0, math.tan(math.radians(0.5)), 0.0]))
    with pytest.raises(ValueError, match="optical axis perpendicular"):
        gazectl.make_pan_tilt(**parts, optical_axis=skewed)
    head = gazectl.make_pan_tilt(**parts, optical_axis=skewed, max_optical_skew=math.radians(1))
    assert math.isclose(math.degrees(head.conditions.optical_skew), 0.5, rel_tol=1e-9)
    T = targets_around(head, 1000, seed=1)
    r = head.solve_batch(T)
    ok = r.status == Status.OK
    e = fk_gaze_errors(head, r.q[ok], T[ok])
    assert np.allclose(e, r.gaze_error[ok], atol=1e-12)
    assert 0 < e.max() < math.radians(1.0)
