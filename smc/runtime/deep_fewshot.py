"""Few-shot learning with a skill machine over network primitives: the deep analogue of Algorithm 11.

Where the primitives are networks, or the env has no tabular model, the
task's ``Q_T(s, u, a)`` cannot be a table: here it is a DQN with one output
head per machine state, on the torso the primitives' own networks would use
for the observation space (:func:`~smc.skills.networks.choose_network`). The
behaviour policy is epsilon-greedy on ``max(gamma * Q_T, (1 - gamma) *
delta_Q(u))``, as in the tabular QL-SM (:mod:`smc.runtime.fewshot`):
``delta_Q(u)`` is the composed skill of the machine state at the
observation and violated set, composed by the executor's own policy
(:class:`~smc.runtime.execute.ZeroShotPolicy`) with the violated set
tracked by :meth:`~smc.skills.goals.ConstraintSpace.advance`. So learning
starts from the zero-shot behaviour and hands over to ``Q_T`` as it grows;
the targets are plain DQN ones on ``Q_T`` (a target network, Huber loss),
so it still learns the task's own optimum. Without the skill machine it is
a DQN on the product of env and machine, the paper's comparator.

``Q_T`` starts at 0 (its output layer zeroed), as the table does, so the
first point of the curve is the zero-shot skill machine. Evaluations run the
greedy policy for ``eval_episodes`` episodes whose resets are seeded the same
way every time (:meth:`DeepFewShotConfig.evaluation_seeds`), so the points of
a curve compare like with like; the env's learning episode starts afresh
after each. Needs PyTorch (``smc[deep]``); the module itself imports without it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np

from smc.errors import InputError
from smc.runtime.execute import SkillMachineLike, ZeroShotPolicy
from smc.runtime.fewshot import FewShotResult, LearningCurve
from smc.skills.goals import ConstraintSpace
from smc.skills.networks import NetworkSpec, build_network, choose_network, encode_observations
from smc.skills.protocol import SkillPrimitives
from smc.skills.task_primitive import labels_of_info
from smc.skills.torch_support import require_torch, resolve_device

__all__ = ["DeepFewShotConfig", "learn_few_shot_deep"]


@dataclass(frozen=True)
class DeepFewShotConfig:
    """Hyper-parameters of few-shot deep Q-learning (DQN defaults where the paper says nothing)."""

    steps: int = 100_000
    """Environment steps of learning."""
    eval_every: int = 1_000
    """Evaluate the greedy policy every this many steps (and before learning, and after the last step)."""
    eval_episodes: int = 10
    """Episodes per evaluation, seeded alike every time."""
    max_episode_steps: int = 1_000
    """Learning episodes are cut after this many steps (the env's own time limit may cut them sooner)."""
    eval_max_steps: int = 200
    """Evaluation episodes are cut after this many steps."""
    epsilon_start: float | None = None
    """Exploration at the start; ``None``: the tabular QL-SM's 0.5 with the skill machine, 1 without."""
    epsilon_end: float = 0.1
    """Exploration after ``explore_fraction`` of the steps (linear in between)."""
    explore_fraction: float = 0.5
    learning_rate: float = 5e-4
    """Adam's step size."""
    batch: int = 64
    replay: int = 50_000
    """Transitions the replay buffer keeps."""
    train_every: int = 4
    """One update every this many steps..."""
    learning_starts: int = 1_000
    """...once this many transitions are stored."""
    target_update_every: int = 200
    """Copy the online network to the target network every this many updates."""
    use_skill_machine: bool = True
    """QL-SM when true; a plain DQN on the product (the baseline) when false."""
    seed: int = 0
    """Seed of the learner's draws, its initial weights and its evaluation episodes."""
    threads: int = 1
    """PyTorch's CPU threads: one, as the goal learner's (a second made small updates slower on a shared machine)."""

    def __post_init__(self) -> None:
        counts = ("steps", "eval_every", "eval_episodes", "max_episode_steps", "eval_max_steps", "batch", "replay",
                  "train_every", "target_update_every", "threads")
        for name in counts:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise InputError(f"{name.replace('_', ' ')} must be a positive integer, got {value!r}")
        if self.learning_starts < 0:
            raise InputError(f"learning starts must be at least 0, got {self.learning_starts}")
        for name in ("epsilon_start", "epsilon_end", "explore_fraction"):
            value = getattr(self, name)
            if value is not None and not 0.0 <= value <= 1.0:
                raise InputError(f"{name.replace('_', ' ')} must be within [0, 1], got {value!r}")
        if not self.learning_rate > 0:
            raise InputError(f"learning rate must be positive, got {self.learning_rate!r}")

    @property
    def evaluation(self) -> str:
        """What a curve point is measured over, for people."""
        return f"{self.eval_episodes} seeded episodes"

    def evaluation_seeds(self) -> list[int]:
        """The reset seeds of an evaluation's episodes: the same at every curve point."""
        return [int(s) for s in np.random.default_rng([self.seed, 1]).integers(2**31, size=self.eval_episodes)]

    def epsilon(self, step: int) -> float:
        """The exploration rate at learning step ``step`` (1-based)."""
        start = self.epsilon_start if self.epsilon_start is not None else (0.5 if self.use_skill_machine else 1.0)
        ramp = max(1.0, self.explore_fraction * self.steps)
        return start + (self.epsilon_end - start) * min(1.0, step / ramp)


class _Replay:
    """A ring buffer of product transitions ``(o, u, a, r, o', u', done)``, observations stored raw."""

    def __init__(self, capacity: int, observation: np.ndarray) -> None:
        self.capacity, self.size, self.position = capacity, 0, 0
        self.observations = np.zeros((capacity, *observation.shape), dtype=observation.dtype)
        self.next_observations = np.zeros_like(self.observations)
        self.states, self.actions, self.next_states = (np.zeros(capacity, dtype=np.int64) for _ in range(3))
        self.rewards = np.zeros(capacity, dtype=np.float32)
        self.done = np.zeros(capacity, dtype=bool)

    def add(self, observation: Any, u: int, action: int, reward: float, next_observation: Any, u2: int,
            done: bool) -> None:
        i = self.position
        self.observations[i], self.next_observations[i] = observation, next_observation
        self.states[i], self.actions[i], self.next_states[i] = u, action, u2
        self.rewards[i], self.done[i] = reward, done
        self.position, self.size = (i + 1) % self.capacity, min(self.size + 1, self.capacity)


class _TaskQ:
    """``Q_T``: the online and target networks, their optimiser, and the greedy choice on top of the skills."""

    def __init__(self, spec: NetworkSpec, sm: SkillMachineLike, policy: ZeroShotPolicy | None,
                 config: DeepFewShotConfig, device: Any, torch: Any) -> None:
        self.spec, self.sm, self.policy, self.config, self.device, self.torch = spec, sm, policy, config, device, torch
        self.online = build_network(spec, torch).to(device)
        # The output layer starts at zero: Q_T = 0, as the tabular Q_T starts, so the
        # first evaluation is the skill machine's zero-shot behaviour.
        torch.nn.init.zeros_(self.online.head[-1].weight)
        torch.nn.init.zeros_(self.online.head[-1].bias)
        self.target = build_network(spec, torch).to(device)
        self.target.load_state_dict(self.online.state_dict())
        self.optimizer = torch.optim.Adam(self.online.parameters(), lr=config.learning_rate)
        self.none = torch.zeros(1, 0, device=device)  # Q_T reads no violated bits
        self.updates = 0
        self.loss = float("nan")

    def values(self, observation: Any, u: int, violated: int) -> np.ndarray:
        """What the greedy choice maximises: ``max(gamma * Q_T, (1 - gamma) * delta_Q(u))``, or ``Q_T`` alone."""
        with self.torch.no_grad():
            x = encode_observations(self.spec, np.asarray(observation)[None], self.torch, self.device)
            q = self.online(x, self.none)[0, u].cpu().numpy().astype(np.float64)
        if self.policy is None:
            return q
        gamma = float(self.sm.gamma)
        return np.maximum(gamma * q, (1.0 - gamma) * self.policy.values(u, observation, violated))

    def update(self, replay: _Replay, rng: np.random.Generator) -> None:
        torch, spec, device = self.torch, self.spec, self.device
        index = rng.integers(replay.size, size=self.config.batch)
        x = encode_observations(spec, replay.observations[index], torch, device)
        x2 = encode_observations(spec, replay.next_observations[index], torch, device)
        rows = torch.arange(len(index), device=device)
        none = self.none.expand(len(index), 0)
        with torch.no_grad():
            after = self.target(x2, none)[rows, torch.as_tensor(replay.next_states[index], device=device)]
            alive = torch.as_tensor(~replay.done[index], device=device).float()
            y = torch.as_tensor(replay.rewards[index], device=device) + self.sm.gamma * after.max(dim=1).values * alive
        q = self.online(x, none)[rows, torch.as_tensor(replay.states[index], device=device),
                                 torch.as_tensor(replay.actions[index], device=device)]
        loss = torch.nn.functional.smooth_l1_loss(q, y)
        self.optimizer.zero_grad()
        loss.backward()
        self.optimizer.step()
        self.loss = float(loss.detach())
        self.updates += 1
        if self.updates % self.config.target_update_every == 0:
            self.target.load_state_dict(self.online.state_dict())


def learn_few_shot_deep(
    sm: SkillMachineLike,
    primitives: SkillPrimitives,
    env: gymnasium.Env,
    config: DeepFewShotConfig = DeepFewShotConfig(),
    *,
    device: str = "cpu",
    on_progress: Callable[[int], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> FewShotResult:
    """Learn a DQN ``Q_T`` for the task of ``sm`` in ``env`` (see the module docstring) and record a learning curve.

    Args:
        sm: the task's skill machine (its ``gamma`` is the task discount).
        primitives: the env's primitives, any kind: their constraints, and
            with ``use_skill_machine`` their composed skills.
        env: the env to learn in (reset and stepped here).
        config: hyper-parameters.
        device: ``cpu``, ``cuda`` or ``auto``.
        on_progress: called with the number of steps done after each evaluation.
        should_stop: polled every 256 steps (Ctrl-C); True ends learning, and
            the curve ends with an evaluation of what was learned.

    Raises:
        InputError: no PyTorch, an unknown or missing device, primitives for
            another number of actions, an observation no network reads.
    """
    torch = require_torch("few-shot learning over network primitives")
    chosen = resolve_device(device)
    if not isinstance(env.action_space, gymnasium.spaces.Discrete):
        raise InputError(f"few-shot deep q-learning needs a Discrete action space, got {env.action_space}")
    n_actions = int(env.action_space.n)
    if primitives.n_actions != n_actions:
        raise InputError(f"bundle is for {primitives.n_actions} actions, the env has {n_actions}")
    torch.manual_seed(config.seed)
    if chosen.type == "cpu":
        torch.set_num_threads(config.threads)
    rng = np.random.default_rng(config.seed)
    eval_seeds = config.evaluation_seeds()
    spec = choose_network(env.observation_space, constraints=0, goals=sm.states, actions=n_actions)
    policy = ZeroShotPolicy(sm, primitives) if config.use_skill_machine else None
    task = _TaskQ(spec, sm, policy, config, chosen, torch)
    space = ConstraintSpace(tuple(primitives.constraints))
    terminal, accepting = sm.terminal_states, sm.accepting_states

    def greedy(observation: Any, u: int, violated: int) -> int:
        return int(task.values(observation, u, violated).argmax())

    def evaluate() -> tuple[float, float]:
        returns, successes = [], 0
        for seed in eval_seeds:
            observation, info = env.reset(seed=seed)
            u, violated, standing = sm.initial, 0, space.bits(labels_of_info(info, "reset()"))
            total, discount = 0.0, 1.0
            for _ in range(config.eval_max_steps):
                if u in terminal:
                    break
                observation, _, terminated, truncated, info = env.step(greedy(observation, u, violated))
                labels = labels_of_info(info, "step()")
                u2, reward = sm.step(u, labels)
                violated, standing = space.advance(violated, standing, space.bits(labels), u, u2, reward)
                total += discount * reward
                discount *= sm.gamma
                u = u2
                if terminated or truncated:
                    break
            returns.append(total)
            successes += u in accepting
        return float(np.mean(returns)), successes / len(eval_seeds)

    mean, rate = evaluate()
    steps, means, rates = [0], [mean], [rate]
    replay: _Replay | None = None
    fresh, t, observation, u, violated, standing = True, 0, None, sm.initial, 0, 0
    done_steps = 0
    for step in range(1, config.steps + 1):
        if should_stop is not None and step % 256 == 0 and should_stop():
            break
        if fresh:
            observation, info = env.reset(seed=int(rng.integers(2**31)))
            u, violated, standing, t = sm.initial, 0, space.bits(labels_of_info(info, "reset()")), 0
            fresh = False
        if rng.random() < config.epsilon(step):
            action = int(rng.integers(n_actions))
        else:
            action = greedy(observation, u, violated)
        next_observation, _, terminated, truncated, info = env.step(action)
        labels = labels_of_info(info, "step()")
        u2, reward = sm.step(u, labels)
        violated, standing = space.advance(violated, standing, space.bits(labels), u, u2, reward)
        done = bool(terminated) or u2 in terminal
        if replay is None:
            replay = _Replay(config.replay, np.asarray(observation))
        replay.add(observation, u, action, reward, next_observation, u2, done)
        observation, u, t = next_observation, u2, t + 1
        fresh = done or bool(truncated) or t >= config.max_episode_steps
        done_steps = step
        if replay.size >= max(config.learning_starts, 1) and step % config.train_every == 0:
            task.update(replay, rng)
        if step % config.eval_every == 0:
            mean, rate = evaluate()
            steps.append(step)
            means.append(mean)
            rates.append(rate)
            fresh = True  # evaluation reset the env
            if on_progress is not None:
                on_progress(step)
    if steps[-1] != done_steps:
        mean, rate = evaluate()
        steps.append(done_steps)
        means.append(mean)
        rates.append(rate)
    curve = LearningCurve(tuple(steps), tuple(means), tuple(rates))
    return FewShotResult(curve=curve, q=None, config=config, interrupted=done_steps < config.steps)
