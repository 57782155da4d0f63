"""The decode worker's waits: each one bounded, each with its outcome (the
table in speech/asr_worker.py).  Real worker processes with the real
decoder; the worker's own test requests (stall, partial) make it misbehave."""

import subprocess
import time

import numpy as np
import pytest

from speech.asr_params import Calibration
from speech.asr_worker import DecodeWorker
from speech.asr_decoder import ALL


@pytest.fixture
def worker():
    w = DecodeWorker(Calibration.load(), timeout_s=1.0, parts=ALL)
    w.start()
    yield w
    w.stop()


def decodes(worker):
    """The worker still answers a real request (one second of silence)."""
    reply = worker.request(("decode", np.zeros(16000, np.int16).tobytes(), "plain"))
    return reply is not None and "word" in reply


def test_a_reply_cut_short_times_out_and_the_worker_is_replaced(worker):
    started = time.monotonic()
    assert worker.request(("partial", 30.0)) is None  # the header came, the body never does
    assert time.monotonic() - started < 2.5
    assert worker.restarts == 1 and decodes(worker)


def test_a_large_request_to_a_worker_that_stopped_reading_times_out(worker):
    assert worker.submit(("stall", 30.0))             # busy: it reads nothing more for 30 s
    started = time.monotonic()
    big = np.zeros(16000 * 60, np.int16).tobytes()   # a minute of audio: far more than a pipe holds
    assert worker.submit(("decode", big, "plain")) is False
    assert time.monotonic() - started < 2.5
    assert worker.restarts == 1 and decodes(worker)


def test_two_workers_of_one_decode_share_one_timeout():
    workers = [DecodeWorker(Calibration.load(), timeout_s=2.0, parts=ALL) for _ in range(2)]
    try:
        for w in workers:
            w.start()
        started = time.monotonic()
        assert all(w.submit(("stall", 30.0)) for w in workers)
        assert [w.collect() for w in workers] == [None, None]
        assert time.monotonic() - started < 3.2  # one timeout (2 s) and the kills, not two timeouts
    finally:
        for w in workers:
            w.stop()


class UnkillableProcess:
    """Stands in for a worker process stuck in the kernel: SIGKILL does not end it in time.
    Everything but wait() is the real process."""

    def __init__(self, real):
        self.real = real

    def __getattr__(self, name):
        return getattr(self.real, name)

    def wait(self, timeout=None):
        raise subprocess.TimeoutExpired("worker", timeout)


def test_a_worker_that_outlives_its_kill_is_left_to_reap_and_replaced(worker):
    worker._process = UnkillableProcess(worker._process)
    stuck = worker._process
    assert worker.request(("stall", 30.0)) is None      # the watchdog kills it; wait() times out
    assert worker.restarts == 1 and worker.unreaped == [stuck]
    assert decodes(worker)


def test_stop_is_bounded_when_the_worker_does_not_listen(worker):
    assert worker.submit(("stall", 30.0))
    started = time.monotonic()
    worker.stop()
    assert time.monotonic() - started < 3
    assert worker._process is None


def test_a_worker_that_never_gets_ready_is_killed_with_a_clear_error(monkeypatch):
    w = DecodeWorker(Calibration.load(), timeout_s=1.0, start_timeout_s=0.0, parts=ALL)
    with pytest.raises(RuntimeError, match="did not start|did not take its set-up"):
        w.start()
    assert w._process is None
