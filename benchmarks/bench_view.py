"""Benchmark of ``gazectl view``: the viewer's update rate while the loop runs, and the live
loop's real-time factor with and without the viewer attached.

The live loop (gazectl.view.LiveLoop: the one loop, gazectl.sim.simulate, in 40 ms chunks, the
tuned profile, iCub's right eye on the Pinocchio plant, a new random target every 0.5 s):

* ``rtf_no_viewer``: back to back (not paced), no viewer: simulated s / wall s.
* ``rtf_viewer``: the same with the viewer attached (a viser server on a free local port, the
  scene, readouts and plot updated after every chunk); with ``--browser``, also a headless
  chromium page connected to it (Playwright, the system browser), so messages really go out.
* ``paced``: paced to the wall clock with the viewer attached for ``--duration`` s: scene updates
  per second (the loop's chunk rate, 25/s when it keeps up), and the lag behind the wall clock.

Each real-time factor is the median (and the worst) of ``--repeats`` runs; ratio = viewer / none.

    python benchmarks/bench_view.py [--duration 4] [--repeats 3] [--browser] [--plant mujoco] [--out bench_view.json]

Nothing here asserts.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import shutil
import sys
import time
from typing import Any, Dict, List, Optional

import numpy as np


def _targets_changer(loop: Any, rng: np.random.Generator, every: float = 0.5) -> Any:
    """An on-chunk hook giving the loop a new random target every ``every`` simulated seconds."""
    nxt = [0.0]

    def hook(state: Any) -> None:
        if state.t >= nxt[0]:
            nxt[0] += every
            az, el, d = rng.uniform(-0.5, 0.5), rng.uniform(-0.3, 0.3), rng.uniform(0.5, 1.5)
            loop.set_target([-d * np.cos(el) * np.cos(az), d * np.cos(el) * np.sin(az), 0.35 + d * np.sin(el)])

    return hook


def _run(duration: float, viewer: bool, paced: bool, page_factory: Optional[Any], seed: int,
         plant: str = "pinocchio") -> Dict[str, float]:
    import gazectl
    from gazectl.view import LiveLoop

    loop = LiveLoop(gazectl.icub(), "tuned", plant, chunk=0.04)
    change = _targets_changer(loop, np.random.default_rng(seed))
    server = page = None
    chunk_walls: List[float] = []
    last = [time.perf_counter()]
    v = None
    if viewer:
        from gazectl.view.app import LiveViewer, free_port, start_server

        port = free_port()
        server = start_server("127.0.0.1", port)
        v = LiveViewer(server, loop, cameras=plant == "mujoco")
        if page_factory is not None:
            page = page_factory(f"http://127.0.0.1:{port}")
    inner = loop.on_chunk

    def on_chunk(state: Any, res: Any) -> None:
        if inner is not None:
            inner(state, res)
        change(state)
        now = time.perf_counter()
        chunk_walls.append(now - last[0])
        last[0] = now

    loop.on_chunk = on_chunk
    t0 = time.perf_counter()
    last[0] = t0
    loop.run(duration=duration, paced=paced)
    wall = time.perf_counter() - t0
    out = {"sim_s": loop.state.t, "wall_s": wall, "rtf": loop.state.t / wall, "chunks": loop.state.chunks,
           "updates_per_s": (v.scene.updates / wall) if v is not None else 0.0,
           "lag_s": loop.state.lag, "chunk_wall_ms_p50": 1e3 * float(np.median(chunk_walls)),
           "chunk_wall_ms_p95": 1e3 * float(np.percentile(chunk_walls, 95))}
    if page is not None:
        page.close()
    if server is not None:
        server.stop()
    return out


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=4.0, help="simulated seconds per run (default 4)")
    ap.add_argument("--repeats", type=int, default=3, help="runs per unpaced case (default 3)")
    ap.add_argument("--browser", action="store_true", help="connect a headless chromium page to the viewer")
    ap.add_argument("--plant", default="pinocchio", choices=["pinocchio", "mujoco"],
                    help="the plant (mujoco: the viewer also renders both eye cameras every 3rd chunk)")
    ap.add_argument("--out", help="write the JSON here too")
    a = ap.parse_args(argv)
    if a.plant == "mujoco":
        os.environ.setdefault("MUJOCO_GL", "egl")

    pw = browser = None
    page_factory = None
    if a.browser:
        chromium = shutil.which("chromium")
        if chromium is None:
            print("bench_view: --browser needs Debian's chromium", file=sys.stderr)
            return 2
        from playwright.sync_api import sync_playwright

        pw = sync_playwright().start()
        browser = pw.chromium.launch(executable_path=chromium, headless=True,
                                     args=["--no-sandbox", "--use-gl=swiftshader", "--enable-unsafe-swiftshader"])

        def page_factory(url: str) -> Any:
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            page.goto(url)
            page.wait_for_selector("canvas", timeout=60_000)
            time.sleep(1.0)
            return page

    cases: Dict[str, Any] = {}
    for name, viewer in (("no_viewer", False), ("viewer", True)):
        runs = [_run(a.duration, viewer, False, page_factory if viewer else None, seed=i, plant=a.plant)
                for i in range(a.repeats)]
        rtf = [r["rtf"] for r in runs]
        cases[f"rtf_{name}"] = {"median": float(np.median(rtf)), "worst": float(np.min(rtf)), "runs": runs}
    paced = _run(a.duration, True, True, page_factory, seed=99, plant=a.plant)
    if browser is not None:
        browser.close()
        pw.stop()
    doc = {
        "benchmark": "bench_view",
        "when": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "machine": {"python": platform.python_version(), "cpus": os.cpu_count(),
                    "load_avg": list(os.getloadavg()) if hasattr(os, "getloadavg") else None},
        "setup": {"head": "icub right eye", "profile": "tuned", "plant": a.plant, "rate_hz": 1000.0,
                  "chunk_s": 0.04, "duration_s": a.duration, "repeats": a.repeats, "browser": bool(a.browser)},
        **cases,
        "rtf_ratio_viewer_over_none": cases["rtf_viewer"]["median"] / cases["rtf_no_viewer"]["median"],
        "paced": paced,
    }
    text = json.dumps(doc, indent=2)
    print(text)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
