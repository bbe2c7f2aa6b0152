"""Goals, violated sets and the task-primitive wrapper (Definition 9.1)."""

from __future__ import annotations

import pytest

from smc.envs import make_env
from smc.errors import FormatError, InputError
from smc.logic.parser import parse_label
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
    # c' = c | ((l xor l') & C): entering and leaving a decoration both violate it.
    assert space.step(0, space.bits(set()), space.bits({"decoration"})) == 1
    assert space.step(0, space.bits({"decoration"}), space.bits(set())) == 1
    assert space.step(2, space.bits({"decoration"}), space.bits({"decoration"})) == 2
    with pytest.raises(InputError):
        space.index({"coffee"})
    with pytest.raises(InputError):
        ConstraintSpace(("a", "a"))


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
