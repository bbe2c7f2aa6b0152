"""What every command shares: error reporting, atomic output, the console."""

from __future__ import annotations

import sys
from typing import IO

import click
from rich.console import Console

from smc.errors import InputError, SmcError
from smc.fileio import atomic_writer
from smc.logic.syntaxes import SYNTAXES, SyntaxName
from smc.logic.taskfile import decode_task
from smc.pipeline import CompileInput, read_compile_input, text_compile_input

__all__ = [
    "stderr",
    "report_error",
    "write_output",
    "atomic_writer",
    "warn",
    "SmcClickError",
    "read_input",
    "syntax_option",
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

    def show(self, file: IO[str] | None = None) -> None:
        report_error(self.error)


def write_output(text: str, output: str | None) -> None:
    """Write ``text`` to ``output`` atomically, or to stdout when it is ``None`` or ``-``."""
    if output is None or output == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    with atomic_writer(output) as handle:
        handle.write(text)


def syntax_option(command):  # noqa: ANN001, ANN201 - a click decorator
    """The ``--syntax`` option of every command that reads a task."""
    return click.option(
        "--syntax",
        type=click.Choice(list(SYNTAXES)),
        default=None,
        help="How the formula is written: smc (default), spot (X is weak, X[!] strong) or ltlf2dfa "
        "(-> folds left, <-> below ->, U below R); a task file's '# syntax:' header may say it instead.",
    )(command)


def read_input(
    task: str | None, formula_text: str | None = None, syntax: SyntaxName | None = None
) -> CompileInput:
    """Read TASK (a file, or ``-`` for stdin) or ``--formula`` text: the input of compile and viz."""
    if (task is None) == (formula_text is None):
        raise InputError("give exactly one of TASK or --formula")
    if formula_text is not None:
        return text_compile_input(formula_text, "<formula>", syntax=syntax)
    if task == "-":
        return text_compile_input(decode_task(sys.stdin.buffer.read(), "<stdin>"), "<stdin>", syntax=syntax)
    assert task is not None
    return read_compile_input(task, syntax=syntax)
