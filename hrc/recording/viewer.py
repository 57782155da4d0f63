"""The Rerun web viewer on localhost, and the check of a saved recording.

The viewer is the ``rerun`` program of the SDK's wheel run as
``rerun --serve-web`` in a child process bound to 127.0.0.1: it serves the
web viewer's files itself (no network needed) and a gRPC proxy that the
run streams to and that keeps everything it was sent, so a browser that
connects late still sees the whole run.  Nobody off this machine can reach
either port.
"""

from __future__ import annotations

import socket
import subprocess
import tempfile
import time
from pathlib import Path
from urllib.parse import quote

from kit.errors import InputError

from . import RECORDING_FILE, rerun_program

BIND = "127.0.0.1"
DEFAULT_WEB_PORT = 9090
DEFAULT_GRPC_PORT = 9876
#: how long the viewer may take to open its ports (it starts in well under a second here)
READY_TIMEOUT_S = 30.0
VERIFY_TIMEOUT_S = 120.0
#: how every .rrd file of the pinned Rerun SDK starts (its stream header's FourCC)
RRD_MAGIC = b"RRF2"


def check_port(flag: str, port: int) -> None:
    """One line if ``port`` is out of range or already taken on localhost."""
    if not 1 <= port <= 65535:
        raise InputError(f"{flag} {port}: not a port number; choose one from 1024 to 65535")
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind((BIND, port))
        except OSError as err:
            raise InputError(f"{flag} {port}: port in use on {BIND} ({err.strerror}); another viewer may be running: "
                             f"stop it or choose another port with {flag}") from None


def _accepts(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.settimeout(0.5)
        return probe.connect_ex((BIND, port)) == 0


def disable_analytics() -> None:
    """Rerun's usage analytics off, as the project promises (idempotent; Rerun keeps it in its config file)."""
    subprocess.run([rerun_program(), "analytics", "disable"], capture_output=True, timeout=30)


class WebViewer:
    """``rerun --serve-web`` on localhost, showing ``recording`` or whatever a run streams to :attr:`grpc_url`."""

    def __init__(self, web_port: int = DEFAULT_WEB_PORT, grpc_port: int = DEFAULT_GRPC_PORT,
                 recording: Path | None = None) -> None:
        self.web_port = web_port
        self.grpc_port = grpc_port
        self.recording = recording
        self.process: subprocess.Popen | None = None
        self._log = None

    @property
    def grpc_url(self) -> str:
        return f"rerun+http://{BIND}:{self.grpc_port}/proxy"

    @property
    def url(self) -> str:
        """What to open in a browser."""
        return f"http://{BIND}:{self.web_port}/?url={quote(self.grpc_url, safe=':/')}"

    def start(self) -> "WebViewer":
        if self.web_port == self.grpc_port:
            raise InputError(f"--web-port and --grpc-port are both {self.web_port}; they must differ")
        check_port("--web-port", self.web_port)
        check_port("--grpc-port", self.grpc_port)
        program = rerun_program()
        disable_analytics()
        self._log = tempfile.TemporaryFile()
        command = [program, "--serve-web", "--bind", BIND, "--web-viewer-port", str(self.web_port),
                   "--port", str(self.grpc_port)] + ([str(self.recording)] if self.recording else [])
        self.process = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=self._log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + READY_TIMEOUT_S
        while not (_accepts(self.web_port) and _accepts(self.grpc_port)):
            if self.process.poll() is not None or time.monotonic() > deadline:
                reason = self._last_words()
                self.stop()
                raise InputError(f"the Rerun viewer did not start on {BIND}:{self.web_port}/{self.grpc_port} ({reason}); "
                                 "try other ports with --web-port / --grpc-port")
            time.sleep(0.1)  # polling for readiness, bounded by the deadline; nothing depends on how long it takes
        return self

    def _last_words(self) -> str:
        if self.process.poll() is None:
            return f"no answer after {READY_TIMEOUT_S:.0f} s"
        self._log.seek(0)
        lines = [line.strip() for line in self._log.read().decode(errors="replace").splitlines() if line.strip()]
        return lines[-1] if lines else f"it exited with code {self.process.returncode}"

    def wait(self) -> None:
        """Serve until Ctrl-C (or until the viewer stops by itself)."""
        try:
            self.process.wait()
        except KeyboardInterrupt:
            pass

    def stop(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=10)
        if self._log is not None:
            self._log.close()
            self._log = None

    def __enter__(self) -> "WebViewer":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


def recording_in(folder: str | Path) -> Path:
    """The checked recording of a report folder (or a .rrd file given directly): one line if there is none or it is corrupt."""
    path = Path(folder)
    if path.is_dir():
        path = path / RECORDING_FILE
        if not path.is_file():
            raise InputError(f"{folder}: no recording ({RECORDING_FILE}) in this folder; it is made by 'hrc run' "
                             "(not with --no-record): run the scenario again")
    elif not path.is_file():
        raise InputError(f"{folder}: no such report folder or recording file")
    verify_recording(path)
    return path


def verify_recording(path: Path) -> None:
    """Rerun's own check (``rerun rrd verify``): a truncated or foreign file is refused in one line."""
    if path.stat().st_size == 0:
        raise InputError(f"{path}: the recording is empty (the run was cut short?); run the scenario again")
    with path.open("rb") as head:
        if head.read(len(RRD_MAGIC)) != RRD_MAGIC:  # 'rerun rrd verify' skips such a file and says it is fine
            raise InputError(f"{path}: not a readable Rerun recording (it does not start as an .rrd file does); "
                             "give the run.rrd of a report folder")
    try:
        done = subprocess.run([rerun_program(), "rrd", "verify", str(path)], capture_output=True, text=True,
                              timeout=VERIFY_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        raise InputError(f"{path}: 'rerun rrd verify' did not finish in {VERIFY_TIMEOUT_S:.0f} s") from None
    if done.returncode != 0:
        lines = [line.strip() for line in (done.stderr + done.stdout).splitlines() if line.strip()]
        reason = lines[0].removeprefix("Error: ") if lines else f"exit code {done.returncode}"
        raise InputError(f"{path}: not a readable Rerun recording ({reason[:200]}); run the scenario again to make a new one")
