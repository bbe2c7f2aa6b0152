"""A task as a Gymnasium env: a labelled env plus a reward machine, for any RL library.

``task_env("office", "F coffee & G !decoration")`` is an ordinary Gymnasium
env (also ``gymnasium.make("smc/Task-v0", env="office", task=...)``) whose
reward is the task's reward machine's and whose observation carries the
machine's state, so the task is Markov in it and any learner can train on it
(reward_machines' ``RewardMachineEnv`` is the precedent)::

    import stable_baselines3, smc
    model = stable_baselines3.DQN("MlpPolicy", smc.task_env("office", "F coffee & G !decoration"))
    model.learn(20_000)

The observation is one flat ``float32`` ``Box`` (what SB3's ``MlpPolicy``
takes; a ``Dict`` would need ``MultiInputPolicy``), in three blocks
(:class:`TaskObservation`):

1. the env's observation flattened by :func:`gymnasium.spaces.flatten`
   (a ``Discrete`` cell is a one-hot, a ``Box`` its values);
2. a one-hot of the reward-machine state;
3. the labels of the state just entered, one 0/1 per env proposition.

The labels are what a skill machine needs to track its constraints
(:class:`smc.runtime.policy.SkillMachinePolicy` reads them back). Where the
labels follow from the env's observation they tell a learner nothing block 1
does not; where a labeller reads the step's reward or info, they carry the
event that moved the machine.

Per step the machine reads ``info["labels"]`` exactly as the executor does
(:mod:`smc.runtime.execute`): ``u', r = step(u, l')``; the reward is ``r``
(the env's own reward is kept as ``info["env_reward"]``); the episode
terminates on a terminal ``u'`` or when the env terminates, and truncates
when the env does. ``info["machine_state"]`` is ``u'``.

With ``counterfactual=True``, ``info["counterfactual"]`` lists the step as
it would have been in every non-terminal machine state, the one the agent is
in included (CRM, Toro Icarte et al. 2022): ``(obs, action, reward,
next_obs, terminated)`` tuples of this env's observations, ready to add to an
off-policy learner's replay buffer, since the env's transition does not
depend on the machine state.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium.spaces import flatdim, flatten, flatten_space, unflatten

from smc.documents import syntax_of
from smc.envs.model import propositions_of
from smc.envs.registry import TASK_ENV_ID, make_env, short_name_of
from smc.errors import InputError
from smc.logic.taskfile import Task
from smc.machines.reward import RewardMachine
from smc.pipeline import (
    CompileInput,
    build_reward_machine,
    env_alphabet,
    read_compile_input,
    task_input,
    text_compile_input,
)
from smc.skills.task_primitive import labels_of_info

__all__ = ["TASK_ENV_ID", "Counterfactual", "TaskEnv", "TaskObservation", "task_env", "task_input_of"]

#: One counterfactual experience: ``(obs, action, reward, next_obs, terminated)``.
Counterfactual = tuple[np.ndarray, Any, float, np.ndarray, bool]


@dataclass(frozen=True)
class TaskObservation:
    """The layout of a task env's observation: env observation, machine-state one-hot, labels.

    The one definition both the env (:meth:`encode`) and the skill-machine
    policy (:meth:`decode`) use.

    Attributes:
        env_space: the labelled env's observation space.
        machine_states: how many reward-machine states the one-hot has.
        propositions: the env's propositions, in the order of the label block.
    """

    env_space: gymnasium.Space
    machine_states: int
    propositions: tuple[str, ...]

    @property
    def env_size(self) -> int:
        """The length of the first block, the flattened env observation."""
        return int(flatdim(self.env_space))

    @property
    def space(self) -> gymnasium.spaces.Box:
        """The task env's observation space: a flat ``float32`` Box.

        Raises:
            InputError: the env's observations have no fixed width (a ``Graph`` or ``Sequence`` space).
        """
        env_box = flatten_space(self.env_space)
        if not isinstance(env_box, gymnasium.spaces.Box):  # Graph and Sequence spaces have no fixed width
            raise InputError(f"the env's observation space {self.env_space} cannot be flattened into a vector")
        extra = self.machine_states + len(self.propositions)
        low = np.concatenate([np.asarray(env_box.low, dtype=np.float32).ravel(), np.zeros(extra, np.float32)])
        high = np.concatenate([np.asarray(env_box.high, dtype=np.float32).ravel(), np.ones(extra, np.float32)])
        return gymnasium.spaces.Box(low, high, dtype=np.float32)

    def encode(self, observation: Any, machine_state: int, labels: frozenset[str]) -> np.ndarray:
        """The task env's observation of env observation ``observation`` in machine state ``machine_state``."""
        one_hot = np.zeros(self.machine_states, np.float32)
        one_hot[machine_state] = 1.0
        shown = np.array([name in labels for name in self.propositions], np.float32)
        return np.concatenate([np.asarray(flatten(self.env_space, observation), np.float32).ravel(), one_hot, shown])

    def decode(self, batch: np.ndarray) -> tuple[list[Any], np.ndarray, list[frozenset[str]]]:
        """A batch ``(N, D)`` of task-env observations as env observations, machine states ``(N,)`` and labels.

        Raises:
            InputError: the observations are not ``D`` wide.
        """
        rows = np.asarray(batch, dtype=np.float32)
        width = self.env_size + self.machine_states + len(self.propositions)
        if rows.ndim != 2 or rows.shape[1] != width:
            raise InputError(f"expected task-env observations of width {width}, got an array of shape {rows.shape}")
        env_part, rest = rows[:, : self.env_size], rows[:, self.env_size :]
        states = rest[:, : self.machine_states].argmax(axis=1)
        shown = rest[:, self.machine_states :] > 0.5
        observations = [unflatten(self.env_space, row) for row in env_part]
        if isinstance(self.env_space, gymnasium.spaces.Discrete):
            observations = [int(o) for o in observations]
        labels = [frozenset(p for p, on in zip(self.propositions, row) if on) for row in shown]
        return observations, states, labels


class TaskEnv(gymnasium.Env):
    """A labelled env whose reward is a reward machine's and whose observation carries its state.

    Description:
        The module docstring says what each step does; :func:`task_env`
        builds one from names.

    Observation:
        A ``float32`` ``Box``: the flattened env observation, a one-hot of
        the machine state, the labels entered (:class:`TaskObservation`).

    Action Space:
        The labelled env's.

    Rewards:
        The reward machine's (1 on achieving the task, 0 otherwise; repeat
        mode pays 1 each time).

    Termination:
        A terminal machine state (success or failure), or the env's own
        termination; truncation is the env's (its time limit).

    Args:
        env: a labelled env (``info["labels"]`` from reset and step).
        reward_machine: the task's machine; its propositions must be the env's.
        task: what it was compiled from, kept so a skill-machine policy
            can plan the same task for its bundle (default: the machine itself).
        env_name: the env's name as given, for messages and the shipped bundle.
        counterfactual: add ``info["counterfactual"]`` to every step.

    Raises:
        InputError: the machine reads a proposition the env lacks.
    """

    def __init__(
        self,
        env: gymnasium.Env,
        reward_machine: RewardMachine,
        *,
        task: CompileInput | None = None,
        env_name: str | None = None,
        counterfactual: bool = False,
    ) -> None:
        env_alphabet(env, reward_machine.propositions, name=env_name)  # every proposition it reads is the env's
        known = propositions_of(env) or ()
        self.env = env
        self.reward_machine = reward_machine
        self.task = task if task is not None else CompileInput(reward_machine)
        self.env_name = env_name or (env.spec.id if env.spec is not None else type(env.unwrapped).__name__)
        self.counterfactual = counterfactual
        self.layout = TaskObservation(env.observation_space, reward_machine.states, tuple(known))
        self.observation_space = self.layout.space
        self.action_space = env.action_space
        self.metadata = env.metadata
        self.render_mode = env.render_mode
        self.machine_state = reward_machine.initial
        self._observation: Any = None
        self._labels: frozenset[str] = frozenset()

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset the env (``seed`` and ``options`` are its) and the machine to its initial state."""
        super().reset(seed=seed)
        observation, info = self.env.reset(seed=seed, options=options)
        self._observation, self._labels = observation, labels_of_info(info, "reset()")
        self.machine_state = self.reward_machine.initial
        return self.layout.encode(observation, self.machine_state, self._labels), {**info, "machine_state": self.machine_state}

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """One env step, the machine stepped on the labels it shows (the module docstring)."""
        before, before_labels, state = self._observation, self._labels, self.machine_state
        observation, env_reward, env_terminated, truncated, info = self.env.step(action)
        labels = labels_of_info(info, "step()")
        machine = self.reward_machine
        next_state, reward = machine.step(state, labels)
        encoded = self.layout.encode(observation, next_state, labels)
        info = {**info, "env_reward": env_reward, "machine_state": next_state}
        if self.counterfactual:
            experiences: list[Counterfactual] = []
            for u in range(machine.states):
                if u in machine.terminal_states:
                    continue
                u_next, u_reward = (next_state, reward) if u == state else machine.step(u, labels)
                experiences.append((
                    self.layout.encode(before, u, before_labels), action, float(u_reward),
                    encoded if u == state else self.layout.encode(observation, u_next, labels),
                    bool(env_terminated or u_next in machine.terminal_states),
                ))
            info["counterfactual"] = experiences
        self._observation, self._labels, self.machine_state = observation, labels, next_state
        terminated = bool(env_terminated or next_state in machine.terminal_states)
        return encoded, float(reward), terminated, bool(truncated), info

    def render(self) -> Any:
        """The env's render."""
        return self.env.render()

    def close(self) -> None:
        """Close the env."""
        self.env.close()


def task_input_of(task: str | Path | Task | CompileInput) -> CompileInput:
    """A task given as LTL text, a file (``.ltl``, a machine file) or already read, as a compile input.

    A string is a file when it names one or ends in a suffix smc reads
    (``.ltl``, ``.txt``, ``.json``, ``.yaml``), else a formula: a name with a
    dot cannot be a proposition, so no formula is taken for a file.
    """
    if isinstance(task, CompileInput):
        return task
    if isinstance(task, Task):
        return task_input(task)
    if isinstance(task, Path) or syntax_of(task) is not None or Path(task).is_file():
        return read_compile_input(task)
    return text_compile_input(task)


def task_env(
    env: str | gymnasium.Env,
    task: str | Path | Task | CompileInput,
    *,
    counterfactual: bool = False,
    repeat: bool = False,
    **env_kwargs: Any,
) -> TaskEnv:
    """The Gymnasium env of ``task`` in ``env``: reward from its reward machine, machine state observed.

    Args:
        env: an env name as ``--env`` takes it (``office``, a Gymnasium id,
            ``module:Id``) or a labelled env.
        task: LTL text (``"F coffee & G !decoration"``), a task file, or a
            reward- or skill-machine file.
        counterfactual: add CRM's counterfactual experiences to each step's
            info (:class:`TaskEnv`).
        repeat: the task starts over each time it is achieved (repeat mode).
        **env_kwargs: passed to :func:`smc.envs.make_env` with a name.

    The warnings of compiling the task (one achieved by any first step,
    say) are the env's ``task.warnings``.

    Raises:
        InputError: an unknown env, a task that does not parse, names a
            proposition the env lacks or can never be achieved, or
            ``env_kwargs`` with an env object.

    Example:
        >>> env = task_env("office", "F coffee & G !decoration")
        >>> obs, info = env.reset(seed=0)
        >>> obs.shape, info["machine_state"]
        ((119,), 0)
    """
    if isinstance(env, str):
        name: str | None = short_name_of(env) or env
        labelled = make_env(env, **env_kwargs)
    elif env_kwargs:
        raise InputError(f"env options ({', '.join(env_kwargs)}) apply to an env given by name, not to an env object")
    else:
        name, labelled = None, env
    given = task_input_of(task)
    machine, given = build_reward_machine(given, repeat=repeat)  # a task never achieved has nothing to learn
    made = TaskEnv(labelled, machine, task=given, env_name=name, counterfactual=counterfactual)
    if isinstance(env, str) and isinstance(task, (str, Path)):  # named all the way: remade by gymnasium.make
        made.spec = replace(gymnasium.spec(TASK_ENV_ID), kwargs={
            "env": env, "task": str(task), "counterfactual": counterfactual, "repeat": repeat, **env_kwargs,
        })
    return made
