// The sliding-mode law for N joints (control.hpp's smc_law_n<N>, ReferenceDifferentiatorN<N>) at
// N = 6 (the stereo head): eq. 32 evaluated directly, the neck/eye gain split (joints 0-2 / 3-5),
// saturation and its mask, non-finite input; smc_law_n<5> bit-identical to the 5-joint smc_law;
// the 6-joint differentiator; GazeController::update_stereo_torques against the law by hand.
#include <atomic>
#include <cstdlib>
#include <new>
#include <random>

#include "check.hpp"
#include "gazectl/control.hpp"
#include "gazectl/controller.hpp"

#include "alloc_counter.hpp"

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
  // GazeController::update_stereo_torques = update() + smc_law_n<6> with the head's limits.
  {
    const StereoHead s = icub_stereo();
    GazeController c(s, p);
    c.look_at_point(Vec3(-0.6, 0.1, 0.4));
    const V6 q = V6::Zero(), qd = V6::Zero(), b = rv(rng, 0.01);
    const M6 M = random_spd(rng);
    const StereoTorqueTick& t = c.update_stereo_torques(q, qd, M, b);
    const auto ref = smc_law_n<6>(p, q, qd, c.reference(), M, b, c.stereo_effort_limits());
    CHECK(t.smc.valid && t.smc.tau == ref.tau && t.q_des == c.reference());
    CHECK(c.stereo_effort_limits()[4] == std::min(s.right.joints[kEyePan].effort_limit, s.left.joints[kEyePan].effort_limit));
    V6 bad = q;
    bad[0] = std::numeric_limits<double>::infinity();
    CHECK(!c.update_stereo_torques(bad, qd, M, b).smc.valid);
    // The tick is allocation-free, with and without feedforward.
    ControllerOptions o;
    o.feedforward = true;
    GazeController cf(s, p, 1000.0, o);
    cf.look_at_point(Vec3(-0.6, -0.1, 0.3));
    c.look_at_point(Vec3(-0.6, -0.1, 0.3));
    g_allocations = 0;
    g_counting = true;
    double sum = 0.0;
    for (int k = 0; k < 100; ++k) {
      V6 qk = V6::Constant(1e-3 * k);
      sum += c.update_stereo_torques(qk, qd, M, b).smc.tau.sum() + cf.update_stereo_torques(qk, qd, M, b).smc.tau.sum();
    }
    g_counting = false;
    CHECK(std::isfinite(sum));
    CHECK_MSG(g_allocations.load() == 0, "%ld allocations", g_allocations.load());
  }
  return check::finish("test_control6");
}
