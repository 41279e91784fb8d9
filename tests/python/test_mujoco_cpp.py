"""The C++ MuJoCo plant (gazectl.sim.mujoco_cpp.CppMujocoPlant, src/sim/mujoco_plant.hpp) against the
Python one (gazectl.sim.mujoco_plant.MujocoPlant): two implementations of the same plant, given the
same head, actuator, imperfections, seed and commands, agree to 1e-12 at every tick — in open loop
(read / write / advance from Python, commands computed from the plants' own measurements) over
seeded random cases (several seeds; the ideal plant and each imperfection alone at a random level,
and random mixes; torque motors, ideal and firmware servos; iCub's one-eye head, with its rotors, the
paper's head and iCub's two eyes; control periods that are and are not whole numbers of MuJoCo
steps), and in closed loop (simulate: the C++ loop on the C++ plant against the loop calling the
Python plant). The same for the one-eye head on iCub's moving torso (the torso path evaluated in C++
against TorsoMotion.evaluate; read_base / truth_base compared too) and for pan-tilt heads
(CppPanTiltMujocoPlant against PanTiltMujocoPlant). Also: the version check's refusal, bad input
refused alike, and the auto / cpp / python selection."""

from __future__ import annotations

import math
import sys
import warnings

import numpy as np
import pytest

import gazectl
from gazectl import _sim
from gazectl.sim import SimConfig, simulate
from gazectl.sim import mujoco_cpp
from gazectl.sim.imperfections import Imperfections
from gazectl.sim.mujoco_cpp import CppMujocoPlant, CppPanTiltMujocoPlant, cpp_status, make_mujoco_plant, torso_path
from gazectl.sim.mujoco_pan_tilt import PanTiltMujocoPlant
from gazectl.sim.mujoco_plant import DIVERGENCE_SPEED, MujocoPlant

mujoco = pytest.importorskip("mujoco")
if sys.version_info < (3, 11) or sys.platform == "win32":  # pyproject.toml: no mujoco-core wheel, no C++ plant
    pytest.skip("the build requires bring MuJoCo's headers on CPython >= 3.11 (not Windows) only",
                allow_module_level=True)

TOL = 1e-12
SEEDS = (0, 1, 2, 3)
HEADS = {"icub": gazectl.icub, "icub-rotors": lambda: gazectl.icub(rotors=True), "paper": gazectl.paper_head,
         "icub-stereo": gazectl.icub_stereo}


def test_the_cpp_plant_is_built_and_serves_here():
    # The test environment installs mujoco and the build requires bring its headers: the C++ plant
    # must be there (a silent fallback to the Python plant would skip everything below).
    assert _sim.MUJOCO_HEADER_VERSION == mujoco.__version__
    assert cpp_status() == (True, mujoco.__version__)
    assert _sim.mujoco_loaded()


def _levels(rng: np.random.Generator, actuator: str):
    """Each imperfection alone at a random level (the realistic range of a small head), as text."""
    out = {
        "mass": f"mass={rng.uniform(0.6, 1.6):.6g}",
        "inertia": f"inertia={rng.uniform(0.6, 1.6):.6g}",
        "com": f"com={rng.uniform(0.0, 0.01):.6g}",
        "friction": f"friction={rng.uniform(1e-4, 0.02):.6g}",
        "damping": f"damping={rng.uniform(1e-4, 2e-3):.6g}",
        "armature": f"armature={rng.uniform(1e-9, 1e-7):.6g},gear={rng.uniform(10, 100):.6g}",
        "gear": f"gear={rng.uniform(1, 100):.6g}",
        "encoder": f"encoder={int(rng.choice([1024, 4096, 65536]))}",
        "tacho": f"encoder={int(rng.choice([1024, 4096]))},velocity_sensor=1",
        "delay": f"delay={rng.uniform(0.5e-3, 8e-3):.6g}",
        "delay_ticks": f"delay={int(rng.integers(1, 8))}ticks",
        "q_noise": f"q_noise={rng.uniform(1e-5, 1e-3):.6g}",
        "qd_noise": f"qd_noise={rng.uniform(1e-3, 0.1):.6g}",
        "torque_noise": f"torque_noise={rng.uniform(1e-4, 5e-3):.6g}",
        "jitter": f"jitter={rng.uniform(1e-5, 2e-4):.6g}",
        "motor_speed": f"motor_speed={rng.uniform(1.1, 3.0):.6g}",
    }
    if actuator != "torque":
        out["servo"] = f"servo_rate={float(rng.choice([250.0, 500.0, 1000.0])):g}"
        out["servo_encoder"] = f"servo_rate=1000,encoder=4096,motor_speed={rng.uniform(1.1, 2):.4g}"
    return out


def _mixes(rng: np.random.Generator, actuator: str, n: int):
    """n random mixes of several imperfections (a key given by two picks keeps the first value)."""
    levels = list(_levels(rng, actuator).items())
    out = []
    for _ in range(n):
        pick = rng.choice(len(levels), size=int(rng.integers(3, 7)), replace=False)
        fields = {}
        for i in pick:
            for item in levels[i][1].split(","):
                key = item.split("=")[0]
                fields.setdefault(key, item)
        out.append(("mix:" + "+".join(levels[i][0] for i in pick), ",".join(fields.values())))
    return out


def _commands(head_name, plant, rng, q, qd, k, goal):
    """A command from the plant's own measurement (so a disagreement in read() shows in the motion):
    a PD toward a goal (torque), the goal and a small rate (position), or a rate toward it (velocity)."""
    if plant.command_mode == "torque":
        e = plant.effort_limit
        return np.clip(e * (2.0 * (goal - q) - 0.05 * qd) + 0.01 * e * rng.standard_normal(plant.n_joints), -e, e), None
    if plant.command_mode == "position":
        return goal, 0.05 * rng.standard_normal(plant.n_joints)
    return 3.0 * (goal - q) + 0.05 * rng.standard_normal(plant.n_joints), None


def _base_difference(x, y):
    """The largest |difference| of two base states (q, v, a), NaN where both are NaN."""
    for u, v in zip(x, y):
        assert np.array_equal(np.isnan(u), np.isnan(v))
    return max((float(np.nanmax(np.abs(u - v))) if np.any(np.isfinite(u)) else 0.0) for u, v in zip(x, y))


def _closed_loop_difference(a, b, keys, event_keys=("tick", "kind", "message")):
    """The largest difference between two simulate results over the float columns ``keys`` (their
    NaNs in the same places), after asserting that the discrete columns and the events agree."""
    worst = 0.0
    for key in keys:
        x, y = np.asarray(getattr(a, key)), np.asarray(getattr(b, key))
        assert np.array_equal(np.isnan(x), np.isnan(y)), key
        if np.any(np.isfinite(x)):
            worst = max(worst, float(np.nanmax(np.abs(x - y))))
    for key in ("ik_status", "tau_saturated", "at_limit", "motion_done", "measurement_ok"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key), err_msg=key)
    assert [tuple(e[k] for k in event_keys) for e in a.events] == [tuple(e[k] for k in event_keys) for e in b.events]
    return worst


def _run_pair(head, actuator, text, seed, dt, timestep, ticks, divergence_speed=math.inf, torso=False):
    """Both plants driven alike for `ticks` periods: (largest |difference| of read, truth and time
    over every tick — and on iCub's torso (`torso` True or a TorsoMotion) of read_base and
    truth_base —, the Python plant's measured q trajectory, the two divergences)."""
    imp = Imperfections.parse(text) if text else None
    kw = dict(timestep=timestep, seed=seed, divergence_speed=divergence_speed, torso=torso)
    a, b = MujocoPlant(head, actuator, imp, **kw), CppMujocoPlant(head, actuator, imp, **kw)
    moving = torso is not False
    n = a.n_joints
    lo, hi = a._lower, a._upper
    rng = np.random.default_rng(1000 + seed)
    q0 = lo + (hi - lo) * rng.uniform(0.3, 0.7, n)
    qd0 = 0.1 * rng.standard_normal(n)
    a.reset(q0, qd0)
    b.reset(q0, qd0)
    worst, meas = 0.0, []
    if moving:  # the reset's base: the torso at t = 0
        worst = max(_base_difference(a.read_base(), b.read_base()), _base_difference(a.truth_base(), b.truth_base()))
    goal = q0
    cmd_rng_a, cmd_rng_b = np.random.default_rng(seed), np.random.default_rng(seed)
    for k in range(ticks):
        if k % 60 == 0:
            goal = lo + (hi - lo) * rng.uniform(0.25, 0.75, n)
        qa, qda = a.read()
        qb, qdb = b.read()
        meas.append(qa)
        worst = max(worst, float(np.nanmax(np.abs(qa - qb))), float(np.nanmax(np.abs(qda - qdb))))
        assert np.array_equal(np.isnan(qa), np.isnan(qb))
        if moving:
            worst = max(worst, _base_difference(a.read_base(), b.read_base()))
        ua, ra = _commands(None, a, cmd_rng_a, qa, qda, k, goal)
        ub, rb = _commands(None, b, cmd_rng_b, qb, qdb, k, goal)
        a.write(ua, ra)
        b.write(ub, rb)
        a.advance(dt)
        b.advance(dt)
        ta, tda = a.truth()
        tb, tdb = b.truth()
        assert np.array_equal(np.isnan(ta), np.isnan(tb)) and np.array_equal(np.isnan(tda), np.isnan(tdb))
        if moving:
            worst = max(worst, _base_difference(a.truth_base(), b.truth_base()))
        if np.all(np.isnan(ta)):
            break
        worst = max(worst, float(np.max(np.abs(ta - tb))), float(np.max(np.abs(tda - tdb))), abs(a.time - b.time))
    return worst, np.array(meas), a.divergence, b.divergence


def _cases(seed):
    rng = np.random.default_rng(seed)
    for head_name in HEADS:
        for actuator in ("torque", "position", "velocity"):
            cases = [("ideal", "")] + list(_levels(rng, actuator).items()) + _mixes(rng, actuator, 3)
            for name, text in cases:
                dt = float(rng.choice([1e-3, 1e-3, 1.5e-3, 2e-3 / 3]))  # some periods are not whole steps
                ts = 5e-4 if rng.uniform() < 0.3 else 1e-3
                if "servo_rate=250" in text and dt < 4e-3 and rng.uniform() < 0.5:
                    dt = 4e-3
                yield head_name, actuator, name, text, dt, ts


@pytest.mark.parametrize("seed", SEEDS)
def test_open_loop_agrees_with_the_python_plant(seed):
    heads = {name: make() for name, make in HEADS.items()}
    worst, where, count, diverged, moved = 0.0, None, 0, 0, []
    for head_name, actuator, name, text, dt, ts in _cases(seed):
        d, meas, div_a, div_b = _run_pair(heads[head_name], actuator, text, seed, dt, ts, ticks=200)
        count += 1
        diverged += div_a is not None
        assert div_a == div_b, (head_name, actuator, text, div_a, div_b)
        moved.append(float(np.nanmax(np.abs(meas[-1] - meas[0]))))
        if d >= worst:
            worst, where = d, (head_name, actuator, name, text, dt, ts)
    print(f"seed {seed}: {count} cases ({diverged} diverged alike), largest difference {worst:.3g} (e.g. {where}); "
          f"median motion {np.median(moved):.3g} rad")
    assert count >= 4 * 3 * 17
    assert diverged <= count // 10  # the cases move the head, they do not just blow up
    assert np.median(moved) > 0.05
    assert worst <= TOL, f"the plants differ by {worst:.3g} in {where}"


def test_the_agreement_is_not_trivial():
    """The compared trajectories depend on the seed and the imperfections (so equal trajectories
    mean equal plants, not constant ones): another seed moves a noisy plant's readings, and the
    encoder's quantisation is visible in them."""
    head = gazectl.icub()
    text = "q_noise=1e-4,qd_noise=0.01,torque_noise=2e-3,jitter=100us,encoder=4096"
    d0, m0, _, _ = _run_pair(head, "torque", text, 0, 1e-3, 1e-3, ticks=100)
    d1, m1, _, _ = _run_pair(head, "torque", text, 1, 1e-3, 1e-3, ticks=100)
    assert d0 <= TOL and d1 <= TOL
    assert np.max(np.abs(m0 - m1)) > 1e-6
    _, mq, _, _ = _run_pair(head, "position", "encoder=4096", 0, 1e-3, 1e-3, ticks=50)
    counts = mq / (2 * math.pi / 4096)
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-9)


def test_divergence_is_the_same_stop_with_the_same_reason():
    head = gazectl.icub()
    for actuator, text in (("torque", "gear=1"), ("velocity", "servo_rate=1000")):
        a = MujocoPlant(head, actuator, Imperfections.parse(text), divergence_speed=DIVERGENCE_SPEED)
        b = CppMujocoPlant(head, actuator, Imperfections.parse(text), divergence_speed=DIVERGENCE_SPEED)
        u = (head.effort_limit if actuator == "torque" else 1e3 * np.ones(5))
        for p in (a, b):
            p.reset(0.5 * (head.lower + head.upper))
            for _ in range(500):
                p.write(u)
                p.advance(1e-3)
                if p.divergence:
                    break
        assert a.divergence is not None and a.divergence == b.divergence, (a.divergence, b.divergence)
        assert a.time == b.time
        assert np.all(np.isnan(b.truth()[0])) and np.all(np.isnan(b.read()[1]))


CLOSED = [("icub", "torque", "tuned", ""), ("icub", "torque", "observed", "delay=5ms,encoder=4096,jitter=100us"),
          ("icub", "position", "servo", ""), ("icub-stereo", "torque", "tuned", ""),
          ("icub-stereo", "position", "servo", "realistic"), ("icub-stereo", "velocity", "servo", "mass=1.3,delay=3ticks"),
          ("icub-rotors", "position", "servo", "realistic"), ("icub-rotors", "velocity", "servo", "realistic"),
          ("paper", "torque", "tuned", "mass=1.3,friction=0.02,delay=5ms,encoder=4096,jitter=50us")]


@pytest.mark.parametrize("head_name,actuator,profile,text", CLOSED)
@pytest.mark.parametrize("seed", (0, 5))
def test_closed_loop_agrees_with_the_python_plant(head_name, actuator, profile, text, seed):
    from gazectl.control import ControllerConfig
    from gazectl.experiments.robustness import REALISTIC

    head = HEADS[head_name]()
    text = REALISTIC if text == "realistic" else text
    imp = Imperfections.parse(text) if text else None
    law = ControllerConfig.observed(0.005) if profile == "observed" else getattr(ControllerConfig, profile)()
    rng = np.random.default_rng(seed)
    target = np.array([rng.uniform(0.6, 1.2), rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 0.3)])
    cfg = SimConfig(duration=0.4)
    results = []
    for cls in (MujocoPlant, CppMujocoPlant):
        plant = cls(head, actuator, imp, seed=seed, divergence_speed=DIVERGENCE_SPEED)
        results.append(simulate(head, target, law, cfg, plant=plant))
    a, b = results
    assert b.plant["implementation"] == "c++"
    worst = _closed_loop_difference(a, b, ("q", "qd", "q_des", "qd_des", "tau", "S", "q_motor", "tau_motor", "q_meas",
                                           "qd_meas", "gaze_errors", "face_error"))
    assert worst <= TOL, f"closed loop differs by {worst:.3g}"
    # not a run at rest: the head moved
    assert np.nanmax(np.abs(a.q_motor[-1] - a.q_motor[0])) > 0.05


def test_version_mismatch_is_refused_clearly(monkeypatch):
    monkeypatch.setattr(mujoco_cpp, "_status", None)
    monkeypatch.setattr(mujoco_cpp, "_warned", False)
    monkeypatch.setattr(mujoco, "__version__", "3.0.99")
    ok, why = cpp_status()
    assert not ok
    for part in ("compiled against MuJoCo " + _sim.MUJOCO_HEADER_VERSION, "MuJoCo 3.0.99 is installed",
                 "pip install mujoco==" + _sim.MUJOCO_HEADER_VERSION, "engine='python'"):
        assert part in why
    with pytest.raises(RuntimeError, match="version mismatch"):
        CppMujocoPlant(gazectl.icub())
    with pytest.raises(RuntimeError, match="version mismatch"):
        make_mujoco_plant(gazectl.icub(), engine="cpp")
    with pytest.warns(RuntimeWarning, match="the Python MuJoCo plant serves"):
        p = make_mujoco_plant(gazectl.icub())
    assert isinstance(p, MujocoPlant)
    monkeypatch.setattr(mujoco_cpp, "_status", None)  # the real status again for the tests after


def test_a_library_that_is_not_mujoco_is_refused_not_loaded(tmp_path):
    fake = tmp_path / "libmujoco.so.0.0.0"
    fake.write_bytes(b"not a library")
    with pytest.raises(RuntimeError, match="cannot load MuJoCo's library"):
        _sim.mujoco_probe(str(fake))
    assert _sim.mujoco_probe(mujoco_cpp._library(mujoco)) == mujoco.__version__


def test_engine_selection():
    head = gazectl.icub()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert isinstance(make_mujoco_plant(head), CppMujocoPlant)
        assert isinstance(make_mujoco_plant(gazectl.icub_stereo(), "position"), CppMujocoPlant)
        torso = make_mujoco_plant(head, "position", torso=_sway())  # the moving torso, in C++ too
        assert isinstance(torso, CppMujocoPlant) and torso.moving_base and torso.torso == _sway()
        pan_tilt = make_mujoco_plant(_pan_tilt_head("pr2"), "position")
        assert isinstance(pan_tilt, CppPanTiltMujocoPlant)
    assert isinstance(make_mujoco_plant(head, engine="python"), MujocoPlant)
    assert isinstance(make_mujoco_plant(head, engine="python", torso=True), MujocoPlant)
    assert isinstance(make_mujoco_plant(_pan_tilt_head("pr2"), "velocity", engine="python"), PanTiltMujocoPlant)
    assert isinstance(make_mujoco_plant(_pan_tilt_head("pr2"), engine="cpp"), CppPanTiltMujocoPlant)
    with pytest.raises(ValueError, match="engine must be one of"):
        make_mujoco_plant(head, engine="fast")
    with pytest.raises(ValueError, match="fixed base"):
        simulate(head, np.array([1.0, 0.0, 0.0]), config=SimConfig(duration=0.01, torso=_sway()), plant=CppMujocoPlant(head))


def _sway():
    from gazectl.heads.torso import TorsoMotion

    return TorsoMotion.sway("yaw", 0.05, 0.5)


def test_bad_input_is_refused_like_the_python_plant():
    head = gazectl.icub()
    p, q = MujocoPlant(head), CppMujocoPlant(head)
    for call, exc in ((lambda x: x.reset(np.full(5, 3.0)), ValueError), (lambda x: x.write([1.0, 2.0]), ValueError),
                      (lambda x: x.write(np.full(5, np.nan)), ValueError), (lambda x: x.advance(-1e-3), ValueError),
                      (lambda x: x.write("abc"), TypeError), (lambda x: x.write(np.zeros(5), np.zeros(5)), ValueError)):
        with pytest.raises(exc) as ea:
            call(p)
        with pytest.raises(exc) as eb:
            call(q)
        assert str(ea.value) == str(eb.value)
    for kw in (dict(actuator="force"), dict(seed=-1), dict(divergence_speed=0.5)):
        with pytest.raises(ValueError):
            CppMujocoPlant(head, **kw)
    with pytest.raises(ValueError, match="too long for joint"):
        CppMujocoPlant(head, "position", Imperfections.parse("damping=0.1"), timestep=0.01, integrator="Euler")
    with pytest.raises(ValueError, match="faster than MuJoCo's step"):
        CppMujocoPlant(head, "position", Imperfections.parse("servo_rate=2000"))


def test_cli_engine_option(tmp_path, capsys):
    from gazectl.cli import main

    csv = {}
    for engine in ("cpp", "python"):
        out = tmp_path / engine
        assert main(["simulate", "paper-step", "--plant", "mujoco", "--engine", engine, "--duration", "0.3",
                     "--imperfect", "mass=1.3,delay=5ms,encoder=4096,jitter=50us,q_noise=1e-4", "--no-figures",
                     "--out", str(out)]) == 0
        csv[engine] = (out / "timeseries.csv").read_bytes()
    assert csv["cpp"] == csv["python"]  # the same rows, digit for digit
    capsys.readouterr()
    assert main(["simulate", "paper-step", "--engine", "cpp", "--duration", "0.1", "--no-figures",
                 "--out", str(tmp_path / "x")]) == 2
    assert "--engine applies to --plant mujoco only" in capsys.readouterr().err


def test_a_hook_commands_the_loop_on_either_plant():
    """With a per-tick hook (the GIL taken for it while the C++ loop runs) the runs agree too."""
    from gazectl.control import ControllerConfig

    head = gazectl.icub()
    imp = Imperfections.parse("q_noise=1e-4,jitter=100us,delay=2ms")

    def hook(k, t, ctl):
        if k == 150:
            ctl.look_at_point(np.array([1.0, -0.3, 0.2]))

    runs = [simulate(head, None, ControllerConfig.tuned(), SimConfig(duration=0.3), plant=cls(head, "torque", imp, seed=4),
                     hook=hook) for cls in (MujocoPlant, CppMujocoPlant)]
    np.testing.assert_array_equal(runs[0].q, runs[1].q)
    np.testing.assert_array_equal(runs[0].q_meas, runs[1].q_meas)
    assert np.nanmax(np.abs(runs[1].q_motor[-1] - runs[1].q_motor[140])) > 0.05  # the hook's target moved the head


@pytest.mark.parametrize("text,dt", [("jitter=50us", 1e-3), ("jitter=300us", 1e-3), ("", 0.7e-3), ("jitter=100us", 4e-3),
                                     ("jitter=100us,servo_rate=1000", 1e-3)])
def test_a_stretch_is_stepped_in_equal_steps_of_at_most_the_stretch(text, dt):
    """Each period's MuJoCo steps (time step 1 ms): a whole number of time steps as such; otherwise
    the whole steps that fit (at least one), or one more if those would be longer than STRETCH
    (1.25) time steps, all of equal length; the clock is the sum of the real periods. With firmware
    servos each stretch between the board's ticks and the period's end alike. A 1 ms period
    jittered by 50 us is one step: the C++ plant takes one MuJoCo step per tick (it took ~1.5)."""
    from gazectl.sim.mujoco_checks import STRETCH

    head = gazectl.icub()
    imp = Imperfections.parse(text) if text else None
    p = CppMujocoPlant(head, "position", imp, seed=3)
    ts = p.timestep
    p.write(np.full(5, 0.1))
    periods = 400

    def expected(span: float) -> int:
        n = max(1, int(span / ts + 1e-9))
        if abs(span - n * ts) <= 1e-9 * ts:
            return n
        return n + 1 if span > n * STRETCH * ts else n

    t, steps, total, longest = p.time, int(p._c.steps_taken), 0, 0.0
    for _ in range(periods):
        p.advance(dt)
        t1, s1 = p.time, int(p._c.steps_taken)
        if "servo_rate" in text:  # the stretches between the board's ticks (every 1 ms from 0)
            cuts = [t] + [k * 1e-3 for k in range(int(t / 1e-3 + 1e-9) + 1, int(t1 / 1e-3 - 1e-9) + 1)] + [t1]
            want = sum(expected(b - a) for a, b in zip(cuts, cuts[1:]) if b - a > 1e-9 * ts)
        else:
            want = expected(t1 - t)
            longest = max(longest, (t1 - t) / want)
        assert s1 - steps == want, (t, t1, s1 - steps, want)
        total += s1 - steps
        t, steps = t1, s1
    assert longest <= STRETCH * ts * (1 + 1e-12)
    if text == "jitter=50us":
        assert total <= periods + 2, total  # a period beyond 1.25 ms is a 5-sigma draw


# ---- the moving torso ----------------------------------------------------------------------------

def _motions(rng: np.random.Generator):
    """Torso motions of each kind (random amplitudes, frequencies, phases): sways, a recording (a
    smooth random walk at 100 Hz, short enough that runs go on past its end, where it is held), and
    their sum; True: the torso held at zero."""
    walk = np.cumsum(rng.normal(0.0, 2e-3, (int(rng.integers(15, 40)), 3)), axis=0)
    from gazectl.heads.torso import TorsoMotion

    sways = (TorsoMotion.sway("yaw", rng.uniform(0.02, 0.15), rng.uniform(0.5, 3.0), rng.uniform(-3, 3),
                              rng.uniform(-0.05, 0.05))
             + TorsoMotion.sway("pitch", rng.uniform(0.02, 0.1), rng.uniform(0.5, 3.0), rng.uniform(-3, 3))
             + TorsoMotion.sway("roll", rng.uniform(0.0, 0.05), rng.uniform(0.5, 3.0)))
    recorded = TorsoMotion.recorded(walk, 100.0)
    return {"sways": sways, "recorded": recorded, "sum": sways + recorded, "held": True}


def test_the_torso_path_is_torso_motion_evaluate():
    """The C++ torso path (the sways evaluated in C++, the recording from SciPy's spline pieces)
    gives TorsoMotion.evaluate's (theta, theta_dot, theta_ddot) before, within and after the
    recording, at its breakpoints and between them."""
    worst, exact, count = 0.0, 0, 0
    for seed in SEEDS:
        rng = np.random.default_rng(seed)
        for name, m in _motions(rng).items():
            if m is True:
                continue
            p = torso_path(m)
            end = m.duration or 1.0
            ts = np.r_[rng.uniform(-0.2, end + 0.3, 400), np.arange(int(end * 100) + 1) / 100.0, 0.0, end, -1e-9]
            for t in ts:
                want = m.evaluate(np.array([t]))
                got = p.at(float(t))
                d = max(float(np.max(np.abs(w[0] - g))) for w, g in zip(want, got))
                worst, exact, count = max(worst, d), exact + (d == 0.0), count + 1
    print(f"{count} times: largest difference {worst:.3g}, {exact} bit for bit")
    assert worst <= TOL


def _torso_cases(seed):
    rng = np.random.default_rng(100 + seed)
    motions = _motions(rng)
    for actuator in ("torque", "position", "velocity"):
        levels = _levels(rng, actuator)
        keep = ["jitter", "delay", "delay_ticks", "encoder", "q_noise", "torque_noise", "friction", "motor_speed"]
        keep += ["servo", "servo_encoder"] if actuator != "torque" else ["tacho"]
        cases = [("ideal", "")] + [(k, levels[k]) for k in keep] + _mixes(rng, actuator, 2)
        for k, (name, text) in enumerate(cases):
            motion = list(motions)[k % len(motions)]
            dt = float(rng.choice([1e-3, 1e-3, 1.5e-3]))
            if "servo_rate=250" in text:
                dt = 4e-3
            yield actuator, name, text, motion, motions[motion], dt


@pytest.mark.parametrize("seed", SEEDS)
def test_torso_open_loop_agrees_with_the_python_plant(seed):
    """The one-eye head on iCub's torso (each kind of motion, the torso pinned at every MuJoCo step,
    jittered ones included): the C++ plant's read, truth, read_base (delayed with the joints) and
    truth_base are the Python plant's, tick by tick, with each imperfection and mixes."""
    head = gazectl.icub()
    worst, where, count, moved = 0.0, None, 0, []
    for actuator, name, text, motion_name, motion, dt in _torso_cases(seed):
        d, meas, div_a, div_b = _run_pair(head, actuator, text, seed, dt, 1e-3, ticks=250, torso=motion)
        assert div_a == div_b, (actuator, text, div_a, div_b)
        count += 1
        moved.append(float(np.nanmax(np.abs(meas[-1] - meas[0]))))
        if d >= worst:
            worst, where = d, (actuator, name, text, motion_name, dt)
    print(f"seed {seed}: {count} cases, largest difference {worst:.3g} (e.g. {where}); median motion "
          f"{np.median(moved):.3g} rad")
    assert count >= 3 * 12
    assert np.median(moved) > 0.05
    assert worst <= TOL, f"the plants differ by {worst:.3g} in {where}"


def test_the_torso_moves_the_head_in_both_plants():
    """Not a trivial agreement: the same torque commands on a swaying torso and on one held at
    zero give trajectories that differ by far more than the tolerance (the sway acts on the head)."""
    head = gazectl.icub()
    rng = np.random.default_rng(3)
    sway = _motions(rng)["sways"]
    d0, m0, _, _ = _run_pair(head, "torque", "", 0, 1e-3, 1e-3, ticks=200, torso=sway)
    d1, m1, _, _ = _run_pair(head, "torque", "", 0, 1e-3, 1e-3, ticks=200, torso=True)
    assert d0 <= TOL and d1 <= TOL
    assert np.max(np.abs(m0 - m1)) > 1e-3


TORSO_CLOSED = [("torque", "tuned", "", True), ("torque", "observed", "delay=5ms,encoder=4096,jitter=100us", True),
                ("position", "servo", "realistic", True), ("velocity", "servo", "mass=1.3,delay=3ticks", True),
                ("position", "servo", "servo_rate=1000,delay=2ms", False)]


@pytest.mark.parametrize("actuator,profile,text,compensate", TORSO_CLOSED)
@pytest.mark.parametrize("seed", (0, 5))
def test_torso_closed_loop_agrees_with_the_python_plant(actuator, profile, text, compensate, seed):
    """simulate with SimConfig.torso on the C++ plant (the whole loop in C++, the controller given
    the base the plant measures) against the loop calling the Python plant: every recorded column,
    the torso's included, to 1e-12; also without compensation, and on a torso plant run without a
    torso motion (a fixed base)."""
    from gazectl.control import ControllerConfig
    from gazectl.experiments.robustness import REALISTIC

    head = gazectl.icub()
    text = REALISTIC if text == "realistic" else text
    imp = Imperfections.parse(text) if text else None
    law = ControllerConfig.observed(0.005) if profile == "observed" else getattr(ControllerConfig, profile)()
    rng = np.random.default_rng(seed)
    motion = _motions(rng)["sum" if seed else "sways"]
    target = np.array([rng.uniform(0.6, 1.2), rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 0.3)])
    for cfg in (SimConfig(duration=0.4, torso=motion, compensate=compensate), SimConfig(duration=0.2)):
        results = [simulate(head, target, law, cfg, plant=cls(head, actuator, imp, seed=seed, torso=True,
                                                              divergence_speed=DIVERGENCE_SPEED))
                   for cls in (MujocoPlant, CppMujocoPlant)]
        a, b = results
        assert b.plant["implementation"] == "c++" and b.plant.get("torso") == a.plant.get("torso")
        keys = ["q", "qd", "q_des", "qd_des", "tau", "S", "q_motor", "tau_motor", "q_meas", "qd_meas", "gaze_errors",
                "face_error"]
        if cfg.torso is not None:
            keys += ["torso", "torso_v", "torso_a", "side_tilt_world"]
            assert np.nanmax(np.abs(a.torso[-1] - a.torso[0])) > 0.01  # the torso moved
        else:
            assert a.torso is None and b.torso is None
        worst = _closed_loop_difference(a, b, keys)
        assert worst <= TOL, f"closed loop on the torso differs by {worst:.3g}"
        assert np.nanmax(np.abs(a.q_motor[-1] - a.q_motor[0])) > 0.05


def test_bad_torso_input_is_refused_like_the_python_plant():
    from gazectl.control import ControllerConfig
    from gazectl.heads.torso import Sway, TorsoMotion

    head = gazectl.icub()
    for kw, exc in ((dict(torso="yaw"), TypeError), (dict(torso=TorsoMotion(sways=(Sway("yaw", -1.0, 1.0),))), ValueError)):
        with pytest.raises(exc) as ea:
            MujocoPlant(head, "position", **kw)
        with pytest.raises(exc) as eb:
            CppMujocoPlant(head, "position", **kw)
        assert str(ea.value) == str(eb.value)
    with pytest.raises(ValueError, match="one-eye head only"):
        CppMujocoPlant(gazectl.icub_stereo(), "position", torso=True)
    p, q = MujocoPlant(head, "position", torso=True), CppMujocoPlant(head, "position", torso=True)
    for bad, exc in (([0.1, 0.0, 0.0], TypeError), (TorsoMotion(sways=(Sway("pitch", 0.1, -2.0),)), ValueError),
                     (TorsoMotion(sways=(Sway("neck", 0.1, 2.0),)), ValueError)):
        with pytest.raises(exc) as ea:
            p.set_torso(bad)
        with pytest.raises(exc) as eb:
            q.set_torso(bad)
        assert str(ea.value) == str(eb.value)
    with pytest.raises(ValueError, match="torso_yaw reaches"):
        simulate(head, np.array([1.0, 0.0, 0.0]), ControllerConfig.servo(),
                 SimConfig(duration=0.01, torso=TorsoMotion.sway("yaw", math.radians(80), 1.0, phase=math.pi / 2)),
                 plant=q)
    with pytest.raises(ValueError, match="fixed base"):
        CppMujocoPlant(head).set_torso(_sway())
    CppMujocoPlant(head).set_torso(None)  # a fixed base held at zero: nothing to do
    for args, what in ((([(3, 0.1, 1.0, 0.0, 0.0)],), "joint must be 0, 1 or 2"),
                       (([(0, math.nan, 1.0, 0.0, 0.0)],), "must be finite"),
                       (([], np.array([0.0, 0.01]), np.zeros(5), 0.01), "4 x \\(N - 1\\) x 3 coefficients"),
                       (([], np.array([0.0, 0.0]), np.zeros(12), 0.0), "must increase"),
                       (([], np.array([0.0, 0.01]), np.zeros(12), 0.5), "end must be within")):
        with pytest.raises(ValueError, match=what):
            _sim.TorsoPath(*args)


# ---- pan-tilt heads ------------------------------------------------------------------------------

_ROBOTS = {"pr2": ("pr2", "pr2.urdf"), "tiago": ("tiago", "tiago.urdf"), "op3": ("robotis_op3", "op3_head.xml")}


def _pan_tilt_head(name):
    from pathlib import Path

    from gazectl.descriptions.read import load_mjcf, load_urdf

    folder, file = _ROBOTS[name]
    path = Path(__file__).resolve().parents[1] / "data" / "robots" / folder / file
    return (load_urdf if path.suffix == ".urdf" else load_mjcf)(path).head


def _run_pan_tilt_pair(head, actuator, seed, dt, timestep, bandwidth, ticks):
    """Both pan-tilt plants driven alike (commands from their own readings, random goals and start
    from the seed): (largest |difference| of read, truth and time, the Python plant's q trajectory,
    the two divergences)."""
    a = PanTiltMujocoPlant(head, actuator, bandwidth=bandwidth, timestep=timestep)
    b = CppPanTiltMujocoPlant(head, actuator, bandwidth=bandwidth, timestep=timestep)
    assert np.array_equal(a.kp, b.kp) and np.array_equal(a.kv, b.kv) and np.array_equal(a.ki, b.ki)
    rng = np.random.default_rng(seed)
    lo, hi = a._lower, a._upper
    q0 = lo + (hi - lo) * rng.uniform(0.3, 0.7, 2)
    qd0 = 0.1 * rng.standard_normal(2)
    a.reset(q0, qd0)
    b.reset(q0, qd0)
    worst, meas, goal = 0.0, [], q0
    for k in range(ticks):
        if k % 60 == 0:
            goal = lo + (hi - lo) * rng.uniform(0.25, 0.75, 2)
        noise = rng.standard_normal(2)
        reads = []
        for p in (a, b):
            q, qd = p.read()
            reads.append(q)
            if actuator == "torque":
                e = p.effort_limit
                p.write(np.clip(e * (2.0 * (goal - q) - 0.05 * qd) + 0.01 * e * noise, -e, e))
            elif actuator == "position":
                p.write(goal, 0.05 * noise)
            else:
                p.write(3.0 * (goal - q) + 0.05 * noise)
            p.advance(dt)
        meas.append(reads[0])
        assert np.array_equal(np.isnan(reads[0]), np.isnan(reads[1]))
        (ta, tda), (tb, tdb) = a.truth(), b.truth()
        assert np.array_equal(np.isnan(ta), np.isnan(tb))
        if np.all(np.isnan(ta)):
            break
        worst = max(worst, float(np.nanmax(np.abs(reads[0] - reads[1]))), float(np.max(np.abs(ta - tb))),
                    float(np.max(np.abs(tda - tdb))), abs(a.time - b.time))
    return worst, np.array(meas), a.divergence, b.divergence


@pytest.mark.parametrize("seed", SEEDS)
def test_pan_tilt_open_loop_agrees_with_the_python_plant(seed):
    """The C++ pan-tilt plant against PanTiltMujocoPlant (ideal sensing, the servo law before every
    MuJoCo step, the integral once per period; no imperfections to mix): three heads from robot
    files, each actuator, bandwidths, time steps and periods that are and are not whole numbers of
    steps; divergences (OP3's light head under these commands) stop both alike, with one message."""
    rng = np.random.default_rng(seed)
    worst, where, count, diverged, moved = 0.0, None, 0, 0, []
    for name in _ROBOTS:
        head = _pan_tilt_head(name)
        for actuator in ("torque", "position", "velocity"):
            for _ in range(2):
                dt = float(rng.choice([1e-3, 1.5e-3, 2e-3 / 3, 4e-3]))
                ts = 5e-4 if rng.uniform() < 0.3 else 1e-3
                bandwidth = float(rng.uniform(15.0, 40.0))
                d, meas, div_a, div_b = _run_pan_tilt_pair(head, actuator, seed, dt, ts, bandwidth, ticks=300)
                assert div_a == div_b, (name, actuator, div_a, div_b)
                count += 1
                diverged += div_a is not None
                if div_a is None:
                    moved.append(float(np.max(np.abs(meas[-1] - meas[0]))))
                if d >= worst:
                    worst, where = d, (name, actuator, dt, ts, bandwidth)
    print(f"seed {seed}: {count} cases ({diverged} diverged alike), largest difference {worst:.3g} (e.g. {where}); "
          f"median motion {np.median(moved):.3g} rad")
    assert count == 18 and diverged <= count // 3
    assert np.median(moved) > 0.05
    assert worst <= TOL, f"the pan-tilt plants differ by {worst:.3g} in {where}"


@pytest.mark.parametrize("name", ["pr2", "tiago"])
@pytest.mark.parametrize("actuator", ["torque", "position", "velocity"])
def test_pan_tilt_closed_loop_agrees_with_the_python_plant(name, actuator):
    """simulate on a pan-tilt head: the C++ loop on the C++ plant against the loop calling
    PanTiltMujocoPlant, every recorded column to 1e-12; make_mujoco_plant gives the C++ one."""
    from gazectl.control import ControllerConfig

    head = _pan_tilt_head(name)
    law = ControllerConfig.tuned() if actuator == "torque" else ControllerConfig.servo()
    target = np.array([2.0, 0.6, 1.4]) if name == "pr2" else np.array([2.0, -0.5, 0.6])
    cfg = SimConfig(duration=0.5)
    plants = (PanTiltMujocoPlant(head, actuator), make_mujoco_plant(head, actuator))
    assert isinstance(plants[1], CppPanTiltMujocoPlant)
    a, b = (simulate(head, target, law, cfg, plant=p) for p in plants)
    assert b.plant["implementation"] == "c++" and b.plant["kp"] == a.plant["kp"]
    worst = _closed_loop_difference(a, b, ("q", "qd", "q_des", "qd_des", "tau", "S", "q_motor", "tau_motor", "q_meas",
                                           "qd_meas", "gaze_errors"), event_keys=("tick", "kind"))
    assert worst <= TOL, f"the pan-tilt closed loop differs by {worst:.3g}"
    assert np.max(np.abs(a.q_motor[-1] - a.q_motor[0])) > 0.1  # the head turned to the target


def test_pan_tilt_bad_input_is_refused_like_the_python_plant():
    head = _pan_tilt_head("pr2")
    for kw, exc in ((dict(actuator="force"), ValueError), (dict(bandwidth=-1.0), ValueError),
                    (dict(bandwidth=math.nan), ValueError), (dict(divergence_speed=0.5), ValueError)):
        with pytest.raises(exc) as ea:
            PanTiltMujocoPlant(head, **kw)
        with pytest.raises(exc) as eb:
            CppPanTiltMujocoPlant(head, **kw)
        assert str(ea.value) == str(eb.value)
    with pytest.raises(TypeError, match="must be a gazectl.PanTiltHead"):
        CppPanTiltMujocoPlant(gazectl.icub())
    for actuator in ("torque", "position", "velocity"):
        p, q = PanTiltMujocoPlant(head, actuator), CppPanTiltMujocoPlant(head, actuator)
        for call, exc in ((lambda x: x.write([1.0, 2.0, 3.0]), ValueError), (lambda x: x.write("ab"), TypeError),
                          (lambda x: x.reset([0.1]), ValueError), (lambda x: x.reset([0.0, 0.0], [1.0]), ValueError),
                          (lambda x: x.advance(-1e-3), ValueError), (lambda x: x.advance(math.inf), ValueError),
                          (lambda x: x.advance(True), ValueError)):
            with pytest.raises(exc) as ea:
                call(p)
            with pytest.raises(exc) as eb:
                call(q)
            assert str(ea.value) == str(eb.value)
    with pytest.raises(ValueError, match="the pan-tilt MuJoCo plant is ideal"):
        make_mujoco_plant(head, "position", Imperfections.parse("delay=5ms"))
    with pytest.raises(TypeError, match="takes bandwidth, divergence_speed"):
        make_mujoco_plant(head, "position", torso=True)
    with pytest.raises(ValueError, match="seed must be"):
        make_mujoco_plant(head, "position", seed=-1)
    p = make_mujoco_plant(head, "position", Imperfections(), timestep=5e-4, seed=3, bandwidth=20.0)
    assert p.timestep == 5e-4 and p.describe()["kp"] == PanTiltMujocoPlant(head, bandwidth=20.0, timestep=5e-4).kp.tolist()


def test_pan_tilt_reset_clips_into_the_limits_like_the_python_plant():
    head = _pan_tilt_head("tiago")
    p, q = PanTiltMujocoPlant(head, "position"), CppPanTiltMujocoPlant(head, "position")
    for x in (p, q):
        x.reset([10.0, -10.0], [0.5, 0.0])
    np.testing.assert_array_equal(p.read()[0], q.read()[0])
    np.testing.assert_array_equal(q.read()[0], [p._upper[0], p._lower[1]])
    assert q.time == 0.0
