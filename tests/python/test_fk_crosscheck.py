"""Forward kinematics cross-checks: gazectl's FK against
(a) an independent numpy evaluation of the iKin DH table (icub-head.md section 1),
(b) Pinocchio, on the model built by gazectl.dynamics.to_pinocchio,
(c) the icub-models iCubGenova04 URDF (neck axes, head orientation, link masses and COMs),
(d) the zero-pose frame conventions (optical axis, head centre, eye baseline).

Measured here (pin 4.1.0, icub-models 3.2.0; run with -s to see the printed numbers):
  (a) DH vs gazectl: max 1.1e-16 m (position), 7.1e-16 (rotation entries).
  (b) Pinocchio vs gazectl: max 3e-33 m / 3e-32 (identical arithmetic), also with unaligned axes.
  (c) angle convention: q_urdf = +q_gazectl for neck_pitch, neck_roll and neck_yaw (the world
      axes are the same directions, +y, -x, +z at zero, and turn the same way); |axis cross| max
      9e-16; axis lines apart by: pitch 5.333 mm at every q, yaw 4.39..5.333 mm, roll 0.5 mm at
      zero (0..3.03 mm over the common limits); head orientation equal up to the fixed rotation
      R_fix = [[1,0,0],[0,0,-1],[0,1,0]] (gazectl neck-yaw link -> URDF head) to 8e-16; masses
      equal; COMs at q = 0 equal to 1.9e-10 m (the inertias were moved into the DH frames at the
      zero pose; the residual is the URDF frame origin's y = 1.9e-10 rounded to 0 in robots.hpp),
      drifting apart at other neck angles by the axis offsets: worst case over the common limits
      3.65 mm (neck_1, neck_2) and 6.18 mm (head, at pitch -40, roll -20, yaw +50 deg); the
      world-frame rotational inertias at q = 0 agree to 1e-18 kg m^2.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import gazectl

pin = pytest.importorskip("pinocchio")

from gazectl.dynamics import to_pinocchio  # noqa: E402

JOINTS = gazectl.JOINT_NAMES
N_FK = 2000  # random configurations per model, times --cases-scale


def _n(base: int, scale: float) -> int:
    return max(1, int(round(base * scale)))


def _random_q(model: gazectl.HeadModel, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo, hi = model.lower, model.upper
    q = rng.uniform(lo, hi, size=(n, 5))
    q[: min(n, 4)] = [np.zeros(5), lo, hi, 0.5 * (lo + hi)][: min(n, 4)]  # the corners too
    return q


# ---------------------------------------------------------------------------------------------
# (a) independent DH evaluation, straight from icub-head.md section 1 (v2.x, right/left eye)
# ---------------------------------------------------------------------------------------------
HP = math.pi / 2
H0 = np.array([[0.0, -1, 0, 0], [0, 0, -1, 0], [1, 0, 0, 0], [0, 0, 0, 1]])
# (a, d, alpha, offset); the torso rows are held at theta = 0.
DH_TORSO = [(0.032, 0.0, HP, 0.0), (0.0, -0.0055, HP, -HP), (0.0, -0.2233, -HP, -HP)]


def _dh_rows(side: str):
    eye_d = 0.034 if side == "right" else -0.034
    return [
        (0.0095, 0.0, HP, HP),  # 3 neck pitch
        (0.0, 0.0, -HP, -HP),  # 4 neck roll
        (-0.0509, 0.08205, -HP, HP),  # 5 neck yaw
        (0.0, eye_d, -HP, 0.0),  # 6 eye tilt
        (0.0, 0.0, HP, -HP),  # 7 eye pan
    ]


def _dh(a: float, d: float, alpha: float, theta: np.ndarray) -> np.ndarray:
    """Batched H = Rz(theta) Tz(d) Tx(a) Rx(alpha), (N, 4, 4), written out from the definition."""
    theta = np.atleast_1d(np.asarray(theta, dtype=np.float64))
    n = theta.shape[0]
    Rz = np.zeros((n, 4, 4))
    c, s = np.cos(theta), np.sin(theta)
    Rz[:, 0, 0], Rz[:, 0, 1], Rz[:, 1, 0], Rz[:, 1, 1] = c, -s, s, c
    Rz[:, 2, 2] = Rz[:, 3, 3] = 1.0
    Tz = np.eye(4)
    Tz[2, 3] = d
    Tx = np.eye(4)
    Tx[0, 3] = a
    Rx = np.eye(4)
    Rx[1, 1], Rx[1, 2], Rx[2, 1], Rx[2, 2] = math.cos(alpha), -math.sin(alpha), math.sin(alpha), math.cos(alpha)
    return Rz @ (Tz @ Tx @ Rx)


def dh_chain(side: str, q: np.ndarray):
    """(eye frames, head-centre frames, link frames) for q (N, 5), by the iKin DH table.

    gazectl's link frame i is the DH frame before link 3+i rotated by theta about its z axis, i.e.
    the chain up to link 3+i-1 times Rz(theta_{3+i})."""
    q = np.atleast_2d(q)
    n = q.shape[0]
    T = np.broadcast_to(H0, (n, 4, 4)).copy()
    for a, d, alpha, off in DH_TORSO:
        T = T @ _dh(a, d, alpha, np.full(n, off))  # torso angles 0
    rows = _dh_rows(side)
    links = []
    for k, (a, d, alpha, off) in enumerate(rows):
        links.append(T @ _dh(0.0, 0.0, 0.0, q[:, k]))
        if k == 3:  # head centre: link 6 with d = 0 and both eye joints at 0
            hc = T @ _dh(a, 0.0, alpha, np.full(n, off)) @ _dh(*rows[4][:3], np.full(n, rows[4][3]))
        T = T @ _dh(a, d, alpha, q[:, k] + off)
    return T, hc, links


def _fk_batch(model: gazectl.HeadModel, Q: np.ndarray):
    out = {name: np.empty((Q.shape[0], 4, 4)) for name in gazectl.FRAME_NAMES}
    for i, q in enumerate(Q):
        F = model.fk(q)
        for name in gazectl.FRAME_NAMES:
            out[name][i] = F[name]
    return out


def _pose_err(A: np.ndarray, B: np.ndarray):
    """(max position error [m], max rotation-entry error) over a batch of 4x4 frames."""
    return float(np.max(np.abs(A[..., :3, 3] - B[..., :3, 3]))), float(np.max(np.abs(A[..., :3, :3] - B[..., :3, :3])))


MODELS = [("icub", "right"), ("icub", "left"), ("paper", "right"), ("paper", "left")]


def _make(kind: str, side: str) -> gazectl.HeadModel:
    return gazectl.icub(side) if kind == "icub" else gazectl.paper_head(side)


@pytest.mark.parametrize("kind,side", MODELS)
def test_fk_matches_independent_dh_chain(kind, side, cases_scale):
    model = _make(kind, side)
    Q = _random_q(model, _n(N_FK, cases_scale), seed=11 + MODELS.index((kind, side)))
    eye, hc, links = dh_chain(side, Q)
    F = _fk_batch(model, Q)
    worst = {}
    worst["eye"] = _pose_err(F["eye"], eye)
    worst["head_center"] = _pose_err(F["head_center"], hc)
    for k, name in enumerate(JOINTS):
        worst[name] = _pose_err(F[name], links[k])
    print(f"\n[DH vs gazectl FK, {kind}/{side}, {len(Q)} q] max (pos m, rot):",
          {k: (f"{p:.1e}", f"{r:.1e}") for k, (p, r) in worst.items()})
    for name, (p, r) in worst.items():
        assert p <= 1e-12 and r <= 1e-12, f"{name}: position {p:.3e} m, rotation {r:.3e}"


def test_dh_reference_zero_pose_numbers():
    """The numpy DH chain reproduces the reference's zero-pose numbers (icub-head.md section 1)."""
    for side, y in (("right", 0.034), ("left", -0.034)):
        eye, hc, _ = dh_chain(side, np.zeros((1, 5)))
        np.testing.assert_allclose(eye[0, :3, 3], [-0.0564, y, 0.34685], atol=1e-12)
        np.testing.assert_allclose(hc[0, :3, 3], [-0.0564, 0.0, 0.34685], atol=1e-12)
        np.testing.assert_allclose(hc[0, :3, 2], [-1.0, 0.0, 0.0], atol=1e-12)


# ---------------------------------------------------------------------------------------------
# (b) Pinocchio, on the model built from the HeadModel
# ---------------------------------------------------------------------------------------------
def _check_pinocchio_fk(model: gazectl.HeadModel, Q: np.ndarray, label: str) -> None:
    pm, fid = to_pinocchio(model)
    pd = pm.createData()
    F = _fk_batch(model, Q)
    P = {name: np.empty_like(F[name]) for name in gazectl.FRAME_NAMES}
    P_body = {name: np.empty_like(F[name]) for name in JOINTS}
    for i, q in enumerate(Q):
        pin.framesForwardKinematics(pm, pd, q)
        for name in gazectl.FRAME_NAMES:
            P[name][i] = pd.oMf[fid[name]].homogeneous
        for name in JOINTS:
            P_body[name][i] = pd.oMf[fid[name + "_link"]].homogeneous
    worst = {name: _pose_err(F[name], P[name]) for name in gazectl.FRAME_NAMES}
    worst.update({name + "_link": _pose_err(F[name], P_body[name]) for name in JOINTS})
    print(f"\n[Pinocchio vs gazectl FK, {label}, {len(Q)} q] max (pos m, rot):",
          {k: (f"{p:.1e}", f"{r:.1e}") for k, (p, r) in worst.items()})
    for name, (p, r) in worst.items():
        assert p <= 1e-12 and r <= 1e-12, f"{label} {name}: position {p:.3e} m, rotation {r:.3e}"


@pytest.mark.parametrize("kind,side", MODELS)
def test_fk_matches_pinocchio(kind, side, cases_scale):
    model = _make(kind, side)
    Q = _random_q(model, _n(N_FK, cases_scale), seed=101 + MODELS.index((kind, side)))
    _check_pinocchio_fk(model, Q, f"{kind}/{side}")


def _rot(axis: np.ndarray, angle: float) -> np.ndarray:
    a = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def _reframed(model: gazectl.HeadModel, seed: int) -> gazectl.HeadModel:
    """The same head with every joint/link frame turned by a random rotation S_i (axis, COM,
    inertia, the next placement and the extra frames compensated): the eye and head-centre FK is
    unchanged, but the axes are no longer basis vectors (Pinocchio's RevoluteUnaligned path)."""
    rng = np.random.default_rng(seed)
    S = [_rot(rng.normal(size=3), rng.uniform(0.3, 2.5)) for _ in range(5)]
    j = [model.joint(i) for i in range(5)]
    placements, axes, coms, inertias = [], [], [], []
    for i in range(5):
        P = np.array(j[i]["placement"], dtype=np.float64)
        if i > 0:  # the parent link frame was turned by S_{i-1}
            P = np.vstack([np.hstack([S[i - 1].T @ P[:3, :3], (S[i - 1].T @ P[:3, 3])[:, None]]), [0, 0, 0, 1]])
        P[:3, :3] = P[:3, :3] @ S[i]
        placements.append(P)
        axes.append(S[i].T @ j[i]["axis"])
        coms.append(S[i].T @ j[i]["com"])
        inertias.append(S[i].T @ j[i]["inertia"] @ S[i])

    def moved(T, Si):
        T = np.array(T, dtype=np.float64)
        return np.vstack([np.hstack([Si.T @ T[:3, :3], (Si.T @ T[:3, 3])[:, None]]), [0, 0, 0, 1]])

    return gazectl.with_changes(
        model,
        placements=np.stack(placements),
        axes=np.stack(axes),
        coms=np.stack(coms),
        inertias=np.stack(inertias),
        T_pan_eye=moved(model.T_pan_eye, S[4]),
        T_yaw_head_center=moved(model.T_yaw_head_center, S[2]),
    )


def test_fk_matches_pinocchio_unaligned_axes(cases_scale):
    base = gazectl.icub("right")
    model = _reframed(base, seed=5)
    pm, _ = to_pinocchio(model)
    assert all(pm.joints[i].shortname() == "JointModelRevoluteUnaligned" for i in range(1, 6))
    Q = _random_q(model, _n(500, cases_scale), seed=7)
    _check_pinocchio_fk(model, Q, "icub/right reframed")
    # the re-framing is a pure change of link frames: the eye and face do not move
    Fb, Fm = _fk_batch(base, Q), _fk_batch(model, Q)
    for name in ("eye", "head_center"):
        p, r = _pose_err(Fb[name], Fm[name])
        assert p <= 1e-12 and r <= 1e-12, (name, p, r)


# ---------------------------------------------------------------------------------------------
# (c) the icub-models iCubGenova04 URDF
# ---------------------------------------------------------------------------------------------
URDF_NECK = ("neck_pitch", "neck_roll", "neck_yaw")
URDF_LINKS = ("neck_1", "neck_2", "head")
# The angle convention found: q_urdf = SIGN * q_gazectl, per neck joint (checked below).
SIGN = np.array([1.0, 1.0, 1.0])


@pytest.fixture(scope="module")
def urdf():
    icub_models = pytest.importorskip("icub_models")
    path = icub_models.get_model_file("iCubGenova04")
    um = pin.buildModelFromUrdf(str(path))
    ud = um.createData()
    jids = [um.getJointId(n) for n in URDF_NECK]
    assert all(j < um.njoints for j in jids), "neck joints missing from the URDF"
    iq = [um.joints[j].idx_q for j in jids]
    iv = [um.joints[j].idx_v for j in jids]
    return um, ud, jids, iq, iv


def _urdf_state(urdf, qn: np.ndarray):
    """World axes, points on the axes, head-link rotation and link COMs of the URDF at neck
    angles qn (URDF convention); every other joint (the torso) at 0."""
    um, ud, jids, iq, iv = urdf
    q = pin.neutral(um)
    q[iq] = qn
    pin.forwardKinematics(um, ud, q)
    pin.computeJointJacobians(um, ud, q)
    axes, points, coms = [], [], []
    for j, v in zip(jids, iv):
        J = pin.getJointJacobian(um, ud, j, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        axes.append(J[3:, v].copy())  # angular part of the joint's column: its world axis
        points.append(ud.oMi[j].translation.copy())  # the joint origin lies on its axis
        coms.append(ud.oMi[j].act(um.inertias[j].lever))
    return np.array(axes), np.array(points), ud.oMi[jids[2]].rotation.copy(), np.array(coms)


def _gazectl_state(model: gazectl.HeadModel, qn: np.ndarray):
    F = model.fk(np.r_[qn, 0.0, 0.0])
    axes, points, coms = [], [], []
    for i, name in enumerate(URDF_NECK):
        T = F[name]
        j = model.joint(i)
        axes.append(T[:3, :3] @ j["axis"])
        points.append(T[:3, 3].copy())
        coms.append(T[:3, :3] @ j["com"] + T[:3, 3])
    return np.array(axes), np.array(points), F["neck_yaw"][:3, :3].copy(), np.array(coms)


def _line_distance(p1, u, p2):
    """Distance between the parallel lines p1 + s u and p2 + t u."""
    return float(np.linalg.norm(np.cross(p2 - p1, u)))


def _common_neck_limits(model, urdf):
    um, _, _, iq, _ = urdf
    ulo, uhi = um.lowerPositionLimit[iq], um.upperPositionLimit[iq]
    # URDF limits in gazectl's convention (q_g = SIGN * q_u)
    glo = np.where(SIGN > 0, ulo, -uhi)
    ghi = np.where(SIGN > 0, uhi, -ulo)
    lo = np.maximum(model.lower[:3], glo)
    hi = np.minimum(model.upper[:3], ghi)
    assert np.all(lo < hi)
    return lo, hi


def test_urdf_angle_convention_at_zero(urdf):
    """The sign mapping SIGN, found at q = 0: the axes' world directions agree with sign SIGN."""
    model = gazectl.icub("right")
    ua, _, _, _ = _urdf_state(urdf, np.zeros(3))
    ga, _, _, _ = _gazectl_state(model, np.zeros(3))
    found = np.sign(np.einsum("ij,ij->i", ua, ga))
    print("\n[URDF] q_urdf = sign * q_gazectl, sign per neck joint:", dict(zip(URDF_NECK, found)))
    np.testing.assert_array_equal(found, SIGN)


def test_urdf_neck_axes_and_head_orientation(urdf, cases_scale):
    model = gazectl.icub("right")
    lo, hi = _common_neck_limits(model, urdf)
    rng = np.random.default_rng(2024)
    n = _n(2000, cases_scale)
    Qg = rng.uniform(lo, hi, size=(n, 3))
    Qg[0] = 0.0
    Qg[1], Qg[2] = lo, hi
    # The fixed rotation from gazectl's neck-yaw link frame to the URDF head frame, at q = 0.
    _, _, Ru0, _ = _urdf_state(urdf, np.zeros(3))
    _, _, Rg0, _ = _gazectl_state(model, np.zeros(3))
    R_fix = Rg0.T @ Ru0
    max_cross = np.zeros(3)
    max_dist = np.zeros(3)
    min_dist = np.full(3, np.inf)
    max_rot = 0.0
    for qg in Qg:
        ua, up_, Ru, _ = _urdf_state(urdf, SIGN * qg)
        ga, gp, Rg, _ = _gazectl_state(model, qg)
        for k in range(3):
            # (i) parallel, and turning the same way once the sign convention is applied
            max_cross[k] = max(max_cross[k], np.linalg.norm(np.cross(ua[k], ga[k])))
            assert SIGN[k] * ua[k] @ ga[k] > 0.999, (URDF_NECK[k], qg)
            # (ii) the axis lines
            dk = _line_distance(gp[k], ga[k], up_[k])
            max_dist[k] = max(max_dist[k], dk)
            min_dist[k] = min(min_dist[k], dk)
        # (iii) the head frame orientation, up to the fixed rotation
        max_rot = max(max_rot, float(np.max(np.abs(Rg @ R_fix - Ru))))
    print(f"\n[URDF vs gazectl neck, {n} q] |axis cross| max: {dict(zip(URDF_NECK, max_cross))}")
    print("[URDF vs gazectl neck] axis-line distance [mm] min..max: "
          + ", ".join(f"{nm} {a * 1e3:.3f}..{b * 1e3:.3f}" for nm, a, b in zip(URDF_NECK, min_dist, max_dist)))
    print(f"[URDF vs gazectl neck] head orientation max entry error {max_rot:.2e}; R_fix =\n{np.round(R_fix, 12)}")
    assert np.all(max_cross <= 1e-9), max_cross
    assert np.all(max_dist <= 6e-3), max_dist  # documented: about 5 mm
    assert max_rot <= 1e-9, max_rot
    # R_fix is a signed permutation (both models' frames are axis-aligned at zero)
    np.testing.assert_allclose(np.abs(R_fix) @ np.ones(3), np.ones(3), atol=1e-12)


def test_urdf_masses_and_coms(urdf, cases_scale):
    um, _, jids, _, _ = urdf
    model = gazectl.icub("right")
    # (iv) masses: gazectl's link i carries the URDF's link i (neck_1, neck_2, head)
    for i, (j, link) in enumerate(zip(jids, URDF_LINKS)):
        assert um.frames[um.getFrameId(link)].parentJoint == j
        assert model.joint(i)["mass"] == pytest.approx(um.inertias[j].mass, rel=0, abs=1e-12), link
    # COMs in world at q = 0: the inertias were moved into our frames at the zero pose
    _, _, _, cu = _urdf_state(urdf, np.zeros(3))
    _, _, _, cg = _gazectl_state(model, np.zeros(3))
    res0 = np.linalg.norm(cu - cg, axis=1)
    # rotational inertia in world axes at q = 0
    ud = urdf[1]
    pin.forwardKinematics(um, ud, pin.neutral(um))
    F0 = model.fk(np.zeros(5))
    inertia_res = []
    for i, (j, name) in enumerate(zip(jids, URDF_NECK)):
        Ru = ud.oMi[j].rotation
        Iu = Ru @ um.inertias[j].inertia @ Ru.T
        Rg = F0[name][:3, :3]
        Ig = Rg @ model.joint(i)["inertia"] @ Rg.T
        inertia_res.append(float(np.max(np.abs(Iu - Ig))))
    # and at random neck angles (they drift apart by the axis-line offsets times the angles)
    lo, hi = _common_neck_limits(model, urdf)
    rng = np.random.default_rng(77)
    resq = np.zeros(3)
    for qg in rng.uniform(lo, hi, size=(_n(500, cases_scale), 3)):
        _, _, _, cu = _urdf_state(urdf, SIGN * qg)
        _, _, _, cg = _gazectl_state(model, qg)
        resq = np.maximum(resq, np.linalg.norm(cu - cg, axis=1))
    print("\n[URDF vs gazectl COM] at q=0 [m]: " + ", ".join(f"{l} {r:.2e}" for l, r in zip(URDF_LINKS, res0))
          + "; max over random neck angles [mm]: " + ", ".join(f"{l} {r * 1e3:.3f}" for l, r in zip(URDF_LINKS, resq))
          + "; world inertia at q=0, max entry diff [kg m^2]: " + ", ".join(f"{r:.1e}" for r in inertia_res))
    assert np.all(res0 <= 1e-6), res0
    # Worst case over the common limits (found by optimisation): 6.18 mm, head, at the corner
    # pitch -40, roll -20, yaw +50 deg; the axis offsets (~5.3 mm) times the rotation angles.
    assert np.all(resq <= 7e-3), resq
    assert max(inertia_res) <= 1e-12, inertia_res


# ---------------------------------------------------------------------------------------------
# (d) zero-pose frame conventions
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["icub", "paper"])
def test_zero_pose_frames(kind):
    right, left = _make(kind, "right"), _make(kind, "left")
    Fr, Fl = right.fk(np.zeros(5)), left.fk(np.zeros(5))
    for F in (Fr, Fl):
        # optical axis and face direction forward: -x in the iCub root frame (x points backward)
        np.testing.assert_allclose(F["eye"][:3, 2], [-1.0, 0.0, 0.0], atol=1e-12)
        np.testing.assert_allclose(F["head_center"][:3, 2], [-1.0, 0.0, 0.0], atol=1e-12)
    # the head centre is the same frame in both models, midway between the eyes
    np.testing.assert_allclose(Fr["head_center"], Fl["head_center"], atol=1e-15)
    pr, pl, hc = Fr["eye"][:3, 3], Fl["eye"][:3, 3], Fr["head_center"][:3, 3]
    np.testing.assert_allclose(hc, 0.5 * (pr + pl), atol=1e-12)
    np.testing.assert_allclose(pr, [-0.0564, 0.034, 0.34685], atol=1e-12)
    np.testing.assert_allclose(pl, [-0.0564, -0.034, 0.34685], atol=1e-12)
    # its x axis points toward the right eye (+y, the robot's right)
    x = Fr["head_center"][:3, 0]
    np.testing.assert_allclose(x, (pr - hc) / np.linalg.norm(pr - hc), atol=1e-12)
    np.testing.assert_allclose(x, [0.0, 1.0, 0.0], atol=1e-12)
