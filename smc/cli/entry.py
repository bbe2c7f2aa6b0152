"""The console entry point: Ctrl-C at any moment exits 130 quietly, and a closed stdout is one line.

This module imports nothing heavy, so the first thing ``smc`` does is take
charge of Ctrl-C. While the command's modules load (numpy, Gymnasium, the
grammar) and while the interpreter shuts down, Ctrl-C ends the process at
once with status 130; while the command runs, it raises
:class:`KeyboardInterrupt` as usual, so a command can keep what it has done
(``smc train`` writes a partial bundle, ``smc run`` reports the episodes
it finished) before exiting 130.

A Ctrl-C whose exception something swallowed is still honoured (see
:mod:`smc.cli.interrupts`).
"""

from __future__ import annotations

import os
import signal
import sys
from types import FrameType

from smc.cli.interrupts import forget_interrupt, interrupt, interrupt_requested, unraisable
from smc.errors import INTERRUPTED

__all__ = ["main"]


def _quit(signum: int, frame: FrameType | None) -> None:
    """Ctrl-C where there is nothing to unwind: say so on one line and leave."""
    os.write(2, b"\nsmc: interrupted\n")
    os._exit(INTERRUPTED)


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so the interpreter's final flush cannot fail a second time."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)


def main(argv: list[str] | None = None) -> None:
    """Run ``smc`` with ``argv`` (default: the process's arguments) and exit with its status."""
    signal.signal(signal.SIGINT, _quit)
    sys.unraisablehook = unraisable
    forget_interrupt()
    status = 0
    try:
        from smc.cli.main import cli

        signal.signal(signal.SIGINT, interrupt)
        try:
            cli.main(args=argv, prog_name="smc")
        except SystemExit as done:
            status = done.code if isinstance(done.code, int) else int(done.code is not None)
    except KeyboardInterrupt:
        _quit(signal.SIGINT, None)
    signal.signal(signal.SIGINT, _quit)
    if interrupt_requested() and status == 0:  # the interrupt was swallowed and the command ran on to the end
        os.write(2, b"smc: interrupted\n")
        status = INTERRUPTED
    try:
        sys.stdout.flush()
    except OSError as error:  # stdout closed (`| head -1`) or full (`> /dev/full`) at the last flush
        if status == 0:
            print(f"smc: error: cannot write to standard output: {error.strerror}", file=sys.stderr)
            status = 1
        _silence_stdout()  # what is still buffered must not fail the interpreter's own last flush
    sys.exit(status)
