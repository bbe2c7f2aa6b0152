"""smc: compile LTL tasks into skill machines and execute them zero-shot.

The pipeline, one call per stage (heavier modules load on first use)::

    import smc
    sm = smc.compile_task("tasks/office/coffee.ltl")          # task -> skill machine
    env = smc.make_env("office")
    primitives = smc.load_bundle(smc.default_bundle("office"), env)
    episodes = smc.execute(sm, primitives, env, episodes=10, seed=0)

A task as a Gymnasium env for any RL library, and smc's zero-shot policy
over it in stable-baselines3's convention::

    env = smc.task_env("office", "F coffee & G !decoration")
    policy = smc.skill_machine_policy(env)
"""

from __future__ import annotations

from smc._lazy import lazy_attributes
from smc._version import __version__
from smc.errors import InputError, ParseError, SmcError

__all__ = [
    "__version__",
    "BoolExpr",
    "Formula",
    "InputError",
    "ParseError",
    "SmcError",
    "parse_formula",
    "parse_label",
    "read_task",
    "translate",
    "reward_machine",
    "compile_task",
    "load_skill_machine",
    "dump_skill_machine",
    "make_env",
    "load_bundle",
    "default_bundle",
    "execute",
    "learn_few_shot",
    "run_task",
    "train_bundle",
    "TaskEnv",
    "task_env",
    "SkillMachinePolicy",
    "skill_machine_policy",
]

# Lazy re-exports: `import smc` loads nothing heavy (so the console script can
# take charge of Ctrl-C first), while every stage is still one attribute away.
_LAZY = {
    "BoolExpr": "smc.logic",
    "Formula": "smc.logic",
    "parse_formula": "smc.logic",
    "parse_label": "smc.logic",
    "read_task": "smc.logic.taskfile",
    "translate": "smc.automata",
    "reward_machine": "smc.machines.reward",
    "compile_task": "smc.pipeline",
    "load_skill_machine": "smc.machines.skill",
    "dump_skill_machine": "smc.machines.skill",
    "make_env": "smc.envs",
    "load_bundle": "smc.skills",
    "default_bundle": "smc.skills",
    "execute": "smc.runtime",
    "learn_few_shot": "smc.runtime.fewshot",
    "run_task": "smc.runtime.run",
    "train_bundle": "smc.skills.train",
    "TaskEnv": "smc.runtime.taskenv",
    "task_env": "smc.runtime.taskenv",
    "SkillMachinePolicy": "smc.runtime.policy",
    "skill_machine_policy": "smc.runtime.policy",
}


__getattr__ = lazy_attributes(__name__, _LAZY, globals())
