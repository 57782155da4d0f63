"""A run as a Rerun recording: ``run.rrd`` in the report, live in a browser with ``hrc run --view``.

- :mod:`.recorder`: a bus subscriber that turns the run's messages (faults,
  dialogue turns, resolutions, node events, poses, the tree's levels) and
  the camera frames of the media channel into Rerun entities on the
  simulated-time and wall-time timelines;
- :mod:`.sampler`: the robot's side, which puts what only the robot's
  process sees on the bus when a recorder asks: poses, link frames and
  camera frames (JPEG) with their blobs;
- :mod:`.blueprint`: the layout a newcomer sees without arranging anything;
- :mod:`.viewer`: the Rerun web viewer on localhost, and checks of a saved recording.

Our own report files stay as they are; the recording is an addition.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

from kit.errors import InputError

RECORDING_FILE = "run.rrd"


def rerun_module():
    """The Rerun SDK, or one line saying how to get it."""
    try:
        import rerun
    except ImportError:
        raise InputError("Rerun is not installed (Python package rerun-sdk): run ./scripts/install.sh, "
                         "or run without a recording (hrc run --no-record)") from None
    return rerun


def rerun_program() -> str:
    """The ``rerun`` program that comes with the SDK's wheel, the binary itself: the venv's ``bin/rerun``
    is a Python wrapper that starts it as a child, which stopping the wrapper would leave running."""
    try:
        import rerun_cli

        binary = Path(rerun_cli.__file__).with_name("rerun")
        if binary.is_file():
            return str(binary)
    except ImportError:
        pass
    beside = Path(sys.executable).with_name("rerun")
    found = str(beside) if beside.is_file() else shutil.which("rerun")
    if not found:
        raise InputError("the 'rerun' program is not installed (it comes with the Python package rerun-sdk): "
                         "run ./scripts/install.sh")
    return found
