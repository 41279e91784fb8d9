// The IK's own atan2 (detail::atan2_fast2 / atan2_fast, gaze_ik.hpp) against std::atan2: within
// 1 ulp of it on seeded random pairs of every kind (and within 0.6 ulp of long double atan2l where
// long double is wider), both lanes, the single-pair form equal to lane 0 bit for bit, and
// std::atan2's results bit for bit on the special values (NaN, infinities, signed zeros, (0, 0)).
// tools/atan2_error.cpp measures the error itself on more pairs (max 0.52 ulp).
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>

#include "check.hpp"
#include "gazectl/gazectl.hpp"

using gazectl::detail::atan2_fast;
using gazectl::detail::atan2_fast2;

static bool same_bits(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  std::uint64_t ua, ub;
  std::memcpy(&ua, &a, 8);
  std::memcpy(&ub, &b, 8);
  return ua == ub;
}

// |a - b| in ulps of b (2^-1074 below the normal range).
static double ulps(double a, double b) {
  const int e = b == 0.0 ? -1074 : std::max(std::ilogb(b) - 52, -1074);
  return std::abs(a - b) / std::ldexp(1.0, e);
}

static double worst_vs_std = 0, worst_vs_long = 0;

static void check_pair(double y0, double x0, double y1, double x1) {
  double r0, r1;
  atan2_fast2(y0, x0, y1, x1, &r0, &r1);
  const double ys[2] = {y0, y1}, xs[2] = {x0, x1}, rs[2] = {r0, r1};
  for (int i = 0; i < 2; ++i) {
    const double g = std::atan2(ys[i], xs[i]);
    const double e = ulps(rs[i], g);
    worst_vs_std = std::max(worst_vs_std, e);
    CHECK_MSG(e <= 1.0 && std::signbit(rs[i]) == std::signbit(g), "atan2_fast2(%a, %a) = %a, std::atan2 %a", ys[i],
              xs[i], rs[i], g);
#if LDBL_MANT_DIG >= 64
    const long double ref = std::atan2(static_cast<long double>(ys[i]), static_cast<long double>(xs[i]));
    const double el = static_cast<double>(std::abs(static_cast<long double>(rs[i]) - ref) /
                                          std::ldexp(1.0L, std::max(std::ilogb(static_cast<double>(ref)) - 52, -1074)));
    worst_vs_long = std::max(worst_vs_long, el);
    CHECK_MSG(el <= 0.6, "atan2_fast2(%a, %a) = %a: %.3f ulp from atan2l", ys[i], xs[i], rs[i], el);
#endif
  }
  CHECK_MSG(same_bits(atan2_fast(y0, x0), r0), "atan2_fast(%a, %a) != lane 0", y0, x0);
}

static void random_pairs(std::mt19937_64& rng, long n) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const auto sgn = [&] { return (rng() & 1) ? -1.0 : 1.0; };
  const auto pair = [&](int kind, double* y, double* x) {
    switch (kind) {
      case 0: {  // a circle: angles of every octant
        const double a = 2 * M_PI * U(rng) - M_PI, r = std::pow(10.0, 6 * U(rng) - 3);
        *y = r * std::sin(a);
        *x = r * std::cos(a);
        break;
      }
      case 1:  // any exponents (the fallback's too)
        *y = sgn() * std::ldexp(1.0 + U(rng), static_cast<int>(rng() % 2098) - 1075);
        *x = sgn() * std::ldexp(1.0 + U(rng), static_cast<int>(rng() % 2098) - 1075);
        break;
      case 2:  // ratios 2^-60 .. 2^60
        *x = sgn() * (1.0 + U(rng)) * std::ldexp(1.0, static_cast<int>(rng() % 40) - 20);
        *y = sgn() * std::abs(*x) * std::exp2(120 * U(rng) - 60);
        break;
      default: {  // next to the octant boundaries, the axes and the reduction's breakpoints
        const double b[] = {0.13, 0.3699, 0.7208, 0.125, 0.25, 0.5, 1.0};
        *x = sgn() * (1.0 + U(rng));
        *y = sgn() * std::abs(*x) * b[rng() % 7] * (1.0 + 1e-9 * (2 * U(rng) - 1));
        if (rng() & 1) std::swap(*x, *y);
      }
    }
  };
  for (long k = 0; k < n; ++k) {
    double y0, x0, y1, x1;
    pair(static_cast<int>(k % 4), &y0, &x0);
    pair(static_cast<int>(rng() % 4), &y1, &x1);
    check_pair(y0, x0, y1, x1);
  }
}

static void special_values() {
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  const double v[] = {0.0,     -0.0,     1.0,      -1.0,      0.5,       -3.0,  1e-310, -1e-310, 1e300,
                      -1e300,  inf,      -inf,     nan,       -nan,      0x1p480, 0x1p481, 0x1p-480, -0x1p-481,
                      DBL_MAX, -DBL_MIN, DBL_TRUE_MIN};
  for (double y : v)
    for (double x : v) {
      double r0, r1;
      atan2_fast2(y, x, 0.5, -2.0, &r0, &r1);  // the special pair in lane 0, an ordinary one in lane 1
      const double g = std::atan2(y, x);
      // bit for bit wherever the library's result is exact by definition (NaN, 0, +-pi/2, +-pi, ...
      // from zeros and infinities); elsewhere within 1 ulp of it
      const bool defined = std::isnan(g) || std::isinf(x) || std::isinf(y) || x == 0.0 || y == 0.0;
      CHECK_MSG(defined ? same_bits(r0, g) : ulps(r0, g) <= 1.0 && std::signbit(r0) == std::signbit(g),
                "atan2_fast2(%a, %a) = %a, std::atan2 %a", y, x, r0, g);
      CHECK(same_bits(r1, std::atan2(0.5, -2.0)) || ulps(r1, std::atan2(0.5, -2.0)) <= 1.0);
      double s0, s1;
      atan2_fast2(0.5, -2.0, y, x, &s0, &s1);  // and in lane 1
      CHECK(same_bits(s1, r0) && same_bits(s0, r1));
      CHECK(same_bits(atan2_fast(y, x), r0));
    }
}

int main(int argc, char** argv) {
  const double scale = check::cases_scale(argc, argv);
  std::mt19937_64 rng(20240922);
  random_pairs(rng, check::scaled(400000, scale));
  special_values();
  std::printf("worst: %.3f ulp from std::atan2, %.3f ulp from atan2l\n", worst_vs_std, worst_vs_long);
  return check::finish("test_atan2");
}
