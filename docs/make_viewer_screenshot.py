"""The README's screenshot of the viewer: ``python docs/make_viewer_screenshot.py``.

The built viewer in headless Chromium (as the browser tests run it), on the built-in bunny in
the charcoal preset, turned a little, with the panel open.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from viewer_browser import ViewerPage, chromium, stipple_view  # noqa: E402

OUT = ROOT / "docs" / "images" / "viewer.png"


def main() -> None:
    with stipple_view() as (_process, url), chromium(viewport=(1280, 720)) as context:
        page = ViewerPage(context, url)
        page.js("() => window.stipple.viewer.applyPreset('charcoal')")
        page.js("() => window.stipple.viewer.gui.folders[0].close()")  # file actions folded
        for azimuth in (-33, -32, -31, -30):  # a few frames, so the readout has a median
            page.set_camera(view=[azimuth, 10], zoom=0.95)
            page.wait_drawn()
        page.page.wait_for_timeout(500)
        page.page.screenshot(path=str(OUT))
    print(OUT)


if __name__ == "__main__":
    main()
