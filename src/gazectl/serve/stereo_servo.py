"""IGazeControl's ``lookAtStereoPixels``: a streamed look at the point two pixels show, the
dominant eye's pixel giving the direction and a PID on the stereo disparity giving the depth.

Each call takes the target's pixel in each image (the same physical point, as the cameras saw it
now) and moves the gaze along the dominant eye's pixel ray to the point whose vergence is

    vergence_cmd = vergence_measured + kp e + ki sum(e) ts + kd (e - e_prev) / ts

where ``e`` [rad] is the vergence still missing: the left pixel's horizontal angle from the left
optical axis minus the right one's (both from each camera's intrinsics: atan((u - cx) / fx); a
point nearer than the fixation point is seen right of the left axis and left of the right one).
With ``kp`` = 1 one call would correct the whole error seen; the default (0.6, no I or D) leaves
room for the images being older than the posture, so the depth converges over a few calls of the
stream, as iKinGazeCtrl's approach asks ("to achieve the target it is thus required to provide the
visual feedback continuously"); the stream ends where both images have the target on their
principal points. The step per call is clamped to ``max_step`` [rad], the command to the vergence range
(0, pi), and a stream that pauses longer than ``reset_after`` x ``ts`` starts afresh (no stale
integral or derivative).

The options are iKinGazeCtrl's ``setStereoOptions`` (Kp, Ki, Kd, Ts, dominantEye) in SI units.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from dataclasses import dataclass
from typing import Any, Callable, Dict, Optional

__all__ = ["StereoOptions", "StereoPixelServo", "vergence_error"]

EYES = ("left", "right")


@dataclass(frozen=True)
class StereoOptions:
    """kp [1], ki [1/s], kd [s]: the PID on the vergence error [rad]; ts [s]: the stream's period
    (the cameras'); dominant_eye: the eye whose pixel gives the direction; max_step [rad]: the most
    one call changes the vergence; reset_after: a pause longer than this many ts restarts the PID."""

    kp: float = 0.6
    ki: float = 0.0
    kd: float = 0.0
    ts: float = 1.0 / 30.0
    dominant_eye: str = "left"
    max_step: float = math.radians(10.0)
    reset_after: float = 5.0

    def checked(self) -> "StereoOptions":
        for name, lo, unit in (("kp", 0.0, "[1]"), ("ki", 0.0, "[1/s]"), ("kd", 0.0, "[s]")):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= lo):
                raise ValueError(f"stereo option {name} must be a finite number >= 0 {unit}, got {v!r}")
        for name, unit in (("ts", "[s]"), ("max_step", "[rad]"), ("reset_after", "[periods]")):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"stereo option {name} must be a finite number > 0 {unit}, got {v!r}")
        if self.kp + self.ki * self.ts + self.kd / self.ts > 2.0:
            raise ValueError(f"stereo options kp + ki ts + kd / ts = {self.kp + self.ki * self.ts + self.kd / self.ts:.3g}"
                             " > 2: a step of the error would be over-corrected more than twice (unstable); lower the gains")
        if self.dominant_eye not in EYES:
            raise ValueError(f"stereo option dominant_eye must be 'left' or 'right', got {self.dominant_eye!r}")
        return self


class StereoPixelServo:
    """The PID's state between the calls of one stream (thread-safe: a front's callbacks may call
    it from several threads). ``clock``: seconds, monotonic."""

    def __init__(self, options: Optional[StereoOptions] = None, clock: Callable[[], float] = time.monotonic) -> None:
        self._options = (options or StereoOptions()).checked()
        self._clock = clock
        self._lock = threading.Lock()
        self._integral = 0.0
        self._prev: Optional[float] = None
        self._last: Optional[float] = None

    @property
    def options(self) -> StereoOptions:
        return self._options

    def set_options(self, **changes: Any) -> Dict[str, Any]:
        """Change some options (names of :class:`StereoOptions`); the PID restarts. Returns them all."""
        known = {f.name for f in dataclasses.fields(StereoOptions)}
        unknown = sorted(set(changes) - known)
        if unknown:
            raise KeyError(f"unknown stereo option(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}")
        new = dataclasses.replace(self._options, **changes).checked()
        with self._lock:
            self._options = new
            self._restart()
        return dataclasses.asdict(new)

    def _restart(self) -> None:
        self._integral, self._prev, self._last = 0.0, None, None

    def vergence_step(self, error: float) -> float:
        """The vergence change [rad] for this call's vergence error [rad] (the PID, clamped)."""
        if not math.isfinite(error):
            raise ValueError(f"the vergence error must be finite, got {error}")
        with self._lock:
            o = self._options
            now = self._clock()
            if self._last is None or now - self._last > o.reset_after * o.ts:
                self._restart()
            self._integral += error * o.ts
            d = 0.0 if self._prev is None else (error - self._prev) / o.ts
            self._prev, self._last = error, now
            step = o.kp * error + o.ki * self._integral + o.kd * d
            return max(-o.max_step, min(o.max_step, step))


def vergence_error(ul: float, ur: float, left: Any, right: Any) -> float:
    """The vergence the two pixels say is missing [rad]: the left pixel's horizontal angle from its
    optical axis minus the right one's (intrinsics ``left``, ``right`` with fx, cx)."""
    return math.atan((ul - left.cx) / left.fx) - math.atan((ur - right.cx) / right.fx)
