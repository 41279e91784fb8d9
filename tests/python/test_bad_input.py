"""Bad input: a documented status, or an error that names the field (TypeError for a wrong type,
ValueError for a wrong value); never NaN out."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import gazectl
from gazectl import Status


@pytest.fixture(scope="module")
def m():
    return gazectl.icub()


def _finite(r: gazectl.GazeResult, m) -> bool:
    return (
        bool(np.all(np.isfinite(r.q)))
        and bool(np.all(r.q >= m.lower) and np.all(r.q <= m.upper))
        and all(math.isfinite(v) for v in (r.gaze_error, r.face_error, r.side_tilt))
    )


@pytest.mark.parametrize("t", [[math.nan, 0, 0], [0, math.inf, 0.3], [-1, 0, -math.inf]])
def test_non_finite_target(m, t):
    r = m.solve(t)
    assert r.status is Status.INVALID_INPUT and _finite(r, m)
    assert r.gaze_error == gazectl.UNDEFINED_ERROR


def test_non_finite_neck(m):
    r = m.solve([-1, 0, 0.35], neck=[0.0, math.nan, 0.0])
    assert r.status is Status.INVALID_INPUT and _finite(r, m)


def test_too_close(m):
    f = m.fk(np.zeros(5))
    for t in (f["eye"][:3, 3], f["head_center"][:3, 3], f["head_center"][:3, 3] + [-0.01, 0.01, 0.0]):
        r = m.solve(t)
        assert r.status is Status.TARGET_TOO_CLOSE and _finite(r, m)
    # Inside the r_f radius of the neck (around the roll/yaw intersection).
    O = gazectl._core.HeadModel.neck_pivot(m._core)
    r = m.solve(O + [-0.02, 0.0, 0.03])
    assert r.status is Status.TARGET_TOO_CLOSE and _finite(r, m)


def test_behind_the_head(m):
    hc = m.fk(np.zeros(5))["head_center"][:3, 3]
    r = m.solve(hc + [1.0, 0.05, 0.0])  # iCub's forward is -x
    assert r.status is Status.GAZE_UNREACHABLE and _finite(r, m)
    assert "neck_yaw" in r.limited and r.gaze_error > 1.0


@pytest.mark.parametrize(
    "kwargs, needle",
    [
        (dict(target=[1, 2]), "target must have shape (3,)"),
        (dict(target=[-1, 0, 0.3], neck=[0, 0]), "neck must have shape (3,)"),
        (dict(target=[-1, 0, 0.3], rule="sideways"), "rule must be one of"),
        (dict(target=[-1, 0, 0.3], rule="fixed_roll", roll=2.0), "roll must lie within the neck roll limits"),
        (dict(target=[-1, 0, 0.3], rule="fixed_roll", roll=math.nan), "roll must lie within"),
        (dict(target=[-1, 0, 0.3], passes=0), "passes must be in [1, 16]"),
    ],
)
def test_value_errors(m, kwargs, needle):
    with pytest.raises(ValueError) as e:
        m.solve(**kwargs)
    assert needle in str(e.value)


@pytest.mark.parametrize(
    "call, needle",
    [
        (lambda m: m.solve("abc"), "target must be 3 numbers"),
        (lambda m: m.solve(None), "target must be 3 numbers"),
        (lambda m: m.solve([-1, "x", 0.3]), "target must be 3 numbers"),
        (lambda m: m.solve([-1, 0, 0.3], neck={"pitch": 0}), "neck must be 3 numbers"),
        (lambda m: m.solve([-1, 0, 0.3], rule=1), "rule must be a str or NeckRule"),
        (lambda m: m.solve([-1, 0, 0.3], rule="fixed_roll", roll="0.1"), "roll must be a number"),
        (lambda m: m.solve([-1, 0, 0.3], passes=2.5), "passes must be an integer"),
        (lambda m: m.solve([-1, 0, 0.3], up="z"), "up must be 3 numbers"),
        (lambda m: m.solve_direction("up"), "direction must be 3 numbers"),
        (lambda m: m.solve_batch("abc"), "targets must be an (N, 3) array"),
        (lambda m: m.solve_batch(np.zeros((4, 3)), threads=1.5), "threads must be an integer"),
        (lambda m: m.solve_direction_batch(np.zeros((4, 3)), threads="2"), "threads must be an integer"),
        (lambda m: m.joint(1.5), "joint must be an int"),
        (lambda m: gazectl.icub(1), "eye must be 'right' or 'left' (a str)"),
        (lambda m: gazectl.paper_head(None), "eye must be 'right' or 'left' (a str)"),
        (lambda m: gazectl.from_dh("rows"), "rows must be a (5, 6) array"),
        (lambda m: gazectl.from_dh(np.zeros((5, 6)), name=3), "name must be a str"),
        (lambda m: gazectl.HeadModel(object()), "HeadModel wraps a core model"),
        (lambda m: gazectl.StereoHead(m._core), "StereoHead wraps a core stereo head"),
        (lambda m: gazectl.icub_stereo().solve([1, 2, "x"]), "target must be 3 numbers"),
        (lambda m: gazectl.icub_stereo().solve_batch(np.zeros((5, 3)), threads=None), "threads must be an integer"),
    ],
)
def test_type_errors(m, call, needle):
    """A wrong type raises TypeError naming the argument (a wrong value: ValueError, above)."""
    with pytest.raises(TypeError) as e:
        call(m)
    assert needle in str(e.value)


@pytest.mark.parametrize(
    "call, needle",
    [
        (lambda m: m.joint("elbow"), "joint must be 0..4 or one of"),
        (lambda m: m.joint(7), "joint index must be 0..4"),
        (lambda m: m.solve_direction([0, 0]), "direction must have shape (3,)"),
        (lambda m: m.solve_direction_batch(np.zeros((4, 2))), "directions must have shape (N, 3)"),
        (lambda m: gazectl.icub_stereo().solve_batch(np.zeros((5, 3)), threads=-2), "threads must be an integer >= 0"),
        (lambda m: gazectl.icub_stereo().solve_direction([1, 0, 0], rule="sideways"), "rule must be one of"),
        (lambda m: gazectl.from_dh(np.zeros((5, 6)), fixed_rows=np.zeros(5)), "fixed_rows must have shape (k, 4)"),
    ],
)
def test_more_value_errors(m, call, needle):
    with pytest.raises(ValueError) as e:
        call(m)
    assert needle in str(e.value)


def test_models_are_finalised():
    """Every factory returns a model ready for the IK: the core's from_dh included (it used to
    return one whose IK geometry was uninitialised), so its IK equals the built-in head's."""
    from gazectl import _core

    m = gazectl.icub()
    t = np.ascontiguousarray
    hp = math.pi / 2
    rows = np.array([[0.0095, 0, hp, hp, math.radians(-40), math.radians(30)],
                     [0, 0, -hp, -hp, math.radians(-70), math.radians(60)],
                     [-0.0509, 0.08205, -hp, hp, math.radians(-55), math.radians(55)],
                     [0, 0.034, -hp, 0, math.radians(-35), math.radians(15)],
                     [0, 0, hp, -hp, math.radians(-50), math.radians(50)]])
    H0 = np.array([[0, -1, 0, 0], [0, 0, -1, 0], [1, 0, 0, 0], [0, 0, 0, 1]], dtype=float)
    F = np.array([[0.032, 0, hp, 0], [0, -0.0055, hp, -hp], [0, -0.2233, -hp, -hp]])
    core = _core.from_dh(t(H0), t(F), np.zeros(3), t(rows), "dh")
    assert core.finalized
    q, status, _, ge, _, _ = _core.solve(core, np.array([-1.0, 0.2, 0.4]))
    assert status == Status.OK and ge <= 1e-9
    assert np.allclose(q, m.solve([-1.0, 0.2, 0.4]).q, atol=1e-12, rtol=0)
    for model in (m, gazectl.paper_head(), gazectl.icub("left"), gazectl.with_changes(m, head_radius=0.05)):
        assert model._core.finalized
    assert gazectl.icub_stereo()._core.finalized


def test_batch_shapes(m):
    with pytest.raises(ValueError, match=r"targets must have shape \(N, 3\)"):
        m.solve_batch(np.zeros((4, 2)))
    with pytest.raises(ValueError, match=r"neck must have shape \(3,\) or \(4, 3\)"):
        m.solve_batch(np.zeros((4, 3)), neck=np.zeros((3, 3)))
    with pytest.raises(ValueError, match="threads must be an integer >= 0"):
        m.solve_batch(np.zeros((4, 3)), threads=-1)
    with pytest.raises(TypeError, match="threads must be an integer >= 0"):
        m.solve_batch(np.zeros((4, 3)), threads=True)
    T = np.full((10, 3), math.nan)
    res = m.solve_batch(T)
    assert np.all(res.status == Status.INVALID_INPUT) and np.all(np.isfinite(res.q))


def _icub_rows_deg():
    hp = 90.0
    return [
        dict(a=0.0095, d=0.0, alpha=hp, offset=hp, lower=-40, upper=30),
        dict(a=0.0, d=0.0, alpha=-hp, offset=-hp, lower=-70, upper=60),
        dict(a=-0.0509, d=0.08205, alpha=-hp, offset=hp, lower=-55, upper=55),
        dict(a=0.0, d=0.034, alpha=-hp, offset=0.0, lower=-35, upper=15),
        dict(a=0.0, d=0.0, alpha=hp, offset=-hp, lower=-50, upper=50),
    ]


def _icub_file_dict():
    return dict(
        name="icub-from-file",
        angle_unit="deg",
        H0=[[0, -1, 0, 0], [0, 0, -1, 0], [1, 0, 0, 0], [0, 0, 0, 1]],
        fixed_rows=[
            dict(a=0.032, d=0.0, alpha=90, offset=0),
            dict(a=0.0, d=-0.0055, alpha=90, offset=-90),
            dict(a=0.0, d=-0.2233, alpha=-90, offset=-90),
        ],
        rows=_icub_rows_deg(),
    )


def test_model_file_roundtrip(tmp_path):
    """A DH file gives the same kinematics as the built-in iCub."""
    p = tmp_path / "icub.json"
    p.write_text(json.dumps(_icub_file_dict()))
    mf, mi = gazectl.load_model(p), gazectl.icub()
    q = np.radians([5, -10, 20, -3, 8])
    for k in ("eye", "head_center"):
        np.testing.assert_allclose(mf.fk(q)[k], mi.fk(q)[k], atol=1e-15)
    np.testing.assert_allclose(mf.solve([-1, 0.2, 0.4]).q, mi.solve([-1, 0.2, 0.4]).q, atol=1e-14)
    toml = tmp_path / "icub.toml"
    lines = ['name = "t"', 'angle_unit = "deg"', "H0 = " + json.dumps(_icub_file_dict()["H0"])]
    for r in _icub_file_dict()["fixed_rows"]:
        lines.append("[[fixed_rows]]\n" + "\n".join(f"{k} = {v}" for k, v in r.items()))
    for r in _icub_rows_deg():
        lines.append("[[rows]]\n" + "\n".join(f"{k} = {v}" for k, v in r.items()))
    toml.write_text("\n".join(lines) + "\n")
    np.testing.assert_allclose(gazectl.load_model(toml).fk(q)["eye"], mi.fk(q)["eye"], atol=1e-15)


@pytest.mark.parametrize(
    "mutate, needle",
    [
        (lambda d: d["rows"][1].update(lower=60, upper=-70), "rows[1] (neck_roll): lower limit must be below upper"),
        (lambda d: d["rows"][2].update(d="x"), "rows[2] (neck_yaw).d must be a finite number"),
        (lambda d: d["rows"][0].pop("alpha"), "rows[0] (neck_pitch): missing ['alpha']"),
        (lambda d: d["rows"].pop(), "rows must be a list of 5 DH rows"),
        (lambda d: d.update(angle_unit="grad"), "angle_unit must be 'rad' or 'deg'"),
        (lambda d: d.update(colour="red"), "unknown keys ['colour']"),
        (lambda d: d["rows"][1].update(a=0.01), "roll and yaw axes to intersect"),
        (lambda d: d.update(H0=[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 2, 0], [0, 0, 0, 1]]), "H0.R: must be a rotation"),
        (lambda d: d["rows"][4].update(lower=-100, upper=100), "eye pan limits must lie within (-pi/2, pi/2)"),
    ],
)
def test_malformed_model_file(tmp_path, mutate, needle):
    d = _icub_file_dict()
    mutate(d)
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(d))
    with pytest.raises(ValueError) as e:
        gazectl.load_model(p)
    assert needle in str(e.value)


def test_unreadable_model_files(tmp_path):
    p = tmp_path / "broken.json"
    p.write_text("{ not json")
    with pytest.raises(ValueError, match="is not valid json"):
        gazectl.load_model(p)
    with pytest.raises(ValueError, match="cannot read model file"):
        gazectl.load_model(tmp_path / "missing.json")


def test_from_dh_shapes():
    with pytest.raises(ValueError, match=r"rows must have shape \(5, 6\)"):
        gazectl.from_dh(np.zeros((4, 6)))
    with pytest.raises(ValueError, match=r"H0 must have shape \(4, 4\)"):
        gazectl.from_dh(np.zeros((5, 6)), H0=np.eye(3))


def test_with_changes_validates():
    m = gazectl.icub()
    lo = m.lower.copy()
    lo[3] = 0.5
    with pytest.raises(ValueError, match=r"joints\[3\] \(eye_tilt\).lower/upper"):
        gazectl.with_changes(m, lower=lo)
    with pytest.raises(ValueError, match=r"effort_limit"):
        gazectl.with_changes(m, effort_limit=-np.ones(5))
    with pytest.raises(ValueError, match="unknown model fields"):
        gazectl.with_changes(m, colour="red")
    assert gazectl.with_changes(m, head_radius=0.05).head_radius == 0.05


def test_fk_input(m):
    with pytest.raises(ValueError, match=r"q must have shape \(5,\)"):
        m.fk([0, 0, 0])
    with pytest.raises(ValueError, match="q must be finite"):
        m.fk([0, 0, math.nan, 0, 0])
    with pytest.raises(ValueError, match="eye must be 'right' or 'left'"):
        gazectl.icub("middle")
