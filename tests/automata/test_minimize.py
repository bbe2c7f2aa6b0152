"""Symbolic partition refinement (``smc.automata.minimize.partition``) against Moore refinement letter by letter."""

from __future__ import annotations

import itertools

from hypothesis import given, settings
from hypothesis import strategies as st

from smc.automata.bdd import Alphabet, Function
from smc.automata.minimize import Move, SymbolicMachine, _union, partition

NAMES = ("a", "b", "c")


@st.composite
def tables(draw: st.DrawFn) -> tuple[list[bool], list[list[int]]]:
    """A complete DFA over the 8 letters of three propositions: acceptance and a target per state and letter.

    Few states and many letters, so that a state reaches one block on
    several letters, from one or several targets: the splits whose letters
    partition must join.
    """
    states = draw(st.integers(1, 7))
    accepting = draw(st.lists(st.booleans(), min_size=states, max_size=states))
    rows = draw(st.lists(st.lists(st.integers(0, states - 1), min_size=8, max_size=8), min_size=states, max_size=states))
    return accepting, rows


def symbolic(alphabet: Alphabet, accepting: list[bool], rows: list[list[int]]) -> SymbolicMachine:
    """The table as a :class:`SymbolicMachine`: per state and target, the union of the letters leading there."""
    cubes = []
    for bits in itertools.product((True, False), repeat=len(NAMES)):
        cube = alphabet.true
        for (positive, negative), bit in zip(alphabet.literals, bits, strict=True):
            cube = cube & (positive if bit else negative)
        cubes.append(cube)
    moves: list[dict[Move, Function]] = []
    for row in rows:
        guards: dict[Move, Function] = {}
        for cube, target in zip(cubes, row, strict=True):
            guards[(target, 0.0)] = guards[(target, 0.0)] | cube if (target, 0.0) in guards else cube
        moves.append(guards)
    return SymbolicMachine(alphabet, 0, accepting, moves)


@settings(max_examples=300, deadline=None)
@given(tables())
def test_partition_is_moore_equivalence_over_letters(table):
    # Every state, reachable or not, gets the block of its language:
    # Moore refinement on the explicit table (acceptance, then the blocks
    # of the targets letter by letter until nothing splits) is the reference.
    accepting, rows = table
    block_of, blocks = partition(symbolic(Alphabet(NAMES), accepting, rows), outputs=False)
    block = list(map(int, accepting))
    while True:
        ids: dict[object, int] = {}
        refined = [ids.setdefault((block[s], tuple(block[t] for t in row)), len(ids)) for s, row in enumerate(rows)]
        if len(ids) == len(set(block)):
            break
        block = refined
    assert blocks == len(set(block))
    assert len(set(zip(block_of, block))) == blocks


@settings(max_examples=200, deadline=None)
@given(st.lists(st.integers(0, 255), min_size=1, max_size=17))
def test_union_is_the_disjunction_of_every_guard(codes):
    # Guards drawn as truth tables over three propositions (any function),
    # any count from one up, odd ones included: the balanced join must
    # leave none out and add nothing.
    alphabet = Alphabet(NAMES)
    letters = list(itertools.product((True, False), repeat=len(NAMES)))

    def function(code: int) -> Function:
        f = alphabet.false
        for index, bits in enumerate(letters):
            if code >> index & 1:
                cube = alphabet.true
                for (positive, negative), bit in zip(alphabet.literals, bits, strict=True):
                    cube = cube & (positive if bit else negative)
                f = f | cube
        return f

    expected = alphabet.false
    for code in codes:
        expected = expected | function(code)
    assert _union([function(code) for code in codes]) == expected
