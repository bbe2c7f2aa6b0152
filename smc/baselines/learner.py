"""The training loop every tabular method shares, vectorised over seeds.

One call trains one method on one :class:`~smc.baselines.product.TaskProduct`
for a batch of seeds at once: each seed is a row of every array, its own
agent, Q-tables and random stream, and every numpy operation touches all
rows together. A seed's results depend only on its own stream (elementwise
operations are exact), so a seed learns exactly the same whether it runs
alone, in a batch of 25, on another process or on another machine: what lets
``smc bench`` split a grid over jobs and still be reproducible bit for bit.

Per step, for every row: start an episode where the last one ended (a start
state and, with several tasks, a task drawn uniformly), let the method act,
step the env's model and the machine, let the method learn from the
transition, and every ``eval_every`` steps measure the greedy policy with
:func:`smc.baselines.evaluate.evaluate`. A method is a :class:`Learner`:
what it does at each of those points is the only thing that differs.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from smc.baselines.product import TaskProduct
from smc.errors import InputError

__all__ = [
    "DRAWS",
    "Curves",
    "Learner",
    "LearningConfig",
    "SeedStreams",
    "epsilon_greedy",
    "generators",
    "train",
]

#: Uniform draws each row takes per step: explore, pick (action or tie), transition,
#: start state, task, and two for a high-level controller (HRM).
DRAWS = 7


@dataclass(frozen=True)
class LearningConfig:
    """Hyper-parameters shared by every method (thesis Table B.1 where it says).

    The thesis uses the same hyper-parameters for all algorithms; so does smc.
    """

    steps: int = 400_000
    """Environment steps of learning per seed (the thesis runs 4e5 per office experiment)."""
    epsilon: float = 0.5
    """Exploration rate of the epsilon-greedy behaviour policy (Table B.1)."""
    learning_rate: float | None = None
    """Q-learning step size; ``None`` picks 1.0 for deterministic models (exact in
    one update) and 0.1 for stochastic ones (the thesis does not give one)."""
    eval_every: int = 1_000
    """Evaluate every this many steps (and before learning, and after the last step)."""
    max_episode_steps: int = 1_000
    """Learning episodes are cut after this many steps (the office's time limit)."""
    eval_max_steps: int = 1_000
    """Evaluation episodes are cut after this many steps."""
    eval_epsilon: float = 0.0
    """Exploration during evaluation: 0 measures the greedy policy; Table B.1's 0.1 is an option."""
    eval_episodes_per_start: int = 1
    """Evaluation episodes from each start state (more for stochastic envs)."""

    def __post_init__(self) -> None:
        if self.steps < 0:
            raise InputError(f"steps must be non-negative, got {self.steps}")
        for name in ("epsilon", "eval_epsilon"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise InputError(f"{name.replace('_', ' ')} must be in [0, 1], got {getattr(self, name)}")
        if self.learning_rate is not None and not 0.0 < self.learning_rate <= 1.0:
            raise InputError(f"learning rate must be in (0, 1], got {self.learning_rate}")
        for name in ("eval_every", "max_episode_steps", "eval_max_steps", "eval_episodes_per_start"):
            if getattr(self, name) < 1:
                raise InputError(f"{name.replace('_', ' ')} must be positive, got {getattr(self, name)}")

    def step_size(self, product: TaskProduct) -> float:
        """The learning rate to use on ``product``."""
        if self.learning_rate is not None:
            return self.learning_rate
        return 1.0 if product.deterministic else 0.1

    def evaluation_steps(self) -> tuple[int, ...]:
        """The step counts at which the policy is measured."""
        points = list(range(0, self.steps + 1, self.eval_every))
        if points[-1] != self.steps:
            points.append(self.steps)
        return tuple(points)


@dataclass(frozen=True)
class Curves:
    """Learning curves of a batch of seeds.

    Attributes:
        seeds: the seeds, one per row.
        steps: ``(E,)`` step counts of the evaluations.
        returns: ``(seeds, E, T)`` mean discounted return over the start states, per task.
        success: ``(seeds, E, T)`` fraction of evaluation episodes that succeeded.
    """

    seeds: tuple[int, ...]
    steps: np.ndarray
    returns: np.ndarray
    success: np.ndarray

    def row(self, index: int) -> Curves:
        """The curves of one seed."""
        return Curves((self.seeds[index],), self.steps, self.returns[index : index + 1], self.success[index : index + 1])


def generators(seeds: Sequence[int], spawn_key: tuple[int, ...] = ()) -> list[np.random.Generator]:
    """One generator per seed; a ``spawn_key`` gives streams independent of learning's (the evaluations')."""
    return [np.random.default_rng(np.random.SeedSequence(int(s), spawn_key=spawn_key)) for s in seeds]


class SeedStreams:
    """One random stream per seed, read in chunks: ``next()`` gives ``(rows, DRAWS)`` uniforms."""

    def __init__(self, seeds: Sequence[int]) -> None:
        self._generators = generators(seeds)
        self._chunk = np.empty((len(seeds), 0, DRAWS))
        self._at = 0

    def next(self) -> np.ndarray:
        if self._at == self._chunk.shape[1]:
            self._chunk = np.stack([g.random((1024, DRAWS)) for g in self._generators])
            self._at = 0
        self._at += 1
        return self._chunk[:, self._at - 1]


def epsilon_greedy(
    values: np.ndarray, explore: np.ndarray, pick: np.ndarray, epsilon: float, allowed: np.ndarray | None = None
) -> np.ndarray:
    """Per row, a uniformly random choice with probability ``epsilon``, else a greedy one, ties broken uniformly.

    ``values`` is ``(rows, N)``; ``explore`` and ``pick`` are uniform draws,
    one per row; ``allowed`` (``(rows, N)`` bool) restricts both the random
    and the greedy choice (HRM's controller may pick only the options of the
    current machine state).
    """
    if allowed is None:
        best = values == values.max(axis=1, keepdims=True)
        candidates = np.where((explore < epsilon)[:, None], True, best)
    else:
        masked = np.where(allowed, values, -np.inf)
        best = allowed & (masked == masked.max(axis=1, keepdims=True))
        candidates = np.where((explore < epsilon)[:, None], allowed, best)
    k = (pick * candidates.sum(axis=1)).astype(np.int64)
    return (candidates.cumsum(axis=1) > k[:, None]).argmax(axis=1)


class Learner(Protocol):
    """What a method does at each point of :func:`train` (every array has one entry per row).

    A learner whose policy reads the violated-constraint index ``c`` (QL-SM)
    sets ``tracks_constraints = True``; others get ``c = 0`` throughout.
    """

    def start_episodes(self, fresh: np.ndarray) -> None:
        """Rows where ``fresh`` is true begin a new episode."""
        ...

    def act(self, s: np.ndarray, u: np.ndarray, c: np.ndarray, draws: np.ndarray) -> np.ndarray:
        """The behaviour policy's actions."""
        ...

    def update(
        self, s: np.ndarray, u: np.ndarray, a: np.ndarray, s2: np.ndarray, u2: np.ndarray, r: np.ndarray,
        ended: np.ndarray,
    ) -> None:
        """Learn from the transitions ``(s, u) --a, r--> (s2, u2)``; ``ended`` marks episode ends."""
        ...

    def greedy(
        self, rows: np.ndarray, s: np.ndarray, u: np.ndarray, c: np.ndarray, option: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The greedy policy for evaluation agents of seed rows ``rows``: actions and options.

        ``option`` is the agent's running option (-1 for none); only
        hierarchical methods use it. Ties go to the lowest action.
        """
        ...


def train(
    learner: Learner,
    product: TaskProduct,
    seeds: Sequence[int],
    config: LearningConfig,
    *,
    on_progress: Callable[[int], None] | None = None,
) -> Curves:
    """Train ``learner`` on ``product`` for every seed at once and record its learning curves.

    Args:
        learner: the method, built for ``len(seeds)`` rows.
        product: the env and tasks.
        seeds: one seed per row; row ``i`` draws only from seed ``seeds[i]``.
        config: hyper-parameters.
        on_progress: called with the steps done after each evaluation.
    """
    from smc.baselines.evaluate import evaluate

    rows = len(seeds)
    streams = SeedStreams(seeds)
    points = config.evaluation_steps()
    returns = np.zeros((rows, len(points), product.n_tasks))
    success = np.zeros_like(returns)

    def measure(index: int) -> None:
        # Each evaluation has its own streams, so how long one row's evaluation
        # runs never shifts another row's draws.
        streams = generators(seeds, spawn_key=(1, index))
        returns[:, index], success[:, index] = evaluate(learner, product, rows, config, streams)

    measure(0)
    s = np.zeros(rows, dtype=np.int64)
    u = np.zeros(rows, dtype=np.int64)
    c = np.zeros(rows, dtype=np.int64)
    t = np.zeros(rows, dtype=np.int64)
    fresh = np.ones(rows, dtype=bool)
    n_starts, n_tasks, n_machine = len(product.starts), product.n_tasks, product.n_machine
    # Flat views: one gather per table and step instead of a two-index one.
    next_machine, reward, ends = product.next_machine.ravel(), product.reward.ravel(), product.ends.ravel()
    bits = product.constraint_bits
    tracks_constraints = getattr(learner, "tracks_constraints", False)
    next_point = 1
    for step in range(1, config.steps + 1):
        draws = streams.next()
        if fresh.any():
            start = product.starts[np.minimum((draws[:, 3] * n_starts).astype(np.int64), n_starts - 1)]
            task = np.minimum((draws[:, 4] * n_tasks).astype(np.int64), n_tasks - 1)
            s = np.where(fresh, start, s)
            u = np.where(fresh, product.initials[task], u)
            c = np.where(fresh, 0, c)
            t = np.where(fresh, 0, t)
            learner.start_episodes(fresh)
        a = learner.act(s, u, c, draws)
        s2 = product.sample(s, a, draws[:, 2])
        move = s2 * n_machine + u
        u2 = next_machine[move]
        ended = ends[s2 * n_machine + u2]
        learner.update(s, u, a, s2, u2, reward[move], ended)
        if tracks_constraints:
            c = product.space.stage_step(c, bits[s], bits[s2], u2 == u)
        t += 1
        fresh = ended | (t >= config.max_episode_steps)
        s, u = s2, u2
        if step == points[next_point]:
            measure(next_point)
            next_point += 1
            if on_progress is not None:
                on_progress(step)
    return Curves(tuple(int(x) for x in seeds), np.array(points), returns, success)
