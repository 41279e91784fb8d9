// atan2_error: the error of gazectl's own atan2 (detail::atan2_fast2, include/gazectl/gaze_ik.hpp)
// in ulps of the result, against long double atan2l (x87: 64-bit significand, so the reference is
// ~2^-11 ulp of a double from the exact value), beside glibc's std::atan2 measured the same way.
//
//     c++ -O2 -std=c++17 -I include -I <eigen3> tools/atan2_error.cpp -o atan2_error && ./atan2_error [N] [seed]
//
// N (default 10^7) seeded random pairs in each of the classes below, each pair (y, x) in one lane
// and (x, y) in the other, so 2N results per class; then special values, which must give
// std::atan2's result bit for bit (NaN for NaN), or within 0.5 ulp of atan2l. Prints the max error per class and the
// worst inputs (hex), to be checked in high precision (e.g. mpmath.atan2 at 50 digits).
#include "gazectl/gaze_ik.hpp"

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>

namespace {

// |r - ref| in ulps of the double nearest to ref (2^-1074 below the normal range).
double ulp_error(double r, long double ref) {
  if (std::isnan(r) || std::isnan(static_cast<double>(ref))) return std::isnan(r) == std::isnan(static_cast<double>(ref)) ? 0 : 1e300;
  const double rd = static_cast<double>(ref);
  if (rd == 0.0 && r == 0.0) return 0.0;
  int e = rd == 0.0 ? -1074 : std::ilogb(rd) - 52;
  if (e < -1074) e = -1074;
  return static_cast<double>(std::fabs(static_cast<long double>(r) - ref) / std::ldexp(1.0L, e));
}

struct Worst {
  double err = 0, glibc = 0;
  double y = 0, x = 0;
  double max_glibc = 0;
  long over_half = 0, n = 0, differ = 0, differ2 = 0;  // != std::atan2, and by more than 1 ulp
};

void record_one(Worst* w, double y, double x, double r) {
  const long double ref = atan2l(static_cast<long double>(y), static_cast<long double>(x));
  const double rg = std::atan2(y, x);
  const double e = ulp_error(r, ref);
  const double g = ulp_error(rg, ref);
  ++w->n;
  if (r != rg) {
    ++w->differ;
    if (std::fabs(r - rg) > std::fmax(std::nextafter(std::fabs(rg), 0.0) == 0 ? 0x1p-1074 : std::fabs(rg) - std::nextafter(std::fabs(rg), 0.0),
                                      std::nextafter(std::fabs(rg), INFINITY) - std::fabs(rg)))
      ++w->differ2;
  }
  if (e > 0.5) ++w->over_half;
  if (g > w->max_glibc) w->max_glibc = g;
  if (e > w->err) {
    w->err = e;
    w->glibc = g;
    w->y = y;
    w->x = x;
  }
}

// (y, x) in lane 0 of atan2_fast2 and (x, y) in lane 1 (all of the solve's calls go through it);
// the single-pair atan2_fast must agree with lane 0 bit for bit.
long single_mismatch = 0;
void record(Worst* w, double y, double x) {
  double r0, r1;
  gazectl::detail::atan2_fast2(y, x, x, y, &r0, &r1);
  const double r = gazectl::detail::atan2_fast(y, x);
  if (!(r == r0 || (std::isnan(r) && std::isnan(r0))) || std::signbit(r) != std::signbit(r0)) ++single_mismatch;
  record_one(w, y, x, r0);
  record_one(w, x, y, r1);
}

void report(const char* name, const Worst& w) {
  std::printf("%-24s n %9ld  max %.4f ulp (y %a, x %a; glibc there %.4f)  >0.5 ulp: %ld  glibc max %.4f"
              "  != glibc: %ld, by > 1 ulp: %ld\n",
              name, w.n, w.err, w.y, w.x, w.glibc, w.over_half, w.max_glibc, w.differ, w.differ2);
}

bool same_bits(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  std::uint64_t ua, ub;
  std::memcpy(&ua, &a, 8);
  std::memcpy(&ub, &b, 8);
  return ua == ub;
}

}  // namespace

int main(int argc, char** argv) {
  const long n = argc > 1 ? std::atol(argv[1]) : 10000000L;
  const std::uint64_t seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 2024;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const auto sgn = [&] { return (rng() & 1) ? -1.0 : 1.0; };
  double overall = 0;

  {  // points on circles: uniform angle, radius log-uniform in [1e-3, 1e3]
    Worst w;
    for (long k = 0; k < n; ++k) {
      const double a = 2 * M_PI * U(rng) - M_PI, r = std::pow(10.0, 6 * U(rng) - 3);
      record(&w, r * std::sin(a), r * std::cos(a));
    }
    report("circle", w);
    overall = std::max(overall, w.err);
  }
  {  // random significands and exponents: ratios from 2^-1900 to 2^1900, magnitudes 2^-1074..2^1023
    Worst w;
    for (long k = 0; k < n; ++k) {
      const double y = sgn() * std::ldexp(1.0 + U(rng), static_cast<int>(rng() % 2098) - 1075);
      const double x = sgn() * std::ldexp(1.0 + U(rng), static_cast<int>(rng() % 2098) - 1075);
      record(&w, y, x);
    }
    report("random exponents", w);
    overall = std::max(overall, w.err);
  }
  {  // random significands, exponents within the fast path's range [2^-480, 2^480]
    Worst w;
    for (long k = 0; k < n; ++k) {
      const double y = sgn() * std::ldexp(1.0 + U(rng), static_cast<int>(rng() % 960) - 480);
      const double x = sgn() * std::ldexp(1.0 + U(rng), static_cast<int>(rng() % 960) - 480);
      record(&w, y, x);
    }
    report("exponents in +-480", w);
    overall = std::max(overall, w.err);
  }
  {  // ratios |y/x| in [2^-60, 2^60], log-uniform
    Worst w;
    for (long k = 0; k < n; ++k) {
      const double x = sgn() * (1.0 + U(rng)) * std::ldexp(1.0, static_cast<int>(rng() % 40) - 20);
      const double y = sgn() * x * std::exp2(120 * U(rng) - 60);
      record(&w, y, x);
    }
    report("ratios 2^-60..2^60", w);
    overall = std::max(overall, w.err);
  }
  {  // near the octant boundaries (|y| = |x|), the axes' neighbourhoods and the reduction's breakpoints
    Worst w;
    const double b[] = {0.13, 0.3699, 0.7208, 0.125, 0.25, 0.5, 1.0, 0.0};
    for (long k = 0; k < n; ++k) {
      const double x = sgn() * (1.0 + U(rng)) * std::ldexp(1.0, static_cast<int>(rng() % 20) - 10);
      const double bk = b[rng() % 8];
      const double t = bk == 0.0 ? std::ldexp(U(rng), -static_cast<int>(rng() % 60)) : bk * (1.0 + 1e-6 * (2 * U(rng) - 1));
      const double y = sgn() * std::abs(x) * t;
      if (rng() & 1)
        record(&w, y, x);
      else
        record(&w, x, y);  // the swapped octant
    }
    report("boundaries, breakpoints", w);
    overall = std::max(overall, w.err);
  }
  {  // subnormal and tiny y against normal x, and the fallback's edges (2^-480, 2^480)
    Worst w;
    for (long k = 0; k < n / 10; ++k) {
      const double y = sgn() * std::ldexp(U(rng), -1022 - static_cast<int>(rng() % 53));
      const double x = sgn() * std::ldexp(1.0 + U(rng), static_cast<int>(rng() % 2000) - 1000);
      record(&w, y, x);
      record(&w, x, y);
      const double e = (rng() & 1) ? std::ldexp(1.0 + U(rng) * 1e-3, -480) : std::ldexp(1.0 - U(rng) * 1e-3, 480);
      record(&w, sgn() * e * U(rng), sgn() * e);
    }
    report("subnormal, edges", w);
    overall = std::max(overall, w.err);
  }
  // Special values: std::atan2's result bit for bit.
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  const double sp[] = {0.0, -0.0, 1.0, -1.0, 1e-310, -1e-310, 1e300, -1e300, inf, -inf, nan, -nan, 0x1p-480, 0x1p480, 0x1p-481, 0x1p481,
                       std::numeric_limits<double>::max(), std::numeric_limits<double>::min()};
  int bad = 0, cases = 0;
  for (double y : sp)
    for (double x : sp) {
      ++cases;
      double r, r1;
      gazectl::detail::atan2_fast2(y, x, x, y, &r, &r1);
      const double g = std::atan2(y, x), g1 = std::atan2(x, y);
      if (!same_bits(r1, g1) && !(ulp_error(r1, atan2l(x, y)) <= 0.5 && g1 != 0)) {
        ++bad;
        std::printf("special (lane 1): atan2_fast2(%a, %a) = %a, std::atan2 %a\n", x, y, r1, g1);
      }
      const bool ok = same_bits(r, g) || ulp_error(r, atan2l(y, x)) <= 0.5;
      if (!ok || (std::isnan(g) != std::isnan(r)) || (g == 0 && !same_bits(r, g))) {
        ++bad;
        std::printf("special: atan2_fast(%a, %a) = %a, std::atan2 %a\n", y, x, r, g);
      }
    }
  std::printf("special values: %d of %d differ from std::atan2\n", bad, cases);
  std::printf("atan2_fast against atan2_fast2's lane 0: %ld differ\n", single_mismatch);
  std::printf("max error over all classes: %.4f ulp\n", overall);
  return bad == 0 && single_mismatch == 0 ? 0 : 1;
}
