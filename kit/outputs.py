"""Where a command writes: checked before any work, never overwriting, never half-written.

Every command that writes a file or a folder a user named (``--out``,
``--record``) asks here first, so the same mistakes get the same line:
a folder where a file was meant, the wrong suffix, a file that already
exists (nothing is ever overwritten, as ``hrc run --out`` never was), a
folder that does not exist or cannot be written.  Writability is probed
by creating and removing a file there, which also holds for root, for
whom permission bits say nothing.

Every file is then written by :func:`write_atomically`: under a fresh
name beside its target that no user file can have (``tempfile.mkstemp``
makes it, so it did not exist), given the mode the user's umask asks for
(mkstemp's own 0600 would hide a report from the group the user shares
it with), and renamed to its name in one step, so a reader never sees
half a file and the temporary file never outlives a failure.  A new file
takes its name by a hard link, which fails if a file of that name
appeared meanwhile: nothing is overwritten even then.
"""

from __future__ import annotations

import errno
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


def umask() -> int:
    """The process's umask, read without changing it where Linux allows (os.umask can only set it)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    current = os.umask(0o077)
    os.umask(current)
    return current


def write_atomically(path, write: Callable[[Path], None], overwrite: bool = True) -> Path:
    """Call ``write(temporary)`` on a fresh file beside ``path`` (same suffix), then rename it to ``path``.

    ``overwrite=False``: a file already at ``path`` is never replaced (``FileExistsError``).
    OSError from writing or renaming reaches the caller, who knows which option to name.
    """
    path = Path(path)
    handle, name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}", dir=path.parent)
    os.close(handle)
    temporary = Path(name)
    try:
        os.chmod(temporary, 0o666 & ~umask())
        write(temporary)
        if overwrite:
            os.replace(temporary, path)
        else:
            _link_new(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)
    return path


def _link_new(temporary: Path, path: Path) -> None:
    try:
        os.link(temporary, path)  # atomic, and refuses an existing name
    except FileExistsError:
        raise
    except OSError:  # a file system without hard links: check, then rename (a small window, not none)
        if path.exists():
            raise FileExistsError(errno.EEXIST, "File exists", str(path)) from None
        os.replace(temporary, path)


def write_new_file(path: Path, write: Callable[[Path], None], option: str = "--out",
                   error: type[InputError] = InputError) -> Path:
    """Call ``write(temporary)``, then give it its new name; on any failure nothing is left behind."""
    path = Path(path)
    try:
        write_atomically(path, write, overwrite=False)
    except FileExistsError:
        raise error(f"{option} {path}: appeared while it was being written; nothing is overwritten, choose a new name") from None
    except OSError as err:
        raise error(f"{option} {path}: cannot write it ({err.strerror or err}); choose another path") from None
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
