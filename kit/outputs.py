"""Where a command writes: checked before any work, never overwriting, never half-written.

Every command that writes a file or a folder a user named (``--out``,
``--record``) asks here first, so the same mistakes get the same line:
a folder where a file was meant, the wrong suffix, a file that already
exists (nothing is ever overwritten, as ``hrc run --out`` never was), a
folder that does not exist or cannot be written.  Writability is probed
by creating and removing a file there, which also holds for root, for
whom permission bits say nothing.  The file itself is then written under
a temporary name and renamed, and the temporary file never outlives a
failure.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Callable

from kit.errors import InputError


def _writable(folder: Path) -> str | None:
    """Why ``folder`` cannot take a new file, or None."""
    try:
        with tempfile.TemporaryFile(dir=folder):
            return None
    except OSError as err:
        return err.strerror or type(err).__name__


def new_file(path, suffixes: tuple[str, ...], option: str = "--out", error: type[InputError] = InputError) -> Path:
    """``path`` checked as a new file with one of ``suffixes`` in an existing, writable folder."""
    path = Path(path)
    names = " or ".join(suffixes)
    if path.is_dir():
        raise error(f"{option} {path}: is a folder; give a file name ending in {names}")
    if path.suffix.lower() not in suffixes:
        raise error(f"{option} {path}: give a file name ending in {names}")
    if path.exists():
        raise error(f"{option} {path}: already exists; nothing is overwritten, so choose a new name or remove it")
    if not path.parent.is_dir():
        raise error(f"{option} {path}: folder {path.parent} does not exist; create it or choose another path")
    problem = _writable(path.parent)
    if problem:
        raise error(f"{option} {path}: cannot write in {path.parent} ({problem}); choose another path")
    return path


def write_new_file(path: Path, write: Callable[[Path], None], option: str = "--out",
                   error: type[InputError] = InputError) -> Path:
    """Call ``write(temporary)``, then give it its name; on any failure nothing is left behind."""
    path = Path(path)
    partial = path.with_name(f".{path.stem}.part{path.suffix}")
    try:
        write(partial)
        if path.exists():
            raise error(f"{option} {path}: appeared while it was being written; nothing is overwritten, choose a new name")
        os.replace(partial, path)
    except OSError as err:
        raise error(f"{option} {path}: cannot write it ({err.strerror or err}); choose another path") from None
    finally:
        partial.unlink(missing_ok=True)
    return path


def usable_folder(path, option: str = "--out", error: type[InputError] = InputError, create: bool = True) -> Path:
    """``path`` as a folder that exists (created if missing) and takes new files."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise error(f"{option} {path}: is a file; give a folder")
    if not path.exists():
        if not create:
            raise error(f"{option} {path}: no such folder; create it or choose another")
        try:
            path.mkdir(parents=True)
        except OSError as err:
            raise error(f"{option} {path}: cannot create the folder ({err.strerror or err}); choose another path") from None
    problem = _writable(path)
    if problem:
        raise error(f"{option} {path}: cannot write in it ({problem}); choose another folder")
    return path
