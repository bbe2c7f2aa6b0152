"""HOA export: the header, and Spot reading it back to the same automaton."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from smc.automata import translate
from smc.automata.hoa import _label, to_hoa
from smc.logic import boolexpr as bx
from smc.logic.parser import parse_formula
from tests.logic.strategies import bool_exprs

from .peers import counterexample, spot_missing, spot_read

CORPUS = [
    "F (coffee & X F office) & G !decoration",
    'F "door open" | G !"a\\"b"',
    "a U (b R (c W d))",
    "X X a & WX !a",
    "false",
    "true",
    "G F a",
]


def test_header_and_body():
    text = to_hoa(translate(parse_formula("F (coffee & X F office) & G !decoration")))
    assert text.splitlines()[:9] == [
        "HOA: v1",
        'name: "F (coffee & X F office) & G !decoration"',
        "States: 4",
        "Start: 0",
        'AP: 3 "coffee" "office" "decoration"',
        "acc-name: Buchi",
        "Acceptance: 1 Inf(0)",
        "properties: trans-labels explicit-labels state-acc deterministic complete",
        "--BODY--",
    ]
    assert "State: 2 {0}\n[!2] 2\n[2] 3\n" in text
    assert text.endswith("State: 3\n[t] 3\n--END--\n")


def _hoa_reference(e: bx.BoolExpr, index: dict[str, int]) -> str:
    """HOA v1's label grammar, written out: every operand of another operator bracketed, none kept."""
    if e.op in ("true", "false"):
        return e.op[0]
    if e.op == "var":
        return str(index[e.name])  # type: ignore[index]
    if e.op == "!":
        inner = _hoa_reference(e.args[0], index)
        return f"!({inner})" if e.args[0].op in ("&", "|") else "!" + inner
    parts = [_hoa_reference(a, index) for a in e.args]
    return e.op.join(f"({p})" if a.op in ("&", "|") and a.op != e.op else p for a, p in zip(e.args, parts))


def _labels() -> st.SearchStrategy[bx.BoolExpr]:
    return bool_exprs(st.sampled_from([bx.var("a"), bx.var("b"), bx.var("c"), bx.B_TRUE, bx.B_FALSE]))


@given(st.lists(_labels(), min_size=1, max_size=6))
def test_labels_written_with_shared_texts_are_hoa_labels(labels: list[bx.BoolExpr]) -> None:
    # to_hoa keeps one dictionary of texts for a whole file: a part met under one operator recurs under another.
    index, texts = {"a": 0, "b": 1, "c": 2}, {}
    for e in [*labels, *(bx.neg(e) for e in labels), bx.conj(*labels), bx.disj(*labels)]:
        assert _label(e, index, texts) == _hoa_reference(e, index)


@pytest.mark.skipif(spot_missing() is not None, reason=spot_missing() or "")
@pytest.mark.parametrize("text", CORPUS)
def test_spot_reads_back_an_equivalent_automaton(text):
    import spot

    dfa = translate(parse_formula(text))
    aut = spot.automaton(to_hoa(dfa))
    assert aut.num_states() == dfa.states
    assert aut.is_deterministic() and spot.is_complete(aut)
    assert [ap.ap_name() for ap in aut.ap()] == list(dfa.propositions)
    assert counterexample(dfa, spot_read(aut)) is None
