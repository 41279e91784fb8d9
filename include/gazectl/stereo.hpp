// gazectl: both eyes. iCub's eyes share the tilt joint and are driven as version and vergence:
// right pan = version - vergence / 2, left pan = version + vergence / 2 (a positive pan turns an
// eye toward the right eye's side, so a positive vergence converges the eyes).
//
// The stereo IK is algebraic and exact: the two eye centres lie on the common tilt axis, so the
// tilt that puts one eye's gaze plane through the target puts the other's there too, and each
// eye's pan is then its spherical angle within that plane (the one-eye Eye_IK, twice). The neck
// is the one-eye Neck_IK: the face (the head centre, the mid-point of the baseline) at the target.
// Everything here is noexcept and allocation-free.
#pragma once

#include "gazectl/gaze_ik.hpp"
#include "gazectl/robots.hpp"

#include <algorithm>
#include <complex>

namespace gazectl {

constexpr int kStereoJoints = 6;  // neck pitch, roll, yaw, eye tilt, version, vergence
using StereoVector = Eigen::Matrix<double, kStereoJoints, 1>;

enum StereoIndex : int { kVersion = 4, kVergence = 5 };

inline const char* stereo_joint_name(int i) noexcept {
  static const char* names[kStereoJoints] = {"neck_pitch", "neck_roll", "neck_yaw", "eye_tilt", "eye_version", "eye_vergence"};
  return (i >= 0 && i < kStereoJoints) ? names[i] : "unknown";
}

struct StereoHead {
  HeadModel right, left;           // the same head seen from each eye (identical neck and tilt)
  double version_lower = 0.0, version_upper = 0.0;    // [rad]
  double vergence_lower = 0.0, vergence_upper = 0.0;  // [rad]

  // Validates that right and left describe one head, and the version/vergence limits.
  void finalize();
  // True once finalize() has succeeded (solve_stereo refuses a head that is not: InvalidInput).
  bool finalized() const noexcept { return finalized_ && right.finalized() && left.finalized(); }

  // The 5-joint angle vector of one eye's model from the stereo angles.
  JointVector eye_joints(const StereoVector& q, bool right_eye) const noexcept {
    JointVector j;
    j.head<4>() = q.head<4>();
    j[kEyePan] = right_eye ? q[kVersion] - 0.5 * q[kVergence] : q[kVersion] + 0.5 * q[kVergence];
    return j;
  }

 private:
  bool finalized_ = false;
};

inline void StereoHead::finalize() {
  using detail::fail;
  using detail::off_by;
  finalized_ = false;
  right.finalize();
  left.finalize();
  // The two eye models must describe one head: the same neck and tilt joints, the same face, the
  // same eye triad. Equal to kGeomTol [m] / [rad] (types.hpp), as every structural condition: a
  // file's rounding (the two eye frames of a published URDF differ by ~2e-12 rad) is accepted.
  auto rot_angle = [](const Mat3& A, const Mat3& B) {  // the angle of the rotation A^T B [rad] (via its quaternion)
    return std::abs(Eigen::AngleAxisd(Mat3(A.transpose() * B)).angle());
  };
  for (int i = 0; i <= kEyeTilt; ++i) {
    const std::string f = std::string("left.joints[") + std::to_string(i) + "] (" + joint_name(i) + ")";
    const Joint &a = right.joints[i], &b = left.joints[i];
    const double dR = rot_angle(a.placement.R, b.placement.R), dp = (a.placement.p - b.placement.p).norm();
    if (dR > kGeomTol)
      fail(f + ".placement", "must equal the right eye model's (one neck and one tilt joint for both eyes); the rotations "
                             "differ: " + off_by(dR, "rad"));
    if (dp > kGeomTol)
      fail(f + ".placement", "must equal the right eye model's (one neck and one tilt joint for both eyes); the positions "
                             "differ: " + off_by(dp, "m"));
    const double da = angle_between(a.axis, b.axis);
    if (da > kGeomTol) fail(f + ".axis", "must equal the right eye model's; " + off_by(da, "rad"));
    if (a.lower != b.lower || a.upper != b.upper) fail(f + ".lower/upper", "must equal the right eye model's");
  }
  {
    const Transform &a = right.T_yaw_head_center, &b = left.T_yaw_head_center;
    const double dR = rot_angle(a.R, b.R), dp = (a.p - b.p).norm();
    if (dR > kGeomTol) fail("left.T_yaw_head_center", "must equal the right eye model's; the rotations differ: " + off_by(dR, "rad"));
    if (dp > kGeomTol) fail("left.T_yaw_head_center", "must equal the right eye model's; the positions differ: " + off_by(dp, "m"));
  }
  const IkGeometry &gr = right.ik, &gl = left.ik;
  // Both eye centres on the common tilt axis (through the tilt joint frame's origin along eu),
  // with the same eye triad.
  {
    const double off = std::max(gr.eye_center.cross(gr.eu).norm(), gl.eye_center.cross(gl.eu).norm());
    if (off > kGeomTol) fail("left/right eye centres", "both eye centres must lie on the common tilt axis; " + off_by(off, "m"));
  }
  {
    const double du = angle_between(gr.eu, gl.eu), dw = angle_between(gr.ew, gl.ew), df = angle_between(gr.ef, gl.ef);
    if (du > kGeomTol) fail("left.joints[3] (eye_tilt)", "both eyes need the same tilt axis; they differ by " + detail::amount(du) +
                                                             " rad; allowed " + detail::amount(kGeomTol) + " rad");
    if (std::max(dw, df) > kGeomTol)
      fail("left.joints[4] (eye_pan)", "both eyes need the same pan axis and optical axis at zero; they differ by " +
                                           detail::amount(std::max(dw, df)) + " rad (pan axes " + detail::amount(dw) +
                                           ", optical axes " + detail::amount(df) + "); allowed " +
                                           detail::amount(kGeomTol) + " rad");
  }
  if ((gr.eye_center - gl.eye_center).dot(gr.eu) <= 0.0)
    fail("right/left", "the right eye must lie on the +tilt-axis side of the left eye");
  for (const auto& [name, v] : {std::pair<const char*, double>{"version_lower", version_lower}, {"version_upper", version_upper},
                                {"vergence_lower", vergence_lower}, {"vergence_upper", vergence_upper}})
    detail::check_finite(name, v);
  if (!(version_lower < version_upper)) fail("version_lower/upper", "lower limit must be below upper limit");
  if (!(vergence_lower < vergence_upper)) fail("vergence_lower/upper", "lower limit must be below upper limit");
  if (vergence_lower < 0.0) fail("vergence_lower", "must be >= 0 (the eyes cannot diverge)");
  // Some eye posture must satisfy every limit at once (version, vergence and each eye's own pan):
  // the version range left for the smallest vergence.
  const double v = vergence_lower;
  const double lo = std::max({version_lower, right.joints[kEyePan].lower + 0.5 * v, left.joints[kEyePan].lower - 0.5 * v});
  const double hi = std::min({version_upper, right.joints[kEyePan].upper + 0.5 * v, left.joints[kEyePan].upper - 0.5 * v});
  if (!(lo <= hi))
    fail("version/vergence limits", "no version within version_lower/upper keeps both eye pans within their limits at "
                                    "the smallest vergence");
  finalized_ = true;
}

// iCub's stereo head: version within the eye pan limits, vergence 0..45 deg (iCub's range).
inline StereoHead icub_stereo() {
  StereoHead s;
  s.right = icub(Eye::Right);
  s.left = icub(Eye::Left);
  s.right.name = s.left.name = "icub-stereo";
  s.version_lower = s.right.joints[kEyePan].lower;
  s.version_upper = s.right.joints[kEyePan].upper;
  s.vergence_lower = 0.0;
  s.vergence_upper = deg2rad(45);
  s.finalize();
  return s;
}

struct StereoResult {
  StereoVector q = StereoVector::Zero();  // [rad] neck pitch, roll, yaw, tilt, version, vergence; within limits
  Status status = Status::Ok;
  std::uint8_t limited = 0;               // bit i set: stereo joint i clamped
  double gaze_error_right = 0.0, gaze_error_left = 0.0;  // [rad]
  double face_error = 0.0, side_tilt = 0.0;              // [rad]
  Vec3 fixation = Vec3::Zero();           // mid-point of the closest points of the two optical axes [m]
  double fixation_error = 0.0;            // |fixation - target| [m] (0 when undefined: invalid / too close)
};

namespace detail {

// Mid-point of the closest points of two rays, or false if they are parallel.
inline bool closest_point_of_rays(const Vec3& p, const Vec3& u, const Vec3& q, const Vec3& v, Vec3* mid) noexcept {
  const Vec3 r = p - q;
  const double b = u.dot(v), d = u.dot(r), e = v.dot(r);
  const double den = 1.0 - b * b;
  if (den < 1e-300) return false;
  *mid = 0.5 * ((p + ((b * e - d) / den) * u) + (q + ((e - b * d) / den) * v));
  return true;
}

}  // namespace detail

namespace detail {

// The eye pans (right, left) that put both eyes closest to their target directions at a given tilt,
// within every pan limit: each eye's pan limits, version = (p_r + p_l) / 2 and vergence = p_l - p_r
// within theirs. "Closest" is least squares on the unit sphere: the smallest sum over both eyes of
// |optical axis - target direction|^2 = 2 (1 - cos e_i), i.e. the largest sum of
//   cos e_i = A_i cos p_i + S_i sin p_i   (A_i, S_i: the unit target direction's components).
// The free optimum is p_i = atan2(S_i, A_i); when it is infeasible the optimum lies on an edge of the
// feasible polygon in (p_r, p_l) (the objective has no other interior local maximum on the torus of
// pans), and along every edge the objective is one sinusoid of the edge parameter (the edges run
// along a pan, the version or the vergence, where both pans move at the same rate), so each edge's
// best point is closed form. Bounded time: at most 8 edges, no iteration. Sets bits 16 (version or a
// pan at a limit) and 32 (vergence at a limit) of *limited.
struct PanBox {
  double r_lo, r_hi, l_lo, l_hi, V_lo, V_hi, v_lo, v_hi;
  bool contains(double pr, double pl) const noexcept {
    const double S = pr + pl, D = pl - pr;
    return pr >= r_lo && pr <= r_hi && pl >= l_lo && pl <= l_hi && S >= 2.0 * V_lo && S <= 2.0 * V_hi && D >= v_lo &&
           D <= v_hi;
  }
};

inline void closest_pans(const PanBox& b, double Ar, double Sr, double Al, double Sl, double* pr, double* pl,
                         std::uint8_t* limited) noexcept {
  *pr = std::atan2(Sr, Ar);
  *pl = std::atan2(Sl, Al);
  if (b.contains(*pr, *pl)) return;
  const auto f = [&](double r, double l) { return Ar * std::cos(r) + Sr * std::sin(r) + Al * std::cos(l) + Sl * std::sin(l); };
  // c_i = A_i - i S_i: cos e_i = Re[c_i exp(i p_i)].
  const std::complex<double> cr(Ar, -Sr), cl(Al, -Sl);
  double best = -1e300, br = 0.0, bl = 0.0;
  int best_kind = 0;
  // Edge k: a bound on x_k, one of p_r, p_l, S = p_r + p_l, D = p_l - p_r. Along it the free
  // parameter s is (p_l, p_r, D, S) and p_r = ar s + br0, p_l = al s + bl0.
  const double bounds[4][2] = {{b.r_lo, b.r_hi}, {b.l_lo, b.l_hi}, {2.0 * b.V_lo, 2.0 * b.V_hi}, {b.v_lo, b.v_hi}};
  for (int k = 0; k < 4; ++k)
    for (int e = 0; e < 2; ++e) {
      const double c = bounds[k][e];
      double ar, br0, al, bl0;
      switch (k) {
        case 0: ar = 0.0, br0 = c, al = 1.0, bl0 = 0.0; break;          // p_r = c, s = p_l
        case 1: ar = 1.0, br0 = 0.0, al = 0.0, bl0 = c; break;          // p_l = c, s = p_r
        case 2: ar = -0.5, br0 = 0.5 * c, al = 0.5, bl0 = 0.5 * c; break;  // S = c, s = D
        default: ar = 0.5, br0 = -0.5 * c, al = 0.5, bl0 = 0.5 * c; break;  // D = c, s = S
      }
      // The interval of s on which every other bound holds: x_j = pj s + qj within [lo_j, hi_j].
      double s_lo = -1e300, s_hi = 1e300;
      for (int j = 0; j < 4; ++j) {
        if (j == k) continue;
        const double pj = j == 0 ? ar : (j == 1 ? al : (j == 2 ? ar + al : al - ar));
        const double qj = j == 0 ? br0 : (j == 1 ? bl0 : (j == 2 ? br0 + bl0 : bl0 - br0));
        if (pj == 0.0) {
          if (qj < bounds[j][0] || qj > bounds[j][1]) s_lo = 1e300;  // this edge lies outside
          continue;
        }
        const double a0 = (bounds[j][0] - qj) / pj, a1 = (bounds[j][1] - qj) / pj;
        s_lo = std::max(s_lo, std::min(a0, a1));
        s_hi = std::min(s_hi, std::max(a0, a1));
      }
      if (!(s_lo <= s_hi)) continue;
      // f(s) = Re[Z exp(i w s)] + const with w = |ar| = |al| (or the one moving pan's rate): the
      // maximum at w s = -arg Z (mod 2 pi), taken if inside [s_lo, s_hi], else an end point.
      std::complex<double> Z(0.0, 0.0);
      double w = 0.0;
      if (ar != 0.0) {
        w = std::abs(ar);
        const std::complex<double> t = cr * std::polar(1.0, br0);
        Z += ar > 0.0 ? t : std::conj(t);
      }
      if (al != 0.0) {
        w = std::abs(al);
        const std::complex<double> t = cl * std::polar(1.0, bl0);
        Z += al > 0.0 ? t : std::conj(t);
      }
      double cand[3] = {s_lo, s_hi, s_lo};
      int nc = 2;
      if (std::abs(Z) > 0.0) {
        const double period = 2.0 * kPi / w, s0 = -std::arg(Z) / w, mid = 0.5 * (s_lo + s_hi);
        const double sc = s0 + period * std::round((mid - s0) / period);
        if (sc > s_lo && sc < s_hi) cand[nc++] = sc;
      }
      for (int i = 0; i < nc; ++i) {
        const double r = ar * cand[i] + br0, l = al * cand[i] + bl0;
        const double v = f(r, l);
        if (v > best) best = v, br = r, bl = l, best_kind = k;
      }
    }
  *pr = br;
  *pl = bl;
  // Which limits are active at the answer (the edge it lies on, and any bound it touches).
  constexpr double eps = 1e-12;
  const double S = br + bl, D = bl - br;
  if (best_kind != 3 || std::abs(br - b.r_lo) < eps || std::abs(br - b.r_hi) < eps || std::abs(bl - b.l_lo) < eps ||
      std::abs(bl - b.l_hi) < eps || std::abs(S - 2.0 * b.V_lo) < eps || std::abs(S - 2.0 * b.V_hi) < eps)
    *limited |= 16u;
  if (best_kind == 3 || std::abs(D - b.v_lo) < eps || std::abs(D - b.v_hi) < eps) *limited |= 32u;
}

// The stereo IK toward an aim (a point, or a direction); see solve_stereo.
inline StereoResult solve_stereo_aim(const StereoHead& s, const Aim& aim, const NeckVector* measured_neck,
                                     const NeckOptions& opt) noexcept {
  StereoResult r;
  const auto centred = [&]() {
    r.q[kEyeTilt] = clamp(0.0, s.right.joints[kEyeTilt].lower, s.right.joints[kEyeTilt].upper);
    r.q[kVersion] = clamp(0.0, s.version_lower, s.version_upper);
    r.q[kVergence] = clamp(0.0, s.vergence_lower, s.vergence_upper);
  };
  // The neck, the head checks and the right eye come from the one-eye solve.
  const GazeResult one = s.finalized() ? solve_aim(s.right, aim, measured_neck, opt) : GazeResult{};
  if (!s.finalized() || one.status == Status::InvalidInput || one.status == Status::TargetTooClose) {
    for (int i = 0; i < kNeckJoints; ++i) r.q[i] = clamp(0.0, s.right.joints[i].lower, s.right.joints[i].upper);
    centred();
    if (s.finalized() && one.status == Status::TargetTooClose) r.q.head<3>() = one.q.head<3>();
    r.status = s.finalized() ? one.status : Status::InvalidInput;
    r.face_error = s.finalized() ? one.face_error : kUndefinedError;
    r.side_tilt = one.side_tilt;
    r.gaze_error_right = r.gaze_error_left = kUndefinedError;
    r.fixation_error = 0.0;
    return r;
  }
  r.q.head<3>() = one.q.head<3>();
  r.face_error = one.face_error;
  r.side_tilt = one.side_tilt;
  r.limited = static_cast<std::uint8_t>(one.limited & 7u);
  const Vec3& target = aim.v;
  const NeckVector neck = measured_neck ? *measured_neck : NeckVector(one.q.head<3>());
  const Transform T_tilt = neck_frame(s.right, neck) * s.right.joints[kEyeTilt].placement;
  const IkGeometry& g = s.right.ik;
  const Joint& jt = s.right.joints[kEyeTilt];
  // The target direction from each eye centre, in the shared tilt joint frame (parallel for a
  // direction).
  const Vec3 d_local = T_tilt.R.transpose() * (aim.direction ? target : Vec3(target - T_tilt.p));
  const Vec3 vr = aim.direction ? d_local : Vec3(d_local - g.eye_center);
  const Vec3 vl = aim.direction ? d_local : Vec3(d_local - s.left.ik.eye_center);
  // Tilt: the same for both eyes (their centres differ only along the tilt axis eu), and the best
  // tilt within limits whatever the pans (each cos e_i grows with cos(tilt - tilt*), |pan| < 90 deg).
  const double vf = vr.dot(g.ef), vw = vr.dot(g.ew);
  const double free_tilt = std::atan2(-g.sigma * vw, vf);
  const double tilt = clamp_circular(free_tilt, jt.lower, jt.upper);
  Status status = one.status == Status::NeckLimited ? Status::NeckLimited : Status::Ok;
  if (tilt != free_tilt) {
    r.limited |= 8u;
    status = Status::GazeUnreachable;
  }
  // cos e_i = A_i cos(pan_i) + S_i sin(pan_i) at this tilt, from the unit directions.
  const double rho_t = vf * std::cos(tilt) - g.sigma * vw * std::sin(tilt);
  const double nr = vr.norm(), nl = vl.norm();
  const double Ar = rho_t / nr, Sr = g.sigma * vr.dot(g.eu) / nr, Al = rho_t / nl, Sl = g.sigma * vl.dot(g.eu) / nl;
  const PanBox box{s.right.joints[kEyePan].lower, s.right.joints[kEyePan].upper, s.left.joints[kEyePan].lower,
                   s.left.joints[kEyePan].upper,  s.version_lower,              s.version_upper,
                   s.vergence_lower,              s.vergence_upper};
  double pan_r, pan_l;
  std::uint8_t eye_limited = 0;
  closest_pans(box, Ar, Sr, Al, Sl, &pan_r, &pan_l, &eye_limited);
  if (eye_limited) {
    r.limited |= eye_limited;
    // Closer than the largest vergence allows: the eyes cannot both fixate it.
    const double free_vergence = std::atan2(Sl, Al) - std::atan2(Sr, Ar);
    status = free_vergence > s.vergence_upper ? Status::TargetTooClose : Status::GazeUnreachable;
  }
  r.q[kEyeTilt] = tilt;
  r.q[kVersion] = 0.5 * (pan_r + pan_l);
  r.q[kVergence] = pan_l - pan_r;
  // The version/vergence form may round a hair outside a bound the pans sat on: keep it inside.
  r.q[kVersion] = clamp(r.q[kVersion], s.version_lower, s.version_upper);
  r.q[kVergence] = clamp(r.q[kVergence], s.vergence_lower, s.vergence_upper);
  r.status = status;
  // Residuals from the returned angles, through FK of each eye on the neck the eyes sit on.
  StereoVector qe = r.q;
  qe.head<3>() = neck;
  const Frames fr = fk(s.right, s.eye_joints(qe, true));
  const Frames fl = fk(s.left, s.eye_joints(qe, false));
  r.gaze_error_right = angle_between(fr.eye.R.col(2), aim.direction ? target : Vec3(target - fr.eye.p));
  r.gaze_error_left = angle_between(fl.eye.R.col(2), aim.direction ? target : Vec3(target - fl.eye.p));
  Vec3 mid;
  if (aim.direction) {  // a fixation point at infinity: undefined, reported as zero
    r.fixation = Vec3::Zero();
    r.fixation_error = 0.0;
  } else if (closest_point_of_rays(fr.eye.p, fr.eye.R.col(2), fl.eye.p, fl.eye.R.col(2), &mid)) {
    r.fixation = mid;
    r.fixation_error = (mid - target).norm();
  } else {  // parallel axes: no fixation point; report the target's distance from the right axis
    r.fixation = target;
    r.fixation_error = (target - fr.eye.p).cross(fr.eye.R.col(2)).norm();
  }
  return r;
}

}  // namespace detail

// The stereo gaze IK: both optical axes through `target` [m, base frame]. With `measured_neck` the
// eyes work from it (the control loop's case); q[0..2] is always the Neck_IK result. When the eyes
// saturate, the result is the closest gaze within every eye limit (see detail::closest_pans): the
// least-squares gaze of both eyes; TargetTooClose if that is because the target needs more than the
// largest vergence. A target farther than kFarTarget is solved as its direction.
inline StereoResult solve_stereo(const StereoHead& s, const Vec3& target, const NeckOptions& opt = {}) noexcept {
  return detail::solve_stereo_aim(s, detail::make_aim(target, false), nullptr, opt);
}
inline StereoResult solve_stereo(const StereoHead& s, const Vec3& target, const NeckVector& measured_neck,
                                 const NeckOptions& opt = {}) noexcept {
  return detail::solve_stereo_aim(s, detail::make_aim(target, false), &measured_neck, opt);
}

// Both eyes look along `direction` (base frame, any non-zero length): both optical axes parallel to
// it, vergence 0 (or its lower limit), the neck as solve_direction. The fixation point is at
// infinity: `fixation` and `fixation_error` are reported as zero.
inline StereoResult solve_stereo_direction(const StereoHead& s, const Vec3& direction, const NeckOptions& opt = {}) noexcept {
  return detail::solve_stereo_aim(s, detail::make_aim(direction, true), nullptr, opt);
}
inline StereoResult solve_stereo_direction(const StereoHead& s, const Vec3& direction, const NeckVector& measured_neck,
                                           const NeckOptions& opt = {}) noexcept {
  return detail::solve_stereo_aim(s, detail::make_aim(direction, true), &measured_neck, opt);
}

}  // namespace gazectl
