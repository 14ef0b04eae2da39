"""Headless Chromium for the view's tests, driven over the DevTools protocol (the ``websockets``
client that viser brings): open a page, wait until its text says something, take a screenshot.

Waiting is by condition (the page's text), each wait bounded so that a broken page fails the
test instead of hanging it; nothing is timed.
"""

from __future__ import annotations

import base64
import io
import itertools
import json
import os
import re
import shutil
import subprocess
import tempfile
import time

import numpy as np

_FLAGS = [
    "--headless",
    "--use-gl=swiftshader",
    "--enable-unsafe-swiftshader",
    "--no-first-run",
    "--no-default-browser-check",
    "--disable-extensions",
    "--hide-scrollbars",
    "--mute-audio",
]


def stop(process: subprocess.Popen) -> None:
    """Terminate a process we started, killing it if it does not end."""
    if process.poll() is None:
        process.terminate()
    try:
        process.wait(timeout=30)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


def chromium_path() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


class Chromium:
    """One headless Chromium with one page; ``with Chromium(width, height) as c: c.open(url)``."""

    def __init__(self, width: int = 1000, height: int = 700):
        from websockets.sync.client import connect

        path = chromium_path()
        if path is None:
            raise RuntimeError("no chromium on PATH")
        self.profile = tempfile.mkdtemp(prefix="serpentine-chromium-")
        flags = [*_FLAGS, f"--window-size={width},{height}", "--remote-debugging-port=0"]
        flags.append(f"--user-data-dir={self.profile}")
        if hasattr(os, "geteuid") and os.geteuid() == 0:
            flags.append("--no-sandbox")  # Chromium refuses to run as root with its sandbox
        self.process = subprocess.Popen(
            [path, *flags, "about:blank"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
        )
        self.log: list[str] = []
        endpoint = None
        for line in self.process.stderr:
            self.log.append(line)
            found = re.search(r"DevTools listening on (ws://\S+)", line)
            if found:
                endpoint = found.group(1)
                break
        if endpoint is None:
            self.close()
            raise RuntimeError("chromium did not start: " + "".join(self.log[-20:]))
        self.ws = connect(endpoint, max_size=None, open_timeout=30)
        self._ids = itertools.count(1)
        target = self.call("Target.createTarget", url="about:blank")["targetId"]
        self.session = self.call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        self.call("Page.enable", session=True)
        self.call(
            "Emulation.setDeviceMetricsOverride",
            session=True,
            width=width,
            height=height,
            deviceScaleFactor=1,
            mobile=False,
        )
        self.size = (width, height)

    def call(self, method: str, session: bool = False, **params):
        message = {"id": next(self._ids), "method": method, "params": params}
        if session:
            message["sessionId"] = self.session
        self.ws.send(json.dumps(message))
        while True:
            reply = json.loads(self.ws.recv(timeout=120))
            if reply.get("id") == message["id"]:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply["result"]

    def open(self, url: str) -> None:
        self.call("Page.navigate", session=True, url=url)

    def text(self) -> str:
        """The page's visible text now."""
        result = self.call(
            "Runtime.evaluate", session=True, expression="document.body ? document.body.innerText : ''"
        )
        return result["result"].get("value", "")

    def wait_for_text(self, pattern: str, attempts: int = 600) -> str:
        """Poll the page's text until ``pattern`` (a regex) is found; returns the text."""
        text = ""
        for _ in range(attempts):
            text = self.text()
            if re.search(pattern, text):
                return text
            time.sleep(0.1)
        raise AssertionError(f"the page never showed {pattern!r}; its text:\n{text}")

    def screenshot(self) -> np.ndarray:
        """The page as an (H, W, 3) uint8 array (after the next frames are drawn)."""
        from PIL import Image

        self.call(
            "Runtime.evaluate",
            session=True,
            awaitPromise=True,
            expression="new Promise(r => requestAnimationFrame(() => requestAnimationFrame(() => r(1))))",
        )
        data = self.call("Page.captureScreenshot", session=True, format="png")["data"]
        return np.asarray(Image.open(io.BytesIO(base64.b64decode(data))).convert("RGB"))

    def close(self) -> None:
        ws = getattr(self, "ws", None)
        if ws is not None:
            try:
                self.call("Browser.close")
            except Exception:
                pass
            ws.close()
        stop(self.process)
        shutil.rmtree(self.profile, ignore_errors=True)

    def __enter__(self) -> Chromium:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def usable() -> str | None:
    """None when headless Chromium can render WebGL here, else the reason it cannot."""
    if chromium_path() is None:
        return "chromium is not installed (Debian: apt-get install -y chromium; scripts/test.sh does)"
    try:
        with Chromium(200, 150) as c:
            c.open("data:text/html,<canvas id=c></canvas>")
            c.wait_for_text("", attempts=1)
            gl = c.call(
                "Runtime.evaluate",
                session=True,
                expression="!!document.getElementById('c').getContext('webgl2')",
            )["result"].get("value")
    except Exception as exc:  # no display libraries, a crash at start: say what it was
        return f"headless chromium cannot run here: {exc}"
    if not gl:
        return "headless chromium has no WebGL2 here (SwiftShader missing)"
    return None
