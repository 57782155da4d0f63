"""PyBullet, imported without the ``pybullet build time: ...`` line it prints.

PyBullet's C code prints that line when it is imported, so a scene error
came out as two lines (the banner, then ``hrc: ...``).  Every module of
the project imports PyBullet from here (``from sim.bullet import pb``):
the first import runs with file descriptors 1 and 2 pointed at /dev/null,
and C's buffers are flushed there before they are pointed back.  An
import that fails still raises, with its message, as Python errors are
not printed by C.  :func:`c_output_silenced` does the same around any
other call whose C code prints (loading a URDF with its fixed links
merged lists every merge).
"""

from __future__ import annotations

import ctypes
import os
import sys
from contextlib import contextmanager


@contextmanager
def c_output_silenced():
    """File descriptors 1 and 2 on /dev/null for the block, C's buffers flushed there before they come back."""
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    saved = {fd: os.dup(fd) for fd in (1, 2)}
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        for fd in saved:
            os.dup2(devnull, fd)
        yield
        ctypes.CDLL(None).fflush(None)  # what is still in C's buffers when the output is not a terminal
    finally:
        for fd, copy in saved.items():
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)


def _quiet_import():
    with c_output_silenced():
        import pybullet
    return pybullet


pb = _quiet_import()
