"""The ball detector: a colour threshold, the largest blob, its moments (OpenCV).

Pixel coordinates follow the pinhole model of :class:`gazectl.Intrinsics` (the continuous image
plane: the image spans [0, W] x [0, H], the pixel in row i, column j covers [j, j + 1) x [i, i + 1),
so its centre is (j + 0.5, i + 0.5); the principal point of a W x H camera is (W / 2, H / 2)).

:meth:`BallDetector.detect` takes an RGB image (H, W, 3) uint8 and gives a :class:`Detection`:

1. HSV threshold around the ball's hue (``hue_tolerance``, wrapping at red), with a minimum
   saturation and value (so grey backdrops, white highlights and black shadows are left out);
2. the largest 8-connected blob (``cv2.connectedComponentsWithStats``);
3. its area moments (``cv2.moments``): the centroid, and the covariance with Sheppard's
   correction (1/12 px^2 per axis for the pixel grid);
4. with the camera's intrinsics, the image of the ball's *centre*: a sphere images as an ellipse
   whose centre lies off the centre's projection (outward, by up to ~1 px near the border of a
   257 px focal length at 0.5 m for a 3 cm ball). The cone of rays tangent to the sphere is
   x^T Q x = 0 with Q = c c^T - cos^2(alpha) I (c: unit direction to the centre, alpha: the angular
   radius), so the ellipse from the moments, written as a conic in normalised coordinates, has one
   eigenvalue of its own sign: its eigenvector is c, and the eigenvalue ratio gives tan^2(alpha).
   A blob cut by the image border skips this step (its moments are not the ellipse's).

Confidence in [0, 1]: the blob's fill of its moment ellipse (1 for a whole disc or ellipse, less
for a ragged or merged blob), times a size factor (area / (4 min_area), at most 1), halved when
the blob touches the border. "Not seen" (``seen`` False, ``reason`` says why): no image, a black
frame, no pixel of the ball's colour, a blob smaller than ``min_area``, or a confidence below
``min_confidence``.
"""

from __future__ import annotations

import colorsys
import math
from dataclasses import dataclass
from typing import Any, Optional, Sequence, Tuple

import numpy as np

from ..control import Intrinsics

__all__ = ["BallDetector", "Detection", "triangulate", "import_cv2"]

_NAN = float("nan")


def import_cv2() -> Any:
    """OpenCV, or an ImportError that says how to install it."""
    try:
        import cv2
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("the detector needs OpenCV; install the extra with `pip install gazectl[vision]` "
                          "(opencv-python-headless)") from e
    return cv2


@dataclass(frozen=True)
class Detection:
    """One image's detection of the ball.

    Attributes:
        seen: the ball was found.
        u, v: the image of the ball's centre [px] (pinhole convention, see the module); NaN if not seen.
        centroid_u, centroid_v: the blob's area centroid [px] (before the sphere correction).
        radius: the blob's equivalent radius sqrt(area / pi) [px].
        tan_radius: tan of the ball's angular radius (from the ellipse; NaN without intrinsics or
            for a blob cut by the border): the distance to the centre is R / sin(atan(tan_radius)).
        area: the blob's area [px].
        confidence: in [0, 1] (see the module).
        truncated: the blob touches the image border.
        reason: why not seen ("" when seen).
    """

    seen: bool
    u: float = _NAN
    v: float = _NAN
    centroid_u: float = _NAN
    centroid_v: float = _NAN
    radius: float = _NAN
    tan_radius: float = _NAN
    area: int = 0
    confidence: float = 0.0
    truncated: bool = False
    reason: str = ""

    def distance(self, ball_radius: float) -> float:
        """The distance from the camera centre to the ball's centre [m] for a ball of
        ``ball_radius`` [m], from the apparent size (NaN if unknown)."""
        if not (self.seen and math.isfinite(self.tan_radius) and self.tan_radius > 0):
            return _NAN
        return ball_radius * math.sqrt(1.0 + 1.0 / self.tan_radius ** 2)  # R / sin(alpha)


def _not_seen(reason: str, **kw: Any) -> Detection:
    return Detection(seen=False, reason=reason, **kw)


def sphere_centre(mu: np.ndarray, cov: np.ndarray, k: Intrinsics) -> Optional[Tuple[float, float, float]]:
    """(u, v [px], tan alpha) of a sphere's centre from its image's moment ellipse (mean ``mu``
    [px], covariance ``cov`` [px^2]: the ellipse (p - mu)^T (4 cov)^-1 (p - mu) = 1), or None if
    the ellipse is not a sphere's image (degenerate or the wrong signature)."""
    try:
        A = np.linalg.inv(4.0 * cov)
    except np.linalg.LinAlgError:
        return None
    C_px = np.empty((3, 3))
    C_px[:2, :2] = A
    C_px[:2, 2] = C_px[2, :2] = -A @ mu
    C_px[2, 2] = mu @ A @ mu - 1.0
    K = np.array([[k.fx, 0.0, k.cx], [0.0, k.fy, k.cy], [0.0, 0.0, 1.0]])
    Q = -(K.T @ C_px @ K)  # > 0 inside the ellipse, in normalised homogeneous coordinates
    w, V = np.linalg.eigh(0.5 * (Q + Q.T))
    pos = w > 0
    if int(pos.sum()) != 1:
        return None
    i = int(np.flatnonzero(pos)[0])
    c = V[:, i]
    if c[2] < 0:
        c = -c
    if not c[2] > 1e-9:
        return None
    neg = -w[~pos].mean()
    return (float(k.fx * c[0] / c[2] + k.cx), float(k.fy * c[1] / c[2] + k.cy), math.sqrt(float(w[i] / neg)))


class BallDetector:
    """Finds a ball of one colour in RGB images (see the module).

    Args:
        rgb: the ball's colour, 3 numbers in [0, 1]; its hue is what is thresholded.
        hue_tolerance: half-width of the hue window [deg] (OpenCV's hue is in 2-degree units).
        min_saturation, min_value: lower bounds of the HSV threshold, in [0, 255].
        min_area: the smallest blob taken for the ball [px].
        min_confidence: below it the ball counts as not seen.
        black_level: a frame whose brightest value is below it is a black frame (no light, a
            dead camera) [0-255].
        sphere_correction: with intrinsics, give the image of the ball's centre (not the blob's
            centroid) and its angular size.
    """

    def __init__(self, rgb: Sequence[float] = (0.9, 0.1, 0.1), *, hue_tolerance: float = 20.0,
                 min_saturation: int = 90, min_value: int = 30, min_area: int = 5, min_confidence: float = 0.3,
                 black_level: int = 10, sphere_correction: bool = True) -> None:
        self._cv2 = import_cv2()
        try:
            c = np.asarray(rgb, dtype=np.float64)
        except (TypeError, ValueError):
            raise TypeError(f"rgb must be 3 numbers in [0, 1], got {rgb!r}") from None
        if c.shape != (3,) or not np.all(np.isfinite(c)) or np.any(c < 0) or np.any(c > 1):
            raise ValueError(f"rgb must be 3 numbers in [0, 1], got {rgb!r}")
        h, s, _ = colorsys.rgb_to_hsv(*c)
        if s < 0.4:
            raise ValueError(f"rgb {tuple(c)} has saturation {s:.2f}: a colour threshold needs a saturated colour (>= 0.4)")
        for name, val, lo, hi in (("hue_tolerance", hue_tolerance, 1.0, 90.0), ("min_saturation", min_saturation, 0, 255),
                                  ("min_value", min_value, 0, 255), ("min_area", min_area, 1, 1e9),
                                  ("min_confidence", min_confidence, 0.0, 1.0), ("black_level", black_level, 0, 255)):
            if isinstance(val, bool) or not isinstance(val, (int, float, np.integer, np.floating)):
                raise TypeError(f"{name} must be a number, got {type(val).__name__}")
            if not (lo <= val <= hi):
                raise ValueError(f"{name} must lie within [{lo}, {hi}], got {val}")
        self.rgb = tuple(float(x) for x in c)
        self.hue = 360.0 * h  # [deg]
        self.hue_tolerance = float(hue_tolerance)
        self.min_saturation = int(min_saturation)
        self.min_value = int(min_value)
        self.min_area = int(min_area)
        self.min_confidence = float(min_confidence)
        self.black_level = int(black_level)
        self.sphere_correction = bool(sphere_correction)
        h2, t2 = self.hue / 2.0, self.hue_tolerance / 2.0  # OpenCV: 0..179
        lo_h, hi_h = h2 - t2, h2 + t2
        rng = []
        if lo_h < 0:
            rng += [(lo_h + 180.0, 179.0), (0.0, hi_h)]
        elif hi_h > 179.0:
            rng += [(lo_h, 179.0), (0.0, hi_h - 180.0)]
        else:
            rng += [(lo_h, hi_h)]
        self._ranges = [(np.array([math.ceil(a), self.min_saturation, self.min_value], np.uint8),
                         np.array([math.floor(b), 255, 255], np.uint8)) for a, b in rng]

    def mask(self, image: np.ndarray) -> np.ndarray:
        """The thresholded mask (H, W) uint8 (255: the ball's colour) of a valid RGB image."""
        cv2 = self._cv2
        hsv = cv2.cvtColor(image, cv2.COLOR_RGB2HSV)
        m = cv2.inRange(hsv, *self._ranges[0])
        for lo, hi in self._ranges[1:]:
            m = cv2.bitwise_or(m, cv2.inRange(hsv, lo, hi))
        return m

    @staticmethod
    def check_image(image: Any) -> None:
        """TypeError / ValueError unless ``image`` is an RGB image (H, W, 3) uint8."""
        if not isinstance(image, np.ndarray):
            raise TypeError(f"image must be a numpy array (H, W, 3) of uint8 RGB, got {type(image).__name__}")
        if image.ndim != 3 or image.shape[2] != 3 or image.shape[0] < 1 or image.shape[1] < 1:
            raise ValueError(f"image must have shape (H, W, 3) (RGB), got {image.shape}")
        if image.dtype != np.uint8:
            raise ValueError(f"image must be uint8 (0-255), got {image.dtype}")

    def detect(self, image: Optional[np.ndarray], intrinsics: Optional[Intrinsics] = None) -> Detection:
        """The ball in ``image`` (RGB (H, W, 3) uint8; None: the camera gave no image).

        Args:
            image: the frame, or None.
            intrinsics: the camera's (for the image of the ball's centre and its angular size);
                None: the blob's centroid is the answer.
        Raises:
            TypeError, ValueError: ``image`` is not an (H, W, 3) uint8 array (None is allowed).
        """
        if image is None:
            return _not_seen("no image (the camera returned None)")
        self.check_image(image)
        peak = int(image.max())
        if peak < self.black_level:
            return _not_seen(f"black frame (brightest value {peak} < black_level {self.black_level}): no light or a "
                             f"dead camera")
        cv2 = self._cv2
        m = self.mask(image)
        n, labels, stats, _ = cv2.connectedComponentsWithStats(m, connectivity=8)
        if n <= 1:
            return _not_seen("no pixel of the ball's colour")
        i = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        area = int(stats[i, cv2.CC_STAT_AREA])
        x, y, w, h = (int(stats[i, j]) for j in (cv2.CC_STAT_LEFT, cv2.CC_STAT_TOP, cv2.CC_STAT_WIDTH,
                                                  cv2.CC_STAT_HEIGHT))
        H, W = m.shape
        truncated = x == 0 or y == 0 or x + w == W or y + h == H
        # the blob alone, in its bounding box (the moments' origin moved back below)
        blob = (labels[y:y + h, x:x + w] == i).astype(np.uint8)
        mo = cv2.moments(blob, binaryImage=True)
        cu = mo["m10"] / mo["m00"] + x + 0.5
        cv = mo["m01"] / mo["m00"] + y + 0.5
        radius = math.sqrt(area / math.pi)
        if area < self.min_area:
            return _not_seen(f"blob of {area} px < min_area {self.min_area}", centroid_u=cu, centroid_v=cv,
                             radius=radius, area=area, truncated=truncated)
        cov = np.array([[mo["mu20"], mo["mu11"]], [mo["mu11"], mo["mu02"]]]) / mo["m00"] - np.eye(2) / 12.0
        det = float(np.linalg.det(cov))
        fill = float(area / (4.0 * math.pi * math.sqrt(det))) if det > 0 else 0.0
        fill = min(fill, 1.0 / fill) if fill > 0 else 0.0  # 1 for an ellipse; less either way
        confidence = fill * min(1.0, area / (4.0 * self.min_area)) * (0.5 if truncated else 1.0)
        u, v, tan_r = cu, cv, _NAN
        if intrinsics is not None and self.sphere_correction and not truncated and det > 0:
            sc = sphere_centre(np.array([cu, cv]), cov, intrinsics)
            if sc is not None:
                u, v, tan_r = sc
        if confidence < self.min_confidence:
            return _not_seen(f"confidence {confidence:.2f} < min_confidence {self.min_confidence:.2f}", centroid_u=cu,
                             centroid_v=cv, radius=radius, area=area, confidence=confidence, truncated=truncated)
        return Detection(seen=True, u=u, v=v, centroid_u=cu, centroid_v=cv, radius=radius, tan_radius=tan_r, area=area,
                         confidence=confidence, truncated=truncated)

    def draw(self, image: np.ndarray, detection: Detection, label: str = "") -> np.ndarray:
        """A copy of ``image`` with the detection drawn: a circle of the blob's radius at the
        ball's centre and a cross, or "not seen" and the reason."""
        cv2 = self._cv2
        out = np.ascontiguousarray(image.copy())
        H, W = out.shape[:2]
        scale = max(0.3, H / 480.0)
        if detection.seen:
            c = (int(round(detection.u - 0.5)), int(round(detection.v - 0.5)))
            cv2.circle(out, c, max(2, int(round(detection.radius))), (0, 255, 0), 1, cv2.LINE_AA)
            cv2.drawMarker(out, c, (0, 255, 0), cv2.MARKER_CROSS, 8, 1)
            text = f"{label} ({detection.u:.1f}, {detection.v:.1f}) c={detection.confidence:.2f}"
        else:
            text = f"{label} not seen"
        cv2.drawMarker(out, (W // 2, H // 2), (255, 255, 255), cv2.MARKER_TILTED_CROSS, 6, 1)
        cv2.putText(out, text.strip(), (3, H - 4), cv2.FONT_HERSHEY_SIMPLEX, scale, (255, 255, 0), 1, cv2.LINE_AA)
        return out


def triangulate(o1: np.ndarray, d1: np.ndarray, o2: np.ndarray, d2: np.ndarray) -> Optional[Tuple[np.ndarray, float]]:
    """The point nearest two rays o + s d (s > 0): the mid-point of their closest points, and the
    rays' distance there [m]; None if they are parallel or meet behind either origin."""
    d1 = np.asarray(d1, float) / np.linalg.norm(d1)
    d2 = np.asarray(d2, float) / np.linalg.norm(d2)
    w = np.asarray(o1, float) - np.asarray(o2, float)
    b = float(d1 @ d2)
    den = 1.0 - b * b
    if den < 1e-12:
        return None
    dd, e = float(d1 @ w), float(d2 @ w)
    s1 = (b * e - dd) / den
    s2 = (e - b * dd) / den
    if s1 <= 0 or s2 <= 0:
        return None
    p1, p2 = o1 + s1 * d1, o2 + s2 * d2
    return 0.5 * (p1 + p2), float(np.linalg.norm(p1 - p2))
