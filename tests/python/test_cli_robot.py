"""The command line on robot description files: ``gazectl info FILE.urdf`` and
``gazectl ik --model FILE.urdf`` (pan-tilt and eye heads), against the Python API."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

import gazectl
from gazectl.cli import main

DATA = Path(__file__).resolve().parent.parent / "data" / "robots"


def test_info_urdf(capsys):
    assert main(["info", str(DATA / "pr2" / "pr2.urdf")]) == 0
    out = capsys.readouterr().out
    assert "structure: pan_tilt" in out and "head_pan_joint, head_tilt_joint" in out
    assert "optical axis perpendicular to the tilt axis" in out and "distance between the pan and tilt axes: 68 mm" in out
    assert main(["info", str(DATA / "icub_visuomanip" / "icub_visuomanip.urdf")]) == 0
    out = capsys.readouterr().out
    assert "structure: head" in out and "neck roll and yaw axes intersect" in out and "camera origin at the eye centre" in out


def test_ik_pan_tilt_csv_and_json(tmp_path):
    path = DATA / "tiago" / "tiago.urdf"
    out = tmp_path / "ik.csv"
    assert main(["ik", "2.0,0.3,1.0", "1.0,-0.5,0.8", "--model", str(path), "--out", str(out)]) == 0
    rows = list(csv.DictReader(out.open()))
    head = gazectl.from_urdf(path)
    for row, t in zip(rows, ([2.0, 0.3, 1.0], [1.0, -0.5, 0.8])):
        r = head.solve(t)
        assert row["status"] == r.status.label
        np.testing.assert_allclose([float(row["head_1_joint_rad"]), float(row["head_2_joint_rad"])], r.q, atol=1e-11)
    js = tmp_path / "ik.json"
    assert main(["ik", "2.0,0.3,1.0", "--model", str(path), "--degrees", "--out", str(js)]) == 0
    doc = json.loads(js.read_text())
    assert doc["joints"] == ["head_1_joint", "head_2_joint"] and doc["units"]["angle"] == "deg"


def test_ik_eye_head_from_urdf(tmp_path):
    path = DATA / "icub_visuomanip" / "icub_visuomanip.urdf"
    out = tmp_path / "ik.csv"
    assert main(["ik", "-0.8,0.1,0.45", "--model", str(path), "--out", str(out)]) == 0
    row = next(csv.DictReader(out.open()))
    head = gazectl.from_urdf(path, eye="right")
    r = head.solve([-0.8, 0.1, 0.45])
    # the CSV's columns carry the file's joint names (gazectl's roles are their aliases)
    assert head.joint_names == ("neck_pitch", "neck_roll", "neck_yaw", "eyes_tilt", "r_eye_pan_joint")
    np.testing.assert_allclose([float(row[f"{n}_rad"]) for n in head.joint_names], r.q, atol=1e-11)


def test_robot_file_errors(tmp_path, capsys):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot")
    assert main(["info", str(bad)]) == 2
    assert "does not parse" in capsys.readouterr().err
    assert main(["ik", "1,0,1", "--model", str(DATA / "pr2" / "pr2.urdf"), "--neck", "1,2,3"]) == 2
    assert "'pan,tilt'" in capsys.readouterr().err
