"""How well primitives solve their own tasks, computed exactly on a tabular model.

``smc train`` shows this while learning ("primitives 7/8"): for each
proposition ``p``, the probability that acting greedily on the primitive
``p`` (terminate disabled, as a skill machine would) enters a state where
``p`` holds, averaged over the model's start states. The state distribution
over ``(s, c)`` is pushed forward step by step, so stochastic envs are
handled exactly and no env is stepped.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from smc.envs.model import TabularModel
from smc.logic.boolexpr import BoolExpr, var
from smc.skills.compose import compose_fast, greedy_actions
from smc.skills.protocol import TabularSkillPrimitives

__all__ = ["DEFAULT_HORIZON", "primitive_success", "reach_probability"]

#: Steps within which a primitive must reach its proposition.
DEFAULT_HORIZON = 200


def reach_probability(
    primitives: TabularSkillPrimitives,
    model: TabularModel,
    expression: BoolExpr,
    *,
    reach: BoolExpr | None = None,
    horizon: int = DEFAULT_HORIZON,
    start_states: Sequence[int] | None = None,
) -> float:
    """Probability that the greedy skill ``expression`` enters a state where ``reach`` holds.

    Args:
        primitives: the values to act on.
        model: the env's tabular model (its start states are the default starts).
        expression: the skill to act greedily on.
        reach: the label condition counted as success (default ``expression``
            with constraint primitives read on the current violated set).
        horizon: the step budget.
        start_states: starts to average over (default: the model's).
    """
    target = expression if reach is None else reach
    space = primitives.space
    actions = greedy_actions(compose_fast(expression, primitives.q_max, primitives.q_min, primitives.goals), primitives.n_actions)
    n_states, k = actions.shape
    successors = model.successors
    bits = space.bits_table(model.labels)
    # success[s', c']: entering s' with violated set c' satisfies the target.
    success = np.array(
        [[space.goal(model.labels[s], c).satisfies(target) for c in range(k)] for s in range(n_states)], dtype=bool
    )
    rows = np.repeat(np.arange(n_states), k)
    cols = np.tile(np.arange(k), n_states)
    chosen = actions[rows, cols]
    next_states = successors.states[rows, chosen]  # (S*K, W)
    weights = successors.probabilities[rows, chosen]
    next_violated = space.step(cols[:, None], bits[rows][:, None], bits[next_states])
    flat_next = next_states * k + next_violated
    done = success[next_states, next_violated] | model.terminal[next_states]
    gained = (weights * success[next_states, next_violated]).sum(axis=1)  # success mass per unit in (s, c)

    starts = list(model.start_states if start_states is None else start_states)
    mass = np.zeros(n_states * k)
    np.add.at(mass, np.asarray(starts) * k, 1.0 / len(starts))
    reached = 0.0
    carry = np.where(done, 0.0, weights)
    for _ in range(horizon):
        if not mass.any():
            break
        reached += float(mass @ gained)
        new_mass = np.zeros_like(mass)
        np.add.at(new_mass, flat_next.ravel(), (mass[:, None] * carry).ravel())
        mass = new_mass
    return reached


def primitive_success(primitives: TabularSkillPrimitives, model: TabularModel, *, horizon: int = DEFAULT_HORIZON) -> dict[str, float]:
    """Per proposition ``p``, :func:`reach_probability` of the primitive ``p``."""
    return {p: reach_probability(primitives, model, var(p), horizon=horizon) for p in primitives.propositions}
