"""Q-learning with reward shaping from the reward machine (the "RS" baseline, QL-RS).

Toro Icarte, Klassen, Valenzano and McIlraith (2022), *Reward Machines:
Exploiting Reward Function Structure in Reinforcement Learning*, JAIR 73,
section 4.4 (automated reward shaping), on the potential-based shaping of
Ng, Harada and Russell (1999), *Policy invariance under reward
transformations*, ICML. Value iteration over the machine alone, as if every
edge the env's labels can trigger were one step away, gives
``v(u) = max_l [delta_r(u, l) + gamma * v(delta_u(u, l))]`` (0 in terminal
states); Q-learning on the product then learns from
``r + gamma * phi(u') - phi(u)`` with ``phi(u') = 0`` when the episode ends.
Shaping by a potential leaves the optimal policy unchanged, so this also
converges to the product-MDP optimum.

Sign: smc takes ``phi = v``. Starting from zero values, shaping by ``phi``
is the same as starting unshaped Q-learning from ``phi(u)`` (Wiewiora 2003),
so states further along the machine look better and progress is explored
first. The JAIR code uses ``phi = -v`` together with optimistic initial
values (2.0); with smc's zero initial values that sign would make every
machine transition look worse than staying, slowing learning instead.
Other hyper-parameters are Q-learning's (:mod:`smc.baselines.ql`); the
shaping discount is the task's gamma (JAIR's ``rs_gamma`` 0.9).
"""

from __future__ import annotations

import numpy as np

from smc.baselines.config import LearningConfig
from smc.baselines.product import TaskProduct
from smc.baselines.ql import QLearning
from smc.errors import SmcError

__all__ = ["ShapedQLearning", "machine_values"]


def machine_values(product: TaskProduct, *, tolerance: float = 1e-12, max_iterations: int = 100_000) -> np.ndarray:
    """``v(u)`` by value iteration over the machine states, edges restricted to the env's labels: ``(U,)``."""
    gamma = product.gamma
    values = np.zeros(product.n_machine)
    after = product.next_machine  # (S, U): every env state's labels are a letter the machine may read
    for _ in range(max_iterations):
        candidates = product.reward + gamma * np.where(product.terminal[after], 0.0, values[after])
        updated = np.where(product.terminal, 0.0, candidates.max(axis=0))
        if np.abs(updated - values).max(initial=0.0) <= tolerance:
            return updated
        values = updated
    raise SmcError(f"value iteration over the reward machine did not converge in {max_iterations} iterations")


class ShapedQLearning(QLearning):
    """Q-learning on the shaped reward ``r + gamma * phi(u') - phi(u)``, ``phi = v`` (:func:`machine_values`)."""

    def __init__(self, product: TaskProduct, rows: int, config: LearningConfig) -> None:
        super().__init__(product, rows, config)
        self.potential = machine_values(product)

    def shaped(self, u: np.ndarray, u2: np.ndarray, r: np.ndarray, ended: np.ndarray) -> np.ndarray:
        return r + np.where(ended, 0.0, self.gamma * self.potential[u2]) - self.potential[u]
