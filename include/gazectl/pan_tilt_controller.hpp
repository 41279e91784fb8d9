// gazectl: the gaze controller (controller.hpp) on a pan-tilt head (pan_tilt.hpp): the shape
// shape::PanTilt of BasicGazeController, two joints = two motors (pan, tilt), one camera.
//
//   PanTiltGazeController c(head);             // head: a finalised PanTiltHead
//   c.look_at_point(p);                        // the same commands, tick and outputs as every head
//   every tick:  const auto& u = c.update_torques({q, qd}, M, bias);   // q = (pan, tilt) [rad]
//
// What differs from the heads with eyes:
//  * The IK is the exact pan-tilt look-at (solve_pan_tilt / solve_pan_tilt_direction) from the
//    measured posture (it picks the branch nearest to it); NeckOptions (rule, roll, passes, the
//    levelling) do not apply: a pan-tilt head has no roll to level. Statuses: ok, gaze_unreachable
//    (the closest gaze within the limits: usable), target_too_close (no line of the camera passes
//    through the target, or it is inside the head: the references are held, ik_held) and
//    invalid_input.
//  * The law's gains: pan and tilt are the neck, so both joints take SmcParams::neck (lambda, k,
//    eps); SmcParams::eye is not used (smc_law_n gives joints 0-2 the neck's gains).
//  * Block / bind: joint 0 is the pan, 1 the tilt (the control coordinates' order).
//  * The one camera is the eye Eye::Right (its intrinsics, its pixels). Its eye frame: the camera
//    frame when the optical axis is its +z, else the level frame (PanTiltGeometry).
//  * The gaze frame A: origin at head_center (the pan axis's point nearest the tilt axis), z_A the
//    optical axis at the zero posture, x_A horizontal toward the head's right; b (half_baseline) is
//    the camera's distance from head_center at zero, so the camera must sit off that point.
//  * The face (head-centre) frame: origin head_center (fixed), axes the level frame's (z along the
//    optical axis at every posture).
#pragma once

#include "gazectl/controller.hpp"
#include "gazectl/pan_tilt.hpp"

namespace gazectl {
namespace shape {

struct PanTilt : JointArrayShape {
  static constexpr int kJoints = kPanTiltJoints, kMotors = kPanTiltJoints, kEyes = 1;
  static constexpr int kNeck = kPanTiltJoints;  // block / bind: 0 pan, 1 tilt
  using Head = PanTiltHead;
  using Result = PanTiltResult;
  using Vector = PanTiltVector;
  using MotorVector = PanTiltVector;
  using MotorMatrix = Eigen::Matrix<double, 2, 2>;
  using Neck = PanTiltVector;  // the measured posture the IK starts from

  static const char* joint_name(int i) noexcept { return i == kPan ? "pan" : (i == kTilt ? "tilt" : "unknown"); }
  static const char* motor_name(int i) noexcept { return joint_name(i); }
  static const char* neck_joints_allowed() noexcept { return "0 (pan) or 1 (tilt)"; }
  static Eye eye(const Head&, int) noexcept { return Eye::Right; }
  static int eye_index(const Head&, Eye e) noexcept { return e == Eye::Right ? 0 : -1; }
  static bool roll_narrowed(const Head&, const Head&) noexcept { return false; }  // no roll
  static Neck neck_of(const Vector& q) noexcept { return q; }
  static Result solve(const Head& h, const Vec3& t, const Neck* measured, const NeckOptions&,
                      bool direction = false) noexcept {
    if (direction) return measured ? solve_pan_tilt_direction(h, t, *measured) : solve_pan_tilt_direction(h, t);
    return measured ? solve_pan_tilt(h, t, *measured) : solve_pan_tilt(h, t);
  }
  static bool usable(const Result& r) noexcept { return r.status == Status::Ok || r.status == Status::GazeUnreachable; }
  static double goal_gaze_error(const Result& r, int) noexcept { return r.gaze_error; }
  static Vector to_control(const MotorVector& m) noexcept { return m; }
  static MotorVector to_motors(const Vector& q) noexcept { return q; }
  static MotorVector torque_to_motors(const Vector& tau) noexcept { return tau; }
  static Vector torque_to_control(const MotorVector& tau) noexcept { return tau; }
  static MotorMatrix mass_to_control(const MotorMatrix& M) noexcept { return M; }

  // The camera's eye frame and the face frame at posture q (see the header comment).
  static GazeFrames frames(const Head& h, const Vector& q, int) noexcept {
    PanTiltFrames f;
    pan_tilt_fk(h, q, &f);
    GazeFrames g;
    g.eye.R = f.tilt.R * h.ik.R_tilt_eye;
    g.eye.p = f.camera.p;
    g.head_center.R = f.tilt.R * h.ik.R_tilt_level;
    g.head_center.p = h.ik.head_center;
    return g;
  }
  static Vec3 eye_centre(const Head& h, const Vector& q, int) noexcept { return pan_tilt_fk(h, q).camera.p; }
  static const Vec3& up(const Head& h) noexcept { return h.up; }
};

}  // namespace shape

using PanTiltGazeController = BasicGazeController<shape::PanTilt>;

}  // namespace gazectl
