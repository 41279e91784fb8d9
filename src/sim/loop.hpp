// gazectl simulator: the one control loop. It connects a controller (the robot-side object,
// gazectl::BasicGazeController, include/gazectl/controller.hpp), a plant (anything with the plant
// interface below: the Pinocchio plant of sim/rigid_plant.hpp, or a plant written in Python such
// as the MuJoCo one, through the binding's adapter), the controller's own dynamics model (for the
// law's M and b), a schedule of targets and a recorder, as ros2_control's read -> update -> write:
//
// Control tick k at t_k = k / rate (the controller's rate), k = 0 .. N-1:
//   1. read: the plant's measured motor joints q, qd (and, on a moving base, the base joints: what
//      the torso encoders and an IMU give); the base pose T_world_base from them (identity when
//      the base is fixed or `compensate` is off: then the IK takes world targets as base ones);
//   2. the command: the schedule's row k (a point, or a direction with `directions`); when it
//      differs from the last commanded one the controller gets look_at_point / look_at_direction.
//      A non-finite row keeps the last command (events mark the hold); before the first finite
//      row the controller has no command and holds its latched posture. Then, if the run has a
//      hook, hook(k, t_k, controller): it may command the controller (e.g. from a camera's
//      detections: look_at_pixel, look_at_point); a schedule row commands again only when it
//      changes. With a hook the schedule may be empty (targets == nullptr: the hook alone
//      commands). Without a hook (NoHook) this step is the schedule's alone, as it was;
//   3. update: with torques, M and b of the controller's model at the MEASURED state (with the
//      measured base motion if `base_dynamics`, else the fixed-base terms), then
//      controller.update_torques; for a reference-driven plant, controller.update;
//   4. the row of tick k is recorded: the TRUE state at t_k (and the measurement where it differs)
//      and what the controller did with it; gaze errors and points in the world;
//   5. write + advance: the torques (or references) are held over [t_k, t_k+1) while the plant moves.
// A plant state that stops being finite ends the run with a `diverged` event; the rows after it
// are NaN and every row before it is kept.
//
// The plant interface (a class; static members and methods):
//   kMotors, kBaseJoints (0 or 3), kExactSensing (read() == truth(), the model may be reused)
//     (or, behind virtual calls, sim/erased.hpp: base_joints() and exact_sensing());
//   read(MotorVector* q, MotorVector* qd, TorsoState* base)   the measurement
//   truth(MotorVector* q, MotorVector* qd, TorsoState* base)  the true state (for the record)
//   write(const PlantCommand<NM>&)                             torques or references, held
//   advance(double dt, const MotorMatrix* M0, const MotorVector* b0)  move by one period
//   at_limit(const MotorVector& q) -> uint8 mask
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "gazectl/controller.hpp"
#include "gazectl/pan_tilt_controller.hpp"
#include "sim/plant.hpp"
#include "sim/torso.hpp"

// The loop's helpers kept out of line on purpose (detail::record_row and the calls after it): each
// is then compiled once per controller, model or plant, not inlined into every run.
#if defined(__GNUC__)
#define GAZECTL_SIM_NOINLINE __attribute__((noinline))
#else
#define GAZECTL_SIM_NOINLINE
#endif

namespace gazectl::sim {

struct Event {
  long tick = 0;
  double t = 0.0;  // [s]
  std::string kind;
  std::string message;
};

struct Timing {  // [s], summed over the run; other = total - controller - dynamics - integration - hook
  double controller = 0.0, dynamics = 0.0, integration = 0.0, hook = 0.0, other = 0.0, total = 0.0;
};

// The loop without a per-tick hook (step 2 is the schedule's alone).
struct NoHook {};

struct Schedule {
  const double* targets = nullptr;  // (N, 3) row-major: points [m, world] or directions
  long ticks = 0;                   // N
  bool directions = false;          // the rows are directions (look_at_direction), not points
};

struct LoopOptions {
  bool torques = true;        // update_torques (a torque-controlled plant) or update (references only)
  bool compensate = true;     // the controller gets the measured base pose (moving base)
  bool base_dynamics = true;  // the law's M, b include the measured base motion (moving base)
  bool reuse_terms = true;    // the plant may reuse the model's M, b (only if it is the same model, exact sensing)
};

// The recorded run: N rows each, row-major, owned by the caller. NC control coordinates, NM
// motors, E eyes. Optional arrays are nullptr when not recorded.
struct Recording {
  double* t = nullptr;               // (N) [s]
  double* target = nullptr;          // (N, 3) the commanded target [m, world] (a direction: its unit vector); NaN without
  double* q = nullptr;               // (N, NC) true joints, control coordinates [rad]
  double* qd = nullptr;              // (N, NC) [rad/s]
  double* q_des = nullptr;           // (N, NC) the controller's references [rad]
  double* qd_des = nullptr;          // (N, NC) [rad/s] (zero without feedforward)
  double* tau = nullptr;             // (N, NC) generalised forces T^T tau_motor [N m]
  double* S = nullptr;               // (N, NC) [rad/s]
  double* q_motor = nullptr;         // (N, NM) true motor joints [rad]
  double* tau_motor = nullptr;       // (N, NM) motor torques [N m]
  double* q_meas = nullptr;          // (N, NM) measured motor joints [rad] (inexact sensing only)
  double* qd_meas = nullptr;         // (N, NM) [rad/s] (inexact sensing only)
  double* gaze_point = nullptr;      // (N, 3) first eye's origin + |target - eye| * its gaze direction [m, world]
  double* gaze_error = nullptr;      // (N, E) [rad] per eye (NaN without a command)
  double* face_error = nullptr;      // (N) [rad]
  double* fixation = nullptr;        // (N, 3) two eyes: the true fixation point [m, world] (NaN: parallel axes)
  double* fixation_error = nullptr;  // (N) two eyes: |fixation - target| [m]
  double* base_q = nullptr;          // (N, 3) moving base: torso angles [rad]
  double* base_v = nullptr;          // (N, 3) [rad/s]
  double* base_a = nullptr;          // (N, 3) [rad/s^2]
  double* side_tilt_world = nullptr; // (N) moving base: the eye baseline vs the world horizontal [rad]
  std::uint8_t* ik_status = nullptr;       // the controller's IK status (InvalidInput without a command)
  std::uint8_t* tau_saturated = nullptr;   // bit i: motor i clamped at its effort limit
  std::uint8_t* at_limit = nullptr;        // bit i: motor i on a position limit
  std::uint8_t* motion_done = nullptr;     // the controller's motion_done() (0/1)
  std::uint8_t* measurement_ok = nullptr;  // 0: the controller rejected this tick's measurement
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

// Row k of the record (step 4 of run), given the true state just read: out of line, so that it is
// compiled once per controller rather than once per (controller, plant, hook) run. `exact_view`:
// the controller's measured posture is the true one when its measurement was accepted (exact
// sensing, and on a moving base the base pose it was given), so its gaze errors are the recorded
// ones. The plant's at_limit mask is the caller's.
template <class Controller>
GAZECTL_SIM_NOINLINE void record_row(const Controller& c, const typename Controller::Tick& u,
                                     const typename Controller::Measurement& meas,
                                     const typename Controller::MotorVector& q_true,
                                     const typename Controller::MotorVector& qd_true, const TorsoState& base_true,
                                     bool moving_base, bool exact_view, long k, double rate, const Vec3& world_up,
                                     const Recording& rec) {
  constexpr int NC = Controller::N;
  constexpr int NM = Controller::NM;
  constexpr int E = Controller::kEyes;
  using Shape = typename Controller::ShapeType;
  using Vector = typename Controller::Vector;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const TorsoChain chain;
  const Status st = u.status;  // recorded per tick (ik_status); events mark only holds
  const Transform T_wb = moving_base ? chain.world_base(base_true.q) : Transform::identity();
  const Vector qc = Shape::to_control(q_true), qdc = Shape::to_control(qd_true);
  rec.t[k] = k / rate;
  const bool cmd_on = c.has_target();
  const bool dir = c.looks_along_direction();
  const Vec3 tw = dir ? c.direction() : c.target();
  for (int i = 0; i < 3; ++i) rec.target[3 * k + i] = cmd_on ? tw[i] : nan;
  for (int i = 0; i < NC; ++i) {
    rec.q[NC * k + i] = qc[i];
    rec.qd[NC * k + i] = qdc[i];
    rec.q_des[NC * k + i] = u.q_des[i];
    rec.qd_des[NC * k + i] = u.qd_des[i];
    rec.tau[NC * k + i] = u.tau_control[i];
    rec.S[NC * k + i] = u.S[i];
  }
  for (int i = 0; i < NM; ++i) {
    rec.q_motor[NM * k + i] = q_true[i];
    rec.tau_motor[NM * k + i] = u.tau[i];
    if (rec.q_meas) rec.q_meas[NM * k + i] = meas.q[i];
    if (rec.qd_meas) rec.qd_meas[NM * k + i] = meas.qd[i];
  }
  Transform eye_w[2];
  for (int e = 0; e < E; ++e) {
    const GazeFrames f = Shape::frames(c.head(), qc, e);
    eye_w[e] = T_wb * f.eye;
    const Vec3 d = dir ? tw : Vec3(tw - eye_w[e].p);
    rec.gaze_error[E * k + e] = cmd_on && d.norm() > 1e-12 ? angle_between(eye_w[e].R.col(2), d) : nan;
    if (e == 0) {
      const Transform hc = T_wb * f.head_center;
      const Vec3 gp = eye_w[0].p + (dir ? kDirectionDistance : (tw - eye_w[0].p).norm()) * eye_w[0].R.col(2);
      for (int i = 0; i < 3; ++i) rec.gaze_point[3 * k + i] = cmd_on ? gp[i] : nan;
      const Vec3 dface = dir ? tw : Vec3(tw - hc.p);
      rec.face_error[k] = cmd_on && dface.norm() > 1e-12 ? angle_between(hc.R.col(2), dface) : nan;
      if (rec.side_tilt_world) {
        const double sn = hc.R.col(0).dot(world_up);
        rec.side_tilt_world[k] = std::asin(sn > 1.0 ? 1.0 : (sn < -1.0 ? -1.0 : sn));
      }
    }
  }
  if (rec.fixation) {
    Vec3 p;
    const bool ok = E == 2 && fixation_point(eye_w[0].p, eye_w[0].R.col(2), eye_w[E - 1].p, eye_w[E - 1].R.col(2), &p);
    for (int i = 0; i < 3; ++i) rec.fixation[3 * k + i] = ok ? p[i] : nan;
    rec.fixation_error[k] = (ok && cmd_on && !dir) ? (p - tw).norm() : nan;
  }
  if (rec.base_q)
    for (int i = 0; i < 3; ++i) {
      rec.base_q[3 * k + i] = base_true.q[i];
      rec.base_v[3 * k + i] = base_true.v[i];
      rec.base_a[3 * k + i] = base_true.a[i];
    }
  rec.ik_status[k] = static_cast<std::uint8_t>(st);
  rec.tau_saturated[k] = u.saturated;
  {
    // motion_done at the controller's measured posture. When that is the true one just recorded
    // (exact sensing, an accepted measurement, the base pose the controller was given), its gaze
    // errors are the recorded ones; otherwise the controller evaluates them itself.
    double err[2];
    if (exact_view && u.measurement_ok) {
      for (int e = 0; e < E; ++e) err[e] = rec.gaze_error[E * k + e];
    } else {
      c.gaze_errors(c.measured_q(), err);
    }
    rec.motion_done[k] = c.motion_done_given(err) ? 1 : 0;
  }
  rec.measurement_ok[k] = u.measurement_ok ? 1 : 0;
}

// The rows k0 .. N-1 after a divergence: NaN (time still filled); out of line like record_row.
template <class Controller>
GAZECTL_SIM_NOINLINE void record_nan_rows(long k0, long N, double rate, const Recording& rec) {
  constexpr int NC = Controller::N;
  constexpr int NM = Controller::NM;
  constexpr int E = Controller::kEyes;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (long k = k0; k < N; ++k) {
    rec.t[k] = k / rate;
    for (int i = 0; i < 3; ++i) rec.target[3 * k + i] = rec.gaze_point[3 * k + i] = nan;
    for (int i = 0; i < NC; ++i)
      rec.q[NC * k + i] = rec.qd[NC * k + i] = rec.q_des[NC * k + i] = rec.qd_des[NC * k + i] = rec.tau[NC * k + i] =
          rec.S[NC * k + i] = nan;
    for (int i = 0; i < NM; ++i) {
      rec.q_motor[NM * k + i] = rec.tau_motor[NM * k + i] = nan;
      if (rec.q_meas) rec.q_meas[NM * k + i] = rec.qd_meas[NM * k + i] = nan;
    }
    for (int e = 0; e < E; ++e) rec.gaze_error[E * k + e] = nan;
    rec.face_error[k] = nan;
    if (rec.fixation) {
      for (int i = 0; i < 3; ++i) rec.fixation[3 * k + i] = nan;
      rec.fixation_error[k] = nan;
    }
    if (rec.base_q)
      for (int i = 0; i < 3; ++i) rec.base_q[3 * k + i] = rec.base_v[3 * k + i] = rec.base_a[3 * k + i] = nan;
    if (rec.side_tilt_world) rec.side_tilt_world[k] = nan;
    rec.ik_status[k] = static_cast<std::uint8_t>(Status::InvalidInput);
    rec.tau_saturated[k] = rec.at_limit[k] = rec.motion_done[k] = 0;
    rec.measurement_ok[k] = 0;
  }
}

// The events of step 3 (a rejected or restored measurement, a change of the controller's state, an
// IK hold or resume); the flags are the loop's, updated here. Out of line like record_row.
template <class Controller>
GAZECTL_SIM_NOINLINE void tick_events(const typename Controller::Tick& u, const typename Controller::Measurement& meas,
                                      long k, double rate, bool torques, bool* rejected, ControllerState* state,
                                      bool* ik_held, std::vector<Event>* events) {
  constexpr int NM = Controller::NM;
  auto event = [&](long kk, const char* kind, const std::string& msg) { events->push_back(Event{kk, kk / rate, kind, msg}); };
  if (!u.measurement_ok && !*rejected) {
    *rejected = true;
    event(k, "measurement_rejected", "the measurement " + detail::fmt_vec(meas.q.data(), NM) + " rad, " +
                                         detail::fmt_vec(meas.qd.data(), NM) +
                                         " rad/s is not finite or not plausible; keeping the last output");
  } else if (u.measurement_ok && *rejected) {
    *rejected = false;
    event(k, "measurement_restored", "a plausible measurement again");
  }
  if (u.state != *state) {  // the controller's state machine: a fault says why, and what the output is now
    *state = u.state;
    if (*state == ControllerState::Fault)
      event(k, "fault", std::string("controller fault: ") + fault_reason_name(u.reason) +
                            (u.reason_motor >= 0 ? " (motor " + std::to_string(u.reason_motor) + ")" : std::string()) +
                            ", the joints damped (" + (torques ? "gravity compensation and damping" : "held where measured") +
                            ") until reset()");
    else
      event(k, state_name(*state), std::string("controller ") + state_name(*state));
  }
  if (u.ik_held != *ik_held) {
    *ik_held = u.ik_held;
    event(k, *ik_held ? "ik_hold" : "ik_resumed",
          std::string("IK status ") + status_name(u.status) + (*ik_held ? ": holding the last valid references" : ""));
  }
}

// The controller's tick, the model's terms and the plant's step, called out of line: each is then
// compiled once per controller, model or plant, not inlined again into every run that uses it.
template <class C>
GAZECTL_SIM_NOINLINE const typename C::Tick& update_torques(C& c, const typename C::Measurement& m,
                                                            const typename C::MotorMatrix& M,
                                                            const typename C::MotorVector& b) {
  return c.update_torques(m, M, b);
}
template <class C>
GAZECTL_SIM_NOINLINE const typename C::Tick& update(C& c, const typename C::Measurement& m) {
  return c.update(m);
}
template <class Model, class MV, class MM>
GAZECTL_SIM_NOINLINE void terms(Model& model, const MV& q, const MV& qd, const TorsoState& base, MM* M, MV* b) {
  model.terms(q, qd, base, M, b);
}
template <class Plant, class MM, class MV>
GAZECTL_SIM_NOINLINE void advance(Plant& plant, double dt, const MM* M, const MV* b) {
  plant.advance(dt, M, b);
}

// A plant's base joints and exact sensing: its static members, or, for a plant behind virtual
// calls (sim/erased.hpp), what it reports.
template <class P, class = void>
struct reports_at_run_time : std::false_type {};
template <class P>
struct reports_at_run_time<P, std::void_t<decltype(std::declval<const P&>().base_joints())>> : std::true_type {};
template <class P>
int base_joints_of(const P& p) {
  if constexpr (reports_at_run_time<P>::value)
    return p.base_joints();
  else
    return P::kBaseJoints;
}
template <class P>
bool exact_sensing_of(const P& p) {
  if constexpr (reports_at_run_time<P>::value)
    return p.exact_sensing();
  else
    return P::kExactSensing;
}

}  // namespace detail

// Runs N ticks. `model` is the controller's dynamics model (RigidBodyDynamics of the nominal head,
// with the plant's base joints). Throws std::invalid_argument on a bad schedule before anything
// runs; the loop itself never throws apart from std::bad_alloc on an event.
//
// `hook` (optional): called as hook(long k, double t_k, Controller& c) in step 2 of every tick, after
// the schedule's row and before the update; what it throws ends the run and propagates to the
// caller (the rows after tick k are then not filled). With the default NoHook the loop is the
// loop without hooks, instruction for instruction.
template <class Controller, class Plant, class Model, class Hook = NoHook>
void run(Controller& c, Plant& plant, Model& model, const Schedule& s, const Recording& rec, const LoopOptions& opt,
         std::vector<Event>* events, Timing* timing, Hook&& hook = Hook{}) {
  constexpr bool kHook = !std::is_same_v<std::decay_t<Hook>, NoHook>;
  constexpr int NM = Controller::NM;
  static_assert(Plant::kMotors == NM, "the plant's motors must be the controller's");
  using Shape = typename Controller::ShapeType;
  using MotorVector = typename Controller::MotorVector;
  using MotorMatrix = typename Controller::MotorMatrix;
  if (s.ticks < 1 || (s.targets == nullptr && !kHook))
    throw std::invalid_argument("schedule: at least one tick of targets");
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  clock::duration d_ctl{}, d_dyn{}, d_int{}, d_hook{};
  const long N = s.ticks;
  const double rate = c.rate(), dt = 1.0 / rate;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const bool moving_base = detail::base_joints_of(plant) > 0;
  const bool exact_sensing = detail::exact_sensing_of(plant);
  const bool reuse = opt.reuse_terms && exact_sensing && opt.torques && (!moving_base || opt.base_dynamics);
  const TorsoChain chain;
  const Vec3 world_up = Shape::up(c.head());
  auto event = [&](long k, const char* kind, const std::string& msg) { events->push_back(Event{k, k / rate, kind, msg}); };

  typename Controller::Measurement meas;
  TorsoState base, base_true;
  MotorVector q_true, qd_true;
  MotorMatrix M = MotorMatrix::Zero();
  MotorVector b = MotorVector::Zero();
  PlantCommand<NM> cmd;
  Vec3 commanded = Vec3::Constant(nan);
  bool have = c.has_target(), held = false, ik_held = false, rejected = false;
  ControllerState state = c.state();
  if (have) commanded = c.looks_along_direction() ? c.direction() : c.target();
  long held_since = 0;

  long k = 0;
  for (; k < N; ++k) {
    const auto t0 = clock::now();
    // 1. read
    plant.read(&meas.q, &meas.qd, &base);
    meas.T_world_base = (moving_base && opt.compensate) ? chain.world_base(base.q) : Transform::identity();
    // 2. the command
    const bool scheduled = kHook ? s.targets != nullptr : true;
    const Vec3 raw = scheduled ? Vec3(s.targets[3 * k], s.targets[3 * k + 1], s.targets[3 * k + 2]) : Vec3::Zero();
    const bool usable_row = scheduled && gazectl::detail::finite3(raw) && (!s.directions || raw.norm() > 0.0);
    if (!scheduled) {
      // no schedule: the hook alone commands
    } else if (usable_row) {
      if (held)
        event(k, "target_restored", "target finite again after " + std::to_string(k - held_since) + " tick(s) held; now " +
                                        detail::fmt_vec(raw.data(), 3));
      held = false;
      if (!have || raw != commanded) {
        if (s.directions)
          c.look_at_direction(raw);  // finite and non-zero: does not throw
        else
          c.look_at_point(raw);
        commanded = raw;
        have = true;
      }
    } else if (!held) {
      held = true;
      held_since = k;
      event(k, "nan_target", "target " + detail::fmt_vec(raw.data(), 3) + " is not usable; " +
                                 (have ? "keeping the last command " + detail::fmt_vec(commanded.data(), 3)
                                       : std::string("no command yet: holding the posture")));
    }
    const auto t1 = clock::now();
    auto t1h = t1;  // after the hook
    if constexpr (kHook) {
      hook(k, k / rate, c);
      t1h = clock::now();
      d_hook += t1h - t1;
    }
    // 3. update
    const typename Controller::Tick* u;
    auto t2 = t1h;
    if (opt.torques) {
      detail::terms(model, meas.q, meas.qd, (moving_base && opt.base_dynamics) ? base : TorsoState{}, &M, &b);
      t2 = clock::now();
      u = &detail::update_torques(c, meas, M, b);
    } else {
      u = &detail::update(c, meas);
    }
    const auto t3 = clock::now();
    d_ctl += (t1 - t0) + (t3 - t2);
    d_dyn += t2 - t1h;
    detail::tick_events<Controller>(*u, meas, k, rate, opt.torques, &rejected, &state, &ik_held, events);
    // 4. record row k (the true state)
    plant.truth(&q_true, &qd_true, &base_true);
    detail::record_row(c, *u, meas, q_true, qd_true, base_true, moving_base, exact_sensing && (!moving_base || opt.compensate),
                       k, rate, world_up, rec);
    rec.at_limit[k] = plant.at_limit(q_true);
    const auto t4 = clock::now();
    // 5. write + advance
    if (k + 1 < N) {
      cmd.tau = u->tau;
      cmd.q_ref = u->q_ref;
      cmd.qd_ref = u->qd_ref;
      cmd.qd_cmd = u->qd_cmd;
      plant.write(cmd);
      if (reuse)
        detail::advance(plant, dt, &M, &b);
      else
        detail::advance(plant, dt, static_cast<const MotorMatrix*>(nullptr), static_cast<const MotorVector*>(nullptr));
    }
    const auto t5 = clock::now();
    d_int += t5 - t4;
    plant.truth(&q_true, &qd_true, &base_true);
    if (!(q_true.allFinite() && qd_true.allFinite())) {
      event(k + 1, "diverged", "the plant state is not finite after tick " + std::to_string(k) + "; the remaining rows are NaN");
      ++k;
      break;
    }
  }
  detail::record_nan_rows<Controller>(k, N, rate, rec);  // rows after a divergence
  if (held) event(N - 1, "target_held_at_end", "the target was still not usable at the end (" +
                                                   std::to_string(N - held_since) + " tick(s) held)");
  auto sec = [](clock::duration d) { return std::chrono::duration<double>(d).count(); };
  timing->controller = sec(d_ctl);
  timing->dynamics = sec(d_dyn);
  timing->integration = sec(d_int);
  timing->hook = sec(d_hook);
  timing->total = sec(clock::now() - t_start);
  timing->other = timing->total - timing->controller - timing->dynamics - timing->integration - timing->hook;
}

}  // namespace gazectl::sim
