"""Runtime: executing skill machines over skill primitives.

``execute(skill_machine, primitives, env, ...)`` runs episodes zero-shot and
returns :class:`Episode` records; :class:`ZeroShotPolicy` is the per-state
greedy behaviour it uses (also what few-shot learning starts from).
"""

from __future__ import annotations

from smc.runtime.execute import (
    DEFAULT_MAX_STEPS,
    OUTCOMES,
    START_OPTION,
    Episode,
    SkillMachineLike,
    ZeroShotPolicy,
    check_compatible,
    compatibility_warnings,
    execute,
)

__all__ = [
    "DEFAULT_MAX_STEPS",
    "OUTCOMES",
    "START_OPTION",
    "Episode",
    "SkillMachineLike",
    "ZeroShotPolicy",
    "check_compatible",
    "compatibility_warnings",
    "execute",
]
