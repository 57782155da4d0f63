"""``hrc perception train|detect``: the colour model and the blob detector."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import cv2
import numpy as np

from hrc.commands import options
from kit.outputs import new_file
from kit.schema import Bounds
from perception.blobs import BlobDetector
from perception.draw import annotate
from perception.imageio import DEFAULT_MODEL, ImageFileError, read_model, read_rgb, save_model, write_rgb

DEFAULT_SAMPLES = 48
#: a frame takes about a second to render and its pixels stay in memory until the model is fitted
SAMPLES = Bounds(1, 2000, whole=True)
VARIATIONS = Bounds(0, 20, whole=True)


def register(commands) -> None:
    group = commands.add_parser("perception", help="train the colour model, detect part blobs in an image",
                                description="Colour-blob perception of the six EKET parts (HSV histogram model).")
    actions = group.add_subparsers(dest="perception_command", metavar="ACTION", required=True)

    train = actions.add_parser("train", help="render labelled samples in the simulator and write a colour model",
                               description="Renders the scene from the head and forearm cameras with the parts scattered "
                               "and the light varied, adds exposure, white-balance and noise variations, and writes the "
                               "HSV histogram model (.npz).")
    train.add_argument("--out", required=True, metavar="MODEL.npz", help="where to write the model")
    train.add_argument("--scene", metavar="FILE", help="scene YAML (default: the EKET scene)")
    train.add_argument("--samples", type=SAMPLES.argtype, default=DEFAULT_SAMPLES,
                       help=f"rendered frames, {SAMPLES.text} (default {DEFAULT_SAMPLES})")
    train.add_argument("--variations", type=VARIATIONS.argtype, default=3,
                       help=f"light/noise variations counted per frame, {VARIATIONS.text} (default 3)")
    train.add_argument("--seed", type=options.SEED.argtype, default=0, help="the seed of the scattering and the variations (default 0)")
    train.set_defaults(func=train_command)

    detect = actions.add_parser("detect", help="print the largest blob of each part colour in an image",
                                epilog="example: hrc perception detect head.png --out annotated.png --json")
    detect.add_argument("image", help="a PNG or JPEG image")
    detect.add_argument("--model", metavar="MODEL.npz", help=f"colour model (default {DEFAULT_MODEL.name}, committed)")
    detect.add_argument("--mask", metavar="MASK.png", help="robot pixels to ignore (non-zero = robot), same size as the image")
    detect.add_argument("--out", metavar="ANNOTATED.png", help="also write the image with the blobs drawn (a new file)")
    detect.add_argument("--json", action="store_true", help="print the blobs as JSON")
    detect.set_defaults(func=detect_command)


def train_command(args) -> int:
    out = new_file(args.out, (".npz",), error=ImageFileError)
    from perception.training import train_model
    from sim.cameras import training_frames
    from sim.world import World

    with World.load(args.scene, seed=args.seed) as world:
        frames = training_frames(world, args.samples, seed=args.seed)
        model = train_model(((f.rgb, f.training_labels()) for f in frames), seed=args.seed, variations=args.variations)
    save_model(model, out)
    counts = model.pixel_counts()
    print(f"wrote {out}: {args.samples} frames x {1 + args.variations} variations; pixels "
          + ", ".join(f"{name} {n}" for name, n in counts.items()))
    return 0


def read_mask(path: str, shape: tuple[int, int]) -> np.ndarray:
    mask_path = Path(path)
    if not mask_path.is_file():
        raise ImageFileError(f"--mask {mask_path}: no such file; give a PNG whose non-zero pixels are the robot")
    mask = cv2.imread(str(mask_path), cv2.IMREAD_GRAYSCALE)
    if mask is None:
        raise ImageFileError(f"--mask {mask_path}: not a readable image; give a PNG whose non-zero pixels are the robot")
    if mask.shape != shape:
        raise ImageFileError(f"--mask {mask_path}: {mask.shape[1]}x{mask.shape[0]} does not match the image's {shape[1]}x{shape[0]}")
    return mask > 0


def detect_command(args) -> int:
    if args.out:
        new_file(args.out, (".png", ".jpg", ".jpeg"), error=ImageFileError)
    rgb = read_rgb(args.image)
    model = read_model(args.model)
    mask = read_mask(args.mask, rgb.shape[:2]) if args.mask else None
    blobs = BlobDetector(model).detect(rgb, mask)
    if args.out:
        write_rgb(args.out, annotate(rgb, blobs))
    if args.json:
        json.dump({"image": str(args.image), "width": rgb.shape[1], "height": rgb.shape[0],
                   "blobs": [blob.to_json() for blob in blobs.values()]}, sys.stdout, indent=2)
        print()
    else:
        print(f"{args.image}: {rgb.shape[1]}x{rgb.shape[0]}, {len(blobs)} part colour(s) found")
        for blob in blobs.values():
            x, y, w, h = blob.bbox
            print(f"  {blob.colour:11s} area {blob.area:6d} px  centre ({blob.centroid[0]:6.1f}, {blob.centroid[1]:6.1f})  box {w}x{h} at ({x}, {y})")
        if args.out:
            print(f"wrote {args.out}")
    return 0
