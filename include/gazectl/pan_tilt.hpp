// gazectl: pan-tilt heads (two joints, pan then tilt, a camera anywhere on the tilt link) and their
// exact, bounded-time look-at.
//
// The model. The pan joint's placement maps the base to the pan joint frame; the pan link is that
// frame rotated by q_pan about `axis`. The tilt joint hangs off the pan link the same way. The
// camera frame is fixed to the tilt link (T_tilt_camera) and its optical axis is `optical_axis`
// (a unit vector in the camera frame; ROS optical frames: +z). The camera may sit off both axes
// and the two axes need not meet (PR2: 68 mm apart) nor be perpendicular.
//
// The look-at, in closed form. If the optical axis is perpendicular to the tilt axis (measured by
// finalize, see PanTiltGeometry::optical_skew), the optical line sweeps, under tilt, one fixed plane
// of the pan link normal to the tilt axis: u . y = kappa. So
//   1. pan: the target, turned about the pan axis, must lie in that plane:
//      A cos(pan) + B sin(pan) = C (Paden-Kahan subproblem 3 form), two branches pan = phi +- delta;
//      |C| > sqrt(A^2 + B^2) means the target is inside the cylinder about the pan axis that the
//      plane does not reach: no line of the camera passes through it (target_too_close);
//   2. tilt: in that plane the target's distance r from the tilt axis fixes how far along the
//      optical axis it lies, s = -b + sqrt(b^2 - |o|^2 + r^2) (b, o from the camera's offset), and
//      the tilt is the rotation taking that point of the ray onto the target (subproblem 1);
//      r < the optical line's distance from the tilt axis (or s <= 0) is target_too_close again.
// Both branches are exact; the one within limits (and nearest the measured posture, or the zero
// posture) is returned. Outside the limits the result is the closest gaze within them (status
// gaze_unreachable), found by a fixed search of the joint box (bounded time): each edge (17
// samples, then 30 golden-section steps) and the interior (at most 20 damped Newton steps from the 2
// best nodes of a 9 x 9 grid and the 2 best of 32 points on the valley curve, see below) -- the
// interior too, because close to the head the gaze angle has interior minima that are not zero
// (the camera moves with the joints). It is a search, not a proof: for targets 0.3 m or more from
// the head centre it is never worse than a 401 x 401 grid of the box (tests/cpp/test_pan_tilt.cpp);
// nearer, it can miss a narrow basin (measured there, and printed). Targets within head_radius of
// the head centre are target_too_close. The direction look (target at infinity) is subproblem 2: pan from
// the component of the direction along the tilt axis, tilt from subproblem 1; exact even when the
// optical axis is not perpendicular to the tilt axis.
//
// Everything after finalize() is noexcept, allocation-free and bounded in time; the residual
// (gaze error) of every result is recomputed by forward kinematics of the returned angles.
#pragma once

#include "gazectl/gaze_ik.hpp"

#include <algorithm>
#include <array>
#include <string>

namespace gazectl {

constexpr int kPanTiltJoints = 2;
using PanTiltVector = Eigen::Matrix<double, kPanTiltJoints, 1>;
enum PanTiltIndex : int { kPan = 0, kTilt = 1 };

// Quantities the look-at needs, derived once by PanTiltHead::finalize().
struct PanTiltGeometry {
  Vec3 a1;            // pan axis, pan joint frame [unit]
  Vec3 a2;            // tilt axis, tilt joint frame [unit]
  Vec3 u;             // tilt axis in the pan link frame [unit]
  Vec3 tp;            // tilt joint origin in the pan link frame [m]
  Vec3 oc, dc;        // camera origin [m] and optical axis [unit], tilt link frame
  Vec3 ocp;           // oc projected normal to the tilt axis [m]
  Vec3 dcp;           // dc projected normal to the tilt axis, normalised [unit] (= dc when exact)
  double kappa = 0.0; // the optical line's plane in the pan link frame: u . y = kappa [m]
  double along = 0.0; // a2 . dc: the optical axis's component along the tilt axis
  double b = 0.0;     // ocp . dcp [m]
  double ocp2 = 0.0;  // |ocp|^2 [m^2]
  double ua1 = 0.0;   // u . a1
  // Conditions measured on the model (reported; the closed form is exact when optical_skew == 0).
  double optical_skew = 0.0;    // angle of the optical axis out of the plane normal to the tilt axis [rad]
  double axes_angle = 0.0;      // angle between the pan and tilt axes [rad] (pi/2: perpendicular)
  double axes_distance = 0.0;   // distance between the pan and tilt axis lines [m] (0: they meet)
  double line_offset = 0.0;     // distance from the tilt axis to the optical line [m]
  Vec3 head_center;             // the pan axis's point nearest the tilt axis, base frame (fixed) [m]
  // Frames for the controller (pan_tilt_controller.hpp), tilt link frame. The eye frame: the camera
  // frame itself when its +z is the optical axis (a ROS optical frame: u right, v down in the
  // image), else the level frame. The level frame: z the optical axis, x horizontal toward the
  // head's right at the zero posture (optical axis x up; the tilt axis if the axis is vertical),
  // y = z x x (down). The face (head-centre) frame turns like the level frame about head_center.
  Mat3 R_tilt_eye = Mat3::Identity();
  Mat3 R_tilt_level = Mat3::Identity();
};

struct PanTiltHead {
  std::string name;
  std::array<std::string, kPanTiltJoints> joint_names{{"pan", "tilt"}};  // as in the source file
  std::array<Joint, kPanTiltJoints> joints;   // pan, tilt (Joint as in model.hpp)
  Transform T_tilt_camera;                    // tilt link -> camera frame
  Vec3 optical_axis = Vec3::UnitZ();          // camera frame [unit]
  Vec3 up = Vec3::UnitZ();                    // the vertical (opposite to gravity), base frame [unit]
  // The largest optical_skew finalize accepts [rad] (default kGeomTol, types.hpp). Above the file's
  // rounding the look-at is no longer exact (it solves with the optical axis projected onto the
  // tilt plane) and says so by its residual.
  double max_optical_skew = kGeomTol;
  // Targets closer than this to ik.head_center are inside the head: target_too_close, posture
  // held [m]. Negative (the default): the camera's distance from the head centre at zero.
  double head_radius = -1.0;
  std::string provenance;
  PanTiltGeometry ik;  // derived by finalize(); do not edit by hand

  // Validates the model and derives `ik`. Throws std::invalid_argument naming the field.
  void finalize();

  PanTiltVector lower() const noexcept { return PanTiltVector(joints[0].lower, joints[1].lower); }
  PanTiltVector upper() const noexcept { return PanTiltVector(joints[0].upper, joints[1].upper); }
};

inline void PanTiltHead::finalize() {
  using detail::fail;
  for (int i = 0; i < kPanTiltJoints; ++i) {
    const std::string f = std::string("joints[") + std::to_string(i) + "] (" + (i == 0 ? "pan" : "tilt") + ", '" +
                          joint_names[i] + "')";
    const Joint& j = joints[i];
    detail::check_joint(f, j);
    if (j.lower < -2.0 * kPi || j.upper > 2.0 * kPi || j.upper - j.lower > 2.0 * kPi + 1e-12)
      fail(f + ".lower/upper", "limits must lie within [-2 pi, 2 pi] rad and span at most 2 pi");
  }
  detail::check_transform("T_tilt_camera", T_tilt_camera);
  for (int k = 0; k < 3; ++k) detail::check_finite("optical_axis", optical_axis[k]);
  if (std::abs(optical_axis.norm() - 1.0) > 1e-9) fail("optical_axis", "must be a unit vector (camera frame)");
  for (int k = 0; k < 3; ++k) detail::check_finite("up", up[k]);
  if (std::abs(up.norm() - 1.0) > 1e-9) fail("up", "must be a unit vector (base frame)");
  detail::check_finite("max_optical_skew", max_optical_skew);
  if (!(max_optical_skew >= 0.0) || max_optical_skew > 0.5)
    fail("max_optical_skew", "must lie in [0, 0.5] rad, got " + std::to_string(max_optical_skew));

  PanTiltGeometry g;
  const Transform& Q = joints[kTilt].placement;
  g.a1 = joints[kPan].axis;
  g.a2 = joints[kTilt].axis;
  g.u = Q.R * g.a2;
  g.tp = Q.p;
  g.oc = T_tilt_camera.p;
  g.dc = T_tilt_camera.R * optical_axis;
  g.ua1 = g.u.dot(g.a1);
  g.axes_angle = std::acos(detail::clamp(std::abs(g.ua1), 0.0, 1.0));
  if (g.axes_angle < 1e-6)
    fail("joints[0..1].axis", "the pan and tilt axes must not be parallel (angle " + detail::amount(g.axes_angle) +
                                  " rad; allowed no less than 1e-06 rad): the head could not aim up or down");
  {  // distance between the pan axis (through the pan link origin) and the tilt axis line
    const Vec3 n = g.a1.cross(g.u);
    g.axes_distance = std::abs(n.dot(g.tp)) / n.norm();
  }
  g.along = g.a2.dot(g.dc);
  g.optical_skew = std::asin(detail::clamp(std::abs(g.along), 0.0, 1.0));
  if (std::abs(g.along) > 1.0 - 1e-9)
    fail("T_tilt_camera / optical_axis", "the optical axis must not be parallel to the tilt axis (angle " +
                                             detail::amount(std::acos(std::min(1.0, std::abs(g.along)))) + " rad)");
  if (g.optical_skew > max_optical_skew)
    fail("T_tilt_camera / optical_axis",
         "the closed-form look-at needs the optical axis perpendicular to the tilt axis; it is " +
             detail::amount(rad2deg(g.optical_skew)) + " deg (" + detail::amount(g.optical_skew) +
             " rad) out of that plane; allowed " + detail::amount(max_optical_skew) + " rad (max_optical_skew)");
  g.dcp = (g.dc - g.along * g.a2).normalized();
  g.ocp = g.oc - g.a2.dot(g.oc) * g.a2;
  g.b = g.ocp.dot(g.dcp);
  g.ocp2 = g.ocp.squaredNorm();
  g.line_offset = std::sqrt(std::max(0.0, g.ocp2 - g.b * g.b));
  g.kappa = g.u.dot(g.tp) + g.a2.dot(g.oc);
  {  // the head centre: on the pan axis (pan joint frame origin + t a1), nearest the tilt axis line
    const Vec3 n = g.a1.cross(g.u);
    const double t = g.tp.dot(g.u.cross(n)) / n.squaredNorm();  // closest-point parameter on the pan axis
    g.head_center = joints[kPan].placement.apply(t * g.a1);
  }
  {  // the eye and level frames (see PanTiltGeometry)
    const Mat3 R0 = joints[kPan].placement.R * joints[kTilt].placement.R;  // tilt link at the zero posture
    const Vec3 z0 = R0 * g.dc;
    Vec3 x0 = z0.cross(up);
    if (x0.norm() < 1e-6) x0 = R0 * g.a2 - (R0 * g.a2).dot(z0) * z0;
    x0.normalize();
    Mat3 L;
    L.col(0) = x0;
    L.col(1) = z0.cross(x0);
    L.col(2) = z0;
    g.R_tilt_level = R0.transpose() * L;
    g.R_tilt_eye = (optical_axis - Vec3::UnitZ()).norm() <= 1e-12 ? T_tilt_camera.R : g.R_tilt_level;
  }
  detail::check_finite("head_radius", head_radius);
  if (head_radius < 0.0) {
    const Transform cam0 = joints[kPan].placement * joints[kTilt].placement * T_tilt_camera;
    head_radius = (cam0.p - g.head_center).norm();
  }
  ik = g;
}

// Forward kinematics: the link and camera frames, base frame (T_base_x).
struct PanTiltFrames {
  Transform pan, tilt, camera;
};

inline void pan_tilt_fk(const PanTiltHead& h, const PanTiltVector& q, PanTiltFrames* f) noexcept {
  f->pan = joint_motion(h.joints[kPan], q[kPan]);
  f->tilt = f->pan * joint_motion(h.joints[kTilt], q[kTilt]);
  f->camera = f->tilt * h.T_tilt_camera;
}

inline PanTiltFrames pan_tilt_fk(const PanTiltHead& h, const PanTiltVector& q) noexcept {
  PanTiltFrames f;
  pan_tilt_fk(h, q, &f);
  return f;
}

// The optical axis as a ray (camera origin, unit direction), base frame.
inline Ray pan_tilt_gaze_ray(const PanTiltHead& h, const PanTiltVector& q) noexcept {
  const PanTiltFrames f = pan_tilt_fk(h, q);
  return Ray{f.camera.p, f.camera.R * h.optical_axis};
}

struct PanTiltResult {
  PanTiltVector q = PanTiltVector::Zero();  // [rad] pan, tilt; always within limits
  Status status = Status::Ok;               // Ok, GazeUnreachable, TargetTooClose or InvalidInput
  std::uint8_t limited = 0;                 // bit 0 / 1: pan / tilt at a limit (gaze_unreachable)
  double gaze_error = 0.0;                  // [rad] optical axis vs direction camera -> target, by FK
  double distance = 0.0;                    // [m] the target's distance along the optical axis (0 for a direction)
  int branch = -1;                          // 0 / 1: which exact branch (pan = phi - delta / phi + delta); -1: none
};

// Both exact solutions of a look-at, before limits. valid[k] is false where branch k does not exist.
struct PanTiltBranches {
  std::array<PanTiltVector, 2> q;
  std::array<bool, 2> valid{{false, false}};
  std::array<double, 2> distance{{0.0, 0.0}};  // [m] along the optical axis
};

namespace detail {

// Solutions of A cos x + B sin x = C: x = phi -+ delta. False if none (|C| > sqrt(A^2 + B^2)).
inline bool cos_sin_equation(double A, double B, double C, double* x0, double* x1) noexcept {
  const double R = std::sqrt(A * A + B * B);
  if (!(R > 1e-300) || std::abs(C) > R * (1.0 + 1e-14)) return false;
  const double phi = std::atan2(B, A), delta = std::acos(clamp(C / R, -1.0, 1.0));
  *x0 = wrap_angle(phi - delta);
  *x1 = wrap_angle(phi + delta);
  return true;
}

// The representative of angle x (mod 2 pi) within [lo, hi], if any.
inline bool fit_in_limits(double x, double lo, double hi, double* out) noexcept {
  for (double k : {0.0, -1.0, 1.0, -2.0, 2.0}) {
    const double y = x + k * 2.0 * kPi;
    if (y >= lo && y <= hi) {
      *out = y;
      return true;
    }
  }
  return false;
}

// The pan step's coefficients for a point (or direction) p0 in the pan joint frame and the plane
// offset c: u . Rot(a1, -pan) p0 = c  <=>  A cos(pan) + B sin(pan) = C.
inline void pan_coefficients(const PanTiltGeometry& g, const Vec3& p0, double c, double* A, double* B,
                             double* C) noexcept {
  const double h = g.a1.dot(p0);
  *A = g.u.dot(p0) - h * g.ua1;
  *B = -g.u.dot(g.a1.cross(p0));
  *C = c - h * g.ua1;
}

// The target x (pan link frame, pan undone) in the tilt joint frame.
inline Vec3 in_tilt_joint(const PanTiltHead& h, const Vec3& x) noexcept {
  const Transform& Q = h.joints[kTilt].placement;
  return Q.R.transpose() * (x - Q.p);
}

// Cosine of the gaze angle at (pan, tilt) for a point target (p0 in the pan joint frame) or a
// direction (is_direction): the optical axis against the direction camera -> target.
inline double gaze_cos(const PanTiltHead& h, const Vec3& p0, bool is_direction, double pan, double tilt) noexcept {
  const PanTiltGeometry& g = h.ik;
  const Vec3 x = rotate(g.a1, std::cos(pan), -std::sin(pan), p0);           // pan link frame
  const Vec3 z = is_direction ? Vec3(h.joints[kTilt].placement.R.transpose() * x) : in_tilt_joint(h, x);
  const Vec3 zl = rotate(g.a2, std::cos(tilt), -std::sin(tilt), z);        // tilt link frame
  if (is_direction) return g.dc.dot(zl) / zl.norm();
  const Vec3 d = zl - g.oc;
  const double n = d.norm();
  return n > 1e-12 ? g.dc.dot(d) / n : -1.0;
}

// The closest gaze within the joint box: the best of its four edges, each searched by 17 samples and
// 30 golden-section steps around the best one, and of its interior: at most 20 damped Newton steps
// (finite-difference derivatives, a trust region) from the best starts of a grid and of the valley
// curve (bounded time).
inline PanTiltVector closest_gaze_on_box(const PanTiltHead& h, const Vec3& p0, bool is_direction,
                                         std::uint8_t* limited) noexcept {
  constexpr int kSamples = 17, kGolden = 30;
  const double lo[2] = {h.joints[0].lower, h.joints[1].lower}, hi[2] = {h.joints[0].upper, h.joints[1].upper};
  double best = -2.0;
  PanTiltVector qbest(lo[0], lo[1]);
  std::uint8_t best_mask = 3;
  for (int edge = 0; edge < 4; ++edge) {
    const int free = edge < 2 ? kPan : kTilt;  // edges 0, 1: tilt at lower / upper; 2, 3: pan at lower / upper
    const int fixed = 1 - free;
    const double fv = (edge % 2 == 0) ? lo[fixed] : hi[fixed];
    // Samples at a + i * step, clamped: the last one must be the limit itself, not an ulp past it.
    auto at = [&](int i) noexcept { return clamp(lo[free] + i * (hi[free] - lo[free]) / (kSamples - 1), lo[free], hi[free]); };
    auto f = [&](double x) noexcept {
      return free == kPan ? gaze_cos(h, p0, is_direction, x, fv) : gaze_cos(h, p0, is_direction, fv, x);
    };
    int ib = 0;
    double fb = -3.0;
    for (int i = 0; i < kSamples; ++i) {
      const double v = f(at(i));
      if (v > fb) {
        fb = v;
        ib = i;
      }
    }
    double xl = at(ib > 0 ? ib - 1 : 0), xr = at(ib < kSamples - 1 ? ib + 1 : kSamples - 1);
    double xb = at(ib);
    constexpr double r = 0.6180339887498949;
    double x1 = xr - r * (xr - xl), x2 = xl + r * (xr - xl);
    double f1 = f(x1), f2 = f(x2);
    for (int k = 0; k < kGolden; ++k) {
      if (f1 > f2) {
        xr = x2;
        x2 = x1;
        f2 = f1;
        x1 = xr - r * (xr - xl);
        f1 = f(x1);
      } else {
        xl = x1;
        x1 = x2;
        f1 = f2;
        x2 = xl + r * (xr - xl);
        f2 = f(x2);
      }
    }
    if (f1 > fb) {
      fb = f1;
      xb = x1;
    }
    if (f2 > fb) {
      fb = f2;
      xb = x2;
    }
    if (fb > best) {
      best = fb;
      qbest[free] = xb;
      qbest[fixed] = fv;
      best_mask = static_cast<std::uint8_t>((1u << fixed) | ((xb <= lo[free] || xb >= hi[free]) ? (1u << free) : 0u));
    }
  }
  {  // the interior: damped Newton steps (finite differences) from the best nodes of a grid and of
     // the valley curve (pan, tilt*(pan)): for each pan the tilt that puts the optical line through
     // the target's projection onto the tilt plane, which leaves only the out-of-plane angle.
    constexpr int kGrid = 9, kValley = 32, kStarts = 4, kNewton = 20;
    const double h0 = (hi[0] - lo[0]) / (kGrid - 1), h1 = (hi[1] - lo[1]) / (kGrid - 1);
    double sf[kStarts], sx[kStarts][2] = {};
    for (double& v : sf) v = -3.0;  // below any cosine
    auto offer = [&](int first, int last, double a, double b) noexcept {  // keep the best in [first, last), sorted
      double v = gaze_cos(h, p0, is_direction, a, b), x[2] = {a, b};
      for (int k = first; k < last; ++k)
        if (v > sf[k]) {
          std::swap(v, sf[k]);
          std::swap(x[0], sx[k][0]);
          std::swap(x[1], sx[k][1]);
        }
    };
    for (int i = 0; i < kGrid; ++i)
      for (int j = 0; j < kGrid; ++j)
        offer(0, kStarts / 2, clamp(lo[0] + i * h0, lo[0], hi[0]), clamp(lo[1] + j * h1, lo[1], hi[1]));
    if (!is_direction) {
      const PanTiltGeometry& g = h.ik;
      for (int i = 0; i < kValley; ++i) {
        const double pan = clamp(lo[0] + i * (hi[0] - lo[0]) / (kValley - 1), lo[0], hi[0]);
        const Vec3 z = in_tilt_joint(h, rotate(g.a1, std::cos(pan), -std::sin(pan), p0));
        const Vec3 zp = z - g.a2.dot(z) * g.a2;
        const double disc = g.b * g.b - g.ocp2 + zp.squaredNorm();
        if (!(disc >= 0.0)) continue;
        const Vec3 w = g.ocp + (-g.b + std::sqrt(disc)) * g.dcp;
        offer(kStarts / 2, kStarts, pan, clamp_circular(std::atan2(g.a2.dot(w.cross(zp)), w.dot(zp)), lo[1], hi[1]));
      }
    }
    for (int k = 0; k < kStarts; ++k) {
      if (sf[k] < -2.0) continue;  // no such start
      double x0 = sx[k][0], x1 = sx[k][1], fx = sf[k];
      double radius = 0.5 * std::min(h0, h1);  // trust region [rad]
      for (int it = 0; it < kNewton && radius > 1e-13; ++it) {
        const double e = std::max(1e-7, std::min(1e-4, 0.1 * radius));
        auto F = [&](double a, double b) noexcept { return gaze_cos(h, p0, is_direction, a, b); };
        const double fpp = F(x0 + e, x1), fmm = F(x0 - e, x1), fp2 = F(x0, x1 + e), fm2 = F(x0, x1 - e);
        const double g0 = (fpp - fmm) / (2 * e), g1 = (fp2 - fm2) / (2 * e);
        const double H00 = (fpp - 2 * fx + fmm) / (e * e), H11 = (fp2 - 2 * fx + fm2) / (e * e);
        const double H01 = (F(x0 + e, x1 + e) - F(x0 + e, x1 - e) - F(x0 - e, x1 + e) + F(x0 - e, x1 - e)) / (4 * e * e);
        double d0 = g0, d1 = g1;  // ascent direction: Newton where the Hessian is negative definite
        const double det = H00 * H11 - H01 * H01;
        if (H00 < 0.0 && det > 0.0) {
          d0 = -(H11 * g0 - H01 * g1) / det;
          d1 = -(H00 * g1 - H01 * g0) / det;
        }
        const double n = std::sqrt(d0 * d0 + d1 * d1);
        if (!(n > 1e-10)) break;  // converged: the angle is quadratic there (~1e-20)
        if (n > radius) {
          d0 *= radius / n;
          d1 *= radius / n;
        }
        const double a = clamp(x0 + d0, lo[0], hi[0]), b = clamp(x1 + d1, lo[1], hi[1]);
        const double fa = F(a, b);
        if (fa > fx) {
          x0 = a;
          x1 = b;
          fx = fa;
          radius = std::min(2.0 * radius, std::max(h0, h1));
        } else {
          radius *= 0.25;
        }
      }
      if (fx > best) {
        best = fx;
        qbest << x0, x1;
        best_mask = static_cast<std::uint8_t>(((x0 <= lo[0] || x0 >= hi[0]) ? 1u : 0u) | ((x1 <= lo[1] || x1 >= hi[1]) ? 2u : 0u));
      }
    }
  }
  *limited = best_mask;
  return qbest;
}

inline PanTiltVector rest_posture(const PanTiltHead& h, const PanTiltVector* measured) noexcept {
  PanTiltVector q;
  for (int i = 0; i < kPanTiltJoints; ++i)
    q[i] = clamp(measured ? (*measured)[i] : 0.0, h.joints[i].lower, h.joints[i].upper);
  return q;
}

// Picks, among the exact branches, the one within limits nearest `ref`; false if none is.
inline bool pick_branch(const PanTiltHead& h, const PanTiltBranches& br, const PanTiltVector& ref,
                        PanTiltVector* q, int* branch) noexcept {
  double best = 1e300;
  bool found = false;
  for (int k = 0; k < 2; ++k) {
    if (!br.valid[k]) continue;
    PanTiltVector v;
    if (!fit_in_limits(br.q[k][0], h.joints[0].lower, h.joints[0].upper, &v[0]) ||
        !fit_in_limits(br.q[k][1], h.joints[1].lower, h.joints[1].upper, &v[1]))
      continue;
    const double d = (v - ref).squaredNorm();
    if (d < best) {
      best = d;
      *q = v;
      *branch = k;
      found = true;
    }
  }
  return found;
}

}  // namespace detail

// Both exact solutions for a point target [m, base frame] (limits ignored).
inline PanTiltBranches pan_tilt_branches(const PanTiltHead& h, const Vec3& target) noexcept {
  using namespace detail;
  const PanTiltGeometry& g = h.ik;
  PanTiltBranches out;
  if (!finite3(target)) return out;
  const Vec3 p0 = h.joints[kPan].placement.inverse().apply(target);
  double A, B, C, pans[2];
  pan_coefficients(g, p0, g.kappa, &A, &B, &C);
  if (!cos_sin_equation(A, B, C, &pans[0], &pans[1])) return out;
  for (int k = 0; k < 2; ++k) {
    const Vec3 x = rotate(g.a1, std::cos(pans[k]), -std::sin(pans[k]), p0);
    const Vec3 z = in_tilt_joint(h, x);
    const Vec3 zp = z - g.a2.dot(z) * g.a2;
    const double disc = g.b * g.b - g.ocp2 + zp.squaredNorm();
    if (!(disc >= 0.0)) continue;
    const double s = -g.b + std::sqrt(disc);
    if (!(s > 1e-9)) continue;  // the target is not in front of the camera on this branch
    const Vec3 w = g.ocp + s * g.dcp;  // the ray's point that the tilt takes onto the target
    out.q[k] << pans[k], std::atan2(g.a2.dot(w.cross(zp)), w.dot(zp));
    out.valid[k] = true;
    out.distance[k] = s;
  }
  return out;
}

namespace detail {

// The gaze error [rad] of q for a point (or direction) target, by forward kinematics.
inline double pan_tilt_gaze_error(const PanTiltHead& h, const Vec3& target, bool is_direction,
                                  const PanTiltVector& q) noexcept {
  const Ray r = pan_tilt_gaze_ray(h, q);
  const Vec3 d = is_direction ? target : Vec3(target - r.origin);
  return d.norm() > 1e-12 ? angle_between_small(r.direction, d) : kUndefinedError;
}

inline PanTiltResult finish_pan_tilt(const PanTiltHead& h, const Vec3& target, bool is_direction,
                                     const PanTiltBranches& br, const PanTiltVector* measured) noexcept {
  PanTiltResult r;
  const PanTiltVector ref = rest_posture(h, measured);
  if (pick_branch(h, br, ref, &r.q, &r.branch)) {
    r.status = Status::Ok;
    r.distance = br.distance[r.branch];
  } else if (br.valid[0] || br.valid[1] || is_direction) {
    // A line of the camera through the target exists, but not within the limits (a direction
    // outside the reachable cone also lands here): the closest gaze within them.
    const Vec3 p0 = is_direction ? Vec3(h.joints[kPan].placement.R.transpose() * target)
                                 : h.joints[kPan].placement.inverse().apply(target);
    r.q = closest_gaze_on_box(h, p0, is_direction, &r.limited);
    r.status = Status::GazeUnreachable;
  } else {
    r.q = ref;  // no line of the camera passes through the target: hold the posture
    r.status = Status::TargetTooClose;
  }
  r.gaze_error = pan_tilt_gaze_error(h, target, is_direction, r.q);
  return r;
}

}  // namespace detail

// Look at a point `target` [m, base frame]. `measured` (the encoders) picks the branch nearest to
// it when both are within limits (default: nearest the zero posture) and is held if no line of the
// camera passes through the target or the target is inside the head (head_radius).
namespace detail {
inline PanTiltResult solve_pan_tilt_from(const PanTiltHead& h, const Vec3& target, const PanTiltVector* measured) noexcept {
  if (!detail::finite3(target) || (measured && !measured->allFinite())) {
    PanTiltResult r;
    r.q = detail::rest_posture(h, nullptr);
    r.status = Status::InvalidInput;
    r.gaze_error = kUndefinedError;
    return r;
  }
  if ((target - h.ik.head_center).norm() < h.head_radius) {  // inside the head: hold the posture
    PanTiltResult r;
    r.q = detail::rest_posture(h, measured);
    r.status = Status::TargetTooClose;
    r.gaze_error = detail::pan_tilt_gaze_error(h, target, false, r.q);
    return r;
  }
  return detail::finish_pan_tilt(h, target, false, pan_tilt_branches(h, target), measured);
}
}  // namespace detail

inline PanTiltResult solve_pan_tilt(const PanTiltHead& h, const Vec3& target) noexcept {
  return detail::solve_pan_tilt_from(h, target, nullptr);
}
inline PanTiltResult solve_pan_tilt(const PanTiltHead& h, const Vec3& target, const PanTiltVector& measured) noexcept {
  return detail::solve_pan_tilt_from(h, target, &measured);
}

// Both exact solutions for a direction [base frame, any length > 0] (a target at infinity).
inline PanTiltBranches pan_tilt_direction_branches(const PanTiltHead& h, const Vec3& direction) noexcept {
  using namespace detail;
  const PanTiltGeometry& g = h.ik;
  PanTiltBranches out;
  const double n = direction.norm();
  if (!std::isfinite(n) || !(n > 1e-300)) return out;
  const Vec3 d0 = h.joints[kPan].placement.R.transpose() * (direction / n);
  double A, B, C, pans[2];
  // The optical axis's component along the tilt axis is `along` whatever the tilt (subproblem 2).
  pan_coefficients(g, d0, g.along, &A, &B, &C);
  if (!cos_sin_equation(A, B, C, &pans[0], &pans[1])) return out;
  for (int k = 0; k < 2; ++k) {
    const Vec3 x = rotate(g.a1, std::cos(pans[k]), -std::sin(pans[k]), d0);
    const Vec3 z = h.joints[kTilt].placement.R.transpose() * x;
    double c, s;
    sp1(g.a2, g.dc, z, &c, &s);  // tilt: Rot(a2, tilt) dc = z
    out.q[k] << pans[k], std::atan2(s, c);
    out.valid[k] = true;
  }
  return out;
}

// Point the optical axis along `direction` [base frame] (a target at infinity).
namespace detail {
inline PanTiltResult solve_pan_tilt_direction_from(const PanTiltHead& h, const Vec3& direction,
                                                   const PanTiltVector* measured) noexcept {
  const double n = direction.norm();
  if (!std::isfinite(n) || !(n > 1e-300) || (measured && !measured->allFinite())) {
    PanTiltResult r;
    r.q = detail::rest_posture(h, nullptr);
    r.status = Status::InvalidInput;
    r.gaze_error = kUndefinedError;
    return r;
  }
  return detail::finish_pan_tilt(h, direction / n, true, pan_tilt_direction_branches(h, direction), measured);
}
}  // namespace detail

inline PanTiltResult solve_pan_tilt_direction(const PanTiltHead& h, const Vec3& direction) noexcept {
  return detail::solve_pan_tilt_direction_from(h, direction, nullptr);
}
inline PanTiltResult solve_pan_tilt_direction(const PanTiltHead& h, const Vec3& direction,
                                              const PanTiltVector& measured) noexcept {
  return detail::solve_pan_tilt_direction_from(h, direction, &measured);
}

}  // namespace gazectl
