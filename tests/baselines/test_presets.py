"""The presets are their sources' settings, and each setting does what those sources do."""

from __future__ import annotations

import numpy as np
import pytest

from smc.baselines import HierarchicalRM, LearningConfig, QLearning, task_product, train
from smc.bench.methods import experiment_context
from smc.envs import make_env, model_of, solve
from smc.errors import InputError
from tests.baselines.corridor import GAMMA, AThenB, corridor


def test_the_presets_are_their_sources_settings() -> None:
    assert LearningConfig.preset("smc") == LearningConfig()
    thesis = LearningConfig.preset("thesis")  # Table B.1
    assert (thesis.epsilon, thesis.eval_epsilon, thesis.steps) == (0.5, 0.1, 400_000)
    jair = LearningConfig.preset("jair")  # rl_agents/*/defaults.py and the office env of reward_machines
    assert (jair.initial_q, jair.learning_rate, jair.controller_learning_rate, jair.epsilon) == (2.0, 0.5, 0.5, 0.1)
    assert (jair.start, jair.task_order) == ("classic", "cycle")
    assert LearningConfig.preset("jair", epsilon=0.3).epsilon == 0.3
    with pytest.raises(InputError, match="no preset 'paper'"):
        LearningConfig.preset("paper")
    with pytest.raises(InputError, match="task order must be one of uniform, cycle"):
        LearningConfig(task_order="random")


def test_optimistic_values_start_every_baseline_table_but_not_ql_sm() -> None:
    product = task_product(corridor(), [AThenB()], GAMMA)
    config = LearningConfig(initial_q=2.0)
    assert (QLearning(product, 1, config).q == 2.0).all()
    hrm = HierarchicalRM(product, 1, config)
    assert (hrm.q_options == 2.0).all() and (hrm.q_controller == 2.0).all()
    prior = np.zeros((product.n_machine, product.n_states, 1, product.n_actions))
    assert (QLearning(product, 1, config, prior=prior).q == 0.0).all()


class Recording(QLearning):
    """Q-learning that records the machine state each episode starts in."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.begun: list[int] = []
        self._fresh = np.zeros(1, dtype=bool)

    def start_episodes(self, fresh: np.ndarray) -> None:
        self._fresh = fresh

    def act(self, s, u, c, draws):
        if self._fresh[0]:
            self.begun.append(int(u[0]))
            self._fresh = np.zeros(1, dtype=bool)
        return super().act(s, u, c, draws)


@pytest.mark.parametrize("order", ["cycle", "uniform"])
def test_tasks_taken_in_turn_alternate_and_drawn_ones_do_not(order: str) -> None:
    product = task_product(corridor(), [AThenB()] * 3, GAMMA)
    config = LearningConfig(steps=400, eval_every=400, max_episode_steps=5, eval_max_steps=5, task_order=order)
    learner = Recording(product, 1, config)
    train(learner, product, [0], config)
    tasks = [int(product.task_of[u]) for u in learner.begun]
    assert len(tasks) > 20
    in_turn = tasks == [i % 3 for i in range(len(tasks))]
    assert in_turn == (order == "cycle")


def test_the_classic_start_is_the_reference_codes_2_1_and_the_optimum_is_from_there() -> None:
    context = experiment_context("office", "1", "classic")
    model = model_of(make_env("office", start="classic"))
    assert len(context.product.starts) == 1 and context.env.unwrapped.layout.classic_start == (2, 1)
    assert context.product.optimum == pytest.approx([solve(model, context.machines[0], context.product.gamma).mean_value])
    assert context.product.optimum[0] != pytest.approx(experiment_context("office", "1").product.optimum[0])
