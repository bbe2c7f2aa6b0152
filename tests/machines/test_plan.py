"""Planning over reward machines: values, skills, alphabet pruning."""

from __future__ import annotations

import itertools

import pytest

from smc.automata import translate
from smc.errors import InputError, UnachievableTaskError
from smc.logic import parse_formula
from smc.logic.boolexpr import evaluate, to_string
from smc.machines.plan import plan_machine, unavoidable
from smc.machines.reward import reward_machine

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
