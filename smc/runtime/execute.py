"""Executing a skill machine zero-shot over skill primitives (docs/THEORY.md sections 5 and 7).

Per step, in env observation ``s`` with violated-constraint index ``c`` and
skill-machine state ``u``:

1. act greedily on the composed skill of ``u``, ``max_g Q_skill(u)(s, c, g, a)``,
   over the env actions only (the primitives' terminate action is disabled;
   ties go to the lowest action index);
2. step the env and read ``l' = info["labels"]``;
3. update ``c' = c | (l' & C)`` over the bundle's constraints ``C`` (the
   start's labels, which no step entered, violate nothing);
4. move ``u' , r = step(u, l')``; when ``u' != u`` or ``r > 0`` (a
   repeating task that pays and starts over) the stage starts afresh: ``c``
   is reset to the empty set and no constraint counts as true in the state
   reached;
5. stop on a terminal ``u'`` (success if accepting, failure otherwise), when
   the env terminates (success only if ``u'`` accepts) or truncates
   (timeout), or at the step cap (timeout).

The executor reads primitives only through
:class:`~smc.skills.protocol.SkillPrimitives`: any kind that gives both world
value functions at an observation runs here unchanged, composed with the
general operators at every step (``composition="general"``). For
:class:`~smc.skills.protocol.TabularSkillPrimitives` each non-terminal
state's action table ``(S, K) -> action`` is computed once by the fast
composition path instead (``composition="table"``, the default where it
applies), so a step costs one look-up; the tests check both choose the same
actions.

Over a ``Box`` of actions (:class:`~smc.skills.protocol.ContinuousSkillPrimitives`,
TD3's actors and critics) step 1 cannot take a ``max`` over actions. It need
not: at one goal every Boolean composition of ``Q_MAX`` and ``Q_MIN`` equals
one of the two (the fast path's goal mask says which), so the composed
skill's action for that goal is that function's actor's action, worth its
critic's value there; the executor acts for the goal of highest composed
value (:class:`ContinuousPolicy`), every goal's actors and critics evaluated
in one batched pass.

With ``planner="global"`` the executor runs the global plan of
:mod:`smc.runtime.planner` instead of the skill machine's per-state skills:
step 1 becomes "act greedily toward the planned target state", and after
every label change the plan picks its next target from the true machine
state. It needs primitives with state goals.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import gymnasium
import numpy as np

from smc.envs.model import START_OPTION
from smc.envs.solve import RewardMachineLike
from smc.errors import InputError
from smc.limits import MAX_SEED, check_range
from smc.logic.boolexpr import BoolExpr, variables
from smc.runtime.planner import GlobalPlan, PlannedEpisode, plan_globally, planner_for
from smc.skills.compose import NEGATIONS, compose, compose_fast, goal_mask, skill_values
from smc.skills.goals import ConstraintSpace
from smc.skills.protocol import (
    BatchedSkillPrimitives,
    ContinuousSkillPrimitives,
    SkillPrimitives,
    TabularSkillPrimitives,
    tabular,
)
from smc.skills.task_primitive import labels_of_info

__all__ = [
    "DEFAULT_MAX_STEPS",
    "OUTCOMES",
    "START_OPTION",
    "ContinuousPolicy",
    "Episode",
    "SkillMachineLike",
    "ZeroShotPolicy",
    "check_compatible",
    "compatibility_warnings",
    "episodes_of",
    "execute",
    "greedy_policy",
]

#: The possible :attr:`Episode.outcome` values.
OUTCOMES = ("success", "failure", "timeout")

#: Step cap when ``max_steps`` is not given (the env's own time limit may end episodes sooner).
DEFAULT_MAX_STEPS = 1000



class SkillMachineLike(RewardMachineLike, Protocol):
    """What the executor needs of a skill machine (:class:`smc.machines.skill.SkillMachine` is one):
    a reward machine the solver can read, plus its propositions, constraints, discount and skills."""

    @property
    def propositions(self) -> tuple[str, ...]: ...
    @property
    def constraints(self) -> tuple[str, ...]: ...
    @property
    def gamma(self) -> float: ...

    def skill(self, state: int) -> BoolExpr:
        """The skill expression (NNF) of a non-terminal state."""
        ...


@dataclass(frozen=True)
class Episode:
    """One run of a skill machine in an env.

    Attributes:
        start: the observation the episode started from.
        outcome: ``"success"`` (an accepting state was reached),
            ``"failure"`` (a terminal non-accepting state, e.g. a decoration
            broken, or the env ended the episode without acceptance) or
            ``"timeout"`` (step cap or env truncation).
        steps: env steps taken.
        discounted_return: ``sum_t gamma**t * r_(t+1)`` with the machine's gamma.
        final_machine_state: the skill-machine state at the end.
        total_reward: ``sum_t r_(t+1)``, undiscounted (how many times a
            repeating task was achieved).
        observations: ``s_0 .. s_T`` (only with ``record=True``, else empty).
        cells: ``info["cell"]`` at each of those, where the env reports cells.
        actions: ``a_0 .. a_(T-1)`` (recorded; over a ``Box`` of actions each
            a tuple of floats).
        labels: the labels read after each step (recorded).
        machine_states: ``u_0 .. u_T`` (recorded).
        rewards: reward-machine rewards after each step (recorded).
        planner: ``"greedy"`` (the skill machine) or ``"global"``.
        surprises: with the global planner, steps where the machine moved
            or paid other than on reaching the planned target as planned.
        targets: with the global planner, the target state followed at each
            step (``None`` where no leg was worth taking; recorded).
    """

    start: Any
    outcome: str
    steps: int
    discounted_return: float
    final_machine_state: int
    total_reward: float = 0.0
    observations: tuple[Any, ...] = ()
    cells: tuple[Any, ...] = ()
    actions: tuple[Any, ...] = ()
    labels: tuple[frozenset[str], ...] = ()
    machine_states: tuple[int, ...] = ()
    rewards: tuple[float, ...] = ()
    planner: str = "greedy"
    surprises: int = 0
    targets: tuple[int | None, ...] = ()

    @property
    def success(self) -> bool:
        return self.outcome == "success"

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict (labels as sorted lists)."""
        return {
            "start": _plain(self.start),
            "outcome": self.outcome,
            "steps": self.steps,
            "discounted_return": self.discounted_return,
            "final_machine_state": self.final_machine_state,
            "total_reward": self.total_reward,
            "observations": [_plain(o) for o in self.observations],
            "cells": [_plain(c) for c in self.cells],
            "actions": list(self.actions),
            "labels": [sorted(ls) for ls in self.labels],
            "machine_states": list(self.machine_states),
            "rewards": list(self.rewards),
            "planner": self.planner,
            "surprises": self.surprises,
            "targets": list(self.targets),
        }


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


def check_compatible(skill_machine: SkillMachineLike, primitives: SkillPrimitives, env: gymnasium.Env | None = None) -> None:
    """Refuse a skill machine the primitives (or the env) cannot execute.

    Raises:
        InputError: a skill mentions a proposition the bundle lacks or a
            constraint primitive ``@p`` for a constraint the bundle was not
            trained with; the machine declares a constraint the bundle lacks;
            the machine reads a proposition the env lacks; or the env's
            spaces do not match the bundle's.
    """
    bundle_props, bundle_constraints = set(primitives.propositions), set(primitives.constraints)
    trained = ", ".join(primitives.constraints) or "none"
    for name in skill_machine.constraints:
        if name not in bundle_constraints:
            raise InputError(
                f"the skill machine uses constraint {name!r}, but the bundle was trained with constraints: {trained}",
                hint=f"retrain: smc train --env ENV --constraints {','.join([*primitives.constraints, name])}",
            )
    for state in range(skill_machine.states):
        if state in skill_machine.terminal_states:
            continue
        for variable in variables(skill_machine.skill(state)):
            if variable.is_constraint and variable.name not in bundle_constraints:
                raise InputError(
                    f"the skill of state {state} uses @{variable.name}, but the bundle was trained with constraints: {trained}",
                    hint=f"retrain: smc train --env ENV --constraints {','.join([*primitives.constraints, str(variable.name)])}",
                )
            if not variable.is_constraint and variable.name not in bundle_props:
                raise InputError(
                    f"the skill of state {state} needs proposition {variable.name!r}, which the bundle's env lacks "
                    f"(propositions: {', '.join(primitives.propositions)})"
                )
    if env is None:
        return
    from smc.envs.model import propositions_of

    env_props = propositions_of(env)
    if env_props is not None:
        missing = [p for p in skill_machine.propositions if p not in env_props]
        if missing:
            raise InputError(
                f"the task reads proposition {missing[0]!r}, which the env lacks (propositions: {', '.join(env_props)})"
            )
    space = env.action_space
    if isinstance(primitives, ContinuousSkillPrimitives):
        low, high = primitives.action_low, primitives.action_high
        if (not isinstance(space, gymnasium.spaces.Box) or space.shape != low.shape
                or not (np.array_equal(space.low, low) and np.array_equal(space.high, high))):
            raise InputError(f"the env's action space {space} does not match the bundle's actions, a Box from "
                             f"{low.tolist()} to {high.tolist()}")
    elif not isinstance(space, gymnasium.spaces.Discrete) or int(space.n) != primitives.n_actions:
        raise InputError(f"the env's action space {space} does not match the bundle's {primitives.n_actions} actions")
    obs_space = env.observation_space
    if isinstance(primitives, TabularSkillPrimitives):
        n_states = primitives.n_states
        if not isinstance(obs_space, gymnasium.spaces.Discrete) or int(obs_space.n) != n_states:
            raise InputError(f"the env's observation space {obs_space} does not match the bundle's {n_states} states")
    elif str(obs_space) != primitives.env.observation_space:
        raise InputError(
            f"the env's observation space {obs_space} does not match the bundle's {primitives.env.observation_space}"
        )


def compatibility_warnings(skill_machine: SkillMachineLike, primitives: SkillPrimitives) -> tuple[str, ...]:
    """What is legal but probably unintended about running ``skill_machine`` on ``primitives``.

    A machine planned with one discount over primitives learned with another
    runs, but its plan and the skills it composes rank goals differently. A
    partial bundle (training interrupted, or a checkpoint) runs, but its
    values are not final.
    """
    warnings = []
    if abs(skill_machine.gamma - primitives.gamma) > 1e-12:
        warnings.append(
            f"the skill machine was planned with gamma {skill_machine.gamma:g} but the bundle was learned "
            f"with gamma {primitives.gamma:g}; recompile with --gamma {primitives.gamma:g}"
        )
    if getattr(primitives, "partial", False):
        steps, requested = getattr(primitives, "steps", None), getattr(primitives, "steps_requested", None)
        done = f" after {steps:,} of {requested:,} steps" if isinstance(steps, int) and isinstance(requested, int) else ""
        warnings.append(
            f"the bundle is partial (its training stopped{done}): its values are not final; "
            "finish it with smc train --resume"
        )
    return tuple(warnings)


class ZeroShotPolicy:
    """The skill machine's greedy behaviour: an action for each ``(u, s, c)``.

    Args:
        skill_machine: the machine whose states' skills are composed.
        primitives: the skill primitives.
        composition: ``"table"`` (tabular primitives: precompute an action
            and value table per state with the fast path), ``"general"``
            (compose with the general operators at each call), or ``None``:
            the table where the primitives are tabular, else general.
        negation: the general path's negation, ``"boolean"`` or ``"de-morgan"``.
    """

    def __init__(
        self,
        skill_machine: SkillMachineLike,
        primitives: SkillPrimitives,
        *,
        composition: str | None = None,
        negation: str = "boolean",
    ) -> None:
        if composition is None:
            composition = "table" if tabular(primitives) else "general"
        if composition not in ("table", "general"):
            raise InputError(f"composition must be 'table' or 'general', got {composition!r}")
        if composition == "table" and not isinstance(primitives, TabularSkillPrimitives):
            raise InputError("action tables need tabular primitives; use composition='general'")
        if negation not in NEGATIONS:
            raise InputError(f"negation must be one of {', '.join(NEGATIONS)}, got {negation!r}")
        self.skill_machine = skill_machine
        self.primitives = primitives
        self.composition = composition
        self.negation = negation
        self.n_actions = primitives.n_actions
        self.skills: dict[int, BoolExpr] = {
            u: skill_machine.skill(u) for u in range(skill_machine.states) if u not in skill_machine.terminal_states
        }
        self._masks: dict[BoolExpr, np.ndarray] = {}  # each primitive's goal mask, composed at every step
        # The general path composes over the env actions only (terminate is disabled).
        self._action_values = (self._batched_action_values if isinstance(primitives, BatchedSkillPrimitives)
                               else self._sliced_action_values)
        self.value_tables: dict[int, np.ndarray] = {}
        self.action_tables: dict[int, list[list[int]]] = {}
        if isinstance(primitives, TabularSkillPrimitives) and composition == "table":
            q_max, q_min = primitives.q_max, primitives.q_min
            for u, skill in self.skills.items():
                values = skill_values(compose_fast(skill, q_max, q_min, primitives.goals), self.n_actions)
                self.value_tables[u] = values  # (S, K, A)
                self.action_tables[u] = values.argmax(axis=-1).tolist()

    def _sliced_action_values(self, observation: Any, violated: int) -> tuple[np.ndarray, np.ndarray]:
        q_max, q_min = self.primitives.values(observation, violated)
        return q_max[:, : self.n_actions], q_min[:, : self.n_actions]

    def _batched_action_values(self, observation: Any, violated: int) -> tuple[np.ndarray, np.ndarray]:
        primitives: Any = self.primitives
        q_max, q_min = primitives.batch_values(np.asarray(observation)[None], (violated,))
        return q_max[0], q_min[0]

    def values(self, state: int, observation: Any, violated: int) -> np.ndarray:
        """The composed skill's values of the env actions, shape ``(A,)``."""
        if self.composition == "table":
            return self.value_tables[state][observation, violated]
        q_max, q_min = self._action_values(observation, violated)
        composed = compose(
            self.skills[state], q_max, q_min, self.primitives.goals, negation_kind=self.negation, masks=self._masks
        )
        return skill_values(composed)

    def action(self, state: int, observation: Any, violated: int) -> int:
        """The greedy env action (lowest index among ties)."""
        if self.composition == "table":
            return self.action_tables[state][observation][violated]
        return int(self.values(state, observation, violated).argmax())


class ContinuousPolicy:
    """The skill machine's behaviour over a ``Box`` of actions (the module docstring): an action for each ``(u, s, c)``.

    Args:
        skill_machine: the machine whose states' skills are composed.
        primitives: actors and critics (:class:`~smc.skills.protocol.ContinuousSkillPrimitives`).
    """

    def __init__(self, skill_machine: SkillMachineLike, primitives: ContinuousSkillPrimitives) -> None:
        self.skill_machine = skill_machine
        self.primitives = primitives
        #: Per non-terminal state, which goals its skill equals ``Q_MAX`` at (the others: ``Q_MIN``).
        self.masks: dict[int, np.ndarray] = {
            u: goal_mask(skill_machine.skill(u), primitives.goals)
            for u in range(skill_machine.states) if u not in skill_machine.terminal_states
        }

    def choose(self, state: int, observation: Any, violated: int) -> tuple[int, bool, np.ndarray]:
        """``(goal, uses Q_MAX, action)``: the goal of highest composed value and the actor action for it."""
        actions, values = self.primitives.act(np.asarray(observation)[None], (violated,))
        mask = self.masks[state]
        composed = np.where(mask, values[0, 0], values[0, 1])
        goal = int(composed.argmax())
        uses_max = bool(mask[goal])
        return goal, uses_max, actions[0, 0 if uses_max else 1, goal]

    def action(self, state: int, observation: Any, violated: int) -> np.ndarray:
        """The composed skill's action: the chosen goal's actor action, ``(A,)``."""
        return self.choose(state, observation, violated)[2]


def greedy_policy(
    skill_machine: SkillMachineLike, primitives: SkillPrimitives, *, composition: str | None = None
) -> ZeroShotPolicy | ContinuousPolicy:
    """The skill machine's greedy behaviour over ``primitives``: :class:`ContinuousPolicy` over a ``Box`` of
    actions, else :class:`ZeroShotPolicy` (``composition`` as for it).

    Raises:
        InputError: action tables asked of primitives that are not tables.
    """
    if isinstance(primitives, ContinuousSkillPrimitives):
        if composition not in (None, "general"):
            raise InputError("action tables need tabular primitives; these are actors and critics over a Box of actions")
        return ContinuousPolicy(skill_machine, primitives)
    return ZeroShotPolicy(skill_machine, primitives, composition=composition)


def execute(
    skill_machine: SkillMachineLike,
    primitives: SkillPrimitives | str | Path,
    env: gymnasium.Env,
    *,
    episodes: int = 1,
    seed: int | None = None,
    max_steps: int | None = None,
    start_states: Sequence[Any] | None = None,
    record: bool = False,
    composition: str | None = None,
    planner: str | None = "greedy",
    plan: GlobalPlan | None = None,
    on_episode: Callable[[Episode], None] | None = None,
) -> list[Episode]:
    """Run ``skill_machine`` zero-shot in ``env`` for ``episodes`` episodes.

    Args:
        skill_machine: what to do (see :class:`SkillMachineLike`).
        primitives: any :class:`~smc.skills.protocol.SkillPrimitives`, or a
            bundle path (loaded and checked against ``env``).
        env: a labelled env (``info["labels"]`` from reset and step).
        episodes: how many episodes.
        seed: seeds the first ``env.reset``; later resets continue its RNG.
        max_steps: step cap per episode (default :data:`DEFAULT_MAX_STEPS`).
        start_states: run episode ``i`` from ``start_states[i % len]`` by
            ``env.reset(options={"start_state": s})``; an env that does not
            honour the option is refused.
        record: keep the whole trajectory in each :class:`Episode`.
        composition: ``"table"`` (precomputed action tables), ``"general"``,
            or ``None`` (tables where the primitives are tabular).
        planner: ``"greedy"`` (the skill machine, the default), ``"global"``
            (:mod:`smc.runtime.planner`; needs state goals), or ``None``:
            global where the primitives allow it, else greedy.
        plan: with the global planner, the plan of ``skill_machine`` over
            ``primitives`` already made (by :func:`~smc.runtime.planner.plan_globally`).
        on_episode: called with each episode as it ends (progress bars).

    Raises:
        InputError: incompatible machine, primitives and env
            (:func:`check_compatible`), bad arguments, an env that reports no
            labels or will not start where asked, or the global planner over
            primitives without state goals.

    Example:
        >>> from smc.automata.translate import translate
        >>> from smc.envs import make_env, possible_labels_of
        >>> from smc.logic import parse_formula
        >>> from smc.machines.reward import reward_machine
        >>> from smc.documents import Source
        >>> from smc.machines.skill import skill_machine
        >>> from smc.skills import default_bundle, load_bundle
        >>> env = make_env("office", start="classic")
        >>> text = "F (coffee & X F office) & G !decoration"
        >>> machine = skill_machine(reward_machine(translate(parse_formula(text))), source=Source(text),
        ...                         constraints=("decoration",), alphabet=possible_labels_of(env))
        >>> (episode,) = execute(machine, load_bundle(default_bundle("office"), env), env, seed=0)
        >>> episode.outcome, episode.steps
        ('success', 31)
    """
    results = []
    for episode in episodes_of(
        skill_machine, primitives, env, episodes=episodes, seed=seed, max_steps=max_steps,
        start_states=start_states, record=record, composition=composition, planner=planner, plan=plan,
    ):
        results.append(episode)
        if on_episode is not None:
            on_episode(episode)
    return results


def episodes_of(
    skill_machine: SkillMachineLike,
    primitives: SkillPrimitives | str | Path,
    env: gymnasium.Env,
    *,
    episodes: int = 1,
    seed: int | None = None,
    max_steps: int | None = None,
    start_states: Sequence[Any] | None = None,
    record: bool = False,
    composition: str | None = None,
    planner: str | None = "greedy",
    plan: GlobalPlan | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> Iterator[Episode]:
    """The episodes of :func:`execute`, one at a time, so a caller can count a trillion of them in bounded memory.

    The arguments are checked at once (not at the first episode).
    ``should_stop`` is polled before every step: when it returns True the
    episode under way is dropped and the iteration ends (Ctrl-C keeps the
    episodes that finished).

    Raises:
        InputError: as for :func:`execute`.
    """
    if isinstance(primitives, (str, Path)):
        from smc.skills.bundle import load_bundle

        primitives = load_bundle(primitives, env)
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise InputError(f"episodes must be a positive integer, got {episodes!r}")
    cap = DEFAULT_MAX_STEPS if max_steps is None else max_steps
    if isinstance(cap, bool) or not isinstance(cap, int) or cap < 1:
        raise InputError(f"max_steps must be a positive integer, got {max_steps!r}")
    if seed is not None:
        check_range("the seed", seed, 0, MAX_SEED)
    if start_states is not None and len(start_states) == 0:
        raise InputError("start_states must not be empty")
    check_compatible(skill_machine, primitives, env)
    chosen = planner_for(primitives, planner)
    policy = greedy_policy(skill_machine, primitives, composition=composition)
    planned = None
    if chosen == "global":
        assert isinstance(primitives, TabularSkillPrimitives) and isinstance(policy, ZeroShotPolicy)
        made = plan if plan is not None else plan_globally(skill_machine, primitives)
        planned = PlannedEpisode(made, primitives, policy.action)
    elif plan is not None:
        raise InputError("a plan was given for the greedy planner; give planner='global'")
    return _run_episodes(skill_machine, policy, planned, chosen, env, episodes, seed, cap, start_states, record,
                         should_stop)


def _run_episodes(
    skill_machine: SkillMachineLike,
    policy: ZeroShotPolicy | ContinuousPolicy,
    planned: PlannedEpisode | None,
    chosen: str,
    env: gymnasium.Env,
    episodes: int,
    seed: int | None,
    cap: int,
    start_states: Sequence[Any] | None,
    record: bool,
    should_stop: Callable[[], bool] | None,
) -> Iterator[Episode]:
    """The executor's loop (see the module docstring), on checked arguments."""
    space = ConstraintSpace(tuple(policy.primitives.constraints))
    bits_of: dict[frozenset[str], int] = {}
    gamma = float(skill_machine.gamma)
    terminal, accepting = skill_machine.terminal_states, skill_machine.accepting_states
    act = policy.action if planned is None else planned.action
    step_machine, advance = skill_machine.step, space.advance
    stop = should_stop or (lambda: False)
    recorded: Callable[[Any], Any] = (lambda a: tuple(map(float, a))) if isinstance(policy, ContinuousPolicy) else int

    for index in range(episodes):
        options = None
        if start_states is not None:
            options = {START_OPTION: start_states[index % len(start_states)]}
        observation, info = env.reset(seed=seed if index == 0 else None, options=options)
        if options is not None and not _same(observation, options[START_OPTION]):
            raise InputError(
                f"the env did not start in state {options[START_OPTION]!r} (it started in {observation!r}); "
                f"it must honour reset(options={{'{START_OPTION}': ...}}) for start_states"
            )
        start = observation
        labels = labels_of_info(info, "reset()")
        bits = bits_of.get(labels)
        if bits is None:
            bits = bits_of[labels] = space.bits(labels)
        violated, u = 0, skill_machine.initial
        total, discount, steps, rewarded = 0.0, 1.0, 0, 0.0
        trace_obs, trace_cells, trace_actions, trace_labels, trace_states, trace_rewards = (
            [observation], [info.get("cell")], [], [], [u], []
        )
        trace_targets: list[int | None] = []
        if planned is not None:
            planned.begin(observation, u, labels)
        outcome = "timeout"
        if u in terminal:
            outcome = "success" if u in accepting else "failure"
        while outcome == "timeout" and steps < cap:
            if stop():
                return
            if record and planned is not None:
                trace_targets.append(None if planned.leg is None else planned.leg.target)
            action = act(u, observation, violated)
            observation, _, terminated, truncated, info = env.step(action)
            steps += 1
            labels = labels_of_info(info, "step()")
            new_bits = bits_of.get(labels)
            if new_bits is None:
                new_bits = bits_of[labels] = space.bits(labels)
            next_u, reward = step_machine(u, labels)
            violated, bits = advance(violated, bits, new_bits, u, next_u, reward), new_bits
            if planned is not None:
                planned.moved(observation, labels, u, next_u, reward)
            total += discount * reward
            rewarded += reward
            discount *= gamma
            u = next_u
            if record:
                trace_obs.append(observation)
                trace_cells.append(info.get("cell"))
                trace_actions.append(recorded(action))
                trace_labels.append(labels)
                trace_states.append(u)
                trace_rewards.append(float(reward))
            if u in terminal or terminated:
                outcome = "success" if u in accepting else "failure"
            elif truncated:
                break
        surprises = 0 if planned is None else planned.surprises
        if record:
            yield (
                Episode(
                    start=start, outcome=outcome, steps=steps, discounted_return=total, final_machine_state=u,
                    total_reward=rewarded, observations=tuple(trace_obs),
                    cells=tuple(trace_cells) if any(c is not None for c in trace_cells) else (),
                    actions=tuple(trace_actions), labels=tuple(trace_labels),
                    machine_states=tuple(trace_states), rewards=tuple(trace_rewards),
                    planner=chosen, surprises=surprises, targets=tuple(trace_targets),
                )
            )
        else:
            yield Episode(start=start, outcome=outcome, steps=steps, discounted_return=total,
                        final_machine_state=u, total_reward=rewarded, planner=chosen, surprises=surprises)
        if stop():
            return


def _same(observation: Any, wanted: Any) -> bool:
    try:
        return bool(np.all(np.asarray(observation) == np.asarray(wanted)))
    except (TypeError, ValueError):
        return False
