"""Hypothesis strategies and brute-force oracles shared by the automata and machine tests."""

from __future__ import annotations

import itertools
from collections.abc import Sequence

from hypothesis import strategies as st

from smc.automata import DFA
from smc.automata.bdd import Alphabet
from smc.logic import formula as fm
from smc.logic.formula import Formula

__all__ = ["PROPS", "formulas", "flat_junctions", "traces", "letters", "assert_partitions", "assert_minimal"]

PROPS = ("a", "b", "c", "d")

_UNARY = {"!": fm.Not, "X": fm.Next, "WX": fm.WeakNext, "F": fm.Eventually, "G": fm.Always}
_BINARY = {
    "&": fm.And, "|": fm.Or, "->": fm.Implies, "<->": fm.Equiv, "xor": fm.Xor,
    "U": fm.Until, "R": fm.Release, "W": fm.WeakUntil, "M": fm.StrongRelease,
}


def formulas(props: Sequence[str] = PROPS[:3], max_leaves: int = 10) -> st.SearchStrategy[Formula]:
    """Random formulas over ``props`` using every operator of the language."""
    atoms = st.sampled_from([fm.prop(p) for p in props] + [fm.TRUE, fm.FALSE])

    def extend(children: st.SearchStrategy[Formula]) -> st.SearchStrategy[Formula]:
        unary = st.builds(lambda op, f: _UNARY[op](f), st.sampled_from(sorted(_UNARY)), children)
        binary = st.builds(lambda op, f, g: _BINARY[op](f, g), st.sampled_from(sorted(_BINARY)), children, children)
        return unary | binary

    return st.recursive(atoms, extend, max_leaves=max_leaves)


def flat_junctions(props: Sequence[str] = PROPS[:3], max_operands: int = 6) -> st.SearchStrategy[Formula]:
    """``&``/``|`` of operands that are temporal operators over propositional formulas, maybe negated.

    What the translator explores together, with one operator often repeated
    (``G a & G (b | c) & X a & X X b``), so that its gathering under one
    operator is exercised, nested next operators and propositional bodies
    of several propositions included.
    """
    atoms = st.sampled_from([fm.prop(p) for p in props] + [fm.Not(fm.prop(p)) for p in props])
    propositional = st.recursive(
        atoms, lambda c: st.builds(fm.And, c, c) | st.builds(fm.Or, c, c), max_leaves=3)
    unary = st.builds(lambda op, f: _UNARY[op](f), st.sampled_from(["X", "WX", "F", "G"]), propositional)
    binary = st.builds(lambda op, f, g: _BINARY[op](f, g), st.sampled_from("URWM"), propositional, propositional)
    nexts = st.recursive(
        unary, lambda c: st.builds(lambda op, f: _UNARY[op](f), st.sampled_from(["X", "WX"]), c), max_leaves=3)
    operand = propositional | unary | binary | nexts
    junction = st.builds(
        lambda op, parts: (fm.And if op == "&" else fm.Or)(*parts),
        st.sampled_from("&|"), st.lists(operand, min_size=2, max_size=max_operands))
    return junction | junction.map(fm.Not)


def multiplying_junctions(props: Sequence[str] = PROPS[:3], max_operands: int = 7) -> st.SearchStrategy[Formula]:
    """Conjunctions of 4 or more ``F U M`` operands, or disjunctions of ``G R W`` ones, over propositional bodies.

    The operands the translator folds one by one, in runs of neighbours
    that share propositions explored together; over three propositions
    neighbours often share one, and sometimes do not.
    """
    atoms = st.sampled_from([fm.prop(p) for p in props] + [fm.Not(fm.prop(p)) for p in props])
    propositional = atoms | st.builds(fm.And, atoms, atoms) | st.builds(fm.Or, atoms, atoms)

    def operands(ops: str) -> st.SearchStrategy[list[Formula]]:
        unary = st.builds(lambda f, op=ops[0]: _UNARY[op](f), propositional)
        binary = st.builds(lambda op, f, g: _BINARY[op](f, g), st.sampled_from(ops[1:]), propositional, propositional)
        return st.lists(unary | binary, min_size=4, max_size=max_operands)

    return st.builds(lambda parts: fm.And(*parts), operands("FUM")) | st.builds(
        lambda parts: fm.Or(*parts), operands("GRW"))


def next_junctions(props: Sequence[str] = PROPS[:3]) -> st.SearchStrategy[Formula]:
    """Temporal operators over junctions of next operators on propositional formulas (``F (a & X b & X c)``).

    Two or three of them side by side, often reading the same propositions
    under next operators, so that the translator's gathering of a
    junction's next operators (only those whose propositions no other
    junction reads so) is both taken and refused.
    """
    atoms = st.sampled_from([fm.prop(p) for p in props] + [fm.Not(fm.prop(p)) for p in props])
    propositional = atoms | st.builds(fm.And, atoms, atoms) | st.builds(fm.Or, atoms, atoms)
    nexts = st.builds(lambda op, f: _UNARY[op](f), st.sampled_from(["X", "WX"]), propositional)
    junction = st.builds(
        lambda op, parts: (fm.And if op == "&" else fm.Or)(*parts),
        st.sampled_from("&|"), st.lists(nexts | atoms, min_size=2, max_size=4))
    unary = st.builds(lambda op, f: _UNARY[op](f), st.sampled_from(["F", "G", "X"]), junction)
    binary = st.builds(lambda op, f, g: _BINARY[op](f, g), st.sampled_from("URWM"), propositional, junction)
    return st.builds(
        lambda op, parts: (fm.And if op == "&" else fm.Or)(*parts),
        st.sampled_from("&|"), st.lists(unary | binary | junction, min_size=1, max_size=3))


def traces(props: Sequence[str] = PROPS[:3], max_size: int = 7) -> st.SearchStrategy[list[frozenset[str]]]:
    """Non-empty finite traces over ``props``."""
    return st.lists(st.frozensets(st.sampled_from(list(props))), min_size=1, max_size=max_size)


def letters(props: Sequence[str]) -> list[frozenset[str]]:
    """Every letter (label set) over ``props``."""
    return [frozenset(c) for k in range(len(props) + 1) for c in itertools.combinations(props, k)]


def assert_partitions(dfa_like) -> None:
    """Each state's labels are pairwise disjoint and cover every letter; one edge per key."""
    alphabet = Alphabet(dfa_like.propositions)
    covered = [alphabet.false] * dfa_like.states
    keys = set()
    for edge in dfa_like.edges:
        key = (edge.source, edge.target, getattr(edge, "reward", None))
        assert key not in keys, f"two edges {key}"
        keys.add(key)
        guard = alphabet.from_expr(edge.label)
        assert guard != alphabet.false, f"edge {key} is never taken"
        assert covered[edge.source] & guard == alphabet.false, f"edge {key} overlaps another"
        covered[edge.source] = covered[edge.source] | guard
    assert all(c == alphabet.true for c in covered), "some state is incomplete"


def assert_minimal(dfa: DFA, props: Sequence[str]) -> None:
    """Brute-force Myhill-Nerode: every state reachable, every pair told apart by some word.

    Works on the explicit transition table over all ``2**len(props)`` letters
    (table filling), independently of the symbolic minimiser.
    """
    alphabet = letters(props)
    delta = [[dfa.step(s, letter) for letter in alphabet] for s in range(dfa.states)]
    reached = {dfa.initial}
    frontier = [dfa.initial]
    while frontier:
        state = frontier.pop()
        for target in delta[state]:
            if target not in reached:
                reached.add(target)
                frontier.append(target)
    assert reached == set(range(dfa.states)), "unreachable states"
    states = range(dfa.states)
    apart = {(s, t) for s in states for t in states if (s in dfa.accepting) != (t in dfa.accepting)}
    changed = True
    while changed:
        changed = False
        for s in states:
            for t in states:
                if s == t or (s, t) in apart:
                    continue
                if any((delta[s][i], delta[t][i]) in apart for i in range(len(alphabet))):
                    apart.add((s, t))
                    changed = True
    together = [(s, t) for s in range(dfa.states) for t in range(s + 1, dfa.states) if (s, t) not in apart]
    assert not together, f"equivalent states {together}"
