"""Minimisation and canonical numbering of symbolic machines.

Both automata and reward machines are minimised here, by one algorithm:
Moore-style partition refinement over *symbolic signatures*. A state's
signature maps each (block of the target, output) pair to the BDD of the
letters that lead there; two states stay together while their signatures are
equal. Signatures are sets of canonical BDDs, so comparing them costs a hash,
and no letter is ever enumerated.

The same module fixes how states are numbered, so that equal languages give
byte-identical files: breadth-first from the initial state, the successors of
a state in decreasing order of the greatest letter that reaches them (see
:meth:`~smc.automata.bdd.Alphabet.greatest_letter`), and the rejecting sink,
if any, last.
"""

from __future__ import annotations

from dataclasses import dataclass

from smc.automata.bdd import Alphabet, Function
from smc.automata.dfa import DFA, Edge
from smc.logic.formula import Formula

__all__ = ["SymbolicMachine", "minimize", "refine", "partition", "canonical", "from_dfa", "to_dfa"]

#: A transition key: ``(target state, output)``; the output is a DFA's ``0.0``
#: or a reward machine's reward.
Move = tuple[int, float]


@dataclass
class SymbolicMachine:
    """The working form shared by the translator, the minimiser and the RM builder.

    Attributes:
        alphabet: the propositions and their BDD manager.
        initial: the start state.
        accepting: per state, whether it accepts; states that differ here are
            never merged.
        moves: per state, ``(target, output) -> guard``; the guards of a state
            are pairwise disjoint and cover every letter.
    """

    alphabet: Alphabet
    initial: int
    accepting: list[bool]
    moves: list[dict[Move, Function]]

    @property
    def states(self) -> int:
        return len(self.accepting)

    def is_sink(self, state: int) -> bool:
        """A non-accepting state that loops on itself on every letter with output 0."""
        return not self.accepting[state] and self._loops(state)

    def is_accepting_sink(self, state: int) -> bool:
        """An accepting state that loops on itself on every letter with output 0."""
        return self.accepting[state] and self._loops(state)

    def _loops(self, state: int) -> bool:
        moves = self.moves[state]
        return len(moves) == 1 and moves.get((state, 0.0)) == self.alphabet.true

    @property
    def live_states(self) -> int:
        """The number of states that are neither sink."""
        return sum(1 for s in range(self.states) if not self._loops(s))


def _quotient(machine: SymbolicMachine, block: list[int], blocks: int) -> SymbolicMachine:
    """The machine whose states are the blocks (representative: first member)."""
    representative: list[int] = [-1] * blocks
    for state, b in enumerate(block):
        if representative[b] < 0:
            representative[b] = state
    moves = [_grouped(machine.moves[s], block) for s in representative]
    accepting = [machine.accepting[s] for s in representative]
    return SymbolicMachine(machine.alphabet, block[machine.initial], accepting, moves)


def _grouped(moves: dict[Move, Function], block: list[int]) -> dict[Move, Function]:
    """``moves`` with targets replaced by their blocks, guards to the same block joined."""
    grouped: dict[Move, Function] = {}
    for (target, output), guard in moves.items():
        key = (block[target], output)
        previous = grouped.get(key)
        grouped[key] = guard if previous is None else previous | guard
    return grouped


def _reachable(machine: SymbolicMachine) -> SymbolicMachine:
    seen = [False] * machine.states
    seen[machine.initial] = True
    order = [machine.initial]
    for state in order:
        for target, _ in machine.moves[state]:
            if not seen[target]:
                seen[target] = True
                order.append(target)
    if len(order) == machine.states:
        return machine
    order.sort()
    renumber = {old: new for new, old in enumerate(order)}
    moves = [{(renumber[t], o): g for (t, o), g in machine.moves[s].items()} for s in order]
    return SymbolicMachine(machine.alphabet, renumber[machine.initial], [machine.accepting[s] for s in order], moves)


def refine(machine: SymbolicMachine, *, explored: bool = False) -> SymbolicMachine:
    """The minimal machine equivalent to ``machine``: unreachable states dropped, equivalent ones merged.

    ``explored`` says that every state is reachable already and every
    output 0, as in what the translator's explorations and products build,
    which spares two passes over every edge.

    Two states are equivalent when they agree on acceptance and, for every
    letter, move with the same output to equivalent states. This is
    Hopcroft's algorithm with all letters at once: states start grouped by
    acceptance and by the letters leading to each output; splitting by a
    block ``B`` groups the states of every block by the *set* of letters
    (a BDD) that take them into ``B``. A block split in two needs only its
    smaller half as a further splitter, so every edge is looked at
    ``O(log n)`` times, and the work stops as soon as every state is alone
    in its block (progression usually builds states that are already
    distinct, as in ``F p1 & ... & F pn``).
    """
    if not explored:
        machine = _reachable(machine)
    block_of, blocks = partition(machine, outputs=not explored)
    if blocks == machine.states:  # nothing to merge
        return machine
    return _quotient(machine, block_of, blocks)


def partition(machine: SymbolicMachine, *, outputs: bool = True) -> tuple[list[int], int]:
    """Each state's block of equivalent states, and the number of blocks (the states of :func:`refine`).

    Unlike :func:`refine` this keeps unreachable states (each gets its
    block): :mod:`smc.automata.factored` asks which states of one machine
    are equivalent, whichever of them a product reaches. ``outputs=False``
    says every output is 0.
    """
    states = machine.states
    block_of, members = _initial_partition(machine, outputs=outputs)
    if len(members) == states:
        return block_of, states
    # Per target, its edges' sources and guards side by side: a pair per edge cost twice the time to build and free
    # (case_06_50/01 has a component of 4.9 million edges).
    sources: list[list[int]] = [[] for _ in range(states)]
    guards: list[list[Function]] = [[] for _ in range(states)]
    for source, moves in enumerate(machine.moves):
        for (target, _), guard in moves.items():
            sources[target].append(source)
            guards[target].append(guard)
    largest = max(range(len(members)), key=lambda b: len(members[b]))
    waiting = [b for b in range(len(members)) if b != largest]
    queued = set(waiting)
    # A state alone in its block has nothing left to split from: late in
    # the refinement that is most of them, and their guards are skipped.
    alone = [len(members[b]) == 1 for b in block_of]
    while waiting and len(members) < states:
        splitter = waiting.pop()
        queued.discard(splitter)
        # Per source, the letters into the splitter: its one guard there, or (in ``more``) every one of them.
        into: dict[int, Function] = {}
        more: dict[int, list[Function]] = {}
        for target in members[splitter]:
            for source, guard in zip(sources[target], guards[target]):
                if alone[source]:
                    continue
                first = into.get(source)
                if first is None:
                    into[source] = guard
                else:
                    pieces = more.get(source)
                    if pieces is None:
                        more[source] = [first, guard]
                    else:
                        pieces.append(guard)
        for source, pieces in more.items():
            into[source] = _union(pieces)
        touched: dict[int, dict[Function, list[int]]] = {}
        for source, letters in into.items():
            block = block_of[source]
            groups = touched.get(block)
            if groups is None:
                touched[block] = {letters: [source]}
            else:
                group = groups.get(letters)
                if group is None:
                    groups[letters] = [source]
                else:
                    group.append(source)
        for block, groups in touched.items():
            parts = list(groups.values())
            untouched = len(members[block]) - sum(len(part) for part in parts)
            if untouched == 0:
                if len(parts) == 1:
                    continue
                parts.remove(max(parts, key=len))  # the largest group keeps the block's number
            sizes = {block: len(members[block]) - sum(len(part) for part in parts)}
            for part in parts:
                new = len(members)
                members.append(set(part))
                members[block].difference_update(part)
                for state in part:
                    block_of[state] = new
                if len(part) == 1:
                    alone[part[0]] = True
                sizes[new] = len(part)
            if sizes[block] == 1:
                (last,) = members[block]
                alone[last] = True
            if block in queued:
                fresh = [b for b in sizes if b != block]
            else:
                biggest = max(sizes, key=lambda b: sizes[b])
                fresh = [b for b in sizes if b != biggest]
            waiting.extend(fresh)
            queued.update(fresh)
    return block_of, len(members)


def _union(guards: list[Function]) -> Function:
    """The disjunction of ``guards`` (at least one), joined in pairs, then pairs of pairs, and so on.

    Joined one after another, each guard meets the growing union of all
    before it; joined as a balanced tree, most disjunctions are of small
    operands. The first split of case_06_50/01's component of 4.9 million
    edges joins about 280 guards per state, and its refinement took a
    fifth less time joined this way.
    """
    while len(guards) > 1:
        paired = [guards[i] | guards[i + 1] for i in range(0, len(guards) - 1, 2)]
        if len(guards) & 1:
            paired.append(guards[-1])
        guards = paired
    return guards[0]


def _initial_partition(machine: SymbolicMachine, *, outputs: bool) -> tuple[list[int], list[set[int]]]:
    """States grouped by acceptance and, if the machine may have (``outputs``) and has several outputs, by the letters giving each."""
    several = outputs and len({output for moves in machine.moves for _, output in moves}) > 1
    number: dict[object, int] = {}
    block_of: list[int] = []
    members: list[set[int]] = []
    for state, moves in enumerate(machine.moves):
        key: object = machine.accepting[state]
        if several:
            by_output: dict[float, Function] = {}
            for (_, output), guard in moves.items():
                previous = by_output.get(output)
                by_output[output] = guard if previous is None else previous | guard
            key = (key, frozenset(by_output.items()))
        block = number.get(key)
        if block is None:
            block = number[key] = len(members)
            members.append(set())
        members[block].add(state)
        block_of.append(block)
    return block_of, members


def canonical(machine: SymbolicMachine) -> SymbolicMachine:
    """``machine`` renumbered canonically (see the module docstring); all states must be reachable."""
    alphabet = machine.alphabet
    states = machine.states
    sinks = [s for s in range(states) if machine.is_sink(s)]
    sink = sinks[0] if len(sinks) == 1 and sinks[0] != machine.initial else None
    number = [-1] * states
    number[machine.initial] = 0
    order = [machine.initial]
    if sink is not None:
        number[sink] = states - 1  # numbered last, and never among the targets to order
    for state in order:  # grows while iterating: a breadth-first search
        if len(order) == states - (sink is not None):
            break  # every state is numbered (often early: an initial state reaching all of them)
        fresh: dict[int, Function] = {}  # only targets still to be numbered need ordering
        for (target, _), guard in machine.moves[state].items():
            if number[target] < 0:
                fresh[target] = fresh[target] | guard if target in fresh else guard
        for target in sorted(fresh, key=lambda t: alphabet.greatest_letter(fresh[t]), reverse=True):
            number[target] = len(order)
            order.append(target)
    if sink is not None:
        order.append(sink)
    if order == list(range(states)):
        return machine
    moves = [{(number[t], o): g for (t, o), g in machine.moves[s].items()} for s in order]
    return SymbolicMachine(alphabet, 0, [machine.accepting[s] for s in order], moves)


class MachineEdges:
    """A machine's edges, labelled on demand (:class:`~smc.automata.dfa.EdgeSource`).

    The labels are those :meth:`Alphabet.to_label` writes, in target order:
    the same a DFA built with every label at once would hold.
    """

    __slots__ = ("machine", "sink")

    def __init__(self, machine: SymbolicMachine) -> None:
        self.machine = machine
        self.sink = next((s for s in range(machine.states) if machine.is_sink(s)), None)

    @property
    def alphabet(self) -> Alphabet:
        return self.machine.alphabet

    def guards_from(self, state: int) -> tuple[tuple[int, Function], ...]:
        return tuple((target, guard) for (target, _), guard in sorted(self.machine.moves[state].items()))

    def edges_from(self, state: int) -> tuple[Edge, ...]:
        to_label = self.machine.alphabet.to_label
        return tuple(Edge(state, target, to_label(guard)) for target, guard in self.guards_from(state))

    def targets_from(self, state: int) -> tuple[int, ...]:
        return tuple(sorted(target for target, _ in self.machine.moves[state]))

    def target_on(self, state: int, letter: frozenset[str]) -> int:
        holds = self.machine.alphabet.holds
        return next(target for (target, _), guard in self.machine.moves[state].items() if holds(guard, letter))


def to_dfa(machine: SymbolicMachine, formula: Formula | None) -> DFA:
    """The :class:`DFA` of a (canonically numbered) machine; labels are written when first read."""
    accepting = frozenset(s for s, a in enumerate(machine.accepting) if a)
    return DFA(machine.alphabet.propositions, machine.initial, accepting, machine.states, MachineEdges(machine), formula)


def from_dfa(dfa: DFA) -> SymbolicMachine:
    """The symbolic form of ``dfa``: its own machine or guards if it has them, else its labels as BDDs in a fresh manager.

    A translated automaton kept factored has no machine, but its guards
    are BDDs already: a reward machine built from it makes no label.
    """
    source = dfa.deferred
    if isinstance(source, MachineEdges):
        return source.machine
    accepting = [s in dfa.accepting for s in range(dfa.states)]
    if source is not None:
        guarded = [{(target, 0.0): guard for target, guard in source.guards_from(s)} for s in range(dfa.states)]
        return SymbolicMachine(source.alphabet, dfa.initial, accepting, guarded)
    alphabet = Alphabet(dfa.propositions)
    moves: list[dict[Move, Function]] = [{} for _ in range(dfa.states)]
    for edge in dfa.edges:
        key = (edge.target, 0.0)
        guard = alphabet.from_expr(edge.label)
        moves[edge.source][key] = moves[edge.source][key] | guard if key in moves[edge.source] else guard
    return SymbolicMachine(alphabet, dfa.initial, accepting, moves)
def minimize(dfa: DFA) -> DFA:
    """The minimal, canonically numbered DFA with the same language as ``dfa``.

    ``dfa`` must be complete and deterministic (as every DFA smc builds or
    loads is). Minimising an automaton :func:`~smc.automata.translate`
    produced returns it unchanged.
    """
    return to_dfa(canonical(refine(from_dfa(dfa))), dfa.formula)
