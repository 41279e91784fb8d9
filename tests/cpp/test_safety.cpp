// The controller on a real head (issue 20): the state machine (inactive -> active -> fault), the
// faults and their safe outputs, stop() from the measured state, motion_settled() on a quantised
// differenced encoder, the measured period (invalid ones, and a closed loop over jittered periods
// against the rigid-body plant of gazectl/dynamics.hpp), and a fuzz of measurements, periods and
// commands. One eye (MonoGazeController) and both (StereoGazeController), seeded random cases.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "check.hpp"
#include "controller_rig.hpp"
#include "gazectl/dynamics.hpp"
#include "gazectl/tree.hpp"

using namespace gazectl;
using namespace testing_util;
using namespace rig;

constexpr double kInf = std::numeric_limits<double>::infinity();

static bool reached(Status s) { return s == Status::Ok || s == Status::NeckLimited; }

// A measurement in motor coordinates.
template <class R>
static MeasurementN<R::NM> meas_m(const MotorVec<R>& q, const MotorVec<R>& qd = MotorVec<R>::Zero()) {
  MeasurementN<R::NM> m;
  m.q = q;
  m.qd = qd;
  return m;
}

template <class R>
static bool finite_output(const typename R::Controller::Tick& u) {
  return u.q_des.allFinite() && u.qd_des.allFinite() && u.qdd_des.allFinite() && u.q_ref.allFinite() &&
         u.qd_ref.allFinite() && u.tau.allFinite() && u.tau_control.allFinite() && u.S.allFinite();
}

// The fault torque by hand: bias - D qd, D = effort / velocity limit but at most M_ii / dt and at
// most M_ii x the default fault_bandwidth, qd
// within +-10 velocity limits, each within its effort limit.
template <class R>
static MotorVec<R> fault_torque(const typename R::Head& h, const MotorVec<R>& bias, const MotorVec<R>& qd, const MotorMat<R>& M,
                                double dt) {
  MotorVec<R> t;
  for (int i = 0; i < R::NM; ++i) {
    const Joint& j = R::motor(h, i);
    const double v = std::max(-10.0 * j.velocity_limit, std::min(10.0 * j.velocity_limit, qd[i]));
    const double D = std::min({j.effort_limit / j.velocity_limit, M(i, i) / dt, M(i, i) * ControllerConfig{}.fault_bandwidth});
    t[i] = std::max(-j.effort_limit, std::min(j.effort_limit, bias[i] - D * v));
  }
  return t;
}

// States: a new controller is active; deactivate() holds where measured (q_ref the measurement,
// qd_ref 0, tau the bias) and refuses look_at_*; activate() latches the CURRENT measurement (not
// the one of the first tick: no spring-back after motors off / on); reset() only leaves fault.
template <class R>
static void test_states(const typename R::Head& h, double scale) {
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const MotorMat<R> M = MotorMat<R>::Identity() * 0.01;
  for (long k = 0; k < check::scaled(50, scale); ++k) {
    typename R::Controller c(h);
    CHECK(c.state() == ControllerState::Active);
    const Vec<R> q0 = random_posture<R>(rng, h, 0.5);
    MotorVec<R> bias;
    for (int i = 0; i < R::NM; ++i) bias[i] = 0.2 * R::motor(h, i).effort_limit * U(rng);
    CHECK(c.update_torques(meas<R>(q0), M, bias).state == ControllerState::Active);
    CHECK(c.deactivate() == CommandStatus::Accepted && c.state() == ControllerState::Inactive);
    CHECK(c.look_at_point(Vec3(-1, 0.2, 0.3)) == CommandStatus::RefusedInactive && !c.has_target());
    CHECK(c.look_at_angles(0.1, 0.1, 0.1) == CommandStatus::RefusedInactive);
    // posted, the same command is refused at the tick: dropped and counted, not applied
    CHECK(c.post(GazeCommand::point(Vec3(-1, 0.2, 0.3))) == CommandStatus::Accepted);
    CHECK(c.update_torques(meas<R>(q0), M, bias).state == ControllerState::Inactive);
    CHECK(c.commands_applied() == 1 && c.commands_dropped() == 1 && !c.has_target());
    // Motors off: the head is moved by hand, slowly, to q1.
    const Vec<R> q1 = random_posture<R>(rng, h, 0.5);
    const int steps = 400;
    for (int s = 1; s <= steps; ++s) {
      const Vec<R> q = q0 + (q1 - q0) * (double(s) / steps);
      const auto& u = c.update_torques(meas<R>(q, (q1 - q0) * (1000.0 / steps)), M, bias);
      CHECK(u.state == ControllerState::Inactive && u.measurement_ok);
      CHECK((u.q_ref - motors<R>(q)).cwiseAbs().maxCoeff() < 1e-12 && u.qd_ref.isZero(0.0));
      CHECK((u.tau - bias).cwiseAbs().maxCoeff() < 1e-15);
    }
    CHECK(c.reset() == CommandStatus::Accepted && c.state() == ControllerState::Inactive);  // not in fault: nothing
    CHECK(c.activate() == CommandStatus::Accepted && c.state() == ControllerState::Active);
    const auto& u = c.update(meas<R>(q1));
    CHECK_MSG((u.q_ref - motors<R>(q1)).cwiseAbs().maxCoeff() < 1e-12, "%s: after activate() the head holds %.3g rad from where it stands",
              R::kName, (u.q_ref - motors<R>(q1)).cwiseAbs().maxCoeff());
    CHECK(c.look_at_point(Vec3(-1, 0.2, 0.3)) == CommandStatus::Accepted && c.has_target());
    // To fault (a NaN sensor for hold_time) and out only through reset().
    MeasurementN<R::NM> bad = meas<R>(q1);
    bad.q[static_cast<int>(k % R::NM)] = std::nan("");
    for (int i = 0; i < 5; ++i) c.update(bad);
    CHECK(c.state() == ControllerState::Fault && c.fault_reason() == FaultReason::NonFinite && c.fault_motor() == int(k % R::NM));
    CHECK(c.activate() == CommandStatus::RefusedFault && c.deactivate() == CommandStatus::RefusedFault);
    CHECK(c.look_at_point(Vec3(-1, 0.2, 0.3)) == CommandStatus::RefusedFault);
    CHECK(c.update(meas<R>(q1)).state == ControllerState::Fault);  // a good measurement again: still fault
    CHECK(c.reset() == CommandStatus::Accepted && c.state() == ControllerState::Inactive);
    CHECK(c.activate() == CommandStatus::Accepted && c.update(meas<R>(q1)).state == ControllerState::Active);
  }
}

// Reactivation with the servo shaper (ControllerConfig.servo in Python: direct references, limits,
// the filter, the tracker): a head deactivated and moved (a robot restarted elsewhere) and then
// reactivated and given the SAME target again starts its references from where it stands, within a
// few ticks' travel at the velocity limit, not at the old goal (the shaper is restarted with the
// latch; before, its last goal was kept, so an unchanged goal was no jump and passed as a step).
template <class R>
static void test_reactivate_servo(const typename R::Head& h, double scale) {
  std::mt19937_64 rng(47);
  ControllerConfig cfg;
  cfg.servo.limits = cfg.servo.filter = cfg.servo.track = true;
  const double dt = 1e-3;
  for (long k = 0; k < check::scaled(30, scale); ++k) {
    typename R::Controller c(h, teleport(cfg));
    const Vec<R> q0 = random_posture<R>(rng, h, 0.3);
    c.update(meas<R>(q0));
    const Vec3 target(-1.0, 0.3 * (rng() % 3) - 0.3, 0.3);
    CHECK(c.look_at_point(target) == CommandStatus::Accepted);
    MotorVec<R> q = motors<R>(q0);
    for (int s = 0; s < 2000; ++s) q = c.update(meas_m<R>(q)).q_ref;  // an ideal position servo
    const MotorVec<R> goal = q;
    CHECK(c.deactivate() == CommandStatus::Accepted);
    const Vec<R> q1 = random_posture<R>(rng, h, 0.5);
    c.update(meas<R>(q1));
    CHECK(c.activate() == CommandStatus::Accepted && c.look_at_point(target) == CommandStatus::Accepted);
    const auto& u = c.update(meas<R>(q1));
    double worst = 0.0, far = 0.0;
    for (int i = 0; i < R::NM; ++i) {
      const double v = R::motor(h, i).velocity_limit;
      worst = std::max(worst, std::abs(u.q_ref[i] - motors<R>(q1)[i]) / (v * dt));
      far = std::max(far, std::abs(goal[i] - motors<R>(q1)[i]) / (v * dt));
    }
    CHECK_MSG(worst <= 3.0, "%s: the first reference after activate() is %.3g ticks' travel from where the head stands "
              "(the old goal is %.3g ticks away)", R::kName, worst, far);
  }
}

// A runaway (the task's: one motor at 50 rad/s for 2,000 ticks; here any motor, 3.5-30x its velocity
// limit, from random postures): fault within runaway_time (5 ticks at 1 kHz), reason runaway or
// over_speed (above implausible_speed, a sensor fault: held over hold_time, also 5 ms), the motor
// named; then every tick tau = bias - D qd from THAT tick's measurement (recomputed: the bias and
// speed change every tick) and q_ref = the last accepted posture, qd_ref = 0.
template <class R>
static void test_runaway(const typename R::Head& h, double scale) {
  std::mt19937_64 rng(32);
  std::uniform_real_distribution<double> U(-1.0, 1.0), U01(0.0, 1.0);
  const MotorMat<R> M = MotorMat<R>::Identity() * 0.01;
  int worst_ticks = 0;
  for (long k = 0; k < check::scaled(100, scale); ++k) {
    typename R::Controller c(h);
    const Vec<R> q0 = random_posture<R>(rng, h, 0.3);
    MotorVec<R> qm = motors<R>(q0), qd = MotorVec<R>::Zero();
    const MotorVec<R> bias0 = MotorVec<R>::Constant(0.01);
    c.look_at_point(random_target(rng, R::model(h, 0), 0.5, 2.0, deg2rad(30), deg2rad(20)));
    for (int i = 0; i < 20; ++i) c.update_torques(meas_m<R>(qm, qd), M, bias0);
    const int j = static_cast<int>(k % R::NM);
    const double v = (k == 0 && j == 0) ? 50.0 : (3.5 + 26.5 * U01(rng)) * R::motor(h, j).velocity_limit;
    MotorVec<R> q_entry = qm;
    int to_fault = -1;
    for (int i = 0; i < 2000; ++i) {
      qd[j] = v;
      qm[j] += v * 1e-3;
      MotorVec<R> bias;
      for (int n = 0; n < R::NM; ++n) bias[n] = 0.3 * R::motor(h, n).effort_limit * U(rng);
      const auto& u = c.update_torques(meas_m<R>(qm, qd), M, bias);
      CHECK(finite_output<R>(u));
      if (u.state != ControllerState::Fault) continue;
      if (to_fault < 0) {
        to_fault = i + 1;
        CHECK_MSG(u.reason == FaultReason::Runaway || u.reason == FaultReason::OverSpeed || u.reason == FaultReason::OutOfLimits,
                  "%s: reason %s", R::kName, fault_reason_name(u.reason));
        CHECK(u.reason_motor == j);
        q_entry = u.q_ref;  // the last accepted posture, held from here on
        for (int n = 0; n < R::NM; ++n) CHECK(u.q_ref[n] >= R::motor(h, n).lower - 1e-12 && u.q_ref[n] <= R::motor(h, n).upper + 1e-12);
      }
      CHECK(u.q_ref == q_entry);
      CHECK(u.qd_ref.isZero(0.0) && !u.has_command);
      const MotorVec<R> want = fault_torque<R>(h, bias, qd, M, u.period);
      CHECK_MSG((u.tau - want).cwiseAbs().maxCoeff() < 1e-12, "%s: fault torque off by %.3g", R::kName, (u.tau - want).cwiseAbs().maxCoeff());
      CHECK(u.tau[j] < bias[j] || u.tau[j] == -R::motor(h, j).effort_limit);  // damped against the runaway
    }
    CHECK_MSG(to_fault >= 1 && to_fault <= 5, "%s: motor %d at %.3g rad/s: %d ticks to fault", R::kName, j, v, to_fault);
    worst_ticks = std::max(worst_ticks, to_fault);
  }
  std::printf("%s runaway (3.5-30x the velocity limit, 50 rad/s on the neck pitch): fault within %d ticks\n", R::kName, worst_ticks);
}

// A 0.3 rad glitch inside the limits: rejected (reason jump, the motor named), the output held;
// one tick of it and the controller carries on; a sensor stuck on it: fault at hold_time.
template <class R>
static void test_glitch(const typename R::Head& h, double scale) {
  std::mt19937_64 rng(33);
  for (long k = 0; k < check::scaled(100, scale); ++k) {
    typename R::Controller c(h);
    const Vec<R> q0 = random_posture<R>(rng, h, 0.3);
    const MotorVec<R> qm = motors<R>(q0);
    c.look_at_point(random_target(rng, R::model(h, 0), 0.5, 2.0, deg2rad(30), deg2rad(20)));
    for (int i = 0; i < 5; ++i) c.update(meas_m<R>(qm));
    const int j = static_cast<int>(k % R::NM);
    MotorVec<R> g = qm;
    const Joint& jm = R::motor(h, j);
    g[j] += (g[j] + 0.3 <= jm.upper) ? 0.3 : -0.3;  // inside the limits
    const typename R::Controller::Tick before = c.last_tick();
    const auto& u = c.update(meas_m<R>(g));
    CHECK(!u.measurement_ok && u.reason == FaultReason::Jump && u.reason_motor == j && u.state == ControllerState::Active);
    CHECK(u.q_ref == before.q_ref);
    CHECK(c.update(meas_m<R>(qm)).measurement_ok);  // back: carries on
    int ticks = 0;
    while (c.state() == ControllerState::Active && ticks < 100) {
      c.update(meas_m<R>(g));
      ++ticks;
    }
    CHECK_MSG(ticks == 5 && c.fault_reason() == FaultReason::Jump && c.fault_motor() == j, "%s: stuck glitch: %d ticks, %s",
              R::kName, ticks, fault_reason_name(c.fault_reason()));
    CHECK((c.last_tick().q_ref - qm).cwiseAbs().maxCoeff() < 1e-12);  // holds the last trusted posture
  }
}

// stop() while moving: the hold posture is where each joint stops braking at speed limit /
// stop_time from its MEASURED state, within the limits; not the last goal.
template <class R>
static void test_stop(const typename R::Head& h, double scale) {
  std::mt19937_64 rng(34);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (long k = 0; k < check::scaled(100, scale); ++k) {
    ControllerConfig cfg;
    cfg.reference = static_cast<ReferenceMode>(k % 3);
    typename R::Controller c(h, cfg);
    const Vec<R> q = random_posture<R>(rng, h, 0.6);
    Vec<R> qd;
    for (int i = 0; i < R::N; ++i) qd[i] = 0.5 * U(rng) * (i < 3 ? 3.49 : 10.0);  // within the velocity limits
    if (R::N == 6) qd[5] = 0.0;
    c.set_state(meas<R>(q, qd));
    c.look_at_point(random_target(rng, R::model(h, 0), 0.5, 2.0, deg2rad(30), deg2rad(20)));
    c.update(meas<R>(q, qd));
    c.stop();
    const auto& u = c.update(meas<R>(q, qd));
    const Vec<R> hold = c.hold_posture();
    for (int i = 0; i < R::N; ++i) {
      CHECK(hold[i] >= c.lower(i) && hold[i] <= c.upper(i));
      CHECK((hold[i] - q[i]) * qd[i] >= 0.0);  // ahead of the measurement in the direction of motion
    }
    CHECK(!u.has_command && u.q_ref.allFinite());
    if (cfg.reference != ReferenceMode::Direct)  // the generators start at the measured state
      CHECK_MSG((u.q_des - q).cwiseAbs().maxCoeff() < 0.02, "%s mode %d: the reference starts %.3g rad from the measurement",
                R::kName, int(cfg.reference), (u.q_des - q).cwiseAbs().maxCoeff());
  }
}

// motion_settled() on a quantised encoder (4096 counts per turn, 1.5e-3 rad) with a differenced
// velocity (one count = 1.5 rad/s at 1 kHz) and a head dithering by a count at the goal: settled
// after settle_time; motion_done(1e-3, 1e-2) on the raw speed would never say so.
template <class R>
static void test_settled(const typename R::Head& h, double scale) {
  std::mt19937_64 rng(35);
  std::uniform_int_distribution<int> D(-1, 1);
  const double count = 2.0 * kPi / 4096.0;
  long raw_done = 0, settled_at_sum = 0, n = 0;
  for (long k = 0; k < check::scaled(40, scale); ++k) {
    typename R::Controller c(h);
    c.look_at_point(random_target(rng, R::model(h, 0), 0.5, 2.0, deg2rad(30), deg2rad(20)));
    c.update(meas<R>(c.goal().q));
    const MotorVec<R> goal_m = motors<R>(c.goal().q);
    MotorVec<R> prev = MotorVec<R>::Zero();
    int settled_at = -1;
    for (int i = 0; i < 300; ++i) {
      MotorVec<R> qm;
      for (int m = 0; m < R::NM; ++m) qm[m] = (std::round(goal_m[m] / count) + D(rng)) * count;
      const MotorVec<R> qd = i == 0 ? MotorVec<R>::Zero() : MotorVec<R>((qm - prev) / 1e-3);
      prev = qm;
      const auto& u = c.update(meas_m<R>(qm, qd));
      raw_done += c.motion_done(1e-3, 1e-2);
      if (u.settled && settled_at < 0) settled_at = i;
      if (settled_at >= 0 && i > settled_at + 100) CHECK(c.motion_settled());
    }
    CHECK_MSG(settled_at >= 48 && settled_at < 150, "%s: settled at tick %d", R::kName, settled_at);
    settled_at_sum += settled_at;
    ++n;
    // Moving at 1 rad/s: not settled.
    for (int i = 0; i < 100; ++i) {
      MotorVec<R> qm = prev, qd = MotorVec<R>::Zero();
      qm[0] += 1e-3;
      qd[0] = 1.0;
      prev = qm;
      c.update(meas_m<R>(qm, qd));
    }
    CHECK(!c.motion_settled());
  }
  std::printf("%s motion_settled on a 4096-count differenced encoder: settled after %.1f ticks on average; raw motion_done true on %ld ticks\n",
              R::kName, double(settled_at_sum) / n, raw_done);
}

// Invalid periods: not finite or <= 0 -> the nominal period; beyond [0.1, max_period] x nominal ->
// clamped; period_ok false; the output finite.
template <class R>
static void test_periods(const typename R::Head& h) {
  typename R::Controller c(h);
  c.look_at_point(Vec3(-1, 0.2, 0.3));
  const MeasurementN<R::NM> m = meas<R>(Vec<R>::Zero());
  const MotorMat<R> M = MotorMat<R>::Identity() * 0.01;
  const MotorVec<R> b = MotorVec<R>::Zero();
  const double cases[][2] = {{0.0, 1e-3},  {-1e-3, 1e-3}, {std::nan(""), 1e-3}, {kInf, 1e-3},
                             {1e-9, 1e-4}, {0.05, 1e-2},  {2e-3, 2e-3}};
  for (const auto& p : cases) {
    const auto& u = c.update_torques(m, p[0], M, b);
    CHECK_MSG(u.period == p[1] && u.period_ok == (p[0] == 2e-3) && finite_output<R>(u), "%s: period %g -> %g (ok %d)", R::kName,
              p[0], u.period, int(u.period_ok));
  }
}

// The closed loop over jittered periods: the plant (the rigid-body dynamics of the head, RK4 at
// <= 0.25 ms with the torque held, inelastic stops) advances by a period drawn from 0.5-3 ms; the
// controller gets that period. A target every 3 s (the paper's gains are slow); after each, the gaze error at the end and the
// joints inside their limits, the speeds bounded.
template <class R>
static void test_jitter(const typename R::Head& h, double scale) {
  std::mt19937_64 rng(36);
  std::uniform_real_distribution<double> P(0.5e-3, 3e-3);
  const MotorDynamics<R::NM> dyn(head_tree(h));
  double worst = 0.0, worst_speed = 0.0;
  long periods = 0;
  for (long k = 0; k < check::scaled(4, scale); ++k) {
    ControllerConfig cfg;
    cfg.reference = static_cast<ReferenceMode>(k % 3);
    typename R::Controller c(h, cfg);
    MotorVec<R> q = MotorVec<R>::Zero(), qd = MotorVec<R>::Zero();
    for (int target = 0; target < 3; ++target) {
      const Vec3 t = random_target(rng, R::model(h, 0), 0.6, 2.0, deg2rad(25), deg2rad(15));
      c.look_at_point(t);
      double time = 0.0, dt = 1e-3;
      while (time < 3.0) {
        MotorMat<R> M;
        MotorVec<R> b;
        dyn.terms(q, qd, TorsoState{}, &M, &b);
        const auto& u = c.update_torques(meas_m<R>(q, qd), dt, M, b);
        CHECK_MSG(u.state == ControllerState::Active, "%s mode %d target %d at %.4f s: %s, %s on motor %d", R::kName, int(cfg.reference),
                  target, time, state_name(u.state), fault_reason_name(u.reason), u.reason_motor);
        dt = P(rng);  // the next period, what the plant runs
        ++periods;
        const int sub = static_cast<int>(std::ceil(dt / 2.5e-4));
        const double hs = dt / sub;
        const MotorVec<R> tau = u.tau;
        auto f = [&](const MotorVec<R>& x, const MotorVec<R>& v) {
          MotorMat<R> Mx;
          MotorVec<R> bx;
          dyn.terms(x, v, TorsoState{}, &Mx, &bx);
          return MotorVec<R>(Mx.ldlt().solve(tau - bx));
        };
        for (int s = 0; s < sub; ++s) {
          const MotorVec<R> a1 = f(q, qd), v1 = qd;
          const MotorVec<R> a2 = f(q + 0.5 * hs * v1, qd + 0.5 * hs * a1), v2 = qd + 0.5 * hs * a1;
          const MotorVec<R> a3 = f(q + 0.5 * hs * v2, qd + 0.5 * hs * a2), v3 = qd + 0.5 * hs * a2;
          const MotorVec<R> a4 = f(q + hs * v3, qd + hs * a3), v4 = qd + hs * a3;
          q += hs / 6.0 * (v1 + 2 * v2 + 2 * v3 + v4);
          qd += hs / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4);
          for (int i = 0; i < R::NM; ++i) {
            const Joint& j = R::motor(h, i);
            if (q[i] < j.lower || q[i] > j.upper) {
              q[i] = std::max(j.lower, std::min(j.upper, q[i]));
              qd[i] = 0.0;
            }
          }
        }
        time += dt;
        for (int i = 0; i < R::NM; ++i) worst_speed = std::max(worst_speed, std::abs(qd[i]) / R::motor(h, i).velocity_limit);
      }
      CHECK(q.allFinite() && qd.allFinite());
      if (!reached(c.goal().status)) continue;
      const double e = gaze_error<R>(h, control<R>(q), t);
      worst = std::max(worst, e);
      CHECK_MSG(e < 2e-3, "%s mode %d: gaze error %.3g rad after 3 s of jittered periods", R::kName, int(cfg.reference), e);
    }
  }
  CHECK(worst_speed < 3.0);  // bounded (the law may exceed a URDF velocity limit in a saccade)
  std::printf("%s jitter (periods 0.5-3 ms, %ld ticks, 3 reference modes): final gaze error <= %.2e rad, |qd| <= %.2f x the velocity limit\n",
              R::kName, periods, worst, worst_speed);
}

// The fuzz: measurements (NaN / inf, huge, jumps, runaways), periods (0, negative, NaN, 10x, jitter)
// and commands (valid and invalid, the state changes) for 1e5 ticks: never a non-finite output;
// every runaway ends in fault once its over-speed has lasted runaway_time (the periods summed),
// the joints then damped (the fault torque by hand).
template <class R>
static void test_fuzz(const typename R::Head& h, double scale) {
  std::mt19937_64 rng(37);
  std::uniform_real_distribution<double> U(-1.0, 1.0), U01(0.0, 1.0);
  const double nan = std::nan("");
  ControllerConfig cfg;
  typename R::Controller c(h, cfg);
  MotorVec<R> q = motors<R>(random_posture<R>(rng, h, 0.3)), qd = MotorVec<R>::Zero();
  const MotorMat<R> M = random_spd<R::NM>(rng, 1e-3);
  long faults = 0, runaways = 0, throws = 0, refused = 0, not_finite = 0, damped = 0;
  int runaway_left = 0, runaway_motor = 0;
  double runaway_for = 0.0;
  const long n = check::scaled(100000, scale);
  for (long k = 0; k < n; ++k) {
    // The period.
    double period = 1e-3;
    const double pr = U01(rng);
    if (pr < 0.02) period = 0.0;
    else if (pr < 0.04) period = -1e-3;
    else if (pr < 0.05) period = nan;
    else if (pr < 0.06) period = 1e-2;
    else if (pr < 0.5) period = 0.5e-3 + 2.5e-3 * U01(rng);
    // The true head: a slow random walk inside the limits, or a runaway.
    if (runaway_left == 0 && U01(rng) < 2e-3) {
      runaway_left = 20 + static_cast<int>(200 * U01(rng));
      runaway_motor = static_cast<int>(U01(rng) * R::NM);
      runaway_for = 0.0;
      ++runaways;
    }
    for (int i = 0; i < R::NM; ++i) {
      const Joint& j = R::motor(h, i);
      qd[i] = 0.3 * j.velocity_limit * U(rng);
      if (runaway_left > 0 && i == runaway_motor) qd[i] = (3.5 + 20.0 * U01(rng)) * j.velocity_limit;
      q[i] = std::max(j.lower, std::min(j.upper, q[i] + qd[i] * 1e-3));
    }
    MeasurementN<R::NM> m;
    m.q = q;
    m.qd = qd;
    const double mr = U01(rng);
    const int bi = static_cast<int>(U01(rng) * R::NM);
    if (mr < 0.01) m.q[bi] = nan;
    else if (mr < 0.02) m.qd[bi] = -kInf;
    else if (mr < 0.03) m.q[bi] = 1e300;
    else if (mr < 0.04) m.q[bi] += 0.3 * (U(rng) > 0 ? 1 : -1);  // a jump
    else if (mr < 0.045) m.T_world_base.p.x() = nan;
    MotorVec<R> bias;
    for (int i = 0; i < R::NM; ++i) bias[i] = 0.3 * R::motor(h, i).effort_limit * U(rng);
    if (U01(rng) < 0.01) bias[bi] = nan;
    // Commands, now and then.
    if (U01(rng) < 0.02) {
      try {
        CommandStatus s = CommandStatus::Accepted;
        switch (static_cast<int>(U01(rng) * 11)) {
          case 0: s = c.look_at_point(Vec3(-1.0 + 0.5 * U(rng), U(rng), U(rng)) * (U01(rng) < 0.05 ? nan : 1.0)); break;
          case 1: s = c.look_at_angles(0.5 * U(rng), 0.5 * U(rng), 0.3 * U01(rng) + (U01(rng) < 0.1 ? -1.0 : 0.01), U(rng) > 0); break;
          case 2: s = c.look_at_direction(Vec3(-1.0, U(rng), U(rng)) * (U01(rng) < 0.05 ? 0.0 : 1.0)); break;
          case 3: s = c.look_at_pixel(Eye::Right, 320 * U01(rng), 240 * U01(rng), U(rng)); break;
          case 4: s = c.stop(); break;
          case 5: c.block_neck(static_cast<int>(U01(rng) * 3), 0.1 * U(rng)); break;
          case 6: c.bind_neck(static_cast<int>(U01(rng) * 3), -0.2 * U01(rng), 0.2 * U01(rng)); break;
          case 7: c.clear_neck(static_cast<int>(U01(rng) * 3)); break;
          case 8: s = c.deactivate(); break;
          case 9: s = c.activate(); break;
          default:
            s = c.reset();
            runaway_for = 0.0;  // the over-speed is timed afresh after a reset
            break;
        }
        refused += s != CommandStatus::Accepted;
      } catch (const std::invalid_argument&) {
        ++throws;
      }
    }
    const ControllerState before = c.state();
    const bool torques = k % 3 != 0;
    const auto& u = torques ? c.update_torques(m, period, M, bias) : c.update(m, period);
    if (!finite_output<R>(u)) ++not_finite;
    CHECK_MSG(finite_output<R>(u), "%s fuzz tick %ld: a non-finite output", R::kName, k);
    if (before != ControllerState::Fault && u.state == ControllerState::Fault) ++faults;
    if (runaway_left > 0) {
      if (m.qd.allFinite()) runaway_for += u.period;  // a non-finite speed neither counts nor resets
      if (runaway_for >= cfg.runaway_time + 1e-9)
        CHECK_MSG(u.state == ControllerState::Fault, "%s fuzz tick %ld: a runaway for %.3g s and not in fault", R::kName, k, runaway_for);
      if (--runaway_left == 0 && c.state() == ControllerState::Fault) {
        c.reset();
        c.activate();
      }
    }
    if (u.state == ControllerState::Fault && torques && m.q.allFinite() && m.qd.allFinite() && bias.allFinite()) {
      const MotorVec<R> want = fault_torque<R>(h, bias, m.qd, M, u.period);
      CHECK_MSG((u.tau - want).cwiseAbs().maxCoeff() < 1e-12, "%s fuzz tick %ld: fault torque off by %.3g", R::kName, k,
                (u.tau - want).cwiseAbs().maxCoeff());
      ++damped;
    }
    if (U01(rng) < 1e-3 && c.state() == ControllerState::Fault) {  // the operator resets now and then
      c.reset();
      c.activate();
      runaway_for = 0.0;
    }
  }
  CHECK(runaways > 50 && faults >= runaways && damped > 1000 && not_finite == 0);
  std::printf("%s fuzz: %ld ticks, %ld runaways, %ld fault entries, %ld damped fault ticks checked, %ld commands thrown, %ld refused, %ld non-finite outputs\n",
              R::kName, n, runaways, faults, damped, throws, refused, not_finite);
}

template <class R>
static void run_all(double scale) {
  const typename R::Head h = R::make();
  test_states<R>(h, scale);
  test_reactivate_servo<R>(h, scale);
  test_runaway<R>(h, scale);
  test_glitch<R>(h, scale);
  test_stop<R>(h, scale);
  test_settled<R>(h, scale);
  test_periods<R>(h);
  test_jitter<R>(h, scale);
  test_fuzz<R>(h, scale);
}

int main(int argc, char** argv) {
  const double scale = check::cases_scale(argc, argv);
  run_all<MonoRig>(scale);
  run_all<StereoRig>(scale);
  return check::finish("test_safety");
}
