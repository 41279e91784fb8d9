"""References a servo can follow (include/gazectl/servo.hpp, ``ControllerConfig.servo()``) and the
MuJoCo plant's servo and encoder models (issue 20).

* On seeded random targets, with quantised (4096-count), noisy measurements and targets updated at
  a camera's 30 Hz: every tick's q_des stays within the limits less the margin, |qd_des| within the
  velocity limit, |qdd_des| within ``servo_accel_limit`` x the velocity limit; the velocity command
  is qd_ref + kp (q_ref - q) within the velocity limit.
* Holding a target while the measured neck dithers by one encoder count, the filtered feedforward
  acceleration stays below the stated figure 2 w^2 h (w the bandwidth, h one count), where the raw
  second difference gives ~h / dt^2.
* Velocity servos given qd_cmd converge on the target (they ignored q_ref before).
* ``servo_lead`` (a known measurement delay): every tick the eyes' q_des less lead x qd_des is the
  IK's goal for the target of lead ago on the measured neck (checked against the IK itself on a
  randomly moving neck and target, one eye and two); on MuJoCo position servos behind that delay
  it lowers the pursuit error against no lead.
* The plant: the driver's differenced velocity is the backward difference of the quantised angle;
  a velocity sensor gives the true rate; firmware servos at 1 kHz hold the effort limit and reach
  q_ref within a few counts; the motor's torque-speed line bounds the speed; the servo board keeps
  its own clock whatever the host's periods.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import gazectl
from gazectl import ControllerConfig
from gazectl.control import SafetyConfig

COUNT = 2.0 * math.pi / 4096


@pytest.fixture(scope="module")
def icub():
    return gazectl.icub()


def _random_point(rng, c):
    """A target 0.4-2 m away, within +-50 deg azimuth, +-30 deg elevation of the gaze frame."""
    az, el = rng.uniform(-0.9, 0.9), rng.uniform(-0.5, 0.5)
    return c.point_of(az, el, 2.0 * math.atan2(c.half_baseline, rng.uniform(0.4, 2.0)))


@pytest.mark.parametrize("seed", range(6))
def test_servo_references_stay_within_limits_under_quantised_measurements(icub, seed):
    rng = np.random.default_rng(seed)
    cfg = ControllerConfig.servo()
    c = gazectl.GazeController(icub, cfg, 1000.0)
    lo, hi = np.asarray(c.lower), np.asarray(c.upper)
    vl = np.asarray(icub.velocity_limit)
    m = cfg.servo_margin
    # a first-order "servo" that follows q_ref with a 20 ms time constant, measured through a 4096-count encoder
    q = rng.uniform(lo * 0.5, hi * 0.5)
    target = _random_point(rng, c)
    worst = np.zeros(3)
    for k in range(3000):
        if k % 600 == 0:
            target = _random_point(rng, c)          # a new target (a saccade)
        if k % 33 == 0:                             # 30 Hz camera updates: the target seen with noise
            c.look_at_point(target + rng.normal(0.0, 0.003, 3))
        qm = np.round(q / COUNT) * COUNT + rng.normal(0.0, 1e-4, 5)
        qdm = rng.normal(0.0, 0.05, 5)
        u = c.update(qm, qdm)
        assert np.all(u.q_des >= lo + m - 1e-12) and np.all(u.q_des <= hi - m + 1e-12), (k, u.q_des)
        assert np.all(np.abs(u.qd_des) <= vl * (1 + 1e-12)), (k, u.qd_des)
        assert np.all(np.abs(u.qdd_des) <= cfg.servo_accel_limit * vl * (1 + 1e-12)), (k, u.qdd_des)
        kp = np.array([cfg.servo_neck_kp] * 3 + [cfg.servo_eye_kp] * 2)
        want = np.clip(u.qd_ref + kp * (u.q_ref - qm), -vl, vl)
        np.testing.assert_allclose(u.qd_cmd, want, atol=1e-12)
        worst = np.maximum(worst, [np.max(np.abs(u.qd_des) / vl), np.max(np.abs(u.qdd_des)), np.max(u.q_des - hi)])
        q = q + (u.q_ref - q) * (1e-3 / 0.02)
    assert worst[0] > 0.05  # the references did move (not a vacuous run)


def test_filtered_feedforward_stays_bounded_under_one_count_of_dither(icub):
    """The raw second difference of a goal solved on a neck dithering by one count is ~count / dt^2
    (1.5e3 rad/s^2); the filtered one stays below 2 w^2 count (w = servo_bandwidth)."""
    target = np.array([-1.0, 0.25, 0.45])
    results = {}
    for name, cfg in (("raw", dataclasses.replace(ControllerConfig.tuned(), reference="direct")),
                      ("filtered", ControllerConfig.servo())):
        # the settling below teleports the "head" onto its reference: no jump check (SafetyConfig)
        c = gazectl.GazeController(icub, cfg, 1000.0, safety=SafetyConfig(jump_margin=math.inf))
        c.look_at_point(target)
        q = np.zeros(5)
        for _ in range(2000):  # settle: the "head" jumps to its reference
            q = c.update(q, np.zeros(5)).q_ref
        q0 = np.round(q / COUNT) * COUNT
        rng = np.random.default_rng(3)
        peak = 0.0
        for k in range(2000):
            qm = q0.copy()
            qm[:3] += COUNT * rng.integers(-1, 2, 3)   # the neck's encoders flicker by one count
            u = c.update(qm, np.zeros(5))
            if k > 100:
                peak = max(peak, float(np.max(np.abs(u.qdd_des[3:]))))
        results[name] = peak
    w = ControllerConfig.servo().servo_bandwidth
    assert results["raw"] > 300.0, results            # the flaw the filter removes
    assert results["filtered"] <= 2.0 * w**2 * COUNT * 3, results  # three neck joints, one count each
    print(f"eye feedforward under one count of neck dither: raw {results['raw']:.3g}, filtered "
          f"{results['filtered']:.3g} rad/s^2 (bound {2 * w**2 * COUNT * 3:.3g})")


def test_minimum_jerk_references_stay_within_limits(icub):
    """The min-jerk quintic restarted from a moving state overshoots; the baseline now clamps."""
    cfg = ControllerConfig.minimum_jerk()
    c = gazectl.GazeController(icub, cfg, 1000.0)
    lo, hi = np.asarray(c.lower), np.asarray(c.upper)
    rng = np.random.default_rng(11)
    q = np.zeros(5)
    for k in range(4000):
        if k % 150 == 0:  # targets at the edge of the range, switched before the neck arrives
            c.look_at_angles(rng.choice([-1.4, 1.4]), rng.uniform(-0.6, 0.6), 0.05)
        u = c.update(q, np.zeros(5))
        assert np.all(u.q_des >= lo + cfg.servo_margin - 1e-12) and np.all(u.q_des <= hi - cfg.servo_margin + 1e-12)
        q = u.q_ref


@pytest.mark.parametrize("seed", range(3))
def test_velocity_servos_converge_with_the_velocity_command(icub, seed):
    pytest.importorskip("mujoco")
    from gazectl.sim import SimConfig, simulate
    from gazectl.sim.mujoco_plant import MujocoPlant

    rng = np.random.default_rng(100 + seed)
    c = gazectl.GazeController(icub, ControllerConfig.servo(), 1000.0)
    p = _random_point(rng, c)
    plant = MujocoPlant(icub, "velocity", seed=seed)
    res = simulate(icub, p, ControllerConfig.servo(), SimConfig(duration=1.0, rate=1000.0), plant=plant)
    assert math.degrees(res.gaze_error[-1]) < 0.05, math.degrees(res.gaze_error[-1])
    assert np.max(np.abs(res.q[-1] - res.q_des[-1])) < 1e-3


def test_the_plant_differences_the_quantised_angle_like_a_driver(icub):
    pytest.importorskip("mujoco")
    from gazectl.sim.imperfections import Imperfections
    from gazectl.sim.mujoco_plant import MujocoPlant

    dt = 1e-3
    diff = MujocoPlant(icub, "torque", Imperfections(encoder_counts=4096))
    sensor = MujocoPlant(icub, "torque", Imperfections(encoder_counts=4096, velocity_sensor=1))
    rng = np.random.default_rng(5)
    prev = diff.read()[0]
    moved = False
    for k in range(300):
        tau = rng.normal(0.0, 0.2, 5) * np.array([1, 1, 1, 0.01, 0.01])
        for pl in (diff, sensor):
            pl.write(tau)
            pl.advance(dt)
        q, qd = diff.read()
        np.testing.assert_allclose(q / COUNT, np.round(q / COUNT), atol=1e-9)      # whole counts
        np.testing.assert_allclose(qd, (q - prev) / dt, atol=1e-9)                  # the backward difference
        prev = q
        np.testing.assert_allclose(sensor.read()[1], sensor.truth()[1], atol=1e-12)  # a tachometer: the true rate
        moved = moved or bool(np.any(np.abs(qd) > 0))
    assert moved  # the joints moved: the differences were not all zero


def test_firmware_servo_holds_the_effort_limit_and_reaches_q_ref(icub):
    pytest.importorskip("mujoco")
    from gazectl.sim.imperfections import Imperfections
    from gazectl.sim.mujoco_plant import MujocoPlant

    plant = MujocoPlant(icub, "position", Imperfections(encoder_counts=4096, servo_rate=1000.0, motor_speed=1.2))
    q_ref = np.array([0.2, 0.05, -0.3, -0.1, 0.3])
    w0 = 1.2 * plant.velocity_limit
    limited = 0
    for k in range(1500):
        qv = plant.truth()[1]  # the speed the servo period starts with (one servo period per tick here)
        plant.write(q_ref)
        plant.advance(1e-3)
        tau = plant.data.ctrl.copy()
        assert np.all(np.abs(tau) <= plant.effort_limit * (1 + 1e-12))
        # the torque-speed line: in the direction of motion at most effort (1 - |w| / w0)
        along = tau * np.sign(qv)
        bound = plant.effort_limit * np.clip(1.0 - np.abs(qv) / w0, 0.0, 1.0)
        assert np.all(along <= bound + 1e-12), (k, along, bound)
        limited += int(np.any(np.abs(qv) > 0.5 * w0))
    q = plant.truth()[0]
    assert np.all(np.abs(q - q_ref) <= 3 * COUNT), np.degrees(q - q_ref)
    assert limited > 0  # the line was reached: some ticks ran above half the no-load speed


@pytest.mark.parametrize("actuator", ["position", "velocity"])
def test_firmware_board_keeps_its_own_clock_whatever_the_host_periods(icub, actuator):
    """A servo board's PID runs on its own clock: driven by random host periods (0.25-3 ms, each 10
    ms block split at random) the plant's truth at every 10 ms equals that of the same plant driven
    at exactly the servo period, the same references written at the same instants (a new random one
    each 10 ms), to 1e-9 rad. Before, the board's loop restarted at each host period (a short servo
    period with the velocity differenced over part of the period it is divided by): this failed."""
    pytest.importorskip("mujoco")
    from gazectl.sim.imperfections import Imperfections
    from gazectl.sim.mujoco_plant import MujocoPlant

    imp = Imperfections(encoder_counts=4096, servo_rate=1000.0, motor_speed=1.2, torque_noise=2e-3, friction=2e-4)
    for seed in range(4):
        rng = np.random.default_rng(seed)
        host, board = (MujocoPlant(icub, actuator, imp, timestep=2.5e-4, seed=seed) for _ in range(2))
        lo, hi = board._lower, board._upper
        worst = moved = 0.0
        for block in range(30):
            ref = rng.uniform(lo + 0.2 * (hi - lo), hi - 0.2 * (hi - lo))
            if actuator == "velocity":
                ref = 0.3 * rng.standard_normal(5)
            for p in (host, board):
                p.write(ref)
            for _ in range(10):
                board.advance(1e-3)
            quarters = 40  # the block in whole MuJoCo steps, split at random into host periods
            cuts = np.sort(rng.choice(np.arange(1, quarters), size=int(rng.integers(3, 12)), replace=False))
            for n in np.diff(np.concatenate(([0], cuts, [quarters]))):
                host.advance(float(n) * 2.5e-4)
            worst = max(worst, float(np.max(np.abs(host.truth()[0] - board.truth()[0]))))
            moved = max(moved, float(np.max(np.abs(board.truth()[0]))))
        assert worst <= 1e-9, (seed, worst)
        assert moved > 0.05  # it moved


@pytest.mark.parametrize("stereo", [False, True])
def test_servo_lead_solves_for_the_target_of_lead_ago_and_leads_along_the_rate(stereo):
    """Every tick on a randomly moving neck and a moving target: q_des - lead x qd_des of the eyes is
    the IK's eyes for the target of lead ago (5 ticks) on the measured neck; without a lead, for this
    tick's target. A lead without the filter or the tracker (nothing to lead along) is refused."""
    head = gazectl.icub_stereo() if stereo else gazectl.icub()
    lead = 0.005
    for use in (lead, 0.0):
        cfg = dataclasses.replace(ControllerConfig.tuned(), reference="direct", servo_filter=True, servo_lead=use)
        c = gazectl.GazeController(head, cfg, rate=1000.0)
        n = c.n_joints
        rng = np.random.default_rng(17)
        q = np.zeros(n)
        c.update(q, np.zeros(n))
        targets = []
        worst = led = 0.0
        for k in range(300):
            targets.append(np.array([-1.0, 0.3 - 1.5e-3 * k, 0.35 + 0.5e-3 * k]))  # the eyes' goal moves
            c.look_at_point(targets[-1])
            qd = np.zeros(n)
            qd[:3] = rng.uniform(-1.0, 1.0, 3)  # a neck moving at up to 1 rad/s
            q[:3] += qd[:3] * 1e-3
            q[3:] += rng.uniform(-1e-3, 1e-3, n - 3)
            u = c.update(q, qd)
            old = targets[max(0, k - round(use * 1000))]
            want = head.solve(old, neck=q[:3]).q
            worst = max(worst, float(np.max(np.abs(u.q_des[3:] - use * u.qd_des[3:] - want[3:]))))
            led = max(led, float(np.max(np.abs(u.q_des[3:] - head.solve(targets[-1], neck=q[:3]).q[3:]))))
        assert worst < 1e-9, (use, worst)
        assert (led > 1e-3) if use else (led < 1e-9), led  # with a lead, not the goal for this tick's target
    with pytest.raises(ValueError, match="lead"):
        gazectl.GazeController(head, dataclasses.replace(ControllerConfig.tuned(), servo_lead=lead))


def test_servo_lead_lowers_the_pursuit_error_behind_a_measurement_delay(icub):
    mujoco = pytest.importorskip("mujoco")  # noqa: F841
    from gazectl.experiments.scenarios import get_scenario
    from gazectl.sim import SimConfig, simulate
    from gazectl.sim.imperfections import Imperfections
    from gazectl.sim.mujoco_plant import MujocoPlant

    sc = get_scenario("paper-moving", icub)
    rms = {}
    for lead in (0.0, 0.005):
        cfg = dataclasses.replace(ControllerConfig.servo(), servo_lead=lead)
        plant = MujocoPlant(icub, "position", Imperfections.parse("delay=5ms,servo_rate=1000"), seed=0)
        r = simulate(icub, sc.target, cfg, SimConfig(duration=2.0, q0=sc.q0.copy(), qd0=sc.qd0.copy()), plant=plant)
        e = r.gaze_error[r.t >= 0.5]
        rms[lead] = float(np.sqrt(np.mean(e ** 2)))
    print(f"\n  pursuit RMS behind 5 ms: no lead {math.degrees(rms[0.0]):.4f} deg, lead 5 ms {math.degrees(rms[0.005]):.4f} deg")
    assert rms[0.005] < 0.7 * rms[0.0]


@pytest.mark.parametrize("stereo", [False, True])
def test_servo_encoder_solves_the_eyes_on_the_neck_reference_within_the_measured_count(stereo):
    """Every tick on a randomly moving neck (its measurement about the last reference, within a
    count of it or up to 5 counts off) and a moving target, with ``servo_encoder`` and a lead of 3
    ticks: the eyes' q_des less lead x qd_des is the IK's eyes for the target of lead ago on each
    neck joint's reference of lead ago (the q_des it sent then) clipped into the measured count
    (measurement +- half a count). Off, on the measured neck itself. Out-of-range values refused."""
    head = gazectl.icub_stereo() if stereo else gazectl.icub()
    lead, back = 0.003, 3
    for enc in (COUNT, 0.0):
        cfg = dataclasses.replace(ControllerConfig.tuned(), reference="direct", servo_filter=True, servo_lead=lead,
                                  servo_encoder=enc)
        c = gazectl.GazeController(head, cfg, rate=1000.0)
        n = c.n_joints
        rng = np.random.default_rng(23)
        q = np.array(head.solve(np.array([-1.0, 0.3, 0.35])).q, dtype=float)  # at the first target's goal
        c.update(q, np.zeros(n))
        targets, refs = [], []
        worst = off_meas = 0.0
        clipped = inside = 0
        for k in range(300):
            targets.append(np.array([-1.0, 0.3 - 1.5e-3 * k, 0.35 + 0.5e-3 * k]))
            c.look_at_point(targets[-1])
            if refs:  # the neck about its last reference: within a count of it or up to 5 counts off
                q[:3] = refs[-1] + rng.uniform(-1.0, 1.0, 3) * (COUNT if rng.uniform() < 0.5 else 5 * COUNT)
            q[3:] += rng.uniform(-1e-3, 1e-3, n - 3)
            u = c.update(q, np.zeros(n))
            neck = q[:3].copy()
            if enc and refs:
                r = refs[max(0, len(refs) - 1 - back)]
                neck = np.clip(r, q[:3] - 0.5 * enc, q[:3] + 0.5 * enc)
                d = np.abs(r - q[:3]) > 0.5 * enc
                clipped += int(d.sum())
                inside += int((~d).sum())
            want = head.solve(targets[max(0, k - back)], neck=neck).q
            worst = max(worst, float(np.max(np.abs(u.q_des[3:] - lead * u.qd_des[3:] - want[3:]))))
            on_meas = head.solve(targets[max(0, k - back)], neck=q[:3]).q
            off_meas = max(off_meas, float(np.max(np.abs(u.q_des[3:] - lead * u.qd_des[3:] - on_meas[3:]))))
            refs.append(np.array(u.q_des[:3], dtype=float))
        assert worst < 1e-9, (enc, worst)
        if enc:
            assert clipped > 50 and inside > 50, (clipped, inside)  # both branches ran
            assert off_meas > 1e-4, off_meas  # and it is not the measured neck
    for bad in (-1e-3, 0.02, float("nan")):
        with pytest.raises(ValueError, match="servo_encoder"):
            gazectl.GazeController(head, dataclasses.replace(ControllerConfig.servo(), servo_encoder=bad))


def test_servo_encoder_tracks_a_moving_target_closer_on_the_realistic_plant():
    """The paper's moving target on the realistic preset (4096 counts, 5 ms delay, noise, firmware
    servos), from 1 s on: with the count known the true gaze error's RMS is lower on each of 3 seeds
    (12 seeds measured: 0.050-0.054 deg against 0.060-0.062 deg). Held still after the 25 deg shift
    the two are alike (benchmarks/bench_rest.py): the count helps while the neck moves."""
    pytest.importorskip("mujoco")
    from gazectl.experiments import robustness as R
    from gazectl.sim import SimConfig, simulate
    from gazectl.sim.mujoco_cpp import make_mujoco_plant

    head = gazectl.icub(rotors=True)
    imp = R.imperfections_of(R.REALISTIC)
    sc = R.scenario_for("paper-moving", head)
    base = dataclasses.replace(ControllerConfig.servo(), servo_lead=float(imp.delay))
    for seed in range(3):
        rms = {}
        for enc in (0.0, COUNT):
            plant = make_mujoco_plant(head, "position", imp, seed=seed)
            r = simulate(head, sc.target, dataclasses.replace(base, servo_encoder=enc),
                         SimConfig(duration=sc.duration, q0=sc.q0.copy(), qd0=sc.qd0.copy()), plant=plant)
            e = r.gaze_error[r.t >= 1.0]
            rms[enc] = float(np.sqrt(np.mean(e ** 2)))
        print(f"\n  seed {seed}: pursuit RMS {math.degrees(rms[0.0]):.4f} deg without, {math.degrees(rms[COUNT]):.4f} deg with the count")
        assert rms[COUNT] < rms[0.0], (seed, rms)
