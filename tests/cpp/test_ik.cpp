// The algebraic gaze IK: properties on many seeded random targets, checked through FK.
#include <random>

#include "check.hpp"
#include "common.hpp"

using namespace gazectl;
using namespace testing_util;

constexpr double kTol = 1e-9;  // [rad]

struct FkErrors {
  double gaze, face, tilt;
};

// Errors of q measured through the full FK (independent of the IK's own residuals).
static FkErrors fk_errors(const HeadModel& m, const JointVector& q, const Vec3& t) {
  const Frames f = fk(m, q);
  return FkErrors{angle_between(f.eye.R.col(2), t - f.eye.p), angle_between(f.head_center.R.col(2), t - f.head_center.p),
                  std::abs(std::asin(f.head_center.R.col(0).dot(m.up)))};
}

static bool within_limits(const HeadModel& m, const JointVector& q) {
  for (int i = 0; i < kJoints; ++i)
    if (!(q[i] >= m.joints[i].lower && q[i] <= m.joints[i].upper)) return false;
  return true;
}

static void random_targets(const HeadModel& m, double scale, const char* label) {
  std::mt19937_64 rng(12345);
  const long n = check::scaled(100000, scale);
  long counts[5] = {0, 0, 0, 0, 0};
  double worst_gaze = 0, worst_face = 0, worst_tilt = 0, worst_report = 0;
  for (long k = 0; k < n; ++k) {
    // Wide: in front of the head, 0.1 .. 3 m, +-80 deg azimuth, +-60 deg elevation (many limited).
    const Vec3 t = random_target(rng, m, 0.1, 3.0, deg2rad(80), deg2rad(60));
    const GazeResult r = solve(m, t);
    counts[static_cast<int>(r.status)]++;
    CHECK_MSG(within_limits(m, r.q), "angles outside limits, status %s", status_name(r.status));
    CHECK(r.q.allFinite() && std::isfinite(r.gaze_error) && std::isfinite(r.face_error) && std::isfinite(r.side_tilt));
    const FkErrors e = fk_errors(m, r.q, t);
    // The reported residuals are the real ones.
    worst_report = std::max({worst_report, std::abs(e.gaze - r.gaze_error), std::abs(e.face - r.face_error)});
    if (r.status == Status::Ok || r.status == Status::NeckLimited) {
      worst_gaze = std::max(worst_gaze, e.gaze);
      CHECK_MSG(e.gaze <= kTol, "gaze error %g, status %s", e.gaze, status_name(r.status));
    }
    if (r.status == Status::Ok) {
      worst_face = std::max(worst_face, e.face);
      worst_tilt = std::max(worst_tilt, e.tilt);
      CHECK_MSG(e.face <= kTol && e.tilt <= kTol, "face %g tilt %g", e.face, e.tilt);
    }
    if (r.status == Status::NeckLimited || r.status == Status::GazeUnreachable) CHECK(r.limited != 0);
    if (r.status == Status::Ok) CHECK(r.limited == 0);
  }
  CHECK(worst_report < 1e-12);
  CHECK_MSG(counts[0] > n / 4 && counts[1] > 0 && counts[2] > 0, "status mix %ld %ld %ld", counts[0], counts[1], counts[2]);
  std::printf("%s: %ld targets: ok %ld, neck_limited %ld, gaze_unreachable %ld, too_close %ld, invalid %ld; "
              "max gaze %.2e, face %.2e, side tilt %.2e rad\n",
              label, n, counts[0], counts[1], counts[2], counts[3], counts[4], worst_gaze, worst_face, worst_tilt);
}

// Targets on the whole sphere around the head, 0.1-3 m: steep and behind-the-head ones included.
static void sphere_targets(const HeadModel& m, double scale) {
  std::mt19937_64 rng(4242);
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const Vec3 hc = fk(m, JointVector::Zero()).head_center.p;
  const long n = check::scaled(100000, scale);
  double worst = 0;
  long ok = 0;
  for (long k = 0; k < n; ++k) {
    const Vec3 t = hc + (0.1 + 2.9 * U(rng)) * Vec3(N(rng), N(rng), N(rng)).normalized();
    const GazeResult r = solve(m, t);
    CHECK(within_limits(m, r.q) && std::isfinite(r.gaze_error) && std::isfinite(r.face_error));
    const FkErrors e = fk_errors(m, r.q, t);
    if (r.status == Status::Ok || r.status == Status::NeckLimited) CHECK_MSG(e.gaze <= kTol, "sphere gaze %g", e.gaze);
    if (r.status == Status::Ok) {
      ++ok;
      worst = std::max({worst, e.face, e.tilt});
      CHECK_MSG(e.face <= kTol && e.tilt <= kTol, "sphere face %g tilt %g", e.face, e.tilt);
    }
  }
  std::printf("whole sphere: %ld targets, %ld ok, max face error / side tilt %.2e rad\n", n, ok, worst);
}

// Eye_IK from a measured neck that is not the Neck_IK result (the control loop's case).
static void measured_neck(const HeadModel& m, double scale) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  double worst = 0;
  long reached = 0;
  const long n = check::scaled(50000, scale);
  for (long k = 0; k < n; ++k) {
    const Vec3 t = random_target(rng, m, 0.2, 3.0, deg2rad(60), deg2rad(40));
    const GazeResult ideal = solve(m, t);
    if (ideal.status != Status::Ok) continue;
    NeckVector neck = ideal.q.head<3>();
    for (int i = 0; i < 3; ++i) neck[i] += 0.15 * U(rng);  // a neck still on its way
    const GazeResult r = solve(m, t, neck);
    CHECK((r.q.head<3>() - ideal.q.head<3>()).norm() == 0.0);  // Neck_IK does not depend on the measured neck
    JointVector qm;
    qm << neck, r.q.tail<2>();
    const FkErrors e = fk_errors(m, qm, t);
    CHECK(std::abs(e.gaze - r.gaze_error) < 1e-12);
    if (r.status == Status::Ok || r.status == Status::NeckLimited) {
      ++reached;
      worst = std::max(worst, e.gaze);
      CHECK_MSG(e.gaze <= kTol, "gaze %g from measured neck", e.gaze);
    }
  }
  CHECK(reached > n / 2);
  std::printf("measured neck: %ld reached, max gaze error %.2e rad\n", reached, worst);
}

static void fixed_roll(const HeadModel& m, double scale) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  double worst = 0;
  long ok = 0;
  const long n = check::scaled(50000, scale);
  for (long k = 0; k < n; ++k) {
    const Vec3 t = random_target(rng, m, 0.15, 3.0, deg2rad(60), deg2rad(40));
    NeckOptions o;
    o.rule = NeckRule::FixedRoll;
    o.roll = 0.3 * U(rng);
    const GazeResult r = solve(m, t, o);
    CHECK(within_limits(m, r.q));
    if (r.status == Status::Ok) {
      ++ok;
      CHECK(r.q[kNeckRoll] == o.roll);
      const FkErrors e = fk_errors(m, r.q, t);
      worst = std::max({worst, e.face, e.gaze});
      CHECK_MSG(e.face <= kTol && e.gaze <= kTol, "fixed roll: face %g gaze %g", e.face, e.gaze);
    }
  }
  CHECK(ok > n / 2);
  std::printf("fixed roll: %ld ok, max face/gaze error %.2e rad\n", ok, worst);
}

// Levelling against another vertical (a tilted torso levelled to gravity): the side tilt is
// measured against that vertical, and the face still reaches the target.
static void other_vertical(const HeadModel& m, double scale) {
  std::mt19937_64 rng(808);
  std::normal_distribution<double> N(0.0, 1.0);
  double worst = 0;
  long ok = 0;
  const long n = check::scaled(30000, scale);
  for (long k = 0; k < n; ++k) {
    const Vec3 t = random_target(rng, m, 0.15, 3.0, deg2rad(60), deg2rad(40));
    NeckOptions o;
    o.up = (m.up + 0.25 * Vec3(N(rng), N(rng), N(rng))).normalized();  // up to ~15-30 deg off
    const GazeResult r = solve(m, t, o);
    if (r.status != Status::Ok) continue;
    ++ok;
    const Frames f = fk(m, r.q);
    const double tilt = std::abs(std::asin(f.head_center.R.col(0).dot(o.up)));
    const double face = angle_between(f.head_center.R.col(2), t - f.head_center.p);
    CHECK(std::abs(tilt - std::abs(r.side_tilt)) < 1e-12);
    worst = std::max({worst, tilt, face});
    CHECK_MSG(tilt <= kTol && face <= kTol, "other vertical: tilt %g face %g", tilt, face);
  }
  CHECK(ok > n / 3);
  // The pitch root's coefficients for a vertical other than the model's are formed per solve
  // (e . ((target - c1) x up) + up . ed); the model's own are a table of rows dotted with the target.
  // The two forms agree: the root for that vertical against the root from a table built for it
  // (detail::set_pitch_vertical, as finalize builds the model's), from the same first pass.
  long compared = 0, converged = 0;
  double worst_root = 0;
  for (long k = 0; k < n / 10; ++k) {
    const Vec3 t = random_target(rng, m, 0.15, 3.0, deg2rad(60), deg2rad(40));
    const Vec3 up = (m.up + 0.25 * Vec3(N(rng), N(rng), N(rng))).normalized();
    IkGeometry tilted = m.ik;
    detail::set_pitch_vertical(&tilted, up);
    double c1 = 1.0, s1 = 0.0;
    Vec3 a3 = m.ik.upright * up, mid = m.ik.w3;
    if (!detail::neck_pass(m, up, t, &c1, &s1, &a3, &mid)) continue;
    const detail::PitchRoot a = detail::pitch_root(m.ik, up, t, c1, s1);
    const detail::PitchRoot b = detail::pitch_root(tilted, up, t, c1, s1);
    ++compared;
    CHECK(a.converged == b.converged && a.steps == b.steps);
    if (!a.converged || !b.converged) continue;
    ++converged;
    const double d = std::max({std::abs(a.c - b.c), std::abs(a.s - b.s), std::abs(a.X / a.D - b.X / b.D),
                               std::abs(a.Y / a.D - b.Y / b.D), (a.u - b.u).norm(), (a.up - b.up).norm()});
    worst_root = std::max(worst_root, d);
    CHECK_MSG(d < 1e-12, "pitch root for another vertical: %g", d);
  }
  CHECK(converged > compared / 2);
  std::printf("pitch root for another vertical vs its table: %ld compared, %ld converged, max difference %.2e\n",
              compared, converged, worst_root);
  NeckOptions bad;
  bad.up = Vec3(std::nan(""), 0, 1);
  CHECK(solve(m, Vec3(-1, 0, 0.4), bad).status == Status::InvalidInput);
  std::printf("levelled to another vertical: %ld ok, max side tilt / face error %.2e rad\n", ok, worst);
}

// Small target moves give small angle changes: no branch jumps anywhere in the workspace.
static void continuity(const HeadModel& m, double scale) {
  std::mt19937_64 rng(2024);
  std::normal_distribution<double> N(0.0, 1.0);
  double worst_ratio = 0;
  const long n = check::scaled(50000, scale);
  for (long k = 0; k < n; ++k) {
    const Vec3 t = random_target(rng, m, 0.15, 3.0, deg2rad(80), deg2rad(60));
    const GazeResult a = solve(m, t);
    if (a.status == Status::TargetTooClose || a.status == Status::InvalidInput) continue;
    const double step = 1e-6;
    const Vec3 dt = step * Vec3(N(rng), N(rng), N(rng)).normalized();
    const GazeResult b = solve(m, t + dt);
    if (b.status == Status::TargetTooClose) continue;
    const double dist = (t - fk(m, JointVector::Zero()).head_center.p).norm();
    // Angles move like |dt| / distance; a branch jump would move them by O(1) rad.
    const double ratio = (b.q - a.q).cwiseAbs().maxCoeff() / (step / dist);
    worst_ratio = std::max(worst_ratio, ratio);
    CHECK_MSG(ratio < 50.0, "angle jump %g rad for a %g m move at %g m", (b.q - a.q).cwiseAbs().maxCoeff(), step, dist);
  }
  // A sweep across the whole workspace along a line: consecutive solutions stay close.
  const Vec3 hc = fk(m, JointVector::Zero()).head_center.p;
  JointVector prev;
  bool have = false;
  double worst_step = 0;
  for (int i = 0; i <= 20000; ++i) {
    const double s = -1.0 + 2.0 * i / 20000.0;
    const Vec3 t = hc + Vec3(-0.6, 1.5 * s, 0.8 * s);
    const GazeResult r = solve(m, t);
    if (have) worst_step = std::max(worst_step, (r.q - prev).cwiseAbs().maxCoeff());
    prev = r.q;
    have = true;
  }
  CHECK_MSG(worst_step < 5e-3, "sweep step %g rad", worst_step);
  std::printf("continuity: max |dq| / (|dt|/r) = %.2f; sweep max step %.2e rad\n", worst_ratio, worst_step);
}

static void bad_input(const HeadModel& m) {
  const double nan = std::nan(""), inf = std::numeric_limits<double>::infinity();
  const Frames f0 = fk(m, JointVector::Zero());
  auto finite_out = [&](const GazeResult& r) {
    return r.q.allFinite() && within_limits(m, r.q) && std::isfinite(r.gaze_error) && std::isfinite(r.face_error) &&
           std::isfinite(r.side_tilt);
  };
  for (const Vec3& t : {Vec3(nan, 0, 0), Vec3(0, inf, 0), Vec3(0, 0, -inf)}) {
    const GazeResult r = solve(m, t);
    CHECK(r.status == Status::InvalidInput && finite_out(r));
  }
  // The residuals' small-angle path on denormal dot products (where 1 / d would overflow): an angle
  // in [0, pi], never NaN (the squared cross product underflows there, as in angle_between).
  for (const double d : {1e-310, 4.9e-324, 1e-300})
    for (const Vec3& b : {Vec3(d, 0, 0), Vec3(d, 0.5 * d, 0), Vec3(d, 0, 0.1 * d)}) {
      const double a = detail::angle_between_small(Vec3::UnitX(), b);
      CHECK_MSG(a >= 0.0 && a <= kPi, "angle %g for d %g", a, d);
      if (b.y() == 0.0 && b.z() == 0.0) CHECK(a == 0.0);
    }
  NeckVector bad_neck(0.1, nan, 0.0);
  GazeResult r = solve(m, Vec3(-1, 0, 0.35), bad_neck);
  CHECK(r.status == Status::InvalidInput && finite_out(r));
  // At the eye centre, at the head centre, inside the r_f radius: too close.
  for (const Vec3& t : {f0.eye.p, f0.head_center.p, Vec3(m.ik.O0 + Vec3(-0.03, 0, 0.02))}) {
    r = solve(m, t);
    CHECK_MSG(r.status == Status::TargetTooClose && finite_out(r), "status %s", status_name(r.status));
  }
  // Behind the head: the neck saturates and the eyes cannot reach it.
  r = solve(m, f0.head_center.p + Vec3(1.0, 0.1, 0.0));
  CHECK_MSG(r.status == Status::GazeUnreachable && finite_out(r) && r.gaze_error > 1.0, "behind: %s", status_name(r.status));
  // Fixed roll outside its limits: invalid.
  NeckOptions o;
  o.rule = NeckRule::FixedRoll;
  o.roll = 3.0;
  r = solve(m, Vec3(-1, 0, 0.35), o);
  CHECK(r.status == Status::InvalidInput && finite_out(r));
  o.roll = nan;
  r = solve(m, Vec3(-1, 0, 0.35), o);
  CHECK(r.status == Status::InvalidInput && finite_out(r));
  // Far away targets are fine.
  r = solve(m, f0.head_center.p + Vec3(-1e6, 1e5, 1e5));
  CHECK(r.status == Status::Ok && finite_out(r) && r.gaze_error < kTol);
}

// The closest gaze when the eyes saturate: no point of the eye's joint box does better.
static void closest_gaze(const HeadModel& m, double scale) {
  std::mt19937_64 rng(77);
  long checked = 0;
  for (long k = 0; k < check::scaled(2000, scale); ++k) {
    const Vec3 t = random_target(rng, m, 0.3, 2.0, deg2rad(150), deg2rad(80));
    const GazeResult r = solve(m, t);
    if (r.status != Status::GazeUnreachable) continue;
    ++checked;
    double best = 1e9;
    for (int i = 0; i <= 60; ++i)
      for (int j = 0; j <= 60; ++j) {
        JointVector q = r.q;
        q[3] = m.joints[3].lower + (m.joints[3].upper - m.joints[3].lower) * i / 60.0;
        q[4] = m.joints[4].lower + (m.joints[4].upper - m.joints[4].lower) * j / 60.0;
        best = std::min(best, fk_errors(m, q, t).gaze);
      }
    CHECK_MSG(r.gaze_error <= best + 1e-12, "closest gaze %g but a grid point gives %g", r.gaze_error, best);
  }
  CHECK(checked > 100);
  std::printf("closest gaze: %ld saturated cases no worse than a 61x61 grid of the eye's range\n", checked);
}

// The residual of the no-side-tilt rule against the number of construction passes: one pass (the
// paper's construction, O where it sits at zero pitch) is not exact for iCub's 9.5 mm pitch
// offset; two are (after the first, the root of the fixed-point polynomial that Halley's method
// finds from it, which gives pitch and roll without a second pass when it is the fixed point, or
// places O for the second pass otherwise), and so is the default count, over the whole sphere of
// targets.
static void passes_table(const HeadModel& m, double scale) {
  double worst[kMaxNeckPasses + 1] = {0};
  const long n = check::scaled(100000, scale);
  for (int passes = 1; passes <= 8; ++passes) {
    std::mt19937_64 rng(31);
    std::normal_distribution<double> N(0.0, 1.0);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    const Vec3 hc = fk(m, JointVector::Zero()).head_center.p;
    for (long k = 0; k < n; ++k) {
      const Vec3 t = hc + (0.1 + 2.9 * U(rng)) * Vec3(N(rng), N(rng), N(rng)).normalized();
      NeckOptions o;
      o.passes = passes;
      const GazeResult r = solve(m, t, o);
      if (r.status == Status::Ok) worst[passes] = std::max({worst[passes], r.face_error, std::abs(r.side_tilt)});
    }
    std::printf("no-side-tilt Neck_IK, %d pass%s: max face error / side tilt over %ld whole-sphere targets = %.2e rad\n",
                passes, passes == 1 ? "" : "es", n, worst[passes]);
  }
  CHECK_MSG(worst[1] > 1e-4, "one pass (the paper's construction) should not be exact here: %g", worst[1]);
  CHECK_MSG(worst[kDefaultNeckPasses] <= kTol, "default passes: %g", worst[kDefaultNeckPasses]);
  for (int p = 2; p <= 8; ++p) CHECK_MSG(worst[p] <= kTol, "%d passes: %g", p, worst[p]);
}


// The pitch root against the construction's own fixed point. Neck_IK takes the pitch from the root
// of the degree-4 fixed-point polynomial (Halley) and the roll from the same root (Cramer's rule);
// the independent route is the paper's construction iterated alone: the first pass, then up to
// kMaxNeckPasses secant passes, no root, the roll by the pitch-roll split of the last pass and the
// yaw from those. On seeded targets in front of the head and on the whole sphere (0.1-3 m), wherever
// those passes reach a fixed point (the last pass reproduces its pitch to 1e-15 rad) and the solve
// is ok, the two agree to 1e-12 rad in every neck angle, and the solve's face error and side tilt
// through FK are below 1e-13 rad.
static void root_vs_passes(const HeadModel& m, double scale, const char* label) {
  const IkGeometry& g = m.ik;
  std::mt19937_64 rng(2718);
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const Vec3 hc = fk(m, JointVector::Zero()).head_center.p;
  const long n = check::scaled(60000, scale);
  long compared = 0, ok = 0;
  double worst_dq = 0, worst_fk = 0;
  for (long k = 0; k < n; ++k) {
    const Vec3 t = k % 2 == 0 ? random_target(rng, m, 0.1, 3.0, deg2rad(80), deg2rad(60))
                              : Vec3(hc + (0.1 + 2.9 * U(rng)) * Vec3(N(rng), N(rng), N(rng)).normalized());
    const GazeResult r = solve(m, t);
    if (r.status != Status::Ok) continue;
    ++ok;
    const FkErrors e = fk_errors(m, r.q, t);
    worst_fk = std::max({worst_fk, e.face, e.tilt});
    CHECK_MSG(e.face <= 1e-13 && e.tilt <= 1e-13, "%s: face %g side tilt %g through FK", label, e.face, e.tilt);
    double c1 = 1.0, s1 = 0.0;
    Vec3 a3 = g.upright * m.up, mid = g.w3;
    CHECK(detail::neck_pass(m, m.up, t, &c1, &s1, &a3, &mid));
    CHECK(detail::neck_later_passes(m, m.up, t, kMaxNeckPasses, false, 1.0, 0.0, &c1, &s1, &a3, &mid));
    double c = c1, s = s1;
    Vec3 a3_next = a3, mid_next = mid;
    CHECK(detail::neck_pass(m, m.up, t, &c, &s, &a3_next, &mid_next));
    if (!(std::abs(s * c1 - c * s1) <= 1e-15)) continue;  // the passes alone did not reach the fixed point
    ++compared;
    double c2, s2;
    detail::sp1(g.w2, g.w3, mid, &c2, &s2);
    const double q1 = std::atan2(s1, c1), q2 = std::atan2(s2, c2);
    const double q3 = detail::face_yaw(m, t - detail::neck_pivot(g, c1, s1), c1, s1, c2, s2);
    const double dq = std::max({std::abs(q1 - r.q[0]), std::abs(q2 - r.q[1]), std::abs(q3 - r.q[2])});
    worst_dq = std::max(worst_dq, dq);
    CHECK_MSG(dq <= 1e-12, "%s: root vs passes differ by %g rad", label, dq);
  }
  CHECK_MSG(compared > ok * 9 / 10 && ok > n / 5, "%s: compared %ld of %ld ok", label, compared, ok);
  std::printf("%s: pitch root vs the passes alone: %ld of %ld ok targets compared, max |dq| %.2e rad; "
              "max face error / side tilt through FK %.2e rad\n",
              label, compared, ok, worst_dq, worst_fk);
}

// The pitch root's series step (detail::reversion_step) against Newton's method in long double on
// the same coefficients, for seeded random polynomials shaped like the pitch root's: the root tau
// next to 0, a second root sigma nearby (the construction's other branch), the rest random. Where
// the step says its error is below rounding (err < 5e-17) it is the root to that; elsewhere its
// error stays within a small multiple of the predicted err. Then on bench_ik-like targets (in front
// of the head, 0.3-2 m) the share of roots the series alone finishes.
static void reversion_series(const HeadModel& m, double scale) {
  std::mt19937_64 rng(31415);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  // The coefficients themselves, against the inverse series computed another way: the fixed point
  // t = e - sum_k r_k t^k iterated on power series in e (long double, truncated after e^7), on random
  // r_k = p_k / p1 and e = -p0 / p1 up to 0.05, where every term of the series counts.
  double worst_coeff = 0, worst_err = 0;
  for (long k = 0; k < check::scaled(5000, scale); ++k) {
    double p[8];
    p[1] = std::copysign(0.5 + U(rng) * U(rng), U(rng));
    p[0] = -0.05 * U(rng) * p[1];
    for (int i = 2; i < 8; ++i) p[i] = 3.0 * U(rng) * std::abs(p[1]);
    const long double e = -(long double)p[0] / p[1];
    long double T[8] = {0, 1, 0, 0, 0, 0, 0, 0};
    for (int it = 0; it < 8; ++it) {
      long double S[8] = {0, 1, 0, 0, 0, 0, 0, 0}, P[8];
      for (int j = 0; j < 8; ++j) P[j] = T[j];
      for (int kk = 2; kk < 8; ++kk) {
        long double Q[8] = {0, 0, 0, 0, 0, 0, 0, 0};  // P * T, truncated
        for (int a = 0; a < 8; ++a)
          for (int b = 0; a + b < 8; ++b) Q[a + b] += P[a] * T[b];
        for (int j = 0; j < 8; ++j) {
          P[j] = Q[j];
          S[j] -= (long double)p[kk] / p[1] * P[j];
        }
      }
      for (int j = 0; j < 8; ++j) T[j] = S[j];
    }
    long double t_ref = 0, size = 0, ek = 1;
    for (int j = 1; j <= 6; ++j) {
      ek *= e;
      t_ref += T[j] * ek;
      size += std::fabs(T[j] * ek);
    }
    const long double err_ref = std::fabs(T[7] * ek * e);
    double err, reach;
    const double t = detail::reversion_step(p, &err, &reach);
    const double dc = static_cast<double>(std::fabs(t - t_ref) / size), de = static_cast<double>(std::fabs(err - err_ref) / err_ref);
    worst_coeff = std::max(worst_coeff, dc);
    worst_err = std::max(worst_err, de);
    CHECK_MSG(dc < 1e-12 && de < 1e-9, "reversion coefficients: t off by %g, err off by %g (relative)", dc, de);
  }
  std::printf("series reversion vs the inverse series by fixed-point iteration: max relative difference %.1e (t), "
              "%.1e (predicted error)\n", worst_coeff, worst_err);
  const long n = check::scaled(20000, scale);
  long certified = 0, tried = 0;
  double worst_certified = 0, worst_ratio = 0;
  for (long k = 0; k < n; ++k) {
    const double tau = std::copysign(std::pow(10.0, -7.0 + 5.0 * (0.5 + 0.5 * U(rng))), U(rng));  // 1e-7 .. 1e-2
    const double sigma = std::copysign(0.02 + 0.2 * (0.5 + 0.5 * U(rng)), U(rng));
    double q[6] = {1.0 + 0.5 * U(rng)};
    for (int i = 1; i < 6; ++i) q[i] = 3.0 * U(rng);
    // p = (t - tau) (t - sigma) q(t), degree 7
    long double a[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    const long double quad[3] = {(long double)tau * sigma, -(long double)tau - sigma, 1.0L};
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 3; ++j) a[i + j] += (long double)q[i] * quad[j];
    double p[8];
    for (int i = 0; i < 8; ++i) p[i] = static_cast<double>(a[i]);
    long double x = 0.0L;  // Newton in long double on the double coefficients, from 0
    for (int it = 0; it < 60; ++it) {
      long double v = 0, d = 0;
      for (int i = 7; i >= 0; --i) {
        d = d * x + v;
        v = v * x + p[i];
      }
      x -= v / d;
    }
    double err, reach;
    const double t = detail::reversion_step(p, &err, &reach);
    if (!(reach < detail::kPitchSeriesReach)) continue;
    ++tried;
    const double actual = static_cast<double>(std::fabs((long double)t - x));
    const double rounding = 4e-16 * std::abs(t);
    if (err < 0.25 * detail::kPitchRootDone) {
      ++certified;
      worst_certified = std::max(worst_certified, actual);
      CHECK_MSG(actual <= 0.5 * detail::kPitchRootDone + rounding, "series step certified but off by %g (t %g)", actual,
                t);
    } else {
      worst_ratio = std::max(worst_ratio, (actual - rounding) / err);
      CHECK_MSG(actual <= 4.0 * err + rounding, "series step off by %g, predicted %g", actual, err);
    }
  }
  CHECK(tried > n / 2 && certified > tried / 4);
  // On the pitch roots of targets in front of the head (bench_ik's ranges: 0.3-2 m, +-40 deg, +-25 deg).
  const long nt = check::scaled(20000, scale);
  long roots = 0, by_series = 0, halley = 0;
  for (long k = 0; k < nt; ++k) {
    const Vec3 t = random_target(rng, m, 0.3, 2.0, deg2rad(40), deg2rad(25));
    double c1 = 1.0, s1 = 0.0;
    Vec3 a3 = m.ik.upright * m.up, mid = m.ik.w3;
    if (!detail::neck_pass(m, m.up, t, &c1, &s1, &a3, &mid)) continue;
    const detail::PitchRoot root = detail::pitch_root(m.ik, m.up, t, c1, s1);
    ++roots;
    CHECK(root.converged);
    if (root.steps == 1) ++by_series;
    if (root.steps == 2) ++halley;
  }
  CHECK_MSG(by_series > roots * 8 / 10, "the series step alone finished %ld of %ld roots", by_series, roots);
  std::printf("pitch root's series step vs long-double Newton: %ld random polynomials, %ld certified, max error there "
              "%.2e, elsewhere max (error / predicted) %.2f; in front of the head: %ld roots, %ld by the series "
              "alone (%.1f%%), %ld with one Halley step after it\n",
              tried, certified, worst_certified, worst_ratio, roots, by_series, 100.0 * by_series / std::max(1L, roots),
              halley);
}

// Look along a direction (a target at infinity): on seeded directions over the whole sphere, the
// optical axis is parallel to d when the status says reached, the face too (and no side tilt) when
// ok, angles within limits, never NaN; the same from a measured neck; and the independent route,
// the point solve of hc + R d for R = 1e12 m, gives the same angles and status.
static void directions(const HeadModel& m, double scale) {
  std::mt19937_64 rng(9001);
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const Vec3 hc = fk(m, JointVector::Zero()).head_center.p;
  const long n = check::scaled(100000, scale);
  long counts[5] = {0, 0, 0, 0, 0};
  double worst_gaze = 0, worst_face = 0, worst_point = 0, worst_neck_gaze = 0;
  long same_status = 0;
  for (long k = 0; k < n; ++k) {
    const Vec3 d = Vec3(N(rng), N(rng), N(rng)) * std::pow(10.0, 3.0 * U(rng));  // any length
    const Vec3 u = d.normalized();
    const GazeResult r = solve_direction(m, d);
    counts[static_cast<int>(r.status)]++;
    CHECK(r.status != Status::TargetTooClose && r.status != Status::InvalidInput);
    CHECK_MSG(within_limits(m, r.q) && r.q.allFinite() && std::isfinite(r.gaze_error) && std::isfinite(r.face_error) &&
                  std::isfinite(r.side_tilt),
              "direction: non-finite or outside limits (%s)", status_name(r.status));
    const Frames f = fk(m, r.q);
    const double eg = angle_between(f.eye.R.col(2), u), ef = angle_between(f.head_center.R.col(2), u);
    const double tilt = std::abs(std::asin(f.head_center.R.col(0).dot(m.up)));
    CHECK(std::abs(eg - r.gaze_error) < 1e-12 && std::abs(ef - r.face_error) < 1e-12);
    if (r.status == Status::Ok || r.status == Status::NeckLimited) {
      worst_gaze = std::max(worst_gaze, eg);
      CHECK_MSG(eg <= kTol, "direction gaze error %g (%s)", eg, status_name(r.status));
    }
    if (r.status == Status::Ok) {
      worst_face = std::max({worst_face, ef, tilt});
      CHECK_MSG(ef <= kTol && tilt <= kTol, "direction face %g side tilt %g", ef, tilt);
    }
    // Independent route: a point very far along d.
    const GazeResult p = solve(m, hc + 1e12 * u);
    if (p.status == r.status) ++same_status;
    if (r.status == Status::Ok || r.status == Status::NeckLimited)
      worst_point = std::max(worst_point, (p.q - r.q).cwiseAbs().maxCoeff());
    // From a measured neck: the eye alone makes the gaze parallel.
    NeckVector neck = r.q.head<3>();
    for (int i = 0; i < 3; ++i) neck[i] += 0.1 * U(rng);
    const GazeResult rn = solve_direction(m, d, neck);
    CHECK((rn.q.head<3>() - r.q.head<3>()).norm() == 0.0);
    JointVector qm;
    qm << neck, rn.q.tail<2>();
    const double egn = angle_between(fk(m, qm).eye.R.col(2), u);
    CHECK(std::abs(egn - rn.gaze_error) < 1e-12);
    if (rn.status == Status::Ok || rn.status == Status::NeckLimited) {
      worst_neck_gaze = std::max(worst_neck_gaze, egn);
      CHECK_MSG(egn <= kTol, "direction from measured neck: gaze %g", egn);
    }
  }
  CHECK_MSG(worst_point <= kTol, "direction vs point at 1e12 m: %g rad", worst_point);
  CHECK_MSG(same_status >= n - n / 1000, "status differs from the far point's in %ld of %ld", n - same_status, n);
  CHECK(counts[0] > n / 20 && counts[1] > n / 20 && counts[2] > n / 20);
  // Fixed roll along a direction: face parallel to d when ok.
  double worst_fr = 0;
  long fr_ok = 0;
  for (long k = 0; k < n / 4; ++k) {
    const Vec3 u = Vec3(N(rng), N(rng), N(rng)).normalized();
    NeckOptions o;
    o.rule = NeckRule::FixedRoll;
    o.roll = 0.3 * U(rng);
    const GazeResult r = solve_direction(m, u, o);
    CHECK(within_limits(m, r.q) && r.q.allFinite());
    if (r.status != Status::Ok) continue;
    ++fr_ok;
    CHECK(r.q[kNeckRoll] == o.roll);
    const Frames f = fk(m, r.q);
    worst_fr = std::max({worst_fr, angle_between(f.eye.R.col(2), u), angle_between(f.head_center.R.col(2), u)});
  }
  CHECK_MSG(worst_fr <= kTol && fr_ok > n / 40, "fixed roll along a direction: %g (%ld ok)", worst_fr, fr_ok);
  // Zero or non-finite directions are invalid.
  for (const Vec3& d : {Vec3(0, 0, 0), Vec3(std::nan(""), 1, 0), Vec3(0, std::numeric_limits<double>::infinity(), 0)}) {
    const GazeResult r = solve_direction(m, d);
    CHECK(r.status == Status::InvalidInput && within_limits(m, r.q) && r.gaze_error == kUndefinedError);
  }
  std::printf("directions: %ld: ok %ld, neck_limited %ld, gaze_unreachable %ld; max gaze %.2e, face/side tilt %.2e, "
              "from a measured neck %.2e rad; vs the point at 1e12 m: max |dq| %.2e rad, status equal in %ld; fixed roll "
              "%ld ok, max %.2e rad\n",
              n, counts[0], counts[1], counts[2], worst_gaze, worst_face, worst_neck_gaze, worst_point, same_status, fr_ok,
              worst_fr);
}

// Huge finite targets (|p| from 1e154 m, where the squares of the coordinates overflow, up to
// 1e308): never NaN, and the answer of the direction solve of p's direction (the optical axis
// along p when reached).
static void huge_targets(const HeadModel& m, double scale) {
  std::mt19937_64 rng(154);
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const long n = check::scaled(100000, scale);
  double worst = 0;
  long reached = 0;
  for (long k = 0; k < n; ++k) {
    const Vec3 u = Vec3(N(rng), N(rng), N(rng)).normalized();
    const double R = std::pow(10.0, 154.0 + 154.0 * U(rng));
    const Vec3 t = R * u;
    const GazeResult r = solve(m, t), d = solve_direction(m, t);  // t's own direction
    CHECK_MSG(r.q.allFinite() && std::isfinite(r.gaze_error) && std::isfinite(r.face_error) && std::isfinite(r.side_tilt),
              "huge target %g m: non-finite result", R);
    CHECK(within_limits(m, r.q) && r.status == d.status);
    worst = std::max(worst, (r.q - d.q).cwiseAbs().maxCoeff());
    const NeckSolution ns = neck_ik(m, t);
    CHECK(ns.q.allFinite() && (ns.q - d.q.head<3>()).cwiseAbs().maxCoeff() < 1e-12);
    const EyeSolution es = eye_ik(m, t, d.q.head<3>());
    CHECK(es.q.allFinite() && (es.q - d.q.tail<2>()).cwiseAbs().maxCoeff() < 1e-12);
    if (r.status == Status::Ok || r.status == Status::NeckLimited) {
      ++reached;
      CHECK(angle_between(fk(m, r.q).eye.R.col(2), u) <= kTol && r.gaze_error <= kTol);
    }
  }
  CHECK_MSG(worst < 1e-12, "huge targets vs direction solve: %g rad", worst);
  CHECK(reached > n / 10);
  std::printf("huge targets 1e154-1e308 m: %ld, %ld reached, none NaN, max |q - q_direction| %.2e rad\n", n, reached, worst);
}

int main(int argc, char** argv) {
  const double scale = check::cases_scale(argc, argv);
  const HeadModel m = icub();
  random_targets(m, scale, "icub right");
  passes_table(m, scale * 0.3);
  root_vs_passes(m, scale, "icub right");
  reversion_series(m, scale);
  root_vs_passes(icub(Eye::Left), scale * 0.3, "icub left");
  root_vs_passes(paper_head(), scale * 0.3, "paper head");
  random_targets(icub(Eye::Left), scale * 0.2, "icub left");
  random_targets(paper_head(), scale * 0.2, "paper head");
  sphere_targets(m, scale);
  measured_neck(m, scale);
  fixed_roll(m, scale);
  other_vertical(m, scale);
  continuity(m, scale);
  bad_input(m);
  closest_gaze(m, scale);
  directions(m, scale);
  directions(paper_head(), scale * 0.2);
  huge_targets(m, scale);
  return check::finish("test_ik");
}
