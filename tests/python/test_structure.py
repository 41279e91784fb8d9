"""The package's structure: no import cycles between gazectl's modules, the robot-side controller
does not import the simulator, and the documented frame conventions hold for both eye models."""

import ast
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import gazectl

PKG = Path(gazectl.__file__).resolve().parent


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(path: Path) -> set:
    """The gazectl modules a source file imports, at module level or lazily inside a function (a
    lazy import that closes a cycle is a cycle all the same: the two modules need each other)."""
    tree = ast.parse(path.read_text())
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.startswith("gazectl"):
                # `from . import x` imports the submodule x
                for a in node.names:
                    cand = f"{mod}.{a.name}"
                    where = PKG.parent / cand.replace(".", "/")
                    is_module = (where.with_suffix(".py").exists() or where.is_dir()
                                 or any(where.parent.glob(a.name + ".*.so")) or any(where.parent.glob(a.name + ".so")))
                    out.add(cand if is_module else mod)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("gazectl"))
    out.discard(name)
    return out


#: Lazy imports allowed to point "up": a model's export methods (HeadModel.to_mjcf / to_urdf,
#: PanTiltHead.to_urdf) call the exporters, which read the model. Every other lazy import counts.
EXPORT_EDGES = {("gazectl.model", "gazectl.mjcf"), ("gazectl.model", "gazectl.urdf"),
                ("gazectl.pan_tilt", "gazectl.urdf")}


def _graph() -> dict:
    files = [p for p in PKG.rglob("*.py") if "__pycache__" not in p.parts]
    g = {_module_name(p): _imports(p) for p in files}
    return {n: {m for m in deps if (n, m) not in EXPORT_EDGES} for n, deps in g.items()}


def test_no_import_cycles():
    g = _graph()
    assert "gazectl.control" in g and "gazectl.sim" in g
    state, stack, cycles = {}, [], []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for m in g.get(n, ()):
            if m not in g:
                continue
            if state.get(m) == 1:
                cycles.append(stack[stack.index(m):] + [m])
            elif m not in state:
                visit(m)
        stack.pop()
        state[n] = 2

    for n in sorted(g):
        if n not in state:
            visit(n)
    assert cycles == [], f"import cycles: {cycles}"


def test_the_controller_does_not_import_the_simulator():
    """A robot-side user imports gazectl.control only: the simulator (gazectl.sim, gazectl._sim,
    Pinocchio) and plotting stay out (checked in a fresh interpreter)."""
    code = ("import sys, gazectl, gazectl.control; "
            "bad = [m for m in ('gazectl.sim', 'gazectl._sim', 'pinocchio', 'matplotlib', 'scipy', 'casadi') "
            "if m in sys.modules]; print(bad)")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout.strip()
    assert out == "[]", out


@pytest.mark.parametrize("eye", ["right", "left"])
def test_head_centre_frame_x_points_to_the_robots_right(eye):
    """README: the head-centre frame's x points to the robot's right (the right eye) for either eye's
    model; the modelled eye sits on its side of the face."""
    m = gazectl.icub(eye)
    rng = np.random.default_rng(3)
    for _ in range(50):
        q = rng.uniform(m.lower, m.upper)
        f = m.fk(q)
        right = gazectl.icub("right").fk(q)["eye"][:3, 3] - f["head_center"][:3, 3]
        x = f["head_center"][:3, 0]
        assert x @ right > 0.03  # the right eye's centre is 34 mm along +x
        side = (f["eye"][:3, 3] - f["head_center"][:3, 3]) @ x
        assert side > 0.03 if eye == "right" else side < -0.03


def test_one_eye_and_stereo_controllers_share_the_gaze_frame():
    """Both shapes define the gaze frame A the same way: the one-eye controllers of either eye and
    the stereo controller have the same axes and origin (the cyclopean point)."""
    s = gazectl.GazeController(gazectl.icub_stereo())
    for eye in ("right", "left"):
        c = gazectl.GazeController(gazectl.icub(eye))
        np.testing.assert_allclose(c.gaze_frame, s.gaze_frame, atol=1e-12)
        np.testing.assert_allclose(c.gaze_origin, s.gaze_origin, atol=1e-9)
        assert abs(c.half_baseline - s.half_baseline) < 1e-9
