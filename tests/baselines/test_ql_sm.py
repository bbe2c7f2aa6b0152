"""QL-SM on the thesis' office tasks: it starts at the skill machine's return, never falls below it, ends optimal.

The references are independent of the learner: the product optimum of
:func:`smc.envs.solve` (its ``Q*``, and the normalising optimum), and the
zero-shot skill machine as the benchmark evaluates it.
"""

from __future__ import annotations

import numpy as np
import pytest

from smc.baselines import LearningConfig, QLearning, evaluate, normalised, train
from smc.baselines.ql import policy_values
from smc.bench.methods import ZeroShot, experiment_context
from smc.envs import model_of, solve

TASKS = [("office", "1"), ("office", "3"), ("office-sink", "1"), ("office-sink", "2")]


def ql_sm(suite: str, experiment: str, rows: int, config: LearningConfig):
    context = experiment_context(suite, experiment)
    product = context.product
    return context, QLearning(product, rows, config, prior=(1.0 - product.gamma) * context.skill_values)


@pytest.mark.parametrize(("suite", "experiment"), TASKS)
def test_with_the_optimal_values_the_evaluated_policy_is_optimal(suite: str, experiment: str) -> None:
    config = LearningConfig(steps=0)
    context, learner = ql_sm(suite, experiment, 1, config)
    learner.q[0] = solve(model_of(context.env), context.machines[0], context.product.gamma).q
    returns, _ = evaluate(learner, context.product, 1, config)
    assert normalised(returns, context.product)[0, 0] == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize(("suite", "experiment"), TASKS)
def test_the_zero_shot_value_is_what_the_skill_machine_returns(suite: str, experiment: str) -> None:
    context = experiment_context(suite, experiment)
    product = context.product
    values = policy_values(product, context.skill_values.argmax(axis=-1))
    measured, _ = evaluate(ZeroShot(context), product, 1, LearningConfig(steps=0))
    assert values[product.initials[0], product.starts, 0].mean() == pytest.approx(measured[0, 0], abs=1e-12)


def test_learning_starts_at_the_zero_shot_return_never_falls_below_it_and_ends_optimal() -> None:
    config = LearningConfig(steps=60_000, eval_every=3_000)
    context, learner = ql_sm("office-sink", "1", 2, config)
    product = context.product
    zero_shot, _ = evaluate(ZeroShot(context), product, 1, config)
    curves = train(learner, product, [0, 1], config)
    ratio = normalised(curves.returns, product)[..., 0]  # (seeds, evaluations)
    start = normalised(zero_shot, product)[0, 0]
    # The zero-shot machine's exact ratio is 0.772 here (by policy evaluation: from the starts whose nearest
    # coffee is the sink it ends with nothing); 0.8 only keeps the climb to 1.0 below from being trivial.
    assert start < 0.8
    assert ratio[:, 0] == pytest.approx([start] * 2, abs=1e-12)
    assert ratio.min() >= start - 1e-12
    assert ratio[:, -1] == pytest.approx([1.0] * 2, abs=1e-12)


def test_under_optimistic_values_it_explores_off_the_skill_machine_and_ends_optimal_from_one_start() -> None:
    # Toro Icarte et al.'s settings: epsilon 0.1 from (2, 1) only. Exploring on the zero-started table kept most
    # seeds at the zero-shot return for 300k steps; the optimistic behaviour table must get every seed to 1.
    config = LearningConfig.preset("jair", steps=70_000, eval_every=7_000)
    context = experiment_context("office", "3", config.start)
    product = context.product
    learner = QLearning(product, 2, config, prior=(1.0 - product.gamma) * context.skill_values)
    zero_shot, _ = evaluate(ZeroShot(context), product, 1, config)
    curves = train(learner, product, [0, 1], config)
    ratio = normalised(curves.returns, product)[..., 0]
    start = normalised(zero_shot, product)[0, 0]
    assert start < 0.6  # from (2, 1) the machine's order of coffee and mail is the long one
    assert ratio[:, 0] == pytest.approx([start] * 2, abs=1e-12)
    assert ratio.min() >= start - 1e-12
    assert ratio[:, -1] == pytest.approx([1.0] * 2, abs=1e-12)
    # The evaluated table still under-estimates Q* (the hand-over's premise); the behaviour table over-estimates it.
    optimum = solve(model_of(context.env), context.machines[0], product.gamma).q
    assert (learner.q <= optimum[None] + 1e-9).all()
    behaviour = learner._behaviour.reshape(learner.q.shape)
    assert (behaviour >= optimum[None] - 1e-9).all() and (behaviour > learner.q).any()


def test_without_optimism_the_behaviour_is_algorithm_11_on_the_one_learned_table() -> None:
    config = LearningConfig(steps=3_000, eval_every=1_000)
    context, learner = ql_sm("office", "3", 1, config)
    train(learner, context.product, [0], config)
    keys = learner.keys(np.zeros(1, dtype=np.int64), np.array([context.product.starts[0]]), np.zeros(1, dtype=np.int64))
    s, u, c = np.array([context.product.starts[0]]), np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64)
    expected = np.maximum(context.product.gamma * learner.q.reshape(-1, learner.q.shape[-1])[keys],
                          (1.0 - context.product.gamma) * context.skill_values[0, s[0], 0][None])
    assert learner.values(keys, s, u, c) == pytest.approx(expected, abs=1e-12)
