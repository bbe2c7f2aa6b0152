"""Products built from edges (``smc.automata.product``) against products by progression."""

from __future__ import annotations

from unittest import mock

from hypothesis import given, settings
from hypothesis import strategies as st

from smc.automata import product as product_module
from smc.automata.bdd import Alphabet
from smc.automata.minimize import canonical, refine, to_dfa
from smc.automata.product import product
from smc.automata.progression import Progression, explore
from smc.automata.translate import DEFAULT_MAX_STATES, _Compiler
from smc.logic.transform import nnf, simplify

from .strategies import PROPS, formulas


@settings(max_examples=150, deadline=None)
@given(
    formulas(PROPS[:3], max_leaves=7),
    formulas(PROPS[:3], max_leaves=7),
    st.booleans(),
    st.sampled_from([None, True, False]),
    st.sampled_from([0.0, product_module.MEMO_REPEATS, float("inf")]),
)
def test_edge_products_give_the_product_progression_gives(f, g, conjunction, paired, repeats):
    # Both constructions over the same two minimal automata, in one manager:
    # after minimisation and numbering, the same automaton, labels included,
    # whether every pair of edges is tried (paired), coded transitions are
    # joined (not paired) or the density of the initial states decides; and
    # pairs of guards conjoined once each (repeats 0), every time they meet
    # (infinite) or as the machines' repetition decides.
    progression = Progression(Alphabet(PROPS[:3]))
    compiler = _Compiler(progression, DEFAULT_MAX_STATES)
    left, right = compiler.machine(nnf(simplify(f))), compiler.machine(nnf(simplify(g)))
    with mock.patch.object(product_module, "MEMO_REPEATS", repeats):
        built = canonical(refine(product(left, right, conjunction, DEFAULT_MAX_STATES, paired=paired)))
    a, b = progression.embed(left), progression.embed(right)
    initial = ~progression.end & (a & b if conjunction else a | b)
    progressed = canonical(refine(explore(progression, initial, DEFAULT_MAX_STATES)))
    assert to_dfa(built, None) == to_dfa(progressed, None)


@settings(max_examples=60, deadline=None)
@given(formulas(PROPS[:3], max_leaves=9), formulas(PROPS[1:], max_leaves=9), st.booleans())
def test_joined_products_of_larger_automata_sharing_some_propositions(f, g, conjunction):
    # Operands over a, b, c and b, c, d: the pairs of edges that meet depend
    # on the shared propositions only partly, and a product state's coded
    # transitions need several code bits per side.
    progression = Progression(Alphabet(PROPS))
    compiler = _Compiler(progression, DEFAULT_MAX_STATES)
    left, right = compiler.machine(nnf(simplify(f))), compiler.machine(nnf(simplify(g)))
    built = product(left, right, conjunction, DEFAULT_MAX_STATES, paired=False)
    joined = canonical(refine(built, explored=True))
    paired = canonical(refine(product(left, right, conjunction, DEFAULT_MAX_STATES, paired=True)))
    assert to_dfa(joined, None) == to_dfa(paired, None)
    # A product reaches every state it has, as refine(explored=True) takes on trust.
    assert canonical(refine(built)) == joined
    a, b = progression.embed(left), progression.embed(right)
    initial = ~progression.end & (a & b if conjunction else a | b)
    progressed = canonical(refine(explore(progression, initial, DEFAULT_MAX_STATES)))
    assert to_dfa(joined, None) == to_dfa(progressed, None)
