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
    absorbing = [left.is_sink(s) if conjunction else left.is_accepting_sink(s) for s in range(left.states)]
    absorbing_right = [right.is_sink(s) if conjunction else right.is_accepting_sink(s) for s in range(right.states)]
    left_moves = [[(target, guard) for (target, _), guard in moves.items()] for moves in left.moves]
    right_moves = [[(target, guard) for (target, _), guard in moves.items()] for moves in right.moves]
    absorbed = (-1, -1)  # every pair holding an absorbing state
    start = (left.initial, right.initial)
    if absorbing[left.initial] or absorbing_right[right.initial]:
        start = absorbed
    number: dict[tuple[int, int], int] = {start: 0}
    found = [start]
    moves: list[dict[Move, Function]] = []
    edges = 0
    for a, b in found:  # grows while iterating: a breadth-first search
        successors: dict[Move, Function] = {}
        if (a, b) == absorbed:
            successors[(number[absorbed], 0.0)] = left.alphabet.true
        else:
            for ta, ga in left_moves[a]:
                for tb, gb in right_moves[b]:
                    guard = ga & gb
                    if guard == false:
                        continue
                    pair = absorbed if absorbing[ta] or absorbing_right[tb] else (ta, tb)
                    target = number.get(pair)
                    if target is None:
                        target = number[pair] = len(found)
                        found.append(pair)
                        check_size(len(found), edges, max_states)
                    key = (target, 0.0)
                    previous = successors.get(key)
                    successors[key] = guard if previous is None else previous | guard
        edges += len(successors)
        check_size(len(found), edges, max_states)
        moves.append(successors)
    accepting = []
    for a, b in found:
        if (a, b) == absorbed:
            accepting.append(not conjunction)
        elif conjunction:
            accepting.append(left.accepting[a] and right.accepting[b])
        else:
            accepting.append(left.accepting[a] or right.accepting[b])
    return SymbolicMachine(left.alphabet, 0, accepting, moves)
