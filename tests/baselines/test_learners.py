"""Each baseline against a hand-solved corridor, and every learner's seeds independent of their batch."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from smc.baselines import (
    CounterfactualQLearning,
    HierarchicalRM,
    LearningConfig,
    QLearning,
    ShapedQLearning,
    machine_values,
    normalised,
    recursive_optimum,
    task_product,
    train,
)
from smc.baselines.hrm import options_of
from tests.baselines.corridor import GAMMA, OPTIMUM, RECURSIVE, AThenB, corridor

LEARNERS = [QLearning, CounterfactualQLearning, ShapedQLearning, HierarchicalRM]
CONFIG = LearningConfig(steps=3000, eval_every=500, max_episode_steps=50, eval_max_steps=50)


def product(*, slip: float = 0.0, tasks: int = 1):
    return task_product(corridor(slip=slip), [AThenB()] * tasks, GAMMA)


def test_the_corridor_is_solved_as_by_hand() -> None:
    solved = product()
    assert solved.optimum == pytest.approx([OPTIMUM])
    assert recursive_optimum(solved) == pytest.approx([RECURSIVE])
    assert machine_values(solved) == pytest.approx([GAMMA, 1.0, 0.0])
    options = options_of(solved)
    assert list(zip(options.source, options.target)) == [(0, 1), (1, 2)]


@pytest.mark.parametrize("learner", [QLearning, CounterfactualQLearning, ShapedQLearning])
def test_flat_learners_converge_to_the_product_optimum(learner) -> None:
    solved = product()
    curves = train(learner(solved, 4, CONFIG), solved, [0, 1, 2, 3], CONFIG)
    assert curves.returns[:, 0] == pytest.approx(0.0)  # nothing learned yet: no reward seen
    assert curves.returns[:, -1, 0] == pytest.approx([OPTIMUM] * 4)


def test_hrm_converges_to_the_recursive_optimum_not_the_product_one() -> None:
    solved = product()
    curves = train(HierarchicalRM(solved, 4, CONFIG), solved, [0, 1, 2, 3], CONFIG)
    assert curves.returns[:, -1, 0] == pytest.approx([RECURSIVE] * 4)
    assert normalised(curves.returns[:, -1], solved)[:, 0] == pytest.approx([RECURSIVE / OPTIMUM] * 4)


def test_counterfactual_updates_learn_in_fewer_steps_than_plain_q_learning() -> None:
    solved = product()
    config = LearningConfig(steps=1500, eval_every=50, max_episode_steps=50, eval_max_steps=50)
    first = {}
    for learner in (QLearning, CounterfactualQLearning):
        curves = train(learner(solved, 8, config), solved, range(8), config)
        reached = np.isclose(curves.returns[:, :, 0].mean(axis=0), OPTIMUM)
        first[learner] = int(np.argmax(reached)) if reached.any() else len(reached)
    assert first[CounterfactualQLearning] < first[QLearning]


@pytest.mark.parametrize("learner", LEARNERS)
def test_several_tasks_are_learned_side_by_side(learner) -> None:
    solved = product(tasks=2)
    curves = train(learner(solved, 2, CONFIG), solved, [0, 1], CONFIG)
    expected = RECURSIVE if learner is HierarchicalRM else OPTIMUM
    assert curves.returns[:, -1] == pytest.approx(np.full((2, 2), expected))


@pytest.mark.parametrize("learner", LEARNERS)
@settings(max_examples=5, deadline=None)
@given(seeds=st.lists(st.integers(0, 2**31), min_size=2, max_size=4, unique=True), slip=st.sampled_from([0.0, 0.2]),
       eval_epsilon=st.sampled_from([0.0, 0.3]))
def test_a_seed_learns_the_same_alone_or_in_a_batch(learner, seeds, slip, eval_epsilon) -> None:
    solved = product(slip=slip)
    config = LearningConfig(steps=300, eval_every=100, max_episode_steps=30, eval_max_steps=30,
                            eval_epsilon=eval_epsilon)
    batch = train(learner(solved, len(seeds), config), solved, seeds, config)
    alone = train(learner(solved, 1, config), solved, seeds[-1:], config)
    assert np.array_equal(batch.returns[-1], alone.returns[0])
    assert np.array_equal(batch.success[-1], alone.success[0])


def test_a_skill_prior_starts_learning_at_its_own_return() -> None:
    solved = product()
    prior = np.zeros((solved.n_machine, solved.n_states, 1, solved.n_actions))
    prior[:, :, 0, 1] = 0.01  # "always go right": optimal from both starts
    curves = train(QLearning(solved, 2, CONFIG, prior=prior), solved, [0, 1], CONFIG)
    assert curves.returns[:, 0, 0] == pytest.approx([OPTIMUM] * 2)
    assert curves.returns[:, -1, 0] == pytest.approx([OPTIMUM] * 2)


@pytest.mark.parametrize("rate", [None, 0.5])
def test_the_hrm_controller_moves_by_its_own_rate_not_the_options(rate) -> None:
    # The reference code's default hrm_lr (0.1) by default: the options' step size
    # is 1.0 on this deterministic corridor, the controller's is not.
    config = CONFIG if rate is None else LearningConfig(**{**vars(CONFIG), "controller_learning_rate": rate})
    solved = product()
    hrm = HierarchicalRM(solved, 1, config)
    assert hrm.step_size == 1.0
    one = np.array([1])
    draws = np.array([[0.99, 0.0, 0.0, 0.0, 0.0, 0.99, 0.0, 0.0, 1.0]])  # greedy; the tie goes right
    hrm.start_episodes(np.array([True]))
    action = hrm.act(np.array([3]), one, np.array([0]), draws)  # wanting b, next to it
    assert action.tolist() == [1]
    hrm.update(np.array([3]), one, action, np.array([4]), np.array([2]), np.array([1.0]), np.array([True]))
    took_b = int(np.flatnonzero(hrm.options.source == 1)[0])
    assert hrm.q_controller[0, 3, took_b] == pytest.approx(0.1 if rate is None else rate)
    assert hrm.q_options[0, 3, took_b, 1] == pytest.approx(1.0 + 1.0)  # reward and R_MAX, in one update
