"""Bring your own continuous env: Gymnasium's ``Pendulum-v1`` with a labeller.

Pendulum knows nothing of smc, and its actions are a ``Box`` (a torque in
``[-2, 2]``), so ``smc train`` learns TD3 world value functions for it. Its
observation is ``(cos theta, sin theta, theta dot)`` with ``theta = 0``
upright; the labeller makes one proposition of it, ``up``: the pole within
about 25 degrees of upright (``cos theta >= UP_COSINE``). Nothing else is
needed: :class:`~smc.envs.labelled.Labelled` adds the labels, and the
labeller's ``possible_labels`` tells the learner which label sets a step can
show, so it need not find them by a random walk (a random torque rarely
swings the pole up).

Example:
    >>> from smc.envs import make_env
    >>> env = make_env("Pendulum-v1", labeller=pendulum_labeller)
    >>> obs, info = env.reset(seed=0)
    >>> env.propositions, env.action_space.shape
    (('up',), (1,))
"""

from __future__ import annotations

from typing import Any

__all__ = ["PENDULUM_PROPOSITIONS", "UP_COSINE", "pendulum_labeller"]

#: The labeller's one proposition.
PENDULUM_PROPOSITIONS: tuple[str, ...] = ("up",)

#: ``up`` holds where ``cos theta`` is at least this: within about 25 degrees of upright.
UP_COSINE = 0.9


def pendulum_labeller(obs: Any, info: dict[str, Any]) -> frozenset[str]:
    """``{"up"}`` where the pole is near upright, for ``--labeller smc.envs.pendulum:pendulum_labeller``."""
    return frozenset(PENDULUM_PROPOSITIONS) if float(obs[0]) >= UP_COSINE else frozenset()


pendulum_labeller.propositions = PENDULUM_PROPOSITIONS  # type: ignore[attr-defined]
pendulum_labeller.possible_labels = (frozenset(), frozenset(PENDULUM_PROPOSITIONS))  # type: ignore[attr-defined]
