"""Q-learning on the product of the env and the reward machine (the "QL" baseline).

Watkins and Dayan (1992), *Q-learning*, applied to the cross product of the
environment and the reward machine as in Toro Icarte, Klassen, Valenzano and
McIlraith (2022), *Reward Machines: Exploiting Reward Function Structure in
Reinforcement Learning*, JAIR 73, section 4.1: the agent learns
``Q(s, u, a)``, with the machine state ``u`` part of its state, from the one
transition it experiences per step. It converges to the product-MDP optimum,
slowly: nothing tells it that ``(s, u)`` and ``(s, u')`` share dynamics.

With a ``prior`` table this is also smc's QL-SM (thesis Algorithm 11,
docs/THEORY.md section 8): the behaviour and greedy policies maximise
``max(gamma * Q(s, u, a), prior[u, s, c, a])``, where the prior is the skill
machine's composed skill values times ``1 - gamma``; learning starts from
the zero-shot behaviour and still converges to the optimum.

Hyper-parameters (:class:`~smc.baselines.learner.LearningConfig`, shared by
every method as in the thesis, Table B.1): epsilon 0.5 during learning,
gamma 0.9 (the tasks'), learning rate 1.0 on deterministic models (0.1 on
stochastic ones; JAIR's code uses 0.5 with optimistic initial values 2.0,
smc starts from 0 as Algorithm 11 does), 1000-step episodes.
"""

from __future__ import annotations

import numpy as np

from smc.baselines.config import LearningConfig
from smc.baselines.learner import NOISE, epsilon_greedy_actions
from smc.baselines.product import TaskProduct

__all__ = ["QLearning"]


class QLearning:
    """Tabular Q-learning of ``Q(s, u, a)`` for ``rows`` seeds at once.

    Args:
        product: the env and tasks.
        rows: how many seeds learn side by side.
        config: the shared hyper-parameters.
        prior: for QL-SM, float ``(U, S, K, A)`` already scaled by ``1 - gamma``.

    Attributes:
        q: float ``(rows, S, U, A)``, the learned values.
    """

    def __init__(self, product: TaskProduct, rows: int, config: LearningConfig, prior: np.ndarray | None = None):
        self.product = product
        self.config = config
        self.step_size = config.step_size(product)
        self.gamma = product.gamma
        self.q = np.zeros((rows, product.n_states, product.n_machine, product.n_actions))
        self._flat = self.q.reshape(-1, product.n_actions)
        self._row_base = np.arange(rows) * product.n_states * product.n_machine
        self._prior = None if prior is None else prior.reshape(-1, product.n_actions)
        self.tracks_constraints = prior is not None
        self._here = self._row_base  # the keys act() chose at

    def keys(self, rows: np.ndarray, s: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Indices into the flattened table of ``(row, s, u)``."""
        return self._row_base[rows] + s * self.product.n_machine + u

    def values(self, keys: np.ndarray, s: np.ndarray, u: np.ndarray, c: np.ndarray) -> np.ndarray:
        """What the policy maximises: ``Q``, or with a prior ``max(gamma * Q, prior)``."""
        values = self._flat[keys]
        if self._prior is None:
            return values
        prior = self._prior[(u * self.product.n_states + s) * self.product.space.size + c]
        return np.maximum(self.gamma * values, prior)

    def start_episodes(self, fresh: np.ndarray) -> None:
        pass

    def act(self, s: np.ndarray, u: np.ndarray, c: np.ndarray, draws: np.ndarray) -> np.ndarray:
        self._here = keys = self._row_base + s * self.product.n_machine + u  # update() learns at these
        return epsilon_greedy_actions(self.values(keys, s, u, c), draws[:, 0], draws[:, NOISE:], self.config.epsilon)

    def shaped(self, u: np.ndarray, u2: np.ndarray, r: np.ndarray, ended: np.ndarray) -> np.ndarray:
        """The reward learned from (the env's own here; reward shaping overrides it)."""
        return r

    def update(
        self, s: np.ndarray, u: np.ndarray, a: np.ndarray, s2: np.ndarray, u2: np.ndarray, r: np.ndarray,
        ended: np.ndarray,
    ) -> None:
        here = self._here
        after = self._row_base + s2 * self.product.n_machine + u2
        target = self.shaped(u, u2, r, ended) + np.where(ended, 0.0, self.gamma * self._flat[after].max(axis=1))
        self._flat[here, a] += self.step_size * (target - self._flat[here, a])

    def greedy(
        self, rows: np.ndarray, s: np.ndarray, u: np.ndarray, c: np.ndarray, option: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        return self.values(self.keys(rows, s, u), s, u, c).argmax(axis=1), option
