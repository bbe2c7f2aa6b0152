"""The hyper-parameters every tabular method shares (thesis Table B.1 where it says)."""

from __future__ import annotations

from dataclasses import dataclass

from smc.baselines.product import TaskProduct
from smc.errors import InputError, LimitError
from smc.limits import MAX_CURVE_POINTS

__all__ = ["LearningConfig"]


@dataclass(frozen=True)
class LearningConfig:
    """Hyper-parameters shared by every method (thesis Table B.1 where it says).

    The thesis uses the same hyper-parameters for all algorithms; so does smc.
    """

    steps: int = 400_000
    """Environment steps of learning per seed (the thesis runs 4e5 per office experiment)."""
    epsilon: float = 0.5
    """Exploration rate of the epsilon-greedy behaviour policy (Table B.1)."""
    learning_rate: float | None = None
    """Q-learning step size; ``None`` picks 1.0 for deterministic models (exact in
    one update) and 0.1 for stochastic ones (the thesis does not give one)."""
    controller_learning_rate: float = 0.5
    """HRM's controller step size (the reference code's ``hrm_lr``, 0.5). Its SMDP
    targets follow options that explore, so they are random even on a
    deterministic env: a rate of 1 would keep only the last sample."""
    eval_every: int = 1_000
    """Evaluate every this many steps (and before learning, and after the last step)."""
    max_episode_steps: int = 1_000
    """Learning episodes are cut after this many steps (the office's time limit)."""
    eval_max_steps: int = 1_000
    """Evaluation episodes are cut after this many steps."""
    eval_epsilon: float = 0.0
    """Exploration during evaluation: 0 measures the greedy policy; Table B.1's 0.1 is an option."""
    eval_episodes_per_start: int = 1
    """Evaluation episodes from each start state (more for stochastic envs)."""

    def __post_init__(self) -> None:
        if self.steps < 0:
            raise InputError(f"steps must be non-negative, got {self.steps}")
        for name in ("epsilon", "eval_epsilon"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise InputError(f"{name.replace('_', ' ')} must be in [0, 1], got {getattr(self, name)}")
        for name in ("learning_rate", "controller_learning_rate"):
            rate = getattr(self, name)
            if rate is not None and not 0.0 < rate <= 1.0:
                raise InputError(f"{name.replace('_', ' ')} must be in (0, 1], got {rate}")
        for name in ("eval_every", "max_episode_steps", "eval_max_steps", "eval_episodes_per_start"):
            if getattr(self, name) < 1:
                raise InputError(f"{name.replace('_', ' ')} must be positive, got {getattr(self, name)}")
        points = self.steps // self.eval_every
        if points > MAX_CURVE_POINTS:  # the curve's arrays are allocated up front
            raise LimitError(
                f"learning {self.steps:,} steps with an evaluation every {self.eval_every:,} would record "
                f"{points:,} evaluations; a learning curve holds at most {MAX_CURVE_POINTS:,}",
                hint=f"evaluate every {-(-self.steps // MAX_CURVE_POINTS):,} steps or more (--eval-every)",
            )

    def step_size(self, product: TaskProduct) -> float:
        """The learning rate to use on ``product``."""
        if self.learning_rate is not None:
            return self.learning_rate
        return 1.0 if product.deterministic else 0.1

    def evaluation_steps(self) -> tuple[int, ...]:
        """The step counts at which the policy is measured."""
        points = list(range(0, self.steps + 1, self.eval_every))
        if points[-1] != self.steps:
            points.append(self.steps)
        return tuple(points)
