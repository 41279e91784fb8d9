// The minimum-jerk reference generator against the analytic profile, on seeded random steps;
// its boundary conditions and derivatives; moving goals; bad input; no heap on the tick.
#include <cmath>
#include <random>
#include <vector>

#include "check.hpp"
#include "gazectl/minjerk.hpp"

#include "alloc_counter.hpp"

using namespace gazectl;

namespace {

// The analytic minimum-jerk step from rest: position, velocity, acceleration at t, duration T.
MinJerkState analytic(double q0, double goal, double T, double t) {
  const double tau = std::fmin(t / T, 1.0), h = goal - q0;
  MinJerkState s;
  s.q = q0 + h * (10 * std::pow(tau, 3) - 15 * std::pow(tau, 4) + 6 * std::pow(tau, 5));
  s.qd = h / T * (30 * tau * tau - 60 * std::pow(tau, 3) + 30 * std::pow(tau, 4));
  s.qdd = h / (T * T) * (60 * tau - 180 * tau * tau + 120 * std::pow(tau, 3));
  return s;
}

void step_matches_the_analytic_profile(std::mt19937_64& rng, long cases) {
  std::uniform_real_distribution<double> ang(-1.5, 1.5), dur(0.05, 2.0), frac(0.0, 1.0);
  std::uniform_int_distribution<int> ticks(20, 3000);
  double worst_q = 0, worst_qd = 0, worst_qdd = 0;
  for (long c = 0; c < cases; ++c) {
    const double q0 = ang(rng), goal = ang(rng), T = dur(rng);
    // dt dividing T exactly, or not (half the cases)
    const int n = ticks(rng);
    const double dt = (c % 2 == 0) ? T / n : T / (n + frac(rng));
    MinJerkFilter f(T);
    CHECK(f.reset(q0) == MinJerkStatus::Arrived);
    const double h = std::fabs(goal - q0) + 1e-300;
    double t = 0;
    bool arrived = false;
    int k = 0;
    while (!arrived && k < 10 * n + 10) {
      const MinJerkStatus st = f.update(goal, dt);
      ++k;
      t = k * dt;
      arrived = st == MinJerkStatus::Arrived;
      const MinJerkState a = analytic(q0, goal, T, t), s = f.state();
      if (!arrived) {
        worst_q = std::fmax(worst_q, std::fabs(s.q - a.q) / h);
        worst_qd = std::fmax(worst_qd, std::fabs(s.qd - a.qd) * T / h);
        worst_qdd = std::fmax(worst_qdd, std::fabs(s.qdd - a.qdd) * T * T / h);
        // a step from rest never overshoots
        CHECK_MSG((s.q - q0) * (goal - s.q) >= -1e-12 * h * h, "overshoot at t=%g: q=%g q0=%g goal=%g", t, s.q, q0, goal);
      }
    }
    CHECK_MSG(arrived, "case %ld never arrived", c);
    // arrival on the first tick at or after T (or within 1e-9 of a tick before it)
    CHECK_MSG(t >= T * (1 - 1e-9) && t < T + dt * (1 + 1e-9), "arrived at %g, T=%g, dt=%g", t, T, dt);
    CHECK(f.state().q == goal && f.state().qd == 0.0 && f.state().qdd == 0.0 && f.time_to_go() == 0.0);
    CHECK(f.update(goal, dt) == MinJerkStatus::Arrived && f.state().q == goal);
  }
  std::printf("step vs analytic, relative to the step: q %.2e, qd T %.2e, qdd T^2 %.2e (%ld steps)\n", worst_q,
              worst_qd, worst_qdd, cases);
  CHECK_MSG(worst_q <= 1e-10, "q error %g", worst_q);
  CHECK_MSG(worst_qd <= 1e-9, "qd error %g", worst_qd);
  CHECK_MSG(worst_qdd <= 1e-9, "qdd error %g", worst_qdd);
}

void quintic_boundaries_and_derivatives(std::mt19937_64& rng, long cases) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), dur(0.05, 2.0), frac(0.05, 0.95);
  double worst_end = 0, worst_fd = 0;
  for (long c = 0; c < cases; ++c) {
    const MinJerkState s0{u(rng), 5 * u(rng), 50 * u(rng)};
    const double goal = u(rng), D = dur(rng);
    const MinJerkState a = min_jerk_at(s0, goal, D, 0.0), b = min_jerk_at(s0, goal, D, D);
    CHECK(a.q == s0.q && a.qd == s0.qd && a.qdd == s0.qdd);
    const double scale = 1 + std::fabs(s0.q) + std::fabs(goal) + std::fabs(s0.qd) * D + std::fabs(s0.qdd) * D * D;
    worst_end = std::fmax(worst_end, std::fabs(b.q - goal) / scale);
    worst_end = std::fmax(worst_end, std::fabs(b.qd) * D / scale);
    worst_end = std::fmax(worst_end, std::fabs(b.qdd) * D * D / scale);
    // qd and qdd are the derivatives of q (central differences)
    const double t = frac(rng) * D, e = 1e-5 * D;
    const MinJerkState m = min_jerk_at(s0, goal, D, t), p = min_jerk_at(s0, goal, D, t + e),
                       n = min_jerk_at(s0, goal, D, t - e);
    worst_fd = std::fmax(worst_fd, std::fabs((p.q - n.q) / (2 * e) - m.qd) * D / scale);
    worst_fd = std::fmax(worst_fd, std::fabs((p.qd - n.qd) / (2 * e) - m.qdd) * D * D / scale);
  }
  std::printf("quintic: end-state error %.2e, finite-difference error %.2e (%ld cases)\n", worst_end, worst_fd, cases);
  CHECK_MSG(worst_end <= 1e-11, "end state error %g", worst_end);
  CHECK_MSG(worst_fd <= 1e-6, "finite difference error %g", worst_fd);
}

void moving_goals_stay_smooth_and_arrive(std::mt19937_64& rng, long cases) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), dur(0.1, 1.0);
  for (long c = 0; c < cases; ++c) {
    const double T = dur(rng), dt = 1e-3;
    MinJerkFilter f(T);
    // from rest at an offset, a goal sliding along a sinusoid for a while, then held
    const double a = u(rng), w = 2 + 4 * std::fabs(u(rng)), hold_at = 1.0;
    f.reset(u(rng));
    MinJerkState prev = f.state();
    double max_jump_q = 0, max_jump_qd = 0, max_qdd = 0;
    int k = 0;
    for (; k * dt < hold_at; ++k) {
      f.update(a * std::sin(w * k * dt), dt);
      const MinJerkState s = f.state();
      max_jump_q = std::fmax(max_jump_q, std::fabs(s.q - prev.q) - std::fabs(prev.qd) * dt);
      max_jump_qd = std::fmax(max_jump_qd, std::fabs(s.qd - prev.qd));
      max_qdd = std::fmax(max_qdd, std::fabs(s.qdd));
      prev = s;
    }
    // continuity: per tick, q moves by about qd dt, qd by at most qdd_max dt (plus the jerk's share)
    CHECK_MSG(max_jump_q <= max_qdd * dt * dt + 1e-12, "q jumped by %g", max_jump_q);
    CHECK_MSG(max_jump_qd <= 2 * max_qdd * dt + 1e-12, "qd jumped by %g", max_jump_qd);
    const double g = f.goal();
    MinJerkStatus st = MinJerkStatus::Moving;
    int held = 0;
    while (st != MinJerkStatus::Arrived && held < 100000) {
      st = f.update(g, dt);
      ++held;
    }
    // the last goal change restarted the horizon: arrived T after it, on the goal, at rest
    CHECK_MSG(std::abs(held - std::lround(T / dt)) <= 1, "arrived after %d ticks, T/dt = %g", held, T / dt);
    CHECK(f.state().q == g && f.state().qd == 0.0);
  }
}

void vector_reference_times_and_bad_input() {
  MinJerkReference<6> r;  // the stereo head: neck 0.75 s, eyes 0.25 s
  CHECK(r.joint(0).duration() == 0.75 && r.joint(2).duration() == 0.75 && r.joint(3).duration() == 0.25 &&
        r.joint(5).duration() == 0.25);
  MinJerkReference<6>::Vector q0 = MinJerkReference<6>::Vector::Zero(), goal;
  goal << 0.3, -0.2, 0.5, -0.1, 0.2, 0.1;
  r.reset(q0);
  const double dt = 1e-3;
  int eyes_at = -1, all_at = -1;
  for (int k = 1; k <= 1000 && all_at < 0; ++k) {
    const MinJerkStatus st = r.update(goal, dt);
    if (eyes_at < 0 && r.joint(3).time_to_go() == 0.0 && r.joint(4).time_to_go() == 0.0 && r.joint(5).time_to_go() == 0.0)
      eyes_at = k;
    if (st == MinJerkStatus::Arrived) all_at = k;
    if (k == 500) {  // halfway through the neck's motion: the analytic profile, per joint
      for (int i = 0; i < 3; ++i) CHECK(std::fabs(r.q()[i] - analytic(0, goal[i], 0.75, 0.5).q) < 1e-10);
      CHECK((r.q().tail<3>() - goal.tail<3>()).norm() == 0.0);
    }
  }
  CHECK_MSG(eyes_at == 250 && all_at == 750, "eyes arrived at tick %d, all at %d", eyes_at, all_at);
  CHECK((r.q() - goal).norm() == 0.0 && r.qd().norm() == 0.0 && r.qdd().norm() == 0.0);

  // bad input on the tick: a status, the state untouched
  r.update(q0, dt);
  const MinJerkReference<6>::Vector before = r.q();
  MinJerkReference<6>::Vector bad = goal;
  bad[4] = std::nan("");
  CHECK(r.update(bad, dt) == MinJerkStatus::InvalidInput);
  bad[4] = INFINITY;
  CHECK(r.update(bad, dt) == MinJerkStatus::InvalidInput);
  CHECK(r.update(goal, 0.0) == MinJerkStatus::InvalidInput);
  CHECK(r.update(goal, -dt) == MinJerkStatus::InvalidInput);
  CHECK(r.update(goal, std::nan("")) == MinJerkStatus::InvalidInput);
  CHECK(r.reset(bad) == MinJerkStatus::InvalidInput);
  CHECK((r.q() - before).norm() == 0.0);
  MinJerkFilter f(0.5);
  CHECK(f.reset(std::nan("")) == MinJerkStatus::InvalidInput);
  CHECK(f.update(INFINITY, dt) == MinJerkStatus::InvalidInput);
  // bad durations: errors naming the field
  CHECK_THROWS_WITH(MinJerkFilter(0.0), "duration must be a finite number > 0 s");
  CHECK_THROWS_WITH(f.set_duration(std::nan("")), "duration");
  CHECK_THROWS_WITH(MinJerkReference<5>(-1.0, 0.25), "neck_time must be a finite number > 0 s");
  CHECK_THROWS_WITH(r.set_times(0.75, INFINITY), "eye_time");
}

void no_heap_on_the_tick(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  MinJerkReference<5> r;
  MinJerkFilter f(0.3);
  std::vector<MinJerkReference<5>::Vector> goals(2000);
  for (auto& g : goals) g = MinJerkReference<5>::Vector::NullaryExpr([&](Eigen::Index) { return u(rng); });
  double sink = 0;
  g_allocations = 0;
  g_counting = true;
  for (size_t k = 0; k < goals.size(); ++k) {
    r.update(goals[k / 100 * 100], 1e-3);
    f.update(goals[k][0], 1e-3);
    sink += r.q().sum() + r.qd().sum() + r.qdd().sum() + f.state().q;
  }
  g_counting = false;
  CHECK_MSG(g_allocations == 0, "%ld allocations on the tick", g_allocations.load());
  CHECK(std::isfinite(sink));
}

}  // namespace

int main(int argc, char** argv) {
  const double scale = check::cases_scale(argc, argv);
  std::mt19937_64 rng(8);
  step_matches_the_analytic_profile(rng, check::scaled(400, scale));
  quintic_boundaries_and_derivatives(rng, check::scaled(20000, scale));
  moving_goals_stay_smooth_and_arrive(rng, check::scaled(100, scale));
  vector_reference_times_and_bad_input();
  no_heap_on_the_tick(rng);
  return check::finish("test_minjerk");
}
