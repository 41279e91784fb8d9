"""A constant-velocity Kalman filter on the target (OpenCV's ``cv2.KalmanFilter``, in float64).

State x = (p, v): the target's position p [m] and velocity v [m/s] in the base frame.

* Model: p' = v, v' = w, w white acceleration of spectral density ``accel_psd`` [m^2/s^3] per
  axis. Over dt: F = [[I, dt I], [0, I]], Q = accel_psd [[dt^3/3 I, dt^2/2 I], [dt^2/2 I, dt I]].
* Measurement: z = p + n, n ~ N(0, R) with R given per measurement (the detection's point through
  the eye pose at the frame's exposure; R from the pixel noise and the depth's noise in the
  camera frame, turned into the base frame: see :func:`camera_covariance`).
* Timing: a detection exposed at t_c reaches the filter late (at t_c + latency). The filter
  predicts to t_c, updates there (detections arrive in exposure order), and :meth:`predict`
  gives the target's position at the *current* time t from the latest update: p + v (t - t_c).
* Start: p = the first measurement, v = 0, P = diag(R, sigma_v0^2 I).
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from .detector import import_cv2

__all__ = ["TargetKalman", "camera_covariance"]


def camera_covariance(R_base_cam: np.ndarray, depth: float, focal: float, pixel_sigma: float,
                      depth_sigma: float) -> np.ndarray:
    """The covariance [m^2] (3, 3), base frame, of a point seen at ``depth`` [m] by a camera of
    orientation ``R_base_cam`` and focal length ``focal`` [px]: lateral sigma depth * pixel_sigma /
    focal along the image axes, ``depth_sigma`` [m] along the optical axis."""
    lat = depth * pixel_sigma / focal
    D = np.diag([lat * lat, lat * lat, depth_sigma * depth_sigma])
    return R_base_cam @ D @ R_base_cam.T


class TargetKalman:
    """The constant-velocity filter (see the module).

    Args:
        accel_psd: the white acceleration's spectral density [m^2/s^3] per axis.
        initial_speed_sigma: sigma_v0 [m/s], the first velocity's standard deviation.
    """

    def __init__(self, accel_psd: float = 1.0, initial_speed_sigma: float = 0.5) -> None:
        for name, x in (("accel_psd", accel_psd), ("initial_speed_sigma", initial_speed_sigma)):
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not (math.isfinite(x) and x > 0):
                raise ValueError(f"{name} must be a positive finite number, got {x!r}")
        self._cv2 = import_cv2()
        self.accel_psd = float(accel_psd)
        self.initial_speed_sigma = float(initial_speed_sigma)
        self.t: Optional[float] = None  # the time of the state [s]; None before the first update
        self.updates = 0
        self._kf = self._cv2.KalmanFilter(6, 3, 0, self._cv2.CV_64F)
        self._kf.measurementMatrix = np.hstack([np.eye(3), np.zeros((3, 3))])

    @property
    def started(self) -> bool:
        return self.t is not None

    def reset(self) -> None:
        """Forget the target (the next update starts the filter again)."""
        self.t = None
        self.updates = 0

    def _propagate(self, t: float) -> None:
        dt = t - self.t
        if dt <= 0.0:
            return
        F = np.eye(6)
        F[:3, 3:] = dt * np.eye(3)
        q = self.accel_psd
        Q = np.zeros((6, 6))
        Q[:3, :3] = q * dt ** 3 / 3 * np.eye(3)
        Q[:3, 3:] = Q[3:, :3] = q * dt ** 2 / 2 * np.eye(3)
        Q[3:, 3:] = q * dt * np.eye(3)
        self._kf.transitionMatrix = F
        self._kf.processNoiseCov = Q
        self._kf.predict()
        self.t = t

    def update(self, t: float, z: np.ndarray, R: np.ndarray) -> None:
        """Take the measurement ``z`` [m] (3,) of covariance ``R`` [m^2] (3, 3) exposed at ``t`` [s]."""
        z = np.asarray(z, dtype=np.float64).reshape(3, 1)
        if not np.all(np.isfinite(z)) or not np.all(np.isfinite(R)):
            raise ValueError(f"measurement must be finite, got z = {z.ravel()}, R = {R}")
        kf = self._kf
        if self.t is None:
            kf.statePost = np.vstack([z, np.zeros((3, 1))])
            P = np.zeros((6, 6))
            P[:3, :3] = R
            P[3:, 3:] = self.initial_speed_sigma ** 2 * np.eye(3)
            kf.errorCovPost = P
            self.t = float(t)
            self.updates = 1
            return
        if t < self.t:  # an out-of-order frame: too old to use
            return
        self._propagate(float(t))
        kf.measurementNoiseCov = np.asarray(R, dtype=np.float64)
        kf.correct(z)
        self.updates += 1

    def predict(self, t: float) -> np.ndarray:
        """The target's position [m] at time ``t`` [s] (the current time): p + v (t - t_state)."""
        if self.t is None:
            raise RuntimeError("the filter has no measurement yet")
        x = self._kf.statePost.ravel()
        return x[:3] + x[3:] * (float(t) - self.t)

    @property
    def velocity(self) -> np.ndarray:
        """The estimated velocity [m/s]."""
        return self._kf.statePost.ravel()[3:].copy()
