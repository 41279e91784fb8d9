// gazectl simulator: the digital gaze-control loop (Alshakhs et al. 2023, Fig. 7, closed).
//
// Control tick k at t_k = k / rate, for k = 0 .. N-1:
//   1. the target p_k [m, base frame] from the input array; a non-finite one holds the last valid
//      target (an event marks where the hold starts and ends);
//   2. gazectl::solve: Neck_IK from the target, Eye_IK from the MEASURED neck angles q_k[0..2];
//      q_des = [neck_des, eye_des]. A status other than ok / neck_limited / gaze_unreachable
//      (target too close, invalid input) holds the last valid q_des (events again);
//   3. optionally the feedforward qd_des, qdd_des (gazectl::ReferenceDifferentiator);
//   4. M and b = C qd + G by Pinocchio at the measured state, then the law (gazectl::smc_law);
//   5. the row of tick k is recorded (the state at t_k and what the controller did with it);
//   6. the torque is held over [t_k, t_k+1) while the plant is integrated (sim::Plant).
// Timing: steady_clock around each part, summed over the run ("where the time goes").
//
// A moving base (`torso` given, see sim/torso.hpp): the targets are in the WORLD (iCub's root);
// the plant is sim::TorsoPlant with the torso prescribed. Per tick the controller measures the
// torso angles (encoders; the base pose an IMU plus the encoders give) and, with
// TorsoOptions.compensate, moves the target into the measured base frame,
// p_base = T_world_base(theta)^-1 p_world, and levels "no side tilt" against the world vertical in
// the base frame (Level::Gravity: NeckOptions.up = R_world_base^T up) or the torso's (Level::Torso:
// NeckOptions.up = 0, the model's up); without it the IK takes p_world as if the base were at zero.
// With TorsoOptions.base_dynamics the law's M and b are the head block and b_h + M_ht a_t at the
// measured torso (q_t, v_t, a_t): the law cancels the base's inertial effects; without it, the
// fixed-base M, b of the head alone. The recorded target, gaze point, gaze and face errors are in
// the world (the camera's view); `torso_q` the torso angles, `side_tilt_world` the eye baseline's
// angle out of the world's horizontal. With torso == nullptr the loop is exactly the one above.
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "gazectl/control.hpp"
#include "gazectl/gaze_ik.hpp"
#include "sim/plant.hpp"
#include "sim/torso.hpp"

namespace gazectl::sim {

struct LoopConfig {
  double rate = 1000.0;       // control rate [Hz]
  int substeps = 2;           // RK4 substeps per control tick (see SimConfig.substeps)
  bool gravity = true;        // gravity in the plant (and so in the controller's bias)
  bool torque_limits = true;  // saturate the torque at the model's effort limits
  bool feedforward = false;   // qd_des, qdd_des from the differentiated q_des
  SmcParams law;
  NeckOptions neck;
  JointVector q0 = JointVector::Zero();   // [rad], within limits
  JointVector qd0 = JointVector::Zero();  // [rad/s]
};

// Throws std::invalid_argument naming the field.
inline void validate(const HeadModel& m, const LoopConfig& c) {
  auto bad = [](const std::string& field, double v, const std::string& allowed) {
    gazectl::detail::fail_param(field, v, allowed);
  };
  if (!(std::isfinite(c.rate) && c.rate > 0.0)) bad("rate", c.rate, "a finite number > 0 [Hz]");
  if (c.substeps < 1) bad("substeps", c.substeps, "an integer >= 1");
  validate(c.law);
  for (int i = 0; i < kJoints; ++i) {
    const std::string j = std::string("[") + std::to_string(i) + "] (" + joint_name(i) + ")";
    if (!(c.q0[i] >= m.joints[i].lower && c.q0[i] <= m.joints[i].upper))
      bad("q0" + j, c.q0[i],
          "within the joint limits [" + std::to_string(m.joints[i].lower) + ", " + std::to_string(m.joints[i].upper) +
              "] rad");
    if (!std::isfinite(c.qd0[i])) bad("qd0" + j, c.qd0[i], "a finite number [rad/s]");
  }
  if (!std::isfinite(c.neck.roll)) bad("roll", c.neck.roll, "a finite number [rad]");
  if (c.neck.rule == NeckRule::FixedRoll &&
      !(c.neck.roll >= m.joints[kNeckRoll].lower && c.neck.roll <= m.joints[kNeckRoll].upper))
    bad("roll", c.neck.roll, "within the neck roll limits");
}

struct Event {
  long tick = 0;
  double t = 0.0;  // [s]
  std::string kind;
  std::string message;
};

struct Timing {  // [s], summed over the run; other = total - ik - dynamics - integration
  double ik = 0.0, dynamics = 0.0, integration = 0.0, other = 0.0, total = 0.0;
};

// The recorded run: N rows each, row-major, owned by the caller.
struct Recording {
  double* t;           // (N)
  double* target;      // (N, 3) the target used [m]
  double* q;           // (N, 5)
  double* qd;          // (N, 5)
  double* q_des;       // (N, 5)
  double* tau;         // (N, 5)
  double* S;           // (N, 5)
  double* gaze_point;  // (N, 3) eye origin + |target - eye| * gaze direction [m]
  double* gaze_error;  // (N) [rad]
  double* face_error;  // (N) [rad]
  std::uint8_t* ik_status;
  std::uint8_t* tau_saturated;
  std::uint8_t* at_limit;
  double* torso_q = nullptr;          // (N, 3) torso angles [rad] (moving base only)
  double* side_tilt_world = nullptr;  // (N) eye baseline vs the world horizontal [rad] (moving base only)
};

namespace detail {

inline std::string fmt_vec(const double* v, int n) {
  std::string s = "[";
  char buf[40];
  for (int i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "%s%.9g", i ? ", " : "", v[i]);
    s += buf;
  }
  return s + "]";
}

inline bool ik_usable(Status s) noexcept {
  return s == Status::Ok || s == Status::NeckLimited || s == Status::GazeUnreachable;
}

}  // namespace detail

// Runs the loop over N ticks (targets: (N, 3), row-major). Validates first (throws
// std::invalid_argument); the loop itself never throws apart from std::bad_alloc on an event.
inline void run(const HeadModel& m, const LoopConfig& c, const double* targets, long N, const Recording& rec,
                std::vector<Event>* events, Timing* timing, const TorsoTrack* torso = nullptr,
                const TorsoOptions& topt = TorsoOptions()) {
  validate(m, c);
  if (torso && torso->rows != 2L * c.substeps * (N - 1) + 1)
    throw std::invalid_argument("torso track must have 2 * substeps * (N - 1) + 1 rows, got " +
                                std::to_string(torso->rows));
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  clock::duration d_ik{}, d_dyn{}, d_int{};

  Plant plant(m, c.gravity, /*joint_limits=*/true);
  std::unique_ptr<TorsoPlant> tplant;
  TorsoChain chain;
  if (torso) tplant = std::make_unique<TorsoPlant>(m, c.gravity, /*joint_limits=*/true);
  const long stride = 2L * c.substeps;  // torso rows per tick
  const Vec3 world_up = m.up;           // the world vertical (the base's at zero torso)
  const double dt = 1.0 / c.rate;
  const double h = dt / c.substeps;
  const JointVector effort = c.torque_limits ? effort_limits(m) : no_effort_limit();
  JointVector max_step;
  for (int i = 0; i < kJoints; ++i) max_step[i] = m.joints[i].velocity_limit * dt;

  JointVector q = c.q0, qd = c.qd0;
  JointVector q_des = c.q0;  // held until the IK gives a usable posture
  Vec3 target;
  {  // before any valid target: 1 m along the gaze at q0 (only used if the first targets are not finite)
    const Frames f = fk(m, c.q0);
    target = f.eye.p + f.eye.R.col(2);
  }
  bool have_target = false, target_held = false, ik_held = false;
  long held_since = 0, ik_held_since = 0;
  ReferenceDifferentiator diff;
  JointMatrix M;
  JointVector bias;
  auto event = [&](long k, const char* kind, const std::string& msg) {
    events->push_back(Event{k, k / c.rate, kind, msg});
  };

  long k = 0;
  for (; k < N; ++k) {
    const auto t0 = clock::now();
    TorsoState ts;  // the torso at t_k (measured = true)
    Transform T_wb = Transform::identity();
    if (torso) {
      ts = torso->at(stride * k);
      T_wb = chain.world_base(ts.q);
    }
    const double* p = targets + 3 * k;
    const Vec3 raw(p[0], p[1], p[2]);
    if (gazectl::detail::finite3(raw)) {
      if (target_held)
        event(k, "target_restored",
              "target finite again after " + std::to_string(k - held_since) + " tick(s) held; now " +
                  detail::fmt_vec(raw.data(), 3) + " m");
      target = raw;
      have_target = true;
      target_held = false;
    } else if (!target_held) {
      target_held = true;
      held_since = k;
      event(k, "nan_target",
            "target " + detail::fmt_vec(raw.data(), 3) + " is not finite; holding " +
                (have_target ? "the last valid target " : "the initial gaze point ") + detail::fmt_vec(target.data(), 3) +
                " m");
    }

    // 2. IK with the measured neck.
    const NeckVector neck = q.head<kNeckJoints>();
    Status status = Status::InvalidInput;
    if (have_target) {
      GazeResult r;
      if (torso && topt.compensate) {
        NeckOptions opt = c.neck;
        opt.up = topt.level == Level::Gravity ? Vec3(T_wb.R.transpose() * world_up) : Vec3::Zero();
        r = solve(m, T_wb.inverse().apply(target), &neck, opt);
      } else {
        r = solve(m, target, &neck, c.neck);
      }
      status = r.status;
      if (detail::ik_usable(status)) {
        q_des = r.q;
        if (ik_held)
          event(k, "ik_resumed",
                "IK usable again (" + std::string(status_name(status)) + ") after " + std::to_string(k - ik_held_since) +
                    " tick(s) holding q_des");
        ik_held = false;
      } else if (!ik_held) {
        ik_held = true;
        ik_held_since = k;
        event(k, "ik_hold",
              std::string("IK status ") + status_name(status) + " for target " + detail::fmt_vec(target.data(), 3) +
                  " m; holding the last valid q_des " + detail::fmt_vec(q_des.data(), kJoints) + " rad");
      }
    }
    const auto t1 = clock::now();

    // 3-4. Feedforward, dynamics, the law.
    ReferenceDerivatives ref;
    if (c.feedforward) ref = diff.update(q_des, dt, max_step);
    const auto t2 = clock::now();
    const bool reuse = !torso || topt.base_dynamics;  // the law's terms are the plant's at this state
    if (torso && topt.base_dynamics)
      tplant->terms(q, qd, ts, &M, &bias);
    else
      plant.terms(q, qd, &M, &bias);
    const auto t3 = clock::now();
    const SmcOutput u = c.feedforward ? smc_law(c.law, q, qd, q_des, M, bias, effort, &ref.qd, &ref.qdd)
                                      : smc_law(c.law, q, qd, q_des, M, bias, effort);

    // 5. Record row k.
    Frames f = fk(m, q);
    if (torso) {  // into the world
      f.eye = T_wb * f.eye;
      f.head_center = T_wb * f.head_center;
    }
    const Vec3 eye = f.eye.p, gaze = f.eye.R.col(2);
    const Vec3 to_target = target - eye;
    const Vec3 to_target_face = target - f.head_center.p;
    if (torso) {
      for (int i = 0; i < 3; ++i) rec.torso_q[3 * k + i] = ts.q[i];
      const double s = f.head_center.R.col(0).dot(world_up);
      rec.side_tilt_world[k] = std::asin(s > 1.0 ? 1.0 : (s < -1.0 ? -1.0 : s));
    }
    rec.t[k] = k / c.rate;  // t_k = k / rate exactly as SimConfig.times()
    for (int i = 0; i < 3; ++i) rec.target[3 * k + i] = target[i];
    for (int i = 0; i < kJoints; ++i) {
      rec.q[5 * k + i] = q[i];
      rec.qd[5 * k + i] = qd[i];
      rec.q_des[5 * k + i] = q_des[i];
      rec.tau[5 * k + i] = u.tau[i];
      rec.S[5 * k + i] = u.S[i];
    }
    const Vec3 gp = eye + to_target.norm() * gaze;
    for (int i = 0; i < 3; ++i) rec.gaze_point[3 * k + i] = gp[i];
    rec.gaze_error[k] = to_target.norm() > 1e-12 ? angle_between(gaze, to_target) : kUndefinedError;
    rec.face_error[k] = to_target_face.norm() > 1e-12 ? angle_between(f.head_center.R.col(2), to_target_face)
                                                      : kUndefinedError;
    rec.ik_status[k] = static_cast<std::uint8_t>(status);
    rec.tau_saturated[k] = u.saturated;
    rec.at_limit[k] = plant.at_limit(q);
    const auto t4 = clock::now();

    // 6. Zero-order hold over [t_k, t_k+1).
    if (k + 1 < N) {
      if (torso) {
        for (int n = 0; n < c.substeps; ++n) {
          const long j = stride * k + 2L * n;
          const bool first = n == 0 && reuse;
          tplant->substep(&q, &qd, u.tau, h, torso->at(j), torso->at(j + 1), torso->at(j + 2), first ? &M : nullptr,
                          first ? &bias : nullptr);
        }
      } else {
        plant.step(&q, &qd, u.tau, h, c.substeps, &M, &bias);
      }
    }
    const auto t5 = clock::now();
    d_ik += t1 - t0;
    d_dyn += t3 - t2;
    d_int += t5 - t4;
    if (!(q.allFinite() && qd.allFinite())) {
      event(k + 1, "diverged",
            "the plant state is not finite after tick " + std::to_string(k) + "; the remaining rows are NaN");
      ++k;
      break;
    }
  }
  // Rows after a divergence: NaN (time still filled).
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (; k < N; ++k) {
    rec.t[k] = k / c.rate;  // t_k = k / rate exactly as SimConfig.times()
    for (int i = 0; i < 3; ++i) rec.target[3 * k + i] = rec.gaze_point[3 * k + i] = nan;
    for (int i = 0; i < kJoints; ++i)
      rec.q[5 * k + i] = rec.qd[5 * k + i] = rec.q_des[5 * k + i] = rec.tau[5 * k + i] = rec.S[5 * k + i] = nan;
    rec.gaze_error[k] = rec.face_error[k] = nan;
    if (torso) {
      const TorsoState ts = torso->at(stride * k);
      for (int i = 0; i < 3; ++i) rec.torso_q[3 * k + i] = ts.q[i];
      rec.side_tilt_world[k] = nan;
    }
    rec.ik_status[k] = static_cast<std::uint8_t>(Status::InvalidInput);
    rec.tau_saturated[k] = rec.at_limit[k] = 0;
  }
  if (target_held)
    event(N - 1, "target_held_at_end", "the target was still not finite at the end (" +
                                           std::to_string(N - held_since) + " tick(s) held)");
  const auto t_end = clock::now();
  auto sec = [](clock::duration d) { return std::chrono::duration<double>(d).count(); };
  timing->ik = sec(d_ik);
  timing->dynamics = sec(d_dyn);
  timing->integration = sec(d_int);
  timing->total = sec(t_end - t_start);
  // The rest: feedforward, the law, FK and recording, events, the plant's construction.
  timing->other = timing->total - timing->ik - timing->dynamics - timing->integration;
}

}  // namespace gazectl::sim
