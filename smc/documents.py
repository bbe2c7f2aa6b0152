"""The document layer: what a file's name says about its syntax, and structured files read without trust.

Two rules, each decided here and nowhere else:

* **The suffix picks the syntax, never the meaning.** :func:`syntax_of` maps
  a file name (any case: ``coffee.SM.YAML`` is YAML) to the parser that reads
  it (``ltl``, ``rm-txt``, ``json``, ``yaml``) or the format an output is
  written in (``hoa``, ``dot``, ``svg``, ``png``, ...).
* **The ``schema`` field says what a document is.** Every structured file
  smc writes starts with ``schema: FAMILY/VERSION``; :data:`KINDS` names the
  families, :func:`kind_of` reads one, and each loader checks its own with
  :func:`check_schema`. A skill machine saved as ``coffee.json`` is still a
  skill machine.

:class:`Fields` is the typed view every loader reads a document through, so
every malformed file is reported the same way: ``FILE: FIELD: what is wrong``
with the field written as a path (``plans[2].skill``). :class:`Source` is the
provenance block machine files carry.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, TypeVar, overload

from smc.errors import FormatError, SmcError
from smc.fileio import read_bytes

__all__ = [
    "KINDS",
    "RowBlock",
    "SUFFIXES",
    "Fields",
    "Source",
    "Syntax",
    "TextFormat",
    "block_rows",
    "check_schema",
    "describe_kind",
    "kind_of",
    "parse_document",
    "read_document",
    "render_document",
    "render_table_document",
    "row_block",
    "syntax_of",
]

T = TypeVar("T")

#: What a file's suffix says it holds (compared case-insensitively).
Syntax = Literal["ltl", "rm-txt", "json", "yaml", "hoa", "dot", "svg", "png", "csv", "npy"]
#: The two syntaxes structured documents are written in.
TextFormat = Literal["json", "yaml"]

#: File suffix -> the syntax it announces (every suffix smc reads or writes).
SUFFIXES: dict[str, Syntax] = {
    ".ltl": "ltl",
    ".txt": "rm-txt",
    ".json": "json",
    ".yaml": "yaml",
    ".yml": "yaml",
    ".hoa": "hoa",
    ".dot": "dot",
    ".gv": "dot",
    ".svg": "svg",
    ".png": "png",
    ".csv": "csv",
    ".npy": "npy",
}

#: Every schema family smc writes, and what a document of that family is.
KINDS: dict[str, str] = {
    "smc.dfa": "a DFA",
    "smc.reward-machine": "a reward machine",
    "smc.skill-machine": "a skill machine",
    "smc.wvf-bundle": "a WVF bundle manifest",
    "smc.run": "a run report",
    "smc.check": "a check report",
    "smc.learning-curve": "a learning curve",
    "smc.bench-run": "a benchmark run",
    "smc.bench-summary": "a benchmark summary",
}


def syntax_of(path: str | Path) -> Syntax | None:
    """The syntax a file name's suffix announces (any case), or None for an unknown suffix."""
    return SUFFIXES.get(Path(str(path)).suffix.lower())


@dataclass(frozen=True)
class Source:
    """Where a machine came from: the task text, its file and its sha256.

    Every machine file (DFA, reward machine, skill machine) carries it as its
    ``source`` block, so a file can always be traced to the task it compiles.
    """

    text: str
    file: str | None = None

    @property
    def sha256(self) -> str:
        """Hex digest of the UTF-8 source text."""
        import hashlib  # here: a twentieth of `smc --help`'s start, and only written machines carry a digest

        return hashlib.sha256(self.text.encode("utf-8")).hexdigest()


def parse_document(text: str, syntax: TextFormat, file: str = "<string>") -> Any:
    """Parse JSON or YAML text, with the line and column of a syntax error.

    A document nested deeper than Python's parsers can follow (``[[[[...``
    100,000 deep) is a :class:`FormatError` naming the file, like any other
    malformed one.
    """
    try:
        return _parse(text, syntax, file)
    except RecursionError:
        raise FormatError(f"invalid {syntax.upper()}: nested too deeply to read", file=file) from None


def _parse(text: str, syntax: TextFormat, file: str) -> Any:
    if syntax == "yaml":
        import yaml  # here, not at the top: 20 ms of every command's start that reads no YAML

        try:
            return yaml.safe_load(text)
        except yaml.YAMLError as error:
            mark = getattr(error, "problem_mark", None)
            raise FormatError(
                f"invalid YAML: {getattr(error, 'problem', None) or error}",
                file=file,
                line=mark.line + 1 if mark else None,
                column=mark.column + 1 if mark else None,
            ) from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as error:
        raise FormatError(f"invalid JSON: {error.msg}", file=file, line=error.lineno, column=error.colno) from None


def read_document(path: str | Path, *, regular: bool = False) -> Any:
    """Read a structured file: YAML when its suffix says so (``.yaml``, ``.yml``, any case), else JSON.

    ``regular`` refuses anything but a regular file, unread (see :func:`smc.fileio.read_bytes`).

    Raises:
        InputError: the file cannot be read.
        FormatError: it is not UTF-8, or not valid JSON/YAML (with line and column).
    """
    name = str(path)
    try:
        text = read_bytes(path, regular=regular).decode("utf-8-sig")  # a byte-order mark some editors write is not content
    except UnicodeDecodeError:
        raise FormatError("not UTF-8 text", file=name) from None
    return parse_document(text, "yaml" if syntax_of(name) == "yaml" else "json", name)


def render_document(document: Mapping[str, Any], format: TextFormat) -> str:
    """A document as JSON (indent 2) or YAML (block style), keys in their given order, ending with a newline."""
    if format == "json":
        return json.dumps(document, indent=2, sort_keys=False, ensure_ascii=False) + "\n"
    import yaml  # as in _parse

    return yaml.safe_dump(dict(document), sort_keys=False, allow_unicode=True, default_flow_style=False, width=1000)


#: Rows of a table that share their leading values: ``(fixed, columns)``, the values of the first
#: ``len(fixed)`` columns, then one sequence per remaining column (at least one), all of one length.
RowBlock = tuple[tuple[Any, ...], tuple[Sequence[Any], ...]]


def row_block(rows: Iterable[Sequence[Any]], width: int) -> RowBlock:
    """``rows`` (each ``width`` values) as one :data:`RowBlock` with no fixed values."""
    columns = tuple(zip(*rows, strict=True))
    return (), columns or ((),) * width


def block_rows(blocks: Iterable[RowBlock]) -> Iterator[tuple[Any, ...]]:
    """Each row of ``blocks``, its fixed values first."""
    for fixed, columns in blocks:
        for values in zip(*columns, strict=True):
            yield fixed + values


def render_table_document(
    head: Mapping[str, Any], key: str, columns: Sequence[str], blocks: Iterable[RowBlock], format: TextFormat,
    tail: Mapping[str, Any] | None = None,
) -> str:
    """What :func:`render_document` writes for ``head``, then ``key``: a list of one object per row, then ``tail``.

    The rows come in :data:`RowBlock` s, each row's values (strings,
    numbers, ``None``) those of ``columns`` in order. A machine's edges are
    most of its file, and JSON writes them block by block, column by column
    into one template per block with its fixed values filled in: no
    dictionary per edge, no encoder's walk over them, no Python call per
    value where a column is all ints or all strings, and a state's edges
    share their source's text (the 469,006 edges of a family's DFA:
    0.34-0.45 s of CPU, against 0.48-0.59 s for one template per table
    and rows made first, same run). YAML is written from the whole
    document.
    """
    if format != "json":
        table_rows = [dict(zip(columns, row, strict=True)) for row in block_rows(blocks)]
        return render_document({**head, key: table_rows, **(tail or {})}, format)
    opening = render_document(head, "json")[:-3] + "," if head else "{"  # the head without its closing "\n}\n"
    # Per column, its key's text as a template piece; per count of fixed values, the template's rest.
    keys = [f"      {_json_text(column)}: ".replace("%", "%%") for column in columns]
    rests = [",\n".join(f"{piece}%s" for piece in keys[k:]) + "\n    }" for k in range(len(columns))]

    def block_text(block: RowBlock) -> str:
        fixed, varying = block
        if len(fixed) + len(varying) != len(columns) or not varying:
            raise ValueError(f"a block of {len(fixed)} fixed and {len(varying)} varying columns for {len(columns)}")
        filled = "    {\n" + "".join(
            f"{piece}{_json_scalar(value).replace('%', '%%')},\n" for piece, value in zip(keys, fixed)
        ) + rests[len(fixed)]
        return ",\n".join(map(filled.__mod__, zip(*map(_json_column, varying), strict=True)))

    body = ",\n".join(filter(None, map(block_text, blocks)))  # an empty block writes nothing
    table = f"[\n{body}\n  ]" if body else "[]"
    # The tail's keys as the whole document's encoder writes them: one level in, after a comma.
    closing = "," + render_document(tail, "json")[1:-3] if tail else ""
    return f"{opening}\n  {_json_text(key)}: {table}{closing}\n}}\n"


#: A string as JSON text, as ``json.dumps(..., ensure_ascii=False)`` writes it.
_json_text: Callable[[str], str] = json.encoder.encode_basestring


def _json_column(values: Sequence[Any]) -> Iterator[str]:
    """Each of a column's values as :func:`_json_scalar` writes it: ints and strings by the C functions themselves."""
    kinds = set(map(type, values))
    if kinds == {int}:  # not bool, which is written as true/false
        return map(int.__repr__, values)
    if kinds == {str}:
        return map(_json_text, values)
    return map(_json_scalar, values)


def _json_scalar(value: Any) -> str:
    """A string, number or ``None`` as :func:`render_document`'s JSON writes it."""
    kind = type(value)
    if kind is str:
        return _json_text(value)
    if kind is int:
        return int.__repr__(value)
    if kind is float and math.isfinite(value):  # the encoder's own spelling of a finite float
        return float.__repr__(value)
    return json.dumps(value)


def kind_of(data: Any) -> str | None:
    """The schema family of a parsed document (``"smc.dfa"``), or None when it names none."""
    schema = data.get("schema") if isinstance(data, dict) else None
    if not isinstance(schema, str) or "/" not in schema:
        return None
    return schema.rsplit("/", 1)[0]


def describe_kind(data: Any) -> str:
    """What a parsed document is, for messages: ``a run report (smc.run/1)``."""
    family = kind_of(data)
    if family is None:
        return "a document without an smc schema"
    return f"{KINDS.get(family, 'an unknown kind of document')} ({data['schema']})"


class Fields:
    """A typed view of one JSON object that names the field in every error."""

    def __init__(self, data: Any, file: str, path: str = "") -> None:
        if not isinstance(data, dict):
            raise FormatError(f"{path or 'document'}: expected an object", file=file)
        self.data: dict[str, Any] = data
        self.file = file
        self.path = path

    def _name(self, key: str | int) -> str:
        if isinstance(key, int):
            return f"{self.path}[{key}]"
        return f"{self.path}.{key}" if self.path else key

    def fail(self, key: str | int, problem: str) -> FormatError:
        """A :class:`FormatError` about field ``key``."""
        return FormatError(f"{self._name(key)}: {problem}", file=self.file)

    @overload
    def get(self, key: str, kind: type[T], *, optional: Literal[False] = False) -> T: ...
    @overload
    def get(self, key: str, kind: type[T], *, optional: Literal[True]) -> T | None: ...

    def get(self, key: str, kind: type[T], *, optional: bool = False) -> T | None:
        """The value of ``key``, which must be of ``kind`` (``None`` allowed when optional).

        Integers are accepted where a ``float`` is asked for (and converted);
        Booleans never pass for numbers.
        """
        if key not in self.data or (optional and self.data[key] is None):
            if optional:
                return None
            raise self.fail(key, "missing")
        value = self.data[key]
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if isinstance(value, bool) and kind is not bool:
            raise self.fail(key, f"expected {_kind_name(kind)}, got a Boolean")
        if not isinstance(value, kind):
            raise self.fail(key, f"expected {_kind_name(kind)}, got {type(value).__name__}")
        return value

    def sub(self, key: str) -> Fields:
        """The object at ``key``, as fields named ``key.x``."""
        return Fields(self.get(key, dict), self.file, self._name(key))

    def items(self, key: str) -> Iterator[tuple[int, Any, Fields | None]]:
        """``(index, raw value, Fields-or-None)`` for each element of the list ``key``."""
        values = self.get(key, list)
        for index, value in enumerate(values):
            sub = Fields(value, self.file, f"{self._name(key)}[{index}]") if isinstance(value, dict) else None
            yield index, value, sub

    def names(self, key: str) -> tuple[str, ...]:
        """A list of distinct, non-empty names."""
        return self.convert(key, name_list)

    @overload
    def convert(self, key: str, parse: Callable[[Any], T], *, optional: Literal[False] = False) -> T: ...
    @overload
    def convert(self, key: str, parse: Callable[[Any], T], *, optional: Literal[True]) -> T | None: ...

    def convert(self, key: str, parse: Callable[[Any], T], *, optional: bool = False) -> T | None:
        """``parse(value of key)``, turning any :class:`SmcError` or ValueError into a field error."""
        if key not in self.data or (optional and self.data[key] is None):
            if optional:
                return None
            raise self.fail(key, "missing")
        try:
            return parse(self.data[key])
        except (SmcError, ValueError, TypeError) as error:
            message = error.message if isinstance(error, SmcError) else str(error)
            raise self.fail(key, message) from None

    def state(self, key: str, states: int) -> int:
        """A state number in ``0 .. states-1``."""
        value = self.get(key, int)
        if not 0 <= value < states:
            raise self.fail(key, f"state {value} is out of range 0..{states - 1}")
        return value


def name_list(value: Any) -> tuple[str, ...]:
    """A JSON list of distinct, non-empty names (for :meth:`Fields.convert`)."""
    if not isinstance(value, list) or not all(isinstance(n, str) and n for n in value):
        raise ValueError("expected a list of non-empty names")
    if len(set(value)) != len(value):
        raise ValueError("lists a name twice")
    return tuple(value)


def _kind_name(kind: type) -> str:
    names = {int: "an integer", float: "a number", str: "a string", list: "a list", dict: "an object", bool: "a Boolean"}
    return names.get(kind, kind.__name__)


def check_schema(fields: Fields, family: str, supported: int) -> int:
    """Check ``schema`` is ``FAMILY/N`` with ``N <= supported``; return ``N``.

    A document of another family is named for what it is ("this is a run
    report"), so a file given to the wrong command says so.
    """
    schema = fields.get("schema", str)
    prefix = family + "/"
    if not schema.startswith(prefix) or not schema[len(prefix) :].isdigit():
        other = kind_of(fields.data)
        found = f"; this is {describe_kind(fields.data)}" if other in KINDS and other != family else ""
        raise fields.fail("schema", f"expected {family}/{supported}, got {schema!r}{found}")
    version = int(schema[len(prefix) :])
    if version > supported:
        raise fields.fail(
            "schema",
            f"{schema} is newer than this smc understands ({family}/{supported}); upgrade smc",
        )
    return version
