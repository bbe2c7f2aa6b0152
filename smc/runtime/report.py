"""Summaries of executed episodes, measured against the optimum where it is known.

:func:`summarize` turns :class:`~smc.runtime.execute.Episode` records into the
numbers ``smc run`` prints: success, failure and timeout rates, mean steps,
mean discounted return and, for envs with a tabular model, the optimal return
from the same start states (by :func:`smc.envs.solve`) and the ratio of the
two. Skill machines are recursively optimal, not globally optimal, so that
ratio is the honest measure of how much a zero-shot run leaves on the table.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from smc.envs.model import TabularModel
from smc.envs.solve import solve
from smc.runtime.execute import Episode, SkillMachineLike

__all__ = ["RunSummary", "learning_optimum", "optimal_returns", "summarize"]


@dataclass(frozen=True)
class RunSummary:
    """What a batch of episodes achieved.

    Attributes:
        episodes: how many episodes ran.
        success_rate: fraction that reached an accepting state.
        failure_rate: fraction that reached a failure state (e.g. broke a
            decoration) or ended in the env without acceptance.
        timeout_rate: fraction cut by the step cap or the env's time limit.
        mean_steps: mean episode length, over all episodes.
        mean_success_steps: mean length of the successful ones (None if none).
        mean_return: mean discounted return.
        optimal_return: mean optimal discounted return from the same starts
            (None without a model).
        return_ratio: ``mean_return / optimal_return`` (None without a model,
            or when the optimum is 0).
        optimal_steps: mean shortest successful episode from the same starts,
            where every start has a guaranteed one (None otherwise).
    """

    episodes: int
    success_rate: float
    failure_rate: float
    timeout_rate: float
    mean_steps: float
    mean_success_steps: float | None
    mean_return: float
    optimal_return: float | None = None
    return_ratio: float | None = None
    optimal_steps: float | None = None

    def to_json(self) -> dict:
        """Plain JSON values, keys in a fixed order."""
        return asdict(self)


def optimal_returns(
    model: TabularModel, machine: SkillMachineLike, starts: Sequence[int]
) -> tuple[np.ndarray, list[int | None]]:
    """The optimal discounted return and shortest successful step count from each start state."""
    solution = solve(model, machine, machine.gamma)
    values = solution.q[:, machine.initial, :].max(axis=1)
    steps_by_start = dict(zip(solution.start_states, solution.steps))
    return values[np.asarray(starts, dtype=np.int64)], [steps_by_start.get(int(s)) for s in starts]


def learning_optimum(model: TabularModel, machine: SkillMachineLike) -> float:
    """The mean optimal return over every start state of ``model``: what learning curves are measured against."""
    values, _ = optimal_returns(model, machine, model.start_states)
    return float(values.mean())


def summarize(
    episodes: Sequence[Episode], *, model: TabularModel | None = None, machine: SkillMachineLike | None = None
) -> RunSummary:
    """Aggregate ``episodes``; with a ``model`` (and the ``machine`` they ran), compare with the optimum."""
    count = len(episodes)
    if count == 0:
        raise ValueError("no episodes to summarize")
    outcomes = [e.outcome for e in episodes]
    successes = [e.steps for e in episodes if e.outcome == "success"]
    mean_return = float(np.mean([e.discounted_return for e in episodes]))
    optimal = ratio = optimal_steps = None
    if model is not None and machine is not None:
        values, steps = optimal_returns(model, machine, [int(e.start) for e in episodes])
        optimal = float(values.mean())
        ratio = mean_return / optimal if optimal > 0 else None
        optimal_steps = float(np.mean(steps)) if all(s is not None for s in steps) else None  # type: ignore[arg-type]
    return RunSummary(
        episodes=count,
        success_rate=outcomes.count("success") / count,
        failure_rate=outcomes.count("failure") / count,
        timeout_rate=outcomes.count("timeout") / count,
        mean_steps=float(np.mean([e.steps for e in episodes])),
        mean_success_steps=float(np.mean(successes)) if successes else None,
        mean_return=mean_return,
        optimal_return=optimal,
        return_ratio=ratio,
        optimal_steps=optimal_steps,
    )
