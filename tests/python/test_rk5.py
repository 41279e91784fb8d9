"""The Pinocchio plant's 5th-order step (``SimConfig(integrator="rk5")``, sim/rk4.hpp's
rk5_substep_with_stops: Butcher's six-stage method). On seeded random states and torques of iCub's
head (free, gravity, no stops) against an independent integrator (SciPy's DOP853 at rtol 1e-13 on
Pinocchio's ABA): its error falls ~2^5 per halving of the step (5th order, where RK4's falls ~2^4),
and one step per tick is closer than two RK4 steps. On a moving torso (the track sampled at the
step's quarters) one rk5 step per tick agrees with RK4 at 64 substeps to 1e-11 rad. Bad values of
the integrator are refused with what is allowed."""

from __future__ import annotations

import math

import numpy as np
import pytest

import gazectl
from gazectl import _sim
from gazectl.control import ControllerConfig
from gazectl.sim import SimConfig, simulate

pin = pytest.importorskip("pinocchio")
solve_ivp = pytest.importorskip("scipy.integrate").solve_ivp


def _reference(model, q0, qd0, tau, T):
    from gazectl.dynamics import PinocchioDynamics

    dyn = PinocchioDynamics(model)
    n = len(q0)

    def f(_t, y):
        return np.concatenate([y[n:], pin.aba(dyn.model, dyn.data, y[:n], y[n:], tau)])

    r = solve_ivp(f, (0.0, T), np.concatenate([q0, qd0]), method="DOP853", rtol=1e-13, atol=1e-15)
    return r.y[:n, -1], r.y[n:, -1]


def test_fifth_order_against_an_independent_integrator():
    head = gazectl.icub()
    rng = np.random.default_rng(8)
    rate, T = 200.0, 0.4  # 5 ms steps: the errors well above rounding (at 1 kHz rk5's are ~1e-14)
    ticks = int(T * rate) + 1
    ratios, rk4_ratios, vs_rk4 = [], [], []
    for case in range(6):
        q0 = head.lower + (head.upper - head.lower) * rng.uniform(0.3, 0.7, 5)
        qd0 = rng.uniform(-4.0, 4.0, 5)
        tau = rng.uniform(-0.3, 0.3, 5) * np.minimum(head.effort_limit, 2.0) * 1e-3
        qr, _ = _reference(head, q0, qd0, tau, T)
        err = {}
        for order, sub in ((5, 1), (5, 2), (5, 4), (4, 2), (4, 4)):
            q, _ = _sim.rollout(head._core, q0, qd0, tau, rate, sub, ticks, True, False, order=order)
            err[(order, sub)] = float(np.max(np.abs(q[-1] - qr)))
        print(f"\n  case {case}: rk5 x1 {err[(5, 1)]:.2g}, x2 {err[(5, 2)]:.2g}, x4 {err[(5, 4)]:.2g}; "
              f"rk4 x2 {err[(4, 2)]:.2g}, x4 {err[(4, 4)]:.2g} rad")
        if err[(5, 2)] > 1e-12:  # above the reference's and rounding's floor (~1e-14)
            ratios.append(err[(5, 1)] / err[(5, 2)])
        rk4_ratios.append(err[(4, 2)] / err[(4, 4)])
        vs_rk4.append(err[(5, 1)] / err[(4, 2)])
    assert len(ratios) >= 4 and np.median(ratios) > 24.0, ratios  # ~2^5 per halving
    assert 12.0 < np.median(rk4_ratios) < 20.0, rk4_ratios  # RK4: ~2^4, measured the same way
    assert max(vs_rk4) < 1.0, vs_rk4  # one rk5 step per tick beats two RK4 steps


def test_torso_track_at_the_quarters():
    """A swaying torso: rk5 at 1 and 2 steps per tick against RK4 at 64 substeps (the track is sampled
    at each step's quarters, where its stages need the torso)."""
    from gazectl.experiments import scenarios
    from gazectl.heads.torso import TorsoMotion

    head = gazectl.icub()
    ahead = scenarios.torso_scenario("torso-sway-yaw", head).scenario.target(np.zeros(1))[0]
    torso = TorsoMotion.sway("yaw", np.radians(10), 1.0)
    cfg = ControllerConfig.tuned()

    def run(integrator, substeps):
        return np.asarray(simulate(head, ahead, cfg, SimConfig(duration=1.0, substeps=substeps, integrator=integrator,
                                                              torso=torso)).q)

    ref = run("rk4", 64)
    for sub in (1, 2):
        e = float(np.max(np.abs(run("rk5", sub) - ref)))
        print(f"\n  torso sway, rk5 x{sub} vs RK4 x64: {e:.2g} rad")
        assert e < 1e-11, e
    assert SimConfig(duration=1.0, substeps=2, integrator="rk5").torso_times()[1] == pytest.approx(1.0 / 8000.0)


@pytest.mark.parametrize("bad,kind", [("rk3", ValueError), ("RK5", ValueError), (5, TypeError)])
def test_bad_integrator_is_refused(bad, kind):
    with pytest.raises(kind, match="integrator"):
        SimConfig(duration=0.1, integrator=bad).validate()
    with pytest.raises(ValueError, match="order"):
        _sim.rollout(gazectl.icub()._core, np.zeros(5), np.zeros(5), np.zeros(5), 1000.0, 1, 2, True, False, order=3)
