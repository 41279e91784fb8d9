"""``gazectl view`` in a real browser: Debian's ``chromium``, headless, driven by Playwright's
Python API with the system browser (no browser download). The viewer runs as a subprocess on a
free local port; the test reads the page as a person would: the 3D canvas is drawn, a target
typed into the page moves the head within a second, no console errors; the replay's time
slider moves the head; a robot file's own shapes are drawn with the head in the middle of the
view, the panel has its parts, and a drag of the target gizmo's arrow moves the gaze."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Iterator, List, Tuple

import numpy as np
import pytest

import gazectl
import gazectl.cli

CHROMIUM = next((p for p in (shutil.which("chromium"), "/usr/bin/chromium") if p and os.path.exists(p)), None)
pytestmark = pytest.mark.skipif(
    CHROMIUM is None,
    reason="SKIPPED LOUDLY: Debian's 'chromium' package is not installed, so the viewer's browser tests "
           "cannot run (apt-get install -y chromium; .ci/run installs it)")
playwright_api = pytest.importorskip("playwright.sync_api", reason="playwright (the test extra) is not installed")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _start_view(*args: str) -> Tuple[subprocess.Popen, str]:
    port = _free_port()
    p = subprocess.Popen([sys.executable, "-m", "gazectl.cli", "view", "--port", str(port), "--duration", "300", *args],
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + 120
    out: List[str] = []
    while time.monotonic() < deadline:
        line = p.stdout.readline()
        if not line:
            break
        out.append(line)
        if "gazectl view: serving" in line:
            return p, f"http://127.0.0.1:{port}"
    p.kill()
    raise AssertionError(f"gazectl view did not start: {''.join(out)}")


def _stop(p: subprocess.Popen) -> str:
    p.terminate()
    try:
        rest, _ = p.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        p.kill()
        rest, _ = p.communicate()
        raise AssertionError("gazectl view did not stop within 30 s of SIGTERM")
    assert p.returncode == 0, rest
    return rest


@pytest.fixture(scope="module")
def browser() -> Iterator[object]:
    with playwright_api.sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, headless=True,
                               args=["--no-sandbox", "--use-gl=swiftshader", "--enable-unsafe-swiftshader"])
        yield b
        b.close()


def _field(page, label: str):
    """The input beside a viser GUI label."""
    return page.locator(f"xpath=//label[normalize-space(.)='{label}']"
                        f"/ancestor::div[contains(@class,'mantine-Flex-root')][1]//input[not(@type='hidden')]")


def _degrees(page, label: str = "joints [deg]") -> np.ndarray:
    return np.array([float(x) for x in _field(page, label).input_value().split(",")])


def _open(browser, url: str, viewport=(1280, 800)):
    page = browser.new_page(viewport={"width": viewport[0], "height": viewport[1]})
    errors: List[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(url)
    page.wait_for_selector("canvas", timeout=60_000)
    _field(page, "joints [deg]").wait_for(timeout=60_000)
    return page, errors


def _canvas_variance(page, path: Path) -> float:
    """Pixel variance of a screenshot of the 3D canvas (a blank canvas gives ~0)."""
    from PIL import Image

    sizes = page.eval_on_selector_all("canvas", "cs => cs.map(c => c.clientWidth * c.clientHeight)")
    assert sizes and max(sizes) > 0, f"no drawn canvas on the page (canvas sizes {sizes})"
    page.locator("canvas").nth(int(np.argmax(sizes))).screenshot(path=str(path))  # the 3D view: the largest
    img = np.asarray(Image.open(path).convert("L"), dtype=np.float64)
    return float(img.var())


def test_live_view_in_the_browser(browser, tmp_path):
    proc, url = _start_view("--profile", "tuned")
    try:
        page, errors = _open(browser, url)
        time.sleep(2.0)  # the scene's first updates
        var = _canvas_variance(page, tmp_path / "live.png")
        assert var > 20.0, f"the 3D canvas looks blank (pixel variance {var:.2f})"
        before = _degrees(page)
        new = np.array([-0.9, 0.35, 0.6])
        box = _field(page, "target [m]")
        box.fill(", ".join(f"{x:g}" for x in new))
        box.press("Enter")
        t0 = time.monotonic()
        moved = None
        while time.monotonic() - t0 < 1.0:
            q = _degrees(page)
            if np.abs(q - before).max() > 1.0:
                moved = time.monotonic() - t0
                break
            time.sleep(0.05)
        assert moved is not None, f"the head did not move within 1 s of the new target: {before} -> {_degrees(page)}"
        # the tuned profile gets there in ~0.3 s simulated; give the loaded machine 4 s of wall clock
        want = np.degrees(gazectl.icub().solve(new).q)
        deadline = time.monotonic() + 4.0
        while time.monotonic() < deadline and np.abs(_degrees(page) - want).max() > 0.5:
            time.sleep(0.1)
        np.testing.assert_allclose(_degrees(page), want, atol=0.5)
        err = float(_field(page, "gaze error [deg]").input_value().split(":")[1])
        assert err < 0.1
        page.screenshot(path=str(tmp_path / "live_page.png"))
        assert errors == [], f"console errors: {errors}"
        page.close()
    finally:
        log = _stop(proc)
    assert "Traceback" not in log, log


def test_profile_switch_from_the_page(browser):
    proc, url = _start_view("--profile", "tuned")
    try:
        page, errors = _open(browser, url)
        assert _field(page, "status").input_value().startswith("tuned")
        _field(page, "profile").click()
        page.get_by_role("option", name="paper").click()
        deadline = time.monotonic() + 5.0  # the loop's own profile, as the status line reports it
        while time.monotonic() < deadline and not _field(page, "status").input_value().startswith("paper"):
            time.sleep(0.1)
        assert _field(page, "status").input_value().startswith("paper")
        assert _field(page, "profile").input_value() == "paper"
        assert errors == [], f"console errors: {errors}"
        page.close()
    finally:
        _stop(proc)


def test_replay_time_slider_moves_the_head(browser, tmp_path):
    out = tmp_path / "run"
    assert gazectl.cli.main(["simulate", "paper-step", "--duration", "1.0", "--no-figures", "--jobs", "1",
                             "--out", str(out)]) == 0
    from gazectl.view import load_run

    rec = load_run(out)
    proc, url = _start_view(str(out))
    try:
        page, errors = _open(browser, url)
        first = _degrees(page)
        np.testing.assert_allclose(first, np.degrees(rec.q[0]), atol=0.006)
        thumb = page.locator("[role=slider]").first
        thumb.focus()
        thumb.press("End")
        deadline = time.monotonic() + 2.0
        while time.monotonic() < deadline and np.abs(_degrees(page) - first).max() < 1.0:
            time.sleep(0.05)
        np.testing.assert_allclose(_degrees(page), np.degrees(rec.q[-1]), atol=0.006)
        assert np.abs(np.degrees(rec.q[-1] - rec.q[0])).max() > 1.0  # the run does move the head
        assert _canvas_variance(page, tmp_path / "replay.png") > 20.0
        assert errors == [], f"console errors: {errors}"
        page.close()
    finally:
        _stop(proc)


# ---- a robot file: its own shapes, the panel, a drag of the target's gizmo ----------------------

ICUB_FILE = Path(__file__).resolve().parents[1] / "data" / "robots" / "icub_visuomanip" / "icub_visuomanip.urdf"


def _project(p: np.ndarray, cam: Tuple[np.ndarray, np.ndarray, np.ndarray], w: float, h: float,
             fov: float = np.radians(75.0)) -> np.ndarray:
    """Pixel (x right, y down) of world point p [m] in a w x h view of a pinhole camera (position,
    look-at, up) with vertical field of view ``fov`` (viser's default)."""
    pos, look, up = cam
    f = (look - pos) / np.linalg.norm(look - pos)
    r = np.cross(f, up)
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    v = p - pos
    z = float(v @ f)
    s = (h / 2) / np.tan(fov / 2)
    return np.array([w / 2 + s * float(v @ r) / z, h / 2 - s * float(v @ u) / z])


def _opening_camera(head, rec, target):
    """The viewer's opening camera for this robot, computed as the viewer does."""
    import viser

    from gazectl.view.app import camera_pose
    from gazectl.view.robot import UrdfRobot, bounds_of

    s = viser.ViserServer(host="127.0.0.1", port=_free_port(), verbose=False)
    try:
        centre, radius = bounds_of(UrdfRobot(s, ICUB_FILE, rec).head_points())
    finally:
        s.stop()
    return camera_pose(head, target, centre, radius)


def _canvas(page):
    sizes = page.eval_on_selector_all("canvas", "cs => cs.map(c => c.clientWidth * c.clientHeight)")
    return page.locator("canvas").nth(int(np.argmax(sizes)))


def _rgb(page, box, path: Path) -> np.ndarray:
    """A screenshot of the page's region ``box`` (the 3D view) as (H, W, 3) floats."""
    from PIL import Image

    page.screenshot(path=str(path), clip=box)
    return np.asarray(Image.open(path).convert("RGB"), dtype=np.float64)


def _point(page, label: str) -> np.ndarray:
    return np.array([float(x) for x in _field(page, label).input_value().split(",")])


def test_robot_file_in_the_browser(browser, tmp_path):
    """``gazectl view --model ROBOT.urdf`` (iCub, its meshes from the icub-models package where
    installed): the robot is drawn and its head is at the middle of the view (the pixels that change
    when the robot's shapes are switched off, around where the head centre projects); the panel has
    its parts; a drag of the target gizmo's arrow moves the target and the gaze follows it."""
    from gazectl.descriptions.read import load_robot_file
    from gazectl.view.app import VIEW_DISTANCE
    from gazectl.view.loop import default_target

    loaded = load_robot_file(str(ICUB_FILE), "right")
    head = loaded.head
    target = default_target(head, VIEW_DISTANCE)
    cam = _opening_camera(head, loaded.recognition, target)
    proc, url = _start_view("--model", str(ICUB_FILE))
    try:
        page, errors = _open(browser, url, (1000, 640))  # smaller: software WebGL draws 275k triangles
        page.get_by_text("robot: icub_visuomanip.urdf", exact=False).wait_for(timeout=30_000)
        for label in ("target [m]", "target x [m]", "target y [m]", "target z [m]", "profile", "mode (law)",
                      "reference", "neck_lambda [1/s]", "eye_k [rad/s^2]", "gaze error [deg]", "gaze point [m]"):
            assert _field(page, label).count() == 1, f"the panel has no {label!r}"
        assert page.locator(".uplot").count() >= 1, "no gaze-error plot on the page"
        assert page.get_by_text("eye images", exact=False).count() >= 1
        time.sleep(4.0)  # the meshes reach the browser
        box = _canvas(page).bounding_box()
        w, h = box["width"], box["height"]
        shown = _rgb(page, box, tmp_path / "robot.png")
        page.get_by_label("robot's shapes").uncheck()
        time.sleep(1.5)
        hidden = _rgb(page, box, tmp_path / "robot_hidden.png")
        page.get_by_label("robot's shapes").check()
        mask = np.abs(shown - hidden).max(axis=2) > 40  # the robot's pixels
        assert mask.mean() > 0.02, f"the robot covers only {100 * mask.mean():.2f}% of the view"
        hc = _project(head.fk(np.zeros(5))["head_center"][:3, 3], cam, w, h)
        assert abs(hc[0] - w / 2) < 0.15 * w and abs(hc[1] - h / 2) < 0.15 * h, f"head centre at {hc}, view {w}x{h}"
        x0, y0 = int(hc[0]), int(hc[1])
        near = mask[max(0, y0 - 40):y0 + 40, max(0, x0 - 40):x0 + 40]
        assert near.mean() > 0.5, f"the head is not drawn where it should be ({100 * near.mean():.0f}% of 80x80 px)"
        # drag the gizmo's x arrow (toward the head): the target moves and the gaze follows
        before_t, before_q = _point(page, "target [m]"), _degrees(page)
        arrow = _project(target + np.array([0.0, 0.0, 0.7 * 0.15]), cam, w, h)  # on the z (up) arrow
        page.mouse.move(box["x"] + arrow[0], box["y"] + arrow[1])
        page.mouse.down()
        for k in range(1, 11):
            page.mouse.move(box["x"] + arrow[0], box["y"] + arrow[1] - 12 * k, steps=2)
        page.mouse.up()
        page.screenshot(path=str(tmp_path / "robot_dragged.png"))
        deadline = time.monotonic() + 3.0
        while time.monotonic() < deadline and np.abs(_point(page, "target [m]") - before_t).max() < 0.02:
            time.sleep(0.05)
        after_t = _point(page, "target [m]")
        assert after_t[2] - before_t[2] > 0.05, f"the drag did not move the target up: {before_t} -> {after_t}"
        np.testing.assert_allclose(after_t[:2], before_t[:2], atol=1e-3)  # the z arrow moves z alone
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and np.linalg.norm(_point(page, "gaze point [m]") - after_t) > 0.005:
            time.sleep(0.1)
        assert np.linalg.norm(_point(page, "gaze point [m]") - after_t) < 0.005
        assert np.abs(_degrees(page) - before_q).max() > 3.0, "the head did not move for the new target"
        assert errors == [], f"console errors: {errors}"
        page.close()
    finally:
        log = _stop(proc)
    assert "Traceback" not in log, log
