"""Sweeps: specs and their errors, the same rows on every backend and after a resume, the
workspace map against direct simulations, failing runs, and the CLI."""

from __future__ import annotations

import functools
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pa = pytest.importorskip("pyarrow")
pq = pytest.importorskip("pyarrow.parquet")

import gazectl  # noqa: E402
from gazectl.cli import main  # noqa: E402
from gazectl.experiments.sweep import TIMING_COLUMNS, gaze_frame, open_results, parse_spec, run_sweep  # noqa: E402
from gazectl.experiments.sweep.plots import OUTCOMES, plot_all, plot_gain_robustness, workspace_grids  # noqa: E402

import sweep_hooks  # noqa: E402

#: 24 short runs: 3 azimuths x 2 elevations x 2 distances x 2 profiles.
SPEC = {
    "name": "test",
    "seed": 11,
    "duration": 0.3,
    "head": "icub",
    "profile": ["paper", "tuned"],
    "targets": {"azimuth_deg": {"start": -30, "stop": 30, "num": 3}, "elevation_deg": [-10, 15],
                "distance_m": [0.6, 1.2]},
}


def rows(table) -> list:
    """The table's rows without the machine-dependent columns (wall time)."""
    return table.drop_columns(list(TIMING_COLUMNS)).to_pylist()


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The test sweep run in this process, the reference every other route must reproduce."""
    return run_sweep(SPEC, tmp_path_factory.mktemp("ref") / "out", workers=1)


@pytest.fixture()
def calls_dir(tmp_path):
    d = tmp_path / "calls"
    d.mkdir()
    return d


def counting(calls_dir: Path, interrupt_after=None):
    """A runner that records each call in calls_dir (any process) and may interrupt the sweep."""
    return functools.partial(sweep_hooks.counting_runner, str(calls_dir), interrupt_after)


# ---- the spec -----------------------------------------------------------------------------------


def test_reference_sweep_is_complete(reference):
    t = reference.table()
    assert reference.total == t.num_rows == 24 and reference.computed == 24
    assert len(set(t.column("run_id").to_pylist())) == 24
    assert reference.counts["error"] == 0 and sum(reference.counts.values()) == 24
    # Every run's own metrics are there and in range.
    st = t.column("status").to_pylist()
    assert set(st) <= {"reached", "not_reached"}
    for r in t.to_pylist():
        assert r["final_gaze_error_rad"] is not None and 0 <= r["final_gaze_error_rad"] < math.pi
        assert r["torque_tv_neck_Nm_s"] > 0 and r["torque_tv_eyes_Nm_s"] > 0
        assert (r["time_to_gaze_05_s"] is not None) == (r["status"] == "reached")
        if r["time_to_gaze_05_s"] is not None:  # 10 deg comes no later than 0.5 deg
            assert r["time_to_gaze_10_s"] <= r["first_on_target_s"] <= r["time_to_gaze_05_s"] <= 0.3
        assert r["pursuit_rms_rad"] is None  # a step has no pursuit
    # The tuned profile reaches 30 deg shifts in 0.3 s; the paper profile cannot (~1 s).
    tuned = [r for r in t.to_pylist() if r["profile"] == "tuned"]
    assert all(r["status"] == "reached" for r in tuned)


def test_parquet_metadata_holds_spec_and_versions(reference):
    f = reference.out_dir / "results.parquet"
    meta = {k.decode(): v.decode() for k, v in pq.read_schema(f).metadata.items()}
    versions = json.loads(meta["gazectl.versions"])
    assert versions["gazectl"] == gazectl.__version__ and versions["numpy"] == np.__version__
    assert versions["python"] == ".".join(map(str, sys.version_info[:3]))
    assert json.loads(meta["gazectl.spec_source"]) == SPEC
    assert json.loads(meta["gazectl.spec"])["seed"] == 11


def test_run_ids_do_not_depend_on_order_and_seeds_on_the_spec_seed():
    a = parse_spec(SPEC).runs()
    reordered = dict(SPEC, profile=["tuned", "paper"],
                     targets=dict(SPEC["targets"], elevation_deg=[15, -10], distance_m=[1.2, 0.6]))
    b = parse_spec(reordered).runs()
    assert {r.run_id: r.seed for r in a} == {r.run_id: r.seed for r in b}
    assert [r.run_id for r in a] != [r.run_id for r in b]  # the order did change
    c = parse_spec(dict(SPEC, seed=12)).runs()
    assert {r.run_id for r in a} == {r.run_id for r in c}
    assert all(x.seed != y.seed for x, y in zip(a, c))  # same runs, other seeds


def test_random_sampling_is_seeded_and_in_range(cases_scale):
    n = max(50, int(200 * cases_scale))
    spec = {"sampling": "random", "samples": n, "seed": 3, "profile": ["paper", "tuned"],
            "targets": {"azimuth_deg": {"min": -50, "max": 40}, "elevation_deg": {"min": -30, "max": 20},
                        "distance_m": [0.5, 1.0]},
            "gains": {"eye_k": {"min": 10, "max": 1000, "scale": "log"}}}
    a, b = parse_spec(spec).runs(), parse_spec(spec).runs()
    assert [r.run_id for r in a] == [r.run_id for r in b] and len(a) == 4 * n
    az = np.degrees([r.azimuth for r in a])
    el = np.degrees([r.elevation for r in a])
    k = np.array([dict(r.gains)["eye_k"] for r in a])
    assert az.min() >= -50 and az.max() <= 40 and el.min() >= -30 and el.max() <= 20
    assert k.min() >= 10 and k.max() <= 1000
    # log-uniform: the median near the geometric mean (100), far from the arithmetic one (505).
    assert 50 < np.median(k) < 200
    other = parse_spec(dict(spec, seed=4)).runs()
    assert {r.run_id for r in other}.isdisjoint({r.run_id for r in a})


@pytest.mark.parametrize("patch, exc, words", [
    ({"speed": 1}, ValueError, ["unknown key", "speed", "allowed"]),
    ({"targets": {"azimuth_deg": [0], "elevation_deg": [0], "distance_m": [1], "roll": [0]}}, ValueError,
     ["targets", "roll", "allowed"]),
    ({"gains": {"neck_gamma": [1]}}, ValueError, ["gains", "neck_gamma", "neck_lambda"]),
    ({"targets": {"azimuth_deg": [], "elevation_deg": [0], "distance_m": [1]}}, ValueError,
     ["targets.azimuth_deg", "empty"]),
    ({"targets": {"azimuth_deg": {"start": 0, "stop": 10, "num": 0}, "elevation_deg": [0], "distance_m": [1]}},
     ValueError, ["targets.azimuth_deg.num", "empty"]),
    ({"sampling": "random", "samples": 5, "targets": {"azimuth_deg": {"min": 5, "max": 5}, "elevation_deg": [0],
                                                       "distance_m": [1]}}, ValueError,
     ["targets.azimuth_deg", "empty", "min"]),
    ({"targets": {"azimuth_deg": {"min": -5, "max": 5}, "elevation_deg": [0], "distance_m": [1]}}, ValueError,
     ["sampling = 'random'"]),
    ({"targets": {"azimuth_deg": ["ten"], "elevation_deg": [0], "distance_m": [1]}}, TypeError,
     ["targets.azimuth_deg[0]", "number"]),
    ({"targets": {"azimuth_deg": [0], "elevation_deg": [95], "distance_m": [1]}}, ValueError,
     ["targets.elevation_deg[0]", "[-90, 90]"]),
    ({"targets": {"azimuth_deg": [0], "elevation_deg": [0], "distance_m": [0]}}, ValueError,
     ["targets.distance_m[0]", "(0, 100]"]),
    ({"targets": {"azimuth_deg": [0, 0], "elevation_deg": [0], "distance_m": [1]}}, ValueError, ["twice"]),
    ({"seed": "7"}, TypeError, ["seed", "integer"]),
    ({"duration": -1}, ValueError, ["duration", "> 0"]),
    ({"head": "asimo"}, ValueError, ["head", "asimo", "icub", "paper"]),
    ({"head": "my_robot.urdf"}, ValueError, ["head", "URDF", "not", "icub"]),
    ({"imperfections": ["none", "mass+30%"]}, ValueError, ["imperfections", "mass+30%", "yet", "none"]),
    ({"model": "mujoco"}, ValueError, ["model", "mujoco", "yet", "nominal"]),
    ({"profile": "fast"}, ValueError, ["profile", "fast", "tuned"]),
    ({"scenario": "stereo-depths"}, ValueError, ["stereo", "yet", "step"]),
    ({"scenario": "paper-step"}, ValueError, ["targets", "step"]),
    ({"gains": {"eye_k": [-1.0]}}, ValueError, ["gains.eye_k[0]", "(0,"]),
    ({"gains": {"eye_k": "fast"}}, TypeError, ["gains.eye_k"]),
    ({"sampling": "random"}, ValueError, ["samples", "required"]),
])
def test_bad_specs_name_the_key(patch, exc, words):
    spec = dict(SPEC, **patch)
    with pytest.raises(exc) as e:
        parse_spec(spec)
    for w in words:
        assert w in str(e.value), (w, str(e.value))


def test_bad_spec_file(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text("seed = [1\n")
    with pytest.raises(ValueError, match="malformed TOML"):
        run_sweep(p, tmp_path / "out")
    with pytest.raises(ValueError, match="does not exist"):
        run_sweep(tmp_path / "nope.toml", tmp_path / "out")


def test_out_dir_of_another_spec_is_refused(reference, tmp_path):
    with pytest.raises(ValueError, match="another spec"):
        run_sweep(dict(SPEC, seed=12), reference.out_dir)
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("x")
    with pytest.raises(ValueError, match="not a sweep folder"):
        run_sweep(SPEC, tmp_path / "busy")


# ---- backends -----------------------------------------------------------------------------------


def test_local_pool_gives_the_same_rows(reference, tmp_path):
    res = run_sweep(SPEC, tmp_path / "pool", workers=2, batch_size=2)
    assert res.computed == 24 and len(list((tmp_path / "pool" / "parts").glob("*.parquet"))) == 12
    assert rows(res.table()) == rows(reference.table())


def test_ray_gives_the_same_rows(reference, tmp_path):
    ray = pytest.importorskip("ray")
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        # By the address of this instance's head (GCS): it passes the reachability check.
        address = ray.get_runtime_context().gcs_address
        res = run_sweep(SPEC, tmp_path / "ray", backend="ray", workers=2, batch_size=3, address=address)
    finally:
        ray.shutdown()
    assert res.computed == 24
    assert rows(res.table()) == rows(reference.table())
    assert "ray" in json.loads(res.metadata["gazectl.versions"])


def test_ray_backend_starts_its_own_instance(tmp_path):
    ray = pytest.importorskip("ray")
    assert not ray.is_initialized()
    small = dict(SPEC, profile="tuned", targets=dict(SPEC["targets"], distance_m=[1.0]))
    res = run_sweep(small, tmp_path / "ray", backend="ray", workers=1)
    assert not ray.is_initialized()  # shut down after the sweep
    assert res.computed == 6 and rows(res.table()) == rows(run_sweep(small, tmp_path / "local").table())


@pytest.mark.parametrize("address", ["127.0.0.1:{free}", "10.255.255.1:6379"])
def test_ray_address_that_does_not_answer(tmp_path, address):
    pytest.importorskip("ray")
    import socket

    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        free = s.getsockname()[1]
    t0 = time.perf_counter()
    with pytest.raises(ConnectionError, match="does not answer"):
        run_sweep(SPEC, tmp_path / "out", backend="ray", address=address.format(free=free))
    assert time.perf_counter() - t0 < 10.0
    with pytest.raises(ValueError, match="host:port"):
        run_sweep(SPEC, tmp_path / "out", backend="ray", address="nowhere")


def test_bad_run_sweep_arguments(tmp_path):
    with pytest.raises(ValueError, match="backend"):
        run_sweep(SPEC, tmp_path / "o", backend="dask")
    with pytest.raises(ValueError, match="workers"):
        run_sweep(SPEC, tmp_path / "o", workers=0)
    with pytest.raises(TypeError, match="workers"):
        run_sweep(SPEC, tmp_path / "o", workers=1.5)
    with pytest.raises(ValueError, match="address applies"):
        run_sweep(SPEC, tmp_path / "o", address="127.0.0.1:6379")


# ---- resume -------------------------------------------------------------------------------------


def test_interrupted_and_resumed_on_the_pool(reference, tmp_path, calls_dir):
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(SPEC, out, workers=2, batch_size=2, runner=counting(calls_dir, interrupt_after=9))
    first = set(sweep_hooks.calls(calls_dir))
    stored = set(open_results(out).table().column("run_id").to_pylist())
    assert 0 < len(stored) < 24 and stored <= first
    assert not (out / "results.parquet").exists()  # not complete: no merged file yet

    for p in calls_dir.glob("calls-*.txt"):
        p.unlink()
    res = run_sweep(SPEC, out, workers=2, batch_size=2, runner=counting(calls_dir))
    second = sweep_hooks.calls(calls_dir)
    assert len(second) == len(set(second)) == 24 - len(stored) == res.computed
    assert set(second).isdisjoint(stored)  # the finished runs were not recomputed
    assert res.skipped == len(stored)
    assert rows(res.table()) == rows(reference.table())
    assert rows(pq.read_table(out / "results.parquet")) == rows(reference.table())


def test_killed_process_resumes(tmp_path, calls_dir):
    spec = dict(SPEC, duration=1.0, head=["icub", "paper"])  # 48 runs
    spec_file = tmp_path / "spec.json"
    spec_file.write_text(json.dumps(spec))
    out = tmp_path / "out"
    env = dict(os.environ)
    proc = subprocess.Popen([sys.executable, "-m", "gazectl.cli", "sweep", str(spec_file), "--out", str(out),
                             "--batch-size", "1"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < 60:
        if len(list((out / "parts").glob("part-*.parquet"))) >= 3 or proc.poll() is not None:
            break
        time.sleep(0.005)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    err = proc.stderr.read().decode()
    stored = set(open_results(out).table().column("run_id").to_pylist())
    if len(stored) == 48:
        pytest.skip("the sweep finished before it could be killed")
    assert len(stored) >= 3 and not (out / "results.parquet").exists(), err
    res = run_sweep(spec_file, out, runner=counting(calls_dir))
    again = sweep_hooks.calls(calls_dir)
    assert set(again).isdisjoint(stored) and len(again) == 48 - len(stored) == res.computed
    ref = run_sweep(spec_file, tmp_path / "ref")
    assert rows(res.table()) == rows(ref.table())


# ---- failing runs -------------------------------------------------------------------------------


def test_failing_runs_are_recorded_and_the_sweep_goes_on(reference, tmp_path, monkeypatch):
    import gazectl.sim as sim

    real = sim.simulate

    def flaky(model, target, controller=None, config=None):
        if np.asarray(target)[1] > 0.1:  # targets well to the robot's right fail
            raise RuntimeError("plant exploded (test)")
        return real(model, target, controller, config)

    monkeypatch.setattr(sim, "simulate", flaky)
    res = run_sweep(SPEC, tmp_path / "out", workers=1)
    monkeypatch.undo()
    got, ref = rows(res.table()), rows(reference.table())
    failed = [r for r in got if r["status"] == "error"]
    assert 0 < len(failed) < 24 and res.counts["error"] == len(failed)
    for r, q in zip(got, ref):
        if r["status"] == "error":
            assert "RuntimeError: plant exploded (test)" in r["error"] and r["target_y_m"] > 0.1
            assert r["final_gaze_error_rad"] is None
        else:
            assert r == q

    # A natural failure: too many ticks for the simulator; every run fails, the sweep finishes.
    res = run_sweep(dict(SPEC, rate=2.0e7), tmp_path / "out2", workers=1)
    assert res.counts["error"] == 24
    assert all("MAX_TICKS" in r["error"] for r in res.rows())


# ---- the workspace map --------------------------------------------------------------------------


def _direction(az: float, el: float, forward: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Forward turned up by el about the right axis, then right by az about the up axis (Rodrigues)."""

    def rot(axis: np.ndarray, ang: float, v: np.ndarray) -> np.ndarray:
        k = axis / np.linalg.norm(axis)
        return v * math.cos(ang) + np.cross(k, v) * math.sin(ang) + k * np.dot(k, v) * (1 - math.cos(ang))

    right = np.cross(forward, up)
    return rot(-up, az, rot(right, el, forward))


def test_workspace_map_cells_agree_with_single_simulations(reference):
    from gazectl.control import ControllerConfig
    from gazectl.sim import SimConfig, simulate

    head = gazectl.icub()
    T = head.fk(np.zeros(5))["head_center"]
    o, forward = T[:3, 3], T[:3, 2]
    np.testing.assert_allclose(gaze_frame(head).up, head.up, atol=1e-12)  # the frame's up is the model's
    grids = workspace_grids(reference.table())
    assert len(grids) == 2 and all(len(g) == 2 for g in grids)  # 2 profiles x 2 distances
    rng = np.random.default_rng(5)
    checked = 0
    for per_profile in grids:
        for g in per_profile:
            assert g.gridded and g.outcome.shape == (2, 3) and (g.outcome >= 0).all()
            for _ in range(3):
                i, j = rng.integers(g.outcome.shape[0]), rng.integers(g.outcome.shape[1])
                target = o + g.distance * _direction(g.azimuth[j], g.elevation[i], forward, head.up)
                ctl = ControllerConfig.paper() if g.config["profile"] == "paper" else ControllerConfig.tuned()
                r = simulate(head, target, ctl, SimConfig(duration=0.3))
                e = r.gaze_error
                bad = np.flatnonzero(~(e < math.radians(0.5)))
                reached = bad.size == 0 or bad[-1] < e.size - 1
                assert (g.outcome[i, j] in (0, 1)) == reached
                if reached:
                    t_on = r.t[bad[-1] + 1] if bad.size else 0.0
                    assert abs(g.time_to_gaze[i, j] - t_on) <= 1.5e-3  # one tick
                else:
                    assert math.isnan(g.time_to_gaze[i, j])
                assert g.final_error[i, j] == pytest.approx(e[-1], rel=1e-6, abs=1e-9)
                if g.outcome[i, j] in (0, 1):
                    limited = r.ik_status[-1] != 0
                    assert g.outcome[i, j] == (1 if limited else 0)
                checked += 1
    assert checked == 12


def test_plots_are_written(reference, tmp_path):
    files = plot_all(reference.table(), tmp_path / "fig")
    names = {f.name for f in files}
    assert {"main_sequence.png", "main_sequence.svg"} <= names
    assert sum(n.startswith("workspace_") and n.endswith(".png") for n in names) == 2
    assert all(f.stat().st_size > 1000 for f in files)
    assert len(OUTCOMES) == 6


def test_gain_heatmap(tmp_path):
    spec = {"duration": 0.3, "profile": "tuned", "targets": {"azimuth_deg": [-20, 20], "elevation_deg": [5],
                                                             "distance_m": [1.0]},
            "gains": {"eye_lambda": [50, 150], "eye_k": {"start": 300, "stop": 1350, "num": 3, "scale": "log"}}}
    res = run_sweep(spec, tmp_path / "g")
    assert res.total == 12
    ks = sorted(set(res.table().column("eye_k").to_pylist()))
    np.testing.assert_allclose(ks, np.geomspace(300, 1350, 3))
    files = plot_gain_robustness(res.table(), tmp_path / "fig", formats=("png",))
    assert [f.name for f in files] == ["gains_icub_head_tuned_profile_eye_lambda_x_eye_k.png"]


# ---- the command line ---------------------------------------------------------------------------


def test_cli_runs_and_plots(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text('duration = 0.8\nprofile = "tuned"\nscenario = ["step", "paper-circle"]\n'
                    '[targets]\nazimuth_deg = [-10, 10]\nelevation_deg = [0]\ndistance_m = [1.0]\n')
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out)]) == 0
    assert "3 runs (3 computed, 0 already done)" in capsys.readouterr().out
    assert main(["sweep", str(spec), "--out", str(out)]) == 0
    assert "(0 computed, 3 already done)" in capsys.readouterr().out
    t = pq.read_table(out / "results.parquet").to_pylist()
    circle = [r for r in t if r["scenario"] == "paper-circle"]
    assert len(circle) == 1 and circle[0]["pursuit_rms_rad"] is not None and circle[0]["azimuth_rad"] is None
    assert main(["sweep", "--plot", str(out)]) == 0
    assert (out / "figures" / "main_sequence.svg").exists()
    capsys.readouterr()
    assert main(["sweep", "--plot", str(out), "--formats", "png,svgg", "--figures", str(tmp_path / "f2")]) == 2
    assert "unknown figure formats ['svgg']; allowed: " in capsys.readouterr().err
    assert not (tmp_path / "f2").exists()
    assert main(["sweep", "--plot", str(tmp_path)]) == 2
    assert "no sweep results" in capsys.readouterr().err
    spec.write_text("durration = 1\n")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o2")]) == 2
    assert "unknown key" in capsys.readouterr().err
    assert main(["sweep", "--out", str(out)]) == 2
