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
inline void to_neck_yaw(const HeadModel& m, const double* c, const double* s, const Vec3& p, bool direction,
                        const Vec3& v, Vec3* p_yaw, Vec3* v_yaw) noexcept {
  Vec3 a = p, b = v;
  for (int i = 0; i < kNeckJoints; ++i) {
    a = undo_joint(m.joints[i], m.ik.neck_about_z[i], c[i], s[i], a, direction);
    b = undo_joint(m.joints[i], m.ik.neck_about_z[i], c[i], s[i], b, true);
  }
  *p_yaw = a;
  *v_yaw = b;
}

inline Ray gaze_ray(const Frames& f) noexcept { return Ray{f.eye.p, f.eye.R.col(2)}; }
inline Ray face_ray(const Frames& f) noexcept { return Ray{f.head_center.p, f.head_center.R.col(2)}; }

}  // namespace gazectl
