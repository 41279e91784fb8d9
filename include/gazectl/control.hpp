// gazectl: the sliding-mode joint controller of Alshakhs et al. (IEEE Access 2023, Sec. II-C,
// eqs. 28-34), as a pure function a robot can feed from its own dynamics library.
//
// Per joint, with J~ = q_des - q and J~' = qd_des - qd (qd_des = 0 without feedforward):
//   S   = J~' + lambda J~                                           (eq. 28)
//   tau = M(q) (qdd_ff + lambda J~' + k sw(S)) + b(q, qd),  b = C(q, qd) qd + G(q)   (eq. 32)
// where qdd_ff = qdd_des with feedforward and 0 without (eq. 32 assumes a constant desired state).
// With the plant M qdd + b = tau and no saturation this gives S' = -k sw(S) exactly (eq. 34).
// lambda, k and eps are separate for the neck (joints 0-2) and the eyes (3-4; 3-5 for the
// 6-joint stereo head: smc_law_n<6>, ReferenceDifferentiatorN<6>).
//
// Units: lambda [1/s]; S, eps [rad/s]; k [rad/s^2]; tau [N m].
//
// `validate` (throws std::invalid_argument naming the field) sits at the boundary; `smc_law` and
// `ReferenceDifferentiator::update` are noexcept, allocation-free and bounded in time.
#pragma once

#include "gazectl/model.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace gazectl {

using JointMatrix = Eigen::Matrix<double, kJoints, kJoints>;

// The switching function of the reaching term k sw(S).
enum class SwitchFunction : std::uint8_t {
  Sign = 0,        // sign(S): the ideal law; at a finite control rate it chatters (S crosses 0 every tick)
  Saturation = 1,  // sat(S / eps): the boundary layer of Slotine & Li; continuous (the default)
  Paper = 2,       // eq. 33 as printed: S inside |S| <= eps, sign(S) outside. Discontinuous at
                   // |S| = eps (it jumps from eps to 1) unless eps = 1, where it equals sat(S)
};

inline const char* switch_name(SwitchFunction f) noexcept {
  switch (f) {
    case SwitchFunction::Sign: return "sign";
    case SwitchFunction::Saturation: return "sat";
    case SwitchFunction::Paper: return "paper";
  }
  return "unknown";
}

// Boundary-layer half-width eps [rad/s], the same for the neck and the eyes with the paper's gains.
// Inside the layer sat(S/eps) makes the reaching term linear, S' = -(k/eps) S, so eps sets a pole at
// k/eps: 150 1/s for the neck (k = 15), 300 1/s for the eyes (k = 30). That is
//  * ~40x faster than the sliding surface's own pole lambda (3.5, 7 1/s): the response stays the
//    paper's (reach the surface, then slide along it with time constant 1/lambda);
//  * slow against a 1 kHz sampling (k T / eps = 0.15 and 0.3, well below the discrete stability
//    bound 2 and below ~1, where a held torque starts to overshoot): no chattering at 1 kHz.
// In joint terms a joint at rest enters the layer eps/lambda from its goal: 1.6 deg (neck), 0.8 deg
// (eyes). Gains much larger than the paper's need eps scaled with k to keep k T / eps small.
constexpr double kDefaultNeckEps = 0.1;
constexpr double kDefaultEyeEps = 0.1;

struct SmcGains {
  double lambda = 0.0;  // slope of the sliding surface [1/s]
  double k = 0.0;       // reaching gain [rad/s^2]
  double eps = 0.0;     // boundary-layer half-width [rad/s] (used by Saturation and Paper)
};

struct SmcParams {
  SmcGains neck{3.5, 15.0, kDefaultNeckEps};  // the paper's neck gains (Sec. III)
  SmcGains eye{7.0, 30.0, kDefaultEyeEps};    // the paper's eye gains: twice the neck's
  SwitchFunction switching = SwitchFunction::Saturation;
};

// The law's output for N joints (N <= 8: the masks are 8 bits). SmcOutput: the 5-joint one.
template <int N>
struct SmcOutputN {
  static_assert(N >= 1 && N <= 8, "1..8 joints (8-bit masks)");
  using Vector = Eigen::Matrix<double, N, 1>;
  Vector tau = Vector::Zero();  // [N m], within +-effort_limit
  Vector S = Vector::Zero();    // sliding variable [rad/s]
  std::uint8_t saturated = 0;   // bit i set: tau_i was clamped at its effort limit
  bool valid = true;  // false: a non-finite input; then tau = 0 and S = 0 (no command, never NaN)
};
using SmcOutput = SmcOutputN<kJoints>;

namespace detail {

[[noreturn]] inline void fail_param(const std::string& field, double value, const std::string& allowed) {
  std::ostringstream os;
  os.precision(17);
  os << "invalid controller parameter: " << field << " = " << value << "; allowed: " << allowed;
  throw std::invalid_argument(os.str());
}

inline void check_gain(const std::string& field, double v, const char* unit) {
  if (!(std::isfinite(v) && v > 0.0)) fail_param(field, v, std::string("a finite number > 0 ") + unit);
}

}  // namespace detail

// Validates the parameters; throws std::invalid_argument naming the field and the value.
inline void validate(const SmcParams& p) {
  detail::check_gain("neck.lambda", p.neck.lambda, "[1/s]");
  detail::check_gain("neck.k", p.neck.k, "[rad/s^2]");
  detail::check_gain("neck.eps", p.neck.eps, "[rad/s]");
  detail::check_gain("eye.lambda", p.eye.lambda, "[1/s]");
  detail::check_gain("eye.k", p.eye.k, "[rad/s^2]");
  detail::check_gain("eye.eps", p.eye.eps, "[rad/s]");
  const auto s = static_cast<unsigned>(p.switching);
  if (s > 2u) detail::fail_param("switching", s, "0 (sign), 1 (sat) or 2 (paper)");
}

// Validates torque limits: each > 0, +inf allowed (no limit); throws std::invalid_argument.
inline void validate_effort_limit(const JointVector& effort_limit) {
  for (int i = 0; i < kJoints; ++i)
    if (!(effort_limit[i] > 0.0))
      detail::fail_param(std::string("effort_limit[") + std::to_string(i) + "] (" + joint_name(i) + ")",
                         effort_limit[i], "a number > 0 [N m] or +inf (no limit)");
}

// The model's effort limits [N m].
inline JointVector effort_limits(const HeadModel& m) noexcept {
  JointVector v;
  for (int i = 0; i < kJoints; ++i) v[i] = m.joints[i].effort_limit;
  return v;
}

// No torque limit: +inf for every joint.
inline JointVector no_effort_limit() noexcept {
  return JointVector::Constant(std::numeric_limits<double>::infinity());
}

namespace detail {

// The law's torque M acc + bias, clamped at the effort limits (the saturated bits set).
template <int N>
inline void torque_from_acceleration(const Eigen::Matrix<double, N, N>& M, const Eigen::Matrix<double, N, 1>& acc,
                                     const Eigen::Matrix<double, N, 1>& bias,
                                     const Eigen::Matrix<double, N, 1>& effort_limit, SmcOutputN<N>* out) noexcept {
  out->tau.noalias() = M * acc;
  out->tau += bias;
  for (int i = 0; i < N; ++i) {
    const double lim = effort_limit[i];
    if (out->tau[i] > lim) {
      out->tau[i] = lim;
      out->saturated |= static_cast<std::uint8_t>(1u << i);
    } else if (out->tau[i] < -lim) {
      out->tau[i] = -lim;
      out->saturated |= static_cast<std::uint8_t>(1u << i);
    }
  }
}

template <int N>
inline bool law_inputs_finite(const Eigen::Matrix<double, N, 1>& q, const Eigen::Matrix<double, N, 1>& qd,
                              const Eigen::Matrix<double, N, 1>& q_des, const Eigen::Matrix<double, N, N>& M,
                              const Eigen::Matrix<double, N, 1>& bias, const Eigen::Matrix<double, N, 1>* qd_des,
                              const Eigen::Matrix<double, N, 1>* qdd_des) noexcept {
  return q.allFinite() && qd.allFinite() && q_des.allFinite() && M.allFinite() && bias.allFinite() &&
         (qd_des == nullptr || qd_des->allFinite()) && (qdd_des == nullptr || qdd_des->allFinite());
}

}  // namespace detail

// sw(S) of the reaching term; eps > 0 (unused by Sign).
inline double switch_function(SwitchFunction f, double s, double eps) noexcept {
  switch (f) {
    case SwitchFunction::Sign:
      return s > 0.0 ? 1.0 : (s < 0.0 ? -1.0 : 0.0);
    case SwitchFunction::Saturation: {
      const double x = s / eps;
      return x > 1.0 ? 1.0 : (x < -1.0 ? -1.0 : x);
    }
    case SwitchFunction::Paper:
      // eq. 33 as printed (its last case reads "S < eps", a typo for S < -eps).
      return s > eps ? 1.0 : (s < -eps ? -1.0 : s);
  }
  return 0.0;
}

namespace detail {

// The joint-space law shared by both laws: per joint e = q_des - q, e' = qd_des - qd, S = e' + lambda e;
// the commanded acceleration accel(gains, e, e', S, qdd_ff); tau = M acc + bias, clamped.
template <int N, class Accel>
inline SmcOutputN<N> joint_law(const Eigen::Matrix<double, N, 1>& q, const Eigen::Matrix<double, N, 1>& qd,
                               const Eigen::Matrix<double, N, 1>& q_des, const Eigen::Matrix<double, N, N>& M,
                               const Eigen::Matrix<double, N, 1>& bias, const Eigen::Matrix<double, N, 1>& effort_limit,
                               const Eigen::Matrix<double, N, 1>* qd_des, const Eigen::Matrix<double, N, 1>* qdd_des,
                               const SmcParams& p, Accel accel) noexcept {
  SmcOutputN<N> out;
  if (!law_inputs_finite<N>(q, qd, q_des, M, bias, qd_des, qdd_des)) {
    out.valid = false;
    return out;
  }
  Eigen::Matrix<double, N, 1> acc;
  for (int i = 0; i < N; ++i) {
    const SmcGains& g = i < kNeckJoints ? p.neck : p.eye;
    const double e = q_des[i] - q[i];
    const double ed = (qd_des ? (*qd_des)[i] : 0.0) - qd[i];
    const double s = ed + g.lambda * e;
    out.S[i] = s;
    acc[i] = accel(g, e, ed, s, qdd_des ? (*qdd_des)[i] : 0.0);
  }
  torque_from_acceleration<N>(M, acc, bias, effort_limit, &out);
  return out;
}

}  // namespace detail

// The law (eqs. 28, 32, 33) at one instant, for N joints: joints 0-2 take the neck gains, the
// others the eye gains (N = 5: the one-eye head; N = 6: the stereo head, eye tilt, version and
// vergence). `M` the joint-space mass matrix (both triangles), `bias` = C(q, qd) qd + G(q),
// `effort_limit` the torque bounds (+inf: none). `qd_des` and `qdd_des` are the feedforward;
// nullptr means zero (the paper). Preconditions: `p` passed `validate`, every effort limit > 0.
template <int N>
inline SmcOutputN<N> smc_law_n(const SmcParams& p, const Eigen::Matrix<double, N, 1>& q,
                               const Eigen::Matrix<double, N, 1>& qd, const Eigen::Matrix<double, N, 1>& q_des,
                               const Eigen::Matrix<double, N, N>& M, const Eigen::Matrix<double, N, 1>& bias,
                               const Eigen::Matrix<double, N, 1>& effort_limit,
                               const Eigen::Matrix<double, N, 1>* qd_des = nullptr,
                               const Eigen::Matrix<double, N, 1>* qdd_des = nullptr) noexcept {
  // the commanded joint acceleration qdd_ff + lambda J~' + k sw(S)
  return detail::joint_law<N>(q, qd, q_des, M, bias, effort_limit, qd_des, qdd_des, p,
                              [&p](const SmcGains& g, double, double ed, double s, double ff) {
                                return ff + g.lambda * ed + g.k * switch_function(p.switching, s, g.eps);
                              });
}

// A computed-torque PD of the same bandwidth as the sliding-mode law, the baseline a control engineer
// would try first: per joint
//   tau = M(q) (qdd_ff + kd J~' + kp J~) + b(q, qd),   kp = lambda k / eps,  kd = lambda + k / eps
// On the exact model the error obeys J~'' + kd J~' + kp J~ = 0: poles at -lambda and -k/eps, the
// poles the sliding-mode law has inside its boundary layer (S' = -(k/eps) S on S = J~' + lambda J~),
// so both laws are the same linear controller near the goal. They differ far from it: the
// sliding-mode law's reaching term saturates at k (a velocity-bounded approach, speed -> k/lambda),
// the PD's acceleration grows with the error (a large step asks for kp times it and saturates the
// motors). The same signature and output as smc_law_n; S is reported as J~' + lambda J~.
template <int N>
inline SmcOutputN<N> computed_torque_pd_n(const SmcParams& p, const Eigen::Matrix<double, N, 1>& q,
                               const Eigen::Matrix<double, N, 1>& qd, const Eigen::Matrix<double, N, 1>& q_des,
                               const Eigen::Matrix<double, N, N>& M, const Eigen::Matrix<double, N, 1>& bias,
                               const Eigen::Matrix<double, N, 1>& effort_limit,
                               const Eigen::Matrix<double, N, 1>* qd_des = nullptr,
                               const Eigen::Matrix<double, N, 1>* qdd_des = nullptr) noexcept {
  return detail::joint_law<N>(q, qd, q_des, M, bias, effort_limit, qd_des, qdd_des, p,
                              [](const SmcGains& g, double e, double ed, double, double ff) {
                                const double p2 = g.k / g.eps;
                                return ff + (g.lambda + p2) * ed + g.lambda * p2 * e;
                              });
}

// The 5-joint law (the one-eye head): smc_law_n<5>.
inline SmcOutput smc_law(const SmcParams& p, const JointVector& q, const JointVector& qd, const JointVector& q_des,
                         const JointMatrix& M, const JointVector& bias, const JointVector& effort_limit,
                         const JointVector* qd_des = nullptr, const JointVector* qdd_des = nullptr) noexcept {
  return smc_law_n<kJoints>(p, q, qd, q_des, M, bias, effort_limit, qd_des, qdd_des);
}

// Feedforward for a desired posture that arrives one sample per control tick (from the IK):
// backward finite differences, exact for a quadratic in time, unfiltered (the IK output is smooth
// to ~1e-12 rad, so there is no noise to filter and a filter would only add lag):
//   qd_des  = (3 q_k - 4 q_{k-1} + q_{k-2}) / (2 dt)      qdd_des = (q_k - 2 q_{k-1} + q_{k-2}) / dt^2
// A step is not a trajectory: where |q_k - q_{k-1}| exceeds `max_step` (the caller passes the
// joint's velocity limit times dt), differentiating would command an impulse, so the joint's
// history restarts at q_k with zero derivatives; the first sample after a restart gives the
// one-sided difference (q_k - q_{k-1}) / dt and qdd_des = 0.
template <int N>
struct ReferenceDerivativesN {
  static_assert(N >= 1 && N <= 8, "1..8 joints (8-bit masks)");
  using Vector = Eigen::Matrix<double, N, 1>;
  Vector qd = Vector::Zero();   // [rad/s]
  Vector qdd = Vector::Zero();  // [rad/s^2]
  std::uint8_t restarted = 0;   // bit i set: joint i's history restarted (a step) this tick
};

// For N joints; ReferenceDifferentiator: the 5-joint one.
template <int N>
class ReferenceDifferentiatorN {
 public:
  using Vector = Eigen::Matrix<double, N, 1>;

  void reset() noexcept {
    for (int i = 0; i < N; ++i) samples_[i] = 0;
  }

  ReferenceDerivativesN<N> update(const Vector& q_des, double dt, const Vector& max_step) noexcept {
    ReferenceDerivativesN<N> d;
    const double inv_dt = 1.0 / dt;
    for (int i = 0; i < N; ++i) {
      const double x = q_des[i];
      if (samples_[i] > 0 && !(std::abs(x - h1_[i]) <= max_step[i])) {
        samples_[i] = 0;
        d.restarted |= static_cast<std::uint8_t>(1u << i);
      }
      if (samples_[i] == 1) {
        d.qd[i] = (x - h1_[i]) * inv_dt;
      } else if (samples_[i] >= 2) {
        d.qd[i] = (3.0 * x - 4.0 * h1_[i] + h2_[i]) * (0.5 * inv_dt);
        d.qdd[i] = (x - 2.0 * h1_[i] + h2_[i]) * (inv_dt * inv_dt);
      }
      h2_[i] = h1_[i];
      h1_[i] = x;
      if (samples_[i] < 2) ++samples_[i];
    }
    return d;
  }

 private:
  Vector h1_ = Vector::Zero(), h2_ = Vector::Zero();  // q_des at k-1, k-2
  int samples_[N] = {};                               // usable past samples (0..2)
};

using ReferenceDerivatives = ReferenceDerivativesN<kJoints>;
using ReferenceDifferentiator = ReferenceDifferentiatorN<kJoints>;

}  // namespace gazectl
