"""Few-shot learning with a skill machine in the behaviour policy (Algorithm 11).

A task-specific ``Q_T(s, u, a)`` is learned by Q-learning on the product of the
environment and the skill machine. With the skill machine (QL-SM), greedy
actions maximise ``max(gamma * Q_T, (1 - gamma) * delta_Q(u))``, where
``delta_Q(u)`` is the composed skill of machine state ``u`` evaluated at
``(s, c)``: learning starts from the zero-shot behaviour (``Q_T = 0``) and,
as ``Q_T`` grows, hands over to it, so it still converges to the optimum.
Without the machine's skills (plain QL, the baseline) greedy actions maximise
``Q_T`` alone.

The learner steps the environment's :class:`~smc.envs.model.TabularModel`
directly (the product MDP's arrays are built once), which keeps a learning
run of 10^5 steps around a second; it needs a tabular env. Evaluation runs
the greedy policy from every start state at once, in lockstep with numpy.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from smc.envs.model import TabularModel
from smc.envs.solve import product_mdp
from smc.errors import InputError
from smc.runtime.execute import SkillMachineLike, ZeroShotPolicy
from smc.skills.goals import ConstraintSpace
from smc.skills.protocol import SkillPrimitives, TabularSkillPrimitives, require_tabular

__all__ = [
    "FewShotConfig",
    "LearningCurve",
    "FewShotResult",
    "skill_value_table",
    "learn_few_shot",
    "evaluate_greedy",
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
        if self.steps < 0:
            raise InputError(f"learning steps must be non-negative, got {self.steps}")
        if self.learning_rate is not None and not 0.0 < self.learning_rate <= 1.0:
            raise InputError(f"learning rate must be in (0, 1], got {self.learning_rate}")
        if not 0.0 <= self.epsilon <= 1.0:
            raise InputError(f"epsilon must be in [0, 1], got {self.epsilon}")
        for name in ("eval_every", "max_episode_steps", "eval_max_steps", "eval_episodes_per_start"):
            if getattr(self, name) < 1:
                raise InputError(f"{name.replace('_', ' ')} must be positive, got {getattr(self, name)}")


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


@dataclass(frozen=True)
class FewShotResult:
    """What a learning run produces: the curve, the learned ``Q_T`` and its settings."""

    curve: LearningCurve
    q: np.ndarray
    config: FewShotConfig

    def to_json(self) -> dict:
        """The curve and settings as plain JSON values."""
        return {
            "schema": "smc.learning-curve/1",
            "config": asdict(self.config),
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


class _Product:
    """The arrays the learner and the evaluator step through."""

    def __init__(self, model: TabularModel, sm: SkillMachineLike, constraints: tuple[str, ...]) -> None:
        product = product_mdp(model, sm)
        self.next_machine = product.next_machine
        self.reward = product.reward
        self.ends = product.terminal[None, :] | product.env_terminal[:, None]  # (S, U) on entering (s', u')
        self.accepting = product.accepting
        self.successors = product.successors
        self.probabilities = product.probabilities
        self.cumulative = np.cumsum(product.probabilities, axis=2)
        self.deterministic = product.successors.shape[2] == 1
        self.space = ConstraintSpace(constraints)
        self.constraint_bits = self.space.bits_table(model.labels)
        self.starts = np.array(model.start_states, dtype=np.int64)

    def sample(self, s: np.ndarray | int, a: np.ndarray | int, draw: np.ndarray | float):
        """Next states for ``(s, a)`` given uniform draws in [0, 1)."""
        if self.deterministic:
            return self.successors[s, a, 0]
        k = (self.cumulative[s, a] <= np.asarray(draw)[..., None]).sum(axis=-1)
        k = np.minimum(k, self.successors.shape[2] - 1)
        return self.successors[s, a, k]


def evaluate_greedy(
    product: _Product,
    sm: SkillMachineLike,
    choose: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray],
    *,
    max_steps: int,
    episodes_per_start: int,
    rng: np.random.Generator,
) -> tuple[float, float]:
    """Mean discounted return and success rate of a greedy policy, from every start state at once."""
    s = np.repeat(product.starts, episodes_per_start)
    u = np.full_like(s, sm.initial)
    c = np.zeros_like(s)
    alive = np.ones(s.shape, dtype=bool)
    success = np.zeros(s.shape, dtype=bool)
    returns = np.zeros(s.shape)
    discount = 1.0
    for _ in range(max_steps):
        if not alive.any():
            break
        a = choose(s, u, c)
        s2 = product.sample(s, a, rng.random(s.shape))
        u2 = product.next_machine[s2, u]
        returns += np.where(alive, discount * product.reward[s2, u], 0.0)
        discount *= sm.gamma
        ended = product.ends[s2, u2]
        success |= alive & product.accepting[u2]
        c = product.space.stage_step(c, product.constraint_bits[s], product.constraint_bits[s2], u2 == u)
        alive &= ~ended
        s, u = np.where(alive, s2, s), np.where(alive, u2, u)
    return float(returns.mean()), float(success.mean())


def learn_few_shot(
    sm: SkillMachineLike,
    primitives: SkillPrimitives,
    model: TabularModel,
    config: FewShotConfig = FewShotConfig(),
    *,
    on_progress: Callable[[int], None] | None = None,
) -> FewShotResult:
    """Learn ``Q_T(s, u, a)`` for the task of ``sm`` (Algorithm 11) and record a learning curve.

    Args:
        sm: the task's skill machine (its ``gamma`` is the task discount).
        primitives: the env's WVF bundle: its constraints, and with
            ``use_skill_machine`` its tables.
        model: the env's tabular model; its states must be the bundle's.
        config: hyper-parameters.
        on_progress: called with the number of steps done, now and then.

    Raises:
        InputError: primitives that are not tables, or tables of another env.
    """
    if primitives.n_actions != model.n_actions:
        raise InputError(f"bundle is for {primitives.n_actions} actions, the env has {model.n_actions}")
    delta = None
    if config.use_skill_machine:
        table = require_tabular(primitives, "few-shot learning with the skill machine")
        if table.n_states != model.n_states:
            raise InputError(
                f"bundle is for {table.n_states} states x {table.n_actions} actions, "
                f"the env has {model.n_states} x {model.n_actions}"
            )
        delta = (1.0 - sm.gamma) * skill_value_table(sm, table)
    product = _Product(model, sm, primitives.constraints)
    step_size = config.learning_rate if config.learning_rate is not None else (1.0 if product.deterministic else 0.1)
    gamma = sm.gamma
    q = np.zeros((model.n_states, sm.states, model.n_actions))
    rng = np.random.default_rng(config.seed)
    # Evaluation draws from its own stream, so how often the curve is measured
    # never changes what is learned.
    eval_rng = np.random.default_rng(np.random.SeedSequence(config.seed, spawn_key=(1,)))
    n_actions = model.n_actions

    def choose(s: np.ndarray, u: np.ndarray, c: np.ndarray) -> np.ndarray:
        values = gamma * q[s, u]
        if delta is not None:
            values = np.maximum(values, delta[u, s, c])
        return values.argmax(axis=-1)

    def evaluate() -> tuple[float, float]:
        return evaluate_greedy(
            product, sm, choose,
            max_steps=config.eval_max_steps,
            episodes_per_start=config.eval_episodes_per_start,
            rng=eval_rng,
        )

    curve_steps, curve_returns, curve_success = [0], [], []
    value, success = evaluate()
    curve_returns.append(value)
    curve_success.append(success)

    chunk = 4096
    draws = rng.random((chunk, 3))
    drawn = 0
    done = True
    s = u = c = t = 0
    for step in range(1, config.steps + 1):
        if drawn == chunk:
            draws, drawn = rng.random((chunk, 3)), 0
        explore, pick, dice = draws[drawn]
        drawn += 1
        if done:
            s = int(product.starts[int(pick * len(product.starts))])
            u, c, t, done = sm.initial, 0, 0, False
        if explore < config.epsilon:
            scaled = dice * n_actions
            a = min(int(scaled), n_actions - 1)
            # The transition needs a draw independent of the action: the
            # fractional part is uniform on [0, 1) whatever ``a`` is (reusing
            # ``dice`` itself would tie each random action to one successor).
            dice = scaled - a
        else:
            row = gamma * q[s, u]
            if delta is not None:
                row = np.maximum(row, delta[u, s, c])
            best = np.flatnonzero(row == row.max())
            a = int(best[0] if len(best) == 1 else best[int(pick * len(best))])
        s2 = int(product.sample(s, a, dice))
        u2 = int(product.next_machine[s2, u])
        reward = float(product.reward[s2, u])
        ended = bool(product.ends[s2, u2])
        target = reward if ended else reward + gamma * float(q[s2, u2].max())
        q[s, u, a] += step_size * (target - q[s, u, a])
        c = product.space.stage_step(c, int(product.constraint_bits[s]), int(product.constraint_bits[s2]), u2 == u)
        s, u, t = s2, u2, t + 1
        done = ended or t >= config.max_episode_steps
        if step % config.eval_every == 0:
            value, success = evaluate()
            curve_steps.append(step)
            curve_returns.append(value)
            curve_success.append(success)
            if on_progress is not None:
                on_progress(step)
    if config.steps % config.eval_every:  # the curve always ends at the learned Q_T
        value, success = evaluate()
        curve_steps.append(config.steps)
        curve_returns.append(value)
        curve_success.append(success)
        if on_progress is not None:
            on_progress(config.steps)
    q.setflags(write=False)
    curve = LearningCurve(tuple(curve_steps), tuple(curve_returns), tuple(curve_success))
    return FewShotResult(curve=curve, q=q, config=config)
