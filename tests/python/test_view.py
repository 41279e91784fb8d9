"""``gazectl view`` without a browser: the chunked live loop against one long run of the same
loop, the replay reader against the simulator, the quaternions against scipy, bad input (a port
in use, malformed run directories, bad targets). The page itself: test_view_browser.py."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import gazectl
import gazectl.cli
from gazectl.sim import SimConfig, simulate
from gazectl.view import LiveLoop, load_run, profile_config
from gazectl.view.app import ViewError, check_port, parse_point
from gazectl.view.scene import gaze_segments, wxyz

from conftest import scaled


def _random_targets(rng: np.random.Generator, n: int) -> np.ndarray:
    """Targets ahead of iCub (-x), 0.5-1.5 m away, within +-30 deg of straight ahead [m]."""
    az = rng.uniform(-0.5, 0.5, n)
    el = rng.uniform(-0.4, 0.4, n)
    d = rng.uniform(0.5, 1.5, n)
    return np.column_stack([-d * np.cos(el) * np.cos(az), d * np.cos(el) * np.sin(az), 0.35 + d * np.sin(el)])


@pytest.mark.parametrize("profile, tol, tol_qd", [("paper", 1e-12, 1e-9), ("tuned", 1e-4, 1e-2)])
def test_chunked_live_loop_equals_one_long_run(profile, tol, tol_qd, cases_scale):
    """The live loop's chunks (the same controller, each chunk starting from the last one's true
    state) give the posture of one uninterrupted run. The paper profile has no internal state
    but the command, so the chunks join bit for bit; the tuned profile's feedforward differences
    see the shared boundary tick twice (1.5e-5 rad at most measured mid-motion with 20 ms chunks,
    0.6 s after the step)."""
    rng = np.random.default_rng(9)
    head = gazectl.icub()
    for target in _random_targets(rng, scaled(4, cases_scale)):
        chunk = float(rng.choice([0.02, 0.03, 0.05]))
        n = int(round(0.6 / chunk))
        live = LiveLoop(head, profile, target=target, chunk=chunk)
        for _ in range(n):
            s = live.step()
        ref = simulate(head, target, profile_config(profile), SimConfig(duration=n * chunk))
        assert s.t == pytest.approx(n * chunk, abs=1e-9)
        np.testing.assert_allclose(s.q, ref.q[-1], atol=tol, rtol=0)
        np.testing.assert_allclose(s.qd, ref.qd[-1], atol=tol_qd, rtol=0)


def test_live_loop_stereo_follows_a_new_target_and_a_profile_switch():
    head = gazectl.icub_stereo()
    live = LiveLoop(head, "paper", chunk=0.05)
    for _ in range(4):
        live.step()
    assert np.isfinite(live.state.gaze_errors).all()
    new = np.array([-0.8, 0.25, 0.55])
    live.set_target(new)
    live.set_profile("tuned")
    for _ in range(10):
        s = live.step()
    assert s.profile == "tuned" and live.controller.config == profile_config("tuned")
    np.testing.assert_array_equal(s.target, new)
    assert np.degrees(s.gaze_errors).max() < 0.5  # tuned: on target within ~0.3 s
    assert np.linalg.norm(s.fixation - new) < 0.05  # both eyes meet near the target


def test_live_loop_paced_runs_at_wall_clock_speed():
    live = LiveLoop(gazectl.icub(), "tuned", chunk=0.04)
    t0 = time.perf_counter()
    live.run(duration=0.8, paced=True)
    wall = time.perf_counter() - t0
    assert live.state.t == pytest.approx(0.8, abs=1e-9)
    assert wall >= 0.8 - 0.05  # never ahead of the wall clock (one chunk's head start at most)


@pytest.mark.parametrize("bad, exc", [([1.0, np.nan, 0.0], ValueError), ([1.0, 2.0], ValueError),
                                      ("abc", TypeError), ([1.0, np.inf, 0.0], ValueError)])
def test_bad_targets_are_refused(bad, exc):
    live = LiveLoop(gazectl.icub(), "paper")
    before = live.target
    with pytest.raises(exc, match="target"):
        live.set_target(bad)
    np.testing.assert_array_equal(live.target, before)


def test_bad_profile_and_chunk_are_refused():
    with pytest.raises(ValueError, match="profile must be one of 'paper', 'tuned'"):
        LiveLoop(gazectl.icub(), "fast")
    live = LiveLoop(gazectl.icub(), "paper")
    with pytest.raises(ValueError, match="profile"):
        live.set_profile("nope")
    with pytest.raises(ValueError, match="chunk"):
        LiveLoop(gazectl.icub(), "paper", chunk=0.0)
    with pytest.raises(ValueError, match="chunk"):
        LiveLoop(gazectl.icub(), "paper", chunk=float("nan"))


@pytest.mark.parametrize("text, ok", [("-1, 0.2, 0.5", True), ("-1;0.2;0.5", True), ("-1 0.2 0.5", True),
                                      ("-1, 0.2", False), ("a, b, c", False), ("nan, 0, 0", False)])
def test_typed_target_parsing(text, ok):
    if ok:
        np.testing.assert_array_equal(parse_point(text), [-1.0, 0.2, 0.5])
    else:
        with pytest.raises(ValueError, match="target"):
            parse_point(text)


def test_quaternions_agree_with_scipy(cases_scale):
    from scipy.spatial.transform import Rotation

    R = Rotation.random(scaled(2000, cases_scale), random_state=3)
    for m, q_ref in zip(R.as_matrix(), R.as_quat()):  # scipy: (x, y, z, w)
        q = wxyz(m)
        ref = np.array([q_ref[3], *q_ref[:3]])
        ref = ref if ref[0] >= 0 else -ref
        np.testing.assert_allclose(q, ref, atol=1e-12)


def test_gaze_segments_reach_the_target_distance_along_the_optical_axis():
    head = gazectl.icub_stereo()
    rng = np.random.default_rng(4)
    for target in _random_targets(rng, 50):
        q = head.solve(target).q
        f = head.fk(q)
        seg = gaze_segments(f, ("eye_right", "eye_left"), target)
        for i, e in enumerate(("eye_right", "eye_left")):
            # the IK aims each optical axis at the target: the segment ends on it
            np.testing.assert_allclose(seg[i, 1], target, atol=1e-6)
            np.testing.assert_allclose(seg[i, 0], f[e][:3, 3], atol=0)


def _run_dir(tmp_path: Path, scenario: str = "paper-step", extra=()) -> Path:
    out = tmp_path / scenario
    code = gazectl.cli.main(["simulate", scenario, "--duration", "0.3", "--no-figures", "--jobs", "1",
                             "--out", str(out), *extra])
    assert code == 0
    return out


def test_replay_reads_back_what_the_simulator_recorded(tmp_path):
    """load_run's joint angles and targets equal a fresh run of the same scenario (the CSV
    round-trips doubles exactly)."""
    from gazectl.experiments.scenarios import get_scenario

    out = _run_dir(tmp_path)
    rec = load_run(out)
    head = gazectl.icub()
    assert isinstance(rec.head, gazectl.HeadModel) and rec.head.name == head.name
    sc = get_scenario("paper-step", head)
    ref = simulate(head, sc.target, profile_config("paper"), SimConfig(duration=0.3, q0=sc.q0, qd0=sc.qd0))
    np.testing.assert_array_equal(rec.t, ref.t)
    np.testing.assert_array_equal(rec.q, ref.q)
    np.testing.assert_array_equal(np.isnan(rec.target), np.isnan(ref.target))
    np.testing.assert_array_equal(rec.target[np.isfinite(rec.target)], ref.target[np.isfinite(ref.target)])
    assert rec.index_at(-1.0) == 0 and rec.index_at(1e9) == len(rec.t) - 1
    assert rec.index_at(float(rec.t[7])) == 7


def test_replay_of_a_stereo_run(tmp_path):
    out = _run_dir(tmp_path, "stereo-depths")
    rec = load_run(out)
    assert isinstance(rec.head, gazectl.StereoHead)
    assert rec.q.shape[1] == 6 and rec.fixation is not None and rec.gaze_errors.shape[1] == 2


def test_replay_bad_run_directories(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        load_run(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="timeseries.csv.*missing"):
        load_run(tmp_path / "empty")
    good = _run_dir(tmp_path)
    (good / "metrics.json").write_text("{not json")
    with pytest.raises(ValueError, match="metrics.json.*not valid JSON"):
        load_run(good)
    (good / "metrics.json").write_text(json.dumps({"model": "my-robot", "eye": "right"}))
    with pytest.raises(ValueError, match="'my-robot'.*not built in.*--model"):
        load_run(good)
    rec = load_run(good, head=gazectl.icub())  # the head given: fine
    assert len(rec.t) == 301
    lines = (good / "timeseries.csv").read_text().splitlines()
    (good / "timeseries.csv").write_text("\n".join(lines[:5] + [lines[5].replace(",", ",x", 1)] + lines[6:]) + "\n")
    with pytest.raises(ValueError, match="not all numbers"):
        load_run(good, head=gazectl.icub())
    (good / "timeseries.csv").write_text("t_s,q_neck_pitch_rad\n0,0\n")
    with pytest.raises(ValueError, match="lacks the columns"):
        load_run(good, head=gazectl.icub())


def _listening_socket() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.bind(("127.0.0.1", 0))
    s.listen(1)
    return s


def test_port_in_use_is_a_clear_error():
    with _listening_socket() as s:
        port = s.getsockname()[1]
        with pytest.raises(ViewError, match=f"port {port} on 127.0.0.1 is in use.*--port \\d+"):
            check_port("127.0.0.1", port)
    with pytest.raises(ViewError, match="1..65535"):
        check_port("127.0.0.1", 70000)


def test_port_in_use_from_the_command_line():
    """A subprocess on a taken port: exit status 2 at once, the port named, another suggested,
    no traceback, no hang."""
    with _listening_socket() as s:
        port = s.getsockname()[1]
        t0 = time.perf_counter()
        p = subprocess.run([sys.executable, "-m", "gazectl.cli", "view", "--port", str(port), "--duration", "30"],
                           capture_output=True, text=True, timeout=120)
        elapsed = time.perf_counter() - t0
    assert p.returncode == 2, (p.stdout, p.stderr)
    assert f"port {port}" in p.stderr and "--port" in p.stderr
    assert "Traceback" not in p.stderr
    assert elapsed < 60


def test_bad_options_from_the_command_line(tmp_path):
    assert gazectl.cli.main(["view", "--stereo", "--model", "paper", "--duration", "1"]) == 2
    assert gazectl.cli.main(["view", str(tmp_path / "missing"), "--duration", "1"]) == 2
    assert gazectl.cli.main(["view", "--duration", "-1", "--port", str(_free())]) == 2
    assert gazectl.cli.main(["view", "--target", "1,2", "--duration", "1"]) == 2


def _free() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_ctrl_c_and_sigterm_stop_cleanly(sig):
    """Without --duration the viewer serves until Ctrl-C (SIGINT) or SIGTERM: exit status 0, the
    port free again, no traceback."""
    import signal

    port = _free()
    p = subprocess.Popen([sys.executable, "-m", "gazectl.cli", "view", "--port", str(port)],
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        lines = []
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            line = p.stdout.readline()
            lines.append(line)
            if not line or "gazectl view: serving" in line:
                break
        assert "gazectl view: serving" in lines[-1], "".join(lines)
        time.sleep(1.0)  # the loop runs
        p.send_signal(getattr(signal, sig))
        rest, _ = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0, rest
    assert "Traceback" not in rest, rest
    check_port("127.0.0.1", port)  # released


def test_bench_view_runs_and_reports_its_numbers(tmp_path, capsys):
    """The benchmark's JSON (a short run): the viewer's update rate and both real-time factors."""
    import bench_view

    out = tmp_path / "bench_view.json"
    assert bench_view.main(["--duration", "0.4", "--repeats", "1", "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    for k in ("rtf_no_viewer", "rtf_viewer"):
        assert doc[k]["median"] > 0 and doc[k]["runs"][0]["sim_s"] == pytest.approx(0.4, abs=1e-9)
    assert doc["paced"]["chunks"] == 10 and doc["paced"]["updates_per_s"] > 0
    assert doc["paced"]["wall_s"] >= 0.4 - 0.05  # paced: not faster than the wall clock


def test_eye_images_show_the_target_where_the_gaze_is(cases_scale):
    """The viewer's eye images (MuJoCo plant) show the target: with the plant at the postures the IK
    gives for seeded targets, the red ball's centroid sits at the principal point (the optical axis
    through the target) within 1 px; with no target there is no red in the image."""
    pytest.importorskip("mujoco")
    pytest.importorskip("cv2")
    from gazectl.sim.mujoco_plant import MujocoPlant
    from gazectl.view.cameras import render_eye_images
    from gazectl.vision import EyeCameras

    head = gazectl.icub()
    plant = MujocoPlant(head)
    rng = np.random.default_rng(5)
    worst = 0.0
    with EyeCameras(head) as cams:
        for _ in range(max(3, int(6 * cases_scale))):
            f = head.fk(np.zeros(5))["eye"]
            t = f[:3, 3] + rng.uniform(0.8, 1.5) * (f[:3, 2] + rng.uniform(-0.3, 0.3, 3) * [1, 1, 0.5])
            r = head.solve(t)
            assert r.status.label in ("ok", "neck_limited")
            plant.reset(r.q)
            img = next(iter(render_eye_images(cams, plant, t).values())).astype(int)
            red = (img[..., 0] > 120) & (img[..., 1] < 60) & (img[..., 2] < 60)
            assert red.sum() > 20
            v, u = np.nonzero(red)
            worst = max(worst, float(np.hypot(u.mean() + 0.5 - 160.0, v.mean() + 0.5 - 120.0)))
            plain = next(iter(render_eye_images(cams, plant, None).values())).astype(int)
            assert not np.any((plain[..., 0] > 120) & (plain[..., 1] < 60) & (plain[..., 2] < 60))
    assert worst < 1.0, f"ball {worst:.2f} px from the principal point"


@pytest.mark.parametrize("profile", ["servo", "observed"])
def test_the_servo_and_observed_profiles_reach_the_target_in_the_live_loop(profile):
    """The profiles an adopted head config may name (servo) and the observed torque mode: on the
    viewer's torque plant the live loop ends on target (the servo profile's references in torque mode
    ran into a runaway fault before the servo shaper's fix, servo.hpp)."""
    head = gazectl.icub()
    target = _random_targets(np.random.default_rng(4), 1)[0]
    live = LiveLoop(head, profile, target=target, chunk=0.05)
    for _ in range(16):
        s = live.step()
    assert float(np.max(s.gaze_errors)) < 1e-4, s.gaze_errors  # [rad]
