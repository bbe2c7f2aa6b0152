"""The skill machine's zero-shot ratio by exact policy evaluation: a reference independent of the rollouts."""

from __future__ import annotations

from smc.baselines.ql import policy_values
from smc.bench.methods import experiment_context


def zero_shot_ratio(suite: str, experiment: str) -> float:
    """The greedy skill machine's mean return over the optimum, first task, from the product's start states.

    Policy evaluation on the bench's product MDP of the machine's own greedy actions: another path to the
    number the executor (``smc run --planner greedy``) and the bench's evaluation measure by rolling
    episodes out; in a deterministic env with every start run once, they agree to rounding.
    """
    context = experiment_context(suite, experiment)
    product = context.product
    values = policy_values(product, context.skill_values.argmax(axis=-1))
    return float(values[product.initials[0], product.starts, 0].mean() / product.optimum[0])
