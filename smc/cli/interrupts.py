"""Whether Ctrl-C was pressed while a command ran, remembered where no ``except`` can lose it.

A :class:`KeyboardInterrupt` can be swallowed: Python only prints it when it
is raised inside a weak-reference callback or a ``__del__`` method, which the
garbage collector (or the import system, releasing a module lock) runs at
any moment. So the console entry's handler (:func:`interrupt`) records the
Ctrl-C before raising; long work starts stopped if one was recorded
(``smc.cli.common.interruptible``), a command that ran to the end anyway
still exits 130 (``smc.cli.entry``), and :func:`unraisable` keeps Python from
printing the swallowed exception's traceback. This module imports nothing
but sys, so the entry point can use it before any heavy import.
"""

from __future__ import annotations

import sys
from types import FrameType

__all__ = ["forget_interrupt", "interrupt", "interrupt_requested", "unraisable"]

#: Whether Ctrl-C was pressed since the command started (one cell).
_CTRL_C = [False]


def interrupt(signum: int, frame: FrameType | None) -> None:
    """The SIGINT handler while a command runs: remember the Ctrl-C, then unwind as Python would."""
    _CTRL_C[0] = True
    raise KeyboardInterrupt


def interrupt_requested() -> bool:
    """Whether Ctrl-C was pressed since :func:`forget_interrupt` (even if its exception was swallowed)."""
    return _CTRL_C[0]


def forget_interrupt() -> None:
    """Start a command with no Ctrl-C recorded."""
    _CTRL_C[0] = False


def unraisable(report: sys.UnraisableHookArgs) -> None:
    """``sys.unraisablehook`` while smc runs: a recorded Ctrl-C that Python swallowed is not printed.

    It is honoured instead (the module docstring); any other exception
    Python cannot raise is printed as Python prints it.
    """
    if report.exc_type is KeyboardInterrupt and _CTRL_C[0]:
        return
    sys.__unraisablehook__(report)
