"""The run's Rerun recording: watched live in a real browser, then opened with Rerun's own tools.

One run of the paper's scenario with ``hrc run --view`` feeds every test
here (about a minute): while it runs, Debian's Chromium, driven headless by
Playwright, loads the web viewer at the URL the run printed; once the run
is over the page is photographed and read back with Tesseract OCR, Ctrl-C
stops the viewer, and the saved ``run.rrd`` is checked with
``rerun rrd verify`` and ``rerun rrd print`` against the run's summary.
"""

from __future__ import annotations

import json
import re
import signal
import socket
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from hrc.recording.sampler import IDLE_CAMERA_HZ

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
RERUN = str(BIN / "rerun")
CHROMIUM = "/usr/bin/chromium"
RUN_TIMEOUT_S = 600
#: after the run, how long the viewer may take to show it (it took about 20 s here)
RENDER_TIMEOUT_S = 180
#: words the page must show (OCR, lower case, letters and digits only) once the viewer has drawn the run's
#: first fault: the tree's root and first leaves (tree panel, legends, 3D labels), the dialogue's log
#: ("robot: ..."), a view of the blueprint.  The viewer may lag the run by minutes on a loaded machine.
WORDS = ("eketcabinet", "greenleg", "pinkbar", "robot", "headcamera")

pytestmark = pytest.mark.slow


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
    process = subprocess.Popen([str(BIN / "hrc"), "run", "paper", "--view", "--web-port", str(web_port),
                                "--grpc-port", str(grpc_port), "--out", str(out)],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=ROOT)
    output = Output(process)
    result = {"out": out, "output": output, "web_port": web_port, "grpc_port": grpc_port}
    try:
        assert output.got_url.wait(120) and output.url, "\n".join(output.lines)
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=CHROMIUM, args=[
                "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"])
            page = browser.new_page(viewport={"width": 1920, "height": 1200}, device_scale_factor=1.5)
            page.goto(output.url)
            assert output.run_over.wait(RUN_TIMEOUT_S), "\n".join(output.lines[-20:])
            result["loaded_during_run"] = True
            shot = shots / "viewer.png"
            for _ in range(RENDER_TIMEOUT_S // 10):  # the viewer draws at its own pace: look until it shows the run
                page.wait_for_timeout(10_000)
                page.screenshot(path=str(shot))
                text = ocr(shot)
                if all(word in normalised(text) for word in WORDS):
                    break
            result["screenshot"], result["text"] = shot, text
            browser.close()
    finally:
        if process.poll() is None:
            process.send_signal(signal.SIGINT)  # the user's Ctrl-C: the viewer stops, hrc exits
        result["returncode"] = process.wait(60)
        output.thread.join(10)
    result["summary"] = json.loads((out / "summary.json").read_text())
    return result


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


def test_the_browser_shows_the_runs_entities_and_words(viewed_run):
    text = normalised(viewed_run["text"])
    for word in WORDS:
        assert word in text, f"{word!r} not on the page; OCR read: {viewed_run['text'][:2000]}"


def test_the_camera_panel_shows_an_image(viewed_run):
    from PIL import Image

    panel = camera_panel(np.asarray(Image.open(viewed_run["screenshot"]).convert("RGB")))
    assert panel.std() > 20, "the head camera panel is uniform: no image drawn"
    assert len(np.unique(panel.reshape(-1, 3), axis=0)) > 200


# -- the saved recording, read with Rerun's own tools ---------------------------------------------

def rrd_print(path: Path, *args: str) -> str:
    done = subprocess.run([RERUN, "rrd", "print", *args, str(path)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stdout


def rows_per_entity(printed: str) -> dict[str, int]:
    rows: dict[str, int] = {}
    for count, entity in re.findall(r"^Chunk\(\S+\) with (\d+) rows \([^)]*\) - (\S+) - ", printed, re.M):
        rows[entity] = rows.get(entity, 0) + int(count)
    return rows


def iso_seconds(duration: str) -> float:
    """ISO 8601 durations as Rerun prints them: PT11.05S, PT1M12.35S."""
    match = re.fullmatch(r"PT(?:(\d+)H)?(?:(\d+)M)?(?:([\d.]+)S)?", duration)
    hours, minutes, seconds = (float(g) if g else 0.0 for g in match.groups())
    return 3600 * hours + 60 * minutes + seconds


def test_rerun_verifies_the_recording(viewed_run):
    done = subprocess.run([RERUN, "rrd", "verify", str(viewed_run["out"] / "run.rrd")], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr + done.stdout


def test_the_recording_holds_the_runs_entities_in_the_summarys_numbers(viewed_run):
    summary = viewed_run["summary"]
    rows = rows_per_entity(rrd_print(viewed_run["out"] / "run.rrd"))
    for entity in ("/world/parts", "/world/targets", "/world/gripper", "/world/robot/frames", "/world/robot/links",
                   "/world/head_camera", "/world/head_camera/image/blobs", "/world/forearm_camera/image",
                   "/tree/activation", "/tree/potential", "/tree/state", "/tree/status",
                   "/events/resolutions", "/events/nodes", "/dialogue/confidence"):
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


def test_faults_sit_on_the_simulated_timeline_where_the_summary_has_them(viewed_run):
    printed = rrd_print(viewed_run["out"] / "run.rrd", "-vvv", "--entity", "/events/faults")
    assert "sim_time" in printed and "wall_time" in printed
    cells = [line.split("┆") for line in printed.splitlines() if line.lstrip("│ ").startswith("row_")]
    times = sorted(iso_seconds(cell[2].strip()) for cell in cells)
    assert times == pytest.approx(sorted(f["sim_t"] for f in viewed_run["summary"]["faults"]), abs=0.01)
    texts = " ".join(cell[5] for cell in cells)
    for fault in viewed_run["summary"]["faults"]:
        assert f"'{fault['issue']}' on {fault['object']}" in texts


def test_the_recording_stays_small(viewed_run):
    assert (viewed_run["out"] / "run.rrd").stat().st_size < 50e6
