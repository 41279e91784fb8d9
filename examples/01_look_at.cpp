// Look at a point with the built-in iCub head: the algebraic gaze IK, then FK to check it.
#include <cstdio>

#include "gazectl/gazectl.hpp"

int main() {
  const gazectl::HeadModel head = gazectl::icub();          // right eye, iKin conventions
  const gazectl::Vec3 target(-1.0, 0.2, 0.5);                 // [m], iCub root frame (x back, z up)
  const gazectl::GazeResult r = gazectl::solve(head, target);  // noexcept, no allocation
  std::printf("status %s, q [rad] = %.6f %.6f %.6f %.6f %.6f\n", gazectl::status_name(r.status), r.q[0], r.q[1],
              r.q[2], r.q[3], r.q[4]);
  std::printf("gaze error %.3e rad, face error %.3e rad, side tilt %.3e rad\n", r.gaze_error, r.face_error, r.side_tilt);
  const gazectl::Frames f = gazectl::fk(head, r.q);
  const double miss = gazectl::angle_between(f.eye.R.col(2), target - f.eye.p);
  return (r.status == gazectl::Status::Ok && miss < 1e-9) ? 0 : 1;
}
