"""The task primitive of Definition 9.1, as a Gymnasium wrapper over any labelled env.

## Description

A task primitive is the environment augmented with the set ``c`` of
constraints that held at some step of the episode (the start's labels are
not a step), plus an action that ends the episode. Where it ends is the *goal* ``g = (l, c)``: the labels of
the state it ended in and the violated constraints (:class:`~smc.skills.goals.Goal`).
The primitive for an expression ``p`` pays ``R_MAX`` for ending at a goal
``p`` is true of and ``R_MIN`` otherwise; every other step pays 0.

## Action Space

``Discrete(A + 1)`` where ``A`` is the wrapped env's number of actions:

| Num | Action | Effect |
|-----|--------|--------|
| 0 .. A-1 | the env's actions, "continue" | step the env, update ``c`` |
| A   | terminate | end the episode here, at goal ``(L(s), c)``; the env is not stepped |

Definition 9.1 writes the actions as ``A x {0, 1}``; terminating does not
depend on the env action (the episode ends in the current state), so the
``A`` terminating actions collapse into the single action ``A``. Value tables
therefore have ``A + 1`` action columns, terminate last. The executor of skill
machines disables it and acts on columns ``0 .. A-1`` only.

## Observation

``(obs, c)``: the wrapped env's observation and the violated-constraint index
``c`` in ``0 .. 2**|C| - 1`` (bit ``i``: ``constraints[i]`` held at some
step). Starts at 0 on every ``reset``, whatever the start's labels; each step
does ``c' = c | (l' & C)``, so leaving a constraint violates nothing.

## Rewards

0 on continuing steps; on termination ``R_MAX`` (1) if ``target`` is true of
the goal, else ``R_MIN`` (0). Without a ``target`` every reward is 0 and the
wrapper only reports goals (what world-value-function learners need: they
reward every goal at once with the extended reward, see
:func:`extended_reward`).

## Termination

On the terminate action, and also when the wrapped env terminates: a state
where the env ends the episode is a goal like any other (FrozenLake's holes
and its goal), so entering one ends the primitive there, with that state's
labels and the updated ``c``. ``info["goal"]`` holds the goal reached on the
terminating step. Truncation is passed through unchanged (not a goal).

## Info

Everything the wrapped env reports, plus ``"violated"`` (the violated set as
names) and, on termination, ``"goal"``.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import gymnasium
from gymnasium import spaces

from smc.errors import InputError
from smc.logic.boolexpr import BoolExpr
from smc.skills.goals import PENALTY, R_MAX, R_MIN, ConstraintSpace, Goal

__all__ = ["TaskPrimitive", "extended_reward", "labels_of_info"]


def labels_of_info(info: dict[str, Any], where: str) -> frozenset[str]:
    """``info["labels"]`` as a frozenset, or an InputError naming the env call that lacked it."""
    labels = info.get("labels")
    if labels is None:
        raise InputError(
            f"the env reported no info['labels'] from {where}",
            hint="wrap it with smc.envs.Labelled(env, labeller, propositions) or use --labeller",
        )
    return labels if isinstance(labels, frozenset) else frozenset(labels)


def extended_reward(reached: Goal, intended: Goal, desirable: bool) -> float:
    """The extended reward of ending at ``reached`` when learning about ``intended``.

    ``desirable`` says whether the task primitive rewards ``intended``
    (``Q_MAX`` learns with every goal desirable, ``Q_MIN`` with none).
    """
    if reached != intended:
        return PENALTY
    return R_MAX if desirable else R_MIN


class TaskPrimitive(gymnasium.Wrapper):
    """Definition 9.1 over a labelled env (see the module docstring for the tables).

    Args:
        env: an env that reports ``info["labels"]`` from ``reset`` and ``step``.
        constraints: the constraint propositions ``C`` (ordered).
        target: the expression rewarded on termination, or ``None`` for a
            reward-free primitive that only reports goals.

    Example:
        >>> import gymnasium
        >>> from smc.envs.office import OfficeEnv
        >>> primitive = TaskPrimitive(OfficeEnv(start="classic"), constraints=("decoration",))
        >>> (cell, violated), info = primitive.reset(seed=0)
        >>> (cell, violated), *_ = primitive.step(1)   # right, onto a plain cell
        >>> _, _, terminated, _, info = primitive.step(primitive.terminate_action)
        >>> terminated, str(info["goal"])
        (True, '{}')
    """

    def __init__(self, env: gymnasium.Env, constraints: Iterable[str] = (), target: BoolExpr | None = None) -> None:
        super().__init__(env)
        if not isinstance(env.action_space, spaces.Discrete):
            raise InputError(f"task primitives need a discrete action space, got {env.action_space}")
        self.space = ConstraintSpace(tuple(constraints))
        self.target = target
        self.n_env_actions = int(env.action_space.n)
        self.terminate_action = self.n_env_actions
        self.action_space = spaces.Discrete(self.n_env_actions + 1)
        self.observation_space = spaces.Tuple((env.observation_space, spaces.Discrete(self.space.size)))
        self._labels: frozenset[str] = frozenset()
        self._bits = 0
        self._violated = 0
        self._obs: Any = None
        self._done = True

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._labels = labels_of_info(info, "reset()")
        self._bits = self.space.bits(self._labels)
        self._violated = 0
        self._obs = obs
        self._done = False
        return (obs, 0), {**info, "violated": frozenset()}

    def _reward(self, goal: Goal) -> float:
        if self.target is None:
            return 0.0
        return R_MAX if goal.satisfies(self.target) else R_MIN

    def step(self, action: int):
        if self._done:
            raise InputError("step() called on a finished task primitive; call reset() first")
        action = int(action)
        if not 0 <= action <= self.terminate_action:
            raise InputError(f"action {action} is not one of 0..{self.terminate_action} (the last one terminates)")
        if action == self.terminate_action:
            goal = self.space.goal(self._labels, self._violated)
            self._done = True
            info = {"labels": self._labels, "violated": goal.violated, "goal": goal}
            return (self._obs, self._violated), self._reward(goal), True, False, info
        obs, _reward, terminated, truncated, info = self.env.step(action)
        labels = labels_of_info(info, "step()")
        bits = self.space.bits(labels)
        self._violated = self.space.step(self._violated, self._bits, bits)
        self._labels, self._bits, self._obs = labels, bits, obs
        info = {**info, "violated": self.space.subset(self._violated)}
        reward = 0.0
        if terminated:
            goal = self.space.goal(labels, self._violated)
            info["goal"] = goal
            reward = self._reward(goal)
        self._done = bool(terminated or truncated)
        return (obs, self._violated), reward, bool(terminated), bool(truncated), info
