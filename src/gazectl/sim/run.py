"""The one loop from Python: :func:`simulate`."""

from __future__ import annotations

import copy
import math
import time
import warnings
from typing import Any, Callable, Optional, Tuple, Union

import numpy as np

from ..control import ControllerConfig, GazeController
from ..heads.base import Head
from ..heads.model import HeadModel
from ..heads.pan_tilt import PanTiltHead
from ..heads.stereo import StereoHead
from .config import ORDERS, SimConfig
from .plants import Plant, RigidPlant
from .results import SimResult

TargetInput = Union[Callable[[np.ndarray], np.ndarray], np.ndarray]
#: A per-tick hook: hook(tick k, time t_k [s], controller) -> None (see :func:`simulate`).
Hook = Callable[[int, float, GazeController], None]

_OPTIONAL = ("q_meas", "qd_meas", "fixation", "fixation_error", "torso", "torso_v", "torso_a", "side_tilt_world")


def _targets(target: TargetInput, config: SimConfig) -> np.ndarray:
    n = config.n_ticks
    if callable(target):
        try:
            out = target(config.times())
        except Exception as e:  # noqa: BLE001 - the user's function failed: say so, with the cause
            raise ValueError(f"target function failed on the (N,) = ({n},) tick times: {e!r}") from e
        what = "target function"
    else:
        out = target
        what = "target array"
    try:
        a = np.array(out, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{what} must give numbers [m], got {type(out).__name__}") from None
    if a.shape == (3,):
        a = np.tile(a, (n, 1))
    if a.shape != (n, 3):
        raise ValueError(f"{what} must give shape (N, 3) with N = round(duration * rate) + 1 = {n} (or one (3,) "
                         f"point), got shape {a.shape}")
    return np.ascontiguousarray(a)


class _Expired:
    """Stands for the loop's controller once the run has ended (a hook that kept it)."""

    def __getattr__(self, name: str) -> Any:
        raise RuntimeError("the controller a hook receives is the loop's own copy and exists only during the run; "
                           "after it, use the GazeController passed to simulate (it has the end state)")


def _hook_adapter(hook: Hook, ctl: GazeController) -> Tuple[Callable[[int, float, Any], None], GazeController]:
    """(the callable the binding calls with the loop's core controller, the view the hook gets)."""
    view = copy.copy(ctl)  # the same head, names and config; its core is the loop's copy, set per call

    def call(k: int, t: float, core: Any) -> None:
        view._c = core
        hook(k, t, view)

    return call, view


def warn_sampling(c: ControllerConfig, rate: float) -> None:
    """Warns when the gains are too fast for the control rate (the sampled loop rings or goes
    unstable): lambda above 2 pi rate / 5 (a rule of thumb for sampled sliding mode), or the
    boundary layer's gain (k / eps for sat, k for eq. 33) beyond 2 rate (the discrete bound)."""
    for part in ("neck", "eye"):
        lam, k, eps = (getattr(c, f"{part}_{x}") for x in ("lambda", "k", "eps"))
        if lam > 2 * math.pi * rate / 5:
            warnings.warn(f"{part}_lambda = {lam:g} 1/s exceeds 2 pi rate / 5 = {2 * math.pi * rate / 5:g} at "
                          f"{rate:g} Hz: the sampled loop will ring or diverge", RuntimeWarning, stacklevel=3)
        g = k / eps if c.switch == "sat" else (k if c.switch == "paper" else 0.0)
        if g > 2 * rate:
            warnings.warn(f"{part}: the boundary layer's gain {g:g} 1/s exceeds 2 rate = {2 * rate:g} at {rate:g} Hz: "
                          f"it is unstable when sampled (it chatters like sign)", RuntimeWarning, stacklevel=3)


def _check_pan_tilt_inertia(sim: Any, head: PanTiltHead, q0: np.ndarray) -> None:
    """A pan-tilt plant needs inertia about both axes (a robot file may give its head links none):
    M(q0) positive definite, else ValueError naming the joint whose links carry none."""
    M, _ = sim.terms(head._core, q0, np.zeros(2), False)
    for i, name in enumerate(head.joint_names):
        if not M[i, i] > 1e-12:
            j = head.joint(i)
            raise ValueError(f"head {head.name!r} cannot be simulated: what joint {name!r} moves has no inertia "
                             f"about its axis (M[{i},{i}] = {M[i, i]:.3g} kg m^2; its link: mass {j['mass']:.3g} kg); "
                             f"the robot file must give the head's links <inertial> elements")
    if not np.linalg.eigvalsh(M)[0] > 1e-12 * max(1.0, float(np.max(np.diag(M)))):
        raise ValueError(f"head {head.name!r} cannot be simulated: its mass matrix at q0 is singular ({M.tolist()})")


def _set_plant_torso(plant: Any, config: SimConfig, no_torso_head: bool) -> bool:
    """Hands ``config.torso`` to a plant other than RigidPlant that models a moving base
    (``set_torso``, ``read_base``, ``truth_base``: ``MujocoPlant(head, ..., torso=True)``, the C++
    one alike); True when the run has a moving base. Raises ValueError when the torso cannot be
    modelled."""
    set_torso = getattr(plant, "set_torso", None)
    if config.torso is None:
        if callable(set_torso) and getattr(plant, "moving_base", False):
            set_torso(None)  # the torso held at zero: a fixed base
        return False
    if no_torso_head:
        raise ValueError("torso: on a Python plant (MuJoCo) the moving torso is modelled for the one-eye head only "
                         "(use a gazectl.HeadModel, the Pinocchio plant, which takes every head, or torso=None)")
    if not (callable(set_torso) and all(callable(getattr(plant, a, None)) for a in ("read_base", "truth_base"))):
        raise ValueError(f"torso: the plant {type(plant).__name__} does not model a moving base (it needs set_torso, "
                         f"read_base and truth_base); use RigidPlant, or MujocoPlant(head, ..., torso=True)")
    tq, _, _ = config.torso.evaluate(config.times())
    config.torso.check_limits(tq)
    set_torso(config.torso)
    return True


def _check_cpp_plant(plant: Any, config: SimConfig, model: Any, motors: int) -> None:
    """The C++ MuJoCo plant takes the controller's motors, and a torso motion only when built on
    iCub's torso; else ValueError."""
    if config.torso is not None and not plant.moving_base:
        raise ValueError("torso: this C++ MuJoCo plant has a fixed base; for a moving torso (one-eye heads) build it with "
                         "CppMujocoPlant(head, ..., torso=True) (make_mujoco_plant(head, ..., torso=True))")
    if plant.n_joints != motors:
        raise ValueError(f"the plant has {plant.n_joints} joints ({', '.join(plant.joint_names)}), the controller's "
                         f"head {model.name!r} {motors} motors")


def simulate(
    model: Union[HeadModel, StereoHead, PanTiltHead, GazeController, None],
    target: TargetInput,
    controller: Union[ControllerConfig, GazeController, None] = None,
    config: Optional[SimConfig] = None,
    *,
    plant: Union[RigidPlant, Plant, None] = None,
    directions: bool = False,
    hook: Optional[Hook] = None,
) -> SimResult:
    """Runs the one loop: the controller against a plant, one row per control tick.

    Args:
        model: the head (:class:`gazectl.HeadModel`: one eye; :class:`gazectl.StereoHead`: both;
            :class:`gazectl.PanTiltHead`: pan and tilt, one camera, a fixed base), or
            None when ``controller`` is a :class:`GazeController` (its head).
        target: an (N, 3) array of targets at the ticks t_k [m, world] (N = round(duration * rate) +
            1), one (3,) point, or a vectorised function of the tick times (N,) [s] -> (N, 3).
            Non-finite rows keep the last command (an event marks it); before the first finite one
            the head holds its initial posture. With ``directions`` the rows are directions. None
            (with a ``hook``): no schedule, the hook alone commands.
        controller: a :class:`ControllerConfig` (a controller is made for the head at
            ``config.rate``; default: the paper's) or a :class:`GazeController` (used as it is,
            blocked / bound joints and pending commands included; it is left in its end state).
        config: the simulation (:class:`SimConfig`). May be omitted for an (N, 3) target array:
            then duration = (N - 1) / rate at the controller's rate (1 kHz by default).
        plant: None or a :class:`RigidPlant` (Pinocchio; optionally another head), or a Python
            object with the :class:`Plant` interface (e.g. the MuJoCo plant). With ``config.torso``
            a Python plant must model the moving base (``set_torso``, ``read_base``,
            ``truth_base``: ``MujocoPlant(head, ..., torso=True)``); the loop gives the controller
            the base state ``read_base`` reports (delayed like the joints if the plant delays).
        directions: the target rows are directions to look along (``look_at_direction``).
        hook: called every control tick, in the loop's step 2 (after the schedule's row, before the
            controller's update), as ``hook(k, t_k, controller)``: tick k, its time t_k = k / rate
            [s], and the loop's controller (a :class:`GazeController` whose core is the copy the
            loop runs; its commands — ``look_at_point``, ``look_at_pixel``, ``stop``, ... — and
            queries act on the running loop; it exists during the run only). A schedule row
            commands again only when it changes, so a hook's command stands until the schedule's
            next change. The hook's time is ``timing["hook"]`` (a key only with a hook); an
            exception in it ends the run and propagates. Without a hook the loop is the plain one
            (the same results, bit for bit).
    Returns:
        a :class:`SimResult`.
    Raises:
        TypeError, ValueError: an invalid argument, before anything runs.
    """
    t_wall = time.perf_counter()
    from .. import _sim  # the simulator module (Pinocchio inside)
    from .mujoco_cpp import CppMujocoPlant, CppPanTiltMujocoPlant  # (imports _sim)

    ctl: Optional[GazeController] = controller if isinstance(controller, GazeController) else None
    if isinstance(model, GazeController):
        if ctl is not None and ctl is not model:
            raise ValueError("pass the GazeController once (as model or as controller)")
        ctl, model = model, model.head
    if ctl is not None:
        if model is None:
            model = ctl.head
        elif model is not ctl.head:
            raise ValueError("model must be the GazeController's head (controller.head) or None")
        law = ctl.config
    else:
        law = ControllerConfig() if controller is None else controller
        if not isinstance(law, ControllerConfig):
            raise TypeError(f"controller must be a ControllerConfig or a gazectl.GazeController, "
                            f"got {type(controller).__name__}")
    if not isinstance(model, Head):
        raise TypeError(f"model must be a gazectl.HeadModel or gazectl.StereoHead (or a gazectl.PanTiltHead), "
                        f"got {type(model).__name__}")
    stereo = model.shape.name == "stereo"
    pan_tilt = model.shape.name == "pan_tilt"
    if config is None:
        a = None if callable(target) else np.asarray(target)
        if a is None or a.ndim != 2 or a.shape[0] < 2:
            raise ValueError("config (a SimConfig with a duration) is required unless target is an (N, 3) array, N >= 2")
        rate = ctl.rate if ctl else 1000.0
        config = SimConfig(duration=(a.shape[0] - 1) / rate, rate=rate)
    if not isinstance(config, SimConfig):
        raise TypeError(f"config must be a SimConfig, got {type(config).__name__}")
    law.validate(None if pan_tilt else model)
    config.validate(model)
    if ctl is None:
        warn_sampling(law, float(config.rate))
        ctl = GazeController(model, law, float(config.rate), level=config.level, torque_limits=bool(config.torque_limits))
    elif abs(ctl.rate - float(config.rate)) > 1e-9 * float(config.rate):
        raise ValueError(f"config.rate ({float(config.rate):g} Hz) must equal the GazeController's rate ({ctl.rate:g} Hz)")
    if plant is None:
        plant = RigidPlant()
    if not isinstance(directions, bool):
        raise TypeError(f"directions must be True or False, got {type(directions).__name__}")
    if hook is not None and not callable(hook):
        raise TypeError(f"hook must be a callable hook(tick, t, controller) or None, got {type(hook).__name__}")
    scheduled = target is not None
    if not scheduled and hook is None:
        raise ValueError("target is required (an (N, 3) array, a (3,) point or a function of time) unless a hook commands")
    targets = _targets(target, config) if scheduled else np.full((config.n_ticks, 3), np.nan)
    view: Optional[GazeController] = None
    hk: dict = {}
    if hook is not None:
        call, view = _hook_adapter(hook, ctl)
        hk = dict(hook=call, scheduled=scheduled)
    q0, qd0 = config.initial(len(model.shape.joints))
    q0m, qd0m = ctl.to_motors(q0), ctl.to_motors(qd0)
    if isinstance(plant, RigidPlant):
        ph = model if plant.head is None else plant.head
        if not isinstance(ph, type(model)):
            raise TypeError(f"plant.head must be a {type(model).__name__} like the controller's head, got {type(ph).__name__}")
        if pan_tilt:
            _check_pan_tilt_inertia(_sim, ph, q0m)
        kw: dict = dict(compensate=bool(config.compensate), base_dynamics=bool(config.base_dynamics),
                        same_model=plant.head is None or plant.head is model)
        if config.torso is not None:
            tq, tv, ta = config.torso.evaluate(config.torso_times())
            config.torso.check_limits(tq)
            kw.update(torso_q=np.ascontiguousarray(tq), torso_v=np.ascontiguousarray(tv), torso_a=np.ascontiguousarray(ta))
        try:
            rec, events, timing = _sim.run_rigid(ctl._c, ph._core, targets, directions, q0m, qd0m,
                                                 bool(config.gravity), bool(plant.joint_limits), int(config.substeps),
                                                 **kw, **hk, order=ORDERS[config.integrator])
        finally:
            if view is not None:
                view._c = _Expired()
        plant_info = {"kind": "pinocchio", "head": ph.name,
                      "same_as_controller": kw["same_model"], "joint_limits": bool(plant.joint_limits),
                      "substeps": int(config.substeps), "integrator": config.integrator}
    else:
        for attr in ("read", "write", "advance", "truth", "command_mode"):
            if not hasattr(plant, attr):
                raise TypeError(f"plant must be a gazectl.sim.RigidPlant or have read/write/advance/truth and "
                                f"command_mode (gazectl.sim.Plant); {type(plant).__name__} has no {attr!r}")
        cpp = isinstance(plant, (CppMujocoPlant, CppPanTiltMujocoPlant))
        if cpp:
            _check_cpp_plant(plant, config, model, len(q0m))
        moving = _set_plant_torso(plant, config, stereo or pan_tilt)
        if hasattr(plant, "reset"):
            plant.reset(q0m, qd0m)
        try:
            if cpp:  # a C++ MuJoCo plant: the whole loop in C++
                rec, events, timing = _sim.run_mujoco(ctl._c, plant._c, targets, directions, bool(config.gravity), **hk,
                                                      moving_base=moving, compensate=bool(config.compensate),
                                                      base_dynamics=bool(config.base_dynamics))
            else:
                rec, events, timing = _sim.run_python(ctl._c, plant, targets, directions, bool(config.gravity), **hk,
                                                      moving_base=moving, compensate=bool(config.compensate),
                                                      base_dynamics=bool(config.base_dynamics))
        finally:
            if view is not None:
                view._c = _Expired()
        reason = getattr(plant, "divergence", None)  # a plant that knows why it diverged (MujocoPlant)
        if isinstance(reason, str):
            events = [dict(e, message=f"{e['message']}: {reason}") if e.get("kind") == "diverged" else e for e in events]
        plant_info = {"kind": type(plant).__name__, "command_mode": str(plant.command_mode)}
        describe = getattr(plant, "describe", None)
        if callable(describe):
            plant_info.update(describe())
    fields = {k: rec[k] for k in ("t", "target", "q", "qd", "q_des", "qd_des", "tau", "S", "q_motor", "tau_motor",
                                  "gaze_point", "face_error", "ik_status", "tau_saturated", "at_limit",
                                  "motion_done", "measurement_ok")}
    fields.update({k: rec[k] for k in _OPTIONAL if k in rec})
    return SimResult(
        **fields,
        gaze_errors=rec["gaze_errors"],
        events=list(events),
        model_name=model.name,
        controller=copy.deepcopy(law),
        config=copy.deepcopy(config),
        plant=plant_info,
        joint_names=ctl.joint_names,
        motor_names=ctl.motor_names,
        eyes=ctl.eyes,
        lower=np.asarray(ctl.lower, dtype=np.float64),
        upper=np.asarray(ctl.upper, dtype=np.float64),
        effort_limit=np.asarray(ctl.effort_limits, dtype=np.float64),
        half_baseline=float(ctl.half_baseline),
        gaze_origin=np.asarray(ctl.gaze_origin, dtype=np.float64),
        wall_time=time.perf_counter() - t_wall,
        timing={k: v for k, v in dict(timing).items() if hook is not None or k != "hook"},
    )
