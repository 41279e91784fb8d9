// Both eyes: the stereo IK on many seeded random targets, checked through each eye's FK.
#include <random>

#include "check.hpp"
#include "common.hpp"

using namespace gazectl;
using namespace testing_util;

constexpr double kTol = 1e-9;

static bool within(const StereoHead& s, const StereoVector& q) {
  for (int i = 0; i < 4; ++i)
    if (!(q[i] >= s.right.joints[i].lower && q[i] <= s.right.joints[i].upper)) return false;
  const JointVector r = s.eye_joints(q, true), l = s.eye_joints(q, false);
  return q[kVersion] >= s.version_lower && q[kVersion] <= s.version_upper && q[kVergence] >= s.vergence_lower &&
         q[kVergence] <= s.vergence_upper && r[kEyePan] >= s.right.joints[kEyePan].lower - 1e-15 &&
         r[kEyePan] <= s.right.joints[kEyePan].upper + 1e-15 && l[kEyePan] >= s.left.joints[kEyePan].lower - 1e-15 &&
         l[kEyePan] <= s.left.joints[kEyePan].upper + 1e-15;
}

static void random_stereo(const StereoHead& s, double scale) {
  std::mt19937_64 rng(606);
  const long n = check::scaled(100000, scale);
  long counts[5] = {0, 0, 0, 0, 0};
  double worst_gaze = 0, worst_fix = 0;
  for (long k = 0; k < n; ++k) {
    const Vec3 t = random_target(rng, s.right, 0.2, 3.0, deg2rad(80), deg2rad(60));
    const StereoResult r = solve_stereo(s, t);
    counts[static_cast<int>(r.status)]++;
    CHECK_MSG(within(s, r.q), "stereo angles outside limits (%s)", status_name(r.status));
    CHECK(r.q.allFinite() && std::isfinite(r.gaze_error_right) && std::isfinite(r.gaze_error_left) &&
          std::isfinite(r.fixation_error));
    if (r.status == Status::Ok || r.status == Status::NeckLimited) {
      const Frames fr = fk(s.right, s.eye_joints(r.q, true)), fl = fk(s.left, s.eye_joints(r.q, false));
      const double er = angle_between(fr.eye.R.col(2), t - fr.eye.p), el = angle_between(fl.eye.R.col(2), t - fl.eye.p);
      Vec3 mid;
      CHECK(detail::closest_point_of_rays(fr.eye.p, fr.eye.R.col(2), fl.eye.p, fl.eye.R.col(2), &mid));
      const double fix = (mid - t).norm();
      worst_gaze = std::max({worst_gaze, er, el});
      worst_fix = std::max(worst_fix, fix);
      CHECK_MSG(er <= kTol && el <= kTol && fix <= 1e-9, "stereo gaze %g %g fixation %g m", er, el, fix);
      CHECK(std::abs(er - r.gaze_error_right) < 1e-12 && std::abs(el - r.gaze_error_left) < 1e-12);
      CHECK(r.q[kVergence] > 0.0);
    }
    if (r.status == Status::Ok) CHECK(r.face_error <= kTol && std::abs(r.side_tilt) <= kTol);
  }
  CHECK(counts[0] > n / 4 && counts[2] > 0);
  std::printf("stereo: %ld targets 0.2-3 m: ok %ld, neck_limited %ld, gaze_unreachable %ld, too_close %ld; "
              "max gaze error %.2e rad, max fixation error %.2e m\n",
              n, counts[0], counts[1], counts[2], counts[3], worst_gaze, worst_fix);
}

// A target approaching the face straight ahead: vergence grows until its 45 deg limit, then
// the result says too close.
static void approaching(const StereoHead& s) {
  const Frames f0 = fk(s.right, JointVector::Zero());
  const Vec3 hc = f0.head_center.p, fwd = f0.head_center.R.col(2);
  double prev = -1.0, last_ok = 0.0;
  bool saw_too_close = false;
  for (int i = 0; i <= 2000; ++i) {
    const double d = 2.0 - 1.99 * i / 2000.0;  // 2 m down to 1 cm
    const StereoResult r = solve_stereo(s, hc + d * fwd);
    if (r.status == Status::Ok) {
      CHECK_MSG(r.q[kVergence] > prev, "vergence should grow as the target approaches");
      prev = r.q[kVergence];
      last_ok = d;
      // Symmetric: straight ahead, version is zero and vergence = 2 atan(b / d), b the half baseline.
      CHECK(std::abs(r.q[kVersion]) < 1e-12);
      CHECK(std::abs(r.q[kVergence] - 2.0 * std::atan(0.034 / d)) < 1e-12);
    } else {
      CHECK(r.status == Status::TargetTooClose);
      saw_too_close = true;
      CHECK(within(s, r.q));
    }
  }
  CHECK(saw_too_close);
  const double d_min = 0.034 / std::tan(0.5 * s.vergence_upper);
  CHECK_MSG(std::abs(last_ok - d_min) < 2e-3, "last fixated distance %g, 45 deg vergence limit at %g", last_ok, d_min);
  std::printf("approach: fixated down to %.4f m (45 deg vergence reached at %.4f m), then too close\n", last_ok, d_min);
}


// The closest gaze when the eyes saturate: "closest" is the least-squares gaze on the unit sphere,
// the smallest sum over both eyes of |optical axis - target direction|^2 = 2 (1 - cos e_i), over
// the whole feasible eye box (tilt, version, vergence and each eye's own pan limits). Checked
// against an independent search through each eye's FK: a grid over (tilt, right pan, left pan),
// refined by a pattern search along all 26 neighbour directions (which can slide along every edge
// of the feasible set: pan, version and vergence bounds), never leaving the feasible set.
struct EyeBox {
  double t_lo, t_hi, r_lo, r_hi, l_lo, l_hi, V_lo, V_hi, v_lo, v_hi;
  bool feasible(double t, double pr, double pl) const {
    const double V = 0.5 * (pr + pl), v = pl - pr;
    return t >= t_lo && t <= t_hi && pr >= r_lo && pr <= r_hi && pl >= l_lo && pl <= l_hi && V >= V_lo && V <= V_hi &&
           v >= v_lo && v <= v_hi;
  }
};

static double stereo_cost(const StereoHead& s, const NeckVector& neck, const Vec3& t, double tilt, double pr, double pl) {
  StereoVector q;
  q << neck, tilt, 0.5 * (pr + pl), pl - pr;
  const Frames fr = fk(s.right, s.eye_joints(q, true)), fl = fk(s.left, s.eye_joints(q, false));
  return (1.0 - fr.eye.R.col(2).dot((t - fr.eye.p).normalized())) + (1.0 - fl.eye.R.col(2).dot((t - fl.eye.p).normalized()));
}

static void closest_gaze(const StereoHead& s, double scale) {
  const EyeBox box{s.right.joints[kEyeTilt].lower, s.right.joints[kEyeTilt].upper, s.right.joints[kEyePan].lower,
                   s.right.joints[kEyePan].upper,  s.left.joints[kEyePan].lower,   s.left.joints[kEyePan].upper,
                   s.version_lower,                s.version_upper,                s.vergence_lower,
                   s.vergence_upper};
  std::mt19937_64 rng(4711);
  long checked = 0, worse = 0;
  double worst_gap = 0.0;
  const long n = check::scaled(1500, scale);
  for (long k = 0; k < n; ++k) {
    // Far to the side, above, below, behind, and close enough to need more than 45 deg vergence.
    const Vec3 t = random_target(rng, s.right, k % 3 == 0 ? 0.02 : 0.15, 2.0, deg2rad(160), deg2rad(85));
    const StereoResult r = solve_stereo(s, t);
    const GazeResult one = solve(s.right, t);
    if (one.status == Status::TargetTooClose || one.status == Status::InvalidInput) continue;  // eyes held centred
    if (r.status != Status::GazeUnreachable && r.status != Status::TargetTooClose) continue;
    ++checked;
    const NeckVector neck = r.q.head<3>();
    const double r_pr = r.q[kVersion] - 0.5 * r.q[kVergence], r_pl = r.q[kVersion] + 0.5 * r.q[kVergence];
    const double got = stereo_cost(s, neck, t, r.q[kEyeTilt], r_pr, r_pl);
    // Grid over the box.
    double best = 1e9, bt = 0, br = 0, bl = 0;
    const int nt = 20, np = 40;
    for (int i = 0; i <= nt; ++i)
      for (int j = 0; j <= np; ++j)
        for (int l = 0; l <= np; ++l) {
          const double tt = box.t_lo + (box.t_hi - box.t_lo) * i / nt;
          const double pr = box.r_lo + (box.r_hi - box.r_lo) * j / np, pl = box.l_lo + (box.l_hi - box.l_lo) * l / np;
          if (!box.feasible(tt, pr, pl)) continue;
          const double c = stereo_cost(s, neck, t, tt, pr, pl);
          if (c < best) best = c, bt = tt, br = pr, bl = pl;
        }
    // Pattern search from the best grid point (and from the solver's answer: the better of both).
    for (int start = 0; start < 2; ++start) {
      double x[3] = {start ? r.q[kEyeTilt] : bt, start ? r_pr : br, start ? r_pl : bl};
      double fx = stereo_cost(s, neck, t, x[0], x[1], x[2]);
      for (double h = (box.r_hi - box.r_lo) / np; h > 1e-13; h *= 0.5) {
        for (int it = 0; it < 200; ++it) {
          bool moved = false;
          for (int a = -1; a <= 1; ++a)
            for (int b = -1; b <= 1; ++b)
              for (int c = -1; c <= 1; ++c) {
                if (!a && !b && !c) continue;
                const double y0 = x[0] + a * h, y1 = x[1] + b * h, y2 = x[2] + c * h;
                if (!box.feasible(y0, y1, y2)) continue;
                const double fy = stereo_cost(s, neck, t, y0, y1, y2);
                if (fy < fx) x[0] = y0, x[1] = y1, x[2] = y2, fx = fy, moved = true;
              }
          if (!moved) break;
        }
      }
      best = std::min(best, fx);
    }
    const double gap = got - best;
    worst_gap = std::max(worst_gap, gap);
    if (gap > 1e-12) ++worse;
    CHECK_MSG(gap <= 1e-12, "stereo closest gaze: cost %.9g but the search finds %.9g (target %g %g %g)", got, best,
              t.x(), t.y(), t.z());
  }
  CHECK(checked > 100);
  std::printf("stereo closest gaze: %ld saturated cases, %ld worse than the grid + pattern search by > 1e-12, "
              "worst excess cost %.3e (sum of 1 - cos e over both eyes)\n",
              checked, worse, worst_gap);
}

static void bad_input(const StereoHead& s) {
  StereoResult r = solve_stereo(s, Vec3(std::nan(""), 0, 0));
  CHECK(r.status == Status::InvalidInput && within(s, r.q) && std::isfinite(r.gaze_error_right));
  const Frames f0 = fk(s.right, JointVector::Zero());
  r = solve_stereo(s, f0.head_center.p);
  CHECK(r.status == Status::TargetTooClose && within(s, r.q));
  r = solve_stereo(s, f0.head_center.p + Vec3(1.0, 0.0, 0.0));  // behind
  CHECK(r.status == Status::GazeUnreachable && within(s, r.q));
  // A left model that is not the right model's twin is refused, naming the field.
  StereoHead bad = s;
  bad.left.joints[kNeckYaw].upper = 0.5;
  CHECK_THROWS_WITH(bad.finalize(), "left.joints[2] (neck_yaw).lower/upper");
  bad = s;
  bad.vergence_lower = -0.1;
  CHECK_THROWS_WITH(bad.finalize(), "vergence_lower");
  bad = s;
  std::swap(bad.left, bad.right);
  CHECK_THROWS_WITH(bad.finalize(), "right eye must lie on the +tilt-axis side");
}

// The two eye models of one head, as read from a file: equal to kGeomTol (the file's rounding, here
// the left pan joint turned by 2e-12 rad about the tilt axis, is one head, and solves to 1e-9 rad);
// 3.2e-6 rad is refused with the amount and the tolerance.
static void eyes_to_the_tolerance(const StereoHead& s) {
  CHECK(kGeomTol == 1e-9);
  auto turned = [&](double delta) {
    StereoHead t = s;
    const Mat3 R = axis_rotation(t.left.joints[kEyeTilt].axis, delta);
    t.left.joints[kEyePan].placement.R = R * t.left.joints[kEyePan].placement.R;
    t.left.joints[kEyePan].placement.p = R * t.left.joints[kEyePan].placement.p;
    t.left.finalize();
    return t;
  };
  StereoHead ok = turned(2e-12);
  ok.finalize();
  CHECK(ok.finalized());
  const Vec3 target = fk(s.right, JointVector::Zero()).head_center.apply(Vec3(0.05, 0.02, 0.8));
  const StereoResult r = solve_stereo(ok, target);
  CHECK(r.status == Status::Ok && r.gaze_error_right <= kTol && r.gaze_error_left <= kTol);
  StereoHead bad = turned(3.2e-6);
  CHECK_THROWS_WITH(bad.finalize(), "both eyes need the same pan axis and optical axis at zero; they differ by 3.2e-6 rad");
  CHECK_THROWS_WITH(bad.finalize(), "allowed 1e-9 rad");
}


// Both eyes along a direction: both optical axes parallel to d (vergence 0) when reached, within
// every limit, never NaN; the same as the stereo point solve of hc + R d for R = 1e12 m (the
// independent route), and huge finite targets (1e154-1e308 m) give the direction's answer.
static void directions(const StereoHead& s, double scale) {
  std::mt19937_64 rng(31337);
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const Vec3 hc = fk(s.right, JointVector::Zero()).head_center.p;
  const long n = check::scaled(100000, scale);
  long reached = 0, same_status = 0;
  double worst_gaze = 0, worst_point = 0, worst_huge = 0;
  for (long k = 0; k < n; ++k) {
    const Vec3 u = Vec3(N(rng), N(rng), N(rng)).normalized();
    const StereoResult r = solve_stereo_direction(s, u);
    CHECK_MSG(within(s, r.q) && r.q.allFinite() && std::isfinite(r.gaze_error_right) && std::isfinite(r.gaze_error_left),
              "stereo direction: outside limits or non-finite (%s)", status_name(r.status));
    CHECK(r.status != Status::TargetTooClose && r.status != Status::InvalidInput);
    const Frames fr = fk(s.right, s.eye_joints(r.q, true)), fl = fk(s.left, s.eye_joints(r.q, false));
    const double er = angle_between(fr.eye.R.col(2), u), el = angle_between(fl.eye.R.col(2), u);
    CHECK(std::abs(er - r.gaze_error_right) < 1e-12 && std::abs(el - r.gaze_error_left) < 1e-12);
    if (r.status == Status::Ok || r.status == Status::NeckLimited) {
      ++reached;
      worst_gaze = std::max({worst_gaze, er, el});
      CHECK_MSG(er <= kTol && el <= kTol && r.q[kVergence] == 0.0, "stereo direction gaze %g %g vergence %g", er, el,
                r.q[kVergence]);
    }
    const StereoResult p = solve_stereo(s, hc + 1e12 * u);
    if (p.status == r.status) ++same_status;
    if (r.status == Status::Ok || r.status == Status::NeckLimited)
      worst_point = std::max(worst_point, (p.q - r.q).cwiseAbs().maxCoeff());
    const double R = std::pow(10.0, 154.0 + 154.0 * U(rng));
    const StereoResult h = solve_stereo(s, R * u), hd = solve_stereo_direction(s, R * u);  // its own direction
    CHECK_MSG(h.q.allFinite() && std::isfinite(h.gaze_error_right) && std::isfinite(h.face_error) && h.status == hd.status,
              "stereo huge target %g m", R);
    worst_huge = std::max(worst_huge, (h.q - hd.q).cwiseAbs().maxCoeff());
    if (h.status == Status::Ok || h.status == Status::NeckLimited) {
      const Frames hr = fk(s.right, s.eye_joints(h.q, true)), hl = fk(s.left, s.eye_joints(h.q, false));
      CHECK(angle_between(hr.eye.R.col(2), u) <= kTol && angle_between(hl.eye.R.col(2), u) <= kTol);
    }
  }
  CHECK_MSG(worst_point <= kTol, "stereo direction vs point at 1e12 m: %g", worst_point);
  CHECK_MSG(worst_huge < 1e-12, "stereo huge target vs direction: %g", worst_huge);
  CHECK(same_status >= n - n / 1000 && reached > n / 10);
  CHECK(solve_stereo_direction(s, Vec3::Zero()).status == Status::InvalidInput);
  std::printf("stereo directions: %ld, %ld reached, max gaze error %.2e rad (vergence 0); vs the point at 1e12 m: max "
              "|dq| %.2e rad, status equal in %ld; huge targets vs direction %.2e rad\n",
              n, reached, worst_gaze, worst_point, same_status, worst_huge);
}

int main(int argc, char** argv) {
  const double scale = check::cases_scale(argc, argv);
  const StereoHead s = icub_stereo();
  random_stereo(s, scale);
  approaching(s);
  bad_input(s);
  eyes_to_the_tolerance(s);
  closest_gaze(s, scale);
  directions(s, scale);
  return check::finish("test_stereo");
}
