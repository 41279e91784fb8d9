// gazectl simulator: MuJoCo as the plant of a pan-tilt head, in C++, behind the loop's plant
// interface (sim/loop.hpp). The same plant as the Python one (gazectl/sim/mujoco_pan_tilt.py,
// PanTiltMujocoPlant, whose docstrings are the specification), written again here so that a closed
// loop runs without Python between the ticks. Like it:
//
//   * the model: the head's two links as MJCF (pan_tilt_mjcf: torque motors at the joints, the
//     effort limits as force range), compiled by MuJoCo here;
//   * sensing: ideal (read() is the true state);
//   * actuators: torque motors (the command as it is), or position / velocity servos whose law is
//     computed before every MuJoCo step from the state then (position: kp (q_ref - q) + kv (qd_ref -
//     qd) + ki I, velocity: kv (qd_ref - qd) + ki I), the integral I of the position (velocity)
//     error updated once per period over the nominal dt and clamped so that ki I alone never asks
//     for more than the effort limit; the torque clamped at the effort limit and held over the step;
//   * timing: a period dt is n = ceil(dt / timestep) equal steps of dt / n (no jitter);
//   * reset: clock 0, the pose clipped into the limits, MuJoCo's data not reset otherwise (its
//     warning counters, and so a divergence's cause, stay);
//   * divergence: MuJoCo's bad qpos / qvel warnings or a non-finite qpos, or a joint faster than
//     divergence_speed x its velocity limit, stop the plant (read / truth NaN; `divergence()` says why).
//
// Arithmetic: every per-joint formula is written in the Python plant's order of operations, so the
// two plants round alike (tests/python/test_mujoco_cpp.py compares their trajectories).
#pragma once

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sim/mujoco_api.hpp"
#include "sim/mujoco_plant.hpp"
#include "sim/plant.hpp"
#include "sim/rk4.hpp"
#include "sim/torso.hpp"

namespace gazectl::sim {

struct PanTiltMujocoConfig {
  using Vector2 = Eigen::Matrix<double, 2, 1>;
  std::string mjcf;  // pan_tilt_mjcf's model
  MujocoActuator actuator = MujocoActuator::Position;
  Vector2 effort_limit = Vector2::Ones();    // [N m]
  Vector2 velocity_limit = Vector2::Ones();  // [rad/s]
  double divergence_speed = 10.0;            // [x the velocity limits]
  std::array<std::string, 2> joint_names{"pan", "tilt"};
};

class PanTiltMujocoPlant {
 public:
  using MotorVector = Eigen::Matrix<double, 2, 1>;
  using MotorMatrix = Eigen::Matrix<double, 2, 2>;
  static constexpr int kMotors = 2;
  static constexpr int kBaseJoints = 0;
  static constexpr bool kExactSensing = false;  // as a plant written in Python: the loop recomputes its terms

  // Compiles the MJCF, puts the plant at the zero pose clipped into the limits, servo gains zero
  // (set_gains: the Python side computes them from mass_diagonal(), as PanTiltMujocoPlant does).
  // Throws std::invalid_argument on an MJCF MuJoCo refuses or that is not two hinges with motors.
  PanTiltMujocoPlant(const MujocoApi& api, PanTiltMujocoConfig cfg) : api_(api), cfg_(std::move(cfg)) {
    if (!api_.complete()) throw std::invalid_argument("PanTiltMujocoPlant: the MuJoCo API table is incomplete");
    MujocoApi::check_version(api_.version(), "in use");
    load_model();
    timestep_ = model_->opt.timestep;
    for (int i = 0; i < 2; ++i) {
      lower_[i] = model_->jnt_range[2 * i];
      upper_[i] = model_->jnt_range[2 * i + 1];
    }
    limit_lower_ = lower_;
    limit_upper_ = upper_;
    for (int i = 0; i < 2; ++i) data_->qpos[i] = clip(0.0, lower_[i], upper_[i]);
    api_.forward(model_, data_);
    reset(MotorVector::Zero(), MotorVector::Zero());
  }
  ~PanTiltMujocoPlant() {
    if (data_) api_.delete_data(data_);
    if (model_) api_.delete_model(model_);
  }
  PanTiltMujocoPlant(const PanTiltMujocoPlant&) = delete;
  PanTiltMujocoPlant& operator=(const PanTiltMujocoPlant&) = delete;

  // The servo gains per joint (position: kp, kv, ki; velocity: kv, ki; torque: unused).
  void set_gains(const MotorVector& kp, const MotorVector& kv, const MotorVector& ki) {
    for (int i = 0; i < 2; ++i)
      if (!(std::isfinite(kp[i]) && std::isfinite(kv[i]) && std::isfinite(ki[i])))
        throw std::invalid_argument("set_gains: the gains must be finite");
    kp_ = kp;
    kv_ = kv;
    ki_ = ki;
  }

  // ---- state -------------------------------------------------------------------------------
  // Clock 0, q0 clipped into the limits, moving at qd0, the servos holding the clipped q0.
  void reset(const MotorVector& q0, const MotorVector& qd0) noexcept {
    data_->time = 0.0;
    for (int i = 0; i < 2; ++i) {
      data_->qpos[i] = clip(q0[i], lower_[i], upper_[i]);
      data_->qvel[i] = qd0[i];
      data_->ctrl[i] = 0.0;
    }
    api_.forward(model_, data_);
    for (int i = 0; i < 2; ++i) q_ref_[i] = data_->qpos[i];
    qd_ref_.setZero();
    tau_.setZero();
    integral_.setZero();
    diverged_ = false;
    divergence_.clear();
  }
  // The state (ideal sensing: read is truth); NaN once diverged.
  void read(MotorVector* q, MotorVector* qd, TorsoState* base) const noexcept { truth(q, qd, base); }
  void truth(MotorVector* q, MotorVector* qd, TorsoState* base) const noexcept {
    *base = TorsoState{};
    if (diverged_) {
      q->setConstant(std::numeric_limits<double>::quiet_NaN());
      qd->setConstant(std::numeric_limits<double>::quiet_NaN());
      return;
    }
    for (int i = 0; i < 2; ++i) {
      (*q)[i] = data_->qpos[i];
      (*qd)[i] = data_->qvel[i];
    }
  }

  // ---- command -----------------------------------------------------------------------------
  void write(const PlantCommand<2>& u) noexcept {
    if (cfg_.actuator == MujocoActuator::Torque)
      write_torque(u.tau);
    else if (cfg_.actuator == MujocoActuator::Position)
      write_position(u.q_ref, u.qd_ref);
    else
      write_velocity(u.qd_cmd);  // the velocity command: qd_ref + kp (q_ref - q), as the loop gives a Python plant
  }
  void write_torque(const MotorVector& tau) noexcept { tau_ = tau; }
  void write_position(const MotorVector& q_ref, const MotorVector& qd_ref) noexcept {
    q_ref_ = q_ref;
    qd_ref_ = qd_ref;
  }
  void write_velocity(const MotorVector& qd_ref) noexcept { qd_ref_ = qd_ref; }

  // ---- time --------------------------------------------------------------------------------
  // One control period dt [s]: n = ceil(dt / timestep) steps of dt / n, the servo law before each.
  // A stopped (diverged) plant does not move. M0, b0: unused (the loop's interface).
  void advance(double dt, const MotorMatrix* = nullptr, const MotorVector* = nullptr) {
    if (!(dt > 0.0 && dt < std::numeric_limits<double>::infinity()))
      throw std::invalid_argument("dt must be a positive, finite number [s], got " + std::to_string(dt));
    if (diverged_) return;
    const long n = std::max(1L, static_cast<long>(std::ceil(dt / timestep_ - 1e-9)));
    model_->opt.timestep = dt / static_cast<double>(n);  // (left so, as the Python plant leaves it)
    MotorVector i_max;
    for (int i = 0; i < 2; ++i)
      i_max[i] = ki_[i] > 0.0 ? cfg_.effort_limit[i] / ki_[i] : std::numeric_limits<double>::infinity();
    const double* qpos = data_->qpos;
    const double* qvel = data_->qvel;
    const MujocoActuator a = cfg_.actuator;
    if (a == MujocoActuator::Position)
      for (int i = 0; i < 2; ++i) integral_[i] = clip(integral_[i] + (q_ref_[i] - qpos[i]) * dt, -i_max[i], i_max[i]);
    else if (a == MujocoActuator::Velocity)
      for (int i = 0; i < 2; ++i) integral_[i] = clip(integral_[i] + (qd_ref_[i] - qvel[i]) * dt, -i_max[i], i_max[i]);
    for (long k = 0; k < n; ++k) {
      for (int i = 0; i < 2; ++i) {
        double tau;
        if (a == MujocoActuator::Position)
          tau = kp_[i] * (q_ref_[i] - qpos[i]) + kv_[i] * (qd_ref_[i] - qvel[i]) + ki_[i] * integral_[i];
        else if (a == MujocoActuator::Velocity)
          tau = kv_[i] * (qd_ref_[i] - qvel[i]) + ki_[i] * integral_[i];
        else
          tau = tau_[i];
        data_->ctrl[i] = clip(tau, -cfg_.effort_limit[i], cfg_.effort_limit[i]);
      }
      api_.step(model_, data_);
    }
    steps_taken_ += n;
    check_divergence();
  }

  // Bit mask of the joints on a position limit (the band set_limit_band gave; default the model's).
  std::uint8_t at_limit(const MotorVector& q) const noexcept { return joints_at_limit<2>(q, limit_lower_, limit_upper_); }
  void set_limit_band(const MotorVector& lower, const MotorVector& upper) noexcept {
    limit_lower_ = lower;
    limit_upper_ = upper;
  }

  // ---- queries -----------------------------------------------------------------------------
  double time() const noexcept { return data_->time; }
  double timestep() const noexcept { return timestep_; }
  long steps_taken() const noexcept { return steps_taken_; }  // mj_step calls since construction
  const MotorVector& lower() const noexcept { return lower_; }
  const MotorVector& upper() const noexcept { return upper_; }
  const MotorVector& kp() const noexcept { return kp_; }
  const MotorVector& kv() const noexcept { return kv_; }
  const MotorVector& ki() const noexcept { return ki_; }
  bool diverged() const noexcept { return diverged_; }
  const std::string& divergence() const noexcept { return divergence_; }
  const PanTiltMujocoConfig& config() const noexcept { return cfg_; }
  // The diagonal of M(q) at the current state, armature included.
  MotorVector mass_diagonal() const {
    std::vector<mjtNum> M(4);
#if mjVERSION_HEADER >= 4000000
    api_.full_m(model_, data_, M.data());
#else
    api_.full_m(model_, M.data(), data_->qM);
#endif
    return MotorVector(M[0], M[3]);
  }

 private:
  static double clip(double x, double lo, double hi) noexcept { return std::min(std::max(x, lo), hi); }

  void load_model() {
    model_ = api_.load_mjcf(cfg_.mjcf, "gazectl_pan_tilt.xml", "PanTiltMujocoPlant");
    if (model_->nq != 2 || model_->nv != 2 || model_->nu != 2 || model_->njnt != 2)
      throw std::invalid_argument("PanTiltMujocoPlant: the MJCF must have 2 hinge joints and 2 motors, got nq = " +
                                  std::to_string(model_->nq) + ", nu = " + std::to_string(model_->nu));
    data_ = api_.make_data(model_);
    if (data_ == nullptr) throw std::runtime_error("PanTiltMujocoPlant: MuJoCo could not allocate its data");
  }

  // After a period: MuJoCo's bad qpos / qvel warnings or a non-finite qpos, else the first joint
  // beyond its speed bound (PanTiltMujocoPlant.advance's messages).
  void check_divergence() {
    const bool bad = data_->warning[mjWARN_BADQPOS].number || data_->warning[mjWARN_BADQVEL].number;
    if (bad || !(std::isfinite(data_->qpos[0]) && std::isfinite(data_->qpos[1]))) {
      diverged_ = true;
      divergence_ = "MuJoCo's state blew up (bad qpos / qvel warning)";
      return;
    }
    for (int i = 0; i < 2; ++i) {
      if (std::abs(data_->qvel[i]) > cfg_.divergence_speed * cfg_.velocity_limit[i]) {
        char buf[300];
        std::snprintf(buf, sizeof buf, "%s at %.3g rad/s, beyond %g x its velocity limit %.3g rad/s",
                      cfg_.joint_names[static_cast<std::size_t>(i)].c_str(), std::abs(data_->qvel[i]),
                      cfg_.divergence_speed, cfg_.velocity_limit[i]);
        diverged_ = true;
        divergence_ = buf;
        return;
      }
    }
  }

  MujocoApi api_;
  PanTiltMujocoConfig cfg_;
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
  double timestep_ = 0.0;
  MotorVector lower_ = MotorVector::Zero(), upper_ = MotorVector::Zero();
  MotorVector limit_lower_ = MotorVector::Zero(), limit_upper_ = MotorVector::Zero();
  MotorVector kp_ = MotorVector::Zero(), kv_ = MotorVector::Zero(), ki_ = MotorVector::Zero();
  MotorVector q_ref_ = MotorVector::Zero(), qd_ref_ = MotorVector::Zero(), tau_ = MotorVector::Zero();
  MotorVector integral_ = MotorVector::Zero();
  bool diverged_ = false;
  std::string divergence_;
  long steps_taken_ = 0;
};

}  // namespace gazectl::sim
