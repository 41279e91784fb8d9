"""Benchmark of gazectl's algebraic gaze IK against numerical solvers of the same problem.

    python benchmarks/bench_ik.py [--n 2000] [--baseline-n 300] [--baselines ipopt,lm,trf] [--out bench_ik.json]

``run_ik`` measures, in one run and on one set of seeded status-OK iCub targets:

* the C++ core (``benchmarks/bench_ik``, built here with CMake, -O3 -DNDEBUG, unless ``--cpp-bench``
  names a built binary): per-solve latency of ``gazectl::solve``, ``fk``, ``neck_ik`` and
  ``eye_ik``, each call timed alone and in blocks of 64;
* one Python ``model.solve`` call per target (``time.perf_counter_ns`` around each call);
* the batch API ``model.solve_batch`` on a large array: solves/s with every core and with one;
* each numerical baseline of :mod:`baselines` (``benchmarks/baselines.py``) on the first
  ``baseline_n`` targets, cold started from q = 0: latency, success rate, errors by gazectl's FK,
  and whether it found the same solution as gazectl;
* gazectl's own success rate and errors on the same targets.

Nothing here asserts on timings. Missing optional dependencies (scipy, casadi, roboticstoolbox --
``pip install ".[baselines]"`` -- or cmake) make the affected part "skipped" with the reason, never
an exception. Results are medians and tails; machines here are shared, so read the ratios
measured in the same run.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

import baselines as _bl  # benchmarks/baselines.py: benchmarks/ is sys.path[0] when run as a script

FULL_PROBLEM = _bl.FULL_PROBLEM
sample_targets = _bl.sample_targets

__all__ = ["run_ik", "format_table", "machine_info", "build_cpp_bench", "run_cpp_bench", "sample_targets"]

#: two solutions are "the same" (same branch) when no joint differs by more than this [rad]
SAME_SOLUTION_TOL = 1e-6


# ---- helpers -------------------------------------------------------------------------------------
def _pct(x: np.ndarray, scale: float = 1.0) -> Dict[str, float]:
    x = np.asarray(x, dtype=float) * scale
    if x.size == 0:
        return {"p50": float("nan"), "p99": float("nan"), "max": float("nan"), "min": float("nan"),
                "mean": float("nan"), "samples": 0}
    return {
        "p50": float(np.percentile(x, 50)),
        "p99": float(np.percentile(x, 99)),
        "max": float(np.max(x)),
        "min": float(np.min(x)),
        "mean": float(np.mean(x)),
        "samples": int(x.size),
    }


def _max_or_nan(x: np.ndarray) -> float:
    x = np.asarray(x, dtype=float)
    return float(np.max(x)) if x.size else float("nan")


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def _version(mod: str) -> Optional[str]:
    try:
        import importlib

        return str(getattr(importlib.import_module(mod), "__version__", "unknown"))
    except Exception:  # noqa: BLE001
        return None


def machine_info() -> Dict[str, Any]:
    """CPU model, core count, OS, Python and library versions, date (UTC)."""
    from gazectl import __version__

    try:
        affinity = len(os.sched_getaffinity(0))  # type: ignore[attr-defined]
    except (AttributeError, OSError):
        affinity = None
    try:
        load = list(os.getloadavg())
    except (AttributeError, OSError):
        load = None
    return {
        "cpu": _cpu_model(),
        "nproc": os.cpu_count(),
        "nproc_available": affinity,
        "loadavg": load,
        "platform": platform.platform(),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "scipy": _version("scipy"),
        "casadi": _version("casadi"),
        "roboticstoolbox": _version("roboticstoolbox"),
        "gazectl": __version__,
        "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
    }


# ---- C++ benchmark -------------------------------------------------------------------------------
def _source_dir() -> Optional[Path]:
    """The gazectl source tree (with benchmarks/bench_ik.cpp): this file's parent's parent, or
    ``GAZECTL_SOURCE_DIR``."""
    cands: List[Path] = []
    env = os.environ.get("GAZECTL_SOURCE_DIR")
    if env:
        cands.append(Path(env))
    cands.append(Path(__file__).resolve().parents[1])
    for c in cands:
        if (c / "benchmarks" / "bench_ik.cpp").is_file() and (c / "CMakeLists.txt").is_file():
            return c
    return None


def build_cpp_bench(build_dir: Optional[str] = None, source_dir: Optional[str] = None,
                    timeout: float = 600.0) -> Dict[str, Any]:
    """Configure and build ``bench_ik`` with CMake (Release, benchmarks on). Returns
    ``{"path": ...}`` or ``{"skipped": reason}``."""
    cmake = shutil.which("cmake")
    if cmake is None:
        return {"skipped": "cmake not found on PATH"}
    src = Path(source_dir) if source_dir else _source_dir()
    if src is None:
        return {"skipped": "gazectl source tree (benchmarks/bench_ik.cpp) not found; set GAZECTL_SOURCE_DIR"}
    bdir = Path(build_dir) if build_dir else Path(tempfile.mkdtemp(prefix="gazectl_bench_"))
    cfg = [cmake, "-S", str(src), "-B", str(bdir), "-DGAZECTL_BUILD_BENCHMARKS=ON", "-DCMAKE_BUILD_TYPE=Release",
           f"-DPython_EXECUTABLE={sys.executable}"]
    if shutil.which("ninja"):
        cfg += ["-G", "Ninja"]
    try:
        for cmd in (cfg, [cmake, "--build", str(bdir), "--target", "bench_ik"]):
            p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
            if p.returncode != 0:
                tail = (p.stdout + p.stderr).strip().splitlines()[-15:]
                return {"skipped": f"`{' '.join(cmd[:2])} ...` failed (exit {p.returncode}): " + " | ".join(tail)}
    except (OSError, subprocess.TimeoutExpired) as e:
        return {"skipped": f"building bench_ik failed: {type(e).__name__}: {e}"}
    exe = bdir / "benchmarks" / "bench_ik"
    if not exe.is_file():
        return {"skipped": f"build finished but {exe} is missing"}
    return {"path": str(exe), "build_dir": str(bdir), "source_dir": str(src)}


def run_cpp_bench(path: str, n: int = 2000, seed: int = 0, repeats: int = 10, timeout: float = 600.0) -> Dict[str, Any]:
    """Run the bench_ik binary and parse its JSON (times in ns)."""
    try:
        p = subprocess.run([str(path), "--n", str(max(64, int(n))), "--seed", str(int(seed)), "--repeats", str(int(repeats))],
                           capture_output=True, text=True, timeout=timeout)
    except (OSError, subprocess.TimeoutExpired) as e:
        return {"skipped": f"running {path} failed: {type(e).__name__}: {e}"}
    if p.returncode != 0:
        return {"skipped": f"{path} exited with {p.returncode}: {p.stderr.strip()[-500:]}"}
    try:
        out = json.loads(p.stdout)
    except json.JSONDecodeError as e:
        return {"skipped": f"{path} printed invalid JSON: {e}"}
    out["path"] = str(path)
    return out


# ---- the benchmark -------------------------------------------------------------------------------
def _agreement(q: np.ndarray, q_ref: np.ndarray, mask: np.ndarray) -> Dict[str, Any]:
    if not np.any(mask):
        return {"max_abs_dq": float("nan"), "same_solution_fraction": 0.0}
    dq = np.abs(q[mask] - q_ref[mask]).max(axis=1)
    return {"max_abs_dq": float(dq.max()), "same_solution_fraction": float(np.mean(dq <= SAME_SOLUTION_TOL))}


def _summarize_baseline(r: Dict[str, Any], q_ref: np.ndarray) -> Dict[str, Any]:
    if "skipped" in r:
        return {"name": r["name"], "problem": r["problem"], "skipped": r["skipped"]}
    ok = np.asarray(r["success"], dtype=bool)
    s: Dict[str, Any] = {
        "name": r["name"],
        "problem": r["problem"],
        "n": int(ok.size),
        "success_rate": float(ok.mean()) if ok.size else float("nan"),
        "converged_rate": float(np.mean(r["converged"])) if ok.size else float("nan"),
        "success_tol": r["success_tol"],
        "time_us": _pct(r["time"], 1e6),
        "iterations_p50": float(np.median(r["iterations"])) if ok.size else float("nan"),
        "iterations_max": int(np.max(r["iterations"])) if ok.size else 0,
        "max_gaze_error": _max_or_nan(r["gaze_error"][ok]),
        "max_face_error": _max_or_nan(r["face_error"][ok]),
        "max_abs_side_tilt": _max_or_nan(np.abs(r["side_tilt"][ok])),
        "settings": r["settings"],
    }
    if "internal_time" in r and np.any(np.isfinite(r["internal_time"])):
        s["internal_time_us"] = _pct(np.asarray(r["internal_time"])[np.isfinite(r["internal_time"])], 1e6)
    if r["problem"] == FULL_PROBLEM:
        s.update(_agreement(np.asarray(r["q"]), q_ref, ok))
    else:
        s["note"] = "RELAXED problem (gaze ray only): not the same problem, not comparable to gazectl's solution"
    return s


def run_ik(
    n: int = 2000,
    seed: int = 0,
    baselines: Sequence[str] = ("ipopt", "lm", "trf"),
    baseline_n: int = 300,
    out: Optional[str] = None,
    *,
    cpp_bench: Optional[str] = None,
    build_cpp: bool = True,
    cpp_repeats: int = 10,
    batch_n: int = 1_000_000,
    batch_repeats: int = 3,
    model: Any = None,
    verbose: bool = False,
) -> Dict[str, Any]:
    """Measure gazectl's gaze IK (C++ core, Python call, batch) and numerical baselines.

    Args:
        n: number of seeded status-OK targets for the gazectl measurements.
        seed: seed of the targets.
        baselines: names from :data:`baselines.SOLVERS` ("ipopt", "lm", "lm_fd", "trf",
            "rtb" -- the last one solves a RELAXED problem and is reported as such).
        baseline_n: the baselines run on the first ``baseline_n`` of the targets.
        out: write the result as JSON to this path.
        cpp_bench: path to a built ``bench_ik``; if None and ``build_cpp``, it is built with CMake
            into a temporary directory (best effort: failures are reported as skipped).
        batch_n: size of the ``solve_batch`` array (the targets, tiled).
        batch_repeats: best of this many batch runs per thread setting.
        model: the head (default :func:`gazectl.icub`); the C++ benchmark always uses iCub.
    Returns:
        a JSON-serialisable dict; times in microseconds unless the key says otherwise.
    """
    from gazectl import Status, icub

    def log(msg: str) -> None:
        if verbose:
            print(f"[bench] {msg}", file=sys.stderr, flush=True)

    m = icub() if model is None else model
    result: Dict[str, Any] = {"machine": machine_info(), "model": m.name, "n": int(n), "seed": int(seed)}
    log("sampling targets")
    T = sample_targets(m, int(n), int(seed))
    result["targets"] = {
        "distribution": "r U[0.3, 2.0] m from the head centre at q = 0, azimuth U[-40, 40] deg, elevation "
        "U[-25, 25] deg around the forward direction; only gazectl Status.OK targets kept",
        "count": int(T.shape[0]),
    }

    # gazectl's own accuracy on the same targets (errors re-evaluated by the shared FK helper).
    ref = m.solve_batch(T, threads=1)
    ev = _bl.evaluate(m, ref.q, T)
    tol = _bl.SUCCESS_TOL
    g_ok = ((ref.status == int(Status.OK)) & (ev["gaze_error"] <= tol) & (ev["face_error"] <= tol)
            & (np.abs(ev["side_tilt"]) <= tol) & ev["within_limits"] & ev["facing"])
    nb = min(int(baseline_n), T.shape[0])
    result["gazectl_accuracy"] = {
        "success_rate": float(g_ok.mean()),
        "success_rate_baseline_subset": float(g_ok[:nb].mean()) if nb else float("nan"),
        "success_tol": tol,
        "max_gaze_error": float(ev["gaze_error"].max()),
        "max_face_error": float(ev["face_error"].max()),
        "max_abs_side_tilt": float(np.abs(ev["side_tilt"]).max()),
        "max_reported_gaze_error": float(ref.gaze_error.max()),
        "max_reported_face_error": float(ref.face_error.max()),
        "max_reported_abs_side_tilt": float(np.abs(ref.side_tilt).max()),
    }

    # One Python call per target.
    log("python per-call latency")
    targets_list = [np.ascontiguousarray(t) for t in T]
    for t in targets_list[: min(200, len(targets_list))]:
        m.solve(t)
    dt = np.empty(len(targets_list))
    pc = time.perf_counter_ns
    for i, t in enumerate(targets_list):
        t0 = pc()
        m.solve(t)
        dt[i] = pc() - t0
    result["python_solve_us"] = _pct(dt, 1e-3)

    # Batch throughput.
    log(f"batch throughput ({batch_n} targets)")
    batch: Dict[str, Any] = {"n": int(batch_n), "repeats": int(batch_repeats)}
    if batch_n > 0:
        reps = -(-int(batch_n) // T.shape[0])
        big = np.ascontiguousarray(np.tile(T, (reps, 1))[: int(batch_n)])
        for th in (0, 1):
            best = float("inf")
            for _ in range(max(1, int(batch_repeats))):
                t0 = time.perf_counter()
                m.solve_batch(big, threads=th)
                best = min(best, time.perf_counter() - t0)
            batch[f"threads{th}"] = {"best_s": best, "solves_per_s": batch_n / best, "ns_per_solve": best / batch_n * 1e9}
        # Both eyes on the same targets, on every core.
        from gazectl import icub_stereo

        stereo = icub_stereo()
        best = float("inf")
        for _ in range(max(1, int(batch_repeats))):
            t0 = time.perf_counter()
            stereo.solve_batch(big, threads=0)
            best = min(best, time.perf_counter() - t0)
        batch["stereo_threads0"] = {"best_s": best, "solves_per_s": batch_n / best, "ns_per_solve": best / batch_n * 1e9}
        del big
    result["batch"] = batch

    # C++ core.
    log("C++ benchmark")
    cpp: Dict[str, Any]
    path = cpp_bench or os.environ.get("GAZECTL_BENCH_IK")
    with tempfile.TemporaryDirectory(prefix="gazectl_bench_") as tmp:
        build_info: Dict[str, Any] = {}
        if path is None and build_cpp:
            build_info = build_cpp_bench(build_dir=tmp)
            path = build_info.get("path")
        if path is None:
            cpp = {"skipped": build_info.get("skipped", "no bench_ik binary given (cpp_bench=None, build_cpp=False)")}
        elif not Path(path).is_file():
            cpp = {"skipped": f"bench_ik binary {path} not found"}
        else:
            cpp = run_cpp_bench(path, n=n, seed=seed, repeats=cpp_repeats)
            if "skipped" not in cpp:
                cpp["note"] = ("targets drawn by the C++ benchmark's own RNG (std::mt19937_64): same distribution "
                               "and filter as the Python targets, not the same points")
        if build_info.get("path"):
            cpp["built_from"] = build_info["source_dir"]
            cpp["path"] = "(temporary build, removed) " + str(path)
    result["cpp"] = cpp
    cpp_p50_us = cpp["solve"]["single"]["p50"] * 1e-3 if "solve" in cpp else None
    cpp_block_us = cpp["solve"]["block64"]["p50"] * 1e-3 if "solve" in cpp else None

    # Baselines.
    py_p50 = result["python_solve_us"]["p50"]
    Tb = T[:nb]
    out_bl: List[Dict[str, Any]] = []
    for name in baselines:
        log(f"baseline {name} on {nb} targets")
        r = _bl.run_baseline(name, m, Tb)
        s = _summarize_baseline(r, ref.q[:nb])
        if "skipped" not in s:
            p50 = s["time_us"]["p50"]
            s["ratio_p50_vs_python_call"] = p50 / py_p50 if py_p50 > 0 else float("nan")
            s["ratio_p50_vs_cpp_single"] = p50 / cpp_p50_us if cpp_p50_us else None
            s["ratio_p50_vs_cpp_block64"] = p50 / cpp_block_us if cpp_block_us else None
        out_bl.append(s)
    result["baselines"] = out_bl
    result["baseline_n"] = nb

    if out:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        with open(out, "w") as f:
            json.dump(result, f, indent=2, default=_json_default)
    return result


def _json_default(o: Any) -> Any:
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


# ---- report --------------------------------------------------------------------------------------
def _us(x: Optional[float]) -> str:
    if x is None or not np.isfinite(x):
        return "-"
    return f"{x:.3f}" if x < 10 else (f"{x:.1f}" if x < 1000 else f"{x:,.0f}")


def _e(x: Optional[float]) -> str:
    return "-" if x is None or not np.isfinite(x) else f"{x:.1e}"


def _ratio(x: Optional[float]) -> str:
    return "-" if x is None or not np.isfinite(x) else (f"{x:.1f}x" if x < 100 else f"{x:,.0f}x")


def format_table(result: Dict[str, Any]) -> str:
    """A Markdown report of :func:`run_ik`'s result."""
    L: List[str] = []
    mi = result.get("machine", {})
    L.append(f"Gaze IK benchmark -- model {result.get('model')}, {result.get('n')} status-OK targets (seed "
             f"{result.get('seed')}); baselines on the first {result.get('baseline_n')}, cold start q = 0.")
    L.append(f"Machine: {mi.get('cpu')}, {mi.get('nproc')} cores, Python {mi.get('python')}, numpy "
             f"{mi.get('numpy')}, scipy {mi.get('scipy')}, casadi {mi.get('casadi')}, {mi.get('date')}, "
             f"load {mi.get('loadavg')}.")
    L.append("")
    L.append("| solver | problem | N | success | p50 [us] | p99 [us] | max [us] | max gaze err [rad] | "
             "max face err [rad] | max abs side tilt [rad] | same solution as gazectl | p50 / gazectl Python call "
             "| p50 / gazectl C++ |")
    L.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    acc = result.get("gazectl_accuracy", {})
    cpp = result.get("cpp", {})
    if "solve" in cpp:
        for kind, label in (("single", "each call timed"), ("block64", "blocks of 64")):
            s = cpp["solve"][kind]
            ca = cpp.get("accuracy", {})
            L.append(f"| gazectl C++ `solve` ({label}) | gaze5 | {cpp.get('n')} | - | {_us(s['p50'] * 1e-3)} | "
                     f"{_us(s['p99'] * 1e-3)} | {_us(s['max'] * 1e-3)} | {_e(ca.get('max_gaze_error'))} | "
                     f"{_e(ca.get('max_face_error'))} | {_e(ca.get('max_abs_side_tilt'))} | (itself) | - | - |")
    else:
        L.append(f"| gazectl C++ `solve` | gaze5 | - | - | not run: {cpp.get('skipped', '?')} | | | | | | | | |")
    p = result.get("python_solve_us", {})
    L.append(f"| gazectl Python `model.solve` | gaze5 | {p.get('samples')} | {acc.get('success_rate', float('nan')):.1%} | "
             f"{_us(p.get('p50'))} | {_us(p.get('p99'))} | {_us(p.get('max'))} | {_e(acc.get('max_gaze_error'))} | "
             f"{_e(acc.get('max_face_error'))} | {_e(acc.get('max_abs_side_tilt'))} | (itself) | 1.0x | "
             f"{_ratio(p.get('p50') / (cpp['solve']['single']['p50'] * 1e-3)) if 'solve' in cpp else '-'} |")
    for s in result.get("baselines", []):
        if "skipped" in s:
            L.append(f"| {s['name']} | {s['problem']} | - | skipped: {s['skipped']} | | | | | | | | | |")
            continue
        t = s["time_us"]
        same = (f"{s['same_solution_fraction']:.1%} (max dq {_e(s['max_abs_dq'])})" if "same_solution_fraction" in s
                else "n/a (relaxed)")
        rel = s["problem"] != FULL_PROBLEM
        L.append(f"| {s['name']}{' **(RELAXED: gaze ray only)**' if rel else ''} | {s['problem']} | {s['n']} | "
                 f"{s['success_rate']:.1%} | {_us(t['p50'])} | {_us(t['p99'])} | {_us(t['max'])} | "
                 f"{_e(s['max_gaze_error'])} | {_e(s['max_face_error']) if not rel else '(not imposed)'} | "
                 f"{_e(s['max_abs_side_tilt']) if not rel else '(not imposed)'} | {same} | "
                 f"{_ratio(s.get('ratio_p50_vs_python_call'))} | {_ratio(s.get('ratio_p50_vs_cpp_single'))} |")
    L.append("")
    L.append(f"Success: converged, every residual angle <= {acc.get('success_tol', _bl.SUCCESS_TOL):g} rad (by "
             f"gazectl's FK), within limits, facing the target. Same solution: max |q - q_gazectl| <= "
             f"{SAME_SOLUTION_TOL:g} rad over the successes.")
    notes = []
    for s in result.get("baselines", []):
        if "skipped" in s:
            continue
        st = s.get("settings", {})
        d = f"- {s['name']}: " + "; ".join(f"{k}: {v}" for k, v in st.items() if k not in ("extra_options",))
        d += f"; iterations p50 {s['iterations_p50']:g}, max {s['iterations_max']}"
        if "internal_time_us" in s:
            d += f"; IPOPT's own t_wall_total p50 {_us(s['internal_time_us']['p50'])} us"
        notes.append(d)
    if notes:
        L.append("")
        L.append("Baseline settings:")
        L.extend(notes)

    if "solve" in cpp:
        L.append("")
        L.append(f"C++ core (`{cpp.get('path')}`, {cpp.get('compiler')}, -O3, NDEBUG={cpp.get('ndebug')}; "
                 f"clock overhead p50 {cpp['timer_overhead']['p50']:.0f} ns, included in 'each call' numbers; "
                 f"{cpp.get('note', '')}):")
        L.append("")
        L.append("| function | each call p50 [ns] | p99 [ns] | max [ns] | blocks of 64 p50 [ns/call] | p99 | max |")
        L.append("|---|---|---|---|---|---|---|")
        for fn in ("solve", "solve_stereo", "fk", "neck_ik", "eye_ik"):
            if fn not in cpp:
                continue
            a, b = cpp[fn]["single"], cpp[fn]["block64"]
            L.append(f"| {fn} | {a['p50']:.0f} | {a['p99']:.0f} | {a['max']:,.0f} | {b['p50']:.0f} | {b['p99']:.0f} | "
                     f"{b['max']:,.0f} |")
    b = result.get("batch", {})
    if "threads0" in b:
        L.append("")
        L.append(f"Batch `solve_batch` on {b['n']:,} targets (best of {b['repeats']}): threads=0 (all "
                 f"{mi.get('nproc')} cores) {b['threads0']['solves_per_s'] / 1e6:.2f} M solves/s "
                 f"({b['threads0']['ns_per_solve']:.0f} ns/solve); threads=1 "
                 f"{b['threads1']['solves_per_s'] / 1e6:.2f} M solves/s ({b['threads1']['ns_per_solve']:.0f} ns/solve).")
        if "stereo_threads0" in b:
            L.append(f"Stereo `StereoHead.solve_batch` (both eyes, all cores) on the same targets: "
                     f"{b['stereo_threads0']['solves_per_s'] / 1e6:.2f} M solves/s "
                     f"({b['stereo_threads0']['ns_per_solve']:.0f} ns/solve).")
    return "\n".join(L)


def main(argv: Optional[Sequence[str]] = None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description="gaze IK latency and throughput against numerical solvers")
    ap.add_argument("--n", type=int, default=2000, help="targets for the per-call latency (default 2000)")
    ap.add_argument("--batch-n", type=int, default=1_000_000, help="targets for the batch throughput")
    ap.add_argument("--baseline-n", type=int, default=300, help="targets for each numerical baseline")
    ap.add_argument("--baselines", default="ipopt,lm,trf", help="comma list of ipopt, lm, lm_fd, trf, rtb (empty: none)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cpp-bench", help="a built bench_ik binary (default: build one with CMake into a temporary folder)")
    ap.add_argument("--out", help="write the results as JSON")
    a = ap.parse_args(argv)
    names = tuple(b for b in a.baselines.split(",") if b)
    result = run_ik(n=a.n, seed=a.seed, baselines=names, baseline_n=a.baseline_n, out=a.out, batch_n=a.batch_n,
                    cpp_bench=a.cpp_bench, verbose=True)
    print(format_table(result))
    if a.out:
        print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
