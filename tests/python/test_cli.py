"""The ``gazectl`` command line: ik (CSV/JSON out, arguments/CSV/.npy in), info, and its errors."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

import gazectl
from gazectl.cli import main


def test_ik_arguments_to_csv(tmp_path, capsys):
    out = tmp_path / "ik.csv"
    assert main(["ik", "-0.8,0.1,0.45", "-1.2,-0.5,0.2", "--target", "nan,0,0", "--out", str(out)]) == 0
    rows = list(csv.DictReader(out.open()))
    assert [r["status"] for r in rows] == ["ok", "ok", "invalid_input"]
    m = gazectl.icub()
    r = m.solve([-0.8, 0.1, 0.45])
    np.testing.assert_allclose([float(rows[0][f"{n}_rad"]) for n in gazectl.JOINT_NAMES], r.q, atol=1e-11)
    assert float(rows[0]["gaze_error_rad"]) < 1e-9
    assert "wrote" in capsys.readouterr().out


def test_ik_files_and_json(tmp_path):
    T = np.array([[-1.0, 0.0, 0.4], [-0.5, 0.3, 0.5], [0.5, 0.0, 0.35]])
    npy = tmp_path / "t.npy"
    np.save(npy, T)
    csv_in = tmp_path / "t.csv"
    csv_in.write_text("x,y,z\n-1.0,0.0,0.4\n# a comment\n-0.5,0.3,0.5\n")
    out = tmp_path / "ik.json"
    assert main(["ik", "--targets", str(npy), "--model", "paper", "--degrees", "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["model"] == "paper" and doc["units"]["angle"] == "deg" and len(doc["results"]) == 3
    assert doc["results"][2]["status"] == "gaze_unreachable"  # behind the head
    assert "neck_yaw" in doc["results"][2]["limited"]
    q = gazectl.paper_head().solve(T[0]).q
    np.testing.assert_allclose([doc["results"][0][f"{n}_deg"] for n in gazectl.JOINT_NAMES], np.degrees(q), atol=1e-9)
    out2 = tmp_path / "ik2.csv"
    assert main(["ik", "--targets", str(csv_in), "--rule", "fixed_roll", "--roll", "0.1", "--out", str(out2)]) == 0
    rows = list(csv.DictReader(out2.open()))
    assert len(rows) == 2 and all(math.isclose(float(r["neck_roll_rad"]), 0.1) for r in rows)


def test_ik_measured_neck(capsys):
    assert main(["ik", "-1,0.2,0.4", "--neck", "0.1,0,0.2"]) == 0
    rows = list(csv.DictReader(capsys.readouterr().out.splitlines()))
    m = gazectl.icub()
    r = m.solve([-1, 0.2, 0.4], neck=[0.1, 0, 0.2])
    np.testing.assert_allclose(float(rows[0]["eye_pan_rad"]), r.q[4], atol=1e-11)


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["ik", "--target", "1,2"], "target must be three numbers"),
        (["ik"], "no targets"),
        (["ik", "--targets", "missing.csv"], "does not exist"),
        (["ik", "-1,0,0.4", "--rule", "fixed_roll", "--roll", "3"], "roll must lie within the neck roll limits"),
        (["ik", "-1,0,0.4", "--passes", "0"], "passes must be in [1, 16]"),
        (["ik", "-1,0,0.4", "--model", "robot.yaml"], "--model must be 'icub', 'paper' or a .json/.toml DH file"),
        (["ik", "-1,0,0.4", "--format", "xml"], None),
    ],
)
def test_ik_errors(argv, needle, capsys):
    if needle is None:  # argparse rejects the choice itself
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 2
        return
    assert main(argv) == 2
    assert needle in capsys.readouterr().err


def test_ik_bad_npy(tmp_path, capsys):
    p = tmp_path / "bad.npy"
    np.save(p, np.zeros((4, 2)))
    assert main(["ik", "--targets", str(p)]) == 2
    assert "must be an (N, 3) array" in capsys.readouterr().err


def test_info(capsys):
    assert main(["info", "--eye", "left"]) == 0
    out = capsys.readouterr().out
    assert "icub" in out and "(estimate)" in out and "eye_pan" in out


def test_simulate_torso_scenario(tmp_path, capsys):
    """A moving-torso scenario runs from the CLI, with and without compensation."""
    import json as _json

    out_on, out_off = tmp_path / "on", tmp_path / "off"
    args = ["simulate", "torso-sway-yaw", "--profile", "tuned", "--duration", "1.0", "--no-figures"]
    assert main(args + ["--out", str(out_on)]) == 0
    assert main(args + ["--out", str(out_off), "--no-compensation"]) == 0
    on = _json.loads((out_on / "metrics.json").read_text())
    off = _json.loads((out_off / "metrics.json").read_text())
    assert on["config"]["compensate"] is True and off["config"]["compensate"] is False
    assert main(["simulate", "paper-step", "--no-compensation", "--duration", "0.1", "--no-figures",
                 "--out", str(tmp_path / "x")]) == 2
    assert "moving-torso scenarios only" in capsys.readouterr().err
