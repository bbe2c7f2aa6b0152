"""Products of automata over pairwise disjoint propositions, minimised without listing their edges.

``G (a -> F b) & G (c -> F d) & ...`` over propositions that no two
conjuncts share has a minimal automaton whose states are tuples of the
conjuncts' states and whose edges are every combination of theirs: its
edge count is the product of the out-degrees, 10^8 for some published
formulas, where building even one BDD per edge in Python is out of reach.
Here the product stays *factored*: a state is a tuple of the groups'
states, and which tuples are reachable and which are equivalent is
decided from the groups alone.

The theory (conjunction; a disjunction is the conjunction of the
complements, complemented). Letters of different groups are independent,
so a word of length ``n`` over all propositions is one word of length
``n`` per group, read in lockstep, and the language of a tuple is

    L(q1, ..., qk) = union over n of  L_n(q1) x ... x L_n(qk)

where ``L_n(q)`` are the words of length ``n`` that ``q`` accepts. Write
``N(q)`` for the lengths at which ``L_n(q)`` is not empty and ``S(q) =
N(q1) & ... & N(qk)``. A product of sets is empty exactly when a factor is,
and two non-empty products are equal exactly when their factors are, so two
tuples have the same language if and only if ``S(q) = S(q')`` and, for
every group, ``qi`` and ``q'i`` accept the same words of the lengths in
``S`` (ordinary equivalence in the group's automaton times a unary
automaton of ``S``). Tuples with ``S`` empty are the rejecting sink.
Likewise a tuple is reachable exactly when the sets of lengths at which
each ``qi`` is reached from its initial state meet.

Every ``N(q)`` and reach set is ultimately periodic: one sequence of
state sets per group (those reaching an accepting state in exactly ``n``
steps, those reached in exactly ``n`` steps) repeats after a preperiod,
and a length set is kept as the bits of its first ``P + L`` lengths (the
greatest preperiod, the least common multiple of the periods), which
decide intersections and equality. The states of the minimal product are
then counted by enumerating the reachable tuples, pruned as soon as the
reach sets or ``S`` become empty. Its edges are built when something reads
them, by the translator's ordinary pairwise products of the groups'
automata (:attr:`FactoredProduct.parts`). Building them from the tuples
instead (every combination of the groups' edges, merged per state) is
Python per edge where a pairwise product pairs two automata at a time, and
measured slower on most published formulas it was tried on (up to 4.9x;
at best 1.4x faster).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from smc.automata.bdd import Function
from smc.automata.minimize import Move, SymbolicMachine, partition
from smc.automata.progression import check_size

__all__ = ["FactoredProduct", "factored"]

#: Length sets are kept as bits of this many lengths at most; groups whose
#: preperiods and periods need more are multiplied explicitly.
HORIZON = 1024


class _Group:
    """One group's automaton with its length sets (bits of the first ``horizon`` lengths) per state."""

    __slots__ = ("machine", "accepting", "successors", "lengths", "reached", "restricted")

    def __init__(self, machine: SymbolicMachine, conjunction: bool) -> None:
        self.machine = machine
        # A disjunction is worked out as the conjunction of the complements.
        self.accepting = machine.accepting if conjunction else [not a for a in machine.accepting]
        self.successors: list[list[tuple[int, Function]]] = [
            [(target, guard) for (target, _), guard in moves.items()] for moves in machine.moves
        ]
        self.lengths: list[int] = []  # per state: the bits of N(q)
        self.reached: list[int] = []  # per state: the lengths at which the initial state reaches it
        #: per length set S: each state's block under "accepts the same words of lengths in S"
        self.restricted: dict[int, list[int]] = {}

    def sequences(self) -> _Sequences:
        """The sets reaching acceptance in ``n`` steps and the sets reached in ``n`` steps, each with its preperiod.

        Sets are bit masks over the group's states; each list ends where it
        starts repeating, at the index given (its period is the rest).
        """
        states = self.machine.states
        targets = [0] * states
        for state, successors in enumerate(self.successors):
            for target, _ in successors:
                targets[state] |= 1 << target
        final = sum(1 << s for s in range(states) if self.accepting[s])

        def backward(mask: int) -> int:
            return sum(1 << s for s in range(states) if targets[s] & mask)

        def forward(mask: int) -> int:
            image = 0
            for s in range(states):
                if mask >> s & 1:
                    image |= targets[s]
            return image

        return _cycle(final, backward), _cycle(1 << self.machine.initial, forward)


def _cycle(start: int, step: Callable[[int], int]) -> tuple[list[int], int]:
    """``start, step(start), ...`` up to its first repetition, and where the repeating part begins (-1: too long)."""
    seen: dict[int, int] = {}
    sequence: list[int] = []
    mask = start
    while mask not in seen:
        if len(sequence) > HORIZON:
            break
        seen[mask] = len(sequence)
        sequence.append(mask)
        mask = step(mask)
    return sequence, seen.get(mask, -1)


#: A group's two eventually periodic sequences of state sets (see :meth:`_Group.sequences`).
_Sequences = tuple[tuple[list[int], int], tuple[list[int], int]]


def _bits(sequence: list[int], start: int, state: int, horizon: int) -> int:
    """The lengths ``n < horizon`` whose set in the eventually periodic ``sequence`` holds ``state``."""
    period = len(sequence) - start
    bits = 0
    for n in range(horizon):
        index = n if n < len(sequence) else start + (n - start) % period
        if sequence[index] >> state & 1:
            bits |= 1 << n
    return bits


class FactoredProduct:
    """The minimal automaton of a conjunction or disjunction of automata over pairwise disjoint propositions.

    Its states are counted here (:attr:`states`); :attr:`parts` are the
    groups' automata, in the order given, for whoever builds its edges.
    """

    def __init__(
        self,
        parts: Sequence[SymbolicMachine],
        groups: list[_Group],
        conjunction: bool,
        sequences: list[_Sequences],
        prefix: int,
        period: int,
    ) -> None:
        self.parts = list(parts)
        self.conjunction = conjunction
        self.alphabet = groups[0].machine.alphabet
        self._groups = groups
        self._prefix, self._period = prefix, period
        self._horizon = prefix + period
        self._full = (1 << self._horizon) - 1
        self._count = 0  # states other than the sink
        self._sink_reached = False
        self._stand_ins: dict[int, list[list[int]]] = {}  # see _representatives
        for group, ((final, final_start), (reach, reach_start)) in zip(groups, sequences, strict=True):
            states = group.machine.states
            group.lengths = [_bits(final, final_start, s, self._horizon) for s in range(states)]
            group.reached = [_bits(reach, reach_start, s, self._horizon) for s in range(states)]

    @property
    def states(self) -> int:
        """The states of the minimal automaton (the sink included when some reachable tuple is it)."""
        return self._count + self._sink_reached

    def _blocks(self, group: _Group, lengths: int) -> list[int]:
        """Per state of ``group``, its block under "accepts the same words whose lengths are in ``lengths``"."""
        blocks = group.restricted.get(lengths)
        if blocks is not None:
            return blocks
        if lengths == self._full:
            blocks = list(range(group.machine.states))
        else:
            start, period = self._unary(lengths)
            width = start + period
            accepting = []
            moves: list[dict[Move, Function]] = []
            for state, successors in enumerate(group.successors):
                for u in range(width):
                    after = u + 1 if u + 1 < width else start
                    accepting.append(group.accepting[state] and bool(lengths >> u & 1))
                    moves.append({(target * width + after, 0.0): guard for target, guard in successors})
            block_of, _ = partition(SymbolicMachine(self.alphabet, 0, accepting, moves), outputs=False)
            blocks = [block_of[state * width] for state in range(group.machine.states)]
        group.restricted[lengths] = blocks
        return blocks

    def _unary(self, lengths: int) -> tuple[int, int]:
        """The least preperiod and period of a length set (periodic from :attr:`_prefix` with a period dividing :attr:`_period`)."""

        def bit(n: int) -> int:
            return lengths >> n & 1

        period = next(
            c for c in range(1, self._period + 1)
            if self._period % c == 0 and all(bit(n) == bit(n + c) for n in range(self._prefix, self._horizon - c))
        )
        start = self._prefix
        while start > 0 and bit(start - 1) == bit(start - 1 + period):
            start -= 1
        return start, period

    def _representatives(self, lengths: int) -> list[list[int]]:
        """Per group, each state's stand-in under ``S = lengths``: the least state of its block among those that may meet ``S``.

        States that may meet ``S`` are those whose own length set contains
        it (only they occur in tuples with that ``S``). Two tuples with
        the same ``S`` are the same state exactly when their stand-ins are
        equal, and stand-ins under ``S`` stay stand-ins' equals under any
        smaller ``S`` (equal on the words of lengths in ``S``, equal on
        fewer), which is what lets :meth:`_enumerate` merge partial tuples.
        """
        known = self._stand_ins.get(lengths)
        if known is None:
            known = []
            for group in self._groups:
                blocks = self._blocks(group, lengths)
                least: dict[int, int] = {}
                for state in range(group.machine.states):
                    if (group.lengths[state] & lengths) == lengths:
                        least.setdefault(blocks[state], state)
                known.append([least.get(blocks[s], s) for s in range(group.machine.states)])
            self._stand_ins[lengths] = known
        return known

    def _enumerate(self, max_states: int) -> None:
        """Count the states of the reachable tuples (:attr:`states`), group by group.

        A partial tuple is kept as its ``S`` so far and its states' stand-ins
        under it (:meth:`_representatives`), with the lengths at which some
        partial tuple of that kind is reached: partial tuples alike so far
        end alike, so ``G F p1 & ... & G F pn`` (two states) meets two
        partial tuples per group, not ``2**n``. Tuples no length reaches
        are dropped, those with ``S`` empty are the sink.
        """
        level: dict[tuple[int, tuple[int, ...]], int] = {(self._full, ()): self._full}
        for depth, group in enumerate(self._groups):
            after: dict[tuple[int, tuple[int, ...]], int] = {}
            for (lengths, states), reached in level.items():
                for state in range(group.machine.states):
                    now_reached = reached & group.reached[state]
                    if not now_reached:
                        continue
                    now = lengths & group.lengths[state]
                    if not now:
                        self._sink_reached = True
                        continue
                    stand_ins = self._representatives(now)
                    key = (now, (*(stand_ins[i][s] for i, s in enumerate(states)), stand_ins[depth][state]))
                    after[key] = after.get(key, 0) | now_reached
                check_size(len(after), 0, max_states)  # tuples, counted before merging as any product's states are
            level = after
        self._count = len(level)
        check_size(self.states, 0, max_states)


def factored(groups: Sequence[SymbolicMachine], conjunction: bool, max_states: int) -> FactoredProduct | None:
    """The factored minimal product of ``groups`` (minimal automata over pairwise disjoint propositions, one manager).

    ``None`` where the groups' length sets need more than :data:`HORIZON`
    lengths to be told apart (long preperiods or periods without a small
    common multiple): such products are multiplied explicitly.

    Raises:
        LimitError: the product has more than ``max_states`` states, or partial tuples (before merging).
    """
    kept = [_Group(machine, conjunction) for machine in groups]
    sequences = [group.sequences() for group in kept]
    prefix, period = 0, 1
    for pair in sequences:
        for sequence, start in pair:
            if start < 0:
                return None
            prefix = max(prefix, start)
            period = math.lcm(period, len(sequence) - start)
    if prefix + period > HORIZON:
        return None
    product = FactoredProduct(groups, kept, conjunction, sequences, prefix, period)
    product._enumerate(max_states)
    return product
