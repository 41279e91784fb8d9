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

  // The 5-joint angle vector of one eye's model from the stereo angles.
  JointVector eye_joints(const StereoVector& q, bool right_eye) const noexcept {
    JointVector j;
    j.head<4>() = q.head<4>();
    j[kEyePan] = right_eye ? q[kVersion] - 0.5 * q[kVergence] : q[kVersion] + 0.5 * q[kVergence];
    return j;
  }
};

inline void StereoHead::finalize() {
  using detail::fail;
  right.finalize();
  left.finalize();
  for (int i = 0; i <= kEyeTilt; ++i) {
    const std::string f = std::string("left.joints[") + std::to_string(i) + "] (" + joint_name(i) + ")";
    const Joint &a = right.joints[i], &b = left.joints[i];
    if ((a.placement.R - b.placement.R).norm() > 1e-12 || (a.placement.p - b.placement.p).norm() > 1e-12)
      fail(f + ".placement", "must equal the right eye model's: one neck and one tilt joint for both eyes");
    if ((a.axis - b.axis).norm() > 1e-12) fail(f + ".axis", "must equal the right eye model's");
    if (a.lower != b.lower || a.upper != b.upper) fail(f + ".lower/upper", "must equal the right eye model's");
  }
  if ((right.T_yaw_head_center.matrix() - left.T_yaw_head_center.matrix()).norm() > 1e-12)
    fail("left.T_yaw_head_center", "must equal the right eye model's");
  const IkGeometry &gr = right.ik, &gl = left.ik;
  // Both eye centres on the common tilt axis (through the tilt joint frame's origin along eu),
  // with the same eye triad.
  if (gr.eye_center.cross(gr.eu).norm() > 1e-9 || gl.eye_center.cross(gl.eu).norm() > 1e-9)
    fail("left/right eye centres", "both eye centres must lie on the common tilt axis");
  if ((gr.eu - gl.eu).norm() > 1e-12 || (gr.ew - gl.ew).norm() > 1e-12 || (gr.ef - gl.ef).norm() > 1e-12)
    fail("left.joints[4] (eye_pan)", "both eyes need the same pan axis and optical axis at zero");
  if ((gr.eye_center - gl.eye_center).dot(gr.eu) <= 0.0)
    fail("right/left", "the right eye must lie on the +tilt-axis side of the left eye");
  for (const auto& [name, v] : {std::pair<const char*, double>{"version_lower", version_lower}, {"version_upper", version_upper},
                                {"vergence_lower", vergence_lower}, {"vergence_upper", vergence_upper}})
    detail::check_finite(name, v);
  if (!(version_lower < version_upper)) fail("version_lower/upper", "lower limit must be below upper limit");
  if (!(vergence_lower < vergence_upper)) fail("vergence_lower/upper", "lower limit must be below upper limit");
  if (vergence_lower < 0.0) fail("vergence_lower", "must be >= 0 (the eyes cannot diverge)");
}

// iCub's stereo head: version within the eye pan limits, vergence 0..45 deg (iCub's range).
inline StereoHead icub_stereo() {
  StereoHead s;
  s.right = icub(EyeSide::Right);
  s.left = icub(EyeSide::Left);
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

// The stereo gaze IK: both optical axes through `target` [m, base frame]. With `measured_neck`
// the eyes work from it (the control loop's case); q[0..2] is always the Neck_IK result.
inline StereoResult solve_stereo(const StereoHead& s, const Vec3& target, const NeckVector* measured_neck = nullptr,
                                 const NeckOptions& opt = {}) noexcept {
  using detail::clamp;
  StereoResult r;
  // The neck, the head checks and the right eye come from the one-eye solve.
  const GazeResult one = solve(s.right, target, measured_neck, opt);
  r.q.head<3>() = one.q.head<3>();
  r.face_error = one.face_error;
  r.side_tilt = one.side_tilt;
  r.limited = static_cast<std::uint8_t>(one.limited & 7u);
  const auto centred = [&]() {
    r.q[kEyeTilt] = clamp(0.0, s.right.joints[kEyeTilt].lower, s.right.joints[kEyeTilt].upper);
    r.q[kVersion] = clamp(0.0, s.version_lower, s.version_upper);
    r.q[kVergence] = clamp(0.0, s.vergence_lower, s.vergence_upper);
  };
  if (one.status == Status::InvalidInput || one.status == Status::TargetTooClose) {
    centred();
    if (one.status == Status::TargetTooClose) r.q.head<3>() = one.q.head<3>();
    r.status = one.status;
    r.gaze_error_right = r.gaze_error_left = kUndefinedError;
    r.fixation_error = 0.0;
    return r;
  }
  const NeckVector neck = measured_neck ? *measured_neck : NeckVector(one.q.head<3>());
  const Transform T_tilt = neck_frame(s.right, neck) * s.right.joints[kEyeTilt].placement;
  const IkGeometry& g = s.right.ik;
  const Joint& jt = s.right.joints[kEyeTilt];
  // The target seen from each eye centre, in the shared tilt joint frame.
  const Vec3 d_local = T_tilt.R.transpose() * (target - T_tilt.p);
  const Vec3 vr = d_local - g.eye_center, vl = d_local - s.left.ik.eye_center;
  // tilt: the same for both eyes (their centres differ only along the tilt axis eu)
  const double vf = vr.dot(g.ef), vw = vr.dot(g.ew);
  double tilt = std::atan2(-g.sigma * vw, vf);
  const double rho = std::sqrt(vf * vf + vw * vw);
  double pan_r = std::atan2(g.sigma * vr.dot(g.eu), rho);
  double pan_l = std::atan2(g.sigma * vl.dot(g.eu), rho);
  double version = 0.5 * (pan_r + pan_l), vergence = pan_l - pan_r;
  Status status = one.status == Status::NeckLimited ? Status::NeckLimited : Status::Ok;
  if (tilt < jt.lower || tilt > jt.upper) {
    tilt = detail::clamp_circular(tilt, jt.lower, jt.upper);
    r.limited |= 8u;
    status = Status::GazeUnreachable;
  }
  if (vergence > s.vergence_upper || vergence < s.vergence_lower) {
    // Closer than the largest vergence allows (or, below the smallest, beyond where the axes can
    // still meet): the eyes cannot both fixate it.
    const bool too_close = vergence > s.vergence_upper;
    vergence = clamp(vergence, s.vergence_lower, s.vergence_upper);
    r.limited |= 32u;
    status = too_close ? Status::TargetTooClose : Status::GazeUnreachable;
  }
  if (version < s.version_lower || version > s.version_upper) {
    version = clamp(version, s.version_lower, s.version_upper);
    r.limited |= 16u;
    if (status != Status::TargetTooClose) status = Status::GazeUnreachable;
  }
  // Each eye's own pan limits.
  const Joint &pr = s.right.joints[kEyePan], &pl = s.left.joints[kEyePan];
  pan_r = version - 0.5 * vergence;
  pan_l = version + 0.5 * vergence;
  if (pan_r < pr.lower || pan_r > pr.upper || pan_l < pl.lower || pan_l > pl.upper) {
    // Keep the vergence, shift the version into the range both eyes allow.
    const double lo = std::max(pr.lower + 0.5 * vergence, pl.lower - 0.5 * vergence);
    const double hi = std::min(pr.upper + 0.5 * vergence, pl.upper - 0.5 * vergence);
    version = lo <= hi ? clamp(version, lo, hi) : 0.5 * (lo + hi);
    r.limited |= 16u;
    if (status != Status::TargetTooClose) status = Status::GazeUnreachable;
  }
  r.q[kEyeTilt] = tilt;
  r.q[kVersion] = version;
  r.q[kVergence] = vergence;
  r.status = status;
  // Residuals from the returned angles, through FK of each eye on the neck the eyes sit on.
  StereoVector qe = r.q;
  qe.head<3>() = neck;
  const Frames fr = fk(s.right, s.eye_joints(qe, true));
  const Frames fl = fk(s.left, s.eye_joints(qe, false));
  r.gaze_error_right = angle_between(fr.eye.R.col(2), target - fr.eye.p);
  r.gaze_error_left = angle_between(fl.eye.R.col(2), target - fl.eye.p);
  Vec3 mid;
  if (detail::closest_point_of_rays(fr.eye.p, fr.eye.R.col(2), fl.eye.p, fl.eye.R.col(2), &mid)) {
    r.fixation = mid;
    r.fixation_error = (mid - target).norm();
  } else {  // parallel axes: no fixation point; report the target's distance from the right axis
    r.fixation = target;
    r.fixation_error = (target - fr.eye.p).cross(fr.eye.R.col(2)).norm();
  }
  return r;
}

}  // namespace gazectl
