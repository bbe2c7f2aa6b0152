"""Tabular skill primitives: the two world value functions as arrays.

``q_max`` and ``q_min`` are float32 arrays of shape ``(S, K, G, A + 1)``:

* ``S``: the env's states (its ``Discrete`` observation is the index);
* ``K = 2**len(constraints)``: the violated-constraint index ``c`` (bit ``i``
  set: ``constraints[i]`` held at some step of the stage);
* ``G``: the goals, in the order of :attr:`Primitives.goals`: either *label
  goals* (a label set and a violated set; sorted by (sorted labels, sorted
  violated), see :func:`~smc.skills.goals.order_goals`) or *state goals*
  (a goal state and a violated set; goal ``i * K + c`` is the ``i``-th goal
  state with violated index ``c``, see
  :meth:`~smc.skills.goals.ConstraintSpace.state_goals_of`);
* ``A + 1``: the env's ``A`` actions, then the terminate action (index ``A``).

``q_max[s, c, g, a]`` is the optimal extended-reward value of doing ``a`` in
``(s, c)`` when ending at goal ``g`` pays ``R_MAX`` = 1 and ending at any
other goal pays the penalty -1; ``q_min`` is the same with ``R_MIN`` = 0 at
``g``. float32 keeps bundles half the size of float64 and is exact enough:
values are sums of powers of gamma, and the comparisons that matter (which
action is greedy) are between values a factor gamma apart.

:class:`Primitives` satisfies :class:`~smc.skills.protocol.TabularSkillPrimitives`;
its file format is :mod:`smc.skills.bundle`.

State goals carry strictly more: in a deterministic env the value of a label
goal is the maximum over the goal states showing its labels (ending at the
best of them is the best way to end anywhere showing them), which
:func:`label_goal_primitives` computes, and composition reads only labels and
violated sets, so skill machines run on either kind alike. The global
planner (:mod:`smc.runtime.planner`) needs state goals: they say how well,
and how soon, the agent can reach one particular state.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from smc.discount import check_gamma
from smc.errors import InputError
from smc.skills.goals import ConstraintSpace, Goal, order_goals
from smc.skills.protocol import EnvFingerprint

__all__ = ["ARRAY_NAMES", "GOAL_KINDS", "METHODS", "Primitives", "label_goal_primitives"]

#: What a goal axis can hold: label goals (the skill machine's) or state goals (the thesis' WVF goals).
GOAL_KINDS = ("labels", "states")

#: How primitives can be made.
METHODS = ("q-learning", "value-iteration")
#: The two tables, by name.
ARRAY_NAMES = ("q_max", "q_min")


@dataclass(frozen=True, eq=False)
class Primitives:
    """The two world value functions every skill of an env is composed from.

    Attributes:
        q_max: float32 ``(S, K, G, A + 1)``, every goal desirable (see module docstring).
        q_min: float32, same shape, no goal desirable.
        goals: the goal list, in bundle order; index ``g`` of the arrays.
            All label goals or all state goals (see the module docstring).
        constraints: the constraints ``C``, in bit order.
        gamma: discount factor the values were computed with.
        env: the fingerprint of the env they belong to.
        method: ``"q-learning"`` or ``"value-iteration"``.
        steps: env steps of experience used (0 for value iteration).
        steps_requested: the training budget asked for.
        iterations: value-iteration sweeps, if that made them.
        seed: the learner's seed, if any.
        partial: training stopped before ``steps_requested``, or a checkpoint.
        hyperparameters: the learner's settings, as plain JSON values.
    """

    q_max: np.ndarray
    q_min: np.ndarray
    goals: tuple[Goal, ...]
    constraints: tuple[str, ...]
    gamma: float
    env: EnvFingerprint
    method: str
    steps: int = 0
    steps_requested: int = 0
    iterations: int | None = None
    seed: int | None = None
    partial: bool = False
    hyperparameters: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        arrays = []
        for name in ARRAY_NAMES:
            array = np.ascontiguousarray(getattr(self, name), dtype=np.float32)
            if array is getattr(self, name) and array.flags.writeable:
                array = array.copy()
            array.setflags(write=False)
            arrays.append(array)
        q_max, q_min = arrays
        space = ConstraintSpace(tuple(self.constraints))
        if q_max.ndim != 4 or q_max.shape != q_min.shape:
            raise InputError(f"q_max and q_min must share a 4-d shape (S, K, G, A+1), got {q_max.shape} and {q_min.shape}")
        _, n_violated, n_goals, n_actions = q_max.shape
        if n_violated != space.size:
            raise InputError(f"{len(self.constraints)} constraints need {space.size} violated sets, arrays have {n_violated}")
        if n_goals != len(self.goals):
            raise InputError(f"arrays have {n_goals} goals, the goal list {len(self.goals)}")
        if self.goals and self.goals[0].state is not None:
            self._check_state_goals(space, q_max.shape[0])
        elif order_goals(self.goals) != tuple(self.goals):
            raise InputError("goals must be distinct and in bundle order (sorted labels, then sorted violated)")
        known, chosen = frozenset(self.env.propositions), frozenset(self.constraints)
        for goal in self.goals:
            if not goal.labels <= known or not goal.violated <= chosen:
                raise InputError(f"goal {goal} names something that is not a proposition or constraint")
        if not chosen <= known:
            raise InputError(f"constraint {min(chosen - known)!r} is not a proposition of the env")
        if n_actions < 2:
            raise InputError("arrays need at least one env action plus the terminate action")
        check_gamma(self.gamma)
        if self.method not in METHODS:
            raise InputError(f"method must be one of {', '.join(METHODS)}, got {self.method!r}")
        object.__setattr__(self, "q_max", q_max)
        object.__setattr__(self, "q_min", q_min)
        object.__setattr__(self, "goals", tuple(self.goals))
        object.__setattr__(self, "constraints", tuple(self.constraints))
        object.__setattr__(self, "hyperparameters", dict(self.hyperparameters))

    def _check_state_goals(self, space: ConstraintSpace, n_states: int) -> None:
        if any(goal.state is None for goal in self.goals):
            raise InputError("goals must be all label goals or all state goals")
        states = [goal.state for goal in self.goals[:: space.size]]
        labels = [goal.labels for goal in self.goals[:: space.size]]
        if states != sorted(set(states)) or not 0 <= states[0] <= states[-1] < n_states:  # type: ignore[type-var, operator]
            raise InputError(f"goal states must be distinct, ascending and in 0..{n_states - 1}")
        if tuple(self.goals) != space.state_goals_of(zip(states, labels)):  # type: ignore[arg-type]
            raise InputError("state goals must list every violated set of each goal state, in violated-index order")

    # -- shape ----------------------------------------------------------------

    @property
    def propositions(self) -> tuple[str, ...]:
        """The env's propositions (goal labels are drawn from these)."""
        return self.env.propositions

    @property
    def space(self) -> ConstraintSpace:
        """The violated-set bit masks of :attr:`constraints`."""
        return ConstraintSpace(self.constraints)

    @property
    def n_states(self) -> int:
        """``S``: the env's observations."""
        return self.q_max.shape[0]

    @property
    def goal_kind(self) -> str:
        """``"states"`` when the goals are state goals, else ``"labels"``."""
        return "states" if self.goals and self.goals[0].state is not None else "labels"

    @property
    def goal_states(self) -> tuple[int, ...]:
        """The goal states, ascending (empty for label goals): goal ``i * K + c`` ends in the ``i``-th."""
        if self.goal_kind != "states":
            return ()
        return tuple(goal.state for goal in self.goals[:: self.n_violated])  # type: ignore[misc]

    @property
    def n_violated(self) -> int:
        """``K = 2**len(constraints)``."""
        return self.q_max.shape[1]

    @property
    def n_goals(self) -> int:
        """``G``: the goals."""
        return self.q_max.shape[2]

    @property
    def n_actions(self) -> int:
        """``A``: the env's actions (the arrays have one more column, terminate)."""
        return self.q_max.shape[3] - 1

    @property
    def terminate_action(self) -> int:
        """The column of the terminate action (``A``)."""
        return self.q_max.shape[3] - 1

    def values(self, observation: int, violated: int) -> tuple[np.ndarray, np.ndarray]:
        """``(q_max, q_min)`` at ``(observation, violated)``, each of shape ``(G, A + 1)``."""
        return self.q_max[observation, violated], self.q_min[observation, violated]

    def replace(self, **changes: Any) -> Primitives:
        """A copy with some fields changed."""
        fields = {name: getattr(self, name) for name in self.__dataclass_fields__}
        fields.update(changes)
        return Primitives(**fields)


def label_goal_primitives(primitives: Primitives) -> Primitives:
    """The label-goal primitives of state-goal ones: each label goal's values are the maximum over its goal states.

    Exact for deterministic envs (the best way to end anywhere showing a
    label set is to end at the best state showing it); in a stochastic env
    aiming at a set can beat aiming at its best member, and this is a lower
    bound. Label-goal primitives are returned as they are.
    """
    if primitives.goal_kind != "states":
        return primitives
    label_goals = order_goals(goal.label_goal() for goal in primitives.goals)
    index = {goal: i for i, goal in enumerate(label_goals)}
    owner = np.array([index[goal.label_goal()] for goal in primitives.goals])
    tables = []
    for table in (primitives.q_max, primitives.q_min):
        derived = np.stack([table[:, :, owner == j].max(axis=2) for j in range(len(label_goals))], axis=2)
        tables.append(derived)
    return primitives.replace(q_max=tables[0], q_min=tables[1], goals=label_goals)
