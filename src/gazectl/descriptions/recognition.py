"""What a robot file's loader recognised: the geometric conditions the algebraic IK relies on,
measured on the file (:class:`Condition`), the joints and frames chosen (:class:`Recognition`), and the
loaded head with them (:class:`LoadedHead`). Tolerances: :data:`GEOMETRIC_TOLERANCE` [m] and [rad], the
C++ core's ``gazectl::kGeomTol`` (the value its finalize checks the same conditions with)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Dict, Tuple


#: The geometric tolerance of the closed forms [m] and [rad], stated once for the loaders and the
#: C++ core (``gazectl::kGeomTol`` in types.hpp; the tests check they agree): how far a structural
#: condition (axes that meet or are perpendicular, the camera at the eye centre, both eyes alike, a
#: face with no side tilt) may be off and still be solved exactly. A published file's rounding
#: (1e-12 and below) is well within it.
GEOMETRIC_TOLERANCE = 1e-9
_EXACT_M = GEOMETRIC_TOLERANCE
_EXACT_RAD = GEOMETRIC_TOLERANCE


def _amount(v: float) -> str:
    """A measured amount in a message, 4 significant digits: 0.0573, 3.2e-6, 1e-9, 1.569."""
    out = f"{v:.4g}"
    return out.replace("e-0", "e-").replace("e+0", "e+")

# Joint-name patterns common in robot descriptions, full match, case-insensitive, in priority order.
_NECK3 = {
    "neck_pitch": (r"neck_?pitch(_joint)?", r"neck_?tilt(_joint)?", r"neck_?1(_joint)?"),
    "neck_roll": (r"neck_?roll(_joint)?", r"neck_?swing(_joint)?", r"neck_?2(_joint)?"),
    "neck_yaw": (r"neck_?yaw(_joint)?", r"neck_?pan(_joint)?", r"neck_?3(_joint)?"),
}
_PAN_TILT = {
    "pan": (r"head_?pan(_joint)?", r"head_?1(_joint)?", r"head_?yaw(_joint)?", r"neck_?yaw(_joint)?",
            r"neck_?pan(_joint)?", r"pan(_joint)?"),
    "tilt": (r"head_?tilt(_joint)?", r"head_?2(_joint)?", r"head_?pitch(_joint)?", r"neck_?pitch(_joint)?",
             r"neck_?tilt(_joint)?", r"tilt(_joint)?"),
}
_EYE_TILT = (r"eyes?_?tilt(_joint)?", r"eyes?_?pitch(_joint)?")
_EYE_PAN = {
    "right": (r"r(ight)?_?eye(_?pan|_?yaw|_?version)?(_joint)?", r"eye_?r(ight)?(_?pan)?(_joint)?",
              r"eyes?_?(pan|yaw)_?r(ight)?(_joint)?"),  # the last: gazectl's own stereo export (eye_pan_right)
    "left": (r"l(eft)?_?eye(_?pan|_?yaw|_?version)?(_joint)?", r"eye_?l(eft)?(_?pan)?(_joint)?",
             r"eyes?_?(pan|yaw)_?l(eft)?(_joint)?"),
}
#: One eye's pan without a side (gazectl's own export of a one-eye head names it ``eye_pan``).
_EYE_PAN_ONE = (r"eyes?_?(pan|yaw|version)(_joint)?",)
_FACE_FRAME = r"head_?cent(er|re)(_frame)?"


@dataclass(frozen=True)
class Condition:
    """One geometric condition of the closed form, measured on a loaded model.

    Attributes:
        name: what must hold (e.g. "neck roll and yaw axes intersect").
        value: the measured deviation, in ``unit`` (0 when it holds exactly).
        unit: ``"mm"`` or ``"deg"``.
        tolerance: the largest deviation accepted, in ``unit``.
        holds: value <= tolerance.
        note: how a deviation within the tolerance is handled (or "" when it must be exact).
        elements: the file's joints and frames it is measured on (names as in the file).
    """

    name: str
    value: float
    unit: str
    tolerance: float
    holds: bool
    note: str = ""
    elements: Tuple[str, ...] = ()

    def where(self) -> str:
        """The condition's name with the file's elements: "eye: tilt and pan axes intersect ('eyes_tilt', 'r_eye')"."""
        return f"{self.name} ({', '.join(repr(e) for e in self.elements)})" if self.elements else self.name

    def amount(self) -> str:
        """The measured deviation and the allowed one, in the condition's unit and in SI (m, rad)."""
        si, k = ("rad", math.pi / 180.0) if self.unit == "deg" else ("m", 1e-3) if self.unit == "mm" else (self.unit, 1.0)
        if self.tolerance == 0.0:
            return f"{_amount(self.value)} {self.unit}; must not be 0 (the axes must not be parallel)"
        return (f"off by {_amount(self.value)} {self.unit} = {_amount(self.value * k)} {si}; allowed "
                f"{_amount(self.tolerance * k)} {si}")

    def describe(self) -> str:
        mark = "ok" if self.holds else "VIOLATED"
        if math.isinf(self.tolerance):
            bound = "any value is handled"
        elif self.tolerance == 0.0:
            bound = "must not be 0"
        else:
            bound = f"tolerance {self.tolerance:.3g} {self.unit}"
        on = f", on {', '.join(repr(e) for e in self.elements)}" if self.elements else ""
        return f"{self.name}: {self.value:.3g} {self.unit} ({bound}{on}) {mark}"


@dataclass(frozen=True)
class Recognition:
    """What :func:`load_urdf` / :func:`load_mjcf` recognised in a file.

    Attributes:
        source: the file.
        kind: ``"pan_tilt"``, ``"head"`` (3-joint neck, one eye) or ``"stereo"`` (two eyes).
        base: the base link (body) poses are expressed in.
        neck_joints: the neck joints, in gazectl's order (pan, tilt / pitch, roll, yaw).
        eye_joints: eye tilt, then the eye pan joint(s) (right, left), or empty.
        camera_frames: the camera frame of each eye (or the pan-tilt camera).
        optical_axes: each camera's optical axis in its frame and why it was chosen.
        held: every other joint and the angle it is held at [rad or m].
        conditions: the geometric conditions measured.
        notes: anything else worth knowing (placeholder limits, a constructed face frame, a base
            chosen after held joints, a root free joint read as the moving base, ...).
        camera_candidates: per camera, the frames that could be it, best first, each with why
            (``"name: reason"``); the first won.
    """

    source: str
    kind: str
    base: str
    neck_joints: Tuple[str, ...]
    eye_joints: Tuple[str, ...]
    camera_frames: Tuple[str, ...]
    optical_axes: Tuple[str, ...]
    held: Dict[str, float]
    conditions: Tuple[Condition, ...]
    notes: Tuple[str, ...]
    camera_candidates: Tuple[Tuple[str, ...], ...] = ()

    def describe(self) -> str:
        lines = [
            f"source: {self.source}",
            f"structure: {self.kind}",
            f"base: {self.base}",
            f"neck joints: {', '.join(self.neck_joints)}",
            f"eye joints: {', '.join(self.eye_joints) if self.eye_joints else '(none)'}",
            f"camera frames: {', '.join(self.camera_frames)}",
            f"optical axes: {'; '.join(self.optical_axes)}",
        ]
        for cam, cands in zip(self.camera_frames, self.camera_candidates):
            if cands:
                lines.append(f"camera candidates for {cam} (best first; the first won):")
                lines += [f"  {k + 1}. {c}" for k, c in enumerate(cands)]
        lines += [
            f"held joints: {len(self.held)} (at {self._held_summary()})",
            "conditions of the closed form:",
        ]
        lines += [f"  - {c.describe()}" + (f" [{c.note}]" if c.note else "") for c in self.conditions]
        lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines)

    def _held_summary(self) -> str:
        nonzero = {k: v for k, v in self.held.items() if v != 0.0}
        if not nonzero:
            return "0"
        return "0, except " + ", ".join(f"{k} = {v:.6g}" for k, v in nonzero.items())


@dataclass(frozen=True)
class LoadedHead:
    """A head read from a robot description: ``head`` (a :class:`gazectl.PanTiltHead`,
    :class:`gazectl.HeadModel` or :class:`gazectl.StereoHead`) and what was recognised."""

    head: Any
    recognition: Recognition

