"""Every examples/NN_name.py runs, and the README's Python example runs as written."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples").glob("[0-9][0-9]_*.py"))


def test_there_are_examples():
    assert EXAMPLES, "no examples found"


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_runs(path, tmp_path):
    r = subprocess.run([sys.executable, str(path)], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr


def _readme_blocks():
    text = (ROOT / "README.md").read_text()
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_readme_python_example(tmp_path):
    blocks = _readme_blocks()
    assert blocks, "the README has no python example"
    r = subprocess.run([sys.executable, "-c", blocks[0]], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr


def test_readme_self_contained_examples_run(tmp_path):
    """Every README Python block that imports gazectl itself runs as written (from the repository
    root, where the README's relative paths point)."""
    blocks = [b for b in _readme_blocks() if "import gazectl" in b]
    assert len(blocks) >= 4
    for b in blocks:
        r = subprocess.run([sys.executable, "-c", b], cwd=ROOT, capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, b + r.stdout + r.stderr
