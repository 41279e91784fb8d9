// gazectl simulator: the stereo gaze-control loop. The robot-side object is the user's
// gazectl::GazeController itself (include/gazectl/controller.hpp): whatever was set on it
// (gains, rate, feedforward, blocked / bound neck joints, a pending command) holds in the run, and
// it is left in its end state.
//
// Control tick k at t_k = k / rate (the controller's rate), k = 0 .. N-1:
//   1. the target p_k [m, base frame] from the input (N, 3); when it differs from the last
//      commanded one, controller.look_at_point(p_k) (a fixed target: one command; a moving one:
//      one per tick). A non-finite row: no command (the last one stays; events mark the hold);
//      before the first finite row the controller has no command and holds the measured posture;
//   2. M, b of the stereo plant (sim::StereoPlant, 6x6 in the stereo coordinates) at the measured
//      state; controller.update_stereo_torques(q, qd, M, b): the stereo IK from the measured neck,
//      the feedforward if the controller has it, the 6-joint sliding-mode law, torques saturated
//      at the effort limits (neck and tilt: theirs; version and vergence: the smaller pan's);
//   3. the row of tick k is recorded: the state at t_k and what the controller did with it;
//   4. the torque is held over [t_k, t_k+1) while the plant is integrated (RK4, `substeps` steps).
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "gazectl/controller.hpp"
#include "sim/closed_loop.hpp"
#include "sim/stereo_plant.hpp"

namespace gazectl::sim {

struct StereoLoopConfig {
  int substeps = 2;           // RK4 substeps per control tick
  bool gravity = true;        // gravity in the plant (and so in the law's bias)
  bool torque_limits = true;  // saturate at the effort limits (else none)
  StereoVector q0 = StereoVector::Zero();   // [rad], within the stereo limits
  StereoVector qd0 = StereoVector::Zero();  // [rad/s]
};

struct StereoRecording {  // N rows each, row-major, owned by the caller
  double* t;                 // (N)
  double* target;            // (N, 3) [m]
  double* q;                 // (N, 6)
  double* qd;                // (N, 6)
  double* q_des;             // (N, 6)
  double* tau;               // (N, 6) generalised forces [N m]
  double* S;                 // (N, 6)
  double* gaze_error_right;  // (N) [rad]
  double* gaze_error_left;   // (N) [rad]
  double* fixation;          // (N, 3) the measured fixation point [m] (NaN: parallel / diverging axes)
  double* fixation_error;    // (N) |fixation - target| [m] (NaN when no fixation point)
  std::uint8_t* ik_status;   // the controller's last solve (InvalidInput before any command)
  std::uint8_t* motion_done;
  std::uint8_t* tau_saturated;
  std::uint8_t* at_limit;
};

inline void validate(const StereoHead& s, const StereoLoopConfig& c) {
  if (c.substeps < 1) gazectl::detail::fail_param("substeps", c.substeps, "an integer >= 1");
  const StereoVector lo = stereo_lower(s), hi = stereo_upper(s);
  for (int i = 0; i < kStereoJoints; ++i) {
    const std::string j = std::string("[") + std::to_string(i) + "] (" + stereo_joint_name(i) + ")";
    if (!(c.q0[i] >= lo[i] && c.q0[i] <= hi[i]))
      gazectl::detail::fail_param("q0" + j, c.q0[i],
                                  "within the limits [" + std::to_string(lo[i]) + ", " + std::to_string(hi[i]) + "] rad");
    if (!std::isfinite(c.qd0[i])) gazectl::detail::fail_param("qd0" + j, c.qd0[i], "a finite number [rad/s]");
  }
}

// Runs N ticks with `controller` (its head is the plant's). Throws std::invalid_argument on a bad
// config before anything runs.
inline void run_stereo(GazeController& controller, const StereoLoopConfig& c, const double* targets, long N,
                       const StereoRecording& rec, std::vector<Event>* events, Timing* timing) {
  const StereoHead& s = controller.head();
  validate(s, c);
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  clock::duration d_ctl{}, d_dyn{}, d_int{};
  StereoPlant plant(s, c.gravity, /*joint_limits=*/true);
  const double rate = controller.rate(), dt = 1.0 / rate, h = dt / c.substeps;
  const StereoVector effort = c.torque_limits
                                  ? controller.stereo_effort_limits()
                                  : StereoVector::Constant(std::numeric_limits<double>::infinity());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  StereoVector q = c.q0, qd = c.qd0;
  controller.set_state(q, qd);
  Vec3 commanded = Vec3::Constant(nan);
  bool have = controller.has_target(), held = false;
  if (have) commanded = controller.target();
  long held_since = 0;
  Status last_status = Status::InvalidInput;
  bool first_status = true;
  auto event = [&](long k, const char* kind, const std::string& msg) { events->push_back(Event{k, k / rate, kind, msg}); };
  StereoMatrix M;
  StereoVector b;
  long k = 0;
  for (; k < N; ++k) {
    const auto t0 = clock::now();
    const Vec3 raw(targets[3 * k], targets[3 * k + 1], targets[3 * k + 2]);
    if (gazectl::detail::finite3(raw)) {
      if (held)
        event(k, "target_restored", "target finite again after " + std::to_string(k - held_since) + " tick(s) held");
      held = false;
      if (!have || raw != commanded) {
        controller.look_at_point(raw);  // finite: does not throw
        commanded = raw;
        have = true;
      }
    } else if (!held) {
      held = true;
      held_since = k;
      event(k, "nan_target", "target " + detail::fmt_vec(raw.data(), 3) + " is not finite; keeping the last command");
    }
    const auto t1 = clock::now();
    plant.terms(q, qd, &M, &b);
    const auto t2 = clock::now();
    const StereoTorqueTick& u = controller.update_stereo_torques(q, qd, M, b, &effort);
    const Status st = controller.has_target() ? controller.last().status : Status::InvalidInput;
    if (first_status || st != last_status) {
      if (!first_status || st != Status::Ok)
        event(k, "ik_status", std::string("IK status ") + status_name(st) + (first_status ? "" : std::string(" (was ") + status_name(last_status) + ")"));
      last_status = st;
      first_status = false;
    }
    const auto t3 = clock::now();
    // Record row k.
    rec.t[k] = k / rate;
    const Vec3 tg = have ? commanded : Vec3::Constant(nan);
    for (int i = 0; i < 3; ++i) rec.target[3 * k + i] = tg[i];
    for (int i = 0; i < kStereoJoints; ++i) {
      rec.q[6 * k + i] = q[i];
      rec.qd[6 * k + i] = qd[i];
      rec.q_des[6 * k + i] = u.q_des[i];
      rec.tau[6 * k + i] = u.smc.tau[i];
      rec.S[6 * k + i] = u.smc.S[i];
    }
    double er, el;
    controller.gaze_errors(q, &er, &el);
    rec.gaze_error_right[k] = controller.has_target() ? er : nan;
    rec.gaze_error_left[k] = controller.has_target() ? el : nan;
    const Fixation f = controller.fixation(&q);
    for (int i = 0; i < 3; ++i) rec.fixation[3 * k + i] = f.valid ? f.point[i] : nan;
    rec.fixation_error[k] = (f.valid && controller.has_target()) ? (f.point - controller.target()).norm() : nan;
    rec.ik_status[k] = static_cast<std::uint8_t>(st);
    rec.motion_done[k] = controller.motion_done() ? 1 : 0;
    rec.tau_saturated[k] = u.smc.saturated;
    rec.at_limit[k] = plant.at_limit(q);
    const auto t4 = clock::now();
    if (k + 1 < N) plant.step(&q, &qd, u.smc.tau, h, c.substeps, &M, &b);
    const auto t5 = clock::now();
    d_ctl += (t1 - t0) + (t3 - t2);
    d_dyn += t2 - t1;
    d_int += t5 - t4;
    if (!(q.allFinite() && qd.allFinite())) {
      event(k + 1, "diverged", "the plant state is not finite after tick " + std::to_string(k) + "; the remaining rows are NaN");
      ++k;
      break;
    }
  }
  for (; k < N; ++k) {
    rec.t[k] = k / rate;
    for (int i = 0; i < 3; ++i) rec.target[3 * k + i] = rec.fixation[3 * k + i] = nan;
    for (int i = 0; i < kStereoJoints; ++i)
      rec.q[6 * k + i] = rec.qd[6 * k + i] = rec.q_des[6 * k + i] = rec.tau[6 * k + i] = rec.S[6 * k + i] = nan;
    rec.gaze_error_right[k] = rec.gaze_error_left[k] = rec.fixation_error[k] = nan;
    rec.ik_status[k] = static_cast<std::uint8_t>(Status::InvalidInput);
    rec.motion_done[k] = rec.tau_saturated[k] = rec.at_limit[k] = 0;
  }
  if (held) event(N - 1, "target_held_at_end", "the target was still not finite at the end");
  auto sec = [](clock::duration d) { return std::chrono::duration<double>(d).count(); };
  timing->ik = sec(d_ctl);  // the controller: commands, IK, feedforward, the law
  timing->dynamics = sec(d_dyn);
  timing->integration = sec(d_int);
  timing->total = sec(clock::now() - t_start);
  timing->other = timing->total - timing->ik - timing->dynamics - timing->integration;
}

}  // namespace gazectl::sim
