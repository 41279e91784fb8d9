// gazectl simulator: rigid-body dynamics of a head tree (gazectl/tree.hpp) by Pinocchio
// (sim/tree.hpp), header-only, and the plant built on it. One class for every head shape and base:
//   RigidBodyDynamics<NM, NB>: M(q) and b(q, qd) = C qd + G of the NM motor joints, with NB
//     prescribed base joints in front (0: a fixed base; 3: iCub's moving torso, whose q, v, a are
//     given: M is the head block M_hh and b = b_h + M_ht a_t, one RNEA at acceleration (a_t, 0));
//     forward dynamics M^-1 (tau - b) with some joints locked. The controller side of a loop uses
//     it as its model; the plant uses its own instance (which may differ: another head's masses).
//   RigidBodyPlant<NM, NB>: the plant behind the loop's plant interface (read / write / advance /
//     truth, sim/loop.hpp): torque in, the forward dynamics integrated with the torque held over
//     the control period (PlantOptions::order: classic RK4 at `substeps` steps per period, the
//     5th-order step, or auto: the 5th-order step where no stop acts, RK4 where one does), exact
//     sensing.
//
// Forward dynamics: M by CRBA, b by nonLinearEffects (RNEA at zero acceleration) and an NM x NM
// Cholesky; for these trees the same function as ABA and measured faster here (0.85 us against
// 1.15 us per evaluation for 5 joints, pin 4.1 headers, -O3). The first RK4 stage of a control
// period may reuse the M and b the controller's model has just computed at the same state
// (`advance`'s M0, b0), which the loop passes only when the two models are the same and the
// sensing is exact.
//
// Joint limits: inelastic stops on every motor joint (sim/rk4.hpp): after every RK4 substep a
// joint past a limit is put back on it and its outward velocity is zeroed; while a joint rests on
// a limit and the free dynamics would push it further out, it is locked for the substep
// (qdd_F = M_FF^-1 (tau - b)_F). On two eyes each pan motor has its own stops, and the vergence
// (pan_left - pan_right) its limits too (a coupled stop: after every substep a vergence past a
// limit is put back on it by moving both pans symmetrically, the version kept, and its outward
// rate zeroed, the version rate kept).
//
// Allocation-free after construction (Pinocchio's Data is preallocated; fixed-size Eigen).
#pragma once

#include <stdexcept>
#include <string>

#include "sim/plant.hpp"
#include "sim/rk4.hpp"
#include "sim/torso.hpp"
#include "sim/pinocchio_instances.hpp"
#include "sim/tree.hpp"

namespace gazectl::sim {

template <int NM, int NB>
class RigidBodyDynamics {
 public:
  static_assert(NB == 0 || NB == kTorsoJoints, "a fixed base or iCub's 3-joint torso");
  static constexpr int kTotal = NM + NB;
  using MotorVector = Eigen::Matrix<double, NM, 1>;
  using MotorMatrix = Eigen::Matrix<double, NM, NM>;
  using FullVector = Eigen::Matrix<double, kTotal, 1>;
  using VecRef = Eigen::Ref<const Eigen::VectorXd>;

  RigidBodyDynamics(const Tree& t, bool gravity) : model_(to_pinocchio(t, gravity)), data_(model_) {
    if (static_cast<int>(t.joints.size()) != kTotal || t.base_joints != NB)
      throw std::invalid_argument("tree '" + t.name + "' has " + std::to_string(t.joints.size()) + " joints (" +
                                  std::to_string(t.base_joints) + " base), expected " + std::to_string(kTotal) + " (" +
                                  std::to_string(NB) + " base)");
  }

  const Model& model() const noexcept { return model_; }

  // M (both triangles) and b of the motor joints at (q, qd), the base at `base` (ignored when NB = 0).
  // Pinocchio's algorithms take the vectors as Eigen::Ref<const VectorXd> (no copy): one
  // instantiation of each serves every head and base (sim/pinocchio_instances.hpp), where
  // fixed-size arguments made one per vector size (~5 s of the module's front end).
  void terms(const MotorVector& q, const MotorVector& qd, const TorsoState& base, MotorMatrix* M,
             MotorVector* b) noexcept {
    if constexpr (NB == 0) {
      pinocchio::crba(model_, data_, VecRef(q));
      *M = data_.M;
      M->template triangularView<Eigen::StrictlyLower>() = M->transpose().template triangularView<Eigen::StrictlyLower>();
      *b = pinocchio::nonLinearEffects(model_, data_, VecRef(q), VecRef(qd));
    } else {
      FullVector qf, vf, af;
      qf << base.q, q;
      vf << base.v, qd;
      af << base.a, MotorVector::Zero();
      pinocchio::crba(model_, data_, VecRef(qf));
      *M = data_.M.template bottomRightCorner<NM, NM>();
      M->template triangularView<Eigen::StrictlyLower>() = M->transpose().template triangularView<Eigen::StrictlyLower>();
      *b = pinocchio::rnea(model_, data_, VecRef(qf), VecRef(vf), VecRef(af)).template tail<NM>();
    }
  }

  // Forward dynamics M^-1 (tau - b), the joints in `locked` (bit mask) held still.
  MotorVector forward(const MotorVector& q, const MotorVector& qd, const TorsoState& base, const MotorVector& tau,
                      std::uint8_t locked = 0) noexcept {
    MotorMatrix M;
    MotorVector b;
    terms(q, qd, base, &M, &b);
    return solve_locked<NM>(M, tau - b, locked);
  }

  // Free forward dynamics by ABA (a fixed base only; for checks against `forward`).
  MotorVector forward_aba(const MotorVector& q, const MotorVector& qd, const MotorVector& tau) noexcept {
    static_assert(NB == 0, "ABA with a free tree only");
    return pinocchio::aba(model_, data_, VecRef(q), VecRef(qd), VecRef(tau));
  }

 private:
  Model model_;
  Data data_;
};

struct PlantOptions {
  bool gravity = true;       // gravity (-9.81 m/s^2 along the tree's up)
  bool joint_limits = true;  // inelastic stops at the motors' position limits
  int substeps = 2;          // integrator steps per advance()
  int order = 4;             // 4: classic RK4 (sim/rk4.hpp), 5: Butcher's six-stage 5th-order step,
                             // 0: auto (substeps even): substeps / 2 5th-order steps in a period where no
                             // stop acts, `substeps` RK4 substeps in one where a stop does
};

// Rows of a prescribed base's track per integrator step: RK4 samples it at the step's start,
// middle and end (every half step), the 5th-order step at its quarters; auto counts RK4 substeps
// (its 5th-order steps span two of them, their quarters the same rows).
inline long track_rows_per_step(int order) noexcept { return order == 5 ? 4L : 2L; }

// The prescribed base of a plant with NB = 3: row j of the track is at t = j h / 2 with
// h = dt / substeps (RK4 needs the start, the middle and the end of each substep).
template <int NM, int NB>
class RigidBodyPlant {
 public:
  using Dynamics = RigidBodyDynamics<NM, NB>;
  using MotorVector = typename Dynamics::MotorVector;
  using MotorMatrix = typename Dynamics::MotorMatrix;
  static constexpr int kMotors = NM;
  static constexpr int kBaseJoints = NB;
  static constexpr bool kExactSensing = true;

  RigidBodyPlant(const Tree& t, const PlantOptions& o, const TorsoTrack* track = nullptr)
      : dyn_(t, o.gravity), opt_(o), track_(track) {
    if (o.substeps < 1) throw std::invalid_argument("substeps must be an integer >= 1, got " + std::to_string(o.substeps));
    if (o.order != 4 && o.order != 5 && o.order != 0)
      throw std::invalid_argument("order must be 4 (RK4), 5 or 0 (auto), got " + std::to_string(o.order));
    if (o.order == 0 && o.substeps % 2 != 0)
      throw std::invalid_argument("the auto integrator needs an even number of substeps (2 RK4 substeps per "
                                  "5th-order step), got " + std::to_string(o.substeps));
    if (NB > 0 && track == nullptr) throw std::invalid_argument("a plant with a moving base needs its track");
    for (int i = 0; i < NM; ++i) {
      lower_[i] = t.joints[static_cast<std::size_t>(NB + i)].lower;
      upper_[i] = t.joints[static_cast<std::size_t>(NB + i)].upper;
    }
    for (const TreeCoupledLimit& c : t.coupled) {
      if (n_coupled_ == kMaxCoupled) throw std::invalid_argument("too many coupled limits in tree '" + t.name + "'");
      coupled_[n_coupled_++] = Coupled{c.a - NB, c.b - NB, c.lower, c.upper};
    }
  }

  Dynamics& dynamics() noexcept { return dyn_; }
  const PlantOptions& options() const noexcept { return opt_; }

  void reset(const MotorVector& q0, const MotorVector& qd0) noexcept {
    q_ = q0;
    qd_ = qd0;
    tau_.setZero();
    tick_ = 0;
  }

  // Exact sensing: the state itself, and the base at this tick.
  void read(MotorVector* q, MotorVector* qd, TorsoState* base) const noexcept {
    *q = q_;
    *qd = qd_;
    *base = base_at(stride() * tick_);
  }
  void truth(MotorVector* q, MotorVector* qd, TorsoState* base) const noexcept { read(q, qd, base); }

  void write(const MotorVector& tau) noexcept { tau_ = tau; }
  void write(const PlantCommand<NM>& u) noexcept { tau_ = u.tau; }

  // Advances one control period dt [s] under the held torque. M0, b0: M and b at the current
  // state from an identical model (saves the first evaluation), or nullptr.
  void advance(double dt, const MotorMatrix* M0 = nullptr, const MotorVector* b0 = nullptr) noexcept {
    const double h = dt / opt_.substeps;
    if (opt_.order == 0) {  // auto: the 5th-order steps, unless a stop acts in the period
      if (!(opt_.joint_limits && on_a_stop())) {
        const MotorVector q0 = q_, qd0 = qd_;
        bool stopped = false;
        for (int n = 0; n < opt_.substeps / 2 && !stopped; ++n) {
          const bool coupled = rk5_step(n, 2.0 * h, M0, b0);
          stopped = opt_.joint_limits && (coupled || on_a_stop());
        }
        if (!stopped) {
          ++tick_;
          return;
        }
        q_ = q0;  // a stop acted: the period again on RK4 substeps, the stops' timing theirs
        qd_ = qd0;
      }
      rk4_period(h, M0, b0);
      return;
    }
    if (opt_.order == 5) {
      for (int n = 0; n < opt_.substeps; ++n) rk5_step(n, h, M0, b0);
      ++tick_;
      return;
    }
    rk4_period(h, M0, b0);
  }

  // Bit mask of the motors on a position limit.
  std::uint8_t at_limit(const MotorVector& q) const noexcept { return joints_at_limit<NM>(q, lower_, upper_); }

 private:
  // The period's n-th 5th-order step, of length h (the track's rows from this tick's first + 4 n);
  // M0, b0 as in advance, for n = 0. True if a coupled stop acted after it.
  bool rk5_step(int n, double h, const MotorMatrix* M0, const MotorVector* b0) noexcept {
    const long j = stride() * tick_ + 4L * n;
    TorsoState at[5];
    for (int k = 0; k < 5; ++k) at[k] = base_at(j + k);
    const MotorVector a1 = (n == 0 && M0 && b0) ? solve_locked<NM>(*M0, tau_ - *b0, 0) : dyn_.forward(q_, qd_, at[0], tau_);
    rk5_substep_with_stops<NM>(&q_, &qd_, h, opt_.joint_limits, lower_, upper_, a1,
                               [&](int quarter, const MotorVector& q, const MotorVector& v, std::uint8_t locked) {
                                 return dyn_.forward(q, v, at[quarter], tau_, locked);
                               });
    return opt_.joint_limits && coupled_stops();
  }

  // One period of `substeps` RK4 substeps of length h.
  void rk4_period(double h, const MotorMatrix* M0, const MotorVector* b0) noexcept {
    for (int n = 0; n < opt_.substeps; ++n) {
      const long j = stride() * tick_ + 2L * n;
      const TorsoState s0 = base_at(j), sm = base_at(j + 1), s1 = base_at(j + 2);
      const TorsoState* at[3] = {&s0, &sm, &s1};
      const MotorVector a1 = (n == 0 && M0 && b0) ? solve_locked<NM>(*M0, tau_ - *b0, 0) : dyn_.forward(q_, qd_, s0, tau_);
      rk4_substep_with_stops<NM>(&q_, &qd_, h, opt_.joint_limits, lower_, upper_, a1,
                                 [&](int stage, const MotorVector& q, const MotorVector& v, std::uint8_t locked) {
                                   return dyn_.forward(q, v, *at[stage], tau_, locked);
                                 });
      if (opt_.joint_limits) coupled_stops();
    }
    ++tick_;
  }

  // A motor on (or past) a limit, or a coupled difference on one: where a stop may act.
  bool on_a_stop() const noexcept {
    if (joints_at_limit<NM>(q_, lower_, upper_)) return true;
    for (int n = 0; n < n_coupled_; ++n) {
      const Coupled& c = coupled_[n];
      const double g = q_[c.b] - q_[c.a];
      if (!(g > c.lower && g < c.upper)) return true;
    }
    return false;
  }

  // The coupled (difference) stops, inelastic; then the motors' own stops again. True if one acted.
  bool coupled_stops() noexcept {
    bool acted = false;
    for (int n = 0; n < n_coupled_; ++n) {
      const Coupled& c = coupled_[n];
      const double g = q_[c.b] - q_[c.a], gd = qd_[c.b] - qd_[c.a];
      const double over = g > c.upper ? g - c.upper : (g < c.lower ? g - c.lower : 0.0);
      if (over == 0.0) continue;
      acted = true;
      q_[c.a] += 0.5 * over;
      q_[c.b] -= 0.5 * over;
      if ((over > 0.0 && gd > 0.0) || (over < 0.0 && gd < 0.0)) {
        qd_[c.a] += 0.5 * gd;
        qd_[c.b] -= 0.5 * gd;
      }
      for (int i : {c.a, c.b}) inelastic_stop(&q_[i], &qd_[i], lower_[i], upper_[i]);
    }
    return acted;
  }

  long stride() const noexcept { return track_rows_per_step(opt_.order) * opt_.substeps; }
  TorsoState base_at(long j) const noexcept {
    if constexpr (NB == 0) {
      return TorsoState{};
    } else {
      return track_->at(j < track_->rows ? j : track_->rows - 1);
    }
  }

  Dynamics dyn_;
  PlantOptions opt_;
  const TorsoTrack* track_;
  MotorVector q_ = MotorVector::Zero(), qd_ = MotorVector::Zero(), tau_ = MotorVector::Zero();
  MotorVector lower_, upper_;
  struct Coupled {
    int a, b;
    double lower, upper;
  };
  static constexpr int kMaxCoupled = 4;
  Coupled coupled_[kMaxCoupled] = {};
  int n_coupled_ = 0;
  long tick_ = 0;
};

}  // namespace gazectl::sim
