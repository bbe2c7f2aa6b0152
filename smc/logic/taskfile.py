"""Task files: one LTL formula per ``.ltl`` file, with optional metadata headers.

A task file may span lines and carry ``#`` comments (whole-line or trailing).
Comment lines *before* the formula of the form ``# key: value`` are metadata;
the keys smc understands are ``name``, ``env``, ``constraints`` (a comma-
separated list of propositions), ``syntax`` (``smc``, ``spot`` or
``ltlf2dfa``: how the formula is written, see :mod:`smc.logic.syntaxes`) and
``steps`` (the episode step cap ``smc run`` uses unless ``--max-steps`` is
given: the thesis caps some tasks of one env shorter than others, e.g.
safety-gym's tasks 1-2 at 200 steps and 3-6 at 500).
Other keys are kept in :attr:`Task.metadata` for tools of their own. Each key
smc understands may be given once: a second ``# syntax:`` would otherwise
silently win (and ``X a`` flip between strong and weak next), so a repeat is
refused, naming both lines.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from smc.errors import InputError, ParseError
from smc.fileio import read_bytes
from smc.limits import MAX_EPISODE_STEPS
from smc.logic.formula import Formula, propositions
from smc.logic.parser import ParseWarning, displayable, parse
from smc.logic.syntaxes import SYNTAXES, SyntaxName

__all__ = ["Task", "read_task", "decode_task", "parse_task", "parse_name_list"]

#: The header keys smc reads; each may appear once (other keys are kept as written, the last winning).
_KNOWN_KEYS = frozenset({"name", "env", "constraints", "syntax", "steps"})
# The value is stripped afterwards: a lazy ``(.*?)\s*\Z`` retries the rest of every run of
# spaces inside it, quadratic in a long line.
_HEADER = re.compile(r"#\s*([A-Za-z][\w-]*)\s*:(.*)\Z")
_NAME = re.compile(r'[a-z_][a-zA-Z0-9_]*\Z|"([^"\\]|\\["\\])+"\Z')


@dataclass(frozen=True)
class Task:
    """A parsed task file.

    Attributes:
        formula: the task's formula.
        text: the file's full text (what provenance hashes are computed over).
        path: where it was read from (``"<string>"`` for text).
        name: the ``# name:`` header, if any.
        env: the ``# env:`` header, if any.
        constraints: the ``# constraints:`` header as a tuple of names.
        steps: the ``# steps:`` header, an episode step cap, if any.
        metadata: every header, raw, in file order.
        syntax: the syntax the formula was read in.
        warnings: text that other LTLf tools read differently (see
            :func:`smc.logic.parser.parse`).
    """

    formula: Formula
    text: str
    path: str = "<string>"
    name: str | None = None
    env: str | None = None
    constraints: tuple[str, ...] = ()
    steps: int | None = None
    metadata: dict[str, str] = field(default_factory=dict, compare=False)
    syntax: SyntaxName = "smc"
    warnings: tuple[ParseWarning, ...] = field(default=(), compare=False)


def parse_name_list(value: str, *, what: str, file: str = "<string>", line: int | None = None) -> tuple[str, ...]:
    """Split ``"a, b"`` into names; quoted names keep their spaces."""
    if not value.strip():
        return ()
    names = []
    for raw in value.split(","):
        item = raw.strip()
        if not _NAME.match(item):
            raise InputError(f"invalid {what} {item!r}: expected a proposition name", file=file, line=line)
        names.append(item[1:-1].replace('\\"', '"').replace("\\\\", "\\") if item.startswith('"') else item)
    if len(set(names)) != len(names):
        raise InputError(f"{what} list repeats a name: {value.strip()}", file=file, line=line)
    return tuple(names)


def _chosen_syntax(declared: str | None, asked: SyntaxName | None, path: str, line: int | None) -> SyntaxName:
    """The syntax to read a task in: the ``# syntax:`` header's, the caller's, or smc's; they must agree."""
    if declared is not None and declared not in SYNTAXES:
        raise InputError(f"unknown syntax {declared!r}; expected one of {', '.join(SYNTAXES)}", file=path, line=line)
    if declared is not None and asked is not None and declared != asked:
        raise InputError(f"the file says '# syntax: {declared}' but syntax {asked!r} was asked for", file=path,
                         line=line)
    return (asked or declared or "smc")  # type: ignore[return-value]


def parse_task(text: str, path: str = "<string>", *, syntax: SyntaxName | None = None) -> Task:
    """Parse the text of a task file (see the module docstring for the format).

    Args:
        syntax: how the formula is written, when the caller knows
            (``--syntax``); a ``# syntax:`` header must then agree with it.
            ``None`` takes the header's, or smc's own.
    """
    headers: dict[str, str] = {}
    header_lines: dict[str, int] = {}
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if not stripped.startswith("#"):
            break
        match = _HEADER.match(stripped)
        if match:
            key = match.group(1).lower()
            if key in _KNOWN_KEYS and key in headers:
                raise InputError(
                    f"a second '# {key}:' header (the first is on line {header_lines[key]}); give each header once",
                    file=path,
                    line=number,
                    column=len(line) - len(line.lstrip()) + match.start(1) + 1,
                    source_line=displayable(line.removesuffix("\r")),
                )
            headers[key] = match.group(2).strip()
            header_lines[key] = number
    if not any(line.split("#", 1)[0].strip() for line in text.splitlines()):
        what = "comment-only" if text.strip() else "empty"
        raise ParseError(
            f"{what} task file: expected one LTL formula",
            file=path,
            line=1,
            column=1,
            source_line=displayable(text.split("\n", 1)[0].removesuffix("\r")),
        )
    chosen = _chosen_syntax(headers.get("syntax"), syntax, path, header_lines.get("syntax"))
    parsed = parse(text, file=path, syntax=chosen)
    formula = parsed.formula
    constraints = parse_name_list(
        headers.get("constraints", ""), what="constraint", file=path, line=header_lines.get("constraints")
    )
    known = set(propositions(formula)) if constraints else set()  # a walk of the formula only when needed
    for name in constraints:
        if name not in known:
            raise InputError(
                f"constraint {name!r} is not a proposition of the task "
                f"(propositions: {', '.join(sorted(known)) or 'none'})",
                file=path,
                line=header_lines.get("constraints"),
            )
    steps = None
    if "steps" in headers:
        value = headers["steps"]
        if not value.isdigit() or not 1 <= int(value) <= MAX_EPISODE_STEPS:
            raise InputError(f"'# steps:' must be a whole number of steps from 1 to {MAX_EPISODE_STEPS:,}, got {value!r}",
                             file=path, line=header_lines["steps"])
        steps = int(value)
    return Task(
        formula=formula,
        text=text,
        path=path,
        name=headers.get("name"),
        env=headers.get("env"),
        constraints=constraints,
        steps=steps,
        metadata=headers,
        syntax=chosen,
        warnings=parsed.warnings,
    )


def read_task(path: str | Path, *, syntax: SyntaxName | None = None) -> Task:
    """Read and parse a task file (``syntax`` as for :func:`parse_task`).

    Raises:
        InputError: the file is missing, unreadable or not UTF-8; an unknown
            or contradictory syntax.
        ParseError: the formula is malformed, missing, or there are two.
    """
    name = str(path)
    return parse_task(decode_task(read_bytes(path), name), name, syntax=syntax)


def decode_task(data: bytes, name: str = "<stdin>") -> str:
    """The text of a task file's bytes, refusing binary data with a located error.

    Use it for any byte source (a file, standard input) before :func:`parse_task`.
    A leading UTF-8 byte-order mark (which some editors write) is not part
    of the text.

    Raises:
        InputError: the bytes are not UTF-8 or contain NUL; the error names
            line and column (in characters) and carries the line for a caret.
    """
    data = data.removeprefix(b"\xef\xbb\xbf")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        start = data.rfind(b"\n", 0, error.start) + 1
        end = data.find(b"\n", error.start)
        # Everything before the first bad byte is valid UTF-8, so the column
        # counts characters, like the parser's columns.
        column = len(data[start : error.start].decode("utf-8")) + 1
        shown = data[start : end if end >= 0 else len(data)].decode("utf-8", errors="replace")
        raise InputError(
            f"not UTF-8 text (byte 0x{data[error.start]:02x} at offset {error.start}); is this a binary file?",
            file=name,
            line=data[: error.start].count(b"\n") + 1,
            column=column,
            source_line=displayable(shown.removesuffix("\r")),
        ) from None
    if "\x00" in text:
        offset = text.index("\x00")
        start = text.rfind("\n", 0, offset) + 1
        end = text.find("\n", offset)
        raise InputError(
            "contains NUL bytes; is this a binary file?",
            file=name,
            line=text.count("\n", 0, offset) + 1,
            column=offset - start + 1,
            source_line=displayable(text[start : end if end >= 0 else len(text)].removesuffix("\r")),
        )
    return text
