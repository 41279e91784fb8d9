// gazectl simulator: a plant and a dynamics model behind virtual calls, for the loop (sim/loop.hpp).
//
// The loop is a template over (controller, plant, model, hook). The Python module runs every
// controller against five to seven plants (Pinocchio on a fixed or moving base, MuJoCo on a fixed
// or moving base or a pan-tilt head, a plant written in Python), so binding them directly compiled
// the loop 34 times. Through AnyPlant / AnyModel it compiles once per (controller, hook) pair, and
// each plant once; a tick then makes seven virtual calls (a few nanoseconds against the
// microseconds of a plant's step). The numbers are the same: the plant's own code runs unchanged.
//
//   gazectl::sim::PlantRef<P> erased(plant);      // AnyPlant<P::kMotors>&: forwards every call to plant
//   gazectl::sim::ModelRef<M> erased_model(model);  // AnyModel<NM>&: forwards terms()
//
// An AnyPlant reports kBaseJoints and kExactSensing at run time (base_joints(), exact_sensing());
// the loop reads them through detail::base_joints_of / exact_sensing_of, so a plant with static
// members runs as before.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "sim/plant.hpp"
#include "sim/torso.hpp"

namespace gazectl::sim {

template <int NM>
class AnyPlant {
 public:
  static constexpr int kMotors = NM;
  using MotorVector = Eigen::Matrix<double, NM, 1>;
  using MotorMatrix = Eigen::Matrix<double, NM, NM>;
  virtual ~AnyPlant() = default;
  virtual int base_joints() const noexcept = 0;
  virtual bool exact_sensing() const noexcept = 0;
  virtual void read(MotorVector* q, MotorVector* qd, TorsoState* base) = 0;
  virtual void truth(MotorVector* q, MotorVector* qd, TorsoState* base) = 0;
  virtual void write(const PlantCommand<NM>& u) = 0;
  virtual void advance(double dt, const MotorMatrix* M0, const MotorVector* b0) = 0;
  virtual std::uint8_t at_limit(const MotorVector& q) const = 0;
};

template <class P>
class PlantRef final : public AnyPlant<P::kMotors> {
 public:
  using Base = AnyPlant<P::kMotors>;
  using typename Base::MotorMatrix;
  using typename Base::MotorVector;
  explicit PlantRef(P& p) : p_(p) {}
  int base_joints() const noexcept override { return P::kBaseJoints; }
  bool exact_sensing() const noexcept override { return P::kExactSensing; }
  void read(MotorVector* q, MotorVector* qd, TorsoState* base) override { p_.read(q, qd, base); }
  void truth(MotorVector* q, MotorVector* qd, TorsoState* base) override { p_.truth(q, qd, base); }
  void write(const PlantCommand<P::kMotors>& u) override { p_.write(u); }
  void advance(double dt, const MotorMatrix* M0, const MotorVector* b0) override { p_.advance(dt, M0, b0); }
  std::uint8_t at_limit(const MotorVector& q) const override { return p_.at_limit(q); }

 private:
  P& p_;
};

// The controller's dynamics model: M(q) and the bias b(q, qd) (with the base's motion, if any).
template <int NM>
class AnyModel {
 public:
  using MotorVector = Eigen::Matrix<double, NM, 1>;
  using MotorMatrix = Eigen::Matrix<double, NM, NM>;
  virtual ~AnyModel() = default;
  virtual void terms(const MotorVector& q, const MotorVector& qd, const TorsoState& base, MotorMatrix* M,
                     MotorVector* b) = 0;
};

template <class M, int NM>
class ModelRef final : public AnyModel<NM> {
 public:
  using typename AnyModel<NM>::MotorMatrix;
  using typename AnyModel<NM>::MotorVector;
  explicit ModelRef(M& m) : m_(m) {}
  void terms(const MotorVector& q, const MotorVector& qd, const TorsoState& base, MotorMatrix* Mq,
             MotorVector* b) override {
    m_.terms(q, qd, base, Mq, b);
  }

 private:
  M& m_;
};

}  // namespace gazectl::sim
