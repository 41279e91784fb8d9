"""The package's structure: no import cycles between gazectl's modules, the robot-side controller
does not import the simulator, and the documented frame conventions hold for both eye models."""

import ast
import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import gazectl

PKG = Path(gazectl.__file__).resolve().parent


def _module_name(path: Path, root: Path) -> str:
    rel = path.relative_to(root.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _is_extension(name: str) -> bool:
    """A compiled module of the installed package (gazectl._core, gazectl._sim: an editable install
    keeps them outside the source folder)."""
    try:
        return importlib.util.find_spec(name) is not None
    except ModuleNotFoundError:
        return False


def _imports(path: Path, root: Path) -> set:
    """The package's modules a source file imports, at module level or lazily inside a function
    (a lazy import that closes a cycle is a cycle all the same: the two modules need each other)."""
    tree = ast.parse(path.read_text())
    name = _module_name(path, root)
    top = root.name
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
            if mod == top or mod.startswith(top + "."):
                # `from . import x` imports the submodule x
                for a in node.names:
                    cand = f"{mod}.{a.name}"
                    where = root.parent / cand.replace(".", "/")
                    is_module = (where.with_suffix(".py").exists() or where.is_dir()
                                 or any(where.parent.glob(a.name + ".*.so")) or _is_extension(cand))
                    out.add(cand if is_module else mod)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name == top or a.name.startswith(top + "."))
    out.discard(name)
    return out


def _graph(root: Path = PKG) -> dict:
    files = [p for p in root.rglob("*.py") if "__pycache__" not in p.parts]
    return {_module_name(p, root): _imports(p, root) for p in files}


def _cycles(g: dict) -> list:
    state, stack, cycles = {}, [], []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for m in sorted(g.get(n, ())):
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
    return cycles


def test_no_import_cycles():
    """No cycle at all among gazectl's modules, lazy imports (inside functions) included; no
    exemption."""
    g = _graph()
    assert "gazectl.control" in g and "gazectl.sim" in g and "gazectl.heads.model" in g
    assert _cycles(g) == [], f"import cycles: {_cycles(g)}"


def test_the_cycle_check_sees_a_lazy_import_cycle(tmp_path):
    """The check itself: a cycle closed by an import inside a function, planted in a temporary
    package, is found (and the same package without it has none)."""
    root = tmp_path / "planted"
    (root / "sub").mkdir(parents=True)
    (root / "__init__.py").write_text("")
    (root / "sub" / "__init__.py").write_text("")
    (root / "sub" / "writer.py").write_text("from ..model import Head\n\ndef write(h: Head) -> str:\n    return ''\n")
    (root / "model.py").write_text("class Head:\n    def to_file(self):\n        return 1\n")
    assert _cycles(_graph(root)) == []
    (root / "model.py").write_text("class Head:\n    def to_file(self):\n        from .sub.writer import write\n\n"
                                   "        return write(self)\n")
    assert _cycles(_graph(root)) == [["planted.model", "planted.sub.writer", "planted.model"]]


#: The layers of the package, lowest first: a module imports only from lower layers and from its
#: own package (model -> IK -> control -> plant -> loop -> record -> metrics -> report, with the
#: experiments, the viewer and the command line on top). ``gazectl`` itself is the facade over the
#: library: nothing inside imports it.
LAYERS = (
    ("_core", "_sim", "_moved", "_version"),
    ("heads",),
    ("descriptions",),
    ("control",),
    ("dynamics",),
    ("sim",),
    ("vision",),
    ("metrics",),
    ("report",),
    ("experiments",),
    ("view",),
    ("serve",),
    ("cli",),
)


def _layer(module: str) -> int:
    parts = module.split(".")
    if len(parts) == 1:
        return len(LAYERS)  # the facade
    return next(i for i, names in enumerate(LAYERS) if parts[1] in names)


def test_imports_point_down_only():
    up = sorted((a, b) for a, deps in _graph().items() for b in deps
                if b.split(".")[:2] != a.split(".")[:2] and _layer(b) >= _layer(a))
    assert up == [], f"imports that point up or across: {up}"


def test_every_folder_says_what_it_owns():
    """Each package's __init__ docstring says in one paragraph (at least) what the folder owns."""
    for init in PKG.rglob("__init__.py"):
        doc = ast.get_docstring(ast.parse(init.read_text()))
        assert doc and len(doc.split()) >= 25, f"{init.relative_to(PKG.parent)}: no docstring saying what it owns"


def test_no_module_over_600_lines():
    long = {str(p.relative_to(PKG.parent)): n for p in PKG.rglob("*.py")
            if (n := len(p.read_text().splitlines())) > 600}
    assert long == {}, long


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
