"""Goals, violated-constraint sets and the rewards of task primitives (docs/THEORY.md section 6).

A *goal* is where a task primitive ended: the propositions true in the state
where it terminated plus the constraints that held at some step of the
episode (``g = l | hat(c)``; the start's labels are not a step). It is a pair of sets, never a flat set, so a
proposition ``p`` and its constraint primitive ``@p`` can both be part of one
goal without ambiguity. A skill expression ``e`` is true of a goal exactly when
``evaluate(e, goal.labels, goal.violated)`` is.

A *state goal* also names the state the primitive ended in (``Goal.state``):
the goals of the thesis' world value functions (chapter 5) are terminal
states, and a skill machine's label goals are their images under the
labelling. A skill expression reads only a goal's labels and violated set, so
it is true of a state goal exactly when it is true of that goal's label goal,
and every composition works on either kind of goal axis unchanged
(docs/THEORY.md section 10).

The violated set ``c`` is carried as an integer bit mask over the ordered
constraints (bit ``i`` set: ``constraints[i]`` was violated), so that a
primitive state is the pair ``(s, c)`` with ``c`` in ``0 .. 2**len(C) - 1``
and tables can be indexed by it. :class:`ConstraintSpace` does the
conversions and the update ``c' = c | (l' & C)``: a constraint is violated
when a state the episode steps into satisfies it, as ``G !p`` fails on a trace
exactly when some step's labels show ``p`` (docs/THEORY.md section 6 proves
the two agree; leaving a constraint the episode started on is no violation).

Rewards: terminating at a desirable goal pays :data:`R_MAX`, at an undesirable
one :data:`R_MIN`; world value functions are learned with the *extended*
reward, which pays :data:`PENALTY` for terminating at a goal other than the
one being learned about. ``PENALTY = R_MIN - R_MAX = -1``: with discounting
and rewards in ``[0, 1]`` every return (including never terminating, which
returns 0) lies in ``[R_MIN, R_MAX]``, so any value strictly below ``R_MIN``
makes terminating at an unintended goal strictly worse than anything else.
The thesis' bound ``min(R_MIN, (R_MIN - R_MAX) * D)`` (``D`` the diameter)
exists for undiscounted returns; taking ``D = 1`` keeps the tables inside
``[-1, 1]``, one scale for every environment, however large its diameter.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar, overload

import numpy as np

from smc.errors import FormatError, InputError
from smc.limits import MAX_CONSTRAINTS
from smc.logic.boolexpr import BoolExpr, evaluate

__all__ = [
    "PENALTY",
    "R_MAX",
    "R_MIN",
    "ConstraintSpace",
    "Goal",
    "order_goals",
]

#: A violated-set index or constraint-bit mask: one int, or an array of them.
Mask = TypeVar("Mask", int, np.ndarray)

#: Reward for terminating at a desirable goal.
R_MAX = 1.0
#: Reward for terminating at an undesirable goal.
R_MIN = 0.0
#: Extended-reward penalty for terminating at a goal other than the intended one.
PENALTY = R_MIN - R_MAX


@dataclass(frozen=True)
class Goal:
    """A terminal outcome of a task primitive.

    Attributes:
        labels: the propositions true in the state where the primitive ended.
        violated: the constraints that held at some step of the episode
            (a subset of the bundle's constraints).
        state: for a state goal, the observation index of the state where
            the primitive ended; ``None`` for a label goal (any state
            showing ``labels``).
    """

    labels: frozenset[str]
    violated: frozenset[str] = frozenset()
    state: int | None = None

    def satisfies(self, expression: BoolExpr) -> bool:
        """Whether the skill expression ``expression`` is true of this goal."""
        return evaluate(expression, self.labels, self.violated)

    def sort_key(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """The key label-goal lists are ordered by: (sorted labels, sorted violated).

        State-goal lists have their own order, by state and then violated
        index (:meth:`ConstraintSpace.state_goals_of`).
        """
        return (tuple(sorted(self.labels)), tuple(sorted(self.violated)))

    def label_goal(self) -> Goal:
        """The label goal this goal is an instance of (itself for a label goal)."""
        return self if self.state is None else Goal(self.labels, self.violated)

    def to_json(self) -> dict[str, Any]:
        """``{"labels": [...], "violated": [...]}`` with sorted names, and ``"state"`` for a state goal."""
        labels, violated = self.sort_key()
        head = {} if self.state is None else {"state": self.state}
        return {**head, "labels": list(labels), "violated": list(violated)}

    @classmethod
    def from_json(cls, data: object, where: str = "goal") -> Goal:
        """Read :meth:`to_json` output, refusing anything else with a FormatError."""
        if not isinstance(data, dict) or set(data) - {"state"} != {"labels", "violated"}:
            raise FormatError(f"{where}: expected an object with 'labels', 'violated' and optionally 'state'")
        parts = []
        for key in ("labels", "violated"):
            names = data[key]
            if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
                raise FormatError(f"{where}.{key}: expected a list of names")
            if len(set(names)) != len(names):
                raise FormatError(f"{where}.{key}: repeated name")
            parts.append(frozenset(names))
        state = data.get("state")
        if "state" in data and (isinstance(state, bool) or not isinstance(state, int) or state < 0):
            raise FormatError(f"{where}.state: expected a non-negative integer")
        return cls(parts[0], parts[1], state)

    def __str__(self) -> str:
        shown = [*sorted(self.labels), *(f"@{c}" for c in sorted(self.violated))]
        where = "" if self.state is None else f"s{self.state}"
        return where + "{" + ", ".join(shown) + "}"


def order_goals(goals: Iterable[Goal]) -> tuple[Goal, ...]:
    """The distinct goals in the deterministic bundle order (see :meth:`Goal.sort_key`)."""
    return tuple(sorted(set(goals), key=Goal.sort_key))


@dataclass(frozen=True)
class ConstraintSpace:
    """The ``2**len(constraints)`` violated sets of a primitive, as bit masks.

    Attributes:
        constraints: the ordered constraint propositions; bit ``i`` of a
            violated index stands for ``constraints[i]``.
    """

    constraints: tuple[str, ...]

    def __post_init__(self) -> None:
        if len(set(self.constraints)) != len(self.constraints):
            raise InputError(f"constraints must be distinct, got {', '.join(self.constraints)}")
        if len(self.constraints) > MAX_CONSTRAINTS:
            raise InputError(f"at most {MAX_CONSTRAINTS} constraints are supported, got {len(self.constraints)}")

    @property
    def size(self) -> int:
        """How many violated sets there are: ``2**len(constraints)``."""
        return 1 << len(self.constraints)

    def bits(self, labels: Iterable[str]) -> int:
        """The mask of the constraints that are true in ``labels``."""
        present = labels if isinstance(labels, (set, frozenset)) else frozenset(labels)
        return sum(1 << i for i, name in enumerate(self.constraints) if name in present)

    def index(self, violated: Iterable[str]) -> int:
        """The index of a violated set given by names (which must be constraints)."""
        names = frozenset(violated)
        unknown = names - frozenset(self.constraints)
        if unknown:
            raise InputError(f"{min(unknown)!r} is not one of the constraints ({', '.join(self.constraints) or 'none'})")
        return self.bits(names)

    def subset(self, index: int) -> frozenset[str]:
        """The violated set named by ``index``."""
        return frozenset(name for i, name in enumerate(self.constraints) if index >> i & 1)

    def goal(self, labels: Iterable[str], index: int) -> Goal:
        """The goal of terminating with ``labels`` true and violated set ``index``."""
        return Goal(frozenset(labels), self.subset(index))

    def goals_of(self, label_sets: Sequence[frozenset[str]]) -> tuple[Goal, ...]:
        """Every label set paired with every violated set, in bundle order."""
        return order_goals(self.goal(labels, c) for labels in label_sets for c in range(self.size))

    def state_goals_of(self, labelled_states: Iterable[tuple[int, frozenset[str]]]) -> tuple[Goal, ...]:
        """State goals in bundle order: each ``(state, labels)`` by ascending state, then each violated index.

        Goal ``i * K + c`` is the ``i``-th state with violated index ``c``;
        with every state of an env included, that is ``state * K + c``.
        """
        return tuple(
            Goal(frozenset(labels), self.subset(c), int(state))
            for state, labels in sorted(labelled_states, key=lambda pair: pair[0])
            for c in range(self.size)
        )

    def bits_table(self, labels: Sequence[Iterable[str]]) -> np.ndarray:
        """:meth:`bits` of every state's labels: the int64 array ``(S,)`` array code indexes by state."""
        return np.array([self.bits(state_labels) for state_labels in labels], dtype=np.int64)

    @staticmethod
    def step(index: Mask, before_bits: Mask, after_bits: Mask) -> Mask:
        """``c' = c | (l' & C)`` on masks already restricted to the constraints.

        The one implementation of the update: ints for a single step, numpy
        arrays (broadcast) for learners and evaluators that step many at once.
        A step is given by both ends, but only the state entered counts:
        ``before_bits`` are not read, so leaving a constraint (the start's,
        or one entered earlier) violates nothing (docs/THEORY.md section 6).
        """
        return index | after_bits

    @overload
    @staticmethod
    def stage_step(index: int, before_bits: int, after_bits: int, same_stage: bool) -> int: ...
    @overload
    @staticmethod
    def stage_step(
        index: np.ndarray, before_bits: np.ndarray, after_bits: np.ndarray, same_stage: np.ndarray
    ) -> np.ndarray: ...

    @staticmethod
    def stage_step(index: Any, before_bits: Any, after_bits: Any, same_stage: Any) -> Any:
        """The violated set after a step of a skill machine: :meth:`step`, or empty when the stage changed.

        A skill machine starts every stage with nothing violated
        (docs/THEORY.md §5), so ``c`` is reset whenever a new stage starts
        (:meth:`same_stage`). The state that step entered is the new stage's
        start, whose labels no step of the stage entered: a pickup's labels
        that go off on the next step (Moving Targets) or a constraint the
        stage starts on and leaves violate nothing, as for a primitive episode.
        """
        return ConstraintSpace.step(index, before_bits, after_bits) * same_stage

    @overload
    @staticmethod
    def same_stage(state: int, next_state: int, reward: float) -> bool: ...
    @overload
    @staticmethod
    def same_stage(state: np.ndarray, next_state: np.ndarray, reward: np.ndarray) -> np.ndarray: ...

    @staticmethod
    def same_stage(state: Any, next_state: Any, reward: Any) -> Any:
        """Whether a machine step stays in its stage: the state did not move and nothing was paid.

        A repeating task (``--repeat``) that pays and stays in its state has
        finished a stage as surely as one that moves: the next starts afresh.
        Ints or arrays (broadcast).
        """
        return (next_state == state) & (reward == 0)

    @overload
    @staticmethod
    def advance(index: int, before_bits: int, after_bits: int, state: int, next_state: int, reward: float) -> int: ...
    @overload
    @staticmethod
    def advance(
        index: np.ndarray, before_bits: np.ndarray, after_bits: np.ndarray, state: np.ndarray, next_state: np.ndarray,
        reward: np.ndarray,
    ) -> np.ndarray: ...

    @staticmethod
    def advance(index: Any, before_bits: Any, after_bits: Any, state: Any, next_state: Any, reward: Any) -> Any:
        """A skill machine's violated set after one step: the one rule every runner applies.

        The executor, the baselines' learner and their evaluation all call
        this, so a skill machine measured by ``smc bench`` behaves as
        ``smc run`` runs it. ``before_bits`` and ``after_bits`` are the
        constraint bits of the env states the step left and entered;
        ``state``, ``next_state`` and ``reward`` the machine's step.
        """
        same = ConstraintSpace.same_stage(state, next_state, reward)
        return ConstraintSpace.stage_step(index, before_bits, after_bits, same)
