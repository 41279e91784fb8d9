// gazectl simulator: the plant. Rigid-body dynamics of the head by Pinocchio (header-only),
// integrated with classic RK4 on the forward dynamics, torque held over the step.
//
// Forward dynamics: qdd = M(q)^-1 (tau - b(q, qd)) with M by CRBA, b = C qd + G by
// nonLinearEffects (RNEA at zero acceleration) and a 5x5 Cholesky. For 5 joints this is the same
// function as ABA, and measured faster here (0.85 us against 1.15 us per evaluation with pin 4.1
// headers, -O3); ABA stays available (`forward_aba`) and the Python reference loop of the tests
// integrates with pin.aba, so the two routes are checked against each other. The first RK4 stage
// of a control tick reuses the M and b the controller has just computed at the same state.
//
// Joint limits: an inelastic stop. After every RK4 substep a joint past a position limit is put
// back on it and its outward velocity is zeroed (a perfectly inelastic impact; the impulse this
// takes is not passed on to the other joints). While a joint rests on a limit (at the bound, not
// moving away) and the free dynamics would push it further out, it is locked for the substep: its
// acceleration is zero and the other joints follow the dynamics with it held,
//   qdd_F = M_FF^-1 (tau - b)_F   (crba + nonLinearEffects + a 5x5 Cholesky),
// so the contact neither leaks energy into nor drags on the free joints.
//
// Allocation-free after construction (Pinocchio's Data is preallocated; fixed-size Eigen).

#pragma once

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <Eigen/Cholesky>

#include "gazectl/control.hpp"
#include "sim/pinocchio_model.hpp"

namespace gazectl::sim {

class Plant {
 public:
  Plant(const HeadModel& m, bool gravity, bool joint_limits)
      : model_(to_pinocchio(m, gravity)), data_(model_), limits_(joint_limits), lower_(m.lower()), upper_(m.upper()) {}

  const Model& model() const noexcept { return model_; }

  // M(q) (both triangles) and b(q, qd) = C(q, qd) qd + G(q).
  void terms(const JointVector& q, const JointVector& qd, JointMatrix* M, JointVector* bias) noexcept {
    pinocchio::crba(model_, data_, q);
    *M = data_.M;
    M->triangularView<Eigen::StrictlyLower>() = M->transpose().triangularView<Eigen::StrictlyLower>();
    *bias = pinocchio::nonLinearEffects(model_, data_, q, qd);
  }

  // Free forward dynamics by ABA (for checks; the integrator uses `forward`).
  JointVector forward_aba(const JointVector& q, const JointVector& qd, const JointVector& tau) noexcept {
    return pinocchio::aba(model_, data_, q, qd, tau);
  }

  // Forward dynamics M^-1 (tau - b), with the joints in `locked` (bit mask) held still.
  JointVector forward(const JointVector& q, const JointVector& qd, const JointVector& tau,
                      std::uint8_t locked = 0) noexcept {
    JointMatrix M;
    JointVector b;
    terms(q, qd, &M, &b);
    return solve(M, tau - b, locked);
  }

  // Bit mask of the joints on a position limit.
  std::uint8_t at_limit(const JointVector& q) const noexcept {
    std::uint8_t m = 0;
    for (int i = 0; i < kJoints; ++i)
      if (q[i] <= lower_[i] || q[i] >= upper_[i]) m |= static_cast<std::uint8_t>(1u << i);
    return m;
  }

  // Advances (q, qd) by `substeps` RK4 steps of h each under the held torque `tau`. `M0`, `b0`:
  // M and b at the current (q, qd) if the caller has them (saves the first evaluation).
  void step(JointVector* q, JointVector* qd, const JointVector& tau, double h, int substeps,
            const JointMatrix* M0 = nullptr, const JointVector* b0 = nullptr) noexcept {
    for (int n = 0; n < substeps; ++n) substep(q, qd, tau, h, n == 0 ? M0 : nullptr, n == 0 ? b0 : nullptr);
  }

 private:
  // M^-1 rhs with the rows and columns of the locked joints replaced by the identity (their
  // acceleration is zero; the free joints see M_FF^-1 rhs_F).
  static JointVector solve(JointMatrix M, JointVector rhs, std::uint8_t locked) noexcept {
    for (int i = 0; i < kJoints; ++i) {
      if (locked & (1u << i)) {
        M.row(i).setZero();
        M.col(i).setZero();
        M(i, i) = 1.0;
        rhs[i] = 0.0;
      }
    }
    return Eigen::LLT<JointMatrix>(M).solve(rhs);
  }

  void substep(JointVector* qp, JointVector* vp, const JointVector& tau, double h, const JointMatrix* M0,
               const JointVector* b0) noexcept {
    JointVector& q = *qp;
    JointVector& v = *vp;
    JointVector a1 = (M0 && b0) ? solve(*M0, tau - *b0, 0) : forward(q, v, tau);
    std::uint8_t locked = 0;
    if (limits_) {
      for (int i = 0; i < kJoints; ++i) {
        const bool on_lower = q[i] <= lower_[i] && v[i] <= 0.0 && a1[i] < 0.0;
        const bool on_upper = q[i] >= upper_[i] && v[i] >= 0.0 && a1[i] > 0.0;
        if (on_lower || on_upper) locked |= static_cast<std::uint8_t>(1u << i);
      }
      if (locked) {
        for (int i = 0; i < kJoints; ++i)
          if (locked & (1u << i)) v[i] = 0.0;
        a1 = forward(q, v, tau, locked);
      }
    }
    const double h2 = 0.5 * h;
    const JointVector q2 = q + h2 * v, v2 = v + h2 * a1;
    const JointVector a2 = forward(q2, v2, tau, locked);
    const JointVector q3 = q + h2 * v2, v3 = v + h2 * a2;
    const JointVector a3 = forward(q3, v3, tau, locked);
    const JointVector q4 = q + h * v3, v4 = v + h * a3;
    const JointVector a4 = forward(q4, v4, tau, locked);
    const double h6 = h / 6.0;
    q += h6 * (v + 2.0 * v2 + 2.0 * v3 + v4);
    v += h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
    if (limits_) {
      for (int i = 0; i < kJoints; ++i) {
        if (q[i] < lower_[i]) {
          q[i] = lower_[i];
          if (v[i] < 0.0) v[i] = 0.0;
        } else if (q[i] > upper_[i]) {
          q[i] = upper_[i];
          if (v[i] > 0.0) v[i] = 0.0;
        }
      }
    }
  }

  Model model_;
  Data data_;
  bool limits_;
  JointVector lower_, upper_;
};

}  // namespace gazectl::sim
