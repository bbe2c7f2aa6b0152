"""Reading and writing files the way every smc stage must: located errors, atomic writes.

Readers turn the operating system's complaints into one-line
:class:`~smc.errors.InputError` s naming the file; writers go through a
temporary file next to the target and rename it into place, so a failure or
Ctrl-C never leaves half a file behind.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from smc.errors import InputError

__all__ = ["read_bytes", "atomic_writer"]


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


@contextlib.contextmanager
def atomic_writer(path: str | Path, mode: str = "w") -> Iterator[IO]:
    """Open a temporary file next to ``path``; rename it over ``path`` on success.

    Raises:
        InputError: the target's directory does not exist.
    """
    target = Path(path)
    directory = target.parent if str(target.parent) else Path(".")
    if not directory.is_dir():
        raise InputError(f"cannot write {target}: directory {directory} does not exist")
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
    try:
        encoding = None if "b" in mode else "utf-8"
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
