"""Reading JSON/YAML machine files without trusting them.

Every loader in :mod:`smc.machines` goes through :class:`Fields`, so every
malformed file is reported the same way: ``FILE: FIELD: what is wrong``, with
the field written as a path (``plans[2].skill``).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

import yaml

from smc.errors import FormatError, SmcError
from smc.fileio import read_bytes

__all__ = ["Fields", "Source", "read_document", "check_schema"]

T = TypeVar("T")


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
        return hashlib.sha256(self.text.encode("utf-8")).hexdigest()


def read_document(path: str | Path) -> Any:
    """Parse a JSON (or, by suffix ``.yaml``/``.yml``, YAML) file, with positioned errors."""
    name = str(path)
    try:
        text = read_bytes(path).decode("utf-8")
    except UnicodeDecodeError:
        raise FormatError("not UTF-8 text", file=name) from None
    if name.endswith((".yaml", ".yml")):
        try:
            return yaml.safe_load(text)
        except yaml.YAMLError as error:
            mark = getattr(error, "problem_mark", None)
            raise FormatError(
                f"invalid YAML: {getattr(error, 'problem', None) or error}",
                file=name,
                line=mark.line + 1 if mark else None,
                column=mark.column + 1 if mark else None,
            ) from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as error:
        raise FormatError(f"invalid JSON: {error.msg}", file=name, line=error.lineno, column=error.colno) from None


class Fields:
    """A typed view of one JSON object that names the field in every error."""

    def __init__(self, data: Any, file: str, path: str = "") -> None:
        if not isinstance(data, dict):
            raise FormatError(f"{path or 'document'}: expected an object", file=file)
        self.data = data
        self.file = file
        self.path = path

    def _name(self, key: str | int) -> str:
        if isinstance(key, int):
            return f"{self.path}[{key}]"
        return f"{self.path}.{key}" if self.path else key

    def fail(self, key: str | int, problem: str) -> FormatError:
        """A :class:`FormatError` about field ``key``."""
        return FormatError(f"{self._name(key)}: {problem}", file=self.file)

    def get(self, key: str, kind: type[T] | tuple[type, ...], *, optional: bool = False) -> T:
        """The value of ``key``, which must be of ``kind`` (``None`` allowed when optional)."""
        if key not in self.data:
            if optional:
                return None  # type: ignore[return-value]
            raise self.fail(key, "missing")
        value = self.data[key]
        if value is None and optional:
            return None  # type: ignore[return-value]
        kinds = kind if isinstance(kind, tuple) else (kind,)
        if float in kinds and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if isinstance(value, bool) and bool not in kinds:
            raise self.fail(key, f"expected {_kind_name(kinds)}, got a Boolean")
        if not isinstance(value, kinds):
            raise self.fail(key, f"expected {_kind_name(kinds)}, got {type(value).__name__}")
        return value  # type: ignore[return-value]

    def items(self, key: str) -> Iterator[tuple[int, Any, Fields]]:
        """``(index, raw value, Fields-or-None)`` for each element of the list ``key``."""
        values = self.get(key, list)
        for index, value in enumerate(values):
            sub = Fields(value, self.file, f"{self._name(key)}[{index}]") if isinstance(value, dict) else None
            yield index, value, sub  # type: ignore[misc]

    def convert(self, key: str, parse: Callable[[Any], T], *, optional: bool = False) -> T:
        """``parse(value of key)``, turning any :class:`SmcError` or ValueError into a field error."""
        if key not in self.data or (optional and self.data[key] is None):
            if optional:
                return None  # type: ignore[return-value]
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


def _kind_name(kinds: tuple[type, ...]) -> str:
    names = {int: "an integer", float: "a number", str: "a string", list: "a list", dict: "an object", bool: "a Boolean"}
    return " or ".join(names.get(k, k.__name__) for k in kinds)


def check_schema(fields: Fields, family: str, supported: int) -> int:
    """Check ``schema`` is ``FAMILY/N`` with ``N <= supported``; return ``N``."""
    schema = fields.get("schema", str)
    prefix = family + "/"
    if not schema.startswith(prefix) or not schema[len(prefix):].isdigit():
        raise fields.fail("schema", f"expected {family}/{supported}, got {schema!r}")
    version = int(schema[len(prefix):])
    if version > supported:
        raise fields.fail(
            "schema",
            f"{schema} is newer than this smc understands ({family}/{supported}); upgrade smc",
        )
    return version
