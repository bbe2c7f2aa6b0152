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
reach sets or ``S`` become empty (:func:`factored`).

What the count leaves out is made when something reads it
(:class:`FactoredEdges`): each state is kept as one tuple of its class,
reading a letter steps each group on it and looks the target's class up,
and a state's successors, with their letters, are found group by group,
partial targets alike so far merged as they are made. By default the
states are numbered as the explicit product's would be, so the automaton
is the one an explicit product gives, labels included; but a run, its accepting
states and its sink need none of its edges, and ``G p1 & F p2 & ... & F
p12`` (2,049 states, 179,196 edges) is counted and numbered in about 20
ms. Building every edge by the translator's pairwise products instead
(the fold) would cost as many BDD operations as the product has edges
before the first step.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from operator import itemgetter

from smc.automata.bdd import Alphabet, Function
from smc.automata.dfa import Edge
from smc.automata.minimize import Move, SymbolicMachine, partition
from smc.automata.progression import check_size
from smc.logic.boolexpr import B_TRUE

__all__ = ["FactoredEdges", "FactoredProduct", "factored"]

#: Length sets are kept as bits of this many lengths at most; groups whose
#: preperiods and periods need more are multiplied explicitly.
HORIZON = 1024


class _Group:
    """One group's automaton with its length sets (bits of the first ``horizon`` lengths) per state."""

    __slots__ = ("machine", "accepting", "_arcs", "_stepped", "lengths", "reached", "restricted")

    def __init__(self, machine: SymbolicMachine, conjunction: bool) -> None:
        self.machine = machine
        # A disjunction is worked out as the conjunction of the complements.
        self.accepting = machine.accepting if conjunction else [not a for a in machine.accepting]
        self._arcs: dict[int, list[tuple[int, Function, int]]] = {}  # see arcs
        self._stepped: dict[tuple[int, frozenset[str]], int] = {}
        self.lengths: list[int] = []  # per state: the bits of N(q)
        self.reached: list[int] = []  # per state: the lengths at which the initial state reaches it
        #: per length set S: each state's block under "accepts the same words of lengths in S"
        self.restricted: dict[int, list[int]] = {}

    def arcs(self, state: int) -> list[tuple[int, Function, int]]:
        """A state's edges as ``(target, guard, the guard's greatest letter as a letter code)``, made on first use.

        The greatest letter of a conjunction of guards over disjoint
        propositions is the ``&`` of theirs: each sets its own
        propositions' bits and leaves every other bit set, as a guard does
        for a proposition it does not depend on. So no group needs to know
        which propositions are its own, and only the states whose
        successors are made pay for their letters: counting needs none
        (SYNTCOMP's case_06_50/01 has a group of 7,129 states and 4.9
        million edges, whose letters and supports were two thirds of its
        count's time).
        """
        arcs = self._arcs.get(state)
        if arcs is None:
            letter_code = self.machine.alphabet.letter_code
            arcs = self._arcs[state] = [(t, g, letter_code(g)) for (t, _), g in self.machine.moves[state].items()]
        return arcs

    def step(self, state: int, letter: frozenset[str]) -> int:
        """The state ``state`` moves to on ``letter`` (remembered per state and letter)."""
        key = (state, letter)
        target = self._stepped.get(key)
        if target is None:
            holds = self.machine.alphabet.holds
            target = next(t for (t, _), guard in self.machine.moves[state].items() if holds(guard, letter))
            self._stepped[key] = target
        return target

    def sequences(self) -> _Sequences:
        """The sets reaching acceptance in ``n`` steps and the sets reached in ``n`` steps, each with its preperiod.

        Sets are bit masks over the group's states; each list ends where it
        starts repeating, at the index given (its period is the rest).
        """
        states = self.machine.states
        targets = [_target_mask(moves, states) for moves in self.machine.moves]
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


def _target_mask(moves: dict[Move, Function], states: int) -> int:
    """The targets of a state's ``moves`` (in a machine of ``states`` states) as the bits of an int.

    Set a byte at a time: or-ing ``1 << target`` into an int of ``states``
    bits makes two such ints per edge, which for case_06_50/01's group of
    7,129 states and 4.9 million edges took twice as long.
    """
    bits = bytearray((states + 7) >> 3)
    for target, _ in moves:
        bits[target >> 3] |= 1 << (target & 7)
    return int.from_bytes(bits, "little")


def _same_edges(moves: list[dict[Move, Function]]) -> list[int]:
    """Per state, a block shared by exactly the states with the same edges (numbered in order of first state).

    States are looked up by the hash of their targets, and only states
    whose targets hash alike have their edges compared. Hashing a guard
    costs several times what hashing a target does, and keeping every
    state's set of edges (or of targets) to look the next ones up in made
    case_06_50/01's group of 4.9 million edges take 2 s, ten times as long.
    """
    blocks: list[int] = []
    by_targets: dict[int, list[int]] = {}  # hash of a target set -> the first state of each block with it
    count = 0
    for state, edges in enumerate(moves):
        block = count
        firsts = by_targets.setdefault(hash(frozenset(edges)), [])
        for first in firsts:
            if moves[first] == edges:
                block = blocks[first]
                break
        else:
            firsts.append(state)
            count += 1
        blocks.append(block)
    return blocks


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


#: A class of tuples, or a tuple partly built: ``S`` so far and the members' stand-ins under it.
_Key = tuple[int, tuple[int, ...]]

#: Per class reached: its greatest letter (as a letter code), its letters (when asked for) and a tuple in it.
_Targets = dict[_Key, tuple[int, Function | None, tuple[int, ...]]]


class _Numbering:
    """What a breadth-first numbering (:meth:`FactoredEdges._number_breadth_first`) knows and remembers.

    The numbering numbers every class a state's successors reach before it
    expands the next state, so from then on those classes are only counted,
    and the same partial targets recur in state after state, at every
    depth. Each partial target extended is remembered, with the states of
    the groups still to come, by the numbers of the classes it ends in: met
    again it is looked up instead of extended (SYNTCOMP's case_08_50/05
    meets 3.5 million partial targets at the last group alone, of some
    49,000 kinds). What an expansion reaches is known only once its new
    classes are numbered, so it is remembered then (:meth:`settle`).
    """

    __slots__ = ("number", "ends", "_members", "_links", "_seen")

    def __init__(self, number: dict[_Key, int]) -> None:
        self.number = number
        #: per partial target, ``S`` and stand-ins, and the states of the groups still to extend it: its classes' numbers
        self.ends: dict[tuple[int, tuple[int, ...], tuple[int, ...]], tuple[int, ...]] = {}
        self._members: tuple[int, ...] = ()
        #: this expansion, per depth: each partial target extended and the partial targets (or classes) it led to
        self._links: list[dict[_Key, list[_Key]]] = []
        self._seen: set[tuple[int, ...]] = set()  # the states still to come, after each depth, of every expansion so far

    def expand(self, members: tuple[int, ...]) -> None:
        """Start the expansion of the tuple ``members``."""
        self._members = members
        self._links = [{} for _ in members]

    def links(self, depth: int) -> dict[_Key, list[_Key]]:
        """Where this expansion's partial targets at ``depth`` led (:meth:`FactoredProduct._step` fills it)."""
        return self._links[depth]

    def suffix(self, depth: int) -> tuple[int, ...]:
        """The states of the groups from ``depth`` on, with which a partial target there is remembered in :attr:`ends`."""
        return self._members[depth:]

    def settle(self) -> int:
        """Remember what this expansion's partial targets end in, deepest first; returns how many classes it reached.

        Only partial targets whose states still to come were met in an
        earlier expansion too are remembered: the others (those of the
        first groups, whose states make the tuple nearly unique) recur
        seldom and end in the most classes, and remembering them took
        case_08_50/05's numbering from 0.1 to 1.3 GB.
        """
        number, ends, members = self.number, self.ends, self._members
        last = len(members) - 1
        below: dict[_Key, frozenset[int]] = {}  # this expansion's partial targets one group deeper
        reached: frozenset[int] = frozenset()
        for depth in range(last, -1, -1):
            suffix, after = members[depth:], members[depth + 1:]
            kept = suffix in self._seen
            here: dict[_Key, frozenset[int]] = {}
            for key, led in self._links[depth].items():
                if depth == last:
                    reached = frozenset([number[target] for target in led])
                else:
                    reached = frozenset().union(*[
                        below[child] if child in below else ends[child[0], child[1], after] for child in led
                    ])
                here[key] = reached
                if kept:
                    ends[key[0], key[1], suffix] = tuple(reached)
            below = here
        self._seen.update(members[depth:] for depth in range(len(members)))
        return len(reached)  # the last one made is the whole tuple's, at depth 0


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

    Its states are counted here (:attr:`states`); :class:`FactoredEdges`
    numbers them and makes their edges.
    """

    def __init__(
        self,
        groups: list[_Group],
        conjunction: bool,
        sequences: list[_Sequences],
        prefix: int,
        period: int,
    ) -> None:
        self.conjunction = conjunction
        self.alphabet = groups[0].machine.alphabet
        self._groups = groups
        self._prefix, self._period = prefix, period
        self._horizon = prefix + period
        self._full = (1 << self._horizon) - 1
        self.classes: list[tuple[_Key, tuple[int, ...]]] = []
        self.sink_reached = False
        self._stand_ins: dict[int, list[list[int]]] = {}  # see _representatives
        for group, ((final, final_start), (reach, reach_start)) in zip(groups, sequences, strict=True):
            states = group.machine.states
            group.lengths = [_bits(final, final_start, s, self._horizon) for s in range(states)]
            group.reached = [_bits(reach, reach_start, s, self._horizon) for s in range(states)]

    @property
    def states(self) -> int:
        """The states of the minimal automaton (the sink included when some reachable tuple is it)."""
        return len(self.classes) + self.sink_reached

    def _blocks(self, group: _Group, lengths: int) -> list[int]:
        """Per state of ``group``, its block under "accepts the same words whose lengths are in ``lengths``".

        That is equivalence in the group's automaton times the unary
        automaton of ``lengths``: a chain of ``start`` layers into a cycle
        of ``period`` (:meth:`_unary`), each layer a copy of the group's
        states. Only the cycle needs refining, and only where its lengths
        are mixed: where every one is in (or none is) its layers are the
        group's own minimal automaton (or accept nothing). Each chain layer,
        from the last up, then takes one pass: a state's block is fixed by
        whether it accepts there and by the letters into each block of the
        next layer. Refining all ``width`` copies at once cost 24 s for a
        group of 4.9 million edges (SYNTCOMP's case_06_50/01, lengths from 1 on).
        """
        blocks = group.restricted.get(lengths)
        if blocks is not None:
            return blocks
        states = group.machine.states
        if lengths == self._full:
            blocks = list(range(states))
        else:
            start, period = self._unary(lengths)
            cycle = [bool(lengths >> u & 1) for u in range(start, start + period)]
            if all(cycle):
                blocks = list(range(states))
            elif not any(cycle):
                blocks = [0] * states
            else:
                accepting = []
                moves: list[dict[Move, Function]] = []
                for state, edges in enumerate(group.machine.moves):
                    for u in range(period):
                        after = (u + 1) % period
                        accepting.append(group.accepting[state] and cycle[u])
                        moves.append({(target * period + after, 0.0): guard for (target, _), guard in edges.items()})
                block_of, _ = partition(SymbolicMachine(self.alphabet, 0, accepting, moves), outputs=False)
                blocks = [block_of[state * period] for state in range(states)]
            for u in reversed(range(start)):
                blocks = self._layer(group, blocks, bool(lengths >> u & 1), identity=blocks == list(range(states)))
        group.restricted[lengths] = blocks
        return blocks

    @staticmethod
    def _layer(group: _Group, after: list[int], counted: bool, *, identity: bool) -> list[int]:
        """The blocks of a chain layer whose length is in the set if ``counted``, the next layer's blocks being ``after``.

        Below a layer of the group's own states (``identity``), states of
        the minimal automaton all differ if the layer accepts; if it does
        not, those with the same edges are alike (:func:`_same_edges`).
        """
        machine = group.machine
        if identity:
            return after if counted else _same_edges(machine.moves)
        number: dict[object, int] = {}
        blocks = []
        for state, moves in enumerate(machine.moves):
            grouped: dict[int, Function] = {}
            for (target, _), guard in moves.items():
                block = after[target]
                previous = grouped.get(block)
                grouped[block] = guard if previous is None else previous | guard
            signature = (counted and group.accepting[state], frozenset(grouped.items()))
            blocks.append(number.setdefault(signature, len(number)))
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

    def _key(self, members: tuple[int, ...]) -> _Key:
        """The class of a whole tuple: its ``S`` and its members' stand-ins under ``S`` (:data:`_EMPTY` if ``S`` is empty)."""
        lengths = self._full
        for group, state in zip(self._groups, members, strict=True):
            lengths &= group.lengths[state]
        if not lengths:
            return _EMPTY
        stand_ins = self._representatives(lengths)
        return lengths, tuple(stand_ins[i][q] for i, q in enumerate(members))

    def _extended(self, lengths: int, stand: tuple[int, ...], depth: int, state: int) -> _Key:
        """The kind of a partial tuple of stand-ins ``stand`` extended by ``state`` of group ``depth``, its ``S`` now ``lengths``.

        Stand-ins under the old ``S`` give the same stand-ins under the
        smaller one as the states they stand in for (:meth:`_representatives`).
        """
        stand_ins = self._representatives(lengths)
        return lengths, (*(stand_ins[i][s] for i, s in enumerate(stand)), stand_ins[depth][state])

    def _accepts(self, members: tuple[int, ...]) -> bool:
        """Whether a tuple's class accepts (``()``: the class of :data:`_EMPTY`, the sink)."""
        if not members:
            return not self.conjunction
        every = all(group.accepting[q] for group, q in zip(self._groups, members, strict=True))
        return every if self.conjunction else not every

    def _rejects_everything(self, key: _Key, members: tuple[int, ...]) -> bool:
        """Whether a tuple's class is the rejecting sink (a disjunction's: every member is its group's)."""
        if self.conjunction:
            return key == _EMPTY
        return bool(members) and all(group.machine.is_sink(q) for group, q in zip(self._groups, members, strict=True))

    def _successors(
        self, members: tuple[int, ...], *, guards: bool, numbering: _Numbering | None = None
    ) -> _Targets:
        """The classes a tuple's letters lead to, each with its greatest letter, its letters if ``guards``, and a tuple in it.

        Built group by group, as :meth:`_enumerate` builds tuples: partial
        targets alike so far (same ``S``, same stand-ins) end alike, so
        their letters are merged as they are made, and a state of
        ``F p1 & ... & F pn`` with ``m`` goals pending meets ``2**m``
        partial targets, not every combination of every group's edges.
        A partial target whose ``S`` is empty is the sink's whatever
        follows; the rest of its tuple is left out (``()``).

        With ``numbering`` only the classes not numbered yet are returned:
        numbering needs only those, late in a breadth-first numbering few
        of a state's tens of thousands (the others are counted by
        :meth:`_Numbering.settle`).
        """
        everything = (1 << len(self.alphabet.variables)) - 1
        true = self.alphabet.true if guards else None
        if not members:  # the sink's class
            if numbering is not None and _EMPTY in numbering.number:
                return {}
            return {_EMPTY: (everything, true, ())}
        level: _Targets = {(self._full, ()): (everything, true, ())}
        if numbering is not None:
            numbering.expand(members)
        last = len(members) - 1
        for depth, state in enumerate(members):
            level = self._step(level, depth, state, true, numbering, depth == last)
        return level

    def _step(
        self, level: _Targets, depth: int, state: int, true: Function | None, numbering: _Numbering | None, last: bool
    ) -> _Targets:
        """The partial targets of :meth:`_successors` extended by group ``depth`` in ``state`` (``last``: the last group).

        With ``numbering``, a partial target extended before is left out
        (its classes are all numbered), as are classes numbered already,
        and where each partial target led is recorded for
        :meth:`_Numbering.settle`.
        """
        group = self._groups[depth]
        stand_ins = self._stand_ins
        everything = (1 << len(self.alphabet.variables)) - 1
        after: _Targets = {}
        group_lengths = group.lengths
        if numbering is not None:
            links, ends, suffix = numbering.links(depth), numbering.ends, numbering.suffix(depth)
        number = numbering.number if numbering is not None and last else None
        for (lengths, stand), (letter, guard, rest) in level.items():
            if numbering is not None:
                if (lengths, stand, suffix) in ends:  # extended before: its classes are all numbered
                    continue
                led: list[_Key] = []
                links[lengths, stand] = led
            if not lengths:  # the sink's already: so on every letter of this group
                arcs: list[tuple[int, Function | None, int]] = [(-1, true, everything)]
            else:
                arcs = group.arcs(state)
                known_ins = stand_ins.get(lengths)
                same = (known_ins if known_ins is not None else self._representatives(lengths))[depth]
            for target, group_guard, group_letter in arcs:
                now = lengths & group_lengths[target] if lengths else 0
                if now == lengths and now:  # stand-ins under S are their own stand-ins: only the new one to find
                    key: _Key = (now, (*stand, same[target]))
                elif now:
                    key = self._extended(now, stand, depth, target)
                else:
                    key = _EMPTY
                if numbering is not None:
                    led.append(key)
                    if number is not None and key in number:
                        continue
                conjoined = None if guard is None else guard & group_guard
                known = after.get(key)
                if known is None:
                    after[key] = (letter & group_letter, conjoined, (*rest, target) if now else ())
                else:  # letters of one target: keep the greatest, join the guards, keep the first tuple
                    joined = None if conjoined is None else known[1] | conjoined
                    after[key] = (max(known[0], letter & group_letter), joined, known[2])
        return after

    def _enumerate(self, max_states: int) -> None:
        """Count the states of the reachable tuples (:attr:`states`), group by group.

        A partial tuple is kept as its ``S`` so far and its states' stand-ins
        under it (:meth:`_representatives`), with the lengths at which some
        partial tuple of that kind is reached: partial tuples alike so far
        end alike, so ``G F p1 & ... & G F pn`` (two states) meets two
        partial tuples per group, not ``2**n``. Tuples no length reaches
        are dropped, those with ``S`` empty are the sink. Each kind keeps
        the first partial tuple met (:attr:`classes`), which may be
        reached at none of those lengths itself, but is equivalent to one
        that is: a representative that reads letters as its class does.
        """
        # per partial tuple kind: the lengths some such tuple is reached at, and the first such tuple met
        level: dict[_Key, tuple[int, tuple[int, ...]]] = {(self._full, ()): (self._full, ())}
        for depth, group in enumerate(self._groups):
            after: dict[_Key, tuple[int, tuple[int, ...]]] = {}
            for (lengths, states), (reached, members) in level.items():
                for state in range(group.machine.states):
                    now_reached = reached & group.reached[state]
                    if not now_reached:
                        continue
                    now = lengths & group.lengths[state]
                    if not now:
                        self.sink_reached = True
                        continue
                    key = self._extended(now, states, depth, state)
                    known = after.get(key)
                    after[key] = (now_reached, (*members, state)) if known is None else (known[0] | now_reached, known[1])
                check_size(len(after), 0, max_states)  # tuples, counted before merging as any product's states are
            level = after
        #: The classes other than the sink's, in the order met, each with a tuple in it (of the same language
        #: as a reachable one, if not always reachable itself).
        self.classes = [(key, members) for key, (_, members) in level.items()]
        check_size(self.states, 0, max_states)


_first = itemgetter(0)

#: The class of the tuples whose length set ``S`` is empty: the rejecting sink
#: of a conjunction, the accepting one of a disjunction (of its complement).
_EMPTY: _Key = (0, ())


class FactoredEdges:
    """The states and edges of a :class:`FactoredProduct`, numbered canonically or in the order they were counted.

    A state is kept as one tuple of the groups' states in its class (a
    *representative*: one met on the way, of the class's language) and the class's key
    (its ``S`` and each member's stand-in under it,
    :meth:`FactoredProduct._key`), so reading a letter is one step per
    group and one look-up: an agent runs the automaton of ``G (a -> F b) &
    G (c -> F d) & ...`` with none of its edges made. The states are
    numbered, if ``canonical``, as the explicit product's would be:
    breadth-first from the initial state, each state's new successors in
    decreasing order of the greatest letter that reaches them, the
    rejecting sink last. That needs the successors (and their greatest
    letters, as letter codes) of only the states expanded before every
    state has its number, often the initial state alone (``F p1 & ... & F
    pn`` reaches all ``2**n`` in one step), but sometimes hundreds, with
    tens of thousands of edges each (SYNTCOMP's case_08_50/05, 49,152
    states, expands 449 with 31,600 edges each on average: 5.3 s of CPU
    where MONA takes 10.4 s, 42 s while every successor was built; those
    already numbered are only counted, and partial targets met again are
    looked up, :class:`_Numbering`).
    Otherwise they are numbered in the order the count met them (the
    initial state first, the rejecting sink last), with no edge made.
    Every other state's successors, and the labels of any state, are made
    when something reads them
    (:class:`~smc.automata.dfa.EdgeSource`), and count against the same
    edge limit as an exploration's.

    Raises:
        LimitError: more than :data:`EDGES_PER_STATE` edges per allowed state were made.
    """

    __slots__ = ("product", "accepting", "sink", "_representatives", "_number", "_counted", "_max_states", "_edges")

    def __init__(self, product: FactoredProduct, max_states: int, *, canonical: bool = True) -> None:
        self.product = product
        self._max_states, self._edges = max_states, 0
        initial = tuple(group.machine.initial for group in product._groups)
        first = product._key(initial)
        self._number: dict[_Key, int] = {first: 0}
        self._representatives: list[tuple[int, ...]] = [initial]
        self._counted: set[int] = set()  # the states whose edges count against the limit already
        #: The rejecting sink's number: the last, as the explicit product's (``None``: it has none).
        self.sink: int | None = None
        if canonical:
            self._number_breadth_first()
        else:
            self._number_as_counted(first)
        assert len(self._representatives) + (self.sink is not None) == product.states, "the factored count is wrong"
        self.accepting = frozenset(
            number for number, members in enumerate(self._representatives) if product._accepts(members)
        )

    def _number_breadth_first(self) -> None:
        """Number the states as :func:`~smc.automata.minimize.canonical` would, expanding states until all have numbers."""
        product = self.product
        states = product.states
        expanded = 0
        numbering = _Numbering(self._number)
        while len(self._number) < states:  # breadth first; the last states expanded may give nothing new
            members = self._representatives[expanded]
            fresh = product._successors(members, guards=False, numbering=numbering)
            ordered = sorted(((letter, target, rest) for target, (letter, _, rest) in fresh.items()), reverse=True)
            for _, target, rest in ordered:  # the greatest letters differ: targets never compared
                if product._rejects_everything(target, rest):
                    self.sink = self._number[target] = states - 1
                else:
                    self._number[target] = len(self._representatives)
                    self._representatives.append(rest)
            self._made(expanded, numbering.settle() if members else 1)  # the sink: one edge
            expanded += 1

    def _number_as_counted(self, first: _Key) -> None:
        """Number the states in the order the count met them: the initial one first, the rejecting sink last."""
        product = self.product
        rejecting: _Key | None = None
        for key, members in product.classes:
            if key == first:
                continue
            if product._rejects_everything(key, members):  # a disjunction's rejecting sink
                rejecting = key
                continue
            self._number[key] = len(self._representatives)
            self._representatives.append(members)
        if product.sink_reached:
            if product.conjunction:
                rejecting = _EMPTY
            else:  # the accepting sink
                self._number[_EMPTY] = len(self._representatives)
                self._representatives.append(())
        if rejecting is not None and rejecting != first:
            self.sink = self._number[rejecting] = product.states - 1

    def _made(self, state: int, count: int) -> None:
        """Count the ``count`` edges of ``state`` against the limit, the first time they are made."""
        if state not in self._counted:
            self._counted.add(state)
            self._edges += count
            check_size(0, self._edges, self._max_states)

    @property
    def alphabet(self) -> Alphabet:
        return self.product.alphabet

    def guards_from(self, state: int) -> tuple[tuple[int, Function], ...]:
        if state == self.sink:
            return ((state, self.product.alphabet.true),)
        successors = self.product._successors(self._representatives[state], guards=True)
        self._made(state, len(successors))
        number = self._number
        return tuple(sorted(((number[target], guard) for target, (_, guard, _) in successors.items()), key=_first))

    def edges_from(self, state: int) -> tuple[Edge, ...]:
        if state == self.sink:
            return (Edge(state, state, B_TRUE),)
        to_label = self.product.alphabet.to_label
        return tuple(Edge(state, target, to_label(guard)) for target, guard in self.guards_from(state))

    def targets_from(self, state: int) -> tuple[int, ...]:
        if state == self.sink:
            return (state,)
        successors = self.product._successors(self._representatives[state], guards=False)
        self._made(state, len(successors))
        return tuple(sorted(self._number[target] for target in successors))

    def target_on(self, state: int, letter: frozenset[str]) -> int:
        members = self._representatives[state] if state != self.sink else ()
        if not members:  # a sink: the rejecting one, or a disjunction's accepting one
            return state
        groups = self.product._groups
        return self._number[self.product._key(tuple(g.step(q, letter) for g, q in zip(groups, members, strict=True)))]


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
    product = FactoredProduct(kept, conjunction, sequences, prefix, period)
    product._enumerate(max_states)
    return product
