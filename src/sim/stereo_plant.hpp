// gazectl simulator: the stereo plant. The 6-joint head of gazectl::StereoHead (neck pitch, roll,
// yaw, eye tilt, version, vergence) as one rigid-body tree, Pinocchio header-only.
//
// The tree (built from the StereoHead alone): the neck's 3 joints and the shared eye-tilt joint
// (the right eye model's placements, axes and link inertias; StereoHead::finalize checks that the
// left model has the same placements and axes; the tilt link's inertia is carried once), then two
// branches on the tilt link: the right eye's pan joint (the right model's pan placement, axis and
// link inertia) and the left eye's (the left model's). Pinocchio's coordinates are the physical
// ones, q_p = (pitch, roll, yaw, tilt, pan_r, pan_l).
//
// The generalised coordinates of the plant are the stereo joints q (6): q_p = T q with the constant
//   T = [I4 0; 0 Tv],  Tv = [1 -1/2; 1 1/2]   (pan_r = version - vergence/2, pan_l = version + vergence/2).
// Kinetic energy 1/2 qd_p^T M_p qd_p = 1/2 qd^T (T^T M_p T) qd and virtual work tau_p . dq_p =
// (T^T tau_p) . dq give, with T constant (no T-dot term),
//   M(q) = T^T M_p(T q) T,   b(q, qd) = T^T b_p(T q, T qd),   tau = T^T tau_p,
// and the plant integrates M(q) qdd = tau - b(q, qd) (then qdd_p = T qdd). The version and
// vergence "torques" are generalised forces: tau_version = tau_pan_r + tau_pan_l,
// tau_vergence = (tau_pan_l - tau_pan_r) / 2; back to the motors, tau_p = T^-T tau.
//
// Joint stops: inelastic, on the 6 stereo coordinates (the neck's and the tilt's limits, the
// StereoHead's version and vergence limits), as sim::Plant does for the one-eye head (put back on
// the bound, outward velocity zeroed; a joint resting on a bound and pushed outward is locked for
// the substep). The individual eye pans' limits are NOT enforced by the plant: version within its
// limits and vergence within its limits can still put one pan past its own limit; the stereo IK
// (and so the controller's references) keeps both pans within their limits.
//
// Allocation-free after construction.
#pragma once

#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <Eigen/Cholesky>

#include "gazectl/controller.hpp"
#include "gazectl/stereo.hpp"
#include "sim/pinocchio_model.hpp"
#include "sim/rk4.hpp"

namespace gazectl::sim {

using StereoMatrix = gazectl::StereoMatrix;

// The physical tree: joints neck_pitch, neck_roll, neck_yaw, eye_tilt, eye_pan_right, eye_pan_left.
inline Model to_pinocchio_stereo(const StereoHead& s, bool gravity = true) {
  Model pm;
  pm.name = s.right.name;
  pinocchio::JointIndex parent_joint = 0;
  int parent_frame = 0;
  Eigen::VectorXd eff(6), vel(6), lo(6), hi(6);
  auto add = [&](const Joint& j, const std::string& name, pinocchio::JointIndex parent, int pframe, int idx) {
    eff[idx] = j.effort_limit;
    vel[idx] = j.velocity_limit;
    lo[idx] = j.lower;
    hi[idx] = j.upper;
    const pinocchio::JointIndex jid =
        pm.addJoint(parent, joint_model(j.axis), to_se3(j.placement), name, Eigen::VectorXd::Constant(1, j.effort_limit),
                    Eigen::VectorXd::Constant(1, j.velocity_limit), Eigen::VectorXd::Constant(1, j.lower),
                    Eigen::VectorXd::Constant(1, j.upper));
    pm.appendBodyToJoint(jid, pinocchio::Inertia(j.link.mass, j.link.com, j.link.inertia), pinocchio::SE3::Identity());
    const int jf = static_cast<int>(pm.addJointFrame(jid, pframe));
    const int bf = static_cast<int>(pm.addBodyFrame(name + "_link", jid, pinocchio::SE3::Identity(), jf));
    return std::make_pair(jid, bf);
  };
  for (int i = 0; i <= kEyeTilt; ++i) {
    const auto r = add(s.right.joints[i], joint_name(i), parent_joint, parent_frame, i);
    parent_joint = r.first;
    parent_frame = r.second;
  }
  const auto pr = add(s.right.joints[kEyePan], "eye_pan_right", parent_joint, parent_frame, 4);
  const auto pl = add(s.left.joints[kEyePan], "eye_pan_left", parent_joint, parent_frame, 5);
  pm.addFrame(pinocchio::Frame("eye_right", pr.first, pr.second, to_se3(s.right.T_pan_eye), pinocchio::FrameType::OP_FRAME));
  pm.addFrame(pinocchio::Frame("eye_left", pl.first, pl.second, to_se3(s.left.T_pan_eye), pinocchio::FrameType::OP_FRAME));
  pm.lowerPositionLimit = lo;
  pm.upperPositionLimit = hi;
  pm.lowerVelocityLimit = -vel;
  pm.upperVelocityLimit = vel;
  pm.lowerEffortLimit = -eff;
  pm.upperEffortLimit = eff;
  pm.gravity = pinocchio::Motion(gravity ? Vec3(-kGravity * s.right.up) : Vec3::Zero(), Vec3::Zero());
  return pm;
}

// The constant map q_p = T q (stereo -> physical joints).
inline StereoMatrix stereo_to_physical() noexcept {
  StereoMatrix T = StereoMatrix::Identity();
  T(4, 4) = 1.0;
  T(4, 5) = -0.5;
  T(5, 4) = 1.0;
  T(5, 5) = 0.5;
  return T;
}

inline StereoVector stereo_lower(const StereoHead& s) noexcept {
  StereoVector v;
  for (int i = 0; i < 4; ++i) v[i] = s.right.joints[i].lower;
  v[kVersion] = s.version_lower;
  v[kVergence] = s.vergence_lower;
  return v;
}

inline StereoVector stereo_upper(const StereoHead& s) noexcept {
  StereoVector v;
  for (int i = 0; i < 4; ++i) v[i] = s.right.joints[i].upper;
  v[kVersion] = s.version_upper;
  v[kVergence] = s.vergence_upper;
  return v;
}

class StereoPlant {
 public:
  StereoPlant(const StereoHead& s, bool gravity, bool joint_limits)
      : model_(to_pinocchio_stereo(s, gravity)),
        data_(model_),
        limits_(joint_limits),
        T_(stereo_to_physical()),
        lower_(stereo_lower(s)),
        upper_(stereo_upper(s)) {}

  const Model& model() const noexcept { return model_; }
  const StereoMatrix& T() const noexcept { return T_; }

  // The physical tree's M_p(q_p) (both triangles) and b_p(q_p, qd_p).
  void physical_terms(const StereoVector& qp, const StereoVector& vp, StereoMatrix* M, StereoVector* b) noexcept {
    pinocchio::crba(model_, data_, qp);
    *M = data_.M;
    M->triangularView<Eigen::StrictlyLower>() = M->transpose().triangularView<Eigen::StrictlyLower>();
    *b = pinocchio::nonLinearEffects(model_, data_, qp, vp);
  }

  // M(q) = T^T M_p T and b(q, qd) = T^T b_p in the stereo coordinates.
  void terms(const StereoVector& q, const StereoVector& qd, StereoMatrix* M, StereoVector* bias) noexcept {
    StereoMatrix Mp;
    StereoVector bp;
    physical_terms(T_ * q, T_ * qd, &Mp, &bp);
    *M = T_.transpose() * Mp * T_;
    *bias = T_.transpose() * bp;
  }

  StereoVector forward(const StereoVector& q, const StereoVector& qd, const StereoVector& tau,
                       std::uint8_t locked = 0) noexcept {
    StereoMatrix M;
    StereoVector b;
    terms(q, qd, &M, &b);
    return solve(M, tau - b, locked);
  }

  std::uint8_t at_limit(const StereoVector& q) const noexcept { return joints_at_limit<kStereoJoints>(q, lower_, upper_); }

  void step(StereoVector* q, StereoVector* qd, const StereoVector& tau, double h, int substeps,
            const StereoMatrix* M0 = nullptr, const StereoVector* b0 = nullptr) noexcept {
    for (int n = 0; n < substeps; ++n) substep(q, qd, tau, h, n == 0 ? M0 : nullptr, n == 0 ? b0 : nullptr);
  }

 private:
  static StereoVector solve(const StereoMatrix& M, const StereoVector& rhs, std::uint8_t locked) noexcept {
    return solve_locked<kStereoJoints>(M, rhs, locked);
  }

  void substep(StereoVector* qp, StereoVector* vp, const StereoVector& tau, double h, const StereoMatrix* M0,
               const StereoVector* b0) noexcept {
    const StereoVector a1 = (M0 && b0) ? solve(*M0, tau - *b0, 0) : forward(*qp, *vp, tau);
    rk4_substep_with_stops<kStereoJoints>(qp, vp, h, limits_, lower_, upper_, a1,
                              [&](int, const StereoVector& q, const StereoVector& v, std::uint8_t locked) {
                                return forward(q, v, tau, locked);
                              });
  }

  Model model_;
  Data data_;
  bool limits_;
  StereoMatrix T_;
  StereoVector lower_, upper_;
};

}  // namespace gazectl::sim
