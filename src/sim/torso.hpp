// gazectl simulator: a moving base. iCub's torso (pitch, roll, yaw: the first three links of the
// iKin DH table, gazectl::icub_dh_table().fixed_rows) follows a prescribed trajectory that the
// controller does not command.
//
// Frames. The world is iCub's root frame. A HeadModel built by from_dh has its base frame = the root
// with the torso held at zero: joints[0].placement = A(0), where A(theta) = H0 * DH_0(theta_0) *
// DH_1(theta_1) * DH_2(theta_2) is the root -> neck-pitch-joint transform. With the torso at theta,
// a point x given in the head model's base frame sits in the world at
//   T_world_base(theta) x,   T_world_base(theta) = A(theta) A(0)^-1,
// the identity at theta = 0 (so a zero torso is today's model).
//
// The plant (TorsoPlant): a Pinocchio model with the 3 torso joints (massless: their motion is
// prescribed, so their own inertia never enters the head's equations) in front of the 5 head
// joints, gravity -9.81 * up in the world. Per evaluation the torso's q_t, v_t, a_t are given and
// the head's accelerations solve the head rows of the 8-DOF dynamics with the torso rows
// constrained to the prescribed motion:
//   M_hh(q) a_h = tau_h - b_h(q, v) - M_ht(q) a_t,
// where b_h + M_ht a_t is one RNEA at acceleration (a_t, 0) (rows 3..7) and M_hh the head block of
// CRBA: the inertial effects of the moving base (its acceleration, the Coriolis/centrifugal terms
// of its velocity and gravity turning with it). Joint limits as sim::Plant (inelastic stops, a
// joint resting on a limit is locked for the substep).
#pragma once

#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <Eigen/Cholesky>

#include "gazectl/robots.hpp"
#include "sim/pinocchio_model.hpp"
#include "sim/rk4.hpp"

namespace gazectl::sim {

constexpr int kTorsoJoints = 3;
constexpr int kFullJoints = kTorsoJoints + kJoints;
using TorsoVector = Eigen::Matrix<double, kTorsoJoints, 1>;
using FullVector = Eigen::Matrix<double, kFullJoints, 1>;

inline const char* torso_joint_name(int i) noexcept {
  static const char* names[kTorsoJoints] = {"torso_pitch", "torso_roll", "torso_yaw"};
  return (i >= 0 && i < kTorsoJoints) ? names[i] : "unknown";
}

// The torso's kinematics, from icub_dh_table() (iKin iCubEye v2).
struct TorsoChain {
  Transform H0;
  std::array<DhRow, kTorsoJoints> rows;
  Transform A0_inv;  // A(0)^-1

  TorsoChain() {
    const DhTable t = icub_dh_table();
    H0 = t.H0;
    for (int i = 0; i < kTorsoJoints; ++i) rows[i] = t.fixed_rows[static_cast<std::size_t>(i)];
    A0_inv = A(TorsoVector::Zero()).inverse();
  }

  // root -> the frame after the torso links (the neck-pitch joint's frame at zero neck).
  Transform A(const TorsoVector& theta) const noexcept {
    Transform T = H0;
    for (int i = 0; i < kTorsoJoints; ++i)
      T = T * dh_transform(rows[i].a, rows[i].d, rows[i].alpha, theta[i] + rows[i].offset);
    return T;
  }

  // The head model's base frame in the world; exactly the identity at theta = 0 (A(0) A(0)^-1
  // rounds to ~1e-32 off it), so a torso at zero gives the IK the fixed base's inputs bit for bit.
  Transform world_base(const TorsoVector& theta) const noexcept {
    if ((theta.array() == 0.0).all()) return Transform::identity();
    return A(theta) * A0_inv;
  }
};

// A prescribed torso state.
struct TorsoState {
  TorsoVector q = TorsoVector::Zero(), v = TorsoVector::Zero(), a = TorsoVector::Zero();
};

// The 8-DOF Pinocchio model: torso pitch/roll/yaw (Pinocchio joints 1-3, massless, RZ about the DH
// z axes, placements H0 and the DH rows' fixed parts Rz(offset) Tz(d) Tx(a) Rx(alpha)), then the
// head's joints (4-8) as to_pinocchio. The neck pitch's placement relative to the torso-yaw joint
// is DH_2's fixed part * A(0)^-1 * joints[0].placement, so in the world the neck sits at
// T_world_base(theta) * joints[0].placement for any head model (A(0)^-1 * joints[0].placement is
// the identity for iCub).
inline Model to_pinocchio_with_torso(const HeadModel& m, const TorsoChain& tc, bool gravity) {
  Model pm;
  pm.name = m.name + "+torso";
  pinocchio::JointIndex parent = 0;
  Transform placement = tc.H0;
  for (int i = 0; i < kTorsoJoints; ++i) {
    const DhRow& r = tc.rows[i];
    const pinocchio::JointIndex jid =
        pm.addJoint(parent, JointModel(pinocchio::JointModelRZ()), to_se3(placement), torso_joint_name(i),
                    Eigen::VectorXd::Constant(1, 1e6), Eigen::VectorXd::Constant(1, 1e6),
                    Eigen::VectorXd::Constant(1, r.lower), Eigen::VectorXd::Constant(1, r.upper));
    pm.addJointFrame(jid, -1);
    placement = dh_transform(r.a, r.d, r.alpha, r.offset);
    parent = jid;
  }
  // The head's placements: the first one relative to the torso yaw link's frame.
  placement = placement * tc.A0_inv * m.joints[0].placement;
  for (int i = 0; i < kJoints; ++i) {
    const Joint& j = m.joints[i];
    const pinocchio::JointIndex jid = pm.addJoint(
        parent, joint_model(j.axis), to_se3(i == 0 ? placement : j.placement), joint_name(i),
        Eigen::VectorXd::Constant(1, j.effort_limit), Eigen::VectorXd::Constant(1, j.velocity_limit),
        Eigen::VectorXd::Constant(1, j.lower), Eigen::VectorXd::Constant(1, j.upper));
    pm.appendBodyToJoint(jid, pinocchio::Inertia(j.link.mass, j.link.com, j.link.inertia), pinocchio::SE3::Identity());
    pm.addJointFrame(jid, -1);
    parent = jid;
  }
  pm.gravity = pinocchio::Motion(gravity ? Vec3(-kGravity * m.up) : Vec3::Zero(), Vec3::Zero());
  return pm;
}

class TorsoPlant {
 public:
  TorsoPlant(const HeadModel& m, bool gravity, bool joint_limits)
      : model_(to_pinocchio_with_torso(m, TorsoChain(), gravity)),
        data_(model_),
        limits_(joint_limits),
        lower_(m.lower()),
        upper_(m.upper()) {}

  const Model& model() const noexcept { return model_; }

  // The head block M_hh(q) (both triangles) and the effective bias b_h(q, v) + M_ht(q) a_t.
  void terms(const JointVector& q, const JointVector& qd, const TorsoState& ts, JointMatrix* M,
             JointVector* bias) noexcept {
    FullVector q8, v8, a8;
    q8 << ts.q, q;
    v8 << ts.v, qd;
    a8 << ts.a, JointVector::Zero();
    pinocchio::crba(model_, data_, q8);
    *M = data_.M.bottomRightCorner<kJoints, kJoints>();
    M->triangularView<Eigen::StrictlyLower>() = M->transpose().triangularView<Eigen::StrictlyLower>();
    *bias = pinocchio::rnea(model_, data_, q8, v8, a8).tail<kJoints>();
  }

  JointVector forward(const JointVector& q, const JointVector& qd, const TorsoState& ts, const JointVector& tau,
                      std::uint8_t locked = 0) noexcept {
    JointMatrix M;
    JointVector b;
    terms(q, qd, ts, &M, &b);
    return solve(M, tau - b, locked);
  }

  std::uint8_t at_limit(const JointVector& q) const noexcept { return joints_at_limit<kJoints>(q, lower_, upper_); }

  // One RK4 substep of length h; s0, s_mid, s1: the torso at its start, middle and end. M0, b0:
  // the terms at the start if the caller has them (the same state and torso).
  void substep(JointVector* qp, JointVector* vp, const JointVector& tau, double h, const TorsoState& s0,
               const TorsoState& s_mid, const TorsoState& s1, const JointMatrix* M0 = nullptr,
               const JointVector* b0 = nullptr) noexcept {
    const JointVector a1 = (M0 && b0) ? solve(*M0, tau - *b0, 0) : forward(*qp, *vp, s0, tau);
    const TorsoState* at[3] = {&s0, &s_mid, &s1};
    rk4_substep_with_stops<kJoints>(qp, vp, h, limits_, lower_, upper_, a1,
                                    [&](int stage, const JointVector& q, const JointVector& v, std::uint8_t locked) {
                                      return forward(q, v, *at[stage], tau, locked);
                                    });
  }

 private:
  static JointVector solve(const JointMatrix& M, const JointVector& rhs, std::uint8_t locked) noexcept {
    return solve_locked<kJoints>(M, rhs, locked);
  }

  Model model_;
  Data data_;
  bool limits_;
  JointVector lower_, upper_;
};

// The prescribed torso, sampled by the caller every half substep: row j at t = j * h / 2 with
// h = 1 / (rate * substeps), rows 0 .. 2 * substeps * (N - 1) (the RK4 stages need the start, the
// middle and the end of each substep). Row-major (rows, 3) arrays [rad], [rad/s], [rad/s^2].
struct TorsoTrack {
  const double* q = nullptr;
  const double* v = nullptr;
  const double* a = nullptr;
  long rows = 0;

  TorsoState at(long j) const noexcept {
    TorsoState s;
    for (int i = 0; i < kTorsoJoints; ++i) {
      s.q[i] = q[3 * j + i];
      s.v[i] = v[3 * j + i];
      s.a[i] = a[3 * j + i];
    }
    return s;
  }
};

// How the controller treats the moving base.
enum class Level { Torso = 0, Gravity = 1 };

struct TorsoOptions {
  bool compensate = true;     // the IK uses the measured base pose (target into the base frame)
  bool base_dynamics = true;  // the law's M, b include the base's motion (b_h + M_ht a_t at the measured torso)
  Level level = Level::Gravity;  // what "no side tilt" levels against (see simulate.py)
};

}  // namespace gazectl::sim
