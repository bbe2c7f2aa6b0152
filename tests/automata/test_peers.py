"""Differential tests against two real peers: ltlf2dfa (with MONA) and Spot.

For every formula of the corpus, each peer's automaton must accept exactly
the same non-empty traces as ours (checked by a product construction, which
reports a shortest disagreeing trace), and, determinised for non-empty
traces and minimised, must be *identical* to ours: same number of states,
same canonical numbering, same labels. The numbering is checked apart from
smc's own minimisation: the test minimises the peer's automaton over explicit
letters and numbers it by the documented rule (``peers.canonical_table``),
and ours must have exactly that transition table. Raw state counts are not compared:
MONA's DFAs also read the empty trace and accept it for ``G a``, ``true``
and many more (smc's never do), so they may have one state more or less. ltlf2dfa writes a scratch file inside
its package directory, so these tests must not run in parallel with each
other (under pytest-xdist, use ``--dist loadfile``).
"""

from __future__ import annotations

import random

import pytest

from smc.automata import translate
from smc.logic import formula as fm
from smc.logic.formula import to_string
from smc.logic.parser import parse_formula

from .families import FAMILIES, formula
from .peers import (
    as_dfa,
    as_minimal_dfa,
    canonical_table,
    counterexample,
    explicit_table,
    mona_automaton,
    mona_missing,
    spot_automaton,
    spot_missing,
)

PAPER_TASKS = [
    # Office (TASKS.md, thesis Table 9.1), and the robustness tasks.
    "F (coffee & X F office) & G !decoration",
    "F (a & X F (b & X F (c & X F d))) & G !decoration",
    "(F (coffee & X F (mail & X F office)) | F (mail & X F (coffee & X F office))) & G !decoration",
    "F (mail & X F (office & X (mail_left U (!mail_left & office & X F (coffee & X F (office & X (people U "
    "(!people & office & X F (a & X F (b & X F (c & X F (d & X F a)))))))))))) & G !decoration",
    "F office & (!office U coffee)",
    # Moving targets (Table 9.2).
    "F (circle | square)",
    "F (blue & X F (purple & X F ((circle | square) & !(blue | purple))))",
    "F (blue | square) & G !(blue & square)",
    "F ((blue & !square) & X F (square & !blue))",
    # Safety Gym (Table 9.3).
    "F (button & X F cylinder)",
    "F (button & X F cylinder) & G !blue",
    "F (button & X F ((cylinder & !blue) & X F ((button & blue) & X F cylinder)))",
    "F (button & X F (cylinder & blue))",
    "F (cylinder & X F ((button & blue) & X F cylinder))",
    "F (blue & X F ((button & cylinder) & X (F cylinder & G !blue)))",
]

# Dwyer et al.'s specification patterns (global and scoped), read on finite traces.
PATTERNS = [
    "G !p",  # absence, globally
    "F r -> (!p U r)",  # absence, before r
    "G (q -> G !p)",  # absence, after q
    "G ((q & !r & F r) -> (!p U r))",  # absence, between q and r
    "G (q & !r -> (!p W r))",  # absence, after q until r
    "F p",  # existence
    "!r W (p & !r)",  # existence, before r
    "G !q | F (q & F p)",  # existence, after q
    "G (q & !r -> (!r W (p & !r)))",  # existence, after q until r
    "G p",  # universality
    "F r -> (p U r)",  # universality, before r
    "G (q -> G p)",  # universality, after q
    "!p W s",  # precedence
    "F r -> (!p U (s | r))",  # precedence, before r
    "G !q | F (q & (!p W s))",  # precedence, after q
    "G (p -> F s)",  # response
    "F r -> (p -> (!r U (s & !r))) U r",  # response, before r
    "G (q -> G (p -> F s))",  # response, after q
    "G (p -> X F s) & G (s -> X F p)",  # alternating response
    "F p -> (!p U (s & !p & X (!p U t)))",  # chain precedence
]

CHAINS = [
    "a U (b U (c U d))",
    "((a U b) U c) U d",
    "a R (b R (c R d))",
    "a W (b M (c W d))",
    "(a U b) R (c W d)",
    "(a M b) U (c R d)",
    "G (a -> (b U c))",
    "a U (b & X (c U d))",
]

NEXTS = [
    "X X X a",
    "X (a & WX (b | X c))",
    "WX WX WX false",
    "X X a & WX !a",
    "G (a -> X b)",
    "G (a -> WX b)",
    "F (a & WX false)",
    "X true & WX WX false",
    "G (a <-> X !a)",
    "a xor X a",
]


def _counter(bits: int) -> str:
    """SYNTCOMP's Single-Counter game at ``bits`` bits (the shape of its finite-trace TLSF specification).

    Each letter carries a counter and its carries; from the second letter
    on the counter is the previous one plus ``inc``, and it must come back
    to zero, if the environment never skips ``inc`` twice in a row. Every
    rule reads a proposition under ``X`` and its negation under ``WX``,
    which share one obligation.
    """
    init = " & ".join(
        f"(X counter_{i} -> init_counter_{i}) & (init_counter_{i} -> WX counter_{i})" for i in range(bits)
    )
    rules = ["(X carry_0 -> inc)", "(inc -> WX carry_0)"]
    rules += [f"(X carry_{i} -> (counter_{i - 1} & X carry_{i - 1}))" for i in range(1, bits)]
    rules += [f"((counter_{i - 1} & WX carry_{i - 1}) -> WX carry_{i})" for i in range(1, bits)]
    rules += [
        f"(X counter_{i} -> !(counter_{i} <-> X carry_{i})) & (!(counter_{i} <-> WX carry_{i}) -> WX counter_{i})"
        for i in range(bits)
    ]
    zero = " & ".join(f"!counter_{i}" for i in range(bits))
    return f"({init}) & (G (!inc -> X inc) -> (X G ({' & '.join(rules)}) & X F ({zero})))"


def _double_counter(bits: int) -> str:
    """SYNTCOMP's Double-Counter game: the system's counter must catch up with the environment's."""
    init = " & ".join(
        [f"(X counter_env_{i} -> init_counter_{i}) & (init_counter_{i} -> WX counter_env_{i})" for i in range(bits)]
        + [f"!counter_sys_{i}" for i in range(bits)]
    )
    rules = ["(X carry_env_0 -> inc_env)", "(inc_env -> WX carry_env_0)", "(carry_sys_0 <-> inc_sys)"]
    sides = ("env", "sys")
    rules += [
        f"(X carry_{s}_{i} -> (counter_{s}_{i - 1} & X carry_{s}_{i - 1}))" for i in range(1, bits) for s in sides
    ]
    rules += [
        f"((counter_{s}_{i - 1} & WX carry_{s}_{i - 1}) -> WX carry_{s}_{i})" for i in range(1, bits) for s in sides
    ]
    rules += [
        f"(X counter_{s}_{i} -> !(counter_{s}_{i} <-> X carry_{s}_{i}))"
        f" & (!(counter_{s}_{i} <-> WX carry_{s}_{i}) -> WX counter_{s}_{i})"
        for i in range(bits)
        for s in sides
    ]
    same = " & ".join(f"(counter_env_{i} <-> counter_sys_{i})" for i in range(bits))
    return f"({init} & !inc_sys) & (G (inc_env -> !X inc_env) -> (X G ({' & '.join(rules)}) & X F ({same})))"


def _random_formulas(count: int, seed: int) -> list[str]:
    rng = random.Random(seed)
    props = [fm.prop(p) for p in "abc"]
    unary = [fm.Not, fm.Next, fm.WeakNext, fm.Eventually, fm.Always]
    binary = [fm.And, fm.Or, fm.Implies, fm.Equiv, fm.Xor, fm.Until, fm.Release, fm.WeakUntil, fm.StrongRelease]

    def build(depth: int):
        if depth == 0 or rng.random() < 0.25:
            return rng.choice(props + [fm.TRUE, fm.FALSE] if rng.random() < 0.1 else props)
        if rng.random() < 0.4:
            return rng.choice(unary)(build(depth - 1))
        return rng.choice(binary)(build(depth - 1), build(depth - 1))

    return [to_string(build(4)) for _ in range(count)]


#: Every family of ``families.py`` at size 3, and the ones whose translation
#: merges states by implication or builds conjunctions compositionally at
#: size 5 as well (where a wrong merge would first show).
FAMILY_CASES = [formula(name, 3) for name in FAMILIES] + [
    formula(name, 5)
    for name in (
        "U-right", "R-right", "W-right", "M-right", "not-U-right", "not-W-left", "UR-right", "U-right-and-G",
        "and-GF", "and-FG", "and-response", "and-G-until", "or-G-until", "and-U", "or-F", "nest-and-GF",
    )
]

#: The Two-player games of SYNTCOMP's finite-trace track at sizes the peers translate in about a
#: second (ltlf2dfa takes 9 s on the 3-bit counter, 160 s on the 2-bit double counter): states
#: that relate each bit's next value to its carry, read under both ``X`` and ``WX``.
COUNTERS = [_counter(1), _counter(2), _double_counter(1)]

CORPUS = PAPER_TASKS + PATTERNS + CHAINS + NEXTS + _random_formulas(25, seed=2024) + FAMILY_CASES + COUNTERS


#: The independent numbering enumerates every letter: up to 2 ** 10 of them.
_EXPLICIT = 10


def _check(text: str, read_peer) -> None:
    formula = parse_formula(text)
    ours = translate(formula)
    theirs = read_peer(formula)
    trace = counterexample(ours, theirs)
    assert trace is None, f"disagree on {[sorted(letter) for letter in trace]}"
    minimal = as_minimal_dfa(theirs, ours.propositions)
    assert minimal.states == ours.states
    assert minimal == ours.with_formula(None)  # the labels too, as smc writes them
    if len(ours.propositions) <= _EXPLICIT:
        assert explicit_table(ours) == canonical_table(as_dfa(theirs, ours.propositions))


@pytest.mark.skipif(mona_missing() is not None, reason=mona_missing() or "")
@pytest.mark.parametrize("text", CORPUS)
def test_same_language_and_size_as_ltlf2dfa(text):
    _check(text, mona_automaton)


@pytest.mark.skipif(spot_missing() is not None, reason=spot_missing() or "")
@pytest.mark.parametrize("text", CORPUS)
def test_same_language_and_size_as_spot(text):
    _check(text, spot_automaton)


@pytest.mark.skipif(mona_missing() is not None, reason=mona_missing() or "")
def test_the_comparison_finds_a_wrong_automaton():
    ours = translate(parse_formula("F (a & X F b)"))
    assert counterexample(ours, mona_automaton(parse_formula("F (a & F b)"))) == [frozenset({"a", "b"})]
