"""Batch IK throughput against the single-call C++ solve, measured in one run.

    python benchmarks/bench_batch.py [--n 200000] [--repeats 9] [--bench-ik PATH] [--out bench_batch.json]

* ``HeadModel.solve_batch`` (and ``StereoHead.solve_batch``) on N seeded targets with threads=1
  and threads=2 (the reusable pool), the repeats interleaved so both see the same machine load:
  solves/s from the median (p50) time per call, and per core (/ threads);
* the C++ single-call solve from ``bench_ik`` in the same run (built with CMake unless
  ``--bench-ik`` names a built binary): solves/s = 1e9 / p50 ns, single calls and blocks of 64;
* the ratios: batch per-core rate / C++ single-call rate, and the 2-thread / 1-thread scaling.
  The process CPU time of each call is recorded too: on a machine whose cores other work shares,
  solves per CPU-second is the per-core rate the wall clock cannot show (CPU / wall < threads
  means the threads did not get their cores).

Targets: as bench_ik (0.3-2 m from the head centre, azimuth +-40 deg, elevation +-25 deg), those
the solve reports ok. The machine is shared and noisy: compare the ratios of one run.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from typing import Any, Dict, List

import numpy as np

import gazectl
from bench_ik import build_cpp_bench, run_cpp_bench  # benchmarks/ is sys.path[0] when run as a script


def targets(model: gazectl.HeadModel, n: int, seed: int) -> np.ndarray:
    """n seeded targets [m] the solve reports ok (bench_ik's distribution)."""
    rng = np.random.default_rng(seed)
    T0 = model.fk(np.zeros(5))["head_center"]
    c, fwd, up = T0[:3, 3], T0[:3, 2], model.up
    fwd = fwd - (fwd @ up) * up
    fwd /= np.linalg.norm(fwd)
    lat = np.cross(up, fwd)
    out: List[np.ndarray] = []
    have = 0
    while have < n:
        m = 2 * (n - have) + 16
        r = rng.uniform(0.3, 2.0, m)
        az = np.radians(rng.uniform(-40, 40, m))
        el = np.radians(rng.uniform(-25, 25, m))
        d = (np.cos(el) * np.cos(az))[:, None] * fwd + (np.cos(el) * np.sin(az))[:, None] * lat + np.sin(el)[:, None] * up
        T = c + r[:, None] * d
        T = T[model.solve_batch(T, threads=1).status == int(gazectl.Status.OK)]
        out.append(T)
        have += len(T)
    return np.ascontiguousarray(np.concatenate(out)[:n])


def timing(times: List[float], cpu: List[float], n: int, threads: int) -> Dict[str, Any]:
    p50 = statistics.median(times)
    cpu50 = statistics.median(cpu)
    return {
        "cpu_p50_s": cpu50,
        "cpu_over_wall": cpu50 / p50,
        "solves_per_cpu_s": n / cpu50,
        "threads": threads,
        "p50_s": p50,
        "min_s": min(times),
        "max_s": max(times),
        "repeats": len(times),
        "solves_per_s": n / p50,
        "solves_per_s_per_core": n / p50 / threads,
    }


def main(argv: List[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=200_000, help="targets per batch call")
    ap.add_argument("--repeats", type=int, default=9, help="timed calls per configuration (interleaved)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--bench-ik", default=None, help="a built bench_ik binary (default: build one with CMake)")
    ap.add_argument("--build-dir", default=None, help="where to build bench_ik")
    ap.add_argument("--out", default=None, help="write the JSON here (default: stdout)")
    a = ap.parse_args(argv)
    if a.n < 4096 or a.repeats < 1:
        ap.error("need --n >= 4096 (smaller batches run on one thread) and --repeats >= 1")

    model = gazectl.icub()
    stereo = gazectl.icub_stereo()
    T = targets(model, a.n, a.seed)
    ref = model.solve_batch(T, threads=1)
    assert np.array_equal(model.solve_batch(T, threads=2).q, ref.q), "threads=2 must give the same angles"

    one: Dict[int, List[float]] = {1: [], 2: []}
    two: Dict[int, List[float]] = {1: [], 2: []}
    one_cpu: Dict[int, List[float]] = {1: [], 2: []}
    two_cpu: Dict[int, List[float]] = {1: [], 2: []}
    for th in (1, 2):  # warm-up (creates the pool's worker once)
        model.solve_batch(T, threads=th)
    for _ in range(a.repeats):
        for th in (1, 2):
            t0, c0 = time.perf_counter(), time.process_time()
            model.solve_batch(T, threads=th)
            one[th].append(time.perf_counter() - t0)
            one_cpu[th].append(time.process_time() - c0)
            t0, c0 = time.perf_counter(), time.process_time()
            stereo.solve_batch(T, threads=th)
            two[th].append(time.perf_counter() - t0)
            two_cpu[th].append(time.process_time() - c0)

    if a.bench_ik:
        exe: Dict[str, Any] = {"path": a.bench_ik}
    else:
        exe = build_cpp_bench(build_dir=a.build_dir)
    cpp = run_cpp_bench(exe["path"], n=2000, seed=a.seed, repeats=5) if "path" in exe else exe

    res: Dict[str, Any] = {
        "tool": "bench_batch",
        "n": a.n,
        "repeats": a.repeats,
        "cpus": os.cpu_count(),
        "loadavg": list(os.getloadavg()),
        "thread_pool_workers": int(gazectl._core.thread_pool_size()),
        "solve_batch": {str(th): timing(one[th], one_cpu[th], a.n, th) for th in (1, 2)},
        "stereo_solve_batch": {str(th): timing(two[th], two_cpu[th], a.n, th) for th in (1, 2)},
    }
    res["scaling_2_over_1"] = res["solve_batch"]["2"]["solves_per_s"] / res["solve_batch"]["1"]["solves_per_s"]
    res["stereo_scaling_2_over_1"] = (
        res["stereo_solve_batch"]["2"]["solves_per_s"] / res["stereo_solve_batch"]["1"]["solves_per_s"]
    )
    if "solve" in cpp:
        single = 1e9 / cpp["solve"]["single"]["p50"]
        block = 1e9 / cpp["solve"]["block64"]["p50"]
        res["cpp_solve"] = {"single_p50_ns": cpp["solve"]["single"]["p50"], "block64_p50_ns": cpp["solve"]["block64"]["p50"],
                            "single_solves_per_s": single, "block64_solves_per_s": block}
        res["cpp_floor"] = cpp.get("floor")
        for th in ("1", "2"):
            res["solve_batch"][th]["per_core_over_cpp_single"] = res["solve_batch"][th]["solves_per_s_per_core"] / single
            res["solve_batch"][th]["per_core_over_cpp_block64"] = res["solve_batch"][th]["solves_per_s_per_core"] / block
            res["solve_batch"][th]["per_cpu_s_over_cpp_single"] = res["solve_batch"][th]["solves_per_cpu_s"] / single
    else:
        res["cpp_solve"] = {"skipped": cpp.get("skipped", "bench_ik unavailable")}
    text = json.dumps(res, indent=2)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
