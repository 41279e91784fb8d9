// gazectl: basic geometric types and small rotation helpers.
// Everything here is header-only, allocation-free and noexcept.
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <cmath>

namespace gazectl {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;

// A rigid transform T_a_b: maps coordinates in frame b to frame a (p_a = R p_b + p).
struct Transform {
  Mat3 R = Mat3::Identity();
  Vec3 p = Vec3::Zero();

  static Transform identity() noexcept { return Transform{}; }
  static Transform from_matrix(const Mat4& H) noexcept {
    Transform T;
    T.R = H.topLeftCorner<3, 3>();
    T.p = H.topRightCorner<3, 1>();
    return T;
  }
  Mat4 matrix() const noexcept {
    Mat4 H = Mat4::Identity();
    H.topLeftCorner<3, 3>() = R;
    H.topRightCorner<3, 1>() = p;
    return H;
  }
  Transform operator*(const Transform& o) const noexcept {
    Transform T;
    T.R.noalias() = R * o.R;
    T.p.noalias() = R * o.p;
    T.p += p;
    return T;
  }
  Vec3 apply(const Vec3& x) const noexcept { return R * x + p; }
  Transform inverse() const noexcept {
    Transform T;
    T.R = R.transpose();
    T.p.noalias() = -(T.R * p);
    return T;
  }
};

// Rotation by the angle whose cosine and sine are given, about a unit axis (Rodrigues).
inline Mat3 axis_rotation(const Vec3& a, double c, double s) noexcept {
  const double t = 1.0 - c;
  Mat3 R;
  R << c + t * a.x() * a.x(), t * a.x() * a.y() - s * a.z(), t * a.x() * a.z() + s * a.y(),
      t * a.x() * a.y() + s * a.z(), c + t * a.y() * a.y(), t * a.y() * a.z() - s * a.x(),
      t * a.x() * a.z() - s * a.y(), t * a.y() * a.z() + s * a.x(), c + t * a.z() * a.z();
  return R;
}

// The vector v rotated about the unit axis a by the angle whose cosine and sine are given.
inline Vec3 rotate(const Vec3& a, double c, double s, const Vec3& v) noexcept {
  return c * v + s * a.cross(v) + ((1.0 - c) * a.dot(v)) * a;
}

// R * axis_rotation(a, c, s), the hot step of forward kinematics. Every joint of a DH model turns
// about its frame's z axis, where the product only mixes the first two columns of R (12 flops
// instead of building a matrix and a 27-multiply product); other axes take the general path.
inline void post_rotate(Mat3* R, const Vec3& a, double c, double s) noexcept {
  if (a.x() == 0.0 && a.y() == 0.0 && a.z() == 1.0) {
    const Vec3 x = R->col(0), y = R->col(1);
    R->col(0) = c * x + s * y;
    R->col(1) = c * y - s * x;
  } else {
    const Mat3 A = *R;
    R->noalias() = A * axis_rotation(a, c, s);
  }
}

inline Mat3 axis_rotation(const Vec3& axis, double angle) noexcept {
  return axis_rotation(axis, std::cos(angle), std::sin(angle));
}

inline Mat3 rot_x(double a) noexcept { return axis_rotation(Vec3::UnitX(), a); }
inline Mat3 rot_y(double a) noexcept { return axis_rotation(Vec3::UnitY(), a); }
inline Mat3 rot_z(double a) noexcept { return axis_rotation(Vec3::UnitZ(), a); }

// Angle between two non-zero vectors, accurate for small angles (atan2 form, not acos).
inline double angle_between(const Vec3& a, const Vec3& b) noexcept {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// The standard DH link transform of iKin: Rz(theta) Tz(d) Tx(a) Rx(alpha).
inline Transform dh_transform(double a, double d, double alpha, double theta) noexcept {
  const double ct = std::cos(theta), st = std::sin(theta);
  const double ca = std::cos(alpha), sa = std::sin(alpha);
  Transform T;
  T.R << ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca;
  T.p << a * ct, a * st, d;
  return T;
}

constexpr double kPi = 3.14159265358979323846;

// The geometric tolerance of the closed forms, [m] and [rad], stated once: how far a model's
// structural conditions (axes that meet, are perpendicular, or are the same for both eyes; a camera
// at the eye centre; a face with no side tilt) may be off and still be solved exactly. A published
// file's rounding (1e-12 and below) is well within it. The Python loaders use the same value
// (gazectl.GEOMETRIC_TOLERANCE, checked equal by the tests).
constexpr double kGeomTol = 1e-9;
constexpr double deg2rad(double deg) noexcept { return deg * kPi / 180.0; }
constexpr double rad2deg(double rad) noexcept { return rad * 180.0 / kPi; }

// Wrap an angle to (-pi, pi].
inline double wrap_angle(double a) noexcept {
  a = std::remainder(a, 2.0 * kPi);
  return a <= -kPi ? a + 2.0 * kPi : a;
}

}  // namespace gazectl
