"""The training loop every tabular method shares, vectorised over seeds.

One call trains one method on one :class:`~smc.baselines.product.TaskProduct`
for a batch of seeds at once: each seed is a row of every array, its own
agent, Q-tables and random stream, and every numpy operation touches all
rows together. A seed's results depend only on its own stream (elementwise
operations are exact), so a seed learns exactly the same whether it runs
alone, in a batch of 25, on another process or on another machine: what lets
``smc bench`` split a grid over jobs and still be reproducible bit for bit.

Per step, for every row: start an episode where the last one ended (a start
state and, with several tasks, a task drawn uniformly or taken in turn),
let the method act, step the env's model and the machine, let the method
learn from the transition, and every ``eval_every`` steps measure the
greedy policy with :func:`measure_at` (the one evaluation,
:func:`smc.baselines.evaluate.evaluate`, that zero-shot methods get too,
:func:`fixed_curves`). A method is a :class:`Learner`:
what it does at each of those points is the only thing that differs.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from smc.baselines.config import LearningConfig
from smc.baselines.evaluate import Policy, evaluate
from smc.baselines.product import TaskProduct

__all__ = [
    "DRAWS",
    "NOISE",
    "Curves",
    "Learner",
    "SeedStreams",
    "epsilon_greedy",
    "epsilon_greedy_actions",
    "fixed_curves",
    "generators",
    "measure_at",
    "train",
]

#: Uniform draws each row takes per step: explore, pick (a tie among options),
#: transition, start state, task, and two for a high-level controller (HRM);
#: then one per action (:data:`NOISE` on), which breaks ties between actions
#: and picks the random one.
DRAWS = 7
#: The first column of the per-action draws.
NOISE = DRAWS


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
    """One random stream per seed, read in chunks: ``next()`` gives ``(rows, DRAWS + n_actions)`` uniforms."""

    def __init__(self, seeds: Sequence[int], n_actions: int) -> None:
        self._generators = generators(seeds)
        self._width = DRAWS + n_actions
        self._chunk = np.empty((len(seeds), 0, self._width))
        self._at = 0

    def next(self) -> np.ndarray:
        if self._at == self._chunk.shape[1]:
            self._chunk = np.stack([g.random((1024, self._width)) for g in self._generators])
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


def epsilon_greedy_actions(values: np.ndarray, explore: np.ndarray, noise: np.ndarray, epsilon: float) -> np.ndarray:
    """:func:`epsilon_greedy` over actions, from one uniform draw per action (``noise``, ``(rows, A)``).

    The random action is the noise's argmax (uniform), and the noise breaks
    ties between greedy actions (uniformly): half the array operations of
    the general version, in the loop every method runs every step.
    """
    ties = values == values.max(axis=1, keepdims=True)
    greedy = np.where(ties, noise, -1.0).argmax(axis=1)
    return np.where(explore < epsilon, noise.argmax(axis=1), greedy)


def measure_at(
    policy: Policy, product: TaskProduct, seeds: Sequence[int], config: LearningConfig, index: int
) -> tuple[np.ndarray, np.ndarray]:
    """The ``index``-th evaluation of a learning curve, for every seed: the one rule every method is measured by.

    Each evaluation has its own streams, so how long one row's evaluation
    runs never shifts another row's draws, and a method that learns nothing
    (the skill machine, the planner) meets the same exploration draws as a
    learner of the same seed.
    """
    return evaluate(policy, product, len(seeds), config, generators(seeds, spawn_key=(1, index)))


def fixed_curves(policy: Policy, product: TaskProduct, seeds: Sequence[int], config: LearningConfig) -> Curves:
    """The learning curves of a policy that learns nothing, measured as :func:`train` measures a learner.

    Where the evaluation draws nothing (greedy on a deterministic model) it
    is the same at every step and for every seed, and runs once.
    """
    points = config.evaluation_steps()
    shape = (len(seeds), len(points), product.n_tasks)
    if config.eval_epsilon == 0 and product.deterministic:
        returns, success = evaluate(policy, product, 1, config)
        returns, success = np.broadcast_to(returns[:, None], shape), np.broadcast_to(success[:, None], shape)
    else:
        returns, success = np.zeros(shape), np.zeros(shape)
        for index in range(len(points)):
            returns[:, index], success[:, index] = measure_at(policy, product, seeds, config, index)
    return Curves(tuple(int(x) for x in seeds), np.array(points), returns, success)


class Learner(Policy, Protocol):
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


def train(
    learner: Learner,
    product: TaskProduct,
    seeds: Sequence[int],
    config: LearningConfig,
    *,
    on_progress: Callable[[int], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> Curves:
    """Train ``learner`` on ``product`` for every seed at once and record its learning curves.

    Args:
        learner: the method, built for ``len(seeds)`` rows.
        product: the env and tasks.
        seeds: one seed per row; row ``i`` draws only from seed ``seeds[i]``.
        config: hyper-parameters.
        on_progress: called with the steps done after each evaluation.
        should_stop: polled every 256 steps (Ctrl-C); True ends learning, and
            the curves end with an evaluation of what was learned.
    """
    rows = len(seeds)
    streams = SeedStreams(seeds, product.n_actions)
    points = config.evaluation_steps()
    returns = np.zeros((rows, len(points), product.n_tasks))
    success = np.zeros_like(returns)

    def measure(index: int) -> None:
        returns[:, index], success[:, index] = measure_at(learner, product, seeds, config, index)

    measure(0)
    s = np.zeros(rows, dtype=np.int64)
    u = np.zeros(rows, dtype=np.int64)
    c = np.zeros(rows, dtype=np.int64)
    t = np.zeros(rows, dtype=np.int64)
    fresh = np.ones(rows, dtype=bool)
    episodes = np.zeros(rows, dtype=np.int64)  # episodes begun, for tasks taken in turn
    in_turn = config.task_order == "cycle"
    n_starts, n_tasks, n_machine = len(product.starts), product.n_tasks, product.n_machine
    # Flat views: one gather per table and step instead of a two-index one.
    next_machine, reward, ends = product.next_machine.ravel(), product.reward.ravel(), product.ends.ravel()
    bits = product.constraint_bits
    tracks_constraints = getattr(learner, "tracks_constraints", False)
    step_to = product.successors[:, :, 0].ravel() if product.deterministic else None
    n_actions = product.n_actions
    next_point = 1
    for step in range(1, config.steps + 1):
        if should_stop is not None and step % 256 == 0 and should_stop():
            if points[next_point - 1] != step - 1:  # measure what was learned
                points = (*points[:next_point], step - 1)
                measure(next_point)
                next_point += 1
            kept = slice(0, next_point)
            return Curves(tuple(int(x) for x in seeds), np.array(points[kept]), returns[:, kept], success[:, kept])
        draws = streams.next()
        if fresh.any():
            start = product.starts[np.minimum((draws[:, 3] * n_starts).astype(np.int64), n_starts - 1)]
            if in_turn:
                task = episodes % n_tasks
                episodes = episodes + fresh
            else:
                task = np.minimum((draws[:, 4] * n_tasks).astype(np.int64), n_tasks - 1)
            s = np.where(fresh, start, s)
            u = np.where(fresh, product.initials[task], u)
            c = np.where(fresh, 0, c)
            t = np.where(fresh, 0, t)
            learner.start_episodes(fresh)
        a = learner.act(s, u, c, draws)
        s2 = step_to[s * n_actions + a] if step_to is not None else product.sample(s, a, draws[:, 2])
        move = s2 * n_machine + u
        u2 = next_machine[move]
        ended = ends[s2 * n_machine + u2]
        learner.update(s, u, a, s2, u2, reward[move], ended)
        if tracks_constraints:
            c = product.space.advance(c, bits[s], bits[s2], u, u2, reward[move])
        t += 1
        fresh = ended | (t >= config.max_episode_steps)
        s, u = s2, u2
        if step == points[next_point]:
            measure(next_point)
            next_point += 1
            if on_progress is not None:
                on_progress(step)
    return Curves(tuple(int(x) for x in seeds), np.array(points), returns, success)
