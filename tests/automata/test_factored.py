"""Factored products over disjoint propositions (``smc.automata.factored``) against explicit products."""

from __future__ import annotations

import importlib

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from smc.automata.bdd import Alphabet
from smc.automata.dfa import DFA
from smc.automata.factored import FactoredEdges, FactoredProduct, _Group, _same_edges, factored
from smc.automata.minimize import canonical as canonically
from smc.automata.minimize import minimize, to_dfa
from smc.automata.progression import Progression
from smc.automata.translate import DEFAULT_MAX_STATES, _Compiler, translate
from smc.errors import LimitError
from smc.logic import formula as fm
from smc.logic.parser import parse_formula
from smc.logic.semantics import holds
from smc.logic.transform import nnf, simplify

from .strategies import formulas, letters, traces

translation = importlib.import_module("smc.automata.translate")  # the module, not the function it exports

#: Two propositions per group, none shared between groups.
GROUPS = [(f"a{i}", f"b{i}") for i in range(4)]


def grouped(count: int) -> st.SearchStrategy[list[fm.Formula]]:
    """One random formula per group, each over that group's own propositions (nested junctions included)."""
    return st.tuples(*(formulas(GROUPS[i], max_leaves=6) for i in range(count))).map(list)


@settings(max_examples=120, deadline=None)
@given(st.integers(2, 4).flatmap(grouped), st.booleans())
def test_factored_products_are_the_minimal_explicit_products(parts, conjunction):
    # The explicit product of the groups' minimal automata, minimised by the
    # existing fold, is the reference: the factored product must count its
    # states exactly, without building an edge. Numbered breadth first,
    # looking partial targets met before up instead of extending them
    # (_Numbering), it must be the explicit product numbered canonically,
    # and the edges it counts against the limit must be exactly the
    # explicit product's out-degrees of the states it expanded.
    names = [p for group in GROUPS[: len(parts)] for p in group]
    progression = Progression(Alphabet(names))
    compiler = _Compiler(progression, DEFAULT_MAX_STATES)
    machines = [compiler.machine(nnf(simplify(f))) for f in parts]
    kept = factored(machines, conjunction, DEFAULT_MAX_STATES)
    assume(kept is not None)
    explicit = compiler._fold_runs(conjunction, machines, lambda m: m.states, lambda m: m)
    assert kept.states == explicit.states
    numbered = to_dfa(canonically(explicit), None)
    source = FactoredEdges(kept, DEFAULT_MAX_STATES)
    assert source._edges == _out_degrees(numbered, source._counted)
    assert DFA(numbered.propositions, 0, source.accepting, kept.states, source) == numbered


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 3).flatmap(grouped), st.booleans(), st.lists(traces([p for g in GROUPS[:3] for p in g]), max_size=8))
def test_translations_kept_factored_accept_what_the_formula_says(parts, conjunction, runs):
    # Through translate, with every junction of disjoint components kept
    # factored: the automaton steps through traces before any label is
    # made and accepts exactly those that satisfy the formula (trace
    # semantics, an independent reference); then it equals the translation
    # without factoring, numbering, sink and labels included.
    formula = (fm.And if conjunction else fm.Or)(*parts)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(translation, "FACTORED_EDGES", 0)
        dfa = translate(formula)
        counted = translate(formula, canonical_numbering=False)
    for trace in runs:
        assert dfa.accepts(trace) == holds(formula, trace)
        assert counted.accepts(trace) == holds(formula, trace)
    reference = translate(formula)  # FACTORED_EDGES: far more than these products have
    assert dfa.states == counted.states == reference.states
    assert dfa.rejecting_sink == reference.rejecting_sink
    assert counted.rejecting_sink == (None if reference.rejecting_sink is None else counted.states - 1)
    assert dfa == reference
    assert minimize(counted) == reference  # the same automaton, numbered otherwise
    for trace in runs:  # now through the labels
        assert dfa.accepts(trace) == holds(formula, trace)
        assert counted.accepts(trace) == holds(formula, trace)


def test_large_factored_products_run_without_their_edges():
    # G p1 & F p2 & ... & F p13: 4,097 states and 531,444 edges, more than
    # the 100 per allowed state that 4,097 allow. Its states are counted and
    # numbered, and traces run through it, without those edges; listing
    # them meets the limit any exploration meets.
    names = [f"p{i}" for i in range(1, 14)]
    formula = parse_formula(" & ".join(["G p1"] + [f"F {p}" for p in names[1:]]))
    every = [{"p1", p} for p in names[1:]]
    for canonical in (True, False):
        dfa = translate(formula, max_states=4_097, canonical_numbering=canonical)
        assert dfa.states == 4_097
        assert dfa.rejecting_sink == 4_096
        for trace in (every, every[:-1], every[::-1], [set(names)], [{"p1"}, set(names[1:])], every + [set(names[1:])]):
            assert dfa.accepts(trace) == holds(formula, trace)
        if canonical:  # the limit is counted alike however the states are numbered; listing costs 15 s each
            with pytest.raises(LimitError, match="more than 409700 edges"):
                _ = dfa.edges
    with pytest.raises(LimitError, match="more than 4096 states"):
        translate(formula, max_states=4_096)


@pytest.mark.parametrize("text", [
    # chains over disjoint propositions: the breadth-first numbering expands most states, and
    # meets the same partial targets again and again once their classes are numbered
    "F (a1 & X F (a2 & X F a3)) & F (b1 & X F (b2 & X F b3)) & F (c1 & X F (c2 & X F c3))",
    "(a1 U (a2 U a3)) | X X (b1 & X b2) | F (c1 & X X c2)",
    "F (a1 & X F (a2 & X F a3)) & F (b1 & X F (b2 & X F b3)) & F (c1 & X F (c2 & X F c3)) & F (d1 & X F d2)",
])
def test_factored_numbering_is_the_explicit_products(text):
    formula = parse_formula(text)
    explicit = translate(formula)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(translation, "FACTORED_EDGES", 0)
        kept = translate(formula)
    assert kept.states == explicit.states > 20
    source = kept.deferred
    assert isinstance(source, FactoredEdges)
    assert source._edges == _out_degrees(explicit, source._counted)  # as the limit counts them
    assert kept == explicit  # numbering, sink and labels


def _out_degrees(dfa: DFA, states: set[int]) -> int:
    """How many edges ``states`` have in ``dfa`` (one per target)."""
    return sum(len({edge.target for edge in dfa.edges if edge.source == state}) for state in states)


@settings(max_examples=80, deadline=None)
@given(formulas(GROUPS[0], max_leaves=8), st.booleans(), st.integers(0, 3), st.integers(1, 3), st.data())
def test_blocks_under_a_length_set_are_moore_equivalence_on_letters(f, conjunction, prefix, period, data):
    # A group's blocks under a length set S (states alike on the words of
    # lengths in S), found from the unary automaton's cycle and one pass
    # per chain layer, against Moore refinement of the group times the
    # unary automaton of S, letter by letter (no BDD, no Hopcroft).
    names = list(GROUPS[0])
    compiler = _Compiler(Progression(Alphabet(names)), DEFAULT_MAX_STATES)
    machine = compiler.machine(nnf(simplify(f)))
    group = _Group(machine, conjunction)
    kept = FactoredProduct([group], conjunction, [group.sequences()], prefix, period)
    horizon = prefix + period
    lengths = data.draw(st.integers(0, 2**horizon - 1))
    every = letters(names)

    def bit(n: int) -> bool:
        return bool(lengths >> (n if n < horizon else prefix + (n - prefix) % period) & 1)

    layered = [(q, u) for q in range(machine.states) for u in range(horizon)]
    later = {(q, u): [(group.step(q, a), u + 1 if u + 1 < horizon else prefix) for a in every] for q, u in layered}
    block = {s: (group.accepting[s[0]] and bit(s[1]),) for s in layered}
    while True:
        finer = {s: (block[s], tuple(block[t] for t in later[s])) for s in layered}
        if len(set(finer.values())) == len(set(block.values())):
            break
        block = finer
    assert_same_partition(kept._blocks(group, lengths), [block[q, 0] for q in range(machine.states)])


@settings(max_examples=200, deadline=None)
@given(st.lists(st.dictionaries(st.integers(0, 3), st.integers(0, 3), max_size=3), max_size=12))
def test_states_with_the_same_edges_share_a_block_numbered_by_first_state(rows):
    # Targets and guards drawn from few values, so that many states share
    # their targets and some of those differ in guards: the case the
    # targets-first grouping must still tell apart. The reference numbers
    # each state's whole set of edges in order of first appearance.
    alphabet = Alphabet(["a", "b"])
    a, b = (alphabet.literals[i][0] for i in range(2))
    guards = [alphabet.true, a, b, a & ~b]
    moves = [{(target, 0.0): guards[guard] for target, guard in row.items()} for row in rows]
    first: dict[frozenset[object], int] = {}
    expected = [first.setdefault(frozenset(m.items()), len(first)) for m in moves]
    assert _same_edges(moves) == expected


def assert_same_partition(blocks: list[int], reference: list[object]) -> None:
    """Two labellings of the same states group them alike (whatever the labels)."""
    assert len(set(zip(blocks, reference))) == len(set(blocks)) == len(set(reference))
