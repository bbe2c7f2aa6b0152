"""LTL formulas as small, immutable, hash-consed syntax trees.

Every formula is built through the constructors in this module, which share
structurally equal nodes: two formulas are equal exactly when they are the same
object, so equality and hashing are O(1) and memo tables keyed by formulas are
cheap. Conjunctions and disjunctions are n-ary and flattened on construction
(``a & (b & c)`` and ``(a & b) & c`` are the same node), keeping the order in
which operands were written; this is what lets the printer round-trip.

The printers (:func:`to_string`, :func:`to_unicode`) live here too, so a
formula can show itself without a module above it: both emit the fewest
parentheses the grammar's precedence allows, and both are read back by
:func:`smc.logic.parser.parse_formula` to the same formula
(``parse(to_string(f)) == f``), which the test-suite checks on random
formulas.
"""

from __future__ import annotations

import re
import weakref
from _weakref import _remove_dead_weakref  # type: ignore[attr-defined]
from collections.abc import Iterable, Iterator
from typing import Literal

__all__ = [
    "Formula",
    "TRUE",
    "FALSE",
    "UNARY_TEMPORAL",
    "BINARY_TEMPORAL",
    "prop",
    "Not",
    "And",
    "Or",
    "Implies",
    "Equiv",
    "Xor",
    "Next",
    "WeakNext",
    "Eventually",
    "Always",
    "Until",
    "Release",
    "WeakUntil",
    "StrongRelease",
    "propositions",
    "subformulas",
    "is_propositional",
    "PRECEDENCE",
    "quote_name",
    "to_string",
    "to_strings",
    "to_unicode",
]

#: Unary temporal operators, by their canonical spelling.
UNARY_TEMPORAL = ("X", "WX", "F", "G")
#: Binary temporal operators, by their canonical spelling.
BINARY_TEMPORAL = ("U", "R", "W", "M")


class _NodeRef(weakref.ref):
    """A weak reference to a node that knows the node's key in :data:`_NODES`.

    What ``WeakValueDictionary`` keeps, without its Python-level
    ``__setitem__`` and ``KeyedRef.__init__``: a megabyte of formula makes
    hundreds of thousands of nodes, and those cost microseconds each.
    """

    __slots__ = ("key",)
    key: tuple


_TEMPORAL = frozenset(UNARY_TEMPORAL + BINARY_TEMPORAL)

# Every live node by (op, args, name): the hash-consing table. A node's
# entry goes when the node does (nodes of formulas no longer used are freed).
_NODES: dict[tuple, _NodeRef] = {}


def _forget(ref: _NodeRef) -> None:
    _remove_dead_weakref(_NODES, ref.key)  # only if the entry is still this dead reference


class Formula:
    """One node of an LTL syntax tree.

    Attributes:
        op: ``"true"``, ``"false"``, ``"ap"`` (atomic proposition), ``"!"``,
            ``"&"``, ``"|"``, ``"->"``, ``"<->"``, ``"xor"``, or a temporal
            operator from :data:`UNARY_TEMPORAL` / :data:`BINARY_TEMPORAL`.
        args: the operands (empty for constants and propositions).
        name: the proposition's name for ``"ap"`` nodes, else ``None``.
        depth: nesting depth (a proposition has depth 1); kept so that
            recursive algorithms can refuse absurdly deep input up front.
        size: number of nodes counted as a tree.
        temporal: whether a temporal operator occurs in it (kept like
            ``depth``: the translator asks of every operand, and a walk per
            question cost more than the node).
    """

    # No __hash__ or __eq__ of our own: nodes are unique, so identity is
    # equality, and object's C-level identity hash keeps the look-up of a
    # node's key (its operands among it) cheap, where a Python __hash__ per
    # operand cost microseconds per node built.
    __slots__ = ("op", "args", "name", "depth", "size", "temporal", "__weakref__")

    op: str
    args: tuple[Formula, ...]
    name: str | None
    depth: int
    size: int
    temporal: bool

    def __new__(cls, op: str, args: tuple[Formula, ...] = (), name: str | None = None) -> Formula:
        key = (op, args, name)
        ref = _NODES.get(key)
        if ref is not None:
            node = ref()
            if node is not None:
                return node
        node = object.__new__(cls)
        _set_op(node, op)
        _set_args(node, args)
        _set_name(node, name)
        if not args:
            depth = size = 0
            temporal = False
        elif len(args) == 1:
            (arg,) = args
            depth, size, temporal = arg.depth, arg.size, arg.temporal or op in _TEMPORAL
        elif len(args) == 2:
            left, right = args
            depth = left.depth if left.depth > right.depth else right.depth
            size = left.size + right.size
            temporal = left.temporal or right.temporal or op in _TEMPORAL
        else:  # only & and | have more operands
            depth, size = max([a.depth for a in args]), sum([a.size for a in args])
            temporal = True in [a.temporal for a in args]
        _set_depth(node, 1 + depth)
        _set_size(node, 1 + size)
        _set_temporal(node, temporal)
        ref = _NodeRef(node, _forget)
        ref.key = key
        _NODES[key] = ref
        return node

    def __setattr__(self, key: str, value: object) -> None:
        raise AttributeError("Formula objects are immutable")

    def __delattr__(self, key: str) -> None:
        raise AttributeError("Formula objects are immutable")

    def __reduce__(self):
        return (Formula, (self.op, self.args, self.name))

    def __repr__(self) -> str:
        return f"Formula({to_string(self)!r})"

    def __str__(self) -> str:
        return to_string(self)

    # Operator overloads make tests and library code read like the logic.
    def __and__(self, other: Formula) -> Formula:
        return And(self, other)

    def __or__(self, other: Formula) -> Formula:
        return Or(self, other)

    def __invert__(self) -> Formula:
        return Not(self)


# The slots' own setters: the only way to fill a node (its __setattr__
# refuses), and cheaper than object.__setattr__ by a name.
_set_op, _set_args, _set_name, _set_depth, _set_size, _set_temporal = (
    getattr(Formula, slot).__set__ for slot in ("op", "args", "name", "depth", "size", "temporal"))

TRUE = Formula("true")
FALSE = Formula("false")


def prop(name: str) -> Formula:
    """The atomic proposition called ``name`` (any text but a line break)."""
    if not isinstance(name, str) or not name:
        raise ValueError("a proposition needs a non-empty name")
    if "\n" in name:  # the task language cannot spell it, so it would not round-trip
        raise ValueError(f"a proposition name cannot contain a line break: {name!r}")
    return Formula("ap", (), name)


def Not(f: Formula) -> Formula:  # noqa: N802 - constructors read as operators
    """``!f``."""
    return Formula("!", (f,))


def _nary(op: str, operands: Iterable[Formula]) -> Formula:
    flat: list[Formula] = []
    for f in operands:
        if f.op == op:
            flat.extend(f.args)
        else:
            flat.append(f)
    if not flat:
        return TRUE if op == "&" else FALSE
    if len(flat) == 1:
        return flat[0]
    return Formula(op, tuple(flat))


def And(*operands: Formula) -> Formula:  # noqa: N802
    """``f1 & f2 & ...`` (flattened; no operands gives ``true``)."""
    return _nary("&", operands)


def Or(*operands: Formula) -> Formula:  # noqa: N802
    """``f1 | f2 | ...`` (flattened; no operands gives ``false``)."""
    return _nary("|", operands)


def Implies(f: Formula, g: Formula) -> Formula:  # noqa: N802
    """``f -> g``."""
    return Formula("->", (f, g))


def Equiv(f: Formula, g: Formula) -> Formula:  # noqa: N802
    """``f <-> g``."""
    return Formula("<->", (f, g))


def Xor(f: Formula, g: Formula) -> Formula:  # noqa: N802
    """``f xor g``."""
    return Formula("xor", (f, g))


def Next(f: Formula) -> Formula:  # noqa: N802
    """Strong next ``X f``: there is a next position and ``f`` holds there."""
    return Formula("X", (f,))


def WeakNext(f: Formula) -> Formula:  # noqa: N802
    """Weak next ``WX f``: this is the last position, or ``f`` holds at the next."""
    return Formula("WX", (f,))


def Eventually(f: Formula) -> Formula:  # noqa: N802
    """``F f``."""
    return Formula("F", (f,))


def Always(f: Formula) -> Formula:  # noqa: N802
    """``G f``."""
    return Formula("G", (f,))


def Until(f: Formula, g: Formula) -> Formula:  # noqa: N802
    """Strong until ``f U g``."""
    return Formula("U", (f, g))


def Release(f: Formula, g: Formula) -> Formula:  # noqa: N802
    """Weak release ``f R g``."""
    return Formula("R", (f, g))


def WeakUntil(f: Formula, g: Formula) -> Formula:  # noqa: N802
    """Weak until ``f W g``."""
    return Formula("W", (f, g))


def StrongRelease(f: Formula, g: Formula) -> Formula:  # noqa: N802
    """Strong release ``f M g``."""
    return Formula("M", (f, g))


def subformulas(f: Formula) -> Iterator[Formula]:
    """Every distinct subformula of ``f`` (including ``f``), children first."""
    seen: set[Formula] = set()
    stack: list[tuple[Formula, bool]] = [(f, False)]
    while stack:
        node, expanded = stack.pop()
        if node in seen:
            continue
        if expanded or not node.args:
            seen.add(node)
            yield node
        else:
            stack.append((node, True))
            stack.extend((a, False) for a in reversed(node.args))


def propositions(f: Formula) -> tuple[str, ...]:
    """The proposition names of ``f``, in order of first appearance.

    Each shared subformula is walked once: its names were all met the first
    time (a megabyte of formula has few distinct nodes but a huge tree).
    """
    names: dict[str, None] = {}
    seen: set[Formula] = set()
    stack = [f]
    while stack:
        node = stack.pop()
        if node in seen:
            continue
        seen.add(node)
        if node.op == "ap":
            names.setdefault(node.name, None)  # type: ignore[arg-type]
        else:
            stack.extend(reversed(node.args))
    return tuple(names)


def is_propositional(f: Formula) -> bool:
    """True when ``f`` uses no temporal operator."""
    return not f.temporal


# -- printing ------------------------------------------------------------------

_IDENTIFIER = re.compile(r"[a-z_][a-zA-Z0-9_]*\Z")
# Keywords, and names another tool reads as one (Spot and ltlf2dfa take
# "faLse" for false): quoted, a name can never be misread.
_RESERVED = {"xor"}
_KEYWORDS_ANY_CASE = {"true", "false", "last", "end"}


def quote_name(name: str) -> str:
    """A proposition name as the grammar reads it: bare if an identifier that is no keyword in any case, else quoted."""
    if _IDENTIFIER.match(name) and name not in _RESERVED and name.lower() not in _KEYWORDS_ANY_CASE:
        return name
    return '"' + name.replace("\\", "\\\\").replace('"', '\\"') + '"'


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


def _render(f: Formula, symbols: dict[str, str], results: dict[Formula, str] | None = None) -> str:
    # An explicit stack instead of recursion: formulas may be deep.
    if results is None:
        results = {}
    stack: list[tuple[Formula, bool]] = [(f, False)]
    push, pop = stack.append, stack.pop
    while stack:
        node, ready = pop()
        if node in results:
            continue
        if node.args and not ready:
            push((node, True))
            stack.extend([(a, False) for a in node.args if a not in results])
            continue
        results[node] = _node_text(node, results, symbols)
    return results[f]


def _node_text(node: Formula, done: dict[Formula, str], symbols: dict[str, str]) -> str:
    """The text of ``node``, its operands' texts ``done``, with the parentheses precedence needs.

    An operand is wrapped when it binds looser than ``node``, or as tightly
    on the side its operator does not group to (the left of a
    right-associative operator, the right of a left-associative one); a
    prefix operator's operand only when it binds looser.
    """
    op = node.op
    if op == "ap":
        return quote_name(node.name)  # type: ignore[arg-type]
    args = node.args
    if not args:
        return symbols[op]
    level = PRECEDENCE[op]
    precedence = PRECEDENCE
    if len(args) == 1:
        (arg,) = args
        text = done[arg]
        return symbols[op] + (f"({text})" if precedence.get(arg.op, _ATOM) < level else text)
    if op in ("&", "|"):
        return symbols[op].join([
            f"({done[a]})" if (inner := precedence.get(a.op, _ATOM)) < level or (inner == level and i) else done[a]
            for i, a in enumerate(args)
        ])
    left, right = args
    left_text, right_text = done[left], done[right]
    left_level, right_level = precedence.get(left.op, _ATOM), precedence.get(right.op, _ATOM)
    right_grouping = op in _RIGHT_ASSOCIATIVE
    if left_level < level or (left_level == level and right_grouping):
        left_text = f"({left_text})"
    if right_level < level or (right_level == level and not right_grouping):
        right_text = f"({right_text})"
    return left_text + symbols[op] + right_text


def to_string(f: Formula, style: Literal["ascii", "unicode"] = "ascii") -> str:
    """The canonical text of ``f`` (ASCII by default)."""
    return _render(f, _UNICODE if style == "unicode" else _ASCII)


def to_strings(formulas: Iterable[Formula], style: Literal["ascii", "unicode"] = "ascii") -> list[str]:
    """The canonical texts of several formulas, each shared subformula printed once for all."""
    symbols = _UNICODE if style == "unicode" else _ASCII
    results: dict[Formula, str] = {}
    return [_render(f, symbols, results) for f in formulas]


def to_unicode(f: Formula) -> str:
    """``f`` written with logical symbols (¬ ∧ ∨ → ↔ ○ ◇ □ ⊤ ⊥)."""
    return _render(f, _UNICODE)
