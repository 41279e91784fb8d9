"""A moving torso rejected like a VOR (gazectl.heads.torso, SimConfig.torso).

* the moving-base transform: T_world_base(0) is the identity exactly, and A(0) (H0 and the torso DH
  rows at zero, written out here from the iKin table) is the model's joints[0].placement;
* a zero torso motion reproduces the fixed-base simulator;
* the plant's base-motion effect against an independent pure-Python Pinocchio computation (an
  8-DOF model assembled here with pin.appendModel, RNEA at the plant's accelerations);
* with the torso swaying (yaw, pitch, roll, 0.5-2 Hz, 5-20 deg) and a fixed world target, the
  tuned profile's gaze error RMS is >= 90% below the same run with the compensation off; the
  paper profile's numbers are printed beside it (asserted only: better than off);
* level = gravity keeps the camera's horizon level, level = torso keeps the torso's;
* a recorded torso array gives the same run as the sway it samples;
* bad input: ValueErrors naming the field.

pytest -s prints the measured numbers.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import gazectl
from gazectl.experiments import scenarios
from gazectl.control import ControllerConfig
from gazectl.sim import SimConfig, simulate
from gazectl.heads.torso import TORSO_LIMITS, Sway, TorsoMotion

pin = pytest.importorskip("pinocchio")
from gazectl import _sim  # noqa: E402
from gazectl.dynamics import to_pinocchio  # noqa: E402

HP = math.pi / 2
# iKin iCubEye v2 (icub-main iKinFwd.cpp), written out independently of robots.hpp: H0 and the
# torso rows (a, d, alpha, offset).
H0 = np.array([[0, -1, 0, 0], [0, 0, -1, 0], [1, 0, 0, 0], [0, 0, 0, 1]], dtype=float)
TORSO_ROWS = ((0.032, 0.0, HP, 0.0), (0.0, -0.0055, HP, -HP), (0.0, -0.2233, -HP, -HP))


def dh(a, d, alpha, theta):
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]])


def A(theta):
    T = H0.copy()
    for (a, d, al, off), th in zip(TORSO_ROWS, theta):
        T = T @ dh(a, d, al, th + off)
    return T


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


@pytest.fixture(scope="module")
def icub():
    return gazectl.icub()


def world_target(model):
    """1 m straight ahead of the eye at the zero pose: the gaze starts on it."""
    e = model.fk(np.zeros(5))["eye"]
    return e[:3, 3] + 1.0 * e[:3, 2]


# ---------------------------------------------------------------------------------------------
# kinematics of the moving base
# ---------------------------------------------------------------------------------------------
def test_zero_torso_is_todays_base(icub):
    assert np.array_equal(_sim.torso_base_pose(np.zeros(3)), np.eye(4))  # exactly
    np.testing.assert_allclose(A(np.zeros(3)), icub.joint(0)["placement"], atol=1e-15)


def test_base_pose_matches_dh(icub):
    rng = np.random.default_rng(3)
    A0inv = np.linalg.inv(A(np.zeros(3)))
    for _ in range(10):
        th = np.array([rng.uniform(lo, hi) for lo, hi in TORSO_LIMITS])
        np.testing.assert_allclose(_sim.torso_base_pose(th), A(th) @ A0inv, atol=1e-14)


# ---------------------------------------------------------------------------------------------
# the plant: an independent 8-DOF Pinocchio model in Python
# ---------------------------------------------------------------------------------------------
def python_full_model(model):
    tm = pin.Model()
    parent = 0
    placement = H0
    for i, (a, d, al, off) in enumerate(TORSO_ROWS):
        parent = tm.addJoint(parent, pin.JointModelRZ(), pin.SE3(placement[:3, :3], placement[:3, 3]), f"t{i}")
        placement = dh(a, d, al, off)
    fid = tm.addFrame(pin.Frame("torso_end", parent, 0, pin.SE3(placement[:3, :3], placement[:3, 3]),
                                pin.FrameType.OP_FRAME))
    head, _ = to_pinocchio(model)
    Ai = np.linalg.inv(A(np.zeros(3)))
    full = pin.appendModel(tm, head, fid, pin.SE3(Ai[:3, :3], Ai[:3, 3]))
    full.gravity = pin.Motion(np.r_[-9.81 * np.asarray(model.up), 0, 0, 0])
    return full


def test_head_block_dynamics_crosscheck(icub):
    full = python_full_model(icub)
    assert full.nv == 8
    data = full.createData()
    rng = np.random.default_rng(11)
    for _ in range(6):
        tq = np.array([rng.uniform(lo, hi) for lo, hi in TORSO_LIMITS]) * 0.5
        tv, ta = rng.normal(0, 1.5, 3), rng.normal(0, 20, 3)
        q = rng.uniform(icub.lower, icub.upper) * 0.5
        qd, tau = rng.normal(0, 2, 5), rng.normal(0, 0.3, 5)
        M, b = _sim.terms(icub._core, q, qd, True, tq, tv, ta)
        q8, v8 = np.r_[tq, q], np.r_[tv, qd]
        Mf = pin.crba(full, data, q8)
        Mf = np.triu(Mf) + np.triu(Mf, 1).T
        np.testing.assert_allclose(M, Mf[3:, 3:], rtol=1e-12, atol=1e-14)
        bf = pin.nonLinearEffects(full, data, q8, v8) + Mf[:, :3] @ ta
        np.testing.assert_allclose(b, bf[3:], rtol=1e-10, atol=1e-12)
        # The plant's head accelerations: RNEA at (a_t, a_h) gives back tau on the head rows.
        ah = _sim.forward(icub._core, q, qd, tau, True, tq, tv, ta)
        np.testing.assert_allclose(pin.rnea(full, data, q8, v8, np.r_[ta, ah])[3:], tau, rtol=1e-9, atol=1e-11)
        # The base's motion matters: the fixed-base terms differ.
        M0, b0 = _sim.terms(icub._core, q, qd)
        assert np.max(np.abs(b - b0)) > 1e-3
        # The world frames: the eye of the 8-DOF model = T_world_base * the head model's eye.
        pin.framesForwardKinematics(full, data, q8)
        eye = data.oMf[full.getFrameId("eye")].homogeneous
        np.testing.assert_allclose(eye, _sim.torso_base_pose(tq) @ icub.fk(q)["eye"], atol=1e-12)


def test_zero_torso_reproduces_fixed_base(icub):
    sc = scenarios.builtin("paper-step", icub)
    for prof in (ControllerConfig.tuned(), ControllerConfig.paper()):
        cfg = SimConfig(duration=sc.duration, q0=sc.q0)
        a = simulate(icub, sc, prof, cfg)
        assert a.torso is None and a.side_tilt_world is None
        zero = TorsoMotion.sway("yaw", 0.0, 1.0)
        for level in ("gravity", "torso"):
            b = simulate(icub, sc, prof, SimConfig(duration=sc.duration, q0=sc.q0, torso=zero, level=level))
            assert np.array_equal(b.torso, np.zeros((len(b), 3)))
            np.testing.assert_allclose(b.q, a.q, atol=1e-10)
            np.testing.assert_allclose(b.tau, a.tau, atol=1e-8)
            np.testing.assert_allclose(b.gaze_error, a.gaze_error, atol=1e-10)
            np.testing.assert_array_equal(b.ik_status, a.ik_status)


# ---------------------------------------------------------------------------------------------
# the VOR: compensation on against off
# ---------------------------------------------------------------------------------------------
SWAYS = [("yaw", 10, 1.0), ("yaw", 20, 2.0), ("pitch", 20, 0.5), ("pitch", 5, 2.0), ("roll", 5, 2.0),
         ("roll", 20, 0.5)]


def _run(model, torso, prof, **kw):
    cfg = SimConfig(duration=4.0, torso=torso, **kw)
    r = simulate(model, world_target(model), prof, cfg)
    assert np.all(np.isfinite(r.q))
    return r


@pytest.mark.parametrize("joint,amp_deg,freq", SWAYS)
def test_compensation_cuts_gaze_error(icub, joint, amp_deg, freq):
    torso = TorsoMotion.sway(joint, math.radians(amp_deg), freq)
    out = {}
    for name, prof in (("tuned", ControllerConfig.tuned()), ("paper", ControllerConfig.paper())):
        on = _run(icub, torso, prof)
        off = _run(icub, torso, prof, compensate=False)  # the IK ignores the base (the law still knows it)
        off_all = _run(icub, torso, prof, compensate=False, base_dynamics=False)
        e = {k: np.degrees(r.gaze_error) for k, r in (("on", on), ("off", off), ("off_all", off_all))}
        out[name] = {k: (rms(v), float(v.max())) for k, v in e.items()}
        print(f"\n{joint} +-{amp_deg} deg {freq} Hz, {name}: gaze error RMS / max [deg] on "
              f"{out[name]['on'][0]:.4f} / {out[name]['on'][1]:.4f}, off {out[name]['off'][0]:.3f} / "
              f"{out[name]['off'][1]:.3f}, off (IK and law) {out[name]['off_all'][0]:.3f} / {out[name]['off_all'][1]:.3f}; "
              f"reduction {100 * (1 - out[name]['on'][0] / out[name]['off'][0]):.2f}%")
        assert out[name]["on"][0] < out[name]["off"][0]
        assert out[name]["on"][0] < out[name]["off_all"][0]
    # The claim: the tuned profile cuts the RMS by >= 90%.
    assert out["tuned"]["on"][0] <= 0.1 * out["tuned"]["off"][0]
    assert out["tuned"]["on"][0] <= 0.1 * out["tuned"]["off_all"][0]


def test_builtin_torso_scenarios(icub):
    assert set(scenarios.torso_scenario_names()) == {"torso-sway-yaw", "torso-sway-pitch", "torso-sway-roll",
                                                     "torso-walk"}
    assert not set(scenarios.torso_scenario_names()) & set(scenarios.builtin_names())
    for name in scenarios.torso_scenario_names():
        s = scenarios.torso_scenario(name, icub)
        json.dumps(s.to_dict())
        res = {}
        for comp in (True, False):
            cfg = SimConfig(duration=s.scenario.duration, q0=s.scenario.q0, torso=s.torso, compensate=comp)
            r = simulate(icub, s.scenario, ControllerConfig.tuned(), cfg)
            res[comp] = rms(np.degrees(r.gaze_error))
        print(f"\n{name} (tuned): gaze error RMS on {res[True]:.4f} deg, off {res[False]:.3f} deg")
        assert res[True] <= 0.1 * res[False]
        d = r.to_dict()
        json.dumps(d)
        assert d["config"]["torso"]["sways"]


def test_level_gravity_or_torso(icub):
    torso = TorsoMotion.sway("roll", math.radians(10), 1.0)
    g = _run(icub, torso, ControllerConfig.tuned(), level="gravity")
    t = _run(icub, torso, ControllerConfig.tuned(), level="torso")
    tilt_g, tilt_t = (float(np.degrees(np.max(np.abs(r.side_tilt_world)))) for r in (g, t))
    roll_g, roll_t = (float(np.degrees(np.max(np.abs(r.q[:, 1])))) for r in (g, t))
    print(f"\nroll +-10 deg 1 Hz: horizon tilt max {tilt_g:.2f} deg (gravity) vs {tilt_t:.2f} deg (torso); "
          f"neck roll max {roll_g:.2f} vs {roll_t:.2f} deg")
    assert tilt_g < 3.0 and 9.0 < tilt_t < 11.0
    assert roll_g > 7.0 and roll_t < 1.0
    # Both point the eye at the target.
    assert rms(np.degrees(g.gaze_error)) < 0.01 and rms(np.degrees(t.gaze_error)) < 0.01


def test_recorded_equals_sampled_sway(icub):
    sway = TorsoMotion.sway("yaw", math.radians(10), 1.0) + TorsoMotion.sway("pitch", math.radians(5), 0.5)
    ts = np.arange(0, 4.0 + 1e-9, 0.005)  # 200 Hz recording
    rec = TorsoMotion.recorded(sway.evaluate(ts)[0], rate=200.0)
    q, v, a = rec.evaluate(np.array([0.5, 1.2345, 3.0]))
    q0, v0, a0 = sway.evaluate(np.array([0.5, 1.2345, 3.0]))
    np.testing.assert_allclose(q, q0, atol=1e-7)
    np.testing.assert_allclose(v, v0, atol=1e-4)
    np.testing.assert_allclose(a, a0, atol=0.1)
    r1, r2 = (_run(icub, m, ControllerConfig.tuned()) for m in (sway, rec))
    np.testing.assert_allclose(r2.torso, r1.torso, atol=1e-6)
    assert abs(rms(np.degrees(r2.gaze_error)) - rms(np.degrees(r1.gaze_error))) < 0.01


# ---------------------------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "make,field",
    [
        (lambda: TorsoMotion.sway("yaw", float("nan"), 1.0), "amplitude"),
        (lambda: TorsoMotion.sway("yaw", float("inf"), 1.0), "amplitude"),
        (lambda: TorsoMotion.sway("yaw", -0.1, 1.0), "amplitude"),
        (lambda: TorsoMotion.sway("yaw", 0.1, 0.0), "frequency"),
        (lambda: TorsoMotion.sway("yaw", 0.1, -2.0), "frequency"),
        (lambda: TorsoMotion.sway("yaw", 0.1, float("nan")), "frequency"),
        (lambda: TorsoMotion.sway("yaw", 0.1, 1.0, phase=float("nan")), "phase"),
        (lambda: TorsoMotion.sway("neck", 0.1, 1.0), "joint"),
        (lambda: TorsoMotion.recorded(np.zeros((10, 2)), 100.0), "angles"),
        (lambda: TorsoMotion.recorded(np.zeros(30), 100.0), "angles"),
        (lambda: TorsoMotion.recorded(np.zeros((1, 3)), 100.0), "angles"),
        (lambda: TorsoMotion.recorded(np.full((10, 3), np.nan), 100.0), "angles"),
        (lambda: TorsoMotion.recorded(np.zeros((10, 3)), 0.0), "rate"),
        (lambda: TorsoMotion(sways=(Sway("yaw", 0.1, 0.0),)).validate(), "frequency"),
    ],
)
def test_bad_torso(make, field):
    with pytest.raises(ValueError, match=field):
        make()


def test_bad_sim_config(icub):
    p = world_target(icub)
    ok = TorsoMotion.sway("yaw", 0.1, 1.0)
    for kw, field, err in (  # a wrong type: TypeError; a wrong value: ValueError
        ({"torso": "yaw"}, "torso", TypeError),
        ({"torso": ok, "level": "world"}, "level", ValueError),
        ({"torso": ok, "compensate": 1}, "compensate", TypeError),
        ({"torso": ok, "base_dynamics": None}, "base_dynamics", TypeError),
        ({"torso": TorsoMotion.sway("roll", math.radians(45), 1.0)}, "torso", ValueError),  # beyond +-39 deg
        ({"torso": TorsoMotion(sways=(Sway("yaw", float("nan"), 1.0),))}, "amplitude", ValueError),
    ):
        with pytest.raises(err, match=field):
            simulate(icub, p, ControllerConfig.tuned(), SimConfig(duration=0.5, **kw))


@pytest.mark.parametrize("joint,amp_deg,freq", [("yaw", 10, 1.0), ("pitch", 5, 2.0), ("roll", 5, 2.0)])
@pytest.mark.parametrize("which", ["stereo", "pan_tilt"])
def test_the_torso_under_stereo_and_pan_tilt_heads_in_closed_loop(which, joint, amp_deg, freq):
    """iCub's swaying torso under the stereo head and under PR2's pan-tilt head (from its file), on the
    Pinocchio plant, a world-fixed target: with the base compensated (the VOR) the tuned profile
    cuts the gaze error's RMS by >= 90 % against the IK ignoring the base, as on the one-eye head."""
    from pathlib import Path

    model = gazectl.icub_stereo() if which == "stereo" else gazectl.from_urdf(
        Path(__file__).resolve().parent.parent / "data" / "robots" / "pr2" / "pr2.urdf")
    if which == "stereo":
        E = model.fk(np.zeros(6))["head_center"]
        target = E[:3, 3] + 1.5 * E[:3, 2]
    else:
        o, d = model.gaze_ray(np.zeros(2))
        target = o + 1.5 * d
    torso = TorsoMotion.sway(joint, math.radians(amp_deg), freq)
    runs = {}
    for comp in (True, False):
        r = simulate(model, target, ControllerConfig.tuned(), SimConfig(duration=3.0, torso=torso, compensate=comp))
        assert np.all(np.isfinite(r.q)) and not [e for e in r.events if e.get("kind") == "fault"]
        assert np.ptp(r.torso[:, ("pitch", "roll", "yaw").index(joint)]) > math.radians(amp_deg)  # it swayed
        runs[comp] = rms(np.degrees(r.gaze_error[r.t >= 1.0]))
    print(f"\n  {which}, {joint} +-{amp_deg} deg {freq} Hz: gaze error RMS {runs[True]:.4f} deg compensated, "
          f"{runs[False]:.3f} deg with the IK ignoring the base")
    assert runs[True] <= 0.1 * runs[False]
