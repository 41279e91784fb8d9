// gazectl: the head model, the single source of truth for kinematics, limits and inertia.
//
// A head is a serial chain of five revolute joints, always in this order:
//   0 neck pitch, 1 neck roll, 2 neck yaw, 3 eye tilt, 4 eye pan.
// Each joint has a fixed placement (parent link frame -> joint frame at q = 0) and a unit axis
// in the joint frame; the child link frame is the joint frame rotated by q about that axis.
// The parent of joint 0 is the base (the robot's root frame; iCub: x backward, y right, z up).
// Two extra frames hang off the chain: the eye (camera) frame on the eye-pan link, optical axis
// +z, and the head-centre ("face") frame on the neck-yaw link, z forward, x along the eye baseline.
//
// Building a model (constructor helpers, `finalize`) validates it and throws
// std::invalid_argument with the offending field; using a model (fk, IK) never throws.
// Units: metres, radians, kilograms, seconds, newton-metres.
#pragma once

#include "gazectl/types.hpp"

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

namespace gazectl {

constexpr int kNeckJoints = 3;
constexpr int kEyeJoints = 2;
constexpr int kJoints = kNeckJoints + kEyeJoints;

using JointVector = Eigen::Matrix<double, kJoints, 1>;
using NeckVector = Eigen::Matrix<double, kNeckJoints, 1>;
using EyeVector = Eigen::Matrix<double, kEyeJoints, 1>;

enum JointIndex : int { kNeckPitch = 0, kNeckRoll = 1, kNeckYaw = 2, kEyeTilt = 3, kEyePan = 4 };

// Which eye a one-eye model (or a command) is about.
enum class Eye : std::uint8_t { Right = 0, Left = 1 };

inline const char* eye_name(Eye e) noexcept { return e == Eye::Right ? "right" : (e == Eye::Left ? "left" : "unknown"); }


inline const char* joint_name(int i) noexcept {
  static const char* names[kJoints] = {"neck_pitch", "neck_roll", "neck_yaw", "eye_tilt", "eye_pan"};
  return (i >= 0 && i < kJoints) ? names[i] : "unknown";
}

// Rigid-body parameters of one link, in that link's frame.
struct Inertia {
  double mass = 0.0;                 // [kg]
  Vec3 com = Vec3::Zero();           // centre of mass [m], link frame
  Mat3 inertia = Mat3::Zero();       // rotational inertia about the COM [kg m^2], link frame axes
  bool estimated = false;            // true when the numbers are an estimate, not measured/CAD
};

struct Joint {
  Transform placement;               // parent link frame -> joint frame at q = 0
  Vec3 axis = Vec3::UnitZ();         // unit rotation axis, joint frame
  double lower = 0.0, upper = 0.0;   // position limits [rad]
  double velocity_limit = 0.0;       // [rad/s]
  double effort_limit = 0.0;         // [N m]
  double armature = 0.0;             // the motor's rotor inertia seen at the joint, gear^2 x J_rotor [kg m^2]
  Inertia link;                      // the child link's rigid-body parameters
};

// Quantities the algebraic IK needs, derived once from the chain by `finalize`.
// All "base" vectors are at q = 0 in the base frame (product-of-exponentials form).
struct IkGeometry {
  Vec3 w1, w2, w3;        // neck joint axes [unit], base frame, q = 0
  Vec3 c1;                // a point on the neck-pitch axis [m]
  Vec3 O0;                // intersection of the neck-roll and neck-yaw axes [m]
  Vec3 face0;             // face direction at q = 0 [unit]
  Vec3 lateral0;          // face lateral axis (eye baseline) at q = 0 [unit]
  double h = 0.0;         // r_f: signed distance from O to the face line along w3 [m]
  double hc_offset = 0.0; // head centre = P + hc_offset * face, P the face line's foot on the yaw axis [m]
  double upright = 1.0;   // sign of (w3 . up) at q = 0: which way "up" the face is
  Vec3 P_yaw;             // P, the face line's foot on the yaw axis, in the neck-yaw link frame [m]
  // Constants of the pitch-roll decomposition (Paden-Kahan subproblem 2 for directions).
  double w12 = 0.0, w23 = 0.0, sp2_den = -1.0, n12_sq = 1.0, sp2_sign = 1.0;
  Vec3 n12;               // w1 x w2
  // O at pitch angle phi: O = Oa + cos(phi) Ob + sin(phi) Oc (Rodrigues about the pitch axis).
  Vec3 Oa, Ob, Oc;
  // Eye, expressed in the eye-tilt joint frame (which is fixed to the neck-yaw link).
  Vec3 eye_center;        // [m], tilt joint frame
  Vec3 eu, ew, ef;        // tilt axis, pan axis at tilt = 0, optical axis at zero eye angles [unit]
  double sigma = 1.0;     // orientation of the eye triad: eu = sigma * (ew x ef)
  // Precomputed for speed only (the solve's hot path); each is a product of the constants above.
  double sp2_inv_den = -1.0, inv_n12_sq = 1.0;  // 1 / sp2_den, 1 / n12_sq
  Vec3 face_p, face_q;    // face0 projected normal to w3, and w3 x face_p: the yaw's subproblem-1 pair
  // The eye in the neck-yaw link frame (tilt joint placement folded in), so that Eye_IK needs no
  // 3x3 product: eye_center_yaw = P_tilt(eye_center), eu_yaw = R_tilt eu, ...
  Vec3 eye_center_yaw, eu_yaw, ew_yaw, ef_yaw;
  // The pitch root's linear system (gaze_ik.hpp, pitch_root): its 6 coefficients A1, B1, C1, A2, B2, C2,
  // each [constant, cos, sin] of the pitch, are pitch_rows[f][j] . target + pitch_off[f][j] for
  // "up" = pitch_up (the model's up). For another up the last three are
  // pitch_e[i][j] . ((target - c1) x up) + up . pitch_ed[i][j] (detail::pitch_table).
  Vec3 pitch_rows[6][3];
  double pitch_off[6][3] = {};
  Vec3 pitch_e[3][3], pitch_ed[3][3];
  Vec3 pitch_up = Vec3::Zero();
  // pitch_up turned back by the pitch phi: R(-phi) up = up_par + cos(phi) up_perp - sin(phi) up_cross.
  Vec3 up_par = Vec3::Zero(), up_perp = Vec3::Zero(), up_cross = Vec3::Zero();
  // The yaw axis's circle about the roll axis at zero pitch: w23 w2 + cos(q2) roll_p + sin(q2) roll_q.
  Vec3 roll_p = Vec3::Zero(), roll_q = Vec3::Zero();
  // Each neck joint's axis is exactly +z of its frame (to_neck_yaw's short rotation).
  bool neck_about_z[3] = {false, false, false};
};

struct HeadModel {
  std::string name;
  Eye eye_side = Eye::Right;            // the modelled eye
  std::array<Joint, kJoints> joints;
  Transform T_pan_eye;                  // eye-pan link -> eye (camera) frame, optical axis +z
  Transform T_yaw_head_center;          // neck-yaw link -> head-centre frame, z forward
  Vec3 up = Vec3::UnitZ();              // the vertical (opposite to gravity), base frame [unit]
  double head_radius = 0.07;            // targets closer than this to the face's yaw-axis point are inside the head [m]
  std::string provenance;               // where the numbers come from
  IkGeometry ik;                        // derived by finalize(); do not edit by hand

  // Validates the model and derives `ik`. Throws std::invalid_argument naming the field.
  void finalize();
  // True once finalize() has succeeded. The IK refuses a model that is not (Status::InvalidInput):
  // its `ik` geometry would be uninitialised. Every factory (from_dh, icub, paper_head, the model
  // loaders) returns a finalised model; edit one and call finalize() again.
  bool finalized() const noexcept { return finalized_; }

  JointVector lower() const noexcept {
    JointVector v;
    for (int i = 0; i < kJoints; ++i) v[i] = joints[i].lower;
    return v;
  }
  JointVector upper() const noexcept {
    JointVector v;
    for (int i = 0; i < kJoints; ++i) v[i] = joints[i].upper;
    return v;
  }

 private:
  bool finalized_ = false;
};

// One row of an iKin-style DH table: H = Rz(theta + offset) Tz(d) Tx(a) Rx(alpha).
struct DhRow {
  double a = 0.0, d = 0.0, alpha = 0.0, offset = 0.0;  // [m], [m], [rad], [rad]
  double lower = 0.0, upper = 0.0;                     // [rad]
};

// A DH description of an eye chain, as iKin writes it.
struct DhTable {
  Transform H0;                        // root -> first DH frame
  std::vector<DhRow> fixed_rows;       // links before the neck (e.g. the torso), held at `fixed_angles`
  std::vector<double> fixed_angles;    // one per fixed row [rad]
  std::array<DhRow, kJoints> rows;     // neck pitch, roll, yaw, eye tilt, eye pan
};

namespace detail {

[[noreturn]] inline void fail(const std::string& field, const std::string& what) {
  throw std::invalid_argument("invalid head model: " + field + ": " + what);
}

// A measured amount in a refusal: 3 significant digits ("3.2e-06", "0.0127"), not std::to_string's
// fixed 6 decimals (which prints 2e-12 as 0.000000).
inline std::string amount(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  std::string s = buf;
  const std::size_t e = s.find("e-0") != std::string::npos ? s.find("e-0") : s.find("e+0");
  if (e != std::string::npos) s.erase(e + 2, 1);  // 1e-09 -> 1e-9, as the docs write it
  return s;
}

// "<measured> <unit>; allowed <tolerance>": the tail of a refusal whose condition is off.
inline std::string off_by(double measured, const char* unit, double allowed = kGeomTol) {
  return "off by " + amount(measured) + " " + unit + "; allowed " + amount(allowed) + " " + unit;
}

inline void check_finite(const std::string& field, double v) {
  if (!std::isfinite(v)) fail(field, "must be finite, got " + std::to_string(v));
}

inline void check_transform(const std::string& field, const Transform& T) {
  for (int i = 0; i < 9; ++i) check_finite(field + ".R", T.R.data()[i]);
  for (int i = 0; i < 3; ++i) check_finite(field + ".p", T.p[i]);
  const double orth = (T.R.transpose() * T.R - Mat3::Identity()).norm();
  if (orth > 1e-9 || T.R.determinant() < 0.0)
    fail(field + ".R", "must be a rotation matrix (orthonormal, det +1); deviation " + std::to_string(orth));
}

// Closest points of two lines p + s u and q + t v (u, v unit, not parallel).
inline void closest_points(const Vec3& p, const Vec3& u, const Vec3& q, const Vec3& v, Vec3* on_first,
                           Vec3* on_second) {
  const Vec3 r = p - q;
  const double b = u.dot(v), d = u.dot(r), e = v.dot(r);
  const double den = 1.0 - b * b;
  const double s = (b * e - d) / den;
  const double t = (e - b * d) / den;
  *on_first = p + s * u;
  *on_second = q + t * v;
}

// The checks every joint passes, whatever the head: placement, unit axis, finite ordered limits,
// positive velocity and effort limits, a physical link inertia. `f` names the joint in errors.
inline void check_joint(const std::string& f, const Joint& j) {
  check_transform(f + ".placement", j.placement);
  for (int k = 0; k < 3; ++k) check_finite(f + ".axis", j.axis[k]);
  if (std::abs(j.axis.norm() - 1.0) > 1e-9) fail(f + ".axis", "must be a unit vector, norm " + std::to_string(j.axis.norm()));
  check_finite(f + ".lower", j.lower);
  check_finite(f + ".upper", j.upper);
  if (!(j.lower < j.upper))
    fail(f + ".lower/upper", "lower limit must be below upper limit, got [" + std::to_string(j.lower) + ", " +
                                 std::to_string(j.upper) + "] rad");
  if (!(j.velocity_limit > 0.0) || !std::isfinite(j.velocity_limit))
    fail(f + ".velocity_limit", "must be finite and > 0 rad/s, got " + std::to_string(j.velocity_limit));
  if (!(j.effort_limit > 0.0) || !std::isfinite(j.effort_limit))
    fail(f + ".effort_limit", "must be finite and > 0 N m, got " + std::to_string(j.effort_limit));
  if (!(j.armature >= 0.0) || !std::isfinite(j.armature))
    fail(f + ".armature", "must be finite and >= 0 kg m^2 (the rotor inertia at the joint), got " + std::to_string(j.armature));
  if (!(j.link.mass >= 0.0) || !std::isfinite(j.link.mass)) fail(f + ".link.mass", "must be finite and >= 0 kg");
  for (int k = 0; k < 3; ++k) check_finite(f + ".link.com", j.link.com[k]);
  for (int k = 0; k < 9; ++k) check_finite(f + ".link.inertia", j.link.inertia.data()[k]);
  if ((j.link.inertia - j.link.inertia.transpose()).norm() > 1e-12) fail(f + ".link.inertia", "must be symmetric");
  Eigen::SelfAdjointEigenSolver<Mat3> es(j.link.inertia, Eigen::EigenvaluesOnly);
  if (es.eigenvalues().minCoeff() < -1e-12) fail(f + ".link.inertia", "must be positive semi-definite");
}

// The pitch root's coefficients as linear functions of the target, for the vertical `up` (see
// pitch_root in gaze_ik.hpp for the system). In the pitch link's frame the target seen from O is
// u(phi) = R(-phi) T + d (T = target - c1, d = c1 - O0) and the vertical plane's normal is
// n(phi) = u x R(-phi) up = R(-phi) (T x up) + d x R(-phi) up. For a constant vector k,
// R(-phi) y . k = y . R(phi) k = y . [k_par + cos k_perp + sin (w1 x k)] (k_par = (w1 . k) w1), and
// (d x y) . k = y . (k x d), (T x up) . e = T . (up x e); so each coefficient of u . k and n . k is
// a constant vector dotted with the target, plus a constant. k runs over p, q and -w23 w2 (with
// p = w3 - w23 w2, q = w2 x p, the circle of the yaw axis about the roll axis).
// e and ed are the vectors e_j and ed_j below, for each k: what the rows of n . k are made of for any up.
inline void pitch_table(const Vec3& w1, const Vec3& w2, const Vec3& w3, const Vec3& c1, const Vec3& O0, double h,
                        const Vec3& up, Vec3 rows[6][3], double off[6][3], Vec3 e_out[3][3], Vec3 ed_out[3][3]) noexcept {
  const double w23 = w2.dot(w3);
  const Vec3 d = c1 - O0;
  const Vec3 p = w3 - w23 * w2, q = w2.cross(p);
  const Vec3 ks[3] = {p, q, -w23 * w2};
  for (int i = 0; i < 3; ++i) {
    const Vec3& k = ks[i];
    const Vec3 e[3] = {w1.dot(k) * w1, k - w1.dot(k) * w1, w1.cross(k)};
    const Vec3 kd = k.cross(d);
    const Vec3 ed[3] = {w1.dot(kd) * w1, kd - w1.dot(kd) * w1, w1.cross(kd)};
    for (int j = 0; j < 3; ++j) {
      rows[i][j] = e[j];  // u . k: T . e_j (+ d . k in the constant, + h for C1)
      off[i][j] = -e[j].dot(c1) + (j == 0 ? d.dot(k) + (i == 2 ? h : 0.0) : 0.0);
      rows[3 + i][j] = up.cross(e[j]);  // n . k: (T x up) . e_j + up . ed_j
      off[3 + i][j] = up.dot(ed[j]) - rows[3 + i][j].dot(c1);
      e_out[i][j] = e[j];
      ed_out[i][j] = ed[j];
    }
  }
}

// The pitch root's table for the vertical `up` (IkGeometry::pitch_*, up_*); w1, w2, w3, c1, O0 and
// h already set.
inline void set_pitch_vertical(IkGeometry* g, const Vec3& up) noexcept {
  pitch_table(g->w1, g->w2, g->w3, g->c1, g->O0, g->h, up, g->pitch_rows, g->pitch_off, g->pitch_e, g->pitch_ed);
  g->pitch_up = up;
  g->up_par = g->w1.dot(up) * g->w1;
  g->up_perp = up - g->up_par;
  g->up_cross = g->w1.cross(up);
}

}  // namespace detail

inline void HeadModel::finalize() {
  using detail::amount;
  using detail::fail;
  using detail::off_by;
  finalized_ = false;  // until every check below has passed
  // kGeomTol (types.hpp) [m] / [rad]: the structural conditions the algebraic IK relies on.
  for (int i = 0; i < kJoints; ++i) {
    const std::string f = std::string("joints[") + std::to_string(i) + "] (" + joint_name(i) + ")";
    const Joint& j = joints[i];
    detail::check_joint(f, j);
    if (j.lower < -kPi || j.upper > kPi) fail(f + ".lower/upper", "limits must lie within [-pi, pi] rad");
  }
  detail::check_transform("T_pan_eye", T_pan_eye);
  detail::check_transform("T_yaw_head_center", T_yaw_head_center);
  for (int k = 0; k < 3; ++k) detail::check_finite("up", up[k]);
  if (std::abs(up.norm() - 1.0) > 1e-9) fail("up", "must be a unit vector");
  detail::check_finite("head_radius", head_radius);
  if (!(head_radius >= 0.0)) fail("head_radius", "must be >= 0 m");
  if (joints[kEyePan].lower <= -kPi / 2 || joints[kEyePan].upper >= kPi / 2)
    fail("joints[4] (eye_pan).lower/upper", "eye pan limits must lie within (-pi/2, pi/2) rad");

  // Zero-pose frames of the chain, base frame.
  std::array<Transform, kJoints> Tj;  // joint frames at q = 0 (= link frames at q = 0)
  Transform T = Transform::identity();
  for (int i = 0; i < kJoints; ++i) {
    T = T * joints[i].placement;
    Tj[i] = T;
  }
  IkGeometry g;
  g.w1 = Tj[0].R * joints[0].axis;
  g.w2 = Tj[1].R * joints[1].axis;
  g.w3 = Tj[2].R * joints[2].axis;
  g.c1 = Tj[0].p;
  if (g.w1.cross(g.w2).norm() < 1e-6)
    fail("joints[0..1].axis", "neck pitch and roll axes must not be parallel (they are " +
                                  amount(std::asin(std::min(1.0, g.w1.cross(g.w2).norm()))) + " rad apart)");
  Vec3 a, b;
  if (g.w2.cross(g.w3).norm() < 1e-6)
    fail("joints[1..2].axis", "neck roll and yaw axes must not be parallel (they are " +
                                  amount(std::asin(std::min(1.0, g.w2.cross(g.w3).norm()))) + " rad apart)");
  detail::closest_points(Tj[1].p, g.w2, Tj[2].p, g.w3, &a, &b);
  if ((a - b).norm() > kGeomTol)
    fail("joints[1..2]", "the algebraic Neck_IK needs the neck roll and yaw axes to intersect; they miss each other: " +
                             off_by((a - b).norm(), "m"));
  g.O0 = 0.5 * (a + b);

  const Transform T_hc = Tj[2] * T_yaw_head_center;
  g.face0 = T_hc.R.col(2);
  g.lateral0 = T_hc.R.col(0);
  if (std::abs(g.face0.dot(g.w3)) > kGeomTol)
    fail("T_yaw_head_center", "the face direction (head-centre z) must be perpendicular to the neck-yaw axis; " +
                                  off_by(std::asin(std::min(1.0, std::abs(g.face0.dot(g.w3)))), "rad"));
  if (std::abs(g.lateral0.dot(g.w3)) > kGeomTol)
    fail("T_yaw_head_center", "the face lateral axis (head-centre x) must be perpendicular to the neck-yaw axis; " +
                                  off_by(std::asin(std::min(1.0, std::abs(g.lateral0.dot(g.w3)))), "rad"));
  detail::closest_points(T_hc.p, g.face0, Tj[2].p, g.w3, &a, &b);
  if ((a - b).norm() > kGeomTol)
    fail("T_yaw_head_center", "the face line must intersect the neck-yaw axis; it misses it: " + off_by((a - b).norm(), "m"));
  const Vec3 P0 = 0.5 * (a + b);
  g.h = (P0 - g.O0).dot(g.w3);
  g.hc_offset = (T_hc.p - P0).dot(g.face0);
  g.P_yaw = Tj[2].inverse().apply(P0);
  g.w12 = g.w1.dot(g.w2);
  g.w23 = g.w2.dot(g.w3);
  g.sp2_den = g.w12 * g.w12 - 1.0;
  g.n12 = g.w1.cross(g.w2);
  g.n12_sq = g.n12.squaredNorm();
  g.sp2_sign = g.n12.dot(g.w3) < 0.0 ? -1.0 : 1.0;
  {
    const Vec3 d0 = g.O0 - g.c1;
    g.Oa = g.c1 + g.w1.dot(d0) * g.w1;
    g.Ob = d0 - g.w1.dot(d0) * g.w1;
    g.Oc = g.w1.cross(d0);
  }
  const double wu = g.w3.dot(up);
  if (std::abs(wu) < 1e-6)
    fail("up", "the neck-yaw axis at q = 0 must not be horizontal (it is " + amount(std::asin(std::min(1.0, std::abs(wu)))) +
                   " rad from the horizontal)");
  g.upright = wu > 0.0 ? 1.0 : -1.0;
  if (std::abs(g.lateral0.dot(up)) > kGeomTol)
    fail("T_yaw_head_center", "the face must have no side tilt at q = 0 (lateral axis horizontal); " +
                                  off_by(std::asin(std::min(1.0, std::abs(g.lateral0.dot(up)))), "rad") +
                                  " (the base frame's up is tilted against the neck: a held torso posture? express the "
                                  "head in a link after the held joints)");

  // Eye: both eye axes must pass through one point (the eye centre), and the camera sits there.
  const Transform& T_tilt_pan = joints[kEyePan].placement;
  g.eu = joints[kEyeTilt].axis;
  g.ew = T_tilt_pan.R * joints[kEyePan].axis;
  g.ef = T_tilt_pan.R * T_pan_eye.R.col(2);
  if (g.eu.cross(g.ew).norm() < 1e-6)
    fail("joints[3..4].axis", "eye tilt and pan axes must not be parallel (they are " +
                                  amount(std::asin(std::min(1.0, g.eu.cross(g.ew).norm()))) + " rad apart)");
  detail::closest_points(Vec3::Zero(), g.eu, T_tilt_pan.p, g.ew, &a, &b);
  if ((a - b).norm() > kGeomTol)
    fail("joints[3..4]", "the eye tilt and pan axes must intersect (at the eye centre); they miss each other: " +
                             off_by((a - b).norm(), "m"));
  g.eye_center = 0.5 * (a + b);
  const Vec3 cam = T_tilt_pan.apply(T_pan_eye.p);
  if ((cam - g.eye_center).norm() > kGeomTol)
    fail("T_pan_eye", "the camera origin must sit at the eye centre (where the eye axes meet); " +
                          off_by((cam - g.eye_center).norm(), "m"));
  {
    const double worst = std::max({std::abs(g.eu.dot(g.ew)), std::abs(g.eu.dot(g.ef)), std::abs(g.ew.dot(g.ef))});
    if (worst > kGeomTol)
      fail("joints[3..4] / T_pan_eye", "the eye tilt axis, pan axis and optical axis must be mutually perpendicular at "
                                       "zero; " + off_by(std::asin(std::min(1.0, worst)), "rad"));
  }
  g.sigma = g.eu.dot(g.ew.cross(g.ef)) > 0.0 ? 1.0 : -1.0;
  g.sp2_inv_den = 1.0 / g.sp2_den;
  g.inv_n12_sq = 1.0 / g.n12_sq;
  g.face_p = g.face0 - g.w3.dot(g.face0) * g.w3;
  g.face_q = g.w3.cross(g.face_p);
  const Transform& T_yaw_tilt = joints[kEyeTilt].placement;
  g.eye_center_yaw = T_yaw_tilt.apply(g.eye_center);
  g.eu_yaw = T_yaw_tilt.R * g.eu;
  g.ew_yaw = T_yaw_tilt.R * g.ew;
  g.ef_yaw = T_yaw_tilt.R * g.ef;
  detail::set_pitch_vertical(&g, up);
  g.roll_p = g.w3 - g.w23 * g.w2;
  g.roll_q = g.w2.cross(g.roll_p);
  for (int i = 0; i < 3; ++i) g.neck_about_z[i] = joints[i].axis == Vec3::UnitZ();
  ik = g;
  finalized_ = true;
}

// Builds a model from an iKin-style DH table, finalised (ready for the IK). Velocity/effort limits
// start at placeholder values (1 rad/s, 1 N m) and the inertias at zero, for the caller to fill
// (then call finalize() again). Throws std::invalid_argument naming the field.
inline HeadModel from_dh(const DhTable& table, const std::string& name = "dh") {
  if (table.fixed_angles.size() != table.fixed_rows.size())
    detail::fail("fixed_angles", "needs one angle per fixed row (" + std::to_string(table.fixed_rows.size()) +
                                     "), got " + std::to_string(table.fixed_angles.size()));
  auto check_row = [](const std::string& f, const DhRow& r) {
    detail::check_finite(f + ".a", r.a);
    detail::check_finite(f + ".d", r.d);
    detail::check_finite(f + ".alpha", r.alpha);
    detail::check_finite(f + ".offset", r.offset);
  };
  detail::check_transform("H0", table.H0);
  Transform T = table.H0;
  for (std::size_t i = 0; i < table.fixed_rows.size(); ++i) {
    const DhRow& r = table.fixed_rows[i];
    check_row("fixed_rows[" + std::to_string(i) + "]", r);
    detail::check_finite("fixed_angles[" + std::to_string(i) + "]", table.fixed_angles[i]);
    T = T * dh_transform(r.a, r.d, r.alpha, table.fixed_angles[i] + r.offset);
  }
  HeadModel m;
  m.name = name;
  // Joint i rotates about z of the frame before link i; link i's fixed part Rz(offset) Tz Tx Rx
  // becomes the placement of the next joint (or of the eye frame after the last joint).
  for (int i = 0; i < kJoints; ++i) {
    const DhRow& r = table.rows[i];
    check_row(std::string("rows[") + std::to_string(i) + "] (" + joint_name(i) + ")", r);
    Joint& j = m.joints[i];
    j.placement = T;
    j.axis = Vec3::UnitZ();
    j.lower = r.lower;
    j.upper = r.upper;
    j.velocity_limit = 1.0;
    j.effort_limit = 1.0;
    T = dh_transform(r.a, r.d, r.alpha, r.offset);
  }
  m.T_pan_eye = T;
  // The head centre (iKin's iCubHeadCenter): the eye chain with the tilt link's d set to 0 and both
  // eye joints at 0, i.e. the mid-point of the eye baseline, looking straight ahead.
  const DhRow& tilt = table.rows[kEyeTilt];
  const DhRow& pan = table.rows[kEyePan];
  m.T_yaw_head_center = dh_transform(table.rows[kNeckYaw].a, table.rows[kNeckYaw].d, table.rows[kNeckYaw].alpha,
                                     table.rows[kNeckYaw].offset) *
                        dh_transform(tilt.a, 0.0, tilt.alpha, tilt.offset) *
                        dh_transform(pan.a, pan.d, pan.alpha, pan.offset);
  m.finalize();
  return m;
}

}  // namespace gazectl
