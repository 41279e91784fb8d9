"""Look at a point with the built-in iCub head: the algebraic gaze IK, then FK to check it."""

import numpy as np

import gazectl

head = gazectl.icub()  # right eye, iKin conventions
target = np.array([-1.0, 0.2, 0.5])  # [m], iCub root frame (x back, y right, z up)
r = head.solve(target)
print(f"status {r.status.label}, q [rad] = {np.round(r.q, 6)}")
print(f"gaze error {r.gaze_error:.3e} rad, face error {r.face_error:.3e} rad, side tilt {r.side_tilt:.3e} rad")
origin, direction = head.gaze_ray(r.q)
miss = np.arccos(np.clip(direction @ (target - origin) / np.linalg.norm(target - origin), -1, 1))
assert r.status is gazectl.Status.OK and miss < 1e-7
