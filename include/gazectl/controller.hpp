// gazectl: a stateful gaze controller with the commands a robot user expects, named after iCub's
// IGazeControl (lookAtFixationPoint, lookAtAbsAngles / lookAtRelAngles, lookAtMonoPixel,
// blockNeckPitch / bindNeckPitch / clearNeckPitch, checkMotionDone, getFixationPoint, getAngles).
//
// The robot's loop (and a simulation) calls one object every tick: commands in, joint references
// (and, for a one-eye 5-joint plant, torques) out.
//
//   GazeController c(icub_stereo());
//   c.look_at_point(p);                          // any time; validates, may throw
//   every tick: const StereoVector& q_des = c.update(q, qd);   // noexcept, allocation-free
//
// What is supported now:
//  * joint references q_des for the 6-joint stereo head (neck pitch, roll, yaw, eye tilt, version,
//    vergence), from the exact stereo IK (solve_stereo);
//  * torques for a 5-joint one-eye plant (neck, tilt, that eye's pan: the simulator's plant), by
//    the sliding-mode law smc_law, when the caller gives that plant's M(q) and bias C qd + G;
//  * torques for the 6-joint stereo head (update_stereo_torques: the references of update(), then
//    smc_law_n<6> with the caller's 6x6 M and bias in the stereo coordinates, e.g. the
//    simulator's src/sim/stereo_plant.hpp). The version and vergence torques are generalised
//    forces (tau_version = tau_pan_r + tau_pan_l, tau_vergence = (tau_pan_l - tau_pan_r) / 2);
//    they are bounded by the smaller of the two eye pans' effort limits (and their feedforward
//    step threshold is the smaller pan velocity limit).
//
// Conventions (all in the model's base frame; metres, radians, seconds):
//  * The gaze frame A used by the angle commands is fixed in the base frame: the head-centre frame
//    at the zero posture, re-based on the cyclopean point. Origin o_A: the mid-point of the two
//    eye centres with all joints at zero; z_A: straight ahead (the face direction at zero);
//    x_A: toward the right eye (the baseline, made orthogonal to z_A); y_A = z_A x x_A (down).
//    On iCub this is the root frame turned so that z_A = -x_root, x_A = +y_root, y_A = -z_root.
//  * Angles of a point p, v = R_A^T (p - o_A) (as iCub's Localizer::getAbsAngles, but with a
//    true spherical elevation):
//      azimuth   = atan2(v_x, v_z)                  (about the vertical; > 0 toward the right eye)
//      elevation = atan2(-v_y, hypot(v_x, v_z))     (> 0 up)
//      vergence  = 2 atan2(b, |v|)                  (b: half the eye baseline at zero)
//    and back: p = o_A + d R_A (cos(el) sin(az), -sin(el), cos(el) cos(az)), d = b / tan(ver / 2).
//    This vergence is iCub's distance-equivalent one: it equals the vergence joint angle only for
//    points straight ahead of the cyclopean point; elsewhere the vergence joint differs slightly.
//  * Relative angles (iCub's lookAtRelAngles): added to the current angles (those of the measured
//    fixation point): absolute = current + relative.
//  * Cameras: pinhole, per eye. Camera frame = the eye frame (optical axis +z); image u grows
//    along the eye frame's +x, v along its +y. On iCub at the zero posture the eye frame's +x
//    points right and +y down, so u runs right and v down, as in an ordinary image. A pixel (u, v)
//    at depth z (the camera-frame z coordinate of the point, not the ray length) is the point
//      p = eye.p + z eye.R ((u - cx) / fx, (v - cy) / fy, 1).
//    Default intrinsics (settable per eye): iCub's 320 x 240 cameras, fx = fy = 257 px,
//    cx = 160 px, cy = 120 px. These are a default, not a calibration of any robot.
//  * Pixel and relative-angle commands are taken from the measured posture (the last update()
//    or set_state(); zero, clamped to the limits, before either).
//  * Block / bind a neck joint (0 pitch, 1 roll, 2 yaw): the controller keeps its own copy of the
//    head whose limits for that joint are narrowed at command time (block: lower = upper = value;
//    bind: [lower, upper], within the joint's own limits). The IK clamps the neck to them and
//    the eyes take over the rest (both eyes are solved from the clamped neck). When the roll's range
//    is narrowed and the no-side-tilt roll falls outside it, the neck is re-solved with the roll
//    held at the clamped value (NeckRule::FixedRoll), which points the face best with that roll.
//  * Per tick, the eyes are solved on the measured neck (the paper's loop: the eyes make up for a
//    neck still on its way); the neck reference is the Neck_IK result. `goal()` is the posture the
//    motion ends in (eyes solved on the neck reference).
//
// Thread safety: none; one object per control loop.
#pragma once

#include "gazectl/control.hpp"
#include "gazectl/stereo.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace gazectl {

// Pinhole intrinsics of one camera [px].
struct Intrinsics {
  double fx = 257.0, fy = 257.0;  // focal lengths [px]
  double cx = 160.0, cy = 120.0;  // principal point [px]
};

// The gaze angles of a point in the gaze frame A (see the header comment) [rad].
struct GazeAngles {
  double azimuth = 0.0, elevation = 0.0, vergence = 0.0;
};

// The measured fixation: the mid-point of the closest points of the two optical axes.
struct Fixation {
  Vec3 point = Vec3::Zero();  // [m, base frame]; meaningful only if `valid`
  GazeAngles angles;          // of `point`; with parallel axes: vergence 0 and the mean axis's direction
  bool valid = false;         // false: parallel (or diverging) optical axes, or a non-finite state
};

struct ControllerOptions {
  bool eyes_on_measured_neck = true;  // per tick, solve the eyes from the measured neck (else from the neck reference)
  bool feedforward = false;           // torques: add qd_des, qdd_des by differencing q_des (ReferenceDifferentiator)
};

// The result of one torque tick for the 5-joint one-eye plant.
struct TorqueTick {
  JointVector q_des = JointVector::Zero();    // [rad] neck pitch, roll, yaw, eye tilt, this eye's pan
  JointVector qd_des = JointVector::Zero();   // [rad/s] feedforward (zero without)
  JointVector qdd_des = JointVector::Zero();  // [rad/s^2] feedforward (zero without)
  SmcOutput smc;                              // tau [N m], S, saturation; smc.valid false on non-finite input
};

using StereoMatrix = Eigen::Matrix<double, kStereoJoints, kStereoJoints>;

// The result of one torque tick for the 6-joint stereo head.
struct StereoTorqueTick {
  StereoVector q_des = StereoVector::Zero();    // [rad] (update()'s references)
  StereoVector qd_des = StereoVector::Zero();   // [rad/s] feedforward (zero without)
  StereoVector qdd_des = StereoVector::Zero();  // [rad/s^2] feedforward (zero without)
  SmcOutputN<kStereoJoints> smc;                // tau [N m], S, saturation; smc.valid false on non-finite input
};

class GazeController {
 public:
  // `head` must have passed finalize(); throws std::invalid_argument naming a bad field.
  explicit GazeController(const StereoHead& head, const SmcParams& smc = {}, double rate = 1000.0,
                          const ControllerOptions& options = {})
      : nominal_(head), active_(head), smc_(smc), options_(options) {
    validate(smc_);
    if (!(std::isfinite(rate) && rate > 0.0)) fail("rate", rate, "a finite number > 0 [Hz]");
    dt_ = 1.0 / rate;
    for (const HeadModel* m : {&head.right, &head.left}) {
      validate_effort_limit(effort_limits(*m));
      for (int i = 0; i < kJoints; ++i)
        if (!(m->joints[i].velocity_limit > 0.0))
          fail(std::string("head.") + m->eye_side + ".joints[" + std::to_string(i) + "].velocity_limit",
               m->joints[i].velocity_limit, "> 0 [rad/s] (the feedforward's step threshold)");
    }
    // The gaze frame A from the zero posture.
    const StereoVector z = StereoVector::Zero();
    const Frames fr = fk(head.right, head.eye_joints(z, true)), fl = fk(head.left, head.eye_joints(z, false));
    const Vec3 cr = fr.link[kEyeTilt].apply(head.right.ik.eye_center);
    const Vec3 cl = fl.link[kEyeTilt].apply(head.left.ik.eye_center);
    origin_ = 0.5 * (cr + cl);
    half_baseline_ = 0.5 * (cr - cl).norm();
    if (!(half_baseline_ > 1e-6)) fail("head", half_baseline_, "eye centres at least 2e-6 m apart (a baseline)");
    const Vec3 zf = fr.head_center.R.col(2).normalized();
    Vec3 xr = (cr - cl) - (cr - cl).dot(zf) * zf;
    if (!(xr.norm() > 1e-9)) fail("head", 0.0, "a baseline not parallel to the face direction");
    xr.normalize();
    R_A_.col(0) = xr;
    R_A_.col(1) = zf.cross(xr);
    R_A_.col(2) = zf;
    for (int i = 0; i < kStereoJoints; ++i) q_meas_[i] = detail::clamp(0.0, lower(i), upper(i));
    qd_meas_.setZero();
    q_des_ = q_meas_;
    for (int i = 0; i < kStereoJoints; ++i) {
      const int r = i < 4 ? i : kEyePan;
      const Joint &a = head.right.joints[r], &b = head.left.joints[r];
      stereo_effort_[i] = std::min(a.effort_limit, b.effort_limit);
      stereo_max_speed_[i] = std::min(a.velocity_limit, b.velocity_limit);
    }
  }

  // ---- commands (validate; throw std::invalid_argument naming the field) ------------------------

  // Look at a 3D point p [m, base frame] (iCub: lookAtFixationPoint).
  void look_at_point(const Vec3& p) {
    for (int i = 0; i < 3; ++i)
      if (!std::isfinite(p[i])) fail(std::string("point[") + std::to_string(i) + "]", p[i], "a finite number [m]");
    set_target(p);
  }

  // Look at gaze angles [rad] (iCub: lookAtAbsAngles / lookAtRelAngles). Absolute: in the gaze
  // frame A; relative: added to the current angles (the measured fixation's). The resulting
  // elevation must lie within [-pi/2, pi/2] and the vergence within (0, pi); the azimuth wraps.
  void look_at_angles(double azimuth, double elevation, double vergence, bool relative = false) {
    check_finite("azimuth", azimuth, "[rad]");
    check_finite("elevation", elevation, "[rad]");
    check_finite("vergence", vergence, "[rad]");
    GazeAngles a{azimuth, elevation, vergence};
    if (relative) {
      const Fixation f = fixation();
      if (!(std::isfinite(f.angles.azimuth) && std::isfinite(f.angles.elevation) && std::isfinite(f.angles.vergence)))
        fail("relative", 0.0, "a finite measured state (call update or set_state first)");
      a.azimuth += f.angles.azimuth;
      a.elevation += f.angles.elevation;
      a.vergence += f.angles.vergence;
    }
    a.azimuth = wrap_angle(a.azimuth);
    if (!(a.elevation >= -kPi / 2 && a.elevation <= kPi / 2))
      fail("elevation", a.elevation, relative ? "current + relative within [-pi/2, pi/2] [rad]" : "within [-pi/2, pi/2] [rad]");
    if (!(a.vergence > 0.0 && a.vergence < kPi))
      fail("vergence", a.vergence, relative ? "current + relative within (0, pi) [rad]" : "within (0, pi) [rad] (0: infinitely far)");
    set_target(point_of(a));
  }

  // Look at pixel (u, v) [px] of `eye`'s camera at depth z [m] (the camera-frame z of the point),
  // seen from the measured posture (iCub: lookAtMonoPixel).
  void look_at_pixel(Eye eye, double u, double v, double depth) {
    check_eye(eye);
    check_finite("u", u, "[px]");
    check_finite("v", v, "[px]");
    if (!(std::isfinite(depth) && depth > 0.0)) fail("depth", depth, "a finite number > 0 [m]");
    set_target(pixel_point(eye, u, v, depth, q_meas_));
  }

  // Hold neck joint `joint` (0 pitch, 1 roll, 2 yaw) at `value` [rad], within its limits
  // (iCub: blockNeckPitch / blockNeckRoll / blockNeckYaw).
  void block_neck(int joint, double value) { bind_neck_impl(joint, value, value, true); }

  // Keep neck joint `joint` within [lower, upper] [rad], a sub-range of its limits
  // (iCub: bindNeckPitch / bindNeckRoll / bindNeckYaw).
  void bind_neck(int joint, double lower, double upper) { bind_neck_impl(joint, lower, upper, false); }

  // Give neck joint `joint` its full range back (iCub: clearNeckPitch / ...).
  void clear_neck(int joint) {
    check_joint(joint);
    set_joint_range(joint, nominal_.right.joints[joint].lower, nominal_.right.joints[joint].upper);
  }

  // The current range of neck joint `joint` [rad] (its limits, or the block / bind).
  std::pair<double, double> neck_range(int joint) const {
    check_joint(joint);
    return {active_.right.joints[joint].lower, active_.right.joints[joint].upper};
  }
  bool neck_blocked(int joint) const {
    const auto r = neck_range(joint);
    return r.first == r.second;
  }

  void set_intrinsics(Eye eye, const Intrinsics& k) {
    check_eye(eye);
    const std::string e = std::string("intrinsics[") + eye_name(eye) + "].";
    if (!(std::isfinite(k.fx) && k.fx > 0.0)) fail(e + "fx", k.fx, "a finite number > 0 [px]");
    if (!(std::isfinite(k.fy) && k.fy > 0.0)) fail(e + "fy", k.fy, "a finite number > 0 [px]");
    check_finite(e + "cx", k.cx, "[px]");
    check_finite(e + "cy", k.cy, "[px]");
    camera_[static_cast<int>(eye)] = k;
  }
  const Intrinsics& intrinsics(Eye eye) const {
    check_eye(eye);
    return camera_[static_cast<int>(eye)];
  }

  // Forget the command: update() then holds the measured posture.
  void stop() noexcept {
    has_target_ = false;
    diff_.reset();
    diff6_.reset();
  }

  // Sets the measured state without a tick (for commands issued before the loop runs). Throws
  // std::invalid_argument if q or qd is not finite.
  void set_state(const StereoVector& q, const StereoVector& qd = StereoVector::Zero()) {
    for (int i = 0; i < kStereoJoints; ++i) {
      if (!std::isfinite(q[i])) fail(std::string("q[") + std::to_string(i) + "] (" + stereo_joint_name(i) + ")", q[i], "finite [rad]");
      if (!std::isfinite(qd[i])) fail(std::string("qd[") + std::to_string(i) + "] (" + stereo_joint_name(i) + ")", qd[i], "finite [rad/s]");
    }
    q_meas_ = q;
    qd_meas_ = qd;
  }

  // ---- the tick (noexcept, allocation-free) ---------------------------------------------------

  // The 6 joint references [rad] from the measured joints q [rad] and speeds qd [rad/s]. Without a
  // command it holds q. A non-finite q or qd leaves the state and the references unchanged (and
  // last_tick_valid() false).
  const StereoVector& update(const StereoVector& q, const StereoVector& qd) noexcept {
    tick_valid_ = q.allFinite() && qd.allFinite();
    if (!tick_valid_) return q_des_;
    q_meas_ = q;
    qd_meas_ = qd;
    if (!has_target_) {
      q_des_ = q;
      return q_des_;
    }
    const NeckVector neck = q.head<3>();
    last_ = solve(options_.eyes_on_measured_neck ? &neck : nullptr);
    q_des_ = last_.q;
    return q_des_;
  }

  // One tick for a 5-joint one-eye plant (neck pitch, roll, yaw, eye tilt, `eye`'s pan): q [rad],
  // qd [rad/s], the plant's joint-space mass matrix M and bias C(q, qd) qd + G(q) [N m]. The
  // references are the stereo ones mapped to that eye (pan = version -/+ vergence / 2), the eyes
  // solved on the measured neck; the torques come from smc_law with this controller's gains and
  // the eye model's effort limits. It does not touch the stereo state (update / motion_done).
  const TorqueTick& update_torques(Eye eye, const JointVector& q, const JointVector& qd, const JointMatrix& M,
                                   const JointVector& bias) noexcept {
    const bool right = eye != Eye::Left;
    const HeadModel& m = right ? active_.right : active_.left;
    torque_ = TorqueTick{};
    if (!(q.allFinite() && qd.allFinite())) {
      torque_.smc.valid = false;
      return torque_;
    }
    if (!has_target_) {
      torque_.q_des = q;
    } else {
      const NeckVector neck = q.head<3>();
      const StereoResult r = solve(options_.eyes_on_measured_neck ? &neck : nullptr);
      torque_.q_des = active_.eye_joints(r.q, right);
      torque_.q_des[kEyePan] = detail::clamp(torque_.q_des[kEyePan], m.joints[kEyePan].lower, m.joints[kEyePan].upper);
    }
    if (options_.feedforward) {
      JointVector max_step;
      for (int i = 0; i < kJoints; ++i) max_step[i] = m.joints[i].velocity_limit * dt_;
      const ReferenceDerivatives d = diff_.update(torque_.q_des, dt_, max_step);
      torque_.qd_des = d.qd;
      torque_.qdd_des = d.qdd;
      torque_.smc = smc_law(smc_, q, qd, torque_.q_des, M, bias, effort_limits(m), &torque_.qd_des, &torque_.qdd_des);
    } else {
      torque_.smc = smc_law(smc_, q, qd, torque_.q_des, M, bias, effort_limits(m));
    }
    return torque_;
  }

  // One torque tick for the 6-joint stereo head: update(q, qd) (so motion_done, fixation and the
  // references are this tick's), then, with feedforward, qd_des and qdd_des by differencing q_des
  // (ReferenceDifferentiatorN<6>), then smc_law_n<6> with M (6x6, both triangles) and
  // bias = C(q, qd) qd + G(q) in the stereo coordinates [N m]. `effort_limit` nullptr: the head's
  // (stereo_effort_limits()). A non-finite q or qd: smc.valid false, tau = 0.
  const StereoTorqueTick& update_stereo_torques(const StereoVector& q, const StereoVector& qd, const StereoMatrix& M,
                                                const StereoVector& bias,
                                                const StereoVector* effort_limit = nullptr) noexcept {
    stereo_torque_ = StereoTorqueTick{};
    update(q, qd);
    if (!tick_valid_) {
      stereo_torque_.q_des = q_des_;
      stereo_torque_.smc.valid = false;
      return stereo_torque_;
    }
    stereo_torque_.q_des = q_des_;
    const StereoVector& lim = effort_limit ? *effort_limit : stereo_effort_;
    if (options_.feedforward) {
      const StereoVector max_step = stereo_max_speed_ * dt_;
      const ReferenceDerivativesN<kStereoJoints> d = diff6_.update(q_des_, dt_, max_step);
      stereo_torque_.qd_des = d.qd;
      stereo_torque_.qdd_des = d.qdd;
      stereo_torque_.smc =
          smc_law_n<kStereoJoints>(smc_, q, qd, q_des_, M, bias, lim, &stereo_torque_.qd_des, &stereo_torque_.qdd_des);
    } else {
      stereo_torque_.smc = smc_law_n<kStereoJoints>(smc_, q, qd, q_des_, M, bias, lim);
    }
    return stereo_torque_;
  }

  // The stereo joints' effort limits [N m]: the neck's and the tilt's; version and vergence the
  // smaller of the two eye pans' (see the header comment).
  const StereoVector& stereo_effort_limits() const noexcept { return stereo_effort_; }

  // ---- outputs ----------------------------------------------------------------------------------

  // True when a command is active, both eyes' gaze errors at the measured posture are within
  // gaze_tol [rad] of what the goal posture achieves (0 when the target is reachable; the closest
  // gaze within limits otherwise) and every measured joint speed is below speed_tol [rad/s]
  // (iCub: checkMotionDone). Without a command: true when the joints are still.
  bool motion_done(double gaze_tol = 1e-3, double speed_tol = 1e-2) const {
    if (!(std::isfinite(gaze_tol) && gaze_tol >= 0.0)) fail("gaze_tol", gaze_tol, "a finite number >= 0 [rad]");
    if (!(std::isfinite(speed_tol) && speed_tol >= 0.0)) fail("speed_tol", speed_tol, "a finite number >= 0 [rad/s]");
    if (!(qd_meas_.cwiseAbs().maxCoeff() <= speed_tol)) return false;
    if (!has_target_) return true;
    double er, el;
    gaze_errors(q_meas_, &er, &el);
    return er <= goal_.gaze_error_right + gaze_tol && el <= goal_.gaze_error_left + gaze_tol;
  }

  // Gaze errors [rad] of each eye at posture q with respect to the commanded target
  // (kUndefinedError when the target sits at an eye's centre or there is no command).
  void gaze_errors(const StereoVector& q, double* right, double* left) const noexcept {
    *right = *left = kUndefinedError;
    if (!has_target_) return;
    const Frames fr = fk(active_.right, active_.eye_joints(q, true)), fl = fk(active_.left, active_.eye_joints(q, false));
    const Vec3 dr = target_ - fr.eye.p, dl = target_ - fl.eye.p;
    if (dr.norm() > 1e-12) *right = angle_between(fr.eye.R.col(2), dr);
    if (dl.norm() > 1e-12) *left = angle_between(fl.eye.R.col(2), dl);
  }

  // The fixation point and its angles at posture q (default: the measured one)
  // (iCub: getFixationPoint, getAngles).
  Fixation fixation(const StereoVector* q = nullptr) const noexcept {
    const StereoVector& qq = q ? *q : q_meas_;
    Fixation f;
    if (!qq.allFinite()) {
      f.angles = GazeAngles{kNaN, kNaN, kNaN};
      return f;
    }
    const Frames fr = fk(nominal_.right, nominal_.eye_joints(qq, true)), fl = fk(nominal_.left, nominal_.eye_joints(qq, false));
    const Vec3 u = fr.eye.R.col(2), w = fl.eye.R.col(2);
    // Closest points p + s u, q + t w; both must lie in front of the eyes.
    const Vec3 r = fr.eye.p - fl.eye.p;
    const double b = u.dot(w), d = u.dot(r), e = w.dot(r), den = 1.0 - b * b;
    if (den > 1e-300) {
      const double s = (b * e - d) / den, t = (e - b * d) / den;
      if (s > 0.0 && t > 0.0) {
        f.point = 0.5 * ((fr.eye.p + s * u) + (fl.eye.p + t * w));
        f.angles = angles_of(f.point);
        f.valid = true;
        return f;
      }
    }
    // Parallel (or diverging) axes: the fixation point is at infinity along the mean axis.
    const Vec3 m = R_A_.transpose() * (u + w);
    f.point = Vec3::Constant(std::numeric_limits<double>::infinity());
    f.angles.azimuth = std::atan2(m.x(), m.z());
    f.angles.elevation = std::atan2(-m.y(), std::hypot(m.x(), m.z()));
    f.angles.vergence = 0.0;
    return f;
  }

  // ---- conversions (pure) -----------------------------------------------------------------------

  // Angles of a point p [m, base frame] in the gaze frame A.
  GazeAngles angles_of(const Vec3& p) const noexcept {
    const Vec3 v = R_A_.transpose() * (p - origin_);
    GazeAngles a;
    a.azimuth = std::atan2(v.x(), v.z());
    a.elevation = std::atan2(-v.y(), std::hypot(v.x(), v.z()));
    a.vergence = 2.0 * std::atan2(half_baseline_, v.norm());
    return a;
  }

  // The point [m, base frame] with angles a (vergence in (0, pi)).
  Vec3 point_of(const GazeAngles& a) const noexcept {
    const double d = half_baseline_ / std::tan(0.5 * a.vergence);
    const double ce = std::cos(a.elevation);
    const Vec3 dir(ce * std::sin(a.azimuth), -std::sin(a.elevation), ce * std::cos(a.azimuth));
    return origin_ + d * (R_A_ * dir);
  }

  // The point [m, base frame] at pixel (u, v) and depth [m] of `eye`'s camera at stereo posture q.
  Vec3 pixel_point(Eye eye, double u, double v, double depth, const StereoVector& q) const noexcept {
    const bool right = eye != Eye::Left;
    const Intrinsics& k = camera_[right ? 0 : 1];
    const Frames f = fk(right ? nominal_.right : nominal_.left, nominal_.eye_joints(q, right));
    const Vec3 c((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
    return f.eye.p + depth * (f.eye.R * c);
  }

  // The pixel (u, v) [px] of point p [m, base frame] in `eye`'s camera at posture q, and its depth
  // [m] (<= 0: behind the camera; then u, v are meaningless).
  void project(Eye eye, const Vec3& p, const StereoVector& q, double* u, double* v, double* depth) const noexcept {
    const bool right = eye != Eye::Left;
    const Intrinsics& k = camera_[right ? 0 : 1];
    const Frames f = fk(right ? nominal_.right : nominal_.left, nominal_.eye_joints(q, right));
    const Vec3 c = f.eye.R.transpose() * (p - f.eye.p);
    *depth = c.z();
    *u = k.fx * c.x() / c.z() + k.cx;
    *v = k.fy * c.y() / c.z() + k.cy;
  }

  // ---- accessors --------------------------------------------------------------------------------
  bool has_target() const noexcept { return has_target_; }
  const Vec3& target() const noexcept { return target_; }           // [m, base frame]
  const StereoResult& goal() const noexcept { return goal_; }         // the posture the motion ends in
  const StereoResult& last() const noexcept { return last_; }         // the last tick's solve
  const StereoVector& reference() const noexcept { return q_des_; }   // the last tick's q_des [rad]
  const StereoVector& measured_q() const noexcept { return q_meas_; }
  const StereoVector& measured_qd() const noexcept { return qd_meas_; }
  bool last_tick_valid() const noexcept { return tick_valid_; }
  const StereoHead& head() const noexcept { return nominal_; }        // the full-range head
  const StereoHead& active_head() const noexcept { return active_; }  // with the blocks / binds
  const SmcParams& smc() const noexcept { return smc_; }
  const ControllerOptions& options() const noexcept { return options_; }
  double rate() const noexcept { return 1.0 / dt_; }
  const Vec3& gaze_origin() const noexcept { return origin_; }        // o_A [m]
  const Mat3& gaze_frame() const noexcept { return R_A_; }            // R_A (columns x_A, y_A, z_A)
  double half_baseline() const noexcept { return half_baseline_; }   // b [m]

 private:
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  [[noreturn]] static void fail(const std::string& field, double value, const std::string& allowed) {
    std::ostringstream os;
    os.precision(17);
    os << "GazeController: invalid " << field << " = " << value << "; allowed: " << allowed;
    throw std::invalid_argument(os.str());
  }
  static void check_finite(const std::string& field, double v, const char* unit) {
    if (!std::isfinite(v)) fail(field, v, std::string("a finite number ") + unit);
  }
  static void check_eye(Eye eye) {
    if (eye != Eye::Right && eye != Eye::Left) fail("eye", static_cast<double>(eye), "right (0) or left (1)");
  }
  static void check_joint(int joint) {
    if (joint < 0 || joint >= kNeckJoints) fail("joint", joint, "0 (neck_pitch), 1 (neck_roll) or 2 (neck_yaw)");
  }

  double lower(int i) const noexcept {
    return i < 4 ? active_.right.joints[i].lower : (i == kVersion ? active_.version_lower : active_.vergence_lower);
  }
  double upper(int i) const noexcept {
    return i < 4 ? active_.right.joints[i].upper : (i == kVersion ? active_.version_upper : active_.vergence_upper);
  }

  void bind_neck_impl(int joint, double lo, double hi, bool block) {
    check_joint(joint);
    const Joint& j = nominal_.right.joints[joint];
    const std::string range = "within the joint's limits [" + std::to_string(j.lower) + ", " + std::to_string(j.upper) + "] [rad]";
    if (block) {
      if (!(std::isfinite(lo) && lo >= j.lower && lo <= j.upper)) fail("value", lo, range);
    } else {
      if (!(std::isfinite(lo) && lo >= j.lower && lo <= j.upper)) fail("lower", lo, range);
      if (!(std::isfinite(hi) && hi >= j.lower && hi <= j.upper)) fail("upper", hi, range);
      if (!(lo <= hi)) fail("lower", lo, "<= upper (" + std::to_string(hi) + ") [rad]");
    }
    set_joint_range(joint, lo, hi);
  }

  void set_joint_range(int joint, double lo, double hi) noexcept {
    for (HeadModel* m : {&active_.right, &active_.left}) {
      m->joints[joint].lower = lo;
      m->joints[joint].upper = hi;
    }
    roll_narrowed_ = active_.right.joints[kNeckRoll].lower != nominal_.right.joints[kNeckRoll].lower ||
                     active_.right.joints[kNeckRoll].upper != nominal_.right.joints[kNeckRoll].upper;
    if (has_target_) goal_ = solve(nullptr);
  }

  void set_target(const Vec3& p) {
    target_ = p;
    has_target_ = true;
    goal_ = solve(nullptr);
  }

  // The stereo IK on the narrowed head; a narrowed roll that clamps is re-solved with it held.
  StereoResult solve(const NeckVector* neck) const noexcept {
    StereoResult r = solve_stereo(active_, target_, neck);
    if (roll_narrowed_ && (r.limited & 2u) && r.status != Status::InvalidInput && r.status != Status::TargetTooClose) {
      NeckOptions o;
      o.rule = NeckRule::FixedRoll;
      o.roll = r.q[kNeckRoll];
      const StereoResult h = solve_stereo(active_, target_, neck, o);
      if (h.status != Status::InvalidInput && h.status != Status::TargetTooClose) {
        r = h;
        r.limited |= 2u;
        if (r.status == Status::Ok) r.status = Status::NeckLimited;
      }
    }
    return r;
  }

  StereoHead nominal_, active_;
  SmcParams smc_;
  ControllerOptions options_;
  double dt_ = 1e-3;
  Intrinsics camera_[2];
  Vec3 origin_ = Vec3::Zero();
  Mat3 R_A_ = Mat3::Identity();
  double half_baseline_ = 0.0;
  bool roll_narrowed_ = false;
  bool has_target_ = false;
  bool tick_valid_ = true;
  Vec3 target_ = Vec3::Zero();
  StereoResult goal_, last_;
  StereoVector q_meas_ = StereoVector::Zero(), qd_meas_ = StereoVector::Zero(), q_des_ = StereoVector::Zero();
  ReferenceDifferentiator diff_;
  TorqueTick torque_;
  ReferenceDifferentiatorN<kStereoJoints> diff6_;
  StereoTorqueTick stereo_torque_;
  StereoVector stereo_effort_ = StereoVector::Zero(), stereo_max_speed_ = StereoVector::Zero();
};

}  // namespace gazectl
