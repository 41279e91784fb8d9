// A minimal test harness (no framework to install): CHECK macros, a failure count, and the
// number of random cases, scaled by the environment variable GAZECTL_CASES_SCALE or argv[1].
#pragma once

#include <cstdio>
#include <cstdlib>
#include <string>

namespace check {

inline int& failures() {
  static int n = 0;
  return n;
}
inline long& checks() {
  static long n = 0;
  return n;
}

inline double cases_scale(int argc, char** argv) {
  double s = 1.0;
  if (const char* e = std::getenv("GAZECTL_CASES_SCALE")) s = std::atof(e);
  if (argc > 1) s = std::atof(argv[1]);
  if (!(s > 0.0)) {
    std::fprintf(stderr, "cases scale must be > 0\n");
    std::exit(2);
  }
  return s;
}

inline long scaled(long n, double s) {
  const long v = static_cast<long>(n * s + 0.5);
  return v < 1 ? 1 : v;
}

inline int finish(const char* name) {
  if (failures() == 0) {
    std::printf("%s: all %ld checks passed\n", name, checks());
    return 0;
  }
  std::printf("%s: %d of %ld checks FAILED\n", name, failures(), checks());
  return 1;
}

}  // namespace check

// Records a failure (printing at most 20 of them) but keeps going.
#define CHECK_MSG(cond, ...)                                                   \
  do {                                                                         \
    ++check::checks();                                                         \
    if (!(cond)) {                                                             \
      if (++check::failures() <= 20) {                                         \
        std::printf("%s:%d: CHECK(%s) failed: ", __FILE__, __LINE__, #cond);   \
        std::printf(__VA_ARGS__);                                              \
        std::printf("\n");                                                     \
      }                                                                        \
    }                                                                          \
  } while (0)

#define CHECK(cond) CHECK_MSG(cond, "%s", "")

#define CHECK_THROWS_WITH(stmt, needle)                                                              \
  do {                                                                                               \
    ++check::checks();                                                                               \
    bool thrown_ = false;                                                                            \
    std::string what_;                                                                               \
    try {                                                                                            \
      stmt;                                                                                          \
    } catch (const std::invalid_argument& e_) {                                                      \
      thrown_ = true;                                                                                \
      what_ = e_.what();                                                                             \
    }                                                                                                \
    if (!thrown_ || what_.find(needle) == std::string::npos) {                                       \
      ++check::failures();                                                                           \
      std::printf("%s:%d: expected invalid_argument mentioning '%s', got %s\n", __FILE__, __LINE__, \
                  needle, thrown_ ? what_.c_str() : "no exception");                                 \
    }                                                                                                \
  } while (0)
