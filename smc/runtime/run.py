"""Running a task in an env, end to end: what ``smc run`` does, as one call.

:func:`run_task` composes the stages: compile the task for the env (or take a
compiled skill machine as it is), check it against the primitives, execute it
zero-shot, measure the episodes against the optimum where the env has a
model, and optionally learn few-shot. The result is a :class:`RunReport`,
which is also the ``smc.run/1`` document ``smc run --json`` prints. Warnings
are collected on the report, never printed.

Example:
    >>> from smc.envs import make_env
    >>> from smc.skills import default_bundle, load_bundle
    >>> env = make_env("office")
    >>> report = run_task("tasks/office/coffee.ltl", env, load_bundle(default_bundle("office"), env),
    ...                   RunOptions(episodes=5), env_name="office")
    >>> report.summary.success_rate
    1.0
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium

from smc.envs.model import model_of
from smc.errors import InputError
from smc.machines.skill import SkillMachine
from smc.pipeline import CompileInput, read_compile_input, skill_machine_for_env
from smc.runtime.deep_fewshot import DeepFewShotConfig, learn_few_shot_deep
from smc.runtime.execute import DEFAULT_MAX_STEPS, Episode, check_compatible, compatibility_warnings, episodes_of
from smc.runtime.fewshot import FewShotConfig, FewShotResult, learn_few_shot
from smc.runtime.planner import GlobalPlan, Route, blind_spot_warnings, plan_globally, planner_for
from smc.runtime.report import EpisodeTally, RunSummary, learning_optimum, summarize
from smc.skills.protocol import ContinuousSkillPrimitives, SkillPrimitives, tabular
from smc.skills.torch_support import require_torch

__all__ = ["RUN_SCHEMA", "RunOptions", "RunReport", "curve_facts", "run_task"]

#: The schema of :meth:`RunReport.to_json`.
RUN_SCHEMA = "smc.run/1"


@dataclass(frozen=True)
class RunOptions:
    """How to run a task (``smc run``'s options, less the ones about output).

    The compile options (``gamma``, ``constraints``, ``use_alphabet``,
    ``alphabet``, ``repeat``) apply when a task is compiled; for a compiled skill machine
    any of them set is an error. ``gamma`` ``None`` plans with the bundle's
    discount, so machine and primitives agree. ``planner`` is ``"greedy"``
    (the paper's skill machine), ``"global"`` (:mod:`smc.runtime.planner`,
    needs state goals) or ``None``: global where the primitives allow it.
    """

    episodes: int = 100
    """Episodes to run; with ``all_starts`` on a stochastic env, episodes from each start."""
    all_starts: bool = False
    """Run from every start state of the env's model: once each where the model is deterministic
    (every episode from a start would be the same), else ``episodes`` times each."""
    seed: int = 0
    max_steps: int = DEFAULT_MAX_STEPS
    gamma: float | None = None
    constraints: tuple[str, ...] | None = None
    use_alphabet: bool = True
    alphabet: tuple[frozenset[str], ...] | None = None
    """The label sets to plan with in place of the env's own (``--alphabet FILE``)."""
    repeat: bool = False
    record: bool = False
    learn_steps: int | None = None
    compare_ql: bool = False
    eval_every: int = 1000
    planner: str | None = None

    def compile_options_given(self) -> tuple[str, ...]:
        """The compile options set away from their defaults, as ``smc run`` flags."""
        given = {
            "--gamma": self.gamma is not None,
            "--constraints": self.constraints is not None,
            "--no-alphabet": not self.use_alphabet,
            "--alphabet": self.alphabet is not None,
            "--repeat": self.repeat,
        }
        return tuple(flag for flag, set_ in given.items() if set_)


def curve_facts(result: FewShotResult, optimum: float | None) -> dict[str, Any]:
    """The numbers a learning curve is judged by: where it starts and ends, and when it reaches 95% of the optimum."""
    curve = result.curve
    target = None if optimum is None else 0.95 * optimum
    return {
        "initial_return": curve.mean_return[0],
        "final_return": curve.mean_return[-1],
        "steps_to_95_percent_of_optimal": None if target is None else curve.steps_to_reach(target),
    }


@dataclass(frozen=True)
class RunReport:
    """What running a task produced.

    Attributes:
        task: the task (or machine file) as given.
        env: the env's name as given.
        bundle: where the primitives came from, as given.
        skill_machine: the machine that ran.
        first_episode: the first zero-shot episode (recorded in full with
            ``record``); the others are only counted, so a run of any length
            takes bounded memory.
        summary: the episodes' rates and returns, against the optimum where known.
        learning: few-shot results by method (``ql-sm``, ``ql``), or None.
        learning_optimum: the mean optimal return over every start state,
            what learning curves are measured against (None without learning,
            and for a network's curve, measured on seeded episodes).
        warnings: messages for the user, collected while compiling and checking.
        interrupted: ``should_stop`` ended the run early; the summary (and
            any learning curve) covers what finished.
        episodes_requested: how many zero-shot episodes were asked for.
        planner: the planner that ran, ``"greedy"`` or ``"global"``.
        plan: the global plan (None for the greedy planner).
        route: the legs the global plan takes from the first episode's start
            (None for the greedy planner).
    """

    task: str
    env: str
    bundle: str
    skill_machine: SkillMachine
    first_episode: Episode
    summary: RunSummary
    learning: Mapping[str, FewShotResult] | None = None
    learning_optimum: float | None = None
    warnings: tuple[str, ...] = field(default=(), compare=False)
    interrupted: bool = False
    episodes_requested: int = 0
    planner: str = "greedy"
    plan: GlobalPlan | None = field(default=None, compare=False)
    route: Route | None = None

    def to_json(self) -> dict[str, Any]:
        """The ``smc.run/1`` document (``man smc-run``)."""
        sm = self.skill_machine
        return {
            "schema": RUN_SCHEMA,
            "task": self.task,
            "env": self.env,
            "bundle": self.bundle,
            "formula": None if sm.formula is None else str(sm.formula),
            "alphabet": sm.plan.alphabet is not None,
            "planner": self.planner,
            "summary": self.summary.to_json(),
            "route": None if self.route is None else self.route.to_json(),
            "learning": None if self.learning is None else {
                name: result.to_json() | curve_facts(result, self.learning_optimum)
                for name, result in self.learning.items()
            },
        }


def run_task(
    task: CompileInput | str | Path,
    env: gymnasium.Env,
    primitives: SkillPrimitives,
    options: RunOptions = RunOptions(),
    *,
    env_name: str | None = None,
    bundle: str | None = None,
    runner: gymnasium.Env | None = None,
    on_episode: Callable[[Episode], None] | None = None,
    on_learning: Callable[[str, int], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> RunReport:
    """Compile ``task`` for ``env`` (unless it is a skill machine), run it zero-shot, measure it, optionally learn.

    Args:
        task: a task, machine file or skill-machine file (or one already read).
        env: the env to run in; ``primitives`` must belong to it.
        primitives: the skill primitives (any kind; learning over tables is
            tabular QL-SM, over anything else a DQN, :mod:`smc.runtime.deep_fewshot`).
        options: see :class:`RunOptions`.
        env_name: the env's name for the report (default: its id).
        bundle: where the primitives came from, for the report.
        runner: the env the episodes step (``env`` wrapped, e.g. to animate).
        on_episode: called with each episode as it ends (progress bars).
        on_learning: called with a method name and the steps it has learned.
        should_stop: polled while running (Ctrl-C): True ends the run, and
            the report covers the episodes and learning that finished.

    Raises:
        InputError: compile options for a compiled skill machine, a machine the
            primitives or env cannot run, ``all_starts`` or learning without a
            tabular model where the primitives are tables, learning over
            network primitives without PyTorch or over continuous actions, or
            the global planner over primitives without state goals.
        KeyboardInterrupt: ``should_stop`` ended the run before one episode finished.
    """
    given = task if isinstance(task, CompileInput) else read_compile_input(task)
    chosen = planner_for(primitives, options.planner, bundle=bundle)
    name = env_name or (env.spec.id if env.spec is not None else type(env.unwrapped).__name__)
    if isinstance(given.value, SkillMachine):
        flags = options.compile_options_given()
        if flags:
            raise InputError(
                f"{flags[0]} applies when a task is compiled, and {given.file} is a compiled skill machine",
                hint=f"recompile it: smc compile {given.file} {flags[0]} ... -o NEW.sm.json",
            )
    gamma = options.gamma if options.gamma is not None else primitives.gamma
    sm, warnings = skill_machine_for_env(
        given, env, bundle_constraints=primitives.constraints, gamma=gamma,
        constraints=options.constraints, use_alphabet=options.use_alphabet, alphabet=options.alphabet,
        repeat=options.repeat,
    )
    model = model_of(env)
    starts = None
    episodes = options.episodes
    if options.all_starts:
        if model is None:
            raise InputError(f"--all-starts needs an env with a tabular model; {name} has none")
        starts = list(model.start_states)
        episodes = len(starts) * (1 if model.successors.deterministic else options.episodes)
    if options.learn_steps is not None and isinstance(primitives, ContinuousSkillPrimitives):
        raise InputError("--learn is not supported for continuous actions: few-shot learning's Q_T is a table or a "
                         "DQN over a finite set of actions")
    # Tables learn a tabular Q_T on the model; any other primitives a DQN in the env.
    deep = options.learn_steps is not None and not tabular(primitives)
    if options.learn_steps is not None and model is None and not deep:
        raise InputError(f"--learn needs an env with a tabular model; {name} has none")
    configs: dict[str, FewShotConfig | DeepFewShotConfig] = {}  # made before any episode runs, so a bad budget wastes nothing
    if options.learn_steps is not None:
        methods = {"ql-sm": True, **({"ql": False} if options.compare_ql else {})}
        kind = DeepFewShotConfig if deep else FewShotConfig
        configs = {
            method: kind(steps=options.learn_steps, eval_every=options.eval_every, use_skill_machine=use_sm,
                         seed=options.seed)
            for method, use_sm in methods.items()
        }
        if deep:
            require_torch("few-shot learning over network primitives")
    check_compatible(sm, primitives, env)
    warnings = (*warnings, *compatibility_warnings(sm, primitives))
    plan = None
    if chosen == "global":
        plan = plan_globally(sm, primitives)
        warnings = (*warnings, *blind_spot_warnings(plan))
    stop = should_stop or (lambda: False)
    tally = EpisodeTally()
    first: Episode | None = None
    for episode in episodes_of(
        sm, primitives, runner or env, episodes=episodes, seed=options.seed, max_steps=options.max_steps,
        start_states=starts, record=options.record, planner=chosen, plan=plan, should_stop=stop,
    ):
        if first is None:
            first = episode
        tally.add(episode)
        if on_episode is not None:
            on_episode(episode)
    if first is None:
        raise KeyboardInterrupt
    yardstick = None
    offered = getattr(env.unwrapped, "yardstick", None)
    if model is None and callable(offered):  # an env's own measure of the optimum (Moving Targets)
        limit = env.spec.max_episode_steps if env.spec is not None and env.spec.max_episode_steps else options.max_steps
        yardstick = offered(sm, episodes=tally.count, seed=options.seed, max_steps=min(options.max_steps, limit),
                            gamma=sm.gamma)
    summary = summarize(tally, model=model, machine=sm if model is not None else None, yardstick=yardstick)
    learning: dict[str, FewShotResult] | None = None
    optimum = None
    if configs and not stop():
        learning = {}
        for method, config in configs.items():
            progress = None if on_learning is None else (lambda done, method=method: on_learning(method, done))
            if isinstance(config, DeepFewShotConfig):
                learning[method] = learn_few_shot_deep(sm, primitives, env, config, on_progress=progress,
                                                       should_stop=stop)
            else:
                assert model is not None
                learning[method] = learn_few_shot(sm, primitives, model, config, on_progress=progress,
                                                  should_stop=stop)
            if stop():
                break
        # A network's curve is measured on seeded episodes, not on every start: no optimum to compare it with.
        optimum = learning_optimum(model, sm) if model is not None and not deep else None
    return RunReport(
        task=str(given.file),
        env=name,
        bundle=bundle or "",
        skill_machine=sm,
        first_episode=first,
        summary=summary,
        learning=learning,
        learning_optimum=optimum,
        warnings=tuple(warnings),
        interrupted=stop(),
        episodes_requested=episodes,
        planner=chosen,
        plan=plan,
        route=None if plan is None else plan.route(first.start),
    )
