"""Importing smc leaves the interpreter alone; deep formulas still go through every stage."""

from __future__ import annotations

import subprocess
import sys

import pytest

from smc.automata import translate
from smc.logic.boolexpr import evaluate, from_formula
from smc.logic.classify import classify
from smc.logic.parser import MAX_DEPTH, parse_formula
from smc.logic.semantics import holds
from smc.logic.transform import simplify


def test_importing_smc_keeps_the_recursion_limit() -> None:
    script = (
        "import sys; before = sys.getrecursionlimit(); "
        "import smc, smc.logic, smc.automata, smc.machines.skill, smc.pipeline, smc.runtime, smc.cli.main; "
        "print(before, sys.getrecursionlimit())"
    )
    before, after = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True
    ).stdout.split()
    assert before == after


@pytest.fixture
def default_limit():
    """Run with CPython's default limit, as a program that imported smc would."""
    previous = sys.getrecursionlimit()
    sys.setrecursionlimit(1000)
    yield
    sys.setrecursionlimit(previous)


ALTERNATING = "(a & (b | " * (MAX_DEPTH // 2) + "c" + "))" * (MAX_DEPTH // 2)


@pytest.mark.parametrize("text", ["X " * MAX_DEPTH + "a", "!" * MAX_DEPTH + "a", ALTERNATING])
def test_the_deepest_accepted_formulas_go_through_every_stage(text: str, default_limit: None) -> None:
    formula = parse_formula(text)
    assert formula.depth == MAX_DEPTH + 1
    assert parse_formula(str(formula)) is formula
    classify(formula)
    simplify(formula)
    dfa = translate(formula)
    assert dfa.states >= 2
    trace = [frozenset()] * (MAX_DEPTH - 1) + [frozenset({"a", "c"})]
    assert holds(formula, trace) == dfa.accepts(trace)
    if "X" not in text:
        assert evaluate(from_formula(formula), {"a", "c"}) == holds(formula, trace[-1:])
    assert sys.getrecursionlimit() == 1000, "the limit is put back after each walk"
