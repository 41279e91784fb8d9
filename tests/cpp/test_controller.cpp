// The gaze controller, one eye (MonoGazeController) and both (StereoGazeController): every command
// checked through each eye's FK on seeded cases, and the behaviours a real head needs (issue 7),
// each against an independent route (FK, finite differences, the law by hand, a fresh controller).
#include <cstring>
#include <random>
#include <vector>

#include "check.hpp"
#include "controller_rig.hpp"

using namespace gazectl;
using namespace testing_util;
using namespace rig;

constexpr double kTol = 1e-9;

static bool reached(Status s) { return s == Status::Ok || s == Status::NeckLimited; }

// Two ticks at the goal posture, at rest (the eyes then sit on the measured neck = the goal's).
template <class R>
static void settle(typename R::Controller& c) {
  c.update(meas<R>(c.goal().q));
  c.update(meas<R>(c.goal().q));
}

template <class R>
static void test_point(const typename R::Head& h, double scale) {
  typename R::Controller c(h, teleport());
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  long n_ok = 0;
  double worst = 0;
  const long n = check::scaled(20000, scale);
  for (long k = 0; k < n; ++k) {
    const Vec3 t = random_target(rng, R::model(h, 0), 0.25, 3.0, deg2rad(70), deg2rad(50));
    c.look_at_point(t);
    // Settled: the tick's references (eyes on the measured neck = the goal's) fixate the point.
    const auto& u = c.update(meas<R>(c.goal().q));
    CHECK(u.measurement_ok && u.has_command);
    CHECK_MSG((u.q_ref - motors<R>(u.q_des)).cwiseAbs().maxCoeff() <= 1e-15, "%s: q_ref != T q_des", R::kName);
    if (!reached(c.goal().status)) continue;
    ++n_ok;
    const double e = gaze_error<R>(h, u.q_des, t);
    worst = std::max(worst, e);
    CHECK_MSG(e <= kTol, "%s look_at_point: gaze error %.3g rad", R::kName, e);
    const Fixation f = c.fixation();
    CHECK_MSG(f.valid && (f.point - t).norm() < 1e-9 * std::max(1.0, (t - c.gaze_origin()).norm() * 1e3),
              "%s: fixation point off by %.3g m", R::kName, (f.point - t).norm());
    // From an arbitrary measured neck, the eyes (on that neck) still fixate the point.
    Vec<R> qm = c.goal().q;
    for (int i = 0; i < 3; ++i) qm[i] += 0.05 * U(rng);
    Vec<R> qe = c.update(meas<R>(qm)).q_des;
    if (reached(c.last().status)) {
      qe.template head<3>() = qm.template head<3>();
      const double e2 = gaze_error<R>(h, qe, t);
      CHECK_MSG(e2 <= kTol, "%s: eyes on the measured neck: gaze error %.3g rad", R::kName, e2);
    }
  }
  CHECK_MSG(n_ok > n / 2, "%s: only %ld of %ld targets reached", R::kName, n_ok, n);
  std::printf("%s look_at_point: %ld/%ld reached, worst gaze error %.2e rad\n", R::kName, n_ok, n, worst);
}

template <class R>
static void test_angles(const typename R::Head& h, double scale) {
  typename R::Controller c(h, teleport());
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
    settle<R>(c);
    if (!reached(c.goal().status)) continue;
    ++n_ok;
    const Fixation f = c.fixation();
    const double e = std::max({std::abs(f.angles.azimuth - az), std::abs(f.angles.elevation - el), std::abs(f.angles.vergence - ver)});
    worst = std::max(worst, e);
    CHECK_MSG(f.valid && e <= kTol, "%s look_at_angles: angle error %.3g rad", R::kName, e);
    // Relative = absolute composed with the current angles.
    const double da = deg2rad(8) * U(rng), de = deg2rad(6) * U(rng), dv = deg2rad(3) * U(rng);
    const GazeAngles cur = f.angles;
    c.look_at_angles(da, de, dv, true);
    const Vec3 rel = c.target();
    c.look_at_angles(cur.azimuth + da, cur.elevation + de, cur.vergence + dv);
    CHECK_MSG((rel - c.target()).norm() < 1e-12, "relative != absolute composed: %.3g m", (rel - c.target()).norm());
    settle<R>(c);
    if (reached(c.goal().status)) {
      const Fixation g = c.fixation();
      const double e2 = std::max({std::abs(g.angles.azimuth - cur.azimuth - da), std::abs(g.angles.elevation - cur.elevation - de),
                                  std::abs(g.angles.vergence - cur.vergence - dv)});
      CHECK_MSG(e2 <= kTol, "%s relative angles: error %.3g rad", R::kName, e2);
    }
  }
  CHECK_MSG(n_ok > n / 2, "%s: only %ld of %ld angle commands reached", R::kName, n_ok, n);
  std::printf("%s look_at_angles: %ld/%ld reached, worst angle error %.2e rad\n", R::kName, n_ok, n, worst);
}

template <class R>
static void test_pixel(const typename R::Head& h, double scale) {
  typename R::Controller c(h, teleport());
  Intrinsics kc;
  kc.fx = 300;
  kc.fy = 280;
  kc.cx = 150;
  kc.cy = 130;
  c.set_intrinsics(R::eye(R::kEyes - 1), kc);  // the left eye's (stereo), the one eye's (mono)
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const long n = check::scaled(10000, scale);
  double worst_px = 0;
  long n_ok = 0;
  for (long k = 0; k < n; ++k) {
    Vec<R> q;
    for (int i = 0; i < R::N; ++i) q[i] = (R::N == 6 && i == 5) ? 0.3 * U(rng) : 0.4 * (2 * U(rng) - 1);
    c.set_state(meas<R>(q));
    const int e = static_cast<int>(k % R::kEyes);
    const Eye eye = R::eye(e);
    const Intrinsics& K = c.intrinsics(eye);
    const double u = 320 * U(rng), v = 240 * U(rng), z = 0.3 + 2.0 * U(rng);
    c.look_at_pixel(eye, u, v, z);
    double pu, pv, pz;
    c.project(eye, c.target(), q, &pu, &pv, &pz);
    const double err = std::hypot(pu - u, pv - v);
    worst_px = std::max(worst_px, err);
    CHECK_MSG(err <= 1e-6 && std::abs(pz - z) < 1e-12, "%s pixel: reprojection %.3g px, depth %.3g", R::kName, err, pz - z);
    // Independent of project(): the camera frame from FK.
    const Frames f = eye_frames<R>(h, q, e);
    const Vec3 cam = f.eye.R.transpose() * (c.target() - f.eye.p);
    CHECK(std::abs(K.fx * cam.x() / cam.z() + K.cx - u) < 1e-6 && std::abs(K.fy * cam.y() / cam.z() + K.cy - v) < 1e-6);
    // At the goal posture every optical axis passes through it, so it sits at the principal point.
    if (reached(c.goal().status)) {
      ++n_ok;
      CHECK(gaze_error<R>(h, c.goal().q, c.target()) <= kTol);
      c.project(eye, c.target(), c.goal().q, &pu, &pv, &pz);
      CHECK_MSG(std::hypot(pu - K.cx, pv - K.cy) < 1e-6, "%s at the goal: pixel (%.9g, %.9g)", R::kName, pu, pv);
    }
    // (cx, cy) is the optical axis.
    c.look_at_pixel(eye, K.cx, K.cy, z);
    CHECK((c.target() - (f.eye.p + z * f.eye.R.col(2))).norm() < 1e-12);
  }
  // iCub convention: u grows to the robot's right, v downward (the zero posture, right eye).
  c.set_state(meas<R>(Vec<R>::Zero()));
  c.set_intrinsics(Eye::Right, Intrinsics{});
  c.look_at_pixel(Eye::Right, 300, 120, 1.0);
  const Vec3 a = c.target();
  c.look_at_pixel(Eye::Right, 160, 230, 1.0);
  const Vec3 b = c.target();
  CHECK_MSG(a.y() > 0.034 + 0.1, "u right: y %.3g", a.y());  // iCub root: y right, z up
  CHECK_MSG(b.z() < 0.3468 - 0.1, "v down: z %.3g", b.z());
  CHECK(n_ok > n / 3);
  std::printf("%s look_at_pixel: worst reprojection %.2e px, %ld/%ld fixated\n", R::kName, worst_px, n_ok, n);
}

template <class R>
static void test_block_bind(const typename R::Head& h, double scale) {
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const long n = check::scaled(3000, scale);
  for (int j = 0; j < 3; ++j) {
    typename R::Controller c(h, teleport());
    const Joint& J = R::motor(h, j);
    const double value = J.lower + (J.upper - J.lower) * (0.3 + 0.4 * U(rng));
    c.block_neck(j, value);
    CHECK(c.neck_blocked(j));
    long reached_n = 0, tried = 0;
    for (long k = 0; k < n; ++k) {
      const Vec3 t = random_target(rng, R::model(h, 0), 0.3, 3.0, deg2rad(80), deg2rad(60));
      c.look_at_point(t);
      Vec<R> qm;
      for (int i = 0; i < R::N; ++i) qm[i] = (R::N == 6 && i == 5) ? 0.2 * U(rng) : 0.3 * (2 * U(rng) - 1);
      qm[j] = value;
      const Vec<R> q1 = c.update(meas<R>(qm)).q_des;
      const Vec<R> q2 = c.update(meas<R>(c.goal().q)).q_des;
      CHECK_MSG(q1[j] == value && q2[j] == value && c.goal().q[j] == value, "%s: blocked %s moved: %.17g", R::kName,
                joint_name(j), q2[j]);
      // Within the eyes' range (seen from the blocked neck's goal): the gaze still gets there.
      bool eyes_ok = !(c.goal().limited & 32u) && c.goal().status != Status::TargetTooClose;
      for (int e = 0; e < R::kEyes; ++e)
        eyes_ok = eyes_ok && eye_ik(R::model(h, e), t, c.goal().q.template head<3>()).status == Status::Ok;
      if (eyes_ok) {
        ++tried;
        const double err = gaze_error<R>(h, q2, t);
        if (err <= kTol) ++reached_n;
        CHECK_MSG(err <= kTol, "%s blocked %s: gaze error %.3g (%s)", R::kName, joint_name(j), err, status_name(c.goal().status));
      }
    }
    CHECK(tried > n / 10);
    std::printf("%s block %s at %.3f: %ld/%ld eye-reachable targets fixated\n", R::kName, joint_name(j), value, reached_n, tried);
    // bind: inside the sub-range
    const double lo = J.lower + 0.4 * (J.upper - J.lower), hi = J.lower + 0.6 * (J.upper - J.lower);
    c.bind_neck(j, lo, hi);
    CHECK(!c.neck_blocked(j));
    long inside = 0, moved = 0;
    for (long k = 0; k < n; ++k) {
      c.look_at_point(random_target(rng, R::model(h, 0), 0.3, 3.0, deg2rad(80), deg2rad(60)));
      const Vec<R> q = c.update(meas<R>(c.goal().q)).q_des;
      if (q[j] >= lo && q[j] <= hi) ++inside;
      if (q[j] > lo && q[j] < hi) ++moved;
    }
    CHECK_MSG(inside == n, "%s: bound %s left [%.3f, %.3f] in %ld cases", R::kName, joint_name(j), lo, hi, n - inside);
    if (j != kNeckRoll) CHECK_MSG(moved > 0, "%s: bound %s never moved inside its range", R::kName, joint_name(j));
    c.clear_neck(j);
    CHECK(c.neck_range(j).first == J.lower && c.neck_range(j).second == J.upper);
  }
}

template <class R>
static void test_motion_done(const typename R::Head& h) {
  typename R::Controller c(h, teleport());
  c.set_state(meas<R>(Vec<R>::Zero()));
  CHECK(c.motion_done(1e-3, 1e-2));  // no command, still
  c.look_at_angles(deg2rad(20), deg2rad(10), deg2rad(10));
  CHECK(!c.motion_done(1e-3, 1e-2));  // far
  c.update(meas<R>(c.goal().q, Vec<R>::Constant(0.1)));
  CHECK(!c.motion_done(1e-3, 1e-2));  // there, but moving
  c.update(meas<R>(c.goal().q));
  CHECK(c.motion_done(1e-9, 0.0));  // there, at rest
  Vec<R> q = c.goal().q;
  q[4] += 0.01;  // eye pan (mono), version (stereo)
  c.update(meas<R>(q));
  CHECK(!c.motion_done(1e-3, 1e-2));
  CHECK(c.motion_done(0.02, 1e-2));
  // Unreachable: done at the closest gaze within limits.
  c.look_at_point(c.gaze_origin() - 2.0 * c.gaze_frame().col(2) + 0.5 * c.gaze_frame().col(0));  // behind
  settle<R>(c);
  CHECK_MSG(c.goal().status == Status::GazeUnreachable, "%s: %s", R::kName, status_name(c.goal().status));
  CHECK(c.motion_done(1e-9, 0.0));
}

// update_torques: the neck references are the goal's, the eyes (on the measured neck) fixate the
// target (FK), and the torques are the law by hand on T^T M T, T^T b (controller_rig.hpp).
template <class R>
static void test_torques(const typename R::Head& h) {
  ControllerConfig cfg;
  cfg.feedforward = true;
  typename R::Controller c(h, cfg);
  const Vec3 t = R::model(h, 0).ik.c1 + Vec3(-1.0, 0.2, 0.1);
  c.look_at_point(t);
  const MeasurementN<R::NM> m;  // zero posture, at rest
  const MotorMat<R> M = MotorMat<R>::Identity() * 0.01;
  const MotorVec<R> bias = MotorVec<R>::Zero();
  const auto& tt = c.update_torques(m, M, bias);
  CHECK(tt.measurement_ok && tt.tau.allFinite());
  CHECK((tt.q_des.template head<3>() - c.goal().q.template head<3>()).norm() < 1e-12);
  Vec<R> qe = tt.q_des;
  qe.template head<3>().setZero();  // the measured neck
  CHECK_MSG(gaze_error<R>(h, qe, t) < kTol, "%s: eyes on the measured neck miss by %.3g", R::kName, gaze_error<R>(h, qe, t));
  const HandTorques<R> ref = hand_torques<R>(cfg.law, m, tt, M, bias, effort_limits<R>(h), true);
  CHECK_MSG((ref.clamped - tt.tau).cwiseAbs().maxCoeff() <= 1e-14, "%s: tau off the law by %.3g", R::kName,
            (ref.clamped - tt.tau).cwiseAbs().maxCoeff());
  CHECK(tt.saturated == ref.mask);
  MeasurementN<R::NM> bad = m;
  bad.q[0] = std::nan("");
  CHECK(!c.update_torques(bad, M, bias).measurement_ok);
}

template <class R>
static void test_bad_input(const typename R::Head& h) {
  using C = typename R::Controller;
  C c(h);
  const double nan = std::nan("");
  CHECK_THROWS_WITH(c.look_at_point(Vec3(0, nan, 0)), "point[1]");
  CHECK_THROWS_WITH(c.look_at_direction(Vec3(0, 0, nan)), "direction[2]");
  CHECK_THROWS_WITH(c.look_at_direction(Vec3::Zero()), "direction");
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
  if (R::kEyes == 1) CHECK_THROWS_WITH(c.look_at_pixel(Eye::Left, 1, 1, 1.0), "the modelled eye (right)");
  CHECK_THROWS_WITH(c.block_neck(3, 0.0), "joint");
  CHECK_THROWS_WITH(c.block_neck(0, R::motor(h, 0).upper + 0.1), "value");
  CHECK_THROWS_WITH(c.block_neck(2, nan), "value");
  CHECK_THROWS_WITH(c.bind_neck(1, 0.2, 0.1), "lower");
  CHECK_THROWS_WITH(c.bind_neck(1, R::motor(h, 1).lower - 0.1, 0.1), "lower");
  CHECK_THROWS_WITH(c.bind_neck(1, 0.0, R::motor(h, 1).upper + 0.1), "upper");
  CHECK_THROWS_WITH(c.motion_done(nan, 0.1), "gaze_tol");
  CHECK_THROWS_WITH(c.motion_done(0.1, -1), "speed_tol");
  Intrinsics k;
  k.fx = 0;
  CHECK_THROWS_WITH(c.set_intrinsics(R::eye(R::kEyes - 1), k), R::kEyes == 2 ? "intrinsics[left].fx" : "intrinsics[right].fx");
  k.fx = 1;
  k.cy = nan;
  CHECK_THROWS_WITH(c.set_intrinsics(Eye::Right, k), "intrinsics[right].cy");
  // The configuration, by field.
  CHECK_THROWS_WITH(C(h, ControllerConfig{}, 0.0), "rate");
  ControllerConfig cfg;
  cfg.implausible_speed = -1;
  CHECK_THROWS_WITH(C(h, cfg), "implausible_speed");
  cfg = ControllerConfig{};
  cfg.law.eye.k = 0;
  CHECK_THROWS_WITH(C(h, cfg), "eye.k");
  cfg = ControllerConfig{};
  cfg.neck.passes = 0;
  CHECK_THROWS_WITH(C(h, cfg), "neck.passes");
  cfg = ControllerConfig{};
  cfg.neck.rule = NeckRule::FixedRoll;
  cfg.neck.roll = R::motor(h, kNeckRoll).upper + 0.1;
  CHECK_THROWS_WITH(C(h, cfg), "neck.roll");
  // The measurement given outside a tick, by motor.
  MeasurementN<R::NM> m;
  m.q[3] = nan;
  CHECK_THROWS_WITH(c.set_state(m), "q[3] (eye_tilt)");
  m = MeasurementN<R::NM>{};
  m.qd[R::NM - 1] = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(c.set_state(m), R::kEyes == 2 ? "qd[5] (eye_pan_left)" : "qd[4] (eye_pan)");
  m = MeasurementN<R::NM>{};
  m.T_world_base.p[1] = nan;
  CHECK_THROWS_WITH(c.set_state(m), "T_world_base");
  // A failed command leaves the state as it was.
  c.look_at_point(Vec3(-1, 0, 0.3));
  const Vec3 before = c.target();
  try {
    c.look_at_pixel(Eye::Right, 1, 1, -1);
  } catch (const std::invalid_argument&) {
  }
  CHECK(c.target() == before);
}

// ---- behaviours of a real head (issue 7), each a fault of the previous controller ----------------

// Tick outputs equal field by field, bit for bit (measurement_ok aside).
template <class Tick>
static bool same_output(const Tick& a, const Tick& b) {
  return a.q_des == b.q_des && a.qd_des == b.qd_des && a.qdd_des == b.qdd_des && a.q_ref == b.q_ref && a.qd_ref == b.qd_ref &&
         a.tau == b.tau && a.tau_control == b.tau_control && a.S == b.S && a.saturated == b.saturated &&
         a.status == b.status && a.has_command == b.has_command && a.ik_held == b.ik_held;
}

// One differentiator per chain. Old code: update_torques(Eye::Right, ...) and (Eye::Left, ...)
// shared one ReferenceDifferentiator, so with both eyes driven each eye's qd_des differenced the
// other eye's pan (wrong by (pan_l - pan_r) / dt, ~100 rad/s at 6 deg of vergence).
// Here: a target moving at constant velocity, feedforward on; each motor's qd_ref equals the
// backward difference (3 x_k - 4 x_k-1 + x_k-2) / (2 dt) of that motor's own q_ref series, and the
// pan motors' qd_ref the true pan rate of the IK (a central difference of solve on the measured neck).
template <class R>
static void test_feedforward_per_chain(const typename R::Head& h, double scale) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  ControllerConfig cfg;
  cfg.feedforward = true;
  const double dt = 1e-3;
  const long cases = check::scaled(60, scale);
  double worst_fd = 0, worst_true = 0, pan_gap = 0;
  for (long k = 0; k < cases; ++k) {
    typename R::Controller c(h, cfg, 1.0 / dt);
    const Vec<R> q0 = random_posture<R>(rng, h, 0.2);
    const Vec3 p0 = random_target(rng, R::model(h, 0), 0.4, 1.2, deg2rad(25), deg2rad(20));
    const Vec3 v(0.25 * U(rng), 0.25 * U(rng), 0.25 * U(rng));  // [m/s]
    const MotorMat<R> M = random_spd<R::NM>(rng, 1e-3);
    std::vector<MotorVec<R>> q_ref;
    for (int i = 0; i < 40; ++i) {
      c.look_at_point(p0 + v * (i * dt));
      const auto& u = (i % 2) ? c.update_torques(meas<R>(q0), M, MotorVec<R>::Zero()) : c.update(meas<R>(q0));
      q_ref.push_back(u.q_ref);
      if (i < 2 || u.status != Status::Ok) continue;
      const MotorVec<R> fd = (3.0 * q_ref[i] - 4.0 * q_ref[i - 1] + q_ref[i - 2]) / (2.0 * dt);
      const double e = (u.qd_ref - fd).cwiseAbs().maxCoeff();
      worst_fd = std::max(worst_fd, e);
      CHECK_MSG(e <= 1e-9, "%s tick %d: qd_ref off the difference of q_ref by %.3g rad/s", R::kName, i, e);
      // The true rate of the eyes' references: the IK on the measured neck at t +- 1e-6 s.
      const NeckVector neck = q0.template head<3>();
      const double hh = 1e-6, t = i * dt;
      const auto ahead = R::Controller::ShapeType::solve(h, p0 + v * (t + hh), &neck, NeckOptions{});
      const auto back = R::Controller::ShapeType::solve(h, p0 + v * (t - hh), &neck, NeckOptions{});
      const MotorVec<R> rate = motors<R>((ahead.q - back.q) / (2 * hh));
      for (int m = 4; m < R::NM; ++m) {  // the pan motors
        const double et = std::abs(u.qd_ref[m] - rate[m]);
        worst_true = std::max(worst_true, et);
        CHECK_MSG(et <= 1e-4 * std::max(1.0, std::abs(rate[m])), "%s tick %d: pan motor %d qd_ref %.9g, IK rate %.9g",
                  R::kName, i, m, u.qd_ref[m], rate[m]);
      }
      if (R::NM == 6) pan_gap = std::max(pan_gap, std::abs(u.qd_ref[5] - u.qd_ref[4]));
    }
  }
  // The eyes really move at different rates (else a shared differentiator would pass unnoticed).
  if (R::NM == 6) CHECK_MSG(pan_gap > 0.05, "pan rates never differ (%.3g rad/s)", pan_gap);
  std::printf("%s feedforward: qd_ref vs difference of q_ref %.2e rad/s, vs IK rate %.2e rad/s\n", R::kName, worst_fd, worst_true);
}

// The hold posture is latched. Old code: without a command update() returned the measured joints
// as the reference, so a head sagging under a gravity-model error was told to stay where it sagged
// (and after stop() the same).
template <class R>
static void test_hold_latched(const typename R::Head& h, double scale) {
  std::mt19937_64 rng(22);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const MotorVec<R> effort = effort_limits<R>(h);
  for (long k = 0; k < check::scaled(100, scale); ++k) {
    ControllerConfig cfg = teleport();
    cfg.feedforward = k % 2;
    typename R::Controller c(h, cfg);
    // A rejected first measurement latches nothing: the first VALID one is held.
    MeasurementN<R::NM> bad = meas<R>(random_posture<R>(rng, h, 0.5));
    bad.q[static_cast<int>(k % R::NM)] = std::nan("");
    CHECK(!c.update(bad).measurement_ok);
    const Vec<R> q_first = random_posture<R>(rng, h, 0.5);
    const MotorVec<R> first_m = motors<R>(q_first);
    Vec<R> sag_rate;
    for (int i = 0; i < R::N; ++i) sag_rate[i] = 0.02 * U(rng);  // [rad per tick]
    const MotorMat<R> M = MotorMat<R>::Identity() * 0.01;
    const MotorVec<R> bias = MotorVec<R>::Zero();
    for (int i = 0; i < 20; ++i) {
      const MeasurementN<R::NM> m = meas<R>(q_first + i * sag_rate);
      const auto& u = (i % 2) ? c.update_torques(m, M, bias) : c.update(m);
      CHECK(u.measurement_ok && !u.has_command);
      CHECK_MSG((u.q_ref - first_m).cwiseAbs().maxCoeff() <= 1e-15, "%s idle tick %d: q_ref left the first measurement by %.3g",
                R::kName, i, (u.q_ref - first_m).cwiseAbs().maxCoeff());
      // (3 x - 4 x + x) / (2 dt) of a constant rounds to ~1e-14 rad/s, not to 0
      CHECK(u.qd_ref.cwiseAbs().maxCoeff() <= 1e-12 && u.qdd_des.cwiseAbs().maxCoeff() <= 1e-9);
      if (i % 2) {  // the torque pulls back toward the latched posture: the law by hand with q_des = first
        const HandTorques<R> ref = hand_torques<R>(cfg.law, m, u, M, bias, effort, cfg.feedforward);
        CHECK((u.q_des - q_first).cwiseAbs().maxCoeff() <= 1e-15);
        CHECK((ref.clamped - u.tau).cwiseAbs().maxCoeff() <= 1e-14);
        for (int j = 0; j < 4; ++j)  // neck and tilt motors: against the sag
          if (std::abs(sag_rate[j]) > 1e-3) CHECK_MSG(u.tau[j] * sag_rate[j] < 0.0, "%s: motor %d does not resist the sag", R::kName, j);
      }
    }
    // A command, then stop(): the head holds where it comes to rest from the measured state at the
    // first tick after stop() (here at rest: that measurement), not the last goal, and not the
    // measurements after it.
    c.look_at_point(random_target(rng, R::model(h, 0), 0.5, 2.0, deg2rad(40), deg2rad(30)));
    for (int i = 0; i < 10; ++i) c.update(meas<R>(q_first + (0.1 * i) * sag_rate));
    c.stop();
    const MotorVec<R> last_ref = motors<R>(q_first);
    for (int i = 0; i < 10; ++i) {
      const MeasurementN<R::NM> m = meas<R>(q_first - (0.5 * i) * sag_rate);
      const auto& u = (i % 2) ? c.update_torques(m, M, bias) : c.update(m);
      CHECK(u.measurement_ok && !u.has_command);
      CHECK_MSG((u.q_ref - last_ref).cwiseAbs().maxCoeff() <= 1e-15, "%s stopped tick %d: q_ref moved by %.3g", R::kName, i,
                (u.q_ref - last_ref).cwiseAbs().maxCoeff());
      CHECK(u.qd_ref.cwiseAbs().maxCoeff() <= 1e-12);
      if (i > 0) CHECK((u.q_ref - m.q).cwiseAbs().maxCoeff() > 1e-3);  // the measurement is elsewhere
    }
  }
}

// stop() before the first tick (a robot loop that stops the head at start-up): the head holds
// where it stands, the first valid measurement (or set_state's), not the controller's initial
// zero posture. Found while writing these tests: stop() latched the zero posture (up to 0.8 rad
// away in these cases), so the first tick pulled the head there.
template <class R>
static void test_stop_before_first_tick(const typename R::Head& h, double scale) {
  std::mt19937_64 rng(25);
  for (long k = 0; k < check::scaled(60, scale); ++k) {
    const Vec<R> q = random_posture<R>(rng, h, 0.6);
    const int variant = static_cast<int>(k % 3);  // stop alone; after a command; after set_state and a command
    typename R::Controller c(h, teleport());
    if (variant == 2) c.set_state(meas<R>(q));
    if (variant >= 1) c.look_at_point(random_target(rng, R::model(h, 0), 0.5, 2.0, deg2rad(40), deg2rad(30)));
    c.stop();
    for (int i = 0; i < 3; ++i) {
      const auto& u = c.update(meas<R>(q + Vec<R>::Constant(0.01 * i)));  // then it sags
      CHECK_MSG((u.q_ref - motors<R>(q)).cwiseAbs().maxCoeff() <= 1e-15, "%s stop before a tick (variant %d), tick %d: holds %.3g rad away from the measurement",
                R::kName, variant, i, (u.q_ref - motors<R>(q)).cwiseAbs().maxCoeff());
    }
  }
}

// A rejected measurement keeps the last valid output. Old code: a non-finite measurement gave
// smc.valid = false and tau = 0 (the head dropped under gravity), and an absurd speed was used.
// Here: gravity-like bias, feedforward; one bad tick (NaN, inf, a speed 100x or 10.5x the motor's
// velocity limit, a joint far outside its range, a non-finite base pose, M or bias) returns
// exactly the previous output with measurement_ok false; the next valid tick equals a fresh
// controller's fed the same history without the bad tick.
template <class R>
static void test_rejected_measurement(const typename R::Head& h, double scale) {
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  ControllerConfig cfg;
  cfg.feedforward = true;
  const long cases = check::scaled(140, scale);
  long kinds_seen = 0;
  for (long k = 0; k < cases; ++k) {
    typename R::Controller c(h, cfg), fresh(h, cfg);
    const Vec3 t = random_target(rng, R::model(h, 0), 0.4, 2.0, deg2rad(40), deg2rad(30));
    c.look_at_point(t);
    fresh.look_at_point(t);
    const Vec<R> q0 = random_posture<R>(rng, h, 0.4);
    Vec<R> dq;
    for (int i = 0; i < R::N; ++i) dq[i] = 2e-3 * U(rng);
    const MotorMat<R> M = random_spd<R::NM>(rng, 1e-3);
    MotorVec<R> bias;
    for (int i = 0; i < R::NM; ++i) bias[i] = 0.1 * R::motor(h, i).effort_limit * U(rng);  // "gravity"
    const int bad_at = 5 + static_cast<int>(k % 7), n_ticks = bad_at + 4;
    const int kind = static_cast<int>(k % 7), joint = static_cast<int>((k / 7) % R::NM);
    const bool torques = (k / 7) % 3 != 0;
    for (int i = 0; i < n_ticks; ++i) {
      MeasurementN<R::NM> m = meas<R>(q0 + i * dq, dq * 1e3);
      MotorMat<R> Mi = M;
      MotorVec<R> bi = bias;
      if (i == bad_at) {
        const double vmax = R::motor(h, joint).velocity_limit;
        switch (kind) {
          case 0: m.q[joint] = std::nan(""); break;
          case 1: m.qd[joint] = -std::numeric_limits<double>::infinity(); break;
          case 2: m.qd[joint] = 100.0 * vmax; break;
          case 3: m.qd[joint] = -10.5 * vmax; break;  // just beyond implausible_speed (10)
          case 4: m.q[joint] = R::motor(h, joint).upper + 0.6; break;  // beyond the 0.5 rad margin
          case 5: m.T_world_base.R(1, 2) = std::nan(""); break;
          default:
            if (torques) Mi(joint, 0) = std::numeric_limits<double>::infinity();
            else m.q[joint] = R::motor(h, joint).lower - 1.0;
        }
        const typename R::Controller::Tick before = c.last_tick();
        const auto& u = torques ? c.update_torques(m, Mi, bi) : c.update(m);
        CHECK_MSG(!u.measurement_ok, "%s: bad measurement (kind %d, motor %d) accepted", R::kName, kind, joint);
        CHECK_MSG(same_output(u, before), "%s: a rejected tick changed the output (kind %d)", R::kName, kind);
        CHECK(c.rejected_measurements() == 1);
        if (torques) CHECK_MSG(!u.tau.isZero(0.0) && u.tau.allFinite(), "%s: held torque lost", R::kName);
        kinds_seen |= 1L << kind;
        continue;
      }
      const auto& u = torques ? c.update_torques(m, Mi, bi) : c.update(m);
      const auto& f = torques ? fresh.update_torques(m, Mi, bi) : fresh.update(m);
      CHECK(u.measurement_ok && f.measurement_ok);
      CHECK_MSG(same_output(u, f), "%s tick %d after a rejected one (kind %d): differs from a fresh controller", R::kName, i, kind);
    }
    // Accepted just inside the bounds: 9.5x the velocity limit, 0.4 rad beyond the range (there
    // by set_state: from q0 in one tick it would be a jump).
    MeasurementN<R::NM> m = meas<R>(q0);
    m.qd[joint] = 9.5 * R::motor(h, joint).velocity_limit;
    c.set_state(m);
    CHECK(c.update(m).measurement_ok);
    m = meas<R>(q0);
    m.q[joint] = R::motor(h, joint).upper + 0.4;
    c.set_state(m);
    CHECK(c.update(m).measurement_ok);
  }
  CHECK(kinds_seen == 0x7f);
}

// look_at_direction: once the references are reached, every optical axis is parallel to the
// direction (FK; world frame, also on a moving base) within 1e-9 rad. The previous controller had
// no direction command (a far point instead overflowed the IK at |p| >= 1e154 m).
template <class R>
static void test_look_at_direction(const typename R::Head& h, double scale) {
  std::mt19937_64 rng(24);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const long n = check::scaled(2000, scale);
  long n_ok = 0;
  double worst = 0;
  for (long k = 0; k < n; ++k) {
    typename R::Controller c(h, teleport());
    Transform T_wb;
    if (k % 2) {
      T_wb.R = axis_rotation(Vec3(U(rng), U(rng), U(rng)).normalized(), 0.2 * U(rng));
      T_wb.p = Vec3(U(rng), U(rng), U(rng));
    }
    const Vec<R> q0 = random_posture<R>(rng, h, 0.3);
    c.set_state(meas<R>(q0, Vec<R>::Zero(), T_wb));
    const double az = deg2rad(35) * U(rng), el = deg2rad(25) * U(rng);
    const Vec3 d_base = c.gaze_frame() * Vec3(std::cos(el) * std::sin(az), -std::sin(el), std::cos(el) * std::cos(az));
    const Vec3 d = (T_wb.R * d_base) * (0.5 + 2.0 * std::abs(U(rng)));  // any length
    c.look_at_direction(d);
    Vec<R> q = q0;
    Status st = Status::InvalidInput;
    for (int i = 0; i < 6; ++i) {  // the measured posture follows the references
      const auto& u = c.update(meas<R>(q, Vec<R>::Zero(), T_wb));
      q = u.q_des;
      st = u.status;
    }
    if (!reached(st)) continue;
    ++n_ok;
    for (int e = 0; e < R::kEyes; ++e) {
      const Vec3 axis = T_wb.R * eye_frames<R>(h, q, e).eye.R.col(2);
      const double a = angle_between(axis, d);
      worst = std::max(worst, a);
      CHECK_MSG(a <= 1e-9, "%s direction case %ld eye %d: axis off by %.3g rad", R::kName, k, e, a);
    }
    double ge[2];
    c.gaze_errors(q, ge);
    CHECK(ge[0] <= 1e-9 && ge[R::kEyes - 1] <= 1e-9);
  }
  CHECK_MSG(n_ok > n / 2, "%s: only %ld of %ld directions reached", R::kName, n_ok, n);
  std::printf("%s look_at_direction: %ld/%ld reached, worst axis angle %.2e rad\n", R::kName, n_ok, n, worst);
}

// Delay compensation: on a plant whose M and b are constant (a linear double integrator, simulated
// here with the torque held over each period) and whose measurement is `d` ticks old, the
// controller's measured_q() / measured_qd() (its prediction) equal the plant's CURRENT state, on
// random M, b, starts and targets; with fewer than d ticks sent, the prediction uses those sent.
template <class R>
static void test_delay_prediction(const typename R::Head& h, double scale) {
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const long cases = check::scaled(40, scale);
  const double rate = 1000.0, dt = 1.0 / rate;
  double worst = 0.0;
  long compared = 0, outside = 0;
  for (long c = 0; c < cases; ++c) {
    const int d = 1 + static_cast<int>(c % 8);
    ControllerConfig cfg;
    cfg.feedforward = (c % 2) == 0;
    cfg.torque_law = (c % 3) == 0 ? TorqueLaw::ComputedTorquePd : TorqueLaw::SlidingMode;
    cfg.delay = d * dt;
    typename R::Controller ctl(h, cfg, rate);
    const Vec3 t = R::model(h, 0).ik.c1 + Vec3(-1.0, 0.3 * U(rng), 0.2 * U(rng));
    ctl.look_at_point(t);
    // Heavy joints (the effort limits then bound the accelerations: the state stays near its start,
    // within the limits, where the prediction is not clamped).
    const MotorMat<R> M = random_spd<R::NM>(rng, 1.0);
    const MotorVec<R> b = MotorVec<R>::Constant(0.01 * U(rng));
    const Eigen::LDLT<MotorMat<R>> ldlt(M);
    std::vector<MotorVec<R>> q{motors<R>(random_posture<R>(rng, h, 0.3))}, qd{MotorVec<R>::Zero()};
    for (int k = 0; k < 40; ++k) {
      const int j = std::max(0, k - d);  // the sample the plant's sensor gives: d ticks old (the first at start)
      MeasurementN<R::NM> m;
      m.q = q[j];
      m.qd = qd[j];
      const auto& u = ctl.update_torques(m, M, b);
      const Vec<R> qc = control<R>(q[k]);
      bool inside = true;  // this test plant has no stops; the prediction stops at the limits, as a head does
      for (int i = 0; i < R::N; ++i) inside &= qc[i] >= R::lower(h, i) && qc[i] <= R::upper(h, i);
      ++compared;
      if (inside) {
        const double err = std::max((ctl.measured_q() - qc).cwiseAbs().maxCoeff(),
                                    dt * (ctl.measured_qd() - control<R>(qd[k])).cwiseAbs().maxCoeff());
        worst = std::max(worst, err);
      } else {
        ++outside;
      }
      const MotorVec<R> a = ldlt.solve(u.tau - b);  // the plant: the torque held over [t_k, t_k+1)
      q.push_back(q[k] + dt * qd[k] + 0.5 * dt * dt * a);
      qd.push_back(qd[k] + dt * a);
    }
  }
  CHECK_MSG(worst < 1e-9, "%s: the delay prediction misses the current state by %.3g rad", R::kName, worst);
  CHECK_MSG(outside * 10 < compared, "%s: %ld of %ld ticks beyond the limits (the test must stay inside)", R::kName, outside,
            compared);
  std::printf("%s delay compensation: prediction within %.2e rad of the current state (%ld cases, 1-8 ticks, %ld of %ld "
              "ticks inside the limits)\n", R::kName, worst, cases, compared - outside, compared);
}

// The state observer (ControllerConfig::observer_bandwidth), on the test plant of the delay
// prediction plus an acceleration disturbance the controller's model does not have (constant per
// joint): with exact angles and a measured velocity that is pure noise (the observer must not use
// it), measured_q() / measured_qd() converge to the plant's CURRENT state through 0-5 ticks of
// delay; with angles quantised to a 4096-count encoder and the velocity differenced from them, the
// estimate's velocity is several times closer to the truth than the differenced one. A bandwidth
// above rate / 4 is refused, naming the field.
template <class R>
static void test_observer(const typename R::Head& h, double scale) {
  std::mt19937_64 rng(33);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const long cases = check::scaled(24, scale);
  const double rate = 1000.0, dt = 1.0 / rate, count = 2.0 * M_PI / 4096.0;
  double worst_exact = 0.0, sq_obs = 0.0, sq_diff = 0.0;
  long compared = 0, outside = 0;
  for (long c = 0; c < cases; ++c) {
    const int d = static_cast<int>(c % 6);
    const bool quantised = (c % 2) == 1;
    ControllerConfig cfg;
    cfg.feedforward = true;
    cfg.delay = d * dt;
    cfg.observer_bandwidth = 100.0;
    typename R::Controller ctl(h, cfg, rate);
    if (c % 3 == 0) ctl.look_at_point(R::model(h, 0).ik.c1 + Vec3(-1.0, 0.1 * U(rng), 0.1 * U(rng)));  // else: holding
    const MotorMat<R> M = random_spd<R::NM>(rng, 1.0);
    const MotorVec<R> b = MotorVec<R>::Constant(0.01 * U(rng));
    const MotorVec<R> w = 0.05 * MotorVec<R>::NullaryExpr([&](Eigen::Index) { return U(rng); });  // [rad/s^2] unmodelled
    const Eigen::LDLT<MotorMat<R>> ldlt(M);
    std::vector<MotorVec<R>> q{motors<R>(random_posture<R>(rng, h, 0.3))}, qd{MotorVec<R>::Zero()}, meas;
    for (int k = 0; k < 400; ++k) {
      const int j = std::max(0, k - d);
      MeasurementN<R::NM> m;
      if (quantised) {
        m.q = (q[j] / count).array().round().matrix() * count;
        const MotorVec<R> prev = meas.empty() ? m.q : meas.back();
        m.qd = (m.q - prev) / dt;  // what a driver reports: the difference of the counts
        meas.push_back(m.q);
      } else {
        m.q = q[j];
        m.qd = qd[j] + MotorVec<R>::NullaryExpr([&](Eigen::Index) { return 2.0 * U(rng); });  // not to be used
      }
      const auto& u = ctl.update_torques(m, M, b);
      const Vec<R> qc = control<R>(q[k]), vc = control<R>(qd[k]);
      bool inside = true;
      for (int i = 0; i < R::N; ++i) inside &= qc[i] >= R::lower(h, i) && qc[i] <= R::upper(h, i);
      ++compared;
      if (!inside) {
        ++outside;
      } else if (k >= 300 && !quantised) {
        worst_exact = std::max({worst_exact, (ctl.measured_q() - qc).cwiseAbs().maxCoeff(),
                                dt * (ctl.measured_qd() - vc).cwiseAbs().maxCoeff()});
      } else if (k >= 100 && quantised && d == 1) {  // the differenced velocity is that of the sample's time
        sq_obs += (ctl.measured_qd() - vc).squaredNorm();
        sq_diff += (control<R>(m.qd) - control<R>(qd[j])).squaredNorm();
      }
      const MotorVec<R> a = ldlt.solve(u.tau - b) + w;
      q.push_back(q[k] + dt * qd[k] + 0.5 * dt * dt * a);
      qd.push_back(qd[k] + dt * a);
    }
  }
  CHECK_MSG(worst_exact < 1e-8, "%s: the observer misses the current state by %.3g rad", R::kName, worst_exact);
  CHECK_MSG(sq_diff > 0.0 && sq_obs < 0.1 * sq_diff, "%s: the observer's velocity error (%.3g rad/s, root of the sum of squares) "
            "is not below 0.32 of the differenced encoder's (%.3g)", R::kName, std::sqrt(sq_obs), std::sqrt(sq_diff));
  CHECK_MSG(outside * 2 < compared, "%s: %ld of %ld ticks beyond the limits (the test must stay inside)", R::kName, outside,
            compared);
  bool threw = false;
  try {
    ControllerConfig bad;
    bad.observer_bandwidth = 300.0;
    typename R::Controller ctl(h, bad, rate);
  } catch (const std::invalid_argument& e) {
    threw = std::string(e.what()).find("observer_bandwidth") != std::string::npos;
  }
  CHECK_MSG(threw, "%s: observer_bandwidth 300 1/s at 1 kHz (above rate / 4) was not refused by name", R::kName);
  std::printf("%s observer: exact angles, noise for a velocity, 0-5 ticks late: within %.2e of the current state; "
              "4096 counts: velocity error %.3f of the differenced encoder's (RMS ratio)\n", R::kName, worst_exact,
              std::sqrt(sq_obs / sq_diff));
}

// The computed-torque PD: the torques are tau_c = Mc (qdd_ff + (lambda + k/eps) e' + lambda k/eps e) + b_c,
// checked by hand on random states and gains, through the motor map.
template <class R>
static void test_ctpd(const typename R::Head& h, double scale) {
  std::mt19937_64 rng(32);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const long n = check::scaled(500, scale);
  double worst = 0.0;
  for (long i = 0; i < n; ++i) {
    ControllerConfig cfg;
    cfg.torque_law = TorqueLaw::ComputedTorquePd;
    cfg.feedforward = (i % 2) == 0;
    cfg.law.neck = SmcGains{1.0 + 9.0 * U(rng), 5.0 + 50.0 * U(rng), 0.05 + U(rng)};
    cfg.law.eye = SmcGains{5.0 + 200.0 * U(rng), 20.0 + 2000.0 * U(rng), 0.05 + 5.0 * U(rng)};
    cfg.torque_limits = false;
    typename R::Controller c(h, cfg);
    c.look_at_point(R::model(h, 0).ik.c1 + Vec3(-1.0, U(rng) - 0.5, U(rng) - 0.5));
    const Vec<R> q = random_posture<R>(rng, h, 0.5);
    Vec<R> qd;
    for (int j = 0; j < R::N; ++j) qd[j] = 0.3 * (U(rng) - 0.5);
    const MeasurementN<R::NM> m = meas<R>(q, qd);
    const MotorMat<R> M = random_spd<R::NM>(rng, 1e-3);
    const MotorVec<R> bias = MotorVec<R>::Constant(0.02 * U(rng));
    const auto& u = c.update_torques(m, M, bias);
    Vec<R> acc;
    for (int j = 0; j < R::N; ++j) {
      const SmcGains& g = j < 3 ? cfg.law.neck : cfg.law.eye;
      const double kp = g.lambda * g.k / g.eps, kd = g.lambda + g.k / g.eps;
      acc[j] = u.qdd_des[j] + kd * (u.qd_des[j] - qd[j]) + kp * (u.q_des[j] - q[j]);
    }
    const auto T = R::T();
    const Vec<R> tau_c = T.transpose() * M * T * acc + T.transpose() * bias;
    const MotorVec<R> tau_m = T.transpose().inverse() * tau_c;
    worst = std::max(worst, (tau_m - u.tau).cwiseAbs().maxCoeff() / (1e-12 + tau_m.cwiseAbs().maxCoeff()));
  }
  CHECK_MSG(worst < 1e-12, "%s: computed-torque PD off the formula by %.3g (relative)", R::kName, worst);
}

// The reference generators, with a perfect servo (the measurement is the last reference): every
// reference within the joint limits; at rest on the
// goal (the IK's solution for the target from the goal neck) at the end, the target fixated; no steps;
// the closed-loop neck within its velocity limits; the minimum-jerk neck, whose goal stays put,
// follows the quintic q0 + (g - q0) s(t / T) (s = 10 x^3 - 15 x^4 + 6 x^5) to 1e-9.
template <class R>
static void test_generators(const typename R::Head& h, double scale) {
  std::mt19937_64 rng(33);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const long cases = check::scaled(12, scale);
  const double rate = 1000.0, dt = 1.0 / rate;
  double worst_quintic = 0.0, worst_end = 0.0, worst_jump = 0.0, worst_limit = 0.0, worst_speed = 0.0;
  for (long c = 0; c < cases; ++c) {
    const bool minjerk = (c % 2) == 1;
    ControllerConfig cfg;
    cfg.reference = minjerk ? ReferenceMode::MinimumJerk : ReferenceMode::ClosedLoop;
    if (!minjerk && (c % 4) == 0) {  // the tuned profile's gains, feedforward on
      cfg.law.neck = SmcGains{5.0, 15.0, 0.1};
      cfg.law.eye = SmcGains{150.0, 1350.0, 4.5};
      cfg.feedforward = true;
    }
    cfg.neck_time = 0.5 + 0.5 * (U(rng) + 1.0);
    cfg.eye_time = 0.2 + 0.075 * (U(rng) + 1.0);
    typename R::Controller ctl(h, cfg, rate);
    const Vec3 t = R::model(h, 0).ik.c1 + Vec3(-1.0, 0.5 * U(rng), 0.3 * U(rng));
    const Vec<R> q0 = random_posture<R>(rng, h, 0.2);
    ctl.update(meas<R>(q0));  // latches at q0
    ctl.look_at_point(t);
    Vec<R> q = q0, qd = Vec<R>::Zero();
    const Vec<R> g_neck = ctl.goal().q;
    const int ticks = static_cast<int>(6.0 * rate);
    for (int k = 1; k <= ticks; ++k) {
      const auto& u = ctl.update(meas<R>(q, qd));
      for (int i = 0; i < R::N; ++i) {
        // at most the coordinate's speed limit for a tick (two eyes: vergence twice a pan's), plus
        // the acceleration held over the tick
        const double vmax = (R::N == 6 && i == 5) ? 2.0 * R::motor(h, 4).velocity_limit : R::motor(h, std::min(i, 4)).velocity_limit;
        worst_jump = std::max(worst_jump, std::abs(u.q_des[i] - q[i]) - vmax * dt - 1e-3);
        worst_limit = std::max({worst_limit, R::lower(h, i) - u.q_des[i], u.q_des[i] - R::upper(h, i)});
        if (!minjerk && i < 3) worst_speed = std::max(worst_speed, std::abs(u.qd_des[i]) - R::motor(h, i).velocity_limit);
      }
      if (minjerk) {
        const double x = std::min(1.0, k * dt / cfg.neck_time);  // the quintic starts at the command
        const double sx = x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
        for (int i = 0; i < 3; ++i)
          worst_quintic = std::max(worst_quintic, std::abs(u.q_des[i] - (q0[i] + (g_neck[i] - q0[i]) * sx)));
      }
      q = u.q_des;
      qd = u.qd_des;
    }
    worst_end = std::max({worst_end, (q - ctl.goal().q).cwiseAbs().maxCoeff(), qd.cwiseAbs().maxCoeff()});
    CHECK_MSG(gaze_error<R>(h, q, t) < 1e-6, "%s %s: gaze error %.3g rad at the end", R::kName,
              minjerk ? "minjerk" : "closed loop", gaze_error<R>(h, q, t));
  }
  CHECK_MSG(worst_quintic < 1e-9, "%s: minimum-jerk neck off the quintic by %.3g rad", R::kName, worst_quintic);
  CHECK_MSG(worst_end < 1e-6, "%s: generators not at rest on the goal after 6 s (%.3g)", R::kName, worst_end);
  CHECK_MSG(worst_jump <= 0.0, "%s: a reference step %.3g rad beyond the speed limit in one tick", R::kName, worst_jump);
  CHECK_MSG(worst_speed <= 0.0, "%s: a closed-loop neck reference %.3g rad/s beyond its velocity limit", R::kName, worst_speed);
  CHECK_MSG(worst_limit <= 0.0, "%s: a reference beyond the joint limits by %.3g rad", R::kName, worst_limit);
  std::printf("%s generators: min-jerk neck on the quintic within %.2e rad; at rest on the goal within %.2e\n", R::kName,
              worst_quintic, worst_end);
}

template <class R>
static void run_all(double scale) {
  const typename R::Head h = R::make();
  test_point<R>(h, scale);
  test_angles<R>(h, scale);
  test_pixel<R>(h, scale);
  test_block_bind<R>(h, scale);
  test_motion_done<R>(h);
  test_torques<R>(h);
  test_bad_input<R>(h);
  test_feedforward_per_chain<R>(h, scale);
  test_hold_latched<R>(h, scale);
  test_stop_before_first_tick<R>(h, scale);
  test_rejected_measurement<R>(h, scale);
  test_look_at_direction<R>(h, scale);
  test_delay_prediction<R>(h, scale);
  test_observer<R>(h, scale);
  test_ctpd<R>(h, scale);
  test_generators<R>(h, scale);
}

int main(int argc, char** argv) {
  const double scale = check::cases_scale(argc, argv);
  run_all<MonoRig>(scale);
  run_all<StereoRig>(scale);
  return check::finish("test_controller");
}
