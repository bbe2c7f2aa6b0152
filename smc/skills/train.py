"""Making an env's skill primitives and writing them as a bundle: what ``smc train`` does, as one call.

:func:`train_bundle` owns the policies around the learners: exact value
iteration or goal-oriented Q-learning, the checkpoint schedule (a partial
bundle every ``checkpoint_every`` steps, by default a tenth of the budget and
at least 10,000), resuming (the saved learner continues bit-identically, with
its own hyper-parameters and, unless told otherwise, its own budget), how
often the primitives are evaluated while learning, and a valid partial
bundle when ``should_stop`` interrupts. Progress goes to ``on_progress``;
nothing is printed.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

from smc.envs.model import TabularModel, model_of, suggested_constraints_of
from smc.errors import InputError, LimitError
from smc.skills.bundle import MANIFEST, check_bundle_target, load_bundle, read_learner_state, save_bundle
from smc.skills.deep import DQNConfig, NetworkPrimitives
from smc.skills.evaluate import primitive_success
from smc.skills.exact import value_iteration
from smc.skills.goals import PENALTY, Goal
from smc.skills.learn import GoalQLearner, QLearningConfig
from smc.skills.primitives import Primitives
from smc.skills.td3 import ActorCriticPrimitives, TD3Config

__all__ = [
    "DEFAULT_STEPS",
    "LEARNERS",
    "METHODS",
    "TrainOptions",
    "TrainProgress",
    "TrainResult",
    "CONVERGED_WITHIN",
    "GoalReach",
    "PrimitiveCheck",
    "check_primitives",
    "default_learner",
    "train_bundle",
]

#: The table learner's budget when no step count is given (the paper pretrains for 1e6; the
#: deep learners' is :data:`smc.skills.deep_train.DEFAULT_DQN_STEPS`).
DEFAULT_STEPS = 100_000
#: The ways to make primitives.
METHODS = ("q-learning", "value-iteration")
#: What q-learning learns: tables, networks over discrete actions, or actors and critics over a Box of actions.
LEARNERS = ("table", "dqn", "td3")


@dataclass(frozen=True)
class TrainOptions:
    """How to make the primitives.

    Attributes:
        method: ``"q-learning"`` or ``"value-iteration"``.
        steps: total env steps of q-learning; None: :data:`DEFAULT_STEPS`,
            or when resuming, the bundle's own budget.
        constraints: None: the env's suggestion (when resuming: the bundle's).
        seed: the learner's seed (ignored when resuming: the saved generator continues).
        resume: continue the q-learning bundle at the target path.
        config: the learner's hyper-parameters (ignored when resuming); its
            ``gamma`` is also value iteration's discount.
        checkpoint_every: steps between partial bundles (None: see the module docstring).
        learner: ``"table"`` (Discrete observations), ``"dqn"`` (deep
            q-learning, :mod:`smc.skills.deep`, the ``smc[deep]`` extra),
            ``"td3"`` (actors and critics for a ``Box`` of actions,
            :mod:`smc.skills.td3`) or None: td3 where the actions are a
            ``Box``, else tables for Discrete observations, else dqn.
        device: where deep q-learning runs (``cpu``, ``cuda``, ``auto``).
        deep_config: deep q-learning's hyper-parameters (ignored when resuming).
        td3_config: TD3's hyper-parameters (ignored when resuming).
        goals: ``"labels"`` or ``"states"`` (what the global planner needs;
            ignored when resuming: the saved learner's kind continues).
    """

    method: str = "q-learning"
    steps: int | None = None
    constraints: tuple[str, ...] | None = None
    seed: int = 0
    resume: bool = False
    config: QLearningConfig = QLearningConfig()
    checkpoint_every: int | None = None
    learner: str | None = None
    device: str = "cpu"
    deep_config: DQNConfig = DQNConfig()
    goals: str = "labels"
    td3_config: TD3Config = TD3Config()


@dataclass(frozen=True)
class TrainProgress:
    """Where learning stands, after an episode."""

    steps: int
    total: int
    goals: int
    steps_per_second: float
    primitives: str


@dataclass(frozen=True)
class TrainResult:
    """What training wrote.

    Attributes:
        primitives: the primitives in the bundle.
        path: the bundle directory.
        steps: env steps learned from (0 for value iteration).
        total: the budget.
        seconds: wall-clock time spent.
        interrupted: ``should_stop`` ended it early (the bundle is partial).
        check: the learner's own evaluation of its primitives where the env
            has a model (None for value iteration, or without a model).
        reach: the deep learners' account of their goals (None for tables).
        warnings: what the user should know about the bundle (primitives far
            from converged; a learning rate that cannot average a stochastic env).
    """

    primitives: Primitives | NetworkPrimitives | ActorCriticPrimitives
    path: Path
    steps: int
    total: int
    seconds: float
    interrupted: bool
    check: PrimitiveCheck | None = None
    warnings: tuple[str, ...] = ()
    reach: GoalReach | None = None

    @property
    def report(self) -> str:
        """``primitives 7/8 near optimal`` where the env has a model, then ``goals reached 7/8`` for networks."""
        return "; ".join(part.text() for part in (self.check, self.reach) if part is not None)


#: A learned primitive counts as converged when it reaches its proposition at most this much less
#: often than the exact primitive does (probabilities from the start states, on the env's model).
CONVERGED_WITHIN = 0.02


@dataclass(frozen=True)
class PrimitiveCheck:
    """The learner's own evaluation: its single-proposition primitives against the exact ones.

    For each proposition ``p``, ``reach[p]`` is the probability that acting
    greedily on the primitive ``p`` enters a ``p`` state within 200 steps,
    averaged over the start states and computed exactly on the env's model
    (:func:`smc.skills.evaluate.primitive_success`); ``optimum[p]`` is the
    same for the exact primitives (value iteration), which on a stochastic
    env is below 1 (slippery FrozenLake reaches its goal 74% of the time).
    """

    reach: Mapping[str, float]
    optimum: Mapping[str, float]

    @property
    def converged(self) -> tuple[str, ...]:
        """The propositions whose primitive is within :data:`CONVERGED_WITHIN` of the optimum."""
        return tuple(p for p, value in self.reach.items() if value >= self.optimum[p] - CONVERGED_WITHIN)

    def text(self) -> str:
        """``primitives 1/2 near optimal``, as the progress line shows it."""
        return f"primitives {len(self.converged)}/{len(self.reach)} near optimal"

    def warning(self) -> str | None:
        """What to say when some primitives are far from converged; None when all are near the optimum."""
        far = [p for p in self.reach if p not in self.converged]
        if not far:
            return None
        shown = ", ".join(f"{p} {self.reach[p]:.0%} (optimum {self.optimum[p]:.0%})" for p in far)
        return (
            f"the learner's own evaluation shows {len(far)} of {len(self.reach)} primitives far from converged "
            f"(how often each reaches its proposition: {shown}): skill machines run on this bundle will do "
            "poorly; train longer (--steps)"
        )


@dataclass(frozen=True)
class GoalReach:
    """A deep learner's own account of its goals, where no model can hold it to the optimum.

    Attributes:
        goals: the learner's goals.
        reached: per goal, the exploration steps that entered a state where
            terminating reaches it (over the whole run, resumed parts included).
        values: per goal, the greedy ``Q_MAX`` averaged over the run's first
            episode starts, at the end (None where the learner has no such
            measure: TD3).
        moved: per goal, how much ``values`` changed over the last tenth of
            the run (None: not sampled twice).
        steps: the steps learned from.
        constraints: the learner's constraints.
    """

    goals: tuple[Goal, ...]
    reached: tuple[int, ...]
    values: tuple[float, ...] | None
    moved: tuple[float, ...] | None
    steps: int
    constraints: tuple[str, ...] = ()

    def _from_a_start_only(self, goal: Goal) -> bool:
        """Whether only an episode that starts on a constraint can reach ``goal``.

        Its labels hold a constraint its violated set lacks: entering a
        constraint's state changes its truth and so violates it, unless the
        agent was there from the start.
        """
        return not (goal.labels & frozenset(self.constraints)) <= goal.violated

    def text(self) -> str:
        """``goals reached 7/8``, as the progress line shows it."""
        return f"goals reached {sum(1 for n in self.reached if n)}/{len(self.reached)}"

    def lines(self) -> list[str]:
        """One line per goal: how often it was reached and where its start value ended and how it moved."""
        rows = []
        for index, goal in enumerate(self.goals):
            row = f"goal {goal}: reached {self.reached[index]:,} times"
            if self._from_a_start_only(goal):
                row += " (only from a start on the constraint)"
            if self.values is not None:
                row += f", start value {self.values[index]:.3f}"
                if self.moved is not None:
                    row += f" (moved {self.moved[index]:.3f} over the last tenth)"
            rows.append(row)
        return rows

    def warnings(self) -> list[str]:
        """One line per goal never reached: nothing taught its values, and a task that needs it will fail.

        Goals only a start on a constraint can reach are left out (most envs never start there).
        """
        return [
            f"goal {goal} was never reached in {self.steps:,} steps of exploration: its values are guesses and a "
            "task needing it will fail; train longer (--steps), explore longer (--episode-length, --epsilon-end) "
            "or check that the env can reach it"
            for goal, count in zip(self.goals, self.reached, strict=True) if count == 0 and not self._from_a_start_only(goal)
        ]


def check_primitives(
    primitives: Primitives, model: TabularModel | None, optimum: Mapping[str, float] | None
) -> PrimitiveCheck | None:
    """The :class:`PrimitiveCheck` of ``primitives`` (None without a model to evaluate on)."""
    if model is None or optimum is None:
        return None
    return PrimitiveCheck(primitive_success(primitives, model), optimum)


#: The most entries (states x violated sets x goals x actions) a network is tabulated into for the exact check.
MAX_TABULATED = 20_000_000


def _tabulated(primitives: NetworkPrimitives, n_states: int) -> Primitives | None:
    """A network's values at every state of a model, as tables, for :func:`check_primitives`; None if too large.

    On an env with a model the observation is the state index, so the
    network can be read everywhere; the terminate column is the penalty,
    as :meth:`~smc.skills.deep.NetworkPrimitives.values` gives it (the check
    acts with termination disabled).
    """
    size, goals, actions = primitives.space.size, primitives.n_goals, primitives.n_actions
    if n_states * size * goals * (actions + 1) > MAX_TABULATED:
        return None
    q_max = np.full((n_states, size, goals, actions + 1), PENALTY, dtype=np.float32)
    q_min = q_max.copy()
    states = np.arange(n_states)
    for violated in range(size):
        for start in range(0, n_states, 4096):
            chunk = states[start:start + 4096]
            high, low = primitives.batch_values(chunk, np.full(len(chunk), violated))
            q_max[chunk, violated, :, :actions], q_min[chunk, violated, :, :actions] = high, low
    return Primitives(q_max, q_min, primitives.goals, primitives.constraints, primitives.gamma, primitives.env, "q-learning")


def _optimum(env: gymnasium.Env, model: TabularModel | None, constraints: tuple[str, ...], gamma: float) -> dict[str, float] | None:
    """How often the exact primitives reach each proposition: what the learner's are held to."""
    if model is None:
        return None
    try:
        return primitive_success(value_iteration(env, constraints, gamma=gamma), model)
    except LimitError:  # too large to solve exactly: hold the learner to certainty instead
        return dict.fromkeys(model.propositions, 1.0)


def _value_iteration(env: gymnasium.Env, target: Path, options: TrainOptions, constraints: tuple[str, ...]) -> TrainResult:
    if options.resume or options.steps is not None:
        raise InputError("--resume and --steps apply to q-learning only")
    started = time.perf_counter()
    primitives = value_iteration(env, constraints, gamma=options.config.gamma, goals=options.goals)
    elapsed = time.perf_counter() - started
    save_bundle(primitives, target)
    return TrainResult(primitives, target, 0, 0, elapsed, False)


def _resumed(env: gymnasium.Env, target: Path, options: TrainOptions) -> tuple[GoalQLearner, int]:
    if not (target / MANIFEST).is_file():
        raise InputError(f"--resume: {target} is not a bundle to resume (give it with -o PATH)")
    previous = load_bundle(target, env)
    learner = GoalQLearner.restore(env, read_learner_state(target), where=str(target))
    if options.constraints is not None and tuple(options.constraints) != learner.constraints:
        raise InputError(
            f"--resume: {target} was trained with constraints {','.join(learner.constraints) or 'none'}, "
            f"not {','.join(options.constraints) or 'none'}"
        )
    requested = previous.steps_requested if isinstance(previous, Primitives) else 0
    total = options.steps if options.steps is not None else (requested or DEFAULT_STEPS)
    if learner.steps >= total:
        raise InputError(
            f"--resume: {target} already has {learner.steps} steps; ask for more with --steps N (N > {learner.steps})"
        )
    return learner, total


def _train_networks(
    env: gymnasium.Env,
    target: Path,
    options: TrainOptions,
    constraints: tuple[str, ...],
    on_progress: Callable[[TrainProgress], None] | None,
    should_stop: Callable[[], bool] | None,
) -> TrainResult:
    """Deep q-learning or TD3 into a network bundle (:mod:`smc.skills.deep_train`), reported like the table learner."""
    from smc.skills.deep_train import start_learner, train_network_bundle
    from smc.skills.torch_support import require_torch, resolve_device

    kind = options.learner or "dqn"
    require_torch(f"{'TD3' if kind == 'td3' else 'deep q-learning'} (--learner {kind})")
    resolve_device(options.device)  # --device cuda without CUDA: refused before anything is written
    if options.resume and options.constraints is None and (target / MANIFEST).is_file():
        constraints = load_bundle(target).constraints
    learner, total = start_learner(
        env, target, steps=options.steps, constraints=constraints,
        config=options.td3_config if kind == "td3" else options.deep_config,
        seed=options.seed, device=options.device, resume=options.resume, learner=kind,
    )
    started, start_steps = time.perf_counter(), learner.steps
    sample_every = max(1, total // 10)
    next_sample = learner.steps + sample_every
    sampled: list[tuple[int, Any]] = []  # (steps, start values), a tenth of the run apart

    def start_values() -> Any:
        measure = getattr(learner, "start_values", None)  # TD3 has no such measure
        return None if measure is None else measure()

    def progress(current: Any) -> None:
        nonlocal next_sample
        if current.steps >= next_sample:
            sampled.append((current.steps, start_values()))
            next_sample = current.steps + sample_every
        if on_progress is not None:
            elapsed = time.perf_counter() - started
            rate = (current.steps - start_steps) / elapsed if elapsed > 0 else 0.0
            on_progress(TrainProgress(current.steps, total, current.n_goals, rate,
                                      f"goals reached {int((current.reached > 0).sum())}/{current.n_goals}"))

    trained = train_network_bundle(
        learner, target, total, checkpoint_every=options.checkpoint_every, on_progress=progress, should_stop=should_stop
    )
    final = start_values()
    # the latest sample about a tenth back (one taken just before the end would hide any movement)
    before = next((values for steps, values in reversed(sampled) if steps <= learner.steps - sample_every // 2), None)
    reach = GoalReach(
        goals=tuple(learner.goals),
        reached=tuple(int(n) for n in learner.reached),
        values=None if final is None else tuple(float(v) for v in final),
        moved=None if final is None or before is None else tuple(float(abs(a - b)) for a, b in zip(final, before, strict=True)),
        steps=learner.steps,
        constraints=tuple(learner.constraints),
    )
    check = None
    model = model_of(env) if kind == "dqn" and not trained.interrupted else None
    table = None if model is None else _tabulated(trained.primitives, model.n_states)  # type: ignore[arg-type]
    if table is not None:
        check = check_primitives(table, model, _optimum(env, model, tuple(learner.constraints), learner.config.gamma))
    far = None if check is None else check.warning()
    return TrainResult(
        primitives=trained.primitives, path=target, steps=learner.steps, total=total,
        seconds=time.perf_counter() - started, interrupted=trained.interrupted, check=check, reach=reach,
        warnings=() if trained.interrupted else (*reach.warnings(), *([far] if far else [])),
    )


def default_learner(env: gymnasium.Env) -> str:
    """The learner ``smc train`` uses unless told: td3 for a ``Box`` of actions, tables for Discrete observations, else dqn."""
    if isinstance(env.action_space, gymnasium.spaces.Box):
        return "td3"
    return "table" if isinstance(env.observation_space, gymnasium.spaces.Discrete) else "dqn"


def train_bundle(
    env: gymnasium.Env,
    path: str | Path,
    options: TrainOptions = TrainOptions(),
    *,
    on_progress: Callable[[TrainProgress], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> TrainResult:
    """Make ``env``'s primitives as ``options`` say and write them as the bundle ``path``.

    Raises:
        InputError: an unwritable ``path`` (checked before any work), an
            unknown method, resume options that do not apply, a bundle
            that cannot be resumed, or state goals for deep q-learning.
    """
    if options.method not in METHODS:
        raise InputError(f"method must be one of {', '.join(METHODS)}, got {options.method!r}")
    target = check_bundle_target(path)  # before training, not after it: a bad path must not waste the run
    constraints = options.constraints if options.constraints is not None else suggested_constraints_of(env)
    if options.method == "value-iteration":
        return _value_iteration(env, target, options, tuple(constraints))

    learner_kind = options.learner or default_learner(env)
    if learner_kind not in LEARNERS:
        raise InputError(f"learner must be one of {', '.join(LEARNERS)}, got {learner_kind!r}")
    continuous = isinstance(env.action_space, gymnasium.spaces.Box)
    if continuous != (learner_kind == "td3"):
        raise InputError(
            f"--learner {learner_kind} needs a Discrete action space, and this env's is {env.action_space}; "
            "use --learner td3" if continuous else
            f"--learner td3 needs a Box action space, and this env's is {env.action_space}; use --learner dqn or table"
        )
    if learner_kind in ("dqn", "td3"):
        if options.goals != "labels":
            raise InputError(
                f"{'TD3' if continuous else 'deep q-learning'} learns label goals (a network per state goal would "
                "not generalise); state goals need --learner table"
            )
        return _train_networks(env, target, dataclasses.replace(options, learner=learner_kind), tuple(constraints),
                               on_progress, should_stop)
    model = model_of(env)
    if options.resume:
        learner, total = _resumed(env, target, options)
    else:
        total = DEFAULT_STEPS if options.steps is None else options.steps
        learner = GoalQLearner(env, constraints, options.config, seed=options.seed, goals=options.goals)
    warnings = []
    if model is not None and not model.successors.deterministic and learner.config.learning_rate == 1.0:
        warnings.append(
            "the env is stochastic, and a learning rate of 1 replaces each value by the last outcome instead of "
            "averaging them, so the primitives cannot converge; use --learning-rate 0.1"
        )
    optimum = _optimum(env, model, learner.constraints, learner.config.gamma)
    every = options.checkpoint_every or max(10_000, total // 10)
    next_checkpoint = (learner.steps // every + 1) * every
    evaluate_every = max(1000, total // 50)
    next_evaluation = learner.steps + evaluate_every
    report = ""

    def write(partial: bool) -> None:
        save_bundle(learner.primitives(steps_requested=total, partial=partial), target, learner_state=learner.state())

    started, start_steps = time.perf_counter(), learner.steps

    def on_episode(current: GoalQLearner) -> bool:
        nonlocal next_checkpoint, next_evaluation, report
        if current.steps >= next_evaluation:
            check = check_primitives(current.primitives(), model, optimum)
            report = "" if check is None else check.text()
            next_evaluation = current.steps + evaluate_every
        if current.steps >= next_checkpoint:
            write(partial=True)
            next_checkpoint = (current.steps // every + 1) * every
        if on_progress is not None:
            elapsed = time.perf_counter() - started
            rate = (current.steps - start_steps) / elapsed if elapsed > 0 else 0.0
            on_progress(TrainProgress(current.steps, total, current.n_goals, rate, report))
        return False

    learner.run(total, on_episode=on_episode, should_stop=should_stop)
    interrupted = learner.steps < total
    write(partial=interrupted)
    primitives = learner.primitives(steps_requested=total, partial=interrupted)
    check = None if interrupted else check_primitives(primitives, model, optimum)
    far = None if check is None else check.warning()
    return TrainResult(
        primitives=primitives,
        path=target,
        steps=learner.steps,
        total=total,
        seconds=time.perf_counter() - started,
        interrupted=interrupted,
        check=check,
        warnings=(*warnings, *([far] if far else [])),
    )
