"""Deterministic finite automata over label sets, with symbolic edges.

A :class:`DFA` reads a trace one label set at a time. Its edges carry
:class:`~smc.logic.boolexpr.BoolExpr` labels instead of letters, so a task over
thirty propositions has a handful of edges rather than ``2**30``. The
automata :func:`smc.automata.translate` builds are complete, minimal and
numbered canonically, and their labels are canonical too: an irredundant
sum of products with the literals all its products share written once in
front (``a & !b & (c | d)``, :meth:`smc.automata.bdd.Alphabet.to_label`),
so one language always prints the same automaton. The invariants that make
them usable (one edge per ``(source, target)`` pair, labels of a state
pairwise disjoint and covering every letter) are checked by
:func:`smc.machines.formats.parse_edges` when an automaton comes from a
file.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import NamedTuple

from smc.errors import SmcError
from smc.logic.boolexpr import B_TRUE, BoolExpr, evaluate
from smc.logic.formula import Formula

__all__ = ["Edge", "DFA"]


class Edge(NamedTuple):
    """A transition ``source -> target`` taken on every letter satisfying ``label``.

    A named tuple rather than a frozen dataclass: automata have up to
    hundreds of thousands of edges, and a tuple is built several times
    faster.
    """

    source: int
    target: int
    label: BoolExpr


@dataclass(frozen=True)
class DFA:
    """A complete deterministic automaton over the letters ``2**propositions``.

    Semantics (finite traces, docs/THEORY.md §2): the automaton starts in
    ``initial`` *before* reading anything and accepts a non-empty trace when
    the state reached after its last label set is in ``accepting``. The
    initial state of a translated automaton is never accepting, because the
    empty trace is not a trace.

    Attributes:
        propositions: the alphabet, in the order the task first mentions them.
        initial: the start state.
        accepting: the accepting states.
        states: the number of states, numbered ``0 .. states - 1``.
        edges: the transitions, sorted by ``(source, target)``.
        formula: the task this automaton was compiled from, if any.
    """

    propositions: tuple[str, ...]
    initial: int
    accepting: frozenset[int]
    states: int
    edges: tuple[Edge, ...]
    formula: Formula | None = None
    _outgoing: tuple[tuple[Edge, ...], ...] = field(init=False, repr=False, compare=False)
    _memo: dict = field(init=False, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        if self.states < 1:
            raise ValueError("a DFA has at least one state")
        if not 0 <= self.initial < self.states:
            raise ValueError(f"initial state {self.initial} is not a state")
        if any(not 0 <= s < self.states for s in self.accepting):
            raise ValueError("accepting states must be states")
        outgoing: list[list[Edge]] = [[] for _ in range(self.states)]
        for edge in self.edges:
            if not (0 <= edge.source < self.states and 0 <= edge.target < self.states):
                raise ValueError(f"edge {edge.source} -> {edge.target} leaves the state range")
            outgoing[edge.source].append(edge)
        object.__setattr__(self, "_outgoing", tuple(tuple(es) for es in outgoing))
        object.__setattr__(self, "_memo", {})

    def successors(self, state: int) -> tuple[Edge, ...]:
        """The edges leaving ``state``, in target order."""
        return self._outgoing[state]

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
            for edge in self._outgoing[state]:
                if evaluate(edge.label, letter):
                    target = edge.target
                    break
            else:
                raise SmcError(f"state {state} has no edge for letter {sorted(letter)}: the DFA is incomplete")
            self._memo[key] = target
        return target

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
        for state in range(self.states):
            if state in self.accepting:
                continue
            out = self._outgoing[state]
            if len(out) == 1 and out[0].target == state and out[0].label is B_TRUE:
                return state
        return None

    @property
    def is_empty(self) -> bool:
        """Whether no trace is accepted (no accepting state is reachable)."""
        seen = {self.initial}
        stack = [self.initial]
        while stack:
            state = stack.pop()
            if state in self.accepting:
                return False
            for edge in self._outgoing[state]:
                if edge.target not in seen:
                    seen.add(edge.target)
                    stack.append(edge.target)
        return True
