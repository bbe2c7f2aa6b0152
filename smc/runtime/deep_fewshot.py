"""Few-shot learning with a skill machine over network primitives: the deep analogue of Algorithm 11.

Where the primitives are networks, or the env has no tabular model, the
task's ``Q_T(s, u, a)`` cannot be a table: here it is a DQN with one output
head per machine state, on the torso the primitives' own networks would use
for the observation space (:func:`~smc.skills.networks.choose_network`).

The tabular QL-SM (:mod:`smc.runtime.fewshot`) explores on ``max(gamma *
Q_T, (1 - gamma) * delta_Q(u))``, where ``delta_Q(u)`` is the composed skill
of machine state ``u``, and is evaluated on the skill machine's own action
except where ``max_a Q_T`` beats the skill machine's exact value. Both keep
the skill machine's behaviour because a table is exactly 0 wherever it was
never updated: there the skill decides, and ``Q_T`` takes over only where it
has learned the task's value. A network is
not 0 where it was not trained (it generalises from where it was), and its
first rough estimates beat a skill scaled by ``1 - gamma`` almost
everywhere: on Moving Targets that rule fell from the zero-shot return to a
sixth of it within 2,000 steps. What carries over is the property, "the
skill decides wherever ``Q_T`` has not learned better", and here it is built
into ``Q_T`` itself:

``Q_T(s, u, c, a) = scale(u) * delta_Q(u)(s, c, a) + V(s, u) + A(s, u, a)``

* ``delta_Q(u)`` is the skill, composed by the executor's own policy
  (:class:`~smc.runtime.execute.ZeroShotPolicy`) at the observation and the
  violated set (tracked by :meth:`~smc.skills.goals.ConstraintSpace.advance`),
  once per step; the replay keeps its values at both ends of each transition.
* ``scale(u) > 0``, one learned number per machine state, starting at 1:
  a skill is worth 1 at its goal, the task pays what that stage leads to
  (a repeating task several rewards, an early stage a discounted later one).
  Scaling keeps the skill's ranking of actions.
* ``V`` (the state's level, which ranks no actions) and ``A`` (the
  correction to the skill's ranking, centred over the actions) are the
  network's heads, one per machine state, output layer zeroed: at first
  ``Q_T`` is the skill and the first curve point is the zero-shot machine.
* The loss is the Huber loss to plain DQN targets on the whole ``Q_T``
  (``r + gamma * max_a' Q_T(s', u', c', a')``, a target network) plus
  ``correction_penalty * mean(A ** 2)``: a prior that holds the correction
  at 0 wherever the targets do not keep pulling it away, which is the deep
  counterpart of the table's untouched zeros. It trades some of the
  correction for that (at the fixed point a correction is shrunk, not
  removed), so ``Q_T`` moves the greedy action off the skill's only where
  the learned advantage is consistent; set it to 0 for an unbiased ``Q_T``.

Without the skill machine ``Q_T`` is the network's head alone (no level,
no penalty, no scale): a DQN on the product of env and machine, the
paper's comparator. It can then have the world value functions' own torso
and training aids (``network="vin"``, :meth:`DeepFewShotConfig.like`), so
that a comparison with the skill machine measures composition, not
architecture. A value-iteration network's values lie in ``[0, gamma]``
(exits in ``[0, 1]``, arrivals discounted), so on one the DQN learns
``gamma * (1 - gamma) * Q_T``, which bounds every return of rewards in
``[0, 1]`` there and ranks actions as ``Q_T`` does.

Evaluations run the
greedy policy for ``eval_episodes`` episodes whose resets are seeded the same
way every time (:meth:`DeepFewShotConfig.evaluation_seeds`), so the points of
a curve compare like with like; the env's learning episode starts afresh
after each. Needs PyTorch (``smc[deep]``); the module itself imports without it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import gymnasium
import numpy as np

from smc.envs.model import view_geometry_of
from smc.errors import InputError
from smc.runtime.execute import SkillMachineLike, ZeroShotPolicy
from smc.runtime.fewshot import FewShotResult, LearningCurve
from smc.skills.deep import LEARNING_RATES, DQNConfig, anneal
from smc.skills.goals import ConstraintSpace
from smc.skills.networks import build_network, choose_network, encode_observations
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
    """Exploration after ``epsilon_fraction`` of the steps (linear in between)."""
    epsilon_fraction: float = 0.5
    """Share of the steps over which epsilon decays linearly."""
    learning_rate: float | None = None
    """Adam's step size (default :data:`~smc.skills.deep.LEARNING_RATES` of the network's kind: 5e-4, a VIN's 3e-3)."""
    learning_rate_final: float = 1.0
    """Adam's step size at the end, as a share of :attr:`learning_rate`, decayed linearly (1: constant)."""
    max_grad_norm: float | None = None
    """Clip each update's gradient to this norm (None: no clipping)."""
    network: str | None = None
    """The torso: ``vin`` (the WVFs' value-iteration network, where the env declares its view geometry; plain DQN
    only) or ``cnn``; None: the choice for the observation space without a view geometry (a CNN for images)."""
    scale_learning_rate: float = 0.05
    """Adam's step size for the scale of each machine state's skill values (one number each: it moves fast)."""
    correction_penalty: float = 10.0
    """Weight of the squared correction to the skill's ranking of actions in the loss (0: none; see the module
    docstring). Measured on Moving Targets over 5,000 steps: 1 kept task 1's head start but lost 60% of task 2's
    for a while; 10 kept both."""
    batch_size: int = 64
    """Transitions per update."""
    buffer_capacity: int = 50_000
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
        counts = ("steps", "eval_every", "eval_episodes", "max_episode_steps", "eval_max_steps", "batch_size", "buffer_capacity",
                  "train_every", "target_update_every", "threads")
        for name in counts:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise InputError(f"{name.replace('_', ' ')} must be a positive integer, got {value!r}")
        if self.learning_starts < 0:
            raise InputError(f"learning starts must be at least 0, got {self.learning_starts}")
        for name in ("epsilon_start", "epsilon_end", "epsilon_fraction"):
            value = getattr(self, name)
            if value is not None and not 0.0 <= value <= 1.0:
                raise InputError(f"{name.replace('_', ' ')} must be within [0, 1], got {value!r}")
        for name in ("learning_rate", "scale_learning_rate", "max_grad_norm"):
            if getattr(self, name) is not None and not getattr(self, name) > 0:
                raise InputError(f"{name.replace('_', ' ')} must be positive, got {getattr(self, name)!r}")
        if not 0.0 < self.learning_rate_final <= 1.0:
            raise InputError(f"final learning rate share must be in (0, 1], got {self.learning_rate_final!r}")
        if self.network not in (None, "cnn", "vin"):
            raise InputError(f"network must be cnn or vin, got {self.network!r}")
        if self.network == "vin" and self.use_skill_machine:
            raise InputError("a VIN torso is for the plain DQN (use_skill_machine=False): its heads are the env's moves")
        if not self.correction_penalty >= 0:
            raise InputError(f"correction penalty must be at least 0, got {self.correction_penalty!r}")

    @classmethod
    def like(cls, dqn: DQNConfig, **changes: Any) -> DeepFewShotConfig:
        """A config with the world value functions' training aids: ``dqn``'s torso, replay, learning starts,
        update rate, target updates, exploration, step size and its decay, gradient clip; ``changes`` on top."""
        shared = {name: getattr(dqn, name) for name in (
            "batch_size", "buffer_capacity", "learning_starts", "train_every", "target_update_every", "epsilon_start",
            "epsilon_end", "epsilon_fraction", "learning_rate", "learning_rate_final", "max_grad_norm", "network",
            "threads")}
        return cls(**{**shared, **changes})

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
        ramp = max(1.0, self.epsilon_fraction * self.steps)
        return start + (self.epsilon_end - start) * min(1.0, step / ramp)


class _Replay:
    """A ring buffer of product transitions ``(o, u, a, r, o', u', done)``, observations stored raw.

    With each transition, the composed skill's action values at both ends
    (``delta_Q(u)(o, c)`` and ``delta_Q(u')(o', c')``; zeros without the
    skill machine or at a terminal ``u'``), so an update never composes.
    """

    def __init__(self, capacity: int, observation: np.ndarray, n_actions: int) -> None:
        self.capacity, self.size, self.position = capacity, 0, 0
        self.observations = np.zeros((capacity, *observation.shape), dtype=observation.dtype)
        self.next_observations = np.zeros_like(self.observations)
        self.states, self.actions, self.next_states = (np.zeros(capacity, dtype=np.int64) for _ in range(3))
        self.rewards = np.zeros(capacity, dtype=np.float32)
        self.done = np.zeros(capacity, dtype=bool)
        self.skill, self.next_skill = (np.zeros((capacity, n_actions), dtype=np.float32) for _ in range(2))

    def add(self, observation: Any, u: int, action: int, reward: float, next_observation: Any, u2: int,
            done: bool, skill: np.ndarray, next_skill: np.ndarray) -> None:
        i = self.position
        self.observations[i], self.next_observations[i] = observation, next_observation
        self.states[i], self.actions[i], self.next_states[i] = u, action, u2
        self.rewards[i], self.done[i] = reward, done
        self.skill[i], self.next_skill[i] = skill, next_skill
        self.position, self.size = (i + 1) % self.capacity, min(self.size + 1, self.capacity)


class _TaskQ:
    """``Q_T``: the online and target networks, their optimiser, and the greedy values (see the module docstring).

    With the skill machine, each head has one output more than the env has
    actions: the state's level ``V``, beside the correction ``A`` (centred
    over the actions), so ``Q_T = scale(u) * delta_Q(u) + V + A``; without,
    the head is ``Q_T`` itself.
    """

    def __init__(self, sm: SkillMachineLike, policy: ZeroShotPolicy | None, env: gymnasium.Env,
                 n_actions: int, config: DeepFewShotConfig, device: Any, torch: Any) -> None:
        self.sm, self.policy, self.config, self.device, self.torch = sm, policy, config, device, torch
        self.guided = policy is not None
        self.spec = choose_network(env.observation_space, constraints=0, goals=sm.states,
                                   actions=n_actions + self.guided, kind=config.network, gamma=sm.gamma,
                                   geometry=view_geometry_of(env) if config.network == "vin" else None)
        vin = self.spec.kind == "vin"
        #: What rewards are multiplied by in the targets (see the module docstring: a VIN's values are in [0, gamma]).
        self.reward_scale = sm.gamma * (1.0 - sm.gamma) if vin else 1.0
        self.online = build_network(self.spec, torch).to(device)
        if not vin:
            # The output layer starts at zero: V = A = 0 (and Q_T = 0 without the skill
            # machine, as the tabular Q_T starts), so the first evaluation is the
            # skill machine's zero-shot behaviour. (A VIN keeps its own start: open floor, low exits.)
            torch.nn.init.zeros_(self.online.head[-1].weight)
            torch.nn.init.zeros_(self.online.head[-1].bias)
        self.target = build_network(self.spec, torch).to(device)
        self.target.load_state_dict(self.online.state_dict())
        # log scale(u): the skill's values start at their own scale (1) and move to the task's.
        self.log_scale = torch.zeros(sm.states, device=device, requires_grad=self.guided)
        self.target_scale = self.log_scale.detach().exp()
        groups: list[dict[str, Any]] = [{"params": list(self.online.parameters())}]
        if self.guided:
            groups.append({"params": [self.log_scale], "lr": config.scale_learning_rate})
        self.learning_rate = config.learning_rate or LEARNING_RATES[self.spec.kind]
        self.optimizer = torch.optim.Adam(groups, lr=self.learning_rate)
        self.none = torch.zeros(1, 0, device=device)  # the network reads no violated bits; the skill does
        self.no_skill = np.zeros(n_actions, dtype=np.float32)
        self.updates = 0
        self.loss = float("nan")

    def skill(self, observation: Any, u: int, violated: int) -> np.ndarray:
        """``delta_Q(u)`` at the observation and violated set (zeros without the skill machine, or at a terminal u)."""
        if self.policy is None or u in self.sm.terminal_states:
            return self.no_skill
        return self.policy.values(u, observation, violated).astype(np.float32)

    def _learned(self, network: Any, x: Any) -> tuple[Any, Any]:
        """The network's share of ``Q_T`` for every machine state and action, ``(N, U, A)``, and the correction ``A``."""
        out = network(x, self.none.expand(x.shape[0], 0))
        if not self.guided:
            return out, None
        correction = out[..., :-1] - out[..., :-1].mean(dim=-1, keepdim=True)
        return out[..., -1:] + correction, correction

    def values(self, observation: Any, u: int, skill: np.ndarray) -> np.ndarray:
        """``Q_T`` of the env actions at an observation, given the skill's values there."""
        with self.torch.inference_mode():
            x = encode_observations(self.spec, np.asarray(observation)[None], self.torch, self.device)
            learned = self._learned(self.online, x)[0][0, u].cpu().numpy()
        return float(self.log_scale[u].detach().exp()) * skill + learned

    def update(self, replay: _Replay, rng: np.random.Generator, step: int) -> None:
        """One DQN update at learning step ``step`` (the step size decays with it, :attr:`DeepFewShotConfig.learning_rate_final`)."""
        torch, spec, device = self.torch, self.spec, self.device
        if self.config.learning_rate_final < 1.0:
            # The network's step size only: the skill scales' group (first with the skill machine) keeps its own.
            network_group = SimpleNamespace(param_groups=self.optimizer.param_groups[:1])
            anneal(network_group, self.learning_rate, self.config.learning_rate_final, step, self.config.steps)
        index = rng.integers(replay.size, size=self.config.batch_size)
        x = encode_observations(spec, replay.observations[index], torch, device)
        x2 = encode_observations(spec, replay.next_observations[index], torch, device)
        rows = torch.arange(len(index), device=device)
        states = torch.as_tensor(replay.states[index], device=device)
        next_states = torch.as_tensor(replay.next_states[index], device=device)
        actions = torch.as_tensor(replay.actions[index], device=device)
        with torch.no_grad():
            after = self._learned(self.target, x2)[0][rows, next_states]
            after = after + self.target_scale[next_states, None] * torch.as_tensor(replay.next_skill[index], device=device)
            alive = torch.as_tensor(~replay.done[index], device=device).float()
            rewards = torch.as_tensor(replay.rewards[index], device=device) * self.reward_scale
            y = rewards + self.sm.gamma * after.max(dim=1).values * alive
            skill = torch.as_tensor(replay.skill[index], device=device)[rows, actions]
        learned, correction = self._learned(self.online, x)
        q = learned[rows, states, actions] + self.log_scale[states].exp() * skill
        loss = torch.nn.functional.smooth_l1_loss(q, y)
        if correction is not None and self.config.correction_penalty > 0:
            # A prior on the correction: 0 wherever the targets do not keep pulling it away.
            loss = loss + self.config.correction_penalty * correction.pow(2).mean()
        self.optimizer.zero_grad()
        loss.backward()
        if self.config.max_grad_norm is not None:
            torch.nn.utils.clip_grad_norm_(self.online.parameters(), self.config.max_grad_norm)
        self.optimizer.step()
        self.loss = float(loss.detach())
        self.updates += 1
        if self.updates % self.config.target_update_every == 0:
            self.target.load_state_dict(self.online.state_dict())
            self.target_scale = self.log_scale.detach().exp()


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
    policy = ZeroShotPolicy(sm, primitives) if config.use_skill_machine else None
    task = _TaskQ(sm, policy, env, n_actions, config, chosen, torch)
    space = ConstraintSpace(tuple(primitives.constraints))
    terminal, accepting = sm.terminal_states, sm.accepting_states

    def greedy(observation: Any, u: int, violated: int) -> int:
        return int(task.values(observation, u, task.skill(observation, u, violated)).argmax())

    def evaluate() -> tuple[float, float]:
        returns, successes = [], 0
        for seed in eval_seeds:
            observation, info = env.reset(seed=seed)
            u, violated, bits = sm.initial, 0, space.bits(labels_of_info(info, "reset()"))
            total, discount = 0.0, 1.0
            for _ in range(config.eval_max_steps):
                if u in terminal:
                    break
                observation, _, terminated, truncated, info = env.step(greedy(observation, u, violated))
                labels = labels_of_info(info, "step()")
                u2, reward = sm.step(u, labels)
                next_bits = space.bits(labels)
                violated, bits = space.advance(violated, bits, next_bits, u, u2, reward), next_bits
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
    fresh, t, observation, u, violated, bits = True, 0, None, sm.initial, 0, 0
    skill = task.no_skill
    done_steps = 0
    for step in range(1, config.steps + 1):
        if should_stop is not None and step % 256 == 0 and should_stop():
            break
        if fresh:
            observation, info = env.reset(seed=int(rng.integers(2**31)))
            u, violated, bits, t = sm.initial, 0, space.bits(labels_of_info(info, "reset()")), 0
            skill = task.skill(observation, u, violated)
            fresh = False
        if rng.random() < config.epsilon(step):
            action = int(rng.integers(n_actions))
        else:
            action = int(task.values(observation, u, skill).argmax())
        next_observation, _, terminated, truncated, info = env.step(action)
        labels = labels_of_info(info, "step()")
        u2, reward = sm.step(u, labels)
        next_bits = space.bits(labels)
        violated, bits = space.advance(violated, bits, next_bits, u, u2, reward), next_bits
        done = bool(terminated) or u2 in terminal
        next_skill = task.no_skill if done else task.skill(next_observation, u2, violated)
        if replay is None:
            replay = _Replay(config.buffer_capacity, np.asarray(observation), n_actions)
        replay.add(observation, u, action, reward, next_observation, u2, done, skill, next_skill)
        observation, u, skill, t = next_observation, u2, next_skill, t + 1
        fresh = done or bool(truncated) or t >= config.max_episode_steps
        done_steps = step
        if replay.size >= max(config.learning_starts, 1) and step % config.train_every == 0:
            task.update(replay, rng, step)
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
    return FewShotResult(curve=curve, q=None, config=config, interrupted=done_steps < config.steps,
                         policy=greedy)
