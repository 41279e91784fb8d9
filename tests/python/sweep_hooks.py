"""Runners for the sweep tests: picklable module-level functions that wrap ``run_one``.

The worker processes find this module on the path the test process passes them (spawn). Each call
appends its run id to a file in ``$GAZECTL_TEST_CALLS`` (one file per process), so the test can
count the calls made in any process; ``$GAZECTL_TEST_INTERRUPT_AFTER`` = k makes the runner raise
KeyboardInterrupt once k calls have been made over all processes.
"""

from __future__ import annotations

import os
from pathlib import Path

from gazectl.sweep import RunRow, RunSpec, run_one


def _calls_dir() -> Path:
    return Path(os.environ["GAZECTL_TEST_CALLS"])


def calls(directory: Path) -> list:
    """Every run id recorded in ``directory`` (over all processes)."""
    out = []
    for p in sorted(Path(directory).glob("calls-*.txt")):
        out += [line for line in p.read_text().split() if line]
    return out


def counting_runner(run: RunSpec) -> RunRow:
    d = _calls_dir()
    limit = os.environ.get("GAZECTL_TEST_INTERRUPT_AFTER")
    if limit is not None and len(calls(d)) >= int(limit):
        raise KeyboardInterrupt(f"test interrupt after {limit} runs")
    row = run_one(run)
    with (d / f"calls-{os.getpid()}.txt").open("a") as f:
        f.write(run.run_id + "\n")
    return row
