"""Reference world values for envs without a tabular model, and how far learned ones are from them.

An env with no :class:`~smc.envs.model.TabularModel` (Moving Targets: the
positions of seven things, respawned at random) cannot be value-iterated,
but it may still know its optimal values from where it stands, by search:
such an env offers ``reference_values(goals, constraints, violated, gamma)``,
the ``(G, A)`` array of ``Q_MAX`` for the env actions from its current state
(:meth:`smc.envs.moving_targets.MovingTargetsEnv.reference_values`). This
module turns that into

* :class:`ReferencePrimitives`, skill primitives the executor runs like any
  other: running a skill machine on them separates what composition and
  the machine achieve from what learning achieves (if the reference values
  fall short of a yardstick, the learner is not to blame);
* :func:`value_errors`, learned primitives measured against the reference
  on sampled states: the error of ``Q_MAX`` by distance to the goal, and
  how often the learned values pick an optimal action, which is what a
  greedy executor needs of them.

``Q_MIN`` is 0 wherever the env never ends an episode itself (never
terminating and terminating at the goal both return 0), which is what the
reference reports.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np

from smc.discount import DEFAULT_GAMMA, check_gamma
from smc.envs.model import possible_labels_of, suggested_constraints_of
from smc.errors import InputError
from smc.logic.boolexpr import BoolExpr
from smc.skills.compose import compose, skill_values
from smc.skills.goals import PENALTY, ConstraintSpace, Goal
from smc.skills.protocol import EnvFingerprint, fingerprint_of

__all__ = ["ReferencePrimitives", "ValueErrors", "has_reference", "reference_q_max", "value_errors"]


def has_reference(env: gymnasium.Env) -> bool:
    """Whether the env (unwrapped) can compute its own optimal values."""
    return callable(getattr(env.unwrapped, "reference_values", None))


def reference_q_max(env: gymnasium.Env, goals: Sequence[Goal], constraints: Sequence[str], violated: int,
                    gamma: float) -> np.ndarray:
    """The env's optimal ``Q_MAX`` from its current state for every goal and env action, ``(G, A)``."""
    if not has_reference(env):
        raise InputError(f"the env {type(env.unwrapped).__name__} cannot compute reference values")
    space = ConstraintSpace(tuple(constraints))
    pairs = [(goal.labels, goal.violated) for goal in goals]
    searcher: Any = env.unwrapped  # has_reference checked it offers the method
    return np.asarray(searcher.reference_values(pairs, space.constraints, space.subset(violated), gamma))


class ReferencePrimitives:
    """Skill primitives whose values come from the env's own search, not from learning.

    ``values`` ignores the observation it is given and reads the env's
    current state, so it is only meaningful on the env instance the
    executor is stepping (pass the same object).

    Args:
        env: an env offering ``reference_values``.
        goals, constraints, gamma: as a bundle's (``like`` copies them from one).
    """

    method = "reference"

    def __init__(self, env: gymnasium.Env, goals: Sequence[Goal], constraints: Sequence[str], gamma: float) -> None:
        if not has_reference(env):
            raise InputError(f"the env {type(env.unwrapped).__name__} cannot compute reference values")
        self._env = env
        self.goals = tuple(goals)
        self.constraints = tuple(constraints)
        self.space = ConstraintSpace(self.constraints)
        self.gamma = float(gamma)
        self.env: EnvFingerprint = fingerprint_of(env)
        if not isinstance(env.action_space, gymnasium.spaces.Discrete):
            raise InputError(f"reference values need a Discrete action space, got {env.action_space}")
        self.n_actions = int(env.action_space.n)

    @classmethod
    def like(cls, primitives: Any, env: gymnasium.Env) -> ReferencePrimitives:
        """Reference primitives with the goals, constraints and discount of ``primitives``."""
        return cls(env, primitives.goals, primitives.constraints, primitives.gamma)

    @classmethod
    def for_env(cls, env: gymnasium.Env, constraints: Sequence[str] | None = None,
                gamma: float = DEFAULT_GAMMA) -> ReferencePrimitives:
        """Reference primitives over every goal the env can show, as a trained bundle's would be.

        ``constraints`` default to the env's suggested ones (Moving Targets:
        all five propositions); goals are its possible label sets times
        every violated set, in bundle order.
        """
        label_sets = possible_labels_of(env)
        if label_sets is None:
            raise InputError(f"the env {type(env.unwrapped).__name__} cannot list its possible label sets")
        chosen = tuple(constraints if constraints is not None else suggested_constraints_of(env))
        space = ConstraintSpace(chosen)
        return cls(env, space.goals_of(sorted(set(label_sets) | {frozenset()}, key=sorted)), chosen, check_gamma(gamma))

    @property
    def propositions(self) -> tuple[str, ...]:
        return self.env.propositions

    def values(self, observation: Any, violated: int) -> tuple[np.ndarray, np.ndarray]:
        """``(q_max, q_min)``, each ``(G, A + 1)``; terminate is disabled by the executor (the penalty)."""
        q_max = reference_q_max(self._env, self.goals, self.constraints, violated, self.gamma)
        pad = np.full((len(self.goals), 1), PENALTY)
        return np.concatenate([q_max, pad], axis=1), np.concatenate([np.zeros_like(q_max), pad], axis=1)


@dataclass(frozen=True)
class ValueErrors:
    """Learned ``Q_MAX`` against the reference on sampled states, over the goals still reachable.

    Attributes:
        samples: states measured.
        by_distance: ``(first step, last step, pairs, mean learned, mean reference, mean absolute error)``
            per band of distances to the goal (the reference's ``log_gamma``
            of its best action value), nearest first.
        unreachable_error: mean ``|learned|`` over pairs whose reference is 0.
        optimal_action: share of (state, goal) pairs with a reachable goal
            where the learned greedy action is one of the reference's best.
        mean_absolute_error: over every reachable (state, goal, action).
        skills: ``(skill, share)``: for each skill expression asked about, the
            share of states where the greedy action on the composed learned
            values is optimal for the composed reference values (what a skill
            machine's executor does with them).
    """

    samples: int
    by_distance: tuple[tuple[int, int, int, float, float, float], ...]
    unreachable_error: float
    optimal_action: float
    mean_absolute_error: float
    skills: tuple[tuple[str, float], ...] = ()

    def lines(self) -> list[str]:
        """A short table for people."""
        out = [f"{self.samples} states: mean |error| {self.mean_absolute_error:.3f}, learned greedy action optimal "
               f"for {self.optimal_action:.1%} of reachable (state, goal) pairs, |value| where unreachable "
               f"{self.unreachable_error:.3f}",
               f"{'steps':>7} {'pairs':>6} {'learned':>8} {'exact':>7} {'|error|':>8}"]
        out += [f"{f'{lo}-{hi}':>7} {n:6d} {lv:8.3f} {rv:7.3f} {e:8.3f}" for lo, hi, n, lv, rv, e in self.by_distance]
        out += [f"skill {skill}: greedy action optimal in {share:.1%} of states" for skill, share in self.skills]
        return out


#: The bands of distances :func:`value_errors` reports (first and last step of each).
BANDS = ((1, 2), (3, 4), (5, 6), (7, 9), (10, 14), (15, 20), (21, 1000))


def value_errors(primitives: Any, env: gymnasium.Env, *, samples: int = 500, seed: int = 0,
                 walk: int = 20, violated: Sequence[int] = (0,), skills: Sequence[BoolExpr] = ()) -> ValueErrors:
    """Measure network primitives (``batch_values``) against the env's reference values.

    States come from ``samples`` random walks of up to ``walk`` steps from
    seeded resets (a walk's last state is measured), each with every
    violated set of ``violated``; ``skills`` are composed on both.
    """
    rng = np.random.default_rng(seed)
    observations, references, sets = [], [], []
    for index in range(samples):
        observation, _ = env.reset(seed=int(rng.integers(2**31)) if index == 0 else None)
        for _ in range(int(rng.integers(walk + 1))):
            observation, *_ = env.step(int(rng.integers(primitives.n_actions)))
        for c in violated:
            observations.append(observation)
            sets.append(c)
            references.append(reference_q_max(env, primitives.goals, primitives.constraints, c, primitives.gamma))
    learned_max, learned_min = primitives.batch_values(np.asarray(observations), np.asarray(sets))  # (N, G, A)
    learned = learned_max.astype(np.float64)
    reference = np.stack(references)
    reachable = reference.max(axis=2) > 0  # (N, G)
    errors = np.abs(learned - reference)
    best = reference.max(axis=2, keepdims=True)
    chosen = np.take_along_axis(reference, learned.argmax(axis=2)[..., None], axis=2)
    optimal = (np.abs(chosen - best) < 1e-9)[..., 0]
    steps = np.rint(np.log(np.maximum(best[..., 0], 1e-12)) / np.log(primitives.gamma)).astype(int)
    rows = []
    for lo, hi in BANDS:
        pick = reachable & (steps >= lo) & (steps <= hi)
        if pick.any():
            rows.append((lo, hi, int(pick.sum()), float(learned.max(axis=2)[pick].mean()),
                         float(best[..., 0][pick].mean()), float(errors[pick].mean())))
    agreement = []
    for skill in skills:
        exact = skill_values(compose(skill, reference, np.zeros_like(reference), primitives.goals))
        mine = skill_values(compose(skill, learned, learned_min, primitives.goals))
        picked = np.take_along_axis(exact, mine.argmax(axis=1)[:, None], axis=1)[:, 0]
        agreement.append((str(skill), float(np.mean(np.abs(picked - exact.max(axis=1)) < 1e-9))))
    return ValueErrors(
        samples=len(observations),
        by_distance=tuple(rows),
        unreachable_error=float(np.abs(learned)[~reachable].mean()) if (~reachable).any() else 0.0,
        optimal_action=float(optimal[reachable].mean()) if reachable.any() else 1.0,
        mean_absolute_error=float(errors[reachable].mean()) if reachable.any() else 0.0,
        skills=tuple(agreement),
    )
