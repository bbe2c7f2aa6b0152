"""Products of two minimal automata, built from their edges.

A conjunction or disjunction of two automata (:mod:`smc.automata.translate`
folds conjunctions this way) is explored pair by pair: a product state is a
pair of operand states, with every pair holding an absorbing sink (the
rejecting one for ``&``, the accepting one for ``|``) made one state, and
its edge into ``(ta, tb)`` is taken on the letters of both operands' edges,
``ga & gb``. Only finding which pairs of edges meet differs:

- Where most pairs meet (operands over different propositions always do),
  every pair is tried: one BDD conjunction each.
- Elsewhere (operands over mostly the same propositions, where a state's
  hundreds of edges meet a handful of the other's) trying every pair, or
  reading the product's BDD node by node with the letters of each node as
  progression does, costs several microseconds per edge in Python. Instead
  each operand state's transitions become one BDD, its edges' letters
  each joined to the binary code of their target in extra variables below
  the propositions; one conjunction of two such BDDs, done inside CUDD,
  leaves below the proposition levels exactly the pairs of targets whose
  letters meet, each as the cube of their two codes. Those nodes are
  collected without computing any letters on the way, and each edge's
  letters are then ``ga & gb``.

Both give the states progression over the embedded automata gives, in the
same order of discovery rules (breadth first), and the same minimal
automaton once minimised (``tests/automata/test_product.py``).
"""

from __future__ import annotations

from collections.abc import Callable

from smc.automata.bdd import Function, cofactors
from smc.automata.minimize import Move, SymbolicMachine
from smc.automata.progression import check_size

__all__ = ["dense", "product"]

#: Edge pairs that must meet, per pair tried, for :func:`dense` to choose trying every pair.
DENSITY = 0.125

#: How many times, on average, :func:`_paired`'s pairs of guards must be met for it to conjoin each only once
#: (the most pairs of edges it could try over the pairs of distinct guards).
MEMO_REPEATS = 4.0

#: The edges met from a pair of states: ``(ta * width + tb, ga & gb)``, none into an absorbing state.
_Meeting = Callable[[int, int], list[tuple[int, Function]]]


def dense(left: SymbolicMachine, right: SymbolicMachine) -> bool:
    """Whether trying every pair of edges pays: enough edges of the two initial states meet (see :data:`DENSITY`)."""
    false = left.alphabet.false
    ours, theirs = left.moves[left.initial].values(), right.moves[right.initial].values()
    pairs = len(ours) * len(theirs)
    if pairs <= 16:
        return True
    meeting = sum(1 for a in ours for b in theirs if (a & b) != false)
    return meeting >= DENSITY * pairs


def product(
    left: SymbolicMachine, right: SymbolicMachine, conjunction: bool, max_states: int, *, paired: bool | None = None
) -> SymbolicMachine:
    """The reachable product of ``left`` and ``right`` accepting where both (``conjunction``) or either accepts.

    The machines share one alphabet, accept no empty trace (their initial
    states are not accepting) and have output 0 on every edge. ``paired``
    says whether to try every pair of edges or join coded transitions (see
    the module docstring); by default :func:`dense` decides.

    Raises:
        LimitError: more than ``max_states`` states, or too many edges, were met.
    """
    alphabet = left.alphabet
    false = alphabet.false
    width = right.states
    absorbed = -1  # every pair holding an absorbing state; pair (a, b) is a * width + b
    absorbing = [left.is_sink(s) if conjunction else left.is_accepting_sink(s) for s in range(left.states)]
    absorbing_right = [right.is_sink(s) if conjunction else right.is_accepting_sink(s) for s in range(right.states)]
    # A pair is absorbed when either side's target is: on the union of the two sides' letters into one.
    stops = [_into(moves, absorbing, false) for moves in left.moves]
    stops_right = [_into(moves, absorbing_right, false) for moves in right.moves]
    if paired is None:
        paired = dense(left, right)
    meeting = (_paired if paired else _joined)(left, right, absorbing, absorbing_right)
    start = left.initial * width + right.initial
    if absorbing[left.initial] or absorbing_right[right.initial]:
        start = absorbed
    number: dict[int, int] = {start: 0}
    found = [start]
    moves: list[dict[Move, Function]] = []
    edges = 0
    for pair in found:  # grows while iterating: a breadth-first search
        successors: dict[Move, Function] = {}
        if pair == absorbed:
            met = [(absorbed, alphabet.true)]
        else:
            a, b = divmod(pair, width)
            met = meeting(a, b)
            into_absorbed = stops[a] | stops_right[b]
            if into_absorbed != false:
                met.append((absorbed, into_absorbed))
        for key, guard in met:  # distinct (ta, tb) pairs are distinct targets, met once each here
            target = number.get(key)
            if target is None:
                target = number[key] = len(found)
                found.append(key)
                check_size(len(found), edges, max_states)
            successors[(target, 0.0)] = guard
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
    return SymbolicMachine(alphabet, 0, accepting, moves)


def _into(moves: dict[Move, Function], absorbing: list[bool], false: Function) -> Function:
    """The letters on which a state moves into an absorbing state."""
    letters = false
    for (target, _), guard in moves.items():
        if absorbing[target]:
            letters = letters | guard
    return letters


def _paired(
    left: SymbolicMachine, right: SymbolicMachine, absorbing: list[bool], absorbing_right: list[bool]
) -> _Meeting:
    """Edges met by trying every pair of the two states' edges into states that do not absorb.

    Where the two machines repeat their guards over many edges, each distinct
    pair of guards is conjoined once. The machines of a chain of
    conjunctions do: case_06_50/01's product of 1,189 by 7 states tries 5.7
    million pairs of edges, but the left's 204,000 edges carry 21,504
    distinct guards and the right's 28 carry 16, and a look-up costs a third
    of building a conjunction's ``Function``. Where guards hardly repeat
    (``F p1 & ... & F pn``) the look-ups would only add their cost, a tenth.
    """
    false = left.alphabet.false
    width = right.states
    left_edges = [[(t * width, g) for (t, _), g in moves.items() if not absorbing[t]] for moves in left.moves]
    right_edges = [[(t, g) for (t, _), g in moves.items() if not absorbing_right[t]] for moves in right.moves]
    left_guards = list(dict.fromkeys(g for edges in left_edges for _, g in edges))
    right_guards = list(dict.fromkeys(g for edges in right_edges for _, g in edges))
    repeats = sum(map(len, left_edges)) * sum(map(len, right_edges)) / max(1, len(left_guards) * len(right_guards))
    if repeats < MEMO_REPEATS:
        def meeting(a: int, b: int) -> list[tuple[int, Function]]:
            met = []
            theirs = right_edges[b]
            for base, ga in left_edges[a]:
                for tb, gb in theirs:
                    guard = ga & gb
                    if guard != false:
                        met.append((base + tb, guard))
            return met

        return meeting
    # A pair of guards is numbered by the left one's index times ``ids`` plus the right one's.
    ids = len(right_guards)
    left_number = {g: i * ids for i, g in enumerate(left_guards)}
    right_number = {g: i for i, g in enumerate(right_guards)}
    left_moves = [[(base, left_number[g]) for base, g in edges] for edges in left_edges]
    right_moves = [[(t, right_number[g]) for t, g in edges] for edges in right_edges]
    known: dict[int, Function | None] = {}  # a pair's number -> the pair's conjunction, None where false

    def memoised(a: int, b: int) -> list[tuple[int, Function]]:
        met = []
        theirs = right_moves[b]
        for base, row in left_moves[a]:
            for tb, column in theirs:
                pair = row + column
                guard = known.get(pair, false)
                if guard is false:  # ``false`` is never stored (a false conjunction is None): not met yet
                    guard = left_guards[pair // ids] & right_guards[column]
                    guard = known[pair] = None if guard == false else guard
                if guard is not None:
                    met.append((base + tb, guard))
        return met

    return memoised


def _joined(
    left: SymbolicMachine, right: SymbolicMachine, absorbing: list[bool], absorbing_right: list[bool]
) -> _Meeting:
    """Edges met by one conjunction of the two states' coded transitions (see the module docstring)."""
    alphabet = left.alphabet
    false = alphabet.false
    letters = len(alphabet.variables)
    width = right.states
    left_width, right_width = max(1, (left.states - 1).bit_length()), max(1, (right.states - 1).bit_length())
    left_bits = alphabet.code_variables("x", left_width)
    right_bits = alphabet.code_variables("y", right_width)
    # Each code variable's worth in the pair key ta * width + tb.
    worth = {v.var: width << i for i, v in enumerate(left_bits)}
    worth.update({v.var: 1 << i for i, v in enumerate(right_bits)})
    coded = _coded(left, absorbing, "x", left_width)
    coded_right = _coded(right, absorbing_right, "y", right_width)
    guards = [{t: g for (t, _), g in moves.items()} for moves in left.moves]
    guards_right = [{t: g for (t, _), g in moves.items()} for moves in right.moves]
    key_of: dict[Function, int] = {}  # a cube of two codes -> its pair key

    def meeting(a: int, b: int) -> list[tuple[int, Function]]:
        ours, theirs = guards[a], guards_right[b]
        met = []
        for cube in _below(coded[a] & coded_right[b], letters, false):
            key = key_of.get(cube)
            if key is None:
                key = key_of[cube] = _decoded(cube, worth, false)
            ta, tb = divmod(key, width)
            met.append((key, ours[ta] & theirs[tb]))
        return met

    return meeting


def _coded(machine: SymbolicMachine, absorbing: list[bool], prefix: str, width: int) -> list[Function]:
    """Per state, its transitions as one BDD: each edge's letters joined to its target's code (absorbing ones left out)."""
    alphabet = machine.alphabet
    false = alphabet.false
    codes = [alphabet.code(prefix, width, target) for target in range(machine.states)]
    result = []
    for moves in machine.moves:
        coded = false
        for (target, _), guard in moves.items():
            if not absorbing[target]:
                coded = coded | (guard & codes[target])
        result.append(coded)
    return result


def _below(root: Function, letters: int, false: Function) -> list[Function]:
    """The nodes below the proposition levels that ``root`` reaches, ``false`` left out.

    Only nodes are visited, no letters computed: this is the loop that runs
    once per node of every product state's BDD.
    """
    found: list[Function] = []
    seen: set[int] = set()  # nodes by int(): a node hashes through int() anyway; converted once per visit
    stack = [root]
    pop, push, add = stack.pop, stack.append, seen.add
    while stack:
        node = pop()
        key = int(node)
        if key in seen:
            continue
        add(key)
        if node.level >= letters:
            if node != false:
                found.append(node)
            continue
        low, high = node.low, node.high
        if node.negated:
            low, high = ~low, ~high
        push(low)
        push(high)
    return found


def _decoded(cube: Function, worth: dict[str, int], false: Function) -> int:
    """The pair key a cube of two codes stands for (every code variable is in it)."""
    key = 0
    while cube.var is not None:
        low, high = cofactors(cube)
        if low == false:
            key += worth[cube.var]
            cube = high
        else:
            cube = low
    return key
