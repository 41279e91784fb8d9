// gazectl: built-in heads. `icub` (iCub v2, iKin conventions) and `paper_head` (the same geometry
// with the limits of Alshakhs et al. 2023, Table 2).
#pragma once

#include "gazectl/model.hpp"

namespace gazectl {

// The iKin DH table of iCub's eye chain, hardware v2.x (icub-main, iKinFwd.cpp, class iCubEye).
inline DhTable icub_dh_table(Eye side = Eye::Right) {
  const double hp = kPi / 2;
  DhTable t;
  Mat4 H0;
  H0 << 0, -1, 0, 0, 0, 0, -1, 0, 1, 0, 0, 0, 0, 0, 0, 1;
  t.H0 = Transform::from_matrix(H0);
  // Torso pitch, roll, yaw: held at zero (the head's base).
  t.fixed_rows = {DhRow{0.032, 0.0, hp, 0.0, deg2rad(-22), deg2rad(84)},
                  DhRow{0.0, -0.0055, hp, -hp, deg2rad(-39), deg2rad(39)},
                  DhRow{0.0, -0.2233, -hp, -hp, deg2rad(-59), deg2rad(59)}};
  t.fixed_angles = {0.0, 0.0, 0.0};
  const double eye_d = side == Eye::Right ? 0.034 : -0.034;
  t.rows = {DhRow{0.0095, 0.0, hp, hp, deg2rad(-40), deg2rad(30)},         // neck pitch
            DhRow{0.0, 0.0, -hp, -hp, deg2rad(-70), deg2rad(60)},          // neck roll
            DhRow{-0.0509, 0.08205, -hp, hp, deg2rad(-55), deg2rad(55)},   // neck yaw
            DhRow{0.0, eye_d, -hp, 0.0, deg2rad(-35), deg2rad(15)},        // eye tilt
            DhRow{0.0, 0.0, hp, -hp, deg2rad(-50), deg2rad(50)}};          // eye pan
  return t;
}

namespace detail {

// Moves a link's inertial parameters from a frame F (pose T_root_F at the zero pose) into our link
// frame L (pose T_root_L at the zero pose).
inline Inertia move_inertia(double mass, const Vec3& com_F, const Mat3& I_F, const Transform& T_root_F,
                            const Transform& T_root_L) {
  const Transform T_L_F = T_root_L.inverse() * T_root_F;
  Inertia in;
  in.mass = mass;
  in.com = T_L_F.apply(com_F);
  in.inertia = T_L_F.R * I_F * T_L_F.R.transpose();
  return in;
}

inline Mat3 inertia_matrix(double ixx, double ixy, double ixz, double iyy, double iyz, double izz) {
  Mat3 I;
  I << ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz;
  return I;
}

}  // namespace detail

// Built-in iCub v2 head. Kinematics and position limits: iKin (see icub_dh_table). Inertia of the
// neck and head links: icub-models 3.2.0, iCubGenova04 URDF (links neck_1, neck_2, head), moved into
// our link frames at the zero pose (the URDF's axis lines sit about 5 mm from the DH ones). The eye
// links' inertia, the velocity and the effort limits are estimates (the URDF's are placeholders).
inline HeadModel icub(Eye side = Eye::Right) {
  HeadModel m = from_dh(icub_dh_table(side), "icub");
  m.eye_side = side;
  m.up = Vec3::UnitZ();  // iCub root: x backward, y right, z up
  // Head sphere about the face's point on the yaw axis: the eye centres sit 5.1 cm in front of the
  // yaw axis, the eyeballs reach about 6.5 cm; 7 cm is our documented approximation of the face.
  m.head_radius = 0.07;

  // Zero-pose link frames (root frame) of the chain, to move the URDF inertias in.
  std::array<Transform, kJoints> L;
  Transform T = Transform::identity();
  for (int i = 0; i < kJoints; ++i) {
    T = T * m.joints[i].placement;
    L[i] = T;
  }
  // icub-models iCubGenova04: the three URDF link frames at the zero pose (root frame), computed by
  // forward kinematics of that URDF; all share this rotation.
  Mat3 Ru;
  Ru << 0, 0, -1, -1, 0, 0, 0, 1, 0;
  auto urdf_frame = [&](double x, double y, double z) {
    Transform F;
    F.R = Ru;
    F.p = Vec3(x, y, z);
    return F;
  };
  m.joints[kNeckPitch].link = detail::move_inertia(
      0.125793, Vec3(0.0143705608, 0.006567, -0.0063842),
      detail::inertia_matrix(4.0647e-05, 8.09156e-08, -3.74998e-08, 3.881e-05, 9.39717e-06, 4.7535e-05),
      urdf_frame(-0.0108093, 0.0143, 0.254797), L[kNeckPitch]);
  m.joints[kNeckRoll].link = detail::move_inertia(
      0.177087, Vec3(-8.8573009265e-05, 0.035225, -0.01954527),
      detail::inertia_matrix(0.000117943, -5.25591e-07, 4.68307e-07, 4.04013e-05, 9.81476e-06, 0.000105186),
      urdf_frame(-0.03160927, 0.0, 0.264297), L[kNeckRoll]);
  m.joints[kNeckYaw].link = detail::move_inertia(
      1.50691, Vec3(-0.000574157809265, 0.113511, -0.0075392),
      detail::inertia_matrix(0.00680478, -1.60267e-05, 7.28166e-05, 0.00634736, 0.000292091, 0.00478116),
      urdf_frame(-0.0108093, 0.0, 0.241953), L[kNeckYaw]);
  // Eye links: ESTIMATES (iCub eye inertias are not published). Tilt link: the eye's carrier, 30 g,
  // a 2 cm box about the tilt axis; pan link: camera and eyeball, 20 g, a 1.2 cm-radius sphere at
  // the eye centre (its link frame origin lies on the tilt axis, the eye centre at z = d).
  const double m_tilt = 0.030, m_pan = 0.020, r_ball = 0.012, s_box = 0.02;
  Inertia tilt;
  tilt.mass = m_tilt;
  const Vec3 eye_centre_in_tilt_link = m.joints[kEyePan].placement.p;
  tilt.com = 0.5 * eye_centre_in_tilt_link;
  tilt.inertia = Mat3::Identity() * (m_tilt * s_box * s_box / 6.0);
  tilt.estimated = true;
  m.joints[kEyeTilt].link = tilt;
  Inertia pan;
  pan.mass = m_pan;
  pan.com = Vec3::Zero();
  pan.inertia = Mat3::Identity() * (0.4 * m_pan * r_ball * r_ball);
  pan.estimated = true;
  m.joints[kEyePan].link = pan;

  // Velocity and effort limits: ESTIMATES. Neck 200 deg/s, 5 N m; eyes 600 deg/s (human saccades
  // peak near 700 deg/s), 0.5 N m.
  for (int i = 0; i < kNeckJoints; ++i) {
    m.joints[i].velocity_limit = deg2rad(200);
    m.joints[i].effort_limit = 5.0;
  }
  for (int i = kNeckJoints; i < kJoints; ++i) {
    m.joints[i].velocity_limit = deg2rad(600);
    m.joints[i].effort_limit = 0.5;
  }
  m.provenance =
      "kinematics and position limits: iKin iCubEye v2 DH table (icub-main); neck/head inertia: icub-models 3.2.0 "
      "iCubGenova04 URDF (neck_1, neck_2, head) moved into the DH link frames; eye inertia (30 g tilt carrier, 20 g "
      "eyeball, added on top of the URDF head link, which likely already holds the eye mechanisms: ~3% double count), "
      "velocity and effort limits: estimates";
  m.finalize();
  return m;
}

// The paper's head (Alshakhs et al. 2023): iCub's geometry with Table 2's limits, read as
// neck tilt = pitch (-50..40 deg), swing = roll (-40..40), pan = yaw (-55..55), eye tilt -40..40,
// eye pan -50..50.
inline HeadModel paper_head(Eye side = Eye::Right) {
  HeadModel m = icub(side);
  m.name = "paper";
  const double lim[kJoints][2] = {{-50, 40}, {-40, 40}, {-55, 55}, {-40, 40}, {-50, 50}};
  for (int i = 0; i < kJoints; ++i) {
    m.joints[i].lower = deg2rad(lim[i][0]);
    m.joints[i].upper = deg2rad(lim[i][1]);
  }
  m.provenance += "; position limits: Alshakhs et al. 2023, Table 2 (tilt=pitch, swing=roll, pan=yaw)";
  m.finalize();
  return m;
}

}  // namespace gazectl
