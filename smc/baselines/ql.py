"""Q-learning on the product of the env and the reward machine (the "QL" baseline).

Watkins and Dayan (1992), *Q-learning*, applied to the cross product of the
environment and the reward machine as in Toro Icarte, Klassen, Valenzano and
McIlraith (2022), *Reward Machines: Exploiting Reward Function Structure in
Reinforcement Learning*, JAIR 73, section 4.1: the agent learns
``Q(s, u, a)``, with the machine state ``u`` part of its state, from the one
transition it experiences per step. It converges to the product-MDP optimum,
slowly: nothing tells it that ``(s, u)`` and ``(s, u')`` share dynamics.

With a ``prior`` table this is also smc's QL-SM (thesis Algorithm 11,
docs/THEORY.md section 8). Its *behaviour* policy is Algorithm 11's: it
acts epsilon-greedily on ``max(gamma * Q(s, u, a), prior[u, s, c, a])``,
where the prior is the skill machine's composed skill values times
``1 - gamma``. Q-learning is off-policy, so ``Q`` still converges to the
product optimum ``Q*``. The policy that is *evaluated* (and that ``smc run
--learn`` reports) is not that max, whose fixed point falls short of the
optimum wherever the prior beats ``gamma * max Q*``: it is the skill
machine's own action, except where the learned values promise more than
the skill machine achieves (``max_a Q(s, u, a) > V_SM(s, u, c)``, the
zero-shot policy's exact value, :func:`policy_values`), where it is
``Q``'s greedy action. It starts at the zero-shot return, never falls
below it while ``Q`` under-estimates (zero initial values, non-negative
rewards, a deterministic env and learning rate 1), and is optimal once
``Q = Q*``.

Under optimistic initial values (``initial_q > 0``, the ``jair`` preset)
QL-SM keeps two tables learned from the same transitions: ``Q``, from 0,
which the evaluated policy's hand-over reads, and a behaviour table from
``initial_q``, which Algorithm 11's max reads in ``Q``'s place. Exploring on
under-estimates with epsilon 0.1 from one start seldom leaves the skill
machine's route (under ``--preset jair`` most seeds ended at the zero-shot
return); optimism sends the behaviour down every untried action until it is
found wanting, as it does plain QL's, while the evaluated policy still
starts at the zero-shot return. With ``initial_q = 0`` the two tables would
be equal at every step, so there is one, and Algorithm 11 is unchanged.

Hyper-parameters (:class:`~smc.baselines.config.LearningConfig`, shared by
every method as in the thesis, Table B.1): epsilon 0.5 during learning,
gamma 0.9 (the tasks'), learning rate 1.0 on deterministic models (0.1 on
stochastic ones), initial values 0, 1000-step episodes. JAIR's code uses
0.5 with optimistic initial values 2.0 (the ``jair`` preset,
:data:`~smc.baselines.config.PRESETS`); QL-SM's evaluated values start
from 0 under every preset, as its hand-over needs, and only its behaviour
table starts optimistic.
"""

from __future__ import annotations

import numpy as np

from smc.baselines.config import LearningConfig
from smc.baselines.learner import NOISE, epsilon_greedy_actions
from smc.baselines.product import TaskProduct
from smc.errors import SmcError
from smc.skills.goals import ConstraintSpace

__all__ = ["QLearning", "policy_values"]


def policy_values(
    product: TaskProduct, actions: np.ndarray, *, tolerance: float = 1e-12, max_iterations: int = 100_000
) -> np.ndarray:
    """The exact value of a fixed policy over ``(u, s, c)``, by policy evaluation: float ``(U, S, K)``.

    ``actions`` is int ``(U, S, K)``, the action in machine state ``u``, env
    state ``s`` with violated set ``c`` (a skill machine's zero-shot policy).
    The violated set moves as every runner moves it
    (:meth:`~smc.skills.goals.ConstraintSpace.advance`): it depends on the
    state entered only, so ``(u, s, c)`` is all the future depends on and
    the value is exact, a stage that begins on a constraint included.
    Terminal machine and env states are worth 0.

    Raises:
        SmcError: policy evaluation does not converge.
    """
    gamma, bits = product.gamma, product.constraint_bits
    n_violated = product.space.size
    s = np.arange(product.n_states)[None, :, None]
    u = np.arange(product.n_machine)[:, None, None, None]
    c = np.arange(n_violated)[None, None, :, None]
    entered = product.successors[s, actions]  # (U, S, K, successors)
    chance = product.probabilities[s, actions]
    u2 = product.next_machine[entered, u]
    reward = product.reward[entered, u]
    same = ConstraintSpace.same_stage(u, u2, reward)
    c2 = ConstraintSpace.stage_step(c, bits[s][..., None], bits[entered], same)
    goes_on = ~product.ends[entered, u2]
    acting = ~product.terminal[:, None, None] & ~product.env_terminal[None, :, None]
    values = np.zeros(actions.shape)
    for _ in range(max_iterations):
        target = reward + gamma * np.where(goes_on, values[u2, entered, c2], 0.0)
        updated = np.where(acting, (chance * target).sum(axis=-1), 0.0)
        if np.abs(updated - values).max(initial=0.0) <= tolerance:
            return updated
        values = updated
    raise SmcError(f"policy evaluation did not converge in {max_iterations} iterations")


class QLearning:
    """Tabular Q-learning of ``Q(s, u, a)`` for ``rows`` seeds at once.

    Args:
        product: the env and tasks.
        rows: how many seeds learn side by side.
        config: the shared hyper-parameters.
        prior: for QL-SM, float ``(U, S, K, A)`` already scaled by ``1 - gamma``;
            its argmax is the skill machine's zero-shot policy.

    Attributes:
        q: float ``(rows, S, U, A)``, the learned values.
    """

    def __init__(self, product: TaskProduct, rows: int, config: LearningConfig, prior: np.ndarray | None = None):
        self.product = product
        self.config = config
        self.step_size = config.step_size(product)
        self.gamma = product.gamma
        start = 0.0 if prior is not None else config.initial_q  # QL-SM hands over from values that under-estimate
        self.q = np.full((rows, product.n_states, product.n_machine, product.n_actions), start)
        self._flat = self.q.reshape(-1, product.n_actions)
        # What the behaviour policy reads: ``q`` itself, except for QL-SM under optimistic initial values, which
        # explores on a second table learned from the same transitions from those values (the module docstring).
        self._behaviour = self._flat if start == config.initial_q else np.full_like(self._flat, config.initial_q)
        self._row_base = np.arange(rows) * product.n_states * product.n_machine
        self._prior = None if prior is None else prior.reshape(-1, product.n_actions)
        if prior is not None:  # the zero-shot policy the evaluated one hands over from, and its value
            zero_shot = prior.argmax(axis=-1)
            self._zero_shot_action = zero_shot.ravel()
            self._zero_shot_value = policy_values(product, zero_shot).ravel()
        self.tracks_constraints = prior is not None
        self._here = self._row_base  # the keys act() chose at

    def keys(self, rows: np.ndarray, s: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Indices into the flattened table of ``(row, s, u)``."""
        return self._row_base[rows] + s * self.product.n_machine + u

    def _prior_index(self, s: np.ndarray, u: np.ndarray, c: np.ndarray) -> np.ndarray:
        return (u * self.product.n_states + s) * self.product.space.size + c

    def values(self, keys: np.ndarray, s: np.ndarray, u: np.ndarray, c: np.ndarray) -> np.ndarray:
        """What the behaviour policy maximises: ``Q``, or with a prior ``max(gamma * Q, prior)`` (Algorithm 11)."""
        values = self._behaviour[keys]
        if self._prior is None:
            return values
        return np.maximum(self.gamma * values, self._prior[self._prior_index(s, u, c)])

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
        reward = self.shaped(u, u2, r, ended)
        tables = (self._flat,) if self._behaviour is self._flat else (self._flat, self._behaviour)
        for table in tables:
            target = reward + np.where(ended, 0.0, self.gamma * table[after].max(axis=1))
            table[here, a] += self.step_size * (target - table[here, a])

    def greedy(
        self, rows: np.ndarray, s: np.ndarray, u: np.ndarray, c: np.ndarray, option: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """``Q``'s greedy actions; with a prior, the skill machine's where ``Q`` promises no more than it achieves."""
        values = self._flat[self.keys(rows, s, u)]
        if self._prior is None:
            return values.argmax(axis=1), option
        index = self._prior_index(s, u, c)
        learned = values.max(axis=1) > self._zero_shot_value[index]
        return np.where(learned, values.argmax(axis=1), self._zero_shot_action[index]), option
