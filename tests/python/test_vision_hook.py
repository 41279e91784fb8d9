"""The loop's per-tick hook (loop.hpp step 2, simulate(..., hook=)): it commands the loop's own
controller, changes nothing without one, and fails clearly."""

import numpy as np
import pytest

import gazectl
from gazectl.control import ControllerConfig
from gazectl.sim import SimConfig, simulate

FIELDS = ("q", "qd", "q_des", "tau", "q_motor", "tau_motor", "gaze_errors", "target")


def _moving(seed):
    rng = np.random.default_rng(seed)
    a = rng.uniform(-0.3, 0.3, 3) * [0.0, 1.0, 1.0]
    w = rng.uniform(0.5, 3.0)
    p0 = np.array([-0.9, 0.0, 0.35]) + rng.uniform(-0.15, 0.15, 3)

    def f(t):
        t = np.asarray(t, float)
        return p0 + np.outer(np.sin(w * t), a)
    return f


def _same(a, b):
    for k in FIELDS:
        x, y = getattr(a, k), getattr(b, k)
        assert np.array_equal(x, y, equal_nan=True), k


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("stereo", [False, True])
def test_hook_commanding_the_schedule_equals_the_scheduled_run(seed, stereo):
    """A hook that commands, each tick, the point the schedule would give runs the same loop bit for
    bit: the hook drives the loop's controller (not a copy beside it)."""
    head = gazectl.icub_stereo() if stereo else gazectl.icub()
    cfg = SimConfig(duration=0.2)
    f = _moving(seed)
    targets = f(cfg.times())
    plain = simulate(head, targets, ControllerConfig.tuned(), cfg)
    calls = []

    def hook(k, t, ctl):
        assert abs(t - k / 1000.0) < 1e-12
        calls.append(k)
        ctl.look_at_point(targets[k])

    hooked = simulate(head, None, ControllerConfig.tuned(), cfg, hook=hook)
    assert calls == list(range(cfg.n_ticks))
    _same(plain, hooked)
    assert hooked.timing["hook"] > 0
    assert np.max(np.abs(plain.q[-1] - plain.q[0])) > 1e-3  # the head moved: the comparison is not vacuous


def test_a_hook_that_does_nothing_changes_nothing_python_plant():
    """With the MuJoCo plant (the Python adapter), a no-op hook gives the hook-less run."""
    pytest.importorskip("mujoco")
    from gazectl.sim.mujoco_plant import MujocoPlant

    head = gazectl.icub()
    cfg = SimConfig(duration=0.1)
    target = np.array([-0.8, 0.2, 0.5])
    a = simulate(head, target, ControllerConfig.tuned(), cfg, plant=MujocoPlant(head))
    b = simulate(head, target, ControllerConfig.tuned(), cfg, plant=MujocoPlant(head), hook=lambda k, t, c: None)
    _same(a, b)
    assert "hook" not in a.timing and b.timing["hook"] >= 0.0


def test_hook_overrides_until_the_schedule_changes():
    """The schedule commands only when its row changes: a hook's command stands meanwhile."""
    head = gazectl.icub()
    cfg = SimConfig(duration=0.3)
    a, b = np.array([-0.9, 0.3, 0.4]), np.array([-0.9, -0.3, 0.3])
    targets = np.tile(a, (cfg.n_ticks, 1))

    def hook(k, t, ctl):
        if k == 100:
            ctl.look_at_point(b)

    res = simulate(head, targets, ControllerConfig.tuned(), cfg, hook=hook)
    assert np.allclose(res.target[50], a) and np.allclose(res.target[-1], b)


def test_hook_errors_are_clear_and_the_controller_expires():
    head = gazectl.icub()
    cfg = SimConfig(duration=0.05)
    with pytest.raises(TypeError, match="hook must be a callable"):
        simulate(head, np.zeros(3) - [1, 0, 0], config=cfg, hook=3)
    with pytest.raises(ValueError, match="target is required"):
        simulate(head, None, config=cfg)

    def bad(k, t, ctl):
        if k == 7:
            raise KeyError("boom at 7")

    for plant in (None, "mujoco"):
        if plant == "mujoco":
            pytest.importorskip("mujoco")
            from gazectl.sim.mujoco_plant import MujocoPlant

            plant = MujocoPlant(head)
        with pytest.raises(KeyError, match="boom at 7"):
            simulate(head, None, config=cfg, hook=bad, plant=plant)
    kept = []
    simulate(head, None, config=cfg, hook=lambda k, t, c: kept.append(c))
    with pytest.raises(RuntimeError, match="exists only during the run"):
        kept[0].look_at_point([-1.0, 0.0, 0.4])
