"""Binary decision diagrams for edge labels: the one place smc talks to ``dd``.

Every set of letters an edge is taken on is a BDD over the propositions, so
unions, disjointness and coverage are exact and cheap however many
propositions a task has. This module owns the manager set-up (CUDD when its
bindings are installed, ``dd``'s pure-Python package otherwise), the
conversion between :class:`~smc.logic.boolexpr.BoolExpr` and BDDs, and the
canonical order of letter sets used to number states reproducibly.

Proposition ``i`` is the BDD variable ``p{i}``, declared first and so placed
above every other variable: callers that add variables of their own (the
translator's obligations) rely on that order, and dynamic reordering is
switched off to keep it.
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from smc.errors import FormatError
from smc.logic import boolexpr as bx
from smc.logic.boolexpr import BoolExpr


def _import_backend() -> tuple[Any, str]:
    """``dd``'s CUDD bindings (an order of magnitude faster) where the wheel has them, else its pure-Python package.

    ``dd`` imports networkx, if installed, only to offer graph exports smc
    never calls; that import was 150 ms of the 500 a small ``smc
    compile`` takes. It is hidden from ``dd`` while ``dd`` loads (a
    ``None`` entry in ``sys.modules`` reads as not installed), and
    whoever imports networkx afterwards gets it as usual.
    """
    hidden = "networkx" not in sys.modules
    if hidden:
        sys.modules["networkx"] = None  # type: ignore[assignment]
    try:
        try:
            from dd import cudd

            return cudd, "cudd"
        except ImportError:  # pragma: no cover - depends on the installed dd wheel
            from dd import autoref

            return autoref, "autoref"
    finally:
        if hidden:
            del sys.modules["networkx"]


_backend, BACKEND = _import_backend()

__all__ = ["BACKEND", "Function", "new_manager", "cofactors", "Alphabet", "Spelling"]

#: A BDD node of the active backend (``dd.cudd.Function`` or ``dd.autoref.Function``).
Function = Any

#: A cube of a cover: ``(variable name, polarity)`` pairs, top variable first.
Cube = tuple[tuple[str, bool], ...]


#: Every manager :func:`new_manager` made that a node may still refer to.
_MANAGERS: list[Any] = []


def _release_unreferenced_managers() -> None:
    """Drop the managers that no node or caller refers to any more.

    Only this list, the loop's name and ``getrefcount``'s own argument hold
    such a manager (3 references), so freeing it cannot strand a node.
    """
    _MANAGERS[:] = [manager for manager in _MANAGERS if sys.getrefcount(manager) > 3]


def new_manager() -> Any:
    """A fresh BDD manager with reordering off, kept alive until its last node is gone.

    A node holds its manager, but when both sit in a reference cycle (a
    traceback's frames, a test's ``pytest.raises`` holding the frame that
    holds an automaton) the cyclic collector clears them in no set order:
    it can free a CUDD manager while nodes still count on it, and ``dd``
    then prints "Still N nodes referenced upon shutdown" and leaks the
    manager. Keeping every manager in :data:`_MANAGERS` until nothing else
    refers to it makes the nodes go first whatever the collector's order;
    the unreferenced ones are dropped whenever a new one is made.

    CUDD's default initial cache costs about 3 ms to allocate, more than a
    whole small task takes to compile, so it starts small and grows on demand
    (its cache ceiling stays unlimited). The memory estimate sizes the
    initial tables: 4 MB makes a manager in 15 us where 16 MB took 70 us,
    a quarter of a small task's translation, with no measurable effect on
    large ones.
    """
    if BACKEND == "cudd":
        manager = _backend.BDD(memory_estimate=2**22, initial_cache_size=2**12)
    else:  # pragma: no cover
        manager = _backend.BDD()
    manager.configure(reordering=False)
    _release_unreferenced_managers()
    _MANAGERS.append(manager)
    return manager


def cofactors(f: Function) -> tuple[Function, Function]:
    """``(f with its top variable false, f with it true)``.

    ``dd``'s ``low``/``high`` are the children of the *regular* node, so a
    complemented edge must be pushed down by hand.
    """
    low, high = f.low, f.high
    return (~low, ~high) if f.negated else (low, high)


def _level(f: Function) -> int:
    """The level of ``f``'s top variable (constants are deepest)."""
    return int(f.level)


def _restrict(f: Function, cube: Function) -> Function:
    """``f`` with the variables of ``cube`` set as in ``cube`` (one CUDD call where available)."""
    if BACKEND == "cudd":
        return _backend.restrict(f, cube)
    manager = f.bdd  # pragma: no cover - the pure-Python backend
    values = {name: value for name, value in manager.pick(cube).items()}  # pragma: no cover
    return manager.let(values, f)  # pragma: no cover


#: Cubes up to this many literals have their tails remembered too (copying
#: every tail is quadratic in the length; an rm-txt label can have thousands).
_SHARED_TAILS = 64


def _junction(op: str, parts: list[BoolExpr]) -> BoolExpr:
    """``&``/``|`` of distinct parts that are neither constants nor of the same operator.

    Builds the node :func:`smc.logic.boolexpr.conj`/``disj`` would build,
    without their flattening pass (ISOP's output needs none): labels are
    made tens of thousands of times for large automata.
    """
    if not parts:
        return bx.B_TRUE if op == "&" else bx.B_FALSE
    return parts[0] if len(parts) == 1 else BoolExpr(op, tuple(parts))


@dataclass(frozen=True, eq=False)
class Spelling:
    """How one file format writes edge labels, for :meth:`Alphabet.label_text`.

    ``write`` spells any label; ``conjunction`` is what it puts between the
    operands of a ``&`` of literals (which it writes without parentheses),
    so that a single cube, most of the labels of a large automaton, can be
    written from its literals without building its label.

    Attributes:
        write: the format's text of a label.
        conjunction: the text between the literals of a cube, as ``write`` puts it.
        words: each literal's text, as met (filled by :meth:`word`).
        cubes: per BDD node met, its text if it is a cube, else ``None``
            (filled by :meth:`Alphabet.label_text`, for one manager's nodes).
    """

    write: Callable[[BoolExpr], str]
    conjunction: str
    words: dict[BoolExpr, str] = field(default_factory=dict)
    cubes: dict[Function, str | None] = field(default_factory=dict)

    def word(self, literal: BoolExpr) -> str:
        """The text of ``literal``, remembered."""
        text = self.words.get(literal)
        if text is None:
            text = self.words[literal] = self.write(literal)
        return text


class Alphabet:
    """The propositions of one automaton as BDD variables of one manager.

    Attributes:
        manager: the BDD manager.
        propositions: the proposition names, in order (variable ``p{i}`` is
            ``propositions[i]``).
    """

    def __init__(self, propositions: Sequence[str]) -> None:
        self.manager = new_manager()
        self.propositions = tuple(propositions)
        self.variables = tuple(f"p{i}" for i in range(len(self.propositions)))
        self._index = {name: i for i, name in enumerate(self.propositions)}
        self._name_of = dict(zip(self.variables, self.propositions, strict=True))
        if self.variables:
            self.manager.declare(*self.variables)
        self._level_of = {v: i for i, v in enumerate(self.variables)}
        #: ``(p, !p)`` as BDDs, per proposition level.
        self.literals = tuple((self.manager.var(v), ~self.manager.var(v)) for v in self.variables)
        self._expr_memo: dict[Function, BoolExpr] = {}
        self._cube_memo: dict[Function, tuple[BoolExpr, ...] | None] = {}
        self._label_memo: dict[Function, BoolExpr] = {}
        self._implied_memo: dict[Function, tuple[tuple[tuple[str, bool], ...], Function]] = {}
        self._isop_memo: dict[tuple[Function, Function], tuple[list[Cube], Function]] = {}
        self._codes: dict[str, list[Function]] = {}
        self._code_memo: dict[tuple[str, int, int], Function] = {}

    @functools.cached_property
    def _literals(self) -> dict[tuple[str, bool], BoolExpr]:
        """Each proposition's literals as label terms, by ``(variable, polarity)``.

        Made on first use: only labels need them, and a translation whose
        labels are never read should not pay for them.
        """
        return {
            (v, positive): bx.var(name) if positive else bx.neg(bx.var(name))
            for v, name in self._name_of.items()
            for positive in (True, False)
        }

    @functools.cached_property
    def _negated(self) -> dict[BoolExpr, BoolExpr]:
        """Each literal's complement."""
        literals = self._literals
        return {literals[v, positive]: literals[v, not positive] for v in self.variables for positive in (True, False)}

    def code_variables(self, prefix: str, count: int) -> tuple[Function, ...]:
        """``count`` variables ``{prefix}0``, ``{prefix}1``, ... for binary codes, declared on first use.

        Declared after the propositions, so below them, as every variable
        but the propositions must be; the same names serve every caller
        that asks for them (products use them one at a time).
        """
        codes = self._codes.setdefault(prefix, [])
        while len(codes) < count:
            name = f"{prefix}{len(codes)}"
            self.manager.declare(name)
            codes.append(self.manager.var(name))
        return tuple(codes[:count])

    def code(self, prefix: str, count: int, value: int) -> Function:
        """The cube of ``value`` in binary over the code variables ``{prefix}0 .. {prefix}{count - 1}`` (bit ``i`` on ``{prefix}i``).

        Remembered: an exploration codes every state's successors with the
        same few cubes.
        """
        key = (prefix, count, value)
        done = self._code_memo.get(key)
        if done is None:
            bits = self.code_variables(prefix, count)
            done = self.manager.true
            for i in reversed(range(count)):  # deepest first: one node per step
                done = done & (bits[i] if value >> i & 1 else ~bits[i])
            self._code_memo[key] = done
        return done

    @property
    def true(self) -> Function:
        return self.manager.true

    @property
    def false(self) -> Function:
        return self.manager.false

    def is_letter_variable(self, name: str | None) -> bool:
        """Whether BDD variable ``name`` is a proposition (not a constant or another variable)."""
        return name in self._name_of

    def proposition(self, name: str) -> Function:
        """The BDD of proposition ``name``."""
        return self.manager.var(self.variables[self._index[name]])

    def from_expr(self, e: BoolExpr, *, what: str = "label") -> Function:
        """The BDD of a label; constraint primitives (``@p``) and unknown names are refused."""
        return self._from_expr(e, {}, what)

    def _from_expr(self, node: BoolExpr, memo: dict[BoolExpr, Function], what: str) -> Function:
        # A method, not a nested recursive function: a closure that refers to
        # itself is a reference cycle, which would keep every BDD node it
        # made alive until the cyclic garbage collector next runs.
        done = memo.get(node)
        if done is not None:
            return done
        op = node.op
        if op == "true":
            result = self.manager.true
        elif op == "false":
            result = self.manager.false
        elif op == "var":
            if node.is_constraint:
                raise FormatError(f"{what} uses constraint primitive @{node.name}, which only skill expressions may")
            if node.name not in self._index:
                raise FormatError(f"{what} uses {node.name!r}, which is not a declared proposition")
            result = self.proposition(node.name)
        elif op == "!":
            result = ~self._from_expr(node.args[0], memo, what)
        else:
            parts = [self._from_expr(a, memo, what) for a in node.args]
            result = self.conjunction(parts) if op == "&" else self.disjunction(parts)
        memo[node] = result
        return result

    def conjunction(self, parts: Iterable[Function]) -> Function:
        """The ``&`` of ``parts``, folded from the deepest top variable up (see :meth:`disjunction`)."""
        result = self.manager.true
        for part in sorted(parts, key=_level, reverse=True):
            result = result & part
        return result

    def disjunction(self, parts: Iterable[Function]) -> Function:
        """The ``|`` of ``parts``, folded from the deepest top variable up.

        Folding ``p0 | p1 | ... | pn`` left to right rebuilds the growing
        result under each new, deeper variable: quadratic in ``n``, minutes
        for the thousands of propositions a generated file may have. Adding
        the deepest operands first puts each new one above the result, one
        node per step.
        """
        result = self.manager.false
        for part in sorted(parts, key=_level, reverse=True):
            result = result | part
        return result

    def to_expr(self, f: Function) -> BoolExpr:
        """A compact, irredundant DNF of ``f`` (Minato-Morreale ISOP).

        ISOP returns a cover from which no cube and no literal can be dropped;
        it is canonical for a given function and variable order, so the same
        automaton always prints the same labels. Most labels are single cubes,
        read straight off the BDD.
        """
        done = self._expr_memo.get(f)
        if done is not None:
            return done
        if f == self.manager.false:
            return bx.B_FALSE
        cube = self._cube(f)
        clause = self._cube(~f) if cube is None else None
        if cube is not None:
            result = _junction("&", list(cube))
        elif clause is not None:
            # A disjunction of literals: its irredundant cover is those
            # literals, in variable order, as ISOP gives them (but without
            # ISOP's list copying, quadratic in the number of literals).
            result = _junction("|", [self._negated[literal] for literal in clause])
        else:
            cover, _ = self._isop(f, f)
            literals = self._literals
            result = _junction("|", [_junction("&", [literals[x, value] for x, value in c]) for c in cover])
        self._expr_memo[f] = result
        return result

    def to_label(self, f: Function) -> BoolExpr:
        """``f`` as an edge label: its ISOP, with the literals every product shares written once.

        A DNF repeats what all its products have in common: the label into
        one state of a task with "at most one of n" constraints would spell
        the target's literals n times. Writing them once in front (``a & !b
        & (c | d)``) keeps the label canonical, since the common literals are
        those ``f`` implies and the rest is the ISOP of ``f`` restricted to
        them, and the rest is shared between all the labels that need it.
        """
        done = self._label_memo.get(f)
        if done is not None:
            return done
        if f.var is None or self._cube(f) is not None or self._cube(~f) is not None:
            # A cube shares all its literals and a clause none: to_expr
            # writes both without recursion (an rm-txt clause can have
            # thousands of literals, deeper than Python's stack).
            return self.to_expr(f)
        common, cube = self._implied(f)
        if common:
            literals = self._literals
            result = _junction("&", [*(literals[x, value] for x, value in common), self.to_expr(_restrict(f, cube))])
        else:
            result = self.to_expr(f)
        self._label_memo[f] = result
        return result

    def label_text(self, f: Function, spelling: Spelling) -> str:
        """``spelling.write(self.to_label(f))``: a cube's text joined from its literals', with no label built.

        A cube's label is the ``&`` of its literals in variable order
        (:meth:`to_expr`), which every spelling writes as those literals
        joined: writing the 59,049 labels of ``F p1 & ... & F p10`` that
        way takes a tenth of building each label and printing it.
        """
        return self._text(f, spelling, self.to_label)

    def expr_text(self, f: Function, spelling: Spelling) -> str:
        """``spelling.write(self.to_expr(f))``, cubes written as :meth:`label_text` writes them.

        Reward machines label their edges with the plain ISOP: a cube's
        ISOP and its label are the same ``&`` of literals, so only the
        other guards differ.
        """
        return self._text(f, spelling, self.to_expr)

    def _text(self, f: Function, spelling: Spelling, label: Callable[[Function], BoolExpr]) -> str:
        """``spelling.write(label(f))``, where ``label`` writes a cube as the ``&`` of its literals in variable order."""
        memo = spelling.cubes
        text = memo.get(f)
        if text is not None:
            return text
        if f.var is None or f in memo:  # a constant, or known not to be a cube
            return spelling.write(label(f))
        # Walk down to a node whose text is known (or to true), then write
        # the walked nodes' texts bottom up: the cubes of one automaton
        # share their lower parts, as in _cube.
        true, false = self.manager.true, self.manager.false
        path: list[tuple[Function, bool]] = []
        node = f
        while node not in memo and node != true:
            low, high = cofactors(node)
            if low == false:
                path.append((node, True))
                node = high
            elif high == false:
                path.append((node, False))
                node = low
            else:
                memo[node] = None
                break
        rest = "" if node == true else memo[node]
        if rest is None:
            for visited, _ in path:
                memo[visited] = None
            return spelling.write(label(f))
        literals, word, conjunction = self._literals, spelling.word, spelling.conjunction
        if len(path) > _SHARED_TAILS:  # remembering every tail would copy quadratically many characters
            words = [word(literals[visited.var, positive]) for visited, positive in path]
            text = conjunction.join(words + [rest] if rest else words)
            memo[f] = text
            return text
        for visited, positive in reversed(path):
            literal = word(literals[visited.var, positive])
            rest = literal + conjunction + rest if rest else literal
            memo[visited] = rest
        return rest

    def _implied(self, f: Function) -> tuple[tuple[tuple[str, bool], ...], Function]:
        """The literals ``f`` implies, top variable first, and their cube (the smallest containing ``f``)."""
        done = self._implied_memo.get(f)
        if done is not None:
            return done
        manager = self.manager
        result: tuple[tuple[tuple[str, bool], ...], Function]
        if f.var is None:
            result = ((), manager.true)
        else:
            low, high = cofactors(f)
            name = f.var
            if low == manager.false:
                below, cube = self._implied(high)
                result = (((name, True), *below), manager.var(name) & cube)
            elif high == manager.false:
                below, cube = self._implied(low)
                result = (((name, False), *below), ~manager.var(name) & cube)
            else:
                (on_low, cube_low), (on_high, _) = self._implied(low), self._implied(high)
                if on_low == on_high:
                    result = (on_low, cube_low)
                else:
                    shared = set(on_high)
                    common = tuple(literal for literal in on_low if literal in shared)
                    cube = manager.true
                    for x, value in reversed(common):
                        cube = (manager.var(x) if value else ~manager.var(x)) & cube
                    result = (common, cube)
        self._implied_memo[f] = result
        return result

    def to_expr_where(self, f: Function, care: Function) -> BoolExpr:
        """A compact DNF that agrees with ``f`` wherever ``care`` holds (outside it, anything goes).

        With ``care`` the letters that can occur, ``coffee & !mail & !office``
        in the office reads ``coffee``.
        """
        cover, _ = self._isop(f & care, f | ~care)
        literals = self._literals
        return _junction("|", [_junction("&", [literals[x, value] for x, value in c]) for c in cover])

    def _cube(self, f: Function) -> tuple[BoolExpr, ...] | None:
        """The literals of ``f`` if it is a single cube (one path to ``true``), else ``None``.

        Memoised per node: the labels of one automaton share their lower
        parts, so a label's walk stops at the first node an earlier walk
        resolved. Iterative, and each walk builds its tuple once: a recursive
        walk that copied the rest at every level was quadratic in the cube's
        length (an rm-txt label of 12,000 literals took 20 s).
        """
        memo = self._cube_memo
        if f in memo:
            return memo[f]
        true, false = self.manager.true, self.manager.false
        literals = []
        path = []
        node = f
        while node not in memo and node != true:
            path.append(node)
            low, high = cofactors(node)
            if low == false:
                literals.append(self._literals[node.var, True])
                node = high
            elif high == false:
                literals.append(self._literals[node.var, False])
                node = low
            else:
                for visited in path:
                    memo[visited] = None
                return None
        rest = () if node == true else memo[node]
        if rest is None:
            for visited in path:
                memo[visited] = None
            return None
        result = (*literals, *rest)
        if len(result) <= _SHARED_TAILS:
            # The cubes of one automaton share their lower parts: remembered
            # for every node walked, the next walk stops where they meet.
            for i, visited in enumerate(path):
                memo[visited] = result[i:]
        else:
            memo[f] = result
        return result

    def _isop(self, lower: Function, upper: Function) -> tuple[list[Cube], Function]:
        """An irredundant sum of products ``c`` with ``lower <= c <= upper``, and its BDD."""
        manager = self.manager
        if lower == manager.false:
            return [], manager.false
        if upper == manager.true:
            return [()], manager.true
        key = (lower, upper)
        done = self._isop_memo.get(key)
        if done is not None:
            return done
        # Neither bound is constant here (lower == true would force upper == true).
        x = (lower if lower.level <= upper.level else upper).var
        lower0, lower1 = cofactors(lower) if lower.var == x else (lower, lower)
        upper0, upper1 = cofactors(upper) if upper.var == x else (upper, upper)
        cover0, f0 = self._isop(lower0 & ~upper1, upper0)
        cover1, f1 = self._isop(lower1 & ~upper0, upper1)
        rest_lower = (lower0 & ~f0) | (lower1 & ~f1)
        cover_rest, f_rest = self._isop(rest_lower, upper0 & upper1)
        literal = manager.var(x)
        result = (
            [((x, False),) + c for c in cover0] + [((x, True),) + c for c in cover1] + cover_rest,
            (~literal & f0) | (literal & f1) | f_rest,
        )
        self._isop_memo[key] = result
        return result

    def greatest_letter(self, f: Function) -> tuple[bool, ...]:
        """The lexicographically greatest letter in ``f`` (``True > False``, propositions in order).

        Disjoint label sets have distinct greatest letters, which makes this a
        total, numbering-independent order on a state's edges.
        """
        bits = [True] * len(self.variables)
        false = self.manager.false
        while f.var is not None:
            low, high = cofactors(f)
            if high == false:
                bits[self._level_of[f.var]] = False
                f = low
            else:
                f = high
        return tuple(bits)

    def letter_code(self, f: Function) -> int:
        """:meth:`greatest_letter` as an integer, the first proposition its highest bit: integers compare as letters do.

        The letter of a conjunction of guards over disjoint propositions is
        the ``&`` of theirs: a proposition a guard does not depend on has
        its bit set.
        """
        code = 0
        for bit in self.greatest_letter(f):
            code = code << 1 | bit
        return code

    def holds(self, f: Function, letter: frozenset[str]) -> bool:
        """Whether the letter that makes exactly ``letter``'s propositions true is in ``f``."""
        true = self.manager.true
        while f.var is not None:
            low, high = cofactors(f)
            f = high if self._name_of[f.var] in letter else low
        return f == true

    def letters_text(self, f: Function) -> str:
        """``f`` as label text, for messages."""
        return bx.to_string(self.to_expr(f))
