"""A head config: a robot file (URDF or MJCF) with the choices that make it a head, in an editable
TOML file (``gazectl adopt`` writes one; ``--model head.toml`` reads it everywhere).

The file::

    [robot]
    file = "../robots/pr2.urdf"      # the robot file, relative to this config
    eye = "right"                    # heads with two eyes: the eye the one-eye commands use
    base_link = "base_footprint"     # the loaders' arguments (see gazectl.load_urdf)
    neck_joints = ["head_pan_joint", "head_tilt_joint"]
    eye_joints = []
    camera_frames = ["high_def_optical_frame"]
    optical_axis = "+z"

    [fixed_joints]                   # joints held [rad or m] (every other joint is held at 0)
    torso_lift_joint = 0.0

    [limits.head_pan_joint]          # overrides of the file's limits, by the file's joint name
    lower = -1.5                     # [rad]; also upper [rad], velocity [rad/s], effort [N m]

    [controller]
    profile = "servo"                # paper | tuned | minjerk | servo
    [controller.gains]               # ControllerConfig fields, e.g. neck_lambda = 3.5

A config is told apart from a DH model's TOML by its ``[robot]`` table with a ``file`` key.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Tuple

from .recognition import LoadedHead

__all__ = ["RobotConfig", "is_robot_config", "read_robot_config", "config_from_loaded", "config_profile", "config_gains", "LIMIT_KEYS"]

#: The limit overrides a joint takes: the config's key -> the file tree's attribute (units: rad or
#: m for lower/upper, rad/s or m/s for velocity, N m or N for effort).
LIMIT_KEYS: Dict[str, str] = {"lower": "lower", "upper": "upper", "velocity": "velocity", "effort": "effort"}
_ROBOT_KEYS = ("file", "eye", "base_link", "neck_joints", "eye_joints", "camera_frames", "optical_axis",
               "max_optical_skew", "head_radius", "face_frame")
_PROFILES = ("paper", "tuned", "minjerk", "servo")


def _toml(path: Path) -> Dict[str, Any]:
    try:
        import tomllib  # type: ignore[import-not-found]
    except ModuleNotFoundError:  # Python < 3.11
        import tomli as tomllib  # type: ignore[no-redef]
    try:
        return tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as e:
        raise ValueError(f"{path}: cannot read the head config: {e}") from None
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{path}: not a valid TOML file: {e}") from None


def is_robot_config(spec: Any) -> bool:
    """True for an existing .toml file with a ``[robot]`` table naming a ``file`` (a head config,
    not a DH model)."""
    if not isinstance(spec, (str, Path)) or Path(spec).suffix.lower() != ".toml" or not Path(spec).is_file():
        return False
    try:
        doc = _toml(Path(spec))
    except ValueError:
        return False
    return isinstance(doc.get("robot"), dict) and "file" in doc["robot"]


@dataclass
class RobotConfig:
    """A head config (see the module docstring). ``file`` is absolute or relative to ``where``
    (the config's folder); ``robot`` holds the loader's keyword arguments."""

    file: str
    where: Path = Path(".")
    eye: str = "right"
    robot: Dict[str, Any] = field(default_factory=dict)
    fixed_joints: Dict[str, float] = field(default_factory=dict)
    limits: Dict[str, Dict[str, float]] = field(default_factory=dict)
    profile: str = "servo"
    gains: Dict[str, Any] = field(default_factory=dict)

    @property
    def path(self) -> Path:
        """The robot file (``gazectl.descriptions.read.load_robot_config`` reads the head from it)."""
        p = Path(self.file)
        return p if p.is_absolute() else self.where / p

    def apply_limits(self, tree: Any) -> None:
        """The limit overrides written into a file's tree (:class:`gazectl.descriptions.tree._Tree`),
        checked: a known joint, known keys, finite numbers, velocity and effort > 0, lower < upper."""
        for name, lim in self.limits.items():
            if name not in tree.joints:
                raise ValueError(f"[limits.{name}]: the file has no joint {name!r}; its joints: {sorted(tree.joints)}")
            j = tree.joints[name]
            for key, value in lim.items():
                if key not in LIMIT_KEYS:
                    raise ValueError(f"[limits.{name}] {key}: unknown; a joint takes {list(LIMIT_KEYS)}")
                if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                    raise ValueError(f"[limits.{name}] {key} must be a finite number, got {value!r}")
                if key in ("velocity", "effort") and value <= 0:
                    raise ValueError(f"[limits.{name}] {key} must be > 0, got {value!r}")
                setattr(j, LIMIT_KEYS[key], float(value))
            if j.lower >= j.upper:
                raise ValueError(f"[limits.{name}]: lower ({j.lower:g}) must be below upper ({j.upper:g})")

    def loader_args(self) -> Dict[str, Any]:
        """The keyword arguments of the loaders' common path (``base_link``, ``neck_joints``, ...,
        ``fixed_joints``, ``eye``); an empty joint list means: recognised by name."""
        kw = dict(self.robot)
        for k in ("neck_joints", "eye_joints", "camera_frames"):
            if k in kw and not kw[k]:
                kw[k] = None
        kw["fixed_joints"] = dict(self.fixed_joints) or None
        kw["eye"] = self.eye
        return kw

    # ---- the TOML file ---------------------------------------------------------------------------
    def to_toml(self, comments: Optional[Mapping[str, str]] = None) -> str:
        """The config as TOML; ``comments`` maps a joint name to a commented-out limits line
        suggestion (e.g. a placeholder limit the file lacks)."""
        lines = ["# gazectl head config (edit freely; `gazectl ik|simulate|info --model THIS_FILE`)",
                 "[robot]", f"file = {_value(self.file)}  # relative to this file", f"eye = {_value(self.eye)}"]
        for k in _ROBOT_KEYS[2:]:
            if k in self.robot and self.robot[k] is not None:
                lines.append(f"{k} = {_value(self.robot[k])}")
        lines += ["", "# joints held at an angle [rad] (or position [m]); every joint not named here or above is held at 0",
                  "[fixed_joints]"]
        lines += [f"{_key(k)} = {_value(v)}" for k, v in self.fixed_joints.items()]
        lines += ["", "# limit overrides by the file's joint name: lower, upper [rad], velocity [rad/s], effort [N m]"]
        for name, lim in self.limits.items():
            lines += [f"[limits.{_key(name)}]"] + [f"{k} = {_value(v)}" for k, v in lim.items()]
        for name, text in (comments or {}).items():
            if name not in self.limits:
                lines += [f"# [limits.{_key(name)}]  # {text}"]
        lines += ["", "[controller]", f"profile = {_value(self.profile)}  # paper | tuned | minjerk | servo",
                  "# controller field overrides (ControllerConfig), e.g. neck_lambda = 3.5", "[controller.gains]"]
        lines += [f"{_key(k)} = {_value(v)}" for k, v in self.gains.items()]
        return "\n".join(lines) + "\n"

    def write(self, path: Path, comments: Optional[Mapping[str, str]] = None) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(self.to_toml(comments))
        return path


def relative_file(robot_file: Path, config_dir: Path) -> str:
    """The robot file's path as the config writes it: relative to the config's folder (posix)."""
    rel = os.path.relpath(Path(robot_file).resolve(), Path(config_dir).resolve())
    return Path(rel).as_posix()


def read_robot_config(path: Any) -> RobotConfig:
    """The config in ``path``, checked: the tables and keys known, the values typed."""
    p = Path(path)
    doc = _toml(p)
    where = f"{p}"
    unknown = sorted(set(doc) - {"robot", "fixed_joints", "limits", "controller"})
    if unknown:
        raise ValueError(f"{where}: unknown tables {unknown}; a head config has [robot], [fixed_joints], [limits.JOINT], "
                         f"[controller]")
    robot = doc.get("robot")
    if not isinstance(robot, dict) or not isinstance(robot.get("file"), str):
        raise ValueError(f"{where}: a head config needs [robot] file = \"ROBOT.urdf|.xml\"")
    bad = sorted(set(robot) - set(_ROBOT_KEYS))
    if bad:
        raise ValueError(f"{where}: [robot] keys {bad} unknown; allowed: {list(_ROBOT_KEYS)}")
    fixed = doc.get("fixed_joints", {})
    for k, v in fixed.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ValueError(f"{where}: [fixed_joints] {k} must be a number [rad or m], got {v!r}")
    limits = doc.get("limits", {})
    if not isinstance(limits, dict) or not all(isinstance(v, dict) for v in limits.values()):
        raise ValueError(f"{where}: [limits] takes one table per joint: [limits.JOINT] lower = ..., upper = ...")
    ctl = doc.get("controller", {})
    profile = ctl.get("profile", "servo")
    if profile not in _PROFILES:
        raise ValueError(f"{where}: [controller] profile must be one of {list(_PROFILES)}, got {profile!r}")
    bad = sorted(set(ctl) - {"profile", "gains"})
    if bad:
        raise ValueError(f"{where}: [controller] keys {bad} unknown; allowed: profile, and a [controller.gains] table")
    eye = robot.get("eye", "right")
    if eye not in ("right", "left"):
        raise ValueError(f"{where}: [robot] eye must be 'right' or 'left', got {eye!r}")
    return RobotConfig(file=robot["file"], where=p.parent, eye=eye,
                       robot={k: v for k, v in robot.items() if k not in ("file", "eye")},
                       fixed_joints={k: float(v) for k, v in fixed.items()},
                       limits={k: dict(v) for k, v in limits.items()}, profile=profile, gains=dict(ctl.get("gains", {})))


def config_profile(spec: Any) -> Optional[str]:
    """The controller profile of a head config (None: ``spec`` is not one)."""
    return read_robot_config(spec).profile if is_robot_config(spec) else None


def config_gains(spec: Any) -> Dict[str, str]:
    """The controller field overrides of a head config, as text (the command line's ``--gains``
    form; typed by the controller's fields); {} if ``spec`` is not one."""
    if not is_robot_config(spec):
        return {}
    return {k: (str(v).lower() if isinstance(v, bool) else str(v)) for k, v in read_robot_config(spec).gains.items()}


_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(k: str) -> str:
    return k if _BARE.match(k) else _value(k)


def _value(v: Any) -> str:
    """One TOML value: a string, a boolean, a number (round-tripping float repr), a list of them."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if hasattr(v, "tolist"):
        return _value(v.tolist())
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def config_from_loaded(loaded: LoadedHead, robot_file: Path, out_dir: Path, eye: str = "right",
                       profile: str = "servo") -> RobotConfig:
    """The config that gives ``loaded`` again: the recognised joints, camera, optical axis, base
    and held joints written out (so a later change of the loaders' defaults does not move it)."""
    r = loaded.recognition
    robot: Dict[str, Any] = {"base_link": r.base, "neck_joints": list(r.neck_joints),
                             "eye_joints": list(r.eye_joints), "camera_frames": list(r.camera_frames)}
    axes: List[str] = []
    for text in r.optical_axes:
        m = re.match(r"^.*?: ([+-][xyz])\b", text)
        if not m:
            axes = []
            break
        axes.append(m.group(1))
    if axes:
        robot["optical_axis"] = axes[0] if len(set(axes)) == 1 else axes
    if r.kind == "pan_tilt":
        skew = getattr(getattr(loaded.head, "conditions", None), "optical_skew", None)
        if isinstance(skew, float) and skew > 1e-9:
            robot["max_optical_skew"] = float(skew) * 1.01
    return RobotConfig(file=relative_file(robot_file, out_dir), where=Path(out_dir), eye=eye, robot=robot,
                       fixed_joints={k: float(v) for k, v in r.held.items()}, profile=profile)
