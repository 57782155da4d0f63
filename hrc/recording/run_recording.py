"""The recording of one run: a recorder on the bus of the node that writes the report."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from kit.errors import InputError

#: simulated frames per second a camera may be recorded at
MAX_CAMERA_HZ = 30.0


@dataclass
class RecordingOptions:
    enabled: bool = True
    #: camera frames per simulated second (each camera); the tree and the poses go at ``state_hz``
    camera_hz: float = 2.0
    state_hz: float = 5.0
    #: where a live viewer takes the recording as it happens (``hrc run --view``), e.g. rerun+http://127.0.0.1:9876/proxy
    live_url: str | None = None

    def check(self) -> "RecordingOptions":
        for name in ("camera_hz", "state_hz"):
            value = getattr(self, name)
            if not 0 < value <= MAX_CAMERA_HZ:
                raise InputError(f"--{name.replace('_', '-')} {value:g}: must be above 0 and at most {MAX_CAMERA_HZ:g} "
                                 "frames per simulated second")
        return self


class RunRecording:
    """Subscribes to the run's topics on ``bus`` (and asks for poses, levels and frames) until closed."""

    def __init__(self, path: Path, options: RecordingOptions, bus, name: str) -> None:
        from .blueprint import run_blueprint
        from .recorder import RunRecorder

        options.check()
        self.recorder = RunRecorder(path, options.live_url, run_blueprint(), name)
        self.recorder.subscribe(bus, options.camera_hz, options.state_hz)
        self._summary: dict | None = None

    def close(self) -> dict:
        """Close the file; returns what was recorded (for the summary)."""
        if self._summary is None:
            self._summary = self.recorder.close()
        return self._summary
