"""Shared helpers of the Python tests: seeded targets and an FK-based residual check."""

from __future__ import annotations

import numpy as np

import gazectl


def random_targets(model: gazectl.HeadModel, n: int, seed: int, r=(0.1, 3.0), az_deg=80.0, el_deg=60.0) -> np.ndarray:
    """n targets in front of the head centre (zero pose): distance r [m], azimuth and elevation
    uniform within +-az_deg, +-el_deg around the face direction."""
    rng = np.random.default_rng(seed)
    T = model.fk(np.zeros(5))["head_center"]
    fwd, lat, up = T[:3, 2], T[:3, 0], model.up
    d = rng.uniform(*r, size=n)
    a = np.radians(rng.uniform(-az_deg, az_deg, size=n))
    e = np.radians(rng.uniform(-el_deg, el_deg, size=n))
    dirs = (np.cos(e) * np.cos(a))[:, None] * fwd + (np.cos(e) * np.sin(a))[:, None] * lat + np.sin(e)[:, None] * up
    return T[:3, 3] + d[:, None] * dirs


def gaze_shift_targets(model: gazectl.HeadModel, n: int, seed: int, lo_deg: float, hi_deg: float,
                       r=(1.0, 2.0), el_scale: float = 0.6) -> list:
    """n targets a gaze shift of lo..hi deg away from the eye's zero-pose optical axis, in random
    directions (the vertical part scaled by el_scale: the eyes' tilt range is the smaller), at a
    distance uniform in r [m] from the eye."""
    rng = np.random.default_rng(seed)
    f = model.fk(np.zeros(5))["eye"]
    eye, fwd = f[:3, 3], f[:3, 2]
    lat = np.cross(model.up, fwd)
    lat /= np.linalg.norm(lat)
    up = np.cross(fwd, lat)
    out = []
    for _ in range(n):
        amp, ang = np.radians(rng.uniform(lo_deg, hi_deg)), rng.uniform(0, 2 * np.pi)
        d = np.cos(amp) * fwd + np.sin(amp) * (np.cos(ang) * lat + el_scale * np.sin(ang) * up)
        out.append(eye + rng.uniform(*r) * d / np.linalg.norm(d))
    return out


def angle(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.arctan2(np.linalg.norm(np.cross(a, b)), np.dot(a, b)))


def fk_errors(model: gazectl.HeadModel, q: np.ndarray, t: np.ndarray):
    """(gaze error, face error, |side tilt|) [rad] of q for target t, through FK."""
    f = model.fk(q)
    eye, hc = f["eye"], f["head_center"]
    return (
        angle(eye[:3, 2], t - eye[:3, 3]),
        angle(hc[:3, 2], t - hc[:3, 3]),
        abs(float(np.arcsin(np.clip(hc[:3, 0] @ model.up, -1, 1)))),
    )


def seg_dist(P: np.ndarray, V: np.ndarray) -> np.ndarray:
    """Distance of each point P (n, 2) to the polyline V (m, 2), brute force over the segments."""
    A, B = V[:-1], V[1:]
    AB = B - A
    L2 = np.einsum("ij,ij->i", AB, AB)
    AP = P[:, None, :] - A[None, :, :]
    u = np.clip(np.einsum("nmj,mj->nm", AP, AB) / np.where(L2 > 0, L2, 1.0), 0.0, 1.0)
    D = AP - u[..., None] * AB[None]
    return np.sqrt(np.min(np.einsum("nmj,nmj->nm", D, D), axis=1))


def front_targets(centre: np.ndarray, forward: np.ndarray, up: np.ndarray, n: int, seed: int,
                  az_deg: float = 50.0, el_deg: float = 30.0) -> np.ndarray:
    """n seeded targets 0.5-3 m ahead of ``centre``: azimuth within +-az_deg, elevation within +-el_deg
    about ``forward`` (``up`` the vertical)."""
    rng = np.random.default_rng(seed)
    f = forward / np.linalg.norm(forward)
    left = np.cross(up, f)
    left /= np.linalg.norm(left)
    u = np.cross(f, left)
    az, el = np.radians(rng.uniform(-az_deg, az_deg, n)), np.radians(rng.uniform(-el_deg, el_deg, n))
    d = (np.cos(el) * np.cos(az))[:, None] * f + (np.cos(el) * np.sin(az))[:, None] * left + np.sin(el)[:, None] * u
    return centre + rng.uniform(0.5, 3.0, n)[:, None] * d


def targets_ahead(head, n: int, seed: int) -> np.ndarray:
    """n seeded targets 0.5-3 m ahead of a pan-tilt head's camera at zero, within +-40 deg azimuth and
    +-25 deg elevation about its optical axis (the base's +z up)."""
    o, d = head.gaze_ray(np.zeros(2))
    return front_targets(o, d, np.array([0.0, 0.0, 1.0]), n, seed, 40.0, 25.0)
