"""Reward machines: rewards, terminal states, repeat mode, completeness, against the semantics."""

from __future__ import annotations

import pickle

import pytest
from automata.strategies import assert_partitions, formulas, traces
from hypothesis import given, settings
from hypothesis import strategies as st

from smc.automata import translate
from smc.errors import SmcError
from smc.logic import boolexpr as bx
from smc.logic.parser import parse_formula
from smc.logic.semantics import holds
from smc.machines import RewardMachine, RMEdge, reward_machine

OFFICE_COFFEE = "F (coffee & X F office) & G !decoration"


def _run(machine: RewardMachine, trace) -> list[float]:
    """Rewards along ``trace`` until the machine reaches a terminal state."""
    state, rewards = machine.initial, []
    for letter in trace:
        if state in machine.terminal_states:
            break
        state, reward = machine.step(state, letter)
        rewards.append(reward)
    return rewards


def _first_achievement(formula, trace) -> list[float]:
    """The oracle: reward 1 at the first prefix satisfying the task; stop there or when it became impossible."""
    dfa = translate(formula)
    sink = dfa.rejecting_sink
    rewards = []
    state = dfa.initial
    for t, letter in enumerate(trace):
        if state == sink:  # the initial state itself, for a task that can never be achieved
            break
        state = dfa.step(state, letter)
        achieved = holds(formula, trace[: t + 1])
        rewards.append(1.0 if achieved else 0.0)
        if achieved:
            break
    return rewards


def _repeated(formula, trace) -> list[float]:
    """The oracle for repeat mode: the task restarts after each achievement."""
    dfa = translate(formula)
    rewards, start, state = [], 0, dfa.initial
    for t, letter in enumerate(trace):
        if state == dfa.rejecting_sink:
            break
        state = dfa.step(state, letter)
        if holds(formula, trace[start : t + 1]):
            rewards.append(1.0)
            start, state = t + 1, dfa.initial
        else:
            rewards.append(0.0)
    return rewards


@settings(max_examples=150, deadline=None)
@given(formulas(), st.lists(traces(max_size=8), min_size=1, max_size=6))
def test_rewards_follow_the_first_achievement(f, sampled):
    machine = reward_machine(translate(f))
    assert_partitions(machine)
    for trace in sampled:
        assert _run(machine, trace) == _first_achievement(f, trace), (str(f), trace)


@settings(max_examples=150, deadline=None)
@given(formulas(), st.lists(traces(max_size=8), min_size=1, max_size=6))
def test_repeat_mode_starts_over(f, sampled):
    machine = reward_machine(translate(f), repeat=True)
    assert_partitions(machine)
    assert not machine.accepting_states
    for trace in sampled:
        assert _run(machine, trace) == _repeated(f, trace), (str(f), trace)


def test_office_coffee_machine():
    machine = reward_machine(translate(parse_formula(OFFICE_COFFEE)))
    assert (machine.states, machine.initial) == (4, 0)
    assert machine.accepting_states == {2} and machine.terminal_states == {2, 3}
    assert machine.failure_states == {3}
    assert [(e.source, e.target, bx.to_string(e.label), e.reward) for e in machine.edges] == [
        (0, 0, "!coffee & !decoration", 0.0),
        (0, 1, "coffee & !decoration", 0.0),
        (0, 3, "decoration", 0.0),
        (1, 1, "!office & !decoration", 0.0),
        (1, 2, "office & !decoration", 1.0),
        (1, 3, "decoration", 0.0),
        (2, 2, "true", 0.0),
        (3, 3, "true", 0.0),
    ]
    # The public-code pitfall: a decoration in the last stage must fail, not pay.
    assert machine.step(1, {"decoration", "office"}) == (3, 0.0)


def test_states_after_acceptance_disappear():
    # The DFA goes on after `c` (G c may still fail); the reward machine stops there.
    dfa = translate(parse_formula("F (a & X F b) | G c"))
    machine = reward_machine(dfa)
    assert machine.states < dfa.states + 1
    assert machine.step(machine.initial, {"c"}) == (next(iter(machine.accepting_states)), 1.0)


def test_repeat_mode_office():
    machine = reward_machine(translate(parse_formula(OFFICE_COFFEE)), repeat=True)
    assert machine.states == 3 and machine.terminal_states == {2} and machine.repeat
    assert machine.step(1, {"office"}) == (0, 1.0)


def test_edges_sorted_and_protocol_fields():
    machine = reward_machine(translate(parse_formula("F (blue | square) & G !(blue & square)")), repeat=True)
    keys = [(e.source, e.target, e.reward) for e in machine.edges]
    assert keys == sorted(keys)
    assert machine.propositions == ("blue", "square")
    assert {type(e) for e in machine.edges} == {RMEdge}


def test_invalid_machines_are_refused():
    edge = RMEdge(0, 0, bx.B_TRUE, 0.0)
    with pytest.raises(ValueError, match="accepting states must be terminal"):
        RewardMachine(("a",), 0, 1, frozenset(), frozenset({0}), (edge,))
    with pytest.raises(ValueError, match="non-finite"):
        RewardMachine(("a",), 0, 1, frozenset(), frozenset(), (RMEdge(0, 0, bx.B_TRUE, float("nan")),))
    incomplete = RewardMachine(("a",), 0, 1, frozenset(), frozenset(), (RMEdge(0, 0, bx.var("a"), 0.0),))
    with pytest.raises(SmcError, match="incomplete"):
        incomplete.step(0, set())


def test_edges_labelled_when_read_are_the_edges_labelled_at_once():
    machine = reward_machine(translate(parse_formula("F (a & X F b) & G !(a & c)")))
    plain = tuple(RMEdge(e.source, e.target, e.label, e.reward) for e in machine.edges)
    assert all(e.letters is not None for e in machine.edges) and all(e.letters is None for e in plain)
    assert machine.edges == plain and {hash(e) for e in machine.edges} == {hash(e) for e in plain}
    copied = pickle.loads(pickle.dumps(machine.edges[0]))  # BDDs do not pickle: the copy has the label
    assert copied == plain[0] and copied.letters is None
    with pytest.raises(AttributeError, match="immutable"):
        machine.edges[0].reward = 2.0  # type: ignore[misc]
