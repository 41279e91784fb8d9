// bench_ik: latency of gazectl's algebraic gaze IK (C++ core, no Python), built with -O3 -DNDEBUG.
//
// Targets: seeded random points in front of the iCub head (distance 0.3..2 m from the head centre,
// azimuth +-40 deg, elevation +-25 deg around the forward direction), keeping those that
// gazectl::solve reports Status::Ok. Timed with std::chrono::steady_clock:
//   * "single": every call timed on its own (includes the clock's own overhead, reported too);
//   * "block64": blocks of 64 consecutive calls timed together, divided by 64.
// Functions: solve (the full gaze IK), solve_stereo (both eyes), fk (all frames), neck_ik, eye_ik
// (from the Neck_IK neck);
// for attributing the time: neck_ik_1pass (NeckOptions::passes = 1, the paper's one construction
// pass: the difference to neck_ik is the extra passes) and libm_atan2_sincos (one std::atan2 and one
// std::sin/std::cos pair of the same angle: every returned angle is an atan2, and the residuals are
// forward kinematics of the returned angles' cos/sin). "floor" is five of those pairs (p50 of
// libm_atan2_sincos x 5), as issue 22 defines it, and "solve_over_floor" the solve's p50 against it,
// single calls and blocks, measured in the same run. (The solve's common path now makes the five
// atan2 calls and no sin/cos: it takes each cos/sin from the atan2's arguments, see
// gaze_ik.hpp's cos_sin_of_atan2; the floor is left as defined.) solve_direction times the
// direction solve (a target at infinity) on the same targets' directions from the head centre;
// solve_levelled the solve levelled against a vertical 3.1 deg off the model's (NeckOptions.up, as
// the controller sets it for a tilted base).
// Each distribution pools `repeats` passes over the targets, after one warm-up pass; p50/p99 use
// linear interpolation between order statistics (numpy's default).
//
// Usage: bench_ik [--n N] [--seed S] [--repeats R] [--out FILE | FILE]
// Prints JSON to stdout, or writes it to FILE.
#include "gazectl/gazectl.hpp"
#include "bench_util.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

using bench_util::Clock;
using bench_util::keep;
inline void clobber() { asm volatile("" : : : "memory"); }

inline std::int64_t ns_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(b - a).count();
}

struct Stats {
  double p50 = 0, p99 = 0, max = 0, min = 0, mean = 0;
  std::size_t samples = 0;
};

using bench_util::quantile_sorted;

Stats stats_of(std::vector<double> v) {
  Stats st;
  if (v.empty()) return st;
  std::sort(v.begin(), v.end());
  st.samples = v.size();
  st.p50 = quantile_sorted(v, 0.50);
  st.p99 = quantile_sorted(v, 0.99);
  st.min = v.front();
  st.max = v.back();
  double sum = 0;
  for (double x : v) sum += x;
  st.mean = sum / static_cast<double>(v.size());
  return st;
}

std::string json_stats(const Stats& s) {
  std::ostringstream o;
  o.precision(6);
  o << "{\"p50\": " << s.p50 << ", \"p99\": " << s.p99 << ", \"max\": " << s.max << ", \"min\": " << s.min
    << ", \"mean\": " << s.mean << ", \"samples\": " << s.samples << "}";
  return o.str();
}

// Times f(i) for i in [0, n): every call alone and in blocks of kBlock calls.
constexpr int kBlock = 64;

template <class F>
std::string measure(int n, int repeats, F&& f, double* p50_single = nullptr, double* p50_block = nullptr) {
  for (int i = 0; i < n; ++i) f(i);  // warm-up
  std::vector<double> single, block;
  single.reserve(static_cast<std::size_t>(n) * repeats);
  for (int r = 0; r < repeats; ++r) {
    for (int i = 0; i < n; ++i) {
      const auto t0 = Clock::now();
      clobber();
      f(i);
      const auto t1 = Clock::now();
      single.push_back(static_cast<double>(ns_between(t0, t1)));
    }
    for (int b = 0; b + kBlock <= n; b += kBlock) {
      const auto t0 = Clock::now();
      clobber();
      for (int i = b; i < b + kBlock; ++i) f(i);
      const auto t1 = Clock::now();
      block.push_back(static_cast<double>(ns_between(t0, t1)) / kBlock);
    }
  }
  const Stats ss = stats_of(single), sb = stats_of(block);
  if (p50_single) *p50_single = ss.p50;
  if (p50_block) *p50_block = sb.p50;
  return "{\"single\": " + json_stats(ss) + ", \"block64\": " + json_stats(sb) + "}";
}

std::string cpu_model() {
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto c = line.find(':');
      if (c != std::string::npos) return line.substr(c + 2);
    }
  }
  return "unknown";
}

std::string json_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (static_cast<unsigned char>(c) >= 0x20) o += c;
  }
  return o;
}

int usage(const char* argv0) {
  std::fprintf(stderr, "usage: %s [--n N] [--seed S] [--repeats R] [--out FILE | FILE]\n", argv0);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  int n = 2000;
  std::uint64_t seed = 0;
  int repeats = 5;
  std::string out;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    auto next = [&](const char* what) -> const char* {
      if (a + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", what);
        std::exit(usage(argv[0]));
      }
      return argv[++a];
    };
    if (arg == "--n") n = std::atoi(next("--n"));
    else if (arg == "--seed") seed = std::strtoull(next("--seed"), nullptr, 10);
    else if (arg == "--repeats") repeats = std::atoi(next("--repeats"));
    else if (arg == "--out") out = next("--out");
    else if (arg == "-h" || arg == "--help") return usage(argv[0]) - 2;
    else if (!arg.empty() && arg[0] != '-') out = arg;
    else return usage(argv[0]);
  }
  if (n < kBlock || repeats < 1) {
    std::fprintf(stderr, "need --n >= %d and --repeats >= 1\n", kBlock);
    return 2;
  }

  const gazectl::HeadModel m = gazectl::icub();
  using gazectl::Vec3;

  // Targets around the head centre at q = 0, forward = the face direction made horizontal.
  const gazectl::Frames f0 = gazectl::fk(m, gazectl::JointVector::Zero());
  const Vec3 c = f0.head_center.p;
  Vec3 fwd = f0.head_center.R.col(2);
  fwd = (fwd - fwd.dot(m.up) * m.up).normalized();
  const Vec3 lat = m.up.cross(fwd);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U01(0.0, 1.0);
  const double az_max = gazectl::deg2rad(40.0), el_max = gazectl::deg2rad(25.0);
  std::vector<Vec3> targets;
  targets.reserve(n);
  std::size_t drawn = 0;
  while (static_cast<int>(targets.size()) < n) {
    const double r = 0.3 + 1.7 * U01(rng);
    const double az = az_max * (2.0 * U01(rng) - 1.0);
    const double el = el_max * (2.0 * U01(rng) - 1.0);
    const Vec3 t = c + r * (std::cos(el) * (std::cos(az) * fwd + std::sin(az) * lat) + std::sin(el) * m.up);
    ++drawn;
    if (gazectl::solve(m, t).status == gazectl::Status::Ok) targets.push_back(t);
  }

  // Accuracy of the solves being timed (errors by forward kinematics inside solve).
  double max_gaze = 0, max_face = 0, max_tilt = 0;
  std::vector<gazectl::NeckVector> necks(n);
  for (int i = 0; i < n; ++i) {
    const gazectl::GazeResult g = gazectl::solve(m, targets[i]);
    max_gaze = std::max(max_gaze, g.gaze_error);
    max_face = std::max(max_face, g.face_error);
    max_tilt = std::max(max_tilt, std::abs(g.side_tilt));
    necks[i] = gazectl::neck_ik(m, targets[i]).q;
  }
  // Random joint vectors within limits for fk.
  std::vector<gazectl::JointVector> qs(n);
  const gazectl::JointVector lo = m.lower(), hi = m.upper();
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < gazectl::kJoints; ++k) qs[i][k] = lo[k] + (hi[k] - lo[k]) * U01(rng);

  // The clock's own cost: back-to-back now() pairs.
  std::vector<double> overhead;
  overhead.reserve(static_cast<std::size_t>(n) * repeats);
  for (int i = 0; i < n * repeats; ++i) {
    const auto t0 = Clock::now();
    const auto t1 = Clock::now();
    overhead.push_back(static_cast<double>(ns_between(t0, t1)));
  }

  double solve_single = 0, solve_block = 0;
  const std::string solve_json = measure(
      n, repeats,
      [&](int i) {
        const gazectl::GazeResult r = gazectl::solve(m, targets[i]);
        keep(r);
      },
      &solve_single, &solve_block);
  std::vector<Vec3> dirs(n);
  for (int i = 0; i < n; ++i) dirs[i] = targets[i] - c;
  const std::string dir_json = measure(n, repeats, [&](int i) {
    const gazectl::GazeResult r = gazectl::solve_direction(m, dirs[i]);
    keep(r);
  });
  gazectl::NeckOptions levelled;
  levelled.up = (m.up + Vec3(0.05, 0.02, 0.0)).normalized();
  const std::string levelled_json = measure(n, repeats, [&](int i) {
    const gazectl::GazeResult r = gazectl::solve(m, targets[i], levelled);
    keep(r);
  });
  gazectl::Frames frames;
  const std::string fk_json = measure(n, repeats, [&](int i) {
    gazectl::fk(m, qs[i], &frames);
    keep(frames);
  });
  const std::string neck_json = measure(n, repeats, [&](int i) {
    const gazectl::NeckSolution s = gazectl::neck_ik(m, targets[i]);
    keep(s);
  });
  const std::string eye_json = measure(n, repeats, [&](int i) {
    const gazectl::EyeSolution s = gazectl::eye_ik(m, targets[i], necks[i]);
    keep(s);
  });

  // Both eyes (shared tilt, version, vergence) on the same targets, beside the one-eye solve.
  const gazectl::StereoHead stereo = gazectl::icub_stereo();
  const std::string stereo_json = measure(n, repeats, [&](int i) {
    const gazectl::StereoResult r = gazectl::solve_stereo(stereo, targets[i]);
    keep(r);
  });

  gazectl::NeckOptions one_pass;
  one_pass.passes = 1;
  const std::string neck1_json = measure(n, repeats, [&](int i) {
    const gazectl::NeckSolution s = gazectl::neck_ik(m, targets[i], one_pass);
    keep(s);
  });
  double libm_single = 0, libm_block = 0;
  const std::string libm_json = measure(
      n, repeats,
      [&](int i) {
        const double a = std::atan2(targets[i].y(), -targets[i].x());
        const double c = std::cos(a), s = std::sin(a);
        keep(c);
        keep(s);
      },
      &libm_single, &libm_block);

  std::ostringstream o;
  o.precision(6);
  o << "{\n";
  o << "  \"tool\": \"bench_ik\",\n";
  o << "  \"unit\": \"ns per call\",\n";
  o << "  \"model\": \"" << json_escape(m.name) << "\",\n";
  o << "  \"n\": " << n << ",\n";
  o << "  \"seed\": " << seed << ",\n";
  o << "  \"repeats\": " << repeats << ",\n";
  o << "  \"targets_drawn\": " << drawn << ",\n";
  o << "  \"ok_fraction\": " << static_cast<double>(n) / static_cast<double>(drawn) << ",\n";
  o << "  \"block\": " << kBlock << ",\n";
  o << "  \"cpu\": \"" << json_escape(cpu_model()) << "\",\n";
#if defined(__clang__)
  o << "  \"compiler\": \"clang " << __clang_major__ << "." << __clang_minor__ << "\",\n";
#elif defined(__GNUC__)
  o << "  \"compiler\": \"gcc " << __GNUC__ << "." << __GNUC_MINOR__ << "\",\n";
#else
  o << "  \"compiler\": \"unknown\",\n";
#endif
#ifdef NDEBUG
  o << "  \"ndebug\": true,\n";
#else
  o << "  \"ndebug\": false,\n";
#endif
  o.precision(3);
  o << "  \"accuracy\": {\"max_gaze_error\": " << std::scientific << max_gaze << ", \"max_face_error\": " << max_face
    << ", \"max_abs_side_tilt\": " << max_tilt << std::defaultfloat << "},\n";
  o.precision(6);
  o << "  \"timer_overhead\": " << json_stats(stats_of(overhead)) << ",\n";
  o << "  \"solve\": " << solve_json << ",\n";
  o << "  \"solve_stereo\": " << stereo_json << ",\n";
  o << "  \"fk\": " << fk_json << ",\n";
  o << "  \"neck_ik\": " << neck_json << ",\n";
  o << "  \"eye_ik\": " << eye_json << ",\n";
  o << "  \"neck_ik_1pass\": " << neck1_json << ",\n";
  o << "  \"libm_atan2_sincos\": " << libm_json << ",\n";
  o << "  \"solve_direction\": " << dir_json << ",\n";
  o << "  \"solve_levelled\": " << levelled_json << ",\n";
  o << "  \"floor\": {\"single_p50\": " << 5 * libm_single << ", \"block64_p50\": " << 5 * libm_block << "},\n";
  o << "  \"solve_over_floor\": {\"single\": " << solve_single / (5 * libm_single)
    << ", \"block64\": " << solve_block / (5 * libm_block) << "}\n";
  o << "}\n";
  if (out.empty()) {
    std::cout << o.str();
  } else {
    std::ofstream f(out);
    if (!f) {
      std::fprintf(stderr, "cannot write %s\n", out.c_str());
      return 1;
    }
    f << o.str();
  }
  return 0;
}
