"""``hrc sim check|view``: validate a scene, and look at it through the robot's cameras."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np

from kit.errors import InputError
from kit.outputs import usable_folder
from kit.schema import Bounds
from perception.draw import annotate
from perception.imageio import write_rgb

#: sensor noise a camera may be given, in grey levels (the fault tests use 6)
NOISE = Bounds(0.0, 100.0)
OUTSIDE_SIZE = (800, 600)
#: what 'hrc sim view' writes into --out
VIEW_FILES = ("outside.png", "head_raw.png", "head_mask.png", "head.png", "forearm.png")


def register(commands) -> None:
    group = commands.add_parser("sim", help="check a scene; pictures from outside, the head and the forearm camera",
                                description="The PyBullet world: a PR2 at a table with the six EKET parts.")
    actions = group.add_subparsers(dest="sim_command", metavar="ACTION", required=True)

    check = actions.add_parser("check", help="load and validate a scene file (exit 0, or one line and exit 2)")
    check.add_argument("--scene", metavar="FILE", help="scene YAML (default: the EKET scene)")
    check.set_defaults(func=check_command)

    view = actions.add_parser("view", help="write PNGs: outside view, head camera and forearm camera with detected blobs",
                              epilog="example: hrc sim view --out out/view --hold pink_bar")
    view.add_argument("--scene", metavar="FILE", help="scene YAML (default: the EKET scene)")
    view.add_argument("--out", required=True, metavar="DIR", help="folder for the PNGs (created if missing)")
    view.add_argument("--hold", metavar="PART", help="first pick PART up and carry it (step 5), so the forearm camera sees it held")
    view.add_argument("--noise", type=float, default=0.0,
                      help=f"sensor noise sigma added to the camera images, {NOISE.text} grey levels (default 0)")
    view.set_defaults(func=view_command)


def check_command(args) -> int:
    from sim.world import World

    with World.load(args.scene) as world:
        print(f"{world.scene.path}: ok ({len(world.parts)} parts, every place target within reach)")
    return 0


def _check_out(path: str) -> Path:
    """--out as a folder that will take the PNGs without overwriting any (made only once the scene is checked)."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: is a file; give a folder for the PNGs")
    taken = [name for name in VIEW_FILES if (out / name).exists()]
    if taken:
        raise InputError(f"--out {out}: already holds {', '.join(taken)}; nothing is overwritten, so choose a new "
                         "folder or remove them")
    return out


def _carry(world, sensing, part: str) -> None:
    from architecture.behavior import Status
    from sim.pick_and_place import PickAndPlace

    if part not in world.parts:
        raise InputError(f"--hold {part}: no such part; expected one of {', '.join(world.parts)}")
    pnp = PickAndPlace(world, part, locate=sensing.locate)
    pnp.start()
    pnp.run_to_step(5)
    for _ in range(6):
        pnp.step()
    if pnp.status is not Status.RUNNING:
        raise InputError(f"--hold {part}: the robot could not pick it up ({pnp.failure or pnp.status.value})")


def outside_view(world) -> np.ndarray:
    """The scene from the front-left, above the table, looking back at the robot."""
    from sim.bullet import pb

    width, height = OUTSIDE_SIZE
    view = pb.computeViewMatrix([1.9, 1.2, 1.9], [0.45, -0.1, 0.75], [0, 0, 1])
    projection = pb.computeProjectionMatrixFOV(50, width / height, 0.1, 10)
    _, _, rgba, _, _ = pb.getCameraImage(width, height, view, projection, renderer=pb.ER_TINY_RENDERER,
                                         physicsClientId=world.client)
    return np.asarray(rgba, np.uint8).reshape(height, width, 4)[..., :3].copy()


def _caption(rgb: np.ndarray, text: str) -> np.ndarray:
    """The picture with a caption strip on top (the strip covers nothing of the image)."""
    strip = np.zeros((22, rgb.shape[1], 3), np.uint8)
    cv2.putText(strip, text, (6, 15), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
    return np.vstack([strip, rgb])


def view_command(args) -> int:
    from sim.cameras import FOREARM_CAMERA, HEAD_CAMERA
    from sim.sensing import Sensing
    from sim.world import World

    problem = NOISE.problem(args.noise)
    if problem:
        raise InputError(f"--noise: {problem}")
    out = _check_out(args.out)
    written = []
    with World.load(args.scene) as world:  # the scene and --hold are checked before --out is made
        if args.hold and args.hold not in world.parts:
            raise InputError(f"--hold {args.hold}: no such part; expected one of {', '.join(world.parts)}")
        usable_folder(out)
        sensing = Sensing(world, noise_sigma=args.noise)
        if args.hold:
            _carry(world, sensing, args.hold)

        def save(name: str, rgb: np.ndarray) -> None:
            write_rgb(out / name, rgb, overwrite=False)
            written.append(out / name)

        save("outside.png", _caption(outside_view(world), "outside"))

        head = HEAD_CAMERA.at(640, 480).render(world)
        if args.noise > 0:
            head.rgb = sensing._noisy(head).rgb
        blobs = sensing.detector.detect(head.rgb, head.robot_mask)
        head_sensing = Sensing(world, model=sensing.model, head_camera=HEAD_CAMERA.at(640, 480), noise_sigma=args.noise)
        sightings = head_sensing.head_view().sightings
        labels = {c: f"{c} ({s.centre[0]:.2f}, {s.centre[1]:.2f})" for c, s in sightings.items()}
        save("head_raw.png", head.rgb)
        save("head_mask.png", np.repeat(head.robot_mask[..., None].astype(np.uint8) * 255, 3, axis=2))
        save("head.png", _caption(annotate(_shade(head.rgb, head.robot_mask), blobs, labels),
                                  "head camera: robot pixels (shaded) masked; perceived x, y in m"))

        forearm_camera = FOREARM_CAMERA.at(320, 240)
        forearm = forearm_camera.render(world)
        fblobs = sensing.detector.detect(forearm.rgb, forearm.robot_mask)
        picture = annotate(_shade(forearm.rgb, forearm.robot_mask), fblobs)
        caption = "forearm camera"
        if args.hold:
            check = sensing.held(args.hold, forearm)
            _draw_window(picture, check)
            caption += f": {args.hold} held={check.held} score={check.score:.2f}"
        save("forearm.png", _caption(picture, caption))
        summary = {"scene": str(world.scene.path), "written": [str(p) for p in written],
                   "perceived": {c: s.to_json() for c, s in sightings.items()}}
    print(json.dumps(summary, indent=2))
    return 0


def _shade(rgb: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Grey out the robot's own pixels so the picture shows what the detector ignored."""
    out = rgb.copy()
    out[mask] = (0.35 * out[mask] + 0.65 * np.array([90, 90, 110])).astype(np.uint8)
    return out


def _draw_window(picture: np.ndarray, check) -> None:
    from perception.held import WINDOW_HALF_WIDTH

    half = int(round(WINDOW_HALF_WIDTH * picture.shape[1]))
    u, v = (int(round(c)) for c in check.grasp_pixel)
    colour = (0, 255, 0) if check.held else (255, 0, 0)
    cv2.rectangle(picture, (u - half, v - half), (u + half, v + half), colour, 2)
