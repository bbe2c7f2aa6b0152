"""Goal-oriented Q-learning of the two world value functions (Algorithm 9), vectorised.

One stream of experience in the task primitive (:class:`~smc.skills.task_primitive.TaskPrimitive`)
trains ``Q_MAX`` and ``Q_MIN`` for every goal at once. Read :meth:`GoalQLearner.run`
top to bottom; the update is :meth:`GoalQLearner._update`.

What the learner does beyond the letter of Algorithm 9, and why each is sound:

1. **All goals, one numpy update.** Every step updates every buffered goal,
   as Algorithm 9 does, but as one array operation over the goal axis (and
   the batch and violated-set axes below), never a Python loop per goal.
2. **The goal buffer is every label set seen, times every violated set.**
   Algorithm 9 adds a goal when the agent terminates there. Terminating in
   ``(s, c)`` always reaches ``(L(s), c)``, so the learner knows a goal as
   soon as it sees its label set, without spending steps terminating. With
   ``goals="states"`` the goals are the states themselves (the thesis'
   Algorithm 6 goal space, with violated sets): every state seen, times every
   violated set, so the global planner can aim at one particular state.
3. **Termination is evaluated, not executed.** The terminate action's
   outcome is fully known from the state's labels (``R`` at its own goal,
   the penalty elsewhere), so its value enters every bootstrap target
   exactly and the behaviour policy never ends an episode to learn it.
   Exploration episodes therefore run for ``episode_length`` steps (or
   until the env ends them) instead of a handful.
4. **Counterfactual violated sets.** The env's transition does not depend on
   ``c``, and ``c'`` follows from ``c`` and the labels, so one observed
   transition updates every ``c`` in ``0 .. 2**|C| - 1`` (like CRM's updates
   over reward-machine states). States such as "standing on a decoration
   with nothing violated yet", which an episode only reaches from its start
   or after a stage change, get learned too.
5. **Experience replay.** Every step also replays ``replay`` past
   transitions from a ring buffer (uniformly, so stochastic envs keep their
   transition frequencies), in the same batched update.
6. **Goal-directed exploration.** The behaviour policy is epsilon-greedy on
   ``Q_MAX`` for one buffered goal and switches to a fresh random goal when
   it reaches it, so it crosses the env instead of dithering.

Randomness comes from one seeded ``numpy`` generator (which also seeds each
``env.reset``), so the same seed gives the same bundle bytes; the learner's
whole state can be saved at an episode boundary and resumed bit-identically.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from smc.discount import DEFAULT_GAMMA, check_gamma
from smc.errors import FormatError, InputError
from smc.limits import MAX_REPLAY, check_range, check_table_size
from smc.skills.goals import PENALTY, R_MAX, R_MIN
from smc.skills.primitives import GOAL_KINDS, Primitives
from smc.skills.protocol import EnvFingerprint, fingerprint_of
from smc.skills.task_primitive import TaskPrimitive

__all__ = ["GoalQLearner", "QLearningConfig"]

#: The arrays of :meth:`GoalQLearner.state` (``learner.npz``).
_STATE_ARRAYS = (
    "scalars", "q_max", "q_min", "label_id", "terminal",
    "replay_states", "replay_actions", "replay_next", "replay_terminal",
)


@dataclass(frozen=True)
class QLearningConfig:
    """Hyper-parameters of :class:`GoalQLearner` (defaults: the paper's where it has one)."""

    gamma: float = DEFAULT_GAMMA
    """Discount factor (the paper's 0.9)."""

    epsilon: float = 0.5
    """Probability of a uniformly random env action while exploring (the paper's 0.5)."""

    learning_rate: float = 1.0
    """Step size of each update. 1.0 (the default) makes every update an exact
    Bellman backup, the fastest choice for deterministic envs such as the office
    and four rooms, where it converges to the exact values; use 0.1-0.3 for
    stochastic envs (slippery FrozenLake), where targets must be averaged."""

    episode_length: int = 100
    """Exploration steps before the env is reset (it also resets when the env ends an episode)."""

    replay: int = 16
    """Past transitions replayed after every env step (0: plain online Q-learning)."""

    replay_capacity: int = 100_000
    """How many recent transitions the replay buffer keeps."""

    def __post_init__(self) -> None:
        check_gamma(self.gamma)
        if not 0.0 <= self.epsilon <= 1.0:
            raise InputError(f"epsilon must be between 0 and 1, got {self.epsilon}")
        if not 0.0 < self.learning_rate <= 1.0:
            raise InputError(f"learning rate must be in (0, 1], got {self.learning_rate}")
        if self.episode_length < 1 or self.replay_capacity < 1:
            raise InputError("episode_length and replay_capacity must be positive")
        check_range("replay", self.replay, 0, MAX_REPLAY)

    def to_json(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


class GoalQLearner:
    """Learns ``Q_MAX`` and ``Q_MIN`` over ``(s, c, goal, action)`` from env experience.

    Args:
        env: a labelled env with ``Discrete`` observation and action spaces.
        constraints: the constraint propositions ``C``.
        config: hyper-parameters.
        seed: seeds the learner's generator (and through it every ``env.reset``).
        goals: ``"labels"`` (a goal per label set seen) or ``"states"`` (a
            goal per state seen), each with every violated set.

    Example:
        >>> from smc.envs import make_env
        >>> learner = GoalQLearner(make_env("office"), ("decoration",), seed=0)
        >>> learner.run(2000)
        >>> primitives = learner.primitives()
        >>> primitives.q_max.shape[:2], primitives.n_goals
        ((108, 2), 18)
    """

    def __init__(
        self,
        env: gymnasium.Env,
        constraints: Iterable[str] = (),
        config: QLearningConfig | None = None,
        *,
        seed: int = 0,
        fingerprint: EnvFingerprint | None = None,
        goals: str = "labels",
    ) -> None:
        self.config = config or QLearningConfig()
        if goals not in GOAL_KINDS:
            raise InputError(f"goals must be one of {', '.join(GOAL_KINDS)}, got {goals!r}")
        self.goals = goals
        if not isinstance(env.observation_space, spaces.Discrete) or not isinstance(env.action_space, spaces.Discrete):
            raise InputError(
                f"q-learning needs Discrete observation and action spaces, got {env.observation_space} and {env.action_space}"
            )
        self.fingerprint = fingerprint or fingerprint_of(env)
        self.constraints = tuple(constraints)
        unknown = [c for c in self.constraints if c not in self.fingerprint.propositions]
        if unknown:
            raise InputError(
                f"constraint {unknown[0]!r} is not a proposition of the env "
                f"({', '.join(self.fingerprint.propositions)})"
            )
        self.primitive = TaskPrimitive(env, self.constraints)
        self.space = self.primitive.space
        self.seed = int(seed)
        self.rng = np.random.default_rng(self.seed)
        self.n_states = int(env.observation_space.n)
        self.n_actions = int(env.action_space.n)
        self.k = self.space.size
        if goals == "states":
            from smc.skills.exact import check_goal_kind

            check_goal_kind(goals, self.n_states, self.k, self.n_actions)
        # What has been seen: each state's label-set id (-1: never seen) and
        # constraint bits, which states end episodes, and the label sets.
        self.label_id = np.full(self.n_states, -1, dtype=np.int64)
        self.bits = np.zeros(self.n_states, dtype=np.int64)
        self.terminal = np.zeros(self.n_states, dtype=bool)
        self.label_sets: list[frozenset[str]] = []
        self._label_index: dict[frozenset[str], int] = {}
        # Values for env actions only; the terminate column is computed from
        # the labels when needed. Internal goal index: label id * K + c, or
        # state * K + c for state goals (all allocated at once).
        self._capacity = self.n_states if goals == "states" else 4
        check_table_size(self.n_states, self.k, self._capacity * self.k, self.n_actions)
        shape = (self.n_states, self.k, self._capacity * self.k, self.n_actions)
        self.q_max = np.zeros(shape)
        self.q_min = np.zeros(shape)
        capacity = self.config.replay_capacity
        self.replay_states = np.zeros(capacity, dtype=np.int64)
        self.replay_actions = np.zeros(capacity, dtype=np.int64)
        self.replay_next = np.zeros(capacity, dtype=np.int64)
        self.replay_terminal = np.zeros(capacity, dtype=bool)
        self.replay_size = 0
        self.replay_position = 0
        self.steps = 0
        self.episodes = 0
        self._violated_axis = np.arange(self.k)

    # -- bookkeeping ----------------------------------------------------------

    @property
    def n_goals(self) -> int:
        """Width of the goal axis: label sets seen times violated sets, or every state's goals."""
        return self.n_states * self.k if self.goals == "states" else len(self.label_sets) * self.k

    def _own_goal(self, states: np.ndarray, violated: np.ndarray) -> np.ndarray:
        """The internal index of the goal reached by terminating in ``(states, violated)``."""
        owner = states if self.goals == "states" else self.label_id[states]
        return owner * self.k + violated

    def _sample_goal(self) -> int:
        """A goal to head for: any buffered goal, or for state goals the goal of any state seen."""
        if self.goals == "labels":
            return int(self.rng.integers(self.n_goals))
        seen = np.flatnonzero(self.label_id >= 0)
        return int(seen[self.rng.integers(seen.size)] * self.k + self.rng.integers(self.k))

    def _observe(self, state: int, labels: frozenset[str]) -> None:
        if not 0 <= state < self.n_states:
            raise InputError(f"the env returned observation {state!r}, outside Discrete({self.n_states})")
        if self.label_id[state] >= 0:
            if self.label_sets[self.label_id[state]] != labels:
                raise InputError(
                    f"state {state} was labelled {sorted(self.label_sets[self.label_id[state]])} before and "
                    f"{sorted(labels)} now: tabular learning needs labels that depend on the observation only"
                )
            return
        unknown = labels - frozenset(self.fingerprint.propositions)
        if unknown:
            raise InputError(f"the env reported label {min(unknown)!r}, not one of its propositions")
        index = self._label_index.get(labels)
        if index is None:
            index = len(self.label_sets)
            if self.goals == "labels" and index == self._capacity:
                self._grow()
            self.label_sets.append(labels)
            self._label_index[labels] = index
            if self.goals == "labels":
                self._refresh_terminal_rows()
        self.label_id[state] = index
        self.bits[state] = self.space.bits(labels)

    def _grow(self) -> None:
        check_table_size(self.n_states, self.k, 2 * self._capacity * self.k, self.n_actions)
        self._capacity *= 2
        pad = self._capacity * self.k - self.q_max.shape[2]
        widths = ((0, 0), (0, 0), (0, pad), (0, 0))
        self.q_max = np.pad(self.q_max, widths)
        self.q_min = np.pad(self.q_min, widths)

    def _terminate_values(self, states: np.ndarray, violated: np.ndarray, reward: float) -> np.ndarray:
        """Terminating in ``(states, violated)`` (same shape): ``reward`` at its own goal, else the penalty."""
        own = self._own_goal(states, violated)
        goal_axis = np.arange(self.n_goals)
        return np.where(goal_axis == own[..., None], reward, PENALTY)

    def _refresh_terminal_rows(self) -> None:
        """In a state where the env ended the episode, every action terminates there."""
        states = np.flatnonzero(self.terminal)
        if states.size == 0:
            return
        g = self.n_goals
        grid_states = np.repeat(states, self.k)
        grid_violated = np.tile(self._violated_axis, states.size)
        for table, reward in ((self.q_max, R_MAX), (self.q_min, R_MIN)):
            values = self._terminate_values(grid_states, grid_violated, reward)
            table[grid_states, grid_violated, :g, :] = values[..., None]

    # -- learning -------------------------------------------------------------

    def _update(self, states: np.ndarray, actions: np.ndarray, next_states: np.ndarray, terminal: np.ndarray) -> None:
        """One Q-learning backup for a batch of transitions, every violated set and every goal."""
        g = self.n_goals
        alpha, gamma = self.config.learning_rate, self.config.gamma
        violated = self._violated_axis[None, :]  # (1, K)
        next_violated = self.space.step(violated, self.bits[states][:, None], self.bits[next_states][:, None])  # (B, K)
        next_rows = np.broadcast_to(next_states[:, None], next_violated.shape)
        rows, cols, acts = states[:, None], violated, actions[:, None]
        for table, reward in ((self.q_max, R_MAX), (self.q_min, R_MIN)):
            ends = self._terminate_values(next_rows, next_violated, reward)  # (B, K, G)
            best_next = table[next_rows, next_violated, :g, :].max(axis=-1)
            target = np.where(terminal[:, None, None], ends, gamma * np.maximum(best_next, ends))
            current = table[rows, cols, :g, acts]  # (B, K, G)
            table[rows, cols, :g, acts] = current + alpha * (target - current)

    def _act(self, state: int, violated: int, goal: int) -> int:
        if self.rng.random() < self.config.epsilon:
            return int(self.rng.integers(self.n_actions))
        values = self.q_max[state, violated, goal]
        best = np.flatnonzero(values == values.max())
        return int(best[0] if best.size == 1 else best[self.rng.integers(best.size)])

    def _remember(self, state: int, action: int, next_state: int, terminal: bool) -> None:
        i = self.replay_position
        self.replay_states[i], self.replay_actions[i] = state, action
        self.replay_next[i], self.replay_terminal[i] = next_state, terminal
        self.replay_position = (i + 1) % self.config.replay_capacity
        self.replay_size = min(self.replay_size + 1, self.config.replay_capacity)

    def run(
        self,
        steps: int,
        *,
        on_episode: Callable[[GoalQLearner], bool | None] | None = None,
        should_stop: Callable[[], bool] | None = None,
    ) -> None:
        """Explore until ``self.steps`` reaches ``steps`` (a total, not an increment).

        Args:
            steps: the total number of env steps to have learned from.
            on_episode: called after every episode (the only points where a
                saved state resumes bit-identically); returning True stops.
            should_stop: polled every step (Ctrl-C handling); True stops at
                once, mid-episode.
        """
        replay = self.config.replay
        primitive = self.primitive
        while self.steps < steps:
            (state, violated), info = primitive.reset(seed=int(self.rng.integers(2**31)))
            self._observe(int(state), info["labels"])
            goal = self._sample_goal()
            self.episodes += 1
            for _ in range(self.config.episode_length):
                if self.steps >= steps or (should_stop is not None and should_stop()):
                    return
                action = self._act(state, violated, goal)
                (next_state, next_violated), _, terminated, truncated, info = primitive.step(action)
                next_state = int(next_state)
                self._observe(next_state, info["labels"])
                if terminated and not self.terminal[next_state]:
                    self.terminal[next_state] = True
                    self._refresh_terminal_rows()
                self._remember(state, action, next_state, bool(terminated))
                if replay:
                    # The new transition goes last, so its backup wins over a
                    # replayed duplicate of itself.
                    newest = (self.replay_position - 1) % self.config.replay_capacity
                    indices = np.append(self.rng.integers(self.replay_size, size=replay), newest)
                    self._update(
                        self.replay_states[indices], self.replay_actions[indices],
                        self.replay_next[indices], self.replay_terminal[indices],
                    )
                else:
                    self._update(
                        np.array([state]), np.array([action]), np.array([next_state]), np.array([bool(terminated)])
                    )
                self.steps += 1
                if self._own_goal(np.asarray(next_state), np.asarray(next_violated)) == goal:
                    goal = self._sample_goal()
                if terminated or truncated:
                    break
                state, violated = next_state, next_violated
            if on_episode is not None and on_episode(self):
                return

    # -- results --------------------------------------------------------------

    def primitives(self, *, steps_requested: int | None = None, partial: bool = False) -> Primitives:
        """The values learned so far, in the bundle layout and goal order.

        States never visited have unknown labels: their terminate column is
        the penalty for every goal (terminating there is not known to reach
        anything) and their env-action values are whatever backups reached
        them (zero if none). With state goals, only the states seen are goals.
        """
        g = self.n_goals
        seen = self.label_id >= 0
        if self.goals == "states":
            visited = np.flatnonzero(seen)
            goals = self.space.state_goals_of((int(s), self.label_sets[self.label_id[s]]) for s in visited)
            order = (visited[:, None] * self.k + self._violated_axis).ravel().tolist()
        else:
            internal = [self.space.goal(labels, c) for labels in self.label_sets for c in range(self.k)]
            order = sorted(range(g), key=lambda i: internal[i].sort_key())
            goals = tuple(internal[i] for i in order)
        states = np.repeat(np.arange(self.n_states), self.k)
        violated = np.tile(self._violated_axis, self.n_states)
        arrays = []
        for table, reward in ((self.q_max, R_MAX), (self.q_min, R_MIN)):
            terminate = np.full((self.n_states * self.k, g), PENALTY)
            known = np.repeat(seen, self.k)
            terminate[known] = self._terminate_values(states[known], violated[known], reward)
            by_state = terminate.reshape(self.n_states, self.k, g)
            full = np.concatenate([table[:, :, :g, :], by_state[..., None]], axis=-1)
            arrays.append(full[:, :, order, :])
        return Primitives(
            q_max=arrays[0],
            q_min=arrays[1],
            goals=goals,
            constraints=self.constraints,
            gamma=self.config.gamma,
            env=self.fingerprint,
            method="q-learning",
            steps=self.steps,
            steps_requested=steps_requested if steps_requested is not None else self.steps,
            seed=self.seed,
            partial=partial,
            hyperparameters=self.config.to_json(),
        )

    # -- saving and resuming --------------------------------------------------

    def state(self) -> dict[str, np.ndarray]:
        """Everything needed to continue learning, as plain arrays (``learner.npz``)."""
        g = self.n_goals
        scalars = {
            "version": 1,
            "goals": self.goals,
            "config": self.config.to_json(),
            "constraints": list(self.constraints),
            "fingerprint": self.fingerprint.digest,
            "seed": self.seed,
            "steps": self.steps,
            "episodes": self.episodes,
            "replay_size": self.replay_size,
            "replay_position": self.replay_position,
            "label_sets": [sorted(s) for s in self.label_sets],
            "rng": self.rng.bit_generator.state,
        }
        size = self.replay_size
        return {
            "scalars": np.array(json.dumps(scalars, sort_keys=True)),
            "q_max": self.q_max[:, :, :g, :],
            "q_min": self.q_min[:, :, :g, :],
            "label_id": self.label_id,
            "terminal": self.terminal,
            "replay_states": self.replay_states[:size],
            "replay_actions": self.replay_actions[:size],
            "replay_next": self.replay_next[:size],
            "replay_terminal": self.replay_terminal[:size],
        }

    @classmethod
    def restore(cls, env: gymnasium.Env, state: dict[str, np.ndarray], *, where: str = "learner.npz") -> GoalQLearner:
        """A learner continuing from :meth:`state` (checked against ``env``).

        Everything is validated before use (names, shapes, index ranges, the
        generator state), so a modified ``learner.npz`` is refused with a
        :class:`FormatError` instead of failing later or being half-used.
        """
        missing = [name for name in _STATE_ARRAYS if name not in state]
        if missing:
            raise FormatError(f"learner state lacks the array {missing[0]!r}", file=where)
        try:
            scalars = json.loads(str(state["scalars"][()]))
            config = QLearningConfig(**scalars["config"])
            learner = cls(env, scalars["constraints"], config, seed=scalars["seed"], goals=scalars.get("goals", "labels"))
            version, fingerprint = scalars.get("version"), scalars["fingerprint"]
            label_sets = [frozenset(s) for s in scalars["label_sets"]]
            if any(not isinstance(name, str) for s in scalars["label_sets"] for name in s):
                raise ValueError("label sets must hold names")
            size, position = int(scalars["replay_size"]), int(scalars["replay_position"])
            steps, episodes = int(scalars["steps"]), int(scalars["episodes"])
            learner.rng.bit_generator.state = scalars["rng"]
        except (KeyError, TypeError, ValueError, AttributeError, InputError) as error:
            raise FormatError(f"learner state is malformed: {error}", file=where) from None
        if version != 1:
            raise FormatError("learner state has an unknown version", file=where)
        if fingerprint != learner.fingerprint.digest:
            raise FormatError("learner state belongs to another env", file=where)
        known = frozenset(learner.fingerprint.propositions)
        if len(set(label_sets)) != len(label_sets) or any(not labels <= known for labels in label_sets):
            raise FormatError("learner state label sets are repeated or name unknown propositions", file=where)
        g = learner.n_states * learner.k if learner.goals == "states" else len(label_sets) * learner.k
        expected = (learner.n_states, learner.k, g, learner.n_actions)
        if state["q_max"].shape != expected or state["q_min"].shape != expected or state["label_id"].shape != (learner.n_states,):
            raise FormatError(f"learner state arrays do not have shape {expected}", file=where)
        if state["terminal"].shape != (learner.n_states,):
            raise FormatError(f"learner state 'terminal' does not have shape ({learner.n_states},)", file=where)
        label_id = state["label_id"]
        if label_id.dtype.kind not in "iu" or label_id.size and not (-1 <= label_id.min() and label_id.max() < len(label_sets)):
            raise FormatError("learner state 'label_id' names label sets it does not have", file=where)
        replay = [state[name] for name in ("replay_states", "replay_actions", "replay_next", "replay_terminal")]
        if not (0 <= size <= config.replay_capacity and 0 <= position < config.replay_capacity) or any(
            array.shape != (size,) for array in replay
        ):
            raise FormatError("learner state replay buffer is inconsistent", file=where)
        for array, bound in ((replay[0], learner.n_states), (replay[1], learner.n_actions), (replay[2], learner.n_states)):
            if array.dtype.kind not in "iu" or size and not (0 <= array.min() and array.max() < bound):
                raise FormatError("learner state replay buffer holds states or actions out of range", file=where)
        if steps < 0 or episodes < 0:
            raise FormatError("learner state has negative step or episode counts", file=where)
        while learner.goals == "labels" and learner._capacity < len(label_sets):
            learner._capacity *= 2
        shape = (learner.n_states, learner.k, learner._capacity * learner.k, learner.n_actions)
        learner.q_max, learner.q_min = np.zeros(shape), np.zeros(shape)
        learner.q_max[:, :, :g, :] = state["q_max"]
        learner.q_min[:, :, :g, :] = state["q_min"]
        learner.label_sets = label_sets
        learner._label_index = {labels: i for i, labels in enumerate(label_sets)}
        learner.label_id = label_id.astype(np.int64)
        learner.terminal = state["terminal"].astype(bool)
        for i in np.flatnonzero(learner.label_id >= 0):
            learner.bits[i] = learner.space.bits(label_sets[learner.label_id[i]])
        learner.replay_states[:size] = replay[0]
        learner.replay_actions[:size] = replay[1]
        learner.replay_next[:size] = replay[2]
        learner.replay_terminal[:size] = replay[3]
        learner.replay_size, learner.replay_position = size, position
        learner.steps, learner.episodes = steps, episodes
        return learner
