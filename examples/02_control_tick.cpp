// One tick of a robot's gaze loop: Neck_IK from the target, Eye_IK from the measured neck, then
// the sliding-mode law fed with the mass matrix and bias from the robot's own dynamics library
// (here: a stand-in diagonal inertia and gravity-free bias, to keep the example self-contained).
#include <cstdio>

#include "gazectl/gazectl.hpp"

int main() {
  const gazectl::HeadModel head = gazectl::icub();
  gazectl::SmcParams law;                      // the paper's gains, boundary layer sat(S/eps)
  gazectl::validate(law);                      // throws std::invalid_argument naming a bad gain
  gazectl::JointVector effort;
  for (int i = 0; i < gazectl::kJoints; ++i) effort[i] = head.joints[i].effort_limit;

  // Measured state (encoders) and a target from vision [m, root frame].
  gazectl::JointVector q, qd = gazectl::JointVector::Zero();
  q << 0.05, 0.0, -0.10, 0.02, 0.01;
  const gazectl::NeckVector neck = q.head<3>();
  const gazectl::Vec3 target(-1.0, 0.3, 0.45);

  // The real-time part: noexcept, no heap allocation.
  const gazectl::GazeResult ik = gazectl::solve(head, target, &neck);
  gazectl::JointMatrix M = gazectl::JointMatrix::Zero();  // from your dynamics library
  M.diagonal() << 0.02, 0.015, 0.008, 2e-5, 1e-5;
  const gazectl::JointVector bias = gazectl::JointVector::Zero();  // C(q, qd) qd + G(q)
  const gazectl::SmcOutput u = gazectl::smc_law(law, q, qd, ik.q, M, bias, effort);

  std::printf("IK %s, q_des [rad] = %.4f %.4f %.4f %.4f %.4f\n", gazectl::status_name(ik.status), ik.q[0], ik.q[1],
              ik.q[2], ik.q[3], ik.q[4]);
  std::printf("tau [N m] = %.4g %.4g %.4g %.4g %.4g (saturated mask %u)\n", u.tau[0], u.tau[1], u.tau[2], u.tau[3],
              u.tau[4], static_cast<unsigned>(u.saturated));
  // The eyes (from the measured neck) are on target this tick; the torques point toward q_des.
  const bool toward = (u.tau.array() * (ik.q - q).array() >= 0.0).all();
  return (ik.status == gazectl::Status::Ok && ik.gaze_error < 1e-9 && u.valid && toward) ? 0 : 1;
}
