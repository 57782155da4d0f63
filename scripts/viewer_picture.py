"""Remake docs/rerun_viewer.png: a finished run's recording in the Rerun web viewer, photographed by headless Chromium.

    .venv/bin/python scripts/viewer_picture.py runs/<time> docs/rerun_viewer.png
"""

import sys
from pathlib import Path

from playwright.sync_api import sync_playwright

from hrc.recording.viewer import WebViewer, recording_in

SETTLE_MS = 240_000  # the software-rendered viewer reads a whole run in one to four minutes here
SCREENSHOT_TIMEOUT_MS = 180_000  # one photograph took over Playwright's default 30 s on a loaded machine


def main(report: str, out: str) -> None:
    with WebViewer(19090, 19876, recording_in(report)) as viewer, sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path="/usr/bin/chromium", args=[
            "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"])
        page = browser.new_page(viewport={"width": 1920, "height": 1200})
        page.goto(viewer.url)
        page.wait_for_timeout(SETTLE_MS)
        page.screenshot(path=str(Path(out)), timeout=SCREENSHOT_TIMEOUT_MS)
        browser.close()


if __name__ == "__main__":
    main(*sys.argv[1:3])
