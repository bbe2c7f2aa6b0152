"""The reference LTLf evaluator, on hand-computed traces and against the expansion laws."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from smc.logic import formula as fm
from smc.logic.parser import parse_formula as parse
from smc.logic.semantics import holds

from .strategies import SETTINGS, formulas, traces

E: frozenset[str] = frozenset()  # a step where nothing is true


def T(*steps: str) -> list[frozenset[str]]:
    """``T("a", "", "a b")``: a trace written one step per argument."""
    return [frozenset(step.split()) for step in steps]


# (formula, trace, position, expected), each worked out by hand.
CASES = [
    # constants and propositions
    ("true", T(""), 0, True),
    ("false", T("a b c"), 0, False),
    ("a", T("a"), 0, True),
    ("a", T(""), 0, False),
    ("a", T("", "a"), 1, True),
    ("a", T("a", ""), 1, False),
    ("a", T("b"), 0, False),
    # Boolean connectives
    ("!a", T(""), 0, True),
    ("!a", T("a"), 0, False),
    ("a & b", T("a b"), 0, True),
    ("a & b", T("a"), 0, False),
    ("a | b", T("b"), 0, True),
    ("a | b", T(""), 0, False),
    ("a -> b", T(""), 0, True),
    ("a -> b", T("b"), 0, True),
    ("a -> b", T("a"), 0, False),
    ("a -> b", T("a b"), 0, True),
    ("a <-> b", T(""), 0, True),
    ("a <-> b", T("a"), 0, False),
    ("a <-> b", T("a b"), 0, True),
    ("a xor b", T("a"), 0, True),
    ("a xor b", T("a b"), 0, False),
    ("a xor b", T(""), 0, False),
    # strong next: needs a next position
    ("X a", T("", "a"), 0, True),
    ("X a", T("a"), 0, False),  # the last position has no successor
    ("X a", T("a", "a"), 1, False),
    ("X a", T("a", ""), 0, False),
    ("X true", T(""), 0, False),  # X true = "this is not the last step"
    ("X true", T("", ""), 0, True),
    ("X true", T("", ""), 1, False),
    # weak next: true at the last position
    ("WX a", T(""), 0, True),
    ("WX a", T("", ""), 0, False),
    ("WX a", T("", "a"), 0, True),
    ("WX false", T(""), 0, True),  # WX false = "this is the last step"
    ("WX false", T("", ""), 0, False),
    ("WX false", T("", ""), 1, True),
    # eventually: the witness must be inside the trace
    ("F a", T("", "", "a"), 0, True),
    ("F a", T("", ""), 0, False),
    ("F a", T("a", ""), 1, False),
    ("F a", T("a"), 0, True),
    # always: up to the end of the trace
    ("G a", T("a"), 0, True),  # a one-step trace
    ("G a", T(""), 0, False),
    ("G a", T("a", "a", ""), 0, False),
    ("G a", T("a", "a"), 0, True),
    ("G a", T("", "a"), 1, True),
    ("G false", T(""), 0, False),
    # G F a and F G a both say "a holds at the last step"
    ("G F a", T("a", ""), 0, False),
    ("G F a", T("", "a"), 0, True),
    ("G F a", T("", "", "a"), 0, True),
    ("F G a", T("a", ""), 0, False),
    ("F G a", T("", "a"), 0, True),
    # strong until: b must occur inside the trace, a before it
    ("a U b", T("a", "a", "b"), 0, True),
    ("a U b", T("a", "a"), 0, False),
    ("a U b", T("b"), 0, True),
    ("a U b", T("", "b"), 0, False),
    ("a U b", T("a", "", "b"), 0, False),
    ("a U b", T("a", "", "b"), 2, True),
    # weak until: a to the end is enough
    ("a W b", T("a", "a"), 0, True),
    ("a W b", T("a", ""), 0, False),
    ("a W b", T("a", "b"), 0, True),
    ("a W b", T("b"), 0, True),
    ("a W b", T(""), 0, False),
    # release (weak): b up to and including the first a, or b to the end
    ("a R b", T("b", "b"), 0, True),
    ("a R b", T("b", "a b"), 0, True),
    ("a R b", T("a b"), 0, True),
    ("a R b", T("b", "a"), 0, False),
    ("a R b", T("a"), 0, False),
    ("a R b", T("b", ""), 0, False),
    ("a R b", T("a b", ""), 0, True),
    # strong release: like R, but a must occur
    ("a M b", T("b", "b"), 0, False),
    ("a M b", T("b", "a b"), 0, True),
    ("a M b", T("a b"), 0, True),
    ("a M b", T("a"), 0, False),
    ("a M b", T("b", "a"), 0, False),
    # the paper's running example
    ("F (coffee & X F office) & G !decoration", T("coffee", "", "office"), 0, True),
    ("F (coffee & X F office) & G !decoration", T("coffee office"), 0, False),  # X needs a later step
    ("F (coffee & X F office) & G !decoration", T("coffee", "office decoration"), 0, False),
    ("F (coffee & X F office) & G !decoration", T("office", "coffee"), 0, False),
    ("F office & (!office U coffee)", T("coffee office"), 0, True),
    ("F office & (!office U coffee)", T("office", "coffee"), 0, False),
]


@pytest.mark.parametrize(("text", "trace", "position", "expected"), CASES)
def test_hand_computed(text: str, trace: list[frozenset[str]], position: int, expected: bool) -> None:
    assert holds(parse(text), trace, position) is expected


def test_every_operator_has_a_hand_computed_case() -> None:
    covered = {node.op for text, *_ in CASES for node in fm.subformulas(parse(text))}
    assert covered >= {"true", "false", "ap", "!", "&", "|", "->", "<->", "xor", "X", "WX", "F", "G", "U", "R", "W", "M"}


def test_trace_letters_may_be_any_iterable_of_names() -> None:
    assert holds(parse("a U b"), [["a"], ("a", "c"), {"b"}])
    assert holds(parse("F b"), [[], iter(["b"])])


def test_empty_trace_is_refused() -> None:
    with pytest.raises(ValueError, match="non-empty"):
        holds(parse("true"), [])


@pytest.mark.parametrize("position", [-1, 2, 10])
def test_position_outside_the_trace_is_refused(position: int) -> None:
    with pytest.raises(ValueError, match="outside"):
        holds(parse("a"), T("a", "a"), position)


def test_deep_formulas_evaluate() -> None:
    deep = parse("X " * 999 + "a")
    assert holds(deep, [E] * 999 + [frozenset({"a"})])
    assert not holds(deep, [E] * 999)


# Expansion laws: one-step unfoldings that characterise each operator on
# finite traces. They relate the evaluator's quantifier definitions to its
# own next-step operators, so a slip in either shows up.
a, b = fm.prop("a"), fm.prop("b")
LAWS = [
    (lambda f, g: fm.Until(f, g), lambda f, g: fm.Or(g, fm.And(f, fm.Next(fm.Until(f, g))))),
    (lambda f, g: fm.WeakUntil(f, g), lambda f, g: fm.Or(g, fm.And(f, fm.WeakNext(fm.WeakUntil(f, g))))),
    (lambda f, g: fm.Release(f, g), lambda f, g: fm.And(g, fm.Or(f, fm.WeakNext(fm.Release(f, g))))),
    (lambda f, g: fm.StrongRelease(f, g), lambda f, g: fm.And(g, fm.Or(f, fm.Next(fm.StrongRelease(f, g))))),
    (lambda f, g: fm.Eventually(f), lambda f, g: fm.Or(f, fm.Next(fm.Eventually(f)))),
    (lambda f, g: fm.Always(f), lambda f, g: fm.And(f, fm.WeakNext(fm.Always(f)))),
    (lambda f, g: fm.WeakNext(f), lambda f, g: fm.Not(fm.Next(fm.Not(f)))),
    (lambda f, g: fm.Eventually(f), lambda f, g: fm.Until(fm.TRUE, f)),
    (lambda f, g: fm.Always(f), lambda f, g: fm.Release(fm.FALSE, f)),
    (lambda f, g: fm.WeakUntil(f, g), lambda f, g: fm.Or(fm.Until(f, g), fm.Always(f))),
    (lambda f, g: fm.StrongRelease(f, g), lambda f, g: fm.And(fm.Release(f, g), fm.Eventually(f))),
    (lambda f, g: fm.Release(f, g), lambda f, g: fm.Not(fm.Until(fm.Not(f), fm.Not(g)))),
]


@SETTINGS
@given(st.sampled_from(LAWS), formulas(max_depth=2), formulas(max_depth=2), traces())
def test_expansion_laws(law, f: fm.Formula, g: fm.Formula, trace: list[frozenset[str]]) -> None:
    lhs, rhs = law
    for i in range(len(trace)):
        assert holds(lhs(f, g), trace, i) == holds(rhs(f, g), trace, i)


@SETTINGS
@given(formulas(), traces())
def test_negation_flips_the_verdict(f: fm.Formula, trace: list[frozenset[str]]) -> None:
    for i in range(len(trace)):
        assert holds(fm.Not(f), trace, i) != holds(f, trace, i)


@SETTINGS
@given(formulas(), traces(), st.frozensets(st.sampled_from(["d", "e"])))
def test_other_propositions_are_ignored(f: fm.Formula, trace: list[frozenset[str]], noise: frozenset[str]) -> None:
    assert holds(f, trace) == holds(f, [letter | noise for letter in trace])
