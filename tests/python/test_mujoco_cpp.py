"""The C++ MuJoCo plant (gazectl.sim.mujoco_cpp.CppMujocoPlant, src/sim/mujoco_plant.hpp) against the
Python one (gazectl.sim.mujoco_plant.MujocoPlant): two implementations of the same plant, given the
same head, actuator, imperfections, seed and commands, agree to 1e-12 at every tick — in open loop
(read / write / advance from Python, commands computed from the plants' own measurements) over
seeded random cases (several seeds; the ideal plant and each imperfection alone at a random level,
and random mixes; torque motors, ideal and firmware servos; iCub's one-eye head, with its rotors, the
paper's head and iCub's two eyes; control periods that are and are not whole numbers of MuJoCo
steps), and in closed loop (simulate: the C++ loop on the C++ plant against the loop calling the
Python plant). Also: the version check's refusal and the auto / cpp / python selection."""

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
from gazectl.sim.mujoco_cpp import CppMujocoPlant, cpp_status, make_mujoco_plant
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


def _run_pair(head, actuator, text, seed, dt, timestep, ticks, divergence_speed=math.inf):
    """Both plants driven alike for `ticks` periods: (largest |difference| of read, truth and time
    over every tick, the Python plant's measured q trajectory, the two divergences)."""
    imp = Imperfections.parse(text) if text else None
    kw = dict(timestep=timestep, seed=seed, divergence_speed=divergence_speed)
    a, b = MujocoPlant(head, actuator, imp, **kw), CppMujocoPlant(head, actuator, imp, **kw)
    n = a.n_joints
    lo, hi = a._lower, a._upper
    rng = np.random.default_rng(1000 + seed)
    q0 = lo + (hi - lo) * rng.uniform(0.3, 0.7, n)
    qd0 = 0.1 * rng.standard_normal(n)
    a.reset(q0, qd0)
    b.reset(q0, qd0)
    worst, meas = 0.0, []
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
        ua, ra = _commands(None, a, cmd_rng_a, qa, qda, k, goal)
        ub, rb = _commands(None, b, cmd_rng_b, qb, qdb, k, goal)
        a.write(ua, ra)
        b.write(ub, rb)
        a.advance(dt)
        b.advance(dt)
        ta, tda = a.truth()
        tb, tdb = b.truth()
        assert np.array_equal(np.isnan(ta), np.isnan(tb)) and np.array_equal(np.isnan(tda), np.isnan(tdb))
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
    worst = 0.0
    for key in ("q", "qd", "q_des", "qd_des", "tau", "S", "q_motor", "tau_motor", "q_meas", "qd_meas", "gaze_errors",
                "face_error"):
        x, y = np.asarray(getattr(a, key)), np.asarray(getattr(b, key))
        assert np.array_equal(np.isnan(x), np.isnan(y)), key
        if np.any(np.isfinite(x)):
            worst = max(worst, float(np.nanmax(np.abs(x - y))))
    for key in ("ik_status", "tau_saturated", "at_limit", "motion_done", "measurement_ok"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key), err_msg=key)
    assert [(e["tick"], e["kind"], e["message"]) for e in a.events] == [(e["tick"], e["kind"], e["message"]) for e in b.events]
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
    assert isinstance(make_mujoco_plant(head, engine="python"), MujocoPlant)
    assert isinstance(make_mujoco_plant(head, torso=True), MujocoPlant)  # the moving torso is the Python plant's
    with pytest.raises(ValueError, match="engine must be one of"):
        make_mujoco_plant(head, engine="fast")
    with pytest.raises(ValueError, match="fixed base"):
        CppMujocoPlant(head, torso=True)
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
