"""Headless Chromium driving the built viewer, for the browser tests and the viewer benchmark.

Debian's Chromium (``/usr/bin/chromium``) through Playwright for Python, never a browser of
Playwright's own; WebGL2 runs on Mesa's llvmpipe through ANGLE's EGL backend. Each launch gets
a fresh profile folder.
"""

from __future__ import annotations

import base64
import contextlib
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_FLAGS = [
    "--use-gl=angle", "--use-angle=gl-egl", "--ignore-gpu-blocklist", "--headless",
    "--no-sandbox", "--disable-gpu-sandbox", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run",
]
STIPPLE = [sys.executable, "-m", "stipple"]


@contextlib.contextmanager
def chromium(viewport: tuple[int, int] = (1280, 720)):
    """A browser context with a fresh profile; yields it, closes it."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright, tempfile.TemporaryDirectory() as profile:
        context = playwright.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, args=CHROMIUM_FLAGS, headless=True,
            viewport={"width": viewport[0], "height": viewport[1]}, accept_downloads=True)
        try:
            yield context
        finally:
            context.close()


@contextlib.contextmanager
def stipple_view(*args: str):
    """``stipple view --no-browser ARGS`` in a subprocess; yields (process, URL)."""
    process = subprocess.Popen([*STIPPLE, "view", "--no-browser", *args], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    try:
        line = process.stdout.readline()
        match = re.search(r"http://\S+", line)
        if not match:
            process.kill()
            raise RuntimeError(f"stipple view did not start: {line!r} {process.stderr.read()!r}")
        yield process, match.group(0)
    finally:
        if process.poll() is None:
            process.terminate()
            process.wait(timeout=10)


class ViewerPage:
    """One page of the viewer, with what its console said."""

    def __init__(self, context, url: str, size: tuple[int, int] | None = None):
        self.page = context.new_page()
        self.console: list[str] = []
        self.page.on("console", lambda m: self.console.append(f"{m.type}: {m.text}"))
        self.page.on("pageerror", lambda e: self.console.append(f"pageerror: {e}"))
        self.page.goto(url)
        self.page.wait_for_selector("body[data-ready=true]", timeout=60_000)
        if size is not None:
            self.page.evaluate("size => window.stipple.viewer.fixSize(size)", list(size))
        self.wait_drawn()

    @property
    def errors(self) -> list[str]:
        return [line for line in self.console if line.startswith(("error", "pageerror"))
                or "warning" in line.lower() and "GL_" in line]

    def wait_drawn(self) -> None:
        self.page.evaluate("() => window.stipple.viewer.draw()")

    def js(self, expression: str, arg=None):
        return self.page.evaluate(expression, arg)

    def set_style(self, **fields) -> None:
        self.js("fields => { for (const [k, v] of Object.entries(fields)) "
                "window.stipple.viewer.setStyleField(k, v); }", fields)

    def set_camera(self, **fields) -> None:
        self.js("fields => { for (const [k, v] of Object.entries(fields)) "
                "window.stipple.viewer.setCameraField(k, v); }", fields)

    def picture(self, size: tuple[int, int] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(paper brightness 0..255 as uint8, coverage as uint8), rows top to bottom."""
        out = self.js("size => window.stipple.read(size)", list(size) if size else None)
        rgba = np.frombuffer(base64.b64decode(out["rgba"]), dtype=np.uint8)
        rgba = rgba.reshape(out["height"], out["width"], 4)
        return rgba[..., 0].copy(), rgba[..., 3].copy()

    @property
    def message(self) -> str:
        return self.js("() => window.stipple.viewer.message")


def built_viewer() -> Path:
    from stipple.viewer.server import static_root

    return static_root()
