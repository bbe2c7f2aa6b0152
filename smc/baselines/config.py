"""The hyper-parameters every tabular method shares, and the published settings as presets.

:data:`PRESETS` names three settings of them. ``smc``: the defaults (thesis
Table B.1 where it says, a greedy evaluation, zero initial values, every
start cell, tasks drawn uniformly). ``thesis``: Table B.1 as published,
with its per-episode evaluation exploration of 0.1. ``jair``: the settings
of Toro Icarte et al.'s own code for the office (``rl_agents/*/defaults.py``
and the office env of ``reward_machines``): optimistic initial values 2.0,
learning rate 0.5 for the options and the controller alike, exploration
0.1, every episode starting at (2, 1), the tasks taken in turn. Two things
stay smc's under ``jair``: QL-SM's evaluated values start from zero (its
hand-over to them, docs/THEORY.md section 8, needs them to under-estimate;
only its behaviour table starts optimistic), and RS shapes with ``phi = v`` (:mod:`smc.baselines.rs` says why).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from smc.baselines.product import TaskProduct
from smc.errors import InputError, LimitError
from smc.limits import MAX_CURVE_POINTS

__all__ = ["PRESETS", "STARTS", "TASK_ORDERS", "LearningConfig"]

#: Where learning and evaluation episodes start: every start cell of the env, or its classic one ((2, 1) in the office).
STARTS = ("uniform", "classic")

#: How a multi-task experiment picks each learning episode's task: drawn uniformly, or in turn.
TASK_ORDERS = ("uniform", "cycle")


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
    controller_learning_rate: float = 0.1
    """HRM's controller step size: 0.1, the default of ``hrm_lr`` in the reference
    code's ``hrm.learn`` (its office runs set 0.5: ``--preset jair``). The SMDP
    targets follow options that explore, so they are random even on a
    deterministic env, and a constant rate keeps a moving average of the
    last ``~1/rate`` of them: on the office's task 3 (25 seeds, 400,000
    steps, epsilon 0.5) the greedy controller ends at 0.984 of the optimum
    with 0.1 (its recursive optimum is 0.993), 0.942 with 0.5, where it
    keeps switching between the two orders of coffee and mail, and 0.644
    with 1.0."""
    eval_every: int = 1_000
    """Evaluate every this many steps (and before learning, and after the last step)."""
    max_episode_steps: int = 1_000
    """Learning episodes are cut after this many steps (the office's time limit)."""
    eval_max_steps: int = 1_000
    """Evaluation episodes are cut after this many steps."""
    eval_epsilon: float = 0.0
    """Exploration during evaluation: 0 measures the greedy policy; Table B.1's 0.1 is an option."""
    initial_q: float = 0.0
    """Initial action values of QL, CRM, RS and HRM (options and controller);
    Toro Icarte et al.'s code uses an optimistic 2.0. QL-SM's evaluated table always starts from 0 and only
    its behaviour table from this (docs/THEORY.md section 8)."""
    start: str = "uniform"
    """Episodes start at every start cell of the env (``uniform``, the optimum
    averaged over them) or only at its classic start (``classic``)."""
    task_order: str = "uniform"
    """With several tasks, each learning episode's task is drawn uniformly
    (the thesis) or taken in turn (``cycle``, Toro Icarte et al.'s code)."""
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
        for name, choices in (("start", STARTS), ("task_order", TASK_ORDERS)):
            if getattr(self, name) not in choices:
                raise InputError(f"{name.replace('_', ' ')} must be one of {', '.join(choices)}, "
                                 f"got {getattr(self, name)!r}")
        points = self.steps // self.eval_every
        if points > MAX_CURVE_POINTS:  # the curve's arrays are allocated up front
            raise LimitError(
                f"learning {self.steps:,} steps with an evaluation every {self.eval_every:,} would record "
                f"{points:,} evaluations; a learning curve holds at most {MAX_CURVE_POINTS:,}",
                hint=f"evaluate every {-(-self.steps // MAX_CURVE_POINTS):,} steps or more (--eval-every)",
            )

    @classmethod
    def preset(cls, name: str, **changes: Any) -> LearningConfig:
        """The settings of preset ``name`` (:data:`PRESETS`), with ``changes`` on top.

        Raises:
            InputError: no such preset, or changes that are not valid settings.
        """
        if name not in PRESETS:
            raise InputError(f"no preset {name!r} (known: {', '.join(PRESETS)})")
        return replace(cls(**PRESETS[name]), **changes)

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


#: Named settings (see the module docstring for their sources); each is the changes from the defaults.
PRESETS: dict[str, dict[str, Any]] = {
    "smc": {},
    "thesis": {"epsilon": 0.5, "eval_epsilon": 0.1, "steps": 400_000},
    "jair": {"initial_q": 2.0, "learning_rate": 0.5, "controller_learning_rate": 0.5, "epsilon": 0.1,
             "start": "classic", "task_order": "cycle"},
}
