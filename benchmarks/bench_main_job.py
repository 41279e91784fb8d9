"""The main job as a user meets it (issue 22, item 5): ``gazectl paper``, and with ``--install`` a
fresh ``pip install .`` followed by ``gazectl paper``.

    python benchmarks/bench_main_job.py [--repeats 3] [--baseline-src OTHER/src] [--paper-formats png]
                                        [--install] [--install-repeats 3] [--install-baseline REV]
                                        [--out benchmarks/results/bench_main_job.json]

``gazectl paper``: :func:`bench_paper.bench` (each run a fresh process into a fresh folder: median,
min, max, every sample, CPU time of the process and its workers; ``--baseline-src`` runs another
source tree interleaved and gives the ratio of the medians).

``--paper-formats F``: ``gazectl paper`` and ``gazectl paper --formats F`` in turn, ``--repeats``
each: the figure formats' cost, in one run.

``--install``: each sample clones this repository's committed ``HEAD`` (``git clone``, so nothing
uncommitted and no earlier build folder comes along) into a scratch folder, makes a fresh venv
(without the system's site-packages) and times ``pip install .`` there (build isolation: pip
installs the build requirements into its own environment, then scikit-build-core configures and
compiles), then the first ``gazectl paper`` of that venv. One unrecorded install first warms
pip's cache (downloads and wheels), as a user's second install would find it; the samples are the
installs after it (the warm-up is kept in the JSON, not counted). Reported per sample: the install,
the paper run and their sum [s], the CPU time of the install's processes, each compiled file's time
from the build's ``.ninja_log`` (start, end [s]; on a shared machine they include waiting for a
core), and a speed probe taken just before it (:func:`speed_probe`: the machine's phase). ``--install-baseline REV`` clones
that commit too and times it the same way, interleaved, for a ratio measured in the same run.

The JSON holds the commands, the samples, their medians and the machine (:func:`_results.finish`).
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Dict, List, Optional

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _results import finish  # noqa: E402
from bench_paper import _stats, bench, run_once  # noqa: E402

REPO = Path(__file__).resolve().parent.parent

#: The issue's targets, on its (slower) machine: ``gazectl paper`` and a fresh install plus the paper.
PAPER_TARGET_S, INSTALL_TARGET_S = 5.0, 120.0


def speed_probe(repeats: int = 3) -> float:
    """The machine's single-core speed just now: the best of ``repeats`` timings [s] of a fixed
    pure-Python workload (~0.1 s on a fast phase of the 2-core box). The shared machines change
    speed by 2x within minutes; a sample's probe says which phase it ran in, and a time over its
    probe travels between phases better than the time alone."""
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        acc = 0
        for i in range(3_000_000):
            acc += (i * i) % 7
        best = min(best, time.perf_counter() - t0)
    return best


def _run(cmd: List[str], cwd: Path, env: Optional[Dict[str, str]] = None, timeout: float = 3600) -> float:
    """Runs ``cmd`` (failing loudly); its wall time [s]."""
    t0 = time.perf_counter()
    p = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stdout[-2000:]}\n{p.stderr[-4000:]}")
    return time.perf_counter() - t0


def _ninja_log(build: Path) -> Dict[str, List[float]]:
    """Each output of the build's last ninja run: [start, end] [s]."""
    logs = list(build.glob("build/*/.ninja_log"))
    if not logs:
        return {}
    out: Dict[str, List[float]] = {}
    for line in logs[0].read_text().splitlines():
        parts = line.split("\t")
        if line.startswith("#") or len(parts) < 4:
            continue
        name = parts[3].split("/")[-1] if "nanobind" in parts[3] else parts[3]
        out[name] = [int(parts[0]) / 1000.0, int(parts[1]) / 1000.0]
    return out


def install_once(rev: str, scratch: Path, python: str) -> Dict[str, Any]:
    """A fresh clone of ``rev``, a fresh venv, ``pip install .``, then ``gazectl paper`` [s]."""
    src, venv, out = scratch / "src", scratch / "venv", scratch / "out"
    _run(["git", "clone", "--quiet", "--no-hardlinks", str(REPO), str(src)], scratch)
    _run(["git", "checkout", "--quiet", "--detach", rev], src)
    _run([python, "-m", "venv", str(venv)], scratch)
    bin_ = venv / "bin"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")}
    env["PATH"] = str(bin_) + os.pathsep + env.get("PATH", "")
    env["MPLBACKEND"] = "Agg"
    probe = speed_probe()
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t_install = _run([str(bin_ / "pip"), "install", "-q", "--disable-pip-version-check", "."], src, env)
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t_paper = _run([str(bin_ / "gazectl"), "paper", "--no-progress", "--out", str(out)], scratch, env)
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=src, capture_output=True, text=True).stdout.strip()
    return {"commit": commit, "probe_s": probe, "install_s": t_install, "paper_s": t_paper, "total_s": t_install + t_paper,
            "install_cpu_s": (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime),
            "files": sum(1 for f in out.rglob("*") if f.is_file()), "ninja_log": _ninja_log(src)}


def _summary(samples: List[Dict[str, Any]]) -> Dict[str, Any]:
    med = {k: statistics.median(s[k] for s in samples) for k in ("install_s", "paper_s", "total_s", "install_cpu_s")}
    return {"commit": samples[0]["commit"], **{f"median_{k}": v for k, v in med.items()}, "samples": samples}


def bench_install(repeats: int, baseline: Optional[str], python: str) -> Dict[str, Any]:
    """``repeats`` fresh installs of HEAD (and of ``baseline``, interleaved) after one warm-up."""
    revs = ["HEAD"] + ([baseline] if baseline else [])
    runs: Dict[str, List[Dict[str, Any]]] = {r: [] for r in revs}
    warmups: Dict[str, Dict[str, Any]] = {}
    with tempfile.TemporaryDirectory(prefix="gazectl_bench_install_") as tmp:
        for k in range(repeats + 1):
            for rev in revs:
                scratch = Path(tmp) / f"{k}-{len(runs[rev])}-{rev.replace('/', '_')}"
                scratch.mkdir()
                r = install_once(rev, scratch, python)
                shutil.rmtree(scratch, ignore_errors=True)
                print(f"install {rev} ({r['commit'][:8]}){' [warm-up, not counted]' if k == 0 else ''}: "
                      f"pip install {r['install_s']:.1f} s, gazectl paper {r['paper_s']:.1f} s "
                      f"(speed probe {r['probe_s']:.3f} s)", flush=True)
                if k > 0:
                    runs[rev].append(r)
                else:
                    warmups[rev] = r
    res: Dict[str, Any] = {"command": "git clone; python -m venv; pip install .; gazectl paper --no-progress",
                           "python": subprocess.run([python, "-c", "import sys; print(sys.version.split()[0])"], capture_output=True,
                                                     text=True).stdout.strip(), "repeats": repeats, "this_tree": _summary(runs["HEAD"])}
    res["this_tree"]["warmup_not_counted"] = warmups["HEAD"]
    if baseline:
        res["baseline_tree"] = {"rev": baseline, **_summary(runs[baseline]), "warmup_not_counted": warmups[baseline]}
        res["speedup_median_total"] = res["baseline_tree"]["median_total_s"] / res["this_tree"]["median_total_s"]
        res["speedup_median_install"] = (res["baseline_tree"]["median_install_s"]
                                         / res["this_tree"]["median_install_s"])
    return res


def bench_formats(formats: str, repeats: int, src: Optional[str]) -> Dict[str, Any]:
    """``gazectl paper`` (PNG and SVG) and ``gazectl paper --formats FORMATS``, interleaved,
    ``repeats`` each, a speed probe before each pair: what the figure formats cost."""
    default: List[Dict[str, Any]] = []
    other: List[Dict[str, Any]] = []
    probes: List[float] = []
    for _ in range(repeats):
        probes.append(speed_probe())
        default.append(run_once(["paper", "--no-progress"], src))
        other.append(run_once(["paper", "--no-progress", "--formats", formats], src))
    d, o = _stats(default), _stats(other)
    return {"formats": formats, "probes_s": probes, "default_png_svg": {**d, "file_count": len(default[-1]["files"])},
            "other": {**o, "file_count": len(other[-1]["files"])}, "ratio_median": d["median_s"] / o["median_s"],
            "ratio_cpu_median": d["cpu_median_s"] / o["cpu_median_s"]}


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="gazectl paper runs per tree (default 3)")
    ap.add_argument("--src", help="run this src folder instead of the installed gazectl")
    ap.add_argument("--baseline-src", help="another source tree's src folder, timed interleaved")
    ap.add_argument("--paper-formats", help="also time `gazectl paper --formats THESE` against the default "
                    "(PNG and SVG), interleaved, --repeats each")
    ap.add_argument("--install", action="store_true", help="also time fresh installs (minutes each)")
    ap.add_argument("--install-repeats", type=int, default=3, help="fresh installs counted (default 3)")
    ap.add_argument("--install-baseline", help="a commit installed the same way, interleaved")
    ap.add_argument("--python", default=sys.executable, help="the interpreter of the fresh venvs")
    ap.add_argument("--out", default=str(REPO / "benchmarks" / "results" / "bench_main_job.json"))
    a = ap.parse_args(argv)
    if a.repeats < 1 or a.install_repeats < 1:
        ap.error("--repeats and --install-repeats must be >= 1")
    t0 = time.perf_counter()
    try:
        load: Optional[List[float]] = list(os.getloadavg())
    except OSError:
        load = None
    result: Dict[str, Any] = {"benchmark": "bench_main_job", "nproc": os.cpu_count(), "loadavg_before": load,
                              "speed_probe_before_s": speed_probe(),
                              "paper": bench(["paper", "--no-progress"], a.repeats, a.baseline_src, a.src)}
    p = result["paper"]
    for tree in ("this_tree", "baseline_tree"):  # no machine paths in the JSON
        if tree in p and p[tree]["src"] != "(installed)":
            p[tree]["src"] = "--src" if tree == "this_tree" else "--baseline-src"
    print(f"gazectl paper: median {p['this_tree']['median_s']:.2f} s (min {p['this_tree']['min_s']:.2f}, "
          f"CPU {p['this_tree']['cpu_median_s']:.1f} s), {p['file_count']} files"
          + (f"; baseline {p['baseline_tree']['median_s']:.2f} s, speedup {p['speedup_median']:.2f}x"
             if "baseline_tree" in p else ""), flush=True)
    met = {f"gazectl paper <= {PAPER_TARGET_S:g} s (the issue's machine's target; this machine)":
           p["this_tree"]["median_s"] <= PAPER_TARGET_S}
    if a.paper_formats:
        f = result["paper_formats"] = bench_formats(a.paper_formats, a.repeats, a.src)
        print(f"gazectl paper: PNG + SVG median {f['default_png_svg']['median_s']:.2f} s "
              f"({f['default_png_svg']['file_count']} files), --formats {a.paper_formats} "
              f"{f['other']['median_s']:.2f} s ({f['other']['file_count']} files): x{f['ratio_median']:.2f} "
              f"(CPU x{f['ratio_cpu_median']:.2f})", flush=True)
    if a.install:
        result["install"] = bench_install(a.install_repeats, a.install_baseline, a.python)
        t = result["install"]["this_tree"]
        print(f"fresh install + gazectl paper: median {t['median_total_s']:.1f} s (install {t['median_install_s']:.1f} s, "
              f"paper {t['median_paper_s']:.1f} s)"
              + (f"; baseline {result['install']['baseline_tree']['median_total_s']:.1f} s, speedup "
                 f"{result['install']['speedup_median_total']:.2f}x" if a.install_baseline else ""))
        met[f"fresh install + gazectl paper <= {INSTALL_TARGET_S:g} s (the issue's machine's target; this machine)"] = (
            t["median_total_s"] <= INSTALL_TARGET_S)
    result["speed_probe_after_s"] = speed_probe()
    try:
        result["loadavg_after"] = list(os.getloadavg())
    except OSError:
        pass
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    return finish(result, a.out, t0, met)


if __name__ == "__main__":
    sys.exit(main())
