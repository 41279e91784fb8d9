"""The Pinocchio plant's 5th-order step (``SimConfig(integrator="rk5")``, sim/rk4.hpp's
rk5_substep_with_stops: Butcher's six-stage method). On seeded random states and torques of iCub's
head (free, gravity, no stops) against an independent integrator (SciPy's DOP853 at rtol 1e-13 on
Pinocchio's ABA): its error falls ~2^5 per halving of the step (5th order, where RK4's falls ~2^4),
and one step per tick is closer than two RK4 steps. On a moving torso (the track sampled at the
step's quarters) one rk5 step per tick agrees with RK4 at 64 substeps to 1e-11 rad. Bad values of
the integrator are refused with what is allowed.

``integrator="auto"`` (the default): in each period, the 5th-order step where no joint stop acts,
RK4 substeps where one does. On seeded random open-loop runs pushed into the limits (one eye, and
two eyes with the vergence's coupled stop) every period's result is, bit for bit, the rk5 step's or
the RK4 substeps' from the same state, the rk5 step's exactly when no joint starts or ends on a
limit; in closed loop with targets that drive joints into their limits its distance from RK4 at 64
substeps is within that of two RK4 substeps; odd substeps are refused."""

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
    """A swaying torso: rk5 at 1 and 2 steps per tick, and auto at 2 and 4 substeps (1 and 2 rk5 steps
    on the RK4 track's rows), against RK4 at 64 substeps (the track is sampled at each step's
    quarters, where its stages need the torso)."""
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
    for integrator, sub in (("rk5", 1), ("rk5", 2), ("auto", 2), ("auto", 4)):
        e = float(np.max(np.abs(run(integrator, sub) - ref)))
        print(f"\n  torso sway, {integrator} x{sub} vs RK4 x64: {e:.2g} rad")
        assert e < 1e-11, e
    assert SimConfig(duration=1.0, substeps=2, integrator="rk5").torso_times()[1] == pytest.approx(1.0 / 8000.0)


@pytest.mark.parametrize("bad,kind", [("rk3", ValueError), ("RK5", ValueError), (5, TypeError)])
def test_bad_integrator_is_refused(bad, kind):
    with pytest.raises(kind, match="integrator"):
        SimConfig(duration=0.1, integrator=bad).validate()
    with pytest.raises(ValueError, match="order"):
        _sim.rollout(gazectl.icub()._core, np.zeros(5), np.zeros(5), np.zeros(5), 1000.0, 1, 2, True, False, order=3)


@pytest.mark.parametrize("stereo", [False, True])
def test_auto_takes_the_fifth_order_step_unless_a_stop_acts(stereo):
    """Open loop, constant random torques that drive joints into their stops (random starts, some on
    a limit): each period of ``auto`` (2 substeps) equals, bit for bit, one rk5 step or two RK4
    substeps from the same state; on one eye it is the rk5 step exactly when no joint is on a limit
    at the period's start or at the rk5 step's end. Both branches run many times."""
    head = gazectl.icub_stereo() if stereo else gazectl.icub()
    core = head._core
    n = 6 if stereo else 5
    rng = np.random.default_rng(31 if stereo else 30)
    rate, ticks = 1000.0, 120
    if stereo:
        lo = np.array([-0.6981317, -1.22173048, -0.95993109, -0.61086524, -0.5, -0.5])
        hi = -lo
    else:
        lo, hi = head.lower, head.upper
    counts = {"rk5": 0, "rk4": 0}
    for case in range(8):
        q0 = lo + (hi - lo) * rng.uniform(0.35, 0.65, n)
        if not stereo and case % 2:
            i = int(rng.integers(n))
            q0[i] = (head.lower if rng.random() < 0.5 else head.upper)[i]  # start on a limit
        qd0 = rng.uniform(-2.0, 2.0, n)
        tau = rng.uniform(-1.0, 1.0, n) * np.array([0.2, 0.2, 0.2, 0.005, 0.005, 0.005][:n])
        Q, QD = _sim.rollout(core, q0, qd0, tau, rate, 2, ticks, True, True, order=0)
        for k in range(ticks - 1):
            q5, v5 = (x[1] for x in _sim.rollout(core, Q[k], QD[k], tau, rate, 1, 2, True, True, order=5))
            q4, v4 = (x[1] for x in _sim.rollout(core, Q[k], QD[k], tau, rate, 2, 2, True, True, order=4))
            is5 = np.array_equal(Q[k + 1], q5) and np.array_equal(QD[k + 1], v5)
            is4 = np.array_equal(Q[k + 1], q4) and np.array_equal(QD[k + 1], v4)
            assert is5 or is4, (case, k)
            counts["rk5" if is5 else "rk4"] += 1
            if not stereo:
                def on(q):
                    return bool(np.any(q <= head.lower) or np.any(q >= head.upper))
                assert is5 == (not on(Q[k]) and not on(q5)) or (is5 and is4), (case, k)
    print(f"\n  {'two eyes' if stereo else 'one eye'}: periods on the rk5 step {counts['rk5']}, on RK4 {counts['rk4']}")
    assert counts["rk5"] > 100 and counts["rk4"] > 100, counts


def test_auto_is_as_close_to_a_fine_reference_as_rk4_where_joints_hit_their_limits():
    """Closed loop, the tuned profile, 6 seeded random targets far out (the eyes and neck driven into
    their limits, resting there, leaving them): ``auto``'s largest joint-angle distance from RK4 at 64
    substeps is at most that of RK4 at 2 substeps (to 0.1 %, +1e-13), on every run, and the stops
    acted in each (a joint reached a limit)."""
    head = gazectl.icub()
    rng = np.random.default_rng(12)
    cfg = ControllerConfig.tuned()
    for case in range(6):
        az, el = rng.uniform(-1.2, 1.2), rng.uniform(-1.0, 1.0)
        # around the root's +x (behind the face: out of reach, so joints go to their limits and leave them)
        target = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)]) * rng.uniform(0.5, 2.0)
        target += np.array([0.0, 0.0, 0.1])

        def run(integrator, substeps):
            r = simulate(head, target, cfg, SimConfig(duration=0.6, substeps=substeps, integrator=integrator))
            return np.asarray(r.q), np.asarray(r.at_limit)

        ref, _ = run("rk4", 64)
        q4, lim = run("rk4", 2)
        qa, _ = run("auto", 2)
        e4, ea = float(np.max(np.abs(q4 - ref))), float(np.max(np.abs(qa - ref)))
        print(f"\n  case {case}: RK4 x2 {e4:.3g}, auto {ea:.3g} rad; ticks on a limit {int(np.count_nonzero(lim))}")
        assert np.count_nonzero(lim) > 0, case
        assert ea <= e4 * (1 + 1e-3) + 1e-13, (case, ea, e4)


def test_auto_needs_even_substeps():
    with pytest.raises(ValueError, match="even number of substeps"):
        SimConfig(duration=0.1, substeps=3, integrator="auto").validate()
    with pytest.raises(ValueError, match="even number of substeps"):
        _sim.rollout(gazectl.icub()._core, np.zeros(5), np.zeros(5), np.zeros(5), 1000.0, 1, 2, True, True, order=0)
