"""Printing formulas in smc's canonical syntax (ASCII) or with Unicode symbols.

Both printers emit the fewest parentheses the grammar's precedence allows, and
both are read back by :func:`smc.logic.parser.parse_formula` to the same
formula (``parse(to_string(f)) == f``), which the test-suite checks on random
formulas.
"""

from __future__ import annotations

from typing import Literal

from smc.logic.boolexpr import quote_name
from smc.logic.formula import Formula

__all__ = ["to_string", "to_unicode", "PRECEDENCE"]

#: Binding strength of each operator; larger binds tighter (Spot's order).
PRECEDENCE: dict[str, int] = {
    "->": 1,
    "<->": 1,
    "|": 2,
    "xor": 3,
    "&": 4,
    "U": 5,
    "R": 5,
    "W": 5,
    "M": 5,
    "!": 6,
    "X": 6,
    "WX": 6,
    "F": 6,
    "G": 6,
}
_RIGHT_ASSOCIATIVE = {"->", "<->", "U", "R", "W", "M"}
_ATOM = 7

_ASCII = {
    "!": "!", "X": "X ", "WX": "WX ", "F": "F ", "G": "G ",
    "&": " & ", "|": " | ", "->": " -> ", "<->": " <-> ", "xor": " xor ",
    "U": " U ", "R": " R ", "W": " W ", "M": " M ", "true": "true", "false": "false",
}
_UNICODE = {
    **_ASCII,
    "!": "¬", "X": "○", "F": "◇", "G": "□",
    "&": " ∧ ", "|": " ∨ ", "->": " → ", "<->": " ↔ ", "true": "⊤", "false": "⊥",
}


def _render(f: Formula, symbols: dict[str, str]) -> str:
    # An explicit stack instead of recursion: formulas may be deep.
    results: dict[Formula, str] = {}
    stack: list[tuple[Formula, bool]] = [(f, False)]
    while stack:
        node, ready = stack.pop()
        if node in results:
            continue
        if node.args and not ready:
            stack.append((node, True))
            stack.extend((a, False) for a in node.args if a not in results)
            continue
        results[node] = _node_text(node, results, symbols)
    return results[f]


def _level(node: Formula) -> int:
    return PRECEDENCE.get(node.op, _ATOM)


def _node_text(node: Formula, done: dict[Formula, str], symbols: dict[str, str]) -> str:
    op = node.op
    if op == "ap":
        return quote_name(node.name)  # type: ignore[arg-type]
    if op in ("true", "false"):
        return symbols[op]
    level = PRECEDENCE[op]

    def child(arg: Formula, position: str) -> str:
        text = done[arg]
        inner = _level(arg)
        wrap = inner < level or (
            inner == level
            and level < 6
            and (
                (op in _RIGHT_ASSOCIATIVE and position == "left")
                or (op not in _RIGHT_ASSOCIATIVE and position == "right")
            )
        )
        return f"({text})" if wrap else text

    if len(node.args) == 1:
        return symbols[op] + child(node.args[0], "only")
    if op in ("&", "|"):
        first, *rest = node.args
        return symbols[op].join([child(first, "left")] + [child(a, "right") for a in rest])
    left, right = node.args
    return child(left, "left") + symbols[op] + child(right, "right")


def to_string(f: Formula, style: Literal["ascii", "unicode"] = "ascii") -> str:
    """The canonical text of ``f`` (ASCII by default)."""
    return _render(f, _UNICODE if style == "unicode" else _ASCII)


def to_unicode(f: Formula) -> str:
    """``f`` written with logical symbols (¬ ∧ ∨ → ↔ ○ ◇ □ ⊤ ⊥)."""
    return _render(f, _UNICODE)
