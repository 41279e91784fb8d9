"""The robot's own shapes in ``gazectl view`` (gazectl.view.robot, robot_mjcf) without a browser: the
drawn robot follows the controller's joints (the camera of the drawing, posed by yourdfpy's or
MuJoCo's forward kinematics of the file itself, is where the head model puts its eye, at random
joint angles), what is drawn how (meshes found, missing meshes named, simple shapes), pan-tilt heads
in the live loop, the page's controller settings, bad input. The page: test_view_browser.py."""

from __future__ import annotations

import socket
from pathlib import Path

import numpy as np
import pytest

import gazectl
import gazectl.cli
from gazectl.descriptions.read import load_robot_config, load_robot_file
from gazectl.heads.base import angle_between

pytest.importorskip("viser", reason="the view extra (viser) is not installed")
pytest.importorskip("yourdfpy", reason="the view extra (viser[urdf]: yourdfpy) is not installed")

from gazectl.view import LiveLoop  # noqa: E402
from gazectl.view.robot import Drawing, UrdfRobot, joint_map, resolve_mesh  # noqa: E402

ROBOTS = Path(__file__).resolve().parents[1] / "data" / "robots"
PR2 = ROBOTS / "pr2" / "pr2.urdf"
TIAGO = ROBOTS / "tiago" / "tiago.urdf"
ICUB = ROBOTS / "icub_visuomanip" / "icub_visuomanip.urdf"
OP3 = ROBOTS / "robotis_op3" / "op3_head.xml"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def server():
    import viser

    s = viser.ViserServer(host="127.0.0.1", port=_free_port(), verbose=False)
    yield s
    s.stop()


def _robot(server, path: Path, eye: str = "right"):
    loaded = load_robot_file(str(path), eye)
    if path.suffix == ".urdf":
        return loaded, UrdfRobot(server, path, loaded.recognition, root=f"/robot_{path.stem}_{eye}")
    from gazectl.view.robot_mjcf import MjcfRobot

    return loaded, MjcfRobot(server, path, loaded.recognition, root=f"/robot_{path.stem}_{eye}")


def _eye_frame(head) -> str:
    return {"pan_tilt": "camera", "stereo": "eye_right"}.get(head.shape.name, "eye")


def _optical_axis_in_file_frame(path: Path, loaded) -> np.ndarray:
    """The camera's optical axis in the file's camera frame (ROS optical +z, MuJoCo camera -z)."""
    text = loaded.recognition.optical_axes[0]
    sign = -1.0 if ": -" in text else 1.0
    axis = text.split(": ")[1][1]
    return sign * np.eye(3)["xyz".index(axis)]


@pytest.mark.parametrize("path, eye", [(PR2, "right"), (TIAGO, "right"), (ICUB, "right"), (ICUB, "left"), (OP3, "right")])
def test_the_drawn_robot_follows_the_controllers_joints(server, path, eye, cases_scale):
    """At random joint angles within the limits, the drawn robot's camera frame (the file's own
    FK, with the file's joint names from the recognition and the other joints held) is the head
    model's eye: the same point within 1e-9 m, the same optical axis within 1e-9 rad."""
    loaded, robot = _robot(server, path, eye)
    head = loaded.head
    rng = np.random.default_rng(4)
    lo, hi = np.asarray(head.lower), np.asarray(head.upper)
    cam = loaded.recognition.camera_frames[0]
    axis_file = _optical_axis_in_file_frame(path, loaded)
    for _ in range(max(3, int(10 * cases_scale))):
        q = rng.uniform(lo, hi)
        robot.update(q)
        T_file = robot.frame(cam)
        T_head = head.fk(q)[_eye_frame(head)]
        np.testing.assert_allclose(T_file[:3, 3], T_head[:3, 3], atol=1e-9, rtol=0)
        a_file = T_file[:3, :3] @ axis_file
        a_head = T_head[:3, :3] @ (np.asarray(head.optical_axis) if head.shape.name == "pan_tilt" else np.eye(3)[2])
        assert angle_between(a_file, a_head) < 1e-9


def test_joint_map_is_the_recognition():
    loaded = load_robot_file(str(PR2), "right")
    joints, held = joint_map(loaded.recognition)
    assert joints == ("head_pan_joint", "head_tilt_joint") == tuple(loaded.head.joint_names)
    assert "torso_lift_joint" in held and "head_pan_joint" not in held


def test_missing_meshes_are_named_and_drawn_as_simple_shapes(server):
    """PR2's meshes (package://example-robot-data/...) are not shipped with the file: each link
    whose visuals are missing is drawn as a simple shape, and the drawing names what is missing."""
    loaded, robot = _robot(server, PR2)
    d = robot.drawing
    urdf = robot.urdf
    with_visuals = [n for n, link in urdf.link_map.items() if link.visuals]
    found = [n for n in with_visuals if n not in d.simple_links]
    for n in found:  # a link not drawn as a simple shape has a mesh that was found, or a primitive
        assert any(v.geometry.mesh is None or v.geometry.mesh.filename not in d.missing
                   for v in urdf.link_map[n].visuals)
    for n in d.simple_links:
        assert all(v.geometry.mesh is not None and v.geometry.mesh.filename in d.missing
                   for v in urdf.link_map[n].visuals)
    if d.missing:
        assert "head_tilt_link" in d.simple_links or d.meshes > 0
        assert "mesh files not found" in d.describe() and d.missing[0] in d.describe()
    assert d.meshes + len(d.simple_links) > 0


def test_icub_meshes_come_from_the_icub_models_package(server):
    """The iCub file's package://iCub/... meshes are found in the icub-models package's share
    folder (a test dependency): the head link is drawn with its own mesh."""
    pytest.importorskip("icub_models", reason="icub-models (the test extra) is not installed")
    loaded, robot = _robot(server, ICUB)
    head_mesh = robot.urdf.link_map["head"].visuals[0].geometry.mesh.filename
    assert resolve_mesh(head_mesh, ICUB) is not None
    assert "head" not in robot.drawing.simple_links
    assert robot.drawing.meshes >= 30
    from gazectl.view.robot import bounds_of

    centre, radius = bounds_of(robot.head_points())  # the head's mesh, around the head centre
    assert np.linalg.norm(centre - loaded.head.fk(np.zeros(5))["head_center"][:3, 3]) < 0.1
    assert 0.05 < radius < 0.3


def test_a_file_without_geoms_is_drawn_as_simple_shapes(server):
    _, robot = _robot(server, OP3)
    assert robot.drawing.meshes == robot.drawing.primitives == 0
    assert set(robot.drawing.simple_links) == {"body_link", "head_pan_link", "head_tilt_link"}
    assert "no geoms" in robot.drawing.describe()


def test_mjcf_geoms_are_drawn(server, tmp_path):
    """gazectl's own MJCF export of iCub's head: its geoms are drawn, none as simple shapes."""
    path = tmp_path / "icub.xml"
    assert gazectl.cli.main(["export", "mjcf", "--model", "icub", "--out", str(path)]) == 0
    loaded, robot = _robot(server, path)
    assert robot.drawing.primitives + robot.drawing.meshes > 0 and robot.drawing.simple_links == []
    q = np.array([0.2, -0.1, 0.3, -0.2, 0.25])
    robot.update(q)
    cam = loaded.recognition.camera_frames[0]
    np.testing.assert_allclose(robot.frame(cam)[:3, 3], loaded.head.fk(q)["eye"][:3, 3], atol=1e-9)


def test_a_mesh_that_cannot_be_read_is_said_not_fatal(server, tmp_path):
    """A URDF whose mesh file exists but holds no triangles: that link is drawn as a simple shape
    and the drawing names the file."""
    text = PR2.read_text().replace("package://example-robot-data/robots/pr2_description/meshes/head_v0/head_pan.stl",
                                   "broken.stl")
    assert "broken.stl" in text
    (tmp_path / "broken.stl").write_bytes(b"solid x\nfacet normal nonsense\n")
    path = tmp_path / "pr2.urdf"
    path.write_text(text)
    _, robot = _robot(server, path)
    d = robot.drawing
    assert isinstance(d, Drawing)
    assert "head_pan_link" in d.simple_links and d.meshes == 0
    assert len(d.unreadable) == 1 and d.unreadable[0].startswith("broken.stl: ")
    assert "broken.stl" not in d.missing and "1 mesh files not readable (e.g. broken.stl" in d.describe()


def test_head_config_from_adopt_is_drawn(server, tmp_path):
    """A head config (what gazectl adopt writes) draws its robot file with its choices."""
    from gazectl.descriptions.robot_config import config_from_loaded

    loaded = load_robot_file(str(TIAGO), "right")
    cfg = config_from_loaded(loaded, TIAGO, tmp_path)
    toml = cfg.write(tmp_path / "head.toml")
    loaded2, cfg2 = load_robot_config(toml)
    robot = UrdfRobot(server, cfg2.path, loaded2.recognition, root="/robot_config")
    q = np.array([0.3, -0.2])
    robot.update(q)
    np.testing.assert_allclose(robot.frame(loaded2.recognition.camera_frames[0])[:3, 3],
                               loaded2.head.fk(q)["camera"][:3, 3], atol=1e-9)


def test_live_loop_runs_a_pan_tilt_head():
    """A pan-tilt head (PR2) in the live loop: the gaze error falls below 0.5 deg on a new target."""
    head = load_robot_file(str(PR2), "right").head
    live = LiveLoop(head, "tuned", chunk=0.05)
    o = head.fk(np.zeros(2))["camera"][:3, 3]
    live.set_target(o + np.array([1.0, 0.4, -0.3]))
    for _ in range(30):
        s = live.step()
    assert np.degrees(np.nanmax(s.gaze_errors)) < 0.5
    assert np.abs(s.q).max() > 0.1


def test_controller_settings_from_the_page():
    live = LiveLoop(gazectl.icub(), "tuned", chunk=0.02)
    live.set_controller("tuned", law="ctpd", neck_lambda=4.0)
    live.step()
    assert live.config.law == "ctpd" and live.config.neck_lambda == 4.0 and live.config.eye_k == 1350.0
    live.set_profile("paper")
    live.step()
    assert live.config.law == "smc" and live.config.neck_lambda == 3.5
    with pytest.raises(ValueError, match="neck_lambda"):
        live.set_controller("paper", neck_lambda=-1.0)
    with pytest.raises(ValueError, match="unknown controller settings"):
        live.set_controller("paper", bogus=1.0)
    with pytest.raises(ValueError, match="law"):
        live.set_controller("paper", law="nonsense")
    live.step()
    assert live.config.neck_lambda == 3.5  # a refused setting changes nothing


@pytest.mark.parametrize("content, says", [("<robot><link", "does not parse"), (None, "does not exist")])
def test_bad_robot_files_are_clear_errors(tmp_path, capsys, content, says):
    path = tmp_path / "robot.urdf"
    if content is not None:
        path.write_text(content)
    assert gazectl.cli.main(["view", "--model", str(path), "--port", str(_free_port()), "--duration", "1"]) == 2
    assert says in capsys.readouterr().err


def test_stereo_needs_a_file_with_two_eyes(capsys):
    assert gazectl.cli.main(["view", "--model", str(PR2), "--stereo", "--port", str(_free_port()), "--duration", "1"]) == 2
    assert "not a head with two eyes" in capsys.readouterr().err
