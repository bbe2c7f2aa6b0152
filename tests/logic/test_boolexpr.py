"""Propositional labels and skill expressions: printing, parsing, evaluation."""

from __future__ import annotations

import itertools

import pytest
from hypothesis import given
from hypothesis import strategies as st

from smc.logic import boolexpr as bx
from smc.logic import formula as fm
from smc.logic.parser import parse_label
from smc.logic.semantics import holds

from .strategies import SETTINGS, bool_exprs, formulas

_VARS = st.sampled_from(["a", "b", "room A", "F"]).flatmap(lambda n: st.sampled_from([bx.var(n), bx.constraint(n)]))


def _exprs() -> st.SearchStrategy[bx.BoolExpr]:
    return bool_exprs(st.one_of(_VARS, st.sampled_from([bx.B_TRUE, bx.B_FALSE])))


@SETTINGS
@given(_exprs())
def test_labels_round_trip(e: bx.BoolExpr) -> None:
    assert parse_label(bx.to_string(e)) is e


@SETTINGS
@given(st.lists(_exprs(), min_size=1, max_size=6))
def test_labels_written_with_shared_texts_read_as_written_alone(exprs: list[bx.BoolExpr]) -> None:
    # A machine file's writer keeps one dictionary of texts for all its labels, whose parts recur at other depths.
    texts: dict[bx.BoolExpr, str] = {}
    for e in [*exprs, *(bx.neg(e) for e in exprs), bx.conj(*exprs), bx.disj(*exprs)]:
        shared = bx.to_string(e, texts)
        assert shared == bx.to_string(e)
        assert parse_label(shared) is e


@SETTINGS
@given(_exprs(), st.frozensets(st.sampled_from(["a", "b", "room A", "F"])), st.frozensets(st.sampled_from(["a", "F"])))
def test_nnf_keeps_the_value(e: bx.BoolExpr, labels, violated) -> None:
    assert bx.evaluate(bx.nnf(e), labels, violated) == bx.evaluate(e, labels, violated)


@SETTINGS
@given(formulas(max_depth=3, unary=("!",), binary=("&", "|", "->", "<->", "xor")))
def test_from_formula_agrees_with_the_evaluator(f: fm.Formula) -> None:
    e = bx.from_formula(f)
    for k in range(4):
        for letter in itertools.combinations(("a", "b", "c"), k):
            assert bx.evaluate(e, letter) == holds(f, [frozenset(letter)])


def test_constraint_primitives() -> None:
    e = parse_label('coffee & !@decoration & !@"room A"')
    assert bx.to_string(e) == 'coffee & !@decoration & !@"room A"'
    assert bx.evaluate(e, {"coffee", "decoration"}, violated=())
    assert not bx.evaluate(e, {"coffee"}, violated={"decoration"})
    assert bx.replace_constraints(parse_label("coffee & !decoration"), ["decoration"]) is parse_label(
        "coffee & !@decoration"
    )
    assert bx.variables(e) == (bx.var("coffee"), bx.constraint("decoration"), bx.constraint("room A"))


def test_from_formula_refuses_temporal_operators() -> None:
    with pytest.raises(ValueError):
        bx.from_formula(fm.Eventually(fm.prop("a")))


def test_boolexprs_are_immutable() -> None:
    e = parse_label("a & b")
    with pytest.raises(AttributeError):
        e.op = "|"  # type: ignore[misc]
    with pytest.raises(AttributeError):
        del e.op
