// gazectl simulator: a moving base. iCub's torso (its kinematics TorsoChain, its state TorsoState:
// gazectl/torso.hpp, part of the installed core) follows a prescribed trajectory that the
// controller does not command; the Pinocchio plant samples it from a track (TorsoTrack, here), the
// MuJoCo plant, whose steps fall at jittered times, evaluates it where it needs it (TorsoPath).
//
// The plant on this base (sim/rigid_plant.hpp, a tree from gazectl/tree.hpp with_torso) solves the
// head rows of the full dynamics with the torso rows constrained to the prescribed motion:
//   M_hh(q) a_h = tau_h - b_h(q, v) - M_ht(q) a_t.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <vector>

#include "gazectl/torso.hpp"

namespace gazectl::sim {

using gazectl::kTorsoJoints;
using gazectl::torso_joint_name;
using gazectl::TorsoChain;
using gazectl::TorsoState;
using gazectl::TorsoVector;

// The prescribed torso, sampled by the caller every half substep: row j at t = j * h / 2 with
// h = 1 / (rate * substeps), rows 0 .. 2 * substeps * (N - 1) (the RK4 stages need the start, the
// middle and the end of each substep). Row-major (rows, 3) arrays [rad], [rad/s], [rad/s^2].
struct TorsoTrack {
  const double* q = nullptr;
  const double* v = nullptr;
  const double* a = nullptr;
  long rows = 0;

  TorsoState at(long j) const noexcept {
    TorsoState s;
    for (int i = 0; i < kTorsoJoints; ++i) {
      s.q[i] = q[3 * j + i];
      s.v[i] = v[3 * j + i];
      s.a[i] = a[3 * j + i];
    }
    return s;
  }
};

// One torso joint swaying: theta_j(t) = offset + amplitude sin(2 pi frequency t + phase) (gazectl.heads.
// torso.Sway; joint 0, 1, 2: pitch, roll, yaw; [rad], [Hz]).
struct TorsoSway {
  int joint = 0;
  double amplitude = 0.0, frequency = 0.0, phase = 0.0, offset = 0.0;
};

// A prescribed torso motion as a function of time, evaluated as gazectl.heads.torso.TorsoMotion.
// evaluate does it (that is the specification; written in its order of operations, so the two
// round alike): the sum of the sways, plus, if there is one, the recorded part, the C2 cubic spline
// through the recording given as its piecewise polynomials (SciPy's CubicSpline .x and .c: on
// [x_i, x_i+1] the angle of joint j is sum_k c[k][i][j] (t - x_i)^(3 - k)), held at the first sample
// before x_0 and at the last after `end` (the angle clamped there, its rate and acceleration zero).
struct TorsoPath {
  std::vector<TorsoSway> sways;
  std::vector<double> x;  // the spline's breakpoints [s] (N >= 2), increasing; empty: no recording
  std::vector<double> c;  // its coefficients, (4, N - 1, 3) row-major
  double end = 0.0;       // the recording's last time [s] (x_N-1)

  bool recorded() const noexcept { return !x.empty(); }

  // Throws std::invalid_argument on a path that cannot be evaluated.
  void check() const {
    for (const TorsoSway& s : sways) {
      if (s.joint < 0 || s.joint >= kTorsoJoints) throw std::invalid_argument("torso path: a sway's joint must be 0, 1 or 2");
      if (!(std::isfinite(s.amplitude) && std::isfinite(s.frequency) && std::isfinite(s.phase) && std::isfinite(s.offset)))
        throw std::invalid_argument("torso path: a sway's amplitude, frequency, phase and offset must be finite");
    }
    if (x.empty()) return;
    if (x.size() < 2) throw std::invalid_argument("torso path: the spline needs at least 2 breakpoints");
    if (c.size() != 4 * (x.size() - 1) * kTorsoJoints)
      throw std::invalid_argument("torso path: the spline needs 4 x (N - 1) x 3 coefficients for N breakpoints");
    for (std::size_t i = 1; i < x.size(); ++i)
      if (!(x[i] > x[i - 1])) throw std::invalid_argument("torso path: the breakpoints must increase");
    if (!(end >= x.front() && end <= x.back())) throw std::invalid_argument("torso path: end must be within the breakpoints");
  }

  // (theta [rad], theta_dot [rad/s], theta_ddot [rad/s^2]) at t [s].
  TorsoState at(double t) const noexcept {
    constexpr double pi = 3.141592653589793;  // Python's math.pi
    TorsoState out;
    for (const TorsoSway& s : sways) {
      const int j = s.joint;
      const double w = 2.0 * pi * s.frequency;
      const double ph = w * t + s.phase;
      const double A = s.amplitude;
      const double sn = std::sin(ph), cs = std::cos(ph);
      out.q[j] = out.q[j] + (s.offset + A * sn);
      out.v[j] = out.v[j] + A * w * cs;
      out.a[j] = out.a[j] + -A * w * w * sn;
    }
    if (recorded()) {
      const bool inside = t >= 0.0 && t <= end;
      const double tc = std::min(std::max(t, 0.0), end);
      for (int j = 0; j < kTorsoJoints; ++j) {
        out.q[j] = out.q[j] + spline(tc, j, 0);
        out.v[j] = out.v[j] + (inside ? spline(tc, j, 1) : 0.0);
        out.a[j] = out.a[j] + (inside ? spline(tc, j, 2) : 0.0);
      }
    }
    return out;
  }

 private:
  // The spline's derivative `nu` (0, 1, 2) of joint j at t in [x_0, x_N-1]: the interval with
  // x_i <= t < x_i+1 (the last at x_N-1), then the powers of s = t - x_i summed from the lowest, as
  // SciPy's PPoly evaluates them (scipy/interpolate/_ppoly.pyx, evaluate_poly1).
  double spline(double t, int j, int nu) const noexcept {
    const std::size_t intervals = x.size() - 1;
    std::size_t i = static_cast<std::size_t>(std::upper_bound(x.begin(), x.end(), t) - x.begin());
    i = i == 0 ? 0 : std::min(i - 1, intervals - 1);
    const double s = t - x[i];
    double res = 0.0, z = 1.0;
    for (int kp = 0; kp < 4; ++kp) {
      double prefactor = 1.0;
      if (nu > 0) {
        if (kp < nu) continue;
        for (int k = kp; k > kp - nu; --k) prefactor *= k;
      }
      res = res + c[(static_cast<std::size_t>(3 - kp) * intervals + i) * kTorsoJoints + static_cast<std::size_t>(j)] * z *
                      prefactor;
      if (kp < 3 && kp >= nu) z *= s;
    }
    return res;
  }
};

}  // namespace gazectl::sim
