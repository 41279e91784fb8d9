// gazectl: forward kinematics of the head. Allocation-free, noexcept.
#pragma once

#include "gazectl/model.hpp"

namespace gazectl {

// Every frame of the head, base frame (T_base_x).
struct Frames {
  std::array<Transform, kJoints> link;  // link frames: joint frame rotated by q (neck pitch .. eye pan)
  Transform eye;                        // camera frame, optical axis +z
  Transform head_center;                // face frame, z forward, x toward the (right) eye
};

// A ray: origin and unit direction, base frame.
struct Ray {
  Vec3 origin = Vec3::Zero();
  Vec3 direction = Vec3::UnitZ();
};

inline Transform joint_motion(const Joint& j, double q) noexcept {
  Transform T = j.placement;
  post_rotate(&T.R, j.axis, std::cos(q), std::sin(q));
  return T;
}

inline void fk(const HeadModel& m, const JointVector& q, Frames* out) noexcept {
  // T_i = T_{i-1} * placement_i * rot(axis_i, q_i), composed as (T_{i-1} * placement_i) then the
  // joint rotation applied to the columns (post_rotate): one 3x3 product per joint, not two.
  Transform T = m.joints[0].placement;
  for (int i = 0; i < kJoints; ++i) {
    if (i > 0) T = T * m.joints[i].placement;
    post_rotate(&T.R, m.joints[i].axis, std::cos(q[i]), std::sin(q[i]));
    out->link[i] = T;
  }
  out->eye = out->link[kEyePan] * m.T_pan_eye;
  out->head_center = out->link[kNeckYaw] * m.T_yaw_head_center;
}

inline Frames fk(const HeadModel& m, const JointVector& q) noexcept {
  Frames f;
  fk(m, q, &f);
  return f;
}

// The neck-yaw link frame from the cosines and sines of the neck angles (eye joints do not move it).
inline Transform neck_frame(const HeadModel& m, const double* c, const double* s) noexcept {
  Transform T = m.joints[0].placement;
  post_rotate(&T.R, m.joints[0].axis, c[0], s[0]);
  for (int i = 1; i < kNeckJoints; ++i) {
    T = T * m.joints[i].placement;
    post_rotate(&T.R, m.joints[i].axis, c[i], s[i]);
  }
  return T;
}

// The cosines and sines of the neck angles.
inline void neck_cos_sin(const NeckVector& qn, double* c, double* s) noexcept {
  for (int i = 0; i < kNeckJoints; ++i) {
    c[i] = std::cos(qn[i]);
    s[i] = std::sin(qn[i]);
  }
}

inline Transform neck_frame(const HeadModel& m, const NeckVector& qn) noexcept {
  double c[kNeckJoints], s[kNeckJoints];
  neck_cos_sin(qn, c, s);
  return neck_frame(m, c, s);
}

// One factor of the neck chain undone on a vector: the joint's rotation (cos c, sin s) and then its
// placement, inverted (the translation too unless x is a direction). about_z: the axis is +z (every
// DH joint; IkGeometry::neck_about_z).
inline Vec3 undo_joint(const Joint& j, bool about_z, double c, double s, const Vec3& x, bool direction) noexcept {
  const Vec3 a = j.placement.R.transpose() * (direction ? x : Vec3(x - j.placement.p));
  if (about_z) return Vec3(c * a.x() + s * a.y(), c * a.y() - s * a.x(), a.z());
  return rotate(j.axis, c, -s, a);
}

// The inverse of the neck chain applied to vectors instead of composed into T_yaw: `p` taken into the
// neck-yaw link frame (T_yaw^-1 p, or R_yaw^T p if `direction`), from the cosines and sines of the
// neck angles. The same forward kinematics as neck_frame (T_yaw = P0 R0 P1 R1 P2 R2, placements P
// and joint rotations R), undone one factor at a time: a third of the operations of forming the
// frame and applying its inverse.
inline Vec3 to_neck_yaw(const HeadModel& m, const double* c, const double* s, const Vec3& p, bool direction) noexcept {
  Vec3 a = p;
  for (int i = 0; i < kNeckJoints; ++i) a = undo_joint(m.joints[i], m.ik.neck_about_z[i], c[i], s[i], a, direction);
  return a;
}

// The same for a point (or direction) p and a direction v at once (interleaved: the two chains overlap).
// With GCC/Clang each coordinate of the two is carried as a pair (p's, v's) through the joints about
// +z, so that each operation of undo_joint is done on both at once: the same operations in the same
// order (v's translation a subtraction of zero), so the same results, in half the instructions.
inline void to_neck_yaw(const HeadModel& m, const double* c, const double* s, const Vec3& p, bool direction,
                        const Vec3& v, Vec3* p_yaw, Vec3* v_yaw) noexcept {
#if defined(__GNUC__)
  typedef double Pair __attribute__((vector_size(16)));
  Pair x = {p.x(), v.x()}, y = {p.y(), v.y()}, z = {p.z(), v.z()};
  for (int i = 0; i < kNeckJoints; ++i) {
    const Joint& j = m.joints[i];
    if (!m.ik.neck_about_z[i]) {  // the general rotation: one vector at a time
      const Vec3 a = undo_joint(j, false, c[i], s[i], Vec3(x[0], y[0], z[0]), direction);
      const Vec3 b = undo_joint(j, false, c[i], s[i], Vec3(x[1], y[1], z[1]), true);
      x = Pair{a.x(), b.x()};
      y = Pair{a.y(), b.y()};
      z = Pair{a.z(), b.z()};
      continue;
    }
    if (!direction) {
      x -= Pair{j.placement.p.x(), 0.0};
      y -= Pair{j.placement.p.y(), 0.0};
      z -= Pair{j.placement.p.z(), 0.0};
    }
    const Mat3& R = j.placement.R;  // a = R^T x, row by row as Eigen's product sums: (r0 x + r1 y) + r2 z
    const Pair ax = (R(0, 0) * x + R(1, 0) * y) + R(2, 0) * z;
    const Pair ay = (R(0, 1) * x + R(1, 1) * y) + R(2, 1) * z;
    const Pair az = (R(0, 2) * x + R(1, 2) * y) + R(2, 2) * z;
    x = c[i] * ax + s[i] * ay;
    y = c[i] * ay - s[i] * ax;
    z = az;
  }
  *p_yaw = Vec3(x[0], y[0], z[0]);
  *v_yaw = Vec3(x[1], y[1], z[1]);
#else
  Vec3 a = p, b = v;
  for (int i = 0; i < kNeckJoints; ++i) {
    a = undo_joint(m.joints[i], m.ik.neck_about_z[i], c[i], s[i], a, direction);
    b = undo_joint(m.joints[i], m.ik.neck_about_z[i], c[i], s[i], b, true);
  }
  *p_yaw = a;
  *v_yaw = b;
#endif
}

inline Ray gaze_ray(const Frames& f) noexcept { return Ray{f.eye.p, f.eye.R.col(2)}; }
inline Ray face_ray(const Frames& f) noexcept { return Ray{f.head_center.p, f.head_center.R.col(2)}; }

}  // namespace gazectl
