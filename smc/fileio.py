"""Reading and writing files the way every smc stage must: located errors, atomic writes.

Readers turn the operating system's complaints into one-line
:class:`~smc.errors.InputError` s naming the file; writers go through a
temporary file (or directory) next to the target and rename it into place, so
a failure or Ctrl-C never leaves half a file behind. A rename never replaces
anything but a regular file: a symbolic link is written through (its target
is replaced), and a device, FIFO or socket (``-o /dev/stdout``) is written
into directly, since renaming over it would destroy it.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import stat
import tempfile
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import IO

from smc.errors import InputError

__all__ = ["atomic_directory", "atomic_writer", "check_directory_target", "read_bytes"]


def read_bytes(path: str | Path) -> bytes:
    """The bytes of ``path``.

    Raises:
        InputError: the file is missing, a directory, or unreadable.
    """
    name = str(path)
    try:
        return Path(path).read_bytes()
    except FileNotFoundError:
        raise InputError("no such file", file=name) from None
    except IsADirectoryError:
        raise InputError("is a directory, expected a file", file=name) from None
    except OSError as error:
        raise InputError(f"cannot read: {error.strerror}", file=name) from None


def _umask() -> int:
    current = os.umask(0)
    os.umask(current)
    return current


def _resolved_target(path: str | Path) -> Path:
    """Where writing ``path`` lands: a symbolic link's final target, else ``path`` itself."""
    target = Path(path)
    return Path(os.path.realpath(target)) if target.is_symlink() else target


def _is_special(target: Path) -> bool:
    """Whether ``target`` exists and is a device, FIFO or socket (not a regular file or directory)."""
    try:
        mode = os.stat(target).st_mode
    except FileNotFoundError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


@contextlib.contextmanager
def atomic_writer(path: str | Path, mode: str = "w") -> Iterator[IO]:
    """Open a temporary file next to ``path``; rename it over ``path`` on success.

    A symbolic link is followed (its target is what gets replaced); a
    device, FIFO or socket is opened and written directly.

    Raises:
        InputError: the target's directory does not exist, or it is a directory.
    """
    target = _resolved_target(path)
    encoding = None if "b" in mode else "utf-8"
    if target.is_dir():
        raise InputError(f"cannot write {path}: it is a directory")
    if _is_special(target):
        with open(target, mode, encoding=encoding) as handle:
            yield handle
        return
    directory = target.parent if str(target.parent) else Path(".")
    if not directory.is_dir():
        raise InputError(f"cannot write {path}: directory {directory} does not exist")
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, mode, encoding=encoding) as handle:
            yield handle
        # mkstemp creates 0600 files; give the result the permissions of an
        # ordinary new file (0666 less the umask), as `open` would have.
        os.chmod(tmp_name, 0o666 & ~_umask())
        os.replace(tmp_name, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp_name)
        raise


def check_directory_target(path: str | Path, *, replaceable: Callable[[Path], bool], what: str) -> Path:
    """Refuse a directory :func:`atomic_directory` could not write, before any work is done.

    The parent must exist, and ``path`` must be absent or a real directory
    (not a link) that ``replaceable`` accepts.
    """
    target = Path(path)
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"cannot write {target}: directory {parent} does not exist")
    exists = target.exists() or target.is_symlink()
    if exists and not (target.is_dir() and not target.is_symlink() and replaceable(target)):
        raise InputError(f"cannot write {target}: it exists and is not a {what}")
    return target


def atomic_directory(
    path: str | Path,
    files: Mapping[str, bytes],
    *,
    replaceable: Callable[[Path], bool],
    what: str = "directory",
) -> Path:
    """Write ``files`` (name -> bytes) as the directory ``path``, atomically.

    Everything is written and synced into a temporary directory next to
    ``path`` and renamed into place, so readers see the old directory or the
    new one, never a mix. An existing ``path`` is replaced only when
    ``replaceable(path)`` says so (a bundle replaces a bundle, nothing else);
    the old one is moved aside first and deleted only once the new one is in
    place.

    Raises:
        InputError: the parent directory is missing, or ``path`` exists and
            may not be replaced.
    """
    target = check_directory_target(path, replaceable=replaceable, what=what)
    parent = target.parent if str(target.parent) else Path(".")
    staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=parent))
    old: Path | None = None
    try:
        for name, data in files.items():
            with open(staging / name, "wb") as handle:
                handle.write(data)
                handle.flush()
                os.fsync(handle.fileno())
        os.chmod(staging, 0o777 & ~_umask())
        if target.exists():
            # A directory cannot be renamed over a non-empty one: move the old
            # one aside first; it is deleted only once the new one is in place.
            old = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".old", dir=parent))
            os.rename(target, old / target.name)
        os.rename(staging, target)
    except BaseException:
        if old is not None and not target.exists():
            with contextlib.suppress(OSError):
                os.rename(old / target.name, target)
        shutil.rmtree(staging, ignore_errors=True)
        raise
    finally:
        # Never delete the previous directory unless something valid is in place.
        if old is not None and target.exists():
            shutil.rmtree(old, ignore_errors=True)
    return target
