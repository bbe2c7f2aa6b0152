"""Counterfactual experiences for reward machines (the "CRM" baseline).

Toro Icarte, Klassen, Valenzano and McIlraith (2022), *Reward Machines:
Exploiting Reward Function Structure in Reinforcement Learning*, JAIR 73,
section 4.3. Q-learning on the product, except that every env transition
``s --a--> s'`` is replayed from *every* non-terminal machine state ``u``:
the machine is known, so the experience ``(s, u, a, delta_r(u, L(s')), s',
delta_u(u, L(s')))`` is real for each ``u``, whichever state the agent is
actually in. With several tasks learned at once (the multi-task office) the
replay covers every state of every task's machine, as in the JAIR code.
Converges to the product-MDP optimum, like Q-learning, from far fewer steps.

The JAIR code skips machine states that the previous transition makes
unreachable; that only saves work, so every state is replayed here.
Hyper-parameters are Q-learning's (:mod:`smc.baselines.ql`).
"""

from __future__ import annotations

import numpy as np

from smc.baselines.config import LearningConfig
from smc.baselines.product import TaskProduct
from smc.baselines.ql import QLearning

__all__ = ["CounterfactualQLearning"]


class CounterfactualQLearning(QLearning):
    """Q-learning that updates ``Q(s, u, a)`` for every non-terminal ``u`` on every step."""

    def __init__(self, product: TaskProduct, rows: int, config: LearningConfig) -> None:
        super().__init__(product, rows, config)
        self._replayed = np.flatnonzero(~product.terminal)  # (K,) machine states replayed

    def update(
        self, s: np.ndarray, u: np.ndarray, a: np.ndarray, s2: np.ndarray, u2: np.ndarray, r: np.ndarray,
        ended: np.ndarray,
    ) -> None:
        product, replayed = self.product, self._replayed
        base = self._row_base[:, None]
        u_from = replayed[None, :]
        u_to = product.next_machine[s2][:, replayed]  # (rows, K)
        rewards = product.reward[s2][:, replayed]
        over = product.ends[s2[:, None], u_to]
        here = base + s[:, None] * product.n_machine + u_from
        after = base + s2[:, None] * product.n_machine + u_to
        target = self.shaped(u_from, u_to, rewards, over) + np.where(
            over, 0.0, self.gamma * self._flat[after].max(axis=2)
        )
        action = a[:, None]
        self._flat[here, action] += self.step_size * (target - self._flat[here, action])
