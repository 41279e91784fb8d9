// gazectl: references a position / velocity servo can follow.
//
// The controller's reference step (ReferenceMode: Direct, ClosedLoop, MinimumJerk) gives q_des,
// qd_des, qdd_des. On a servo-driven head three things about them hurt:
//  * a goal solved on the measured neck moves with every encoder count; differenced twice at the
//    control rate, one count of a 4096-count encoder (1.5e-3 rad) at 1 kHz is ~1.5e3 rad/s^2 of
//    "feedforward" acceleration and ~1.5 rad/s of velocity;
//  * references may leave the joint range (a minimum-jerk quintic restarted from a moving state
//    overshoots its goal) or ask for more than the motor's speed (feedforward on a step);
//  * a velocity servo ignores q_ref: it integrates qd_ref, and any drift stays.
//
// ServoShaperN (one per controller, called once at the end of the reference step) fixes them,
// per control coordinate i, with ServoOptions:
//  1. q_des is clamped into [lower_i + margin, upper_i - margin] (`limits`);
//  2. with `filter`, qd_des and qdd_des are REPLACED by the state of a second-order low-pass
//     differentiator of q_des (x'' = w^2 (q_des - x) - 2 w x', critically damped at w =
//     `bandwidth`, semi-implicit Euler at the control rate): qd_des = x', qdd_des = x''. A jump of
//     q_des larger than one tick at the velocity limit (a new target: a saccade the servo plays
//     out itself) shifts the filter's state by the jump, so it gives no feedforward pulse; small
//     steps (an encoder count, a 30 Hz camera update) are smoothed. A step of height h gives at
//     most |x''| = w^2 h and |x'| = w h / e: for one count (1.53e-3 rad) at w = 150 rad/s,
//     34 rad/s^2 and 0.085 rad/s, against 1.5e3 rad/s^2 and 1.5 rad/s raw (its lag, 2 / w = 13 ms,
//     is what the choice of w trades: at 60 rad/s, 5.5 rad/s^2 and 33 ms); a goal dithering at
//     random by +-1 count gives at most 3 w^2 h (tests/cpp/test_servo.cpp; measured 2.1 w^2 h). On a ramp of slope v
//     the filtered velocity converges to v exactly (type 2), so pursuit keeps its feedforward;
//  3. qd_des is clamped to the velocity limit, qdd_des to `accel_limit` x the velocity limit
//     [1/s]; a qd_des held at its limit gets no qdd_des beyond it (nor do the differentiator's and
//     tracker's states: their acceleration is what their speed clamp let through), so a torque law
//     fed qdd_des never accelerates a joint past the speed it is told; at a position bound a qd_des
//     pointing out of the range is zeroed (and qdd_des with it);
//     With `track` such a jump is not handed to the servo as a step either: an offset d takes it
//     (q_des = goal - d) and returns to 0 critically damped (double pole `neck_bandwidth` /
//     `eye_bandwidth`) within the velocity and acceleration limits, its rate and acceleration
//     subtracted from the feedforward: a smooth, reachable path (a step into a PID servo overshoots
//     and drives the neck beyond its speed; the eyes, solved on the measured neck, then chase it),
//     while the goal's own motion (the eyes' counter-rotation) passes with no lag, as in iCub's
//     min-jerk saccades (controller.hpp, MinimumJerk) but velocity-limited and faster. With `lead` (a
//     known measurement delay) the eyes' q_des is led by lead x qd_des, and the controller solves
//     the goal for the target as it was lead ago (controller.hpp, the reference step): a goal as
//     old as the measured head it is solved on, so the lead brings target, neck and base to now
//     alike (leading a goal solved for the current target would put the eyes ahead of a moving
//     target by lead x its rate). With `smooth` (and `filter`) q_des itself comes from the differentiator
//     instead of the raw goal: x + 2 x' / w, the goal through w (w + 2 s) / (s + w)^2 (unit gain,
//     no lag on a ramp: x alone lags a ramp of slope v by 2 v / w; above w a first-order roll-off),
//     so most of the encoder counts and noise of the measured neck that the eyes' goal is solved
//     on do not reach the servo (+-1 count of dither: ~0.4 of its RMS at w = 150 rad/s, 1 kHz,
//     tests/cpp/test_servo.cpp); a new target's jump still passes at once, to the tracker;
//  4. the velocity command for a velocity servo, qd_cmd = qd_des + kp (q_des - q_measured),
//     kp = `neck_kp` / `eye_kp` [1/s], clamped to the velocity limit (computed always; shaping off
//     it uses the unshaped references).
//
// noexcept, allocation-free; the options are checked by validate() (throws std::invalid_argument
// naming the field), which the controller's constructor calls.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace gazectl {

struct ServoOptions {
  bool limits = false;       // clamp q_des into the range less `margin`, qd_des / qdd_des to the limits
  bool filter = false;       // feedforward from the low-pass differentiator (implies the clamps of 3.)
  double margin = 0.0087;    // [rad] (0.5 deg) kept from each position limit
  double bandwidth = 150.0;  // [rad/s] the differentiator's double pole w
  double accel_limit = 60.0; // [1/s] |qdd_des| <= accel_limit * the joint's velocity limit
  double neck_kp = 10.0;     // [1/s] the velocity command's position gain, neck joints
  double eye_kp = 40.0;      // [1/s] the same, eye joints
  bool track = false;        // a new target's jump played out by a rate- and acceleration-limited tracker
  double neck_bandwidth = 25.0;  // [rad/s] the tracker's double pole, neck joints
  double eye_bandwidth = 150.0;  // [rad/s] the same, eye joints
  double lead = 0.0;         // [s] a known measurement delay: the eyes' q_des led by lead x qd_des, the goal for the target of lead ago
  bool smooth = false;       // with `filter`: q_des is the differentiator's position state x, not the raw goal
  double encoder = 0.0;      // [rad] the neck encoders' count (0: off): the eyes' goal is solved on the neck's
                             // reference of `lead` ago where the measured count allows it (controller.hpp)
};

// The rate-dependent bounds (w dt <= 0.5, kp dt <= 1) apply only when the shaping is on (a
// controller at a low rate that does not shape keeps working); the values must be finite always.
inline void validate(const ServoOptions& o, double dt) {
  auto bad = [](const char* f, double v, const std::string& allowed) {
    throw std::invalid_argument(std::string("GazeController: invalid servo.") + f + " = " + std::to_string(v) +
                                "; allowed: " + allowed);
  };
  const bool on = o.limits || o.filter || o.track;
  const double r = on ? dt : 0.0;  // off: only finite and positive (>= 0 for the gains)
  if (!(std::isfinite(o.margin) && o.margin >= 0.0 && o.margin <= 0.1)) bad("margin", o.margin, "[0, 0.1] rad");
  if (!(std::isfinite(o.bandwidth) && o.bandwidth > 0.0 && o.bandwidth * r <= 0.5))
    bad("bandwidth", o.bandwidth, "in (0, 0.5 * rate] rad/s");
  if (!(std::isfinite(o.accel_limit) && o.accel_limit > 0.0)) bad("accel_limit", o.accel_limit, "a finite number > 0 [1/s]");
  if (!(std::isfinite(o.neck_kp) && o.neck_kp >= 0.0 && o.neck_kp * r <= 1.0)) bad("neck_kp", o.neck_kp, "in [0, rate] 1/s");
  if (!(std::isfinite(o.eye_kp) && o.eye_kp >= 0.0 && o.eye_kp * r <= 1.0)) bad("eye_kp", o.eye_kp, "in [0, rate] 1/s");
  if (!(std::isfinite(o.neck_bandwidth) && o.neck_bandwidth > 0.0 && o.neck_bandwidth * r <= 0.5))
    bad("neck_bandwidth", o.neck_bandwidth, "in (0, 0.5 * rate] rad/s");
  if (!(std::isfinite(o.eye_bandwidth) && o.eye_bandwidth > 0.0 && o.eye_bandwidth * r <= 0.5))
    bad("eye_bandwidth", o.eye_bandwidth, "in (0, 0.5 * rate] rad/s");
  if (!(std::isfinite(o.lead) && o.lead >= 0.0 && o.lead <= 0.1)) bad("lead", o.lead, "[0, 0.1] s");
  if (o.lead > 0.0 && !(o.filter || o.track)) bad("lead", o.lead, "0 unless filter or track is on (the lead is along their rate)");
  if (!(std::isfinite(o.encoder) && o.encoder >= 0.0 && o.encoder <= 0.01))
    bad("encoder", o.encoder, "[0, 0.01] rad (a count of the neck's encoders; 0: off)");
}

template <int N>
class ServoShaperN {
 public:
  using Vector = Eigen::Matrix<double, N, 1>;

  void reset() noexcept { started_ = false; }

  // Shapes q_des, qd_des, qdd_des in place (see the header comment) and writes qd_cmd (control
  // coordinates). lower(i), upper(i): the active range; max_step[i]: the velocity limit x dt;
  // n_neck: the first n_neck coordinates are the neck's (neck_kp, neck_bandwidth).
  template <class Lower, class Upper>
  void apply(const ServoOptions& o, double dt, int n_neck, const Vector& q_meas, Lower lower, Upper upper,
             const Vector& max_step, Vector* q_des, Vector* qd_des, Vector* qdd_des, Vector* qd_cmd) noexcept {
    const bool shape = o.limits || o.filter || o.track;
    for (int i = 0; i < N; ++i) {
      const double vmax = max_step[i] / dt, amax = o.accel_limit * vmax;
      const bool neck = i < n_neck;
      double q = (*q_des)[i], qd = (*qd_des)[i], qdd = (*qdd_des)[i];
      if (shape) {
        const double lo = lower(i), hi = upper(i);
        const double m = std::min(o.margin, 0.25 * (hi - lo));
        q = std::clamp(q, lo + m, hi - m);
        if (o.filter || o.track) {
          if (!started_ || !(std::isfinite(x_[i]) && std::isfinite(v_[i]) && std::isfinite(d_[i]) && std::isfinite(dv_[i]))) {
            x_[i] = prev_[i] = std::clamp(q_meas[i], lo + m, hi - m);  // where the head is
            v_[i] = d_[i] = dv_[i] = 0.0;
          }
          const double jump = q - prev_[i];
          prev_[i] = q;
          if (!(std::abs(jump) <= max_step[i])) {  // a new target (a saccade)
            x_[i] += jump;                         // the differentiator gives no pulse
            if (o.track) d_[i] += jump;            // the offset takes the jump and decays smoothly
          }
          // 2. the low-pass differentiator of the goal
          const double w = o.bandwidth;
          const double v0 = v_[i];
          v_[i] = std::clamp(v0 + dt * std::clamp(w * w * (q - x_[i]) - 2.0 * w * v0, -amax, amax), -vmax, vmax);
          const double a = (v_[i] - v0) / dt;  // the acceleration the speed limit let through
          x_[i] += dt * v_[i];
          if (o.filter) {
            // the goal low-passed at w, plus its ramp lag 2 v / w (less the tick x has just moved)
            if (o.smooth) q = x_[i] + v_[i] * (2.0 / w - dt);
            qd = v_[i];
            qdd = a;
          }
          // the tracker: q_des = goal - d, d -> 0 critically damped within the speed and acceleration limits
          if (o.track) {
            const double wt = neck ? o.neck_bandwidth : o.eye_bandwidth;
            const double dv0 = dv_[i];
            dv_[i] = std::clamp(dv0 + dt * std::clamp(-wt * wt * d_[i] - 2.0 * wt * dv0, -amax, amax), -vmax, vmax);
            const double ad = (dv_[i] - dv0) / dt;
            d_[i] += dt * dv_[i];
            q -= d_[i];
            qd -= dv_[i];
            qdd -= ad;
          }
          if (!neck) q += o.lead * qd;
          q = std::clamp(q, lo + m, hi - m);
        }
        // a qd_des held at the velocity limit has no acceleration beyond it: a torque law fed qdd_des
        // would otherwise push the joint past the limit it is told (a runaway on a plant without a
        // motor speed line)
        const double at = vmax * (1.0 - 1e-9);  // at the limit, to rounding
        const bool over = (qd >= at && qdd > 0.0) || (qd <= -at && qdd < 0.0);
        qd = std::clamp(qd, -vmax, vmax);
        qdd = over ? 0.0 : std::clamp(qdd, -amax, amax);
        if ((q <= lo + m && qd < 0.0) || (q >= hi - m && qd > 0.0)) {
          qd = 0.0;
          qdd = 0.0;
        }
        (*q_des)[i] = q;
        (*qd_des)[i] = qd;
        (*qdd_des)[i] = qdd;
      }
      (*qd_cmd)[i] = std::clamp(qd + (neck ? o.neck_kp : o.eye_kp) * (q - q_meas[i]), -vmax, vmax);
    }
    started_ = true;
  }

 private:
  Vector x_ = Vector::Zero(), v_ = Vector::Zero(), prev_ = Vector::Zero();  // the differentiator, the last goal
  Vector d_ = Vector::Zero(), dv_ = Vector::Zero();                          // the tracker's offset and its rate
  bool started_ = false;
};

}  // namespace gazectl
