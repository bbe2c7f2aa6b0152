"""The optimal yardstick: value iteration on the product of a model and a reward machine.

Given a :class:`~smc.envs.model.TabularModel` and a reward machine, the
product MDP has states ``(s, u)``. A step from ``(s, u)`` with action ``a``
enters ``s' ~ P(. | s, a)``; the machine reads the labels of ``s'`` (never
those of the start state) and moves to ``u'`` with reward ``r``. The episode
ends when ``u'`` is terminal (accepting or rejecting) or when ``s'`` is
terminal in the env; either way the transition's reward still counts. An
episode starts in each ``model.start_states[i]`` with the machine in
``initial``.

:func:`solve` reports three things per start state:

* ``values``: the optimal expected discounted return (reward only from the
  machine), by value iteration;
* ``steps``: the smallest ``k`` such that some policy reaches an accepting
  state within ``k`` steps *whatever the env's dice say* (``None`` when no
  policy can guarantee acceptance in bounded time). For deterministic
  models this is exactly the shortest successful episode; for stochastic
  ones it is a guarantee, usually ``None`` (FrozenLake's slippery ice can
  always drop the agent in a hole), so look at ``success`` instead;
* ``success``: the maximal probability of ever reaching an accepting state
  (undiscounted), 1.0 or 0.0 in deterministic models.

Everything is vectorised: the machine is evaluated once per distinct label
set (there are few), and each iteration is a handful of numpy gathers over
the model's sparse successor table, never a Python loop over states.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from smc.discount import DEFAULT_GAMMA, check_gamma
from smc.envs.model import TabularModel
from smc.errors import InputError, SmcError

__all__ = ["RewardMachineLike", "Solution", "ProductMDP", "product_mdp", "solve"]


class RewardMachineLike(Protocol):
    """What the solver needs of a reward machine (``smc.machines.RewardMachine`` has it)."""

    #: The state an episode starts in.
    @property
    def initial(self) -> int: ...
    #: The number of machine states, numbered ``0 .. states - 1``.
    @property
    def states(self) -> int: ...
    #: Accepting states and the rejecting sink: the episode ends on entering one.
    @property
    def terminal_states(self) -> frozenset[int]: ...
    #: The terminal states where the task is achieved.
    @property
    def accepting_states(self) -> frozenset[int]: ...

    def step(self, state: int, labels: frozenset[str]) -> tuple[int, float]:
        """``(next state, reward)`` on reading the labels of the state just entered."""
        ...


@dataclass(frozen=True, eq=False)
class Solution:
    """The optimal solution of a task in a tabular env.

    Attributes:
        gamma: the discount used.
        start_states: the model's start states, in order; ``values``,
            ``steps`` and ``success`` are indexed like it.
        initial: the machine's initial state.
        q: float array ``(S, U, A)``, optimal action values of the product;
            0 in terminal machine states and terminal env states.
        values: float array ``(len(start_states),)``, the optimal expected
            discounted return from each start state, ``q[s, initial].max()``.
        steps: per start state, the guaranteed shortest number of steps to
            acceptance (see the module docstring), or ``None``.
        success: float array ``(len(start_states),)``, the maximal
            probability of reaching acceptance.
    """

    gamma: float
    start_states: tuple[int, ...]
    initial: int
    q: np.ndarray
    values: np.ndarray
    steps: tuple[int | None, ...]
    success: np.ndarray

    @property
    def mean_value(self) -> float:
        """The optimal return averaged over start states (reset draws them uniformly)."""
        return float(self.values.mean())

    @property
    def policy(self) -> np.ndarray:
        """Greedy optimal actions, int array ``(S, U)``; ties go to the lowest action."""
        return self.q.argmax(axis=2)


@dataclass(frozen=True)
class ProductMDP:
    """The product MDP, as arrays indexed by entered env state and machine state.

    Built by :func:`product_mdp`; the machine is evaluated once per distinct
    label set of the model.
    """

    next_machine: np.ndarray  # (S, U): u' after entering s' from u
    reward: np.ndarray  # (S, U): reward of that transition
    accepting: np.ndarray  # (U,) bool
    terminal: np.ndarray  # (U,) bool
    env_terminal: np.ndarray  # (S,) bool
    successors: np.ndarray  # (S, A, K) entered states
    probabilities: np.ndarray  # (S, A, K)

    def entered(self, table: np.ndarray) -> np.ndarray:
        """``table[s', u'(s', u)]``, shape ``(S, U)``: a per-(s', u') quantity seen from u."""
        return table[np.arange(table.shape[0])[:, None], self.next_machine]

    def gathered(self, per_entered: np.ndarray) -> np.ndarray:
        """``per_entered[successor]`` for every (s, a, k), shape ``(S, A, K, U)``."""
        return per_entered[self.successors]

    def expectation(self, per_entered: np.ndarray) -> np.ndarray:
        """``sum_k p(s, a, k) * per_entered[s'_k, u]`` as ``(S, U, A)``."""
        expected = np.einsum("sak,saku->sau", self.probabilities, self.gathered(per_entered))
        return expected.transpose(0, 2, 1)


def product_mdp(model: TabularModel, machine: RewardMachineLike) -> ProductMDP:
    """The product of a model and a reward machine as arrays (what solvers and learners step through)."""
    n_machine = int(machine.states)
    terminal = np.zeros(n_machine, dtype=bool)
    accepting = np.zeros(n_machine, dtype=bool)
    for name, states, mask in (
        ("terminal", machine.terminal_states, terminal),
        ("accepting", machine.accepting_states, accepting),
    ):
        for u in states:
            if not 0 <= u < n_machine:
                raise InputError(f"reward machine {name} state {u} is not in 0..{n_machine - 1}")
            mask[u] = True
    if np.any(accepting & ~terminal):
        raise InputError("reward machine accepting states must be terminal")
    if not 0 <= machine.initial < n_machine:
        raise InputError(f"reward machine initial state {machine.initial} is not in 0..{n_machine - 1}")
    distinct = sorted(set(model.labels), key=lambda labels: sorted(labels))
    index = {labels: k for k, labels in enumerate(distinct)}
    next_by_label = np.zeros((n_machine, len(distinct)), dtype=np.int64)
    reward_by_label = np.zeros((n_machine, len(distinct)))
    for u in range(n_machine):
        for k, labels in enumerate(distinct):
            if terminal[u]:
                next_by_label[u, k] = u  # never read: the episode is over
                continue
            next_u, reward = machine.step(u, labels)
            if not 0 <= next_u < n_machine or not np.isfinite(reward):
                raise SmcError(f"reward machine step({u}, {sorted(labels)}) returned ({next_u}, {reward})")
            next_by_label[u, k] = next_u
            reward_by_label[u, k] = reward
    label_of = np.array([index[labels] for labels in model.labels])
    successors = model.successors
    return ProductMDP(
        next_machine=next_by_label[:, label_of].T,
        reward=reward_by_label[:, label_of].T,
        accepting=accepting,
        terminal=terminal,
        env_terminal=model.terminal,
        successors=successors.states,
        probabilities=successors.probabilities,
    )


def _iterate(
    update: Callable[[np.ndarray], np.ndarray], start: np.ndarray, tolerance: float, max_iterations: int, what: str
) -> np.ndarray:
    """Apply ``update`` until the largest change is at most ``tolerance``."""
    current = start
    for _ in range(max_iterations):
        following = update(current)
        with np.errstate(invalid="ignore"):  # inf - inf where both are unreachable
            change = np.abs(np.where(following == current, 0.0, following - current))
        current = following
        if not change.size or change.max() <= tolerance:
            return current
    raise SmcError(f"{what} did not converge in {max_iterations} iterations")


def solve(
    model: TabularModel,
    machine: RewardMachineLike,
    gamma: float = DEFAULT_GAMMA,
    *,
    tolerance: float = 1e-10,
    max_iterations: int = 100_000,
) -> Solution:
    """Solve ``machine``'s task optimally in ``model``.

    Args:
        model: the env's tabular model (``smc.envs.model_of(env)``).
        machine: a reward machine (see :class:`RewardMachineLike`).
        gamma: discount in ``(0, 1)``.
        tolerance: value iteration stops when no value changes by more.
        max_iterations: bound on iterations of each fixed point.

    Raises:
        InputError: ``gamma`` out of range or a malformed machine.
        SmcError: an iteration did not converge.

    Example:
        >>> from smc.envs import make_env, model_of, solve
        >>> class ReachGoal:  # accept on the first step that enters the goal
        ...     initial, states = 0, 2
        ...     terminal_states = accepting_states = frozenset({1})
        ...     def step(self, state, labels):
        ...         return (1, 1.0) if "goal" in labels else (0, 0.0)
        >>> solution = solve(model_of(make_env("frozen-lake", is_slippery=False)), ReachGoal())
        >>> solution.steps
        (6,)
    """
    gamma = check_gamma(gamma)
    product = product_mdp(model, machine)
    n_states = model.n_states
    acting = ~product.env_terminal[:, None] & ~product.terminal[None, :]  # (S, U): where an agent acts

    # Optimal discounted values. Continuing after (s', u') needs both to be non-terminal.
    goes_on = ~product.env_terminal[:, None] & ~product.terminal[product.next_machine]

    def bellman(values: np.ndarray) -> np.ndarray:
        target = product.reward + gamma * np.where(goes_on, product.entered(values), 0.0)
        return np.where(acting, product.expectation(target).max(axis=2), 0.0)

    values = _iterate(bellman, np.zeros((n_states, machine.states)), tolerance, max_iterations, "value iteration")
    target = product.reward + gamma * np.where(goes_on, product.entered(values), 0.0)
    q = np.where(acting[:, :, None], product.expectation(target), 0.0)

    # Reaching acceptance counts even on entering a terminal env state; any
    # other entry into a terminal env state is a dead end.
    dead_end = product.env_terminal[:, None] & ~product.accepting[product.next_machine]

    def probability(success: np.ndarray) -> np.ndarray:
        seen = np.where(dead_end, 0.0, product.entered(success))
        return np.where(acting, product.expectation(seen).max(axis=2), success)

    initial_success = np.broadcast_to(product.accepting.astype(float), (n_states, machine.states))
    success = _iterate(probability, initial_success, tolerance, max_iterations, "success probability")

    def shortest(steps: np.ndarray) -> np.ndarray:
        seen = np.where(dead_end, np.inf, 1.0 + product.entered(steps))
        worst = np.where(product.probabilities[..., None] > 0, product.gathered(seen), -np.inf).max(axis=2)
        return np.where(acting, worst.min(axis=1), steps)

    initial_steps = np.where(product.accepting, 0.0, np.inf)[None, :].repeat(n_states, axis=0)
    steps = _iterate(shortest, initial_steps, 0.0, n_states * machine.states + 1, "shortest path")

    starts = list(model.start_states)
    u0 = machine.initial
    return Solution(
        gamma=gamma,
        start_states=model.start_states,
        initial=u0,
        q=q,
        values=q[starts, u0].max(axis=1),
        steps=tuple(None if np.isinf(k) else int(k) for k in steps[starts, u0]),
        success=success[starts, u0].copy(),
    )
