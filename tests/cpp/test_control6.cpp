// The sliding-mode law for N joints (control.hpp's smc_law_n<N>, ReferenceDifferentiatorN<N>) at
// N = 6 (the stereo head): eq. 32 evaluated directly, the neck/eye gain split (joints 0-2 / 3-5),
// saturation and its mask, non-finite input; smc_law_n<5> bit-identical to the 5-joint smc_law;
// the 6-joint differentiator; the controller's update_torques against the law by hand on
// T^T M T, T^T b, clamped per motor.
#include <random>

#include "check.hpp"
#include "controller_rig.hpp"
#include "gazectl/control.hpp"

using namespace gazectl;
using V6 = Eigen::Matrix<double, 6, 1>;
using M6 = Eigen::Matrix<double, 6, 6>;

static M6 random_spd(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  M6 A;
  for (int i = 0; i < 36; ++i) A.data()[i] = u(rng);
  return A * A.transpose() * 0.01 + M6::Identity() * 1e-3;
}

static V6 rv(std::mt19937& rng, double s) {
  std::uniform_real_distribution<double> u(-s, s);
  V6 v;
  for (int i = 0; i < 6; ++i) v[i] = u(rng);
  return v;
}

// iCub's stereo head with the left eye's pan motor weaker than the right's (each motor's own limit).
static StereoHead uneven_pans() {
  StereoHead s = icub_stereo();
  s.left.joints[kEyePan].effort_limit = 0.3;
  s.finalize();
  return s;
}

// Torque limits per MOTOR. Old code: the stereo law clamped the version and vergence generalised
// forces at the smaller pan limit L, so a pan motor got 0.5 tau_version -+ tau_vergence, up to
// 1.5 L. Here, with huge M or gains: every |tau_i| <= motor i's effort limit (read from the head
// model), the saturated mask is exactly the motors whose unclamped torque exceeds it, and each
// torque equals T^-T of the law computed by hand with smc_law_n on T^T M T, T^T b (T built by hand),
// clamped at its motor's limit; without torque limits, the unclamped one.
template <class R>
static void test_torque_limits_per_motor(const typename R::Head& h, double scale) {
  using rig::MotorMat;
  using rig::MotorVec;
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const MotorVec<R> effort = rig::effort_limits<R>(h);
  long saturated = 0, n_free = 0, pan_saturated = 0;
  double worst = 0.0;
  for (long k = 0; k < check::scaled(3000, scale); ++k) {
    ControllerConfig cfg;
    cfg.feedforward = k % 2;
    cfg.torque_limits = k % 5 != 0;
    cfg.law.switching = static_cast<SwitchFunction>(k % 3);
    const double gain = (k / 2) % 2 ? 1.0 : 1e3;  // huge gains, or huge M below
    cfg.law.neck.k *= gain;
    cfg.law.eye.k *= gain;
    typename R::Controller c(h, cfg);
    // The limits it reports are each motor's own (+inf without torque limits).
    CHECK(c.effort_limits() == (cfg.torque_limits ? effort : MotorVec<R>::Constant(std::numeric_limits<double>::infinity())));
    c.look_at_point(testing_util::random_target(rng, R::model(h, 0), 0.3, 2.0, deg2rad(60), deg2rad(40)));
    const MotorMat<R> M = rig::random_spd<R::NM>(rng, gain > 1.0 ? 1e-4 : std::pow(10.0, -4.0 + 5.0 * std::abs(U(rng))));
    MotorVec<R> bias;
    for (int i = 0; i < R::NM; ++i) bias[i] = 0.2 * effort[i] * U(rng);
    const rig::Vec<R> q = rig::random_posture<R>(rng, h, 0.6);
    rig::Vec<R> qd;
    for (int i = 0; i < R::N; ++i) qd[i] = 0.5 * U(rng);
    const auto m = rig::meas<R>(q, qd);
    c.update(m);  // a history for the feedforward
    const auto& u = c.update_torques(m, M, bias);
    const rig::HandTorques<R> ref = rig::hand_torques<R>(cfg.law, m, u, M, bias, effort, cfg.feedforward);
    CHECK(u.measurement_ok && u.tau.allFinite());
    for (int i = 0; i < R::NM; ++i) {
      const double scale_i = 1e-12 * std::max(1.0, std::abs(ref.raw[i]));
      if (cfg.torque_limits) {
        CHECK_MSG(std::abs(u.tau[i]) <= effort[i], "%s motor %d: |tau| %.9g above its limit %.9g", R::kName, i, u.tau[i], effort[i]);
        const bool clamped = (u.saturated >> i) & 1u;
        if (std::abs(std::abs(ref.raw[i]) - effort[i]) > scale_i)  // not on the boundary itself
          CHECK_MSG(clamped == bool((ref.mask >> i) & 1u), "%s motor %d: saturated bit %d, by hand %d", R::kName, i, clamped,
                    int((ref.mask >> i) & 1u));
        const double e = std::abs(u.tau[i] - ref.clamped[i]);
        CHECK_MSG(e <= scale_i, "%s motor %d: tau %.17g, by hand %.17g", R::kName, i, u.tau[i], ref.clamped[i]);
        if (clamped) {
          ++saturated;
          if (i >= 4) ++pan_saturated;
        } else {
          ++n_free;
          worst = std::max(worst, e / std::max(1.0, std::abs(ref.raw[i])));
        }
      } else {
        CHECK(u.saturated == 0);
        CHECK_MSG(std::abs(u.tau[i] - ref.raw[i]) <= scale_i, "%s motor %d: unlimited tau %.17g, by hand %.17g", R::kName, i,
                  u.tau[i], ref.raw[i]);
      }
    }
    // tau_control is the generalised force of the motor torques: T^T tau.
    CHECK((u.tau_control - R::T().transpose() * u.tau).cwiseAbs().maxCoeff() <= 1e-12 * std::max(1.0, u.tau.cwiseAbs().maxCoeff()));
  }
  CHECK_MSG(saturated > 100 && n_free > 100 && pan_saturated > 50, "%s: %ld saturated, %ld free, %ld pan-saturated", R::kName,
            saturated, n_free, pan_saturated);
  std::printf("%s torque limits per motor: %ld clamped (%ld pan), %ld free within %.2e of the law by hand\n", R::kName,
              saturated, pan_saturated, n_free, worst);
}

int main(int argc, char** argv) {
  const double scale = check::cases_scale(argc, argv);
  std::mt19937 rng(42);
  SmcParams p;
  p.neck = {3.5, 15.0, 0.1};
  p.eye = {7.0, 30.0, 0.2};
  const V6 inf = V6::Constant(std::numeric_limits<double>::infinity());
  // eq. 32 by hand, with and without feedforward, every switching function
  double worst = 0.0;
  for (long n = 0; n < check::scaled(300, scale); ++n) {
    p.switching = static_cast<SwitchFunction>(n % 3);
    const V6 q = rv(rng, 1.0), qd = rv(rng, 2.0), qdes = rv(rng, 1.0), b = rv(rng, 0.5), qdd = rv(rng, 3.0),
             qdf = rv(rng, 1.0);
    const M6 M = random_spd(rng);
    const bool ff = n % 2;
    const auto o = ff ? smc_law_n<6>(p, q, qd, qdes, M, b, inf, &qdf, &qdd) : smc_law_n<6>(p, q, qd, qdes, M, b, inf);
    V6 acc, S;
    for (int i = 0; i < 6; ++i) {
      const SmcGains& g = i < 3 ? p.neck : p.eye;
      const double ed = (ff ? qdf[i] : 0.0) - qd[i];
      S[i] = ed + g.lambda * (qdes[i] - q[i]);
      acc[i] = (ff ? qdd[i] : 0.0) + g.lambda * ed + g.k * switch_function(p.switching, S[i], g.eps);
    }
    const V6 tau = M * acc + b;
    worst = std::max(worst, (o.tau - tau).cwiseAbs().maxCoeff());
    CHECK(o.valid && o.saturated == 0);
    CHECK((o.S - S).cwiseAbs().maxCoeff() == 0.0);
  }
  CHECK(worst < 1e-12);
  // The gain split: a unit error on joint 3 and on joint 2 with M = I, b = 0, sat far outside the layer.
  {
    p.switching = SwitchFunction::Saturation;
    V6 e = V6::Zero();
    e[2] = 1.0;
    e[5] = 1.0;
    const auto o = smc_law_n<6>(p, V6::Zero(), V6::Zero(), e, M6::Identity(), V6::Zero(), inf);
    CHECK(o.tau[2] == p.neck.k && o.tau[5] == p.eye.k);
    CHECK(o.S[2] == p.neck.lambda && o.S[5] == p.eye.lambda);
  }
  // Saturation: mask bit 5 (vergence), bit 0.
  {
    V6 lim = V6::Constant(1.0), e = V6::Zero();
    e[0] = -10.0;
    e[5] = 10.0;
    const auto o = smc_law_n<6>(p, V6::Zero(), V6::Zero(), e, M6::Identity() * 10.0, V6::Zero(), lim);
    CHECK(o.tau[5] == 1.0 && o.tau[0] == -1.0);
    CHECK(o.saturated == ((1u << 5) | 1u));
  }
  // Non-finite input: no command.
  {
    V6 q = V6::Zero();
    q[4] = std::numeric_limits<double>::quiet_NaN();
    const auto o = smc_law_n<6>(p, q, V6::Zero(), V6::Zero(), M6::Identity(), V6::Zero(), inf);
    CHECK(!o.valid && o.tau.isZero() && o.S.isZero());
  }
  // smc_law_n<5> is the 5-joint law, bit for bit.
  for (long n = 0; n < check::scaled(100, scale); ++n) {
    p.switching = static_cast<SwitchFunction>(n % 3);
    JointVector q = rv(rng, 1.0).head<5>(), qd = rv(rng, 2.0).head<5>(), qdes = rv(rng, 1.0).head<5>(),
                b = rv(rng, 0.5).head<5>(), lim = JointVector::Constant(0.05);
    const JointMatrix M = random_spd(rng).topLeftCorner<5, 5>();
    const SmcOutput a = smc_law(p, q, qd, qdes, M, b, lim);
    const SmcOutputN<5> c = smc_law_n<5>(p, q, qd, qdes, M, b, lim);
    CHECK(a.tau == c.tau && a.S == c.S && a.saturated == c.saturated);
  }
  // The 6-joint differentiator: exact on a quadratic, restarts on a step.
  {
    ReferenceDifferentiatorN<6> d;
    const double dt = 1e-3;
    const V6 a = rv(rng, 1.0), v = rv(rng, 1.0), c0 = rv(rng, 1.0);
    ReferenceDerivativesN<6> r;
    for (int k = 0; k < 5; ++k) {
      const double t = k * dt;
      r = d.update(c0 + v * t + 0.5 * a * t * t, dt, V6::Constant(1.0));
    }
    const double t = 4 * dt;
    CHECK((r.qd - (v + a * t)).cwiseAbs().maxCoeff() < 1e-9);
    CHECK((r.qdd - a).cwiseAbs().maxCoeff() < 1e-6);
    V6 jump = c0;
    jump[4] += 1.0;
    r = d.update(jump, dt, V6::Constant(0.1));
    CHECK(r.restarted == (1u << 4) && r.qd[4] == 0.0 && r.qdd[4] == 0.0);
  }
  test_torque_limits_per_motor<rig::StereoRig>(icub_stereo(), scale);
  test_torque_limits_per_motor<rig::StereoRig>(uneven_pans(), scale);
  test_torque_limits_per_motor<rig::MonoRig>(icub(), scale);
  return check::finish("test_control6");
}
