"""A skill machine as a policy object in stable-baselines3's convention, for a task env.

``skill_machine_policy("office", "F coffee & G !decoration")`` is smc's
zero-shot behaviour (the executor's greedy skill machine over the shipped
bundle, :mod:`smc.runtime.execute`) behind SB3's ``predict(observation,
state, episode_start, deterministic) -> (actions, state)``, so SB3's own
evaluation scores it beside anything trained on the same task env::

    from stable_baselines3.common.evaluation import evaluate_policy
    env = smc.task_env("office", "F coffee & G !decoration")
    mean, std = evaluate_policy(smc.skill_machine_policy(env), env, n_eval_episodes=20)

The policy reads everything from the task env's observations
(:class:`~smc.runtime.taskenv.TaskObservation`): the env observation, the
reward-machine state, and the labels, from which it tracks the violated
constraints the skills are conditioned on, by the executor's rule
(:meth:`smc.skills.goals.ConstraintSpace.advance`). That set is the
recurrent ``state`` it returns and is given back, one entry per env of a
vectorised batch, restarted where ``episode_start`` is set; so the same
episodes run through :func:`smc.execute` and through ``evaluate_policy``
take the same actions.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

from smc.errors import InputError
from smc.logic.taskfile import Task
from smc.machines.skill import SkillMachine
from smc.pipeline import CompileInput, skill_machine_for_env
from smc.runtime.execute import check_compatible, compatibility_warnings, greedy_policy
from smc.runtime.planner import GlobalPlan, PlannedEpisode, plan_globally, planner_for
from smc.runtime.taskenv import TaskEnv, TaskObservation, task_env
from smc.skills.bundle import default_bundle, load_bundle
from smc.skills.goals import ConstraintSpace
from smc.skills.protocol import ContinuousSkillPrimitives, SkillPrimitives, TabularSkillPrimitives

__all__ = ["PolicyState", "SkillMachinePolicy", "skill_machine_policy"]

#: The recurrent state, one entry per env: violated constraints, the constraint bits last shown, machine state, and
#: with the global planner each episode's plan follower (``None`` entries with the greedy one).
PolicyState = tuple[np.ndarray, np.ndarray, np.ndarray, tuple[PlannedEpisode | None, ...]]


class SkillMachinePolicy:
    """A skill machine's zero-shot behaviour with SB3's ``predict``, over a task env's observations.

    Args:
        skill_machine: the task's skill machine, planned for ``primitives``.
        primitives: the skill primitives it composes.
        layout: the task env's observation layout (its ``layout``).
        composition: as for :class:`~smc.runtime.execute.ZeroShotPolicy`.
        planner: ``"greedy"`` (the skill machine, :func:`smc.execute`'s
            default), ``"global"`` (:mod:`smc.runtime.planner`, needs state
            goals) or ``None``: global where the primitives allow it, as
            ``smc run`` chooses.
        warnings: what was said while planning and checking, kept for the caller.

    Raises:
        InputError: observations for another number of machine states, an
            unknown planner, or the global one over primitives without state goals.
    """

    def __init__(
        self,
        skill_machine: SkillMachine,
        primitives: SkillPrimitives,
        layout: TaskObservation,
        *,
        composition: str | None = None,
        planner: str | None = "greedy",
        warnings: tuple[str, ...] = (),
    ) -> None:
        if layout.machine_states != skill_machine.states:
            raise InputError(
                f"the observations carry {layout.machine_states} machine states, the skill machine has "
                f"{skill_machine.states}"
            )
        self.skill_machine = skill_machine
        self.primitives = primitives
        self.layout = layout
        self.warnings = warnings
        self.planner = planner_for(primitives, planner)
        self.behaviour = greedy_policy(skill_machine, primitives, composition=composition)
        self.plan: GlobalPlan | None = None
        if self.planner == "global":
            assert isinstance(primitives, TabularSkillPrimitives)
            self.plan = plan_globally(skill_machine, primitives)
        self.constraints = ConstraintSpace(tuple(primitives.constraints))
        self._idle: Any = 0  # an episode in a terminal state is over: any action will do
        if isinstance(primitives, ContinuousSkillPrimitives):
            self._idle = (primitives.action_low + primitives.action_high) / 2

    def predict(
        self,
        observation: np.ndarray,
        state: PolicyState | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, PolicyState]:
        """The actions for a batch of task-env observations ``(N, D)`` (or one, ``(D,)``), and the new state.

        ``state`` is what the previous call returned (``None``: every env
        starts an episode); ``episode_start[i]`` says env ``i``'s
        observation is the first of an episode. The state given is not
        changed, so an old one can be given again. The behaviour is
        deterministic whatever ``deterministic`` says: a skill machine has
        no other.

        Raises:
            InputError: observations of the wrong width, or a state for
                another number of envs.
        """
        batch = np.asarray(observation)
        single = batch.ndim == 1
        observations, machine_states, labels = self.layout.decode(batch[None] if single else batch)
        count = len(observations)
        bits = np.array([self.constraints.bits(shown) for shown in labels], dtype=np.int64)
        starts = np.ones(count, bool) if state is None else np.zeros(count, bool)
        if episode_start is not None:
            starts |= np.asarray(episode_start, bool).reshape(count)
        if state is None:
            state = (np.zeros(count, np.int64), bits, machine_states, (None,) * count)
        violated, before, previous, followers = state
        if len(violated) != count:
            raise InputError(f"the policy state is for {len(violated)} envs, the observations for {count}")
        rewards = np.array([0.0 if start else self.skill_machine.step(int(u), shown)[1]
                            for start, u, shown in zip(starts, previous, labels)])
        violated = np.where(starts, 0, self.constraints.advance(violated, before, bits, previous, machine_states, rewards))
        followers = tuple(self._follow(*step) for step in zip(
            followers, starts, observations, labels, previous.tolist(), machine_states.tolist(), rewards))
        terminal = self.skill_machine.terminal_states
        actions = np.array([
            self._idle if u in terminal else (self.behaviour if follower is None else follower).action(u, obs, int(c))
            for u, obs, c, follower in zip(machine_states.tolist(), observations, violated, followers)
        ])
        new_state = (violated, bits, machine_states.astype(np.int64), followers)
        return (actions[0] if single else actions), new_state

    def _follow(
        self, follower: PlannedEpisode | None, start: bool, observation: Any, labels: frozenset[str], before: int,
        after: int, reward: float,
    ) -> PlannedEpisode | None:
        """The global plan's follower after this observation, as the executor moves it (a copy: states stay as given)."""
        if self.plan is None:
            return None
        if start or follower is None:
            follower = PlannedEpisode(self.plan, self.primitives, self.behaviour.action)  # type: ignore[arg-type]
            follower.begin(observation, after, labels)
        else:
            follower = copy.copy(follower)
            follower.moved(observation, labels, before, after, reward)
        return follower


def skill_machine_policy(
    env: TaskEnv | gymnasium.Env | str,
    task: str | Path | Task | CompileInput | None = None,
    *,
    bundle: SkillPrimitives | str | Path | None = None,
    composition: str | None = None,
    planner: str | None = "greedy",
) -> SkillMachinePolicy:
    """smc's zero-shot policy for a task env: its task planned for ``bundle``, as ``smc run`` plans it.

    Args:
        env: a task env (:func:`~smc.runtime.taskenv.task_env`, or
            ``gymnasium.make("smc/Task-v0", ...)``), or an env name, with
            ``task``, to build one's layout from.
        task: with an env name, the task (as :func:`~smc.runtime.taskenv.task_env` takes it).
        bundle: primitives or a bundle directory; default the shipped bundle
            of a built-in env.
        composition: as for :class:`~smc.runtime.execute.ZeroShotPolicy`.
        planner: as for :class:`SkillMachinePolicy`: the skill machine by
            default, ``None`` for what ``smc run`` runs.

    Raises:
        InputError: no task with an env name, a task with a task env, an
            env that is no task env, no shipped bundle for the env, or a
            bundle that cannot run the task in it.

    Example:
        >>> policy = skill_machine_policy("office", "F coffee & G !decoration")
        >>> env = task_env("office", "F coffee & G !decoration")
        >>> obs, _ = env.reset(seed=0)
        >>> action, state = policy.predict(obs)
        >>> int(action)
        0
    """
    if isinstance(env, str):
        if task is None:
            raise InputError("give the task to run in env " + repr(env))
        made = task_env(env, task)
    else:
        made = env.unwrapped  # type: ignore[assignment]
        if not isinstance(made, TaskEnv):
            raise InputError(f"{type(made).__name__} is not a task env; make one with smc.task_env(env, task)")
        if task is not None:
            raise InputError("the task env already has its task; give the task only with an env name")
    labelled = made.env
    if bundle is None:
        bundle = default_bundle(made.env_name)
    primitives = load_bundle(bundle, labelled) if isinstance(bundle, (str, Path)) else bundle
    sm, warnings = skill_machine_for_env(
        made.task, labelled, bundle_constraints=primitives.constraints, gamma=primitives.gamma,
        repeat=made.reward_machine.repeat,
    )
    if sm.reward_machine != made.reward_machine:
        raise InputError("the skill machine's reward machine is not the task env's; compile both from one task")
    check_compatible(sm, primitives, labelled)
    return SkillMachinePolicy(sm, primitives, made.layout, composition=composition, planner=planner,
                              warnings=(*warnings, *compatibility_warnings(sm, primitives)))
