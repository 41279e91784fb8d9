// gazectl simulator: the Pinocchio model of a gazectl::HeadModel, built from the head model alone
// (a C++ port of gazectl.dynamics.to_pinocchio; the two are compared in tests/python).
//
// Joint i of gazectl is Pinocchio joint i + 1 (idx_q = idx_v = i): RX/RY/RZ where the axis is a
// positive basis vector, RevoluteUnaligned otherwise; placement = the joint's placement; one body
// per joint at the joint frame with the link's inertia about its COM. Frames as in Python: the
// joint frames (named like the joints), the body frames "<joint>_link", "eye" on the eye-pan joint
// and "head_center" on the neck-yaw joint. Gravity -9.81 * up, or zero.
//
// Pinocchio is used header-only: include this only where the templates may be instantiated.
//
// The model's joint collection holds only the joint types a head uses (revolute about x, y, z,
// about any axis, and the mimic joint Pinocchio's Model itself refers to) instead of Pinocchio's
// ~25 default types: the same algorithms and numbers, measured as fast, but the module compiles
// ~3.5x faster (each algorithm is instantiated per joint type).
#pragma once

#include <pinocchio/multibody.hpp>

#include "gazectl/model.hpp"

namespace gazectl::sim {

template <typename S, int O>
struct HeadJointCollectionTpl {
  typedef S Scalar;
  static constexpr int Options = O;
  typedef pinocchio::JointModelRevoluteTpl<S, O, 0> JointModelRX;
  typedef pinocchio::JointModelRevoluteTpl<S, O, 1> JointModelRY;
  typedef pinocchio::JointModelRevoluteTpl<S, O, 2> JointModelRZ;
  typedef pinocchio::JointModelRevoluteUnalignedTpl<S, O> JointModelRevoluteUnaligned;
  typedef pinocchio::JointModelMimicTpl<S, O, HeadJointCollectionTpl> JointModelMimic;
  typedef boost::variant<JointModelRX, JointModelRY, JointModelRZ, JointModelRevoluteUnaligned,
                         boost::recursive_wrapper<JointModelMimic>>
      JointModelVariant;
  typedef pinocchio::JointDataRevoluteTpl<S, O, 0> JointDataRX;
  typedef pinocchio::JointDataRevoluteTpl<S, O, 1> JointDataRY;
  typedef pinocchio::JointDataRevoluteTpl<S, O, 2> JointDataRZ;
  typedef pinocchio::JointDataRevoluteUnalignedTpl<S, O> JointDataRevoluteUnaligned;
  typedef pinocchio::JointDataMimicTpl<S, O, HeadJointCollectionTpl> JointDataMimic;
  typedef boost::variant<JointDataRX, JointDataRY, JointDataRZ, JointDataRevoluteUnaligned,
                         boost::recursive_wrapper<JointDataMimic>>
      JointDataVariant;
};

using Model = pinocchio::ModelTpl<double, 0, HeadJointCollectionTpl>;
using Data = pinocchio::DataTpl<double, 0, HeadJointCollectionTpl>;
using JointModel = pinocchio::JointModelTpl<double, 0, HeadJointCollectionTpl>;

constexpr double kGravity = 9.81;  // [m/s^2], as gazectl.dynamics.GRAVITY

inline pinocchio::SE3 to_se3(const Transform& T) { return pinocchio::SE3(T.R, T.p); }

inline JointModel joint_model(const Vec3& axis) {
  if (axis == Vec3::UnitX()) return JointModel(pinocchio::JointModelRX());
  if (axis == Vec3::UnitY()) return JointModel(pinocchio::JointModelRY());
  if (axis == Vec3::UnitZ()) return JointModel(pinocchio::JointModelRZ());
  return JointModel(pinocchio::JointModelRevoluteUnaligned(axis));
}

inline Model to_pinocchio(const HeadModel& m, bool gravity = true) {
  Model pm;
  pm.name = m.name;
  pinocchio::JointIndex parent_joint = 0;
  int parent_frame = 0;  // the universe frame
  Eigen::VectorXd eff(kJoints), vel(kJoints), lo(kJoints), hi(kJoints);
  for (int i = 0; i < kJoints; ++i) {
    const Joint& j = m.joints[i];
    eff[i] = j.effort_limit;
    vel[i] = j.velocity_limit;
    lo[i] = j.lower;
    hi[i] = j.upper;
    const pinocchio::JointIndex jid =
        pm.addJoint(parent_joint, joint_model(j.axis), to_se3(j.placement), joint_name(i),
                    Eigen::VectorXd::Constant(1, j.effort_limit), Eigen::VectorXd::Constant(1, j.velocity_limit),
                    Eigen::VectorXd::Constant(1, j.lower), Eigen::VectorXd::Constant(1, j.upper));
    pm.appendBodyToJoint(jid, pinocchio::Inertia(j.link.mass, j.link.com, j.link.inertia), pinocchio::SE3::Identity());
    const int jf = static_cast<int>(pm.addJointFrame(jid, parent_frame));
    const int bf = static_cast<int>(
        pm.addBodyFrame(std::string(joint_name(i)) + "_link", jid, pinocchio::SE3::Identity(), jf));
    parent_joint = jid;
    parent_frame = bf;
  }
  const pinocchio::JointIndex yaw = kNeckYaw + 1, pan = kEyePan + 1;
  pm.addFrame(pinocchio::Frame("eye", pan, pm.getFrameId("eye_pan_link"), to_se3(m.T_pan_eye),
                               pinocchio::FrameType::OP_FRAME));
  pm.addFrame(pinocchio::Frame("head_center", yaw, pm.getFrameId("neck_yaw_link"), to_se3(m.T_yaw_head_center),
                               pinocchio::FrameType::OP_FRAME));
  pm.lowerPositionLimit = lo;
  pm.upperPositionLimit = hi;
  pm.lowerVelocityLimit = -vel;  // addJoint sets the lower velocity limit to +max (Pinocchio 4.1)
  pm.upperVelocityLimit = vel;
  pm.lowerEffortLimit = -eff;
  pm.upperEffortLimit = eff;
  pm.gravity = pinocchio::Motion(gravity ? Vec3(-kGravity * m.up) : Vec3::Zero(), Vec3::Zero());
  return pm;
}

}  // namespace gazectl::sim
