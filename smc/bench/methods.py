"""The methods ``smc bench`` compares, and the experiment they all run on.

:func:`experiment_context` builds what every method of one experiment
shares (the env's model, the tasks' skill machines compiled for it by the
pipeline, the shipped bundle, the product with its optimum); it is cached
per process, so a worker builds it once however many runs it gets.

* ``sm``: the skill machine zero-shot (no learning: its curve is flat, up
  to the evaluation's exploration draws), planned over the env's possible
  labels;
* ``sm-paper``: the thesis' skill machine, planned over every label set,
  possible or not (it fails Figure 9.11's task, as published);
* ``planner``: the global planner over state goals (``smc run --planner
  global``), zero-shot, where the env's bundle has state goals;
* ``ql-sm``: Q-learning with the skill machine in the behaviour policy
  (Algorithm 11), measured on the skill machine's policy handing over to
  the learned values (docs/THEORY.md section 8);

The zero-shot methods are policies (:class:`ZeroShot`,
:class:`GlobalPlanner`) measured by the learners' own evaluation, with
the same per-seed draws, so every method meets one evaluation rule.
* ``ql``, ``crm``, ``hrm``, ``rs``: the baselines of :mod:`smc.baselines`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from smc.baselines import (
    CounterfactualQLearning,
    HierarchicalRM,
    Learner,
    LearningConfig,
    Policy,
    QLearning,
    ShapedQLearning,
    TaskProduct,
    task_product,
)
from smc.bench.suites import look_up, suite
from smc.envs import make_env, model_of
from smc.errors import InputError, SmcError
from smc.machines.skill import SkillMachine
from smc.pipeline import skill_machine_for_env, text_compile_input
from smc.runtime.fewshot import skill_value_table
from smc.runtime.planner import plan_globally, state_goal_problem
from smc.skills import default_bundle, load_bundle
from smc.skills.protocol import TabularSkillPrimitives, require_tabular

__all__ = [
    "METHODS", "ExperimentContext", "GlobalPlanner", "Method", "ZeroShot", "experiment_context",
    "label_blind_skill_values", "method",
]


@dataclass(frozen=True, eq=False)
class ExperimentContext:
    """What every method of one experiment runs on.

    Attributes:
        product: the env and tasks (with the optimum).
        skill_values: the skill machines' composed skill values, float
            ``(U, S, K, A)`` over the product's machine states.
        bundle: the bundle the skill machines run on.
        env: the env.
        primitives: the bundle's primitives.
        machines: the tasks' skill machines, in task order.
        suite, experiment: what this is the context of.
        start: where episodes start (:data:`~smc.baselines.config.STARTS`).
    """

    product: TaskProduct
    skill_values: np.ndarray
    bundle: str
    env: Any
    primitives: TabularSkillPrimitives
    machines: tuple[SkillMachine, ...]
    suite: str = ""
    experiment: str = ""
    start: str = "uniform"


def _skill_machines(suite_name: str, experiment_name: str, env: Any, primitives: TabularSkillPrimitives,
                    use_alphabet: bool) -> list[SkillMachine]:
    """The experiment's tasks compiled for ``env`` as :func:`~smc.pipeline.skill_machine_for_env` compiles them."""
    return [
        skill_machine_for_env(text_compile_input(task.text, task.file), env, bundle_constraints=primitives.constraints,
                              gamma=primitives.gamma, use_alphabet=use_alphabet)[0]
        for task in suite(suite_name).experiment(experiment_name).tasks
    ]


def _skill_values(machines: Sequence[SkillMachine], primitives: TabularSkillPrimitives) -> np.ndarray:
    values = np.concatenate([skill_value_table(sm, primitives) for sm in machines])
    values.setflags(write=False)
    return values


@lru_cache(maxsize=8)
def experiment_context(suite_name: str, experiment_name: str, start: str = "uniform") -> ExperimentContext:
    """Build (once per process) the product of an experiment's env and tasks, and its skill values.

    ``start`` is where episodes start (:data:`~smc.baselines.config.STARTS`):
    the product's start states, and so the optimum, are those of the env
    made with it.
    """
    experiment = suite(suite_name).experiment(experiment_name)
    env = make_env(experiment.env, start=start)
    model = model_of(env)
    if model is None:
        raise InputError(f"{experiment.env} has no tabular model to benchmark on")
    bundle = default_bundle(experiment.env)
    primitives = require_tabular(load_bundle(bundle, env), "smc bench")
    machines = _skill_machines(suite_name, experiment_name, env, primitives, use_alphabet=True)
    product = task_product(
        model, machines, primitives.gamma, names=[t.name for t in experiment.tasks], constraints=primitives.constraints
    )
    return ExperimentContext(product=product, skill_values=_skill_values(machines, primitives), bundle=bundle.name,
                             env=env, primitives=primitives, machines=tuple(machines), suite=suite_name,
                             experiment=experiment_name, start=start)


@lru_cache(maxsize=8)
def label_blind_skill_values(suite_name: str, experiment_name: str, start: str = "uniform") -> np.ndarray:
    """The skill values of the thesis' own skill machines (``sm-paper``): planned over every label set.

    smc plans a skill machine over the labels the env can show, so it never
    asks for a label set no state has (``coffee & office`` in the office
    with a sink). The thesis plans over every set of propositions, possible
    or not, and so fails where the best edge needs an impossible one (its
    Figure 9.11). Both machines share their reward machine (only the skill
    chosen in each state differs), so these values index the context's
    product as :attr:`ExperimentContext.skill_values` do.

    Raises:
        SmcError: the two machines' states differ (they never should).
    """
    context = experiment_context(suite_name, experiment_name, start)
    machines = _skill_machines(suite_name, experiment_name, context.env, context.primitives, use_alphabet=False)
    if [m.states for m in machines] != [m.states for m in context.machines]:
        raise SmcError(f"experiment {experiment_name}: the label-blind skill machines do not share the reward "
                       "machines' states")
    return _skill_values(machines, context.primitives)


class ZeroShot:
    """A skill machine's own greedy policy (``sm``): acts on its composed skills, learns nothing.

    ``skill_values`` defaults to the context's (smc's machines); ``sm-paper``
    gives the label-blind ones (:func:`label_blind_skill_values`).
    """

    tracks_constraints = True

    def __init__(self, context: ExperimentContext, skill_values: np.ndarray | None = None) -> None:
        product = context.product
        values = context.skill_values if skill_values is None else skill_values
        self._actions = values.argmax(axis=-1).ravel()  # (U * S * K,)
        self._shape = (product.n_states, product.space.size)

    def greedy(
        self, rows: np.ndarray, s: np.ndarray, u: np.ndarray, c: np.ndarray, option: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        n_states, n_violated = self._shape
        return self._actions[(u * n_states + s) * n_violated + c], option


class GlobalPlanner(ZeroShot):
    """The global planner (``planner``) as a policy of ``(u, s)``, the skill machine's action where no leg pays.

    Each task's plan (:func:`~smc.runtime.planner.plan_globally`) as its
    action table (:meth:`~smc.runtime.planner.GlobalPlan.action_table`):
    re-planning at every step, where ``smc run --planner global`` re-plans
    when the labels change; with exact values in a deterministic env both
    reach the same return, and as a table it is measured by the one
    evaluation every method is, exploration included.
    """

    def __init__(self, context: ExperimentContext) -> None:
        super().__init__(context)
        product, primitives = context.product, context.primitives
        table = np.full((product.n_machine, product.n_states), -1, dtype=np.int64)
        offset = 0
        for sm in context.machines:
            table[offset:offset + sm.states] = plan_globally(sm, primitives).action_table(primitives.q_max)
            offset += sm.states
        self._planned = table.ravel()

    def greedy(
        self, rows: np.ndarray, s: np.ndarray, u: np.ndarray, c: np.ndarray, option: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        planned = self._planned[u * self._shape[0] + s]
        fallback, option = super().greedy(rows, s, u, c, option)
        return np.where(planned >= 0, planned, fallback), option


@dataclass(frozen=True)
class Method:
    """A method ``smc bench`` runs: its name, what it is, and how it runs.

    Exactly one of ``build`` (a learner for some rows) and ``policy`` (a
    zero-shot method's policy, which learns nothing but is measured like a
    learner) is set; ``unavailable`` says why a method cannot run on an
    experiment; ``origin`` is ``"thesis"`` for the methods the thesis' figures
    compare, ``"smc"`` for smc's own additions (the global planner).
    """

    name: str
    label: str
    description: str
    build: Callable[[ExperimentContext, int, LearningConfig], Learner] | None = None
    policy: Callable[[ExperimentContext], Policy] | None = None
    unavailable: Callable[[ExperimentContext], str | None] = lambda context: None
    origin: str = "thesis"


def _ql_sm(context: ExperimentContext, rows: int, config: LearningConfig) -> Learner:
    product = context.product
    return QLearning(product, rows, config, prior=(1.0 - product.gamma) * context.skill_values)


METHODS: dict[str, Method] = {
    m.name: m
    for m in (
        Method("sm", "SM", "skill machine, zero-shot (no learning), planned over the env's possible labels",
               policy=ZeroShot),
        Method("sm-paper", "SM (paper)", "the thesis' skill machine, zero-shot, planned over every label set",
               policy=lambda c: ZeroShot(c, label_blind_skill_values(c.suite, c.experiment, c.start))),
        Method("planner", "Planner", "global planner over state goals, zero-shot", policy=GlobalPlanner,
               unavailable=lambda c: state_goal_problem(c.primitives, "the planner"), origin="smc"),
        Method("ql-sm", "QL-SM", "Q-learning with the skill machine in the behaviour policy (Algorithm 11)", _ql_sm),
        Method("ql", "QL", "Q-learning on the product MDP", lambda c, rows, cfg: QLearning(c.product, rows, cfg)),
        Method("crm", "CRM", "counterfactual experiences for reward machines",
               lambda c, rows, cfg: CounterfactualQLearning(c.product, rows, cfg)),
        Method("hrm", "HRM", "hierarchical reward machines (an option per edge)",
               lambda c, rows, cfg: HierarchicalRM(c.product, rows, cfg)),
        Method("rs", "RS", "Q-learning with reward shaping from the machine's values",
               lambda c, rows, cfg: ShapedQLearning(c.product, rows, cfg)),
    )
}


def method(name: str) -> Method:
    """The method called ``name``.

    Raises:
        InputError: there is none.
    """
    return look_up(METHODS, name, "method")
