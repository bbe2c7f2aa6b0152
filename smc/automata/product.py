"""Products of two minimal automata, built from their edges.

A conjunction or disjunction of two automata (:mod:`smc.automata.translate`
folds conjunctions this way) can be explored by progression, with each
automaton's states embedded as obligations: every product state is then a
BDD whose top part, over the propositions, is read node by node to find the
successors and their letters. Where most pairs of the two automata's edges
meet (operands over different propositions always do), pairing the edges
directly is several times cheaper: one BDD conjunction per pair of edges
instead of a dozen Python-level steps per BDD node, and the same states,
since both identify a product state by its pair of operand states, with
every pair holding an absorbing sink (the rejecting one for ``&``, the
accepting one for ``|``) made one state.
"""

from __future__ import annotations

from smc.automata.bdd import Function
from smc.automata.minimize import Move, SymbolicMachine
from smc.automata.progression import check_size

__all__ = ["dense", "product"]

#: Edge pairs that must meet, per pair tried, for :func:`dense` to choose pairing.
DENSITY = 0.125


def dense(left: SymbolicMachine, right: SymbolicMachine) -> bool:
    """Whether pairing edges pays: enough edges of the two initial states meet (see :data:`DENSITY`)."""
    false = left.alphabet.false
    ours, theirs = left.moves[left.initial].values(), right.moves[right.initial].values()
    pairs = len(ours) * len(theirs)
    if pairs <= 16:
        return True
    meeting = sum(1 for a in ours for b in theirs if (a & b) != false)
    return meeting >= DENSITY * pairs


def product(left: SymbolicMachine, right: SymbolicMachine, conjunction: bool, max_states: int) -> SymbolicMachine:
    """The reachable product of ``left`` and ``right`` accepting where both (``conjunction``) or either accepts.

    The machines share one alphabet, accept no empty trace (their initial
    states are not accepting) and have output 0 on every edge.

    Raises:
        LimitError: more than ``max_states`` states, or too many edges, were met.
    """
    false = left.alphabet.false
    width = right.states
    absorbed = -1  # every pair holding an absorbing state; pair (a, b) is a * width + b
    absorbing = [left.is_sink(s) if conjunction else left.is_accepting_sink(s) for s in range(left.states)]
    absorbing_right = [right.is_sink(s) if conjunction else right.is_accepting_sink(s) for s in range(right.states)]
    left_moves = [[(t * width, g, absorbing[t]) for (t, _), g in moves.items()] for moves in left.moves]
    right_moves = [[(t, g, absorbing_right[t]) for (t, _), g in moves.items()] for moves in right.moves]
    start = left.initial * width + right.initial
    if absorbing[left.initial] or absorbing_right[right.initial]:
        start = absorbed
    number: dict[int, int] = {start: 0}
    found = [start]
    moves: list[dict[Move, Function]] = []
    edges = 0
    for pair in found:  # grows while iterating: a breadth-first search
        successors: dict[Move, Function] = {}
        into_absorbed = false
        if pair == absorbed:
            into_absorbed = left.alphabet.true
        else:
            a, b = divmod(pair, width)
            for base, ga, stops in left_moves[a]:
                if stops:  # every pair with this target is absorbed, on ga whatever b reads
                    into_absorbed = into_absorbed | ga
                    continue
                for tb, gb, stops_right in right_moves[b]:
                    guard = ga & gb
                    if guard == false:
                        continue
                    if stops_right:
                        into_absorbed = into_absorbed | guard
                        continue
                    # Distinct (ta, tb) pairs are distinct targets, met once each here.
                    target = number.get(base + tb)
                    if target is None:
                        target = number[base + tb] = len(found)
                        found.append(base + tb)
                        check_size(len(found), edges, max_states)
                    successors[(target, 0.0)] = guard
        if into_absorbed != false:
            target = number.get(absorbed)
            if target is None:
                target = number[absorbed] = len(found)
                found.append(absorbed)
                check_size(len(found), edges, max_states)
            successors[(target, 0.0)] = into_absorbed
        edges += len(successors)
        check_size(len(found), edges, max_states)
        moves.append(successors)
    accepting = []
    for pair in found:
        if pair == absorbed:
            accepting.append(not conjunction)
            continue
        a, b = divmod(pair, width)
        if conjunction:
            accepting.append(left.accepting[a] and right.accepting[b])
        else:
            accepting.append(left.accepting[a] or right.accepting[b])
    return SymbolicMachine(left.alphabet, 0, accepting, moves)
