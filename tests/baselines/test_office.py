"""The baselines on office task 1 against its product optimum and HRM's recursive optimum, HRM's SMDP discount, RS's lead."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from smc.baselines import (
    CounterfactualQLearning,
    HierarchicalRM,
    LearningConfig,
    QLearning,
    ShapedQLearning,
    evaluate,
    fixed_curves,
    normalised,
    recursive_optimum,
    task_product,
    train,
)
from smc.bench.methods import ZeroShot, experiment_context
from tests.baselines.corridor import GAMMA, AThenB, corridor

SEEDS = [0, 1, 2]
# Evaluated only before learning and at the end of the budget (the evaluation costs as much as the learning).
BUDGET = LearningConfig(steps=20_000, eval_every=20_000)


@pytest.fixture(scope="module")
def office():
    return experiment_context("office", "1").product


@pytest.fixture(scope="module")
def final(office) -> dict:
    returns = {}
    for learner in (QLearning, CounterfactualQLearning):
        curves = train(learner(office, len(SEEDS), BUDGET), office, SEEDS, BUDGET)
        assert curves.returns[:, 0, 0] == pytest.approx(0.0)  # nothing learned before the first step
        returns[learner] = curves.returns[:, -1, 0]
    return returns


def test_crm_finds_the_product_optimum_in_a_budget_where_q_learning_does_not(office, final) -> None:
    optimum = office.optimum[0]
    crm, ql = final[CounterfactualQLearning], final[QLearning]
    # The optimum is the product MDP's, by value iteration: a seed whose greedy policy is optimal meets it exactly.
    assert np.isclose(crm, optimum).sum() >= 2
    assert not np.isclose(ql, optimum).any()
    assert (crm <= optimum + 1e-9).all() and (ql <= optimum + 1e-9).all()  # no policy beats the optimum
    assert crm.mean() > ql.mean()


def test_hrm_converges_to_its_recursive_optimum_below_the_product_one(office) -> None:
    recursive, optimum = recursive_optimum(office)[0], office.optimum[0]
    assert recursive < optimum - 0.01  # office task 1 tells the two apart: the nearest coffee is not the best one
    # 30,000 steps: mid-learning (20,000) a seed's half-learned options can even beat the recursive optimum;
    # by 30,000 each option is greedy on its own reward and the controller has settled.
    budget = LearningConfig(steps=30_000, eval_every=30_000)
    curves = train(HierarchicalRM(office, 2, budget), office, SEEDS[:2], budget)
    assert curves.returns[:, -1, 0] == pytest.approx([recursive] * 2)


def test_the_hrm_controller_discounts_the_reward_within_an_option_by_when_it_came() -> None:
    # The semi-MDP target of an option that ran k steps from s: sum_i gamma^i r_i + gamma^k max_o' Q(s', o').
    # From cell 2 wanting b (machine state 1), going right twice reaches b in cell 4 (reward 1 on the 2nd step):
    # target gamma * 1, the episode over; the controller moves half-way there (its rate set to 0.5, from 0).
    solved = task_product(corridor(), [AThenB()], GAMMA)
    config = LearningConfig(steps=10, max_episode_steps=50, eval_max_steps=50, controller_learning_rate=0.5)
    hrm = HierarchicalRM(solved, 1, config)
    one, right = np.array([1]), np.array([1])
    greedy = np.array([[0.99, 0.0, 0.0, 0.0, 0.0, 0.99, 0.0, 0.0, 1.0]])  # no exploration; the tie goes right
    hrm.start_episodes(np.array([True]))
    assert hrm.act(np.array([2]), one, np.array([0]), greedy).tolist() == [1]
    hrm.update(np.array([2]), one, right, np.array([3]), one, np.array([0.0]), np.array([False]))
    took_b = int(np.flatnonzero(hrm.options.source == 1)[0])
    assert hrm.q_controller[0, 2, took_b] == 0.0  # the option is still running: no controller update yet
    assert hrm.act(np.array([3]), one, np.array([0]), greedy).tolist() == [1]
    hrm.update(np.array([3]), one, right, np.array([4]), np.array([2]), np.array([1.0]), np.array([True]))
    assert hrm.q_controller[0, 2, took_b] == pytest.approx(0.5 * GAMMA)
    assert hrm.q_controller[0, 3, took_b] == 0.0  # keyed by where the option began, not where it was


def test_the_value_after_an_option_is_discounted_by_the_options_length() -> None:
    # From cell 1 wanting a (machine state 0), right twice reaches a in cell 3 (no reward), where option "b"
    # is worth V: the target is gamma^2 * V, and the controller moves half-way there (its rate set to 0.5).
    solved = task_product(corridor(), [AThenB()], GAMMA)
    config = LearningConfig(steps=10, max_episode_steps=50, eval_max_steps=50, controller_learning_rate=0.5)
    hrm = HierarchicalRM(solved, 1, config)
    took_a = int(np.flatnonzero(hrm.options.source == 0)[0])
    took_b = int(np.flatnonzero(hrm.options.source == 1)[0])
    worth = 0.8
    hrm.q_controller[0, 3, took_b] = worth
    zero, one, right = np.array([0]), np.array([1]), np.array([1])
    greedy = np.array([[0.99, 0.0, 0.0, 0.0, 0.0, 0.99, 0.0, 0.0, 1.0]])
    hrm.start_episodes(np.array([True]))
    for cell in (1, 2):
        assert hrm.act(np.array([cell]), zero, zero, greedy).tolist() == [1]
        ahead = zero if cell == 1 else one
        hrm.update(np.array([cell]), zero, right, np.array([cell + 1]), ahead, np.array([0.0]), np.array([False]))
    assert hrm.q_controller[0, 1, took_a] == pytest.approx(0.5 * GAMMA**2 * worth)


def test_an_option_that_ends_the_episode_is_worth_only_its_reward() -> None:
    # As above, but cell 3 ends the episode (the machine is still in state 1, wanting b): nothing follows the
    # option there, so its target is its reward, 0, whatever option "b" is worth in cell 3 (as the optimistic
    # initial values say of every state no update has reached).
    solved = task_product(corridor(terminal=(3,)), [AThenB()], GAMMA)
    config = LearningConfig(steps=10, max_episode_steps=50, eval_max_steps=50, controller_learning_rate=0.5,
                            initial_q=2.0)
    hrm = HierarchicalRM(solved, 1, config)
    took_a = int(np.flatnonzero(hrm.options.source == 0)[0])
    zero, one, right = np.array([0]), np.array([1]), np.array([1])
    greedy = np.array([[0.99, 0.0, 0.0, 0.0, 0.0, 0.99, 0.0, 0.0, 1.0]])
    hrm.start_episodes(np.array([True]))
    assert hrm.act(np.array([2]), zero, zero, greedy).tolist() == [1]
    hrm.update(np.array([2]), zero, right, np.array([3]), one, np.array([0.0]), np.array([True]))
    assert hrm.q_controller[0, 2, took_a] == pytest.approx(0.5 * 2.0)  # half-way from 2.0 to 0


def test_reward_shaping_leads_q_learning_early_and_never_beats_the_optimum(office) -> None:
    # Task 1's machine (coffee, then the office) pays 1 on its last edge: by value iteration over the machine
    # alone the potential is 1 one edge from the end, gamma two edges from it, 0 in the two terminal states.
    rs = ShapedQLearning(office, len(SEEDS), LearningConfig(steps=8_000, eval_every=8_000))
    assert sorted(rs.potential.tolist()) == pytest.approx([0.0, 0.0, office.gamma, 1.0])
    budget = LearningConfig(steps=8_000, eval_every=8_000)
    shaped = train(rs, office, SEEDS, budget).returns[:, -1, 0]
    plain = train(QLearning(office, len(SEEDS), budget), office, SEEDS, budget).returns[:, -1, 0]
    # Shaping by phi = v is Q-learning started from v(u) (Wiewiora 2003): progress along the machine is tried
    # first, so after 8,000 steps every RS seed is ahead of every QL seed (measured, seeds 0-2: RS 0.60-0.66 of
    # the optimum, QL 0-0.20; with phi = 0 the two would be equal, with phi = -v RS would trail).
    assert shaped.min() > plain.max()
    assert (shaped <= office.optimum[0] + 1e-9).all()  # no policy beats the product optimum


def test_a_policy_that_learns_nothing_has_flat_curves_and_rows_per_seed(office) -> None:
    # The skill machine's zero-shot policy: greedy on a deterministic model, so one evaluation stands for every
    # step and seed; with evaluation exploration each point is measured (and, seeded, differs from greedy).
    context = experiment_context("office", "1")
    config = LearningConfig(steps=2_000, eval_every=1_000)
    once, _ = evaluate(ZeroShot(context), office, 1, config)
    curves = fixed_curves(ZeroShot(context), office, [3, 4], config)
    assert curves.returns.shape == curves.success.shape == (2, 3, 1) and curves.steps.tolist() == [0, 1_000, 2_000]
    assert np.all(curves.returns == once[0, 0]) and np.all(curves.success == 1.0)
    row = curves.row(1)
    assert row.seeds == (4,) and row.steps is curves.steps and np.array_equal(row.returns, curves.returns[1:])
    exploring = fixed_curves(ZeroShot(context), office, [3, 4], replace(config, eval_epsilon=0.1))
    assert np.all(exploring.returns < once[0, 0])  # a tenth of the steps random: below the greedy return
    # Normalised by the optimum, and 0 (not a division by 0) for a task whose optimum is 0.
    two = replace(office, optimum=np.array([0.0, 2.0]))
    assert normalised(np.array([[0.5, 0.5]]), two).tolist() == [[0.0, 0.25]]
