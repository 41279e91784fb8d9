"""The generated MJCF against Pinocchio and the IK: mass matrix, bias, trajectories, eye cameras."""

from __future__ import annotations

import numpy as np
import pytest

import gazectl
from gazectl.dynamics import GRAVITY, to_pinocchio
from gazectl.descriptions.mjcf_export import CAMERA_FX, STEREO_PHYSICAL_JOINTS, to_mjcf, write_mjcf
from gazectl.sim.mujoco_plant import MujocoPlant, full_mass_matrix

from conftest import scaled
from helpers import random_targets

mujoco = pytest.importorskip("mujoco")
pin = pytest.importorskip("pinocchio")

HEADS = {"icub": gazectl.icub, "paper": gazectl.paper_head, "icub-left": lambda: gazectl.icub("left"),
         "icub-stereo": gazectl.icub_stereo}


def _se3(T):
    return pin.SE3(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


def stereo_pinocchio(s: gazectl.StereoHead):
    """The stereo head's physical tree in Pinocchio, built here from the two eyes' joint data:
    the right model's neck and tilt, then both pans on the tilt link (an independent reference)."""
    pm = pin.Model()
    parent = 0
    joints = [s.right.joint(i) for i in range(4)] + [s.right.joint(4), s.left.joint(4)]
    for i, j in enumerate(joints):
        jid = pm.addJoint(4 if i == 5 else parent, pin.JointModelRevoluteUnaligned(np.asarray(j["axis"], float)),
                          _se3(j["placement"]), STEREO_PHYSICAL_JOINTS[i])
        pm.appendBodyToJoint(jid, pin.Inertia(j["mass"], np.asarray(j["com"], float), np.asarray(j["inertia"], float)),
                             pin.SE3.Identity())
        parent = jid
    pm.gravity = pin.Motion(-GRAVITY * np.asarray(s.right.up), np.zeros(3))
    return pm


def reference(head):
    """(pin model, lower, upper) of the head's physical joints."""
    if isinstance(head, gazectl.StereoHead):
        pm = stereo_pinocchio(head)
        lo = np.r_[head.right.lower[:4], head.right.lower[4], head.left.lower[4]]
        hi = np.r_[head.right.upper[:4], head.right.upper[4], head.left.upper[4]]
        return pm, lo, hi
    return to_pinocchio(head)[0], head.lower, head.upper


def load(head, **kw):
    m = mujoco.MjModel.from_xml_string(to_mjcf(head, **kw))
    return m, mujoco.MjData(m)


@pytest.mark.parametrize("name", list(HEADS))
@pytest.mark.parametrize("actuator", ["torque", "position", "velocity"])
def test_mjcf_loads_with_the_model_joints(name, actuator):
    head = HEADS[name]()
    m, d = load(head, actuator=actuator)
    pm, lo, hi = reference(head)
    names = STEREO_PHYSICAL_JOINTS if isinstance(head, gazectl.StereoHead) else gazectl.JOINT_NAMES
    assert [m.joint(i).name for i in range(m.njnt)] == list(names)
    assert m.nu == m.njnt
    np.testing.assert_array_equal(m.jnt_range[:, 0], lo)
    np.testing.assert_array_equal(m.jnt_range[:, 1], hi)
    np.testing.assert_allclose(m.opt.gravity, -GRAVITY * np.asarray((head.right if name == "icub-stereo" else head).up))
    # iCub-like intrinsics: the focal length that the vertical field of view implies
    fy = 0.5 * m.cam_resolution[:, 1] / np.tan(np.radians(m.cam_fovy) / 2)
    np.testing.assert_allclose(fy, CAMERA_FX, rtol=1e-12)
    assert m.ncam == (2 if name == "icub-stereo" else 1)


@pytest.mark.parametrize("name", list(HEADS))
def test_mass_matrix_and_bias_equal_pinocchio(name, cases_scale):
    head = HEADS[name]()
    m, d = load(head)
    pm, lo, hi = reference(head)
    pd = pm.createData()
    rng = np.random.default_rng(11)
    n = scaled(300, cases_scale)
    worst_M = worst_b = 0.0
    for _ in range(n):
        q = rng.uniform(lo, hi)
        v = rng.normal(0.0, 3.0, size=len(q))
        d.qpos[:], d.qvel[:] = q, v
        mujoco.mj_forward(m, d)
        M_ref = pin.crba(pm, pd, q)
        M_ref = np.triu(M_ref) + np.triu(M_ref, 1).T
        worst_M = max(worst_M, float(np.abs(full_mass_matrix(m, d) - M_ref).max()))
        worst_b = max(worst_b, float(np.abs(d.qfrc_bias - pin.nonLinearEffects(pm, pd, q, v)).max()))
    assert worst_M <= 1e-9, worst_M
    assert worst_b <= 1e-9, worst_b


def smooth_torques(pm, lo, hi, seed: int, ticks: int, rate: float) -> tuple:
    """A seeded, smooth open-loop torque sequence: the inverse dynamics of a sum of sinusoids about
    mid-range, sampled at the control rate (held between samples), and its start state."""
    rng = np.random.default_rng(seed)
    n = len(lo)
    mid, span = 0.5 * (lo + hi), 0.2 * (hi - lo)
    A = rng.uniform(-1, 1, (3, n)) * span / 3
    w = rng.uniform(2.0, 8.0, (3, n))
    ph = rng.uniform(0, 2 * np.pi, (3, n))
    pd = pm.createData()

    def ref(t):
        s, c = np.sin(w * t + ph), np.cos(w * t + ph)
        return mid + (A * s).sum(0), (A * w * c).sum(0), (-A * w * w * s).sum(0)

    U = np.array([pin.rnea(pm, pd, *ref(k / rate)) for k in range(ticks)])
    q0, qd0, _ = ref(0.0)
    return U, q0, qd0


def rk4_pinocchio(pm, U, q0, qd0, rate: float, substeps: int) -> np.ndarray:
    """Pinocchio's forward dynamics (ABA) integrated by RK4 under held torques; q after each tick."""
    pd = pm.createData()
    h = 1.0 / rate / substeps
    q, v = q0.copy(), qd0.copy()
    out = np.empty_like(U)
    for k, u in enumerate(U):
        for _ in range(substeps):
            a1 = pin.aba(pm, pd, q, v, u)
            q2, v2 = q + 0.5 * h * v, v + 0.5 * h * a1
            a2 = pin.aba(pm, pd, q2, v2, u)
            q3, v3 = q + 0.5 * h * v2, v + 0.5 * h * a2
            a3 = pin.aba(pm, pd, q3, v3, u)
            q4, v4 = q + h * v3, v + h * a3
            a4 = pin.aba(pm, pd, q4, v4, u)
            q = q + h / 6 * (v + 2 * v2 + 2 * v3 + v4)
            v = v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
        out[k] = q
    return out


@pytest.mark.parametrize("name", ["icub", "paper", "icub-stereo"])
def test_open_loop_trajectories_match_pinocchio_rk4(name, cases_scale):
    """The plant (ideal, torque mode, default step) under a smooth held-torque sequence follows
    Pinocchio's dynamics integrated by a 20x finer RK4 to 1e-4 rad, staying clear of the limits."""
    head = HEADS[name]()
    pm, lo, hi = reference(head)
    rate, ticks = 1000.0, 500
    plant = MujocoPlant(head, "torque")
    for seed in range(scaled(3, cases_scale)):
        U, q0, qd0 = smooth_torques(pm, lo, hi, seed, ticks, rate)
        ref = rk4_pinocchio(pm, U, q0, qd0, rate, substeps=20)
        assert np.all(ref > lo) and np.all(ref < hi), "the reference trajectory must stay inside the limits"
        plant.reset(q0, qd0)
        got = np.empty_like(ref)
        for k, u in enumerate(U):
            plant.write(u)
            plant.advance(1.0 / rate)
            got[k] = plant.truth()[0]
        moved = np.abs(ref - q0).max()
        assert moved > 0.05, "the motion must be large enough to mean something"
        assert np.abs(got - ref).max() <= 1e-4, (seed, np.abs(got - ref).max())


def project(d, cam: int, p: np.ndarray, fy: float, width: int, height: int) -> np.ndarray:
    """Pixel (u right, v down) of world point p through MuJoCo camera `cam` (looking along -z)."""
    pc = d.cam_xmat[cam].reshape(3, 3).T @ (p - d.cam_xpos[cam])
    depth = -pc[2]
    return np.array([0.5 * width + fy * pc[0] / depth, 0.5 * height - fy * pc[1] / depth])


@pytest.mark.parametrize("name", ["icub", "paper", "icub-left", "icub-stereo"])
def test_eye_cameras_look_along_the_optical_axis(name, cases_scale):
    """After the IK, the target projects through each MuJoCo eye camera to the principal point;
    a point to the eye frame's +x / +y lands right of / below it (image axes as the eye frame's)."""
    head = HEADS[name]()
    m, d = load(head)
    one = head.right if isinstance(head, gazectl.StereoHead) else head
    W, H = (int(x) for x in m.cam_resolution[0])
    fy = 0.5 * H / np.tan(np.radians(m.cam_fovy[0]) / 2)
    targets = random_targets(one, scaled(400, cases_scale), seed=5, r=(0.3, 3.0), az_deg=50, el_deg=35)
    checked = 0
    worst = 0.0
    for t in targets:
        r = head.solve(t)
        if r.status.label not in ("ok", "neck_limited"):
            continue
        if isinstance(head, gazectl.StereoHead):
            q = np.r_[r.q[:4], head.eye_pans(r.q)]
            eyes = [head.fk(r.q)["eye_right"], head.fk(r.q)["eye_left"]]
        else:
            q, eyes = r.q, [head.fk(r.q)["eye"]]
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_camlight(m, d)
        for c, T_eye in enumerate(eyes):
            uv = project(d, c, t, fy, W, H)
            worst = max(worst, float(np.abs(uv - [W / 2, H / 2]).max()))
            dist = np.linalg.norm(t - T_eye[:3, 3])
            right = project(d, c, t + 0.05 * dist * T_eye[:3, 0], fy, W, H)
            below = project(d, c, t + 0.05 * dist * T_eye[:3, 1], fy, W, H)
            assert right[0] > W / 2 + 5 and abs(right[1] - H / 2) < 1.0
            assert below[1] > H / 2 + 5 and abs(below[0] - W / 2) < 1.0
        checked += 1
    assert checked >= 0.5 * len(targets)
    assert worst <= 0.5, worst


def test_write_mjcf_and_bad_arguments(tmp_path):
    head = gazectl.icub()
    p = write_mjcf(head, tmp_path / "icub.xml", "position")
    m = mujoco.MjModel.from_xml_path(str(p))
    assert m.nu == 5 and m.actuator_biastype[0] == mujoco.mjtBias.mjBIAS_AFFINE
    with pytest.raises(ValueError, match="actuator must be one of"):
        to_mjcf(head, "current")
    with pytest.raises(ValueError, match="timestep"):
        to_mjcf(head, timestep=0.0)
    with pytest.raises(ValueError, match="integrator"):
        to_mjcf(head, integrator="leapfrog")
    with pytest.raises(TypeError, match="HeadModel or gazectl.StereoHead"):
        to_mjcf("icub")
    with pytest.raises(ValueError, match="does not exist"):
        write_mjcf(head, tmp_path / "missing" / "x.xml")



@pytest.mark.parametrize("model, joints", [("icub", 5), ("paper", 5), ("icub-stereo", 6)])
def test_cli_export_mjcf(tmp_path, capsys, model, joints):
    from gazectl.cli import main

    out = tmp_path / f"{model}.xml"
    assert main(["export", "mjcf", "--model", model, "--actuator", "velocity", "--out", str(out)]) == 0
    m = mujoco.MjModel.from_xml_path(str(out))
    assert m.njnt == joints and m.nu == joints and m.ncam == joints - 4
    assert str(out) in capsys.readouterr().out


@pytest.mark.parametrize("argv, needle", [
    (["--model", "nao"], "--model must be 'icub', 'paper', 'icub-stereo'"),
    (["--imperfect", "mass=9"], "'mass_scale' = 9.0 is outside its physical range"),
    (["--imperfect", "viscosity=1"], "unknown imperfection 'viscosity'"),
])
def test_cli_export_mjcf_errors(tmp_path, capsys, argv, needle):
    from gazectl.cli import main

    assert main(["export", "mjcf", "--out", str(tmp_path / "x.xml"), *argv]) == 2
    assert needle in capsys.readouterr().err
    assert not (tmp_path / "x.xml").exists()


def test_paper_step_in_closed_loop_matches_the_pinocchio_plant():
    """The paper step, paper profile, at 1 kHz, through the one loop (gazectl.sim.simulate): the
    same controller on the MuJoCo plant (ideal) and on the Pinocchio plant (8 RK4 substeps):
    joint trajectories within 1e-4 rad."""
    from gazectl.control import ControllerConfig
    from gazectl.experiments.scenarios import get_scenario
    from gazectl.sim import RigidPlant, SimConfig, simulate

    head = gazectl.icub()
    sc = get_scenario("paper-step", head)
    cfg = SimConfig(duration=sc.duration, q0=sc.q0.copy(), qd0=sc.qd0.copy(), substeps=8)
    mj = simulate(head, sc.target, ControllerConfig.paper(), cfg, plant=MujocoPlant(head))
    ref = simulate(head, sc.target, ControllerConfig.paper(), cfg, plant=RigidPlant())
    assert mj.plant["kind"] == "MujocoPlant" and ref.plant["kind"] == "pinocchio"
    assert np.abs(ref.q - sc.q0).max() > 0.3  # the step moves the head
    assert np.abs(mj.q - ref.q).max() <= 1e-4, np.abs(mj.q - ref.q).max(axis=0)
    # Exact sensing on the ideal plant: the controller's measurement is the truth.
    np.testing.assert_array_equal(mj.q_meas, mj.q_motor)


@pytest.mark.parametrize("name", list(HEADS))
def test_velocity_limits_survive_the_round_trip_and_the_tuned_profile_runs_on_the_file(tmp_path, name):
    """MJCF has no joint velocity limit: the export writes each as a custom numeric
    (velocity_limit:JOINT) and the loader reads it back, so the file's head has the model's limits (not
    the 1 rad/s placeholder, under which the tuned profile's first saccade was a runaway fault at 7 ms);
    the tuned profile then ends on target on the loaded head as on the built-in one."""
    from gazectl.sim import SimConfig, simulate

    head = HEADS[name]()
    p = write_mjcf(head, tmp_path / "h.xml")
    stereo = isinstance(head, gazectl.StereoHead)
    loaded = gazectl.load_mjcf(p) if stereo else gazectl.load_mjcf(p, eye="right" if name != "icub-left" else "left")
    back = loaded.head
    lim = (lambda h: np.r_[h.right.velocity_limit[:5], h.left.velocity_limit[4]]) if stereo else (lambda h: h.velocity_limit)
    np.testing.assert_allclose(lim(back), lim(head), rtol=1e-12)
    assert not any("velocity limit" in n for n in loaded.recognition.notes), loaded.recognition.notes
    if stereo:
        return
    E = head.fk(np.zeros(5))["eye"]  # a target 1 m along the eye's optical axis at zero, 15 cm aside, 10 cm off
    target = E[:3, 3] + E[:3, :3] @ np.array([0.15, 0.1, 1.0])
    r = simulate(back, target, gazectl.ControllerConfig.tuned(), SimConfig(duration=1.0))
    assert not [e for e in r.events if e.get("kind") == "fault"], r.events
    assert float(r.gaze_error[-1]) < 1e-6
