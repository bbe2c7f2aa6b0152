"""LTLf to DFA: semantics against the reference evaluator, minimality, labels, limits."""

from __future__ import annotations

import itertools
import subprocess
import sys
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from smc.automata import DFA, Edge, check_task, minimize, translate
from smc.automata.bdd import Alphabet
from smc.automata.progression import Progression
from smc.errors import InputError, LimitError, UnachievableTaskError
from smc.logic import boolexpr as bx
from smc.logic import formula as fm
from smc.logic.parser import parse_formula
from smc.logic.semantics import holds
from smc.logic.transform import nnf, simplify
from smc.machines.formats import dump_dfa

from .strategies import (
    PROPS,
    assert_minimal,
    assert_partitions,
    flat_junctions,
    formulas,
    letters,
    multiplying_junctions,
    next_junctions,
    traces,
)

translate_module = sys.modules["smc.automata.translate"]  # the module (the package exports its function)

OFFICE_COFFEE = "F (coffee & X F office) & G !decoration"


def _labels(dfa: DFA, source: int) -> dict[int, str]:
    return {e.target: bx.to_string(e.label) for e in dfa.successors(source)}


@settings(max_examples=300, deadline=None)
@given(formulas(), st.lists(traces(), min_size=1, max_size=8))
def test_acceptance_equals_the_reference_semantics(f, sampled):
    dfa = translate(f)
    assert dfa.initial not in dfa.accepting
    for trace in sampled:
        assert dfa.accepts(trace) == holds(f, trace), (str(f), trace)


@settings(max_examples=60, deadline=None)
@given(formulas(PROPS[:2], max_leaves=8))
def test_every_short_trace_over_two_propositions(f):
    dfa = translate(f)
    alphabet = letters(PROPS[:2])
    for length in range(1, 5):
        for trace in itertools.product(alphabet, repeat=length):
            assert dfa.accepts(trace) == holds(f, trace), (str(f), trace)


@settings(max_examples=150, deadline=None)
@given(formulas())
def test_minimal_complete_and_partitioned(f):
    dfa = translate(f)
    assert_partitions(dfa)
    assert_minimal(dfa, PROPS[:3])
    assert [(e.source, e.target) for e in dfa.edges] == sorted((e.source, e.target) for e in dfa.edges)
    assert minimize(dfa) == dfa


def _assert_exact_and_minimal(f) -> None:
    """The automaton of ``f`` accepts exactly the traces up to length 3 that satisfy it, and is minimal."""
    dfa = translate(f)
    for length in range(1, 4):
        for trace in itertools.product(letters(PROPS[:3]), repeat=length):
            assert dfa.accepts(trace) == holds(f, trace), (str(f), trace)
    assert_minimal(dfa, PROPS[:3])
    assert minimize(dfa) == dfa


@settings(max_examples=200, deadline=None)
@given(flat_junctions())
def test_flat_junctions_on_every_short_trace(f):
    """Operands explored together, gathered under one operator (G a & G b = G (a & b)), one obligation
    per propositional body: the automaton is still exactly the formula's, and minimal."""
    _assert_exact_and_minimal(f)


@settings(max_examples=200, deadline=None)
@given(flat_junctions(), st.lists(traces(max_size=5), min_size=1, max_size=10))
def test_gathering_under_one_operator_keeps_the_semantics(f, sampled):
    g = nnf(simplify(f))
    if g.op not in ("&", "|"):
        return
    gathered = translate_module._gathered(g.op == "&", g.args)
    for trace in sampled:
        assert holds(gathered, trace) == holds(f, trace), (str(f), str(gathered), trace)


@settings(max_examples=120, deadline=None)
@given(multiplying_junctions())
def test_multiplying_operands_folded_in_runs_on_every_short_trace(f):
    """Runs of neighbours sharing propositions explored together, the runs folded: still exactly the
    formula's automaton, and minimal."""
    _assert_exact_and_minimal(f)


@settings(max_examples=150, deadline=None)
@given(next_junctions())
def test_next_operators_gathered_in_junctions_on_every_short_trace(f):
    """A junction's next operators gathered under one where no other junction reads their propositions
    under a next operator: still exactly the formula's automaton, and minimal."""
    _assert_exact_and_minimal(f)


def test_next_operators_gathered_only_where_no_other_junction_reads_their_propositions():
    def junction_operands(text: str) -> list[str]:
        task = nnf(simplify(parse_formula(text)))
        progression = Progression(Alphabet(fm.propositions(task)), task)
        body = next(g for g in fm.subformulas(task) if g.op == "&" and any(a.op == "X" for a in g.args))
        return sorted(str(a) for a in progression._junction(body))

    assert junction_operands("F (a & X b & X c)") == sorted(["a", str(parse_formula("X (b & c)"))])
    assert junction_operands("F (a & X b & X c) & G (d -> X b)") == sorted(["a", "X b", "X c"])


def test_runs_join_neighbours_that_share_a_proposition():
    chain = [parse_formula(f"p{i} M p{i + 1}") for i in range(1, 8)]  # seven: runs of three and four, shorter first
    assert translate_module._runs(True, chain) == [fm.And(*chain[:3]), fm.And(*chain[3:])]
    apart = [parse_formula(f"F p{i}") for i in range(1, 5)]
    assert translate_module._runs(True, apart) == apart
    mixed = [parse_formula(t) for t in ("G a", "a W b", "G c", "c R d", "d W e")]
    assert translate_module._runs(False, mixed) == [fm.Or(*mixed[:2]), fm.Or(*mixed[2:])]


def test_office_coffee_task():
    dfa = translate(parse_formula(OFFICE_COFFEE))
    assert dfa.propositions == ("coffee", "office", "decoration")
    assert (dfa.states, dfa.initial, dfa.accepting, dfa.rejecting_sink) == (4, 0, frozenset({2}), 3)
    assert _labels(dfa, 0) == {0: "!coffee & !decoration", 1: "coffee & !decoration", 3: "decoration"}
    assert _labels(dfa, 1) == {1: "!office & !decoration", 2: "office & !decoration", 3: "decoration"}
    assert _labels(dfa, 2) == {2: "!decoration", 3: "decoration"}
    assert _labels(dfa, 3) == {3: "true"}
    assert dfa.step(0, {"coffee", "unknown"}) == 1
    assert dfa.run([{"coffee"}, set(), {"office"}]) == 2


@pytest.mark.parametrize(
    "text, states, accepting",
    [
        ("true", 2, 1),  # any first step
        ("false", 1, 0),  # the sink only
        ("X true", 3, 1),  # needs two steps
        ("WX false", 3, 1),  # exactly one step
        ("G F a", 2, 1),  # a at the last step
        ("F a & G !a", 1, 0),  # contradiction
        ("a W b", 4, 2),
    ],
)
def test_small_languages(text, states, accepting):
    dfa = translate(parse_formula(text))
    assert (dfa.states, len(dfa.accepting)) == (states, accepting)


def test_sink_is_numbered_last_and_initial_is_zero():
    dfa = translate(parse_formula("F (a & X F b) & G !c"))
    assert dfa.initial == 0 and dfa.rejecting_sink == dfa.states - 1


def test_many_propositions_compile_without_enumerating_letters():
    n = 30
    text = f"p{n}"
    for i in range(n - 1, 0, -1):
        text = f"p{i} & X F ({text})"
    start = time.perf_counter()
    dfa = translate(parse_formula(f"F ({text})"))
    assert time.perf_counter() - start < 5  # about 5 ms in fact; see benchmarks/compile.py
    assert dfa.states == n + 1 and len(dfa.edges) == 2 * n + 1
    assert dfa.accepts([{f"p{i}"} for i in range(1, n + 1)])
    assert not dfa.accepts([{f"p{i}"} for i in range(2, n + 1)])


def test_quoted_proposition_names():
    dfa = translate(parse_formula('F "door open" & G !"X"'))
    assert dfa.propositions == ("door open", "X")
    assert {bx.to_string(e.label) for e in dfa.successors(0)} == {'!"door open" & !"X"', '"door open" & !"X"', '"X"'}


def test_state_limit():
    f = parse_formula(" & ".join(f"F p{i}" for i in range(8)))
    with pytest.raises(LimitError, match="more than 100 states"):
        translate(f, max_states=100)
    assert translate(f, max_states=256).states == 256
    with pytest.raises(InputError):
        translate(f, max_states=0)
    # 2**8 successors of the second state alone: the edge bound (100 per state) stops it first.
    with pytest.raises(LimitError, match="more than 200 edges"):
        translate(fm.Next(f), max_states=2)


def test_unachievable_and_trivial_tasks():
    with pytest.raises(UnachievableTaskError, match="can never be achieved"):
        check_task(translate(parse_formula("F a & G !a")), file="t.ltl")
    assert check_task(translate(parse_formula("a | !a"))) == (
        "the task is achieved by any first step, whatever the agent does",
    )
    assert check_task(translate(parse_formula(OFFICE_COFFEE))) == ()


def test_minimize_merges_duplicated_states():
    dfa = translate(parse_formula("F a"))
    t = bx.B_TRUE
    a, not_a = bx.var("a"), bx.neg(bx.var("a"))
    # 0 -a-> 1, 0 -!a-> 2, 2 behaves like 0, 3 unreachable
    bloated = DFA(
        ("a",),
        0,
        frozenset({1}),
        4,
        (Edge(0, 1, a), Edge(0, 2, not_a), Edge(1, 1, t), Edge(2, 1, a), Edge(2, 2, not_a), Edge(3, 3, t)),
    )
    assert minimize(bloated) == dfa.with_formula(None)


def test_output_is_identical_across_processes():
    script = (
        "from smc.automata import translate; from smc.logic.parser import parse_formula;"
        "from smc.machines.formats import dump_dfa;"
        "import sys; sys.stdout.write(dump_dfa(translate(parse_formula(sys.argv[1]))))"
    )
    text = "(F (coffee & X F (mail & X F office)) | F (mail & X F (coffee & X F office))) & G !decoration"
    outputs = {
        subprocess.run(
            [sys.executable, "-c", script, text], capture_output=True, text=True, check=True,
            env={"PYTHONHASHSEED": seed, "PATH": "/usr/bin:/bin"},
        ).stdout
        for seed in ("1", "2", "3")
    }
    assert len(outputs) == 1
    assert outputs == {dump_dfa(translate(parse_formula(text)))}


def test_formula_is_kept_and_propositions_in_order_of_appearance():
    f = fm.And(fm.Eventually(fm.prop("z")), fm.Always(fm.Or(fm.prop("y"), fm.Not(fm.prop("y")))))
    dfa = translate(f)
    assert dfa.formula is f and dfa.propositions == ("z", "y")


@settings(max_examples=80, deadline=None)
@given(formulas(PROPS[:3], max_leaves=12))
def test_large_states_composed_by_cudd_as_small_ones_are_here(f):
    # advance() composes states of more than _COMPOSED_IN_PYTHON nodes with
    # CUDD's vector composition and smaller ones node by node: on every
    # state an exploration reads, both give the same BDD.
    from smc.automata.bdd import Alphabet
    from smc.automata.progression import _END, Progression, explore

    progression = Progression(Alphabet(PROPS[:3]))
    read = []
    advance = progression.advance
    progression.advance = lambda state: read.append(state) or advance(state)  # type: ignore[method-assign]
    explore(progression, progression.strong_next(nnf(simplify(f))), 10_000)
    manager = progression.manager
    for state in read:
        substitution = {
            name: manager.false if name == _END else progression._unfolding_of(name) for name in manager.support(state)
        }
        by_cudd = manager.let(substitution, state) if substitution else state
        assert progression._compose(state, {}) == by_cudd


@settings(max_examples=80, deadline=None)
@given(formulas(PROPS, max_leaves=12))
def test_successors_and_their_letters_are_the_cofactors_by_each_letter(f):
    # _split collects a state's successors' letters along its walk or from
    # a copy of the proposition levels over binary codes of the successors.
    # Both ways are checked on every state an exploration reads against
    # cofactoring the state by each of the 16 letters over four
    # propositions, one by one: every letter lies in the letters of its own
    # successor, the successors' letters are disjoint and never empty, and
    # both ways meet the successors in the same order.
    from smc.automata.bdd import Alphabet
    from smc.automata.progression import Progression, _split

    alphabet = Alphabet(PROPS)
    progression = Progression(alphabet, nnf(simplify(f)))
    manager = alphabet.manager
    found = [progression.strong_next(nnf(simplify(f)))]
    known = set(found)
    for state in found:
        advanced = progression.canonical(progression.advance(state))
        (along, _), (by_codes, _) = _split(alphabet, advanced, False), _split(alphabet, advanced, True)
        assert list(along) == list(by_codes)
        for letters_of in (along, by_codes):
            guards = list(letters_of.values())
            assert all(guard != manager.false for guard in guards)
            assert all(a & b == manager.false for i, a in enumerate(guards) for b in guards[i + 1:])
            for letter in itertools.product((False, True), repeat=len(PROPS)):
                values = dict(zip(alphabet.variables, letter, strict=True))
                successor = manager.let(values, advanced)
                assert manager.let(values, letters_of[successor]) == manager.true
        for successor in along:
            if successor not in known:
                known.add(successor)
                found.append(successor)
