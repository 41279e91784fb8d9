// The real-time path never touches the heap: global operator new is counted around the calls,
// and (for the controller's ticks) Eigen's own allocator is forbidden (EIGEN_RUNTIME_NO_MALLOC).
#include <atomic>
#include <cstdlib>
#include <new>
#include <random>
#include <vector>

#include "check.hpp"

// ---- Eigen's own allocations: EIGEN_RUNTIME_NO_MALLOC, before any Eigen header ----------------
// Eigen allocates dynamic-size storage with malloc, which the operator new counter does not see.
// With EIGEN_RUNTIME_NO_MALLOC every such allocation checks set_is_malloc_allowed() through
// eigen_assert, which NDEBUG (the Release build) compiles away; so eigen_assert is defined here to
// count a failure instead of aborting (the calls under test are noexcept: they cannot throw).
#define EIGEN_RUNTIME_NO_MALLOC
static long g_eigen_assert_failures = 0;
static const char* g_eigen_assert_last = "";
static void count_eigen_assert(const char* what) {
  ++g_eigen_assert_failures;
  g_eigen_assert_last = what;
}
#define eigen_assert(x) ((x) ? static_cast<void>(0) : count_eigen_assert(#x))

#include "common.hpp"
#include "controller_rig.hpp"

#include "alloc_counter.hpp"

using namespace gazectl;

// ---- The controller's tick functions, both shapes, with Eigen's allocator forbidden ------------
// update, update_torques (also on a rejected measurement), update on a rejected one,
// motion_done_given, motion_done, gaze_errors and fixation, on controllers with a point command and
// a blocked / bound neck, angles with feedforward, a direction on a moving base, and none (idle).
template <class R>
static void controller_ticks_allocation_free(double scale) {
  using namespace rig;
  const typename R::Head h = R::make();
  ControllerConfig ff;
  ff.feedforward = true;
  typename R::Controller point(h), angles(h, ff), direction(h, ff), idle(h, ff);
  point.block_neck(2, 0.1);
  point.bind_neck(1, -0.05, 0.05);
  point.look_at_point(Vec3(-1, 0.3, 0.5));
  angles.look_at_angles(deg2rad(10), deg2rad(-5), deg2rad(8));
  direction.look_at_direction(Vec3(-1, 0.2, 0.1));
  typename R::Controller* all[] = {&point, &angles, &direction, &idle};
  std::mt19937_64 rng(15);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const long n = check::scaled(500, scale);
  std::vector<MeasurementN<R::NM>> ms, bad;
  for (long k = 0; k < n; ++k) {
    Vec<R> qd;
    for (int i = 0; i < R::N; ++i) qd[i] = 0.2 * U(rng);
    Transform T;
    T.R = axis_rotation(Vec3(U(rng), U(rng), U(rng)).normalized(), 0.1 * U(rng));
    T.p = Vec3(U(rng), U(rng), U(rng));
    ms.push_back(meas<R>(random_posture<R>(rng, h, 0.5), qd, T));
    MeasurementN<R::NM> b = ms.back();
    if (k % 2) b.q[static_cast<int>(k % R::NM)] = std::nan("");
    else b.qd[static_cast<int>(k % R::NM)] = 100.0 * R::motor(h, static_cast<int>(k % R::NM)).velocity_limit;
    bad.push_back(b);
  }
  const MotorMat<R> M = random_spd<R::NM>(rng, 1e-3);
  const MotorVec<R> bias = MotorVec<R>::Constant(0.05);
  double sink = 0.0;
  long ticks = 0;
  g_eigen_assert_failures = 0;
  g_allocations = 0;
  g_counting = true;
  Eigen::internal::set_is_malloc_allowed(false);
  for (long k = 0; k < n; ++k) {
    for (typename R::Controller* c : all) {
      sink += c->update(ms[k]).q_ref[0];
      sink += c->update_torques(ms[k], M, bias).tau[R::NM - 1];
      sink += c->update_torques(bad[k], M, bias).tau[0];  // rejected: the last valid output
      sink += c->update(bad[k]).q_des[0];
      double err[2] = {0.0, 0.0};
      c->gaze_errors(c->measured_q(), err);
      sink += err[0] + static_cast<double>(c->motion_done_given(err)) + static_cast<double>(c->motion_done(1e-3, 1e-2));
      const Fixation f = c->fixation(), g = c->fixation(&c->reference());
      sink += f.angles.vergence + g.angles.azimuth;
      ticks += 4;
    }
  }
  Eigen::internal::set_is_malloc_allowed(true);
  g_counting = false;
  CHECK_MSG(g_allocations.load() == 0, "%s: %ld operator new calls in the controller's ticks", R::kName, g_allocations.load());
  CHECK_MSG(g_eigen_assert_failures == 0, "%s: %ld Eigen allocations / assertions in the controller's ticks (last: %s)", R::kName,
            g_eigen_assert_failures, g_eigen_assert_last);
  CHECK(std::isfinite(sink));
  CHECK(point.rejected_measurements() == 2 * n);
  std::printf("%s controller: no heap allocation (operator new, Eigen) in %ld ticks (update, update_torques, rejected "
              "measurements) and their gaze_errors, motion_done, fixation queries\n", R::kName, ticks);
}

// The Eigen guard itself works: a dynamic-size matrix made while it is on is seen.
static void eigen_guard_sees_an_allocation() {
  g_eigen_assert_failures = 0;
  Eigen::internal::set_is_malloc_allowed(false);
  {
    Eigen::MatrixXd big(16, 16);
    big.setZero();
  }
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK_MSG(g_eigen_assert_failures >= 1, "the Eigen guard missed a MatrixXd(16, 16)");
  g_eigen_assert_failures = 0;
}

int main(int argc, char** argv) {
  const double scale = check::cases_scale(argc, argv);
  const HeadModel m = icub();  // building a model may allocate (names, strings)
  const StereoHead stereo = icub_stereo();
  const SmcParams smc{};
  const JointMatrix M = JointMatrix::Identity() * 0.01;
  JointVector effort;
  for (int i = 0; i < kJoints; ++i) effort[i] = m.joints[i].effort_limit;
  std::mt19937_64 rng(3);
  const long n = check::scaled(20000, scale);
  std::vector<Vec3> targets;
  std::vector<JointVector> qs;
  for (long k = 0; k < n; ++k) {
    targets.push_back(testing_util::random_target(rng, m, 0.02, 5.0, deg2rad(170), deg2rad(85)));
    qs.push_back(testing_util::random_q(rng, m));
  }
  targets.push_back(Vec3(std::nan(""), 0, 0));
  double sink = 0;
  g_allocations = 0;
  g_counting = true;
  for (size_t k = 0; k < targets.size(); ++k) {
    const Frames f = fk(m, qs[k % qs.size()]);
    const NeckVector neck = qs[k % qs.size()].head<3>();
    const GazeResult a = solve(m, targets[k]);
    const GazeResult b = solve(m, targets[k], &neck);
    NeckOptions o;
    o.rule = NeckRule::FixedRoll;
    o.roll = 0.1;
    const GazeResult c = solve(m, targets[k], nullptr, o);
    const NeckSolution ns = neck_ik(m, targets[k]);
    const EyeSolution es = eye_ik(m, targets[k], neck);
    const StereoResult st = solve_stereo(stereo, targets[k], &neck);
    const SmcOutput law = smc_law(smc, qs[k % qs.size()], a.q, a.q, M, a.q, effort);
    sink += f.eye.p.x() + a.q[0] + b.q[1] + c.q[2] + ns.q[0] + es.q[0] + st.q[5] + law.tau[0];
  }
  g_counting = false;
  CHECK_MSG(g_allocations.load() == 0, "%ld heap allocations in fk/solve/neck_ik/eye_ik/solve_stereo/smc_law", g_allocations.load());
  std::printf("no heap allocation in %zu x (fk, 3 solves, neck_ik, eye_ik, solve_stereo, smc_law) (sink %g)\n", targets.size(), sink);
  // The counter itself works: a deliberate allocation is seen.
  g_counting = true;
  auto* p = new std::vector<int>(10);
  g_counting = false;
  CHECK(g_allocations.load() >= 1);
  delete p;
  controller_ticks_allocation_free<rig::MonoRig>(scale);
  controller_ticks_allocation_free<rig::StereoRig>(scale);
  eigen_guard_sees_an_allocation();
  return check::finish("test_alloc");
}
