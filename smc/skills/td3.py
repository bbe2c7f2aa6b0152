"""Goal-oriented TD3 world value functions, for envs with continuous actions (thesis 9.2, Safety Gym).

The continuous counterpart of :class:`~smc.skills.deep.DeepGoalLearner`.
A ``max`` over a ``Box`` of actions cannot be taken by enumeration, so each
world value function (``Q_MAX`` and ``Q_MIN``) is learned as Twin Delayed
DDPG (Fujimoto, van Hoof and Meger 2018) learns one Q-function: a critic
pair and an actor whose action stands in for the ``max``. What is kept from
the deep learner, unchanged and shared (:class:`~smc.skills.deep.GoalTable`,
:class:`~smc.skills.deep.Replay`):

1. the goals (achievable label sets times violated sets), which goals each
   violated set ``c`` can still reach, and the violated-set update
   ``c' = c | ((l xor l') & C)``;
2. the one-step targets: terminating pays ``R`` at the goal's own
   ``(s', c')`` and the penalty elsewhere, where the env ends the episode
   that is the target, else ``gamma`` times the better of terminating and
   going on; goals out of reach are not fitted;
3. all-goal relabelling with counterfactual violated sets: every replayed
   transition teaches every goal, and each is paired with a fresh ``c``.

What TD3 adds, per world value function:

- **an actor taking the goal**: ``pi(s, c, g)`` in the action box, the
  goal entering as a one-hot next to the observation and ``c``'s bits, so
  one network serves every goal and a batch of ``B`` transitions becomes
  ``B x G`` rows of one forward pass;
- **twin critics** ``Q1, Q2(s, c, g, a)``, the target taking their minimum
  (against the over-estimation a learned ``max`` invites);
- **target policy smoothing**: the next action is the target actor's plus
  clipped Gaussian noise;
- **delayed actor updates**: the actors and the Polyak-averaged target
  networks move once every ``policy_delay`` critic updates, the actors
  ascending ``Q1`` at their own action.

Exploration is goal-directed as in the deep learner: uniform random actions
for ``learning_starts`` steps, then the ``Q_MAX`` actor of one goal plus
Gaussian noise, switching goal when it is reached. Randomness comes from one
seeded numpy generator (the torch seed only draws the initial weights).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np

from smc.envs.model import model_of
from smc.errors import InputError
from smc.skills.deep import GoalTable, Replay, anneal, discover_label_sets
from smc.skills.goals import R_MAX, R_MIN, ConstraintSpace
from smc.skills.protocol import EnvFingerprint, fingerprint_of
from smc.skills.task_primitive import labels_of_info
from smc.skills.torch_support import require_torch, resolve_device

__all__ = ["WVF_NAMES", "TD3Config", "TD3GoalLearner", "build_actor_critics"]

#: The two world value functions, each with its terminal reward at the intended goal.
WVF_NAMES: dict[str, float] = {"q_max": R_MAX, "q_min": R_MIN}


@dataclass(frozen=True)
class TD3Config:
    """Hyper-parameters of :class:`TD3GoalLearner` (TD3's own defaults unless noted)."""

    gamma: float = 0.99
    """Discount (the reference's, as in SB3's TD3)."""
    actor_learning_rate: float = 3e-4
    """Adam's step size for the actors."""
    critic_learning_rate: float = 3e-4
    """Adam's step size for the critics."""
    learning_rate_final: float = 1.0
    """Both step sizes at the end of the run, as a share of their start; they decay linearly over the
    run (1, TD3's: constant). Values an executor compares must have stopped moving: on the reach task
    of tests/skills/test_td3.py a constant 3e-3 left the critics' values wandering by 0.05."""
    batch_size: int = 256
    """Transitions per update (each teaches every goal, so ``batch_size x G`` rows)."""
    buffer_capacity: int = 200_000
    """Transitions the replay buffer keeps."""
    learning_starts: int = 5_000
    """Env steps of uniformly random actions before the first update."""
    train_every: int = 1
    """Env steps between critic updates."""
    policy_delay: int = 2
    """Critic updates per actor (and target network) update."""
    tau: float = 0.005
    """Polyak averaging rate of the target networks."""
    exploration_noise: float = 0.1
    """Standard deviation of the Gaussian added to the acting actor, as a share of the action half-range."""
    policy_noise: float = 0.2
    """Standard deviation of the target policy smoothing noise, as a share of the action half-range."""
    noise_clip: float = 0.5
    """Bound on the smoothing noise, as a share of the action half-range."""
    episode_length: int = 200
    """Exploration steps before the env is reset."""
    hidden: tuple[int, ...] = (256, 256)
    """Widths of the actors' and critics' hidden layers."""
    threads: int = 1
    """``torch.set_num_threads`` on a CPU (1: a second thread on a shared 2-core machine was measured slower)."""

    def __post_init__(self) -> None:
        if not 0.0 < self.gamma < 1.0:
            raise InputError(f"gamma must be strictly between 0 and 1, got {self.gamma}")
        for name in ("batch_size", "buffer_capacity", "train_every", "policy_delay", "episode_length", "threads"):
            if getattr(self, name) < 1:
                raise InputError(f"{name.replace('_', ' ')} must be positive, got {getattr(self, name)}")
        if self.actor_learning_rate <= 0 or self.critic_learning_rate <= 0 or self.learning_starts < 0:
            raise InputError("learning rates must be positive and learning starts non-negative")
        if not 0.0 < self.learning_rate_final <= 1.0:
            raise InputError(f"final learning rate share must be in (0, 1], got {self.learning_rate_final}")
        if not 0.0 < self.tau <= 1.0:
            raise InputError(f"tau must be in (0, 1], got {self.tau}")
        if min(self.exploration_noise, self.policy_noise, self.noise_clip) < 0:
            raise InputError("noise scales must be non-negative")
        if not self.hidden or min(self.hidden) < 1:
            raise InputError(f"hidden widths must be positive, got {self.hidden}")

    def to_json(self) -> dict[str, Any]:
        data = dataclasses.asdict(self)
        data["hidden"] = list(self.hidden)
        return data


def build_actor_critics(torch: Any, features: int, low: np.ndarray, high: np.ndarray, hidden: Sequence[int]) -> Any:
    """Both world value functions' actors and twin critics, as one module (``q_max.*``, ``q_min.*``).

    ``features`` is the width of the rows they read: the observation, the
    violated set's bits and the goal's one-hot. An actor maps a row to an
    action in ``[low, high]`` (``tanh``, scaled); a critic maps a row and an
    action to ``(Q1, Q2)``.
    """
    nn = torch.nn
    actions = len(low)

    def mlp(inputs: int, outputs: int) -> Any:
        layers: list[Any] = []
        for width in hidden:
            layers += [nn.Linear(inputs, width), nn.ReLU()]
            inputs = width
        return nn.Sequential(*layers, nn.Linear(inputs, outputs))

    class Actor(nn.Module):  # type: ignore[name-defined]
        def __init__(self) -> None:
            super().__init__()
            self.body = mlp(features, actions)
            self.register_buffer("middle", torch.as_tensor((high + low) / 2, dtype=torch.float32))
            self.register_buffer("spread", torch.as_tensor((high - low) / 2, dtype=torch.float32))

        def forward(self, rows: Any) -> Any:
            return self.middle + self.spread * torch.tanh(self.body(rows))

    class Critic(nn.Module):  # type: ignore[name-defined]
        def __init__(self) -> None:
            super().__init__()
            self.q1 = mlp(features + actions, 1)
            self.q2 = mlp(features + actions, 1)

        def forward(self, rows: Any, action: Any) -> tuple[Any, Any]:
            joined = torch.cat([rows, action], dim=1)
            return self.q1(joined).squeeze(1), self.q2(joined).squeeze(1)

    class WorldValueFunction(nn.Module):  # type: ignore[name-defined]
        def __init__(self) -> None:
            super().__init__()
            self.actor = Actor()
            self.critic = Critic()

    return nn.ModuleDict({name: WorldValueFunction() for name in WVF_NAMES})


class TD3GoalLearner:
    """Learns ``Q_MAX`` and ``Q_MIN`` for every goal, each as an actor and twin critics, from one stream of experience.

    Args:
        env: a labelled env with a bounded ``Box`` action space and a vector
            (``Box`` of rank 1) observation.
        constraints: the constraint propositions ``C``.
        config: hyper-parameters.
        seed: seeds the learner (numpy, torch and through them every reset).
        device: ``cpu``, ``cuda`` or ``auto``.
        label_sets: the achievable label sets (default:
            :func:`~smc.skills.deep.discover_label_sets`).
    """

    def __init__(
        self,
        env: gymnasium.Env,
        constraints: Iterable[str] = (),
        config: TD3Config | None = None,
        *,
        seed: int = 0,
        device: str = "cpu",
        label_sets: Sequence[frozenset[str]] | None = None,
        fingerprint: EnvFingerprint | None = None,
    ) -> None:
        torch = require_torch("TD3 world value functions")
        self.torch = torch
        self.config = config or TD3Config()
        self.device = resolve_device(device)
        space = env.action_space
        if not isinstance(space, gymnasium.spaces.Box) or len(space.shape) != 1:
            raise InputError(f"TD3 needs a Box action space of rank 1, got {space}",
                             hint="use --learner dqn for a Discrete action space")
        if not (np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))):
            raise InputError(f"TD3 needs a bounded action space, got {space}")
        observation_space = env.observation_space
        if not isinstance(observation_space, gymnasium.spaces.Box) or len(observation_space.shape) != 1:
            raise InputError(f"TD3 world value functions read vector observations (a Box of rank 1), got {observation_space}")
        self.fingerprint = fingerprint or fingerprint_of(env)
        self.constraints = tuple(constraints)
        unknown = [c for c in self.constraints if c not in self.fingerprint.propositions]
        if unknown:
            raise InputError(
                f"constraint {unknown[0]!r} is not a proposition of the env ({', '.join(self.fingerprint.propositions)})"
            )
        self.env = env
        self.space = ConstraintSpace(self.constraints)
        self.seed = int(seed)
        self.rng = np.random.default_rng(self.seed)
        torch.manual_seed(self.seed)  # the initial weights; later draws come from self.rng
        if self.device.type == "cpu":
            torch.set_num_threads(self.config.threads)
        self.label_sets = tuple(label_sets) if label_sets is not None else discover_label_sets(env, seed=self.seed)
        self.table = GoalTable(self.space, self.label_sets, any_violated_set=model_of(env) is not None)
        self.goals = self.table.goals
        self.low = np.asarray(space.low, dtype=np.float32)
        self.high = np.asarray(space.high, dtype=np.float32)
        self.half_range = (self.high - self.low) / 2
        features = observation_space.shape[0] + len(self.constraints) + len(self.goals)
        self.online = build_actor_critics(torch, features, self.low, self.high, self.config.hidden).to(self.device)
        self.target = build_actor_critics(torch, features, self.low, self.high, self.config.hidden).to(self.device)
        self.target.load_state_dict(self.online.state_dict())
        self.target.eval()
        wvfs = list(self.online.values())
        self.actor_optimizer = torch.optim.Adam([p for w in wvfs for p in w.actor.parameters()],
                                                lr=self.config.actor_learning_rate, fused=True)
        self.critic_optimizer = torch.optim.Adam([p for w in wvfs for p in w.critic.parameters()],
                                                 lr=self.config.critic_learning_rate, fused=True)
        self._bit_table = torch.as_tensor(self.table.bits, device=self.device)
        self._goal_rows = torch.eye(len(self.goals), device=self.device)
        self._low = torch.as_tensor(self.low, device=self.device)
        self._high = torch.as_tensor(self.high, device=self.device)
        self.replay: Replay | None = None
        self.steps = 0
        self.episodes = 0
        self.updates = 0
        self.wall_seconds = 0.0

    @property
    def n_goals(self) -> int:
        return len(self.goals)

    # -- the networks' inputs and outputs ---------------------------------------

    def rows(self, observations: Any, violated: Any) -> Any:
        """``(N * G, F)``: each observation with its violated set's bits and each goal's one-hot, goal-major per observation."""
        torch = self.torch
        obs = torch.as_tensor(np.asarray(observations, dtype=np.float32), device=self.device)
        bits = self._bit_table[torch.as_tensor(np.asarray(violated, dtype=np.int64), device=self.device)]
        n, g = obs.shape[0], self.n_goals
        state = torch.cat([obs, bits], dim=1)
        return torch.cat([state[:, None, :].expand(n, g, -1), self._goal_rows[None].expand(n, g, g)], dim=2).reshape(n * g, -1)

    def policy(self, observations: Any, violated: Any, name: str = "q_max") -> np.ndarray:
        """``(N, G, A)``: world value function ``name``'s actor action for every goal, all in one pass."""
        with self.torch.inference_mode():
            actions = self.online[name].actor(self.rows(observations, violated))
        return actions.reshape(len(observations), self.n_goals, -1).cpu().numpy()

    def critic_values(self, observations: Any, violated: Any, actions: Any, name: str = "q_max") -> np.ndarray:
        """``(N, G)``: ``min(Q1, Q2)`` of ``name`` for every goal at the given ``(N, A)`` actions."""
        torch = self.torch
        with torch.inference_mode():
            rows = self.rows(observations, violated)
            taken = torch.as_tensor(np.asarray(actions, dtype=np.float32), device=self.device)
            q1, q2 = self.online[name].critic(rows, taken.repeat_interleave(self.n_goals, dim=0))
        return torch.minimum(q1, q2).reshape(len(observations), self.n_goals).cpu().numpy()

    # -- learning -------------------------------------------------------------

    def _update(self) -> None:
        torch = self.torch
        replay = self.replay
        assert replay is not None
        config = self.config
        b, g = config.batch_size, self.n_goals
        index = self.rng.integers(replay.size, size=b)
        bits, next_bits = replay.bits[index], replay.next_bits[index]
        violated = self.table.sample_violated(self.rng, b, bits)
        next_violated = violated | (bits ^ next_bits)
        device = self.device
        own = torch.as_tensor(self.table.own[replay.next_labels[index], next_violated], device=device)
        live = torch.as_tensor(self.table.reachable[violated], device=device)
        live_next = torch.as_tensor(self.table.reachable[next_violated], device=device)
        terminal = torch.as_tensor(replay.terminal[index], device=device)[:, None]
        rows = self.rows(replay.observations[index], violated)
        next_rows = self.rows(replay.next_observations[index], next_violated)
        taken = torch.as_tensor(replay.actions[index], device=device).repeat_interleave(g, dim=0)
        smoothing = np.clip(self.rng.standard_normal((b * g, len(self.low))) * config.policy_noise,
                            -config.noise_clip, config.noise_clip) * self.half_range
        smoothing_t = torch.as_tensor(smoothing, dtype=torch.float32, device=device)
        weight = live.sum().clamp(min=1)
        critic_loss: Any = 0.0
        for name, reward in WVF_NAMES.items():
            with torch.no_grad():
                target = self.target[name]
                next_action = torch.clamp(target.actor(next_rows) + smoothing_t, self._low, self._high)
                best_next = torch.minimum(*target.critic(next_rows, next_action)).reshape(b, g)
                y = self.table.targets(torch, own, terminal, best_next, live_next, reward, config.gamma)
            q1, q2 = self.online[name].critic(rows, taken)
            errors = (q1.reshape(b, g) - y) ** 2 + (q2.reshape(b, g) - y) ** 2
            critic_loss = critic_loss + (errors * live).sum() / weight
        self.critic_optimizer.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_optimizer.step()
        self.updates += 1
        if self.updates % config.policy_delay:
            return
        actor_loss: Any = 0.0
        for name in WVF_NAMES:
            wvf = self.online[name]
            q1 = wvf.critic.q1(torch.cat([rows, wvf.actor(rows)], dim=1)).reshape(b, g)
            actor_loss = actor_loss - (q1 * live).sum() / weight
        self.actor_optimizer.zero_grad(set_to_none=True)
        actor_loss.backward()
        self.actor_optimizer.step()
        with torch.no_grad():
            for online, target in zip(self.online.parameters(), self.target.parameters()):
                target.lerp_(online, config.tau)

    def _explore(self, obs: Any, violated: int, goal: int) -> np.ndarray:
        if self.steps < self.config.learning_starts:
            return self.rng.uniform(self.low, self.high).astype(np.float32)
        action = self.policy(np.asarray(obs)[None], [violated])[0, goal]
        noise = self.rng.standard_normal(len(self.low)) * self.config.exploration_noise * self.half_range
        return np.clip(action + noise, self.low, self.high).astype(np.float32)

    def run(self, steps: int) -> None:
        """Explore and learn until ``self.steps`` reaches ``steps`` (a total, not an increment)."""
        config = self.config
        started = time.perf_counter()
        try:
            while self.steps < steps:
                obs, info = self.env.reset(seed=int(self.rng.integers(2**31)))
                label = self.table.label_id(labels_of_info(info, "reset()"))
                bits, violated = self.space.bits(self.label_sets[label]), 0
                if self.replay is None:
                    self.replay = Replay(config.buffer_capacity, np.asarray(obs, dtype=np.float32), self.low)
                goal = int(self.rng.integers(self.n_goals))
                self.episodes += 1
                for _ in range(config.episode_length):
                    if self.steps >= steps:
                        return
                    action = self._explore(obs, violated, goal)
                    next_obs, _, terminated, truncated, info = self.env.step(action)
                    next_label = self.table.label_id(labels_of_info(info, "step()"))
                    next_bits = self.space.bits(self.label_sets[next_label])
                    next_violated = self.space.step(violated, bits, next_bits)
                    self.replay.add(obs, action, bits, next_obs, next_bits, next_label, bool(terminated), self.episodes)
                    self.steps += 1
                    if self.steps >= config.learning_starts and self.steps % config.train_every == 0:
                        anneal(self.actor_optimizer, config.actor_learning_rate, config.learning_rate_final, self.steps, steps)
                        anneal(self.critic_optimizer, config.critic_learning_rate, config.learning_rate_final, self.steps,
                               steps)
                        self._update()
                    if self.table.own[next_label, next_violated] == goal:
                        goal = int(self.rng.integers(self.n_goals))
                    if terminated or truncated:
                        break
                    obs, violated, bits = next_obs, next_violated, next_bits
        finally:
            self.wall_seconds += time.perf_counter() - started
