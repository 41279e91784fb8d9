// gazectl: the gaze controller. One object a robot's loop (and every simulation) calls each
// tick: commands in (named after iCub's IGazeControl: lookAtFixationPoint, lookAtAbsAngles /
// lookAtRelAngles, lookAtMonoPixel, blockNeckPitch / bindNeckPitch / clearNeckPitch,
// checkMotionDone, getFixationPoint, getAngles), the measured motor joints in, joint references
// and motor torques out.
//
//   MonoGazeController c(icub());                 // or GazeController c(icub_stereo()) for both eyes
//   c.look_at_point(p);                           // validates, may throw; returns a CommandStatus
//   every tick:  const auto& u = c.update_torques({q, qd}, dt, M, bias);   // noexcept, allocation-free
//                (or c.update({q, qd}, dt) for a head driven by position / velocity references;
//                 dt the measured period [s]; without it, the nominal 1 / rate)
//
// One implementation for every head shape: BasicGazeController<Shape>, where the shape trait
// (shape::Mono, shape::Stereo below; shape::PanTilt in pan_tilt_controller.hpp) says what the
// controlled coordinates are, how they map to the motors, which IK solves them, and where each
// camera and the face are at a posture (Shape::frames). Nothing else differs between the shapes.
//
// Coordinates. The controller works in its control coordinates q (Mono: neck pitch, roll, yaw,
// eye tilt, eye pan; Stereo: neck pitch, roll, yaw, eye tilt, version, vergence). The robot has
// motors (Mono: the same 5; Stereo: ..., eye tilt, right eye pan, left eye pan), related by a
// constant map q_motor = T q (Stereo: pan_r = version - vergence / 2, pan_l = version + vergence / 2).
// Measurements, M, the bias and the output torques are in MOTOR coordinates, as a robot or a
// dynamics library (Pinocchio on the URDF) gives them; the law runs in control coordinates with
// M_c = T^T M T, b_c = T^T b, and its torque goes back to the motors as tau_m = T^-T tau_c, where
// each motor's effort limit is applied (a pan motor is never asked for more than its own limit).
//
// States (ros2_control's lifecycle): inactive -> active -> fault.
//  * A new controller is ACTIVE, as if activate() had been called at construction: its hold
//    posture is latched at the first valid measurement (the behaviour before the states existed).
//  * deactivate() (active -> inactive; e.g. motors off): the command is forgotten; each tick's
//    outputs hold where measured: q_ref = the measurement, qd_ref = 0, update_torques' tau = the
//    bias only (gravity compensation). activate() (inactive -> active): the next valid tick latches
//    the hold posture at ITS measurement and restarts the differentiators, the generators, the
//    delay ring and the speed filter (no spring-back to a posture latched before).
//  * fault: entered by the checks below, left only by reset() (-> inactive; then activate()). The
//    command stays on record while in fault (has_target(), target(), gaze_errors(): how far the
//    gaze is from it) but is not driven (has_command false); reset() forgets it.
//  * look_at_* in inactive or fault return CommandStatus::RefusedInactive / RefusedFault and change
//    nothing (invalid input still throws first); activate() / deactivate() in fault RefusedFault.
//    stop(), block / bind / clear_neck, set_intrinsics, set_state work in every state.
//
// The tick, in order:
//   0. The period: the measured one, clamped to [0.1, max_period] x nominal; a non-finite or <= 0
//      one is taken as nominal; either correction sets `period_ok = false`. Every integrator,
//      differentiator, generator, the jump check and the delay compensation use it.
//   1. Plausibility of the measurement: q, qd finite, every |qd_i| <= implausible_speed * the motor's
//      velocity limit, every q_i within its limits +- kImplausibleMargin, no jump (|q_i - the last
//      accepted q_i| <= velocity limit * the time since + jump_margin: a 0.3 rad glitch inside the
//      limits is one), and for update_torques M and the bias finite. Otherwise the tick keeps the
//      last valid output (references and torques), sets `measurement_ok = false` and `reason` (a
//      FaultReason, `reason_motor`), and the next valid tick continues from the new measurement;
//      after `hold_time` of rejected ticks (5 ms) the controller enters fault with that reason.
//      A runaway (|qd_i| > runaway_speed * the velocity limit for runaway_time, ticks with a
//      non-finite speed neither counting nor breaking the run) enters fault directly (a plant fault).
//      In fault, every tick: q_ref = the last accepted posture at fault entry (within the limits),
//      qd_ref = 0; update_torques: tau_i = b_i - D_i qd_i, b the caller's bias (the last finite
//      one; it stands for G(q): exact if the caller evaluates it at qd = 0), qd the latest finite
//      measured speed (limited to implausible_speed x the velocity limit), D_i = fault_damping *
//      effort_limit_i / velocity_limit_i (1 N m s/rad x fault_damping for an unlimited motor), at
//      most M_ii x min(1 / dt, fault_bandwidth) (dead-beat at most: a larger gain held over a period
//      makes a light eye oscillate between its effort limits; and the damper's bandwidth D/M must stay
//      below pi / 2 over the loop's delay, which the controller does not know: at the default 100 1/s
//      a measurement up to 15 ms late still brings the joint to rest; a dead-beat damper on a light
//      eye diverged behind a 5 ms delay), within each motor's effort limit. A law torque that is not finite enters fault too
//      (NonFiniteOutput): no output is ever non-finite.
//   2. The references: with a command, the IK (Shape::solve) from the target in the measured base
//      frame, the eyes solved on the measured neck (the paper's loop; with servo.lead, for the
//      target of lead ago, as old as that measurement, then led along its rate); a status the controller
//      cannot use (InvalidInput, a target inside the head) keeps the last valid references
//      (`ik_held`). Without a command (idle, or after stop()) the head holds a latched posture:
//      the measurement at activation, or after stop() where each joint comes to rest from its
//      measured state braking at velocity limit / stop_time (q + qd |qd| / 2a, within the limits;
//      the generators restart from the measured state toward it). It never takes the measured
//      joints as the reference (that lets a head sag under any gravity-model error).
//   3. The references from that goal (ControllerConfig::reference): the goal itself (Direct; with
//      feedforward, qd_des and qdd_des by differencing it: one ReferenceDifferentiatorN for the one
//      controlled chain), or a smooth reference for a servo-driven head: the paper's closed loop
//      on the nominal model (ClosedLoop) or iCub's minimum-jerk profiles (MinimumJerk).
//   4. update_torques: with ControllerConfig::observer_bandwidth the measured state is replaced by
//      an observer's estimate, and with ControllerConfig::delay it is predicted forward to
//      now (before 2.); then the law (the paper's sliding mode, or a computed-torque PD of the same
//      linear poles: control.hpp) with the caller's M and bias.
//
// A moving base: the measurement carries T_world_base (from the torso encoders and an IMU);
// commands are in the world frame (the base frame when the base does not move: identity). The IK
// takes the target in the measured base frame and levels the eye baseline against gravity
// (Level::Gravity: NeckOptions.up = R_world_base^T up_world) or the base's own vertical
// (Level::Base).
//
// Conventions (metres, radians, seconds, pixels):
//  * The gaze frame A used by the angle commands is fixed in the base frame: origin o_A the
//    cyclopean point at the zero posture (Stereo: the mid-point of the two eye centres; Mono: the
//    head-centre frame's origin), z_A straight ahead (the face direction at zero), x_A toward the
//    right eye (the baseline, made orthogonal to z_A), y_A = z_A x x_A (down). On iCub:
//    z_A = -x_root, x_A = +y_root, y_A = -z_root.
//  * Angles of a point p, v = R_A^T (p - o_A): azimuth = atan2(v_x, v_z) (> 0 toward the right eye),
//    elevation = atan2(-v_y, hypot(v_x, v_z)) (> 0 up), vergence = 2 atan2(b, |v|), b half the eye
//    baseline (Mono: the distance from o_A to the eye centre). iCub's distance-equivalent vergence:
//    it equals the vergence joint only straight ahead of o_A.
//  * Relative angles (lookAtRelAngles): added to the current angles (the measured fixation's).
//  * Cameras: pinhole, per eye; the camera frame is the eye frame (optical axis +z), u along its +x,
//    v along its +y (right and down on iCub at zero). A pixel (u, v) at depth z (camera-frame z)
//    is p = eye.p + z eye.R ((u - cx) / fx, (v - cy) / fy, 1). Default intrinsics: iCub's 320 x 240
//    cameras, fx = fy = 257 px, cx = 160, cy = 120 (a default, not a calibration).
//  * Pixel and relative commands use the measured posture (the last valid tick or set_state()).
//  * Block / bind a neck joint (0 pitch, 1 roll, 2 yaw): the controller's copy of the head has that
//    joint's limits narrowed; the IK clamps the neck and the eyes take over. A narrowed roll that
//    clamps is re-solved with the roll held (NeckRule::FixedRoll).
//  * look_at_direction(d): the gaze parallel to d (a target at infinity: a horizon, a star), by the
//    direction IK (solve_direction / solve_stereo_direction: exact, no parallax, vergence 0 with
//    two eyes); target() then reports the far point o + d * kDirectionDistance seen from the
//    cyclopean point o at the measured posture.
//
// motion_done(gaze_tol, speed_tol) checks the raw measured speed at one instant (an exact-sensing
// simulation); motion_settled() is the one for a real head: the gaze within settle_gaze_tol of the
// goal's and the low-passed speed within settle_speed_tol, both for settle_time (a 4096-count
// encoder differenced at 1 kHz has 1.5 rad/s of noise per count; the defaults settle on it).
//
// Thread safety: the tick and the direct commands (look_at_point, ..., stop, activate, ...) belong
// to one thread. Another thread (a middleware callback) hands commands to the tick with
// post(GazeCommand::point(p)) etc.: validated on its thread (throws on invalid input), queued in a
// lock-free ring (CommandMailbox), applied by the next tick in order; no lock the tick can block
// on, no allocation on valid input (tests/cpp/test_alloc.cpp, test_threads.cpp with
// ThreadSanitizer). One posting thread at a time. Copyable (a simulation runs on a copy; the copy's
// mailbox is empty). The tick and the commands on valid input do not allocate (only a thrown
// error's message does).
#pragma once

#include "gazectl/control.hpp"
#include "gazectl/minjerk.hpp"
#include "gazectl/servo.hpp"

#include <Eigen/Cholesky>
#include "gazectl/stereo.hpp"

#include <algorithm>
#include <array>
#include <atomic>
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

// The fixation point of two optical axes (eye positions p, q, unit directions u, w): the mid-point of
// their closest points, if both lie in front of the eyes; false for parallel or diverging axes.
inline bool fixation_point(const Vec3& p, const Vec3& u, const Vec3& q, const Vec3& w, Vec3* out) noexcept {
  const Vec3 r = p - q;
  const double b = u.dot(w), d = u.dot(r), e = w.dot(r), den = 1.0 - b * b;
  if (!(den > 1e-300)) return false;
  const double s = (b * e - d) / den, t = (e - b * d) / den;
  if (!(s > 0.0 && t > 0.0)) return false;
  *out = 0.5 * ((p + s * u) + (q + t * w));
  return true;
}

// The measured fixation: the mid-point of the closest points of the two optical axes (Mono: the
// eye's axis at the commanded target's distance).
struct Fixation {
  Vec3 point = Vec3::Zero();  // [m, world frame]; meaningful only if `valid`
  GazeAngles angles;          // of `point`; with parallel axes: vergence 0 and the mean axis's direction
  bool valid = false;         // false: parallel (or diverging) optical axes, or a non-finite state
};

// What "no side tilt" levels the eye baseline against on a moving base.
enum class Level : std::uint8_t {
  Base = 0,     // the base's (torso's) own vertical: the model's `up`
  Gravity = 1,  // the world's vertical seen in the measured base frame (a level camera horizon)
};

// The torque law of update_torques.
enum class TorqueLaw : std::uint8_t {
  SlidingMode = 0,       // the paper's (control.hpp smc_law_n)
  ComputedTorquePd = 1,  // a computed-torque PD with the same linear poles (control.hpp computed_torque_pd_n)
};

// How the references q_des, qd_des, qdd_des follow the IK's goal posture (the same for update and
// update_torques; a servo-driven head gets them per motor as q_ref, qd_ref).
enum class ReferenceMode : std::uint8_t {
  // q_des is the IK's solution at every tick (a step for a new target); qd_des, qdd_des by
  // differencing it with `feedforward`, else zero. What the paper's torque loop uses.
  Direct = 0,
  // The paper's closed loop as a reference generator: a virtual head with the nominal dynamics
  // under the law (S' = -k sw(S), S = (g' - r') + lambda (g - r), g the IK goal; g', g'' by
  // differencing with `feedforward`) integrated at the control rate with the acceleration held
  // over each period (exact for the double integrator), within the joint limits and velocity
  // limits. q_des = r: what a torque-controlled head under the paper's law would do, for a
  // position / velocity servo to follow. qd_des, qdd_des: its velocity and acceleration.
  ClosedLoop = 1,
  // iCub's production baseline (minjerk.hpp): each neck joint follows a minimum-jerk profile to
  // its goal in neck_time. The eyes follow their goal (solved on the measured neck, so they
  // counter-rotate while the neck turns: a VOR) directly, and every jump of it (a new target: a
  // step faster than the joint's velocity limit in one tick) is played out as a minimum-jerk
  // saccade of eye_time: q_des = goal - d, the offset d taking the jump and going to 0 along the
  // quintic.
  MinimumJerk = 2,
};

// The longest measurement delay update_torques can compensate [control ticks].
constexpr int kMaxDelayTicks = 128;

// The controller's state, in the sense of ros2_control's lifecycle (see the header comment).
enum class ControllerState : std::uint8_t {
  Inactive = 0,  // outputs hold where measured: q_ref = the measurement, qd_ref = 0, tau = the bias
  Active = 1,    // the gaze control
  Fault = 2,     // safe outputs (held posture / gravity compensation + damping) until reset()
};

// Why the controller rejected a measurement, or entered fault.
enum class FaultReason : std::uint8_t {
  None = 0,
  NonFinite = 1,       // q, qd or the base pose not finite
  OverSpeed = 2,       // |qd_i| > implausible_speed * velocity limit (a sensor fault)
  OutOfLimits = 3,     // q_i beyond its limits by more than kImplausibleMargin
  Jump = 4,            // |q_i - q_i(last accepted)| > velocity limit * elapsed + jump_margin
  BadModel = 5,        // update_torques: M or the bias not finite
  Runaway = 6,         // |qd_i| > runaway_speed * velocity limit for runaway_time (a plant fault)
  NonFiniteOutput = 7, // the law's torque was not finite (a degenerate M)
};

// The result of a command: applied, or refused because of the state.
enum class CommandStatus : std::uint8_t {
  Accepted = 0,
  RefusedInactive = 1,  // a look_at_* while inactive: call activate() first
  RefusedFault = 2,     // a look_at_* or activate() in fault: call reset(), then activate()
  BufferFull = 3,       // post(): kMailboxCapacity commands wait for the tick
  OutOfRange = 4,       // a posted relative angle command whose sum left the allowed range (dropped)
};

inline const char* state_name(ControllerState s) noexcept {
  switch (s) {
    case ControllerState::Inactive: return "inactive";
    case ControllerState::Active: return "active";
    case ControllerState::Fault: return "fault";
  }
  return "unknown";
}

inline const char* fault_reason_name(FaultReason r) noexcept {
  switch (r) {
    case FaultReason::None: return "none";
    case FaultReason::NonFinite: return "non_finite";
    case FaultReason::OverSpeed: return "over_speed";
    case FaultReason::OutOfLimits: return "out_of_limits";
    case FaultReason::Jump: return "jump";
    case FaultReason::BadModel: return "bad_model";
    case FaultReason::Runaway: return "runaway";
    case FaultReason::NonFiniteOutput: return "non_finite_output";
  }
  return "unknown";
}

inline const char* command_status_name(CommandStatus s) noexcept {
  switch (s) {
    case CommandStatus::Accepted: return "accepted";
    case CommandStatus::RefusedInactive: return "refused_inactive";
    case CommandStatus::RefusedFault: return "refused_fault";
    case CommandStatus::BufferFull: return "buffer_full";
    case CommandStatus::OutOfRange: return "out_of_range";
  }
  return "unknown";
}

// One command of the controller, as BasicGazeController::post() queues it (the direct methods
// build the same): a plain value, copied whole into the mailbox.
struct GazeCommand {
  enum class Kind : std::uint8_t {
    Point, Direction, Angles, Pixel, BlockNeck, BindNeck, ClearNeck, SetIntrinsics, Stop, Activate, Deactivate, Reset
  };
  Kind kind = Kind::Stop;
  Vec3 v = Vec3::Zero();  // Point: p [m]; Direction: d; Angles: (azimuth, elevation, vergence) [rad]; Pixel: (u, v, depth)
  double lo = 0.0, hi = 0.0;  // BlockNeck: the value; BindNeck: the range [rad]
  int joint = 0;
  Eye eye = Eye::Right;
  bool relative = false;  // Angles
  Intrinsics k;           // SetIntrinsics

  static GazeCommand of(Kind kind) noexcept {
    GazeCommand c;
    c.kind = kind;
    return c;
  }
  static GazeCommand point(const Vec3& p) noexcept { GazeCommand c = of(Kind::Point); c.v = p; return c; }
  static GazeCommand direction(const Vec3& d) noexcept { GazeCommand c = of(Kind::Direction); c.v = d; return c; }
  static GazeCommand angles(double az, double el, double ver, bool relative = false) noexcept {
    GazeCommand c = of(Kind::Angles);
    c.v = Vec3(az, el, ver);
    c.relative = relative;
    return c;
  }
  static GazeCommand pixel(Eye eye, double u, double v, double depth) noexcept {
    GazeCommand c = of(Kind::Pixel);
    c.eye = eye;
    c.v = Vec3(u, v, depth);
    return c;
  }
  static GazeCommand block(int joint, double value) noexcept { GazeCommand c = of(Kind::BlockNeck); c.joint = joint; c.lo = c.hi = value; return c; }
  static GazeCommand bind(int joint, double lower, double upper) noexcept {
    GazeCommand c = of(Kind::BindNeck);
    c.joint = joint;
    c.lo = lower;
    c.hi = upper;
    return c;
  }
  static GazeCommand clear(int joint) noexcept { GazeCommand c = of(Kind::ClearNeck); c.joint = joint; return c; }
  static GazeCommand intrinsics(Eye eye, const Intrinsics& k) noexcept { GazeCommand c = of(Kind::SetIntrinsics); c.eye = eye; c.k = k; return c; }
  static GazeCommand stop() noexcept { return of(Kind::Stop); }
  static GazeCommand activate() noexcept { return of(Kind::Activate); }
  static GazeCommand deactivate() noexcept { return of(Kind::Deactivate); }
  static GazeCommand reset() noexcept { return of(Kind::Reset); }
};

// The commands waiting for the tick: a single-producer single-consumer ring of whole commands (in
// the spirit of ros2_control's RealtimeBuffer, but no command is lost: block_neck then look_at
// both arrive). push (the commanding thread) and pop (the tick) never block and never allocate;
// a slot is published by a release store of the head index after the command is written, so the
// tick never sees a torn command. A copy starts empty (copy only while no thread posts).
constexpr int kMailboxCapacity = 64;
class CommandMailbox {
 public:
  CommandMailbox() = default;
  CommandMailbox(const CommandMailbox&) noexcept {}
  CommandMailbox& operator=(const CommandMailbox&) noexcept {
    head_.store(0);
    tail_.store(0);
    return *this;
  }
  bool push(const GazeCommand& c) noexcept {
    const unsigned h = head_.load(std::memory_order_relaxed);
    if (h - tail_.load(std::memory_order_acquire) >= unsigned(kMailboxCapacity)) return false;
    slots_[h % kMailboxCapacity] = c;
    head_.store(h + 1, std::memory_order_release);
    return true;
  }
  bool pop(GazeCommand* c) noexcept {
    const unsigned t = tail_.load(std::memory_order_relaxed);
    if (t == head_.load(std::memory_order_acquire)) return false;
    *c = slots_[t % kMailboxCapacity];
    tail_.store(t + 1, std::memory_order_release);
    return true;
  }

 private:
  std::atomic<unsigned> head_{0}, tail_{0};
  GazeCommand slots_[kMailboxCapacity];
};

// The controller's configuration: the law, the feedforward, the neck rule and the measurement checks.
struct ControllerConfig {
  SmcParams law;                    // gains and switching function (control.hpp; default: the paper's)
  bool feedforward = false;         // add qd_des, qdd_des by differencing q_des
  NeckOptions neck;                 // Neck_IK rule (no side tilt / fixed roll), passes
  Level level = Level::Gravity;     // on a moving base
  bool eyes_on_measured_neck = true;  // per tick, the eyes from the measured neck (else from the neck reference)
  bool torque_limits = true;        // clamp each motor's torque at its effort limit
  double implausible_speed = 10.0;  // a measured |qd_i| above this many times the velocity limit is rejected
  TorqueLaw torque_law = TorqueLaw::SlidingMode;
  ReferenceMode reference = ReferenceMode::Direct;
  double neck_time = kIcubNeckTrajectoryTime;  // [s] MinimumJerk: the neck's movement time
  double eye_time = kIcubEyesTrajectoryTime;   // [s] MinimumJerk: the eyes'
  // [s] a measurement delay to compensate in update_torques (0: none; rounded to whole ticks, at
  // most kMaxDelayTicks): the measured state, `delay` old, is predicted forward to now through the
  // caller's M and bias (at the measured state, held over the horizon) and the torques this
  // controller sent since (acceleration held per tick, as the plant saw them). The law, the IK and
  // measured_q() then use the prediction.
  double delay = 0.0;
  // [1/s] update_torques' state observer (0: off). The law, the IK and the prediction over `delay`
  // then start from an estimate, not from the measured state: an extended-state observer per
  // control coordinate (angle, rate and a lumped acceleration disturbance w: whatever the model
  // misses, friction, a mass error, the motor's speed line; a triple pole at this bandwidth, Euler
  // at the measured period) on the measured ANGLES at the measurement's time, driven by the torques
  // that plant felt then (those sent `delay` + 1 ticks ago) through the caller's M and bias; w also
  // enters the prediction. The measured velocity is not used: a differenced encoder's is one count
  // per period of noise (1.5 rad/s for 4096 counts at 1 kHz), which the law's damping would turn into
  // torque. Stable for bandwidth / rate up to ~0.6 (the discrete error dynamics); at most rate / 4.
  // The measurement checks (jump, speed, runaway) still judge the measurement itself.
  double observer_bandwidth = 0.0;
  ServoOptions servo;  // references a servo can follow, and the velocity command qd_cmd (servo.hpp)
  // ---- safety and real time (see "States, faults, periods" in the header comment) ----
  double hold_time = 0.005;    // [s] rejected measurements are held over at most this long, then: fault
  double jump_margin = 0.1;    // [rad] a jump: |q_i - q_i(last accepted)| > velocity limit * elapsed + this (+inf: off)
  double runaway_speed = 3.0;  // a measured |qd_i| above this many times the velocity limit ... (the law itself
                               // may exceed a URDF limit: 2.6x in a jittered min-jerk saccade, test_safety)
  double runaway_time = 0.005; // [s] ... for this long (consecutive ticks) is a runaway: fault
  double fault_damping = 1.0;  // in fault, D_i = this * effort_limit_i / velocity_limit_i [N m s / rad] ...
  double fault_bandwidth = 100.0;  // [1/s] ... at most M_ii * min(1 / dt, this): stable for a loop delay < pi / (2 * this)
  double stop_time = 0.1;      // [s] stop() brakes each joint from its velocity limit to rest in this time
  double max_period = 10.0;    // a measured period is clamped to [0.1, max_period] * the nominal one
  // motion_settled(): the gaze within settle_gaze_tol of the goal's and the low-passed speed (time
  // constant speed_filter_time) within settle_speed_tol, both for settle_time.
  double settle_gaze_tol = 5e-3;     // [rad]
  double settle_speed_tol = 0.1;     // [rad/s]
  double settle_time = 0.05;         // [s]
  double speed_filter_time = 0.05;   // [s]
};

// A measurement of the motor joints (and the base pose on a moving base).
template <int NM>
struct MeasurementN {
  Eigen::Matrix<double, NM, 1> q = Eigen::Matrix<double, NM, 1>::Zero();   // [rad]
  Eigen::Matrix<double, NM, 1> qd = Eigen::Matrix<double, NM, 1>::Zero();  // [rad/s]
  Transform T_world_base;  // [m] the base in the world (identity: a fixed base, world = base)
};

// One tick's output.
template <int N, int NM>
struct ControlTickN {
  using Vector = Eigen::Matrix<double, N, 1>;
  using MotorVector = Eigen::Matrix<double, NM, 1>;
  Vector q_des = Vector::Zero();          // [rad] references, control coordinates
  Vector qd_des = Vector::Zero();         // [rad/s] feedforward (zero without)
  Vector qdd_des = Vector::Zero();        // [rad/s^2] feedforward (zero without)
  MotorVector q_ref = MotorVector::Zero();   // [rad] the references per motor (T q_des)
  MotorVector qd_ref = MotorVector::Zero();  // [rad/s] per motor (T qd_des)
  MotorVector qd_cmd = MotorVector::Zero();  // [rad/s] a velocity servo's command, qd_ref + kp (q_ref - q) (servo.hpp)
  MotorVector tau = MotorVector::Zero();     // [N m] motor torques (update_torques; zero from update)
  Vector tau_control = Vector::Zero();    // [N m] the same as generalised forces T^T tau (control coordinates)
  Vector S = Vector::Zero();              // [rad/s] the sliding variable
  std::uint8_t saturated = 0;             // bit i: motor i's torque clamped at its effort limit
  Status status = Status::InvalidInput;   // the IK's status this tick (InvalidInput without a command)
  bool has_command = false;               // false: holding the latched posture
  bool ik_held = false;                   // true: the IK was unusable; the last valid references are kept
  bool measurement_ok = true;             // false: the measurement was rejected; this is the last valid output
  ControllerState state = ControllerState::Active;
  FaultReason reason = FaultReason::None;  // why this tick's measurement was rejected, or why in fault
  int reason_motor = -1;                   // the motor the reason is about (-1: none, or all)
  double period = 0.0;                     // [s] the period this tick used (the measured one, clamped)
  bool period_ok = true;                   // false: the given period was not finite, <= 0 or out of range
  bool settled = false;                    // motion_settled() after this tick
};

// The largest excursion of a measured angle beyond its limit still taken as plausible [rad].
constexpr double kImplausibleMargin = 0.5;
// The distance at which look_at_direction places its point [m].
constexpr double kDirectionDistance = 1e9;

// What the shape-generic code needs of a posture, base frame: eye e's camera frame (optical axis
// +z; pixel u along +x, v along +y) and the face (head-centre) frame (z forward, x toward the right).
struct GazeFrames {
  Transform eye, head_center;
};

namespace shape {

// The parts of a shape built on HeadModel chains (Mono, Stereo): eye e's chain is
// Derived::eye_model(h, e) at Derived::eye_joints(h, q, e).
template <class Derived>
struct HeadModelShape {
  using Neck = NeckVector;
  static constexpr int kNeck = kNeckJoints;  // block / bind: 0 neck_pitch, 1 neck_roll, 2 neck_yaw
  static const char* neck_joints_allowed() noexcept { return "0 (neck_pitch), 1 (neck_roll) or 2 (neck_yaw)"; }
  template <class Vector>
  static Neck neck_of(const Vector& q) noexcept {
    return q.template head<3>();
  }
  template <class Head, class Vector>
  static GazeFrames frames(const Head& h, const Vector& q, int e) noexcept {
    const Frames f = fk(Derived::eye_model(h, e), Derived::eye_joints(h, q, e));
    return GazeFrames{f.eye, f.head_center};
  }
  // Eye e's centre of rotation at posture q [m, base frame] (the gaze frame's baseline).
  template <class Head, class Vector>
  static Vec3 eye_centre(const Head& h, const Vector& q, int e) noexcept {
    const HeadModel& m = Derived::eye_model(h, e);
    return fk(m, Derived::eye_joints(h, q, e)).link[kEyeTilt].apply(m.ik.eye_center);
  }
  template <class Head>
  static const Vec3& up(const Head& h) noexcept {
    return Derived::eye_model(h, 0).up;
  }
  // The neck roll narrowed by a block / bind (the IK then holds it: NeckRule::FixedRoll).
  template <class Head>
  static bool roll_narrowed(const Head& active, const Head& nominal) noexcept {
    const Joint &a = Derived::neck_joint(active, kNeckRoll), &n = Derived::neck_joint(nominal, kNeckRoll);
    return a.lower != n.lower || a.upper != n.upper;
  }
};

// The parts of a shape whose head keeps its motors in one array `joints`, control coordinates =
// motors (Mono, PanTilt).
struct JointArrayShape {
  template <class Head>
  static double lower(const Head& h, int i) noexcept { return h.joints[i].lower; }
  template <class Head>
  static double upper(const Head& h, int i) noexcept { return h.joints[i].upper; }
  template <class Head>
  static const Joint& motor(const Head& h, int i) noexcept { return h.joints[i]; }
  template <class Head>
  static void set_neck_range(Head* h, int j, double lo, double hi) noexcept {
    h->joints[j].lower = lo;
    h->joints[j].upper = hi;
  }
  template <class Head>
  static const Joint& neck_joint(const Head& h, int j) noexcept { return h.joints[j]; }
  // The velocity limit of each control coordinate [rad/s] (the feedforward's step threshold).
  template <class Head>
  static double speed_limit(const Head& h, int i) noexcept { return h.joints[i].velocity_limit; }
};

// One eye: the 5 joints of a HeadModel, control coordinates = motors.
struct Mono : HeadModelShape<Mono>, JointArrayShape {
  static constexpr int kJoints = 5, kMotors = 5, kEyes = 1;
  using Head = HeadModel;
  using Result = GazeResult;
  using Vector = JointVector;
  using MotorVector = JointVector;
  using MotorMatrix = Eigen::Matrix<double, 5, 5>;

  static const char* joint_name(int i) noexcept { return gazectl::joint_name(i); }
  static const char* motor_name(int i) noexcept { return gazectl::joint_name(i); }
  static const HeadModel& eye_model(const Head& h, int) noexcept { return h; }
  static JointVector eye_joints(const Head&, const Vector& q, int) noexcept { return q; }
  static Eye eye(const Head& h, int) noexcept { return h.eye_side; }
  static int eye_index(const Head& h, Eye e) noexcept { return eye(h, 0) == e ? 0 : -1; }
  // The IK toward a point, or along a direction; from the measured neck if one is given.
  static Result solve(const Head& h, const Vec3& t, const NeckVector* neck, const NeckOptions& o,
                      bool direction = false) noexcept {
    if (direction) return neck ? solve_direction(h, t, *neck, o) : solve_direction(h, t, o);
    return neck ? gazectl::solve(h, t, *neck, o) : gazectl::solve(h, t, o);
  }
  // The IK result can drive the joints.
  static bool usable(const Result& r) noexcept {
    return r.status == Status::Ok || r.status == Status::NeckLimited || r.status == Status::GazeUnreachable;
  }
  static double goal_gaze_error(const Result& r, int) noexcept { return r.gaze_error; }
  static Vector to_control(const MotorVector& m) noexcept { return m; }
  static MotorVector to_motors(const Vector& q) noexcept { return q; }
  // Motor torques from generalised forces (T^-T) and back (T^T).
  static MotorVector torque_to_motors(const Vector& tau) noexcept { return tau; }
  static Vector torque_to_control(const MotorVector& tau) noexcept { return tau; }
  static Eigen::Matrix<double, 5, 5> mass_to_control(const MotorMatrix& M) noexcept { return M; }
};

// Both eyes: the 6 joints of a StereoHead (shared tilt, version, vergence); 6 motors with the two pans.
struct Stereo : HeadModelShape<Stereo> {
  static constexpr int kJoints = 6, kMotors = 6, kEyes = 2;
  using Head = StereoHead;
  using Result = StereoResult;
  using Vector = StereoVector;
  using MotorVector = StereoVector;
  using MotorMatrix = Eigen::Matrix<double, 6, 6>;

  static const char* joint_name(int i) noexcept { return stereo_joint_name(i); }
  static const char* motor_name(int i) noexcept {
    static const char* names[6] = {"neck_pitch", "neck_roll", "neck_yaw", "eye_tilt", "eye_pan_right", "eye_pan_left"};
    return (i >= 0 && i < 6) ? names[i] : "unknown";
  }
  static const HeadModel& eye_model(const Head& h, int e) noexcept { return e == 0 ? h.right : h.left; }
  static JointVector eye_joints(const Head& h, const Vector& q, int e) noexcept { return h.eye_joints(q, e == 0); }
  static Eye eye(const Head&, int e) noexcept { return e == 0 ? Eye::Right : Eye::Left; }
  static int eye_index(const Head&, Eye e) noexcept { return e == Eye::Right ? 0 : (e == Eye::Left ? 1 : -1); }
  static double lower(const Head& h, int i) noexcept {
    return i < 4 ? h.right.joints[i].lower : (i == kVersion ? h.version_lower : h.vergence_lower);
  }
  static double upper(const Head& h, int i) noexcept {
    return i < 4 ? h.right.joints[i].upper : (i == kVersion ? h.version_upper : h.vergence_upper);
  }
  static const Joint& motor(const Head& h, int i) noexcept {
    return i < 4 ? h.right.joints[i] : (i == 4 ? h.right.joints[kEyePan] : h.left.joints[kEyePan]);
  }
  static void set_neck_range(Head* h, int j, double lo, double hi) noexcept {
    for (HeadModel* m : {&h->right, &h->left}) {
      m->joints[j].lower = lo;
      m->joints[j].upper = hi;
    }
  }
  static const Joint& neck_joint(const Head& h, int j) noexcept { return h.right.joints[j]; }
  static Result solve(const Head& h, const Vec3& t, const NeckVector* neck, const NeckOptions& o,
                      bool direction = false) noexcept {
    if (direction) return neck ? solve_stereo_direction(h, t, *neck, o) : solve_stereo_direction(h, t, o);
    return neck ? solve_stereo(h, t, *neck, o) : solve_stereo(h, t, o);
  }
  // A target nearer than the largest vergence allows still gives useful references (the eyes
  // converge as far as they can: limited bit 5); a target inside the head does not.
  static bool usable(const Result& r) noexcept {
    return r.status == Status::Ok || r.status == Status::NeckLimited || r.status == Status::GazeUnreachable ||
           (r.status == Status::TargetTooClose && (r.limited & 32u));
  }
  static double goal_gaze_error(const Result& r, int e) noexcept { return e == 0 ? r.gaze_error_right : r.gaze_error_left; }
  static Vector to_control(const MotorVector& m) noexcept {
    Vector q = m;
    q[kVersion] = 0.5 * (m[4] + m[5]);
    q[kVergence] = m[5] - m[4];
    return q;
  }
  static MotorVector to_motors(const Vector& q) noexcept {
    MotorVector m = q;
    m[4] = q[kVersion] - 0.5 * q[kVergence];
    m[5] = q[kVersion] + 0.5 * q[kVergence];
    return m;
  }
  static MotorVector torque_to_motors(const Vector& tau) noexcept {  // T^-T
    MotorVector m = tau;
    m[4] = 0.5 * tau[kVersion] - tau[kVergence];
    m[5] = 0.5 * tau[kVersion] + tau[kVergence];
    return m;
  }
  static Vector torque_to_control(const MotorVector& tau) noexcept {  // T^T
    Vector c = tau;
    c[kVersion] = tau[4] + tau[5];
    c[kVergence] = 0.5 * (tau[5] - tau[4]);
    return c;
  }
  static Eigen::Matrix<double, 6, 6> mass_to_control(const MotorMatrix& M) noexcept {  // T^T M T
    Eigen::Matrix<double, 6, 6> T = Eigen::Matrix<double, 6, 6>::Identity();
    T(4, 4) = 1.0;
    T(4, 5) = -0.5;
    T(5, 4) = 1.0;
    T(5, 5) = 0.5;
    return T.transpose() * M * T;
  }
  // Version (the pans' mean) moves as fast as the slower pan; vergence (their difference) twice that.
  static double speed_limit(const Head& h, int i) noexcept {
    if (i < 4) return h.right.joints[i].velocity_limit;
    const double pan = std::min(h.right.joints[kEyePan].velocity_limit, h.left.joints[kEyePan].velocity_limit);
    return i == kVersion ? pan : 2.0 * pan;
  }
};

}  // namespace shape

template <class Shape>
class BasicGazeController {
 public:
  using ShapeType = Shape;
  static constexpr int N = Shape::kJoints;
  static constexpr int NM = Shape::kMotors;
  static constexpr int kEyes = Shape::kEyes;
  using Head = typename Shape::Head;
  using Result = typename Shape::Result;
  using Vector = Eigen::Matrix<double, N, 1>;
  using MotorVector = Eigen::Matrix<double, NM, 1>;
  using MotorMatrix = Eigen::Matrix<double, NM, NM>;
  using Measurement = MeasurementN<NM>;
  using Tick = ControlTickN<N, NM>;

  // `head` must have passed finalize(); throws std::invalid_argument naming a bad field.
  explicit BasicGazeController(const Head& head, const ControllerConfig& config = {}, double rate = 1000.0)
      : nominal_(head), active_(head), config_(config) {
    gazectl::validate(config_.law);
    if (!(std::isfinite(rate) && rate > 0.0)) fail("rate", rate, "a finite number > 0 [Hz]");
    if (!(std::isfinite(config_.implausible_speed) && config_.implausible_speed > 0.0))
      fail("implausible_speed", config_.implausible_speed, "a finite number > 0 (times the velocity limit)");
    if (!std::isfinite(config_.neck.roll)) fail("neck.roll", config_.neck.roll, "a finite number [rad]");
    if (Shape::kNeck == kNeckJoints && config_.neck.rule == NeckRule::FixedRoll &&
        !(config_.neck.roll >= lower(kNeckRoll) && config_.neck.roll <= upper(kNeckRoll)))
      fail("neck.roll", config_.neck.roll, "within the neck roll limits [" + std::to_string(lower(kNeckRoll)) + ", " +
                                                std::to_string(upper(kNeckRoll)) + "] rad");
    if (config_.neck.passes < 1 || config_.neck.passes > kMaxNeckPasses)
      fail("neck.passes", config_.neck.passes, "an integer in [1, " + std::to_string(kMaxNeckPasses) + "]");
    dt_ = dt_nominal_ = 1.0 / rate;
    const auto nonneg = [](const char* f, double v, const char* allowed) {
      if (!(std::isfinite(v) && v >= 0.0)) fail(f, v, allowed);
    };
    const auto positive = [](const char* f, double v, const char* allowed) {
      if (!(std::isfinite(v) && v > 0.0)) fail(f, v, allowed);
    };
    nonneg("hold_time", config_.hold_time, "a finite number >= 0 [s] (0: fault at the first rejected measurement)");
    if (!(config_.jump_margin > 0.0))
      fail("jump_margin", config_.jump_margin, "a number > 0 [rad] (+inf: no jump check, for a kinematic test that teleports)");
    positive("runaway_speed", config_.runaway_speed, "a finite number > 0 (times the velocity limit)");
    positive("runaway_time", config_.runaway_time, "a finite number > 0 [s]");
    nonneg("fault_damping", config_.fault_damping, "a finite number >= 0 (times effort limit / velocity limit)");
    positive("fault_bandwidth", config_.fault_bandwidth, "a finite number > 0 [1/s] (the fault damper's D / M at most)");
    positive("stop_time", config_.stop_time, "a finite number > 0 [s]");
    if (!(std::isfinite(config_.max_period) && config_.max_period >= 1.0))
      fail("max_period", config_.max_period, "a finite number >= 1 (times the nominal period 1 / rate)");
    nonneg("settle_gaze_tol", config_.settle_gaze_tol, "a finite number >= 0 [rad]");
    nonneg("settle_speed_tol", config_.settle_speed_tol, "a finite number >= 0 [rad/s]");
    nonneg("settle_time", config_.settle_time, "a finite number >= 0 [s]");
    positive("speed_filter_time", config_.speed_filter_time, "a finite number > 0 [s]");
    const auto law = static_cast<unsigned>(config_.torque_law), ref = static_cast<unsigned>(config_.reference);
    if (law > 1u) fail("torque_law", law, "0 (sliding mode) or 1 (computed-torque PD)");
    if (ref > 2u) fail("reference", ref, "0 (direct), 1 (closed loop) or 2 (minimum jerk)");
    if (!(std::isfinite(config_.neck_time) && config_.neck_time > 0.0))
      fail("neck_time", config_.neck_time, "a finite number > 0 [s]");
    if (!(std::isfinite(config_.eye_time) && config_.eye_time > 0.0))
      fail("eye_time", config_.eye_time, "a finite number > 0 [s]");
    for (int i = 0; i < N; ++i) mj_[i].set_duration(i < kNeckJoints ? config_.neck_time : config_.eye_time);
    if (!(std::isfinite(config_.delay) && config_.delay >= 0.0 && config_.delay * rate <= kMaxDelayTicks + 0.5))
      fail("delay", config_.delay, "a finite number in [0, " + std::to_string(kMaxDelayTicks) + " / rate] [s]");
    delay_ticks_ = static_cast<int>(std::lround(config_.delay * rate));
    if (!(std::isfinite(config_.observer_bandwidth) && config_.observer_bandwidth >= 0.0 &&
          config_.observer_bandwidth <= 0.25 * rate))
      fail("observer_bandwidth", config_.observer_bandwidth, "a finite number in [0, rate / 4] [1/s] (0: off)");
    if (config_.observer_bandwidth > 0.0 && delay_ticks_ + 1 > kMaxDelayTicks)
      fail("delay", config_.delay, "at most " + std::to_string(kMaxDelayTicks - 1) + " / rate [s] with the observer");
    gazectl::validate(config_.servo, dt_);
    if (config_.servo.lead * rate > kLeadHistory - 1 + 0.5)
      fail("servo.lead", config_.servo.lead, "at most " + std::to_string(kLeadHistory - 1) + " ticks (" +
                                                 std::to_string(kLeadHistory - 1) + " / rate) [s]");
    lead_ticks_ = static_cast<int>(std::lround(config_.servo.lead * rate));
    for (int i = 0; i < NM; ++i) {
      const Joint& j = Shape::motor(head, i);
      const std::string f = std::string("motor[") + std::to_string(i) + "] (" + Shape::motor_name(i) + ")";
      if (!(j.effort_limit > 0.0)) fail(f + ".effort_limit", j.effort_limit, "a number > 0 [N m] or +inf (no limit)");
      if (!(j.velocity_limit > 0.0)) fail(f + ".velocity_limit", j.velocity_limit, "> 0 [rad/s]");
      effort_[i] = config_.torque_limits ? j.effort_limit : std::numeric_limits<double>::infinity();
      motor_speed_[i] = j.velocity_limit;
      motor_lower_[i] = j.lower;
      motor_upper_[i] = j.upper;
      fault_effort_[i] = j.effort_limit;
      damping_[i] = config_.fault_damping * (std::isfinite(j.effort_limit) ? j.effort_limit : 1.0) / j.velocity_limit;
    }
    for (int i = 0; i < N; ++i) speed_[i] = Shape::speed_limit(head, i);
    max_step_ = speed_ * dt_;
    // The gaze frame A from the zero posture.
    const Vector z = Vector::Zero();
    Vec3 centre[2];
    for (int e = 0; e < kEyes; ++e) centre[e] = Shape::eye_centre(head, z, e);
    const GazeFrames f0 = Shape::frames(head, z, 0);
    const Vec3 zf = f0.head_center.R.col(2).normalized();
    Vec3 xr;
    if (kEyes == 2) {
      origin_ = 0.5 * (centre[0] + centre[1]);
      xr = centre[0] - centre[1];
    } else {
      origin_ = f0.head_center.p;
      xr = f0.head_center.R.col(0);  // the head-centre frame's x points to the robot's right, for either eye's model
    }
    half_baseline_ = kEyes == 2 ? 0.5 * (centre[0] - centre[1]).norm() : (centre[0] - origin_).norm();
    if (!(half_baseline_ > 1e-6)) fail("head", half_baseline_, "eye centres at least 1e-6 m from the cyclopean point");
    xr -= xr.dot(zf) * zf;
    if (!(xr.norm() > 1e-9)) fail("head", 0.0, "a baseline not parallel to the face direction");
    xr.normalize();
    R_A_.col(0) = xr;
    R_A_.col(1) = zf.cross(xr);
    R_A_.col(2) = zf;
    world_up_ = Shape::up(head);
    for (int i = 0; i < N; ++i) q_meas_[i] = detail::clamp(0.0, lower(i), upper(i));
    qd_meas_.setZero();
    hold_ = q_meas_;
    tick_.q_des = hold_;
    tick_.q_ref = Shape::to_motors(hold_);
  }

  // ---- commands (validate; throw std::invalid_argument naming the field) ------------------------
  // Each is one GazeCommand: validated on the calling thread (validate), then applied (apply,
  // noexcept). These methods apply it at once (the tick's thread); post() queues it for the next
  // tick from another thread.

  // Look at a point p [m, world frame] (iCub: lookAtFixationPoint).
  CommandStatus look_at_point(const Vec3& p) { return execute(GazeCommand::point(p)); }
  // Look along a direction d [world frame, any non-zero length]: the gaze parallel to d (a target at
  // infinity). See the header comment.
  CommandStatus look_at_direction(const Vec3& d) { return execute(GazeCommand::direction(d)); }
  // Look at gaze angles [rad] (iCub: lookAtAbsAngles / lookAtRelAngles); see the header comment.
  CommandStatus look_at_angles(double azimuth, double elevation, double vergence, bool relative = false) {
    return execute(GazeCommand::angles(azimuth, elevation, vergence, relative));
  }
  // Look at pixel (u, v) [px] of `eye`'s camera at depth z [m] (the camera-frame z of the point),
  // seen from the measured posture (iCub: lookAtMonoPixel).
  CommandStatus look_at_pixel(Eye eye, double u, double v, double depth) {
    return execute(GazeCommand::pixel(eye, u, v, depth));
  }
  // Hold neck joint `joint` (0 pitch, 1 roll, 2 yaw) at `value` [rad], within its limits.
  void block_neck(int joint, double value) { execute(GazeCommand::block(joint, value)); }
  // Keep neck joint `joint` within [lower, upper] [rad], a sub-range of its limits.
  void bind_neck(int joint, double lower, double upper) { execute(GazeCommand::bind(joint, lower, upper)); }
  // Give neck joint `joint` its full range back.
  void clear_neck(int joint) { execute(GazeCommand::clear(joint)); }
  void set_intrinsics(Eye eye, const Intrinsics& k) { execute(GazeCommand::intrinsics(eye, k)); }

  // A command now, on the tick's thread: validated, applied. A relative angle command whose sum
  // with the current angles leaves the allowed range throws here.
  CommandStatus execute(const GazeCommand& c) {
    validate(c);
    GazeAngles a;
    if (c.kind == GazeCommand::Kind::Angles && c.relative && state_ == ControllerState::Active && !compose(c, &a)) {
      if (!(a.elevation >= -kPi / 2 && a.elevation <= kPi / 2))
        fail("elevation", a.elevation, "current + relative within [-pi/2, pi/2] [rad]");
      fail("vergence", a.vergence, "current + relative within (0, pi) [rad]");
    }
    return apply(c);
  }

  // A command from another thread (a middleware callback) while the tick runs: validated here
  // (throws on invalid input, like the methods above; nothing else of the controller is read),
  // then queued in a lock-free single-producer ring (CommandMailbox: no lock, no allocation on
  // either side); the next tick applies every queued command in order before anything else
  // (one the state refuses there — a look_at_* while inactive or in fault, activate() in fault —
  // or a relative angle command out of range there is dropped: commands_dropped()). BufferFull
  // when kMailboxCapacity commands wait. One posting thread at a time.
  CommandStatus post(const GazeCommand& c) {
    validate(c);
    return mailbox_.push(c) ? CommandStatus::Accepted : CommandStatus::BufferFull;
  }
  long commands_applied() const noexcept { return applied_; }  // posted commands the ticks applied
  long commands_dropped() const noexcept { return dropped_; }  // ... and dropped (refused or out of range there)

  // The current range of neck joint `joint` [rad] (its limits, or the block / bind).
  std::pair<double, double> neck_range(int joint) const {
    check_joint(joint);
    const Joint& j = Shape::neck_joint(active_, joint);
    return {j.lower, j.upper};
  }
  bool neck_blocked(int joint) const {
    const auto r = neck_range(joint);
    return r.first == r.second;
  }

  const Intrinsics& intrinsics(Eye eye) const {
    check_eye(eye);
    return camera_[Shape::eye_index(nominal_, eye)];
  }

  // Forget the command and bring the head to rest: at the next valid tick each joint's hold
  // posture becomes where it stops from its MEASURED state, braking at speed limit / stop_time
  // (q + qd |qd| / (2 a), within the limits), and the reference generators restart from the
  // measured state toward it. Allowed in every state (inactive, fault: nothing to stop).
  CommandStatus stop() noexcept {
    has_target_ = false;
    direction_ = false;
    stop_pending_ = true;
    return CommandStatus::Accepted;
  }

  // ---- the state machine (see the header comment) ---------------------------------------------

  // inactive -> active: at the next valid tick the hold posture is latched at THAT measurement
  // and the differentiators, generators, delay ring and filters restart. Active: nothing to do.
  // Fault: refused (reset() first).
  CommandStatus activate() noexcept {
    if (state_ == ControllerState::Fault) return CommandStatus::RefusedFault;
    if (state_ == ControllerState::Inactive) {
      state_ = ControllerState::Active;
      latched_ = false;
      has_target_ = direction_ = false;
    }
    return CommandStatus::Accepted;
  }
  // active -> inactive: the command is forgotten; the outputs hold where measured (q_ref the
  // measurement, qd_ref 0; update_torques: tau = the bias, gravity compensation only). Fault: refused.
  CommandStatus deactivate() noexcept {
    if (state_ == ControllerState::Fault) return CommandStatus::RefusedFault;
    state_ = ControllerState::Inactive;
    has_target_ = direction_ = false;
    stop_pending_ = false;
    return CommandStatus::Accepted;
  }
  // fault -> inactive (the only way out of fault); the command is forgotten, the jump check
  // restarts. Other states: nothing.
  CommandStatus reset() noexcept {
    if (state_ == ControllerState::Fault) {
      state_ = ControllerState::Inactive;
      has_target_ = direction_ = false;
      fault_reason_ = FaultReason::None;
      fault_motor_ = -1;
      since_valid_ = overspeed_for_ = 0.0;
      have_last_ = false;
      lead_n_ = 0;
    }
    return CommandStatus::Accepted;
  }
  ControllerState state() const noexcept { return state_; }
  FaultReason fault_reason() const noexcept { return fault_reason_; }  // None unless in fault
  int fault_motor() const noexcept { return fault_motor_; }            // -1: none, or not one motor

  // Sets the measured state without a tick (for commands issued before the loop runs): motor
  // joints q [rad], qd [rad/s], and the base pose. Throws std::invalid_argument if not finite.
  void set_state(const Measurement& m) {
    for (int i = 0; i < NM; ++i) {
      const std::string j = std::string("[") + std::to_string(i) + "] (" + Shape::motor_name(i) + ")";
      if (!std::isfinite(m.q[i])) fail("q" + j, m.q[i], "finite [rad]");
      if (!std::isfinite(m.qd[i])) fail("qd" + j, m.qd[i], "finite [rad/s]");
    }
    if (!(m.T_world_base.R.allFinite() && m.T_world_base.p.allFinite()))
      fail("T_world_base", 0.0, "a finite rigid transform");
    accept(m);
  }
  // set_state() is also the reference of the next tick's jump check (a deliberate teleport).

  // ---- the tick (noexcept, allocation-free) ---------------------------------------------------

  // The references (q_des, qd_des, qdd_des; per motor q_ref, qd_ref) from a measurement, for a head
  // driven by position / velocity servos, `period` [s] after the last tick (the measured period;
  // see the header comment for invalid ones). tau stays zero.
  const Tick& update(const Measurement& m, double period) noexcept {
    if (begin_tick(m, period, nullptr, nullptr)) {
      references();
      tick_.tau.setZero();
      tick_.tau_control.setZero();
      tick_.S.setZero();
      tick_.saturated = 0;
      if (tick_.q_ref.allFinite() && tick_.qd_ref.allFinite()) {
        update_settled();
      } else {
        enter_fault(FaultReason::NonFiniteOutput, -1);
        hold_output(q_fault_, nullptr, false);
      }
    }
    return end_tick();
  }
  // The same at the nominal period 1 / rate.
  const Tick& update(const Measurement& m) noexcept { return update(m, dt_nominal_); }

  // The references and the law's motor torques, with the mass matrix M (both triangles) and the
  // bias C(q, qd) qd + G(q) of the motor joints at the measured state [N m].
  // With ControllerConfig::delay, the measurement is first predicted forward (see there).
  const Tick& update_torques(const Measurement& m, double period, const MotorMatrix& M, const MotorVector& bias) noexcept {
    if (begin_tick(m, period, &M, &bias)) law(M, bias);
    remember_torque();  // a rejected tick: the plant gets the last output again
    return end_tick();
  }
  // The same at the nominal period 1 / rate.
  const Tick& update_torques(const Measurement& m, const MotorMatrix& M, const MotorVector& bias) noexcept {
    return update_torques(m, dt_nominal_, M, bias);
  }

 private:
  // The active tick's references and torques (the measurement accepted, M and bias finite).
  void law(const MotorMatrix& M, const MotorVector& bias) noexcept {
    const Vector b = Shape::torque_to_control(bias);
    const auto Mc = Shape::mass_to_control(M);
    if (config_.observer_bandwidth > 0.0 || delay_ticks_ > 0) {
      const Eigen::LDLT<Eigen::Matrix<double, N, N>> ldlt(Mc);
      if (ldlt.info() == Eigen::Success) {
        if (config_.observer_bandwidth > 0.0) observe(ldlt, b);
        if (delay_ticks_ > 0) predict(ldlt, b);
      }
    }
    references();
    const Vector inf = Vector::Constant(std::numeric_limits<double>::infinity());
    // The generators' own velocity and acceleration are always fed forward; Direct's only with `feedforward`.
    const bool ff = config_.feedforward || config_.reference != ReferenceMode::Direct;
    const Vector* qd_ff = ff ? &tick_.qd_des : nullptr;
    const Vector* qdd_ff = ff ? &tick_.qdd_des : nullptr;
    const SmcOutputN<N> u =
        config_.torque_law == TorqueLaw::SlidingMode
            ? smc_law_n<N>(config_.law, q_meas_, qd_meas_, tick_.q_des, Mc, b, inf, qd_ff, qdd_ff)
            : computed_torque_pd_n<N>(config_.law, q_meas_, qd_meas_, tick_.q_des, Mc, b, inf, qd_ff, qdd_ff);
    tick_.S = u.S;
    tick_.tau = Shape::torque_to_motors(u.tau);
    tick_.saturated = 0;
    for (int i = 0; i < NM; ++i) {
      if (tick_.tau[i] > effort_[i]) {
        tick_.tau[i] = effort_[i];
        tick_.saturated |= static_cast<std::uint8_t>(1u << i);
      } else if (tick_.tau[i] < -effort_[i]) {
        tick_.tau[i] = -effort_[i];
        tick_.saturated |= static_cast<std::uint8_t>(1u << i);
      }
    }
    tick_.tau_control = Shape::torque_to_control(tick_.tau);
    if (!(tick_.tau.allFinite() && tick_.q_ref.allFinite() && tick_.qd_ref.allFinite())) {
      enter_fault(FaultReason::NonFiniteOutput, -1);
      hold_output(q_fault_, &bias, true);
      return;
    }
    update_settled();
  }

 public:

  // ---- outputs ----------------------------------------------------------------------------------

  // True when a command is active, every eye's gaze error at the measured posture is within
  // gaze_tol [rad] of what the goal posture achieves (0 when reachable; the closest gaze within
  // limits otherwise) and every measured joint speed is below speed_tol [rad/s]
  // (iCub: checkMotionDone). Without a command: true when the joints are still.
  bool motion_done(double gaze_tol = 1e-3, double speed_tol = 1e-2) const {
    if (!(std::isfinite(gaze_tol) && gaze_tol >= 0.0)) fail("gaze_tol", gaze_tol, "a finite number >= 0 [rad]");
    if (!(std::isfinite(speed_tol) && speed_tol >= 0.0)) fail("speed_tol", speed_tol, "a finite number >= 0 [rad/s]");
    double err[2];
    gaze_errors(q_meas_, err);
    return motion_done_given(err, gaze_tol, speed_tol);
  }

  // For a real head (late, quantised encoders, a differenced velocity): true once, for
  // ControllerConfig::settle_time, every eye's gaze error at the low-passed measured posture stayed
  // within settle_gaze_tol of the goal's and every joint's low-passed measured speed within
  // settle_speed_tol (first order, time constant speed_filter_time; no command: the speed alone). Evaluated by
  // each active tick (Tick::settled); false while inactive or in fault.
  bool motion_settled() const noexcept { return tick_.settled && state_ == ControllerState::Active; }
  const Vector& filtered_qd() const noexcept { return qd_filt_; }  // [rad/s] the low-passed speed

  // motion_done() from the gaze errors at the measured posture, already computed (noexcept).
  bool motion_done_given(const double* gaze_error, double gaze_tol = 1e-3, double speed_tol = 1e-2) const noexcept {
    if (!(qd_meas_.cwiseAbs().maxCoeff() <= speed_tol)) return false;
    if (!has_target_) return true;
    for (int e = 0; e < kEyes; ++e)
      if (!(gaze_error[e] <= Shape::goal_gaze_error(goal_, e) + gaze_tol)) return false;
    return true;
  }

  // Each eye's gaze error [rad] at posture q (control coordinates) toward the commanded target
  // (kUndefinedError when the target sits at an eye's centre or there is no command).
  void gaze_errors(const Vector& q, double* out) const noexcept {
    for (int e = 0; e < kEyes; ++e) {
      out[e] = kUndefinedError;
      if (!has_target_) continue;
      const GazeFrames f = Shape::frames(active_, q, e);
      const Vec3 d = target_b_ - f.eye.p;
      if (d.norm() > 1e-12) out[e] = direction_ ? angle_between(f.eye.R.col(2), dir_b_) : angle_between(f.eye.R.col(2), d);
    }
  }

  // The fixation point and its angles at posture q (default: the measured one), in the world frame
  // (iCub: getFixationPoint, getAngles). Mono: the point on the optical axis at the distance of
  // the commanded target (1 m without one).
  Fixation fixation() const noexcept { return fixation(q_meas_); }
  Fixation fixation(const Vector& qq) const noexcept {
    Fixation f;
    if (!qq.allFinite()) {
      f.angles = GazeAngles{kNaN, kNaN, kNaN};
      return f;
    }
    GazeFrames fr[2];
    for (int e = 0; e < kEyes; ++e) fr[e] = Shape::frames(nominal_, qq, e);
    if (kEyes == 1) {
      const double d = has_target_ && !direction_ ? (target_b_ - fr[0].eye.p).norm() : 1.0;
      f.point = base_pose_.apply(fr[0].eye.p + d * fr[0].eye.R.col(2));
      f.angles = angles_of(fr[0].eye.p + d * fr[0].eye.R.col(2));
      f.valid = true;
      return f;
    }
    const Vec3 u = fr[0].eye.R.col(2), w = fr[kEyes - 1].eye.R.col(2);
    Vec3 p;
    if (fixation_point(fr[0].eye.p, u, fr[kEyes - 1].eye.p, w, &p)) {
      f.point = base_pose_.apply(p);
      f.angles = angles_of(p);
      f.valid = true;
      return f;
    }
    // Parallel (or diverging) axes: the fixation point is at infinity along the mean axis.
    const Vec3 m = R_A_.transpose() * (u + w);
    f.point = Vec3::Constant(std::numeric_limits<double>::infinity());
    f.angles.azimuth = std::atan2(m.x(), m.z());
    f.angles.elevation = std::atan2(-m.y(), std::hypot(m.x(), m.z()));
    f.angles.vergence = 0.0;
    return f;
  }

  // ---- conversions (pure; base frame) ---------------------------------------------------------

  GazeAngles angles_of(const Vec3& p) const noexcept {
    const Vec3 v = R_A_.transpose() * (p - origin_);
    GazeAngles a;
    a.azimuth = std::atan2(v.x(), v.z());
    a.elevation = std::atan2(-v.y(), std::hypot(v.x(), v.z()));
    a.vergence = 2.0 * std::atan2(half_baseline_, v.norm());
    return a;
  }

  Vec3 point_of(const GazeAngles& a) const noexcept {
    const double d = half_baseline_ / std::tan(0.5 * a.vergence);
    const double ce = std::cos(a.elevation);
    const Vec3 dir(ce * std::sin(a.azimuth), -std::sin(a.elevation), ce * std::cos(a.azimuth));
    return origin_ + d * (R_A_ * dir);
  }

  // The point [m, base frame] at pixel (u, v) and depth [m] of `eye`'s camera at posture q.
  Vec3 pixel_point(Eye eye, double u, double v, double depth, const Vector& q) const {
    check_eye(eye);
    return pixel_point_at(Shape::eye_index(nominal_, eye), u, v, depth, q);
  }
  Vec3 pixel_point_at(int e, double u, double v, double depth, const Vector& q) const noexcept {  // e: a valid eye index
    const Intrinsics& k = camera_[e];
    const GazeFrames f = Shape::frames(nominal_, q, e);
    const Vec3 c((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
    return f.eye.p + depth * (f.eye.R * c);
  }

  // The pixel (u, v) [px] of point p [m, base frame] in `eye`'s camera at posture q, and its depth
  // [m] (<= 0: behind the camera; then u, v are meaningless).
  void project(Eye eye, const Vec3& p, const Vector& q, double* u, double* v, double* depth) const {
    check_eye(eye);
    const int e = Shape::eye_index(nominal_, eye);
    const Intrinsics& k = camera_[e];
    const GazeFrames f = Shape::frames(nominal_, q, e);
    const Vec3 c = f.eye.R.transpose() * (p - f.eye.p);
    *depth = c.z();
    *u = k.fx * c.x() / c.z() + k.cx;
    *v = k.fy * c.y() / c.z() + k.cy;
  }

  // ---- accessors --------------------------------------------------------------------------------
  bool has_target() const noexcept { return has_target_; }
  bool looks_along_direction() const noexcept { return has_target_ && direction_; }
  const Vec3& target() const noexcept { return target_w_; }            // [m, world frame]
  const Vec3& direction() const noexcept { return dir_w_; }            // [unit, world] (look_at_direction)
  const Vec3& target_in_base() const noexcept { return target_b_; }    // [m, measured base frame]
  const Result& goal() const noexcept { return goal_; }                // the posture the motion ends in
  const Result& last() const noexcept { return last_; }                // the last tick's solve
  const Tick& last_tick() const noexcept { return tick_; }
  const Vector& reference() const noexcept { return tick_.q_des; }     // [rad]
  const Vector& hold_posture() const noexcept { return hold_; }        // [rad] what an idle head holds
  const Vector& measured_q() const noexcept { return q_meas_; }        // [rad] control coordinates
  const Vector& measured_qd() const noexcept { return qd_meas_; }
  const Transform& base_pose() const noexcept { return base_pose_; }
  const Head& head() const noexcept { return nominal_; }               // the full-range head
  const Head& active_head() const noexcept { return active_; }         // with the blocks / binds
  const ControllerConfig& config() const noexcept { return config_; }
  const SmcParams& smc() const noexcept { return config_.law; }
  double rate() const noexcept { return 1.0 / dt_nominal_; }   // [Hz] the nominal rate
  double period() const noexcept { return dt_; }               // [s] the last tick's period (clamped)
  const Vec3& gaze_origin() const noexcept { return origin_; }         // o_A [m, base frame]
  const Mat3& gaze_frame() const noexcept { return R_A_; }             // R_A (columns x_A, y_A, z_A)
  double half_baseline() const noexcept { return half_baseline_; }    // b [m]
  const MotorVector& effort_limits() const noexcept { return effort_; }  // [N m] per motor (+inf: none)
  long rejected_measurements() const noexcept { return rejected_; }   // ticks whose measurement was rejected
  double lower(int i) const noexcept { return Shape::lower(active_, i); }
  double upper(int i) const noexcept { return Shape::upper(active_, i); }
  Vector to_control(const MotorVector& m) const noexcept { return Shape::to_control(m); }
  MotorVector to_motors(const Vector& q) const noexcept { return Shape::to_motors(q); }

 private:
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  [[noreturn]] static void fail(const std::string& field, double value, const std::string& allowed) {
    std::ostringstream os;
    os.precision(17);
    os << "GazeController: invalid " << field << " = " << value << "; allowed: " << allowed;
    throw std::invalid_argument(os.str());
  }
  static void check_finite(const char* field, double v, const char* unit) {  // no allocation unless it fails
    if (!std::isfinite(v)) fail(field, v, std::string("a finite number ") + unit);
  }
  void check_eye(Eye eye) const {
    if (Shape::eye_index(nominal_, eye) < 0)
      fail("eye", static_cast<double>(eye),
           kEyes == 2 ? std::string("right (0) or left (1)")
                      : std::string("the modelled eye (") + eye_name(Shape::eye(nominal_, 0)) + ")");
  }
  static void check_joint(int joint) {
    if (joint < 0 || joint >= Shape::kNeck) fail("joint", joint, Shape::neck_joints_allowed());
  }

  CommandStatus refused() const noexcept {
    return state_ == ControllerState::Fault ? CommandStatus::RefusedFault : CommandStatus::RefusedInactive;
  }

  // This tick's period: the measured one within [0.1, max_period] x nominal; not finite or <= 0:
  // the nominal one. Either correction clears period_ok.
  void set_period(double period) noexcept {
    const double lo = 0.1 * dt_nominal_, hi = config_.max_period * dt_nominal_;
    tick_.period_ok = std::isfinite(period) && period >= lo && period <= hi;
    dt_ = (std::isfinite(period) && period > 0.0) ? detail::clamp(period, lo, hi) : dt_nominal_;
    max_step_ = speed_ * dt_;
    tick_.period = dt_;
  }

  // Why measurement m is not plausible (None: it is); *motor: the motor concerned (-1: none).
  FaultReason implausible(const Measurement& m, int* motor) const noexcept {
    *motor = -1;
    if (!(m.T_world_base.R.allFinite() && m.T_world_base.p.allFinite())) return FaultReason::NonFinite;
    for (int i = 0; i < NM; ++i) {
      *motor = i;
      if (!(std::isfinite(m.q[i]) && std::isfinite(m.qd[i]))) return FaultReason::NonFinite;
      if (!(std::abs(m.qd[i]) <= config_.implausible_speed * motor_speed_[i])) return FaultReason::OverSpeed;
      if (!(m.q[i] >= motor_lower_[i] - kImplausibleMargin && m.q[i] <= motor_upper_[i] + kImplausibleMargin))
        return FaultReason::OutOfLimits;
      if (have_last_ && !(std::abs(m.q[i] - q_last_m_[i]) <= motor_speed_[i] * (since_valid_ + dt_) + config_.jump_margin))
        return FaultReason::Jump;
    }
    *motor = -1;
    return FaultReason::None;
  }

  // The start of every tick: the period, the checks, the state machine. True: an active tick with
  // an accepted measurement (and finite M, bias) whose references and torques are still to make;
  // false: this tick's output is made (held over, inactive or fault).
  bool begin_tick(const Measurement& m, double period, const MotorMatrix* M, const MotorVector* bias) noexcept {
    drain();
    set_period(period);
    if (m.q.allFinite() && m.qd.allFinite()) {
      q_finite_m_ = m.q;
      qd_finite_m_ = m.qd;
    }
    if (bias && bias->allFinite()) last_bias_ = *bias;
    if (M && M->allFinite())
      for (int i = 0; i < NM; ++i) mass_[i] = (*M)(i, i) > 0.0 ? (*M)(i, i) : kInf;
    int motor = -1;
    FaultReason why = implausible(m, &motor);
    if (why == FaultReason::None && M && !(M->allFinite() && bias->allFinite())) why = FaultReason::BadModel;
    // A consistent over-speed: a plant fault, whatever else is wrong with the measurement (a tick
    // without a finite speed neither counts nor breaks the run).
    int fast = -1;
    if (m.qd.allFinite()) {
      for (int i = 0; i < NM && fast < 0; ++i)
        if (std::abs(m.qd[i]) > config_.runaway_speed * motor_speed_[i]) fast = i;
      overspeed_for_ = fast >= 0 ? overspeed_for_ + dt_ : 0.0;
    }
    if (fast >= 0 && overspeed_for_ >= config_.runaway_time - 1e-9) enter_fault(FaultReason::Runaway, fast);
    tick_.reason = why;
    tick_.reason_motor = motor;
    if (why != FaultReason::None) {
      ++rejected_;
      since_valid_ += dt_;
      if (since_valid_ >= config_.hold_time - 1e-9) enter_fault(why, motor);
      if (state_ == ControllerState::Fault) {
        hold_output(q_fault_, bias, true);
      } else {
        tick_.measurement_ok = false;  // held over: the last valid output
      }
      return false;
    }
    accept(m);
    tick_.measurement_ok = true;
    switch (state_) {
      case ControllerState::Fault:
        hold_output(q_fault_, bias, true);
        return false;
      case ControllerState::Inactive:
        hold_output(clamped(q_meas_), bias, false);
        return false;
      case ControllerState::Active:
        break;
    }
    if (!latched_) latch();
    if (stop_pending_) brake();
    return true;
  }

  const Tick& end_tick() noexcept {
    tick_.state = state_;
    if (state_ == ControllerState::Fault) {
      tick_.reason = fault_reason_;
      tick_.reason_motor = fault_motor_;
    }
    if (state_ != ControllerState::Active) {
      tick_.settled = false;
      settled_for_ = 0.0;
    }
    return tick_;
  }

  Vector clamped(const Vector& q) const noexcept {
    Vector c;
    for (int i = 0; i < N; ++i) c[i] = detail::clamp(q[i], lower(i), upper(i));
    return c;
  }

  void enter_fault(FaultReason why, int motor) noexcept {
    if (state_ == ControllerState::Fault) return;
    state_ = ControllerState::Fault;
    fault_reason_ = why;
    fault_motor_ = motor;
    q_fault_ = clamped(q_meas_);  // the last accepted measurement: the last one to trust
    stop_pending_ = false;        // the command stays on record (target(), gaze_errors()), not driven
  }

  // The output of an inactive or faulted tick: references holding q at rest (qd_ref and a velocity
  // servo's qd_cmd zero); with torques
  // (bias given), tau = the bias (the last finite one) minus, with `damp`, D qd at the latest finite
  // measured speed (limited to implausible_speed x the velocity limit), within each motor's effort
  // limit (also without ControllerConfig::torque_limits). Made afresh every tick.
  void hold_output(const Vector& q, const MotorVector* bias, bool damp) noexcept {
    tick_.q_des = q;
    tick_.qd_des.setZero();
    tick_.qdd_des.setZero();
    tick_.q_ref = Shape::to_motors(q);
    tick_.qd_ref.setZero();
    tick_.qd_cmd.setZero();  // a velocity servo is told to stand still too, never its last command
    tick_.S.setZero();
    tick_.saturated = 0;
    tick_.status = Status::InvalidInput;
    tick_.has_command = tick_.ik_held = false;
    tick_.tau.setZero();
    if (bias) {
      for (int i = 0; i < NM; ++i) {
        const double vmax = config_.implausible_speed * motor_speed_[i];
        // at most dead-beat (stable when sampled) and at most fault_bandwidth (stable behind a delay)
        const double D = std::min(damping_[i], mass_[i] * std::min(1.0 / dt_, config_.fault_bandwidth));
        double t = last_bias_[i] - (damp ? D * detail::clamp(qd_finite_m_[i], -vmax, vmax) : 0.0);
        if (t > fault_effort_[i] || t < -fault_effort_[i]) {
          t = t > 0.0 ? fault_effort_[i] : -fault_effort_[i];
          tick_.saturated |= static_cast<std::uint8_t>(1u << i);
        }
        tick_.tau[i] = t;
      }
    }
    tick_.tau_control = Shape::torque_to_control(tick_.tau);
  }

  void accept(const Measurement& m) noexcept {
    q_meas_ = Shape::to_control(m.q);
    qd_meas_ = Shape::to_control(m.qd);
    base_pose_ = m.T_world_base;
    q_last_m_ = m.q;
    have_last_ = true;
    since_valid_ = 0.0;
  }

  // Activation (or the first valid tick): hold where the head stands now, everything restarted.
  void latch() noexcept {
    hold_ = clamped(q_meas_);
    latched_ = true;
    stop_pending_ = false;
    tick_.q_des = goal_q_ = hold_;  // what an unusable first command holds: where the head stands, not the zero posture
    r_ = hold_;                      // the generators start at rest where the head stands
    rd_.setZero();
    ra_.setZero();
    generator_started_ = false;
    for (int i = 0; i < N; ++i) mj_[i].reset(i < kNeckJoints ? hold_[i] : 0.0);
    mj_goal_ = hold_;
    diff_.reset();
    ref_n_ = 0;      // no references yet at this posture
    servo_.reset();  // the servo shaper restarts where the head stands too: a goal unchanged since before
                     // the deactivation is then a jump from HERE, played out by the tracker, not a step
    sent_count_ = 0;
    obs_started_ = false;  // the observer restarts at this measurement
    obs_w_.setZero();
    qd_filt_.setZero();
    q_filt_ = q_meas_;
    settled_for_ = 0.0;
  }

  // stop(): the hold posture where each joint comes to rest braking from its measured state, and
  // the generators restarted from the measured state (see stop()).
  void brake() noexcept {
    stop_pending_ = false;
    for (int i = 0; i < N; ++i) {
      const double v = detail::clamp(qd_meas_[i], -speed_[i], speed_[i]), a = speed_[i] / config_.stop_time;
      hold_[i] = detail::clamp(q_meas_[i] + v * std::abs(v) / (2.0 * a), lower(i), upper(i));
      r_[i] = detail::clamp(q_meas_[i], lower(i), upper(i));
      rd_[i] = v;
      ra_[i] = 0.0;
      if (i < kNeckJoints) mj_[i].reset(r_[i], v);
      else mj_[i].reset(hold_[i] - r_[i], -v);  // the eyes' offset: q_des = goal - d starts at the measurement
    }
    generator_started_ = false;
    goal_q_ = mj_goal_ = hold_;
    diff_.reset();
    servo_.reset();  // from the measured state, like the generators
  }

  // Tick::settled (see motion_settled()), after an active tick's references.
  void update_settled() noexcept {
    const double a = dt_ / (config_.speed_filter_time + dt_);
    qd_filt_ += a * (qd_meas_ - qd_filt_);
    q_filt_ += a * (q_meas_ - q_filt_);
    bool ok = qd_filt_.cwiseAbs().maxCoeff() <= config_.settle_speed_tol;
    if (ok && has_target_) {
      double err[2];
      gaze_errors(q_filt_, err);
      for (int e = 0; e < kEyes; ++e) ok = ok && err[e] <= Shape::goal_gaze_error(goal_, e) + config_.settle_gaze_tol;
    }
    settled_for_ = ok ? settled_for_ + dt_ : 0.0;
    tick_.settled = ok && settled_for_ >= config_.settle_time - 1e-9;
  }

  // MinimumJerk (see ReferenceMode): the neck's filters track the goal; the eyes' track the offset d.
  void minimum_jerk_reference() noexcept {
    const ReferenceDerivativesN<N> gd = diff_.update(goal_q_, dt_, max_step_);  // the goal's smooth motion
    for (int i = 0; i < N; ++i) {
      MinJerkFilter& f = mj_[i];
      if (i < kNeckJoints) {
        f.update(goal_q_[i], dt_);  // finite: an IK solution or the latched posture
        tick_.q_des[i] = f.state().q;
        tick_.qd_des[i] = f.state().qd;
        tick_.qdd_des[i] = f.state().qdd;
        continue;
      }
      const double jump = goal_q_[i] - mj_goal_[i];
      if (!(std::abs(jump) <= max_step_[i])) {  // a saccade: the offset takes the jump, from its current motion
        const MinJerkState s = f.state();
        f.reset(s.q + jump, s.qd, s.qdd);
      }
      f.update(0.0, dt_);
      tick_.q_des[i] = goal_q_[i] - f.state().q;
      tick_.qd_des[i] = gd.qd[i] - f.state().qd;
      tick_.qdd_des[i] = gd.qdd[i] - f.state().qdd;
    }
    mj_goal_ = goal_q_;
  }

  // ClosedLoop: advance the virtual head by the acceleration held over the last period, then the
  // law's acceleration toward the goal for the next one (see ReferenceMode).
  void closed_loop_reference() noexcept {
    if (generator_started_) {
      for (int i = 0; i < N; ++i) {
        double r = r_[i] + dt_ * rd_[i] + 0.5 * dt_ * dt_ * ra_[i];
        double rd = rd_[i] + dt_ * ra_[i];
        const double vmax = max_step_[i] / dt_;
        rd = detail::clamp(rd, -vmax, vmax);
        if (r < lower(i) || r > upper(i)) {  // an inelastic stop, as the plant's
          r = detail::clamp(r, lower(i), upper(i));
          rd = 0.0;
        }
        r_[i] = r;
        rd_[i] = rd;
      }
    }
    generator_started_ = true;
    Vector gd = Vector::Zero(), gdd = Vector::Zero();
    if (config_.feedforward) {
      const ReferenceDerivativesN<N> d = diff_.update(goal_q_, dt_, max_step_);
      gd = d.qd;
      gdd = d.qdd;
    }
    for (int i = 0; i < N; ++i) {
      const SmcGains& g = i < kNeckJoints ? config_.law.neck : config_.law.eye;
      const double e = goal_q_[i] - r_[i], ed = gd[i] - rd_[i];
      ra_[i] = gdd[i] + g.lambda * ed + g.k * switch_function(config_.law.switching, ed + g.lambda * e, g.eps);
    }
    tick_.q_des = r_;
    tick_.qd_des = rd_;
    tick_.qdd_des = ra_;
  }

  // The torque just sent (control coordinates), for the delay compensation.
  void remember_torque() noexcept {
    if (delay_ticks_ == 0 && !(config_.observer_bandwidth > 0.0)) return;
    sent_[sent_next_] = tick_.tau_control;
    sent_dt_[sent_next_] = dt_;
    sent_next_ = (sent_next_ + 1) % kMaxDelayTicks;
    if (sent_count_ < kMaxDelayTicks) ++sent_count_;
  }

  // The delayed measurement (q_meas_, qd_meas_ of delay_ticks_ ago) predicted to now: Mc qdd + b = tau
  // with the torques sent since (oldest first), each held over one period, Mc and b held at the
  // measured state; within the joint limits. Fewer torques than the delay: only those sent (the
  // plant's first samples are its initial state).
  // With the observer, its disturbance estimate w is added to each acceleration.
  void predict(const Eigen::LDLT<Eigen::Matrix<double, N, N>>& ldlt, const Vector& b) noexcept {
    const int n = std::min(delay_ticks_, sent_count_);
    if (n == 0) return;
    Vector q = q_meas_, qd = qd_meas_;
    for (int j = n; j >= 1; --j) {
      const int s = (sent_next_ - j + kMaxDelayTicks) % kMaxDelayTicks;
      const Vector qdd = ldlt.solve(sent_[s] - b) + obs_w_;
      const double h = sent_dt_[s];  // the period that torque was held over
      q += h * qd + (0.5 * h * h) * qdd;
      qd += h * qdd;
    }
    if (!(q.allFinite() && qd.allFinite())) return;
    for (int i = 0; i < N; ++i)
      if (q[i] < lower(i) || q[i] > upper(i)) {
        q[i] = detail::clamp(q[i], lower(i), upper(i));
        qd[i] = 0.0;
      }
    q_meas_ = q;
    qd_meas_ = qd;
  }

  // The observer's step (ControllerConfig::observer_bandwidth): its estimate at the previous
  // measurement carried over one period by the torque the plant felt over it (sent delay + 1 ticks
  // ago; none yet: the plant's first samples are its initial state, at rest), then corrected by the
  // measured angle; q_meas_, qd_meas_ become the estimate. Restarted at the measurement when it
  // starts (latch) or goes non-finite.
  void observe(const Eigen::LDLT<Eigen::Matrix<double, N, N>>& ldlt, const Vector& b) noexcept {
    if (obs_started_) {
      const int back = delay_ticks_ + 1;
      Vector a = obs_w_;
      double h = dt_;
      if (sent_count_ >= back) {
        const int s = (sent_next_ - back + kMaxDelayTicks) % kMaxDelayTicks;
        a += ldlt.solve(sent_[s] - b);
        h = sent_dt_[s];
      }
      const Vector q = obs_q_ + h * obs_v_ + (0.5 * h * h) * a;
      const Vector v = obs_v_ + h * a;
      const Vector e = q_meas_ - q;
      const double w = config_.observer_bandwidth;
      obs_q_ = q + (3.0 * w * h) * e;
      obs_v_ = v + (3.0 * w * w * h) * e;
      obs_w_ += (w * w * w * h) * e;
    }
    if (!obs_started_ || !(obs_q_.allFinite() && obs_v_.allFinite() && obs_w_.allFinite())) {
      obs_q_ = q_meas_;
      obs_v_.setZero();
      obs_w_.setZero();
      obs_started_ = true;
    }
    q_meas_ = obs_q_;
    qd_meas_ = obs_v_;
  }

  // The point a direction command stands for, seen from the cyclopean point at the measured posture.
  Vec3 direction_point(const Transform& T_wb) const noexcept {
    const Vec3 o = Shape::frames(nominal_, q_meas_, 0).head_center.p;
    return T_wb.apply(o) + kDirectionDistance * dir_w_;
  }

  NeckOptions neck_options() const noexcept {
    NeckOptions o = config_.neck;
    if (config_.level == Level::Gravity && !is_identity(base_pose_)) o.up = base_pose_.R.transpose() * world_up_;
    return o;
  }

  // servo.lead: this tick's target into the history; the one lead_ticks_ ticks back (the oldest
  // there is, right after a first command) out.
  Vec3 lead_target(const Vec3& p) noexcept {
    lead_head_ = (lead_head_ + 1) % kLeadHistory;
    lead_hist_[lead_head_] = p;
    if (lead_n_ < kLeadHistory) ++lead_n_;
    const int back = std::min(lead_ticks_, lead_n_ - 1);
    return lead_hist_[(lead_head_ - back + kLeadHistory) % kLeadHistory];
  }

  // servo.encoder: a servo holds its joint within a count or so of its reference, so the measured
  // count says less than the reference does about where the neck is. Each neck joint is taken at
  // its reference of lead_ticks_ ago (as old as the measurement), clamped into the measured count
  // (the measurement +- half a count): at rest the eyes stop chasing the counts' flips; a neck that
  // lags its reference by more than half a count is taken at the edge of its count, the nearest
  // position the encoder allows.
  void neck_within_count(typename Shape::Neck* neck) const noexcept {
    const int back = std::min(lead_ticks_, ref_n_ - 1);
    const typename Shape::Neck& r = ref_hist_[(ref_head_ - back + kLeadHistory) % kLeadHistory];
    const double h = 0.5 * config_.servo.encoder;
    for (int i = 0; i < neck->size(); ++i) (*neck)[i] = detail::clamp(r[i], (*neck)[i] - h, (*neck)[i] + h);
  }

  static bool is_identity(const Transform& T) noexcept {
    return T.p.isZero(0.0) && T.R == Mat3::Identity();
  }

  // Step 2 and 3 of the tick (the measurement already accepted).
  void references() noexcept {
    tick_.measurement_ok = true;
    tick_.has_command = has_target_;
    if (has_target_) {
      if (direction_) target_w_ = direction_point(base_pose_);
      // a known measurement delay (servo.lead): the goal for the target as it was that long ago,
      // as old as the measured head it is solved on; the servo shaping then leads it along its
      // rate (servo.hpp), which brings all three (target, neck, base) to now alike
      const Vec3 aim = lead_ticks_ > 0 && !direction_ ? lead_target(target_w_) : target_w_;
      target_b_ = is_identity(base_pose_) ? aim : base_pose_.inverse().apply(aim);
      if (direction_) dir_b_ = base_pose_.R.transpose() * dir_w_;
      typename Shape::Neck neck = Shape::neck_of(q_meas_);
      if (config_.servo.encoder > 0.0 && ref_n_ > 0) neck_within_count(&neck);
      last_ = solve(config_.eyes_on_measured_neck ? &neck : nullptr);
      tick_.status = last_.status;
      if (Shape::usable(last_)) {
        goal_q_ = last_.q;
        tick_.ik_held = false;
      } else {
        tick_.ik_held = true;  // keep the last valid goal
      }
    } else {
      tick_.status = Status::InvalidInput;
      tick_.ik_held = false;
      goal_q_ = hold_;
      lead_n_ = 0;  // a later command has no history
    }
    switch (config_.reference) {
      case ReferenceMode::Direct:
        tick_.q_des = goal_q_;
        if (config_.feedforward) {
          const ReferenceDerivativesN<N> d = diff_.update(tick_.q_des, dt_, max_step_);
          tick_.qd_des = d.qd;
          tick_.qdd_des = d.qdd;
        } else {
          tick_.qd_des.setZero();
          tick_.qdd_des.setZero();
        }
        break;
      case ReferenceMode::ClosedLoop:
        closed_loop_reference();
        break;
      case ReferenceMode::MinimumJerk:
        minimum_jerk_reference();
        break;
    }
    Vector qd_cmd;
    servo_.apply(config_.servo, dt_, kNeckJoints, q_meas_, [this](int i) { return lower(i); },
                 [this](int i) { return upper(i); }, max_step_, &tick_.q_des, &tick_.qd_des, &tick_.qdd_des, &qd_cmd);
    tick_.qd_cmd = Shape::to_motors(qd_cmd);
    if (config_.servo.encoder > 0.0) {  // the neck's references, for neck_within_count
      ref_head_ = (ref_head_ + 1) % kLeadHistory;
      ref_hist_[ref_head_] = Shape::neck_of(tick_.q_des);
      if (ref_n_ < kLeadHistory) ++ref_n_;
    }
    tick_.q_ref = Shape::to_motors(tick_.q_des);
    tick_.qd_ref = Shape::to_motors(tick_.qd_des);
  }

  void check_range(int joint, double lo, double hi, bool block) const {
    check_joint(joint);
    const Joint& j = Shape::neck_joint(nominal_, joint);
    const auto within = [&j](double x) { return std::isfinite(x) && x >= j.lower && x <= j.upper; };
    const auto range = [&j] {  // built only on failure: a valid command does not allocate
      return "within the joint's limits [" + std::to_string(j.lower) + ", " + std::to_string(j.upper) + "] [rad]";
    };
    if (block) {
      if (!within(lo)) fail("value", lo, range());
    } else {
      if (!within(lo)) fail("lower", lo, range());
      if (!within(hi)) fail("upper", hi, range());
      if (!(lo <= hi)) fail("lower", lo, "<= upper (" + std::to_string(hi) + ") [rad]");
    }
  }

  // The checks of a command that need nothing but the head (safe from any thread).
  void validate(const GazeCommand& c) const {
    using K = GazeCommand::Kind;
    switch (c.kind) {
      case K::Point:
        for (int i = 0; i < 3; ++i)
          if (!std::isfinite(c.v[i])) fail(std::string("point[") + std::to_string(i) + "]", c.v[i], "a finite number [m]");
        break;
      case K::Direction: {
        for (int i = 0; i < 3; ++i)
          if (!std::isfinite(c.v[i])) fail(std::string("direction[") + std::to_string(i) + "]", c.v[i], "a finite number");
        const double n = c.v.norm();
        if (!(n > 0.0) || !std::isfinite(n)) fail("direction", n, "a non-zero vector of finite length");
        break;
      }
      case K::Angles:
        check_finite("azimuth", c.v[0], "[rad]");
        check_finite("elevation", c.v[1], "[rad]");
        check_finite("vergence", c.v[2], "[rad]");
        if (!c.relative && !(c.v[1] >= -kPi / 2 && c.v[1] <= kPi / 2)) fail("elevation", c.v[1], "within [-pi/2, pi/2] [rad]");
        if (!c.relative && !(c.v[2] > 0.0 && c.v[2] < kPi)) fail("vergence", c.v[2], "within (0, pi) [rad] (0: infinitely far)");
        break;
      case K::Pixel:
        check_eye(c.eye);
        check_finite("u", c.v[0], "[px]");
        check_finite("v", c.v[1], "[px]");
        if (!(std::isfinite(c.v[2]) && c.v[2] > 0.0)) fail("depth", c.v[2], "a finite number > 0 [m]");
        break;
      case K::BlockNeck: check_range(c.joint, c.lo, c.lo, true); break;
      case K::BindNeck: check_range(c.joint, c.lo, c.hi, false); break;
      case K::ClearNeck: check_joint(c.joint); break;
      case K::SetIntrinsics: {
        check_eye(c.eye);
        const Intrinsics& k = c.k;
        const Eye eye = c.eye;
        const auto e = [eye](const char* f) { return std::string("intrinsics[") + eye_name(eye) + "]." + f; };  // on failure only
        if (!(std::isfinite(k.fx) && k.fx > 0.0)) fail(e("fx"), k.fx, "a finite number > 0 [px]");
        if (!(std::isfinite(k.fy) && k.fy > 0.0)) fail(e("fy"), k.fy, "a finite number > 0 [px]");
        if (!std::isfinite(k.cx)) fail(e("cx"), k.cx, "a finite number [px]");
        if (!std::isfinite(k.cy)) fail(e("cy"), k.cy, "a finite number [px]");
        break;
      }
      default:
        break;
    }
  }

  // The angles an angle command stands for (relative: added to the measured fixation's); false
  // when they leave the allowed range.
  bool compose(const GazeCommand& c, GazeAngles* a) const noexcept {
    *a = GazeAngles{c.v[0], c.v[1], c.v[2]};
    if (c.relative) {
      const Fixation f = fixation();
      a->azimuth += f.angles.azimuth;
      a->elevation += f.angles.elevation;
      a->vergence += f.angles.vergence;
    }
    a->azimuth = wrap_angle(a->azimuth);
    return a->elevation >= -kPi / 2 && a->elevation <= kPi / 2 && a->vergence > 0.0 && a->vergence < kPi;
  }

  // A validated command, on the tick's thread. look_at_* are refused unless active.
  CommandStatus apply(const GazeCommand& c) noexcept {
    using K = GazeCommand::Kind;
    const bool look = c.kind == K::Point || c.kind == K::Direction || c.kind == K::Angles || c.kind == K::Pixel;
    if (look && state_ != ControllerState::Active) return refused();
    switch (c.kind) {
      case K::Point:
        direction_ = false;
        set_target(c.v);
        break;
      case K::Direction:
        direction_ = true;
        dir_w_ = c.v / c.v.norm();
        set_target(direction_point(base_pose_));
        break;
      case K::Angles: {
        GazeAngles a;
        if (!compose(c, &a)) return CommandStatus::OutOfRange;
        direction_ = false;
        set_target(base_pose_.apply(point_of(a)));
        break;
      }
      case K::Pixel:
        direction_ = false;
        set_target(base_pose_.apply(pixel_point_at(Shape::eye_index(nominal_, c.eye), c.v[0], c.v[1], c.v[2], q_meas_)));
        break;
      case K::BlockNeck: set_joint_range(c.joint, c.lo, c.lo); break;
      case K::BindNeck: set_joint_range(c.joint, c.lo, c.hi); break;
      case K::ClearNeck: {
        const Joint& j = Shape::neck_joint(nominal_, c.joint);
        set_joint_range(c.joint, j.lower, j.upper);
        break;
      }
      case K::SetIntrinsics: camera_[Shape::eye_index(nominal_, c.eye)] = c.k; break;
      case K::Stop: return stop();
      case K::Activate: return activate();
      case K::Deactivate: return deactivate();
      case K::Reset: return reset();
    }
    return CommandStatus::Accepted;
  }

  // The posted commands, oldest first (the start of every tick).
  void drain() noexcept {
    GazeCommand c;
    while (mailbox_.pop(&c)) {
      ++applied_;
      if (apply(c) != CommandStatus::Accepted) ++dropped_;  // out of range there, or refused by the state
    }
  }

  void set_joint_range(int joint, double lo, double hi) noexcept {
    Shape::set_neck_range(&active_, joint, lo, hi);
    roll_narrowed_ = Shape::roll_narrowed(active_, nominal_);
    if (has_target_) goal_ = solve(nullptr);
  }

  void set_target(const Vec3& p_world) noexcept {
    target_w_ = p_world;
    target_b_ = is_identity(base_pose_) ? p_world : base_pose_.inverse().apply(p_world);
    if (direction_) dir_b_ = base_pose_.R.transpose() * dir_w_;
    has_target_ = true;
    goal_ = solve(nullptr);
  }

  // The IK on the narrowed head; a narrowed roll that clamps is re-solved with it held.
  Result solve(const typename Shape::Neck* neck) const noexcept {
    const NeckOptions o = neck_options();
    const Vec3& aim = direction_ ? dir_b_ : target_b_;
    Result r = Shape::solve(active_, aim, neck, o, direction_);
    if (roll_narrowed_ && (r.limited & 2u) && r.status != Status::InvalidInput && r.status != Status::TargetTooClose) {
      NeckOptions h = o;
      h.rule = NeckRule::FixedRoll;
      h.roll = r.q[kNeckRoll];
      const Result held = Shape::solve(active_, aim, neck, h, direction_);
      if (held.status != Status::InvalidInput && held.status != Status::TargetTooClose) {
        r = held;
        r.limited |= 2u;
        if (r.status == Status::Ok) r.status = Status::NeckLimited;
      }
    }
    return r;
  }

  Head nominal_, active_;
  ControllerConfig config_;
  double dt_ = 1e-3, dt_nominal_ = 1e-3;  // [s] this tick's period, the nominal one (1 / rate)
  Intrinsics camera_[2];
  Vec3 origin_ = Vec3::Zero();
  Mat3 R_A_ = Mat3::Identity();
  double half_baseline_ = 0.0;
  Vec3 world_up_ = Vec3::UnitZ();
  bool roll_narrowed_ = false;
  bool has_target_ = false, direction_ = false, latched_ = false;
  Vec3 target_w_ = Vec3::Zero(), target_b_ = Vec3::Zero(), dir_w_ = Vec3::UnitX(), dir_b_ = Vec3::UnitX();
  Transform base_pose_;
  // servo.lead: the targets of the last kLeadHistory ticks (a ring; lead_ticks_ of them back is the target to solve for)
  static constexpr int kLeadHistory = 256;
  std::array<Vec3, kLeadHistory> lead_hist_{};
  int lead_ticks_ = 0, lead_n_ = 0, lead_head_ = 0;
  // servo.encoder: the neck's references of the last kLeadHistory ticks (a ring)
  std::array<typename Shape::Neck, kLeadHistory> ref_hist_{};
  int ref_n_ = 0, ref_head_ = 0;
  Result goal_, last_;
  Vector q_meas_ = Vector::Zero(), qd_meas_ = Vector::Zero(), hold_ = Vector::Zero(), max_step_ = Vector::Zero();
  MotorVector effort_ = MotorVector::Zero(), motor_speed_ = MotorVector::Zero();
  MotorVector motor_lower_ = MotorVector::Zero(), motor_upper_ = MotorVector::Zero();
  ReferenceDifferentiatorN<N> diff_;
  Vector goal_q_ = Vector::Zero();                                // the IK's goal posture (or the hold)
  Vector r_ = Vector::Zero(), rd_ = Vector::Zero(), ra_ = Vector::Zero();  // ClosedLoop's virtual head
  bool generator_started_ = false;
  MinJerkFilter mj_[N];                                            // MinimumJerk: neck q, eyes' offset d
  Vector mj_goal_ = Vector::Zero();                               // the goal at the last tick
  ServoShaperN<N> servo_;                                          // config_.servo's shaping (servo.hpp)
  int delay_ticks_ = 0, sent_count_ = 0, sent_next_ = 0;
  Vector sent_[kMaxDelayTicks];                                   // the last torques sent (a ring)
  double sent_dt_[kMaxDelayTicks] = {};                            // the period each was held over
  Vector obs_q_ = Vector::Zero(), obs_v_ = Vector::Zero(), obs_w_ = Vector::Zero();  // the observer (observe())
  bool obs_started_ = false;
  Tick tick_;
  long rejected_ = 0;
  CommandMailbox mailbox_;  // post() -> the next tick
  long applied_ = 0, dropped_ = 0;
  // The state machine and the checks.
  ControllerState state_ = ControllerState::Active;  // a new controller is active (see the header comment)
  FaultReason fault_reason_ = FaultReason::None;
  int fault_motor_ = -1;
  bool stop_pending_ = false, have_last_ = false;
  double since_valid_ = 0.0;    // [s] since the last accepted measurement (the rejected ticks' periods)
  double overspeed_for_ = 0.0;  // [s] consecutive over-speed (runaway_speed)
  double settled_for_ = 0.0;    // [s] consecutive ticks within the settle tolerances
  Vector speed_ = Vector::Zero(), q_fault_ = Vector::Zero(), qd_filt_ = Vector::Zero(), q_filt_ = Vector::Zero();
  MotorVector q_last_m_ = MotorVector::Zero();                     // the last accepted measurement (the jump check)
  MotorVector q_finite_m_ = MotorVector::Zero(), qd_finite_m_ = MotorVector::Zero();  // the latest finite one
  MotorVector last_bias_ = MotorVector::Zero();                   // the latest finite bias
  MotorVector mass_ = MotorVector::Constant(std::numeric_limits<double>::infinity());  // M_ii of the latest finite M
  MotorVector damping_ = MotorVector::Zero(), fault_effort_ = MotorVector::Zero();  // D [N m s/rad], |tau| in fault
};

using MonoGazeController = BasicGazeController<shape::Mono>;
using StereoGazeController = BasicGazeController<shape::Stereo>;
using GazeController = StereoGazeController;  // iCub's: both eyes

}  // namespace gazectl
