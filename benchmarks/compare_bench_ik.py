"""Two (or more) bench_ik binaries, alternated in one run: the medians of what each measured.

    python benchmarks/compare_bench_ik.py OLD/bench_ik NEW/bench_ik [--rounds 16] [--out compare.json]

Each round runs every binary once (``--n 2000 --repeats 5``), in turn, so that all of them see the
same machine load; the report is, per binary, the median over the rounds of the solve's block64 and
single-call p50, of the libm floor and of ``solve_over_floor``, and of the other functions' block64
p50. Build a baseline from another commit with

    git worktree add ../base <commit>
    cmake -S ../base -B ../base/build -DGAZECTL_BUILD_BENCHMARKS=ON && cmake --build ../base/build --target bench_ik

The machines are shared and noisy (a whole run can land on a slow phase): compare the medians of
one run, not absolute times across runs.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from typing import Any, Dict, List

FUNCTIONS = ("solve", "solve_levelled", "solve_direction", "solve_stereo", "neck_ik", "neck_ik_1pass", "eye_ik", "fk")


def run_once(binary: str, n: int, repeats: int) -> Dict[str, Any]:
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "bench_ik.json")
        subprocess.run([os.path.abspath(binary), "--n", str(n), "--repeats", str(repeats), "--out", out], check=True,
                       stdout=subprocess.DEVNULL)
        with open(out) as f:
            return json.load(f)


def summarize(runs: List[Dict[str, Any]]) -> Dict[str, Any]:
    med = statistics.median
    ratio = [r["solve_over_floor"]["block64"] for r in runs]
    return {
        "rounds": len(runs),
        "solve_over_floor_block64": {"median": med(ratio), "min": min(ratio), "max": max(ratio)},
        "solve_over_floor_single": med(r["solve_over_floor"]["single"] for r in runs),
        "floor_block64_p50_ns": med(r["floor"]["block64_p50"] for r in runs),
        "floor_single_p50_ns": med(r["floor"]["single_p50"] for r in runs),
        "solve_single_p50_ns": med(r["solve"]["single"]["p50"] for r in runs),
        "block64_p50_ns": {k: med(r[k]["block64"]["p50"] for r in runs) for k in FUNCTIONS if k in runs[0]},
        "accuracy": runs[0].get("accuracy"),
        "cpu": runs[0].get("cpu"),
        "compiler": runs[0].get("compiler"),
    }


def main(argv: List[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("binaries", nargs="+", help="bench_ik executables")
    ap.add_argument("--rounds", type=int, default=16)
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out", help="write the report as JSON here (else stdout)")
    a = ap.parse_args(argv)
    if a.rounds < 1:
        ap.error("--rounds must be >= 1")
    for b in a.binaries:
        if not (os.path.isfile(b) and os.access(b, os.X_OK)):
            ap.error(f"not an executable: {b}")
    runs: Dict[str, List[Dict[str, Any]]] = {b: [] for b in a.binaries}
    for _ in range(a.rounds):
        for b in a.binaries:
            runs[b].append(run_once(b, a.n, a.repeats))
    report = {"tool": "compare_bench_ik", "n": a.n, "repeats": a.repeats,
              "binaries": {b: summarize(r) for b, r in runs.items()}}
    for b, s in report["binaries"].items():
        r = s["solve_over_floor_block64"]
        print(f"{b}: solve block64 p50 {s['block64_p50_ns']['solve']:.1f} ns, floor {s['floor_block64_p50_ns']:.1f} ns, "
              f"solve/floor median {r['median']:.3f} (min {r['min']:.3f}, max {r['max']:.3f}); "
              f"single solve/floor {s['solve_over_floor_single']:.3f}", file=sys.stderr)
    text = json.dumps(report, indent=1)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text + "\n")
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
