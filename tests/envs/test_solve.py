"""The optimal solver against the published office solutions and hand-checked models."""

from __future__ import annotations

import numpy as np
import pytest

from smc.envs import TabularModel, make_env, model_of, solve
from smc.errors import InputError, SmcError

from .machines import (
    AP,
    And,
    ExplicitMachine,
    F,
    G,
    Not,
    Or,
    U,
    X,
    coffee_and_mail,
    ltlf_machine,
    sequence,
)

GAMMA = 0.9


def _office_model(name: str = "office", **kwargs: object) -> TabularModel:
    model = model_of(make_env(name, **kwargs))
    assert model is not None
    return model


@pytest.fixture(scope="module")
def office() -> TabularModel:
    return _office_model(start="classic")


@pytest.fixture(scope="module")
def office_everywhere() -> TabularModel:
    return _office_model()


def _hand_machines(model: TabularModel) -> dict[str, ExplicitMachine]:
    alphabet = set(model.labels)
    return {
        "coffee then office": ExplicitMachine(0, sequence("coffee", "office"), alphabet),
        "mail then office": ExplicitMachine(0, sequence("mail", "office"), alphabet),
        "coffee and mail then office": ExplicitMachine(frozenset(), coffee_and_mail, alphabet),
        "patrol a b c d": ExplicitMachine(0, sequence("a", "b", "c", "d"), alphabet),
    }


def _then(*names: str) -> object:
    """F (p1 & X F (p2 & X F ...))."""
    formula = F(AP(names[-1]))
    for name in reversed(names[:-1]):
        formula = F(And(AP(name), X(formula)))
    return formula


SAFE = G(Not("decoration"))
TASKS = {
    "coffee then office": And(_then("coffee", "office"), SAFE),
    "mail then office": And(_then("mail", "office"), SAFE),
    "coffee and mail then office": And(Or(_then("coffee", "mail", "office"), _then("mail", "coffee", "office")), SAFE),
    "patrol a b c d": And(_then("a", "b", "c", "d"), SAFE),
}

# TASKS.md task 4 exactly as reconstructed there, built from the inside out:
# F (mail & X F (office & X (mail_left U (!mail_left & office & X COFFEE)))) & G !decoration
# COFFEE = F (coffee & X F (office & X (people U (!people & office & X PATROL))))
# PATROL = F (a & X F (b & X F (c & X F (d & X F a))))
PATROL = _then("a", "b", "c", "d", "a")
COFFEE_PHASE = F(
    And(AP("coffee"), X(F(And(AP("office"), X(U(AP("people"), And(Not("people"), AP("office"), X(PATROL))))))))
)
MAIL_PHASE = U(AP("mail_left"), And(Not("mail_left"), AP("office"), X(COFFEE_PHASE)))
TASK_4 = And(F(And(AP("mail"), X(F(And(AP("office"), X(MAIL_PHASE)))))), SAFE)

PUBLISHED = {"coffee then office": 15, "mail then office": 29, "coffee and mail then office": 29, "patrol a b c d": 30}


@pytest.mark.parametrize("task", PUBLISHED)
def test_published_shortest_solutions_from_the_classic_start(office: TabularModel, task: str) -> None:
    solution = solve(office, _hand_machines(office)[task], GAMMA)
    (steps,) = solution.steps
    assert steps == PUBLISHED[task]
    assert solution.values[0] == pytest.approx(GAMMA ** (steps - 1))
    assert solution.success[0] == 1.0


@pytest.mark.parametrize("task", PUBLISHED)
def test_optimal_policy_achieves_the_task_in_the_env(office: TabularModel, task: str) -> None:
    machine = _hand_machines(office)[task]
    solution = solve(office, machine, GAMMA)
    env = make_env("office", start="classic")
    obs, _ = env.reset(seed=0)
    u, steps = machine.initial, 0
    while u not in machine.terminal_states and steps < 100:
        obs, _, _, _, info = env.step(int(solution.policy[obs, u]))
        u, reward = machine.step(u, info["labels"])
        steps += 1
        assert "decoration" not in info["labels"]
    assert u in machine.accepting_states and reward == 1.0 and steps == PUBLISHED[task]


@pytest.mark.parametrize("task", PUBLISHED)
def test_progression_machines_agree_with_hand_written_ones(office_everywhere: TabularModel, task: str) -> None:
    hand = solve(office_everywhere, _hand_machines(office_everywhere)[task], GAMMA)
    oracle = solve(office_everywhere, ltlf_machine(TASKS[task], set(office_everywhere.labels)), GAMMA)
    assert hand.steps == oracle.steps and None not in hand.steps
    np.testing.assert_allclose(hand.values, oracle.values)


def test_values_cover_every_start_state(office_everywhere: TabularModel) -> None:
    solution = solve(office_everywhere, _hand_machines(office_everywhere)["coffee then office"], GAMMA)
    assert solution.start_states == office_everywhere.start_states
    assert solution.values.shape == solution.success.shape == (94,)
    assert solution.q.shape == (108, 4, 4)
    assert solution.mean_value == pytest.approx(np.mean([GAMMA ** (k - 1) for k in solution.steps]))


@pytest.fixture(scope="module")
def office_long() -> TabularModel:
    return _office_model("office-long", start="classic")


def test_long_task_4_is_solvable_with_the_default_letters_and_people(office_long: TabularModel) -> None:
    machine = ltlf_machine(TASK_4, set(office_long.labels))
    solution = solve(office_long, machine, GAMMA)
    assert solution.success[0] == 1.0
    assert solution.steps == (115,)
    env = make_env("office-long", start="classic")
    obs, _ = env.reset(seed=0)
    u = machine.initial
    for _ in range(115):
        obs, _, _, _, info = env.step(int(solution.policy[obs, u]))
        u, _ = machine.step(u, info["labels"])
    assert u in machine.accepting_states
    assert (info["letters_waiting"], info["people_waiting"]) == (0, 0)


def test_long_task_4_is_unsatisfiable_with_a_single_letter() -> None:
    model = _office_model("office-long", start="classic", letters=1)
    solution = solve(model, ltlf_machine(TASK_4, set(model.labels)), GAMMA)
    assert solution.steps == (None,) and solution.success[0] == 0.0 and solution.values[0] == 0.0


def test_the_sink_forces_the_far_coffee(office: TabularModel) -> None:
    sink = _office_model("office-sink", start="classic")
    plain = solve(office, _hand_machines(office)["coffee then office"], GAMMA)
    trapped = solve(sink, _hand_machines(sink)["coffee then office"], GAMMA)
    assert plain.steps == (15,) and trapped.steps == (15,), "the classic optimum uses the coffee at (3, 6)"
    other = _office_model("office-sink", start="classic", sink=(3, 6))
    detour = solve(other, _hand_machines(other)["coffee then office"], GAMMA)
    assert detour.steps[0] > 15 and detour.success[0] == 1.0


def test_greedy_worst_case_task_of_the_sink_experiment_is_solvable() -> None:
    sink = _office_model("office-sink")
    formula = And(F(AP("office")), U(Not("office"), AP("coffee")))
    solution = solve(sink, ltlf_machine(formula, set(sink.labels)), GAMMA)
    assert np.all(solution.success == 1.0) and None not in solution.steps


def _goal_machine(alphabet: set[frozenset[str]]) -> ExplicitMachine:
    return ExplicitMachine(0, lambda key, labels: "accept" if "goal" in labels else key, alphabet)


def test_frozen_lake_without_ice_takes_six_steps() -> None:
    model = model_of(make_env("frozen-lake", is_slippery=False))
    assert model is not None and model.successors.deterministic
    solution = solve(model, _goal_machine(set(model.labels)), GAMMA)
    assert solution.steps == (6,) and solution.values[0] == pytest.approx(GAMMA**5)


def test_slippery_frozen_lake_has_no_guaranteed_step_count() -> None:
    model = model_of(make_env("frozen-lake"))
    assert model is not None and not model.successors.deterministic
    solution = solve(model, _goal_machine(set(model.labels)), GAMMA)
    assert solution.steps == (None,)
    assert 0.0 < solution.values[0] < solution.success[0] < 1.0


def _toy_model() -> TabularModel:
    """0 start, 1 goal, 2 a terminal trap. Action 0: coin flip between the
    goal and staying; action 1: the goal with 0.9, the trap with 0.1."""
    transitions = np.zeros((3, 2, 3))
    transitions[0, 0, [0, 1]] = 0.5
    transitions[0, 1, [1, 2]] = [0.9, 0.1]
    transitions[1, :, 1] = transitions[2, :, 2] = 1.0
    return TabularModel(
        transitions=transitions,
        labels=(frozenset(), frozenset({"goal"}), frozenset({"trap"})),
        start_states=(0,),
        terminal=np.array([False, False, True]),
        propositions=("goal", "trap"),
    )


def test_stochastic_values_success_and_steps_by_hand() -> None:
    model = _toy_model()
    solution = solve(model, _goal_machine(set(model.labels)), GAMMA)
    # Retrying is worth 0.5 / (1 - 0.45) = 0.909 > 0.9 for the risky move.
    assert solution.values[0] == pytest.approx(0.5 / (1 - 0.5 * GAMMA))
    assert solution.policy[0, 0] == 0
    assert solution.success[0] == pytest.approx(1.0)
    assert solution.steps == (None,)
    assert np.all(solution.q[2] == 0.0), "no value in a terminal env state"


def test_guaranteed_steps_in_a_stochastic_model() -> None:
    transitions = np.zeros((3, 1, 3))
    transitions[0, 0, [1, 2]] = 0.5  # either way the goal is two steps away
    transitions[1, 0, 2] = transitions[2, 0, 2] = 1.0
    model = TabularModel(
        transitions=transitions,
        labels=(frozenset(), frozenset(), frozenset({"goal"})),
        start_states=(0,),
        terminal=np.zeros(3, dtype=bool),
        propositions=("goal",),
    )
    assert solve(model, _goal_machine(set(model.labels)), GAMMA).steps == (2,)


def test_a_machine_that_starts_accepted_needs_no_steps(office: TabularModel) -> None:
    machine = ExplicitMachine("accept", lambda key, labels: key, set(office.labels))
    solution = solve(office, machine, GAMMA)
    assert solution.steps == (0,) and solution.success[0] == 1.0 and solution.values[0] == 0.0


@pytest.mark.parametrize("gamma", [0.0, 1.0, -0.5, 1.5])
def test_gamma_must_be_a_proper_discount(office: TabularModel, gamma: float) -> None:
    with pytest.raises(InputError, match="gamma"):
        solve(office, _hand_machines(office)["coffee then office"], gamma)


class _Broken:
    initial = 0
    states = 2
    terminal_states = frozenset({1})
    accepting_states = frozenset({1})

    def step(self, state: int, labels: frozenset[str]) -> tuple[int, float]:
        return 5, 0.0


def test_a_machine_stepping_out_of_range_is_reported(office: TabularModel) -> None:
    with pytest.raises(SmcError, match=r"step\(0"):
        solve(office, _Broken(), GAMMA)


def test_accepting_states_must_be_terminal(office: TabularModel) -> None:
    broken = _Broken()
    broken.terminal_states = frozenset()  # type: ignore[misc]
    with pytest.raises(InputError, match="accepting states must be terminal"):
        solve(office, broken, GAMMA)
