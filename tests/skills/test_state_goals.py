"""State goals: label-goal values are their maxima, and composition reads both alike."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings

from smc.envs import make_env
from smc.errors import InputError
from smc.skills import Goal, value_iteration
from smc.skills.compose import compose_fast, skill_values
from smc.skills.goals import ConstraintSpace
from smc.skills.primitives import label_goal_primitives

from .test_compose import expressions


@pytest.fixture(scope="module")
def office_both():
    env = make_env("office")
    return value_iteration(env, ("decoration",)), value_iteration(env, ("decoration",), goals="states")


@settings(max_examples=40, deadline=None)
@given(expression=expressions())
def test_skills_compose_the_same_over_either_goal_axis(office_both, expression):
    labels, states = office_both
    over_labels = skill_values(compose_fast(expression, labels.q_max, labels.q_min, labels.goals))
    over_states = skill_values(compose_fast(expression, states.q_max, states.q_min, states.goals))
    assert np.array_equal(over_labels, over_states)


def test_stochastic_derivation_is_a_lower_bound():
    env = make_env("frozen-lake")
    states, labels = value_iteration(env, goals="states"), value_iteration(env)
    derived = label_goal_primitives(states)
    assert np.all(derived.q_max <= labels.q_max + 1e-6)
    assert np.any(derived.q_max < labels.q_max - 0.1)  # aiming at one hole is not aiming at any hole


def test_goal_json_and_layout():
    goal = Goal(frozenset({"coffee"}), frozenset({"decoration"}), 75)
    assert goal.to_json() == {"state": 75, "labels": ["coffee"], "violated": ["decoration"]}
    assert Goal.from_json(goal.to_json()) == goal and str(goal) == "s75{coffee, @decoration}"
    assert goal.label_goal() == Goal(frozenset({"coffee"}), frozenset({"decoration"}))
    space = ConstraintSpace(("decoration", "office"))
    goals = space.state_goals_of([(9, frozenset({"office"})), (2, frozenset())])
    assert [(g.state, space.index(g.violated)) for g in goals] == [(2, c) for c in range(4)] + [(9, c) for c in range(4)]
    from smc.errors import FormatError

    with pytest.raises(FormatError, match="state: expected a non-negative integer"):
        Goal.from_json({"state": -1, "labels": [], "violated": []})


def test_primitives_refuse_mixed_or_disordered_goal_axes(office_both):
    _, states = office_both
    goals = list(states.goals)
    with pytest.raises(InputError, match="all label goals or all state goals"):
        states.replace(goals=(goals[0], goals[1].label_goal(), *goals[2:]))
    swapped = (goals[1], goals[0], *goals[2:])
    with pytest.raises(InputError, match="violated-index order"):
        states.replace(goals=swapped)
