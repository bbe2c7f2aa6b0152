"""Syntactic implication is sound on finite traces: every proof holds on every short trace."""

from __future__ import annotations

import itertools

from hypothesis import given, settings
from hypothesis import strategies as st

from smc.automata.implication import Implications
from smc.logic import formula as fm
from smc.logic.formula import Formula
from smc.logic.parser import parse_formula
from smc.logic.semantics import holds
from smc.logic.transform import nnf

from .strategies import PROPS, formulas, letters

_ALPHABET = letters(PROPS[:2])
#: Every non-empty trace over two propositions up to length 4 (a suffix of a trace is a trace).
_TRACES = [list(t) for length in range(1, 5) for t in itertools.product(_ALPHABET, repeat=length)]


def _implies_everywhere(f: Formula, g: Formula) -> bool:
    return all(holds(g, trace) for trace in _TRACES if holds(f, trace))


def _weaker(f: Formula, h: Formula) -> st.SearchStrategy[Formula]:
    """Formulas that contain ``f`` where a proof is likely (``f | h``, ``F f``, ``h U f``, ...)."""
    return st.sampled_from([
        fm.Or(f, h), fm.Eventually(f), fm.Until(h, f), fm.WeakUntil(f, h), fm.WeakUntil(h, f),
        fm.Release(h, f), fm.StrongRelease(f, f), fm.Until(f, h), fm.Eventually(fm.Or(f, h)),
    ])


def _stronger(f: Formula, h: Formula) -> st.SearchStrategy[Formula]:
    return st.sampled_from([
        fm.And(f, h), fm.Always(f), fm.Release(h, f), fm.StrongRelease(h, f), fm.Always(fm.And(f, h)),
        fm.Until(f, f), fm.Next(f),
    ])


@st.composite
def _pairs(draw):
    f = nnf(draw(formulas(PROPS[:2], max_leaves=5)))
    h = nnf(draw(formulas(PROPS[:2], max_leaves=3)))
    kind = draw(st.sampled_from(["weaker", "stronger", "both", "random"]))
    if kind == "weaker":
        return f, nnf(draw(_weaker(f, h)))
    if kind == "stronger":
        return nnf(draw(_stronger(f, h))), f
    if kind == "both":
        return nnf(draw(_stronger(f, h))), nnf(draw(_weaker(f, h)))
    return f, h


@settings(max_examples=400, deadline=None)
@given(_pairs())
def test_every_implication_proved_holds_on_every_short_trace(pair):
    f, g = pair
    if Implications().implies(f, g):
        assert _implies_everywhere(f, g), (str(f), str(g))


@settings(max_examples=300, deadline=None)
@given(formulas(PROPS[:2], max_leaves=6))
def test_unsatisfiable_and_needs_next_are_sound(f):
    f = nnf(f)
    proofs = Implications()
    if proofs.unsatisfiable(f):
        assert not any(holds(f, trace) for trace in _TRACES), str(f)
    if proofs.needs_next(f):
        assert not any(holds(f, [letter]) for letter in _ALPHABET), str(f)


def test_the_rules_the_translator_relies_on():
    proofs = Implications()
    proved = [
        ("p U q", "a U (p U q)"),  # right-nested until chains
        ("a R (p R q)", "p R q"),  # right-nested release chains
        ("G F a", "F a"),
        ("G (a U b)", "a U b"),
        ("F (a & b)", "F a"),
        ("a M b", "a R b"),
        ("X a", "WX a"),
    ]
    for f, g in proved:
        assert proofs.implies(nnf(parse_formula(f)), nnf(parse_formula(g))), (f, g)
    assert not proofs.implies(nnf(parse_formula("G a")), nnf(parse_formula("X G a")))  # fails at the last step
    assert proofs.unsatisfiable(nnf(parse_formula("G X a")))
    assert proofs.unsatisfiable(nnf(parse_formula("G F X a")))
    assert not proofs.unsatisfiable(nnf(parse_formula("G WX a")))
