"""Skill primitives: task primitives, learning world value functions, bundles, composition.

The pipeline of this package::

    env + labels --(GoalQLearner | value_iteration)--> Primitives --save_bundle--> NAME.wvf/
    Primitives + skill expression --compose / compose_fast--> composed skill values

The runtime reads primitives through :mod:`smc.skills.protocol`; the tabular
kind is :mod:`smc.skills.primitives` (the array layout) and its files
:mod:`smc.skills.bundle` (the manifest).
"""

from __future__ import annotations

from smc.skills.bundle import SCHEMA, default_bundle, load_bundle, read_learner_state, save_bundle, shipped_bundles
from smc.skills.compose import (
    compose,
    compose_fast,
    goal_mask,
    greedy_actions,
    skill_values,
)
from smc.skills.exact import exact_values, value_iteration
from smc.skills.goals import PENALTY, R_MAX, R_MIN, ConstraintSpace, Goal, order_goals
from smc.skills.learn import GoalQLearner, QLearningConfig
from smc.skills.primitives import Primitives
from smc.skills.protocol import EnvFingerprint, SkillPrimitives, TabularSkillPrimitives, fingerprint_of, tabular
from smc.skills.task_primitive import TaskPrimitive, extended_reward

__all__ = [
    "PENALTY",
    "R_MAX",
    "R_MIN",
    "SCHEMA",
    "ConstraintSpace",
    "EnvFingerprint",
    "Goal",
    "GoalQLearner",
    "Primitives",
    "QLearningConfig",
    "SkillPrimitives",
    "TabularSkillPrimitives",
    "TaskPrimitive",
    "compose",
    "compose_fast",
    "default_bundle",
    "exact_values",
    "extended_reward",
    "fingerprint_of",
    "goal_mask",
    "greedy_actions",
    "load_bundle",
    "order_goals",
    "read_learner_state",
    "save_bundle",
    "shipped_bundles",
    "skill_values",
    "tabular",
    "value_iteration",
]
