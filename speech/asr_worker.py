"""The decode worker: PocketSphinx in a child process, behind a watchdog.

The PocketSphinx calls hold the GIL, so a decode that hangs inside the C
library would stop every Python thread, a watchdog thread included.  A
child process can be killed: :class:`DecodeWorker` waits for each reply
with a timeout and replaces the process when it does not come.

Every wait on the caller's side is bounded and has a defined outcome
(tests/test_asr_worker.py holds each one):

=====================================  ==========================  ===================================
wait                                   bound                       outcome when it runs out
=====================================  ==========================  ===================================
the worker's "ready" after launch      ``start_timeout_s``         killed; RuntimeError "did not start"
writing a request (any size)           ``timeout_s`` from submit   killed and replaced; submit -> False
its reply, header and body, however    the same deadline: both     killed and replaced; collect -> None
  it trickles in                         workers of a decode wait
                                         one ``timeout_s``, not two
``stop``: the stop message and exit    ``STOP_WAIT_S`` each        killed
the exit after a kill                  ``KILL_WAIT_S``             left to reap later (``unreaped``);
                                                                    a new worker starts all the same
=====================================  ==========================  ===================================

Requests and replies are read and written on the raw pipe descriptors,
non-blocking behind ``select``, so a reply cut short or a worker that
stopped reading can never block the caller past the deadline.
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

#: seconds for the stop message to be taken, and again for the worker to exit, before it is killed
STOP_WAIT_S = 1.0
#: seconds for a killed worker to be reaped before it is left for later
KILL_WAIT_S = 5.0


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
        elif kind == "stall":                  # only the watchdog tests ask for this: no reading, no reply
            time.sleep(request[1])
            _write_message(writer, {"stalled": True})
        elif kind == "partial":                # and this: a reply cut short, the rest never sent
            writer.write(struct.pack("<I", 1000) + b"x" * 10)
            writer.flush()
            time.sleep(request[1])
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


def _send(fd: int, obj, deadline: float) -> bool:
    """Write one message to the non-blocking ``fd`` by ``deadline``; False if the reader stopped taking it."""
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    view = memoryview(struct.pack("<I", len(data)) + data)
    while view:
        remaining = deadline - time.monotonic()
        if remaining <= 0 or not select.select([], [fd], [], remaining)[1]:
            return False
        try:
            view = view[os.write(fd, view):]
        except BlockingIOError:
            continue
        except OSError:                        # the worker is gone (broken pipe)
            return False
    return True


def _receive(fd: int, deadline: float):
    """One message from ``fd`` by ``deadline``; None if it did not all come, or the worker died."""
    header = _read_exact(fd, 4, deadline)
    if header is None:
        return None
    body = _read_exact(fd, struct.unpack("<I", header)[0], deadline)
    if body is None:
        return None
    try:
        return pickle.loads(body)
    except (pickle.UnpicklingError, EOFError, ValueError):
        return None


def _read_exact(fd: int, size: int, deadline: float) -> bytes | None:
    data = bytearray()
    while len(data) < size:
        remaining = deadline - time.monotonic()
        if remaining <= 0 or not select.select([fd], [], [], remaining)[0]:
            return None
        try:
            chunk = os.read(fd, size - len(data))
        except BlockingIOError:
            continue
        except OSError:
            return None
        if not chunk:                          # end of file: the worker died
            return None
        data += chunk
    return bytes(data)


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
        #: killed workers that had not exited within KILL_WAIT_S; reaped when they do
        self.unreaped: list[subprocess.Popen] = []
        self._process: subprocess.Popen | None = None
        self._ready = False
        self._deadline = 0.0                   # when the reply to the last submit must be in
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
                                         stdout=subprocess.PIPE, env=env, cwd=root, bufsize=0)
        os.set_blocking(self._process.stdin.fileno(), False)
        self._deadline = time.monotonic() + self.start_timeout_s
        self._ready = False
        setup = {"calibration": dict(self.calibration.__dict__), "parts": self.parts}
        if not _send(self._process.stdin.fileno(), setup, self._deadline):
            self._kill()
            raise RuntimeError("the PocketSphinx worker process did not take its set-up")

    def wait_ready(self) -> None:
        if self._ready:
            return
        if self._process is None or _receive(self._process.stdout.fileno(), self._deadline) != "ready":
            self._kill()
            raise RuntimeError("the PocketSphinx worker process did not start")
        self._ready = True

    def request(self, message: tuple) -> dict | None:
        """The worker's reply, or None when it hung or died (then it is replaced)."""
        return self.collect() if self.submit(message) else None

    def submit(self, message: tuple) -> bool:
        """Send without waiting for the reply, so that two workers can decode at once.

        The watchdog's ``timeout_s`` starts now and covers both the write
        and the reply that collect() waits for.
        """
        with self._lock:
            self.launch()
            self.wait_ready()
            self._deadline = time.monotonic() + self.timeout_s
            if _send(self._process.stdin.fileno(), message, self._deadline):
                return True
            self._replace()
            return False

    def collect(self) -> dict | None:
        """The reply to the last submit by its deadline, or None (the worker is then replaced)."""
        with self._lock:
            reply = _receive(self._process.stdout.fileno(), self._deadline) if self._process is not None else None
            if reply is None:
                self._replace()
            return reply

    def _replace(self) -> None:
        self._kill()
        self.restarts += 1

    def _kill(self) -> None:
        self.unreaped = [p for p in self.unreaped if p.poll() is None]
        process, self._process, self._ready = self._process, None, False
        if process is None:
            return
        process.kill()
        try:
            process.wait(KILL_WAIT_S)
        except subprocess.TimeoutExpired:      # not even SIGKILL ended it yet (stuck in the kernel)
            self.unreaped.append(process)
        for stream in (process.stdin, process.stdout):
            stream.close()

    def stop(self) -> None:
        with self._lock:
            process = self._process
            if process is not None and process.poll() is None:
                if _send(process.stdin.fileno(), ("stop",), time.monotonic() + STOP_WAIT_S):
                    try:
                        process.wait(STOP_WAIT_S)
                    except subprocess.TimeoutExpired:
                        pass                   # killed below
            self._kill()

    def __del__(self) -> None:
        if self._process is not None and self._process.poll() is None:
            self._process.kill()
