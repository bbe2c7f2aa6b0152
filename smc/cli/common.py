"""What every command shares: error reporting, checked outputs, bounded numbers, the console.

The rules every option follows live here, so a new option inherits them by
using these types:

* an output file option is :class:`OutputFile` (its suffix must be one the
  option writes, its folder must exist and be writable, and it must not be a
  directory, all checked when the command line is read, before any work); a
  bundle directory option is :class:`OutputDirectory`;
* a command is an :class:`SmcCommand`, which refuses an output that names one
  of the command's input files (``-o`` equal to the task) before running;
* seeds are :data:`SEED`, discounts :data:`DISCOUNT`, state limits
  :data:`STATE_LIMIT`, and other numbers that cost memory use the bounds of
  :mod:`smc.limits`, so ``--help`` says the bound;
* long work polls :func:`interruptible`'s flag, so Ctrl-C keeps what was done.
"""

from __future__ import annotations

import re
import signal
import sys
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import click

from smc.cli.interrupts import interrupt_requested
from smc.documents import SUFFIXES, syntax_of
from smc.errors import InputError, OutputError, SmcError
from smc.fileio import atomic_writer, check_output_file, read_stream, same_file, write_all
from smc.limits import MAX_SEED, MAX_STATES_LIMIT
from smc.logic.syntaxes import SYNTAXES, SyntaxName

if TYPE_CHECKING:  # the compiler (BDDs, networkx) loads only for the commands that compile: not for smc check
    from rich.console import Console

    from smc.pipeline import CompileInput

__all__ = [
    "DISCOUNT",
    "OutputDirectory",
    "OutputFile",
    "SEED",
    "STATE_LIMIT",
    "SmcClickError",
    "SmcCommand",
    "atomic_writer",
    "check_suffix",
    "interruptible",
    "print_route",
    "read_input",
    "read_stdin",
    "report_error",
    "route_cells",
    "start_kwargs",
    "state_name",
    "stderr",
    "syntax_option",
    "warn",
    "warn_all",
    "write_output",
    "write_stdout",
]

#: Everything human-facing (progress bars, warnings, tables for people) goes to
#: stderr, so stdout stays clean for DOT, JSON and other machine output.
stderr: Console  # made on first use (__getattr__)


def __getattr__(name: str) -> Any:
    """:data:`stderr`, made when first asked for: rich's console was a fifth of ``smc compile``'s start, which prints no table."""
    if name == "stderr":
        from rich.console import Console

        console = globals()["stderr"] = Console(stderr=True, highlight=False, soft_wrap=True)
        return console
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

#: Every ``--seed``: what numpy and Gymnasium accept.
SEED = click.IntRange(0, MAX_SEED)

#: Every ``--gamma``: a discount strictly between 0 and 1.
DISCOUNT = click.FloatRange(0, 1, min_open=True, max_open=True)

#: Every ``--max-states``: how far a translation may grow before it stops.
STATE_LIMIT = click.IntRange(1, MAX_STATES_LIMIT)


def warn(message: str) -> None:
    """Print ``smc: warning: MESSAGE`` on stderr."""
    click.echo(f"smc: warning: {message}", err=True)


#: :func:`warn_all` shows at most this many warnings of one kind, and this many in all;
#: the rest are counted (a 100,000-state chain would otherwise print 100,000 lines).
MAX_WARNINGS_OF_A_KIND = 5
MAX_WARNINGS_SHOWN = 20
#: Hidden kinds named one by one in the count, and how much of a kind's first message is quoted.
_KINDS_NAMED = 3
_QUOTED = 80


def _kind(message: str) -> str:
    """What makes warnings alike: the message with its numbers (states, lines) left out."""
    return re.sub(r"\d+", "#", message)


def warn_all(messages: Iterable[str]) -> None:
    """Print a command's warnings with :func:`warn`, the first few of each kind and a count of the rest.

    Every command prints its warnings through here, so no input can flood
    the terminal: past :data:`MAX_WARNINGS_OF_A_KIND` of one kind (messages
    alike but for their numbers) or :data:`MAX_WARNINGS_SHOWN` in all, a
    warning is counted, and the counts close the list ("... and 99,995 more
    warnings like 'state 5: ...'").
    """
    shown: dict[str, int] = {}
    hidden: dict[str, int] = {}  # per kind, in the order first hidden
    example: dict[str, str] = {}  # per hidden kind, its first hidden message
    for message in messages:
        kind = _kind(message)
        if sum(shown.values()) < MAX_WARNINGS_SHOWN and shown.get(kind, 0) < MAX_WARNINGS_OF_A_KIND:
            warn(message)
            shown[kind] = shown.get(kind, 0) + 1
        else:
            hidden[kind] = hidden.get(kind, 0) + 1
            example.setdefault(kind, message)
    for kind in list(hidden)[:_KINDS_NAMED]:
        quoted = example[kind] if len(example[kind]) <= _QUOTED else example[kind][: _QUOTED - 3] + "..."
        warn(f"... and {_count(hidden[kind], 'more warning')} like {quoted!r}")
    others = list(hidden)[_KINDS_NAMED:]
    if others:
        warn(f"... and {_count(sum(hidden[k] for k in others), 'more warning')} of {_count(len(others), 'other kind')}")


def _count(n: int, noun: str) -> str:
    return f"{n:,} {noun}{'s' if n != 1 else ''}"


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


def check_suffix(path: str, syntaxes: Iterable[str]) -> None:
    """Refuse an output name whose suffix announces a format the option does not write.

    A name without a suffix (``/dev/null``, ``/dev/stdout``, a FIFO) takes the
    option's default format.

    Raises:
        InputError: listing the suffixes the option writes.
    """
    suffix = Path(path).suffix
    allowed = tuple(syntaxes)
    if not suffix or syntax_of(path) in allowed:
        return
    names = ", ".join(s for s, syntax in SUFFIXES.items() if syntax in allowed)
    raise InputError(f"cannot write {path}: smc does not write {suffix} files here; use a name ending in {names}")


class OutputFile(click.ParamType):
    """An output file, checked when the command line is read (before any work).

    Args:
        syntaxes: the formats the option writes (``"json"``, ``"png"``, ...;
            see :data:`smc.documents.SUFFIXES`); a name with another suffix is
            refused.
        dash: whether ``-`` (standard output) is accepted.
    """

    name = "path"

    def __init__(self, *syntaxes: str, dash: bool = False) -> None:
        self.syntaxes = syntaxes
        self.dash = dash

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> str:
        text = str(value)
        if text == "-" and self.dash:
            return text
        check_suffix(text, self.syntaxes)
        check_output_file(text)
        return text


class OutputDirectory(click.ParamType):
    """An output directory (a bundle), checked when the command line is read by ``check`` (which raises)."""

    name = "path"

    def __init__(self, check: Callable[[str], object]) -> None:
        self.check = check

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> str:
        self.check(str(value))
        return str(value)


class SmcCommand(click.Command):
    """A command whose outputs never overwrite its inputs, checked before it runs.

    Outputs are the parameters of type :class:`OutputFile` or
    :class:`OutputDirectory`; inputs are the other ``click.Path`` parameters.
    """

    def invoke(self, ctx: click.Context) -> Any:
        outputs, inputs = [], []
        for param in self.params:
            value = ctx.params.get(param.name or "")
            if value is None or value == "-":
                continue
            if isinstance(param.type, (OutputFile, OutputDirectory)):
                outputs.append((param, str(value)))
            elif isinstance(param.type, click.Path):
                inputs.append((param, str(value)))
        for index, (param, path) in enumerate(outputs):
            for other, other_path in inputs + outputs[:index]:
                if Path(path).exists() and same_file(path, other_path):
                    raise SmcClickError(
                        InputError(f"{param.opts[-1]} {path} is the same file as {_describe(other)} {other_path}; "
                                   "refusing to overwrite it")
                    )
        return super().invoke(ctx)


def _describe(param: click.Parameter) -> str:
    return param.opts[-1] if isinstance(param, click.Option) else (param.name or "the input").upper()


@contextmanager
def interruptible() -> Iterator[list[bool]]:
    """Turn the first Ctrl-C into a flag long work polls (to keep what it did); a second one interrupts at once.

    ``smc train`` writes a partial bundle and ``smc run`` reports the
    episodes that finished; both then exit 130. A flag rather than an
    exception because that partial result is worth keeping; it is answered
    soon because the work polls it before every step and every step is
    bounded (a network bundle's architecture, :mod:`smc.limits`).
    """
    flag = [interrupt_requested()]  # a Ctrl-C whose exception something swallowed still counts

    def handler(signum: int, frame: object) -> None:
        flag[0] = True
        signal.signal(signal.SIGINT, previous)

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield flag
    finally:
        signal.signal(signal.SIGINT, previous)


def start_kwargs(start: str | None) -> dict[str, Any]:
    """``make_env`` keywords for ``--start uniform|classic|X,Y`` (none when it is not given)."""
    if start is None:
        return {}
    if start in ("uniform", "classic"):
        return {"start": start}
    try:
        x, y = (int(part) for part in start.split(","))
    except ValueError:
        raise InputError(f"--start must be 'uniform', 'classic' or X,Y, got {start!r}") from None
    return {"start": (x, y)}


def state_name(env: Any, state: int) -> str:
    """A state as people read it: ``(x, y)`` in a grid (with its mode where there are several), else its index."""
    unwrapped = env.unwrapped
    if not hasattr(unwrapped, "cell_of"):
        return str(state)
    x, y = unwrapped.cell_of(state)
    mode = unwrapped.mode_of(state) if hasattr(unwrapped, "mode_of") else 0
    return f"({x}, {y})" + (f" mode {mode}" if mode else "")


def route_cells(env: Any, route: Any) -> list[tuple[int, int]]:
    """The grid cells where a route's legs move the machine, in order (empty outside smc's grids)."""
    unwrapped = env.unwrapped
    if not hasattr(unwrapped, "cell_of"):
        return []
    return [unwrapped.cell_of(leg.state) for leg in route.legs if leg.next_machine_state != leg.machine_state or leg.reward]


def print_route(env: Any, route: Any) -> None:
    """The ``--explain`` table of a global plan's route (:class:`smc.runtime.planner.Route`), on stderr."""
    from rich.console import Console
    from rich.table import Table

    console = Console(stderr=True, highlight=False)
    if not console.is_terminal:
        console.width = 160
    title = (
        f"global plan from {state_name(env, route.start)} in machine state {route.machine_state}: "
        f"{route.steps} steps, return {route.value:.4g}, ends {route.outcome}"
    )
    table = Table(title=title, title_justify="left")
    headers = ("stage", "machine state", "target", "labels there", "constraints entered", "steps", "then", "return",
               "on the way (re-plans)", "route")
    for header in headers:
        table.add_column(header, overflow="fold")
    for number, legs in enumerate(route.stages(), start=1):
        last = legs[-1]
        passed = ", ".join(
            f"{state_name(env, leg.state)}" + (f" {'/'.join(sorted(leg.labels))}" if leg.labels else "") for leg in legs[:-1]
        )
        entered = sorted({name for leg in legs for name in leg.violated})
        table.add_row(
            str(number), str(legs[0].machine_state), state_name(env, last.state), ", ".join(sorted(last.labels)) or "-",
            ", ".join(entered) or "-", str(sum(leg.steps for leg in legs)), str(last.next_machine_state),
            f"{legs[0].value:.4g}", passed or "-", "followed" if all(leg.followed for leg in legs) else "assumed",
        )
    console.print(table, markup=False)


def write_output(text: str, output: str | None) -> None:
    """Write ``text`` to ``output`` atomically, or to stdout when it is ``None`` or ``-``.

    Raises:
        OutputError: stdout is closed or full.
    """
    if output is None or output == "-":
        write_stdout(text.encode("utf-8"))
        return
    with atomic_writer(output) as handle:
        handle.write(text)


def write_stdout(data: bytes) -> None:
    """Write ``data`` to standard output whole (text or a PNG), after anything already printed.

    Raises:
        OutputError: stdout is closed (``| head -1``) or full (``> /dev/full``).
    """
    try:
        sys.stdout.flush()
        try:
            fd = sys.stdout.fileno()
        except (OSError, ValueError):  # not a file (a test runner's capture): it keeps what it is given
            sys.stdout.buffer.write(data)
            sys.stdout.flush()
            return
        write_all(fd, data)
    except OSError as error:
        raise OutputError(f"cannot write to standard output: {error.strerror}") from None


def syntax_option(command):  # noqa: ANN001, ANN201 - a click decorator
    """The ``--syntax`` option of every command that reads a task."""
    return click.option(
        "--syntax",
        type=click.Choice(list(SYNTAXES)),
        default=None,
        help="How the formula is written: smc (default), spot (X is weak, X[!] strong) or ltlf2dfa "
        "(-> folds left, <-> below ->, U below R); a task file's '# syntax:' header may say it instead.",
    )(command)


def read_stdin() -> bytes:
    """Standard input's bytes, bounded like every input file."""
    return read_stream(sys.stdin.buffer, "<stdin>")


def read_input(
    task: str | None, formula_text: str | None = None, syntax: SyntaxName | None = None
) -> CompileInput:
    """Read TASK (a file, or ``-`` for stdin) or ``--formula`` text: the input of compile and viz."""
    from smc.logic.taskfile import decode_task  # here, as the pipeline: `smc --help` must not load the parser
    from smc.pipeline import read_compile_input, text_compile_input

    if (task is None) == (formula_text is None):
        raise InputError("give exactly one of TASK or --formula")
    if formula_text is not None:
        return text_compile_input(formula_text, "<formula>", syntax=syntax)
    if task == "-":
        return text_compile_input(decode_task(read_stdin(), "<stdin>"), "<stdin>", syntax=syntax)
    assert task is not None
    return read_compile_input(task, syntax=syntax)
