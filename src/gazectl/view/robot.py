"""The robot's own shapes in the viewer: a URDF's visual meshes through viser's URDF support
(``viser.extras.ViserUrdf`` on ``yourdfpy``), an MJCF file's geoms through MuJoCo
(:mod:`gazectl.view.robot_mjcf`); simple shapes where a file has none.

The joints follow the controller: joint ``i`` of the head is the file's joint the loader recognised
for it (``recognition.neck_joints + recognition.eye_joints``, the mapping ``gazectl info`` prints),
every other joint is held where the head was built (``recognition.held``), and the drawing is
expressed in the head's base (``recognition.base``, viser's world).

Meshes: ``package://PKG/rest`` is looked for in the robot file's folders (a folder named PKG
above it, or PKG beside one), in ``ROS_PACKAGE_PATH``, and in ``share/PKG`` of
``AMENT_PREFIX_PATH``, of this Python's prefixes and of a cmeel prefix (where pip packages such as
``icub-models`` or ``example-robot-data`` install robot meshes). A link whose visual meshes are
all missing is drawn with its collision primitives if it has any, else as a simple shape (a rod to
each child joint, a ball at a leaf); :class:`Drawing` counts what was drawn how, and the page and
the log say so.
"""

from __future__ import annotations

import functools
import logging
import os
import sys
import sysconfig
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..descriptions.recognition import Recognition

#: The colour of a mesh file that has none (RGB).
MESH_COLOUR = (175, 180, 190)
#: The colour of the simple shapes drawn where a file has no mesh (RGB).
SIMPLE_COLOUR = (150, 165, 190)


@dataclass
class Drawing:
    """What the robot drawing holds.

    Attributes:
        source: the robot file.
        kind: ``"urdf"`` or ``"mjcf"``.
        meshes: meshes drawn from files (URDF) or the file's mesh geoms (MJCF).
        primitives: boxes, cylinders, spheres, capsules, ... drawn from the file.
        missing: mesh files not found, as the file names them.
        unreadable: mesh files found that trimesh cannot read (or that hold no triangles), with why.
        simple_links: links (bodies) drawn as simple shapes because the file has no shape for them.
        notes: anything else (a mesh file that could not be read, ...).
    """

    source: str
    kind: str
    meshes: int = 0
    primitives: int = 0
    missing: List[str] = field(default_factory=list)
    unreadable: List[str] = field(default_factory=list)
    simple_links: List[str] = field(default_factory=list)
    notes: List[str] = field(default_factory=list)

    def describe(self) -> str:
        """One line for the page and the log."""
        parts = [f"{self.meshes} meshes", f"{self.primitives} primitives"]
        if self.missing:
            first = self.missing[0]
            parts.append(f"{len(self.missing)} mesh files not found (e.g. {first}; set ROS_PACKAGE_PATH or "
                         f"install the package that ships them)")
        if self.unreadable:
            parts.append(f"{len(self.unreadable)} mesh files not readable (e.g. {self.unreadable[0]})")
        if self.simple_links:
            parts.append(f"{len(self.simple_links)} links drawn as simple shapes")
        return f"{Path(self.source).name}: " + ", ".join(parts) + "".join(f"; {n}" for n in self.notes)


def joint_map(rec: Recognition) -> Tuple[Tuple[str, ...], Dict[str, float]]:
    """(the file's joint for each of the controller's joints, in its order; every other joint and
    the value it is held at [rad or m])."""
    return tuple(rec.neck_joints) + tuple(rec.eye_joints), dict(rec.held)


# ---- meshes ------------------------------------------------------------------------------------

def _share_dirs() -> List[Path]:
    out: List[Path] = []
    for var in ("AMENT_PREFIX_PATH", "CMAKE_PREFIX_PATH"):
        out += [Path(p) / "share" for p in os.environ.get(var, "").split(os.pathsep) if p]
    out += [Path(sys.prefix) / "share", Path(sys.base_prefix) / "share"]
    for key in ("purelib", "platlib"):
        out.append(Path(sysconfig.get_paths()[key]) / "cmeel.prefix" / "share")
    seen: List[Path] = []
    for p in out:
        if p not in seen:
            seen.append(p)
    return seen


def resolve_mesh(name: str, robot_file: Path) -> Optional[Path]:
    """The file a URDF's mesh ``filename`` names (``package://``, ``file://`` or relative to the
    robot file), or None if it is nowhere to be found."""
    here = Path(robot_file).resolve().parent
    if name.startswith("file://"):
        p = Path(name[len("file://"):])
        cands = [p if p.is_absolute() else here / p]
    elif name.startswith("package://"):
        pkg, _, rest = name[len("package://"):].partition("/")
        cands = []
        for d in (here, *here.parents):
            cands += [d / rest] if d.name == pkg else []
            cands.append(d / pkg / rest)
        for entry in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
            if entry:
                cands += [Path(entry) / rest] if Path(entry).name == pkg else []
                cands.append(Path(entry) / pkg / rest)
        cands += [s / pkg / rest for s in _share_dirs()]
    else:
        p = Path(name)
        cands = [p if p.is_absolute() else here / p]
    return next((c for c in cands if c.is_file()), None)


def rods(points: Sequence[np.ndarray], leaf_radius: float = 0.02) -> Any:
    """A simple shape in a link's frame (a trimesh): a rod from the origin to each point (a child
    joint's origin) [m], or a ball of ``leaf_radius`` [m] at the origin when there is none longer
    than 1 cm."""
    import trimesh

    parts = []
    for p in points:
        p = np.asarray(p, dtype=np.float64)
        n = float(np.linalg.norm(p))
        if n > 0.01:
            parts.append(trimesh.creation.cylinder(radius=float(np.clip(0.1 * n, 0.006, 0.025)),
                                                   segment=np.array([np.zeros(3), p]), sections=12))
    if not parts:
        parts.append(trimesh.creation.icosphere(subdivisions=1, radius=leaf_radius))
    return trimesh.util.concatenate(parts)


def bounds_of(points: np.ndarray) -> Tuple[np.ndarray, float]:
    """(centre, radius) [m] of the box around points (N, 3)."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    return 0.5 * (lo + hi), 0.5 * float(np.linalg.norm(hi - lo))


# ---- URDF --------------------------------------------------------------------------------------

def _viser_path(scene: Any, frame: str, root: str) -> str:
    """The viser scene-tree name ViserUrdf gives a link of the yourdfpy scene (root/a/b/.../frame)."""
    names = []
    while frame != scene.graph.base_frame:
        names.append(frame)
        frame = scene.graph.transforms.parents[frame]
    return "/".join([root] + names[::-1])


def _unreadable(path: Path) -> str:
    """Why trimesh cannot draw the mesh file ``path`` ("" when it can)."""
    import trimesh

    try:
        m = trimesh.load(str(path), force="mesh")
    except Exception as e:  # noqa: BLE001 - any reader error: the file is not drawn, and said so
        return f"{type(e).__name__}: {e}"
    if not hasattr(m, "faces") or len(m.faces) == 0:
        return "no triangles in it"
    return ""


def _load_yourdfpy(path: Path, resolve: Any) -> Any:
    import yourdfpy

    log = logging.getLogger("yourdfpy")
    level = log.level
    log.setLevel(logging.ERROR)  # a missing mesh is counted and said once, not logged per file
    try:
        return yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=True,
                                  build_collision_scene_graph=False, load_collision_meshes=False,
                                  filename_handler=resolve)
    finally:
        log.setLevel(level)


class UrdfRobot:
    """A URDF robot in a viser scene (``viser.extras.ViserUrdf``), posed by the head's joints.

    Args:
        server: a ``viser.ViserServer``.
        path: the URDF file.
        rec: what the loader recognised (the joint map, the held joints, the base).
        root: the scene-tree name of the robot.
    Raises:
        ImportError: yourdfpy is missing (``pip install 'gazectl[view]'``).
        ValueError: yourdfpy cannot read the file.
    """

    def __init__(self, server: Any, path: Path, rec: Recognition, root: str = "/robot") -> None:
        from viser.extras import ViserUrdf

        self.path = Path(path)
        self.drawing = Drawing(str(path), "urdf")
        self.joints, self.held = joint_map(rec)
        missing: List[str] = []

        def resolve(fname: str) -> str:
            p = resolve_mesh(fname, self.path)
            if p is None:
                missing.append(fname)
                return fname
            why = _unreadable(p)
            if why:
                self.drawing.unreadable.append(f"{fname}: {why}")
                missing.append(fname)
                return fname  # not a file: yourdfpy leaves it out
            return str(p)

        try:
            urdf = _load_yourdfpy(self.path, resolve)
        except Exception as e:  # noqa: BLE001 - a mesh file trimesh cannot read: draw without the meshes
            self.drawing.notes.append(f"the meshes could not be read ({type(e).__name__}: {e}); simple shapes instead")
            missing.clear()

            def resolve(fname: str) -> str:  # noqa: F811 - no mesh this time
                missing.append(fname)
                return fname

            try:
                urdf = _load_yourdfpy(self.path, resolve)
            except Exception as e2:  # noqa: BLE001
                raise ValueError(f"{path}: yourdfpy cannot read the URDF ({type(e2).__name__}: {e2})") from None
        self.urdf = urdf
        for mesh in urdf.scene.geometry.values():  # a mesh without colours (an STL): grey, not white
            if not getattr(mesh.visual, "defined", True):
                mesh.visual.face_colors = (*MESH_COLOUR, 255)
        names = list(urdf.actuated_joint_names)
        unknown = [j for j in self.joints if j not in names]
        if unknown:
            raise ValueError(f"{path}: the head's joints {unknown} are not movable joints of the URDF as yourdfpy reads it")
        self._index = [names.index(j) for j in self.joints]
        self._cfg = np.zeros(len(names))
        for j, v in self.held.items():
            if j in names:
                self._cfg[names.index(j)] = float(v)
        unread = {u.split(": ")[0] for u in self.drawing.unreadable}
        self.drawing.missing = sorted(set(missing) - unread)
        self._absent = set(missing)
        self.base = rec.base if rec.base in urdf.link_map else urdf.base_link
        self.root = server.scene.add_frame(root, show_axes=False)
        add = server.scene.add_mesh_trimesh  # the meshes without shadows: a shadow pass doubles the drawing
        server.scene.add_mesh_trimesh = functools.partial(add, cast_shadow=False, receive_shadow=False)
        try:
            self.viser_urdf = ViserUrdf(server, urdf, root_node_name=root)
        finally:
            del server.scene.add_mesh_trimesh  # the bound method again
        self._count(urdf)
        self._simple(server, urdf, root + "/visual")
        self.update(np.zeros(len(self.joints)))

    def _count(self, urdf: Any) -> None:
        missing = self._absent
        for link in urdf.link_map.values():
            for v in link.visuals:
                g = v.geometry
                if g.mesh is not None:
                    self.drawing.meshes += g.mesh.filename not in missing
                elif g.box is not None or g.cylinder is not None or g.sphere is not None:
                    self.drawing.primitives += 1

    def _simple(self, server: Any, urdf: Any, root: str) -> None:
        """Simple shapes for the links that have visuals but none that could be drawn."""
        missing = self._absent
        children: Dict[str, List[np.ndarray]] = {}
        for j in urdf.joint_map.values():
            origin = np.eye(4) if j.origin is None else j.origin
            children.setdefault(j.parent, []).append(origin[:3, 3])
        for name, link in urdf.link_map.items():
            if not link.visuals or any(v.geometry.mesh is None or v.geometry.mesh.filename not in missing
                                       for v in link.visuals):
                continue
            self.drawing.simple_links.append(name)
            mesh = rods(children.get(name, []))
            server.scene.add_mesh_simple(f"{_viser_path(urdf.scene, name, root)}/gazectl_simple", mesh.vertices,
                                         mesh.faces, color=SIMPLE_COLOUR, cast_shadow=False, receive_shadow=False)

    def configuration(self, q: np.ndarray) -> np.ndarray:
        """The URDF's configuration (yourdfpy's actuated joints) with the head at ``q`` [rad]."""
        cfg = self._cfg.copy()
        cfg[self._index] = np.asarray(q, dtype=np.float64)
        return cfg

    def update(self, q: np.ndarray) -> None:
        """The robot with the head's joints at ``q`` [rad] (the controller's order), the base fixed."""
        self.viser_urdf.update_cfg(self.configuration(q))
        T = self.urdf.get_transform(self.urdf.base_link, self.base)  # the root in the head's base
        from .scene import wxyz

        self.root.wxyz = wxyz(T[:3, :3])
        self.root.position = T[:3, 3]

    def frame(self, name: str) -> np.ndarray:
        """A link's pose in the head's base (4, 4) at the last :meth:`update`."""
        return np.asarray(self.urdf.get_transform(name, self.base))

    def head_points(self) -> np.ndarray:
        """Points (N, 3) [m, head's base] of the head's drawn shapes (the links moved by the neck)."""
        urdf = self.urdf
        first = urdf.joint_map[self.joints[0]].child
        below = {first}
        grew = True
        while grew:
            grew = False
            for j in urdf.joint_map.values():
                if j.parent in below and j.child not in below:
                    below.add(j.child)
                    grew = True
        pts = []
        scene = urdf.scene
        T_root = self.frame(urdf.base_link)
        for node in scene.graph.nodes_geometry:
            if scene.graph.transforms.parents.get(node) in below:
                T, geom = scene.graph[node]  # in the URDF's root frame
                v = np.asarray(scene.geometry[geom].bounds)
                corners = np.array([[x, y, z] for x in v[:, 0] for y in v[:, 1] for z in v[:, 2]])
                Tb = T_root @ T
                pts.append(corners @ Tb[:3, :3].T + Tb[:3, 3])
        for link in below:  # the simple shapes and the bare frames
            pts.append(self.frame(link)[:3, 3][None])
        return np.concatenate(pts)
