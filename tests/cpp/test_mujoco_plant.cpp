// The C++ MuJoCo plant (src/sim/mujoco_plant.hpp) on a small MJCF of its own, MuJoCo linked: the
// version refusal, exact sensing, the encoder's quantisation, the delay line, the noise streams'
// order, the jittered clock, a period that is not a whole number of steps, the servos' integral
// clamp and the divergence stop; the torso path (sways, a spline held outside its recording) and the
// plant on a driven torso (pinned at every step, its state sampled and delayed with the joints); the
// pan-tilt plant (its steps, clipped reset, servo and divergence stop). The agreement with the
// Python plants, draw for draw, is tests/python/test_mujoco_cpp.py.
#define GAZECTL_MUJOCO_LINKED
#include "sim/mujoco_pan_tilt.hpp"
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

void test_torso_path() {
  gazectl::sim::TorsoPath p;
  p.sways.push_back({2, 0.1, 1.5, 0.3, 0.02});  // yaw
  // joint 0 (pitch): t^3 on [0, 0.2] as two pieces in s = t - x_i: s^3 + 3 x_i s^2 + 3 x_i^2 s + x_i^3
  p.x = {0.0, 0.1, 0.2};
  p.c.assign(4 * 2 * 3, 0.0);
  for (int i = 0; i < 2; ++i) {
    const double xi = p.x[static_cast<size_t>(i)];
    const double coef[4] = {1.0, 3.0 * xi, 3.0 * xi * xi, xi * xi * xi};
    for (int k = 0; k < 4; ++k) p.c[static_cast<size_t>((k * 2 + i) * 3 + 0)] = coef[k];
  }
  p.end = 0.2;
  p.check();
  const double pi = 3.141592653589793, w = 2.0 * pi * 1.5;
  for (double t : {-0.05, 0.0, 0.03, 0.1, 0.17, 0.2, 0.35}) {
    const TorsoState s = p.at(t);
    CHECK_NEAR(s.q[2], 0.02 + 0.1 * std::sin(w * t + 0.3), 1e-15);
    CHECK_NEAR(s.v[2], 0.1 * w * std::cos(w * t + 0.3), 1e-14);
    CHECK_NEAR(s.a[2], -0.1 * w * w * std::sin(w * t + 0.3), 1e-13);
    const double tc = std::min(std::max(t, 0.0), 0.2);
    const bool inside = t >= 0.0 && t <= 0.2;
    CHECK_NEAR(s.q[0], tc * tc * tc, 1e-15);  // held at the first / last sample outside
    CHECK_NEAR(s.v[0], inside ? 3.0 * t * t : 0.0, 1e-15);
    CHECK_NEAR(s.a[0], inside ? 6.0 * t : 0.0, 1e-14);
    CHECK(s.q[1] == 0.0 && s.v[1] == 0.0 && s.a[1] == 0.0);
  }
  bool threw = false;
  try {
    gazectl::sim::TorsoPath bad = p;
    bad.c.pop_back();
    bad.check();
  } catch (const std::invalid_argument&) {
    threw = true;
  }
  CHECK(threw);
}

// The chain of config() on three torso hinges (pitch, roll, yaw; armature 1e6, unactuated).
std::string torso_mjcf() {
  std::string m = mjcf("torque", true);
  const std::string wb = "<worldbody>";
  const std::size_t at = m.find(wb) + wb.size();
  std::string torso;
  const char* axes[3] = {"0 1 0", "1 0 0", "0 0 1"};
  for (int i = 0; i < 3; ++i)
    torso += std::string("<body pos=\"0 0 0.1\"><joint name=\"t") + std::to_string(i) + "\" type=\"hinge\" axis=\"" +
             axes[i] + "\" armature=\"1e6\"/><inertial pos=\"0 0 0.05\" mass=\"1\" diaginertia=\"0.01 0.01 0.01\"/>";
  m.insert(at, torso);
  const std::string close = "</worldbody>";
  m.insert(m.find(close), "</body></body></body>");
  return m;
}

void test_torso_plant() {
  auto c = config("torque", true);
  c.mjcf = torso_mjcf();
  c.torso_armature = 1e6;
  c.imp.delay_ticks = 2;
  c.imp.jitter = 1e-4;
  gazectl::sim::TorsoPath path;
  path.sways = {{0, 0.1, 2.0, 0.0, 0.0}, {2, 0.2, 1.0, 0.5, 0.05}};
  c.torso = path;
  MujocoPlant<5, 3> p(MujocoApi::linked(), c, {}, {}, counting(5));
  p.reset(V::Constant(0.1), V::Zero());
  for (int i = 0; i < 3; ++i) CHECK(p.data()->qpos[i] == path.at(0.0).q[i]);  // pinned at its t = 0 state
  std::vector<double> times{0.0};
  V q, qd;
  TorsoState b;
  for (int k = 1; k <= 30; ++k) {
    p.write_torque(V::Zero());
    p.advance(1e-3);
    times.push_back(p.time());
    // the torso follows its path (MuJoCo integrates it from the pin; the head's reaction is tiny)
    for (int i = 0; i < 3; ++i) CHECK_NEAR(p.data()->qpos[i], path.at(p.time()).q[i], 1e-7);
    p.read(&q, &qd, &b);  // the base sampled with the joints, two ticks old
    const TorsoState want = path.at(times[static_cast<size_t>(std::max(0, k - 2))]);
    for (int i = 0; i < 3; ++i) CHECK(b.q[i] == want.q[i] && b.v[i] == want.v[i] && b.a[i] == want.a[i]);
    p.truth(&q, &qd, &b);
    for (int i = 0; i < 3; ++i) CHECK(b.q[i] == path.at(p.time()).q[i]);
  }
  CHECK(p.data()->qfrc_applied[2] != 0.0);  // driven: armature x the path's acceleration
  p.clear_torso();
  p.reset(V::Constant(0.1), V::Zero());
  for (int i = 0; i < 3; ++i) CHECK(p.data()->qpos[i] == 0.0 && p.data()->qfrc_applied[i] == 0.0);  // held at zero
  bool threw = false;
  try {
    MujocoPlant<5> fixed(MujocoApi::linked(), config(), {}, {}, {});
    fixed.set_torso(path);
  } catch (const std::invalid_argument& e) {
    threw = std::string(e.what()).find("fixed base") != std::string::npos;
  }
  CHECK(threw);
  threw = false;
  try {
    MujocoPlant<5, 3> wrong(MujocoApi::linked(), config(), {}, {}, {});  // the fixed-base MJCF on the torso plant
  } catch (const std::invalid_argument&) {
    threw = true;
  }
  CHECK(threw);
}

void test_pan_tilt_plant() {
  using gazectl::sim::PanTiltMujocoConfig;
  using gazectl::sim::PanTiltMujocoPlant;
  using V2 = Eigen::Vector2d;
  PanTiltMujocoConfig c;
  c.mjcf = "<mujoco><compiler angle=\"radian\"/><option timestep=\"0.001\" integrator=\"RK4\" gravity=\"0 0 -9.81\"/>"
           "<worldbody><body name=\"link0\"><joint name=\"pan\" type=\"hinge\" axis=\"0 0 1\" limited=\"true\" "
           "range=\"-1 1\"/><inertial pos=\"0 0 0.02\" mass=\"0.5\" diaginertia=\"1e-3 1e-3 1e-3\"/><body "
           "name=\"link1\" pos=\"0 0 0.05\"><joint name=\"tilt\" type=\"hinge\" axis=\"0 1 0\" limited=\"true\" "
           "range=\"-0.5 0.8\"/><inertial pos=\"0.03 0 0\" mass=\"0.3\" diaginertia=\"5e-4 5e-4 5e-4\"/></body></body>"
           "</worldbody><actuator><motor joint=\"pan\" gear=\"1\" forcelimited=\"true\" forcerange=\"-2 2\"/>"
           "<motor joint=\"tilt\" gear=\"1\" forcelimited=\"true\" forcerange=\"-2 2\"/></actuator></mujoco>";
  c.actuator = MujocoActuator::Position;
  c.effort_limit = V2(2.0, 2.0);
  c.velocity_limit = V2(3.0, 3.0);
  PanTiltMujocoPlant p(MujocoApi::linked(), c);
  const V2 J = p.mass_diagonal();
  CHECK(J[0] > 0.0 && J[1] > 0.0);
  const double w = 30.0;
  p.set_gains(3.0 * J * w * w, 3.0 * J * w, J * w * w * w);
  V2 q, qd;
  TorsoState b;
  p.reset(V2(5.0, -5.0), V2::Zero());  // clipped into the limits
  p.truth(&q, &qd, &b);
  CHECK(q[0] == 1.0 && q[1] == -0.5);
  p.write_position(V2(0.3, 0.2), V2::Zero());
  const long s0 = p.steps_taken();
  p.advance(1.5e-3);  // ceil(1.5) = 2 steps of 0.75 ms
  CHECK(p.steps_taken() - s0 == 2);
  CHECK_NEAR(p.time(), 1.5e-3, 1e-15);
  for (int k = 0; k < 1500; ++k) p.advance(1e-3);
  p.read(&q, &qd, &b);
  CHECK_NEAR(q[0], 0.3, 1e-4);  // the servo holds its reference (the integral takes gravity)
  CHECK_NEAR(q[1], 0.2, 1e-4);
  CHECK(!p.diverged());
  PanTiltMujocoConfig t = c;
  t.actuator = MujocoActuator::Torque;
  t.divergence_speed = 2.0;  // 6 rad/s
  PanTiltMujocoPlant f(MujocoApi::linked(), t);
  f.write_torque(V2(2.0, 0.0));
  for (int k = 0; k < 1000 && !f.diverged(); ++k) f.advance(1e-3);
  CHECK(f.diverged());
  CHECK(f.divergence().find("pan at ") == 0 && f.divergence().find("beyond 2 x its velocity limit 3 rad/s") != std::string::npos);
  f.truth(&q, &qd, &b);
  CHECK(std::isnan(q[0]) && std::isnan(qd[1]));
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
  test_torso_path();
  test_torso_plant();
  test_pan_tilt_plant();
  return check::finish("test_mujoco_plant");
}
