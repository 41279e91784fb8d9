// gazectl simulator: the integration step shared by every plant. One RK4 substep of a joint-space
// system q'' = a(q, q', stage) under a held torque, with inelastic joint stops: a joint resting on
// a limit and pushed outward is locked for the substep (velocity zeroed, acceleration zero, the
// other joints move with it held); after the step positions are clamped and outward velocities
// zeroed. noexcept, allocation-free.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <cstdint>

namespace gazectl::sim {

template <int N>
using SimVector = Eigen::Matrix<double, N, 1>;
template <int N>
using SimMatrix = Eigen::Matrix<double, N, N>;

// M^-1 rhs with the rows and columns of the locked joints (bit mask) replaced by the identity:
// their acceleration is zero and the free joints see M_FF^-1 rhs_F.
template <int N>
SimVector<N> solve_locked(SimMatrix<N> M, SimVector<N> rhs, std::uint8_t locked) noexcept {
  for (int i = 0; i < N; ++i) {
    if (locked & (1u << i)) {
      M.row(i).setZero();
      M.col(i).setZero();
      M(i, i) = 1.0;
      rhs[i] = 0.0;
    }
  }
  return Eigen::LLT<SimMatrix<N>>(M).solve(rhs);
}

// Bit mask of the joints on a position limit.
template <int N>
std::uint8_t joints_at_limit(const SimVector<N>& q, const SimVector<N>& lower, const SimVector<N>& upper) noexcept {
  std::uint8_t m = 0;
  for (int i = 0; i < N; ++i)
    if (q[i] <= lower[i] || q[i] >= upper[i]) m |= static_cast<std::uint8_t>(1u << i);
  return m;
}

// An inelastic stop: a joint past a limit is put back on it and its outward velocity zeroed.
inline void inelastic_stop(double* q, double* v, double lower, double upper) noexcept {
  if (*q < lower) {
    *q = lower;
    if (*v < 0.0) *v = 0.0;
  } else if (*q > upper) {
    *q = upper;
    if (*v > 0.0) *v = 0.0;
  }
}

// The joints a step holds: each resting on a limit and pushed outward by the unlocked
// acceleration a1 at the step's start; their velocity is zeroed and a1 becomes the acceleration
// with them held (accel at stage 0). Returns them as a bit mask.
template <int N, typename Accel>
std::uint8_t lock_at_stops(const SimVector<N>& q, SimVector<N>* v, const SimVector<N>& lower, const SimVector<N>& upper,
                           SimVector<N>* a1, Accel& accel) noexcept {
  std::uint8_t locked = 0;
  for (int i = 0; i < N; ++i) {
    const bool on_lower = q[i] <= lower[i] && (*v)[i] <= 0.0 && (*a1)[i] < 0.0;
    const bool on_upper = q[i] >= upper[i] && (*v)[i] >= 0.0 && (*a1)[i] > 0.0;
    if (on_lower || on_upper) locked |= static_cast<std::uint8_t>(1u << i);
  }
  if (locked) {
    for (int i = 0; i < N; ++i)
      if (locked & (1u << i)) (*v)[i] = 0.0;
    *a1 = accel(0, q, *v, locked);
  }
  return locked;
}

// One RK4 substep of length h. `a_start`: the unlocked acceleration at (q, v) (the caller may have
// it already); `accel(stage, q, v, locked)` the acceleration at stage 0 (the substep's start),
// 1 (its middle) or 2 (its end), which lets a plant with a prescribed, time-varying base sample it.
template <int N, typename Accel>
void rk4_substep_with_stops(SimVector<N>* qp, SimVector<N>* vp, double h, bool limits, const SimVector<N>& lower,
                            const SimVector<N>& upper, SimVector<N> a1, Accel&& accel) noexcept {
  SimVector<N>& q = *qp;
  SimVector<N>& v = *vp;
  const std::uint8_t locked = limits ? lock_at_stops<N>(q, &v, lower, upper, &a1, accel) : 0;
  const double h2 = 0.5 * h;
  const SimVector<N> q2 = q + h2 * v, v2 = v + h2 * a1;
  const SimVector<N> a2 = accel(1, q2, v2, locked);
  const SimVector<N> q3 = q + h2 * v2, v3 = v + h2 * a2;
  const SimVector<N> a3 = accel(1, q3, v3, locked);
  const SimVector<N> q4 = q + h * v3, v4 = v + h * a3;
  const SimVector<N> a4 = accel(2, q4, v4, locked);
  const double h6 = h / 6.0;
  q += h6 * (v + 2.0 * v2 + 2.0 * v3 + v4);
  v += h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
  if (limits)
    for (int i = 0; i < N; ++i) inelastic_stop(&q[i], &v[i], lower[i], upper[i]);
}

// One 5th-order substep of length h: Butcher's six-stage method (J. C. Butcher, J. Austral. Math.
// Soc. 4 (1964) 179; its nodes at 0, 1/4, 1/4, 1/2, 3/4, 1), with the same stops as the RK4
// substep. Six evaluations where two RK4 substeps take eight, for a local error O(h^6) instead of
// O(h^5): on smooth runs at 1 kHz one such step is closer to a fine reference than two RK4 steps;
// on runs that rest on a joint limit the stops' own timing (they act at step ends) dominates, and
// one step per tick is further from it than two (benchmarks/bench_loop.py measures both). `accel(quarter, q, v, locked)`: the acceleration at
// t + quarter h / 4 (quarter 0 .. 4), which lets a plant with a prescribed base sample it.
template <int N, typename Accel>
void rk5_substep_with_stops(SimVector<N>* qp, SimVector<N>* vp, double h, bool limits, const SimVector<N>& lower,
                            const SimVector<N>& upper, SimVector<N> a1, Accel&& accel) noexcept {
  SimVector<N>& q = *qp;
  SimVector<N>& v = *vp;
  const std::uint8_t locked = limits ? lock_at_stops<N>(q, &v, lower, upper, &a1, accel) : 0;
  // the state y = (q, v), y' = (v, a): stage i's increment is (V_i, A_i) = (v at stage i, a at stage i)
  const SimVector<N> v1 = v;
  const SimVector<N> q2 = q + (h / 4) * v1, v2 = v + (h / 4) * a1;
  const SimVector<N> a2 = accel(1, q2, v2, locked);
  const SimVector<N> q3 = q + (h / 8) * (v1 + v2), v3 = v + (h / 8) * (a1 + a2);
  const SimVector<N> a3 = accel(1, q3, v3, locked);
  const SimVector<N> q4 = q + h * (v3 - 0.5 * v2), v4 = v + h * (a3 - 0.5 * a2);
  const SimVector<N> a4 = accel(2, q4, v4, locked);
  const SimVector<N> q5 = q + (h / 16) * (3.0 * v1 + 9.0 * v4), v5 = v + (h / 16) * (3.0 * a1 + 9.0 * a4);
  const SimVector<N> a5 = accel(3, q5, v5, locked);
  const SimVector<N> q6 = q + (h / 7) * (-3.0 * v1 + 2.0 * v2 + 12.0 * v3 - 12.0 * v4 + 8.0 * v5);
  const SimVector<N> v6 = v + (h / 7) * (-3.0 * a1 + 2.0 * a2 + 12.0 * a3 - 12.0 * a4 + 8.0 * a5);
  const SimVector<N> a6 = accel(4, q6, v6, locked);
  q += (h / 90) * (7.0 * v1 + 32.0 * v3 + 12.0 * v4 + 32.0 * v5 + 7.0 * v6);
  v += (h / 90) * (7.0 * a1 + 32.0 * a3 + 12.0 * a4 + 32.0 * a5 + 7.0 * a6);
  if (limits)
    for (int i = 0; i < N; ++i) inelastic_stop(&q[i], &v[i], lower[i], upper[i]);
}

}  // namespace gazectl::sim
