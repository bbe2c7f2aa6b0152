"""One exception hierarchy for the whole library.

Library code never prints and never exits; it raises one of these. Each error
carries where it happened (file, line, column) and, for text inputs, the
offending source line, so the command-line layer can show a caret under the
problem. The exit status a command should use travels with the class:
``InputError`` (bad input or usage, status 2) versus ``SmcError`` itself
(a failure while running, status 1).
"""

from __future__ import annotations

__all__ = [
    "INTERRUPTED",
    "SmcError",
    "InputError",
    "ParseError",
    "FormatError",
    "LimitError",
    "OutputError",
    "UnachievableTaskError",
]


#: The exit status of a command stopped by Ctrl-C (128 + SIGINT, as shells report it).
INTERRUPTED = 130


class SmcError(Exception):
    """Base class: something went wrong while smc was working.

    Attributes:
        message: one line saying what went wrong.
        file: the file the problem is in, if any (``"<string>"`` for text
            given directly).
        line: 1-based line number, if known.
        column: 1-based column number, if known.
        source_line: the text of that line, used to draw a caret.
        hint: an optional second line suggesting a fix.
    """

    exit_status: int = 1

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        line: int | None = None,
        column: int | None = None,
        source_line: str | None = None,
        hint: str | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.file = file
        self.line = line
        self.column = column
        self.source_line = source_line
        self.hint = hint

    @property
    def location(self) -> str:
        """``FILE:LINE:COL`` with whatever parts are known (may be empty)."""
        parts = [p for p in (self.file, self.line, self.column) if p is not None]
        return ":".join(str(p) for p in parts)

    def headline(self) -> str:
        """The one-line summary: ``FILE:LINE:COL: message``."""
        where = self.location
        return f"{where}: {self.message}" if where else self.message

    def context(self) -> str:
        """The source line with a caret under the column, or ``""``."""
        if self.source_line is None or self.column is None:
            return ""
        shown = self.source_line.rstrip("\n")
        if len(shown) > 200:  # keep a 1 MB one-line formula readable
            start = max(0, self.column - 100)
            shown = shown[start : start + 200]
            caret_at = self.column - start
        else:
            caret_at = self.column
        pad = "".join("\t" if ch == "\t" else " " for ch in shown[: caret_at - 1])
        return f"  {shown}\n  {pad}^"

    def with_file(self, file: str) -> SmcError:
        """Return this error naming ``file`` if it did not name one yet."""
        if self.file is None or self.file == "<string>":
            self.file = file
        return self

    def __str__(self) -> str:
        return self.headline()


class OutputError(SmcError):
    """Writing an output failed while running (a full disk, a closed pipe): exit status 1.

    A target that cannot be written at all (a missing folder, a directory) is
    an :class:`InputError` instead, found before any work is done.
    """


class InputError(SmcError):
    """The input (a file, an option, a value) is wrong: exit status 2."""

    exit_status = 2


class ParseError(InputError):
    """Text could not be parsed as the expected language."""


class FormatError(InputError):
    """A structured file (JSON, YAML, bundle) is malformed or of an unknown schema."""


class LimitError(InputError):
    """A resource limit chosen by the user (states, steps) would be exceeded."""


class UnachievableTaskError(InputError):
    """The task can never be achieved (its language is empty)."""
