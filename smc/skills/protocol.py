"""What the runtime needs of skill primitives, whatever they are made of.

The executor (:mod:`smc.runtime.execute`), few-shot learning and the value
pictures read primitives only through these protocols, so a new kind (a
network-backed one, say) plugs in by satisfying :class:`SkillPrimitives`
and adding a bundle kind (:mod:`smc.skills.bundle`), without touching them.

* :class:`SkillPrimitives`: per observation and violated set, the two world
  value functions over every goal and action (``values``), plus what makes a
  skill machine and an env checkable against them. This is all the general
  composition path and the executor's checks use.
* :class:`ContinuousSkillPrimitives`: primitives for a ``Box`` of actions
  (TD3's actors and critics). With no finite action set there is no table
  of action values to compose: they give, per goal and world value
  function, an actor action and its value (``act``), and the executor
  composes per goal (every Boolean composition of ``Q_MAX`` and ``Q_MIN``
  equals one of them at each goal).
* :class:`TabularSkillPrimitives`: primitives that are whole tables indexed
  by a ``Discrete`` observation. The executor's fast path precomputes an
  action table per machine state from them, and few-shot learning and the
  exact evaluators need them; :func:`tabular` says whether a value is one.

:class:`EnvFingerprint` identifies the env primitives belong to; every
bundle kind records it, and :func:`fingerprint_of` computes it for an env.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import gymnasium
import numpy as np

from smc.envs.model import propositions_of
from smc.errors import InputError
from smc.skills.goals import ConstraintSpace, Goal

__all__ = [
    "ContinuousSkillPrimitives",
    "EnvFingerprint",
    "SkillPrimitives",
    "TabularSkillPrimitives",
    "fingerprint_of",
    "require_tabular",
    "tabular",
]


@dataclass(frozen=True)
class EnvFingerprint:
    """What identifies the env a bundle belongs to.

    Attributes:
        env_id: the Gymnasium id (``env.spec.id``), or the class name.
        observation_space: ``str`` of the observation space, e.g. ``Discrete(108)``.
        action_space: ``str`` of the action space, e.g. ``Discrete(4)``.
        propositions: the env's ordered propositions.
    """

    env_id: str
    observation_space: str
    action_space: str
    propositions: tuple[str, ...]

    @property
    def digest(self) -> str:
        """``sha256:`` of the canonical JSON of the four fields."""
        text = json.dumps(
            [self.env_id, self.observation_space, self.action_space, list(self.propositions)],
            separators=(",", ":"),
        )
        return "sha256:" + hashlib.sha256(text.encode()).hexdigest()

    def differences(self, other: EnvFingerprint) -> list[str]:
        """Human-readable ``field: mine != theirs`` lines, empty when equal."""
        lines = []
        for name in ("env_id", "observation_space", "action_space", "propositions"):
            mine, theirs = getattr(self, name), getattr(other, name)
            if mine != theirs:
                show = (lambda v: ",".join(v)) if name == "propositions" else str
                lines.append(f"{name.replace('_', ' ')} {show(mine)!s} (bundle) != {show(theirs)!s} (env)")
        return lines

    def to_json(self) -> dict[str, Any]:
        return {
            "id": self.env_id,
            "observation_space": self.observation_space,
            "action_space": self.action_space,
            "propositions": list(self.propositions),
            "fingerprint": self.digest,
        }


def fingerprint_of(env: gymnasium.Env) -> EnvFingerprint:
    """The :class:`EnvFingerprint` of a (possibly wrapped) labelled env."""
    propositions = propositions_of(env)
    if propositions is None:
        raise InputError(
            "the env declares no propositions",
            hint="wrap it with smc.envs.Labelled(env, labeller, propositions) or use --labeller",
        )
    spec = env.spec
    env_id = spec.id if spec is not None else type(env.unwrapped).__name__
    return EnvFingerprint(env_id, str(env.observation_space), str(env.action_space), tuple(propositions))


@runtime_checkable
class SkillPrimitives(Protocol):
    """The two world value functions of an env, as the runtime reads them.

    ``values(observation, violated)`` returns ``(q_max, q_min)``, each of
    shape ``(G, A + 1)``: one row per goal of :attr:`goals` and one column per
    env action plus the terminate action (last). A network-backed kind
    evaluates both networks once for all goals here (batched).
    """

    @property
    def propositions(self) -> tuple[str, ...]:
        """The env's propositions (goal labels are drawn from these)."""
        ...

    @property
    def constraints(self) -> tuple[str, ...]:
        """The constraints ``C``, in violated-set bit order."""
        ...

    @property
    def goals(self) -> tuple[Goal, ...]:
        """The goal axis of :meth:`values`, in bundle order."""
        ...

    @property
    def gamma(self) -> float:
        """The discount the values were learned with."""
        ...

    @property
    def env(self) -> EnvFingerprint:
        """The env they belong to."""
        ...

    @property
    def n_actions(self) -> int:
        """``A``: the env's actions (values have one more column, terminate)."""
        ...

    @property
    def method(self) -> str:
        """How the values were made (``"value-iteration"``, ``"q-learning"``, ...)."""
        ...

    @property
    def space(self) -> ConstraintSpace:
        """The violated-set bit masks of :attr:`constraints`."""
        ...

    def values(self, observation: Any, violated: int) -> tuple[np.ndarray, np.ndarray]:
        """``(q_max, q_min)`` at an observation and violated index, each ``(G, A + 1)``."""
        ...


@runtime_checkable
class BatchedSkillPrimitives(SkillPrimitives, Protocol):
    """Primitives that evaluate many observations in one call, over the env actions only (networks do).

    The executor composes skills on these directly: no terminate column to
    build (it is disabled when executing) and then drop.
    """

    def batch_values(self, observations: Any, violated: Any) -> tuple[np.ndarray, np.ndarray]:
        """``(q_max, q_min)`` for ``N`` observations and violated indices, each ``(N, G, A)``."""
        ...


@runtime_checkable
class ContinuousSkillPrimitives(Protocol):
    """World value functions over a ``Box`` of actions, each an actor and a critic per goal."""

    @property
    def propositions(self) -> tuple[str, ...]: ...
    @property
    def constraints(self) -> tuple[str, ...]: ...
    @property
    def goals(self) -> tuple[Goal, ...]: ...
    @property
    def gamma(self) -> float: ...
    @property
    def env(self) -> EnvFingerprint: ...
    @property
    def method(self) -> str: ...
    @property
    def space(self) -> ConstraintSpace: ...

    @property
    def action_low(self) -> np.ndarray:
        """The action box's lower bounds, ``(A,)``."""
        ...

    @property
    def action_high(self) -> np.ndarray:
        """... and its upper bounds."""
        ...

    def act(self, observations: Any, violated: Any) -> tuple[np.ndarray, np.ndarray]:
        """``(actions (N, 2, G, A), values (N, 2, G))``: each function's (``Q_MAX`` first) actor action per goal, and its value there."""
        ...


@runtime_checkable
class TabularSkillPrimitives(SkillPrimitives, Protocol):
    """Primitives that are whole tables ``(S, K, G, A + 1)`` over a ``Discrete`` observation."""

    @property
    def q_max(self) -> np.ndarray:
        """``Q_MAX`` with every goal desirable, float32 ``(S, K, G, A + 1)``."""
        ...

    @property
    def q_min(self) -> np.ndarray:
        """``Q_MIN`` with no goal desirable, the same shape."""
        ...

    @property
    def n_states(self) -> int:
        """``S``: the env's observations."""
        ...

    @property
    def n_violated(self) -> int:
        """``K = 2**len(constraints)``."""
        ...

    @property
    def terminate_action(self) -> int:
        """The column of the terminate action (``A``)."""
        ...


def tabular(primitives: SkillPrimitives) -> bool:
    """Whether ``primitives`` are tables (the fast path, few-shot learning and exact evaluation need them)."""
    return isinstance(primitives, TabularSkillPrimitives)


def require_tabular(primitives: SkillPrimitives, purpose: str) -> TabularSkillPrimitives:
    """``primitives`` as tables, or an InputError saying ``purpose`` needs tabular primitives."""
    if not isinstance(primitives, TabularSkillPrimitives):
        raise InputError(
            f"{purpose} needs tabular primitives; these are {type(primitives).__name__} "
            f"(for env {primitives.env.env_id})"
        )
    return primitives
