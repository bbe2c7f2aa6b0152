"""What every command shares: error reporting, atomic output, the console."""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO

import click
from rich.console import Console

from smc.errors import InputError, SmcError

__all__ = [
    "stderr",
    "report_error",
    "write_output",
    "atomic_writer",
    "warn",
    "SmcClickError",
]

#: Everything human-facing (progress bars, warnings, tables for people) goes to
#: stderr, so stdout stays clean for DOT, JSON and other machine output.
stderr = Console(stderr=True, highlight=False, soft_wrap=True)


def warn(message: str) -> None:
    """Print ``smc: warning: MESSAGE`` on stderr."""
    click.echo(f"smc: warning: {message}", err=True)


def report_error(error: SmcError) -> None:
    """Print an error as ``smc: error: FILE:LINE:COL: message`` plus context."""
    click.echo(f"smc: error: {error.headline()}", err=True)
    context = error.context()
    if context:
        click.echo(context, err=True)
    if error.hint:
        click.echo(f"  hint: {error.hint}", err=True)


class SmcClickError(click.ClickException):
    """Carries an :class:`SmcError` through click with the right exit status."""

    def __init__(self, error: SmcError) -> None:
        super().__init__(error.headline())
        self.error = error
        self.exit_code = error.exit_status

    def show(self, file: IO[str] | None = None) -> None:
        report_error(self.error)


@contextlib.contextmanager
def atomic_writer(path: str | Path, mode: str = "w") -> Iterator[IO]:
    """Open a temporary file next to ``path``; rename it over ``path`` on success.

    A failure (an exception, Ctrl-C) removes the temporary file, so a command
    never leaves a half-written output behind.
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
        os.replace(tmp_name, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp_name)
        raise


def write_output(text: str, output: str | None) -> None:
    """Write ``text`` to ``output`` atomically, or to stdout when it is ``None`` or ``-``."""
    if output is None or output == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    with atomic_writer(output) as handle:
        handle.write(text)
