"""Small contracts of the baselines: config errors, terminal targets, stopped runs, progress, evaluation exploration."""

from __future__ import annotations

import numpy as np
import pytest

from smc.baselines import LearningConfig, QLearning, evaluate, task_product, train
from smc.baselines.learner import generators
from smc.errors import InputError
from tests.baselines.corridor import GAMMA, AThenB, corridor

CONFIG = LearningConfig(steps=1000, eval_every=100, max_episode_steps=50, eval_max_steps=50)


def product():
    return task_product(corridor(), [AThenB()], GAMMA)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"learning_rate": 0.0}, r"^learning rate must be in \(0, 1\], got 0.0"),
        ({"controller_learning_rate": 1.5}, r"^controller learning rate must be in \(0, 1\], got 1.5"),
        ({"eval_every": 0}, r"^eval every must be positive, got 0"),
        ({"max_episode_steps": 0}, r"^max episode steps must be positive, got 0"),
        ({"eval_episodes_per_start": -1}, r"^eval episodes per start must be positive, got -1"),
    ],
)
def test_bad_settings_are_named_in_words(change, message) -> None:
    with pytest.raises(InputError, match=message):
        LearningConfig(**change)


def test_a_transition_that_ends_the_episode_is_worth_only_its_reward() -> None:
    # Optimistic values 2.0 everywhere: a target that bootstrapped would be 1 + gamma * 2.0, not 1.
    solved = product()
    config = LearningConfig(steps=10, initial_q=2.0, learning_rate=1.0)
    ql = QLearning(solved, 1, config)
    s, want_b, right = np.array([3]), np.array([1]), np.array([1])
    ql.act(s, want_b, np.array([0]), np.array([[0.99] + [0.0] * 6 + [0.0, 1.0]]))  # greedy: update learns here
    ql.update(s, want_b, right, np.array([4]), np.array([2]), np.array([1.0]), np.array([True]))
    assert ql.q[0, 3, 1, 1] == 1.0
    # One that goes on does bootstrap: from cell 2 to 3, still wanting b, reward 0.
    ql.act(np.array([2]), want_b, np.array([0]), np.array([[0.99] + [0.0] * 6 + [0.0, 1.0]]))
    ql.update(np.array([2]), want_b, right, s, want_b, np.array([0.0]), np.array([False]))
    assert ql.q[0, 2, 1, 1] == pytest.approx(GAMMA * 2.0)


def test_a_stopped_run_ends_with_an_evaluation_of_what_it_learned_then() -> None:
    solved = product()
    seeds = [3, 7]
    polls = []

    def should_stop() -> bool:  # polled every 256 steps: stop at the second poll, step 512
        polls.append(1)
        return len(polls) == 2

    stopped = train(QLearning(solved, 2, CONFIG), solved, seeds, CONFIG, should_stop=should_stop)
    full = train(QLearning(solved, 2, CONFIG), solved, seeds, CONFIG)
    # 511 steps were learned: what a run of exactly 511 steps measures last.
    short_config = LearningConfig(**{**vars(CONFIG), "steps": 511})
    short = train(QLearning(solved, 2, short_config), solved, seeds, short_config)
    assert stopped.seeds == (3, 7)
    assert stopped.steps.tolist() == [0, 100, 200, 300, 400, 500, 511]
    assert stopped.returns.shape == stopped.success.shape == (2, 7, 1)
    assert np.array_equal(stopped.returns[:, :6], full.returns[:, :6])
    assert np.array_equal(stopped.success[:, :6], full.success[:, :6])
    assert short.steps.tolist() == stopped.steps.tolist()
    assert np.array_equal(stopped.returns, short.returns)
    assert np.array_equal(stopped.success, short.success)


def test_a_run_stopped_just_after_an_evaluation_does_not_repeat_it() -> None:
    solved = product()
    config = LearningConfig(**{**vars(CONFIG), "eval_every": 255})
    stopped = train(QLearning(solved, 1, config), solved, [0], config, should_stop=lambda: True)  # at step 256
    assert stopped.seeds == (0,)
    assert stopped.steps.tolist() == [0, 255]
    assert stopped.returns.shape == (1, 2, 1)


def test_progress_is_reported_with_the_steps_done_after_each_evaluation() -> None:
    solved = product()
    seen: list = []
    train(QLearning(solved, 1, CONFIG), solved, [0], CONFIG, on_progress=seen.append)
    assert seen == list(range(100, 1001, 100))
    assert all(type(step) is int for step in seen)


def uniform_random_return(solved, horizon: int) -> float:
    """The expected return of the uniformly random policy within ``horizon`` steps, by backward induction."""
    values = np.zeros((solved.n_states, solved.n_machine))  # worth of (s, u) with k steps left
    for _ in range(horizon):
        updated = np.zeros_like(values)
        for s in range(solved.n_states):
            for u in range(solved.n_machine):
                if solved.terminal[u] or solved.env_terminal[s]:
                    continue
                for a in range(solved.n_actions):
                    s2 = int(solved.successors[s, a, 0])  # a deterministic corridor
                    u2 = int(solved.next_machine[s2, u])
                    later = 0.0 if solved.ends[s2, u2] else values[s2, u2]
                    updated[s, u] += (solved.reward[s2, u] + GAMMA * later) / solved.n_actions
        values = updated
    return float(np.mean([values[s, solved.initials[0]] for s in solved.starts]))


def test_evaluation_exploring_every_step_returns_what_the_uniformly_random_policy_does() -> None:
    # With eval_epsilon 1 the greedy policy is never followed: every action is uniform over both.
    solved = product()
    horizon, rows = 12, 4000
    config = LearningConfig(eval_epsilon=1.0, eval_max_steps=horizon)
    expected = uniform_random_return(solved, horizon)
    assert 0.1 < expected < 0.5  # always-left never reaches b: a walk that could not go right would return 0
    returns, _ = evaluate(QLearning(solved, rows, config), solved, rows, config, generators(range(rows)))
    # Each row's return is a mean of two episodes' returns in [0, 1]: variance at most 1/8, so the mean over
    # 4000 rows has a standard deviation at most sqrt(1 / 32000) < 0.0056; 0.03 is over 5 of them. An
    # evaluation that cut random walks at a revisited state (a cycle check) would fall well below.
    assert returns.mean() == pytest.approx(expected, abs=0.03)
