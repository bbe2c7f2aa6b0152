"""Hierarchical reward machines (the "HRM" baseline): one option per machine edge, and a controller over them.

Toro Icarte, Klassen, Valenzano and McIlraith (2022), *Reward Machines:
Exploiting Reward Function Structure in Reinforcement Learning*, JAIR 73,
section 4.2, after the options framework of Sutton, Precup and Singh (1999).

* **Options.** Every edge ``u1 -> u2`` (``u1 != u2``) the env's labels can
  trigger is an option, except edges into a rejecting state (the JAIR
  machines have no such edges: leaving the machine just ends the episode).
  Option ``o`` learns ``Q_o(s, a)`` with its own reward: the machine's reward
  from ``u1`` plus ``R_MAX = 1`` when a step moves the machine from ``u1`` to
  ``u2``, plus ``R_MIN = 0`` when it moves it anywhere else or the env ends
  the episode; any of those ends the option. Every option learns from every
  transition (off-policy, as in the JAIR code), whichever is running.
* **Controller.** In machine state ``u`` and env state ``s`` it picks one of
  ``u``'s options epsilon-greedily by SMDP Q-learning: when the option ends
  after ``k`` steps with discounted machine reward ``R``, ``Q(s, o) +=
  lr * (R + gamma**k * max_o' Q(s', o') - Q(s, o))`` over the options of the
  new machine state (no bootstrap when the episode ended).

Each option reaches its edge as fast as it can, whatever comes next, so HRM
converges to the *recursively* optimal policy, not the product-MDP optimum;
:func:`recursive_optimum` computes that policy's value exactly.

Hyper-parameters: Q-learning's (:mod:`smc.baselines.ql`) for the options;
for the controller a rate of its own, 0.1 by default (the default of
``hrm_lr`` in the reference code; its office runs set 0.5, ``--preset
jair``;
:attr:`~smc.baselines.config.LearningConfig.controller_learning_rate`
says what each rate measures): the controller's SMDP returns follow
options that explore, so they are random even on a deterministic env, and
the greedy controller is only as steady as its average of them. ``R_MAX`` 1 and
``R_MIN`` 0 (JAIR's ``r_max``/``r_min`` defaults), no self-loop options.
"""

from __future__ import annotations

import numpy as np

from smc.baselines.config import LearningConfig
from smc.baselines.learner import NOISE, epsilon_greedy, epsilon_greedy_actions
from smc.baselines.product import TaskProduct
from smc.errors import SmcError

__all__ = ["R_MAX", "R_MIN", "HierarchicalRM", "Options", "options_of", "recursive_optimum"]

#: Extra reward an option gets for taking its edge.
R_MAX = 1.0
#: Extra reward an option gets for ending any other way.
R_MIN = 0.0


class Options:
    """The machine edges HRM learns options for.

    Attributes:
        source, target: ``(O,)`` each option's edge ``u1 -> u2``.
        allowed: ``(U, O)`` bool, the options of each machine state.
    """

    def __init__(self, source: np.ndarray, target: np.ndarray, n_machine: int) -> None:
        self.source = source
        self.target = target
        self.allowed = source[None, :] == np.arange(n_machine)[:, None]

    def __len__(self) -> int:
        return len(self.source)

    def rewards(self, product: TaskProduct, s2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Every option's reward and end flag on entering ``s2``: two ``(..., O)`` arrays."""
        moved_to = product.next_machine[s2][..., self.source]
        done = product.env_terminal[s2][..., None] | (moved_to != self.source)
        extra = np.where(moved_to == self.target, R_MAX, np.where(done, R_MIN, 0.0))
        return product.reward[s2][..., self.source] + extra, done


def options_of(product: TaskProduct) -> Options:
    """One option per edge the env's labels can trigger, rejecting edges left out, in (u1, u2) order."""
    rejecting = product.terminal & ~product.accepting
    edges = {
        (int(u1), int(u2))
        for u1 in np.flatnonzero(~product.terminal)
        for u2 in np.unique(product.next_machine[:, u1])
        if u2 != u1 and not rejecting[u2]
    }
    ordered = sorted(edges)
    return Options(
        np.array([e[0] for e in ordered], dtype=np.int64), np.array([e[1] for e in ordered], dtype=np.int64),
        product.n_machine,
    )


class HierarchicalRM:
    """HRM for ``rows`` seeds at once.

    Attributes:
        options: the options (:func:`options_of`).
        q_options: float ``(rows, S, O, A)``, each option's action values.
        q_controller: float ``(rows, S, O)``, the controller's option values
            (an option belongs to one machine state, so ``(s, o)`` is enough).
    """

    def __init__(self, product: TaskProduct, rows: int, config: LearningConfig) -> None:
        self.product = product
        self.config = config
        self.step_size = config.step_size(product)
        self.controller_step_size = config.controller_learning_rate
        self.gamma = product.gamma
        self.options = options_of(product)
        n_options, n_states, n_actions = len(self.options), product.n_states, product.n_actions
        if n_options == 0:
            raise SmcError("HRM needs at least one machine edge the env can trigger; the tasks have none")
        self.q_options = np.full((rows, n_states, n_options, n_actions), config.initial_q)
        self.q_controller = np.full((rows, n_states, n_options), config.initial_q)
        self._options_flat = self.q_options.reshape(-1, n_actions)
        self._controller_flat = self.q_controller.reshape(-1, n_options)
        self._rows = np.arange(rows)
        self.running = np.full(rows, -1, dtype=np.int64)
        self._began = np.zeros(rows, dtype=np.int64)  # env state where the running option began
        self._reward = np.zeros(rows)  # its discounted machine reward so far
        self._discount = np.ones(rows)  # gamma ** its length

    def _option_keys(self, rows: np.ndarray, s: np.ndarray, option: np.ndarray) -> np.ndarray:
        return (rows * self.product.n_states + s) * len(self.options) + option

    def _best_option(self, rows: np.ndarray, s: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Each option's controller value where it is allowed in ``u``, ``-inf`` elsewhere: ``(n, O)``."""
        values = self._controller_flat[rows * self.product.n_states + s]
        return np.where(self.options.allowed[u], values, -np.inf)

    def start_episodes(self, fresh: np.ndarray) -> None:
        self.running = np.where(fresh, -1, self.running)  # a cut episode abandons its option unlearned

    def act(self, s: np.ndarray, u: np.ndarray, c: np.ndarray, draws: np.ndarray) -> np.ndarray:
        choose = self.running < 0
        if choose.any():
            values = self._controller_flat[self._rows * self.product.n_states + s]
            picked = epsilon_greedy(values, draws[:, 5], draws[:, 6], self.config.epsilon, self.options.allowed[u])
            self.running = np.where(choose, picked, self.running)
            self._began = np.where(choose, s, self._began)
            self._reward = np.where(choose, 0.0, self._reward)
            self._discount = np.where(choose, 1.0, self._discount)
        values = self._options_flat[self._option_keys(self._rows, s, self.running)]
        return epsilon_greedy_actions(values, draws[:, 0], draws[:, NOISE:], self.config.epsilon)

    def update(
        self, s: np.ndarray, u: np.ndarray, a: np.ndarray, s2: np.ndarray, u2: np.ndarray, r: np.ndarray,
        ended: np.ndarray,
    ) -> None:
        n_options, gamma, rate = len(self.options), self.gamma, self.step_size
        # Every option learns from this transition.
        rewards, done = self.options.rewards(self.product, s2)  # (rows, O)
        every = np.arange(n_options)[None, :]
        here = self._option_keys(self._rows[:, None], s[:, None], every)
        after = self._option_keys(self._rows[:, None], s2[:, None], every)
        target = rewards + np.where(done, 0.0, gamma * self._options_flat[after].max(axis=2))
        action = a[:, None]
        self._options_flat[here, action] += rate * (target - self._options_flat[here, action])
        # The controller learns when the running option ends.
        self._reward = self._reward + self._discount * r
        self._discount = self._discount * gamma
        finished = ended | (u2 != u)
        if finished.any():
            rows = self._rows[finished]
            following = self._best_option(rows, s2[finished], u2[finished]).max(axis=1)
            following = np.where(ended[finished] | ~np.isfinite(following), 0.0, following)
            target = self._reward[finished] + self._discount[finished] * following
            key = rows * self.product.n_states + self._began[finished]
            chosen = self.running[finished]
            self._controller_flat[key, chosen] += self.controller_step_size * (
                target - self._controller_flat[key, chosen]
            )
            self.running = np.where(finished, -1, self.running)

    def greedy(
        self, rows: np.ndarray, s: np.ndarray, u: np.ndarray, c: np.ndarray, option: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        option = np.where(option < 0, self._best_option(rows, s, u).argmax(axis=1), option)
        return self._options_flat[self._option_keys(rows, s, option)].argmax(axis=1), option


def recursive_optimum(product: TaskProduct, *, tolerance: float = 1e-12, max_iterations: int = 100_000) -> np.ndarray:
    """The value of the recursively optimal policy HRM converges to, per task: ``(T,)``.

    Each option's optimal values by value iteration on its own reward; its
    greedy policy (lowest action among ties, as the evaluation acts); then
    the controller's optimal values over those fixed options, by value
    iteration on the semi-MDP; averaged over the start states.
    """
    options = options_of(product)
    gamma = product.gamma
    successors, probabilities = product.successors, product.probabilities  # (S, A, K)
    rewards, done = options.rewards(product, successors)  # (S, A, K, O)

    def iterate(update, start: np.ndarray, what: str) -> np.ndarray:  # noqa: ANN001 - a local closure
        current = start
        for _ in range(max_iterations):
            following = update(current)
            if np.abs(following - current).max(initial=0.0) <= tolerance:
                return following
            current = following
        raise SmcError(f"{what} did not converge in {max_iterations} iterations")

    n_options = len(options)
    o_index = np.arange(n_options)

    def option_backup(q: np.ndarray) -> np.ndarray:  # q (S, O, A)
        best = q.max(axis=2)  # (S, O)
        target = rewards + np.where(done, 0.0, gamma * best[successors][..., :])
        return np.einsum("sak,sako->soa", probabilities, target)

    q_options = iterate(option_backup, np.zeros((product.n_states, n_options, product.n_actions)), "option values")
    policy = q_options.argmax(axis=2)  # (S, O)
    states = np.arange(product.n_states)[:, None]
    taken = successors[states, policy]  # (S, O, K): where each option's action leads
    chance = probabilities[states, policy]
    source = options.source[None, :, None]
    moved = product.next_machine[taken, source]  # (S, O, K)
    machine_reward = product.reward[taken, source]
    over = product.ends[taken, moved]
    stays = (moved == source) & ~over

    def controller_backup(w: np.ndarray) -> np.ndarray:  # w (S, O): value of running o from s
        value = np.where(options.allowed[None, :, :], w[:, None, :], -np.inf).max(axis=2)  # (S, U)
        value = np.where(np.isfinite(value), value, 0.0)
        after = np.where(over, 0.0, np.where(stays, w[taken, o_index[None, :, None]], value[taken, moved]))
        return (chance * (machine_reward + gamma * after)).sum(axis=2)

    w = iterate(controller_backup, np.zeros((product.n_states, n_options)), "controller values")
    value = np.where(options.allowed[None, :, :], w[:, None, :], -np.inf).max(axis=2)
    value = np.where(np.isfinite(value), value, 0.0)
    return value[product.starts][:, product.initials].mean(axis=0)
