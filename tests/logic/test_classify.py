"""Syntactic classes of tasks, and what each class promises about finite traces."""

from __future__ import annotations

import dataclasses

import pytest
from hypothesis import given

from smc.logic import formula as fm
from smc.logic.classify import Classification, classify, fragment
from smc.logic.parser import parse_formula as parse
from smc.logic.semantics import holds

from .strategies import SETTINGS, formulas, traces


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("a", "propositional"),
        ("true", "propositional"),
        ("a & !b -> c", "propositional"),
        ("a xor b", "propositional"),
        ("F a", "co-safe"),
        ("X a", "co-safe"),
        ("X true", "co-safe"),
        ("a U b", "co-safe"),
        ("a M b", "co-safe"),
        ("F (coffee & X F office)", "co-safe"),
        ("!G a", "co-safe"),  # = F !a
        ("!(a R b)", "co-safe"),
        ("a -> F b", "co-safe"),
        ("G a", "safe"),
        ("G !decoration", "safe"),
        ("WX a", "safe"),
        ("a R b", "safe"),
        ("a W b", "safe"),
        ("!F a", "safe"),  # = G !a
        ("!(a U b)", "safe"),
        ("F a -> G b", "safe"),  # = G !a | G b
        ("F a & G b", "neither"),
        ("G F a", "neither"),
        ("F G a", "neither"),
        ("F a <-> b", "neither"),  # <-> puts F a under both polarities
        ("F (coffee & X F office) & G !decoration", "neither"),
        ("F office & (!office U coffee)", "co-safe"),
    ],
)
def test_fragment(text: str, expected: str) -> None:
    assert fragment(parse(text)) == expected


def test_the_coffee_task() -> None:
    result = classify(parse("F (coffee & X F office) & G !decoration"))
    assert result.fragment == "neither"
    assert [(text, frag) for text, frag, _ in result.conjuncts] == [
        ("F (coffee & X F office)", "co-safe"),
        ("G !decoration", "safe"),
    ]
    goal, safety = (meaning for _, _, meaning in result.conjuncts)
    assert "succeeds as soon as it is achieved" in goal
    assert "enforced until the task is achieved" in safety
    assert "`G !decoration` is a safety conjunct: it is enforced until the task is achieved" in result.explanation()
    assert result.explanation().startswith("`F (coffee & X F office)` is a goal")


def test_a_formula_that_is_not_a_conjunction_is_one_conjunct() -> None:
    result = classify(parse("F a | G b"))
    assert result.fragment == "neither"
    assert [(t, f) for t, f, _ in result.conjuncts] == [("F a | G b", "neither")]
    assert classify(parse("a")).conjuncts[0][1] == "propositional"


def test_classification_is_frozen() -> None:
    result = classify(parse("F a"))
    assert isinstance(result, Classification)
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.fragment = "safe"  # type: ignore[misc]


# What the classes mean on finite traces: a co-safe formula, once satisfied,
# stays satisfied however the trace goes on; a safe formula, once violated,
# stays violated (equivalently: every prefix of a satisfying trace satisfies it).
@SETTINGS
@given(formulas(), traces(), traces(max_size=3))
def test_co_safe_formulas_stay_achieved(f: fm.Formula, trace, extension) -> None:
    if fragment(f) in ("co-safe", "propositional") and holds(f, trace):
        assert holds(f, trace + extension), (str(f), trace, extension)


@SETTINGS
@given(formulas(), traces(), traces(max_size=3))
def test_safe_formulas_stay_violated(f: fm.Formula, trace, extension) -> None:
    if fragment(f) in ("safe", "propositional") and not holds(f, trace):
        assert not holds(f, trace + extension), (str(f), trace, extension)


@SETTINGS
@given(formulas(max_depth=5))
def test_fragment_is_read_off_the_negation_normal_form(f: fm.Formula) -> None:
    """Computed without building the NNF, the fragment is that of the NNF's operators."""
    from smc.logic.transform import nnf

    ops = {node.op for node in fm.subformulas(nnf(f))}
    boolean = {"true", "false", "ap", "!", "&", "|"}
    expected = ("propositional" if ops <= boolean else "co-safe" if ops <= boolean | {"X", "F", "U", "M"}
                else "safe" if ops <= boolean | {"WX", "G", "R", "W"} else "neither")
    assert fragment(f) == expected
    assert classify(f).fragment == expected
