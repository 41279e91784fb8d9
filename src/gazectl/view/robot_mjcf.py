"""An MJCF robot in the viewer: the file's own geoms as MuJoCo compiled them (boxes, spheres,
capsules, cylinders, ellipsoids, meshes; shapes made with trimesh), each body posed by MuJoCo's
forward kinematics with the head's joints at the controller's angles and every other joint where the
head was built (a root free joint at the file's own pose). Visual geoms (groups 0-2) are drawn; a file
with none draws its other geoms; a file with no geom at all is drawn as simple shapes (a rod from
each body to each child, a ball at a leaf). Planes, height fields and SDFs are left out."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Dict, List

import numpy as np

from ..descriptions.recognition import Recognition
from .robot import SIMPLE_COLOUR, Drawing, joint_map, rods
from .scene import wxyz

_SPHERE, _CAPSULE, _ELLIPSOID, _CYLINDER, _BOX, _MESH = 2, 3, 4, 5, 6, 7  # mjtGeom


def _geom_mesh(model: Any, g: int) -> Any:
    """Geom ``g`` as a trimesh in its own frame, or None for a type not drawn."""
    import trimesh

    t, size = int(model.geom_type[g]), np.asarray(model.geom_size[g], dtype=np.float64)
    if t == _SPHERE:
        return trimesh.creation.icosphere(subdivisions=2, radius=size[0])
    if t == _ELLIPSOID:
        m = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
        m.apply_scale(size)
        return m
    if t == _CAPSULE:
        return trimesh.creation.capsule(height=2.0 * size[1], radius=size[0], count=[12, 12])
    if t == _CYLINDER:
        return trimesh.creation.cylinder(radius=size[0], height=2.0 * size[1], sections=20)
    if t == _BOX:
        return trimesh.creation.box(extents=2.0 * size)
    if t == _MESH:
        k = int(model.geom_dataid[g])
        va, vn = int(model.mesh_vertadr[k]), int(model.mesh_vertnum[k])
        fa, fn = int(model.mesh_faceadr[k]), int(model.mesh_facenum[k])
        return trimesh.Trimesh(vertices=np.array(model.mesh_vert[va:va + vn]), faces=np.array(model.mesh_face[fa:fa + fn]),
                               process=False)
    return None


def _rgb(model: Any, g: int) -> tuple:
    m = int(model.geom_matid[g])
    rgba = model.mat_rgba[m] if m >= 0 else model.geom_rgba[g]
    return tuple(int(round(255 * float(c))) for c in rgba[:3]), float(rgba[3])


class MjcfRobot:
    """An MJCF robot in a viser scene, posed by the head's joints.

    Args:
        server: a ``viser.ViserServer``.
        path: the MJCF file.
        rec: what the loader recognised (the joint map, the held joints, the base).
        root: the scene-tree name of the robot.
    Raises:
        ValueError: MuJoCo cannot read the file, or the head's joints are not in it.
    """

    def __init__(self, server: Any, path: Path, rec: Recognition, root: str = "/robot") -> None:
        import mujoco

        self.path = Path(path)
        self.drawing = Drawing(str(path), "mjcf")
        try:
            self.model = mujoco.MjModel.from_xml_path(str(path))
        except Exception as e:  # noqa: BLE001 - MuJoCo's own message, naming the element
            raise ValueError(f"{path}: MuJoCo cannot read the file: {e}") from None
        self.data = mujoco.MjData(self.model)
        self._mj = mujoco
        m = self.model
        self.joints, self.held = joint_map(rec)
        self._adr: List[int] = []
        for j in self.joints:
            jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)
            if jid < 0:
                raise ValueError(f"{path}: the head's joint {j!r} is not a joint of the MJCF file")
            self._adr.append(int(m.jnt_qposadr[jid]))
        self._qpos = np.array(m.qpos0, dtype=np.float64)
        for j, v in self.held.items():
            jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)
            if jid >= 0 and int(m.jnt_type[jid]) in (2, 3):  # slide, hinge
                self._qpos[int(m.jnt_qposadr[jid])] = float(v)
        bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, rec.base)
        self._base = max(int(bid), 0)
        self._head_body = int(m.jnt_bodyid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, self.joints[0])])
        drawable = [g for g in range(m.ngeom) if int(m.geom_type[g]) in (_SPHERE, _CAPSULE, _ELLIPSOID, _CYLINDER, _BOX, _MESH)]
        visual = [g for g in drawable if int(m.geom_group[g]) <= 2]
        geoms = visual or drawable
        sc = server.scene
        self.root = sc.add_frame(root, show_axes=False)
        self._frames: Dict[int, Any] = {}
        for b in range(1, m.nbody):
            self._frames[b] = sc.add_frame(f"{root}/body_{b}", show_axes=False)
        for g in geoms:
            mesh = _geom_mesh(m, g)
            colour, alpha = _rgb(m, g)
            if mesh is None or alpha <= 0.0 or int(m.geom_bodyid[g]) == 0:
                continue
            sc.add_mesh_simple(f"{root}/body_{int(m.geom_bodyid[g])}/geom_{g}", mesh.vertices, mesh.faces, color=colour,
                               opacity=None if alpha >= 1.0 else alpha, position=tuple(m.geom_pos[g]),
                               wxyz=tuple(m.geom_quat[g]), cast_shadow=False, receive_shadow=False)
            if int(m.geom_type[g]) == _MESH:
                self.drawing.meshes += 1
            else:
                self.drawing.primitives += 1
        self._geoms = geoms
        if not geoms:
            children: Dict[int, List[np.ndarray]] = {}
            for b in range(1, m.nbody):
                children.setdefault(int(m.body_parentid[b]), []).append(np.array(m.body_pos[b]))
            for b in range(1, m.nbody):
                mesh = rods(children.get(b, []), leaf_radius=0.03)
                sc.add_mesh_simple(f"{root}/body_{b}/gazectl_simple", mesh.vertices, mesh.faces, color=SIMPLE_COLOUR, cast_shadow=False, receive_shadow=False)
                self.drawing.simple_links.append(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or f"body {b}")
            self.drawing.notes.append("the file has no geoms")
        self.update(np.zeros(len(self.joints)))

    def _pose(self, b: int) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = np.asarray(self.data.xmat[b]).reshape(3, 3)
        T[:3, 3] = self.data.xpos[b]
        return T

    def body_frame(self, b: int) -> np.ndarray:
        """Body ``b``'s pose in the head's base (4, 4) at the last :meth:`update`."""
        return np.linalg.solve(self._pose(self._base), self._pose(b))

    def frame(self, name: str) -> np.ndarray:
        """The pose of a body, site or camera named ``name`` in the head's base (4, 4) at the last
        :meth:`update` (a camera's frame as MuJoCo's: it looks along -z)."""
        mj, m, d = self._mj, self.model, self.data
        T = np.eye(4)
        for kind, pos, mat in ((mj.mjtObj.mjOBJ_BODY, d.xpos, d.xmat), (mj.mjtObj.mjOBJ_SITE, d.site_xpos, d.site_xmat),
                               (mj.mjtObj.mjOBJ_CAMERA, d.cam_xpos, d.cam_xmat)):
            i = mj.mj_name2id(m, kind, name)
            if i >= 0:
                T[:3, :3], T[:3, 3] = np.asarray(mat[i]).reshape(3, 3), pos[i]
                return np.linalg.solve(self._pose(self._base), T)
        raise KeyError(f"{self.path}: no body, site or camera named {name!r}")

    def update(self, q: np.ndarray) -> None:
        """The robot with the head's joints at ``q`` [rad] (the controller's order)."""
        qpos = self._qpos.copy()
        qpos[self._adr] = np.asarray(q, dtype=np.float64)
        self.data.qpos[:] = qpos
        self._mj.mj_kinematics(self.model, self.data)
        self._mj.mj_camlight(self.model, self.data)  # the cameras' poses
        for b, h in self._frames.items():
            T = self.body_frame(b)
            h.wxyz = wxyz(T[:3, :3])
            h.position = T[:3, 3]

    def _below(self) -> List[int]:
        m = self.model
        out = [self._head_body]
        for b in range(self._head_body + 1, m.nbody):  # MuJoCo numbers a body after its parent
            if int(m.body_parentid[b]) in out:
                out.append(b)
        return out

    def head_points(self) -> np.ndarray:
        """Points (N, 3) [m, head's base] of the head's drawn shapes (the bodies moved by the neck)."""
        m = self.model
        below = set(self._below())
        pts = [self.body_frame(b)[:3, 3][None] for b in below]
        T0 = self._pose(self._base)
        for g in self._geoms:
            if int(m.geom_bodyid[g]) in below:
                c = np.linalg.solve(T0, np.append(self.data.geom_xpos[g], 1.0))[:3]
                r = float(m.geom_rbound[g])
                pts.append(c + r * np.vstack([np.eye(3), -np.eye(3)]))
        return np.concatenate(pts)
