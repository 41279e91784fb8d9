"""The sliding-mode law from Python (gazectl.control.smc_law over the C++ core) and the
ControllerConfig: agreement with eq. 32 written in numpy, S' = -k sw(S) in closed loop with
feedforward, torque saturation, and the validation messages."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import scaled

import gazectl
from gazectl import _core
from gazectl.control import DEFAULT_EYE_EPS, DEFAULT_NECK_EPS, ControllerConfig, smc_law


def _sw(kind: str, s: np.ndarray, eps: np.ndarray) -> np.ndarray:
    if kind == "sign":
        return np.sign(s)
    if kind == "sat":
        return np.clip(s / eps, -1.0, 1.0)
    return np.where(s > eps, 1.0, np.where(s < -eps, -1.0, s))  # eq. 33 as printed


def _eq32(c: ControllerConfig, q, qd, q_des, M, b, qd_des=None, qdd_des=None):
    lam = np.array([c.neck_lambda] * 3 + [c.eye_lambda] * 2)
    k = np.array([c.neck_k] * 3 + [c.eye_k] * 2)
    eps = np.array([c.neck_eps] * 3 + [c.eye_eps] * 2)
    Jd = (np.zeros(5) if qd_des is None else qd_des) - qd
    S = Jd + lam * (q_des - q)
    acc = (np.zeros(5) if qdd_des is None else qdd_des) + lam * Jd + k * _sw(c.switch, S, eps)
    return M @ acc + b, S


def _random_case(rng):
    A = rng.normal(size=(5, 5))
    Q, _ = np.linalg.qr(A)
    M = Q @ np.diag(10.0 ** rng.uniform(-6, -1.5, 5)) @ Q.T
    return (rng.uniform(-1.5, 1.5, 5), rng.uniform(-10, 10, 5), rng.uniform(-1.5, 1.5, 5), M,
            rng.uniform(-2, 2, 5))


def _random_config(rng, switch):
    return ControllerConfig(
        neck_lambda=rng.uniform(0.5, 50), neck_k=rng.uniform(0.5, 500), neck_eps=rng.uniform(0.01, 5),
        eye_lambda=rng.uniform(0.5, 200), eye_k=rng.uniform(0.5, 2000), eye_eps=rng.uniform(0.01, 10),
        switch=switch,
    )


@pytest.mark.parametrize("switch", ["sat", "sign", "paper"])
def test_law_matches_eq32(switch, cases_scale):
    rng = np.random.default_rng(11)
    worst = 0.0
    for _ in range(scaled(2000, cases_scale)):
        c = _random_config(rng, switch)
        q, qd, q_des, M, b = _random_case(rng)
        tau, S, sat = smc_law(c, q, qd, q_des, M, b)
        tau_ref, S_ref = _eq32(c, q, qd, q_des, M, b)
        assert sat == 0
        np.testing.assert_allclose(S, S_ref, rtol=1e-13, atol=1e-13)
        worst = max(worst, float(np.max(np.abs(tau - tau_ref)) / np.max(np.abs(tau_ref))))
    assert worst < 1e-12
    print(f"smc_law ({switch}) vs numpy eq. 32: max relative difference {worst:.3g}")


def test_closed_loop_reaching_law_with_feedforward(cases_scale):
    """The plant M qdd + b = tau under the law with feedforward gives S' = -k sw(S)."""
    rng = np.random.default_rng(12)
    for i in range(scaled(1000, cases_scale)):
        c = _random_config(rng, ["sat", "sign", "paper"][i % 3])
        c.feedforward = True
        q, qd, q_des, M, b = _random_case(rng)
        qd_des, qdd_des = rng.uniform(-5, 5, 5), rng.uniform(-50, 50, 5)
        tau, S, _ = smc_law(c, q, qd, q_des, M, b, qd_des=qd_des, qdd_des=qdd_des)
        tau_ref, _ = _eq32(c, q, qd, q_des, M, b, qd_des, qdd_des)
        np.testing.assert_allclose(tau, tau_ref, rtol=1e-12, atol=1e-15)
        qdd = np.linalg.solve(M, tau - b)
        lam = np.array([c.neck_lambda] * 3 + [c.eye_lambda] * 2)
        k = np.array([c.neck_k] * 3 + [c.eye_k] * 2)
        eps = np.array([c.neck_eps] * 3 + [c.eye_eps] * 2)
        S_dot = (qdd_des - qdd) + lam * (qd_des - qd)
        scale = max(np.max(np.abs(qdd_des)), np.max(k), np.max(np.abs(lam * (qd_des - qd))))
        assert np.max(np.abs(S_dot + k * _sw(c.switch, S, eps))) < 1e-8 * scale


def test_saturation_at_effort_limits():
    m = gazectl.icub()
    lim = m.effort_limit
    rng = np.random.default_rng(13)
    seen = 0
    for _ in range(500):
        c = _random_config(rng, "sat")
        c.neck_k *= 10
        c.eye_k *= 300
        q, qd, q_des, M, b = _random_case(rng)
        b = b * 3
        free, _, _ = smc_law(c, q, qd, q_des, M, b)
        tau, _, sat = smc_law(c, q, qd, q_des, M, b, effort_limit=lim)
        over = np.abs(free) > lim
        assert np.all(np.abs(tau) <= lim)
        assert sat == sum(1 << i for i in range(5) if over[i])
        np.testing.assert_array_equal(tau[~over], free[~over])
        np.testing.assert_array_equal(tau[over], np.sign(free[over]) * lim[over])
        seen += bool(sat)
    assert seen > 50


def test_profiles():
    p = ControllerConfig.paper()
    assert (p.neck_lambda, p.neck_k, p.eye_lambda, p.eye_k) == (3.5, 15.0, 7.0, 30.0)
    assert (p.neck_eps, p.eye_eps) == (DEFAULT_NECK_EPS, DEFAULT_EYE_EPS)
    assert p.switch == "sat" and p.feedforward is False and p.rule == "no_side_tilt"
    assert ControllerConfig() == p
    t = ControllerConfig.tuned()
    t.validate(gazectl.icub())
    assert t.feedforward is True
    # The boundary layer's pole k/eps stays where the paper profile's is (k T / eps <= 0.3 at 1 kHz).
    assert t.eye_k / t.eye_eps <= p.eye_k / p.eye_eps + 1e-9


@pytest.mark.parametrize(
    "field,value,needle",
    [
        ("neck_lambda", -1.0, "neck_lambda must be a finite number > 0 [1/s], got -1.0"),
        ("neck_k", 0.0, "neck_k must be a finite number > 0"),
        ("neck_eps", 0.0, "neck_eps must be a finite number > 0 [rad/s], got 0.0"),
        ("eye_lambda", math.nan, "eye_lambda must be a finite number > 0"),
        ("eye_k", -30.0, "eye_k must be a finite number > 0 [rad/s^2], got -30.0"),
        ("eye_eps", -0.1, "eye_eps must be a finite number > 0 [rad/s], got -0.1"),
        ("eye_eps", math.inf, "eye_eps must be a finite number > 0"),
        ("neck_k", "15", "neck_k must be a number [rad/s^2], got str '15'"),
        ("switch", "tanh", "switch must be one of 'sign', 'sat', 'paper', got 'tanh'"),
        ("feedforward", 1, "feedforward must be True or False, got int 1"),
        ("rule", "free", "rule must be one of 'no_side_tilt', 'fixed_roll', got 'free'"),
        ("roll", math.nan, "roll must be a finite number [rad]"),
    ],
)
def test_config_validation_messages(field, value, needle):
    """A wrong value raises ValueError, a wrong type (a str for a gain, an int for a flag) TypeError."""
    c = ControllerConfig(**{field: value})
    wrong_type = isinstance(value, str) and field not in ("switch", "rule") or field == "feedforward"
    with pytest.raises(TypeError if wrong_type else ValueError) as e:
        c.validate()
    assert needle in str(e.value)


def test_fixed_roll_checked_against_the_model():
    m = gazectl.icub()
    ControllerConfig(rule="fixed_roll", roll=0.2).validate(m)
    with pytest.raises(ValueError, match=r"roll must lie within the neck roll limits"):
        ControllerConfig(rule="fixed_roll", roll=2.0).validate(m)


def test_core_validates_at_its_boundary():
    """The C++ boundary validation (std::invalid_argument -> ValueError) names the field and value."""
    z, M = np.zeros(5), np.eye(5)
    lim = np.ones(5)
    good = np.array([3.5, 15.0, 0.1])
    with pytest.raises(ValueError, match=r"neck\.lambda = -1; allowed: a finite number > 0 \[1/s\]"):
        _core.smc_law(z, z, z, M, z, lim, np.array([-1.0, 15.0, 0.1]), good, 1)
    with pytest.raises(ValueError, match=r"eye\.eps = 0; allowed"):
        _core.smc_law(z, z, z, M, z, lim, good, np.array([7.0, 30.0, 0.0]), 1)
    with pytest.raises(ValueError, match=r"effort_limit\[4\] \(eye_pan\) = -1"):
        _core.smc_law(z, z, z, M, z, np.array([1, 1, 1, 1, -1.0]), good, good, 1)
    with pytest.raises(ValueError, match=r"switch must be 0 \(sign\), 1 \(sat\) or 2 \(paper\)"):
        _core.smc_law(z, z, z, M, z, lim, good, good, 5)
    with pytest.raises(ValueError, match=r"must be finite"):
        _core.smc_law(np.array([0, 0, math.nan, 0, 0]), z, z, M, z, lim, good, good, 1)


def test_wrapper_shape_errors():
    c = ControllerConfig()
    with pytest.raises(ValueError, match=r"M must have shape \(5, 5\)"):
        smc_law(c, np.zeros(5), np.zeros(5), np.zeros(5), np.eye(4), np.zeros(5))
    with pytest.raises(ValueError, match=r"q_des must have shape \(5,\)"):
        smc_law(c, np.zeros(5), np.zeros(5), np.zeros(3), np.eye(5), np.zeros(5))
    with pytest.raises(ValueError, match="neck_k"):
        smc_law(ControllerConfig(neck_k=-2), np.zeros(5), np.zeros(5), np.zeros(5), np.eye(5), np.zeros(5))
