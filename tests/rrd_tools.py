"""Reading a run.rrd with Rerun's own command-line tools (for the tests)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

RERUN = str(Path(sys.executable).parent / "rerun")

#: what every recording of the paper's scenario holds, in one process or over Zenoh
ENTITIES = ("/world/parts", "/world/targets", "/world/table", "/world/gripper", "/world/robot/frames", "/world/robot/links",
            "/world/head_camera", "/world/head_camera/image/blobs", "/world/forearm_camera/image",
            "/tree/activation", "/tree/potential", "/tree/state", "/tree/status",
            "/events/faults", "/events/resolutions", "/events/nodes", "/dialogue/turns", "/dialogue/confidence")


def rrd_print(path: Path, *args: str) -> str:
    done = subprocess.run([RERUN, "rrd", "print", *args, str(path)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stdout


def rows_per_entity(printed: str) -> dict[str, int]:
    rows: dict[str, int] = {}
    for count, entity in re.findall(r"^Chunk\(\S+\) with (\d+) rows \([^)]*\) - (\S+) - ", printed, re.M):
        rows[entity] = rows.get(entity, 0) + int(count)
    return rows


def recorded_paths(rows: dict[str, int]) -> list[str]:
    """The run's own entity paths (the blueprint's containers and views carry random ids)."""
    return sorted(entity for entity in rows if entity.split("/")[1] in ("world", "tree", "events", "dialogue", "run"))


def iso_seconds(duration: str) -> float:
    """ISO 8601 durations as Rerun prints them: PT11.05S, PT1M12.35S."""
    match = re.fullmatch(r"PT(?:(\d+)H)?(?:(\d+)M)?(?:([\d.]+)S)?", duration)
    hours, minutes, seconds = (float(g) if g else 0.0 for g in match.groups())
    return 3600 * hours + 60 * minutes + seconds
