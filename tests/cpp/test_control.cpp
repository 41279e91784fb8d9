// The sliding-mode law (include/gazectl/control.hpp): agreement with a direct evaluation of eq. 32
// on random inputs, S' = -k sw(S) in closed loop with feedforward, torque saturation and its mask,
// the validation messages, non-finite input, the feedforward differentiator, and no heap use.
#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>

#include <Eigen/Cholesky>
#include <Eigen/QR>

#include "check.hpp"
#include "gazectl/control.hpp"
#include "gazectl/robots.hpp"

#include "alloc_counter.hpp"

using namespace gazectl;

namespace {

std::mt19937_64 rng(20230528);

double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }

JointVector random_vec(double a, double b) {
  JointVector v;
  for (int i = 0; i < kJoints; ++i) v[i] = uniform(a, b);
  return v;
}

// A random symmetric positive-definite "mass matrix", eigenvalues spread over ~4 decades like a
// head's (neck ~1e-2, eyes ~1e-6 kg m^2).
JointMatrix random_mass_matrix() {
  JointMatrix A;
  for (int r = 0; r < kJoints; ++r)
    for (int c = 0; c < kJoints; ++c) A(r, c) = uniform(-1.0, 1.0);
  Eigen::HouseholderQR<JointMatrix> qr(A);
  const JointMatrix Q = qr.householderQ();
  JointVector ev;
  for (int i = 0; i < kJoints; ++i) ev[i] = std::pow(10.0, uniform(-6.0, -1.5));
  return Q * ev.asDiagonal() * Q.transpose();
}

SmcParams random_params(SwitchFunction f) {
  SmcParams p;
  p.neck = SmcGains{uniform(0.5, 50.0), uniform(0.5, 500.0), uniform(0.01, 5.0)};
  p.eye = SmcGains{uniform(0.5, 200.0), uniform(0.5, 2000.0), uniform(0.01, 10.0)};
  p.switching = f;
  return p;
}

// sw written out from the paper, independently of switch_function.
double sw_direct(SwitchFunction f, double s, double eps) {
  if (f == SwitchFunction::Sign) return s == 0.0 ? 0.0 : std::copysign(1.0, s);
  if (f == SwitchFunction::Saturation) return std::clamp(s / eps, -1.0, 1.0);
  // eq. 33: +1 for S > eps, S for -eps <= S <= eps, -1 for S < -eps
  if (s > eps) return 1.0;
  if (s < -eps) return -1.0;
  return s;
}

double rel_err(const JointVector& a, const JointVector& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1e-300, b.cwiseAbs().maxCoeff());
}

const SwitchFunction kSwitches[] = {SwitchFunction::Sign, SwitchFunction::Saturation, SwitchFunction::Paper};

}  // namespace

// eq. 32 (and 28) evaluated term by term: tau_i = sum_j M_ij (lambda_j Jd_j + k_j sw(S_j)) + b_i.
static void test_law_matches_eq32(double scale) {
  double worst = 0.0;
  const long n = check::scaled(200000, scale);
  for (long c = 0; c < n; ++c) {
    const SwitchFunction f = kSwitches[c % 3];
    const SmcParams p = random_params(f);
    const JointVector q = random_vec(-1.5, 1.5), qd = random_vec(-10, 10);
    // Also S right at and around the layer boundary: q_des chosen so that |S| = eps exactly, or 0.
    JointVector q_des = random_vec(-1.5, 1.5);
    if (c % 7 == 0) {
      for (int i = 0; i < kJoints; ++i) {
        const SmcGains& g = i < 3 ? p.neck : p.eye;
        const double target_s = (c % 14 == 0) ? 0.0 : g.eps * (i % 2 ? 1.0 : -1.0);
        q_des[i] = q[i] + (target_s + qd[i]) / g.lambda;
      }
    }
    const JointMatrix M = random_mass_matrix();
    const JointVector b = random_vec(-2, 2);
    const SmcOutput o = smc_law(p, q, qd, q_des, M, b, no_effort_limit());
    JointVector tau = b, S;
    for (int j = 0; j < kJoints; ++j) {
      const SmcGains& g = j < 3 ? p.neck : p.eye;
      S[j] = (0.0 - qd[j]) + g.lambda * (q_des[j] - q[j]);  // eq. 28, qd_des = 0
    }
    for (int i = 0; i < kJoints; ++i) {
      for (int j = 0; j < kJoints; ++j) {
        const SmcGains& g = j < 3 ? p.neck : p.eye;
        tau[i] += M(i, j) * (g.lambda * (0.0 - qd[j]) + g.k * sw_direct(f, S[j], g.eps));
      }
    }
    CHECK(o.valid && o.saturated == 0);
    // The S that land exactly on a kink of sw may round to either side of it: compare S first,
    // then tau only where no S sits within rounding of a kink.
    const double es = rel_err(o.S, S);
    CHECK_MSG(es < 1e-13, "S differs by %g (case %ld)", es, c);
    bool near_kink = false;
    for (int j = 0; j < kJoints; ++j) {
      const double eps = j < 3 ? p.neck.eps : p.eye.eps;
      const double tol = 1e-12 * (std::abs(S[j]) + 1.0);
      if (std::abs(std::abs(S[j]) - eps) < tol || std::abs(S[j]) < tol) near_kink = true;
    }
    if (!near_kink) {
      const double e = rel_err(o.tau, tau);
      worst = std::max(worst, e);
      CHECK_MSG(e < 1e-12, "tau differs from eq. 32 by %g (case %ld, switch %s)", e, c, switch_name(f));
    }
  }
  std::printf("law vs direct eq. 32: %ld random cases, max relative difference %.3g\n", n, worst);
}

// The switching functions themselves: continuity of sat, the jump of eq. 33 at |S| = eps.
static void test_switch_functions() {
  using F = SwitchFunction;
  CHECK(switch_function(F::Sign, 0.0, 1.0) == 0.0 && switch_function(F::Sign, -1e-300, 1.0) == -1.0);
  CHECK(switch_function(F::Saturation, 0.05, 0.1) == 0.5 && switch_function(F::Saturation, -3.0, 0.1) == -1.0);
  const double eps = 0.1, d = 1e-12;
  CHECK(std::abs(switch_function(F::Saturation, eps + d, eps) - switch_function(F::Saturation, eps - d, eps)) < 1e-10);
  // eq. 33 as printed jumps from eps to 1 at S = eps (unless eps = 1, where it is sat(S)).
  CHECK(std::abs(switch_function(F::Paper, eps + d, eps) - switch_function(F::Paper, eps - d, eps) - (1.0 - eps)) < 1e-10);
  for (double s : {-2.0, -1.0, -0.3, 0.0, 0.4, 1.0, 3.0})
    CHECK(switch_function(F::Paper, s, 1.0) == switch_function(F::Saturation, s, 1.0));
}

// With feedforward and the plant M qdd + b = tau, the closed form gives S' = -k sw(S) exactly.
static void test_reaching_law_closed_form(double scale) {
  double worst = 0.0;
  const long n = check::scaled(100000, scale);
  for (long c = 0; c < n; ++c) {
    const SwitchFunction f = kSwitches[c % 3];
    const SmcParams p = random_params(f);
    const JointMatrix M = random_mass_matrix();
    const JointVector b = random_vec(-2, 2);
    const JointVector q = random_vec(-1.5, 1.5), qd = random_vec(-10, 10);
    const JointVector q_des = random_vec(-1.5, 1.5), qd_des = random_vec(-5, 5), qdd_des = random_vec(-50, 50);
    const SmcOutput o = smc_law(p, q, qd, q_des, M, b, no_effort_limit(), &qd_des, &qdd_des);
    const JointVector qdd = M.ldlt().solve(o.tau - b);  // the plant
    // S' = (qdd_des - qdd) + lambda (qd_des - qd)
    JointVector Sdot, expected;
    for (int i = 0; i < kJoints; ++i) {
      const SmcGains& g = i < 3 ? p.neck : p.eye;
      Sdot[i] = (qdd_des[i] - qdd[i]) + g.lambda * (qd_des[i] - qd[i]);
      expected[i] = -g.k * sw_direct(f, o.S[i], g.eps);
    }
    // Absolute tolerance relative to the acceleration scale (the terms that cancel are large).
    double scale_acc = 0.0;
    for (int i = 0; i < kJoints; ++i) {
      const SmcGains& g = i < 3 ? p.neck : p.eye;
      scale_acc = std::max({scale_acc, std::abs(qdd_des[i]), g.lambda * std::abs(qd_des[i] - qd[i]), g.k});
    }
    const double e = (Sdot - expected).cwiseAbs().maxCoeff() / scale_acc;
    worst = std::max(worst, e);
    CHECK_MSG(e < 1e-8, "S' + k sw(S) = %g (relative), case %ld", e, c);
  }
  std::printf("closed loop S' = -k sw(S) with feedforward: %ld random states, max relative residual %.3g\n", n, worst);
}

static void test_saturation(double scale) {
  const HeadModel m = icub();
  const JointVector lim = effort_limits(m);
  long saturated_cases = 0, free_joints = 0;
  const long n = check::scaled(50000, scale);
  for (long c = 0; c < n; ++c) {
    SmcParams p = random_params(kSwitches[c % 3]);
    p.neck.k *= 10;  // push some torques past the limits
    p.eye.k *= 300;
    const JointMatrix M = random_mass_matrix();
    const JointVector b = random_vec(-6, 6);
    const JointVector q = random_vec(-1, 1), qd = random_vec(-10, 10), q_des = random_vec(-1, 1);
    const SmcOutput free = smc_law(p, q, qd, q_des, M, b, no_effort_limit());
    const SmcOutput o = smc_law(p, q, qd, q_des, M, b, lim);
    for (int i = 0; i < kJoints; ++i) {
      const bool over = std::abs(free.tau[i]) > lim[i];
      const bool flagged = (o.saturated >> i) & 1u;
      CHECK_MSG(std::abs(o.tau[i]) <= lim[i], "|tau_%d| = %g above its limit %g", i, o.tau[i], lim[i]);
      CHECK_MSG(over == flagged, "joint %d: over %d, flagged %d", i, over, flagged);
      CHECK(over ? o.tau[i] == std::copysign(lim[i], free.tau[i]) : o.tau[i] == free.tau[i]);
      CHECK(o.S[i] == free.S[i]);
      free_joints += !over;
    }
    saturated_cases += o.saturated != 0;
  }
  CHECK(saturated_cases > n / 10 && free_joints > n / 10);
  std::printf("saturation: %ld cases, %ld with a clamped joint, %ld joints unclamped; all within limits and flagged\n",
              n, saturated_cases, free_joints);
}

static void test_validation() {
  SmcParams p;
  validate(p);  // the defaults are valid
  CHECK(p.neck.lambda == 3.5 && p.neck.k == 15.0 && p.eye.lambda == 7.0 && p.eye.k == 30.0);
  CHECK(p.switching == SwitchFunction::Saturation && p.neck.eps == kDefaultNeckEps && p.eye.eps == kDefaultEyeEps);
  auto with = [](auto edit) {
    SmcParams q;
    edit(q);
    return q;
  };
  CHECK_THROWS_WITH(validate(with([](SmcParams& q) { q.neck.lambda = -1.0; })), "neck.lambda = -1");
  CHECK_THROWS_WITH(validate(with([](SmcParams& q) { q.neck.k = 0.0; })), "neck.k = 0");
  CHECK_THROWS_WITH(validate(with([](SmcParams& q) { q.neck.eps = 0.0; })), "neck.eps = 0; allowed: a finite number > 0");
  CHECK_THROWS_WITH(validate(with([](SmcParams& q) { q.eye.lambda = std::nan(""); })), "eye.lambda = nan");
  CHECK_THROWS_WITH(validate(with([](SmcParams& q) { q.eye.k = std::numeric_limits<double>::infinity(); })), "eye.k = inf");
  CHECK_THROWS_WITH(validate(with([](SmcParams& q) { q.eye.eps = -0.5; })), "eye.eps = -0.5");
  CHECK_THROWS_WITH(validate(with([](SmcParams& q) { q.switching = static_cast<SwitchFunction>(7); })),
                    "switching = 7; allowed: 0 (sign), 1 (sat) or 2 (paper)");
  JointVector lim = JointVector::Ones();
  validate_effort_limit(lim);
  validate_effort_limit(no_effort_limit());
  lim[3] = 0.0;
  CHECK_THROWS_WITH(validate_effort_limit(lim), "effort_limit[3] (eye_tilt) = 0");
  lim[3] = std::nan("");
  CHECK_THROWS_WITH(validate_effort_limit(lim), "effort_limit[3] (eye_tilt) = nan");
}

static void test_non_finite_input() {
  const SmcParams p;
  const JointMatrix M = JointMatrix::Identity();
  const JointVector z = JointVector::Zero();
  JointVector bad = z;
  bad[2] = std::nan("");
  const JointVector lim = JointVector::Ones();
  const SmcOutput cases[] = {smc_law(p, bad, z, z, M, z, lim), smc_law(p, z, bad, z, M, z, lim),
                             smc_law(p, z, z, bad, M, z, lim), smc_law(p, z, z, z, M, bad, lim),
                             smc_law(p, z, z, z, M, z, lim, &bad, nullptr), smc_law(p, z, z, z, M, z, lim, nullptr, &bad)};
  for (const SmcOutput& o : cases) CHECK(!o.valid && o.tau.isZero(0.0) && o.S.isZero(0.0) && o.saturated == 0);
  JointMatrix Mb = M;
  Mb(1, 2) = std::numeric_limits<double>::infinity();
  const SmcOutput o = smc_law(p, z, z, z, Mb, z, lim);
  CHECK(!o.valid && o.tau.allFinite());
}

static void test_differentiator() {
  const double dt = 1e-3;
  const JointVector max_step = JointVector::Constant(0.01);
  ReferenceDifferentiator d;
  // A quadratic q(t) = a + b t + c t^2: exact from the third sample on.
  const JointVector a = random_vec(-1, 1), b = random_vec(-2, 2), c = random_vec(-3, 3);
  double worst_v = 0, worst_a = 0;
  for (int k = 0; k < 50; ++k) {
    const double t = k * dt;
    const JointVector q = a + b * t + c * t * t;
    const ReferenceDerivatives r = d.update(q, dt, max_step);
    CHECK(r.restarted == 0);
    if (k == 0) CHECK(r.qd.isZero(0.0) && r.qdd.isZero(0.0));
    if (k >= 2) {
      worst_v = std::max(worst_v, (r.qd - (b + 2.0 * c * t)).cwiseAbs().maxCoeff());
      worst_a = std::max(worst_a, (r.qdd - 2.0 * c).cwiseAbs().maxCoeff());
    }
  }
  CHECK_MSG(worst_v < 1e-9 && worst_a < 1e-5, "differentiator on a quadratic: %g rad/s, %g rad/s^2", worst_v, worst_a);
  // A step in one joint restarts that joint only.
  JointVector q = a + b * 0.05 + c * 0.0025;
  q[4] += 0.3;
  ReferenceDerivatives r = d.update(q, dt, max_step);
  CHECK(r.restarted == (1u << 4) && r.qd[4] == 0.0 && r.qdd[4] == 0.0 && r.qd[0] != 0.0);
  q[4] += 0.001;  // one sample after the restart: the one-sided difference
  r = d.update(q, dt, max_step);
  CHECK(r.restarted == 0 && std::abs(r.qd[4] - 1.0) < 1e-9 && r.qdd[4] == 0.0);
  d.reset();
  r = d.update(q, dt, max_step);
  CHECK(r.qd.isZero(0.0) && r.qdd.isZero(0.0));
}

static void test_no_allocation() {
  const SmcParams p;
  const JointMatrix M = random_mass_matrix();
  const JointVector b = random_vec(-1, 1), lim = JointVector::Ones();
  ReferenceDifferentiator d;
  double sink = 0;
  g_allocations = 0;
  g_counting = true;
  for (int k = 0; k < 1000; ++k) {
    const JointVector q = JointVector::Constant(1e-3 * k), q_des = JointVector::Constant(0.5);
    const ReferenceDerivatives r = d.update(q_des, 1e-3, lim);
    const SmcOutput o = smc_law(p, q, q, q_des, M, b, lim, &r.qd, &r.qdd);
    sink += o.tau[0];
  }
  g_counting = false;
  CHECK_MSG(g_allocations.load() == 0, "%ld heap allocations in smc_law / ReferenceDifferentiator", g_allocations.load());
  std::printf("no heap allocation in 1000 x (ReferenceDifferentiator::update, smc_law) (sink %g)\n", sink);
}

int main(int argc, char** argv) {
  const double scale = check::cases_scale(argc, argv);
  test_law_matches_eq32(scale);
  test_switch_functions();
  test_reaching_law_closed_form(scale);
  test_saturation(scale);
  test_validation();
  test_non_finite_input();
  test_differentiator();
  test_no_allocation();
  return check::finish("test_control");
}
