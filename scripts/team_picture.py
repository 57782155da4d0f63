"""docs/team_scene.png: the team scene from the side, and what robot B's head camera sees.

    .venv/bin/python scripts/team_picture.py [OUT.png]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from hrc.commands.sim import _caption  # noqa: E402
from perception.draw import annotate  # noqa: E402
from perception.imageio import write_rgb  # noqa: E402
from sim.bullet import pb  # noqa: E402
from sim.cameras import HEAD_CAMERA  # noqa: E402
from sim.sensing import Sensing  # noqa: E402
from sim.world import World  # noqa: E402

SIZE = (640, 480)


def side_view(world) -> np.ndarray:
    width, height = SIZE
    view = pb.computeViewMatrix([0.9, -2.4, 1.8], [0.9, 0.0, 0.75], [0, 0, 1])
    projection = pb.computeProjectionMatrixFOV(50, width / height, 0.1, 10)
    _, _, rgba, _, _ = pb.getCameraImage(width, height, view, projection, renderer=pb.ER_TINY_RENDERER,
                                         physicsClientId=world.client)
    return np.asarray(rgba, np.uint8).reshape(height, width, 4)[..., :3].copy()


def main(out: str = str(REPO / "docs" / "team_scene.png")) -> None:
    with World.load(REPO / "sim" / "scenes" / "eket_team.yaml") as world:
        b = world.robots["B"]
        head = HEAD_CAMERA.at(*SIZE).render(b)
        blobs = Sensing(b).detector.detect(head.rgb, head.robot_mask)
        picture = np.hstack([_caption(side_view(world), "robot A (left) and robot B across the table"),
                             _caption(annotate(head.rgb, blobs), "robot B's head camera: its side of the table")])
    write_rgb(Path(out), picture)
    print(out)


if __name__ == "__main__":
    main(*sys.argv[1:])
