"""The state observer of the torque modes (``ControllerConfig.observer_bandwidth``,
``ControllerConfig.observed()``; include/gazectl/controller.hpp) and the servo shaper's acceleration at a
speed limit (include/gazectl/servo.hpp), on the MuJoCo plant (issue 20).

* On the realistic preset (iCub with its rotors: 4096-count encoders with a differenced velocity, 5 ms
  delay, noise, friction, +30 % mass, the motors' speed line), over seeded plants, the observed mode
  shifts the gaze 25 deg onto the target and holds it within 0.5 deg, without a fault, with less than 0.6
  of the error of the same configuration with the observer off (the law on the differenced encoder
  velocity, predicted over the delay).
* The servo profile's references in torque mode on the ideal plant: a qd_des held at a speed limit
  used to carry the tracker's acceleration on, and the law drove the neck roll into a runaway fault
  60 ms into the paper's step; now it ends on target without a fault.
* Bad values of the bandwidth are refused, naming the field and what is allowed.
(The C++ properties, the estimate against the plant's state on random linear plants, are in
tests/cpp/test_controller.cpp, test_observer; the figures in benchmarks/bench_servo.py.)
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import gazectl
from gazectl import ControllerConfig

pytest.importorskip("mujoco")


def _run(head, scenario, cfg, imperfections, seed, duration=None):
    from gazectl.experiments import robustness as R
    from gazectl.sim import SimConfig, simulate
    from gazectl.sim.mujoco_plant import DIVERGENCE_SPEED, MujocoPlant

    sc = R.scenario_for(scenario, head)
    plant = MujocoPlant(head, "torque", R.imperfections_of(imperfections), seed=seed, divergence_speed=DIVERGENCE_SPEED)
    d = duration or sc.duration
    return simulate(head, sc.target, cfg, SimConfig(duration=d, q0=sc.q0.copy(), qd0=sc.qd0.copy()), plant=plant)


def _faults(r):
    return [e["message"] for e in r.events if e.get("kind") in ("fault", "diverged")]


def test_the_observer_holds_a_gaze_shift_on_the_realistic_plant_where_the_differenced_velocity_does_not():
    from gazectl.experiments import robustness as R

    head = gazectl.icub(rotors=True)
    observed = ControllerConfig.observed(delay=0.005)
    blind = dataclasses.replace(observed, observer_bandwidth=0.0)
    finals = {"observed": [], "blind": []}
    for seed in range(4):
        for name, cfg in (("observed", observed), ("blind", blind)):
            r = _run(head, R.GAZE_SHIFT, cfg, R.REALISTIC, seed)
            if name == "observed":
                assert not _faults(r), _faults(r)
                late = r.gaze_error[r.t >= 0.3]  # on target from 0.3 s on (it arrives in ~60 ms), within 0.5 deg
                assert np.all(np.isfinite(late)) and math.degrees(float(late.max())) < 0.5, math.degrees(float(late.max()))
            finals[name].append(math.degrees(float(np.sqrt(np.mean(r.gaze_error[r.t >= 0.5] ** 2)))))
    print(f"\n  25 deg shift, realistic preset, RMS gaze error over the last 0.5 s per seed: observed "
          f"{np.round(finals['observed'], 3)} deg, observer off {np.round(finals['blind'], 3)} deg")
    assert np.mean(finals["observed"]) < 0.6 * np.mean(finals["blind"])  # measured 0.078 against 0.19 deg


def test_servo_references_in_torque_mode_no_longer_run_away_at_a_speed_limit():
    head = gazectl.icub(rotors=True)
    r = _run(head, "paper-step", ControllerConfig.servo(), "", 0, duration=1.5)
    assert not _faults(r), _faults(r)
    assert math.degrees(float(r.gaze_error[-1])) < 0.01
    assert float(np.max(np.abs(r.qd[:, :3]))) <= 1.05 * float(np.max(head.velocity_limit[:3]))


@pytest.mark.parametrize("bad", [-1.0, math.nan, math.inf])
def test_bad_observer_bandwidths_are_refused_by_name(bad):
    with pytest.raises(ValueError, match="observer_bandwidth"):
        dataclasses.replace(ControllerConfig.observed(), observer_bandwidth=bad).validate()


def test_an_observer_bandwidth_above_a_quarter_of_the_rate_is_refused_with_the_bound():
    cfg = ControllerConfig.observed(observer_bandwidth=300.0)
    with pytest.raises(ValueError, match=r"observer_bandwidth = 300 1/s is more than rate / 4 = 250 1/s"):
        gazectl.GazeController(gazectl.icub(), cfg, 1000.0)
    gazectl.GazeController(gazectl.icub(), cfg, 2000.0)  # at 2 kHz it is allowed
