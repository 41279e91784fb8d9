"""One tick of a robot's gaze loop, then the same loop simulated: Neck_IK from the target, Eye_IK
from the measured neck, the sliding-mode law with the dynamics from Pinocchio."""

import numpy as np

import gazectl
from gazectl.dynamics import Dynamics
from gazectl.control import ControllerConfig, smc_law
from gazectl.sim import SimConfig, simulate

head = gazectl.icub()
q = np.array([0.05, 0.0, -0.10, 0.02, 0.01])  # measured [rad]
qd = np.zeros(5)  # [rad/s]
target = np.array([-1.0, 0.3, 0.45])  # [m], iCub root frame

ik = head.solve(target, neck=q[:3])  # Eye_IK from the measured neck
dyn = Dynamics(head)  # Pinocchio, built from the same model
tau, S, saturated = smc_law(ControllerConfig.paper(), q, qd, ik.q, dyn.mass_matrix(q), dyn.bias(q, qd),
                            head.effort_limit)
print(f"IK {ik.status.label}, q_des [deg] {np.degrees(ik.q).round(2)}, tau [N m] {tau.round(4)}")

# The closed loop for 1.5 s at 1 kHz on the tuned profile.
res = simulate(head, target, ControllerConfig.tuned(), SimConfig(duration=1.5, q0=q))
print(f"gaze error after 1.5 s: {np.degrees(res.gaze_error[-1]):.2e} deg; {res.real_time_factor:.0f}x real time")
assert ik.status is gazectl.Status.OK and res.gaze_error[-1] < np.radians(0.01)
