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


# ---- targets as users type them: on iCub "ahead" is -x, so most points start with a minus -----------

def _gazectl(*args: str):
    """The real entry point in a fresh process: the installed ``gazectl`` script next to this
    Python if there is one, else ``python -m gazectl.cli``."""
    import os
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    exe = Path(sys.executable).with_name("gazectl")
    cmd = [str(exe)] if exe.is_file() and os.environ.get("PYTHONPATH") is None else [sys.executable, "-m", "gazectl.cli"]
    assert shutil.which(cmd[0]) or Path(cmd[0]).is_file()
    return subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=120)


def _solved(stdout: str):
    rows = list(csv.DictReader(stdout.splitlines()))
    return np.array([[float(r[c]) for c in ("x", "y", "z")] for r in rows]), rows


#: (what is typed, the point meant) -- each form a user may type for a point with a minus.
NEGATIVE_FORMS = [
    ("-1.0,0.2,0.5", (-1.0, 0.2, 0.5)),
    ("-1,-0.2,0.4", (-1.0, -0.2, 0.4)),
    ("-.8,.1,.45", (-0.8, 0.1, 0.45)),
    ("-1e0,2E-1,5e-1", (-1.0, 0.2, 0.5)),
    ("-1.2;-0.5;0.2", (-1.2, -0.5, 0.2)),
    ("-0.9, 0.3, 0.35", (-0.9, 0.3, 0.35)),
    ("+1,0,0.4", (1.0, 0.0, 0.4)),
]


def test_negative_points_through_the_real_entry_point():
    """Every form, as the first argument, after an option, between options and as option values;
    the rows are the points typed, solved as HeadModel.solve solves them."""
    typed = [f for f, _ in NEGATIVE_FORMS]
    meant = np.array([p for _, p in NEGATIVE_FORMS])
    p = _gazectl("ik", typed[0], "--model", "icub", typed[1], typed[2], "--rule", "no_side_tilt", *typed[3:5],
                 "-t", typed[5], f"--target={typed[6]}")
    assert p.returncode == 0, p.stderr
    got, rows = _solved(p.stdout)
    np.testing.assert_array_equal(got, meant)
    m = gazectl.icub()
    for point, row in zip(meant, rows):
        np.testing.assert_allclose([float(row[f"{n}_rad"]) for n in gazectl.JOINT_NAMES], m.solve(point).q, atol=1e-11)


@pytest.mark.parametrize("argv", [
    ["ik", "-1.0,0.2,0.5"],
    ["ik", "--degrees", "-1.0,0.2,0.5"],
    ["ik", "-t", "-1.0,0.2,0.5"],
    ["ik", "-t=-1.0,0.2,0.5"],
    ["ik", "--target", "-1.0,0.2,0.5"],
    ["ik", "--model", "paper", "--eye", "left", "-1.0,0.2,0.5", "--degrees"],
])
def test_one_negative_point_in_any_position(argv, capsys):
    assert main(argv) == 0
    got, rows = _solved(capsys.readouterr().out)
    np.testing.assert_array_equal(got, [[-1.0, 0.2, 0.5]])
    model = gazectl.paper_head("left") if "paper" in argv else gazectl.icub()
    unit = "deg" if "--degrees" in argv else "rad"
    k = 180 / math.pi if unit == "deg" else 1.0
    np.testing.assert_allclose(float(rows[0][f"eye_pan_{unit}"]), model.solve([-1.0, 0.2, 0.5]).q[4] * k, atol=1e-9)


def test_negative_option_values(capsys):
    """Option values that start with a minus: --neck (a point), --roll (a number)."""
    assert main(["ik", "-1,0.2,0.4", "--neck", "-0.1,0,-0.2", "--rule", "fixed_roll", "--roll", "-0.05"]) == 0
    rows = list(csv.DictReader(capsys.readouterr().out.splitlines()))
    m = gazectl.icub()
    r = m.solve([-1, 0.2, 0.4], neck=[-0.1, 0, -0.2], rule="fixed_roll", roll=-0.05)
    np.testing.assert_allclose(float(rows[0]["eye_pan_rad"]), r.q[4], atol=1e-11)
    assert float(rows[0]["neck_roll_rad"]) == pytest.approx(-0.05)


def test_non_finite_points_are_points(capsys):
    assert main(["ik", "-inf,0,0.4", "-nan,0,0", "-1,0,0.4"]) == 0
    _, rows = _solved(capsys.readouterr().out)
    assert [r["status"] for r in rows] == ["invalid_input", "invalid_input", "ok"]


@pytest.mark.parametrize("argv, needle", [
    (["ik", "-1,0,abc"], "'-1,0,abc' is neither an option nor a point: a point is three numbers"),
    (["ik", "-1,0.2,0.5", "-1,,0.5"], "'-1,,0.5' is neither an option nor a point"),
    (["ik", "-1,0.2"], "target must be three numbers 'x,y,z', got '-1,0.2'"),
    (["ik", "-1,0.2,0.5,7"], "target must be three numbers 'x,y,z', got '-1,0.2,0.5,7'"),
    (["ik", "-1,0.2,0.5", "--bogus"], "unrecognized arguments: --bogus"),
    (["ik", "--neck", "-0.1,0", "-1,0,0.4"], "--neck must be three numbers"),
    (["info", "-1,0,0.4"], "'gazectl info' takes no points"),
])
def test_bad_tokens_give_a_clear_error(argv, needle):
    p = _gazectl(*argv)
    assert p.returncode == 2, (p.stdout, p.stderr)
    assert needle in p.stderr, p.stderr
    assert "Traceback" not in p.stderr


def test_no_option_looks_like_a_number():
    """The number-list rule reads '-1...' as a value; that is only safe while no option of any
    subcommand looks like a number (argparse would then read such tokens as that option)."""
    import argparse

    from gazectl.cli import NUMBER_LIST, build_parser

    parser = build_parser()
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    parsers = [parser, *(sp for s in subs for sp in s.choices.values())]
    assert len(parsers) >= 4
    for ps in parsers:
        for action in ps._actions:
            for opt in action.option_strings:
                assert not NUMBER_LIST.match(opt), opt
    for tok in ("-1.0,0.2,0.5", "-1", "-.5", "-1e-3,0,1", "-inf,0,0", "-1;2;3", "-1, 2, 3"):
        assert NUMBER_LIST.match(tok), tok
    for tok in ("-t", "--target", "-1,0,abc", "-1,,2", "-e", "--1", "-x,y,z", "-"):
        assert not NUMBER_LIST.match(tok), tok
