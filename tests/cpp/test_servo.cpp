// ServoShaperN (servo.hpp) on seeded random goal sequences: new targets (jumps), a goal dithering
// by one encoder count, 30 Hz camera-rate steps, ramps. Every output within the limits less the
// margin, the velocity limit and accel_limit x it, no qdd_des beyond a speed limit qd_des is held at; +-1 count of dither gives at most 3 w^2 h of
// feedforward acceleration; a ramp's filtered velocity converges to its slope; the tracker arrives
// on a jump's goal; with `smooth` q_des follows a ramp without lag and drops most of the dither;
// qd_cmd = qd + kp (q - q_meas) clamped; bad options throw; no heap on the tick.
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "check.hpp"
#include "gazectl/servo.hpp"

#include "alloc_counter.hpp"

using namespace gazectl;
#define CHECK_NEAR(a, b, tol) CHECK_MSG(std::abs((a) - (b)) <= (tol), "%g vs %g (tol %g)", double(a), double(b), double(tol))
using V = Eigen::Matrix<double, 5, 1>;

namespace {

constexpr double kDt = 1e-3, kCount = 2.0 * M_PI / 4096.0;
const V kLo = (V() << -0.7, -1.2, -0.96, -0.61, -0.87).finished();
const V kHi = (V() << 0.52, 1.05, 0.96, 0.26, 0.87).finished();
const V kVmax = (V() << 3.49, 3.49, 3.49, 10.47, 10.47).finished();

ServoOptions shaping() {
  ServoOptions o;
  o.limits = o.filter = o.track = true;
  return o;
}

struct Out {
  V q, qd, qdd, cmd;
};

Out step(ServoShaperN<5>& s, const ServoOptions& o, const V& goal, const V& q_meas) {
  Out r{goal, V::Zero(), V::Zero(), V::Zero()};
  s.apply(o, kDt, 3, q_meas, [](int i) { return kLo[i]; }, [](int i) { return kHi[i]; }, kVmax * kDt, &r.q, &r.qd, &r.qdd,
          &r.cmd);
  return r;
}

void random_sequences_stay_within_limits(std::mt19937_64& rng, long cases) {
  const ServoOptions o = shaping();
  std::uniform_real_distribution<double> u(0.0, 1.0), n(-1.0, 1.0);
  long at_speed_limit = 0;
  for (long c = 0; c < cases; ++c) {
    ServoShaperN<5> s;
    V goal = kLo + (kHi - kLo).cwiseProduct(V::NullaryExpr([&](Eigen::Index) { return u(rng); }));
    V q = V::Zero();
    for (int k = 0; k < 2000; ++k) {
      if (k % 500 == 0)  // a new target, possibly beyond the limits
        goal = 1.2 * (kLo + (kHi - kLo).cwiseProduct(V::NullaryExpr([&](Eigen::Index) { return u(rng); })));
      V g = goal;
      if (k % 33 == 0) g += 0.003 * V::NullaryExpr([&](Eigen::Index) { return n(rng); });  // camera updates
      const V qm = (q / kCount).array().round().matrix() * kCount;
      const Out r = step(s, o, g, qm);
      for (int i = 0; i < 5; ++i) {
        const double m = std::fmin(o.margin, 0.25 * (kHi[i] - kLo[i]));
        CHECK(r.q[i] >= kLo[i] + m - 1e-12 && r.q[i] <= kHi[i] - m + 1e-12);
        CHECK(std::abs(r.qd[i]) <= kVmax[i] * (1 + 1e-12));
        CHECK(std::abs(r.qdd[i]) <= o.accel_limit * kVmax[i] * (1 + 1e-12));
        if (std::abs(r.qd[i]) >= kVmax[i] * (1 - 1e-12)) {  // held at the speed limit: no acceleration beyond it
          ++at_speed_limit;
          CHECK_MSG(r.qdd[i] * std::copysign(1.0, r.qd[i]) <= 1e-9, "joint %d at its speed limit (qd_des %g) with qdd_des %g pushing past it",
                    i, r.qd[i], r.qdd[i]);
        }
        const double kp = i < 3 ? o.neck_kp : o.eye_kp;
        CHECK_NEAR(r.cmd[i], std::clamp(r.qd[i] + kp * (r.q[i] - qm[i]), -kVmax[i], kVmax[i]), 1e-12);
      }
      q += 0.05 * (r.q - q);
    }
  }
  CHECK_MSG(at_speed_limit > 0, "the sequences never reached a speed limit (the check above never ran)");
}

void one_count_of_dither_is_bounded(std::mt19937_64& rng) {
  ServoOptions o = shaping();
  o.track = false;
  ServoShaperN<5> s;
  const V base = V::Constant(0.1);
  std::uniform_int_distribution<int> flick(-1, 1);
  step(s, o, base, base);
  double peak = 0;
  for (int k = 0; k < 5000; ++k) {
    const V g = base + kCount * V::NullaryExpr([&](Eigen::Index) { return double(flick(rng)); });
    peak = std::fmax(peak, step(s, o, g, base).qdd.cwiseAbs().maxCoeff());
  }
  const double bound = 3.0 * o.bandwidth * o.bandwidth * kCount;  // a single count's step: w^2 h
  CHECK_MSG(peak <= bound, "peak %g > bound %g rad/s^2 (raw: %g)", peak, bound, kCount / (kDt * kDt));
  CHECK(peak > 0.0);
}

void ramps_and_jumps_arrive() {
  const ServoOptions o = shaping();
  ServoShaperN<5> s;
  const V slope = (V() << 0.2, -0.1, 0.3, 0.5, -0.4).finished();
  Out r{};
  for (int k = 0; k < 1500; ++k) r = step(s, o, slope * (k * kDt) * 0.2, V::Zero());
  for (int i = 0; i < 5; ++i) CHECK_NEAR(r.qd[i], 0.2 * slope[i], 1e-6);  // type 2: no velocity lag on a ramp
  ServoShaperN<5> t;
  const V goal = (V() << 0.3, -0.2, 0.5, -0.3, 0.6).finished();
  step(t, o, V::Zero(), V::Zero());
  double peak_v = 0;
  for (int k = 0; k < 2000; ++k) {
    r = step(t, o, goal, V::Zero());
    peak_v = std::fmax(peak_v, std::abs(r.qd[2]));
  }
  for (int i = 0; i < 5; ++i) CHECK_NEAR(r.q[i], goal[i], 1e-9);  // the tracker arrives
  CHECK(peak_v > 0.5 * kVmax[2]);                                  // and moved fast, within the limit
}

void bad_options_throw_and_no_heap() {
  ServoOptions o;
  o.margin = -1;
  bool threw = false;
  try {
    validate(o, kDt);
  } catch (const std::invalid_argument&) {
    threw = true;
  }
  CHECK(threw);
  o = ServoOptions{};
  o.bandwidth = 900;  // > 0.5 x rate: fine while the shaping is off (a low-rate controller that does not shape)
  validate(o, kDt);
  o.filter = true;    // refused once it is used
  threw = false;
  try {
    validate(o, kDt);
  } catch (const std::invalid_argument&) {
    threw = true;
  }
  CHECK(threw);
  validate(shaping(), kDt);
  ServoShaperN<5> s;
  const ServoOptions sh = shaping();
  double sink = 0;
  g_allocations = 0;
  g_counting = true;
  for (int k = 0; k < 1000; ++k) sink += step(s, sh, V::Constant(k % 300 == 0 ? 0.2 : 0.1), V::Zero()).q.sum();
  g_counting = false;
  CHECK_MSG(g_allocations == 0, "%ld allocations on the tick", g_allocations.load());
  CHECK(std::isfinite(sink));
}

// smooth: q_des from the differentiator (x + 2 x' / w). On a ramp it has no lag; on +-1
// count of random dither its RMS deviation from the dither's mean is far below the raw goal's; a
// new target's jump still reaches the tracker at once (the goal is reached); within the limits.
void smooth_goal_follows_ramps_and_drops_dither(std::mt19937_64& rng) {
  ServoOptions o = shaping();
  o.smooth = true;
  ServoShaperN<5> s;
  const V slope = (V() << 0.2, -0.1, 0.3, 0.5, -0.4).finished();
  Out r{};
  for (int k = 0; k < 1500; ++k) r = step(s, o, V::Constant(-0.05) + slope * (k * kDt) * 0.2, V::Zero());
  for (int i = 0; i < 5; ++i) CHECK_NEAR(r.q[i], -0.05 + slope[i] * (1499 * kDt) * 0.2, 1e-9);  // no lag on a ramp
  o.track = false;
  ServoShaperN<5> d;
  const V base = V::Constant(0.1);
  std::uniform_int_distribution<int> flick(-1, 1);
  step(d, o, base, base);
  double raw2 = 0, smooth2 = 0;
  const int n = 5000;
  for (int k = 0; k < n; ++k) {
    const V g = base + kCount * V::NullaryExpr([&](Eigen::Index) { return double(flick(rng)); });
    raw2 += (g - base).squaredNorm();
    smooth2 += (step(d, o, g, base).q - base).squaredNorm();
  }
  const double ratio = std::sqrt(smooth2 / raw2);
  std::printf("  smooth: +-1 count of dither reaches q_des at %.3f of its raw RMS (w = %g rad/s at %g Hz)\n", ratio,
              o.bandwidth, 1.0 / kDt);
  CHECK_MSG(ratio < 0.6, "smooth q_des keeps %.3f of the dither", ratio);
  o.track = true;
  ServoShaperN<5> t;
  const V goal = (V() << 0.3, -0.2, 0.5, -0.3, 0.6).finished();
  step(t, o, V::Zero(), V::Zero());
  for (int k = 0; k < 2000; ++k) r = step(t, o, goal, V::Zero());
  for (int i = 0; i < 5; ++i) CHECK_NEAR(r.q[i], goal[i], 1e-9);
}

}  // namespace

int main(int argc, char** argv) {
  const double scale = check::cases_scale(argc, argv);
  std::mt19937_64 rng(20);
  random_sequences_stay_within_limits(rng, check::scaled(30, scale));
  one_count_of_dither_is_bounded(rng);
  ramps_and_jumps_arrive();
  smooth_goal_follows_ramps_and_drops_dither(rng);
  bad_options_throw_and_no_heap();
  return check::finish("test_servo");
}
