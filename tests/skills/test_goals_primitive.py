"""Goals, violated sets and the task-primitive wrapper (Definition 9.1)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from smc.envs import make_env
from smc.errors import FormatError, InputError
from smc.logic.parser import parse_formula, parse_label
from smc.logic.semantics import holds
from smc.skills import (
    PENALTY,
    R_MAX,
    R_MIN,
    ConstraintSpace,
    Goal,
    TaskPrimitive,
    extended_reward,
    order_goals,
)


def test_rewards_and_penalty_values():
    assert (R_MAX, R_MIN, PENALTY) == (1.0, 0.0, -1.0)
    assert PENALTY < R_MIN


def test_goal_order_is_sorted_labels_then_violated():
    goals = [Goal(frozenset({"office"})), Goal(frozenset(), frozenset({"decoration"})), Goal(frozenset()),
             Goal(frozenset({"coffee"}), frozenset({"decoration"})), Goal(frozenset({"coffee"}))]
    ordered = order_goals(goals + goals)
    assert [str(g) for g in ordered] == ["{}", "{@decoration}", "{coffee}", "{coffee, @decoration}", "{office}"]


def test_goal_satisfies_reads_constraints_from_violated():
    skill = parse_label("coffee & !decoration & !@decoration")
    assert Goal(frozenset({"coffee"})).satisfies(skill)
    assert not Goal(frozenset({"coffee"}), frozenset({"decoration"})).satisfies(skill)
    assert not Goal(frozenset({"coffee", "decoration"})).satisfies(skill)


def test_goal_json_round_trip_and_errors():
    goal = Goal(frozenset({"b", "a"}), frozenset({"c"}))
    assert goal.to_json() == {"labels": ["a", "b"], "violated": ["c"]}
    assert Goal.from_json(goal.to_json()) == goal
    for bad in ({"labels": ["a"]}, {"labels": "a", "violated": []}, {"labels": ["a", "a"], "violated": []}, []):
        with pytest.raises(FormatError):
            Goal.from_json(bad)


def test_constraint_space_masks_and_update():
    space = ConstraintSpace(("decoration", "mail"))
    assert space.size == 4
    assert space.bits({"mail", "coffee"}) == 2
    assert space.subset(3) == frozenset({"decoration", "mail"})
    assert space.index({"decoration"}) == 1
    # c' = c | (l' & C): entering a decoration violates it, leaving one does not.
    assert space.step(0, space.bits(set()), space.bits({"decoration"})) == 1
    assert space.step(0, space.bits({"decoration"}), space.bits(set())) == 0
    assert space.step(2, space.bits({"decoration"}), space.bits({"decoration"})) == 3
    with pytest.raises(InputError):
        space.index({"coffee"})
    with pytest.raises(InputError):
        ConstraintSpace(("a", "a"))


_NAMES = ("p", "q", "r", "s")


@given(
    constraints=st.lists(st.sampled_from(_NAMES), unique=True, max_size=3),
    trace=st.lists(st.frozensets(st.sampled_from(_NAMES)), min_size=1, max_size=8),
)
def test_the_violated_set_is_the_constraints_some_step_showed(constraints, trace):
    # trace[0] is the start's labels, trace[1:] the labels each step entered:
    # G !p holds of the trace exactly when no entered state shows p.
    space = ConstraintSpace(tuple(constraints))
    c = 0
    for t in range(1, len(trace)):
        c = space.step(c, space.bits(trace[t - 1]), space.bits(trace[t]))
        shown = {p for p in constraints if any(p in labels for labels in trace[1 : t + 1])}
        assert space.subset(c) == shown
        # ... which is the task's reading: G !p fails on the steps so far.
        assert space.subset(c) == {p for p in constraints if not holds(parse_formula(f"G !{p}"), trace[1 : t + 1])}
    # The array form agrees with the int form, step by step.
    bits = np.array([space.bits(labels) for labels in trace])
    arrays = np.zeros(1, dtype=np.int64)
    for t in range(1, len(trace)):
        arrays = space.step(arrays, bits[t - 1 : t], bits[t : t + 1])
    assert int(arrays[0]) == c


def test_extended_reward():
    here, there = Goal(frozenset({"a"})), Goal(frozenset({"b"}))
    assert extended_reward(here, here, desirable=True) == R_MAX
    assert extended_reward(here, here, desirable=False) == R_MIN
    assert extended_reward(here, there, desirable=True) == PENALTY


def test_task_primitive_spaces_and_termination():
    primitive = TaskPrimitive(make_env("office", start="classic"), ("decoration",), target=parse_label("a"))
    assert primitive.action_space.n == 5 and primitive.terminate_action == 4
    (cell, violated), info = primitive.reset(seed=0)
    assert violated == 0 and info["violated"] == frozenset()
    # Left from (2, 1) enters room A.
    (cell, violated), reward, terminated, _, info = primitive.step(3)
    assert info["labels"] == frozenset({"a"}) and reward == 0.0 and not terminated
    (cell2, _), reward, terminated, _, info = primitive.step(primitive.terminate_action)
    assert terminated and reward == R_MAX and cell2 == cell
    assert info["goal"] == Goal(frozenset({"a"}))
    with pytest.raises(InputError):
        primitive.step(0)  # finished


def test_task_primitive_tracks_violations():
    primitive = TaskPrimitive(make_env("office", start=(3, 1)), ("decoration",))
    primitive.reset(seed=0)
    (_, violated), *_ = primitive.step(1)  # onto the decoration at (4, 1)
    assert violated == 1
    (_, violated), *_ = primitive.step(1)  # off it again: still violated
    assert violated == 1
    *_, info = primitive.step(primitive.terminate_action)
    assert info["goal"] == Goal(frozenset(), frozenset({"decoration"}))


def test_leaving_the_constraint_an_episode_starts_on_violates_nothing():
    primitive = TaskPrimitive(make_env("office", start=(4, 1)), ("decoration",))
    (_, violated), info = primitive.reset(seed=0)
    assert violated == 0 and "decoration" in info["labels"]
    (_, violated), *_ = primitive.step(3)  # off the decoration at (4, 1)
    assert violated == 0
    (_, violated), *_ = primitive.step(1)  # back onto it: now it counts
    assert violated == 1


def test_env_termination_is_a_goal():
    env = make_env("frozen-lake", is_slippery=False)
    primitive = TaskPrimitive(env, ())
    primitive.reset(seed=0)
    _, _, terminated, _, info = primitive.step(1)  # down, then right: into the hole at (1, 1)
    assert not terminated
    _, _, terminated, _, info = primitive.step(2)
    assert terminated and info["goal"] == Goal(frozenset({"hole"}))


def test_task_primitive_refuses_unlabelled_env():
    import gymnasium

    primitive = TaskPrimitive(gymnasium.make("FrozenLake-v1"), ())
    with pytest.raises(InputError, match="labels"):
        primitive.reset(seed=0)
