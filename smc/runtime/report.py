"""Summaries of executed episodes, measured against the optimum where it is known.

:func:`summarize` turns :class:`~smc.runtime.execute.Episode` records into the
numbers ``smc run`` prints: success, failure and timeout rates, mean steps,
mean discounted return and, for envs with a tabular model, the optimal return
from the same start states (by :func:`smc.envs.solve`) and the ratio of the
two. Skill machines are recursively optimal, not globally optimal, so that
ratio is the honest measure of how much a zero-shot run leaves on the table.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from smc.envs.model import TabularModel
from smc.envs.solve import solve
from smc.runtime.execute import Episode, SkillMachineLike

__all__ = ["EpisodeTally", "RunSummary", "learning_optimum", "optimal_returns", "summarize"]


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
        mean_total_reward: mean undiscounted reward per episode (how often a
            repeating task was achieved).
        yardstick: where the optimum comes from: ``"model"`` (value
            iteration on the env's tabular model), the name of an env's own
            yardstick (Moving Targets' ``"shortest-path oracle"``), or None.
        yardstick_total_reward: the yardstick's mean undiscounted reward.
        total_reward_ratio: ``mean_total_reward / yardstick_total_reward``
            (None without a yardstick, or when its total is 0). Not the
            return ratio: a repeating task's discounted return weighs the
            first rewards most, its total reward counts every one alike,
            and the two ratios can differ by several per cent, so both
            are reported.
        surprised_episodes: episodes in which the global plan met a surprise
            (the machine moved other than planned) and re-planned; 0 for the
            greedy planner.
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
    mean_total_reward: float = 0.0
    yardstick: str | None = None
    yardstick_total_reward: float | None = None
    total_reward_ratio: float | None = None
    surprised_episodes: int = 0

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


@dataclass
class EpisodeTally:
    """Running totals of episodes: all a summary needs, in memory bounded by the number of start states.

    ``smc run --episodes 1000000000000`` adds episodes here as they end
    instead of keeping them, and a Ctrl-C summarises what was added so far.
    """

    count: int = 0
    outcomes: Counter[str] = field(default_factory=Counter)
    steps: int = 0
    success_steps: int = 0
    returns: float = 0.0
    rewards: float = 0.0
    starts: Counter[int] = field(default_factory=Counter)
    """Episodes per start state, where starts are state numbers (what the optimum is looked up by)."""
    surprised: int = 0
    """Episodes in which the global plan met a surprise."""

    def add(self, episode: Episode) -> None:
        """Count one finished episode."""
        self.count += 1
        self.outcomes[episode.outcome] += 1
        self.steps += episode.steps
        self.returns += episode.discounted_return
        self.rewards += episode.total_reward
        if episode.outcome == "success":
            self.success_steps += episode.steps
        self.surprised += episode.surprises > 0
        if isinstance(episode.start, (int, np.integer)) and not isinstance(episode.start, bool):
            self.starts[int(episode.start)] += 1


def summarize(
    episodes: Iterable[Episode] | EpisodeTally,
    *,
    model: TabularModel | None = None,
    machine: SkillMachineLike | None = None,
    yardstick: tuple[str, Sequence[float], Sequence[float]] | None = None,
) -> RunSummary:
    """Aggregate ``episodes`` (or their tally); with a ``model`` (and the ``machine`` they ran), compare with the optimum.

    Without a model, ``yardstick`` may give ``(name, discounted returns,
    total rewards)`` of a reference policy over comparable episodes (an env's
    own yardstick), and the ratio is taken against its mean.
    """
    tally = episodes if isinstance(episodes, EpisodeTally) else EpisodeTally()
    if not isinstance(episodes, EpisodeTally):
        for episode in episodes:
            tally.add(episode)
    count = tally.count
    if count == 0:
        raise ValueError("no episodes to summarize")
    mean_return = tally.returns / count
    optimal: float | None = None
    ratio: float | None = None
    optimal_steps: float | None = None
    if model is not None and machine is not None and tally.starts:
        starts = sorted(tally.starts)
        weights = np.array([tally.starts[s] for s in starts], dtype=float)
        values, steps = optimal_returns(model, machine, starts)
        optimal = float(weights @ values / weights.sum())
        ratio = mean_return / optimal if optimal > 0 else None
        if all(s is not None for s in steps):
            optimal_steps = float(weights @ np.array(steps, dtype=float) / weights.sum())
    name: str | None = "model" if optimal is not None else None
    reference_total: float | None = None
    total_ratio: float | None = None
    if optimal is None and yardstick is not None:
        name, returns, totals = yardstick
        optimal = float(np.mean(returns))
        reference_total = float(np.mean(totals))
        ratio = mean_return / optimal if optimal > 0 else None
        total_ratio = tally.rewards / count / reference_total if reference_total > 0 else None
    successes = tally.outcomes["success"]
    return RunSummary(
        episodes=count,
        success_rate=successes / count,
        failure_rate=tally.outcomes["failure"] / count,
        timeout_rate=tally.outcomes["timeout"] / count,
        mean_steps=tally.steps / count,
        mean_success_steps=tally.success_steps / successes if successes else None,
        mean_return=mean_return,
        optimal_return=optimal,
        return_ratio=ratio,
        optimal_steps=optimal_steps,
        mean_total_reward=tally.rewards / count,
        yardstick=name,
        yardstick_total_reward=reference_total,
        total_reward_ratio=total_ratio,
        surprised_episodes=tally.surprised,
    )
