// Shared helpers of the C++ tests: seeded targets in front of the head, an independent DH chain.
#pragma once

#include <cmath>
#include <random>

#include "gazectl/gazectl.hpp"

namespace testing_util {

using gazectl::Vec3;

// A target at distance r in [r_min, r_max] from the head centre (zero pose), within +-az of
// straight ahead horizontally and +-el vertically [rad]. iCub's forward is -x, up +z.
inline Vec3 random_target(std::mt19937_64& rng, const gazectl::HeadModel& m, double r_min, double r_max, double az,
                          double el) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const gazectl::Frames f = gazectl::fk(m, gazectl::JointVector::Zero());
  const Vec3 fwd = f.head_center.R.col(2), lat = f.head_center.R.col(0);
  const Vec3 up = m.up;
  const double r = r_min + (r_max - r_min) * U(rng);
  const double a = (2 * U(rng) - 1) * az, e = (2 * U(rng) - 1) * el;
  const Vec3 dir = std::cos(e) * (std::cos(a) * fwd + std::sin(a) * lat) + std::sin(e) * up;
  return f.head_center.p + r * dir;
}

inline gazectl::JointVector random_q(std::mt19937_64& rng, const gazectl::HeadModel& m) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  gazectl::JointVector q;
  for (int i = 0; i < gazectl::kJoints; ++i) q[i] = m.joints[i].lower + (m.joints[i].upper - m.joints[i].lower) * U(rng);
  return q;
}

// The iKin DH chain evaluated directly from the table, independent of the model's joint placements.
struct DhFrames {
  gazectl::Transform eye, head_center;
};

inline DhFrames dh_chain(const gazectl::DhTable& t, const gazectl::JointVector& q) {
  using gazectl::dh_transform;
  gazectl::Transform T = t.H0;
  for (size_t i = 0; i < t.fixed_rows.size(); ++i) {
    const auto& r = t.fixed_rows[i];
    T = T * dh_transform(r.a, r.d, r.alpha, t.fixed_angles[i] + r.offset);
  }
  gazectl::Transform neck = T;
  for (int i = 0; i < 3; ++i) {
    const auto& r = t.rows[i];
    neck = neck * dh_transform(r.a, r.d, r.alpha, q[i] + r.offset);
  }
  gazectl::Transform eye = neck;
  for (int i = 3; i < 5; ++i) {
    const auto& r = t.rows[i];
    eye = eye * dh_transform(r.a, r.d, r.alpha, q[i] + r.offset);
  }
  const auto& rt = t.rows[3];
  const auto& rp = t.rows[4];
  gazectl::Transform hc = neck * dh_transform(rt.a, 0.0, rt.alpha, rt.offset) * dh_transform(rp.a, rp.d, rp.alpha, rp.offset);
  return DhFrames{eye, hc};
}

inline double transform_distance(const gazectl::Transform& a, const gazectl::Transform& b) {
  return std::max((a.R - b.R).cwiseAbs().maxCoeff(), (a.p - b.p).cwiseAbs().maxCoeff());
}

}  // namespace testing_util
