"""``gazectl view``: the head in the browser, live or replaying a recorded run (viser).

Live: the controller runs against the plant in real time (:class:`gazectl.view.loop.LiveLoop`,
the one loop in short chunks from a background thread), the head follows the target; drag the
target's gizmo or type a point; switch the profile; a plot of the gaze error; with the MuJoCo
plant, the eye cameras' images. Replay (``gazectl view RUN_DIR``): a recorded run with a time
slider. Needs the ``view`` extra (``pip install gazectl[view]``).
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import socket
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from .loop import PLANTS, PROFILES, LiveLoop, LiveState, default_target, face, point3
from .panel import ControllerPanel, TargetSliders
from .replay import Recording, load_run
from .robot import bounds_of
from .scene import HeadScene

#: The port ``gazectl view`` listens on unless told otherwise.
DEFAULT_PORT = 8090
#: The first target's distance straight ahead of the face [m] (near enough to be in view beside the head).
VIEW_DISTANCE = 0.6
#: Eye camera image size [px] (iCub's cameras).
CAMERA_SIZE = (320, 240)


class ViewError(Exception):
    """A user error of the viewer (printed without a traceback, exit status 2)."""


def check_port(host: str, port: int) -> None:
    """Raises :class:`ViewError` naming the port if ``host:port`` cannot be listened on."""
    if isinstance(port, bool) or not isinstance(port, int) or not 1 <= port <= 65535:
        raise ViewError(f"--port must be a whole number in 1..65535, got {port!r}")
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except socket.gaierror as e:
        raise ViewError(f"--host {host!r} is not an address of this machine: {e}") from None
    fam, _, _, _, addr = infos[0]
    with socket.socket(fam, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(addr)
        except OSError as e:
            raise ViewError(f"port {port} on {host} is in use ({e.strerror}); pass another one, e.g. "
                            f"--port {free_port(host)}") from None


def free_port(host: str = "127.0.0.1") -> int:
    """A port that is free now on ``host`` (the OS picks it)."""
    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def start_server(host: str, port: int) -> Any:
    """A ``viser.ViserServer`` on exactly ``host:port`` (viser itself would move to the next free
    port; here a port in use is an error)."""
    check_port(host, port)
    try:
        import viser
    except ImportError:
        raise ViewError("gazectl view needs viser: pip install 'gazectl[view]'") from None
    server = viser.ViserServer(host=host, port=port, label="gazectl", verbose=False)
    if server.get_port() != port:
        server.stop()
        raise ViewError(f"port {port} on {host} is in use; pass another one, e.g. --port {free_port(host)}")
    return server


def fmt_point(p: np.ndarray) -> str:
    return ", ".join(f"{x:.3f}" for x in p)


def fmt_deg(q: np.ndarray) -> str:
    return ", ".join(f"{x:.2f}" for x in np.degrees(q))


def parse_point(text: str) -> np.ndarray:
    """'x, y, z' (commas, semicolons or spaces) [m] -> (3,); ValueError naming what is wrong."""
    tokens = text.replace(";", " ").replace(",", " ").split()
    try:
        vals = np.array(tokens, dtype=np.float64)
    except ValueError:
        raise ValueError(f"the target must be three numbers 'x, y, z' [m], got {text!r}") from None
    return point3(vals)


def camera_pose(head: Any, target: np.ndarray, centre: Optional[np.ndarray] = None,
                radius: Optional[float] = None) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The opening camera (position, look-at point, up) [m, base frame]: at the head's right, a
    little behind and above it, looking at the head (``centre``, ``radius``: of its drawn shapes;
    default the face and the head's radius) with the face toward the page's left, away from the
    panel, and far enough for the target to be in view too (a target up to ~1.2 m from the head)."""
    o, fwd, up = face(head)
    c = o if centre is None else np.asarray(centre, dtype=np.float64)
    r = float(getattr(head, "head_radius", 0.07)) if radius is None else float(radius)
    right = np.cross(up, fwd)
    v = np.asarray(target, dtype=np.float64) - c
    shift = 0.1 * v
    if np.linalg.norm(shift) > 0.1:
        shift *= 0.1 / np.linalg.norm(shift)
    look = c + shift
    d = max(3.5 * r, 1.05 * float(np.linalg.norm(v)), 0.45)
    u = -0.1 * fwd + right + 0.3 * up
    return look + d * u / np.linalg.norm(u), look, up


def _camera_view(server: Any, head: Any, target: np.ndarray, centre: Optional[np.ndarray] = None,
                 radius: Optional[float] = None) -> None:
    pos, look, up = camera_pose(head, target, centre, radius)
    server.initial_camera.position = tuple(pos)
    server.initial_camera.look_at = tuple(look)
    server.initial_camera.up = tuple(up)


#: The gaze error the plot marks as "on target" [deg] (the README's 0.5 deg criterion).
ON_TARGET_DEG = 0.5


def _error_plot(server: Any, title: str) -> Any:
    import viser.uplot as up

    return server.gui.add_uplot(
        data=(np.array([0.0, 1.0]), np.array([0.0, 0.0]), np.full(2, ON_TARGET_DEG)),
        series=(up.Series(label="t [s]"), up.Series(label="gaze error [deg]", stroke="#d03030", width=2),
                up.Series(label=f"{ON_TARGET_DEG:g} deg", stroke="#909090", width=1, dash=(4, 4))),
        scales={"x": up.Scale(time=False, auto=True)},
        axes=(up.Axis(label="t [s]"), up.Axis(label="deg", size=44)),
        title=title, aspect=1.6)


def _set_plot(plot: Any, t: np.ndarray, y: np.ndarray) -> None:
    """New data for an error plot (t [s], y [deg]), with the on-target line."""
    plot.data = (np.asarray(t, dtype=np.float64), np.asarray(y, dtype=np.float64), np.full(len(t), ON_TARGET_DEG))


def _gaze_point(scene: HeadScene, frames: Dict[str, np.ndarray], s: LiveState) -> np.ndarray:
    """Two eyes: the fixation point; one eye (or camera): the point on its optical axis at the
    target's distance [m]."""
    if s.fixation is not None:
        return np.asarray(s.fixation, dtype=np.float64)
    from .scene import gaze_segments

    return gaze_segments(frames, scene.eyes[:1], s.target, axis=scene.axis)[0, 1]


def _robot_drawing(server: Any, robot: Tuple[Path, Any]) -> Any:
    """The robot's own shapes for (robot file, recognition): URDF by its suffix, else MJCF."""
    path, rec = robot
    if Path(path).suffix.lower() == ".urdf":
        from .robot import UrdfRobot

        try:
            return UrdfRobot(server, Path(path), rec)
        except ImportError:
            raise ViewError("drawing a URDF's meshes needs yourdfpy: pip install 'gazectl[view]'") from None
    from .robot_mjcf import MjcfRobot

    return MjcfRobot(server, Path(path), rec)


class LiveViewer:
    """The live page: the scene, the controls and the readouts, fed by the loop's chunks.

    Args:
        server: a ``viser.ViserServer``.
        loop: the :class:`LiveLoop` (its ``on_chunk`` is set here).
        cameras: render the MuJoCo plant's eye cameras (every ``camera_every`` chunks).
    """

    def __init__(self, server: Any, loop: LiveLoop, cameras: bool = False, camera_every: int = 3,
                 robot: Optional[Tuple[Path, Any]] = None) -> None:
        self.server, self.loop = server, loop
        gui = server.gui
        target = loop.target
        self.robot = _robot_drawing(server, robot) if robot is not None else None
        self.scene = HeadScene(server, loop.head, face=self.robot is None)
        server.scene.add_grid("/grid", width=2.0, height=2.0, cell_size=0.1, plane="xy")
        centre, radius = (bounds_of(self.robot.head_points()) if self.robot is not None else (None, None))
        _camera_view(server, loop.head, target, centre, radius)
        self.gizmo = server.scene.add_transform_controls("/target", scale=0.15, disable_rotations=True,
                                                         position=tuple(target))
        server.scene.add_icosphere("/target/ball", radius=0.02, color=(230, 40, 40))
        gui.add_markdown(f"**{_head_label(loop.head)}** · plant: {loop.plant_kind} · {loop.rate:g} Hz")
        if self.robot is not None:
            gui.add_markdown(f"robot: {self.robot.drawing.describe()}")
            print(f"gazectl view: drawing {self.robot.drawing.describe()}", flush=True)
            self.show_robot = gui.add_checkbox("robot's shapes", True, hint="off: the kinematic frames, eyes and rays alone")

            @self.show_robot.on_update
            def _(_: Any) -> None:
                self.robot.root.visible = bool(self.show_robot.value)
        self.target_text = gui.add_text("target [m]", fmt_point(target), hint="x, y, z in the base frame [m]; Enter")
        self.sliders = TargetSliders(gui, loop, self._slid)
        self.controls = ControllerPanel(gui, loop, PROFILES, self._report)
        self.profile = self.controls.profile
        self.joints = gui.add_text("joints [deg]", fmt_deg(loop.state.q), disabled=True,
                                   hint=", ".join(loop.controller.joint_names))
        self.error_text = gui.add_text("gaze error [deg]", "-", disabled=True)
        self.fixation_text = gui.add_text("gaze point [m]", "-", disabled=True,
                                          hint="where the gaze meets the target's distance (two eyes: the fixation)")
        self.status = gui.add_text("status", "starting", disabled=True)
        self.plot = _error_plot(server, "gaze error [deg]")
        self.images: Dict[str, Any] = {}
        self._renderer: Any = None
        self._camera_every = max(1, int(camera_every))
        self._want_cameras = cameras
        if cameras:
            for eye in loop.controller.eyes:
                self.images[eye] = gui.add_image(np.zeros((CAMERA_SIZE[1], CAMERA_SIZE[0], 3), np.uint8),
                                                 label=f"{eye} eye", format="jpeg")
        else:
            gui.add_markdown("eye images: with `--plant mujoco` (heads with eyes)")
        self._updates: List[float] = []
        self._last_plot = 0.0
        self._lock = threading.Lock()

        @self.target_text.on_update
        def _(_: Any) -> None:
            self._typed_target(self.target_text.value)

        @self.gizmo.on_update
        def _(_: Any) -> None:
            p = np.asarray(self.gizmo.position, dtype=np.float64)
            self.loop.set_target(p)
            self.target_text.value = fmt_point(p)
            self.sliders.show(p)

        loop.on_chunk = self.on_chunk

    def _report(self, message: str) -> None:
        self.status.value = message

    def _slid(self, p: np.ndarray) -> None:
        self.gizmo.position = tuple(p)
        self.target_text.value = fmt_point(p)

    def _typed_target(self, text: str) -> None:
        try:
            p = parse_point(text)
        except (TypeError, ValueError) as e:
            self.status.value = f"target not taken: {e}"
            return
        if np.allclose(p, self.loop.target, atol=5e-4):
            return
        self.loop.set_target(p)
        self.gizmo.position = tuple(p)
        self.sliders.show(p)

    def update_rate(self) -> float:
        """Scene updates per second over the last 2 s of wall-clock time."""
        with self._lock:
            now = time.perf_counter()
            recent = [t for t in self._updates if t >= now - 2.0]
        if len(recent) < 2:
            return 0.0
        return (len(recent) - 1) / (recent[-1] - recent[0]) if recent[-1] > recent[0] else 0.0

    def on_chunk(self, s: LiveState, _res: Any) -> None:
        """Called on the loop's thread after every chunk: the scene, the readouts, the plot, the images."""
        frames = self.scene.update(s.q, s.target, s.fixation)
        if self.robot is not None:
            self.robot.update(s.q)
        now = time.perf_counter()
        with self._lock:
            self._updates.append(now)
            if len(self._updates) > 500:
                del self._updates[:250]
        self.joints.value = fmt_deg(s.q)
        self.error_text.value = ", ".join(f"{e}: {math.degrees(x):.3f}" for e, x in zip(self.loop.controller.eyes, s.gaze_errors))
        self.fixation_text.value = fmt_point(_gaze_point(self.scene, frames, s))
        if " not taken: " not in self.status.value or s.chunks % 50 == 0:
            self.status.value = (f"{s.profile} · t = {s.t:.2f} s · {self.update_rate():.0f} updates/s · "
                                 f"compute x{s.compute_rtf:.1f} real time" + (f" · {s.lag:.2f} s late" if s.lag > 0.1 else ""))
        if now - self._last_plot > 0.2 and len(s.error_history[0]) >= 2:
            self._last_plot = now
            _set_plot(self.plot, s.error_history[0], np.degrees(np.nan_to_num(s.error_history[1], nan=0.0)))
        if self._want_cameras and s.chunks % self._camera_every == 0:
            self._render_cameras()

    def _render_cameras(self) -> None:
        from .cameras import render_eye_images

        if self._renderer is None:  # made on the loop's thread: its OpenGL context belongs to it
            from ..vision import EyeCameras

            self._renderer = EyeCameras(self.loop.head, width=CAMERA_SIZE[0], height=CAMERA_SIZE[1])
        for name, img in render_eye_images(self._renderer, self.loop.plant, self.loop.target).items():
            if name in self.images:
                self.images[name].image = img

    def close(self) -> None:
        if self._renderer is not None:
            cams, self._renderer = self._renderer, None
            try:  # its OpenGL context is current on the loop's thread; freeing it from here may be refused
                cams.close()
            except Exception:  # noqa: BLE001 - the context goes with the process; nothing recorded is lost
                pass


class ReplayViewer:
    """The replay page: a recorded run, a time slider and a play button.

    Args:
        server: a ``viser.ViserServer``.
        rec: the :class:`Recording`.
    """

    def __init__(self, server: Any, rec: Recording) -> None:
        self.server, self.rec = server, rec
        gui = server.gui
        self.scene = HeadScene(server, rec.head)
        server.scene.add_grid("/grid", width=2.0, height=2.0, cell_size=0.1, plane="xy")
        first = next((p for p in rec.target if np.all(np.isfinite(p))), np.full(3, np.nan))
        _camera_view(server, rec.head, first if np.all(np.isfinite(first)) else default_target(rec.head))
        self.ball = server.scene.add_icosphere("/target", radius=0.02, color=(230, 40, 40))
        gui.add_markdown(f"**replay** {rec.path.name} · {_head_label(rec.head)} · {len(rec.t)} ticks")
        dt = float(np.median(np.diff(rec.t))) if len(rec.t) > 1 else 1e-3
        self.slider = gui.add_slider("time [s]", float(rec.t[0]), float(rec.t[-1]), dt, float(rec.t[0]))
        self.play = gui.add_checkbox("play", False)
        self.joints = gui.add_text("joints [deg]", "", disabled=True)
        self.error_text = gui.add_text("gaze error [deg]", "", disabled=True)
        self.plot = _error_plot(server, "gaze error [deg]")
        step = max(1, len(rec.t) // 2000)
        worst = np.nanmax(np.where(np.isfinite(rec.gaze_errors), rec.gaze_errors, -np.inf), axis=1)
        _set_plot(self.plot, rec.t[::step], np.degrees(np.where(np.isfinite(worst), worst, 0.0))[::step])
        self._stop = threading.Event()

        @self.slider.on_update
        def _(_: Any) -> None:
            self.show(float(self.slider.value))

        self.show(float(rec.t[0]))
        self._thread = threading.Thread(target=self._player, name="gazectl-view-replay", daemon=True)
        self._thread.start()

    def show(self, t: float) -> None:
        """The head at the recorded tick at or before ``t`` [s]."""
        r = self.rec
        i = r.index_at(t)
        tgt = r.target[i]
        self.scene.update(r.q[i], tgt, None if r.fixation is None else r.fixation[i])
        if np.all(np.isfinite(tgt)):
            self.ball.position = tuple(tgt)
        self.ball.visible = bool(np.all(np.isfinite(tgt)))
        self.joints.value = fmt_deg(r.q[i])
        self.error_text.value = ", ".join(f"{math.degrees(x):.3f}" for x in r.gaze_errors[i])

    def _player(self) -> None:
        last = time.perf_counter()
        while not self._stop.wait(0.04):
            now = time.perf_counter()
            if self.play.value:
                t = float(self.slider.value) + (now - last)
                self.slider.value = float(self.rec.t[0]) if t > self.rec.t[-1] else t
            last = now

    def close(self) -> None:
        self._stop.set()
        self._thread.join(1.0)


def _head_label(head: Any) -> str:
    if head.shape.name == "pan_tilt":
        return f"{head.name} (pan-tilt: {', '.join(head.joint_names)})"
    return f"{head.name} (both eyes)" if head.shape.name == "stereo" else f"{head.name} ({head.eye_side} eye)"


@dataclass
class ViewOptions:
    """What ``gazectl view`` runs.

    Attributes:
        host, port: where the page is served.
        head: the head (a HeadModel or StereoHead); None for a replay of a built-in head.
        run_dir: a recorded run to replay, or None for the live view.
        profile: one of :data:`gazectl.view.loop.PROFILES` (live).
        plant: ``"pinocchio"`` or ``"mujoco"`` (live).
        rate: control rate [Hz]; chunk: simulated time per loop call [s].
        duration: wall-clock seconds to serve (None: until Ctrl-C).
        target: the first target [m] (None: :data:`VIEW_DISTANCE` ahead of the face).
        robot: (the robot file, what its loader recognised) to draw the robot's own shapes, or
            None (the head's simple shapes only).
    """

    host: str = "127.0.0.1"
    port: int = DEFAULT_PORT
    head: Any = None
    run_dir: Optional[Path] = None
    profile: str = "tuned"
    plant: str = "pinocchio"
    rate: float = 1000.0
    chunk: float = 0.04
    duration: Optional[float] = None
    target: Optional[np.ndarray] = None
    robot: Optional[Tuple[Path, Any]] = None


def run_view(opts: ViewOptions, ready: Optional[Callable[[str], None]] = None) -> int:
    """Serves the page until ``opts.duration`` has passed, Ctrl-C or SIGTERM; returns the exit status."""
    if opts.duration is not None and not (math.isfinite(opts.duration) and opts.duration > 0):
        raise ViewError(f"--duration must be a positive number of seconds, got {opts.duration}")
    rec = load_run(opts.run_dir, opts.head) if opts.run_dir is not None else None
    if rec is None:
        if opts.plant not in PLANTS:
            raise ViewError(f"--plant must be one of {', '.join(PLANTS)}, got {opts.plant!r}")
        if opts.plant == "mujoco":
            os.environ.setdefault("MUJOCO_GL", "egl")  # read once, when mujoco is first imported
        target = default_target(opts.head, VIEW_DISTANCE) if opts.target is None else opts.target
        loop = LiveLoop(opts.head, opts.profile, opts.plant, rate=opts.rate, chunk=opts.chunk, target=target)
    server = start_server(opts.host, opts.port)
    stop = threading.Event()
    old = signal.signal(signal.SIGTERM, lambda *_: stop.set()) if threading.current_thread() is threading.main_thread() else None
    viewer: Any = None
    status = 0
    try:
        if rec is not None:
            viewer = ReplayViewer(server, rec)
        else:
            viewer = LiveViewer(server, loop, cameras=opts.plant == "mujoco" and loop.head.shape.name != "pan_tilt",
                                robot=opts.robot)
            loop.start()
        url = f"http://{opts.host}:{opts.port}"
        print(f"gazectl view: serving {url} ({'replay of ' + str(rec.path) if rec else 'live'}); Ctrl-C stops",
              flush=True)
        if ready is not None:
            ready(url)
        deadline = None if opts.duration is None else time.monotonic() + opts.duration
        while not stop.wait(0.1):
            if deadline is not None and time.monotonic() >= deadline:
                break
            if rec is None and not loop.running:
                print(f"gazectl view: the loop stopped: {loop.error!r}", file=sys.stderr)
                status = 1
                break
    except KeyboardInterrupt:
        pass
    finally:
        if rec is None:
            loop.stop()
        if viewer is not None:
            viewer.close()
        server.stop()
        if old is not None:
            signal.signal(signal.SIGTERM, old)
    return status


# ---- the command line ---------------------------------------------------------------------------

def add_view_parser(sub: Any, model_args: Callable[[argparse.ArgumentParser], None],
                    func: Callable[[argparse.Namespace], int]) -> None:
    """Registers ``gazectl view`` (handled by ``func``) on the CLI's subparsers."""
    v = sub.add_parser("view", help="the head live in the browser (drag the target), or replay a run directory")
    v.add_argument("run_dir", nargs="?", help="a run directory written by 'gazectl simulate ... --out DIR' to replay")
    model_args(v)
    v.add_argument("--stereo", action="store_true", help="both eyes (iCub's stereo head, or a robot file with two eyes)")
    v.add_argument("--plant", default="pinocchio", choices=list(PLANTS), help="the plant (default pinocchio)")
    v.add_argument("--profile", default="tuned", choices=list(PROFILES), help="the controller's first profile")
    v.add_argument("--target", help="the first target 'x,y,z' [m] (default 0.6 m ahead of the face)")
    v.add_argument("--rate", type=float, default=1000.0, help="control rate [Hz] (default 1000)")
    v.add_argument("--chunk", type=float, default=0.04, help="simulated time per loop call [s] (default 0.04)")
    v.add_argument("--host", default="127.0.0.1", help="address to serve on (default 127.0.0.1; 0.0.0.0: every one)")
    v.add_argument("--port", type=int, default=DEFAULT_PORT, help=f"port to serve on (default {DEFAULT_PORT})")
    v.add_argument("--duration", type=float, help="stop after this many wall-clock seconds (default: Ctrl-C)")
    v.set_defaults(func=func)


def view_from_args(args: argparse.Namespace, resolve_model: Callable[[str, str], Any],
                   parse_target: Callable[[str, str], Sequence[float]]) -> int:
    """``gazectl view`` from parsed arguments; ``resolve_model(spec, eye)`` and
    ``parse_target(text, what)`` are the CLI's. Raises :class:`ViewError` on bad input."""
    from ..descriptions.read import is_robot_file, load_robot_config, load_robot_file
    from ..heads.stereo import icub_stereo

    head: Any = None
    robot: Optional[Tuple[Path, Any]] = None
    if is_robot_file(args.model):  # a URDF / MJCF file or a head config: the robot's own shapes too
        try:
            if Path(args.model).suffix.lower() == ".toml":
                loaded, cfg = load_robot_config(args.model)
                path = cfg.path
            else:
                loaded = load_robot_file(args.model, "both" if args.stereo else args.eye)
                path = Path(args.model)
        except (OSError, ValueError) as e:
            raise ViewError(str(e)) from None
        head, robot = loaded.head, (path, loaded.recognition)
        if args.stereo and head.shape.name != "stereo":
            raise ViewError(f"--stereo: {args.model} is not a head with two eyes ({head.shape.name})")
    elif args.stereo:
        if args.model != "icub":
            raise ViewError("--stereo runs on --model icub or a robot file with two eyes")
        head = icub_stereo()
    elif args.run_dir is None or args.model != "icub":
        head = resolve_model(args.model, args.eye)
    if head is not None and head.shape.name not in ("mono", "stereo", "pan_tilt"):
        raise ViewError(f"gazectl view takes a gaze head, a stereo head or a pan-tilt head; {args.model!r} is a "
                        f"{type(head).__name__}")
    target = None if args.target is None else np.array(parse_target(args.target, "--target"))
    opts = ViewOptions(host=args.host, port=args.port, head=head, run_dir=Path(args.run_dir) if args.run_dir else None,
                       profile=args.profile, plant=args.plant, rate=args.rate, chunk=args.chunk,
                       duration=args.duration, target=target, robot=robot if args.run_dir is None else None)
    try:
        return run_view(opts)
    except ValueError as e:  # a bad run directory, chunk, rate or target
        raise ViewError(str(e)) from None
