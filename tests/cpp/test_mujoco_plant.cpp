// The C++ MuJoCo plant (src/sim/mujoco_plant.hpp) on a small MJCF of its own, MuJoCo linked: the
// version refusal, exact sensing, the encoder's quantisation, the delay line, the noise streams'
// order, the jittered clock, a period that is not a whole number of steps, the servos' integral
// clamp and the divergence stop. The agreement with the Python plant, draw for draw, is
// tests/python/test_mujoco_cpp.py.
#define GAZECTL_MUJOCO_LINKED
#include "sim/mujoco_plant.hpp"

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "check.hpp"

#define CHECK_NEAR(a, b, tol) \
  CHECK_MSG(std::abs((a) - (b)) <= (tol), "%.17g vs %.17g", static_cast<double>(a), static_cast<double>(b))

using gazectl::sim::MujocoActuator;
using gazectl::sim::MujocoApi;
using gazectl::sim::MujocoPlant;
using gazectl::sim::MujocoPlantConfig;
using gazectl::sim::NormalStream;
using gazectl::sim::TorsoState;
using V = Eigen::Matrix<double, 5, 1>;

namespace {

// Five hinge joints in a chain, each link 0.1 kg; torque motors or position servos (kp 2, kv 0.1).
std::string mjcf(const char* actuator, bool gravity) {
  std::string bodies, close, acts;
  const char* axes[5] = {"0 1 0", "1 0 0", "0 0 1", "0 1 0", "0 0 1"};
  for (int i = 0; i < 5; ++i) {
    const std::string j = "j" + std::to_string(i);
    bodies += "<body pos=\"0 0 0.05\"><joint name=\"" + j + "\" type=\"hinge\" axis=\"" + axes[i] +
              "\" limited=\"true\" range=\"-1 1\"/><inertial pos=\"0.01 0 0.02\" mass=\"0.1\" "
              "diaginertia=\"1e-4 1e-4 1e-4\"/>";
    close += "</body>";
    if (std::string(actuator) == "torque")
      acts += "<motor joint=\"" + j + "\" gear=\"1\" forcelimited=\"true\" forcerange=\"-5 5\"/>";
    else
      acts += "<general joint=\"" + j + "\" gaintype=\"fixed\" gainprm=\"2\" biastype=\"affine\" biasprm=\"0 -2 -0.1\" "
              "forcelimited=\"true\" forcerange=\"-5 5\"/>";
  }
  return std::string("<mujoco><compiler angle=\"radian\"/><option timestep=\"0.001\" integrator=\"RK4\" gravity=\"0 0 ") + (gravity ? "-9.81" : "0") +
         "\"/><worldbody>" + bodies + close + "</worldbody><actuator>" + acts + "</actuator></mujoco>";
}

MujocoPlantConfig<5> config(const char* actuator = "torque", bool gravity = true) {
  MujocoPlantConfig<5> c;
  c.mjcf = mjcf(actuator, gravity);
  c.actuator = std::string(actuator) == "torque" ? MujocoActuator::Torque : MujocoActuator::Position;
  c.joint_names = {"j0", "j1", "j2", "j3", "j4"};
  c.velocity_limit = V::Constant(2.0);
  if (c.actuator == MujocoActuator::Position) {
    c.kp = V::Constant(2.0);
    c.kv = V::Constant(0.1);
    c.ki = V::Constant(4.0);
  }
  return c;
}

// A counting source: draw k is 0.001 * k (k = 1, 2, ...), in order across refills.
NormalStream counting(int block, std::vector<double>* log = nullptr) {
  auto k = std::make_shared<long>(0);
  return NormalStream(
      [k, log](double* out, int n) {
        for (int i = 0; i < n; ++i) {
          out[i] = 0.001 * static_cast<double>(++*k);
          if (log) log->push_back(out[i]);
        }
      },
      block);
}

void test_version_refusal() {
  bool threw = false;
  try {
    MujocoApi::check_version(mjVERSION_HEADER + 1000, "test");
  } catch (const std::runtime_error& e) {
    threw = true;
    const std::string msg = e.what();
    CHECK(msg.find(gazectl::sim::mujoco_version_text(mjVERSION_HEADER)) != std::string::npos);
    CHECK(msg.find(gazectl::sim::mujoco_version_text(mjVERSION_HEADER + 1000)) != std::string::npos);
    CHECK(msg.find("pip install mujoco==") != std::string::npos);
  }
  CHECK(threw);
  CHECK(gazectl::sim::mujoco_version_text(4002001) == "4.2.1");
  MujocoApi::check_version(mj_version(), "linked");  // the linked library is the headers' one
}

void test_exact_sensing_and_clock() {
  MujocoPlant<5> p(MujocoApi::linked(), config("torque", false), {}, {}, {});
  V q0 = V::Constant(0.1), q, qd, tq, tqd;
  TorsoState b;
  p.reset(q0, V::Zero());
  p.write_torque(V::Zero());
  for (int k = 0; k < 10; ++k) p.advance(1.5e-3);  // 1.5 steps a period: a whole step and a short one
  p.truth(&tq, &tqd, &b);
  p.read(&q, &qd, &b);
  CHECK((q - tq).cwiseAbs().maxCoeff() == 0.0);  // exact sensing: read is truth
  CHECK((tq - q0).cwiseAbs().maxCoeff() < 1e-14);  // no gravity, no torque: at rest
  CHECK_NEAR(p.time(), 15e-3, 1e-15);
  CHECK(p.steps_taken() == 20);
}

void test_quantisation_and_delay() {
  auto c = config("torque", true);
  c.imp.encoder_counts = 4096;
  c.imp.delay_ticks = 3;
  MujocoPlant<5> p(MujocoApi::linked(), c, {}, {}, {});
  const double step = 2.0 * 3.141592653589793 / 4096.0;
  std::vector<V> truths;
  V q, qd, tq, tqd;
  TorsoState b;
  p.reset(V::Constant(0.2), V::Zero());
  p.truth(&tq, &tqd, &b);
  truths.push_back(tq);
  for (int k = 1; k <= 40; ++k) {
    p.write_torque(V::Constant(0.01));
    p.advance(1e-3);
    p.truth(&tq, &tqd, &b);
    truths.push_back(tq);
    p.read(&q, &qd, &b);
    const V old = truths[static_cast<size_t>(std::max(0, k - 3))];
    for (int i = 0; i < 5; ++i) {
      const double counts = q[i] / step;
      CHECK_NEAR(counts, std::nearbyint(counts), 1e-9);  // a whole number of counts
      CHECK(std::abs(q[i] - old[i]) <= 0.5 * step + 1e-15);  // the sample 3 ticks old, rounded
    }
  }
  // the differenced velocity: (q_k - q_k-1) / dt of the quantised angles, 3 ticks old
  CHECK(qd.cwiseAbs().maxCoeff() > 0.0);
  for (int i = 0; i < 5; ++i) CHECK_NEAR(std::fmod(std::abs(qd[i]) * 1e-3 / step + 0.5, 1.0), 0.5, 1e-6);
}

void test_noise_order() {
  auto c = config("torque", false);
  c.imp.q_noise = 1e-3;
  c.imp.qd_noise = 1e-2;
  std::vector<double> log;
  MujocoPlant<5> p(MujocoApi::linked(), c, counting(7, &log), {}, {});  // a block of 7: refills mid-sample
  // the constructor's sample took 10 draws (q's 5, then qd's 5): two blocks of 7 fetched
  CHECK(log.size() == 14);
  V q0 = V::Constant(0.3), q, qd;
  TorsoState b;
  p.reset(q0, V::Zero());
  p.read(&q, &qd, &b);
  for (int i = 0; i < 5; ++i) {
    CHECK_NEAR(q[i] - 0.3, 1e-3 * 0.001 * (11 + i), 1e-15);
    CHECK_NEAR(qd[i], 1e-2 * 0.001 * (16 + i), 1e-15);
  }
}

void test_jittered_clock() {
  auto c = config("torque", false);
  c.imp.jitter = 1e-4;
  MujocoPlant<5> p(MujocoApi::linked(), c, {}, {}, counting(3));
  p.reset(V::Zero(), V::Zero());
  double t = 0.0;
  for (int k = 1; k <= 12; ++k) {
    p.advance(1e-3);
    t += std::min(std::max(1e-3 + 1e-4 * (0.001 * k), 0.0), 2e-3);
  }
  CHECK_NEAR(p.time(), t, 1e-15);
}

void test_servo_integral_clamp() {
  // a position servo held away from a reference it cannot reach (kp small against gravity is not
  // needed: the joint limit holds it): the integral term alone never exceeds the effort limit
  auto c = config("position", true);
  MujocoPlant<5> p(MujocoApi::linked(), c, {}, {}, {});
  p.reset(V::Zero(), V::Zero());
  p.write_position(V::Constant(5.0), V::Zero());  // beyond the limits (1 rad)
  for (int k = 0; k < 3000; ++k) p.advance(1e-3);
  V q, qd;
  TorsoState b;
  p.truth(&q, &qd, &b);
  CHECK(!p.diverged());
  for (int i = 0; i < 5; ++i) CHECK(q[i] > 0.9);  // driven onto the stop
  // ctrl = q_ref + ki * integral / kp with |ki * integral| <= effort (5): at most 5 + 2.5
  for (int i = 0; i < 5; ++i) CHECK(p.data()->ctrl[i] <= 5.0 + 5.0 / 2.0 + 1e-12);
}

void test_divergence() {
  auto c = config("torque", false);
  c.divergence_speed = 10.0;  // 20 rad/s
  MujocoPlant<5> p(MujocoApi::linked(), c, {}, {}, {});
  p.reset(V::Zero(), V::Zero());
  p.write_torque(V::Constant(5.0));  // a light link: beyond 20 rad/s within a few ms
  int k = 0;
  for (; k < 1000 && !p.diverged(); ++k) p.advance(1e-3);
  CHECK(p.diverged());
  CHECK(p.divergence().find("beyond 10 x its velocity limit") != std::string::npos);
  V q, qd;
  TorsoState b;
  p.truth(&q, &qd, &b);
  CHECK(std::isnan(q[0]) && std::isnan(qd[4]));
  const double t = p.time();
  p.advance(1e-3);  // stopped: no more steps
  CHECK(p.time() == t);
}

void test_bad_input() {
  MujocoPlant<5> p(MujocoApi::linked(), config(), {}, {}, {});
  bool threw = false;
  try {
    p.reset(V::Constant(2.0), V::Zero());  // beyond the 1 rad limit
  } catch (const std::invalid_argument& e) {
    threw = std::string(e.what()).find("outside its limits") != std::string::npos;
  }
  CHECK(threw);
  threw = false;
  try {
    auto c = config();
    c.mjcf = "<mujoco><worldbody><body><joint/></body></wor";
    MujocoPlant<5> bad(MujocoApi::linked(), c, {}, {}, {});
  } catch (const std::invalid_argument& e) {
    threw = std::string(e.what()).find("could not compile") != std::string::npos;
  }
  CHECK(threw);
  threw = false;
  try {
    auto c = config();
    c.imp.q_noise = 1e-3;  // noise without a source
    MujocoPlant<5> bad(MujocoApi::linked(), c, {}, {}, {});
  } catch (const std::invalid_argument&) {
    threw = true;
  }
  CHECK(threw);
}

}  // namespace

int main() {
  test_version_refusal();
  test_exact_sensing_and_clock();
  test_quantisation_and_delay();
  test_noise_order();
  test_jittered_clock();
  test_servo_integral_clamp();
  test_divergence();
  test_bad_input();
  return check::finish("test_mujoco_plant");
}
