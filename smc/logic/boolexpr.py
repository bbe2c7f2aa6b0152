"""Propositional expressions: edge labels and skill expressions.

A :class:`BoolExpr` is a Boolean formula over two kinds of variable: a
proposition ``p`` (true when the environment reports ``p``) and a *constraint
primitive* ``@p`` (true when constraint ``p`` has been violated, i.e. its truth
value changed, during the current stage; docs/THEORY.md §6). ``@`` is not an LTL
operator, so ``@p`` can never be misread as part of a task; we use that one
spelling everywhere: in files, tables and pictures.

Expressions are immutable and hash-consed like :class:`~smc.logic.formula.Formula`.
The constructors :func:`conj`, :func:`disj` and :func:`neg` fold constants and
flatten, so machine files never show ``true & x``.
"""

from __future__ import annotations

import weakref
from collections.abc import Iterable
from typing import ClassVar

from smc.logic.formula import Formula, quote_name
from smc.logic.recursion import deep_recursion

__all__ = [
    "BoolExpr",
    "B_TRUE",
    "B_FALSE",
    "var",
    "constraint",
    "neg",
    "conj",
    "disj",
    "evaluate",
    "variables",
    "nnf",
    "from_formula",
    "to_string",
    "replace_constraints",
]

class BoolExpr:
    """A node of a propositional expression.

    Attributes:
        op: ``"true"``, ``"false"``, ``"var"``, ``"!"``, ``"&"`` or ``"|"``.
        args: operands of ``!``, ``&`` and ``|``.
        name: the proposition name of a ``"var"``.
        is_constraint: for a ``"var"``, whether it is the constraint
            primitive ``@name`` rather than the proposition ``name``.
    """

    __slots__ = ("op", "args", "name", "is_constraint", "_hash", "__weakref__")
    #: ``(op, name, is_constraint, id of each operand)`` -> weak reference to the node.
    #: Operand identities make the key hash in C (an automaton's labels are
    #: built by the hundred thousand). A key whose reference is alive names
    #: the right node: that node keeps its operands alive, so their ids are
    #: not reused. A dead reference is a miss, and dead entries are swept
    #: whenever the table has doubled since the last sweep.
    _table: ClassVar[dict[tuple, weakref.ref]] = {}
    _sweep_at: ClassVar[int] = 1 << 16

    op: str
    _hash: int
    args: tuple[BoolExpr, ...]
    name: str | None
    is_constraint: bool

    def __new__(
        cls,
        op: str,
        args: tuple[BoolExpr, ...] = (),
        name: str | None = None,
        is_constraint: bool = False,
    ) -> BoolExpr:
        key = (op, name, is_constraint, *map(id, args))
        table = cls._table
        known = table.get(key)
        if known is not None:
            node = known()
            if node is not None:
                return node
        node = super().__new__(cls)
        setter = object.__setattr__
        setter(node, "op", op)
        setter(node, "args", args)
        setter(node, "name", name)
        setter(node, "is_constraint", is_constraint)
        setter(node, "_hash", hash((op, name, is_constraint, *[a._hash for a in args])))
        table[key] = weakref.ref(node)
        if len(table) >= BoolExpr._sweep_at:
            _sweep(table)
        return node

    def __setattr__(self, key: str, value: object) -> None:
        raise AttributeError("BoolExpr objects are immutable")

    def __delattr__(self, key: str) -> None:
        raise AttributeError("BoolExpr objects are immutable")

    def __hash__(self) -> int:
        return self._hash

    def __eq__(self, other: object) -> bool:
        return self is other

    def __reduce__(self):
        return (BoolExpr, (self.op, self.args, self.name, self.is_constraint))

    def __repr__(self) -> str:
        return f"BoolExpr({to_string(self)!r})"

    def __str__(self) -> str:
        return to_string(self)


def _sweep(table: dict[tuple, weakref.ref]) -> None:
    """Drop the entries of dead nodes; sweep again once the table has doubled."""
    for key in [key for key, reference in table.items() if reference() is None]:
        del table[key]
    BoolExpr._sweep_at = max(2 * len(table), 1 << 16)


B_TRUE = BoolExpr("true")
B_FALSE = BoolExpr("false")


def var(name: str) -> BoolExpr:
    """The proposition ``name``."""
    return BoolExpr("var", (), name, False)


def constraint(name: str) -> BoolExpr:
    """The constraint primitive ``@name`` of proposition ``name``."""
    return BoolExpr("var", (), name, True)


def neg(e: BoolExpr) -> BoolExpr:
    """``!e``, folding constants and double negation."""
    if e is B_TRUE:
        return B_FALSE
    if e is B_FALSE:
        return B_TRUE
    if e.op == "!":
        return e.args[0]
    return BoolExpr("!", (e,))


def _junction(op: str, unit: BoolExpr, zero: BoolExpr, operands: Iterable[BoolExpr]) -> BoolExpr:
    flat: dict[BoolExpr, None] = {}
    for e in operands:
        if e is zero:
            return zero
        if e is unit:
            continue
        for part in e.args if e.op == op else (e,):
            flat.setdefault(part, None)
    if not flat:
        return unit
    if len(flat) == 1:
        return next(iter(flat))
    return BoolExpr(op, tuple(flat))


def conj(*operands: BoolExpr) -> BoolExpr:
    """``e1 & e2 & ...``, flattened, without duplicates or ``true``."""
    return _junction("&", B_TRUE, B_FALSE, operands)


def disj(*operands: BoolExpr) -> BoolExpr:
    """``e1 | e2 | ...``, flattened, without duplicates or ``false``."""
    return _junction("|", B_FALSE, B_TRUE, operands)


@deep_recursion
def evaluate(e: BoolExpr, labels: Iterable[str], violated: Iterable[str] = ()) -> bool:
    """Whether ``e`` holds when ``labels`` are true and ``violated`` constraints were violated."""
    true_props = labels if isinstance(labels, (set, frozenset)) else frozenset(labels)
    bad = violated if isinstance(violated, (set, frozenset)) else frozenset(violated)

    def value(node: BoolExpr) -> bool:
        op = node.op
        if op == "var":
            return node.name in (bad if node.is_constraint else true_props)
        if op == "&":
            return all(value(a) for a in node.args)
        if op == "|":
            return any(value(a) for a in node.args)
        if op == "!":
            return not value(node.args[0])
        return op == "true"

    return value(e)


def variables(e: BoolExpr) -> tuple[BoolExpr, ...]:
    """The distinct variables (propositions and constraint primitives) of ``e``, in order."""
    found: dict[BoolExpr, None] = {}
    stack = [e]
    while stack:
        node = stack.pop()
        if node.op == "var":
            found.setdefault(node, None)
        else:
            stack.extend(reversed(node.args))
    return tuple(found)


@deep_recursion
def nnf(e: BoolExpr, negate: bool = False) -> BoolExpr:
    """Negation normal form: ``!`` only directly above variables."""
    op = e.op
    if op == "!":
        return nnf(e.args[0], not negate)
    if op in ("&", "|"):
        parts = [nnf(a, negate) for a in e.args]
        return conj(*parts) if (op == "&") != negate else disj(*parts)
    if op == "var":
        return neg(e) if negate else e
    return neg(e) if negate else e


@deep_recursion
def from_formula(f: Formula) -> BoolExpr:
    """Convert a propositional :class:`Formula` (no temporal operator) to a BoolExpr."""
    op = f.op
    if op == "true":
        return B_TRUE
    if op == "false":
        return B_FALSE
    if op == "ap":
        return var(f.name)  # type: ignore[arg-type]
    if op == "!":
        return neg(from_formula(f.args[0]))
    if op == "&":
        return conj(*(from_formula(a) for a in f.args))
    if op == "|":
        return disj(*(from_formula(a) for a in f.args))
    if op in ("->", "<->", "xor"):
        a, b = (from_formula(x) for x in f.args)
        if op == "->":
            return disj(neg(a), b)
        same = disj(conj(a, b), conj(neg(a), neg(b)))
        return same if op == "<->" else disj(conj(a, neg(b)), conj(neg(a), b))
    raise ValueError(f"not a propositional formula: operator {op}")


@deep_recursion
def to_string(e: BoolExpr, texts: dict[BoolExpr, str] | None = None) -> str:
    """Canonical text using only ``! & | ( ) true false``, names and ``@`` primitives.

    ``texts``, if given, keeps each node's text (without the parentheses its
    parent may add, which are all that depends on where it stands) for the
    next call: the labels of one machine file share their parts (the rest
    of a label after its common literals, :meth:`~smc.automata.bdd.Alphabet.to_label`),
    which are then written once, as names are quoted once.
    """
    known: dict[BoolExpr, str] = {} if texts is None else texts

    def show(node: BoolExpr, parent: str | None) -> str:
        op = node.op
        text = known.get(node)
        if text is None:
            if op == "var":
                text = quote_name(node.name)  # type: ignore[arg-type]
                if node.is_constraint:
                    text = "@" + text
            elif op in ("true", "false"):
                text = op
            elif op == "!":
                text = "!" + show(node.args[0], "!")
            else:
                text = f" {op} ".join([show(a, op) for a in node.args])
            known[node] = text
        if (op == "|" and (parent == "&" or parent == "!")) or (op == "&" and parent == "!"):
            return f"({text})"
        return text

    return show(e, None)


@deep_recursion
def replace_constraints(e: BoolExpr, constraints: Iterable[str]) -> BoolExpr:
    """``hat(e)``: every proposition in ``constraints`` becomes its constraint primitive."""
    chosen = frozenset(constraints)

    def swap(node: BoolExpr) -> BoolExpr:
        if node.op == "var":
            return constraint(node.name) if node.name in chosen and not node.is_constraint else node
        if node.op == "!":
            return neg(swap(node.args[0]))
        if node.op == "&":
            return conj(*(swap(a) for a in node.args))
        if node.op == "|":
            return disj(*(swap(a) for a in node.args))
        return node

    return swap(e)
