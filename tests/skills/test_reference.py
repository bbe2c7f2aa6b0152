"""Reference primitives (values by the env's own search) and the measure of learned values against them."""

from __future__ import annotations

from collections import deque
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from smc.envs import make_env
from smc.envs.moving_targets import BOARD, MovingTargetsEnv
from smc.errors import InputError
from smc.logic.parser import parse_label
from smc.pipeline import skill_machine_for_env
from smc.runtime import execute
from smc.skills.reference import ReferencePrimitives, reference_q_max, value_errors

TASKS = Path(__file__).resolve().parents[2] / "tasks" / "moving-targets"


def _distance_to_nearest(agent, objects) -> int:
    """Plain BFS over the board text from the agent to the first object cell."""
    seen, queue = {agent: 0}, deque([agent])
    while queue:
        cell = queue.popleft()
        if cell in objects:
            return seen[cell]
        for dr, dc in ((-1, 0), (0, 1), (1, 0), (0, -1)):
            nxt = (cell[0] + dr, cell[1] + dc)
            if BOARD[nxt[0]][nxt[1]] != "#" and nxt not in seen:
                seen[nxt] = seen[cell] + 1
                queue.append(nxt)
    raise AssertionError("no object reachable")


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_any_object_zero_shot_on_reference_values_walks_a_shortest_path(seed: int) -> None:
    env = make_env("moving-targets", observation="symbolic")
    primitives = ReferencePrimitives.for_env(env)
    sm, _ = skill_machine_for_env(TASKS / "any.ltl", env, bundle_constraints=primitives.constraints)
    env.reset(seed=seed)
    expected = _distance_to_nearest(env.unwrapped.agent, set(env.unwrapped.objects))
    (episode,) = execute(sm, primitives, env, seed=seed, max_steps=50)
    assert episode.success and episode.steps == expected


def test_reference_primitives_need_an_env_that_can_search() -> None:
    with pytest.raises(InputError, match="reference values"):
        ReferencePrimitives.for_env(make_env("office"))


class _Boards(gymnasium.Wrapper):
    """Remembers the board behind every observation it hands out (a pad view shows the whole board)."""

    def __init__(self, env: gymnasium.Env) -> None:
        super().__init__(env)
        self.boards: dict[bytes, tuple] = {}

    def _remember(self, observation):
        self.boards[observation.tobytes()] = (self.env.unwrapped.agent, self.env.unwrapped.objects)
        return observation

    def reset(self, **kwargs):
        observation, info = self.env.reset(**kwargs)
        return self._remember(observation), info

    def step(self, action):
        observation, *rest = self.env.step(action)
        return (self._remember(observation), *rest)


class _Distorted:
    """Primitives that know the reference values and change them by a given function (the metric's input)."""

    def __init__(self, reference: ReferencePrimitives, boards: _Boards, change) -> None:
        self.goals, self.constraints, self.gamma = reference.goals, reference.constraints, reference.gamma
        self.n_actions = reference.n_actions
        self._boards, self._change = boards, change
        self._twin = MovingTargetsEnv(observation="symbolic", view="pad")

    def batch_values(self, observations, violated):
        exact = []
        for observation, c in zip(observations, violated):
            self._twin.set_state(*self._boards.boards[observation.tobytes()])
            exact.append(reference_q_max(self._twin, self.goals, self.constraints, int(c), self.gamma))
        q_max = self._change(np.stack(exact))
        return q_max, np.zeros_like(q_max)


def test_value_errors_measure_how_far_values_are_and_whether_they_pick_the_best_action() -> None:
    env = _Boards(MovingTargetsEnv(observation="symbolic", view="pad"))
    reference = ReferencePrimitives.for_env(env, constraints=("blue", "square"))
    skills = [parse_label("blue | square")]
    exact = value_errors(_Distorted(reference, env, lambda q: q), env, samples=20, skills=skills)
    assert exact.mean_absolute_error == 0 and exact.unreachable_error == 0
    assert exact.optimal_action == 1 and exact.skills == (("blue | square", 1.0),)
    assert all(learned == truth for _, _, _, learned, truth, _ in exact.by_distance)
    shifted = value_errors(_Distorted(reference, env, lambda q: np.where(q.max(axis=2, keepdims=True) > 0, q + 0.1, q)), env, samples=20)
    assert shifted.mean_absolute_error == pytest.approx(0.1) and shifted.optimal_action == 1
    assert [row[:3] for row in shifted.by_distance] == [row[:3] for row in exact.by_distance]
    assert all(learned == pytest.approx(truth + 0.1) for _, _, _, learned, truth, _ in shifted.by_distance)
    backwards = value_errors(_Distorted(reference, env, lambda q: q[..., ::-1]), env, samples=20, skills=skills)
    assert backwards.optimal_action < 1 and backwards.skills[0][1] < 1
    assert backwards.unreachable_error == 0
