"""gazectl's algebraic IK against numerical solvers of the same 5-equation gaze problem.

Counts scale with ``--cases-scale`` (conftest.py's ``cases_scale`` fixture).
"""

import math

import numpy as np
import pytest

import gazectl
from gazectl import Status
import baselines as B  # benchmarks/baselines.py (conftest.py puts benchmarks/ on sys.path)

pytest.importorskip("scipy")

RESIDUAL_TOL = 1e-9  # [rad]
SAME_TOL = 1e-6  # [rad]


def _n(base: int, scale: float) -> int:
    return max(1, int(round(base * scale)))


@pytest.fixture(scope="module")
def model():
    return gazectl.icub()


def _max_residual(model, q, t):
    return float(np.max(np.abs(B.gaze_residuals(model, q, t))))


# ---- the residual / error helpers ----------------------------------------------------------------
def test_helpers_agree_with_gazectl_reported_errors(model, cases_scale):
    """gaze_errors() reproduces gazectl's gaze_error / face_error / side_tilt where they are not zero:
    targets all around the head (many neck-limited or unreachable, so the errors are large) and
    random measured necks within the limits (Eye_IK works from them, so q[:3] is random)."""
    rng = np.random.default_rng(11)
    n = _n(400, cases_scale)
    lo, hi = model.lower, model.upper
    c = model.fk(np.zeros(5))["head_center"][:3, 3]
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    T = c + rng.uniform(0.15, 3.0, (n, 1)) * d
    nonzero = 0
    for i in range(n):
        r = model.solve(T[i])
        if r.status == Status.INVALID_INPUT:
            continue
        ge, fe, st = B.gaze_errors(model, r.q, T[i])
        assert ge == pytest.approx(r.gaze_error, abs=1e-12)
        assert fe == pytest.approx(r.face_error, abs=1e-12)
        assert st == pytest.approx(r.side_tilt, abs=1e-12)
        nonzero += r.gaze_error > 1e-3
        # measured neck: gaze error is that of the eye on the measured neck, face/tilt of Neck_IK's neck
        qn = rng.uniform(lo[:3], hi[:3])
        rm = model.solve(T[i], neck=qn)
        if rm.status in (Status.INVALID_INPUT, Status.TARGET_TOO_CLOSE):
            continue
        ge_m, _, _ = B.gaze_errors(model, np.r_[qn, rm.q[3:]], T[i])
        _, fe_m, st_m = B.gaze_errors(model, rm.q, T[i])
        assert ge_m == pytest.approx(rm.gaze_error, abs=1e-12)
        assert fe_m == pytest.approx(rm.face_error, abs=1e-12)
        assert st_m == pytest.approx(rm.side_tilt, abs=1e-12)
    assert nonzero > n // 10  # the comparison really covered non-trivial errors


def test_residuals_are_the_angles(model, cases_scale):
    """At random q, with the target placed at a known angle off the gaze / face axis, the residual
    helper and the error helper give that angle (residual norm = sin(angle))."""
    rng = np.random.default_rng(12)
    for _ in range(_n(200, cases_scale)):
        q = rng.uniform(model.lower, model.upper)
        F = model.fk(q)
        for frame, k in (("eye", 0), ("head_center", 1)):
            R, p = F[frame][:3, :3], F[frame][:3, 3]
            ang = rng.uniform(0.0, 1.2)
            phi = rng.uniform(-math.pi, math.pi)
            v = np.array([math.sin(ang) * math.cos(phi), math.sin(ang) * math.sin(phi), math.cos(ang)])
            t = p + rng.uniform(0.2, 3.0) * (R @ v)
            res = B.gaze_residuals(model, q, t)
            err = B.gaze_errors(model, q, t)
            assert err[k] == pytest.approx(ang, abs=1e-12)
            assert np.hypot(res[2 * k], res[2 * k + 1]) == pytest.approx(math.sin(ang), abs=1e-12)
            assert res[2 * k] == pytest.approx(v[0], abs=1e-12) and res[2 * k + 1] == pytest.approx(v[1], abs=1e-12)
        assert res[4] == pytest.approx(math.sin(err[2]), abs=1e-14)
        assert res[4] == pytest.approx(float(F["head_center"][:3, 0] @ model.up), abs=1e-15)


def test_casadi_fk_matches_gazectl_fk(model, cases_scale):
    ca = pytest.importorskip("casadi")
    q = ca.SX.sym("q", 5)
    _, Te, Th = B.casadi_fk(model, q)
    f = ca.Function("fk", [q], [Te, Th])
    res = B.casadi_residual_function(model)
    rng = np.random.default_rng(13)
    for _ in range(_n(100, cases_scale)):
        qv = rng.uniform(model.lower, model.upper)
        F = model.fk(qv)
        e, h = f(qv)
        np.testing.assert_allclose(np.asarray(e), F["eye"], atol=1e-14)
        np.testing.assert_allclose(np.asarray(h), F["head_center"], atol=1e-14)
        t = rng.normal(size=3) + F["eye"][:3, 3]
        r, J = res(qv, t)
        np.testing.assert_allclose(np.asarray(r).ravel(), B.gaze_residuals(model, qv, t), atol=1e-13)
        # the AD Jacobian against central differences of the shared residual helper
        Jn = np.column_stack([(B.gaze_residuals(model, qv + 1e-6 * ei, t) - B.gaze_residuals(model, qv - 1e-6 * ei, t))
                              / 2e-6 for ei in np.eye(5)])
        np.testing.assert_allclose(np.asarray(J), Jn, atol=1e-7)


# ---- same solution as gazectl ----------------------------------------------------------------------
def test_lm_finds_gazectl_solution(model, cases_scale):
    """MINPACK LM, cold started from q = 0, solves the 5 equations to <= 1e-9 rad and lands on
    gazectl's solution (same branch, |dq| <= 1e-6 rad) on >= 1000 seeded status-OK targets. A
    target where the cold start fails is retried warm (gazectl's solution + ~0.05 rad noise)."""
    n = max(1000, _n(1000, cases_scale))
    T = B.sample_targets(model, n, seed=21)
    ref = model.solve_batch(T, threads=1)
    assert np.all(ref.status == int(Status.OK))
    # jac="casadi" if available, else finite differences (residuals are always gazectl's FK)
    try:
        import casadi  # noqa: F401

        jac = "casadi"
    except ImportError:
        jac = "2-point"
    r = B.solve_lm(model, T, jac=jac)
    cold_fail = np.where(~r["success"])[0]
    Q = r["q"].copy()
    if cold_fail.size:
        rng = np.random.default_rng(22)
        q0 = ref.q[cold_fail] + rng.uniform(-0.05, 0.05, (cold_fail.size, 5))
        rw = B.solve_lm(model, T[cold_fail], q0=q0, jac=jac)
        assert rw["success"].all(), f"LM failed even warm started on {np.count_nonzero(~rw['success'])} targets"
        Q[cold_fail] = rw["q"]
    assert cold_fail.size <= 0.01 * n, f"cold-started LM failed on {cold_fail.size} of {n} targets"
    worst_res = max(_max_residual(model, Q[i], T[i]) for i in range(n))
    assert worst_res <= RESIDUAL_TOL
    ev = B.evaluate(model, Q, T)
    assert ev["within_limits"].all() and ev["facing"].all()
    assert max(ev["gaze_error"].max(), ev["face_error"].max(), np.abs(ev["side_tilt"]).max()) <= RESIDUAL_TOL
    dq = np.abs(Q - ref.q).max()
    assert dq <= SAME_TOL, f"numerical and algebraic solutions differ by {dq:.3g} rad"
    # and gazectl's own solution satisfies the same residuals
    assert max(_max_residual(model, ref.q[i], T[i]) for i in range(n)) <= RESIDUAL_TOL


def test_trf_bounded_finds_gazectl_solution(model, cases_scale):
    T = B.sample_targets(model, _n(100, cases_scale), seed=23)
    ref = model.solve_batch(T, threads=1)
    r = B.solve_trf(model, T)
    assert r["success"].all()
    assert np.abs(r["q"] - ref.q).max() <= SAME_TOL


def test_ipopt_finds_gazectl_solution(model, cases_scale):
    pytest.importorskip("casadi")
    T = B.sample_targets(model, _n(50, cases_scale), seed=31)
    ref = model.solve_batch(T, threads=1)
    r = B.solve_ipopt(model, T)
    assert r["success"].all(), set(np.asarray(r["return_status"])[~r["success"]])
    assert max(_max_residual(model, r["q"][i], T[i]) for i in range(len(T))) <= RESIDUAL_TOL
    assert np.abs(r["q"] - ref.q).max() <= SAME_TOL
    assert np.all(r["time"] > 0)


# ---- plumbing ----------------------------------------------------------------------------------------
def test_sample_targets_seeded_and_ok(model):
    a = B.sample_targets(model, 300, seed=5)
    b = B.sample_targets(model, 300, seed=5)
    np.testing.assert_array_equal(a, b)
    assert a.shape == (300, 3)
    assert np.all(model.solve_batch(a).status == int(Status.OK))
    c = model.fk(np.zeros(5))["head_center"][:3, 3]
    r = np.linalg.norm(a - c, axis=1)
    assert r.min() >= 0.3 - 1e-12 and r.max() <= 2.0 + 1e-12
    assert np.all((a - c)[:, 0] < 0)  # in front of iCub (forward is -x)


def test_result_fields_and_failure_detection(model):
    """The output dict has every field; a solve stopped early is not counted as a success."""
    T = B.sample_targets(model, 5, seed=6)
    r = B.solve_lm(model, T, max_nfev=2)
    for k in ("q", "success", "converged", "gaze_error", "face_error", "side_tilt", "iterations", "time"):
        assert len(r[k]) == 5, k
    assert r["problem"] == B.FULL_PROBLEM
    assert not r["success"].any()


def test_missing_dependency_is_skipped(model, monkeypatch):
    fn, _, prob = B.SOLVERS["lm"]
    monkeypatch.setitem(B.SOLVERS, "lm", (fn, ("gazectl_no_such_module_xyz",), prob))
    r = B.run_baseline("lm", model, np.zeros((1, 3)))
    assert "skipped" in r and "gazectl_no_such_module_xyz" in r["skipped"]


def test_rtb_is_labelled_relaxed(model):
    pytest.importorskip("roboticstoolbox")
    T = B.sample_targets(model, 10, seed=7)
    r = B.run_baseline("rtb", model, T)
    if "skipped" in r:
        pytest.skip(r["skipped"])
    assert r["problem"] == B.RELAXED_PROBLEM != B.FULL_PROBLEM
    assert "RELAXED" in r["settings"]["problem"]


def test_run_ik_smoke(tmp_path):
    import bench_ik as bench

    out = tmp_path / "b.json"
    res = bench.run_ik(n=100, baselines=("lm",), baseline_n=5, out=str(out), build_cpp=False,
                       batch_n=2000, batch_repeats=1)
    assert out.is_file()
    assert "skipped" in res["cpp"]
    assert res["baselines"][0]["n"] == 5
    table = bench.format_table(res)
    assert "| lm |" in table and "model.solve" in table
