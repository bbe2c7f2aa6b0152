"""Deterministic finite automata over label sets, with symbolic edges.

A :class:`DFA` reads a trace one label set at a time. Its edges carry
:class:`~smc.logic.boolexpr.BoolExpr` labels instead of letters, so a task over
thirty propositions has a handful of edges rather than ``2**30``. The
automata :func:`smc.automata.translate` builds are complete, minimal and
numbered canonically, and their labels are canonical too: an irredundant
sum of products with the literals all its products share written once in
front (``a & !b & (c | d)``, :meth:`smc.automata.bdd.Alphabet.to_label`),
so one language always prints the same automaton. A translated automaton
keeps each edge's letters as a BDD and writes a state's labels when they
are first read (:class:`EdgeSource`), and steps without them; one kept
factored is counted first and numbered when first read
(:meth:`DFA.pending`). The invariants that make
them usable (one edge per ``(source, target)`` pair, labels of a state
pairwise disjoint and covering every letter) are checked by
:func:`smc.machines.formats.parse_edges` when an automaton comes from a
file.
"""

from __future__ import annotations

import functools
import gc
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, NamedTuple, ParamSpec, Protocol, TypeVar, cast

from smc.errors import SmcError
from smc.logic.boolexpr import B_TRUE, BoolExpr, evaluate
from smc.logic.formula import Formula

if TYPE_CHECKING:  # a DFA read from a file needs no BDDs until it is checked
    from smc.automata.bdd import Alphabet, Function, Spelling

__all__ = ["Edge", "EdgeSource", "DFA", "collector_paused"]


P = ParamSpec("P")
R = TypeVar("R")


def collector_paused(function: Callable[P, R]) -> Callable[P, R]:
    """``function`` with Python's cyclic garbage collector paused while it runs.

    Translating and writing labels allocate a few objects per edge (labels,
    edges, BDD handles), none of them in reference cycles, and for automata
    with hundreds of thousands of edges the collector's full passes over the
    growing heap took as long as the work itself (labels of
    ``F p1 & ... & F p12``: 3.3 s with it, 1.6 s without). Cycles made
    meanwhile are collected once it is switched back on.
    """

    @functools.wraps(function)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        if not gc.isenabled():
            return function(*args, **kwargs)
        gc.disable()
        try:
            return function(*args, **kwargs)
        finally:
            gc.enable()

    return wrapper


class Edge(NamedTuple):
    """A transition ``source -> target`` taken on every letter satisfying ``label``.

    A named tuple rather than a frozen dataclass: automata have up to
    hundreds of thousands of edges, and a tuple is built several times
    faster.
    """

    source: int
    target: int
    label: BoolExpr


class EdgeSource(Protocol):
    """Makes the edges of one state on demand: how a translated automaton defers its labels.

    Writing a label (an irredundant cover of the edge's letters, as text
    terms) costs more than finding the edge: on ``F p1 & ... & F p10``,
    59,049 edges, it was more than half of the translation. The translator
    keeps each edge's letters as a BDD and only the states something reads
    (a file, a picture, a run) get labels; what they get is exactly what
    an eager translation would have written. Every state of an automaton
    with deferred edges is reachable from its initial state (it is a
    translator's, minimal), which :attr:`DFA.is_empty` relies on.
    """

    @property
    def sink(self) -> int | None:
        """The first non-accepting state whose one edge loops on every letter, if any (known without labels)."""
        ...

    @property
    def alphabet(self) -> Alphabet:
        """The propositions and the BDD manager of the guards."""
        ...

    def guards_from(self, state: int) -> tuple[tuple[int, Function], ...]:
        """The targets of the edges leaving ``state``, sorted, each with its letters as a BDD of :attr:`alphabet`."""
        ...

    def edges_from(self, state: int) -> tuple[Edge, ...]:
        """The edges leaving ``state``, sorted by target, labelled as :meth:`Alphabet.to_label` writes their guards."""
        ...

    def targets_from(self, state: int) -> tuple[int, ...]:
        """The targets of those edges, in the same order, without making their labels."""
        ...

    def target_on(self, state: int, letter: frozenset[str]) -> int:
        """The target of the edge ``letter`` takes from ``state``, without making labels."""
        ...


class DFA:
    """A complete deterministic automaton over the letters ``2**propositions``.

    Semantics (finite traces, docs/THEORY.md §2): the automaton starts in
    ``initial`` *before* reading anything and accepts a non-empty trace when
    the state reached after its last label set is in ``accepting``. The
    initial state of a translated automaton is never accepting, because the
    empty trace is not a trace.

    Immutable; two automata are equal when every attribute below is.

    Attributes:
        propositions: the alphabet, in the order the task first mentions them.
        initial: the start state.
        accepting: the accepting states.
        states: the number of states, numbered ``0 .. states - 1``.
        edges: the transitions, sorted by ``(source, target)``.
        formula: the task this automaton was compiled from, if any.
    """

    __slots__ = (
        "propositions", "initial", "_accepting", "states", "formula", "_deferred", "_outgoing", "_memo", "_pending"
    )

    propositions: tuple[str, ...]
    initial: int
    _accepting: frozenset[int]
    states: int
    formula: Formula | None
    _deferred: EdgeSource | None
    _outgoing: list[tuple[Edge, ...] | None]  # per state; None until a deferred state is read
    _memo: dict[tuple[int, frozenset[str]], int]
    _pending: Callable[[], DFA] | None  # builds the rest of an automaton known so far by its size

    def __init__(
        self,
        propositions: tuple[str, ...],
        initial: int,
        accepting: frozenset[int],
        states: int,
        edges: Iterable[Edge] | EdgeSource,
        formula: Formula | None = None,
    ) -> None:
        if states < 1:
            raise ValueError("a DFA has at least one state")
        if not 0 <= initial < states:
            raise ValueError(f"initial state {initial} is not a state")
        if any(not 0 <= s < states for s in accepting):
            raise ValueError("accepting states must be states")
        outgoing: list[tuple[Edge, ...] | None]
        source: EdgeSource | None = None
        if hasattr(edges, "edges_from"):  # an EdgeSource (isinstance on a protocol costs 0.1 ms)
            source = cast(EdgeSource, edges)
            outgoing = [None] * states
        else:
            grouped: list[list[Edge]] = [[] for _ in range(states)]
            for edge in edges:
                if not (0 <= edge.source < states and 0 <= edge.target < states):
                    raise ValueError(f"edge {edge.source} -> {edge.target} leaves the state range")
                grouped[edge.source].append(edge)
            outgoing = [tuple(es) for es in grouped]
        for name, value in (
            ("propositions", tuple(propositions)), ("initial", initial), ("_accepting", frozenset(accepting)),
            ("states", states), ("formula", formula), ("_deferred", source), ("_outgoing", outgoing), ("_memo", {}),
            ("_pending", None),
        ):
            object.__setattr__(self, name, value)

    @classmethod
    def pending(cls, propositions: tuple[str, ...], states: int, build: Callable[[], DFA], formula: Formula | None) -> DFA:
        """An automaton of ``states`` states numbered from 0, the rest of it (``build()``) made when first read.

        The translator counts the minimal automaton of a product over
        disjoint propositions without its edges (:mod:`smc.automata.factored`),
        which may be ``10**8``; whoever reads more than the size (the
        accepting states, an edge, a run) pays for numbering its states,
        and whoever reads edges meets the translator's limits
        (:class:`~smc.errors.LimitError`) then.
        ``build`` is called at most once per automaton, and must return
        one with these propositions, states and an initial state 0.
        """
        dfa = cls.__new__(cls)
        for name, value in (
            ("propositions", tuple(propositions)), ("initial", 0), ("_accepting", frozenset()), ("states", states),
            ("formula", formula), ("_deferred", None), ("_outgoing", []), ("_memo", {}), ("_pending", build),
        ):
            object.__setattr__(dfa, name, value)
        return dfa

    def _settle(self) -> None:
        """Build what a :meth:`pending` automaton left for later."""
        assert self._pending is not None
        built = self._pending()
        assert (built.propositions, built.states, built.initial) == (self.propositions, self.states, self.initial)
        for name, value in (
            ("_accepting", built.accepting), ("_deferred", built.deferred), ("_outgoing", list(built._outgoing)),
            ("_pending", None),
        ):
            object.__setattr__(self, name, value)

    @property
    def accepting(self) -> frozenset[int]:
        """The accepting states."""
        if self._pending is not None:
            self._settle()
        return self._accepting

    @property
    def deferred(self) -> EdgeSource | None:
        """Where the labels come from when they are made on demand (``None``: given as edges)."""
        if self._pending is not None:
            self._settle()
        return self._deferred

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"a DFA is immutable (cannot set {name})")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"a DFA is immutable (cannot delete {name})")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, DFA):
            return NotImplemented
        return (self.propositions, self.initial, self.accepting, self.states, self.formula) == (
            other.propositions, other.initial, other.accepting, other.states, other.formula
        ) and self.edges == other.edges

    def __hash__(self) -> int:
        return hash((self.propositions, self.initial, self.accepting, self.states, self.formula))

    def __repr__(self) -> str:
        return (
            f"DFA(propositions={self.propositions!r}, initial={self.initial}, accepting={set(self.accepting)!r}, "
            f"states={self.states}, formula={self.formula!r})"
        )

    def __reduce__(self) -> tuple[type[DFA], tuple[object, ...]]:
        # Labels made on demand hold BDDs, which do not pickle: a copy gets them written out.
        return DFA, (self.propositions, self.initial, self.accepting, self.states, self.edges, self.formula)

    def with_formula(self, formula: Formula | None) -> DFA:
        """The same automaton, said to be compiled from ``formula`` (``None``: from nothing known)."""
        if self._pending is not None:
            return DFA.pending(self.propositions, self.states, self._pending, formula)
        return DFA(self.propositions, self.initial, self.accepting, self.states, self.deferred or self.edges, formula)

    @property
    @collector_paused
    def edges(self) -> tuple[Edge, ...]:
        """Every transition, sorted by ``(source, target)`` (labels made now where they were deferred)."""
        return tuple(edge for state in range(self.states) for edge in self.successors(state))

    def successors(self, state: int) -> tuple[Edge, ...]:
        """The edges leaving ``state``, in target order."""
        if self._pending is not None:
            self._settle()
        edges = self._outgoing[state]
        if edges is None:
            assert self.deferred is not None  # only deferred states are None
            edges = self._outgoing[state] = collector_paused(self.deferred.edges_from)(state)
        return edges

    def label_texts(self, state: int, spelling: Spelling) -> list[tuple[int, str]]:
        """The targets of the edges leaving ``state``, in order, each with its label as ``spelling`` writes it.

        The text of each label of :meth:`successors`, but a deferred state
        not labelled yet has its text written from its guards
        (:meth:`~smc.automata.bdd.Alphabet.label_text`) and keeps no labels:
        a writer reads every state once.
        """
        if self._pending is not None:
            self._settle()
        edges = self._outgoing[state]
        if edges is None:
            assert self._deferred is not None
            label_text, texts = self._deferred.alphabet.label_text, spelling.cubes
            # A text already written is looked up here, not in a call per edge (most edges' guards recur).
            pairs = self._deferred.guards_from(state)
            return [(target, texts.get(guard) or label_text(guard, spelling)) for target, guard in pairs]
        return [(edge.target, spelling.write(edge.label)) for edge in edges]

    def targets(self, state: int) -> tuple[int, ...]:
        """The targets of the edges leaving ``state``, in order, without making their labels."""
        if self._pending is not None:
            self._settle()
        edges = self._outgoing[state]
        if edges is None:
            assert self.deferred is not None
            return self.deferred.targets_from(state)
        return tuple(edge.target for edge in edges)

    def step(self, state: int, labels: Iterable[str]) -> int:
        """The state reached from ``state`` on the letter ``labels``.

        Labels outside :attr:`propositions` are ignored. Results are memoised
        per ``(state, letter)``, because agents step the same few letters
        millions of times.
        """
        letter = frozenset(labels).intersection(self.propositions)
        key = (state, letter)
        target = self._memo.get(key)
        if target is None:
            if self._pending is not None:
                self._settle()
            if self._outgoing[state] is None:  # deferred and not labelled yet: no label needed to step
                assert self._deferred is not None
                target = self._deferred.target_on(state, letter)
            else:
                target = self._labelled_target(state, letter)
            self._memo[key] = target
        return target

    def _labelled_target(self, state: int, letter: frozenset[str]) -> int:
        for edge in self.successors(state):
            if evaluate(edge.label, letter):
                return edge.target
        raise SmcError(f"state {state} has no edge for letter {sorted(letter)}: the DFA is incomplete")

    def run(self, trace: Iterable[Iterable[str]]) -> int:
        """The state reached after reading every label set of ``trace``."""
        state = self.initial
        for labels in trace:
            state = self.step(state, labels)
        return state

    def accepts(self, trace: Iterable[Iterable[str]]) -> bool:
        """Whether the (non-empty) ``trace`` is accepted."""
        steps = list(trace)
        if not steps:
            raise ValueError("traces are non-empty")
        return self.run(steps) in self.accepting

    @property
    def rejecting_sink(self) -> int | None:
        """The non-accepting state that only loops on itself, if there is one."""
        if self.deferred is not None:
            return self.deferred.sink
        for state in range(self.states):
            if state in self.accepting:
                continue
            # A complete automaton's only edge is taken on every letter; one
            # read from a file must also say so plainly.
            edges = self.successors(state)
            if len(edges) == 1 and edges[0].target == state and edges[0].label is B_TRUE:
                return state
        return None

    @property
    def is_empty(self) -> bool:
        """Whether no trace is accepted (no accepting state is reachable)."""
        if not self.accepting:
            return True
        if self.deferred is not None:  # a translator's: every state is reachable (EdgeSource)
            return False
        seen = {self.initial}
        stack = [self.initial]
        while stack:
            state = stack.pop()
            if state in self.accepting:
                return False
            for target in self.targets(state):
                if target not in seen:
                    seen.add(target)
                    stack.append(target)
        return True
