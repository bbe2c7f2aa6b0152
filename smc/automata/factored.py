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
        self._number: dict[int, int] = {}  # a tuple's key (_key) -> state
        self._sink_reached = False
        self._merges: dict[int, tuple[int, list[tuple[int, list[int]]]]] = {}  # see _merging
        sizes = [group.machine.states for group in groups]
        #: A tuple's code is the sum of its states times these (mixed radix, the last group's weight 1).
        self._weights = [math.prod(sizes[i + 1:]) for i in range(len(groups))]
        self._tuples = math.prod(sizes)
        for group, ((final, final_start), (reach, reach_start)) in zip(groups, sequences, strict=True):
            states = group.machine.states
            group.lengths = [_bits(final, final_start, s, self._horizon) for s in range(states)]
            group.reached = [_bits(reach, reach_start, s, self._horizon) for s in range(states)]

    @property
    def states(self) -> int:
        """The states of the minimal automaton (the sink included when some reachable tuple is it)."""
        return len(self._number) + self._sink_reached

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

    def _merging(self, lengths: int) -> tuple[int, list[tuple[int, list[int]]]]:
        """How to key the tuples with ``S = lengths``: an offset for ``S``, and per group that merges states, the code's corrections.

        Under ``S`` each state stands for the least state of its block
        among those that may meet ``S`` (whose own length set contains
        it), so a tuple's key is the code of those states, offset by
        ``S``'s own number times the number of tuples: two keys are equal
        exactly when the tuples have the same ``S`` and the same blocks.
        Most groups merge nothing under most ``S``, and only those that do
        are corrected, state by state (``representative - state``, times
        the group's weight).
        """
        known = self._merges.get(lengths)
        if known is None:
            corrections = []
            for depth, group in enumerate(self._groups):
                blocks = self._blocks(group, lengths)
                least: dict[int, int] = {}
                for state in range(group.machine.states):
                    if (group.lengths[state] & lengths) == lengths:
                        least.setdefault(blocks[state], state)
                weight = self._weights[depth]
                shift = [(least.get(blocks[s], s) - s) * weight for s in range(group.machine.states)]
                if any(shift):
                    corrections.append((depth, shift))
            known = self._merges[lengths] = (len(self._merges) * self._tuples, corrections)
        return known

    def _key(self, code: int, states: Sequence[int], lengths: int) -> int:
        """The state of the minimal automaton a tuple (``code``: its number) with ``S = lengths`` (not empty) is (:meth:`_merging`)."""
        offset, corrections = self._merging(lengths)
        return code + offset + sum(shift[states[depth]] for depth, shift in corrections)

    def _enumerate(self, max_states: int) -> None:
        """Number the reachable tuples' states (:attr:`states`), pruning tuples no length reaches or accepts."""
        # Partial tuples, group by group: (their states, the lengths reaching them all, their S, their code).
        level: list[tuple[tuple[int, ...], int, int, int]] = [((), self._full, self._full, 0)]
        for group, weight in zip(self._groups, self._weights, strict=True):
            after = []
            for states, reached, lengths, code in level:
                for state in range(group.machine.states):
                    now_reached = reached & group.reached[state]
                    if not now_reached:
                        continue
                    now = lengths & group.lengths[state]
                    if not now:
                        self._sink_reached = True
                        continue
                    after.append(((*states, state), now_reached, now, code + state * weight))
                check_size(len(after), 0, max_states)  # tuples, counted before merging as any product's states are
            level = after
        for states, _, lengths, code in level:
            key = self._key(code, states, lengths)
            if key not in self._number:
                self._number[key] = len(self._number)


def factored(groups: Sequence[SymbolicMachine], conjunction: bool, max_states: int) -> FactoredProduct | None:
    """The factored minimal product of ``groups`` (minimal automata over pairwise disjoint propositions, one manager).

    ``None`` where the groups' length sets need more than :data:`HORIZON`
    lengths to be told apart (long preperiods or periods without a small
    common multiple): such products are multiplied explicitly.

    Raises:
        LimitError: the product has more than ``max_states`` reachable tuples (states before minimisation).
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
