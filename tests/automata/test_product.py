"""Products paired from edges (``smc.automata.product``) against products by progression."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from smc.automata.bdd import Alphabet
from smc.automata.minimize import canonical, refine, to_dfa
from smc.automata.product import product
from smc.automata.progression import Progression, explore
from smc.automata.translate import DEFAULT_MAX_STATES, _Compiler
from smc.logic.transform import nnf, simplify

from .strategies import PROPS, formulas


@settings(max_examples=150, deadline=None)
@given(formulas(PROPS[:3], max_leaves=7), formulas(PROPS[:3], max_leaves=7), st.booleans())
def test_paired_edges_give_the_product_progression_gives(f, g, conjunction):
    # Both constructions over the same two minimal automata, in one manager:
    # after minimisation and numbering, the same automaton, labels included.
    progression = Progression(Alphabet(PROPS[:3]))
    compiler = _Compiler(progression, DEFAULT_MAX_STATES)
    left, right = compiler.machine(nnf(simplify(f))), compiler.machine(nnf(simplify(g)))
    paired = canonical(refine(product(left, right, conjunction, DEFAULT_MAX_STATES)))
    a, b = progression.embed(left), progression.embed(right)
    initial = ~progression.end & (a & b if conjunction else a | b)
    progressed = canonical(refine(explore(progression, initial, DEFAULT_MAX_STATES, merge=False)))
    assert to_dfa(paired, None) == to_dfa(progressed, None)
