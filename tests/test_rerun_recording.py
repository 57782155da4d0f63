"""The run's Rerun recording: watched live in a real browser, then opened with Rerun's own tools.

The browser tests watch one run of the paper's scenario over Zenoh with
``hrc run --transport zenoh --view``: while it runs, Debian's Chromium,
driven headless by Playwright, loads the web viewer at the URL the run
printed; once the run is over the page is photographed (until it shows the
run, within a generous bound) and read back with Tesseract OCR, and Ctrl-C
stops the viewer.  The tests of the saved ``run.rrd`` (``rerun rrd verify``
and ``rerun rrd print`` against the run's summary) read the in-process
run that other tests share, and never wait for a browser.
"""

from __future__ import annotations

import json
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from rrd_tools import ENTITIES, iso_seconds, rows_per_entity, rrd_print

from hrc.recording.sampler import IDLE_CAMERA_HZ

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
RERUN = str(BIN / "rerun")
CHROMIUM = "/usr/bin/chromium"
RUN_TIMEOUT_S = 600
#: after the run, how long the viewer may take to show it (about 20 s on a quiet machine; at load 12-20 on two cores
#: the software-rendered viewer was still minutes behind after 300 s)
RENDER_TIMEOUT_S = 600
#: one page photograph (it took over 30 s, Playwright's default, on a loaded machine)
SCREENSHOT_TIMEOUT_MS = 180_000
#: words the page must show (OCR, lower case, letters and digits only) once the viewer has drawn the run's
#: first fault: the tree's root and first leaves (tree panel, legends, 3D labels), the dialogue's log
#: ("robot: ..."), a view of the blueprint.  The viewer may lag the run by minutes on a loaded machine.
WORDS = ("eketcabinet", "greenleg", "pinkbar", "robot", "headcamera")

pytestmark = pytest.mark.slow
#: the browser tests' bound: the viewed run, then up to RENDER_TIMEOUT_S for the viewer, on a loaded machine
VIEWED = pytest.mark.timeout(RUN_TIMEOUT_S + RENDER_TIMEOUT_S + 300)


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class Output:
    """The run's printed lines, read on a thread so the run never blocks on a full pipe."""

    def __init__(self, process: subprocess.Popen) -> None:
        self.lines: list[str] = []
        self.url: str | None = None
        self.got_url = threading.Event()
        self.run_over = threading.Event()
        self.thread = threading.Thread(target=self._read, args=(process,), daemon=True)
        self.thread.start()

    def _read(self, process) -> None:
        for line in process.stdout:
            self.lines.append(line.rstrip("\n"))
            if line.startswith("viewer: "):
                self.url = line.split()[1]
                self.got_url.set()
            if "the run is over" in line:
                self.run_over.set()
        self.got_url.set()
        self.run_over.set()


def camera_panel(image: np.ndarray) -> np.ndarray:
    """The middle of the head camera's image: the blueprint puts it top left (first column, 2/10 of the width)."""
    height, width = image.shape[:2]
    return image[int(0.27 * height):int(0.44 * height), int(0.03 * width):int(0.17 * width), :3]


def normalised(text: str) -> str:
    return re.sub(r"[^a-z0-9]", "", text.lower())


def ocr(png: Path) -> str:
    return subprocess.run(["tesseract", str(png), "-"], capture_output=True, text=True, timeout=120).stdout


@pytest.fixture(scope="module")
def viewed_run(tmp_path_factory):
    from playwright.sync_api import sync_playwright

    out = tmp_path_factory.mktemp("viewed") / "report"
    shots = tmp_path_factory.mktemp("shots")
    web_port, grpc_port = free_port(), free_port()
    process = subprocess.Popen([str(BIN / "hrc"), "run", "paper", "--transport", "zenoh", "--view", "--web-port", str(web_port),
                                "--grpc-port", str(grpc_port), "--out", str(out),
                                "--camera-hz", str(IDLE_CAMERA_HZ)],  # fewer frames for a viewer that may lag
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=ROOT)
    output = Output(process)
    result = {"out": out, "output": output, "web_port": web_port, "grpc_port": grpc_port}
    try:
        assert output.got_url.wait(120) and output.url, "\n".join(output.lines)
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=CHROMIUM, args=[
                "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"])
            page = browser.new_page(viewport={"width": 1920, "height": 1200}, device_scale_factor=1.5)
            page.set_default_timeout(SCREENSHOT_TIMEOUT_MS)
            page.goto(output.url)
            assert output.run_over.wait(RUN_TIMEOUT_S), "\n".join(output.lines[-20:])
            result["screenshot"], result["text"] = shows_the_run(page, shots / "viewer.png")
            browser.close()
    finally:
        if process.poll() is None:
            process.send_signal(signal.SIGINT)  # the user's Ctrl-C: the viewer stops, hrc exits
        result["returncode"] = process.wait(60)
        output.thread.join(10)
    result["summary"] = json.loads((out / "summary.json").read_text())
    return result


def shows_the_run(page, shot: Path) -> tuple[Path, str]:
    """Photograph the page until its text shows the run (the condition), or the bound is over."""
    deadline = time.monotonic() + RENDER_TIMEOUT_S
    while True:
        page.screenshot(path=str(shot), timeout=SCREENSHOT_TIMEOUT_MS)
        text = ocr(shot)
        if all(word in normalised(text) for word in WORDS) or time.monotonic() > deadline:
            return shot, text
        page.wait_for_timeout(5_000)  # the viewer draws at its own pace; look again


@VIEWED
def test_the_run_prints_a_localhost_url_and_ends_cleanly_on_ctrl_c(viewed_run):
    url = viewed_run["output"].url
    assert url == f"http://127.0.0.1:{viewed_run['web_port']}/?url=rerun%2Bhttp://127.0.0.1:{viewed_run['grpc_port']}/proxy"
    summary = viewed_run["summary"]
    succeeded = summary["completed"] and summary["constraint_violations"] == 0 and not summary.get("failures")
    # Ctrl-C after the run stops the viewer, not the run: hrc exits as a run does (not 130, interrupted)
    assert viewed_run["returncode"] == (0 if succeeded else 1), "\n".join(viewed_run["output"].lines[-20:])
    for port in (viewed_run["web_port"], viewed_run["grpc_port"]):  # and no viewer is left behind holding them
        with socket.socket() as probe:
            assert probe.connect_ex(("127.0.0.1", port)) != 0, f"port {port}: a viewer is still serving"


@VIEWED
def test_the_browser_shows_the_runs_entities_and_words(viewed_run):
    text = normalised(viewed_run["text"])
    for word in WORDS:
        assert word in text, f"{word!r} not on the page; OCR read: {viewed_run['text'][:2000]}"


@VIEWED
def test_the_camera_panel_shows_an_image(viewed_run):
    from PIL import Image

    panel = camera_panel(np.asarray(Image.open(viewed_run["screenshot"]).convert("RGB")))
    assert panel.std() > 20, "the head camera panel is uniform: no image drawn"
    assert len(np.unique(panel.reshape(-1, 3), axis=0)) > 200


# -- the saved recording, read with Rerun's own tools ---------------------------------------------

def test_rerun_verifies_the_recording(paper_in_process):
    done = subprocess.run([RERUN, "rrd", "verify", str(paper_in_process.report / "run.rrd")], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr + done.stdout


def test_the_recording_holds_the_runs_entities_in_the_summarys_numbers(paper_in_process):
    summary = paper_in_process.summary
    rows = rows_per_entity(rrd_print(paper_in_process.report / "run.rrd"))
    for entity in ENTITIES:
        assert rows.get(entity, 0) > 0, f"{entity} missing from run.rrd: {sorted(rows)}"
    assert rows["/events/faults"] == len(summary["faults"]) > 0
    assert rows["/dialogue/turns"] == sum(f["turns"] for f in summary["faults"])
    assert rows["/events/resolutions"] == len(summary["faults"])
    recorded = summary["recording"]
    assert rows["/world/head_camera/image"] == recorded["images"]["head_camera"]
    assert rows["/world/forearm_camera/image"] == recorded["images"]["forearm_camera"]
    # the default rate (2 per simulated second) while the robot looks, IDLE_CAMERA_HZ while its camera is idle
    for camera in ("head_camera", "forearm_camera"):
        assert summary["sim_s"] * IDLE_CAMERA_HZ - 2 <= recorded["images"][camera] <= summary["sim_s"] * 2.0 + 2


def test_faults_sit_on_the_simulated_timeline_where_the_summary_has_them(paper_in_process):
    printed = rrd_print(paper_in_process.report / "run.rrd", "-vvv", "--entity", "/events/faults")
    assert "sim_time" in printed and "wall_time" in printed
    cells = [line.split("┆") for line in printed.splitlines() if line.lstrip("│ ").startswith("row_")]
    times = sorted(iso_seconds(cell[2].strip()) for cell in cells)
    assert times == pytest.approx(sorted(f["sim_t"] for f in paper_in_process.summary["faults"]), abs=0.01)
    texts = " ".join(cell[5] for cell in cells)
    for fault in paper_in_process.summary["faults"]:
        assert f"'{fault['issue']}' on {fault['object']}" in texts


def test_the_recording_stays_small(paper_in_process):
    assert (paper_in_process.report / "run.rrd").stat().st_size < 50e6
