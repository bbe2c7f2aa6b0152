"""Planning over reward machines: values, skills, alphabet pruning."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import pytest
from automata.strategies import formulas
from hypothesis import given, settings
from hypothesis import strategies as st

from smc.automata import translate
from smc.errors import InputError, UnachievableTaskError
from smc.logic import boolexpr as bx
from smc.logic import parse_formula
from smc.logic.boolexpr import BoolExpr, evaluate, to_string
from smc.machines.plan import plan_machine, unavoidable
from smc.machines.reward import RewardMachine, RMEdge, reward_machine

OFFICE_ALPHABET = [[], ["a"], ["b"], ["c"], ["d"], ["coffee"], ["mail"], ["office"], ["decoration"]]
COFFEE = "F (coffee & X F office) & G !decoration"
COFFEE_MAIL = "(F (coffee & X F (mail & X F office)) | F (mail & X F (coffee & X F office))) & G !decoration"


def machine(text: str, *, repeat: bool = False):
    return reward_machine(translate(parse_formula(text)), repeat=repeat)


def plans_along(rm, plan, letters):
    """The skill strings of the states visited on ``letters``, starting at the initial state."""
    state, skills = rm.initial, []
    for letter in letters:
        skills.append(to_string(plan.state_plans[state].skill))
        state, _ = rm.step(state, letter)
    return skills, state


def test_button_cylinder_golden():
    rm = machine("F (button & X F cylinder) & G !blue")
    plan = plan_machine(rm, constraints=["blue"])
    start = plan.state_plans[rm.initial]
    assert to_string(start.sigma_p) == "button & !blue"
    assert to_string(start.sigma_c) == "blue"
    assert to_string(start.skill) == "button & !blue & !@blue"
    skills, end = plans_along(rm, plan, [{"button"}, {"cylinder"}])
    assert skills == ["button & !blue & !@blue", "cylinder & !blue & !@blue"]
    assert end in rm.accepting_states


def test_office_coffee_golden():
    rm = machine(COFFEE)
    plan = plan_machine(rm, constraints=["decoration"])
    skills, end = plans_along(rm, plan, [{"coffee"}, {"office"}])
    assert skills == ["coffee & !decoration & !@decoration", "office & !decoration & !@decoration"]
    assert end in rm.accepting_states
    assert plan.state_plans[rm.initial].value == pytest.approx(0.9)


def test_coffee_mail_picks_a_highest_valued_branch():
    rm = machine(COFFEE_MAIL)
    plan = plan_machine(rm, constraints=["decoration"], alphabet=OFFICE_ALPHABET)
    start = plan.state_plans[rm.initial]
    live = [v for e, v in zip(rm.edges, plan.edge_values) if e.source == rm.initial and v is not None]
    assert start.value == pytest.approx(max(live))
    assert plan.edge_values[start.best_edge] == pytest.approx(max(live))
    # Coffee first and mail first tie; the first edge in machine order wins.
    assert to_string(start.sigma_p) in {"coffee & !mail & !decoration", "!coffee & mail & !decoration"}
    ties = [i for i, (e, v) in enumerate(zip(rm.edges, plan.edge_values))
            if e.source == rm.initial and v is not None and abs(v - start.value) < 1e-12]
    assert start.best_edge == ties[0]
    # Either branch then leads through the other object to the office.
    first = "coffee" if "!coffee" not in to_string(start.sigma_p) else "mail"
    second = "mail" if first == "coffee" else "coffee"
    skills, end = plans_along(rm, plan, [{first}, {second}, {"office"}])
    assert end in rm.accepting_states
    assert skills[-1] == "office & !decoration & !@decoration"


def test_without_alphabet_the_coffee_mail_plan_wants_both_at_once():
    rm = machine(COFFEE_MAIL)
    plan = plan_machine(rm, constraints=["decoration"])
    assert to_string(plan.state_plans[rm.initial].sigma_p) == "coffee & mail & !decoration"


def test_alphabet_fixes_the_robustness_task():
    rm = machine("F office & (!office U coffee)")
    blind = plan_machine(rm)
    assert to_string(blind.state_plans[rm.initial].sigma_p) == "office & coffee"
    aware = plan_machine(rm, alphabet=OFFICE_ALPHABET)
    start = aware.state_plans[rm.initial]
    assert to_string(start.sigma_p) == "!office & coffee"
    assert any(evaluate(start.sigma_p, letter) for letter in OFFICE_ALPHABET)
    assert start.achievable


def test_repeat_mode_loops_with_geometric_value():
    rm = machine("F a", repeat=True)
    plan = plan_machine(rm, gamma=0.5)
    start = plan.state_plans[rm.initial]
    assert to_string(start.skill) == "a"
    assert start.value == pytest.approx(1 / (1 - 0.5), abs=1e-9)
    assert rm.step(rm.initial, {"a"}) == (rm.initial, 1.0)


@pytest.mark.parametrize("text", [COFFEE, COFFEE_MAIL, "F (a & X F (b & X F (c & X F d))) & G !decoration",
                                  "G (a -> F b) & F c", "a U (b R c)"])
@pytest.mark.parametrize("gamma", [0.5, 0.9, 0.99])
def test_values_satisfy_bellman_equation(text, gamma):
    rm = machine(text)
    plan = plan_machine(rm, gamma=gamma)
    value = [0.0] * rm.states
    for p in plan.state_plans:
        if p is not None:
            value[p.state] = p.value
    for edge, q in zip(rm.edges, plan.edge_values):
        if edge.source in rm.terminal_states:
            assert q is None
            continue
        assert q == pytest.approx(edge.reward + gamma * value[edge.target], abs=1e-9)
    for p in plan.state_plans:
        if p is not None:
            best = max(q for e, q in zip(rm.edges, plan.edge_values) if e.source == p.state)
            assert p.value == pytest.approx(best, abs=1e-9)


def crossed(sigma_c, names, constraints, violated) -> bool:
    """Reference for hat(sigma_C): some letter satisfying sigma_C sets constraint primitives within ``violated``."""
    for bits in itertools.product([False, True], repeat=len(names)):
        letter = {n for n, b in zip(names, bits) if b}
        seen = letter & set(constraints)
        if evaluate(sigma_c, letter) and seen and seen <= violated:
            return True
    return False


@pytest.mark.parametrize(
    "text", [COFFEE, COFFEE_MAIL, "F a & G !b", "(a U b) & F c", "!b U c", "(!b & !a) U c", "F c & G !(a & b)"]
)
def test_skill_is_sigma_p_and_not_hat_sigma_c(text):
    rm = machine(text)
    constraints = [p for p in rm.propositions if p in ("decoration", "b", "a")]
    plan = plan_machine(rm, constraints=constraints)
    names = rm.propositions
    for p in plan.state_plans:
        if p is None:
            continue
        for bits in itertools.product([False, True], repeat=len(names) + len(constraints)):
            labels = {n for n, b in zip(names, bits) if b}
            violated = {c for c, b in zip(constraints, bits[len(names):]) if b}
            expected = evaluate(p.sigma_p, labels) and not crossed(p.sigma_c, names, constraints, violated)
            assert evaluate(p.skill, labels, violated) == expected
        assert "->" not in to_string(p.skill)


def test_until_avoids_the_constraint_it_fails_on_golden():
    # The failure edge of `!decoration U coffee` is `decoration & !coffee`; its
    # `!coffee` is about the state that fails, not the coffee the stage ends on,
    # so the skill must still avoid breaking a decoration on the way (it once
    # planned plain `coffee` and failed 40% of episodes).
    rm = machine("!decoration U coffee")
    plan = plan_machine(rm, constraints=["decoration"], alphabet=OFFICE_ALPHABET)
    start = plan.state_plans[rm.initial]
    assert to_string(start.sigma_c) == "decoration & !coffee"
    assert to_string(start.skill) == "coffee & !@decoration"


def test_failures_no_constraint_sees_are_named():
    rm = machine("F (mail & X F office) & G !coffee & G !decoration")
    plan = plan_machine(rm, constraints=["decoration"], alphabet=OFFICE_ALPHABET)
    start = plan.state_plans[rm.initial]
    assert to_string(unavoidable(start.sigma_c, rm.propositions, ["decoration"], plan.alphabet)) == "coffee"
    assert to_string(unavoidable(start.sigma_c, rm.propositions, ["decoration", "coffee"], plan.alphabet)) == "false"


def test_states_blocked_by_the_alphabet_are_reported():
    rm = machine("(a & X F b) | (c & X F d)")
    plan = plan_machine(rm, alphabet=[[], ["a"], ["c"], ["d"]])
    after_a, _ = rm.step(rm.initial, {"a"})
    assert plan.unachievable_states() == (after_a,)
    assert plan.state_plans[rm.initial].achievable


def test_unknown_constraint_is_an_input_error():
    with pytest.raises(InputError, match="unknown constraint 'blue'"):
        plan_machine(machine(COFFEE), constraints=["blue"])


def test_bad_gamma():
    with pytest.raises(InputError, match="gamma"):
        plan_machine(machine(COFFEE), gamma=1.0)


def test_alphabet_that_blocks_the_task():
    rm = machine(COFFEE)
    with pytest.raises(UnachievableTaskError, match="cannot be achieved with the given alphabet: state 0"):
        plan_machine(rm, alphabet=[[], ["coffee"], ["decoration"]])


# -- reachability is decided on the graph, whatever gamma ---------------------------------


@dataclass(frozen=True)
class Edge:
    source: int
    target: int
    label: BoolExpr
    reward: float


@dataclass(frozen=True)
class Graph:
    """A reward machine as planning sees it, built edge by edge (labels need not partition)."""

    propositions: tuple[str, ...]
    initial: int
    states: int
    terminal_states: frozenset[int]
    edges: tuple[Edge, ...]


A, B = bx.var("a"), bx.var("b")
LABELS = [bx.B_TRUE, bx.B_FALSE, A, bx.neg(A), B, bx.conj(A, B), bx.conj(A, bx.neg(B)), bx.conj(A, bx.neg(A))]
LETTERS = [frozenset(), frozenset("a"), frozenset("b"), frozenset("ab")]


@st.composite
def graphs(draw) -> tuple[Graph, list[frozenset[str]] | None]:
    states = draw(st.integers(1, 7))
    state = st.integers(0, states - 1)
    edges = draw(st.lists(st.builds(Edge, state, state, st.sampled_from(LABELS), st.sampled_from([0.0, 0.0, 1.0, -1.0])),
                          max_size=14))
    terminal = frozenset(draw(st.sets(state, max_size=states)))
    letters = draw(st.none() | st.lists(st.sampled_from(LETTERS), min_size=1, unique=True))
    return Graph(("a", "b"), draw(state), states, terminal, tuple(edges)), letters


def reaches_reward(graph: Graph, letters: list[frozenset[str]] | None, start: int) -> bool:
    """Brute force: a search from ``start`` over edges some possible letter takes, for one that pays."""
    possible = [e for e in graph.edges if e.source not in graph.terminal_states
                and any(evaluate(e.label, letter) for letter in (LETTERS if letters is None else letters))]
    seen, todo = {start}, [start]
    while todo:
        u = todo.pop()
        for e in (e for e in possible if e.source == u):
            if e.reward > 0:
                return True
            if e.target not in seen:
                seen.add(e.target)
                todo.append(e.target)
    return False


@settings(max_examples=300, deadline=None)
@given(graphs(), st.sampled_from([1e-3, 0.5, 0.9, 0.99]))
def test_achievable_is_graph_reachability_whatever_gamma(drawn, gamma):
    graph, letters = drawn
    expected = {u: reaches_reward(graph, letters, u) for u in range(graph.states) if u not in graph.terminal_states}
    if letters is not None and graph.initial in expected and not expected[graph.initial]:
        with pytest.raises(UnachievableTaskError):
            plan_machine(graph, gamma=gamma, alphabet=letters)
        return
    plan = plan_machine(graph, gamma=gamma, alphabet=letters)
    assert {p.state: p.achievable for p in plan.state_plans if p is not None} == expected
    for p in plan.state_plans:
        if p is not None and p.achievable:  # the skill heads along an edge that still leads to a reward
            edge = graph.edges[p.best_edge]
            assert edge.reward > 0 or (edge.target not in graph.terminal_states and expected[edge.target])


def chain(stages: int) -> Graph:
    """``stages`` stages, each done on ``coffee`` (else the state loops), the last one paying 1."""
    coffee = bx.var("coffee")
    edges = []
    for u in range(stages):
        edges += [Edge(u, u + 1, coffee, 1.0 if u == stages - 1 else 0.0), Edge(u, u, bx.neg(coffee), 0.0)]
    return Graph(("coffee",), 0, stages + 1, frozenset({stages}), tuple(edges))


def test_a_300_stage_task_is_achievable():
    # 0.9 ** 300 is about 1e-14, which an absolute threshold of 1e-12 once called zero.
    plan = plan_machine(chain(300), alphabet=OFFICE_ALPHABET)
    assert plan.unachievable_states() == ()
    assert all(to_string(p.skill) == "coffee" for p in plan.state_plans if p is not None)


def test_a_999_deep_next_warns_of_nothing():
    rm = machine("X " * 999 + "a")
    assert plan_machine(rm).unachievable_states() == ()


def test_a_discount_that_underflows_over_the_machine_is_refused():
    with pytest.raises(InputError, match=r"a reward is 2 stages away .* at least 1\.49e-154"):
        plan_machine(machine(COFFEE), gamma=1e-300)
    plan = plan_machine(machine(COFFEE), gamma=1.5e-154, constraints=["decoration"])
    assert to_string(plan.state_plans[0].skill) == "coffee & !decoration & !@decoration"
    with pytest.raises(InputError, match="a reward is 1001 stages away"):
        plan_machine(chain(1001), gamma=0.49)
    assert plan_machine(chain(1001), gamma=0.5).unachievable_states() == ()


def _with_labels_only(rm: RewardMachine) -> RewardMachine:
    """``rm`` with edges that keep only their labels, as a machine read from a file has."""
    edges = tuple(RMEdge(e.source, e.target, e.label, e.reward) for e in rm.edges)
    return RewardMachine(rm.propositions, rm.initial, rm.states, rm.terminal_states, rm.accepting_states, edges,
                         rm.formula, rm.repeat)


@settings(max_examples=40, deadline=None)
@given(formulas(max_leaves=8), st.none() | st.lists(st.sets(st.sampled_from("abc")), min_size=1, max_size=4))
def test_plans_read_from_guards_are_the_plans_read_from_labels(formula, alphabet):
    rm = reward_machine(translate(formula))
    if rm.initial in rm.terminal_states:
        return
    try:
        expected = plan_machine(_with_labels_only(rm), alphabet=alphabet)
    except UnachievableTaskError:
        with pytest.raises(UnachievableTaskError):
            plan_machine(rm, alphabet=alphabet)
        return
    assert plan_machine(rm, alphabet=alphabet) == expected
