"""The decode worker: PocketSphinx in a child process, behind a watchdog.

The PocketSphinx calls hold the GIL, so a decode that hangs inside the C
library would stop every Python thread, a watchdog thread included.  A
child process can be killed: :class:`DecodeWorker` waits for each reply
with a timeout and replaces the process when it does not come.
"""

from __future__ import annotations

import os
import pickle
import select
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

from .asr_params import Calibration


def serve(reader, writer) -> None:
    """The worker's loop: pickled requests in, pickled replies out."""
    from .asr_decoder import DecoderCore

    setup = _read_message(reader)
    core = DecoderCore(Calibration(**setup["calibration"]), setup["parts"])
    _write_message(writer, "ready")
    while True:
        try:
            request = _read_message(reader)
        except EOFError:
            return
        kind = request[0]
        if kind == "decode":
            _write_message(writer, core.analyse(*request[1:]))
        elif kind == "stall":                  # only the watchdog test asks for this
            time.sleep(request[1])
            _write_message(writer, {"stalled": True})
        elif kind == "stop":
            return


def _write_message(stream, obj) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(struct.pack("<I", len(data)) + data)
    stream.flush()


def _read_message(stream):
    header = stream.read(4)
    if len(header) < 4:
        raise EOFError
    (size,) = struct.unpack("<I", header)
    data = stream.read(size)
    if len(data) < size:
        raise EOFError
    return pickle.loads(data)


WORKER_COMMAND = "import sys; from speech.asr_worker import serve; serve(sys.stdin.buffer, sys.stdout.buffer)"


class DecodeWorker:
    """A decoder process answering within ``timeout_s``, or killed and replaced.

    A plain subprocess rather than multiprocessing: spawn re-imports the
    caller's main module, which breaks under pytest, ``python -c`` and stdin.
    """

    def __init__(self, calibration: Calibration, timeout_s: float = 2.0, start_timeout_s: float = 30.0,
                 parts: str = "all") -> None:
        self.calibration = calibration
        self.parts = parts
        self.timeout_s = timeout_s
        self.start_timeout_s = start_timeout_s
        self.restarts = 0
        self._process: subprocess.Popen | None = None
        self._ready = False
        self._lock = threading.Lock()

    def start(self) -> None:
        with self._lock:
            self.launch()
            self.wait_ready()

    def launch(self) -> None:
        """Start the process if none runs; wait_ready() waits for its decoder."""
        if self._process is not None and self._process.poll() is None:
            return
        env = dict(os.environ)
        root = str(Path(__file__).resolve().parent.parent)
        env["PYTHONPATH"] = root + os.pathsep + env.get("PYTHONPATH", "")
        self._process = subprocess.Popen([sys.executable, "-c", WORKER_COMMAND], stdin=subprocess.PIPE,
                                         stdout=subprocess.PIPE, env=env, cwd=root)
        _write_message(self._process.stdin, {"calibration": dict(self.calibration.__dict__), "parts": self.parts})
        self._ready = False

    def wait_ready(self) -> None:
        if self._ready:
            return
        if self._reply(self.start_timeout_s) != "ready":
            self._kill()
            raise RuntimeError("the PocketSphinx worker process did not start")
        self._ready = True

    def _reply(self, timeout_s: float):
        ready, _, _ = select.select([self._process.stdout], [], [], timeout_s)
        if not ready:
            return None
        try:
            return _read_message(self._process.stdout)
        except (EOFError, pickle.UnpicklingError):
            return None

    def request(self, message: tuple) -> dict | None:
        """The worker's reply, or None when it hung or died (then it is replaced)."""
        return self.collect() if self.submit(message) else None

    def submit(self, message: tuple) -> bool:
        """Send without waiting, so that two workers can decode at once."""
        with self._lock:
            self.launch()
            self.wait_ready()
            try:
                _write_message(self._process.stdin, message)
                return True
            except (BrokenPipeError, OSError):
                self._replace()
                return False

    def collect(self) -> dict | None:
        """The reply to the last submit, within the watchdog's timeout, or None."""
        with self._lock:
            reply = self._reply(self.timeout_s) if self._process is not None else None
            if reply is None:
                self._replace()
            return reply

    def _replace(self) -> None:
        self._kill()
        self.restarts += 1

    def _kill(self) -> None:
        if self._process is not None:
            self._process.kill()
            self._process.wait(5)
            for stream in (self._process.stdin, self._process.stdout):
                stream.close()
        self._process = None
        self._ready = False

    def stop(self) -> None:
        with self._lock:
            if self._process is not None and self._process.poll() is None:
                try:
                    _write_message(self._process.stdin, ("stop",))
                    self._process.wait(1)
                except (BrokenPipeError, OSError, subprocess.TimeoutExpired):
                    pass
            self._kill()

    def __del__(self) -> None:
        if self._process is not None and self._process.poll() is None:
            self._process.kill()
