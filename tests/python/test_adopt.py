"""gazectl adopt: a published robot file to a head config (head.toml) that --model takes, the IK
check, the closed loop on the Pinocchio and MuJoCo plants, and the report's files and numbers."""

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("matplotlib")

from gazectl.cli.main import main  # noqa: E402
from gazectl.descriptions.read import load_mjcf, load_robot_config, load_urdf  # noqa: E402
from gazectl.experiments.adopt import AdoptSettings, adopt, fk_max_difference, ik_residuals  # noqa: E402

ROBOTS = Path(__file__).resolve().parents[1] / "data" / "robots"
FILES = {
    "icub": ROBOTS / "icub_visuomanip" / "icub_visuomanip.urdf",  # a head with eyes (one eye used)
    "pr2": ROBOTS / "pr2" / "pr2.urdf",                            # pan-tilt
    "op3": ROBOTS / "robotis_op3" / "op3_head.xml",                 # pan-tilt, MJCF with a free joint
}
SMALL = AdoptSettings(n_ik=300, cone_az=13, cone_el=9, shift_az=(-30.0, 30.0), shift_el=(0.0,), duration=1.0)


@pytest.fixture(scope="module")
def adopted(tmp_path_factory):
    out = {}
    for name, f in FILES.items():
        d = tmp_path_factory.mktemp(name) / "adopt"
        out[name] = (d, adopt(f, d, settings=SMALL, say=lambda s: None))
    return out


@pytest.mark.parametrize("name", list(FILES))
def test_adopt_writes_the_config_and_the_report(adopted, name):
    d, res = adopted[name]
    for f in ("head.toml", "report.md", "report.json", "ik_check.csv", "figures/cone.png", "figures/time_to_gaze.png",
              "figures/margins.png", "figures/shifts.png"):
        assert (d / f).is_file() and (d / f).stat().st_size > 0, f
    doc = json.loads((d / "report.json").read_text())
    assert doc["ik"]["exact"] and doc["ik"]["all_within_limits"]
    assert doc["ik"]["max_residual_rad_ok"] <= 1e-9
    assert set(doc["closed_loop"]) == {"pinocchio", "mujoco"}
    mj = doc["closed_loop"]["mujoco"]
    assert mj["reached"] == mj["runs"] and mj["max_final_error_deg"] < 0.01  # the servos reach every shift
    assert "head.toml" not in str(Path(doc["robot_file"]).parent)  # the file as given


@pytest.mark.parametrize("name", list(FILES))
def test_the_config_gives_the_same_head(adopted, name):
    d, _ = adopted[name]
    f = FILES[name]
    direct = (load_urdf if f.suffix == ".urdf" else load_mjcf)(f, eye="right").head
    again, cfg = load_robot_config(d / "head.toml")
    assert not Path(cfg.file).is_absolute()  # relative to the config's folder
    assert fk_max_difference(direct, again.head, n=30, seed=7) <= 1e-12
    assert again.head.joint_names == direct.joint_names


def test_report_numbers_agree_with_a_recomputation(adopted):
    """ik_check.csv's gaze errors recomputed from the config's head by its FK (the camera's axis to
    the target), the JSON's maximum among them, and the cone's counts by solving again."""
    d, res = adopted["pr2"]
    head = load_robot_config(d / "head.toml")[0].head
    rows = list(csv.DictReader((d / "ik_check.csv").open()))
    names = head.joint_names
    T = np.array([[float(r[k]) for k in "xyz"] for r in rows])
    q = np.array([[float(r[f"{n}_rad"]) for n in names] for r in rows])
    again = ik_residuals(head, T, q)
    np.testing.assert_allclose(again, [float(r["gaze_error_rad"]) for r in rows], atol=1e-15)
    on = np.array([r["status"] in ("ok", "neck_limited") for r in rows])
    doc = json.loads((d / "report.json").read_text())
    assert math.isclose(doc["ik"]["max_residual_rad_ok"], float(np.max(again[on])), rel_tol=1e-12)
    assert doc["ik"]["counts"]["ok"] == int(np.sum([r["status"] == "ok" for r in rows]))
    # independent of gazectl's gaze_ray: the optical frame's +z by the head's FK frames
    fk = head.fk(q[0])
    z, o = fk["camera"][:3, 2], fk["camera"][:3, 3]
    v = T[0] - o
    assert math.acos(min(1.0, z @ v / np.linalg.norm(v))) <= 1e-6 or rows[0]["status"] not in ("ok", "neck_limited")
    lo = np.array([head.joint(i)["lower"] for i in range(2)])
    hi = np.array([head.joint(i)["upper"] for i in range(2)])
    assert np.all(q >= lo - 1e-12) and np.all(q <= hi + 1e-12)


def test_edits_to_the_config_take_effect(adopted, tmp_path):
    d, _ = adopted["icub"]
    text = (d / "head.toml").read_text()
    base = load_robot_config(d / "head.toml")[0].head
    # a limit override on the file's joint name, and a joint held away from zero
    edited = text.replace("[controller]", "[limits.neck_yaw]\nlower = -0.5\nupper = 0.4\neffort = 12.0\n\n[controller]")
    assert "torso_yaw = 0.0" in edited
    edited = edited.replace("torso_yaw = 0.0", "torso_yaw = 0.3")
    p = d / "edited.toml"
    p.write_text(edited)
    loaded, cfg = load_robot_config(p)
    h = loaded.head
    j = h.joint(2)
    assert (j["lower"], j["upper"], j["effort_limit"]) == (-0.5, 0.4, 12.0)
    assert loaded.recognition.held["torso_yaw"] == 0.3
    # the held torso yaw turns the head in the base frame
    assert fk_max_difference(base, h, n=5) > 1e-3
    r = h.solve([-1.0, 0.0, 0.5])
    assert r.q[2] >= -0.5 - 1e-12 and r.q[2] <= 0.4 + 1e-12
    bad = text.replace("[controller]", "[limits.no_such_joint]\nlower = 0.0\n\n[controller]")
    (d / "bad.toml").write_text(bad)
    with pytest.raises(ValueError, match="no_such_joint"):
        load_robot_config(d / "bad.toml")


def test_simulate_ik_and_info_take_the_config(adopted, tmp_path, capsys):
    for name in ("pr2", "icub"):
        d, _ = adopted[name]
        assert main(["simulate", "paper-step", "--model", str(d / "head.toml"), "--duration", "0.5", "--no-figures",
                     "--out", str(tmp_path / f"sim-{name}")]) == 0
        assert (tmp_path / f"sim-{name}" / "metrics.json").is_file()
    d, _ = adopted["pr2"]
    assert main(["ik", "2,0.3,1", "--model", str(d / "head.toml")]) == 0
    out = capsys.readouterr().out
    assert "head_pan_joint_rad" in out and ",ok," in out
    assert main(["info", "--model", str(d / "head.toml")]) == 0
    assert "high_def_optical_frame" in capsys.readouterr().out


def test_the_cli_runs_and_refuses(tmp_path, capsys):
    out = tmp_path / "op3"
    assert main(["adopt", str(FILES["op3"]), "--out", str(out), "--targets", "50", "--plants", "mujoco",
                 "--no-figures"]) == 0
    assert "structure: pan_tilt" in capsys.readouterr().out
    assert (out / "head.toml").is_file() and (out / "report.md").is_file()
    # --out not empty: refused unless --force
    assert main(["adopt", str(FILES["op3"]), "--out", str(out), "--targets", "10", "--no-figures"]) == 2
    assert "--force" in capsys.readouterr().err
    assert main(["adopt", str(FILES["op3"]), "--out", str(out), "--targets", "10", "--plants", "mujoco",
                 "--no-figures", "--force"]) == 0
    # a file that does not load: the loader's message and what to try
    bad = tmp_path / "broken.urdf"
    bad.write_text("<robot name='x'><link name='a'/></robot>")
    assert main(["adopt", str(bad), "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err
    assert "does not load as a head" in err and "gazectl info" in err and "neck_joints" in err
    assert not (tmp_path / "b").exists()
    assert main(["adopt", str(tmp_path / "missing.urdf"), "--out", str(tmp_path / "c")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_the_pan_tilt_mujoco_plant_is_the_pinocchio_plant():
    """PanTiltMujocoPlant in torque mode under the same controller follows the Pinocchio plant
    (the same links, inertias, gravity) to 1e-9 rad; its FK is the head's."""
    from gazectl.control import ControllerConfig
    from gazectl.sim import SimConfig, simulate
    from gazectl.sim.mujoco_pan_tilt import PanTiltMujocoPlant

    head = load_urdf(FILES["pr2"]).head
    p = PanTiltMujocoPlant(head, "torque")
    q = np.array([0.3, 0.2])
    p.reset(q)
    T = head.fk(q)["tilt"]
    np.testing.assert_allclose(p.data.xpos[2], T[:3, 3], atol=1e-12)
    np.testing.assert_allclose(p.data.xmat[2].reshape(3, 3), T[:3, :3], atol=1e-12)
    tgt = [2.0, 0.6, 1.4]
    a = simulate(head, tgt, ControllerConfig.tuned(), SimConfig(duration=0.5))
    b = simulate(head, tgt, ControllerConfig.tuned(), SimConfig(duration=0.5), plant=PanTiltMujocoPlant(head, "torque"))
    assert np.max(np.abs(a.q - b.q)) < 1e-9
