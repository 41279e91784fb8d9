"""The README's IGazeControl table lists every call the server's fronts serve (gazectl.serve.rpc.METHODS),
each beside the IGazeControl method it stands for, and nothing that is not served."""

import re
from pathlib import Path

from gazectl.serve.rpc import METHODS

README = Path(__file__).resolve().parents[2] / "README.md"


def test_the_igazecontrol_table_is_the_call_table():
    text = README.read_text()
    start = text.index("| IGazeControl | gazectl |")
    lines = text[start:].splitlines()[2:]
    rows = lines[: next((i for i, ln in enumerate(lines) if not ln.startswith("|")), len(lines))]
    table = {}
    for r in rows:
        ig, name = [c.strip() for c in r.strip("|").split("|")]
        table[re.sub(r"`", "", name)] = ig
    assert set(table) == set(METHODS), (set(METHODS) ^ set(table))
    assert all(table[k] == v[1] for k, v in METHODS.items())
