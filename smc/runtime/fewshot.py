"""Few-shot learning with a skill machine in the behaviour policy (Algorithm 11).

A task-specific ``Q_T(s, u, a)`` is learned by Q-learning on the product of the
environment and the skill machine. With the skill machine (QL-SM), the
behaviour policy maximises ``max(gamma * Q_T, (1 - gamma) * delta_Q(u))``,
where ``delta_Q(u)`` is the composed skill of machine state ``u`` evaluated
at ``(s, c)``; the curve measures the skill machine's own policy, handing
over to ``Q_T``'s greedy action wherever ``Q_T`` promises more than the skill
machine achieves: it starts at the zero-shot return (``Q_T = 0``) and
converges to the optimum (docs/THEORY.md section 8). Without the machine's
skills (plain QL, the baseline) greedy actions maximise ``Q_T`` alone.

The learning itself is :mod:`smc.baselines`' Q-learner
(:class:`~smc.baselines.ql.QLearning`, with the skill values as its prior)
for one seed: the one implementation ``smc run --learn`` and ``smc bench``
share. It steps the env's :class:`~smc.envs.model.TabularModel` directly, so
it needs a tabular env; evaluation runs the greedy policy from every start
state at once.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol

import numpy as np

from smc.baselines.config import LearningConfig
from smc.baselines.learner import train
from smc.baselines.product import task_product
from smc.baselines.ql import QLearning
from smc.envs.model import TabularModel
from smc.errors import InputError
from smc.runtime.execute import SkillMachineLike, ZeroShotPolicy
from smc.skills.protocol import SkillPrimitives, TabularSkillPrimitives, require_tabular

__all__ = [
    "FewShotConfig",
    "LearningCurve",
    "LearningSettings",
    "FewShotResult",
    "skill_value_table",
    "learn_few_shot",
    "learn_few_shot_seeds",
]


@dataclass(frozen=True)
class FewShotConfig:
    """Hyper-parameters of few-shot Q-learning (defaults follow the paper where it says)."""

    steps: int = 100_000
    """Environment steps of learning."""
    learning_rate: float | None = None
    """Q-learning step size; ``None`` picks 1.0 for deterministic models (exact
    in one update) and 0.1 for stochastic ones (the paper does not state one)."""
    epsilon: float = 0.5
    """Exploration rate of the epsilon-greedy behaviour policy (the paper's 0.5)."""
    eval_every: int = 1_000
    """Evaluate the greedy policy every this many steps (and once before learning,
    and once after the last step when ``steps`` is not a multiple)."""
    max_episode_steps: int = 1_000
    """Learning episodes are cut after this many steps (the office's time limit)."""
    eval_max_steps: int = 200
    """Evaluation episodes are cut after this many steps."""
    eval_episodes_per_start: int = 1
    """Evaluation episodes from each start state (more for stochastic envs)."""
    use_skill_machine: bool = True
    """QL-SM when true; plain Q-learning on the product MDP (the baseline) when false."""
    seed: int = 0
    """Seed of the learner's random stream."""

    def __post_init__(self) -> None:
        self.learning()  # the learner's own checks

    @property
    def evaluation(self) -> str:
        """What a curve point is measured over, for people."""
        return "every start state"

    def learning(self) -> LearningConfig:
        """The shared learner's hyper-parameters."""
        return LearningConfig(
            steps=self.steps, epsilon=self.epsilon, learning_rate=self.learning_rate, eval_every=self.eval_every,
            max_episode_steps=self.max_episode_steps, eval_max_steps=self.eval_max_steps,
            eval_episodes_per_start=self.eval_episodes_per_start,
        )


@dataclass(frozen=True)
class LearningCurve:
    """Greedy-policy performance measured during learning.

    Attributes:
        steps: environment steps of learning before each evaluation.
        mean_return: mean discounted return over the evaluation episodes.
        success_rate: fraction of evaluation episodes that reached acceptance.
    """

    steps: tuple[int, ...]
    mean_return: tuple[float, ...]
    success_rate: tuple[float, ...]

    def steps_to_reach(self, target: float) -> int | None:
        """The first evaluated step count whose mean return is at least ``target``."""
        for steps, value in zip(self.steps, self.mean_return):
            if value >= target:
                return steps
        return None

    def to_csv(self) -> str:
        """``steps,mean_return,success_rate`` lines with a header."""
        rows = ["steps,mean_return,success_rate"]
        rows += [f"{s},{r!r},{p!r}" for s, r, p in zip(self.steps, self.mean_return, self.success_rate)]
        return "\n".join(rows) + "\n"


class LearningSettings(Protocol):
    """What the report reads of a learning run's settings, tabular (:class:`FewShotConfig`) or deep."""

    @property
    def steps(self) -> int:
        """The learning budget."""
        ...

    @property
    def evaluation(self) -> str:
        """What each point of the curve is measured over, for people."""
        ...


@dataclass(frozen=True)
class FewShotResult:
    """What a learning run produces: the curve, the learned ``Q_T`` and its settings.

    ``q`` is the table ``Q_T(s, u, a)``, or None where ``Q_T`` is a network
    (:mod:`smc.runtime.deep_fewshot`, whose config is a ``DeepFewShotConfig``);
    then ``policy`` is the learned greedy policy instead.
    """

    curve: LearningCurve
    q: np.ndarray | None
    config: LearningSettings
    interrupted: bool = False
    """``should_stop`` ended learning before ``config.steps``; the curve ends at the steps learned."""
    policy: Callable[[Any, int, int], int] | None = None
    """Where ``Q_T`` is a network: its greedy env action at (observation, machine state, violated-set index)."""

    @property
    def steps(self) -> int:
        """The steps actually learned (``config.steps`` unless interrupted)."""
        return self.curve.steps[-1]

    def to_json(self) -> dict:
        """The curve and settings as plain JSON values."""
        return {
            "schema": "smc.learning-curve/1",
            "config": dict(vars(self.config)),  # a flat dataclass of either kind
            "steps": list(self.curve.steps),
            "mean_return": list(self.curve.mean_return),
            "success_rate": list(self.curve.success_rate),
        }


def skill_value_table(sm: SkillMachineLike, primitives: TabularSkillPrimitives) -> np.ndarray:
    """``delta_Q(u)((s, c), a)`` for every machine state: float64 ``(U, S, K, A)``.

    The executor's own tables (:class:`~smc.runtime.execute.ZeroShotPolicy`),
    stacked; terminal machine states get zeros (no skill is asked of them).
    """
    policy = ZeroShotPolicy(sm, primitives)
    table = np.zeros((sm.states, primitives.n_states, primitives.n_violated, primitives.n_actions))
    for u, values in policy.value_tables.items():
        table[u] = values
    return table


def learn_few_shot(
    sm: SkillMachineLike,
    primitives: SkillPrimitives,
    model: TabularModel,
    config: FewShotConfig = FewShotConfig(),
    *,
    on_progress: Callable[[int], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> FewShotResult:
    """Learn ``Q_T(s, u, a)`` for the task of ``sm`` (Algorithm 11) and record a learning curve.

    Args:
        sm: the task's skill machine (its ``gamma`` is the task discount).
        primitives: the env's WVF bundle: its constraints, and with
            ``use_skill_machine`` its tables.
        model: the env's tabular model; its states must be the bundle's.
        config: hyper-parameters (``config.seed`` seeds the learner).
        on_progress: called with the number of steps done, now and then.
        should_stop: polled every few hundred steps (Ctrl-C); True ends
            learning, and the curve ends with an evaluation of what was learned.

    Raises:
        InputError: primitives that are not tables, or tables of another env.
    """
    (result,) = learn_few_shot_seeds(
        sm, primitives, model, config, [config.seed], on_progress=on_progress, should_stop=should_stop
    )
    return result


def learn_few_shot_seeds(
    sm: SkillMachineLike,
    primitives: SkillPrimitives,
    model: TabularModel,
    config: FewShotConfig,
    seeds: Sequence[int],
    *,
    on_progress: Callable[[int], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> list[FewShotResult]:
    """:func:`learn_few_shot` for several seeds at once, vectorised: each result is what that seed gives alone.

    ``config.seed`` is ignored; each result's config carries its own seed.
    """
    if primitives.n_actions != model.n_actions:
        raise InputError(f"bundle is for {primitives.n_actions} actions, the env has {model.n_actions}")
    prior = None
    if config.use_skill_machine:
        table = require_tabular(primitives, "few-shot learning with the skill machine")
        if table.n_states != model.n_states:
            raise InputError(
                f"bundle is for {table.n_states} states x {table.n_actions} actions, "
                f"the env has {model.n_states} x {model.n_actions}"
            )
        prior = (1.0 - sm.gamma) * skill_value_table(sm, table)
    product = task_product(model, [sm], sm.gamma, constraints=primitives.constraints)
    learning = config.learning()
    learner = QLearning(product, len(seeds), learning, prior=prior)
    curves = train(learner, product, seeds, learning, on_progress=on_progress, should_stop=should_stop)
    learner.q.setflags(write=False)
    results = []
    for row, seed in enumerate(seeds):
        curve = LearningCurve(
            tuple(int(s) for s in curves.steps),
            tuple(float(r) for r in curves.returns[row, :, 0]),
            tuple(float(p) for p in curves.success[row, :, 0]),
        )
        results.append(FewShotResult(curve=curve, q=learner.q[row], config=replace(config, seed=int(seed)),
                                     interrupted=curve.steps[-1] < config.steps))
    return results
