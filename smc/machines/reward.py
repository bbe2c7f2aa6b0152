"""Reward machines (docs/THEORY.md §3): a task's DFA with rewards and terminal states.

The reward machine of a task stops at the *first* step where the trace
satisfies the task: accepting states become terminal, so the machine is built
from the DFA with accepting states made absorbing and is then minimised again
(with rewards as outputs). States only reachable through an accepting state
disappear, and all accepting states become one.

In *repeat* mode (the paper's Moving Targets) the task starts over once
achieved: a transition that would enter an accepting state pays 1 and goes
back to the initial state, so the only terminal state left is the rejecting
sink, if any.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

from smc.automata.bdd import Alphabet, Function, Spelling
from smc.automata.dfa import DFA
from smc.automata.minimize import Move, SymbolicMachine, canonical, from_dfa, refine
from smc.automata.translate import first_step_warning
from smc.errors import SmcError, UnachievableTaskError
from smc.logic.boolexpr import BoolExpr, evaluate
from smc.logic.formula import Formula

__all__ = ["RMEdge", "RewardMachine", "check_start", "reward_machine"]


class RMEdge:
    """A transition ``source -> target`` on the letters satisfying ``label``, paying ``reward``.

    Immutable; equal when the four attributes are. An edge of a machine
    :func:`reward_machine` built keeps its letters as a BDD
    (:attr:`letters`) and makes its label when it is first read: a
    translated task can have tens of thousands of edges, which a file
    writes from the BDDs (:meth:`label_text`) and planning reads only to
    find the few it names.

    Attributes:
        source: the state it leaves.
        target: the state it enters.
        label: the letters it is taken on.
        reward: what it pays.
    """

    __slots__ = ("source", "target", "reward", "_label", "_letters")

    source: int
    target: int
    reward: float
    _label: BoolExpr | None
    _letters: tuple[Alphabet, Function] | None

    def __init__(self, source: int, target: int, label: BoolExpr, reward: float) -> None:
        for name, value in (("source", source), ("target", target), ("reward", reward), ("_label", label),
                            ("_letters", None)):
            object.__setattr__(self, name, value)

    @classmethod
    def guarded(cls, source: int, target: int, guard: Function, reward: float, alphabet: Alphabet) -> RMEdge:
        """The edge taken on the letters of ``guard`` (a BDD of ``alphabet``), labelled by its ISOP when read."""
        edge = cls.__new__(cls)
        put = object.__setattr__  # a machine's every edge is made here: no loop per attribute
        put(edge, "source", source)
        put(edge, "target", target)
        put(edge, "reward", reward)
        put(edge, "_label", None)
        put(edge, "_letters", (alphabet, guard))
        return edge

    @property
    def label(self) -> BoolExpr:
        label = self._label
        if label is None:
            assert self._letters is not None
            alphabet, guard = self._letters
            label = alphabet.to_expr(guard)
            object.__setattr__(self, "_label", label)
        return label

    @property
    def letters(self) -> tuple[Alphabet, Function] | None:
        """The BDD of the letters taking this edge and the alphabet it is over, where kept (``None``: only the label)."""
        return self._letters

    def label_text(self, spelling: Spelling) -> str:
        """``spelling.write(self.label)``, written from the BDD where the label is not made yet."""
        if self._label is None and self._letters is not None:
            alphabet, guard = self._letters
            return alphabet.expr_text(guard, spelling)
        return spelling.write(self.label)

    def _key(self) -> tuple[int, int, BoolExpr, float]:
        return (self.source, self.target, self.label, self.reward)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, RMEdge):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def __repr__(self) -> str:
        return f"RMEdge(source={self.source!r}, target={self.target!r}, label={self.label!r}, reward={self.reward!r})"

    def __reduce__(self) -> tuple[type[RMEdge], tuple[int, int, BoolExpr, float]]:
        return RMEdge, self._key()  # BDDs do not pickle: a copy carries the label

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"a reward-machine edge is immutable (cannot set {name})")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"a reward-machine edge is immutable (cannot delete {name})")


@dataclass(frozen=True)
class RewardMachine:
    """A complete reward machine over the letters ``2**propositions``.

    Every state, terminal ones included, has edges whose labels partition the
    letters, so :meth:`step` is defined everywhere: a letter that matches no
    edge cannot exist (terminal states loop on ``true`` with reward 0).

    Attributes:
        propositions: the alphabet.
        initial: the start state.
        states: the number of states, numbered ``0 .. states - 1``.
        terminal_states: where an episode ends: the accepting states and the
            failure states (the rejecting sink).
        accepting_states: terminal states that mean success (none in repeat
            mode).
        edges: the transitions, sorted by ``(source, target, reward)``.
        formula: the task the machine was compiled from, if any.
        repeat: whether the task starts over each time it is achieved.
    """

    propositions: tuple[str, ...]
    initial: int
    states: int
    terminal_states: frozenset[int]
    accepting_states: frozenset[int]
    edges: tuple[RMEdge, ...]
    formula: Formula | None = None
    repeat: bool = False
    _outgoing: tuple[tuple[RMEdge, ...], ...] = field(init=False, repr=False, compare=False)
    _memo: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.states < 1:
            raise ValueError("a reward machine has at least one state")
        if not 0 <= self.initial < self.states:
            raise ValueError(f"initial state {self.initial} is not a state")
        if any(not 0 <= s < self.states for s in self.terminal_states):
            raise ValueError("terminal states must be states")
        if not self.accepting_states <= self.terminal_states:
            raise ValueError("accepting states must be terminal")
        outgoing: list[list[RMEdge]] = [[] for _ in range(self.states)]
        for edge in self.edges:
            if not (0 <= edge.source < self.states and 0 <= edge.target < self.states):
                raise ValueError(f"edge {edge.source} -> {edge.target} leaves the state range")
            if not math.isfinite(edge.reward):
                raise ValueError(f"edge {edge.source} -> {edge.target} has a non-finite reward")
            outgoing[edge.source].append(edge)
        object.__setattr__(self, "_outgoing", tuple(tuple(es) for es in outgoing))
        object.__setattr__(self, "_memo", {})

    def successors(self, state: int) -> tuple[RMEdge, ...]:
        """The edges leaving ``state``."""
        return self._outgoing[state]

    def step(self, state: int, labels: Iterable[str]) -> tuple[int, float]:
        """``(next state, reward)`` on the letter ``labels`` (other names are ignored).

        Memoised on the label set as given, so an agent stepping the same few
        label sets pays one dictionary look-up per step.
        """
        given = labels if isinstance(labels, frozenset) else frozenset(labels)
        result = self._memo.get((state, given))
        if result is None:
            letter = given.intersection(self.propositions)
            for edge in self._outgoing[state]:
                if evaluate(edge.label, letter):
                    result = (edge.target, edge.reward)
                    break
            else:
                raise SmcError(f"reward machine state {state} has no edge for {sorted(letter)}: it is incomplete")
            self._memo[(state, given)] = result
        return result

    @property
    def failure_states(self) -> frozenset[int]:
        """Terminal states that are not accepting: the task has failed there."""
        return self.terminal_states - self.accepting_states


def _rewarded(machine: SymbolicMachine, *, repeat: bool) -> SymbolicMachine:
    """The DFA's machine with rewards: accepting states absorb (or, repeating, send back home)."""
    true = machine.alphabet.true
    moves: list[dict[Move, Function]] = []
    for state, state_moves in enumerate(machine.moves):
        if machine.accepting[state]:
            moves.append({(state, 0.0): true})
            continue
        rewarded: dict[Move, Function] = {}
        for (target, _), guard in state_moves.items():
            if machine.accepting[target]:
                key = (machine.initial, 1.0) if repeat else (target, 1.0)
            else:
                key = (target, 0.0)
            rewarded[key] = rewarded[key] | guard if key in rewarded else guard
        moves.append(rewarded)
    accepting = [False] * machine.states if repeat else list(machine.accepting)
    return SymbolicMachine(machine.alphabet, machine.initial, accepting, moves)
def reward_machine(dfa: DFA, *, repeat: bool = False) -> RewardMachine:
    """The minimal reward machine of a task's DFA.

    Reward 1 on every transition entering an accepting state, 0 elsewhere.
    Terminal states: the accepting state and the rejecting sink; in repeat
    mode only the sink (accepting transitions return to the initial state).

    Example:
        >>> from smc.automata import translate
        >>> from smc.logic import parse_formula
        >>> rm = reward_machine(translate(parse_formula("F (coffee & X F office) & G !decoration")))
        >>> rm.step(rm.step(rm.initial, {"coffee"})[0], {"office"})
        (2, 1.0)
    """
    machine = canonical(refine(_rewarded(from_dfa(dfa), repeat=repeat)))
    alphabet, guarded = machine.alphabet, RMEdge.guarded
    edges = tuple(
        guarded(source, target, guard, reward, alphabet)
        for source, moves in enumerate(machine.moves)
        for (target, reward), guard in sorted(moves.items(), key=lambda item: item[0])
    )
    accepting = frozenset(s for s, a in enumerate(machine.accepting) if a)
    sinks = frozenset(s for s in range(machine.states) if machine.is_sink(s))
    return RewardMachine(
        propositions=dfa.propositions,
        initial=machine.initial,
        states=machine.states,
        terminal_states=accepting | sinks,
        accepting_states=accepting,
        edges=edges,
        formula=dfa.formula,
        repeat=repeat,
    )


def check_start(machine: RewardMachine, *, file: str | None = None) -> tuple[str, ...]:
    """Refuse a machine that has failed before its first step; warn about one decided at or by it.

    A machine read from a file may start in a terminal state (``"initial": 2``
    in a skill-machine file, an rm-txt file listing its initial state as
    terminal): every episode would end before any step, with nothing learned
    from it.

    Raises:
        UnachievableTaskError: the initial state is a failure state.
    """
    start = machine.initial
    if start in machine.accepting_states:
        return (f"the initial state {start} is accepting: the task is achieved before any step, "
                "and every episode succeeds in 0 steps",)
    if start in machine.terminal_states:
        raise UnachievableTaskError(
            f"the initial state {start} is a failure state: every episode fails before any step", file=file
        )
    if machine.repeat:
        return ()
    ends = [
        (e.target in machine.accepting_states, e.target in machine.terminal_states - machine.accepting_states)
        for e in machine.edges
        if e.source == start
    ]
    warning = first_step_warning(ends)
    return () if warning is None else (warning,)
