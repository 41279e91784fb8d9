// The stateful gaze controller: every command checked through each eye's FK on seeded cases.
#include <atomic>
#include <cstdlib>
#include <new>
#include <random>

#include "check.hpp"
#include "common.hpp"
#include "gazectl/controller.hpp"

#include "alloc_counter.hpp"

using namespace gazectl;
using namespace testing_util;

constexpr double kTol = 1e-9;

static bool reached(Status s) { return s == Status::Ok || s == Status::NeckLimited; }

// Both eyes' gaze errors [rad] at stereo posture q for target t, by FK.
static void errors(const StereoHead& s, const StereoVector& q, const Vec3& t, double* er, double* el) {
  const Frames fr = fk(s.right, s.eye_joints(q, true)), fl = fk(s.left, s.eye_joints(q, false));
  *er = angle_between(fr.eye.R.col(2), t - fr.eye.p);
  *el = angle_between(fl.eye.R.col(2), t - fl.eye.p);
}

// Settles the controller: measured state = its goal posture, at rest.
static void settle(GazeController& c) {
  c.update(c.goal().q, StereoVector::Zero());
  c.update(c.goal().q, StereoVector::Zero());
}

static void test_point(const StereoHead& s, double scale) {
  GazeController c(s);
  std::mt19937_64 rng(11);
  long n_ok = 0;
  double worst = 0;
  const long n = check::scaled(20000, scale);
  for (long k = 0; k < n; ++k) {
    const Vec3 t = random_target(rng, s.right, 0.25, 3.0, deg2rad(70), deg2rad(50));
    c.look_at_point(t);
    // Settled: the tick's references (eyes on the measured neck = the goal's) fixate the point.
    const StereoVector q = c.update(c.goal().q, StereoVector::Zero());
    if (!reached(c.goal().status)) continue;
    ++n_ok;
    double er, el;
    errors(s, q, t, &er, &el);
    worst = std::max({worst, er, el});
    CHECK_MSG(er <= kTol && el <= kTol, "look_at_point: errors %.3g %.3g rad", er, el);
    const Fixation f = c.fixation();
    CHECK_MSG(f.valid && (f.point - t).norm() < 1e-9 * std::max(1.0, (t - c.gaze_origin()).norm() * 1e3),
              "fixation point off by %.3g m", (f.point - t).norm());
    // From an arbitrary measured neck, the eyes (on that neck) still fixate the point.
    StereoVector qm = c.goal().q;
    for (int i = 0; i < 3; ++i) qm[i] += 0.05 * (2.0 * std::uniform_real_distribution<double>(0, 1)(rng) - 1.0);
    const StereoVector q2 = c.update(qm, StereoVector::Zero());
    if (reached(c.last().status)) {
      StereoVector qe = q2;
      qe.head<3>() = qm.head<3>();
      errors(s, qe, t, &er, &el);
      CHECK_MSG(er <= kTol && el <= kTol, "eyes on measured neck: errors %.3g %.3g", er, el);
    }
  }
  CHECK_MSG(n_ok > n / 2, "only %ld of %ld targets reached", n_ok, n);
  std::printf("look_at_point: %ld/%ld reached, worst gaze error %.2e rad\n", n_ok, n, worst);
}

static void test_angles(const StereoHead& s, double scale) {
  GazeController c(s);
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const long n = check::scaled(10000, scale);
  long n_ok = 0;
  double worst = 0;
  for (long k = 0; k < n; ++k) {
    const double az = deg2rad(30) * U(rng), el = deg2rad(25) * U(rng), ver = deg2rad(14 + 11 * U(rng));
    c.look_at_angles(az, el, ver);
    const GazeAngles t = c.angles_of(c.target());
    CHECK(std::abs(t.azimuth - az) < 1e-12 && std::abs(t.elevation - el) < 1e-12 && std::abs(t.vergence - ver) < 1e-12);
    settle(c);
    if (!reached(c.goal().status)) continue;
    ++n_ok;
    const Fixation f = c.fixation();
    const double e = std::max({std::abs(f.angles.azimuth - az), std::abs(f.angles.elevation - el), std::abs(f.angles.vergence - ver)});
    worst = std::max(worst, e);
    CHECK_MSG(f.valid && e <= kTol, "look_at_angles: angle error %.3g rad", e);
    // Relative = absolute composed with the current angles.
    const double da = deg2rad(8) * U(rng), de = deg2rad(6) * U(rng), dv = deg2rad(3) * U(rng);
    const GazeAngles cur = f.angles;
    c.look_at_angles(da, de, dv, true);
    const Vec3 rel = c.target();
    c.look_at_angles(cur.azimuth + da, cur.elevation + de, cur.vergence + dv);
    CHECK_MSG((rel - c.target()).norm() < 1e-12, "relative != absolute composed: %.3g m", (rel - c.target()).norm());
    settle(c);
    if (reached(c.goal().status)) {
      const Fixation g = c.fixation();
      const double e2 = std::max({std::abs(g.angles.azimuth - cur.azimuth - da), std::abs(g.angles.elevation - cur.elevation - de),
                                  std::abs(g.angles.vergence - cur.vergence - dv)});
      CHECK_MSG(e2 <= kTol, "relative angles: error %.3g rad", e2);
    }
  }
  CHECK_MSG(n_ok > n / 2, "only %ld of %ld angle commands reached", n_ok, n);
  std::printf("look_at_angles: %ld/%ld reached, worst angle error %.2e rad\n", n_ok, n, worst);
}

static void test_pixel(const StereoHead& s, double scale) {
  GazeController c(s);
  Intrinsics kl;
  kl.fx = 300;
  kl.fy = 280;
  kl.cx = 150;
  kl.cy = 130;
  c.set_intrinsics(Eye::Left, kl);
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const long n = check::scaled(10000, scale);
  double worst_px = 0;
  long n_ok = 0;
  for (long k = 0; k < n; ++k) {
    StereoVector q;
    for (int i = 0; i < 6; ++i) q[i] = (i == kVergence ? 0.3 * U(rng) : 0.4 * (2 * U(rng) - 1));
    c.set_state(q);
    const Eye eye = k % 2 ? Eye::Left : Eye::Right;
    const Intrinsics& K = c.intrinsics(eye);
    const double u = 320 * U(rng), v = 240 * U(rng), z = 0.3 + 2.0 * U(rng);
    c.look_at_pixel(eye, u, v, z);
    double pu, pv, pz;
    c.project(eye, c.target(), q, &pu, &pv, &pz);
    const double e = std::hypot(pu - u, pv - v);
    worst_px = std::max(worst_px, e);
    CHECK_MSG(e <= 1e-6 && std::abs(pz - z) < 1e-12, "pixel: reprojection %.3g px, depth %.3g", e, pz - z);
    // Independent of project(): the camera frame from FK.
    const bool right = eye == Eye::Right;
    const Frames f = fk(right ? s.right : s.left, s.eye_joints(q, right));
    const Vec3 cam = f.eye.R.transpose() * (c.target() - f.eye.p);
    CHECK(std::abs(K.fx * cam.x() / cam.z() + K.cx - u) < 1e-6 && std::abs(K.fy * cam.y() / cam.z() + K.cy - v) < 1e-6);
    // At the goal posture both optical axes pass through it, so it sits at the principal point.
    if (reached(c.goal().status)) {
      ++n_ok;
      double er, el;
      errors(s, c.goal().q, c.target(), &er, &el);
      CHECK(er <= kTol && el <= kTol);
      c.project(eye, c.target(), c.goal().q, &pu, &pv, &pz);
      CHECK_MSG(std::hypot(pu - K.cx, pv - K.cy) < 1e-6, "at the goal: pixel (%.9g, %.9g)", pu, pv);
    }
    // (cx, cy) is the optical axis.
    c.look_at_pixel(eye, K.cx, K.cy, z);
    CHECK((c.target() - (f.eye.p + z * f.eye.R.col(2))).norm() < 1e-12);
  }
  // iCub convention: u grows to the robot's right, v downward (the zero posture, right eye).
  c.set_state(StereoVector::Zero());
  c.look_at_pixel(Eye::Right, 300, 120, 1.0);
  const Vec3 a = c.target();
  c.look_at_pixel(Eye::Right, 160, 230, 1.0);
  const Vec3 b = c.target();
  CHECK_MSG(a.y() > 0.034 + 0.1, "u right: y %.3g", a.y());  // iCub root: y right, z up
  CHECK_MSG(b.z() < 0.3468 - 0.1, "v down: z %.3g", b.z());
  CHECK(n_ok > n / 3);
  std::printf("look_at_pixel: worst reprojection %.2e px, %ld/%ld fixated\n", worst_px, n_ok, n);
}

static void test_block_bind(const StereoHead& s, double scale) {
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const long n = check::scaled(3000, scale);
  for (int j = 0; j < 3; ++j) {
    GazeController c(s);
    const Joint& J = s.right.joints[j];
    const double value = J.lower + (J.upper - J.lower) * (0.3 + 0.4 * U(rng));
    c.block_neck(j, value);
    CHECK(c.neck_blocked(j));
    long reached_n = 0, tried = 0;
    for (long k = 0; k < n; ++k) {
      const Vec3 t = random_target(rng, s.right, 0.3, 3.0, deg2rad(80), deg2rad(60));
      c.look_at_point(t);
      StereoVector qm;
      for (int i = 0; i < 6; ++i) qm[i] = (i == kVergence ? 0.2 * U(rng) : 0.3 * (2 * U(rng) - 1));
      qm[j] = value;
      const StereoVector q1 = c.update(qm, StereoVector::Zero());
      const StereoVector q2 = c.update(c.goal().q, StereoVector::Zero());
      CHECK_MSG(q1[j] == value && q2[j] == value && c.goal().q[j] == value, "blocked %s moved: %.17g", joint_name(j), q2[j]);
      // Within the eyes' range (seen from the blocked neck's goal): the gaze still gets there.
      const EyeSolution er = eye_ik(s.right, t, c.goal().q.head<3>()), el = eye_ik(s.left, t, c.goal().q.head<3>());
      if (er.status == Status::Ok && el.status == Status::Ok && !(c.goal().limited & 32u) &&
          c.goal().status != Status::TargetTooClose) {
        ++tried;
        double e1, e2;
        errors(s, q2, t, &e1, &e2);
        if (e1 <= kTol && e2 <= kTol) ++reached_n;
        CHECK_MSG(e1 <= kTol && e2 <= kTol, "blocked %s: gaze errors %.3g %.3g (%s)", joint_name(j), e1, e2,
                  status_name(c.goal().status));
      }
    }
    CHECK(tried > n / 10);
    std::printf("block %s at %.3f: %ld/%ld eye-reachable targets fixated\n", joint_name(j), value, reached_n, tried);
    // bind: inside the sub-range
    const double lo = J.lower + 0.4 * (J.upper - J.lower), hi = J.lower + 0.6 * (J.upper - J.lower);
    c.bind_neck(j, lo, hi);
    CHECK(!c.neck_blocked(j));
    long inside = 0, moved = 0;
    for (long k = 0; k < n; ++k) {
      c.look_at_point(random_target(rng, s.right, 0.3, 3.0, deg2rad(80), deg2rad(60)));
      const StereoVector q = c.update(c.goal().q, StereoVector::Zero());
      if (q[j] >= lo && q[j] <= hi) ++inside;
      if (q[j] > lo && q[j] < hi) ++moved;
    }
    CHECK_MSG(inside == n, "bound %s left [%.3f, %.3f] in %ld cases", joint_name(j), lo, hi, n - inside);
    if (j != kNeckRoll) CHECK_MSG(moved > 0, "bound %s never moved inside its range", joint_name(j));
    c.clear_neck(j);
    CHECK(c.neck_range(j).first == J.lower && c.neck_range(j).second == J.upper);
  }
}

static void test_motion_done(const StereoHead& s) {
  GazeController c(s);
  c.set_state(StereoVector::Zero());
  CHECK(c.motion_done(1e-3, 1e-2));  // no command, still
  c.look_at_angles(deg2rad(20), deg2rad(10), deg2rad(10));
  CHECK(!c.motion_done(1e-3, 1e-2));  // far
  c.update(c.goal().q, StereoVector::Constant(0.1));
  CHECK(!c.motion_done(1e-3, 1e-2));  // there, but moving
  c.update(c.goal().q, StereoVector::Zero());
  CHECK(c.motion_done(1e-9, 0.0));  // there, at rest
  StereoVector q = c.goal().q;
  q[kVersion] += 0.01;
  c.update(q, StereoVector::Zero());
  CHECK(!c.motion_done(1e-3, 1e-2));
  CHECK(c.motion_done(0.02, 1e-2));
  // Unreachable: done at the closest gaze within limits.
  c.look_at_point(c.gaze_origin() - 2.0 * c.gaze_frame().col(2) + 0.5 * c.gaze_frame().col(0));  // behind
  settle(c);
  CHECK_MSG(c.goal().status == Status::GazeUnreachable, "%s", status_name(c.goal().status));
  CHECK(c.motion_done(1e-9, 0.0));
}

static void test_torques(const StereoHead& s) {
  ControllerOptions o;
  o.feedforward = true;
  GazeController c(s, SmcParams{}, 1000.0, o);
  const Vec3 t = s.right.ik.c1 + Vec3(-1.0, 0.2, 0.1);
  c.look_at_point(t);
  JointVector q = JointVector::Zero(), qd = JointVector::Zero();
  const JointMatrix M = JointMatrix::Identity() * 0.01;
  const JointVector bias = JointVector::Zero();
  const TorqueTick& tt = c.update_torques(Eye::Right, q, qd, M, bias);
  CHECK(tt.smc.valid && tt.smc.tau.allFinite());
  const JointVector want = s.eye_joints(c.goal().q, true);
  CHECK((tt.q_des.head<3>() - want.head<3>()).norm() < 1e-12);
  // eye references on the measured neck (zero) fixate the target with the right eye
  JointVector qe = tt.q_des;
  qe.head<3>() = q.head<3>();
  const Frames f = fk(s.right, qe);
  CHECK(angle_between(f.eye.R.col(2), t - f.eye.p) < kTol);
  const SmcOutput ref = smc_law(SmcParams{}, q, qd, tt.q_des, M, bias, effort_limits(s.right), &tt.qd_des, &tt.qdd_des);
  CHECK((ref.tau - tt.smc.tau).norm() == 0.0);
  JointVector bad = q;
  bad[0] = std::nan("");
  CHECK(!c.update_torques(Eye::Left, bad, qd, M, bias).smc.valid);
}

static void test_bad_input(const StereoHead& s) {
  GazeController c(s);
  const double nan = std::nan("");
  CHECK_THROWS_WITH(c.look_at_point(Vec3(0, nan, 0)), "point[1]");
  CHECK_THROWS_WITH(c.look_at_angles(nan, 0, 0.1), "azimuth");
  CHECK_THROWS_WITH(c.look_at_angles(0, nan, 0.1), "elevation");
  CHECK_THROWS_WITH(c.look_at_angles(0, 0, nan), "vergence");
  CHECK_THROWS_WITH(c.look_at_angles(0, 0, 0.0), "vergence");
  CHECK_THROWS_WITH(c.look_at_angles(0, 2.0, 0.1), "elevation");
  CHECK_THROWS_WITH(c.look_at_pixel(Eye::Right, nan, 1, 1), "u");
  CHECK_THROWS_WITH(c.look_at_pixel(Eye::Right, 1, nan, 1), "v");
  CHECK_THROWS_WITH(c.look_at_pixel(Eye::Right, 1, 1, 0.0), "depth");
  CHECK_THROWS_WITH(c.look_at_pixel(Eye::Right, 1, 1, -1.0), "depth");
  CHECK_THROWS_WITH(c.look_at_pixel(static_cast<Eye>(7), 1, 1, 1.0), "eye");
  CHECK_THROWS_WITH(c.block_neck(3, 0.0), "joint");
  CHECK_THROWS_WITH(c.block_neck(0, s.right.joints[0].upper + 0.1), "value");
  CHECK_THROWS_WITH(c.block_neck(2, nan), "value");
  CHECK_THROWS_WITH(c.bind_neck(1, 0.2, 0.1), "lower");
  CHECK_THROWS_WITH(c.bind_neck(1, s.right.joints[1].lower - 0.1, 0.1), "lower");
  CHECK_THROWS_WITH(c.bind_neck(1, 0.0, s.right.joints[1].upper + 0.1), "upper");
  CHECK_THROWS_WITH(c.motion_done(nan, 0.1), "gaze_tol");
  CHECK_THROWS_WITH(c.motion_done(0.1, -1), "speed_tol");
  Intrinsics k;
  k.fx = 0;
  CHECK_THROWS_WITH(c.set_intrinsics(Eye::Left, k), "intrinsics[left].fx");
  CHECK_THROWS_WITH(GazeController(s, SmcParams{}, 0.0), "rate");
  StereoVector q = StereoVector::Zero();
  q[3] = nan;
  CHECK_THROWS_WITH(c.set_state(q), "q[3] (eye_tilt)");
  // A failed command leaves the state as it was.
  c.look_at_point(Vec3(-1, 0, 0.3));
  const Vec3 before = c.target();
  try {
    c.look_at_pixel(Eye::Left, 1, 1, -1);
  } catch (const std::invalid_argument&) {
  }
  CHECK(c.target() == before);
  // A non-finite tick holds the references.
  const StereoVector r0 = c.update(StereoVector::Zero(), StereoVector::Zero());
  const StereoVector r1 = c.update(q, StereoVector::Zero());
  CHECK(!c.last_tick_valid() && r1 == r0);
}

static void test_allocation_free(const StereoHead& s) {
  GazeController c(s);
  c.block_neck(2, 0.1);
  c.bind_neck(1, -0.05, 0.05);
  c.look_at_point(Vec3(-1, 0.3, 0.5));
  std::mt19937_64 rng(15);
  std::vector<StereoVector> qs;
  for (int k = 0; k < 2000; ++k) qs.push_back(StereoVector::Random() * 0.3);
  const JointMatrix M = JointMatrix::Identity() * 0.01;
  double sink = 0;
  g_allocations = 0;
  g_counting = true;
  for (const StereoVector& q : qs) {
    sink += c.update(q, StereoVector::Zero())[0];
    sink += c.update_torques(Eye::Right, q.head<5>(), JointVector::Zero(), M, JointVector::Zero()).smc.tau[0];
    sink += c.fixation().angles.vergence;
    double e1, e2;
    c.gaze_errors(q, &e1, &e2);
    sink += e1;
  }
  g_counting = false;
  CHECK_MSG(g_allocations == 0, "%ld allocations in the tick", g_allocations.load());
  CHECK(std::isfinite(sink));
}

int main(int argc, char** argv) {
  const double scale = check::cases_scale(argc, argv);
  const StereoHead s = icub_stereo();
  test_point(s, scale);
  test_angles(s, scale);
  test_pixel(s, scale);
  test_block_bind(s, scale);
  test_motion_done(s);
  test_torques(s);
  test_bad_input(s);
  test_allocation_free(s);
  return check::finish("test_controller");
}
