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
reach sets or ``S`` become empty; its edges are only built when something
reads them (:meth:`FactoredProduct.machine`), under the same limits as any
other product.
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

    __slots__ = ("machine", "accepting", "successors", "lengths", "reached", "restricted", "live", "dying")

    def __init__(self, machine: SymbolicMachine, conjunction: bool) -> None:
        self.machine = machine
        # A disjunction is worked out as the conjunction of the complements.
        self.accepting = machine.accepting if conjunction else [not a for a in machine.accepting]
        self.successors: list[list[tuple[int, Function]]] = [
            [(target, guard) for (target, _), guard in moves.items()] for moves in machine.moves
        ]
        self.live: list[list[tuple[int, Function]]] = []  # per state: the successors with N(target) not empty
        self.dying: list[Function] = []  # per state: the letters into a target with N(target) empty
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

    Its states are counted here (:attr:`states`); :meth:`machine` builds
    the explicit minimal machine (every edge), states numbered breadth
    first, for whoever reads the automaton.
    """

    def __init__(
        self, groups: list[_Group], conjunction: bool, sequences: list[_Sequences], prefix: int, period: int
    ) -> None:
        self.conjunction = conjunction
        self.alphabet = groups[0].machine.alphabet
        self._groups = groups
        self._prefix, self._period = prefix, period
        self._horizon = prefix + period
        self._full = (1 << self._horizon) - 1
        self._number: dict[int, int] = {}  # a tuple's key (_key) -> state
        self._representatives: list[tuple[int, ...]] = []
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
            group.live = [[(t, g) for t, g in moves if group.lengths[t]] for moves in group.successors]
            group.dying = [
                self.alphabet.disjunction(g for t, g in moves if not group.lengths[t]) for moves in group.successors
            ]

    @property
    def states(self) -> int:
        """The states of the minimal automaton (the sink included when some reachable tuple is it)."""
        return len(self._representatives) + self._sink_reached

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
                self._number[key] = len(self._representatives)
                self._representatives.append(states)

    def machine(self, max_states: int) -> SymbolicMachine:
        """The explicit minimal machine, states numbered breadth first from the initial one, the sink last.

        Raises:
            LimitError: more than ``max_states`` states or too many edges.
        """
        alphabet = self.alphabet
        false = alphabet.false
        groups = self._groups
        weights = self._weights
        number, merges = self._number, self._merges
        sizes = [g.machine.states for g in groups]
        initial = tuple(g.machine.initial for g in groups)
        start = self._lengths_of(initial)
        sink = -1
        if not start:
            return SymbolicMachine(alphabet, 0, [not self.conjunction], [{(0, 0.0): alphabet.true}])
        order = [number[self._key(sum(s * w for s, w in zip(initial, weights, strict=True)), initial, start)]]
        renumber = {order[0]: 0}
        moves: list[dict[Move, Function]] = []
        edges = 0
        for state in order:  # grows while iterating: a breadth-first search
            representative = self._representatives[state]
            into: dict[int, Function] = {}  # state -> its letters
            # Letters into the sink: where some group dies on its own, or where S runs out (met below).
            stopped = [alphabet.disjunction(g.dying[s] for g, s in zip(groups, representative, strict=True))]
            # The tuples of targets, group by group: (their letters, their S, their code).
            # Groups with fewer successors first: the lists below then stay short until the last groups.
            level = [(alphabet.true, self._full, 0)]
            for depth in sorted(range(len(groups)), key=lambda d: len(groups[d].live[representative[d]])):
                lengths_of, weight = groups[depth].lengths, weights[depth]
                live = [(letters, lengths_of[target], target * weight) for target, letters in groups[depth].live[representative[depth]]]
                level = [
                    (guard & letters, lengths & ours, code + step)
                    for guard, lengths, code in level
                    for letters, ours, step in live
                ]
                if not all(lengths for _, lengths, _ in level):  # S ran out: into the sink
                    stopped[0] = self.alphabet.disjunction([stopped[0], *(g for g, lengths, _ in level if not lengths)])
                    level = [item for item in level if item[1]]
            for letters, lengths, code in level:
                merging = merges.get(lengths)
                if merging is None:
                    merging = self._merging(lengths)
                key = code + merging[0]
                for depth, shift in merging[1]:
                    key += shift[code // weights[depth] % sizes[depth]]
                found = number[key]
                previous = into.get(found)
                into[found] = letters if previous is None else previous | letters
            successors: dict[Move, Function] = {}
            for found, letters in into.items():
                target = renumber.get(found)
                if target is None:
                    target = renumber[found] = len(order)
                    order.append(found)
                successors[(target, 0.0)] = letters
            if stopped[0] != false:
                successors[(sink, 0.0)] = stopped[0]
            edges += len(successors)
            check_size(self.states, edges, max_states)
            moves.append(successors)
        if self._sink_reached:
            sink = len(order)
            moves = [{((sink if t < 0 else t), o): g for (t, o), g in m.items()} for m in moves]
            moves.append({(sink, 0.0): alphabet.true})
        accepting = [self._accepts(self._representatives[n]) for n in order]
        if self._sink_reached:
            accepting.append(not self.conjunction)
        return SymbolicMachine(alphabet, 0, accepting, moves)

    def _lengths_of(self, states: Sequence[int]) -> int:
        lengths = self._full
        for group, state in zip(self._groups, states, strict=True):
            lengths &= group.lengths[state]
        return lengths

    def _accepts(self, states: Sequence[int]) -> bool:
        """Whether a tuple accepts: length 0 is in ``S`` (every group accepts), read back for a disjunction."""
        every = bool(self._lengths_of(states) & 1)
        return every if self.conjunction else not every


def factored(groups: Sequence[SymbolicMachine], conjunction: bool, max_states: int) -> FactoredProduct | None:
    """The factored minimal product of ``groups`` (minimal automata over pairwise disjoint propositions, one manager).

    ``None`` where the groups' length sets need more than :data:`HORIZON`
    lengths to be told apart (long preperiods or periods without a small
    common multiple): such products are multiplied explicitly.

    Raises:
        LimitError: the product has more than ``max_states`` reachable tuples (states before minimisation).
    """
    # Deepest propositions first: where out-degrees tie, edges' letters are made bottom up, the cheaper way.
    ordered = sorted(groups, key=lambda m: min(g.level for g in m.moves[m.initial].values()), reverse=True)
    kept = [_Group(machine, conjunction) for machine in ordered]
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
    product = FactoredProduct(kept, conjunction, sequences, prefix, period)
    product._enumerate(max_states)
    return product
