// gazectl simulator: MuJoCo as the plant, in C++, behind the loop's plant interface (sim/loop.hpp),
// like the Pinocchio plant (sim/rigid_plant.hpp). The same plant as the Python one
// (gazectl/sim/mujoco_plant.py, whose docstring is the specification), written again here so that
// a closed loop runs without Python between the ticks:
//
//   MujocoPlant<NM, NB>: NM physical joints (5: one eye, 6: two eyes); NB = 0: a fixed base, NB = 3:
//     the one-eye head on iCub's torso (to_mjcf(..., torso=True): three torso hinges first in qpos /
//     qvel, unactuated, each with the armature torso_armature), whose motion is prescribed (a
//     TorsoPath, sim/torso.hpp) and pinned before every MuJoCo step as gazectl/sim/mujoco_torso.py
//     (TorsoDrive.pin) does: the torso's qpos, qvel at the step's start and qfrc_applied =
//     torso_armature x its acceleration at the step's middle. The MJCF text
//     (gazectl.descriptions.mjcf_export.to_mjcf: bodies, masses, friction, damping, armature, gear,
//     the ideal servos' affine actuators) is compiled by MuJoCo here; the plant's run-time
//     imperfections are applied around mj_step:
//     * timing: advance(dt) steps MuJoCo by the real period dt + jitter N(0, 1) (clipped to
//       [0, 2 dt]): as many whole steps as fit, then one shorter step for the remainder;
//     * measurement: after each period a sample of q (rounded to the encoder's count, plus
//       q_noise N(0, 1)) and qd (the true rate, or with an encoder and no velocity sensor the
//       backward difference of the quantised angle over the nominal period; plus qd_noise N(0, 1));
//       read() gives the sample delay_ticks old, or the newest at least `delay` old;
//     * actuators: torque motors (the command / gear, torque noise per write), ideal position /
//       velocity servos (MuJoCo's affine actuator; the integral term once per period, clamped so it
//       alone never asks for more than the effort limit; torque noise at the joints per period), or
//       firmware servos at servo_rate (the PID on the servo's own quantised encoder at the ticks of
//       the board's own clock, whatever the host's periods; the torque clamped at the effort limit
//       and held per servo period; torque noise per servo period);
//       motor_speed: the torque-speed line;
//     * moving base (NB = 3): the torso state (the path at the sample's time, exact) is sampled
//       with the joints and delayed with them (read's base), truth's base is the path now;
//     * divergence: MuJoCo's bad-state warnings, or a joint beyond divergence_speed x its velocity
//       limit, stop the plant (read / truth NaN; `divergence()` says why).
//
// The noise: three streams of standard normal draws (measurement, torque, jitter), consumed in the
// Python plant's order. Each is refilled in blocks by a source the caller gives: the Python binding
// hands it numpy Generators seeded as the Python plant seeds its own (SeedSequence(seed).spawn(3)),
// so the two plants draw the same numbers and their trajectories agree to rounding (tests/python/
// test_mujoco_cpp.py compares them).
//
// Arithmetic: every per-joint formula is written in the Python plant's order of operations (no
// reassociation), so that the two plants round alike.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sim/mujoco_api.hpp"
#include "sim/plant.hpp"
#include "sim/rk4.hpp"
#include "sim/torso.hpp"

namespace gazectl::sim {

// Standard normal draws, refilled in blocks from a source (source(out, n) writes n draws).
class NormalStream {
 public:
  using Source = std::function<void(double* out, int n)>;
  NormalStream() = default;
  NormalStream(Source source, int block) : source_(std::move(source)) {
    if (block < 1) throw std::invalid_argument("NormalStream: the block must hold at least one draw");
    buf_.resize(static_cast<std::size_t>(block));
    pos_ = buf_.size();  // empty: the first draw refills
  }
  bool has_source() const noexcept { return static_cast<bool>(source_); }
  double next() {
    if (pos_ == buf_.size()) refill();
    return buf_[pos_++];
  }

 private:
  void refill() {
    if (!source_) throw std::logic_error("NormalStream: noise drawn from a stream without a source");
    source_(buf_.data(), static_cast<int>(buf_.size()));
    pos_ = 0;
  }
  Source source_;
  std::vector<double> buf_;
  std::size_t pos_ = 0;
};

enum class MujocoActuator { Torque, Position, Velocity };

// The plant's run-time imperfections (gazectl.sim.imperfections.Imperfections; the model's own,
// mass_scale .. armature, are in the MJCF). Units as there.
struct MujocoRuntimeImperfections {
  double gear = 1.0;
  long encoder_counts = 0;
  double delay = 0.0;  // [s]
  long delay_ticks = 0;
  double q_noise = 0.0, qd_noise = 0.0, torque_noise = 0.0;  // [rad], [rad/s], [N m]
  double jitter = 0.0;                                      // [s]
  bool velocity_sensor = false;
  double servo_rate = 0.0;   // [Hz], 0: ideal servos
  double motor_speed = 0.0;  // [x the velocity limit], 0: none
};

template <int NM>
struct MujocoPlantConfig {
  double torso_armature = 0.0;     // [kg m^2] the torso joints' armature (a moving base; mjcf_export.TORSO_ARMATURE)
  std::optional<TorsoPath> torso;  // a moving base: its prescribed motion (none: held at zero until set_torso)
  using MotorVector = Eigen::Matrix<double, NM, 1>;
  std::string mjcf;  // the model (torque motors for firmware servos, else the actuator's own)
  MujocoActuator actuator = MujocoActuator::Torque;
  MujocoRuntimeImperfections imp;
  MotorVector kp = MotorVector::Zero(), kv = MotorVector::Zero(), ki = MotorVector::Zero();  // servos
  MotorVector velocity_limit = MotorVector::Ones();                                          // [rad/s]
  double divergence_speed = std::numeric_limits<double>::infinity();
  std::vector<std::string> joint_names;
};

template <int NM, int NB = 0>
class MujocoPlant {
  static_assert(NB == 0 || NB == kTorsoJoints, "a fixed base (NB = 0) or iCub's torso (NB = 3)");

 public:
  using MotorVector = Eigen::Matrix<double, NM, 1>;
  using MotorMatrix = Eigen::Matrix<double, NM, NM>;
  static constexpr int kMotors = NM;
  static constexpr int kBaseJoints = NB;
  static constexpr bool kExactSensing = false;
  static constexpr double kStretch = 1.25;  // the longest step, in time steps (mujoco_checks.STRETCH)

  // Compiles the MJCF and puts the plant at rest at the zero pose clipped into the limits (which,
  // as in the Python plant, takes the first sample: measurement noise is drawn here already).
  // Throws std::invalid_argument on a bad configuration or an MJCF MuJoCo refuses.
  MujocoPlant(const MujocoApi& api, MujocoPlantConfig<NM> cfg, NormalStream meas, NormalStream torque,
              NormalStream jitter)
      : api_(api), cfg_(std::move(cfg)), rng_meas_(std::move(meas)), rng_torque_(std::move(torque)),
        rng_jitter_(std::move(jitter)) {
    if (!api_.complete()) throw std::invalid_argument("MujocoPlant: the MuJoCo API table is incomplete");
    MujocoApi::check_version(api_.version(), "in use");
    if (static_cast<int>(cfg_.joint_names.size()) != NM)
      throw std::invalid_argument("MujocoPlant: " + std::to_string(NM) + " joint names needed");
    if (NB > 0 && !(cfg_.torso_armature > 0.0 && std::isfinite(cfg_.torso_armature)))
      throw std::invalid_argument("MujocoPlant: a moving base needs the torso's armature (> 0, finite)");
    if (cfg_.torso) set_torso(*cfg_.torso);  // before the reset below, which puts the torso at its t = 0 state
    load_model();
    const MujocoRuntimeImperfections& imp = cfg_.imp;
    firmware_ = cfg_.actuator != MujocoActuator::Torque && imp.servo_rate > 0.0;
    timestep_ = model_->opt.timestep;
    for (int i = 0; i < NM; ++i) {
      lower_[i] = model_->jnt_range[2 * (NB + i)];
      upper_[i] = model_->jnt_range[2 * (NB + i) + 1];
      effort_[i] = std::abs(model_->actuator_forcerange[2 * i + 1]) * model_->actuator_gear[6 * i];
    }
    limit_lower_ = lower_;
    limit_upper_ = upper_;
    if (!(cfg_.divergence_speed > 1.0))
      throw std::invalid_argument("divergence_speed must be a number > 1 (times the velocity limits; inf: off)");
    speed_bound_ = cfg_.divergence_speed * cfg_.velocity_limit;
    const double slowest = speed_bound_.minCoeff();
    check_speed_ = std::isfinite(slowest * slowest);  // as the Python plant decides it
    torque_noise_ = imp.torque_noise;
    inv_gear_ = 1.0 / imp.gear;
    constexpr double pi = 3.141592653589793;  // Python's math.pi, the same double
    quantum_ = imp.encoder_counts ? 2.0 * pi / static_cast<double>(imp.encoder_counts) : 0.0;
    jitter_ = imp.jitter;
    exact_sensing_ = !(imp.encoder_counts || imp.q_noise != 0.0 || imp.qd_noise != 0.0 || imp.delay != 0.0 ||
                       imp.delay_ticks);
    differenced_ = imp.encoder_counts && !imp.velocity_sensor;
    servo_period_ = firmware_ ? 1.0 / imp.servo_rate : 0.0;
    if (firmware_ && servo_period_ < timestep_ * (1 - 1e-9))
      throw std::invalid_argument("servo_rate is faster than MuJoCo's step: use a timestep <= 1 / servo_rate");
    speed_line_ = imp.motor_speed != 0.0;
    if (speed_line_) w0_ = imp.motor_speed * cfg_.velocity_limit;
    if (cfg_.actuator != MujocoActuator::Torque) {
      if (cfg_.actuator == MujocoActuator::Position && !(cfg_.kp.array() > 0.0).all())
        throw std::invalid_argument("position servos need kp > 0 on every joint");
      if (cfg_.actuator == MujocoActuator::Velocity && !(cfg_.kv.array() > 0.0).all())
        throw std::invalid_argument("velocity servos need kv > 0 on every joint");
      for (int i = 0; i < NM; ++i)
        i_max_[i] = cfg_.ki[i] > 0.0 ? effort_[i] / cfg_.ki[i] : std::numeric_limits<double>::infinity();
    }
    if ((imp.q_noise != 0.0 || imp.qd_noise != 0.0) && !rng_meas_.has_source())
      throw std::invalid_argument("measurement noise needs the measurement stream's source");
    if (torque_noise_ != 0.0 && !rng_torque_.has_source())
      throw std::invalid_argument("torque noise needs the torque stream's source");
    if (jitter_ != 0.0 && !rng_jitter_.has_source()) throw std::invalid_argument("jitter needs the jitter stream's source");
    MotorVector z;
    for (int i = 0; i < NM; ++i) z[i] = std::min(std::max(0.0, lower_[i]), upper_[i]);  // np.clip(0, lower, upper)
    reset(z, MotorVector::Zero());
  }
  ~MujocoPlant() {
    if (data_) api_.delete_data(data_);
    if (model_) api_.delete_model(model_);
  }
  MujocoPlant(const MujocoPlant&) = delete;
  MujocoPlant& operator=(const MujocoPlant&) = delete;

  // ---- state -------------------------------------------------------------------------------
  // At rest (or moving at qd0) at q0 [rad], clock 0, servos holding q0, the measurement buffer
  // refilled with the new state. Throws std::invalid_argument for q0 outside the joint limits.
  void reset(const MotorVector& q0, const MotorVector& qd0) {
    for (int i = 0; i < NM; ++i) {
      if (!std::isfinite(q0[i]) || !std::isfinite(qd0[i]))
        throw std::invalid_argument("reset: q0[" + std::to_string(i) + "] and qd0[" + std::to_string(i) + "] (" +
                                    cfg_.joint_names[i] + ") must be finite");
      if (q0[i] < lower_[i] - 1e-12 || q0[i] > upper_[i] + 1e-12) {
        char buf[200];
        std::snprintf(buf, sizeof buf, "q0[%d] (%s) = %.6g rad is outside its limits [%.6g, %.6g] rad", i,
                      cfg_.joint_names[i].c_str(), q0[i], lower_[i], upper_[i]);
        throw std::invalid_argument(buf);
      }
    }
    api_.reset_data(model_, data_);
    for (int i = 0; i < NM; ++i) {
      qpos_[i] = q0[i];
      qvel_[i] = qd0[i];
      data_->ctrl[i] = 0.0;
    }
    if constexpr (NB > 0) pin(0.0, timestep_);
    api_.forward(model_, data_);
    t_goal_ = 0.0;
    q_ref_ = q0;
    qd_ref_.setZero();
    x_ref_ = q0;
    integral_.setZero();
    have_fw_prev_ = false;
    fw_ticks_ = 0;
    diverged_ = false;
    divergence_.clear();
    fifo_clear();
    have_prev_sample_ = false;
    steps_taken_ = 0;
    sample(0.0);
  }

  // The measured state (quantised, delayed, noisy); NaN once diverged. `base`: the torso state
  // sampled with the joints (as old; exact), NaN once diverged; zero on a fixed base.
  void read(MotorVector* q, MotorVector* qd, TorsoState* base) const noexcept {
    *base = TorsoState{};
    if (diverged_) {
      constexpr double nan = std::numeric_limits<double>::quiet_NaN();
      q->setConstant(nan);
      qd->setConstant(nan);
      if (NB > 0) base->q = base->v = base->a = TorsoVector::Constant(nan);
      return;
    }
    const Sample& s = fifo_at(0);
    *q = s.q;
    *qd = s.qd;
    if (NB > 0) *base = s.base;
  }
  // The true state; NaN once diverged. `base`: the torso's prescribed state now (also once diverged,
  // as MujocoPlant.truth_base); zero on a fixed base.
  void truth(MotorVector* q, MotorVector* qd, TorsoState* base) const noexcept {
    *base = torso_state(data_->time);
    if (diverged_) {
      q->setConstant(std::numeric_limits<double>::quiet_NaN());
      qd->setConstant(std::numeric_limits<double>::quiet_NaN());
      return;
    }
    for (int i = 0; i < NM; ++i) {
      (*q)[i] = qpos_[i];
      (*qd)[i] = qvel_[i];
    }
  }

  // ---- moving base ------------------------------------------------------------------------
  // The torso's prescribed motion, a function of the plant's clock from t = 0 (the plant on iCub's
  // torso only); set it before reset, which puts the torso at its t = 0 state. Throws
  // std::invalid_argument on a fixed base or a path that cannot be evaluated.
  void set_torso(const TorsoPath& path) {
    if (NB == 0) throw std::invalid_argument("set_torso: this MujocoPlant has a fixed base");
    path.check();
    torso_ = path;
  }
  // The torso held at zero.
  void clear_torso() noexcept { torso_.reset(); }
  bool has_torso() const noexcept { return torso_.has_value(); }
  // The torso's prescribed state at t [s] (zero: a fixed base, or the torso held at zero).
  TorsoState torso_state(double t) const noexcept {
    if (NB == 0 || !torso_) return TorsoState{};
    return torso_->at(t);
  }

  // ---- command -----------------------------------------------------------------------------
  // The loop's command: torques, (q_ref, qd_ref), or the velocity command qd_cmd.
  void write(const PlantCommand<NM>& u) {
    if (cfg_.actuator == MujocoActuator::Torque)
      write_torque(u.tau);
    else if (cfg_.actuator == MujocoActuator::Position)
      write_position(u.q_ref, u.qd_ref);
    else
      write_velocity(u.qd_cmd);
  }
  // Joint torques [N m]: torque noise added, the speed line (with motor_speed), / gear to the motors.
  void write_torque(const MotorVector& u) {
    require(MujocoActuator::Torque, "write_torque");
    finite(u, "u");
    MotorVector tau = u;
    if (torque_noise_ != 0.0)
      for (int i = 0; i < NM; ++i) tau[i] = tau[i] + torque_noise_ * rng_torque_.next();
    if (speed_line_) {
      clip_effort(&tau);
      apply_speed_line(&tau);
    }
    for (int i = 0; i < NM; ++i) data_->ctrl[i] = inv_gear_ == 1.0 ? tau[i] : tau[i] * inv_gear_;
  }
  void write_position(const MotorVector& q_ref, const MotorVector& qd_ref) {
    require(MujocoActuator::Position, "write_position");
    finite(q_ref, "q_ref");
    finite(qd_ref, "qd_ref");
    q_ref_ = q_ref;
    qd_ref_ = qd_ref;
  }
  void write_velocity(const MotorVector& qd_ref) {
    require(MujocoActuator::Velocity, "write_velocity");
    finite(qd_ref, "qd_ref");
    qd_ref_ = qd_ref;
  }

  // ---- time --------------------------------------------------------------------------------
  // One control period dt [s] (jittered), the command held; then the encoders' sample. A stopped
  // (diverged) plant does not move. M0, b0: unused (the loop's interface).
  void advance(double dt, const MotorMatrix* = nullptr, const MotorVector* = nullptr) {
    if (!(dt > 0.0 && dt < std::numeric_limits<double>::infinity()))
      throw std::invalid_argument("dt must be a positive, finite number [s], got " + std::to_string(dt));
    if (diverged_) return;
    if (firmware_) {
      advance_firmware(dt);
      return;
    }
    double real = dt;
    if (jitter_ != 0.0) real = std::min(std::max(real + jitter_ * rng_jitter_.next(), 0.0), 2.0 * real);
    double* ctrl = data_->ctrl;
    const double* qpos = qpos_;
    if (cfg_.actuator == MujocoActuator::Position) {
      for (int i = 0; i < NM; ++i) {
        integral_[i] += (q_ref_[i] - qpos[i]) * real;
        integral_[i] = clip(integral_[i], -i_max_[i], i_max_[i]);
        ctrl[i] = q_ref_[i] + (cfg_.kv[i] * qd_ref_[i] + cfg_.ki[i] * integral_[i]) / cfg_.kp[i];
      }
    } else if (cfg_.actuator == MujocoActuator::Velocity) {
      for (int i = 0; i < NM; ++i) {
        x_ref_[i] += qd_ref_[i] * real;
        x_ref_[i] = clip(x_ref_[i], qpos[i] - i_max_[i], qpos[i] + i_max_[i]);
        ctrl[i] = qd_ref_[i] + cfg_.ki[i] * (x_ref_[i] - qpos[i]) / cfg_.kv[i];
      }
    }
    if (cfg_.actuator != MujocoActuator::Torque && torque_noise_ != 0.0)  // the servo motor's ripple, per period
      for (int i = 0; i < NM; ++i) data_->qfrc_applied[NB + i] = torque_noise_ * rng_torque_.next();
    t_goal_ += real;
    step_to(t_goal_);
    if (bad_state()) {
      diverge();
      return;
    }
    end_of_period(dt);
  }

  // Bit mask of the joints on a position limit (the band set_limit_band gave; default the model's).
  std::uint8_t at_limit(const MotorVector& q) const noexcept { return joints_at_limit<NM>(q, limit_lower_, limit_upper_); }
  void set_limit_band(const MotorVector& lower, const MotorVector& upper) noexcept {
    limit_lower_ = lower;
    limit_upper_ = upper;
  }

  // ---- queries -----------------------------------------------------------------------------
  double time() const noexcept { return data_->time; }
  double timestep() const noexcept { return timestep_; }
  long steps_taken() const noexcept { return steps_taken_; }  // mj_step calls since the last reset
  const MotorVector& effort_limit() const noexcept { return effort_; }
  const MotorVector& lower() const noexcept { return lower_; }
  const MotorVector& upper() const noexcept { return upper_; }
  bool diverged() const noexcept { return diverged_; }
  const std::string& divergence() const noexcept { return divergence_; }
  const MujocoPlantConfig<NM>& config() const noexcept { return cfg_; }
  static constexpr bool moving_base() noexcept { return NB > 0; }
  const mjModel* model() const noexcept { return model_; }
  const mjData* data() const noexcept { return data_; }
  // The diagonal of M(q) at the current state (after reset: the reset pose), armature included.
  MotorVector mass_diagonal() const {
    std::vector<mjtNum> M(static_cast<std::size_t>(model_->nv) * static_cast<std::size_t>(model_->nv));
#if mjVERSION_HEADER >= 4000000
    api_.full_m(model_, data_, M.data());
#else
    api_.full_m(model_, M.data(), data_->qM);
#endif
    MotorVector d;
    const std::size_t nv = static_cast<std::size_t>(model_->nv);
    for (int i = 0; i < NM; ++i) d[i] = M[static_cast<std::size_t>(NB + i) * (nv + 1)];
    return d;
  }

 private:
  struct Sample {
    double t = 0.0;
    MotorVector q = MotorVector::Zero(), qd = MotorVector::Zero();
    TorsoState base;  // the torso at t (a moving base)
  };

  static double clip(double x, double lo, double hi) noexcept { return std::min(std::max(x, lo), hi); }

  void load_model() {
    model_ = api_.load_mjcf(cfg_.mjcf, "gazectl_plant.xml", "MujocoPlant");
    if (model_->nq != NM + NB || model_->nv != NM + NB || model_->nu != NM || model_->njnt != NM + NB)
      throw std::invalid_argument("MujocoPlant: the MJCF must have " + std::to_string(NB) + " torso and " +
                                  std::to_string(NM) + " head hinge joints and " + std::to_string(NM) +
                                  " actuators, got nq = " + std::to_string(model_->nq) +
                                  ", nu = " + std::to_string(model_->nu));
    data_ = api_.make_data(model_);
    if (data_ == nullptr) throw std::runtime_error("MujocoPlant: MuJoCo could not allocate its data");
    qpos_ = data_->qpos + NB;  // the head's joints follow the torso's (fixed for the data's lifetime)
    qvel_ = data_->qvel + NB;
  }

  void require(MujocoActuator a, const char* what) const {
    if (cfg_.actuator != a) throw std::invalid_argument(std::string(what) + " does not apply to this plant's actuator");
  }
  void finite(const MotorVector& v, const char* name) const {
    for (int i = 0; i < NM; ++i)
      if (!std::isfinite(v[i]))
        throw std::invalid_argument(std::string(name) + "[" + std::to_string(i) + "] (" + cfg_.joint_names[i] +
                                    ") must be finite, got " + std::to_string(v[i]));
  }

  void clip_effort(MotorVector* tau) const noexcept {
    for (int i = 0; i < NM; ++i) (*tau)[i] = clip((*tau)[i], -effort_[i], effort_[i]);
  }
  // The motor's torque-speed line: in the direction of motion at most effort (1 - |w| / w0).
  void apply_speed_line(MotorVector* tau) const noexcept {
    for (int i = 0; i < NM; ++i) {
      const double frac = qvel_[i] / w0_[i];
      const double e = effort_[i];
      (*tau)[i] = clip((*tau)[i], -e * clip(1.0 + frac, 0.0, 1.0), e * clip(1.0 - frac, 0.0, 1.0));
    }
  }

  // n MuJoCo steps of h [s] (the model's time step already h); on a moving base the torso pinned
  // before each.
  void steps(long n, double h) {
    for (long k = 0; k < n; ++k) {
      if constexpr (NB > 0) pin(data_->time, h);
      api_.step(model_, data_);
    }
    steps_taken_ += n;
  }
  // Before a step of h [s] from t [s]: the torso at its prescribed angle and rate, driven at its
  // prescribed acceleration at the step's midpoint (mujoco_torso.TorsoDrive.pin).
  void pin(double t, double h) noexcept {
    if (!torso_) {
      for (int i = 0; i < NB; ++i) data_->qpos[i] = data_->qvel[i] = data_->qfrc_applied[i] = 0.0;
      return;
    }
    const TorsoState now = torso_->at(t), mid = torso_->at(t + 0.5 * h);
    for (int i = 0; i < NB; ++i) {
      data_->qpos[i] = now.q[i];
      data_->qvel[i] = now.v[i];
      data_->qfrc_applied[i] = cfg_.torso_armature * mid.a[i];
    }
  }
  // MuJoCo from its clock to `end` [s]: a whole number of time steps as such; otherwise n equal
  // steps, n the whole steps that fit (at least 1), or one more if those would be longer than
  // kStretch time steps (MujocoPlant's module docstring, "Timing"; mujoco_checks.STRETCH).
  void step_to(double end) {
    const double ts = timestep_;
    const double span = end - data_->time;
    if (!(span > 1e-9 * ts)) return;
    long n = std::max(1L, static_cast<long>(span / ts + 1e-9));
    if (std::abs(span - static_cast<double>(n) * ts) <= 1e-9 * ts) {  // whole steps
      steps(n, ts);
      return;
    }
    if (span > static_cast<double>(n) * kStretch * ts) ++n;
    const double h = span / static_cast<double>(n);
    model_->opt.timestep = h;
    steps(n, h);
    model_->opt.timestep = ts;
  }
  bool bad_state() const noexcept {
    return data_->warning[mjWARN_BADQPOS].number || data_->warning[mjWARN_BADQVEL].number ||
           data_->warning[mjWARN_BADQACC].number;
  }

  // The board keeps its own clock: a PID at each whole servo period from the reset, on the
  // reference written last before it (MujocoPlant's module docstring, "Firmware servos").
  void advance_firmware(double dt) {
    double real = dt;
    if (jitter_ != 0.0) real = std::min(std::max(real + jitter_ * rng_jitter_.next(), 0.0), 2.0 * real);
    const double ts = timestep_, period = servo_period_;
    t_goal_ += real;
    const bool pos = cfg_.actuator == MujocoActuator::Position;
    while (t_goal_ - data_->time > 1e-9 * ts) {
      double tick = static_cast<double>(fw_ticks_) * period;  // the board's next tick
      if (data_->time >= tick - 1e-9 * ts) {                  // due: the PID
        ++fw_ticks_;
        tick = static_cast<double>(fw_ticks_) * period;
        MotorVector q, qd, tau;
        for (int i = 0; i < NM; ++i) q[i] = qpos_[i];
        if (quantum_ != 0.0) quantise(&q);
        if (differenced_) {
          for (int i = 0; i < NM; ++i) qd[i] = have_fw_prev_ ? (q[i] - fw_q_prev_[i]) / period : 0.0;
          fw_q_prev_ = q;
          have_fw_prev_ = true;
        } else {
          for (int i = 0; i < NM; ++i) qd[i] = qvel_[i];
        }
        for (int i = 0; i < NM; ++i) {
          if (pos) {
            integral_[i] += (q_ref_[i] - q[i]) * period;
            integral_[i] = clip(integral_[i], -i_max_[i], i_max_[i]);
            tau[i] = cfg_.kp[i] * (q_ref_[i] - q[i]) + cfg_.kv[i] * (qd_ref_[i] - qd[i]) + cfg_.ki[i] * integral_[i];
          } else {
            x_ref_[i] += qd_ref_[i] * period;
            x_ref_[i] = clip(x_ref_[i], q[i] - i_max_[i], q[i] + i_max_[i]);
            tau[i] = cfg_.kv[i] * (qd_ref_[i] - qd[i]) + cfg_.ki[i] * (x_ref_[i] - q[i]);
          }
        }
        clip_effort(&tau);
        if (speed_line_) apply_speed_line(&tau);
        if (torque_noise_ != 0.0)  // the motor's torque ripple, drawn per servo period
          for (int i = 0; i < NM; ++i) tau[i] = tau[i] + torque_noise_ * rng_torque_.next();
        for (int i = 0; i < NM; ++i) data_->ctrl[i] = tau[i] * inv_gear_;
      }
      step_to(std::min(tick, t_goal_));  // the torque held to the next tick or the period's end
      if (bad_state()) {
        diverge();
        return;
      }
    }
    end_of_period(dt);
  }

  void quantise(MotorVector* q) const noexcept {
    for (int i = 0; i < NM; ++i) (*q)[i] = std::nearbyint((*q)[i] / quantum_) * quantum_;  // numpy's round: half to even
  }

  // A period's end: a joint beyond its speed bound is a divergence, else the encoders' sample.
  void end_of_period(double dt) {
    if (check_speed_)
      for (int i = 0; i < NM; ++i)
        if (!(std::abs(qvel_[i]) <= speed_bound_[i])) {  // NaN fails too
          diverge();
          return;
        }
    sample(dt);
  }

  void sample(double dt) {
    Sample s;
    s.t = data_->time;
    for (int i = 0; i < NM; ++i) {
      s.q[i] = qpos_[i];
      s.qd[i] = qvel_[i];
    }
    if constexpr (NB > 0) s.base = torso_state(s.t);
    if (exact_sensing_) {  // no quantisation, noise or delay: the newest sample is the reading
      fifo_clear();
      s.t = 0.0;
      fifo_push(s);
      return;
    }
    const MujocoRuntimeImperfections& imp = cfg_.imp;
    if (quantum_ != 0.0) quantise(&s.q);
    if (differenced_) {  // the driver's backward difference over its nominal period
      const bool have = have_prev_sample_;
      const MotorVector prev = q_prev_sample_;
      q_prev_sample_ = s.q;
      have_prev_sample_ = true;
      for (int i = 0; i < NM; ++i) s.qd[i] = (!have || dt <= 0.0) ? 0.0 : (s.q[i] - prev[i]) / dt;
    }
    if (imp.q_noise != 0.0)
      for (int i = 0; i < NM; ++i) s.q[i] += imp.q_noise * rng_meas_.next();
    if (imp.qd_noise != 0.0)
      for (int i = 0; i < NM; ++i) s.qd[i] += imp.qd_noise * rng_meas_.next();
    fifo_push(s);
    if (imp.delay_ticks) {
      while (fifo_size_ > static_cast<std::size_t>(imp.delay_ticks) + 1) fifo_pop();
    } else if (imp.delay != 0.0) {
      // keep the newest sample at least `delay` old, and everything after it
      const double cutoff = fifo_at(fifo_size_ - 1).t - imp.delay + 1e-12;
      while (fifo_size_ > 1 && fifo_at(1).t <= cutoff) fifo_pop();
    } else {
      while (fifo_size_ > 1) fifo_pop();
    }
  }

  // Stop: say why (MuJoCo's bad-state warnings, else the fastest joint beyond its bound).
  void diverge() {
    diverged_ = true;
    char buf[400];
    std::string bad;
    const std::pair<int, const char*> kinds[3] = {
        {mjWARN_BADQPOS, "mjWARN_BADQPOS"}, {mjWARN_BADQVEL, "mjWARN_BADQVEL"}, {mjWARN_BADQACC, "mjWARN_BADQACC"}};
    for (const auto& [w, name] : kinds) {
      const int k = data_->warning[w].number;
      if (k) bad += (bad.empty() ? "" : ", ") + std::string(name) + " x" + std::to_string(k);
    }
    if (!bad.empty()) {
      std::snprintf(buf, sizeof buf,
                    "MuJoCo reported a bad state (%s: a NaN or a value beyond 1e10) and reset its data to qpos0 within "
                    "the period ending at t = %.6g s",
                    bad.c_str(), t_goal_);
    } else {
      int worst = 0;
      double r_max = -1.0;
      for (int i = 0; i < NM; ++i) {
        double r = std::abs(qvel_[i]) / speed_bound_[i];
        if (std::isnan(r)) r = std::numeric_limits<double>::infinity();
        if (r > r_max) {
          r_max = r;
          worst = i;
        }
      }
      std::snprintf(buf, sizeof buf,
                    "joint %s moves at %.4g rad/s at t = %.6g s, beyond %g x its velocity limit (%.4g rad/s): the "
                    "loop is unstable",
                    cfg_.joint_names[worst].c_str(), std::abs(qvel_[worst]), t_goal_, cfg_.divergence_speed,
                    cfg_.velocity_limit[worst]);
    }
    divergence_ = buf;
  }

  // The measurement line: a ring buffer of samples, oldest first.
  void fifo_clear() noexcept {
    fifo_head_ = 0;
    fifo_size_ = 0;
  }
  void fifo_push(const Sample& s) {
    if (fifo_size_ == fifo_.size()) {  // grow (rare: only while a delay line fills the first time)
      std::vector<Sample> bigger(fifo_.empty() ? 8 : 2 * fifo_.size());
      for (std::size_t i = 0; i < fifo_size_; ++i) bigger[i] = fifo_at(i);
      fifo_.swap(bigger);
      fifo_head_ = 0;
    }
    fifo_[(fifo_head_ + fifo_size_) % fifo_.size()] = s;
    ++fifo_size_;
  }
  void fifo_pop() noexcept {
    fifo_head_ = (fifo_head_ + 1) % fifo_.size();
    --fifo_size_;
  }
  const Sample& fifo_at(std::size_t i) const noexcept { return fifo_[(fifo_head_ + i) % fifo_.size()]; }

  MujocoApi api_;
  MujocoPlantConfig<NM> cfg_;
  NormalStream rng_meas_, rng_torque_, rng_jitter_;
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
  double* qpos_ = nullptr;  // the head's joints in data_->qpos / qvel (after the torso's)
  double* qvel_ = nullptr;
  std::optional<TorsoPath> torso_;  // the prescribed torso (a moving base; none: held at zero)
  bool firmware_ = false, exact_sensing_ = true, differenced_ = false, speed_line_ = false, check_speed_ = false;
  double timestep_ = 0.0, torque_noise_ = 0.0, inv_gear_ = 1.0, quantum_ = 0.0, jitter_ = 0.0, servo_period_ = 0.0;
  MotorVector lower_, upper_, limit_lower_, limit_upper_, effort_, speed_bound_;
  MotorVector w0_ = MotorVector::Zero();
  MotorVector i_max_ = MotorVector::Constant(std::numeric_limits<double>::infinity());
  // the command and the servos' state
  double t_goal_ = 0.0;
  long fw_ticks_ = 0;  // the firmware board's ticks since reset (its clock)
  MotorVector q_ref_ = MotorVector::Zero(), qd_ref_ = MotorVector::Zero(), x_ref_ = MotorVector::Zero();
  MotorVector integral_ = MotorVector::Zero(), fw_q_prev_ = MotorVector::Zero(), q_prev_sample_ = MotorVector::Zero();
  bool have_fw_prev_ = false, have_prev_sample_ = false;
  bool diverged_ = false;
  std::string divergence_;
  long steps_taken_ = 0;
  std::vector<Sample> fifo_;
  std::size_t fifo_head_ = 0, fifo_size_ = 0;
};

}  // namespace gazectl::sim
