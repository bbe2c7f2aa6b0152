"""Label BDDs: ISOP covers are exact and irredundant; letter order; refusing foreign variables."""

from __future__ import annotations

import gc
import itertools
import sys

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from smc.automata import translate
from smc.automata.bdd import Alphabet
from smc.errors import FormatError
from smc.logic import boolexpr as bx
from smc.logic.parser import parse_formula

NAMES = ("a", "b", "c", "d")


def _function(alphabet: Alphabet, truth: list[bool]):
    f = alphabet.false
    for bits, value in zip(itertools.product((False, True), repeat=len(NAMES)), truth, strict=True):
        if value:
            cube = alphabet.true
            for name, bit in zip(NAMES, bits, strict=True):
                cube = cube & (alphabet.proposition(name) if bit else ~alphabet.proposition(name))
            f = f | cube
    return f


@settings(max_examples=200, deadline=None)
@given(st.lists(st.booleans(), min_size=16, max_size=16))
def test_isop_is_exact_and_irredundant(truth):
    alphabet = Alphabet(NAMES)
    f = _function(alphabet, truth)
    expr = alphabet.to_expr(f)
    assert alphabet.from_expr(expr) == f
    cubes = expr.args if expr.op == "|" else (expr,)
    if expr.op in ("true", "false"):
        return
    for i, cube in enumerate(cubes):
        others = bx.disj(*(c for j, c in enumerate(cubes) if j != i))
        assert alphabet.from_expr(others) != f, f"cube {bx.to_string(cube)} is redundant"
        literals = cube.args if cube.op == "&" else (cube,)
        for k in range(len(literals)):
            wider = bx.conj(*(lit for m, lit in enumerate(literals) if m != k))
            assert alphabet.from_expr(wider) & ~f != alphabet.false, "a literal could be dropped"


def test_labels_read_like_the_issue_example():
    alphabet = Alphabet(("coffee", "decoration"))
    coffee, decoration = alphabet.proposition("coffee"), alphabet.proposition("decoration")
    assert bx.to_string(alphabet.to_expr(coffee & ~decoration)) == "coffee & !decoration"
    assert bx.to_string(alphabet.to_expr(coffee | decoration)) == "coffee | decoration"
    assert bx.to_string(alphabet.to_expr(alphabet.true)) == "true"
    assert bx.to_string(alphabet.to_expr(alphabet.false)) == "false"


def test_greatest_letter_orders_disjoint_sets():
    alphabet = Alphabet(("a", "b"))
    a, b = alphabet.proposition("a"), alphabet.proposition("b")
    assert alphabet.greatest_letter(alphabet.true) == (True, True)
    assert alphabet.greatest_letter(a & ~b) == (True, False)
    assert alphabet.greatest_letter(~a) == (False, True)
    assert alphabet.greatest_letter(~a & ~b) == (False, False)


def test_constraint_primitives_and_unknown_names_are_refused():
    alphabet = Alphabet(("a",))
    with pytest.raises(FormatError, match="constraint primitive @a"):
        alphabet.from_expr(bx.constraint("a"))
    with pytest.raises(FormatError, match="'z', which is not a declared proposition"):
        alphabet.from_expr(bx.var("z"))


@settings(max_examples=200, deadline=None)
@given(st.lists(st.booleans(), min_size=16, max_size=16))
def test_labels_are_the_function_with_shared_literals_in_front(truth):
    alphabet = Alphabet(NAMES)
    f = _function(alphabet, truth)
    label = alphabet.to_label(f)
    assert alphabet.from_expr(label) == f
    if label.op == "&" and label.args[-1].op == "|":  # factored: literals every product shares, then a DNF
        *shared, rest = label.args
        assert all(alphabet.from_expr(lit) & f == f for lit in shared), "a shared literal is not implied"
        products = [c.args if c.op == "&" else (c,) for c in rest.args]
        for lit in {lit for product in products for lit in product}:
            assert not all(lit in product for product in products), "a literal common to all products was left in"
    elif label.op == "|":
        products = [c.args if c.op == "&" else (c,) for c in label.args]
        assert not set.intersection(*(set(p) for p in products)), "common literals were not factored out"


def test_labels_factor_what_every_product_shares():
    alphabet = Alphabet(("a", "b", "c", "d"))
    a, b, c, d = (alphabet.proposition(n) for n in "abcd")
    assert bx.to_string(alphabet.to_label(a & ~b & (c | d))) == "a & !b & (c | d)"
    assert bx.to_string(alphabet.to_label(a & ~b)) == "a & !b"
    assert bx.to_string(alphabet.to_label(c | d)) == "c | d"


def test_a_wide_clause_is_labelled_without_deep_recursion():
    names = [f"x{i}" for i in range(3000)]
    alphabet = Alphabet(names)
    clause = alphabet.disjunction(alphabet.proposition(n) for n in names)
    label = alphabet.to_label(clause)
    assert label.op == "|" and len(label.args) == len(names)
    assert alphabet.from_expr(label) == clause


def _automaton_left_in_a_cycle() -> None:
    """Translate a task and keep a caught exception: its traceback holds this frame, which holds both."""
    automaton = translate(parse_formula("F (coffee & X F office) & G !decoration"))
    assert automaton.edges
    try:
        raise ValueError("kept")
    except ValueError as error:
        kept = error  # frame -> kept -> traceback -> frame, as pytest.raises keeps a test's frame
    assert kept.__traceback__ is not None


def test_a_manager_in_a_reference_cycle_outlives_its_nodes(monkeypatch) -> None:
    """The cyclic collector frees a cycle's objects in no set order; no manager may go before its nodes."""
    unraisable: list[str] = []
    monkeypatch.setattr(sys, "unraisablehook", lambda report: unraisable.append(f"{report.exc_value}"))
    for _ in range(5):
        _automaton_left_in_a_cycle()
        gc.collect()
    assert unraisable == []


def test_managers_nothing_refers_to_are_released() -> None:
    """Keeping managers for their nodes' sake must not keep them all for ever."""
    from smc.automata import bdd

    for _ in range(50):
        Alphabet(("a",)).proposition("a")
    assert len(bdd._MANAGERS) <= 2
