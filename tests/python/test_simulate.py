"""The closed-loop simulator (gazectl.sim over the C++ module gazectl._sim).

* the C++ Pinocchio model equals the Python one (gazectl.dynamics): data, M, bias, forward dynamics;
* the plant conserves energy with zero torque (no gravity; and with gravity, kinetic + potential);
* the C++ loop agrees tick by tick with a pure-Python reference loop written here (Dynamics,
  pin.aba, numpy RK4, the bound law), an independent route through the same algorithm;
* convergence on many seeded random reachable targets, within the torque limits;
* bad input: clear ValueErrors before the run; a NaN target mid-run is held and recorded;
* the tuned profile: 20-30 deg gaze shifts on target (< 0.5 deg) in <= 0.1 s, and a VOR that keeps
  the gaze within 0.1 deg while the neck still moves; the paper profile's numbers beside it;
* what the feedforward changes for moving targets.

Numbers measured here are printed (pytest -s shows them).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import scaled
from helpers import random_targets

import gazectl
from gazectl import Status
from gazectl.control import ControllerConfig, smc_law
from gazectl.sim import SimConfig, SimResult, simulate

pin = pytest.importorskip("pinocchio")
from gazectl import _sim  # noqa: E402
from gazectl.dynamics import PinocchioDynamics, to_pinocchio  # noqa: E402

USABLE = (Status.OK, Status.NECK_LIMITED, Status.GAZE_UNREACHABLE)


@pytest.fixture(scope="module")
def icub():
    return gazectl.icub()


def _eye_frame(model, q=np.zeros(5)):
    f = model.fk(q)["eye"]
    fwd = f[:3, 2]
    lat = np.cross(model.up, fwd)
    lat /= np.linalg.norm(lat)
    return f[:3, 3], fwd, lat, np.cross(fwd, lat)


def _point(model, az_deg, el_deg, r=1.5):
    """A target at azimuth/elevation [deg] from the zero-pose gaze, distance r [m] from the eye."""
    eye, fwd, lat, up = _eye_frame(model)
    a, e = math.radians(az_deg), math.radians(el_deg)
    return eye + r * (math.cos(e) * math.cos(a) * fwd + math.cos(e) * math.sin(a) * lat + math.sin(e) * up)


# ---------------------------------------------------------------------------------------------
# the model: C++ and Python Pinocchio agree
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("make", [lambda: gazectl.icub("right"), lambda: gazectl.icub("left"), gazectl.paper_head])
def test_cpp_and_python_pinocchio_models_agree(make, cases_scale):
    model = make()
    pm, _ = to_pinocchio(model)
    info = _sim.model_info(model._core, True)
    assert (info["nq"], info["nv"], info["njoints"]) == (pm.nq, pm.nv, pm.njoints)
    assert list(info["names"]) == [pm.names[i] for i in range(pm.njoints)]
    assert list(info["joint_types"]) == [pm.joints[i].shortname() for i in range(pm.njoints)]
    assert [n for n, _ in info["frames"]] == [f.name for f in pm.frames]
    assert [j for _, j in info["frames"]] == [f.parentJoint for f in pm.frames]
    assert list(info["masses"]) == [pm.inertias[i].mass for i in range(pm.njoints)]
    for key in ("lowerPositionLimit", "upperPositionLimit", "lowerVelocityLimit", "upperVelocityLimit",
                "lowerEffortLimit", "upperEffortLimit"):
        np.testing.assert_array_equal(info[key], getattr(pm, key), err_msg=key)
    np.testing.assert_array_equal(info["gravity"], pm.gravity.vector)
    np.testing.assert_array_equal(_sim.model_info(model._core, False)["gravity"], np.zeros(6))

    dyn = PinocchioDynamics(model)
    rng = np.random.default_rng(21)
    worst = np.zeros(4)
    for _ in range(scaled(200, cases_scale)):
        q = rng.uniform(model.lower, model.upper)
        qd = rng.uniform(-5, 5, 5)
        tau = rng.uniform(-1, 1, 5) * model.effort_limit
        M, b = _sim.terms(model._core, q, qd, True)
        a_chol, a_aba = _sim.forward(model._core, q, qd, tau, True)
        a_py = dyn.forward_dynamics(q, qd, tau)
        worst = np.maximum(worst, [
            np.max(np.abs(M - dyn.mass_matrix(q))) / np.max(np.abs(M)),
            np.max(np.abs(b - dyn.bias(q, qd))) / np.max(np.abs(b)),
            np.max(np.abs(a_chol - a_py)) / np.max(np.abs(a_py)),
            np.max(np.abs(a_aba - a_py)) / np.max(np.abs(a_py)),
        ])
        M0, b0 = _sim.terms(model._core, q, qd, False)
        np.testing.assert_array_equal(M0, M)
        np.testing.assert_allclose(b - b0, dyn.gravity(q), rtol=1e-12, atol=1e-14)
    print(f"{model.name}/{model.eye_side}: C++ vs Python Pinocchio, relative: M {worst[0]:.2g}, bias {worst[1]:.2g}, "
          f"qdd (plant's Cholesky) {worst[2]:.2g}, qdd (C++ ABA) {worst[3]:.2g}")
    assert np.all(worst < 1e-12)


# ---------------------------------------------------------------------------------------------
# the integrator: energy
# ---------------------------------------------------------------------------------------------
def _energy_drift(model, q0, qd0, gravity, substeps):
    rate, T = 1000.0, 2.0
    q, qd = _sim.rollout(model._core, q0, qd0, np.zeros(5), rate, substeps, int(T * rate) + 1, gravity, False)
    dyn = PinocchioDynamics(model)
    if not gravity:
        dyn.model.gravity = pin.Motion.Zero()
    E = np.array([0.5 * v @ dyn.mass_matrix(x) @ v + (pin.computePotentialEnergy(dyn.model, dyn.data, x) if gravity else 0.0)
                  for x, v in zip(q, qd)])
    KE0 = 0.5 * qd0 @ dyn.mass_matrix(q0) @ qd0
    return float(np.max(np.abs(E - E[0])) / KE0), q


def test_energy_conserved_with_zero_torque(icub):
    """Zero torque, no gravity, no joint limits, 2 s at 1 kHz: kinetic energy is conserved."""
    q0 = 0.5 * (icub.lower + icub.upper)
    qd0 = np.array([1.5, -1.0, 2.0, 6.0, -8.0])  # fast, coupled motion through the whole range
    drift, q = _energy_drift(icub, q0, qd0, False, 4)
    assert np.ptp(q, axis=0).min() > 1.0  # every joint really moved (it spins freely: no limits here)
    drift1, _ = _energy_drift(icub, q0, qd0, False, 1)
    drift_g, _ = _energy_drift(icub, q0, qd0, True, 4)
    print(f"relative energy drift over 2 s (RK4, 1 kHz): 4 substeps {drift:.2g}, 1 substep {drift1:.2g}; "
          f"with gravity (kinetic + potential), 4 substeps {drift_g:.2g}")
    assert drift < 1e-10 and drift1 < 1e-9 and drift_g < 1e-8


def test_joint_limits_are_inelastic_stops(icub):
    """Thrown at a limit, a joint stops on it (velocity zeroed), stays there, and the loop's
    at_limit mask reports it."""
    q0 = np.zeros(5)
    q0[4] = icub.upper[4] - 0.01
    qd0 = np.zeros(5)
    qd0[4] = 5.0
    q, qd = _sim.rollout(icub._core, q0, qd0, np.array([0, 0, 0, 0, 0.01]), 1000.0, 4, 200, True, True)
    assert np.all(q[:, 4] <= icub.upper[4]) and q[-1, 4] == icub.upper[4] and qd[-1, 4] == 0.0
    assert np.all(q >= icub.lower) and np.all(q <= icub.upper)


# ---------------------------------------------------------------------------------------------
# the loop: C++ against a pure-Python reference
# ---------------------------------------------------------------------------------------------
def reference_loop(model, targets, c: ControllerConfig, cfg: SimConfig):
    """The loop of src/sim/closed_loop.hpp re-written in Python: Dynamics (pin) for M and b,
    pin.aba for the plant, numpy RK4 (the cases pin ``integrator="rk4"``; the default ``auto`` is
    checked against RK4 and rk5 step by step in test_rk5.py), the law through gazectl.control.smc_law, the IK through
    model.solve, the feedforward differences and the limit stops written out here."""
    dyn = PinocchioDynamics(model)
    if not cfg.gravity:
        dyn.model.gravity = pin.Motion.Zero()
    n, dt = len(targets), 1.0 / cfg.rate
    h = dt / cfg.substeps
    lo, hi = model.lower, model.upper
    lim = model.effort_limit if cfg.torque_limits else None
    max_step = model.velocity_limit * dt
    q, qd = np.array(cfg.q0, dtype=float), np.array(cfg.qd0, dtype=float)
    q_des = q.copy()
    eye, fwd, _, _ = _eye_frame(model, q)
    target = eye + fwd
    have_target = False
    hist = [np.zeros(5), np.zeros(5)]  # q_des at k-1, k-2
    samples = np.zeros(5, dtype=int)
    out = {k: [] for k in ("q", "qd", "q_des", "tau", "S", "gaze_error", "face_error", "gaze_point", "ik_status",
                           "tau_saturated", "at_limit", "target")}

    def accel(x, v, tau, locked):
        if not locked.any():
            return dyn.forward_dynamics(x, v, tau)
        M, b = dyn.mass_matrix(x), dyn.bias(x, v)
        free = ~locked
        a = np.zeros(5)
        a[free] = np.linalg.solve(M[np.ix_(free, free)], (tau - b)[free])
        return a

    def angle(a, b):
        return math.atan2(np.linalg.norm(np.cross(a, b)), a @ b)

    for k in range(n):
        if np.all(np.isfinite(targets[k])):
            target, have_target = targets[k].copy(), True
        status = Status.INVALID_INPUT
        if have_target:
            r = model.solve(target, neck=q[:3], rule=c.rule, roll=c.roll)
            status = r.status
            if status in USABLE:
                q_des = r.q.copy()
        qd_des = qdd_des = None
        if c.feedforward:
            qd_des, qdd_des = np.zeros(5), np.zeros(5)
            for i in range(5):
                x = q_des[i]
                if samples[i] > 0 and not abs(x - hist[0][i]) <= max_step[i]:
                    samples[i] = 0
                if samples[i] == 1:
                    qd_des[i] = (x - hist[0][i]) / dt
                elif samples[i] >= 2:
                    qd_des[i] = (3 * x - 4 * hist[0][i] + hist[1][i]) / (2 * dt)
                    qdd_des[i] = (x - 2 * hist[0][i] + hist[1][i]) / dt**2
                samples[i] = min(samples[i] + 1, 2)
            hist = [q_des.copy(), hist[0].copy()]
        M, b = dyn.mass_matrix(q), dyn.bias(q, qd)
        tau, S, sat = smc_law(c, q, qd, q_des, M, b, lim, qd_des, qdd_des)
        f = model.fk(q)
        e, g = f["eye"][:3, 3], f["eye"][:3, 2]
        hc = f["head_center"]
        for key, val in (("q", q), ("qd", qd), ("q_des", q_des), ("tau", tau), ("S", S), ("target", target),
                         ("gaze_point", e + np.linalg.norm(target - e) * g), ("gaze_error", angle(g, target - e)),
                         ("face_error", angle(hc[:3, 2], target - hc[:3, 3])), ("ik_status", int(status)),
                         ("tau_saturated", sat), ("at_limit", sum(1 << i for i in range(5) if q[i] <= lo[i] or q[i] >= hi[i]))):
            out[key].append(np.array(val, dtype=float).copy())
        if k + 1 == n:
            break
        for _ in range(cfg.substeps):
            a1 = accel(q, qd, tau, np.zeros(5, dtype=bool))
            locked = ((q <= lo) & (qd <= 0) & (a1 < 0)) | ((q >= hi) & (qd >= 0) & (a1 > 0))
            if locked.any():
                qd = np.where(locked, 0.0, qd)
                a1 = accel(q, qd, tau, locked)
            q2, v2 = q + 0.5 * h * qd, qd + 0.5 * h * a1
            a2 = accel(q2, v2, tau, locked)
            q3, v3 = q + 0.5 * h * v2, qd + 0.5 * h * a2
            a3 = accel(q3, v3, tau, locked)
            q4, v4 = q + h * v3, qd + h * a3
            a4 = accel(q4, v4, tau, locked)
            q = q + h / 6 * (qd + 2 * v2 + 2 * v3 + v4)
            qd = qd + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
            below, above = q < lo, q > hi
            qd = np.where((below & (qd < 0)) | (above & (qd > 0)), 0.0, qd)
            q = np.clip(q, lo, hi)
    return {k: np.array(v) for k, v in out.items()}


def _cross_check_cases(model):
    n = 201  # 0.2 s at 1 kHz
    t = np.arange(n) / 1000.0
    step = np.tile(_point(model, 20, 5), (n, 1))
    step[100:] = _point(model, -15, -10, 1.0)
    step[40:45] = np.nan  # held
    eye, fwd, lat, up = _eye_frame(model)
    moving = eye + 1.2 * fwd + np.outer(0.3 * np.sin(4 * t), lat) + np.outer(0.1 * t, up)
    # A neck too weak to hold the head up (0.3 N m on the pitch): it droops onto the pitch limit and
    # rests there with the torque saturated; the eye pan is thrown at its limit (contact, release).
    weak = gazectl.with_changes(model, effort_limit=[0.3, 5.0, 5.0, 0.5, 0.5])
    q0 = np.zeros(5)
    q0[0] = 0.45
    q0[4] = model.upper[4] - 0.002
    qd0 = np.array([0.0, 0.0, 0.3, 0.0, 4.0])
    inside = step.copy()
    inside[150:160] = model.fk(np.zeros(5))["head_center"][:3, 3]  # inside the head: IK holds q_des
    return [
        ("paper, step + NaN", model, step, ControllerConfig.paper(), SimConfig(duration=0.2, integrator="rk4")),
        ("paper gains + feedforward, moving, weak neck on its limit", weak, moving, ControllerConfig(feedforward=True),
         SimConfig(duration=0.2, q0=q0, qd0=qd0, integrator="rk4")),
        ("tuned, moving", model, moving, ControllerConfig.tuned(), SimConfig(duration=0.2, integrator="rk4")),
        ("eq. 33 + fixed roll, no gravity, 2 substeps, no torque limits", model, step,
         ControllerConfig(switch="paper", rule="fixed_roll", roll=0.1), SimConfig(duration=0.2, substeps=2, integrator="rk4",
                                                                              gravity=False, torque_limits=False)),
        ("sign, target inside the head", model, inside, ControllerConfig(switch="sign"), SimConfig(duration=0.2, integrator="rk4")),
    ]


def test_cpp_loop_matches_python_reference(icub):
    for name, model, targets, c, cfg in _cross_check_cases(icub):
        res = simulate(model, targets, c, cfg)
        ref = reference_loop(model, targets, c, cfg)
        worst = 0.0
        for key in ("q", "qd", "q_des", "tau", "S", "gaze_error", "face_error", "gaze_point", "target"):
            got = getattr(res, key)
            scale = max(1.0, float(np.max(np.abs(ref[key]))))
            d = float(np.max(np.abs(got - ref[key]))) / scale
            worst = max(worst, d)
            assert d < 1e-9, f"{name}: {key} differs by {d:.3g} (relative to max(1, |x|))"
        for key in ("ik_status", "tau_saturated", "at_limit"):
            np.testing.assert_array_equal(getattr(res, key), ref[key].astype(np.uint8), err_msg=f"{name}: {key}")
        print(f"C++ loop vs Python reference ({name}): {len(res)} ticks, max difference {worst:.2g}")
    # The cases exercised what they were meant to.
    r = simulate(*(_cross_check_cases(icub)[1][1:]))
    assert np.count_nonzero(r.at_limit & 1) > 20 and np.all(r.q[-20:, 0] == icub.upper[0])
    assert np.all(r.tau_saturated[-20:] & 1)
    r = simulate(*(_cross_check_cases(icub)[4][1:]))
    assert np.any(r.ik_status == Status.TARGET_TOO_CLOSE) and [e["kind"] for e in r.events] == [
        "nan_target", "target_restored", "ik_hold", "ik_resumed"]
    np.testing.assert_array_equal(r.q_des[150:160], np.tile(r.q_des[149], (10, 1)))


# ---------------------------------------------------------------------------------------------
# convergence on random targets
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("profile", ["paper", "tuned"])
def test_random_reachable_targets_converge(icub, profile, cases_scale):
    """Fixed target, start at zero, run until the neck has settled: final gaze error < 0.01 deg,
    no NaN, torques always within the effort limits."""
    c = getattr(ControllerConfig, profile)()
    n = scaled(16, cases_scale)
    T = random_targets(icub, 4 * n, seed=31 if profile == "paper" else 32, r=(0.4, 3.0), az_deg=75, el_deg=50)
    T = np.array([t for t in T if icub.solve(t).reached])[:n]
    assert len(T) == n
    worst, worst_tau = 0.0, 0.0
    for t in T:
        r = simulate(icub, t, c, SimConfig(duration=5.0 if profile == "paper" else 3.0))
        assert all(np.all(np.isfinite(getattr(r, k))) for k in ("q", "qd", "tau", "S", "gaze_error"))
        assert np.all(np.abs(r.tau) <= icub.effort_limit)
        assert np.all((r.q >= icub.lower) & (r.q <= icub.upper))
        assert np.max(np.abs(r.qd[-1, :3])) < 1e-4, "the neck has not settled"
        assert r.gaze_error[-1] < math.radians(0.01), f"target {t}: final gaze error {np.degrees(r.gaze_error[-1])} deg"
        assert r.events == []
        worst = max(worst, float(r.gaze_error[-1]))
        worst_tau = max(worst_tau, float(np.max(np.abs(r.tau) / icub.effort_limit)))
    print(f"{profile}: {n} random reachable targets, worst final gaze error {np.degrees(worst):.2g} deg, "
          f"peak |tau| {100 * worst_tau:.0f}% of the effort limit")


# ---------------------------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "controller,needle",
    [
        (ControllerConfig(neck_lambda=-3.5), "neck_lambda must be a finite number > 0"),
        (ControllerConfig(eye_k=-1.0), "eye_k must be a finite number > 0"),
        (ControllerConfig(neck_eps=0.0), "neck_eps must be a finite number > 0 [rad/s], got 0.0"),
        (ControllerConfig(eye_eps=-1e-3), "eye_eps must be a finite number > 0"),
        (ControllerConfig(switch="smooth"), "switch must be one of"),
        (ControllerConfig(rule="fixed_roll", roll=1.5), "roll must lie within the neck roll limits"),
    ],
)
def test_bad_controller(icub, controller, needle):
    with pytest.raises(ValueError) as e:
        simulate(icub, _point(icub, 10, 0), controller, SimConfig(duration=0.1))
    assert needle in str(e.value)


@pytest.mark.parametrize(
    "config,needle",
    [
        (SimConfig(duration=0.1, rate=0.0), "rate must be a finite number > 0 [Hz], got 0.0"),
        (SimConfig(duration=0.1, rate=-1000.0), "rate must be a finite number > 0"),
        (SimConfig(duration=0.1, rate=math.inf), "rate must be a finite number > 0"),
        (SimConfig(duration=0.1, substeps=0), "substeps must be an integer >= 1, got 0"),
        (SimConfig(duration=0.1, substeps=2.5), "substeps must be an integer >= 1"),
        (SimConfig(duration=0.0), "duration must be a finite number > 0 [s], got 0.0"),
        (SimConfig(duration=math.nan), "duration must be a finite number > 0"),
        (SimConfig(duration=1e-5), "at least one control period"),
        (SimConfig(duration=1e5, rate=1e3), "more than MAX_TICKS"),
        (SimConfig(duration=0.1, q0=[0, 0, 0, 0, 2.0]), "q0[4] (eye_pan) = 2.0 rad lies outside the joint limits"),
        (SimConfig(duration=0.1, q0=[0, 0, math.nan, 0, 0]), "q0[2] (neck_yaw) must be finite"),
        (SimConfig(duration=0.1, q0=[0, 0, 0]), "q0 must have shape (5,)"),
        (SimConfig(duration=0.1, qd0=[0, 0, 0, math.inf, 0]), "qd0[3] (eye_tilt) must be finite"),
        (SimConfig(duration=0.1, gravity="yes"), "gravity must be True or False"),
    ],
)
def test_bad_sim_config(icub, config, needle):
    """A wrong value raises ValueError; a wrong type (substeps 2.5, gravity "yes") TypeError."""
    wrong_type = isinstance(config.substeps, float) or isinstance(config.gravity, str)
    with pytest.raises(TypeError if wrong_type else ValueError) as e:
        simulate(icub, _point(icub, 10, 0), ControllerConfig(), config)
    assert needle in str(e.value)


def test_bad_targets(icub):
    cfg = SimConfig(duration=0.1)  # 101 ticks
    with pytest.raises(ValueError, match=r"shape \(N, 3\) with N = round\(duration \* rate\) \+ 1 = 101"):
        simulate(icub, np.zeros((100, 3)), config=cfg)
    with pytest.raises(ValueError, match=r"target function must give shape \(N, 3\)"):
        simulate(icub, lambda t: np.zeros((len(t), 2)), config=cfg)
    with pytest.raises(ValueError, match=r"target function failed"):
        simulate(icub, lambda t: 1 / 0, config=cfg)
    with pytest.raises(ValueError, match=r"config \(a SimConfig with a duration\) is required"):
        simulate(icub, lambda t: np.zeros((len(t), 3)))
    with pytest.raises(TypeError, match=r"model must be a gazectl.HeadModel"):
        simulate("icub", np.zeros((101, 3)), config=cfg)
    # The C++ boundary validates too (std::invalid_argument -> ValueError naming the field).
    from gazectl import _core

    z = np.zeros(5)
    g = np.array([3.5, 15.0, 0.1])

    def cfg_of(neck):
        return _core.controller_config(neck, g, 1, False, 0, 0.0, 6, 1, True, True, 10.0)

    with pytest.raises(ValueError, match=r"rate = -1; allowed: a finite number > 0"):
        _core.MonoGazeController(icub._core, cfg_of(g), -1.0)
    with pytest.raises(ValueError, match=r"neck\.k = -15"):
        _core.MonoGazeController(icub._core, cfg_of(np.array([3.5, -15, 0.1])), 1000.0)
    c = _core.MonoGazeController(icub._core, cfg_of(g), 1000.0)
    with pytest.raises(ValueError, match=r"substeps must be an integer >= 1, got 0"):
        _sim.run_rigid(c, icub._core, np.zeros((3, 3)), False, z, z, True, True, 0)
    with pytest.raises(ValueError, match=r"q0\[4\] \(eye_pan\) = 3\.0+ rad lies outside the joint limits"):
        _sim.run_rigid(c, icub._core, np.zeros((3, 3)), False, np.array([0, 0, 0, 0, 3.0]), z, True, True, 2)


def test_gains_too_fast_for_the_rate_warn(icub):
    t = _point(icub, 10, 0)
    with pytest.warns(RuntimeWarning, match=r"eye_lambda = 2000 1/s exceeds 2 pi rate / 5"):
        simulate(icub, t, ControllerConfig(eye_lambda=2000.0), SimConfig(duration=0.01))
    with pytest.warns(RuntimeWarning, match=r"neck: the boundary layer's gain 3000 1/s exceeds 2 rate = 2000"):
        simulate(icub, t, ControllerConfig(neck_k=300.0, neck_eps=0.1), SimConfig(duration=0.01))
    with pytest.warns(RuntimeWarning, match=r"eye: the boundary layer's gain 300 1/s exceeds 2 rate = 200"):
        simulate(icub, t, ControllerConfig(), SimConfig(duration=0.1, rate=100.0))
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for c in (ControllerConfig.paper(), ControllerConfig.tuned(), ControllerConfig(switch="sign"),
                  ControllerConfig(switch="paper")):
            simulate(icub, t, c, SimConfig(duration=0.01))


def test_nan_target_mid_run_is_held_and_recorded(icub):
    n = 1001
    eye, fwd, lat, up = _eye_frame(icub)
    t = np.arange(n) / 1000.0
    targets = eye + 1.5 * fwd + np.outer(0.4 * np.sin(3 * t), lat) + np.outer(0.2 * t, up)  # moving
    bad = targets.copy()
    bad[300:320] = np.nan
    bad[700, 1] = np.inf
    r = simulate(icub, bad, ControllerConfig.tuned(), SimConfig(duration=1.0))
    kinds = [(e["tick"], e["kind"]) for e in r.events]
    assert kinds == [(300, "nan_target"), (320, "target_restored"), (700, "nan_target"), (701, "target_restored")]
    assert "keeping the last command" in r.events[0]["message"] and "20 tick(s)" in r.events[1]["message"]
    assert r.events[0]["t"] == pytest.approx(0.3)
    np.testing.assert_array_equal(r.target[300:320], np.tile(targets[299], (20, 1)))
    assert len(r) == n and np.all(np.isfinite(r.q)) and np.all(np.isfinite(r.tau))
    # Holding a target is the same as being given it again: the run equals that clean one.
    held = targets.copy()
    held[300:320] = targets[299]
    held[700] = targets[699]
    clean = simulate(icub, held, ControllerConfig.tuned(), SimConfig(duration=1.0))
    np.testing.assert_array_equal(r.q, clean.q)
    # A run whose first targets are not finite holds the initial posture until one arrives.
    early = targets.copy()
    early[:10] = np.nan
    r = simulate(icub, early, ControllerConfig(), SimConfig(duration=1.0))
    assert r.events[0]["kind"] == "nan_target" and "no command yet: holding the posture" in r.events[0]["message"]
    assert np.all(r.ik_status[:10] == Status.INVALID_INPUT) and np.all(r.q_des[:10] == 0.0)
    assert np.all(r.ik_status[10:] != Status.INVALID_INPUT)
    # All NaN: completes, holds, says so at the end.
    r = simulate(icub, np.full((101, 3), np.nan), config=SimConfig(duration=0.1))
    assert [e["kind"] for e in r.events] == ["nan_target", "target_held_at_end"]
    assert np.all(np.isfinite(r.tau))


def test_target_function_equals_array(icub):
    eye, fwd, lat, up = _eye_frame(icub)
    fn = lambda t: eye + 1.5 * fwd + np.outer(0.2 * np.sin(2 * t), lat)  # noqa: E731
    cfg = SimConfig(duration=0.3)
    a = simulate(icub, fn, ControllerConfig.tuned(), cfg)
    b = simulate(icub, fn(cfg.times()), ControllerConfig.tuned(), cfg)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.t, cfg.times())


def test_result_outputs(icub, tmp_path):
    r = simulate(icub, _point(icub, 15, 5), ControllerConfig(), SimConfig(duration=0.05, rate=200.0))
    assert isinstance(r, SimResult) and len(r) == 11
    shapes = {"t": (11,), "target": (11, 3), "q": (11, 5), "qd": (11, 5), "q_des": (11, 5), "tau": (11, 5),
              "S": (11, 5), "gaze_point": (11, 3), "gaze_error": (11,), "face_error": (11,), "ik_status": (11,),
              "tau_saturated": (11,), "at_limit": (11,)}
    for k, s in shapes.items():
        assert getattr(r, k).shape == s, k
    assert r.ik_status.dtype == np.uint8 and r.tau_saturated.dtype == np.uint8 and r.at_limit.dtype == np.uint8
    assert set(r.timing) == {"controller", "dynamics", "integration", "other", "total"}
    assert all(v >= 0 for k, v in r.timing.items() if k != "other")
    assert r.timing["total"] <= r.wall_time and r.model_name == "icub"
    # gaze point: on the gaze ray, at the target's distance
    f = icub.fk(r.q[-1])["eye"]
    d = np.linalg.norm(r.target[-1] - f[:3, 3])
    np.testing.assert_allclose(r.gaze_point[-1], f[:3, 3] + d * f[:3, 2], atol=1e-12)
    p = r.to_csv(tmp_path / "run.csv")
    lines = p.read_text().splitlines()
    header = lines[0].split(",")
    assert len(lines) == 12 and header[:5] == ["t_s", "target_x_m", "target_y_m", "target_z_m", "q_neck_pitch_rad"]
    assert {"qd_eye_pan_rad_s", "tau_neck_yaw_Nm", "S_eye_tilt_rad_s", "q_des_neck_roll_rad", "qd_des_eye_pan_rad_s",
            "tau_motor_eye_pan_Nm", "gaze_error_right_rad", "face_error_rad", "ik_status", "tau_saturated_mask",
            "at_limit_mask", "motion_done", "measurement_ok"} <= set(header)
    row = lines[-1].split(",")
    assert float(row[header.index("q_neck_yaw_rad")]) == r.q[-1, 2] and int(row[header.index("ik_status")]) == r.ik_status[-1]
    # Every recorded array is in the file, exactly (so every metric can be re-derived from it).
    table = np.loadtxt(p, delimiter=",", skiprows=1)
    col = {name: i for i, name in enumerate(header)}
    for name, unit in (("q", "rad"), ("qd", "rad_s"), ("q_des", "rad"), ("tau", "Nm"), ("tau_motor", "Nm")):
        got = table[:, [col[f"{name}_{j}_{unit}"] for j in r.joint_names]]
        np.testing.assert_array_equal(got, getattr(r, name), err_msg=name)
    np.testing.assert_array_equal(table[:, col["gaze_error_right_rad"]], r.gaze_error)
    d = json.loads(json.dumps(r.to_dict()))
    assert d["controller"]["neck_lambda"] == 3.5 and d["config"]["rate"] == 200.0 and d["summary"]["ticks"] == 11
    assert len(json.loads(json.dumps(r.to_dict(include_arrays=True)))["arrays"]["q"]) == 11


# ---------------------------------------------------------------------------------------------
# the tuned profile: saccade time and VOR, beside the paper profile
# ---------------------------------------------------------------------------------------------
def _shift_metrics(r: SimResult) -> dict:
    """Saccade and VOR numbers of one gaze shift [s, deg]: first time within 0.5 deg, time from
    which it stays within 0.5 deg, first time within 0.1 deg ("on target"), the largest error from
    then on while the neck still moves (> 1 deg/s) and the same from 30 ms later (the settled VOR
    residual), the neck speed when the gaze arrived."""
    ge = np.degrees(r.gaze_error)
    n = len(ge)
    neck_speed = np.degrees(np.linalg.norm(r.qd[:, :3], axis=1))

    def first(mask):
        i = np.nonzero(mask)[0]
        return int(i[0]) if len(i) else n - 1

    out = np.nonzero(ge >= 0.5)[0]
    i_on = int(out[-1] + 1) if len(out) else 0
    i05, i01 = first(ge < 0.5), first(ge < 0.1)

    def worst_from(i):  # nan: the neck had stopped by then
        moving = (np.arange(n) >= i) & (neck_speed > 1.0)
        return float(ge[moving].max()) if moving.any() else math.nan

    return {
        "reach_0.5": float(r.t[i05]),
        "on_0.5": float(r.t[min(i_on, n - 1)]),
        "in_0.1": float(r.t[i01]),
        "max_after_reach_0.5": worst_from(i05),
        "vor_max": worst_from(i01),
        "vor_settled": worst_from(i01 + 30),
        "neck_speed": float(neck_speed[i01]),
    }


SHIFTS = [(20, 0), (25, 0), (30, 0), (-25, 0), (0, -25), (20, -15), (-18, -18), (25, 10)]


def test_tuned_profile_saccade_and_vor(icub):
    """20-30 deg gaze shifts within the eyes' range, from the zero pose: the tuned profile is on
    target (< 0.5 deg) within 0.1 s and, once within 0.1 deg, stays there while the neck still
    turns (the eyes counter-rotate: a VOR). The paper profile's numbers are printed beside."""
    rows = []
    for az, el in SHIFTS:
        t = _point(icub, az, el)
        r0 = simulate(icub, t, ControllerConfig.tuned(), SimConfig(duration=1.5))
        amp = np.degrees(r0.gaze_error[0])
        assert 19.9 < amp < 30.1
        tu = _shift_metrics(r0)
        pa = _shift_metrics(simulate(icub, t, ControllerConfig.paper(), SimConfig(duration=1.5)))
        rows.append((az, el, amp, tu, pa))
        assert tu["on_0.5"] <= 0.1, f"({az}, {el}): on target after {tu['on_0.5']} s"
        assert tu["vor_max"] < 0.1, f"({az}, {el}): the gaze left the 0.1 deg band ({tu['vor_max']} deg) while the neck moved"
        assert tu["neck_speed"] > 20.0  # the neck was still turning fast when the gaze arrived: a real VOR test
        assert np.all(np.abs(r0.tau) <= icub.effort_limit) and not np.any(r0.tau_saturated)
        assert np.max(np.abs(r0.qd[:, 3:])) < icub.velocity_limit[3]  # eye speed below its (estimated) limit
    print("\n  shift (az, el)   | tuned: <0.5 from | <0.1 at | max after, neck moving | +30 ms || "
          "paper: first <0.5 | <0.5 from | max after first <0.5, neck moving")
    for az, el, amp, tu, pa in rows:
        print(f"  ({az:4d},{el:4d}) {amp:4.1f} | {1e3 * tu['on_0.5']:5.0f} ms | {1e3 * tu['in_0.1']:4.0f} ms | "
              f"{tu['vor_max']:.4f} deg ({tu['neck_speed']:3.0f} deg/s) | {tu['vor_settled']:.4f} || "
              f"{1e3 * pa['reach_0.5']:5.0f} ms | {1e3 * pa['on_0.5']:5.0f} ms | {pa['max_after_reach_0.5']:.3f} deg")


def test_feedforward_for_moving_targets(icub):
    """What the feedforward changes: tracking a moving target, the gaze and face errors."""
    eye, fwd, lat, up = _eye_frame(icub)
    p0 = eye + 1.5 * fwd
    cases = {
        "linear 0.3 m/s": lambda t: p0 + np.outer(np.minimum(t, 1.5), 0.3 * lat + 0.1 * up)
        + np.outer(np.maximum(t - 1.5, 0.0), -0.6 * lat - 0.1 * up),
        "circle 75 mm, pi Hz": lambda t: p0 + 0.075 * (np.outer(np.cos(2 * np.pi**2 * t), lat)
                                                      + np.outer(np.sin(2 * np.pi**2 * t), up)),
    }
    for name, fn in cases.items():
        stats = {}
        for ff in (False, True):
            r = simulate(icub, fn, ControllerConfig(feedforward=ff), SimConfig(duration=3.0))
            sel = r.t > 1.0
            stats[ff] = (np.degrees(r.gaze_error[sel]).mean(), np.degrees(r.gaze_error[sel]).max(),
                         np.degrees(r.face_error[sel]).mean(), np.max(np.abs(r.tau)))
            assert np.all(np.abs(r.tau) <= icub.effort_limit)
        print(f"paper gains, {name}: gaze error mean/max {stats[False][0]:.3f}/{stats[False][1]:.3f} deg without "
              f"feedforward, {stats[True][0]:.4f}/{stats[True][1]:.4f} with; face error mean {stats[False][2]:.2f} -> "
              f"{stats[True][2]:.3f} deg; peak |tau| {stats[False][3]:.2f} -> {stats[True][3]:.2f} N m")
        assert stats[True][0] < 0.1 * stats[False][0] and stats[True][2] < 0.1 * stats[False][2]
