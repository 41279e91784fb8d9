"""Wall time of the main job, ``gazectl paper`` (and of one ``gazectl simulate``), as a user runs it.

    python benchmarks/bench_paper.py [--repeats 5] [--out bench_paper.json] [--src src]
                                     [--baseline-src OTHER/src] [--simulate paper-step]

Each repeat runs the command in a fresh process (interpreter start, imports, the simulations, the
metrics, every figure and data file) into a fresh temporary folder, and times it with
``time.perf_counter``. Reported: median, min, max and every sample [s], the files written (count
and names), the CPU time of the process and its workers [s] and the machine's load. By default the
installed gazectl runs; ``--src`` puts a source tree's ``src`` first on ``PYTHONPATH`` instead
(its compiled modules copied there). With ``--baseline-src``, the same commands also run on another
source tree (its ``src`` folder, put first on ``PYTHONPATH``; its compiled modules must be there),
interleaved with this one, and the ratio of the medians is reported: both are measured in the same
run, on the same machine, under the same load.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence


def _env(src: Optional[str]) -> Dict[str, str]:
    env = dict(os.environ)
    env["MPLBACKEND"] = "Agg"
    if src is not None:
        env["PYTHONPATH"] = str(Path(src).resolve()) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def run_once(args: Sequence[str], src: Optional[str]) -> Dict[str, Any]:
    """One timed run of ``python -m gazectl.cli ARGS --out TMP``: wall time [s] and the files."""
    with tempfile.TemporaryDirectory(prefix="gazectl_bench_paper_") as tmp:
        out = Path(tmp) / "out"
        cmd = [sys.executable, "-m", "gazectl.cli", *args, "--out", str(out)]
        c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        p = subprocess.run(cmd, capture_output=True, text=True, env=_env(src), timeout=900)
        wall = time.perf_counter() - t0
        c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
        if p.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}): {p.stderr[-2000:]}")
        files = sorted(str(f.relative_to(out)) for f in out.rglob("*") if f.is_file())
        size = sum(f.stat().st_size for f in out.rglob("*") if f.is_file())
    return {"wall_s": wall, "cpu_s": cpu, "files": files, "bytes": size}


def _stats(runs: List[Dict[str, Any]]) -> Dict[str, Any]:
    x = [r["wall_s"] for r in runs]
    return {"median_s": statistics.median(x), "min_s": min(x), "max_s": max(x), "samples_s": x,
            "cpu_median_s": statistics.median(r["cpu_s"] for r in runs), "cpu_samples_s": [r["cpu_s"] for r in runs]}


def bench(args: Sequence[str], repeats: int, baseline_src: Optional[str], src: Optional[str] = None) -> Dict[str, Any]:
    """Time ``args`` ``repeats`` times (and on the baseline tree, interleaved)."""
    ours: List[Dict[str, Any]] = []
    base: List[Dict[str, Any]] = []
    for _ in range(repeats):
        ours.append(run_once(args, src))
        if baseline_src:
            base.append(run_once(args, baseline_src))
    res: Dict[str, Any] = {"command": ["gazectl", *args], "this_tree": {"src": src or "(installed)", **_stats(ours)},
                           "files": ours[-1]["files"], "file_count": len(ours[-1]["files"]),
                           "bytes": ours[-1]["bytes"]}
    if baseline_src:
        b = _stats(base)
        res["baseline_tree"] = {"src": str(baseline_src), **b, "file_count": len(base[-1]["files"]),
                                "bytes": base[-1]["bytes"], "same_file_names": base[-1]["files"] == ours[-1]["files"]}
        res["speedup_median"] = b["median_s"] / res["this_tree"]["median_s"]
    return res


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="runs per command and tree (default 5)")
    ap.add_argument("--src", help="run this src folder instead of the installed gazectl")
    ap.add_argument("--baseline-src", help="another source tree's src folder to time the same way, interleaved")
    ap.add_argument("--simulate", default="paper-step", help="the scenario of the timed `gazectl simulate` ('' : skip)")
    ap.add_argument("--out", type=Path, default=Path("bench_paper.json"), help="JSON output (default bench_paper.json)")
    a = ap.parse_args(argv)
    if a.repeats < 1:
        ap.error(f"--repeats must be >= 1, got {a.repeats}")
    try:
        load = list(os.getloadavg())
    except OSError:
        load = None
    result: Dict[str, Any] = {
        "benchmark": "bench_paper",
        "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "machine": {"platform": platform.platform(), "python": sys.version.split()[0], "nproc": os.cpu_count(),
                    "loadavg_before": load},
        "repeats": a.repeats,
        "paper": bench(["paper", "--no-progress"], a.repeats, a.baseline_src, a.src),
    }
    if a.simulate:
        result["simulate"] = bench(["simulate", a.simulate, "--profile", "tuned"], a.repeats, a.baseline_src, a.src)
    try:
        result["machine"]["loadavg_after"] = list(os.getloadavg())
    except OSError:
        pass
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(result, indent=2) + "\n")
    for key in ("paper", "simulate"):
        if key not in result:
            continue
        r = result[key]
        line = (f"{' '.join(r['command'])}: median {r['this_tree']['median_s']:.2f} s "
                f"(min {r['this_tree']['min_s']:.2f}, max {r['this_tree']['max_s']:.2f}; CPU "
                f"{r['this_tree']['cpu_median_s']:.1f} s), {r['file_count']} files")
        if "baseline_tree" in r:
            line += (f"; baseline tree median {r['baseline_tree']['median_s']:.2f} s (CPU "
                     f"{r['baseline_tree']['cpu_median_s']:.1f} s), "
                     f"{r['baseline_tree']['file_count']} files, speedup {r['speedup_median']:.2f}x")
        print(line)
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
