"""The product of a tabular env and one or more reward machines, as the arrays learners step through.

A learner of any method sees the same thing: env state ``s``, machine state
``u``, and for QL-SM the violated-constraint index ``c``. Several tasks
learned at once (the thesis' multi-task office experiment, where each
episode draws its task uniformly) are one *union* machine: the machines'
states side by side, numbered ``0 .. U - 1``, each task starting in its own
initial state. Nothing is shared between the tasks' states, so Q-learning
on the union is Q-learning on each task; CRM and HRM share experience
across every state of every machine, as Toro Icarte et al. (2022) do.

The env reads only the labels of the state a step enters (docs/THEORY.md
section 1), so the machine's move is a table ``next_machine[s', u]``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from smc.discount import check_gamma
from smc.envs.model import TabularModel
from smc.envs.solve import RewardMachineLike, product_mdp, solve
from smc.errors import InputError
from smc.skills.goals import ConstraintSpace

__all__ = ["MachineUnion", "TaskProduct", "task_product"]


@dataclass(frozen=True)
class MachineUnion:
    """Reward machines side by side: what :func:`smc.envs.solve.product_mdp` reads of one machine.

    Attributes:
        machines: the machines, in task order.
        offsets: where each machine's states start in the union's numbering.
    """

    machines: tuple[RewardMachineLike, ...]
    offsets: tuple[int, ...]

    @classmethod
    def of(cls, machines: Sequence[RewardMachineLike]) -> MachineUnion:
        if not machines:
            raise InputError("a task product needs at least one reward machine")
        offsets = tuple(int(x) for x in np.cumsum([0, *(m.states for m in machines)])[:-1])
        return cls(tuple(machines), offsets)

    @property
    def initial(self) -> int:
        return self.offsets[0] + self.machines[0].initial

    @property
    def initials(self) -> tuple[int, ...]:
        """Each task's initial state in the union's numbering."""
        return tuple(offset + m.initial for offset, m in zip(self.offsets, self.machines))

    @property
    def states(self) -> int:
        return self.offsets[-1] + self.machines[-1].states

    def _lift(self, attribute: str) -> frozenset[int]:
        return frozenset(o + u for o, m in zip(self.offsets, self.machines) for u in getattr(m, attribute))

    @property
    def terminal_states(self) -> frozenset[int]:
        return self._lift("terminal_states")

    @property
    def accepting_states(self) -> frozenset[int]:
        return self._lift("accepting_states")

    def step(self, state: int, labels: frozenset[str]) -> tuple[int, float]:
        task = int(np.searchsorted(self.offsets, state, side="right")) - 1
        next_state, reward = self.machines[task].step(state - self.offsets[task], labels)
        return self.offsets[task] + next_state, reward


@dataclass(frozen=True, eq=False)
class TaskProduct:
    """Everything a learner or the evaluator needs, as read-only numpy arrays.

    Attributes:
        names: the tasks' names, in order.
        gamma: the discount of every task.
        successors, probabilities: the env's sparse transitions ``(S, A, K)``.
        deterministic: one successor per action (exact one-step updates apply).
        starts: the env's start states.
        initials: each task's initial machine state ``(T,)``.
        next_machine: ``(S, U)``, the machine state after entering ``s'`` from ``u``.
        reward: ``(S, U)``, that transition's reward.
        ends: ``(S, U)`` bool, entering ``(s', u')`` ends the episode (a
            terminal machine state or a terminal env state).
        env_terminal: ``(S,)`` bool.
        accepting, terminal: ``(U,)`` bool.
        task_of: ``(U,)``, which task each machine state belongs to.
        constraint_bits: ``(S,)``, the constraints true in each state, as
            bits over :attr:`space` (what QL-SM's skills are indexed by).
        space: the constraint space.
        optimum: ``(T,)``, each task's optimal discounted return averaged
            over the start states (:func:`smc.envs.solve`): the yardstick.
    """

    names: tuple[str, ...]
    gamma: float
    successors: np.ndarray
    probabilities: np.ndarray
    deterministic: bool
    starts: np.ndarray
    initials: np.ndarray
    next_machine: np.ndarray
    reward: np.ndarray
    ends: np.ndarray
    env_terminal: np.ndarray
    accepting: np.ndarray
    terminal: np.ndarray
    task_of: np.ndarray
    constraint_bits: np.ndarray
    space: ConstraintSpace
    optimum: np.ndarray

    @property
    def n_states(self) -> int:
        return int(self.successors.shape[0])

    @property
    def n_actions(self) -> int:
        return int(self.successors.shape[1])

    @property
    def n_machine(self) -> int:
        return int(self.next_machine.shape[1])

    @property
    def n_tasks(self) -> int:
        return len(self.names)

    def sample(self, s: np.ndarray, a: np.ndarray, draw: np.ndarray) -> np.ndarray:
        """Next env states for ``(s, a)`` given uniform draws in [0, 1)."""
        if self.deterministic:
            return self.successors.ravel()[s * self.n_actions + a]
        cumulative = np.cumsum(self.probabilities[s, a], axis=-1)
        k = np.minimum((cumulative <= draw[..., None]).sum(axis=-1), self.successors.shape[2] - 1)
        return self.successors[s, a, k]


def task_product(
    model: TabularModel,
    machines: Sequence[RewardMachineLike],
    gamma: float,
    *,
    names: Sequence[str] | None = None,
    constraints: Sequence[str] = (),
) -> TaskProduct:
    """Build the product of ``model`` and the union of ``machines``.

    Args:
        model: the env's tabular model.
        machines: one reward machine (or skill machine) per task.
        gamma: the tasks' discount.
        names: the tasks' names (default ``task1``, ``task2``, ...).
        constraints: the constraint propositions QL-SM's skills track.

    Raises:
        InputError: no machines, names that do not match, a bad gamma.
    """
    gamma = check_gamma(gamma)
    union = MachineUnion.of(machines)
    names = tuple(names) if names is not None else tuple(f"task{i + 1}" for i in range(len(machines)))
    if len(names) != len(machines):
        raise InputError(f"{len(machines)} machines but {len(names)} task names")
    product = product_mdp(model, union)
    space = ConstraintSpace(tuple(constraints))
    task_of = np.repeat(np.arange(len(machines)), [m.states for m in machines])
    optimum = np.array([solve(model, m, gamma).mean_value for m in machines])
    arrays = {
        "successors": product.successors,
        "probabilities": product.probabilities,
        "starts": np.array(model.start_states, dtype=np.int64),
        "initials": np.array(union.initials, dtype=np.int64),
        "next_machine": product.next_machine,
        "reward": product.reward,
        "ends": product.terminal[None, :] | product.env_terminal[:, None],
        "env_terminal": product.env_terminal,
        "accepting": product.accepting,
        "terminal": product.terminal,
        "task_of": task_of,
        "constraint_bits": space.bits_table(model.labels),
        "optimum": optimum,
    }
    for name, array in arrays.items():
        arrays[name] = array = np.ascontiguousarray(array)  # flat views in the learners' inner loop
        array.setflags(write=False)
    return TaskProduct(
        names=names, gamma=gamma, deterministic=product.successors.shape[2] == 1, space=space, **arrays
    )
