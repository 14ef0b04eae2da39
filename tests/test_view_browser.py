"""serpentine view in a real browser: `serpentine view` runs as its own process on a free loopback
port, headless Chromium (SwiftShader WebGL) opens it, and the test checks that the page connected
(the panel shows the step readout, which only the server's messages put there) and that the arm
is drawn: pixels in the colour of the sections where the sections project, and none of it in the
empty corners. Once for a scenario, once for a history that grows while the page is open (the view
must follow the newest step).

Skipped, with the reason, where Chromium is not installed or cannot render WebGL.
"""

import os
import queue
import re
import subprocess
import sys
import threading

import numpy as np
import pytest

import browser  # tests/browser.py
from serpentine.can.history import History
from serpentine.plan import plan_motion
from serpentine.scenarios import get
from serpentine.view.scene import M_PER_MM, extent_points, ramp
from serpentine.view.server import camera_presets
from serpentine.view.sources import track_from_scenario

_REASON = browser.usable()
pytestmark = pytest.mark.skipif(_REASON is not None, reason=str(_REASON))

WIDTH, HEIGHT = 1100, 750
FOV = np.radians(75.0)  # viser's initial camera field of view (vertical)


class ViewProcess:
    """`python -m serpentine view ...` with its stdout read line by line."""

    def __init__(self, *args):
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        self.process = subprocess.Popen(
            [sys.executable, "-m", "serpentine", "view", *args, "--port", "0"],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=env,
        )
        self.lines: queue.Queue[str] = queue.Queue()
        self.output: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()
        self.url = self.expect(r"view: (http://127\.0\.0\.1:\d+)").group(1)

    def _read(self):
        for line in self.process.stdout:
            self.lines.put(line)

    def expect(self, pattern: str) -> re.Match:
        """The first output line matching ``pattern`` (waits for it; fails if the process ends)."""
        for line in self.output:
            found = re.search(pattern, line)
            if found:
                return found
        while True:
            try:
                line = self.lines.get(timeout=120)
            except queue.Empty:
                raise AssertionError(f"no {pattern!r} from serpentine view: {''.join(self.output)}") from None
            self.output.append(line)
            found = re.search(pattern, line)
            if found:
                return found

    def close(self):
        browser.stop(self.process)


def project(points_m: np.ndarray, position: np.ndarray, look_at: np.ndarray) -> np.ndarray:
    """Pixel (x, y) of world points (metres) through viser's camera (pinhole, Z up)."""
    forward = look_at - position
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    d = points_m - position
    depth = d @ forward
    scale = 1.0 / (depth * np.tan(FOV / 2))
    x = (d @ right) * scale / (WIDTH / HEIGHT)
    y = (d @ up) * scale
    return np.column_stack([(x + 1) / 2 * WIDTH, (1 - y) / 2 * HEIGHT])


def section_coloured(image: np.ndarray) -> np.ndarray:
    """(H, W) mask of pixels in the sections' colours: the green-yellow-red ramp under any shading
    (hue within the ramp's 0..140 degrees, clearly saturated); the paths are blue, the rest grey."""
    rgb = image.astype(float)
    hi, lo = rgb.max(axis=2), rgb.min(axis=2)
    saturated = (hi - lo > 40) & (hi > 50)
    blue_wins = (rgb[..., 2] >= rgb[..., 1]) & (rgb[..., 2] >= rgb[..., 0])
    return saturated & ~blue_wins


def assert_arm_drawn(image: np.ndarray, track, t: int, where: str):
    points = camera_presets(extent_points(track))["oblique"]
    joints = track.joints[t] * M_PER_MM
    middles = (joints[:-1] + joints[1:]) / 2
    pixels = project(middles, *points)
    mask = section_coloured(image)
    misses = []
    for j, (x, y) in enumerate(pixels, start=1):
        xi, yi = int(round(x)), int(round(y))
        assert 0 <= xi < WIDTH and 0 <= yi < HEIGHT, f"section {j} projects off the page at {x:.0f}, {y:.0f}"
        window = mask[max(yi - 6, 0) : yi + 7, max(xi - 6, 0) : xi + 7]
        if window.mean() < 0.3:
            misses.append((j, xi, yi, image[yi, xi].tolist()))
    assert not misses, f"{where}: no section colour where sections {misses} project"
    # ... and the colour is the arm's, not the page's: the lower corners (under the arm, beside the
    # rail) hold none of it.
    corner = mask[int(0.85 * HEIGHT) :, int(0.75 * WIDTH) :]
    assert corner.mean() < 0.01, f"{where}: section colour in the empty corner"


def save(image: np.ndarray, name: str):
    """Keep the screenshot for a person to look at (SERPENTINE_VIEW_SHOTS=DIR)."""
    folder = os.environ.get("SERPENTINE_VIEW_SHOTS")
    if folder:
        from PIL import Image

        Image.fromarray(image).save(os.path.join(folder, name))


def test_scenario_in_the_browser():
    track = track_from_scenario(get("helix"))
    view = ViewProcess("helix")
    try:
        with browser.Chromium(WIDTH, HEIGHT) as page:
            page.open(view.url)
            page.wait_for_text(rf"step 0 of {track.steps - 1}")
            view.expect(r"view: browser connected")
            image = page.screenshot()
            save(image, "helix.png")
            assert_arm_drawn(image, track, 0, "helix, step 0")
            # the straight arm on a helix's start: every section on the path, the ramp's green
            green = ramp(0.0).astype(float)
            near = np.abs(image.astype(float) - green).max(axis=2) < 60
            assert near.sum() > 200, "no pixel near the green of a section on its path"
    finally:
        view.close()


def test_live_history_in_the_browser(tmp_path):
    track = track_from_scenario(get("helix"))
    plan = plan_motion(track.manipulator, (track.angles, track.base))
    db = tmp_path / "live.db"
    writer = History(db)
    writer.begin_run(plan, "helix.plan", plan.to_text())
    for s in range(10):
        writer.insert_step(plan, s, 0.0, 0.0)
    view = ViewProcess(str(db), "--period", "0.05")
    try:
        with browser.Chromium(WIDTH, HEIGHT) as page:
            page.open(view.url)
            page.wait_for_text(r"step 9 of \d+ \(10 recorded\)")
            newest = 120
            for s in range(10, newest + 1):  # the run goes on while the page is open
                writer.insert_step(plan, s, 0.0, 0.0)
            page.wait_for_text(rf"step {newest} of {plan.steps - 1} \({newest + 1} recorded\)")
            image = page.screenshot()
            save(image, "live.png")
            assert_arm_drawn(image, track, newest, f"live history, step {newest}")
    finally:
        view.close()
        writer.close()
