"""The one evaluation every method is measured by.

From every start state of the env (``eval_episodes_per_start`` times on a
stochastic one) and, with several tasks, for every task,
run the method's greedy policy (or an epsilon-greedy one, Table B.1's
per-episode evaluation exploration) for at most ``eval_max_steps`` steps,
and average the discounted returns over the start states. Dividing by the
task's optimum (:attr:`~smc.baselines.product.TaskProduct.optimum`) gives
the normalised return curves are plotted in.

All agents of all seeds step in lockstep. Agents that finish drop out; on a
deterministic model a greedy policy that revisits a state it was in before
loops for ever, so such agents are stopped as soon as Brent's cycle check
sees the repeat (one comparison per step), instead of running to the cap.
The state compared is everything the next step depends on (env and machine
state, violated set, option); a cycle that paid a
reward (a repeating task, ``--repeat``) is not stopped: it pays again every
time round, as the executor's episode does until the cap.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np

from smc.baselines.config import LearningConfig
from smc.baselines.product import TaskProduct
from smc.errors import SmcError

__all__ = ["Policy", "evaluate", "normalised"]


class Policy(Protocol):
    """What the evaluation needs of a method: its greedy policy."""

    def greedy(
        self, rows: np.ndarray, s: np.ndarray, u: np.ndarray, c: np.ndarray, option: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The greedy actions of evaluation agents of seed rows ``rows``, and their options.

        ``option`` is the agent's running option (-1 for none); only
        hierarchical methods use it. Ties go to the lowest action.
        """
        ...


def evaluate(
    policy: Policy,
    product: TaskProduct,
    rows: int,
    config: LearningConfig,
    streams: Sequence[np.random.Generator] = (),
) -> tuple[np.ndarray, np.ndarray]:
    """Mean discounted return and success rate of ``policy`` per seed row and task, both ``(rows, T)``.

    ``streams`` (one generator per row) supply the exploration draws when
    ``config.eval_epsilon`` is positive and the transitions' draws on a
    stochastic model; each row draws the same numbers whatever the other
    rows do.
    """
    starts = np.repeat(product.starts, config.eval_episodes_per_start)
    n_starts, n_tasks = len(starts), product.n_tasks
    per_row = n_tasks * n_starts
    row = np.repeat(np.arange(rows), per_row)
    task = np.tile(np.repeat(np.arange(n_tasks), n_starts), rows)
    s = np.tile(starts, rows * n_tasks)
    u = product.initials[task]
    c = np.zeros_like(s)
    option = np.full_like(s, -1)
    total = np.zeros(len(s))
    succeeded = np.zeros(len(s), dtype=bool)
    index = np.arange(len(s))  # which agent each live entry is
    random = config.eval_epsilon > 0 or not product.deterministic
    if random and len(streams) != rows:
        raise SmcError(f"an evaluation that draws (exploration, or a stochastic env) needs one random stream per "
                       f"seed row: {rows} rows, {len(streams)} streams")
    check_cycles = not random
    seen = np.full(len(s), -1, dtype=np.int64)
    paid = np.zeros(len(s))  # reward since ``seen`` was taken
    n_machine, n_violated = product.n_machine, product.space.size
    discount = 1.0
    gamma = product.gamma
    for step in range(config.eval_max_steps):
        if not len(index):
            break
        a, option = policy.greedy(row, s, u, c, option)
        if random:
            draws = np.concatenate([g.random((per_row, 3)) for g in streams])[index]
            random_action = np.minimum((draws[:, 1] * product.n_actions).astype(np.int64), product.n_actions - 1)
            a = np.where(draws[:, 0] < config.eval_epsilon, random_action, a)
            s2 = product.sample(s, a, draws[:, 2])
        else:
            s2 = product.sample(s, a, np.zeros(len(s)))
        u2 = product.next_machine[s2, u]
        reward = product.reward[s2, u]
        total[index] += discount * reward
        discount *= gamma
        succeeded[index] |= product.accepting[u2]
        c = product.space.advance(c, product.constraint_bits[s], product.constraint_bits[s2], u, u2, reward)
        option = np.where(u2 == u, option, -1)
        live = ~product.ends[s2, u2]
        if check_cycles:
            key = ((s2 * n_machine + u2) * n_violated + c) * (1 << 16) + option + 1
            paid += reward
            live &= (key != seen) | (paid > 0)
            if step & (step + 1) == 0:  # steps 0, 1, 3, 7, ...: Brent's powers of two
                seen, paid = key, np.zeros(len(key))
            seen, paid = seen[live], paid[live]
        row, s, u, c, option, index = row[live], s2[live], u2[live], c[live], option[live], index[live]
    returns = total.reshape(rows, n_tasks, n_starts).mean(axis=2)
    success = succeeded.reshape(rows, n_tasks, n_starts).mean(axis=2)
    return returns, success


def normalised(returns: np.ndarray, product: TaskProduct) -> np.ndarray:
    """Returns ``(..., T)`` divided by each task's optimum (tasks with optimum 0 give 0)."""
    optimum = product.optimum
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(optimum > 0, returns / np.where(optimum > 0, optimum, 1.0), 0.0)
