"""Negation normal form and the simplifier, proven against the reference evaluator."""

from __future__ import annotations

import pytest
from hypothesis import given

from smc.logic import formula as fm
from smc.logic.parser import parse_formula as parse
from smc.logic.semantics import holds
from smc.logic.transform import negate, nnf, simplify

from .strategies import SETTINGS, formulas, traces


def _agree(f: fm.Formula, g: fm.Formula, trace: list[frozenset[str]]) -> None:
    for i in range(len(trace)):
        assert holds(f, trace, i) == holds(g, trace, i), (str(f), str(g), trace, i)


@SETTINGS
@given(formulas(), traces())
def test_nnf_preserves_the_semantics(f: fm.Formula, trace: list[frozenset[str]]) -> None:
    _agree(f, nnf(f), trace)


@SETTINGS
@given(formulas(), traces())
def test_negate_is_the_negation(f: fm.Formula, trace: list[frozenset[str]]) -> None:
    _agree(fm.Not(f), negate(f), trace)


@SETTINGS
@given(formulas())
def test_nnf_shape(f: fm.Formula) -> None:
    result = nnf(f)
    for node in fm.subformulas(result):
        assert node.op not in ("->", "<->", "xor"), str(result)
        if node.op == "!":
            assert node.args[0].op == "ap", str(result)
    assert nnf(result) is result  # already in normal form
    assert set(fm.propositions(result)) <= set(fm.propositions(f))


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("!X a", "WX !a"),
        ("!WX a", "X !a"),
        ("!F a", "G !a"),
        ("!G a", "F !a"),
        ("!(a U b)", "!a R !b"),
        ("!(a R b)", "!a U !b"),
        ("!(a W b)", "!a M !b"),
        ("!(a M b)", "!a W !b"),
        ("!(a & b)", "!a | !b"),
        ("!(a | b)", "!a & !b"),
        ("!!a", "a"),
        ("!true", "false"),
        ("!false", "true"),
        ("a -> b", "!a | b"),
        ("!(a -> b)", "a & !b"),
        ("a <-> b", "a & b | !a & !b"),
        ("a xor b", "a & !b | !a & b"),
        ("!(a <-> b)", "a & !b | !a & b"),
        ("!(a xor b)", "a & b | !a & !b"),
        ("G !decoration", "G !decoration"),
        ("!(F (coffee & X F office))", "G (!coffee | WX G !office)"),
    ],
)
def test_nnf_rules(text: str, expected: str) -> None:
    assert nnf(parse(text)) is parse(expected)


@SETTINGS
@given(formulas(), traces())
def test_simplify_preserves_the_semantics(f: fm.Formula, trace: list[frozenset[str]]) -> None:
    _agree(f, simplify(f), trace)


@SETTINGS
@given(formulas())
def test_simplify_never_grows_and_is_a_fixpoint(f: fm.Formula) -> None:
    result = simplify(f)
    assert result.size <= f.size, (str(f), str(result))
    assert simplify(result) is result, (str(f), str(result))


@SETTINGS
@given(formulas(max_depth=3), traces())
def test_simplify_after_nnf(f: fm.Formula, trace: list[frozenset[str]]) -> None:
    _agree(f, simplify(nnf(f)), trace)


# The identities the simplifier documents, each applied exactly.
@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("F F a", "F a"),
        ("G G a", "G a"),
        ("F F F a", "F a"),
        ("true & a", "a"),
        ("a & true", "a"),
        ("false | a", "a"),
        ("false & a", "false"),
        ("true | a", "true"),
        ("a & !a", "false"),
        ("!a | a", "true"),
        ("a & a & b", "a & b"),
        ("!!a", "a"),
        ("!!!a", "!a"),
        ("!true", "false"),
        ("G true", "true"),
        ("F true", "true"),
        ("F false", "false"),
        ("G false", "false"),
        ("X false", "false"),
        ("WX true", "true"),
        ("a U false", "false"),
        ("a U true", "true"),
        ("false U a", "a"),
        ("true U a", "F a"),
        ("false R a", "G a"),
        ("true R a", "a"),
        ("a R true", "true"),
        ("a W false", "G a"),
        ("false W a", "a"),
        ("true W a", "true"),
        ("a M true", "F a"),
        ("a M false", "false"),
        ("true M a", "a"),
        ("a U a", "a"),
        ("a R a", "a"),
        ("a -> a", "true"),
        ("true -> a", "a"),
        ("a -> false", "!a"),
        ("false -> a", "true"),
        ("a <-> true", "a"),
        ("a <-> false", "!a"),
        ("a xor true", "!a"),
        ("a xor a", "false"),
        ("a <-> a", "true"),
        ("F (true & F a)", "F a"),
        ("G (a | false) & G !!b", "G a & G b"),
        ("(true U F a) | false", "F a"),
    ],
)
def test_documented_identities(text: str, expected: str) -> None:
    assert simplify(parse(text)) is parse(expected)


@pytest.mark.parametrize(
    "text",
    [
        "X true",  # "not the last step": not true on finite traces
        "WX false",  # "the last step"
        "G F a",  # "a at the last step": not F a
        "F G a",
        "X a & WX b",
        "a U b",
        "F (coffee & X F office) & G !decoration",
    ],
)
def test_finite_trace_pitfalls_are_left_alone(text: str) -> None:
    assert simplify(parse(text)) is parse(text)
