"""The visual loop: the per-tick hook of the one loop that closes gaze control on pixels.

:class:`VisualServo` is passed to :func:`gazectl.sim.simulate` as ``hook=``; the C++ loop calls
it in step 2 of every control tick (before the controller's update) with the loop's controller.
Per tick k at t_k:

1. **Exposure** (at each multiple of 1 / ``cameras.rate``, the first tick at or after it): the
   cameras render the scene at the plant's TRUE joints and the ball's true position; the detector
   finds the ball in each image; the frame is queued with the encoders' reading of that moment
   (the plant's measurement) and its exposure time t_c.
2. **Delivery** (the first tick at or after t_c + ``cameras.latency``): the detection becomes a
   point [m, base frame] through the eye pose of the frame's own encoder reading (so a head that
   moved since does not shift it): with two eyes that both see the ball, the mid-point of the two
   rays (:func:`~gazectl.vision.triangulate`); with one, the pixel's ray at the distance the
   ball's apparent size gives (``depth="size"``, the ball's radius known), or at a fixed depth.
3. **Command**, by ``predictor``:

   * ``"kalman"`` (default): the point updates a constant-velocity Kalman filter
     (:class:`~gazectl.vision.TargetKalman`) at t_c; every tick the controller looks at the
     filter's prediction of where the target is at t_k (``look_at_point``).
   * ``"none"``: at each delivery, ``look_at_point`` of the detection's point (where the target
     was at t_c).
   * ``"pixel"``: at each delivery, ``look_at_pixel(eye, u, v, depth)``: iCub's lookAtMonoPixel, the
     pixel read from the posture of *now* (exact with no latency, off by the head's motion in the
     meantime otherwise).

**Target lost.** No detection for ``lost_after`` [s] (by exposure time): ``target_lost`` — hold:
the controller keeps its last command (the predictor stops extrapolating). Lost for
``search_after`` [s] more (never seen: ``lost_after + search_after`` from the start; until then
the head holds its posture, having no command): ``search_started`` — the gaze visits the points of a square spiral around the
last-known direction (or straight ahead if never seen), ``search_step`` apart [rad], ``search_dwell``
[s] each, out to ``search_extent`` [rad], then holds; with ``search=False`` it holds and reports.
A detection again: ``target_found`` (the filter restarts). Never seen by the end:
``target_never_seen``. A frame with no image or a black frame is "not seen" and is reported
(``camera_no_image``, ``camera_black_frame``, once per outage). The events are :attr:`events`.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Any, Callable, Deque, Dict, List, Optional, Tuple, Union

import numpy as np

from ..control import GazeController
from .detector import BallDetector, Detection, triangulate
from .tracker import TargetKalman, camera_covariance

__all__ = ["ServoConfig", "VisualServo", "VisionEvent", "Frame"]

PREDICTORS = ("kalman", "none", "pixel")


@dataclass(frozen=True)
class ServoConfig:
    """How detections become commands (see the module).

    Attributes:
        predictor: ``"kalman"``, ``"none"`` or ``"pixel"``.
        depth: one eye: ``"size"`` (the distance from the ball's apparent size) or a depth [m]
            along the optical axis.
        stereo: two eyes: triangulate when both see the ball (else one eye as above).
        min_confidence: a detection below it counts as not seen.
        lost_after: no detection for this long means the target is lost [s].
        search: search for a lost (or never seen) target; False: hold and report.
        search_after: lost this long starts the search [s] (never seen: lost_after + search_after
            from the start).
        search_step: the spiral's step [rad] (about a field of view's half-width).
        search_extent: the spiral's largest offset from its centre [rad].
        search_dwell: time at each point of the spiral [s].
        search_distance: the distance of the points looked at while searching [m].
        pixel_sigma: the detector's noise [px] (the filter's R).
        depth_sigma: relative noise of the depth from size (one eye) [-].
        accel_psd: the filter's white acceleration [m^2/s^3].
        record: keep the frames with the detections drawn (for the video and contact sheet).
    """

    predictor: str = "kalman"
    depth: Union[str, float] = "size"
    stereo: bool = True
    min_confidence: float = 0.3
    lost_after: float = 0.25
    search: bool = True
    search_after: float = 0.75
    search_step: float = 0.35
    search_extent: float = 0.7
    search_dwell: float = 0.4
    search_distance: float = 1.0
    pixel_sigma: float = 0.5
    depth_sigma: float = 0.05
    accel_psd: float = 2.0
    record: bool = False

    def validate(self) -> None:
        """ValueError / TypeError naming the field and what is allowed."""
        if self.predictor not in PREDICTORS:
            raise ValueError(f"ServoConfig.predictor must be one of {list(PREDICTORS)}, got {self.predictor!r}")
        if isinstance(self.depth, str):
            if self.depth != "size":
                raise ValueError(f"ServoConfig.depth must be 'size' or a depth > 0 [m], got {self.depth!r}")
        elif isinstance(self.depth, bool) or not isinstance(self.depth, (int, float)) or not (
                math.isfinite(self.depth) and self.depth > 0):
            raise ValueError(f"ServoConfig.depth must be 'size' or a depth > 0 [m], got {self.depth!r}")
        for name in ("min_confidence", "lost_after", "search_after", "search_step", "search_extent", "search_dwell",
                     "search_distance", "pixel_sigma", "depth_sigma", "accel_psd"):
            x = getattr(self, name)
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) or x < 0:
                raise ValueError(f"ServoConfig.{name} must be a finite number >= 0, got {x!r}")
        for name in ("search_dwell", "search_distance", "pixel_sigma", "depth_sigma", "accel_psd", "search_step"):
            if getattr(self, name) <= 0:
                raise ValueError(f"ServoConfig.{name} must be > 0, got {getattr(self, name)!r}")
        if self.min_confidence > 1:
            raise ValueError(f"ServoConfig.min_confidence must lie within [0, 1], got {self.min_confidence!r}")


@dataclass(frozen=True)
class VisionEvent:
    """Something the visual loop reports: tick, time [s], kind, message."""

    tick: int
    t: float
    kind: str
    message: str


@dataclass
class Frame:
    """One exposure: its time t [s], tick, the detections per eye, the encoders' posture
    (controller coordinates [rad]), the ball's true image per eye (u, v [px], depth [m]: MuJoCo's
    camera pose and the intrinsics), the time it reached the controller, and, if recorded, the
    images with the detection drawn."""

    t: float
    tick: int
    detections: Dict[str, Detection]
    q_meas: np.ndarray
    truth: Dict[str, Tuple[float, float, float]]
    delivered: float = math.nan
    images: Dict[str, np.ndarray] = field(default_factory=dict)


def _spiral(n_max: int) -> List[Tuple[int, int]]:
    """The integer points of a square spiral from (0, 0): (0,0), (1,0), (1,1), (0,1), (-1,1), ..."""
    pts = [(0, 0)]
    x = y = 0
    step, d = 1, 0
    dirs = [(1, 0), (0, 1), (-1, 0), (0, -1)]
    while len(pts) < n_max:
        for _ in range(2):
            dx, dy = dirs[d % 4]
            for _ in range(step):
                x, y = x + dx, y + dy
                pts.append((x, y))
            d += 1
        step += 1
    return pts[:n_max]


class VisualServo:
    """The visual loop's hook (see the module): ``simulate(..., plant=plant, hook=servo)``.

    Args:
        cameras: the eye cameras (:class:`~gazectl.vision.EyeCameras`, or any object with
            ``eyes``, ``rate``, ``latency``, ``intrinsics(eye)``, ``render(q, target)`` -> {eye: image
            or None}, and ``project(eye, point)`` after a render).
        plant: the plant the loop runs (``truth()`` for the rendered pose, ``read()`` for the
            encoders at the exposure), e.g. :class:`gazectl.sim.mujoco_plant.MujocoPlant`.
        target: the ball's true position [m, base frame] at time t [s]: a function t -> (3,)
            (NaN or None: no ball in the scene).
        detector: the ball detector (default: one for ``cameras.scene.ball_rgb``).
        config: :class:`ServoConfig`.
        ball_radius: the ball's radius [m] (default ``cameras.scene.ball_radius``), for depth from size.
    """

    def __init__(self, cameras: Any, plant: Any, target: Callable[[float], Optional[np.ndarray]],
                 detector: Optional[BallDetector] = None, config: Optional[ServoConfig] = None,
                 ball_radius: Optional[float] = None) -> None:
        self.config = ServoConfig() if config is None else config
        if not isinstance(self.config, ServoConfig):
            raise TypeError(f"config must be a ServoConfig, got {type(self.config).__name__}")
        self.config.validate()
        for attr in ("truth", "read"):
            if not callable(getattr(plant, attr, None)):
                raise TypeError(f"plant must have truth() and read() (a Python plant such as MujocoPlant); "
                                f"{type(plant).__name__} has no {attr}()")
        if not callable(target):
            raise TypeError(f"target must be a function t [s] -> (3,) [m], got {type(target).__name__}")
        self.cameras, self.plant, self.target = cameras, plant, target
        scene = getattr(cameras, "scene", None)
        self.detector = detector or BallDetector(scene.ball_rgb if scene is not None else (0.9, 0.1, 0.1))
        self.ball_radius = float(ball_radius if ball_radius is not None else (scene.ball_radius if scene else 0.03))
        self.eyes: Tuple[str, ...] = tuple(cameras.eyes)
        self.kalman = TargetKalman(self.config.accel_psd)
        self.frames: List[Frame] = []
        self.events: List[VisionEvent] = []
        self._queue: Deque[Frame] = deque()
        self._next = 0  # the next exposure's index j (at j / rate)
        self._last_seen: Optional[float] = None  # exposure time of the last frame that saw the ball
        self._lost = False
        self._searching = False
        self._search_center: Optional[np.ndarray] = None
        self._search_start = 0.0
        self._last_point: Optional[np.ndarray] = None
        self._faults: Dict[str, bool] = {}
        self._spiral = _spiral(1 + (2 * int(self.config.search_extent / self.config.search_step) + 1) ** 2)
        self._spiral = [p for p in self._spiral
                        if max(abs(p[0]), abs(p[1])) * self.config.search_step <= self.config.search_extent + 1e-12]
        self._tick = 0
        self._t = 0.0
        self._ended = False

    # ---- the hook ----------------------------------------------------------------------------
    def __call__(self, k: int, t: float, ctl: GazeController) -> None:
        self._tick, self._t = k, t
        if k == 0:
            for e in self.eyes:
                ctl.set_intrinsics(e, self.cameras.intrinsics(e))
        eps = 1e-9
        if t + eps >= self._next / self.cameras.rate:
            self._expose(k, t, ctl)
            while self._next / self.cameras.rate <= t + eps:
                self._next += 1
        while self._queue and self._queue[0].t + self.cameras.latency <= t + eps:
            self._deliver(self._queue.popleft(), t, ctl)
        self._status(t, ctl)
        if self.config.predictor == "kalman" and self.kalman.started and not self._lost:
            ctl.look_at_point(self.kalman.predict(t))

    def _event(self, kind: str, message: str) -> None:
        self.events.append(VisionEvent(self._tick, self._t, kind, message))

    def _expose(self, k: int, t: float, ctl: GazeController) -> None:
        q_true, _ = self.plant.truth()
        q_meas, _ = self.plant.read()
        p = self.target(t)
        ball = None if p is None else np.asarray(p, dtype=np.float64)
        images = self.cameras.render(q_true, ball)
        dets: Dict[str, Detection] = {}
        truth: Dict[str, Tuple[float, float, float]] = {}
        for e in self.eyes:
            img = images.get(e) if isinstance(images, dict) else None
            d = self.detector.detect(img, self.cameras.intrinsics(e))
            kind = "camera_no_image" if img is None else ("camera_black_frame" if d.reason.startswith("black") else "")
            for fk in ("camera_no_image", "camera_black_frame"):
                key = f"{fk}:{e}"
                if fk == kind and not self._faults.get(key):
                    self._event(fk, f"{e} camera: {d.reason}; the frame counts as not seen")
                self._faults[key] = fk == kind
            dets[e] = d
            truth[e] = (self.cameras.project(e, ball) if ball is not None and np.all(np.isfinite(ball))
                        else (math.nan, math.nan, math.nan))
        fr = Frame(t=t, tick=k, detections=dets, q_meas=np.asarray(ctl.to_control(q_meas)), truth=truth)
        if self.config.record:
            for e in self.eyes:
                img = images.get(e) if isinstance(images, dict) else None
                if img is not None:
                    fr.images[e] = self.detector.draw(img, dets[e], e)
        self.frames.append(fr)
        self._queue.append(fr)

    @staticmethod
    def _ray(ctl: GazeController, eye: str, u: float, v: float, q: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """(the eye's centre [m], the ray of pixel (u, v) scaled to unit depth) at posture q."""
        o = ctl.pixel_point(eye, u, v, 0.0, q)
        return o, ctl.pixel_point(eye, u, v, 1.0, q) - o

    def _measure(self, fr: Frame, ctl: GazeController) -> Optional[Tuple[np.ndarray, np.ndarray, str]]:
        """(point [m], covariance [m^2], how) of a frame's detections, or None if nothing usable."""
        cfg = self.config
        seen = [e for e in self.eyes if fr.detections[e].seen and fr.detections[e].confidence >= cfg.min_confidence]
        if not seen:
            return None
        k = {e: self.cameras.intrinsics(e) for e in seen}
        if len(seen) == 2 and cfg.stereo:
            (o1, r1), (o2, r2) = (self._ray(ctl, e, fr.detections[e].u, fr.detections[e].v, fr.q_meas) for e in seen)
            tri = triangulate(o1, r1, o2, r2)
            if tri is not None:
                p, gap = tri
                z = float(np.linalg.norm(p - 0.5 * (o1 + o2)))
                if gap < 0.05 + 0.05 * z:
                    base = float(np.linalg.norm(o1 - o2))
                    f = k[seen[0]].fx
                    # depth noise of a stereo pair: z^2 sigma_px / (f b)
                    d_sig = z * z * cfg.pixel_sigma / (f * max(base, 1e-3))
                    R_cam = self._camera_rotation(ctl, seen[0], fr.q_meas)
                    return p, camera_covariance(R_cam, z, f, cfg.pixel_sigma, d_sig), "stereo"
        e = max(seen, key=lambda x: fr.detections[x].confidence)
        d = fr.detections[e]
        o, r = self._ray(ctl, e, d.u, d.v, fr.q_meas)
        if cfg.depth == "size":
            dist = d.distance(self.ball_radius)
            if not math.isfinite(dist):  # cut by the border: no size; the last estimate, else 1 m
                dist = float(np.linalg.norm(self._last_point - o)) if self._last_point is not None else 1.0
            depth = dist / float(np.linalg.norm(r))
            d_sig = cfg.depth_sigma * depth
        else:
            depth = float(cfg.depth)
            d_sig = 0.5 * depth
        p = o + depth * r
        R_cam = self._camera_rotation(ctl, e, fr.q_meas)
        return p, camera_covariance(R_cam, depth, k[e].fx, cfg.pixel_sigma, d_sig), e

    @staticmethod
    def _camera_rotation(ctl: GazeController, eye: str, q: np.ndarray) -> np.ndarray:
        """R_base_cam (3, 3) of ``eye`` at posture q: columns the image's x, y and the optical axis."""
        k = ctl.intrinsics(eye)
        o = ctl.pixel_point(eye, k.cx, k.cy, 0.0, q)
        z = ctl.pixel_point(eye, k.cx, k.cy, 1.0, q) - o
        x = (ctl.pixel_point(eye, k.cx + k.fx, k.cy, 1.0, q) - o) - z
        y = (ctl.pixel_point(eye, k.cx, k.cy + k.fy, 1.0, q) - o) - z
        return np.column_stack([x, y, z])

    def _deliver(self, fr: Frame, t: float, ctl: GazeController) -> None:
        fr.delivered = t
        m = self._measure(fr, ctl)
        if m is None:
            return
        p, R, how = m
        self._last_point = p
        if self._lost or self._last_seen is None:
            self._event("target_found", f"the ball seen ({how}) at {np.round(p, 3).tolist()} m after "
                        f"{'the start' if self._last_seen is None else f'{t - self._last_seen:.3f} s unseen'}")
            self.kalman.reset()
        self._last_seen = fr.t
        self._lost = self._searching = False
        cfg = self.config
        if cfg.predictor == "kalman":
            self.kalman.update(fr.t, p, R)
        elif cfg.predictor == "none":
            ctl.look_at_point(p)
        else:
            e = how if how in self.eyes else self.eyes[0]
            d = fr.detections[e]
            o, r = self._ray(ctl, e, d.u, d.v, fr.q_meas)
            depth = float((p - o) @ r / (r @ r))
            ctl.look_at_pixel(e, d.u, d.v, max(depth, 1e-3))

    def _status(self, t: float, ctl: GazeController) -> None:
        cfg = self.config
        since = self._last_seen if self._last_seen is not None else 0.0
        unseen = t - since
        if self._last_seen is not None and not self._lost and unseen > cfg.lost_after:
            self._lost = True
            self._event("target_lost", f"no detection for {unseen:.3f} s (> lost_after {cfg.lost_after:g} s): "
                        "holding the last command")
        lost = self._lost or self._last_seen is None
        if lost and cfg.search and not self._searching and unseen > (cfg.search_after if self._last_seen is not None
                                                                      else cfg.search_after + cfg.lost_after):
            self._searching = True
            self._search_start = t
            if self._last_point is not None:
                self._search_center = self._last_point - np.asarray(ctl.gaze_origin)
            else:
                self._search_center = np.asarray(ctl.gaze_frame)[:, 2]
            self._search_center = self._search_center / np.linalg.norm(self._search_center)
            self._event("search_started", f"searching: a square spiral of {len(self._spiral)} points "
                        f"{cfg.search_step:g} rad apart, {cfg.search_dwell:g} s each, around "
                        f"{np.round(self._search_center, 3).tolist()}")
        if self._searching:
            i = int((t - self._search_start) / cfg.search_dwell)
            if i < len(self._spiral):
                if (t - self._search_start) - i * cfg.search_dwell < 1e-9 + 1.0 / ctl.rate:
                    ctl.look_at_point(self._search_point(ctl, *self._spiral[i]))
            elif i == len(self._spiral) and (t - self._search_start) - i * cfg.search_dwell < 1e-9 + 1.0 / ctl.rate:
                self._event("search_ended", "the spiral ended without seeing the ball: holding")

    def _search_point(self, ctl: GazeController, a: int, b: int) -> np.ndarray:
        c = self._search_center
        R = np.asarray(ctl.gaze_frame)
        right, down = R[:, 0], R[:, 1]
        x = right - (right @ c) * c
        x /= np.linalg.norm(x)
        y = np.cross(c, x)
        if y @ down < 0:
            y = -y
        s = self.config.search_step
        d = c + math.tan(a * s) * x + math.tan(b * s) * y
        return np.asarray(ctl.gaze_origin) + self.config.search_distance * d / np.linalg.norm(d)

    def finish(self) -> List[VisionEvent]:
        """Called once after the run: reports a target never seen. Returns :attr:`events`."""
        if not self._ended:
            self._ended = True
            if self._last_seen is None:
                self._event("target_never_seen", f"no camera saw the ball in {len(self.frames)} frame(s): the head "
                            f"{'searched, then held' if self.config.search else 'held its posture'}")
        return self.events
