"""HOA export: the header, and Spot reading it back to the same automaton."""

from __future__ import annotations

import pytest

from smc.automata import translate
from smc.automata.hoa import to_hoa
from smc.logic.parser import parse_formula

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
