// The real-time path never touches the heap: global operator new is counted around the calls.
#include <atomic>
#include <cstdlib>
#include <new>
#include <random>

#include "check.hpp"
#include "common.hpp"

#include "alloc_counter.hpp"

using namespace gazectl;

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
  return check::finish("test_alloc");
}
