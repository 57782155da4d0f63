"""SIGTERM and SIGINT stop a process of a run the way Ctrl-C does: every cleanup runs, and it says so.

Python's default for SIGTERM is to die on the spot: no ``finally`` runs, so
a launcher left its three nodes running (they wrote for another minute
into a hidden ``.partial`` folder that was never finished) and an
in-process run exited 143 without a word.  :func:`stopping_on_signals`
turns SIGTERM, SIGINT and SIGHUP into :class:`Stopped` (a
``KeyboardInterrupt``, so code that already cleans up after Ctrl-C cleans
up after ``kill`` too), raised in the main thread.  Whoever removes or
finishes something on the way out adds a note to the exception
(``err.add_note``), and the command line prints it all as one line
(:func:`describe`) and exits 128 + the signal's number, as a shell does.
A repeated signal while cleaning up is ignored: the cleanup is bounded.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

SIGNALS = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)


class Stopped(KeyboardInterrupt):
    """This process was asked to stop by ``signum``."""

    def __init__(self, signum: int = signal.SIGINT) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def exit_code(err: KeyboardInterrupt) -> int:
    return 128 + getattr(err, "signum", signal.SIGINT)


def describe(err: KeyboardInterrupt) -> str:
    """One line: which signal, and what was done about the work under way."""
    name = signal.Signals(getattr(err, "signum", signal.SIGINT)).name
    return "; ".join([f"stopped by {name}" + (" (Ctrl-C)" if name == "SIGINT" else "")] + getattr(err, "__notes__", []))


@contextmanager
def stopping_on_signals():
    """While inside, the signals raise :class:`Stopped` in the main thread (once); the old handlers come back after."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {signum: signal.signal(signum, _stop) for signum in SIGNALS}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def _stop(signum, frame) -> None:
    for other in SIGNALS:
        signal.signal(other, signal.SIG_IGN)  # the cleanup now under way is bounded; let it finish
    raise Stopped(signum)
