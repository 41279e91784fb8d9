// Pan-tilt heads: the closed-form look-at on random heads (random placements, axes that need not
// meet nor be perpendicular, cameras off both axes) and random targets. Properties: the optical
// axis through the target (by FK), angles within limits, never NaN, the closest gaze within limits
// against a grid, the direction look, validation errors, and no heap allocation; the controller's
// closed loop on a pan-tilt head.
#include <random>
#include <stdexcept>
#include <vector>

#include "check.hpp"
#include "alloc_counter.hpp"
#include "gazectl/gazectl.hpp"

using namespace gazectl;

namespace {

Vec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3 v(n(rng), n(rng), n(rng));
  return v.normalized();
}

Mat3 random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

// A head like a service robot's: pan about a near-vertical axis, tilt about an axis roughly
// perpendicular to it, 0-10 cm offsets everywhere, the optical axis perpendicular to the tilt axis.
PanTiltHead random_head(std::mt19937_64& rng, bool wide_limits) {
  std::uniform_real_distribution<double> off(-0.1, 0.1), small(-0.3, 0.3);
  PanTiltHead h;
  h.name = "random";
  h.joints[kPan].placement.R = random_rotation(rng);
  h.joints[kPan].placement.p = Vec3(off(rng), off(rng), 1.0 + off(rng));
  h.joints[kPan].axis = random_unit(rng);
  const Vec3 a1 = h.joints[kPan].axis;
  h.joints[kTilt].placement.R = random_rotation(rng);
  h.joints[kTilt].placement.p = Vec3(off(rng), off(rng), off(rng));
  // Tilt axis in the pan link frame: perpendicular to the pan axis, tipped by up to ~17 deg.
  Vec3 perp = a1.unitOrthogonal();
  const double turn = 3.0 * small(rng);
  perp = rotate(a1, std::cos(turn), std::sin(turn), perp);
  const Vec3 u = (perp + small(rng) * a1).normalized();
  h.joints[kTilt].axis = h.joints[kTilt].placement.R.transpose() * u;
  h.T_tilt_camera.R = random_rotation(rng);
  h.T_tilt_camera.p = Vec3(off(rng), off(rng), off(rng));
  // Optical axis: in the camera frame, perpendicular to the tilt axis.
  const Vec3 a2c = h.T_tilt_camera.R.transpose() * h.joints[kTilt].axis;
  const double spin = 6.0 * small(rng);
  h.optical_axis = rotate(a2c, std::cos(spin), std::sin(spin), a2c.unitOrthogonal());
  const double span_pan = wide_limits ? 2.9 : 1.3, span_tilt = wide_limits ? 1.5 : 0.7;
  h.joints[kPan].lower = -span_pan;
  h.joints[kPan].upper = span_pan;
  h.joints[kTilt].lower = -span_tilt;
  h.joints[kTilt].upper = 0.8 * span_tilt;
  for (Joint& j : h.joints) {
    j.velocity_limit = 3.0;
    j.effort_limit = 5.0;
  }
  h.finalize();
  return h;
}

Vec3 random_target(std::mt19937_64& rng, const PanTiltHead& h) {
  std::uniform_real_distribution<double> r(0.05, 4.0);
  return h.joints[kPan].placement.p + r(rng) * random_unit(rng);
}

bool within(const PanTiltHead& h, const PanTiltVector& q) {
  return q[0] >= h.joints[0].lower && q[0] <= h.joints[0].upper && q[1] >= h.joints[1].lower &&
         q[1] <= h.joints[1].upper;
}

double gaze_error_fk(const PanTiltHead& h, const PanTiltVector& q, const Vec3& t) {
  const Ray r = pan_tilt_gaze_ray(h, q);
  return angle_between(r.direction, t - r.origin);
}

void test_random_heads(double scale) {
  std::mt19937_64 rng(11);
  const long heads = 50, per_head = check::scaled(2000, scale);  // 100k targets at scale 1
  long counts[5] = {0, 0, 0, 0, 0};
  double worst_ok = 0.0;
  for (long k = 0; k < heads; ++k) {
    const PanTiltHead h = random_head(rng, k % 2 == 0);
    for (long i = 0; i < per_head; ++i) {
      const Vec3 t = random_target(rng, h);
      const PanTiltResult r = solve_pan_tilt(h, t);
      ++counts[static_cast<int>(r.status)];
      CHECK(r.q.allFinite() && std::isfinite(r.gaze_error));
      CHECK_MSG(within(h, r.q), "angles %g %g outside limits", r.q[0], r.q[1]);
      const double e = gaze_error_fk(h, r.q, t);
      CHECK_MSG(std::abs(e - r.gaze_error) < 1e-9, "reported %g, FK %g", r.gaze_error, e);
      if (r.status == Status::Ok) {
        worst_ok = std::max(worst_ok, e);
        CHECK_MSG(e <= 1e-9, "gaze error %g on head %ld", e, k);
        const Ray ray = pan_tilt_gaze_ray(h, r.q);
        CHECK(std::abs((t - ray.origin).dot(ray.direction) - r.distance) < 1e-9);  // in front, at s
      }
      // Every exact branch puts the optical axis through the target (limits aside).
      const PanTiltBranches br = pan_tilt_branches(h, t);
      for (int b = 0; b < 2; ++b)
        if (br.valid[b]) CHECK_MSG(gaze_error_fk(h, br.q[b], t) <= 1e-9, "branch %d: %g", b, gaze_error_fk(h, br.q[b], t));
      if (r.status == Status::TargetTooClose)  // no line of the camera through it, or inside the head
        CHECK((!br.valid[0] && !br.valid[1]) || (t - h.ik.head_center).norm() < h.head_radius);
    }
  }
  std::printf("pan-tilt, %ld random heads x %ld targets: ok %ld, gaze_unreachable %ld, target_too_close %ld; "
              "worst ok gaze error %.3g rad\n",
              heads, per_head, counts[0], counts[2], counts[3], worst_ok);
  CHECK(counts[0] > 0 && counts[2] > 0 && counts[3] > 0);
  CHECK(counts[1] == 0 && counts[4] == 0);
}

// The closest gaze (gaze_unreachable) is no worse than the best of a 401 x 401 grid of the box, for
// targets 0.3-4 m from the head centre (half of them within 1 m). Nearer the head the search can
// miss a narrow basin: that rate is measured and printed, not claimed.
double grid_best(const PanTiltHead& h, const Vec3& t, int n) {
  double best = kPi;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) {
      const PanTiltVector q(h.joints[0].lower + (h.joints[0].upper - h.joints[0].lower) * i / n,
                            h.joints[1].lower + (h.joints[1].upper - h.joints[1].lower) * j / n);
      best = std::min(best, gaze_error_fk(h, q, t));
    }
  return best;
}

void test_closest_gaze_against_grid(double scale) {
  std::mt19937_64 rng(12);
  for (int near = 0; near < 2; ++near) {
    const long cases = check::scaled(near ? 40 : 100, scale);
    long tested = 0, worse = 0;
    double worst_gain = 0.0;
    while (tested < cases) {
      const PanTiltHead h = random_head(rng, tested % 2 == 1);
      const double r = near ? std::uniform_real_distribution<double>(0.05, 0.3)(rng)
                            : (tested % 2 ? std::uniform_real_distribution<double>(0.3, 1.0)(rng)
                                          : std::uniform_real_distribution<double>(0.3, 4.0)(rng));
      const Vec3 t = h.ik.head_center + r * random_unit(rng);
      const PanTiltResult res = solve_pan_tilt(h, t);
      if (res.status != Status::GazeUnreachable) continue;
      ++tested;
      const double gain = res.gaze_error - grid_best(h, t, 400);
      worst_gain = std::max(worst_gain, gain);
      if (gain > 1e-9) ++worse;
      if (!near) CHECK_MSG(gain <= 1e-9, "closest gaze %g, grid better by %g", res.gaze_error, gain);
    }
    std::printf("closest gaze vs 401^2 grid, targets %s from the head centre: %ld cases, grid better in %ld "
                "(worst by %.3g rad)\n", near ? "0.05-0.3 m" : "0.3-4 m", tested, worse, worst_gain);
  }
}

void test_direction(double scale) {
  std::mt19937_64 rng(13);
  long ok = 0, unreachable = 0;
  for (long k = 0; k < 20; ++k) {
    const PanTiltHead h = random_head(rng, true);
    for (long i = 0; i < check::scaled(1000, scale); ++i) {
      const Vec3 d = random_unit(rng) * 3.0;
      const PanTiltResult r = solve_pan_tilt_direction(h, d);
      CHECK(r.q.allFinite() && within(h, r.q));
      const Ray ray = pan_tilt_gaze_ray(h, r.q);
      const double e = angle_between(ray.direction, d);
      CHECK(std::abs(e - r.gaze_error) < 1e-9);
      if (r.status == Status::Ok) {
        ++ok;
        CHECK_MSG(e <= 1e-9, "direction error %g", e);
      } else {
        ++unreachable;
        CHECK(r.status == Status::GazeUnreachable);
      }
      // A far target and its direction agree to the camera's parallax.
      const Vec3 far = h.joints[kPan].placement.p + 1e7 * d;
      const PanTiltResult rf = solve_pan_tilt(h, far);
      if (r.status == Status::Ok && rf.status == Status::Ok && r.branch == rf.branch)
        CHECK_MSG((rf.q - r.q).norm() < 1e-6, "far %g %g vs direction %g %g", rf.q[0], rf.q[1], r.q[0], r.q[1]);
    }
  }
  std::printf("direction look: ok %ld, gaze_unreachable %ld\n", ok, unreachable);
  CHECK(ok > 0);
}

void test_invalid_and_errors() {
  std::mt19937_64 rng(14);
  const PanTiltHead h = random_head(rng, true);
  const PanTiltResult r = solve_pan_tilt(h, Vec3(std::nan(""), 0, 0));
  CHECK(r.status == Status::InvalidInput && r.q.allFinite() && r.gaze_error == kUndefinedError);
  const PanTiltVector bad(std::numeric_limits<double>::infinity(), 0);
  CHECK(solve_pan_tilt(h, Vec3(1, 0, 1), bad).status == Status::InvalidInput);
  CHECK(solve_pan_tilt_direction(h, Vec3::Zero()).status == Status::InvalidInput);
  auto throws_with = [](PanTiltHead m, const char* needle) {
    try {
      m.finalize();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what()).find(needle) != std::string::npos;
    }
    return false;
  };
  PanTiltHead m = h;
  m.joints[kTilt].lower = 1.0;
  m.joints[kTilt].upper = 0.5;
  CHECK(throws_with(m, "joints[1] (tilt"));
  m = h;
  m.joints[kTilt].axis = m.joints[kTilt].placement.R.transpose() * m.joints[kPan].axis;
  CHECK(throws_with(m, "must not be parallel"));
  m = h;
  m.optical_axis = m.T_tilt_camera.R.transpose() * m.joints[kTilt].axis;
  CHECK(throws_with(m, "optical axis"));
  m = h;
  m.optical_axis = (m.optical_axis + 0.05 * (m.T_tilt_camera.R.transpose() * m.joints[kTilt].axis)).normalized();
  CHECK(throws_with(m, "perpendicular to the tilt axis"));
  m.max_optical_skew = 0.1;  // accepted as approximate: the look-at then reports its residual
  m.finalize();
  const PanTiltResult ra = solve_pan_tilt(m, m.joints[kPan].placement.p + Vec3(1.0, 0.3, 0.2));
  CHECK(std::abs(ra.gaze_error - gaze_error_fk(m, ra.q, m.joints[kPan].placement.p + Vec3(1.0, 0.3, 0.2))) < 1e-12);
  m = h;
  m.joints[kPan].velocity_limit = 0.0;
  CHECK(throws_with(m, "velocity_limit"));
}

void test_no_allocation() {
  std::mt19937_64 rng(15);
  const PanTiltHead h = random_head(rng, false);
  std::vector<Vec3> targets;
  for (int i = 0; i < 2000; ++i) targets.push_back(random_target(rng, h));
  double sink = 0.0;
  g_allocations = 0;
  g_counting = true;
  for (const Vec3& t : targets) {
    sink += solve_pan_tilt(h, t).gaze_error;
    sink += solve_pan_tilt_direction(h, t).gaze_error;
  }
  g_counting = false;
  CHECK_MSG(g_allocations.load() == 0, "%ld allocations", g_allocations.load());
  CHECK(std::isfinite(sink));
}

// The controller on a pan-tilt head (pan_tilt_controller.hpp) closing the loop on a plant written
// here: two decoupled links of inertia I (M = diag(I), no bias), integrated exactly over each 1 ms
// tick under the held torque, inelastic stops at the limits. Targets on the optical axis of random
// postures within the limits: after 3 s the gaze error (by FK) is below 0.5 deg, the status ok,
// motion_done; the joints never leave the limits; an unreachable target ends at the IK's closest
// gaze; a target inside the head is held (ik_held); the tick does not allocate.
struct TwoLinkPlant {
  PanTiltVector q = PanTiltVector::Zero(), qd = PanTiltVector::Zero();
  Eigen::Matrix2d M = Eigen::Vector2d(0.02, 0.01).asDiagonal();
  void step(const PanTiltHead& h, const PanTiltVector& tau, double dt) {
    const PanTiltVector a = M.inverse() * tau;
    q += qd * dt + 0.5 * a * dt * dt;
    qd += a * dt;
    for (int i = 0; i < 2; ++i)
      if (q[i] < h.joints[i].lower || q[i] > h.joints[i].upper) {
        q[i] = q[i] < h.joints[i].lower ? h.joints[i].lower : h.joints[i].upper;
        qd[i] = 0.0;
      }
  }
};

PanTiltVector run_loop(const PanTiltHead& h, const Vec3& target, double seconds, bool* in_limits,
                       PanTiltGazeController* out = nullptr) {
  ControllerConfig cfg;
  cfg.law.neck = SmcGains{5.0, 15.0, 0.1};  // the tuned profile's neck gains: pan and tilt are the neck
  PanTiltGazeController c(h, cfg, 1000.0);
  TwoLinkPlant p;
  c.look_at_point(target);
  *in_limits = true;
  for (long k = 0; k < static_cast<long>(seconds * 1000.0); ++k) {
    MeasurementN<2> m;
    m.q = p.q;
    m.qd = p.qd;
    const auto& u = c.update_torques(m, p.M, PanTiltVector::Zero());
    p.step(h, u.tau, 1e-3);
    *in_limits = *in_limits && within(h, p.q) && within(h, u.q_des);
  }
  MeasurementN<2> m;
  m.q = p.q;
  m.qd = p.qd;
  c.update_torques(m, p.M, PanTiltVector::Zero());
  if (out) *out = c;
  return p.q;
}

void test_controller_closed_loop(double scale) {
  std::mt19937_64 rng(16);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  double worst = 0.0;
  const long n = check::scaled(60, scale);
  for (long k = 0; k < n; ++k) {
    PanTiltHead h = random_head(rng, k % 2 == 0);
    for (Joint& j : h.joints) j.effort_limit = 50.0;
    PanTiltVector q0;
    for (int i = 0; i < 2; ++i) q0[i] = h.joints[i].lower + (0.05 + 0.9 * U(rng)) * (h.joints[i].upper - h.joints[i].lower);
    const Ray r = pan_tilt_gaze_ray(h, q0);
    const Vec3 t = r.origin + (0.5 + 2.5 * U(rng)) * r.direction;
    if (solve_pan_tilt(h, t).status != Status::Ok) continue;  // the branch nearest zero may not be q0's
    bool in_limits = false;
    PanTiltGazeController c(h);
    const PanTiltVector q = run_loop(h, t, 3.0, &in_limits, &c);
    const double e = gaze_error_fk(h, q, t);
    worst = std::max(worst, e);
    CHECK_MSG(e < deg2rad(0.5), "head %ld: gaze error %g deg after 3 s", k, rad2deg(e));
    CHECK(in_limits);
    CHECK(c.last_tick().status == Status::Ok && c.motion_done(deg2rad(0.5), 1e-2));
  }
  std::printf("pan-tilt controller: worst gaze error after 3 s %.3g deg over %ld heads\n", rad2deg(worst), n);
  // Unreachable targets: the loop ends at the IK's closest gaze within the limits.
  long unreachable = 0;
  for (long k = 0; unreachable < check::scaled(20, scale) && k < 2000; ++k) {
    PanTiltHead h = random_head(rng, false);
    for (Joint& j : h.joints) j.effort_limit = 50.0;
    const Vec3 t = random_target(rng, h);
    if ((t - h.ik.head_center).norm() < 0.5) continue;
    const PanTiltResult goal = solve_pan_tilt(h, t);
    if (goal.status != Status::GazeUnreachable) continue;
    ++unreachable;
    bool in_limits = false;
    PanTiltGazeController c(h);
    const PanTiltVector q = run_loop(h, t, 3.0, &in_limits, &c);
    CHECK(in_limits);
    CHECK(c.last_tick().status == Status::GazeUnreachable);
    CHECK_MSG(std::abs(gaze_error_fk(h, q, t) - c.goal().gaze_error) < deg2rad(0.5), "closest gaze %g vs %g deg",
              rad2deg(gaze_error_fk(h, q, t)), rad2deg(c.goal().gaze_error));
  }
  CHECK(unreachable > 0);
  // A target inside the head: the references are held.
  {
    const PanTiltHead h = random_head(rng, true);
    PanTiltGazeController c(h);
    c.look_at_point(h.ik.head_center);
    const auto& u = c.update_torques(MeasurementN<2>{}, Eigen::Matrix2d::Identity(), PanTiltVector::Zero());
    CHECK(u.status == Status::TargetTooClose && u.ik_held && u.q_des.isZero(0.0));
    bool threw = false;
    try {
      c.block_neck(2, 0.0);
    } catch (const std::invalid_argument& e) {
      threw = std::string(e.what()).find("0 (pan) or 1 (tilt)") != std::string::npos;
    }
    CHECK(threw);
  }
  // The tick allocates nothing.
  {
    const PanTiltHead h = random_head(rng, true);
    PanTiltGazeController c(h);
    c.look_at_point(h.joints[kPan].placement.p + Vec3(1.5, 0.4, 0.3));
    MeasurementN<2> m;
    g_allocations = 0;
    g_counting = true;
    for (int i = 0; i < 1000; ++i) {
      m.q[0] = 1e-4 * i;
      c.update_torques(m, Eigen::Matrix2d::Identity(), PanTiltVector::Zero());
      c.update(m);
    }
    g_counting = false;
    CHECK_MSG(g_allocations.load() == 0, "%ld allocations", g_allocations.load());
  }
}

}  // namespace

int main(int argc, char** argv) {
  const double scale = check::cases_scale(argc, argv);
  test_random_heads(scale);
  test_closest_gaze_against_grid(scale);
  test_direction(scale);
  test_invalid_and_errors();
  test_no_allocation();
  test_controller_closed_loop(scale);
  return check::finish("test_pan_tilt");
}
