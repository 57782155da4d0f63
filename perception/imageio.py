"""Image and model files, with the one-line errors a user can act on."""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from kit.errors import InputError
from kit.outputs import write_atomically

from .histogram import HsvHistogramModel

DEFAULT_MODEL = Path(__file__).resolve().parent / "models" / "default.npz"


class ImageFileError(InputError):
    """An image or model file that is missing, unreadable or of the wrong kind."""


def read_rgb(path: str | os.PathLike) -> np.ndarray:
    """An image file as an RGB uint8 array."""
    path = Path(path)
    if not path.is_file():
        raise ImageFileError(f"image {path}: no such file; give the path of a PNG or JPEG image")
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None or image.size == 0:
        raise ImageFileError(f"image {path}: not a readable image; give a PNG or JPEG file")
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


def write_rgb(path: str | os.PathLike, rgb: np.ndarray, overwrite: bool = True) -> None:
    """Write an RGB array as PNG (or the suffix's format), atomically; ``overwrite=False``: only as a new file."""
    path = Path(path)
    suffix = path.suffix or ".png"
    try:
        ok, encoded = cv2.imencode(suffix, cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    except cv2.error:
        ok = False
    if not ok:
        raise ImageFileError(f"output {path}: cannot encode an image as {suffix}; use .png")
    if not path.parent.is_dir():
        raise ImageFileError(f"output {path}: folder {path.parent} does not exist; create it or choose another path")
    try:
        write_atomically(path, lambda temporary: temporary.write_bytes(encoded.tobytes()), overwrite=overwrite)
    except FileExistsError:
        raise ImageFileError(f"output {path}: already exists; nothing is overwritten, choose a new folder or name") from None
    except OSError as err:
        raise ImageFileError(f"output {path}: cannot write it ({err.strerror or err}); choose another path") from None


def read_model(path: str | os.PathLike | None = None) -> HsvHistogramModel:
    """A trained colour model; the committed default when ``path`` is None."""
    path = Path(path) if path is not None else DEFAULT_MODEL
    if not path.is_file():
        hint = "run 'hrc perception train --out MODEL'" if path == DEFAULT_MODEL else "give the .npz that 'hrc perception train' wrote"
        raise ImageFileError(f"model {path}: no such file; {hint}")
    try:
        return HsvHistogramModel.load(path)
    except (OSError, ValueError, KeyError) as err:
        reason = str(err) if isinstance(err, ValueError) and str(err) else type(err).__name__
        raise ImageFileError(f"model {path}: not a usable colour model ({reason}); give the .npz that 'hrc perception train' wrote") from None


def save_model(model: HsvHistogramModel, path: str | os.PathLike) -> None:
    path = Path(path)
    if not path.parent.is_dir():
        raise ImageFileError(f"output {path}: folder {path.parent} does not exist; create it or choose another path")
    if path.suffix != ".npz":
        raise ImageFileError(f"output {path}: a colour model is written as .npz; name it MODEL.npz")
    model.save(path)
