// The head model and FK: iCub numbers, FK against a direct DH evaluation, validation errors.
#include <random>

#include "check.hpp"
#include "common.hpp"

using namespace gazectl;
using namespace testing_util;

static void test_icub_zero_pose() {
  for (Eye side : {Eye::Right, Eye::Left}) {
    const HeadModel m = icub(side);
    const Frames f = fk(m, JointVector::Zero());
    const double y = side == Eye::Right ? 0.034 : -0.034;
    // Computed from the DH table in the iCub reference: eye centre, head centre, forward = -x.
    CHECK_MSG((f.eye.p - Vec3(-0.0564, y, 0.34685)).norm() < 1e-12, "eye at %g %g %g", f.eye.p.x(), f.eye.p.y(), f.eye.p.z());
    CHECK((f.head_center.p - Vec3(-0.0564, 0.0, 0.34685)).norm() < 1e-12);
    CHECK((f.eye.R.col(2) - Vec3(-1, 0, 0)).norm() < 1e-12);
    CHECK((f.head_center.R.col(2) - Vec3(-1, 0, 0)).norm() < 1e-12);
    CHECK((f.head_center.R.col(0) - Vec3(0, 1, 0)).norm() < 1e-12);  // toward the right eye
    CHECK(std::abs(m.ik.h - 0.08205) < 1e-12);                       // r_f
    CHECK(std::abs((m.ik.O0 - m.ik.c1).norm() - 0.0095) < 1e-12);    // the pitch-axis offset
  }
}

static void test_fk_matches_dh(double scale) {
  std::mt19937_64 rng(7);
  for (Eye side : {Eye::Right, Eye::Left}) {
    const HeadModel m = icub(side);
    const DhTable t = icub_dh_table(side);
    double worst = 0.0;
    for (long k = 0; k < check::scaled(20000, scale); ++k) {
      const JointVector q = random_q(rng, m);
      const Frames f = fk(m, q);
      const DhFrames d = dh_chain(t, q);
      worst = std::max({worst, transform_distance(f.eye, d.eye), transform_distance(f.head_center, d.head_center)});
    }
    CHECK_MSG(worst < 1e-12, "FK vs DH chain: %g", worst);
    std::printf("FK vs direct DH chain (%s eye): max deviation %.3g\n", side == Eye::Right ? "right" : "left", worst);
  }
}

static void test_validation() {
  // Inverted limits.
  DhTable t = icub_dh_table();
  t.rows[1].lower = 0.5;
  t.rows[1].upper = -0.5;
  CHECK_THROWS_WITH(from_dh(t), "joints[1] (neck_roll).lower/upper");  // from_dh validates (finalises)
  HeadModel m;
  // A NaN DH parameter names its row and field.
  t = icub_dh_table();
  t.rows[2].d = std::nan("");
  CHECK_THROWS_WITH(from_dh(t), "rows[2] (neck_yaw).d");
  // Fixed angles must match the fixed rows.
  t = icub_dh_table();
  t.fixed_angles.pop_back();
  CHECK_THROWS_WITH(from_dh(t), "fixed_angles");
  // Roll and yaw axes that do not meet: the algebraic Neck_IK cannot handle it, and says so.
  t = icub_dh_table();
  t.rows[1].a = 0.01;  // moves the yaw axis off the roll axis
  CHECK_THROWS_WITH(from_dh(t), "roll and yaw axes to intersect");
  // Non-positive effort limit.
  m = icub();
  m.joints[4].effort_limit = -1.0;
  CHECK_THROWS_WITH(m.finalize(), "joints[4] (eye_pan).effort_limit");
  // A negative mass.
  m = icub();
  m.joints[2].link.mass = -0.1;
  CHECK_THROWS_WITH(m.finalize(), "joints[2] (neck_yaw).link.mass");
  // Non-unit axis.
  m = icub();
  m.joints[0].axis = Vec3(0, 0, 2);
  CHECK_THROWS_WITH(m.finalize(), "joints[0] (neck_pitch).axis");
  // The built-in models are valid and keep their provenance.
  CHECK(!icub().provenance.empty());
  CHECK(paper_head().joints[0].lower == deg2rad(-50));
  CHECK(icub().joints[kEyeTilt].link.estimated && !icub().joints[kNeckYaw].link.estimated);
}

// The same head with every joint frame turned by a random rotation (so no joint axis is z): FK of
// the eye and head centre and the IK must not change. Exercises the general-axis paths.
static void test_general_axes(double scale) {
  const HeadModel m = icub();
  HeadModel g = m;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> N(0.0, 1.0);
  std::array<Mat3, kJoints> Q;
  for (int i = 0; i < kJoints; ++i) Q[i] = Eigen::Quaterniond(N(rng), N(rng), N(rng), N(rng)).normalized().toRotationMatrix();
  for (int i = 0; i < kJoints; ++i) {
    Joint& j = g.joints[i];
    j.placement.R = j.placement.R * Q[i];
    if (i > 0) {  // the parent link frame turned by Q[i-1]
      j.placement.R = Q[i - 1].transpose() * j.placement.R;
      j.placement.p = Q[i - 1].transpose() * j.placement.p;
    }
    j.axis = Q[i].transpose() * m.joints[i].axis;
    j.link.com = Q[i].transpose() * m.joints[i].link.com;
    j.link.inertia = Q[i].transpose() * m.joints[i].link.inertia * Q[i];
  }
  g.T_pan_eye.R = Q[kEyePan].transpose() * m.T_pan_eye.R;
  g.T_pan_eye.p = Q[kEyePan].transpose() * m.T_pan_eye.p;
  g.T_yaw_head_center.R = Q[kNeckYaw].transpose() * m.T_yaw_head_center.R;
  g.T_yaw_head_center.p = Q[kNeckYaw].transpose() * m.T_yaw_head_center.p;
  g.finalize();
  CHECK(std::abs(g.joints[0].axis.z()) < 0.999);
  double worst_fk = 0, worst_q = 0;
  for (long k = 0; k < check::scaled(5000, scale); ++k) {
    const JointVector q = random_q(rng, m);
    const Frames a = fk(m, q), b = fk(g, q);
    worst_fk = std::max({worst_fk, transform_distance(a.eye, b.eye), transform_distance(a.head_center, b.head_center)});
    for (int i = 0; i < kJoints; ++i) {
      Transform bi = b.link[i];
      bi.R = bi.R * Q[i].transpose();
      worst_fk = std::max(worst_fk, transform_distance(a.link[i], bi));
    }
    const Vec3 t = random_target(rng, m, 0.2, 3.0, deg2rad(60), deg2rad(40));
    const GazeResult ra = solve(m, t), rb = solve(g, t);
    CHECK(ra.status == rb.status);
    worst_q = std::max(worst_q, (ra.q - rb.q).cwiseAbs().maxCoeff());
  }
  CHECK_MSG(worst_fk < 1e-12, "general axes FK %g", worst_fk);
  CHECK_MSG(worst_q < 1e-10, "general axes IK %g", worst_q);
  std::printf("general joint axes: FK deviation %.2e, IK angle deviation %.2e rad\n", worst_fk, worst_q);
}

// A model is ready for the IK only once finalised: from_dh returns a finalised model whose IK
// agrees with the built-in head's (same DH table); a model assembled by hand and never finalised
// is refused by every IK entry point (InvalidInput, never garbage), and so is a stereo head.
static void test_finalized(double scale) {
  const HeadModel ref = icub();
  const HeadModel dh = from_dh(icub_dh_table());
  CHECK(dh.finalized() && ref.finalized());
  std::mt19937_64 rng(21);
  double worst = 0.0;
  long n_ok = 0;
  for (long k = 0; k < check::scaled(20000, scale); ++k) {
    const Vec3 t = random_target(rng, ref, 0.2, 3.0, deg2rad(60), deg2rad(40));
    const GazeResult a = solve(ref, t), b = solve(dh, t);
    CHECK(a.status == b.status);
    worst = std::max(worst, (a.q - b.q).cwiseAbs().maxCoeff());
    if (b.status == Status::Ok) {
      ++n_ok;
      const Frames f = fk(dh, b.q);
      CHECK(angle_between(f.eye.R.col(2), t - f.eye.p) <= 1e-9);
    }
  }
  CHECK_MSG(worst < 1e-12 && n_ok > 1000, "from_dh IK vs icub IK %g (%ld ok)", worst, n_ok);
  HeadModel raw;  // parts filled in by hand, finalize() not called
  raw.joints = ref.joints;
  raw.T_pan_eye = ref.T_pan_eye;
  raw.T_yaw_head_center = ref.T_yaw_head_center;
  CHECK(!raw.finalized());
  const Vec3 t(-1.0, 0.2, 0.4);
  const NeckVector neck(0.1, 0.0, 0.1);
  CHECK(solve(raw, t).status == Status::InvalidInput);
  CHECK(solve(raw, t, neck).status == Status::InvalidInput);
  CHECK(solve_direction(raw, t).status == Status::InvalidInput);
  CHECK(neck_ik(raw, t).status == Status::InvalidInput);
  CHECK(eye_ik(raw, t, neck).status == Status::InvalidInput);
  const GazeResult r = solve(raw, t);
  CHECK(r.q.allFinite() && r.gaze_error == kUndefinedError);
  raw.finalize();
  CHECK(raw.finalized() && solve(raw, t).status == Status::Ok);
  StereoHead s;  // never finalised
  s.right = ref;
  s.left = icub(Eye::Left);
  CHECK(!s.finalized());
  CHECK(solve_stereo(s, t).status == Status::InvalidInput && solve_stereo_direction(s, t).status == Status::InvalidInput);
  s.version_lower = -0.5, s.version_upper = 0.5, s.vergence_lower = 0.0, s.vergence_upper = 0.7;
  s.finalize();
  CHECK(solve_stereo(s, t).status == Status::Ok);
  // A failed finalize leaves the model refused, not half-ready.
  HeadModel broken = icub();
  broken.joints[0].axis = Vec3(0, 0, 2);
  CHECK_THROWS_WITH(broken.finalize(), "joints[0] (neck_pitch).axis");
  CHECK(!broken.finalized() && solve(broken, t).status == Status::InvalidInput);
  std::printf("finalised: from_dh(icub table) IK = icub IK within %.1e rad (%ld ok); unfinalised models refused\n", worst,
              n_ok);
}

int main(int argc, char** argv) {
  const double scale = check::cases_scale(argc, argv);
  test_icub_zero_pose();
  test_fk_matches_dh(scale);
  test_validation();
  test_general_axes(scale);
  test_finalized(scale);
  return check::finish("test_model");
}
