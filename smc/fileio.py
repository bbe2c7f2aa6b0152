"""Reading and writing files the way every smc stage must: bounded reads, checked targets, atomic writes.

The rules, each decided here and nowhere else:

* **Reads are bounded.** :func:`read_bytes` and :func:`read_stream` refuse
  more than :data:`MAX_INPUT_BYTES` (``smc check /dev/zero`` stops at once),
  and turn the operating system's complaints into one-line
  :class:`~smc.errors.InputError` s naming the file.
* **Targets are checked before any work.** :func:`check_output_file` and
  :func:`check_directory_target` refuse a missing or unwritable folder, or a
  folder where a file is wanted, before a command computes anything, so a
  long training run is never wasted on a bad ``-o``.
* **Writing an output never harms anything but that output.** Writers go
  through a temporary file (or directory) next to the target and rename it
  into place, so a failure or Ctrl-C never leaves half a file behind. A
  rename never replaces anything but a regular file (or a bundle directory):
  a symbolic link is written through (its target is replaced atomically, the
  link is kept), and a device, FIFO or socket (``-o /dev/null``,
  ``-o /dev/stdout``) is written into directly, since renaming over it would
  destroy it.
* **A write that fails while running** (a full disk, ``-o /dev/full``) is an
  :class:`~smc.errors.OutputError`: one line, exit status 1.
"""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import stat
import tempfile
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import IO, BinaryIO

from smc.errors import InputError, LimitError, OutputError

__all__ = [
    "MAX_INPUT_BYTES",
    "atomic_directory",
    "atomic_writer",
    "check_directory_target",
    "check_output_file",
    "check_writable_directory",
    "output_target",
    "read_bytes",
    "read_stream",
    "same_file",
    "write_all",
]

#: The largest input file smc reads whole (a task, a machine file, a manifest, an alphabet).
MAX_INPUT_BYTES = 64 * 1024 * 1024


def _too_large(name: str, limit: int) -> LimitError:
    return LimitError(f"larger than {limit:,} bytes, the most smc reads from an input file", file=name)


def read_bytes(path: str | Path, *, limit: int = MAX_INPUT_BYTES, regular: bool = False) -> bytes:
    """The bytes of ``path``, at most ``limit`` of them.

    ``regular`` refuses anything but a regular file (a FIFO, a device, a
    socket) without reading it: for files only smc writes, where a FIFO would
    block the command and a device is never what was meant. It is opened
    without blocking, so a FIFO with no writer is refused at once.

    Raises:
        InputError: the file is missing, a directory, unreadable, or (with
            ``regular``) not a regular file.
        LimitError: it holds more than ``limit`` bytes (checked while reading,
            so an endless device such as ``/dev/zero`` stops at once).
    """
    name = str(path)
    try:
        fd = os.open(path, os.O_RDONLY | (os.O_NONBLOCK if regular else 0))
        try:
            info = os.fstat(fd)
            if stat.S_ISDIR(info.st_mode):
                raise InputError("is a directory, expected a file", file=name)
            if regular and not stat.S_ISREG(info.st_mode):
                raise InputError("is not a regular file (a FIFO, device or socket)", file=name)
            if stat.S_ISREG(info.st_mode) and info.st_size > limit:
                raise _too_large(name, limit)
            with open(fd, "rb", closefd=False) as handle:
                return read_stream(handle, name, limit=limit)
        finally:
            os.close(fd)
    except FileNotFoundError:
        raise InputError("no such file", file=name) from None
    except OSError as error:
        raise InputError(f"cannot read: {error.strerror}", file=name) from None


def read_stream(stream: BinaryIO, name: str, *, limit: int = MAX_INPUT_BYTES) -> bytes:
    """Everything ``stream`` holds (standard input, say), at most ``limit`` bytes.

    Raises:
        LimitError: the stream holds more than ``limit`` bytes.
    """
    data = stream.read(limit + 1)
    if len(data) > limit:
        raise _too_large(name, limit)
    return data


def same_file(first: str | Path, second: str | Path) -> bool:
    """Whether two names lead to the same existing file (through links, ``./``, hard links)."""
    try:
        return os.path.samefile(first, second)
    except OSError:
        return os.path.realpath(first) == os.path.realpath(second)


def write_all(fd: int, data: bytes) -> None:
    """Write every byte of ``data`` to the file descriptor ``fd``, or raise the OSError that stopped it.

    Python's buffered files can report a partial write to a pipe whose reader
    has gone (``| head -1``) as a success and drop the rest; this loop never does.
    """
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view) :]


def _umask() -> int:
    current = os.umask(0)
    os.umask(current)
    return current


def output_target(path: str | Path) -> Path:
    """Where writing ``path`` lands: a symbolic link's final target, else ``path`` itself.

    A link to a device, FIFO, socket or pipe (``/dev/stdout`` is a link to
    ``/proc/self/fd/1``, which may name a pipe with no path) is written
    through the link itself.
    """
    target = Path(path)
    if not target.is_symlink():
        return target
    try:
        mode = os.stat(target).st_mode
    except OSError:  # a dangling link: its target is created
        return Path(os.path.realpath(target))
    return Path(os.path.realpath(target)) if stat.S_ISREG(mode) or stat.S_ISDIR(mode) else target


def _is_special(target: Path) -> bool:
    """Whether ``target`` exists and is a device, FIFO or socket (not a regular file or directory)."""
    try:
        mode = os.stat(target).st_mode
    except OSError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


def _directory_of(target: Path) -> Path:
    return target.parent if str(target.parent) else Path(".")


def check_writable_directory(directory: Path, shown: str | Path) -> None:
    """Refuse a missing folder, or one a file cannot be created in (tried, not guessed: root, read-only mounts).

    Raises:
        InputError: ``cannot write SHOWN: ...``, naming ``directory`` and the reason.
    """
    if not directory.is_dir():
        raise InputError(f"cannot write {shown}: directory {directory} does not exist")
    try:
        fd, probe = tempfile.mkstemp(prefix=".smc-probe.", dir=directory)
    except OSError as error:
        raise InputError(f"cannot write {shown}: directory {directory} is not writable ({error.strerror})") from None
    os.close(fd)
    os.unlink(probe)


def check_output_file(path: str | Path) -> Path:
    """Refuse an output file :func:`atomic_writer` could not write, before any work is done; return its target.

    A device, FIFO or socket is accepted as it is (it is written into); a
    directory, a missing or unwritable folder, or an existing file that may
    not be written is refused.

    Raises:
        InputError: naming the path and the reason.
    """
    target = output_target(path)
    if target.is_dir():
        raise InputError(f"cannot write {path}: it is a directory")
    if _is_special(target):
        return target
    check_writable_directory(_directory_of(target), path)
    if target.exists() and not os.access(target, os.W_OK):
        raise InputError(f"cannot write {path}: the file is read-only")
    return target


@contextlib.contextmanager
def atomic_writer(path: str | Path, mode: str = "w") -> Iterator[IO]:
    """Open a temporary file next to ``path``; rename it over ``path`` on success.

    A symbolic link is followed (its target is what gets replaced); a
    device, FIFO or socket is opened and written directly. A file that is
    replaced keeps its permissions; a new one gets ``0666`` less the umask.

    Raises:
        InputError: the target cannot be written (see :func:`check_output_file`).
        OutputError: writing failed on the way (a full disk).
    """
    target = check_output_file(path)
    encoding = None if "b" in mode else "utf-8"
    if _is_special(target):
        # Gathered first, then written whole: a buffered file object may drop
        # the rest of a large write to a pipe whose reader left, silently.
        gathered: io.BytesIO | io.StringIO = io.BytesIO() if "b" in mode else io.StringIO()
        yield gathered
        data = gathered.getvalue()
        try:
            fd = os.open(target, os.O_WRONLY)
            try:
                write_all(fd, data if isinstance(data, bytes) else data.encode("utf-8"))
            finally:
                os.close(fd)
        except OSError as error:
            raise OutputError(f"cannot write {path}: {error.strerror or error}") from None
        return
    try:
        permissions = stat.S_IMODE(os.stat(target).st_mode)
    except FileNotFoundError:
        permissions = 0o666 & ~_umask()
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=_directory_of(target))
    try:
        with os.fdopen(fd, mode, encoding=encoding) as handle:
            yield handle
        # mkstemp creates 0600 files; give the result the permissions it is due.
        os.chmod(tmp_name, permissions)
        os.replace(tmp_name, target)
    except BaseException as error:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp_name)
        if isinstance(error, OSError):
            raise OutputError(f"cannot write {path}: {error.strerror or error}") from None
        raise


def check_directory_target(path: str | Path, *, replaceable: Callable[[Path], bool], what: str) -> Path:
    """Refuse a directory :func:`atomic_directory` could not write, before any work is done; return its target.

    The parent must exist and be writable, and the target (a symbolic link's
    own target) must be absent or a directory that ``replaceable`` accepts.
    """
    target = output_target(path)
    check_writable_directory(_directory_of(target), path)
    if target.exists() and not (target.is_dir() and replaceable(target)):
        raise InputError(f"cannot write {path}: it exists and is not a {what}")
    if Path(path).is_symlink() and not target.exists():
        raise InputError(f"cannot write {path}: it is a link to {target}, which does not exist")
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
    place. A symbolic link to a directory is kept: its target is replaced.

    Raises:
        InputError: the parent directory is missing or unwritable, or
            ``path`` exists and may not be replaced.
        OutputError: writing failed on the way (a full disk).
    """
    target = check_directory_target(path, replaceable=replaceable, what=what)
    parent = _directory_of(target)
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
    except BaseException as error:
        if old is not None and not target.exists():
            with contextlib.suppress(OSError):
                os.rename(old / target.name, target)
        shutil.rmtree(staging, ignore_errors=True)
        if isinstance(error, OSError):
            raise OutputError(f"cannot write {path}: {error.strerror or error}") from None
        raise
    finally:
        # Never delete the previous directory unless something valid is in place.
        if old is not None and target.exists():
            shutil.rmtree(old, ignore_errors=True)
    return target
