// gazectl: minimum-jerk reference generators, the baseline iCub's production gaze controller uses
// (iKinGazeCtrl: minimum-jerk profiles, neck 0.75 s, eyes 0.25 s by default).
//
// Per joint, a filter turns a goal (possibly moving) into a smooth reference q, qd, qdd. A new goal
// starts the minimum-jerk quintic from the reference's current state (q, qd, qdd) to rest at the
// goal in the duration T, and the reference follows it (evaluated at the time since it started);
// so q, qd and qdd stay continuous. For a step from rest this is exactly q0 + (g - q0) s(t / T),
// s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, at rest on the goal at t = T. A goal that moves every
// tick restarts the quintic every tick: the reference then lags the goal smoothly, as iCub's
// filter does.
//
// Timing convention: T here is the movement time of the exact profile (90 % of a step at
// 0.753 T). iCub's minJerkTrajGen is a third-order linear filter whose "trajectory time" T puts
// 90 % of a step at T; to mimic that timing, use a duration of about 1.33 x iCub's T.
//
// The tick (`update`) is noexcept, allocation-free and bounded; bad input there (NaN, inf,
// dt <= 0) returns MinJerkStatus::InvalidInput and leaves the state unchanged. Setting a duration
// validates and throws std::invalid_argument naming the field.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace gazectl {

// iCub's default trajectory times [s] (iKinGazeCtrl).
constexpr double kIcubNeckTrajectoryTime = 0.75;
constexpr double kIcubEyesTrajectoryTime = 0.25;

enum class MinJerkStatus : int {
  Moving = 0,        // on the way to the goal
  Arrived = 1,       // at rest on the goal
  InvalidInput = 2,  // NaN/inf goal or state, or dt <= 0: nothing changed
};

struct MinJerkState {
  double q = 0.0;    // [rad]
  double qd = 0.0;   // [rad/s]
  double qdd = 0.0;  // [rad/s^2]
};

// The minimum-jerk quintic from state s to rest at `goal` in `duration` [s] (> 0), at time t [s].
inline MinJerkState min_jerk_at(const MinJerkState& s, double goal, double duration, double t) noexcept {
  const double D = duration, h = goal - s.q;
  const double D2 = D * D, D3 = D2 * D;
  // q(t) = q0 + v0 t + a0/2 t^2 + c3 t^3 + c4 t^4 + c5 t^5, with q(D) = goal, qd(D) = qdd(D) = 0
  const double c3 = (20.0 * h - 12.0 * s.qd * D - 3.0 * s.qdd * D2) / (2.0 * D3);
  const double c4 = (-30.0 * h + 16.0 * s.qd * D + 3.0 * s.qdd * D2) / (2.0 * D3 * D);
  const double c5 = (12.0 * h - 6.0 * s.qd * D - s.qdd * D2) / (2.0 * D3 * D2);
  MinJerkState r;
  r.q = s.q + t * (s.qd + t * (0.5 * s.qdd + t * (c3 + t * (c4 + t * c5))));
  r.qd = s.qd + t * (s.qdd + t * (3.0 * c3 + t * (4.0 * c4 + t * 5.0 * c5)));
  r.qdd = s.qdd + t * (6.0 * c3 + t * (12.0 * c4 + t * 20.0 * c5));
  return r;
}

// One joint's minimum-jerk filter.
class MinJerkFilter {
 public:
  // Throws std::invalid_argument unless duration is finite and > 0 [s].
  explicit MinJerkFilter(double duration = kIcubNeckTrajectoryTime) { set_duration(duration); }

  void set_duration(double duration) {
    if (!(std::isfinite(duration) && duration > 0.0))
      throw std::invalid_argument("minimum-jerk duration must be a finite number > 0 s, got " + std::to_string(duration));
    duration_ = duration;
  }
  double duration() const noexcept { return duration_; }

  // At q [rad] with qd, qdd, the goal set to q (at rest when qd = qdd = 0, else coming to rest
  // at q within the duration).
  MinJerkStatus reset(double q, double qd = 0.0, double qdd = 0.0) noexcept {
    if (!(std::isfinite(q) && std::isfinite(qd) && std::isfinite(qdd))) return MinJerkStatus::InvalidInput;
    s_ = s0_ = {q, qd, qdd};
    goal_ = q;
    elapsed_ = 0.0;
    segment_ = (qd == 0.0 && qdd == 0.0) ? 0.0 : duration_;
    return segment_ == 0.0 ? MinJerkStatus::Arrived : MinJerkStatus::Moving;
  }

  // Advance the reference by dt [s] toward `goal` [rad].
  MinJerkStatus update(double goal, double dt) noexcept {
    if (!(std::isfinite(goal) && std::isfinite(dt) && dt > 0.0)) return MinJerkStatus::InvalidInput;
    if (goal != goal_) {  // a new quintic from where the reference is now
      goal_ = goal;
      s0_ = s_;
      elapsed_ = 0.0;
      segment_ = duration_;
    }
    if (segment_ == 0.0) return MinJerkStatus::Arrived;
    elapsed_ += dt;
    // Within a part in 1e9 of the end: arrive (the quintic's end state, exactly).
    if (elapsed_ >= segment_ * (1.0 - 1e-9)) {
      s_ = {goal_, 0.0, 0.0};
      segment_ = elapsed_ = 0.0;
      return MinJerkStatus::Arrived;
    }
    // The segment's quintic evaluated at the time since it started: no round-off builds up.
    s_ = min_jerk_at(s0_, goal_, segment_, elapsed_);
    return MinJerkStatus::Moving;
  }

  const MinJerkState& state() const noexcept { return s_; }
  double goal() const noexcept { return goal_; }
  double time_to_go() const noexcept { return segment_ - elapsed_; }  // [s]; 0 once arrived

 private:
  MinJerkState s_{}, s0_{};  // now, and at the start of the current quintic
  double goal_ = 0.0;
  double duration_ = kIcubNeckTrajectoryTime;
  double segment_ = 0.0;  // the current quintic's duration [s] (0: at rest on the goal)
  double elapsed_ = 0.0;  // time since it started [s]
};

// N joints: the first 3 are the neck's (neck_time), the others the eyes' (eye_time). N = 5 for one
// eye, 6 for the stereo head (tilt, version, vergence).
template <int N>
class MinJerkReference {
  static_assert(N > 3, "a head has 3 neck joints and at least one eye joint");

 public:
  using Vector = Eigen::Matrix<double, N, 1>;

  explicit MinJerkReference(double neck_time = kIcubNeckTrajectoryTime, double eye_time = kIcubEyesTrajectoryTime) {
    set_times(neck_time, eye_time);
  }

  // Throws std::invalid_argument naming the field unless both are finite and > 0 [s].
  void set_times(double neck_time, double eye_time) {
    for (const auto& [name, v] : {std::pair<const char*, double>{"neck_time", neck_time}, {"eye_time", eye_time}})
      if (!(std::isfinite(v) && v > 0.0))
        throw std::invalid_argument(std::string("minimum-jerk ") + name + " must be a finite number > 0 s, got " +
                                    std::to_string(v));
    for (int i = 0; i < N; ++i) f_[i].set_duration(i < 3 ? neck_time : eye_time);
  }

  // At rest at q [rad]; InvalidInput (nothing changed) if q has NaN/inf.
  MinJerkStatus reset(const Vector& q) noexcept {
    if (!q.allFinite()) return MinJerkStatus::InvalidInput;
    for (int i = 0; i < N; ++i) f_[i].reset(q[i]);
    return MinJerkStatus::Arrived;
  }

  // Advance every joint by dt [s] toward `goal` [rad]. Arrived once every joint is; InvalidInput
  // (nothing changed) if the goal has NaN/inf or dt <= 0.
  MinJerkStatus update(const Vector& goal, double dt) noexcept {
    if (!(goal.allFinite() && std::isfinite(dt) && dt > 0.0)) return MinJerkStatus::InvalidInput;
    bool arrived = true;
    for (int i = 0; i < N; ++i) arrived &= f_[i].update(goal[i], dt) == MinJerkStatus::Arrived;
    return arrived ? MinJerkStatus::Arrived : MinJerkStatus::Moving;
  }

  Vector q() const noexcept { return collect([](const MinJerkState& s) { return s.q; }); }
  Vector qd() const noexcept { return collect([](const MinJerkState& s) { return s.qd; }); }
  Vector qdd() const noexcept { return collect([](const MinJerkState& s) { return s.qdd; }); }
  const MinJerkFilter& joint(int i) const noexcept { return f_[i]; }

 private:
  template <class F>
  Vector collect(F f) const noexcept {
    Vector v;
    for (int i = 0; i < N; ++i) v[i] = f(f_[i].state());
    return v;
  }
  std::array<MinJerkFilter, N> f_;
};

}  // namespace gazectl
