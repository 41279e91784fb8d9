// gazectl: the algebraic gaze IK of Alshakhs et al. (IEEE Access 2023, Sec. II-B), made exact for
// heads whose neck-pitch axis is offset from the roll/yaw axes (iCub: 9.5 mm).
//
// Neck_IK (eqs. 20-27, Algorithm 1). The face line passes through P = O + r_f * a3, where O is the
// intersection of the neck roll and yaw axes, a3 the yaw axis and r_f the distance from O to the
// face line; the face direction is perpendicular to a3. With a virtual face with no side tilt
// (the eye baseline horizontal), a3, the face direction and the target all lie in one vertical
// plane through O, and the virtual point at r_d = sqrt(|t - O|^2 - r_f^2) along the face gives the
// nod as the angle between the target and the virtual point (the paper's angle-between-vectors
// step); the pitch and roll follow from a3 (two rotations with sequence pitch-roll, unique on the
// upright branch), the yaw from the face direction (eqs. 25-27).
// Where the pitch axis is offset, O itself moves with the pitch, so the paper's construction is
// exact only once O is known: the exact condition is a scalar trigonometric equation in the
// pitch: a trigonometric polynomial of degree 4 (pitch_root), with no closed-form root we use.
// Neck_IK therefore runs the first pass (the paper's construction with O where it sits at zero
// pitch: its residual on iCub reaches 5e-2 rad), then the root of that polynomial next to the
// pass's pitch (no square roots): one step of series reversion to the sixth order, and Halley's
// method after it where the series' predicted error is not below 1e-16 rad (at most 5 steps in
// all; in front of the head the series alone for 92%, one Halley step after it for 8%). At the
// root the construction's linear conditions give the roll as well (Cramer's rule), so when the
// root is converged, well conditioned and on the construction's branch it is the fixed point a
// further pass would reproduce, and pitch and roll are taken from it, without a second pass.
// Else (close to the head, far outside the limits) further closed-form passes run, each placing O
// with the pitch of the previous estimate (the first at the root reached), the later ones taking a
// guarded secant step: at most kDefaultNeckPasses = 6 passes in all (fewer once a pass reproduces
// its pitch to 1e-15 rad), so the time stays bounded. tests/cpp/test_ik.cpp prints
// the residual against the passes: over 30,000 targets on the whole sphere 0.1-3 m from the head
// centre (iCub, within limits) the first pass and the root leave 1.7e-15 rad of face error / side
// tilt (the first pass alone: 5e-2), and the angles agree with those the passes alone converge to
// within 1.6e-15 rad. The residual is reported in every result, never assumed.
//
// Eye_IK (eqs. 12-19). From the neck angles it is given, the eye centre is fixed (the eye axes meet
// there); the target direction expressed in the virtual gaze frame (eye joints at zero) gives the
// two spherical angles directly. Exact, single branch (|pan| < 90 deg).
//
// Everything here is noexcept, allocation-free and bounded in time.
#pragma once

#include "gazectl/kinematics.hpp"

#include <cstdint>

// Forces inlining of the small hot helpers the solve is split into (GCC/Clang), so that the split
// costs nothing against one long function; GAZECTL_FLATTEN inlines every call in an entry point's
// body (the compiler would otherwise stop inlining small helpers, Eigen's included, once the
// function is long), library calls and noinline functions apart.
#if defined(__GNUC__)
#define GAZECTL_HOT_INLINE inline __attribute__((always_inline))
#define GAZECTL_FLATTEN __attribute__((flatten))
#define GAZECTL_LIKELY(x) __builtin_expect(!!(x), 1)
#else
#define GAZECTL_LIKELY(x) (x)
#define GAZECTL_HOT_INLINE inline
#define GAZECTL_FLATTEN
#endif

namespace gazectl {

enum class Status : std::uint8_t {
  Ok = 0,               // gaze on target within limits (and face too, unless the neck was given)
  NeckLimited = 1,      // some neck angle was clamped to its limit; the eyes compensate, gaze still on target
  GazeUnreachable = 2,  // the eyes saturate too: the result is the closest gaze within limits
  TargetTooClose = 3,   // the target is inside the head or inside the r_f radius of the neck
  InvalidInput = 4,     // NaN / inf in the target, the neck angles or the options
};

inline const char* status_name(Status s) noexcept {
  switch (s) {
    case Status::Ok: return "ok";
    case Status::NeckLimited: return "neck_limited";
    case Status::GazeUnreachable: return "gaze_unreachable";
    case Status::TargetTooClose: return "target_too_close";
    case Status::InvalidInput: return "invalid_input";
  }
  return "unknown";
}

// How the neck's redundancy (3 joints, 2 pointing constraints) is resolved.
enum class NeckRule : std::uint8_t {
  NoSideTilt = 0,  // the paper's virtual face: the eye baseline stays horizontal (turn, then nod)
  FixedRoll = 1,   // the neck roll is held at `roll`; pitch and yaw point the face (closed form)
};

constexpr int kDefaultNeckPasses = 6;
constexpr int kMaxNeckPasses = 16;
// A pass whose output pitch differs from its input by no more than this [rad] is a fixed point to
// double precision; the remaining passes would change nothing measurable, so Neck_IK stops there.
constexpr double kNeckPitchConverged = 1e-15;

struct NeckOptions {
  NeckRule rule = NeckRule::NoSideTilt;
  double roll = 0.0;                 // [rad], used by FixedRoll; must lie within the roll limits
  int passes = kDefaultNeckPasses;   // NoSideTilt only: at most this many construction passes, in [1, kMaxNeckPasses]
  // The vertical that "no side tilt" levels the eye baseline against, in the base frame [unit].
  // Zero (the default): the model's `up`, i.e. level with respect to the head's base (the torso).
  // Pass the measured gravity direction (opposite) to level with respect to gravity instead.
  Vec3 up = Vec3::Zero();
};

namespace detail {
// The vertical a solve levels against: opt.up if set (normalised), else the model's. False if
// opt.up is not finite.
inline bool level_up(const HeadModel& m, const NeckOptions& opt, Vec3* up) noexcept {
  if (opt.up.squaredNorm() <= 1e-24) {  // none given (the default): the model's, with no square root
    *up = m.up;
    return true;
  }
  const double n = opt.up.norm();
  if (!std::isfinite(n)) return false;
  *up = n > 1e-12 ? Vec3(opt.up / n) : m.up;
  return true;
}
}  // namespace detail

struct NeckSolution {
  NeckVector q = NeckVector::Zero();  // [rad], always within limits
  Status status = Status::Ok;         // Ok, NeckLimited, TargetTooClose or InvalidInput
  std::uint8_t limited = 0;           // bit i set: joint i was clamped
};

struct EyeSolution {
  EyeVector q = EyeVector::Zero();    // [rad] tilt, pan, always within limits
  Status status = Status::Ok;         // Ok, GazeUnreachable, TargetTooClose or InvalidInput
  std::uint8_t limited = 0;           // bit 3 / 4 set: tilt / pan clamped
  double gaze_error = 0.0;            // [rad] angle between the optical axis and the target direction
};

struct GazeResult {
  JointVector q = JointVector::Zero();  // [rad] neck pitch, roll, yaw, eye tilt, eye pan; within limits
  Status status = Status::Ok;
  std::uint8_t limited = 0;             // bit i set: joint i was clamped
  double gaze_error = 0.0;              // [rad] optical axis vs target direction (eye on the neck it was solved from)
  double face_error = 0.0;              // [rad] face direction vs the direction from the head centre to the target
  double side_tilt = 0.0;               // [rad] angle of the eye baseline out of the horizontal
};

// The error reported when it is undefined (invalid input, target at the eye centre): the worst case.
constexpr double kUndefinedError = kPi;

namespace detail {

inline bool finite3(const Vec3& v) noexcept {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

// Rotation about unit w taking p to c (both projected onto the plane normal to w), as (cos, sin).
inline void sp1(const Vec3& w, const Vec3& p, const Vec3& c, double* co, double* si) noexcept {
  const Vec3 pp = p - w.dot(p) * w;
  const Vec3 cp = c - w.dot(c) * w;
  const double x = pp.dot(cp);
  const double y = w.dot(pp.cross(cp));
  const double r = std::sqrt(x * x + y * y);
  if (r < 1e-300) {
    *co = 1.0;
    *si = 0.0;
  } else {
    *co = x / r;
    *si = y / r;
  }
}

inline double clamp(double x, double lo, double hi) noexcept { return x < lo ? lo : (x > hi ? hi : x); }

// cos and sin of angle = atan2(y, x) from (x, y) itself: (x, y) / |(x, y)|, without the library
// calls (cos(atan2(y, x)) = x / hypot(x, y)); the same to rounding as std::cos/std::sin of the
// returned angle. For |(x, y)| within 1e-8 of 1 (relative, in the square) one Newton step for
// 1 / sqrt(n2), 1.5 - n2 / 2 (error 3/8 (n2 - 1)^2 < 4e-17), needs no square root; else x and y are
// divided by sqrt(n2); a square of (x, y) outside [1e-200, 1e200] (or 0: atan2's (0, 0)) falls back
// to the library calls on the angle.
GAZECTL_HOT_INLINE void cos_sin_of_atan2(double x, double y, double angle, double* c, double* s) noexcept {
  const double n2 = x * x + y * y;
  // (the common cases first and marked likely: GCC otherwise lays the square root out of line, as a
  // library call)
  if (GAZECTL_LIKELY(n2 >= 1e-200 && n2 <= 1e200)) {
    if (std::abs(n2 - 1.0) <= 1e-8) {
      const double r = 1.5 - 0.5 * n2;
      *c = x * r;
      *s = y * r;
    } else {
      const double h = std::sqrt(n2);
      *c = x / h;
      *s = y / h;
    }
  } else {
    *c = std::cos(angle);
    *s = std::sin(angle);
  }
}

// The point of [lo, hi] nearest to angle x on the circle.
inline double clamp_circular(double x, double lo, double hi) noexcept {
  if (x >= lo && x <= hi) return x;
  const double dlo = std::abs(wrap_angle(x - lo));
  const double dhi = std::abs(wrap_angle(x - hi));
  return dlo <= dhi ? lo : hi;
}

inline double limit_violation(double x, double lo, double hi) noexcept {
  return x < lo ? lo - x : (x > hi ? x - hi : 0.0);
}

// atan(z) for |z| <= 1/8: the odd Taylor series through z^17 is exact to rounding (the first
// dropped term, z^19 / 19, is below 2^-57 relative); for |z| <= 1e-4 (an exact solve's residual)
// z - z^3 / 3 already is (the next term, z^5 / 5, is below 2e-17 relative).
inline double atan_small(double z) noexcept {
  const double z2 = z * z;
  if (std::abs(z) <= 1e-4) return z - z * z2 * (1.0 / 3);
  double p = 1.0 / 17;
  p = 1.0 / 15 - z2 * p;
  p = 1.0 / 13 - z2 * p;
  p = 1.0 / 11 - z2 * p;
  p = 1.0 / 9 - z2 * p;
  p = 1.0 / 7 - z2 * p;
  p = 1.0 / 5 - z2 * p;
  p = 1.0 / 3 - z2 * p;
  return z - z * z2 * p;
}

// atan2(y, x) for the residual errors (near 0 when a solve is exact) and the Neck_IK step size,
// never for a returned angle: atan_small(y / x) for |y| <= x / 8, about 25 instructions instead of
// ~140 for glibc's atan2; everything else goes to std::atan2.
inline double atan2_small(double y, double x) noexcept {
  if (x > 0.0 && std::abs(y) <= 0.125 * x) return atan_small(y / x);
  return std::atan2(y, x);
}

// angle_between (types.hpp) with the small-angle fast path above; |a x b| / (a . b) as
// sqrt(|a x b|^2) * (1 / (a . b)), the square root beside the division instead of before it.
inline double angle_between_small(const Vec3& a, const Vec3& b) noexcept {
  const double s2 = a.cross(b).squaredNorm(), d = a.dot(b);
  // (d above 1e-300 so that 1 / d stays finite; below, std::atan2 takes any pair)
  if (d > 1e-300 && s2 <= (1.0 / 64) * (d * d)) return atan_small(std::sqrt(s2) * (1.0 / d));
  return std::atan2(std::sqrt(s2), d);
}

// asin(s), |s| <= 1, as atan2(s, sqrt(1 - s^2)) with the fast path: the side tilt is a residual.
// For |s| <= 1e-4, s + s^3 / 6 is exact to rounding (the next term, 3 s^5 / 40, is below 1e-17
// relative), without the square root and the division.
inline double asin_small(double s) noexcept {
  if (std::abs(s) <= 1e-4) return s + s * s * s * (1.0 / 6);
  return atan2_small(s, std::sqrt((1.0 - s) * (1.0 + s)));
}

// Yaw that turns the face toward `v` given the pitch and roll (as cos, sin): eqs. 25-27. `v` is the
// target seen from O (the roll/yaw intersection, placed by the pitch), or, for a target at
// infinity, its direction: only v's direction matters.
// The yaw's subproblem 1 with v already turned back by the pitch (in the pitch link's frame): the
// yaw is atan2(*y, *x) (0 if both are zero: undefined).
GAZECTL_HOT_INLINE void face_yaw_pitched(const IkGeometry& g, const Vec3& v_pitch, double c2, double s2, double* x,
                                         double* y) noexcept {
  // v taken back to the zero pose, where the yaw axis is w3. (The paper takes it from P = O + h a3;
  // a3 maps to w3 here, which the projection normal to w3 below removes.)
  const Vec3 v = rotate(g.w2, c2, -s2, v_pitch);
  // Subproblem 1 about w3 taking face0 to v: cos/sin components against the projected face0.
  *x = g.face_p.dot(v);
  *y = g.face_q.dot(v);
}
inline double face_yaw(const HeadModel& m, const Vec3& v_base, double c1, double s1, double c2, double s2) noexcept {
  double x, y;
  face_yaw_pitched(m.ik, rotate(m.ik.w1, c1, -s1, v_base), c2, s2, &x, &y);
  if (x * x + y * y == 0.0) return 0.0;  // undefined: no yaw (sp1's guard)
  return std::atan2(y, x);
}

// The roll/yaw intersection O at the pitch (c1, s1).
inline Vec3 neck_pivot(const IkGeometry& g, double c1, double s1) noexcept { return g.Oa + c1 * g.Ob + s1 * g.Oc; }

// The yaw axis for a target at infinity along the unit direction d, no side tilt: the limit of
// neck_pass's a3 = (h w + rd mv / |mv|) / |w| as |w| -> infinity, i.e. "up" made normal to d. Straight
// up or down (no vertical plane through d): the face's zero-pose direction made normal to d, so the
// head nods the face onto d.
inline Vec3 yaw_axis_of_direction(const IkGeometry& g, const Vec3& up, const Vec3& d) noexcept {
  Vec3 mv = up - up.dot(d) * d;
  double n2 = mv.squaredNorm(), sign = g.upright;
  if (n2 < 1e-18) {
    mv = g.face0 - g.face0.dot(d) * d;
    n2 = mv.squaredNorm();
    sign = 1.0;
  }
  return (sign / std::sqrt(n2)) * mv;
}

// A target at infinity: beyond this distance from the base origin [m] (or for an explicit
// direction) the solve works with the target's direction. Beyond 1e18 m a head under 1 m subtends
// less than 1e-18 rad, below the rounding of an angle, so the point and the direction solve agree
// to double precision; the squares of the coordinates (which overflow from 1e154 m) are never formed.
constexpr double kFarTarget = 1e18;

// The aim of a solve: a point [m] or, if `direction`, a unit direction (base frame).
struct Aim {
  Vec3 v = Vec3::Zero();
  bool direction = false;
  bool valid = true;  // false: non-finite, or a zero direction
};

// The aim of a point target (a direction beyond kFarTarget) or of a direction (normalised without
// forming squares of huge components).
GAZECTL_HOT_INLINE Aim make_aim(const Vec3& p, bool direction) noexcept {
  Aim a;
  const double big = std::max(std::abs(p.x()), std::max(std::abs(p.y()), std::abs(p.z())));
  if (!direction && big <= kFarTarget) {  // the common case (false for NaN: handled below)
    a.v = p;
    return a;
  }
  if (!finite3(p) || !(big > 0.0)) {
    a.valid = false;
    return a;
  }
  a.direction = true;
  a.v = p / big;
  a.v.normalize();
  return a;
}

// Pitch-roll decomposition of the yaw axis a3 (subproblem 2, upright branch): mid = exp(w2 q2) w3,
// and the pitch (as cos, sin) taking mid to a3. Leaves (c1, s1) unchanged if a3 is degenerate.
// pitch_roll_split_d takes a3 as its dot products with w1, w2 and n12, all the split reads of it.
GAZECTL_HOT_INLINE void pitch_roll_split_d(const IkGeometry& g, double d1, double d2, double d3, double* c1, double* s1,
                                           Vec3* mid) noexcept {
  const double alpha = (g.w12 * g.w23 - d1) * g.sp2_inv_den;
  const double beta = (g.w12 * d1 - g.w23) * g.sp2_inv_den;
  const double g2p = (1.0 - alpha * alpha - beta * beta - 2.0 * alpha * beta * g.w12) * g.inv_n12_sq;
  const double g2 = g2p > 0.0 ? g2p : 0.0;
  const double gamma = g.sp2_sign * std::sqrt(g2);
  *mid = alpha * g.w1 + beta * g.w2 + gamma * g.n12;
  // Pitch: the rotation about w1 taking mid to a3, i.e. x = mid_p . a3_p, y = w1 . (mid_p x a3_p)
  // with _p the projections normal to w1. Expanded in the (w1, w2, n12) basis of mid (n12 = w1 x w2,
  // w1 x n12 = w12 w1 - w2) both reduce to the dot products above.
  const double e = d2 - g.w12 * d1;
  const double x = beta * e + gamma * d3, y = beta * d3 - gamma * e;
  // |(x, y)|^2 by Lagrange's identity, (beta^2 + gamma^2) (e^2 + d3^2): available before gamma's
  // square root, so the normalisation overlaps it instead of following it.
  const double r2 = (beta * beta + g2) * (e * e + d3 * d3);
  if (r2 > 1e-300) {  // (1 / r2 finite; r2 ~ 1 for a unit a3 unless it is degenerate)
    const double inv_r = std::sqrt(r2) * (1.0 / r2);  // 1 / sqrt(r2): the square root beside the division
    *c1 = x * inv_r;
    *s1 = y * inv_r;
  }
}
GAZECTL_HOT_INLINE void pitch_roll_split(const IkGeometry& g, const Vec3& a3, double* c1, double* s1, Vec3* mid) noexcept {
  pitch_roll_split_d(g, g.w1.dot(a3), g.w2.dot(a3), g.n12.dot(a3), c1, s1, mid);
}

// One closed-form pass of the virtual-point construction (eqs. 20-21, Algorithm 1) with the
// roll/yaw intersection O placed where the pitch (c1, s1) puts it. Updates (c1, s1) and returns the
// intermediate direction of the pitch-roll decomposition in `mid`. False if the target lies inside
// the r_f radius.
inline bool neck_pass(const HeadModel& m, const Vec3& up, const Vec3& target, double* c1, double* s1, Vec3* a3_io,
                      Vec3* mid) noexcept {
  const IkGeometry& g = m.ik;
  const double h = g.h;
  const Vec3 w = target - neck_pivot(g, *c1, *s1);  // from O, placed by the pitch
  const double L2 = w.squaredNorm();
  if (!(L2 > h * h * (1.0 + 1e-12)) || L2 < 1e-18) return false;
  // "Up" within the vertical plane through O and the target; the face has no side tilt there:
  // mv = up - (up . w) w / L2, taken here as L2 * mv so that no square root is needed before it.
  // Each pass is a chain of square roots and divisions (it is latency-bound); the |w| and |mv|
  // normalisations below are independent, so they overlap instead of following one another.
  const double uw = up.dot(w);
  // |mv|^2 = L2 B with B = L2 |up|^2 - uw^2 (L2 sin^2 of the angle of w from up).
  const double B = L2 * up.squaredNorm() - uw * uw;
  // The fast form needs L2 B ~ L2^2 finite: any target closer than 1e50 m.
  if (GAZECTL_LIKELY(L2 < 1e100 && B >= 1e-18 * L2)) {
    const Vec3 mv = L2 * up - uw * w;
    // a3 = (h wh + rd mv / |mv|) / L = kw w + rho mv: the yaw axis, perpendicular to the face (eq. 21),
    // rho = rd / (L2 sqrt(B)) = sqrt(rd^2 B) / (L2 B): the square root and the division side by side.
    const double kw = h / L2, rho = g.upright * std::sqrt((L2 - h * h) * B) * (1.0 / (L2 * B));
    // The split's dot products of a3 from those of w and mv, which need not wait for rho.
    const double d1 = kw * g.w1.dot(w) + rho * g.w1.dot(mv), d2 = kw * g.w2.dot(w) + rho * g.w2.dot(mv);
    const double d3 = kw * g.n12.dot(w) + rho * g.n12.dot(mv);
    *a3_io = kw * w + rho * mv;
    pitch_roll_split_d(g, d1, d2, d3, c1, s1, mid);
    return true;
  }
  // The same with unit vectors (no overflow), and the vertical case.
  const Vec3 wh = w / std::sqrt(L2);
  Vec3 mv = up - up.dot(wh) * wh;
  double n2 = mv.squaredNorm();
  double sign = g.upright;
  if (n2 < 1e-18) {  // target straight above or below O: keep the yaw axis's previous lean
    mv = *a3_io - a3_io->dot(wh) * wh;
    n2 = mv.squaredNorm();
    if (n2 < 1e-24) {
      mv = g.face0 - g.face0.dot(wh) * wh;
      n2 = mv.squaredNorm();
    }
    sign = 1.0;
  }
  const double rd = std::sqrt(L2 - h * h);  // eq. 20: the virtual point's distance
  *a3_io = (h * wh + (sign * rd / std::sqrt(n2)) * mv) / std::sqrt(L2);
  pitch_roll_split(g, *a3_io, c1, s1, mid);
  return true;
}

// The pitch's fixed-point condition as one scalar equation. In the pitch link's frame (the target
// and "up" turned back by the pitch phi about the pitch axis), O sits still at O0 and the yaw axis
// is a3' = exp(w2 q2) w3, a circle a3' = (w2.w3) w2 + cos(q2) p + sin(q2) q (p = w3 - (w2.w3) w2,
// q = w2 x p). With u = t' - O0 and n = u x up' (the normal of the vertical plane through O and the
// target), the construction's two conditions are linear in (cos q2, sin q2):
//   u . a3' = h (the target on the face line),  n . a3' = 0 (a3 in that vertical plane),
// i.e. A1 c2 + B1 s2 = C1, A2 c2 + B2 s2 = C2, whose coefficients are each affine in (cos phi,
// sin phi) (a rotation preserves cross products). By Cramer's rule (c2, s2) = (X, Y) / D with
// X = C1 B2 - C2 B1, Y = A1 C2 - A2 C1, D = A1 B2 - A2 B1, and c2^2 + s2^2 = 1 leaves
//   P(phi) = X^2 + Y^2 - D^2 = 0,
// a trigonometric polynomial of degree 4 in phi whose root next to the estimate is the pitch the
// passes converge to; at that root the roll is atan2(Y, X) (signs by D's). pitch_root finds it from
// the estimate (the first pass's output) in t = tan(delta / 2) about it, where P times (1 + t^2)^4
// is a polynomial of degree 8, p0 + p1 t + ... + p8 t^8, whose coefficients are its derivatives at
// the estimate: one step of series reversion (the root as a power series in p0 / p1) to the sixth
// order, and Halley's method from there where that step's error is not known to be below rounding.
struct PitchRoot {
  double c = 1.0, s = 0.0;           // the pitch at the root (cos, sin)
  double X = 0.0, Y = 0.0, D = 0.0;  // the roll there: (cos q2, sin q2) = (X, Y) / D
  double rows = 0.0;                 // (A1^2 + B1^2) (A2^2 + B2^2) there: D^2 / rows is the system's conditioning
  Vec3 u = Vec3::Zero();             // the target seen from O, in the pitch link's frame
  Vec3 up = Vec3::Zero();            // "up" in the pitch link's frame
  int steps = 0;                     // steps taken (the series step counts as one)
  bool converged = false;            // the error left by the last step is predicted below kPitchRootDone
};
// At most this many steps: the series step and Halley's after it (1 or 2 in practice: the first pass
// leaves < 1e-2 rad in front of the head).
constexpr int kPitchRootSteps = 5;
// Done once the error a step leaves is predicted below this [rad] (under half a rounding unit of a
// pitch near 1 rad): for the series step from its first omitted term, for a Halley step of size s
// as |K| s^3 (K the cubic rate of Halley's method there).
constexpr double kPitchRootDone = 1e-16;
// The series step is taken while |e p2 / p1| (e = -p0 / p1: the ratio its terms shrink by, about)
// stays below this; beyond, Halley's method starts from the estimate itself.
constexpr double kPitchSeriesReach = 0.25;

// f0 + fc cos(phi) + fs sin(phi) about phi0 (cos c, sin s) as a quadratic in t = tan(delta / 2),
// delta = phi - phi0: (1 + t^2) f(phi0 + delta) = q0 + q1 t + q2 t^2 (cos delta = (1 - t^2) / (1 + t^2),
// sin delta = 2t / (1 + t^2)).
struct Quadratic {
  double q0, q1, q2;
};
GAZECTL_HOT_INLINE Quadratic trig_about(const double* f, double c, double s) noexcept {
  const double a = f[1] * c + f[2] * s, ap = f[2] * c - f[1] * s;  // the cos delta and sin delta terms
  return Quadratic{f[0] + a, 2.0 * ap, f[0] - a};
}
// A quartic k0 + k1 t + ... + k4 t^4: here (1 + t^2)^2 times X, Y or D. The scale (1 + t^2)^2 > 0 is
// common to the three, so it changes neither the root of P nor the roll (X, Y) / D.
struct Quartic {
  double k0, k1, k2, k3, k4;
};
// a b - c d, of quadratics.
GAZECTL_HOT_INLINE Quartic quadratic_det(const Quadratic& a, const Quadratic& b, const Quadratic& c,
                                         const Quadratic& d) noexcept {
  return Quartic{a.q0 * b.q0 - c.q0 * d.q0, (a.q0 * b.q1 + a.q1 * b.q0) - (c.q0 * d.q1 + c.q1 * d.q0),
                 (a.q0 * b.q2 + a.q1 * b.q1 + a.q2 * b.q0) - (c.q0 * d.q2 + c.q1 * d.q1 + c.q2 * d.q0),
                 (a.q1 * b.q2 + a.q2 * b.q1) - (c.q1 * d.q2 + c.q2 * d.q1), a.q2 * b.q2 - c.q2 * d.q2};
}
// Value and first three derivatives in t.
struct Jet3 {
  double v, d1, d2, d3;
};
GAZECTL_HOT_INLINE Jet3 quartic_jet(const Quartic& q, double t) noexcept {
  return Jet3{q.k0 + t * (q.k1 + t * (q.k2 + t * (q.k3 + t * q.k4))), q.k1 + t * (2.0 * q.k2 + t * (3.0 * q.k3 + 4.0 * t * q.k4)),
              2.0 * q.k2 + t * (6.0 * q.k3 + 12.0 * t * q.k4), 6.0 * q.k3 + 24.0 * t * q.k4};
}
// The quartic at t by Estrin's scheme (a shorter chain of operations than Horner's).
GAZECTL_HOT_INLINE double quartic_at(const Quartic& q, double t) noexcept {
  const double t2 = t * t;
  return (q.k0 + t * q.k1) + t2 * ((q.k2 + t * q.k3) + t2 * q.k4);
}

// One step of series reversion for the root of p0 + p1 t + ... + p7 t^7 + O(t^8) next to t = 0
// (Lagrange inversion): with e = -p0 / p1 and r_k = p_k / p1, the root is
// t = e + c2 e^2 + ... + c6 e^6 + c7 e^7 + O(e^8), the c_k polynomials in the r_k (the classical
// reversion coefficients, e.g. Abramowitz & Stegun 3.6.25). Returns t to e^6 and sets *err to
// |c7 e^7|, the first omitted term: the step's error while the terms shrink fast, i.e. while
// |e r2| (about the ratio between them) is well below 1; *reach to |e r2|. tests/cpp/test_ik.cpp
// checks it against Newton's method in long double on random polynomials.
GAZECTL_HOT_INLINE double reversion_step(const double* p, double* err, double* reach) noexcept {
  const double i1 = 1.0 / p[1], e = -p[0] * i1;
  const double r2 = p[2] * i1, r3 = p[3] * i1, r4 = p[4] * i1, r5 = p[5] * i1, r6 = p[6] * i1, r7 = p[7] * i1;
  const double r22 = r2 * r2;
  const double c2 = -r2, c3 = 2.0 * r22 - r3, c4 = r2 * (5.0 * r3 - 5.0 * r22) - r4;
  const double c5 = r22 * (14.0 * r22 - 21.0 * r3) + 6.0 * r2 * r4 + 3.0 * r3 * r3 - r5;
  const double c6 = r22 * (r2 * (84.0 * r3 - 42.0 * r22) - 28.0 * r4) - 28.0 * r2 * r3 * r3 + 7.0 * (r2 * r5 + r3 * r4) - r6;
  const double c7 = r22 * (r22 * (132.0 * r22 - 330.0 * r3) + 120.0 * r2 * r4 + 180.0 * r3 * r3 - 36.0 * r5) -
                    72.0 * r2 * r3 * r4 + 8.0 * (r2 * r6 + r3 * r5) - 12.0 * r3 * r3 * r3 + 4.0 * r4 * r4 - r7;
  const double e2 = e * e, e3 = e2 * e, e5 = e3 * e2, e7 = e5 * e2;
  *err = std::abs(c7 * e7);
  *reach = std::abs(e * r2);
  // Estrin's scheme: a shorter chain of dependent operations than Horner's (the solve waits on it).
  return (e + e2 * c2) + (e3 * (c3 + e * c4) + e5 * (c5 + e * c6));
}

// The root of P next to the estimate (c, s). Stops early once converged; `converged` false if a
// step is not finite, does not shrink (by half) or exceeds 0.2 rad, or the steps run out (the
// root is then left at the last good point: still a better estimate than (c, s)).
// The coefficients are the geometry's linear functions of the target (pitch_table), so they cost
// 18 dot products; about the estimate they become quadratics in t = tan(delta / 2), and X, Y and D
// quartics in t (2x2 determinants of those), so (1 + t^2)^4 P(t) = X~^2 + Y~^2 - D~^2 is a
// polynomial whose coefficients (its derivatives at the estimate) are sums of products of theirs.
// One step of series reversion from the estimate (reversion_step) is the root to rounding for 92%
// of bench_ik-like targets (test_ik; the first pass leaves them < 2.3e-3 rad off); where its error is not
// known to be that small, Halley's method runs from there (or from the estimate, if the series does
// not reach), its steps moving t by addition (no rotation of (cos, sin) to renormalise), its
// derivatives by Horner's rule.
GAZECTL_HOT_INLINE PitchRoot pitch_root(const IkGeometry& g, const Vec3& up, const Vec3& target, double c,
                                        double s) noexcept {
  // Coefficients [constant, cos, sin] of A1 = u.p, B1 = u.q, C1 = h - w23 u.w2, A2 = n.p, B2 = n.q,
  // C2 = -w23 n.w2 (see pitch_table).
  double F[6][3];
  const bool tabled = up == g.pitch_up;
  if (tabled) {
    for (int f = 0; f < 6; ++f)
      for (int j = 0; j < 3; ++j) F[f][j] = g.pitch_rows[f][j].dot(target) + g.pitch_off[f][j];
  } else {  // the rows of u . k from the table, those of n . k for this vertical: e . ((target - c1) x up) + up . ed
    // (the u . k loop spelled in both branches: sharing it measured ~1 % slower in the common case)
    for (int f = 0; f < 3; ++f)
      for (int j = 0; j < 3; ++j) F[f][j] = g.pitch_rows[f][j].dot(target) + g.pitch_off[f][j];
    const Vec3 M = (target - g.c1).cross(up);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) F[3 + i][j] = g.pitch_e[i][j].dot(M) + up.dot(g.pitch_ed[i][j]);
  }
  const double *A1 = F[0], *B1 = F[1], *C1 = F[2], *A2 = F[3], *B2 = F[4], *C2 = F[5];
  // About the estimate, in t: X = C1 B2 - C2 B1, Y = A1 C2 - A2 C1, D = A1 B2 - A2 B1.
  const Quadratic a1t = trig_about(A1, c, s), b1t = trig_about(B1, c, s), c1t = trig_about(C1, c, s);
  const Quadratic a2t = trig_about(A2, c, s), b2t = trig_about(B2, c, s), c2t = trig_about(C2, c, s);
  const Quartic Xq = quadratic_det(c1t, b2t, c2t, b1t), Yq = quadratic_det(a1t, c2t, a2t, c1t);
  const Quartic Dq = quadratic_det(a1t, b2t, a2t, b1t);
  PitchRoot r;
  // P~ = X~^2 + Y~^2 - D~^2 = p0 + p1 t + ... + p8 t^8: its coefficients to t^7 from the quartics'
  // (xyd(i, j) = x_i x_j + y_i y_j - d_i d_j of their coefficients i and j).
  const auto xyd = [&](double Quartic::*i, double Quartic::*j) { return Xq.*i * Xq.*j + Yq.*i * Yq.*j - Dq.*i * Dq.*j; };
  const auto k0 = &Quartic::k0, k1 = &Quartic::k1, k2 = &Quartic::k2, k3 = &Quartic::k3, k4 = &Quartic::k4;
  const double p0 = xyd(k0, k0), p1 = 2.0 * xyd(k0, k1), p2 = xyd(k1, k1) + 2.0 * xyd(k0, k2);
  const double p3 = 2.0 * (xyd(k0, k3) + xyd(k1, k2)), p4 = 2.0 * (xyd(k0, k4) + xyd(k1, k3)) + xyd(k2, k2);
  const double p5 = 2.0 * (xyd(k1, k4) + xyd(k2, k3)), p6 = 2.0 * xyd(k2, k4) + xyd(k3, k3), p7 = 2.0 * xyd(k3, k4);
  const double p[8] = {p0, p1, p2, p3, p4, p5, p6, p7};
  double err, reach;
  double t = reversion_step(p, &err, &reach);
  // (a step in t of 0.1 turns the pitch by 2 atan(0.1) = 0.2 rad)
  if (std::isfinite(t) && reach < kPitchSeriesReach && std::abs(t) <= 0.1) {
    r.steps = 1;
    // The pitch moves by 2 dt / (1 + t^2) <= 2 dt, so err < kPitchRootDone / 2 would do; the factor 2
    // more is for the prediction itself (the omitted terms beyond the first; test_ik measures them).
    r.converged = err < 0.25 * kPitchRootDone;
  } else {
    t = 0.0;
  }
  // Else Halley's method from there: the root of the osculating hyperbola, error e' = K e^3 + O(e^4),
  // K = (P2 / 2 P1)^2 - P3 / (6 P1) (P_k the derivatives of P~ at t).
  for (double last = 1e300; !r.converged && r.steps < kPitchRootSteps;) {
    const Jet3 X = quartic_jet(Xq, t), Y = quartic_jet(Yq, t), D = quartic_jet(Dq, t);
    const double P0 = X.v * X.v + Y.v * Y.v - D.v * D.v;
    const double P1 = 2.0 * (X.v * X.d1 + Y.v * Y.d1 - D.v * D.d1);
    const double P2 = 2.0 * (X.d1 * X.d1 + X.v * X.d2 + Y.d1 * Y.d1 + Y.v * Y.d2 - D.d1 * D.d1 - D.v * D.d2);
    const double P3 = 2.0 * (3.0 * (X.d1 * X.d2 + Y.d1 * Y.d2 - D.d1 * D.d2) + X.v * X.d3 + Y.v * Y.d3 - D.v * D.d3);
    const double step = -P0 * P1 / (P1 * P1 - 0.5 * P0 * P2);
    if (!std::isfinite(step) || !(std::abs(step) < 0.5 * last) || std::abs(step) > 0.1) break;
    t += step;
    last = std::abs(step);
    ++r.steps;
    // |K| step^3 < kPitchRootDone / 2, with 12 P1^2 K = 3 P2^2 - 2 P1 P3.
    r.converged = std::abs(3.0 * P2 * P2 - 2.0 * P1 * P3) * (last * last * last) < (6.0 * kPitchRootDone) * (P1 * P1);
  }
  r.X = quartic_at(Xq, t);
  r.Y = quartic_at(Yq, t);
  r.D = quartic_at(Dq, t);
  // The pitch at t, exactly on the unit circle (to rounding), and X, Y, D without the (1 + t^2)^2.
  const double t2 = t * t, inv = 1.0 / (1.0 + t2), inv2 = inv * inv;
  r.c = (c * (1.0 - t2) - 2.0 * s * t) * inv;
  r.s = (s * (1.0 - t2) + 2.0 * c * t) * inv;
  r.X *= inv2;
  r.Y *= inv2;
  r.D *= inv2;
  const double cp = r.c, sp = r.s;
  const double a1 = A1[0] + cp * A1[1] + sp * A1[2], b1 = B1[0] + cp * B1[1] + sp * B1[2];
  const double a2 = A2[0] + cp * A2[1] + sp * A2[2], b2 = B2[0] + cp * B2[1] + sp * B2[2];
  r.rows = (a1 * a1 + b1 * b1) * (a2 * a2 + b2 * b2);
  // The target seen from O and "up", turned back by the pitch: R(-phi) y = y_par + cos y_perp - sin (w1 x y).
  const Vec3& w1 = g.w1;
  const Vec3 T = target - g.c1;
  const double tw = w1.dot(T);
  r.u = (tw * w1 + (g.c1 - g.O0)) + cp * (T - tw * w1) - sp * w1.cross(T);
  if (tabled)
    r.up = g.up_par + cp * g.up_perp - sp * g.up_cross;
  else
    r.up = rotate(w1, cp, -sp, up);
  return r;
}

// What the no-side-tilt Neck_IK makes of the pitch root.
enum class RootUse : std::uint8_t {
  FixedPoint,  // the root is the construction's fixed point: pitch and roll from it, no further pass
  Start,       // not known to be (or on the other branch): the next pass places O at it
  Ignore,      // no step taken: the passes go on from the first one's output
};

// FixedPoint if the root is converged, well conditioned and on the branch the construction takes
// (its yaw axis leaning with "up" in the vertical plane, and its pitch-roll split on the upright
// branch), with the target outside the r_f radius and not straight above O (the cases neck_pass
// treats apart). The roll there is (cos, sin) = (X, Y) / D; the branch tests only need signs, so
// they use the yaw axis scaled by |D| and no division.
GAZECTL_HOT_INLINE RootUse pitch_root_use(const IkGeometry& g, const PitchRoot& r) noexcept {
  if (r.steps == 0) return RootUse::Ignore;
  if (!r.converged || !(r.D * r.D >= 1e-6 * r.rows)) return RootUse::Start;
  const double L2 = r.u.squaredNorm(), uu = r.up.dot(r.u), h = g.h;
  if (!(L2 > h * h * (1.0 + 1e-12)) || L2 < 1e-18 || !(L2 - uu * uu >= 1e-18 * L2)) return RootUse::Start;
  const double sD = r.D < 0.0 ? -1.0 : 1.0;
  // |D| times the yaw axis in the pitch link's frame, w23 w2 + cos(q2) p + sin(q2) q.
  const Vec3 a3 = sD * ((g.w23 * r.D) * g.w2 + r.X * g.roll_p + r.Y * g.roll_q);
  // a3 . (L2 up - (up . u) u): the side of the target line a3 leans to, against the construction's.
  if (!(g.upright * (L2 * r.up.dot(a3) - h * uu * std::abs(r.D)) > 0.0) || !(g.sp2_sign * g.n12.dot(a3) > 0.0))
    return RootUse::Start;
  return RootUse::FixedPoint;
}

}  // namespace detail

namespace detail {

// Roll held at opt.roll: (t - O(q1)) . a3(q1) = r_f, i.e. A cos q1 + B sin q1 = C; for a direction d
// (the limit of t = R d, divided by R): d . a3(q1) = 0. False if no pitch solves it (a point inside
// the r_f radius); for a direction the pitch that comes closest is returned instead, with *exact false.
inline bool fixed_roll_pitch(const HeadModel& m, const Aim& aim, double roll, double* q1, bool* exact) noexcept {
  const IkGeometry& g = m.ik;
  const Vec3 b = rotate(g.w2, std::cos(roll), std::sin(roll), g.w3);
  const Vec3 bpar = g.w1.dot(b) * g.w1;
  const Vec3 bperp = b - bpar;
  const Vec3 tp = aim.direction ? aim.v : Vec3(aim.v - g.c1);
  const double A = tp.dot(bperp);
  const double B = tp.dot(g.w1.cross(bperp));
  const double C = (aim.direction ? 0.0 : g.h + (g.O0 - g.c1).dot(b)) - tp.dot(bpar);
  const double R = std::sqrt(A * A + B * B);
  *exact = R > 1e-12 && std::abs(C) < R;
  if (!*exact && !aim.direction) return false;
  const double phi = std::atan2(B, A), delta = std::acos(R > 1e-12 ? clamp(C / R, -1.0, 1.0) : 0.0);
  const double cand[2] = {wrap_angle(phi - delta), wrap_angle(phi + delta)};
  const Joint& j = m.joints[kNeckPitch];
  const double v0 = limit_violation(cand[0], j.lower, j.upper), v1 = limit_violation(cand[1], j.lower, j.upper);
  *q1 = (v0 < v1 || (v0 == v1 && std::abs(cand[0]) <= std::abs(cand[1]))) ? cand[0] : cand[1];
  return true;
}

// The no-side-tilt passes after the first one (whose output is (*c1, *s1), with a3 and mid), where
// the pitch root is not the fixed point: at most `passes` in all. Each pass maps the pitch phi
// that places O to the pitch F(phi) the construction then gives; the answer is its fixed point.
// The second pass places O at the root pitch_root reached (`from_root`: (rc, rs)), or else at the
// first pass's output; from then on, phi takes a secant step on G(phi) = sin(F(phi) - phi)
// (guarded: a slope outside (-1.9, -0.1) falls back to the plain step phi <- F), which converges
// superlinearly even where F contracts slowly (steep, close targets: F' up to ~0.25). phi is
// carried as (cos, sin); the step's rotation need not be exact, since only the last pass's own
// consistency sets the residual. False if a pass finds the target inside the r_f radius. Kept out
// of line: the solve's common path does not run it.
#if defined(__GNUC__)
__attribute__((noinline))
#endif
inline bool neck_later_passes(const HeadModel& m, const Vec3& up, const Vec3& target, int passes, bool from_root,
                              double rc, double rs, double* c1, double* s1, Vec3* a3, Vec3* mid) noexcept {
  // The state after the first pass (phi = 0): G = sin(F(0)), and where the second pass goes.
  double prev_G = *s1, cphi, sphi, prev_step;
  if (from_root) {
    cphi = rc;
    sphi = rs;
    prev_step = 0.0;  // no secant from this jump: a later pass, if any, steps plainly first
  } else {
    prev_step = atan2_small(*s1, *c1);  // plain step: phi <- F (an intermediate: the fast path is fine)
    cphi = *c1;
    sphi = *s1;
  }
  for (int k = 1; k < passes; ++k) {
    *c1 = cphi;
    *s1 = sphi;
    if (!neck_pass(m, up, target, c1, s1, a3, mid)) return false;
    const double G = *s1 * cphi - *c1 * sphi;  // sin(F - phi)
    if (std::abs(G) <= kNeckPitchConverged) break;  // the pass reproduced its pitch: done early
    if (k + 1 == passes) break;
    double step = 0.0;
    bool secant = false;
    if (prev_step != 0.0) {
      const double dG = G - prev_G;
      const double slope = dG / prev_step;
      if (slope < -0.1 && slope > -1.9) {
        step = -G * prev_step / dG;  // -G / slope, not waiting for the slope's division
        secant = true;
      }
    }
    if (!secant) {  // plain step: phi <- F
      step = atan2_small(G, *c1 * cphi + *s1 * sphi);  // an intermediate: the fast path is fine
      cphi = *c1;
      sphi = *s1;
    } else {
      const double cs = 1.0 - 0.5 * step * step, sn = step * (1.0 - step * step / 6.0);
      const double cn = cphi * cs - sphi * sn, snn = sphi * cs + cphi * sn, n2 = cn * cn + snn * snn;
      // |n2 - 1| < step^4 / 12, so for |step| < 1e-2 one Newton step for 1/sqrt(n2), 1.5 - n2 / 2
      // (error 3/8 (n2 - 1)^2 < 3e-19), equals 1/sqrt(n2) to rounding, without a square root and a
      // division on the loop's critical path.
      const double r = std::abs(step) < 1e-2 ? 1.5 - 0.5 * n2 : 1.0 / std::sqrt(n2);
      cphi = cn * r;
      sphi = snn * r;
    }
    prev_G = G;
    prev_step = step;
  }
  return true;
}

// Neck_IK toward an aim (a point, or a direction: closed form, no passes: O's position does not
// matter at infinity).
// With cn and sn (kNeckJoints each), also the cosines and sines of the returned angles: those of
// the atan2 each angle is (cos_sin_of_atan2), or of the clamped angle, for the solve's forward
// kinematics of its result (equal to neck_cos_sin(q) to rounding, without its three sincos).
GAZECTL_HOT_INLINE NeckSolution neck_ik_aim(const HeadModel& m, const Aim& aim, const NeckOptions& opt,
                                            double* cn = nullptr, double* sn = nullptr) noexcept {
  NeckSolution out;
  const IkGeometry& g = m.ik;
  // Without a solution: the zero pose clamped to the limits, and why.
  const auto held = [&](Status status) {
    for (int i = 0; i < kNeckJoints; ++i) out.q[i] = clamp(0.0, m.joints[i].lower, m.joints[i].upper);
    out.status = status;
    if (cn) neck_cos_sin(out.q, cn, sn);
    return out;
  };
  Vec3 up = m.up;
  if (!m.finalized() || !aim.valid || !std::isfinite(opt.roll) || !level_up(m, opt, &up) ||
      (opt.rule == NeckRule::FixedRoll && (opt.roll < m.joints[kNeckRoll].lower || opt.roll > m.joints[kNeckRoll].upper)))
    return held(Status::InvalidInput);
  const Vec3& target = aim.v;
  double c1 = 1.0, s1 = 0.0, c2 = 1.0, s2 = 0.0;
  double q1 = 0.0, q2 = 0.0;
  bool roll_short = false;  // FixedRoll toward a direction the held roll cannot face exactly
  bool closed = false;      // NoSideTilt: pitch and roll taken from the pitch root (the roll as (X, Y) / D)
  double root_X = 1.0, root_Y = 0.0, root_D = 1.0, yaw_x = 0.0, yaw_y = 0.0;  // the yaw's (x, y) there, scaled
  if (opt.rule == NeckRule::NoSideTilt && aim.direction) {
    Vec3 mid = g.w3;
    pitch_roll_split(g, yaw_axis_of_direction(g, up, target), &c1, &s1, &mid);
    sp1(g.w2, g.w3, mid, &c2, &s2);
    q1 = std::atan2(s1, c1);
    q2 = std::atan2(s2, c2);
  } else if (opt.rule == NeckRule::NoSideTilt) {
    const int passes = opt.passes < 1 ? 1 : (opt.passes > kMaxNeckPasses ? kMaxNeckPasses : opt.passes);
    Vec3 a3 = g.upright * up, mid = g.w3;
    if (!neck_pass(m, up, target, &c1, &s1, &a3, &mid)) return held(Status::TargetTooClose);  // O at zero pitch
    // G = sin(F(0) - 0): a first pass that reproduces its pitch is the fixed point already.
    if (passes > 1 && std::abs(s1) > kNeckPitchConverged) {
      const PitchRoot root = pitch_root(g, up, target, c1, s1);
      const RootUse use = pitch_root_use(g, root);
      if (use == RootUse::FixedPoint) {  // no further pass
        c1 = root.c;
        s1 = root.s;
        root_X = root.X;
        root_Y = root.Y;
        root_D = root.D;
        const double sD = root.D < 0.0 ? -1.0 : 1.0;
        // The yaw's subproblem 1 (face_yaw_pitched) on the target at the root, turned back by the
        // roll (X, Y) / D, scaled by |D| (atan2 needs no division): formed before the library
        // calls below, on which it does not depend (it is used unless a limit clamps the pitch or roll).
        const Vec3& u = root.u;
        const double uw2 = g.w2.dot(u);
        const Vec3 v = sD * ((root.D * uw2) * g.w2 + root.X * (u - uw2 * g.w2) - root.Y * g.w2.cross(u));
        yaw_x = g.face_p.dot(v);
        yaw_y = g.face_q.dot(v);
        q1 = std::atan2(s1, c1);
        q2 = std::atan2(sD * root.Y, sD * root.X);
        closed = true;
      } else if (!neck_later_passes(m, up, target, passes, use == RootUse::Start, root.c, root.s, &c1, &s1, &a3,
                                    &mid))
        return held(Status::TargetTooClose);
    }
    if (!closed) {
      sp1(g.w2, g.w3, mid, &c2, &s2);  // roll: the rotation about w2 taking w3 to mid
      q1 = std::atan2(s1, c1);
      q2 = std::atan2(s2, c2);
    }
  } else {
    q2 = opt.roll;
    c2 = std::cos(q2);
    s2 = std::sin(q2);
    bool exact = true;
    if (!fixed_roll_pitch(m, aim, q2, &q1, &exact)) return held(Status::TargetTooClose);
    roll_short = !exact;
    c1 = std::cos(q1);
    s1 = std::sin(q1);
  }
  const double u1 = clamp(q1, m.joints[0].lower, m.joints[0].upper);
  const double u2 = clamp(q2, m.joints[1].lower, m.joints[1].upper);
  if (roll_short) out.limited |= 2u;
  double x = yaw_x, y = yaw_y;
  if (u1 != q1) out.limited |= 1u;
  if (u2 != q2) out.limited |= 2u;
  if (!closed || u1 != q1 || u2 != q2) {
    // Yaw from the (possibly clamped) pitch and roll: the best the face can do with them.
    if (closed) {  // the root's roll, unless clamped below
      const double inv_D = 1.0 / root_D;
      c2 = root_X * inv_D;
      s2 = root_Y * inv_D;
    }
    if (u1 != q1) {
      c1 = std::cos(u1);
      s1 = std::sin(u1);
    }
    if (u2 != q2) {
      c2 = std::cos(u2);
      s2 = std::sin(u2);
    }
    face_yaw_pitched(g, rotate(g.w1, c1, -s1, aim.direction ? target : Vec3(target - neck_pivot(g, c1, s1))), c2, s2,
                     &x, &y);
  }
  const bool no_yaw = x * x + y * y == 0.0;
  const double q3 = no_yaw ? 0.0 : std::atan2(y, x);  // undefined: no yaw (sp1's guard)
  const double u3 = clamp_circular(q3, m.joints[2].lower, m.joints[2].upper);
  if (u3 != q3) out.limited |= 4u;
  if (cn) {
    // (c1, s1) and (c2, s2) are the clamped angles' cos and sin where clamped (above), else q1's and
    // q2's atan2 arguments; the root's roll is (X, Y) / D (its atan2 arguments: sign(D) (X, Y)).
    if (u1 != q1) {
      cn[0] = c1;
      sn[0] = s1;
    } else {
      cos_sin_of_atan2(c1, s1, q1, &cn[0], &sn[0]);
    }
    if (u2 != q2) {
      cn[1] = c2;
      sn[1] = s2;
    } else if (closed) {
      const double sD = root_D < 0.0 ? -1.0 : 1.0;
      cos_sin_of_atan2(sD * root_X, sD * root_Y, q2, &cn[1], &sn[1]);
    } else {
      cos_sin_of_atan2(c2, s2, q2, &cn[1], &sn[1]);
    }
    if (u3 != q3) {
      cn[2] = std::cos(u3);
      sn[2] = std::sin(u3);
    } else if (no_yaw) {
      cn[2] = 1.0;
      sn[2] = 0.0;
    } else {
      cos_sin_of_atan2(x, y, q3, &cn[2], &sn[2]);
    }
  }
  out.q << u1, u2, u3;
  out.status = out.limited ? Status::NeckLimited : Status::Ok;
  return out;
}

// Eye_IK's angles toward the direction v (neck-yaw link frame, any non-zero length) in which the
// eye must look: eqs. 12-19 in the virtual gaze frame (eye joints at zero), with the eye constants
// already in the yaw link frame (IkGeometry::*_yaw), so no frame product is needed. Saturated: the
// closest gaze within limits. Sets q, status and limited (not the gaze error: eye_gaze_error), and
// cs = {cos, sin} of the returned tilt, then of the returned pan: of the atan2 each angle is
// (cos_sin_of_atan2's identity: no library call), or of the clamped angle.
GAZECTL_HOT_INLINE void eye_angles(const HeadModel& m, const Vec3& v, EyeSolution* out, double* cs) noexcept {
  const IkGeometry& g = m.ik;
  const Joint& jt = m.joints[kEyeTilt];
  const Joint& jp = m.joints[kEyePan];
  const double su = g.sigma * v.dot(g.eu_yaw), vf = v.dot(g.ef_yaw), vw = v.dot(g.ew_yaw);
  // gaze(tilt, pan) = cos(pan) (cos(tilt) ef - sigma sin(tilt) ew) + sigma sin(pan) eu
  const double n_t = vf * vf + vw * vw, n_p = n_t + su * su, rho = std::sqrt(n_t);
  double tilt = std::atan2(-g.sigma * vw, vf);
  double pan = std::atan2(su, rho);
  if (tilt < jt.lower || tilt > jt.upper || pan < jp.lower || pan > jp.upper) {
    // Closest gaze within limits: for any pan in (-90, 90) deg the best tilt is the same.
    const double t = clamp_circular(tilt, jt.lower, jt.upper);
    const double ct = std::cos(t), st = std::sin(t);
    const double rho_t = vf * ct - g.sigma * vw * st;
    const double p = clamp_circular(std::atan2(su, rho_t), jp.lower, jp.upper);
    if (t != tilt) out->limited |= 8u;
    if (p != pan) out->limited |= 16u;
    tilt = t;
    pan = p;
    out->status = Status::GazeUnreachable;
    cs[0] = ct;
    cs[1] = st;
    cs[2] = std::cos(p);
    cs[3] = std::sin(p);
  } else if (GAZECTL_LIKELY(n_t >= 1e-200 && n_p <= 1e200)) {
    // tilt = atan2(-sigma vw, vf): (vf, -sigma vw) / rho; pan = atan2(su, rho): (rho, su) / |(rho, su)|.
    // (divisions, not products with the reciprocals: measured more accurate, and no slower)
    const double h = std::sqrt(n_p);
    cs[0] = vf / rho;
    cs[1] = -g.sigma * vw / rho;
    cs[2] = rho / h;
    cs[3] = su / h;
  } else {  // v (nearly) along the tilt axis, or huge: the library calls on the angles
    cs[0] = std::cos(tilt);
    cs[1] = std::sin(tilt);
    cs[2] = std::cos(pan);
    cs[3] = std::sin(pan);
  }
  out->q << tilt, pan;
}

// The gaze error [rad] of eye angles (tilt, pan), given as cs = {cos tilt, sin tilt, cos pan,
// sin pan}, against the direction v (neck-yaw link frame): the optical axis by forward kinematics
// of the angles.
GAZECTL_HOT_INLINE double eye_gaze_error(const HeadModel& m, const double* cs, const Vec3& v) noexcept {
  const IkGeometry& g = m.ik;
  const double ct = cs[0], st = cs[1], cp = cs[2], sp = cs[3];
  const Vec3 gaze = cp * (ct * g.ef_yaw - g.sigma * st * g.ew_yaw) + g.sigma * sp * g.eu_yaw;
  return angle_between_small(gaze, v);
}

// The direction Eye_IK looks along toward an aim in the neck-yaw link frame (from the eye centre to
// a point, or the direction itself); false (with *out set to eyes centred, TargetTooClose or
// InvalidInput) if the point is at the eye centre or not finite.
GAZECTL_HOT_INLINE bool eye_direction(const HeadModel& m, const Vec3& t_yaw, bool direction, Vec3* v,
                                      EyeSolution* out) noexcept {
  if (direction) {
    *v = t_yaw;
    return true;
  }
  *v = t_yaw - m.ik.eye_center_yaw;
  const double n2 = v->squaredNorm();
  if (n2 >= 1e-18) return true;
  const Joint& jt = m.joints[kEyeTilt];
  const Joint& jp = m.joints[kEyePan];
  out->q << clamp(0.0, jt.lower, jt.upper), clamp(0.0, jp.lower, jp.upper);
  out->status = n2 >= 0.0 ? Status::TargetTooClose : Status::InvalidInput;
  out->gaze_error = kUndefinedError;
  return false;
}

// Eye_IK toward an aim given in the neck-yaw link frame (a point t_yaw = T_yaw^-1 target, or a
// direction R_yaw^T d).
GAZECTL_HOT_INLINE EyeSolution eye_ik_local(const HeadModel& m, const Vec3& t_yaw, bool direction = false) noexcept {
  EyeSolution out;
  Vec3 v;
  if (!eye_direction(m, t_yaw, direction, &v, &out)) return out;
  double cs[4];
  eye_angles(m, v, &out, cs);
  out.gaze_error = eye_gaze_error(m, cs, v);
  return out;
}

// Face error and side tilt [rad] with the aim (t_yaw) and the vertical (up_yaw) already in the
// neck-yaw link frame; angles are frame-independent, so the face axes need not be taken to the base.
inline void face_errors_yaw(const HeadModel& m, const Vec3& t_yaw, const Vec3& up_yaw, double* face_error,
                            double* side_tilt, bool direction = false) noexcept {
  const Transform& H = m.T_yaw_head_center;
  const Vec3 d = direction ? t_yaw : Vec3(t_yaw - H.p);
  *face_error = d.squaredNorm() > 1e-24 ? angle_between_small(H.R.col(2), d) : kUndefinedError;
  const double s = H.R.col(0).dot(up_yaw);
  *side_tilt = asin_small(s > 1.0 ? 1.0 : (s < -1.0 ? -1.0 : s));
}

// Face error and side tilt [rad] of the neck posture `neck` (FK of those angles).
inline void face_errors_at(const HeadModel& m, const Vec3& target, const NeckVector& neck, const Vec3& up,
                           double* face_error, double* side_tilt, bool direction = false) noexcept {
  double c[kNeckJoints], s[kNeckJoints];
  neck_cos_sin(neck, c, s);
  Vec3 t_yaw, up_yaw;
  to_neck_yaw(m, c, s, target, direction, up, &t_yaw, &up_yaw);
  face_errors_yaw(m, t_yaw, up_yaw, face_error, side_tilt, direction);
}

inline EyeSolution eye_ik_aim(const HeadModel& m, const Aim& aim, const NeckVector& neck) noexcept {
  if (!m.finalized() || !aim.valid || !neck.allFinite()) {
    EyeSolution out;
    for (int i = 0; i < kEyeJoints; ++i)
      out.q[i] = clamp(0.0, m.joints[kNeckJoints + i].lower, m.joints[kNeckJoints + i].upper);
    out.status = Status::InvalidInput;
    out.gaze_error = kUndefinedError;
    return out;
  }
  double c[kNeckJoints], s[kNeckJoints];
  neck_cos_sin(neck, c, s);
  return eye_ik_local(m, to_neck_yaw(m, c, s, aim.v, aim.direction), aim.direction);
}

// The full gaze IK toward an aim; see solve() below.
GAZECTL_FLATTEN inline GazeResult solve_aim(const HeadModel& m, const Aim& aim, const NeckVector* measured_neck,
                                            const NeckOptions& opt) noexcept {
  GazeResult r;
  // Until solved: the zero pose clamped to the limits (what an invalid or too-close result returns).
  const auto rest = [&] {
    for (int i = 0; i < kJoints; ++i) r.q[i] = clamp(0.0, m.joints[i].lower, m.joints[i].upper);
  };
  if (measured_neck != nullptr && !measured_neck->allFinite()) {
    rest();
    r.status = Status::InvalidInput;
    r.gaze_error = r.face_error = kUndefinedError;
    return r;
  }
  // The cosines and sines of the Neck_IK angles, from Neck_IK (see neck_ik_aim).
  double cq[kNeckJoints], sq[kNeckJoints];
  const NeckSolution ns = neck_ik_aim(m, aim, opt, cq, sq);
  if (ns.status == Status::InvalidInput) {
    rest();
    r.status = Status::InvalidInput;
    r.gaze_error = r.face_error = kUndefinedError;
    return r;
  }
  const Vec3& target = aim.v;
  const bool dir = aim.direction;
  Vec3 up = m.up;
  level_up(m, opt, &up);  // finite here: neck_ik refused a non-finite opt.up
  const bool too_close = ns.status == Status::TargetTooClose;
  // The neck the eyes sit on: measured, or the Neck_IK result (held at its clamped zero if too close).
  const NeckVector neck_for_eye = measured_neck ? *measured_neck : ns.q;
  // FK of the returned (or measured) neck: the aim and the vertical in its neck-yaw link frame, shared
  // by the head check, Eye_IK and the face errors.
  double cm[kNeckJoints], sm[kNeckJoints];
  if (measured_neck) neck_cos_sin(*measured_neck, cm, sm);
  const double* cn = measured_neck ? cm : cq;
  const double* sn = measured_neck ? sm : sq;
  Vec3 t_yaw, up_yaw;
  to_neck_yaw(m, cn, sn, target, dir, up, &t_yaw, &up_yaw);
  if (too_close || (!dir && (t_yaw - m.ik.P_yaw).squaredNorm() < m.head_radius * m.head_radius)) {
    // The head would have to contain the target: hold the measured neck (or the zero pose, clamped
    // to the limits, when none is given), eyes centred.
    rest();
    if (measured_neck)
      for (int i = 0; i < kNeckJoints; ++i) r.q[i] = clamp(neck_for_eye[i], m.joints[i].lower, m.joints[i].upper);
    r.status = Status::TargetTooClose;
    face_errors_at(m, target, NeckVector(r.q.head<3>()), up, &r.face_error, &r.side_tilt);
    const Frames f = fk(m, r.q);
    const Vec3 d = target - f.eye.p;
    r.gaze_error = d.norm() > 1e-12 ? angle_between(f.eye.R.col(2), d) : kUndefinedError;
    return r;
  }
  const EyeSolution es = eye_ik_local(m, t_yaw, dir);
  r.q.head<3>() = ns.q;
  r.q.tail<2>() = es.q;
  r.limited = static_cast<std::uint8_t>(ns.limited | es.limited);
  r.gaze_error = es.gaze_error;
  if (measured_neck) {  // the face errors of the Neck_IK angles (FK from their cosines and sines)
    Vec3 tn_yaw, upn_yaw;
    to_neck_yaw(m, cq, sq, target, dir, up, &tn_yaw, &upn_yaw);
    face_errors_yaw(m, tn_yaw, upn_yaw, &r.face_error, &r.side_tilt, dir);
  } else
    face_errors_yaw(m, t_yaw, up_yaw, &r.face_error, &r.side_tilt, dir);
  if (es.status == Status::GazeUnreachable)
    r.status = Status::GazeUnreachable;
  else if (ns.status == Status::NeckLimited)
    r.status = Status::NeckLimited;
  else
    r.status = Status::Ok;
  return r;
}

}  // namespace detail

// Neck_IK: the neck angles that point the face at `target` [m, base frame]. A target farther than
// kFarTarget is solved as its direction.
GAZECTL_FLATTEN inline NeckSolution neck_ik(const HeadModel& m, const Vec3& target, const NeckOptions& opt = {}) noexcept {
  return detail::neck_ik_aim(m, detail::make_aim(target, false), opt);
}

// Neck_IK for a target at infinity: the face direction parallel to `direction` (base frame, any
// non-zero length), closed form (no passes). Zero or non-finite: InvalidInput.
GAZECTL_FLATTEN inline NeckSolution neck_ik_direction(const HeadModel& m, const Vec3& direction, const NeckOptions& opt = {}) noexcept {
  return detail::neck_ik_aim(m, detail::make_aim(direction, true), opt);
}

// Eye_IK: tilt and pan that point the eye at `target` [m, base frame] from the given neck angles.
GAZECTL_FLATTEN inline EyeSolution eye_ik(const HeadModel& m, const Vec3& target, const NeckVector& neck) noexcept {
  return detail::eye_ik_aim(m, detail::make_aim(target, false), neck);
}

// Eye_IK for a target at infinity: the optical axis parallel to `direction` (base frame).
GAZECTL_FLATTEN inline EyeSolution eye_ik_direction(const HeadModel& m, const Vec3& direction, const NeckVector& neck) noexcept {
  return detail::eye_ik_aim(m, detail::make_aim(direction, true), neck);
}

// Residual errors of a neck posture: face error and side tilt [rad], the side tilt against `up`
// (base frame, unit; the model's in the overload without it).
inline void face_errors(const HeadModel& m, const Vec3& target, const NeckVector& neck, double* face_error,
                        double* side_tilt, const Vec3& up) noexcept {
  detail::face_errors_at(m, target, neck, up, face_error, side_tilt);
}
inline void face_errors(const HeadModel& m, const Vec3& target, const NeckVector& neck, double* face_error,
                        double* side_tilt) noexcept {
  face_errors(m, target, neck, face_error, side_tilt, m.up);
}
// Kept for src/sim and controller.hpp until they move to the overloads.
inline void face_errors(const HeadModel& m, const Vec3& target, const NeckVector& neck, double* face_error,
                        double* side_tilt, const Vec3* up) noexcept {
  face_errors(m, target, neck, face_error, side_tilt, up ? *up : m.up);
}

// The full gaze IK for one target [m, base frame]. With `measured_neck` (the control loop's
// feedback of the neck joints), Eye_IK uses it instead of the Neck_IK result; q[0..2] is always the
// Neck_IK result and gaze_error is that of the eye on the neck Eye_IK was given. The residual
// errors are evaluated by forward kinematics of the returned angles (from the cos/sin of each
// angle's atan2 arguments, equal to those of the returned angle to rounding; of the angle itself
// where a limit clamped it, or for a measured neck). A target farther than
// kFarTarget is solved as its direction (see solve_direction).
inline GazeResult solve(const HeadModel& m, const Vec3& target, const NeckOptions& opt = {}) noexcept {
  return detail::solve_aim(m, detail::make_aim(target, false), nullptr, opt);
}
inline GazeResult solve(const HeadModel& m, const Vec3& target, const NeckVector& measured_neck,
                        const NeckOptions& opt = {}) noexcept {
  return detail::solve_aim(m, detail::make_aim(target, false), &measured_neck, opt);
}

// Look along a direction (a target at infinity: a horizon, a star, a far landmark): the optical axis
// parallel to `direction` (base frame, any non-zero length), the face too under the neck rule
// (no side tilt: the face turned and nodded onto the direction; fixed roll: pitch and yaw). Closed
// form (no Neck_IK passes). Statuses and limits as for a point; never TargetTooClose; a zero or
// non-finite direction is InvalidInput. gaze_error / face_error are the angles to `direction`.
inline GazeResult solve_direction(const HeadModel& m, const Vec3& direction, const NeckOptions& opt = {}) noexcept {
  return detail::solve_aim(m, detail::make_aim(direction, true), nullptr, opt);
}
inline GazeResult solve_direction(const HeadModel& m, const Vec3& direction, const NeckVector& measured_neck,
                                  const NeckOptions& opt = {}) noexcept {
  return detail::solve_aim(m, detail::make_aim(direction, true), &measured_neck, opt);
}

}  // namespace gazectl
