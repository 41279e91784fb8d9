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
#include "sim/rk4.hpp"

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
  std::uint8_t at_limit(const JointVector& q) const noexcept { return joints_at_limit<kJoints>(q, lower_, upper_); }

  // Advances (q, qd) by `substeps` RK4 steps of h each under the held torque `tau`. `M0`, `b0`:
  // M and b at the current (q, qd) if the caller has them (saves the first evaluation).
  void step(JointVector* q, JointVector* qd, const JointVector& tau, double h, int substeps,
            const JointMatrix* M0 = nullptr, const JointVector* b0 = nullptr) noexcept {
    for (int n = 0; n < substeps; ++n) substep(q, qd, tau, h, n == 0 ? M0 : nullptr, n == 0 ? b0 : nullptr);
  }

 private:
  // M^-1 rhs with the rows and columns of the locked joints replaced by the identity (their
  // acceleration is zero; the free joints see M_FF^-1 rhs_F).
  static JointVector solve(const JointMatrix& M, const JointVector& rhs, std::uint8_t locked) noexcept {
    return solve_locked<kJoints>(M, rhs, locked);
  }

  void substep(JointVector* qp, JointVector* vp, const JointVector& tau, double h, const JointMatrix* M0,
               const JointVector* b0) noexcept {
    const JointVector a1 = (M0 && b0) ? solve(*M0, tau - *b0, 0) : forward(*qp, *vp, tau);
    rk4_substep_with_stops<kJoints>(qp, vp, h, limits_, lower_, upper_, a1,
                              [&](int, const JointVector& q, const JointVector& v, std::uint8_t locked) {
                                return forward(q, v, tau, locked);
                              });
  }

  Model model_;
  Data data_;
  bool limits_;
  JointVector lower_, upper_;
};

}  // namespace gazectl::sim
