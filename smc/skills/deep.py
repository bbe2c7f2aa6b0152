"""Goal-oriented deep Q-learning of the two world value functions (Algorithm 9 with DQN updates).

The deep counterpart of :class:`~smc.skills.learn.GoalQLearner`, for envs whose
observations are images or vectors. It keeps the tabular learner's rules and
replaces tables by networks (:mod:`smc.skills.networks`):

1. **The task primitive is unchanged.** Experience comes from
   :class:`~smc.skills.task_primitive.TaskPrimitive` over the env: the same
   violated-set update ``c' = c | (l' & C)``, the same terminal
   outcomes (the extended reward: ``R`` at the intended goal, the penalty
   elsewhere; :func:`~smc.skills.task_primitive.extended_reward`).
2. **Goals are fixed up front:** the env's achievable label sets (from
   :func:`~smc.envs.possible_labels_of`, or seen in a short random walk when
   the env cannot say) times every violated set, in bundle order, as in the
   tabular bundles. Each network has one output head per goal.
3. **All-goal relabelling.** Every stored transition teaches every goal in
   one batched update: the target for goal ``g`` is the terminal outcome of
   ``g`` where the env ended the episode, else
   ``gamma * max(max_a' Q_target(s', c', g, a'), T(s', c', g))`` where
   ``T`` is the (exact, never learned) value of terminating in ``(s', c')``.
4. **Counterfactual violated sets.** The env's transition does not depend on
   ``c``, so each replayed transition is relabelled with a fresh ``c``
   (each constraint bit set with a probability drawn uniformly per sample,
   so small sets, the empty one included, are common). Where the env's
   labels are a function of its observation (it has a tabular model) every
   ``c`` is fair; otherwise (Moving Targets: the object just picked up has
   already respawned elsewhere in the image) ``c`` always contains the
   constraints true in ``s``, the only sets the primitive can be in, which
   makes ``c' = c | (L(s') & C)`` a function of the network's inputs.
5. **Goals out of reach are not fitted.** ``c`` only grows, so from ``c``
   a goal whose violated set lacks part of ``c`` is never reached; its
   value is known (:data:`UNREACHABLE`), used in the targets, and reported
   by :class:`NetworkPrimitives` instead of its head's output. Fitting
   those heads would only teach them noise, which bootstrapping through
   ``max`` turns into a bias that swamped the real values (measured: flat
   values near 0.35 whatever the distance, before this rule).
6. **Hindsight lower bounds.** A stored episode that reached goal ``g``
   ``k`` steps after ``(s, a)`` proves ``Q_MAX(s, c, g, a) >= gamma**k``;
   targets are raised to the bounds the next ``hindsight_steps`` stored
   steps give (optimality tightening, He et al. 2017), which carries
   values along trajectories faster than one-step bootstrapping alone.
7. **DQN machinery.** A replay buffer, a target network copied every
   ``target_update_every`` updates, Adam, the Huber loss, epsilon decaying
   linearly from ``epsilon_start`` to ``epsilon_end`` (Table B.2: 1 to 0.1
   over half the run), and goal-directed exploration: epsilon-greedy on
   ``Q_MAX`` for one goal, switching to another when it is reached.

Randomness comes from one seeded numpy generator (the torch seed only draws
the initial weights); on a CPU the same seed gives the same weights.
"""

from __future__ import annotations

import dataclasses
import math
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Generic, Protocol, TypeVar

import gymnasium
import numpy as np

from smc.envs.model import model_of, possible_labels_of, view_geometry_of
from smc.errors import FormatError, InputError
from smc.limits import (
    MAX_BATCH,
    MAX_BUFFER_CAPACITY,
    MAX_COUNT,
    MAX_EPISODE_STEPS,
    MAX_THREADS,
    check_range,
    check_replay_size,
)
from smc.skills.goals import PENALTY, R_MAX, R_MIN, ConstraintSpace, Goal, order_goals
from smc.skills.networks import NetworkSpec, build_pair, choose_network, encode_observations
from smc.skills.protocol import EnvFingerprint, fingerprint_of
from smc.skills.task_primitive import TaskPrimitive
from smc.skills.torch_support import require_torch, resolve_device

__all__ = [
    "LEARNING_RATES",
    "START_PROBES",
    "UNREACHABLE",
    "DQNConfig",
    "DeepGoalLearner",
    "GoalTable",
    "LearnedPrimitives",
    "NetworkPrimitives",
    "Replay",
    "WorldValueLearner",
    "anneal",
    "discover_label_sets",
    "learned_provenance",
    "reachable_goals",
    "reached_goals",
]


#: Adam's default step size by network kind (:attr:`DQNConfig.learning_rate`).
LEARNING_RATES = {"onehot": 5e-4, "mlp": 5e-4, "cnn": 5e-4, "vin": 3e-3}


@dataclass(frozen=True)
class DQNConfig:
    """Hyper-parameters of :class:`DeepGoalLearner`.

    The defaults are the ones measured to learn Moving Targets within 2e5
    steps on two CPU cores (benchmarks/deep.py); Table B.2's values are
    noted where they differ.
    """

    gamma: float = 0.9
    """Discount (Table B.2: 0.99; 0.9 keeps the values of neighbouring cells a
    tenth apart, which approximate values must resolve to act right)."""
    learning_rate: float | None = None
    """Adam's step size (default :data:`LEARNING_RATES` of the network's kind: 3e-3 for a
    VIN, whose few per-cell weights need large steps to close walls and open floor
    within a few thousand updates, measured; 5e-4 for the others)."""
    learning_rate_final: float = 0.1
    """Adam's step size at the end of the run, as a share of :attr:`learning_rate`; it
    decays linearly over the whole run (1 keeps it constant). A greedy executor acts on
    values a tenth apart per cell, so the weights it gets must have stopped moving: on
    Moving Targets at a constant 3e-3, 5e4 steps reached 0.96/0.94/0.97/0.90 of the
    yardstick and 1e5 steps fell back to 0.87/0.82/0.80/0.65; decaying to a tenth, 5e4
    steps reached 0.98/0.94/0.97/0.92 (benchmarks/deep.py moving-targets)."""
    batch_size: int = 64
    """Transitions per update (each teaches every goal; Table B.2: 32)."""
    buffer_capacity: int = 50_000
    """Transitions the replay buffer keeps."""
    learning_starts: int = 1_000
    """Env steps of experience before the first update."""
    train_every: int = 4
    """Env steps between updates (Mnih et al.'s 4)."""
    target_update_every: int = 200
    """Updates between copies of the online networks into the target networks."""
    epsilon_start: float = 1.0
    epsilon_end: float = 0.1
    epsilon_fraction: float = 0.5
    """Share of the run over which epsilon decays linearly (Table B.2: 5e5 of 1e6)."""
    labelled_share: float = 0.25
    """Share of each batch drawn from transitions into labelled states (where
    goals are reached and the values come from). Uniform replay gives them
    the few per cent of steps that pick something up; drawing more of them
    changes how often each state is fitted, not what it is fitted to."""
    hindsight_steps: int = 8
    """How far ahead in a stored episode goals reached are read as lower bounds
    on ``Q_MAX`` (0: plain one-step targets). Exact where the env is
    deterministic; set 0 where it is not (see :meth:`DeepGoalLearner._hindsight`)."""
    episode_length: int = 50
    """Exploration steps before the env is reset."""
    max_grad_norm: float = 10.0
    hidden: tuple[int, ...] | None = None
    """MLP widths (default: the network choice's)."""
    network: str | None = None
    """``cnn`` or ``vin`` for image observations (default: the network choice's, a VIN
    where the env declares its view geometry; :func:`~smc.skills.networks.choose_network`)."""
    threads: int = 1
    """``torch.set_num_threads`` for training on a CPU (1: these networks are
    small, and on a shared 2-core machine a second thread was measured to
    make updates 10x slower, not faster)."""

    def __post_init__(self) -> None:
        # Bounded as a file's sizes are (smc.limits): a resumed learner's settings come from its learner.json.
        for name, low, high in (
            ("batch_size", 1, MAX_BATCH), ("buffer_capacity", 1, MAX_BUFFER_CAPACITY),
            ("learning_starts", 0, MAX_COUNT), ("train_every", 1, MAX_COUNT), ("target_update_every", 1, MAX_COUNT),
            ("hindsight_steps", 0, MAX_EPISODE_STEPS), ("episode_length", 1, MAX_EPISODE_STEPS),
            ("threads", 1, MAX_THREADS),
        ):
            check_range(name.replace("_", " "), getattr(self, name), low, high)
        reals = (self.gamma, self.learning_rate_final, self.epsilon_start, self.epsilon_end, self.epsilon_fraction,
                 self.labelled_share, self.max_grad_norm, 1.0 if self.learning_rate is None else self.learning_rate)
        if not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in reals):
            raise InputError("gamma, epsilon, learning rates, shares and the gradient clip must be finite numbers")
        if not 0.0 < self.gamma < 1.0:
            raise InputError(f"gamma must be strictly between 0 and 1, got {self.gamma}")
        if not 0.0 <= self.epsilon_end <= self.epsilon_start <= 1.0 or not 0.0 < self.epsilon_fraction <= 1.0:
            raise InputError("epsilon must decay within [0, 1] over a fraction in (0, 1] of the run")
        if self.network not in (None, "cnn", "vin"):
            raise InputError(f"network must be cnn or vin, got {self.network!r}")
        if not 0.0 < self.learning_rate_final <= 1.0:
            raise InputError(f"final learning rate share must be in (0, 1], got {self.learning_rate_final}")
        if not 0.0 <= self.labelled_share <= 1.0:
            raise InputError(f"labelled share must be between 0 and 1, got {self.labelled_share}")
        if (self.learning_rate is not None and self.learning_rate <= 0) or self.max_grad_norm <= 0:
            raise InputError("learning rate and gradient clip must be positive")

    def to_json(self) -> dict[str, Any]:
        data = dataclasses.asdict(self)
        data["hidden"] = None if self.hidden is None else list(self.hidden)
        return data


def discover_label_sets(env: gymnasium.Env, steps: int = 2_000, seed: int = 0) -> tuple[frozenset[str], ...]:
    """The label sets a step can show: the env's own list, or those a random walk meets.

    The walk is a fallback for envs that cannot say (``possible_labels``):
    goals a random walk never meets are ones the learner could not learn
    anyway, and the empty set is always included.
    """
    known = possible_labels_of(env)
    if known is not None:
        return tuple(sorted(set(known) | {frozenset()}, key=sorted))
    rng = np.random.default_rng(seed)
    seen: set[frozenset[str]] = {frozenset()}
    env.reset(seed=int(rng.integers(2**31)))
    for _ in range(steps):
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        seen.add(frozenset(info.get("labels", ())))
        if terminated or truncated:
            env.reset(seed=int(rng.integers(2**31)))
    return tuple(sorted(seen, key=sorted))


class LearnedPrimitives:
    """What every kind of learned primitives holds: weights, goals, constraints and the bundle's provenance.

    :class:`NetworkPrimitives` and :class:`~smc.skills.td3.ActorCriticPrimitives`
    add their architecture's checks and their forward passes, over the
    networks they build on first use (``_module``, on ``device``) from the
    violated sets' bits (``_bits``) as the learners fed them.

    Args:
        spec: the architecture, as plain data.
        weights: float32 arrays by tensor name.
        goals, constraints, gamma, env: as for tabular primitives.
        method, steps, steps_requested, seed, partial, hyperparameters,
        training: provenance, written into the bundle manifest.
        device: where the networks run.
    """

    iterations = None
    """Value-iteration sweeps: none, these were learned (the manifest field every kind shares)."""

    def __init__(
        self,
        spec: Any,
        weights: dict[str, np.ndarray],
        *,
        goals: Sequence[Goal],
        constraints: Sequence[str],
        gamma: float,
        env: EnvFingerprint,
        method: str,
        steps: int = 0,
        steps_requested: int = 0,
        seed: int | None = None,
        partial: bool = False,
        hyperparameters: dict[str, Any] | None = None,
        training: dict[str, Any] | None = None,
        device: str = "cpu",
    ) -> None:
        self.spec = spec
        self.weights = {name: np.ascontiguousarray(array, dtype=np.float32) for name, array in weights.items()}
        self.goals = tuple(goals)
        self.constraints = tuple(constraints)
        self.space = ConstraintSpace(self.constraints)
        self.gamma = float(gamma)
        self.env = env
        self.method = method
        self.steps = int(steps)
        self.steps_requested = int(steps_requested)
        self.seed = seed
        self.partial = bool(partial)
        self.hyperparameters = dict(hyperparameters or {})
        self.training = dict(training or {})
        if len(self.goals) != spec.goals or order_goals(self.goals) != self.goals:
            raise InputError(f"the networks read {spec.goals} goals, given {len(self.goals)} (which must be in bundle order)")
        self._device_name = device
        self._module: Any = None
        self._bits = np.array(
            [[(c >> i) & 1 for i in range(len(self.constraints))] for c in range(self.space.size)], dtype=np.float32
        )

    @property
    def propositions(self) -> tuple[str, ...]:
        return self.env.propositions

    @property
    def n_goals(self) -> int:
        return len(self.goals)


class NetworkPrimitives(LearnedPrimitives):
    """Deep skill primitives: the two networks and what their outputs mean.

    They satisfy :class:`~smc.skills.protocol.SkillPrimitives`: the runtime
    reads them as it reads tables, through :meth:`values`, which evaluates
    both networks once for every goal (:meth:`batch_values` does it for many
    observations at once).

    Args:
        spec: the architecture (both networks share it).
        weights: float32 arrays by parameter name (``q_max.*``, ``q_min.*``),
            the state dict of :func:`~smc.skills.networks.build_pair`.
        goals, constraints, gamma, env: as for tabular primitives.
        method, steps, steps_requested, seed, partial, hyperparameters,
        training: provenance, written into the bundle manifest.
        device: where the networks run (``cpu`` by default).
    """

    def __init__(
        self, spec: NetworkSpec, weights: dict[str, np.ndarray], *, method: str = "dqn", device: str = "cpu",
        **provenance: Any,
    ) -> None:
        super().__init__(spec, weights, method=method, device=device, **provenance)
        self.spec: NetworkSpec = spec
        if spec.kind == "vin" and spec.gamma != self.gamma:
            raise InputError(f"the network plans with gamma {spec.gamma}, the bundle's gamma is {self.gamma}")
        if spec.constraints != len(self.constraints):
            raise InputError(f"the network reads {spec.constraints} constraint bits, the bundle has {len(self.constraints)} constraints")
        self._reachable = reachable_goals(self.space, self.goals)

    @property
    def n_actions(self) -> int:
        return self.spec.actions

    def module(self) -> Any:
        """The torch module holding both networks (built on first use, in eval mode)."""
        if self._module is None:
            torch = require_torch("deep primitives")
            device = resolve_device(self._device_name)
            module = build_pair(self.spec, torch)
            expected = {name: tuple(t.shape) for name, t in module.state_dict().items()}
            given = {name: tuple(a.shape) for name, a in self.weights.items()}
            if expected != given:
                missing = sorted(set(expected) ^ set(given)) or sorted(n for n in expected if expected[n] != given[n])
                raise InputError(f"the weights do not fit the network {self.spec.describe()} (first difference: {missing[0]})")
            module.load_state_dict({name: torch.from_numpy(array.copy()) for name, array in self.weights.items()})
            module.to(device).eval()
            self._module = (module, torch, device)
        return self._module

    def batch_values(self, observations: Any, violated: Any) -> tuple[np.ndarray, np.ndarray]:
        """``(q_max, q_min)`` for a batch: each ``(N, G, A)`` float32, both networks in one pass each.

        A goal whose violated set lacks a constraint already in ``c`` can
        never be reached (``c`` only grows): its values are
        :data:`UNREACHABLE` rather than what the untrained head says.
        """
        module, torch, device = self.module()
        index = np.asarray(violated, dtype=np.int64).reshape(-1)
        with torch.inference_mode():
            inputs = encode_observations(self.spec, observations, torch, device)
            bits = torch.as_tensor(self._bits[index], device=device)
            q_max, q_min = (values.cpu().numpy() for values in module.both(inputs, bits))
        reachable = self._reachable[index][:, :, None]
        return np.where(reachable, q_max, UNREACHABLE), np.where(reachable, q_min, UNREACHABLE)

    def values(self, observation: Any, violated: int) -> tuple[np.ndarray, np.ndarray]:
        """``(q_max, q_min)`` at one observation, each ``(G, A + 1)`` (see :meth:`batch_values`).

        The last column (terminate) is the penalty: the executor disables
        termination, and its exact value needs the state's labels, which an
        observation need not show.
        """
        q_max, q_min = self.batch_values(np.asarray(observation)[None], [violated])
        pad = np.full((self.n_goals, 1), PENALTY, dtype=np.float32)
        return np.concatenate([q_max[0], pad], axis=1), np.concatenate([q_min[0], pad], axis=1)


#: The value of a goal that can no longer be reached: that of never terminating, 0, in an env that never
#: ends episodes itself (every smc env); where the env may end one elsewhere it is an upper bound.
UNREACHABLE = 0.0


def reachable_goals(space: ConstraintSpace, goals: Sequence[Goal]) -> np.ndarray:
    """``(K, G)`` bool: from violated set ``c``, goal ``g`` is still reachable (``c`` is a subset of ``g``'s)."""
    needed = np.array([space.index(goal.violated) for goal in goals], dtype=np.int64)
    return (np.arange(space.size)[:, None] & ~needed[None, :]) == 0


def anneal(optimizer: Any, rate: float, final_share: float, steps: int, total: int) -> None:
    """Set ``optimizer``'s step size to ``rate`` decayed linearly to ``final_share`` of it over a ``total``-step run."""
    share = min(1.0, steps / max(1, total))
    for group in optimizer.param_groups:
        group["lr"] = rate * (1.0 + share * (final_share - 1.0))


class GoalTable:
    """The goals a deep learner fits and the exact value of terminating: what DQN and TD3 share.

    Points 2, 4 and 5 of the module docstring, in one place: the goals (every
    achievable label set times every violated set, less those never reached
    where ``c`` must contain the constraints true in ``s``), which goals are
    still reachable from each ``c``, the goal each (label set, ``c``) ends at,
    the counterfactual violated sets replay draws, and the one-step targets.

    Args:
        space: the constraints' violated sets.
        label_sets: the label sets a step can show.
        any_violated_set: labels are a function of the observation (the env
            has a tabular model), so any ``c`` may be paired with any state.
    """

    def __init__(self, space: ConstraintSpace, label_sets: Sequence[frozenset[str]], any_violated_set: bool) -> None:
        self.space = space
        self.label_sets = tuple(label_sets)
        self.any_violated_set = any_violated_set
        self._label_index = {labels: i for i, labels in enumerate(self.label_sets)}
        #: The label-set id of ``{}`` (-1 when a step can never show no labels).
        self.empty_label = self._label_index.get(frozenset(), -1)
        constraints = space.constraints
        goals = space.goals_of(list(self.label_sets))
        if not any_violated_set:
            # c always holds the constraints true where the primitive stands,
            # so a goal whose labels make a constraint true that its violated
            # set lacks is never reached: its values are those of never
            # terminating, the same for every such goal. Leave them out.
            goals = tuple(g for g in goals if space.index(g.labels & set(constraints)) & ~space.index(g.violated) == 0)
        self.goals: tuple[Goal, ...] = goals
        goal_index = {goal: i for i, goal in enumerate(self.goals)}
        #: ``(K, G)`` bool: goal ``g`` is still reachable from violated set ``c``.
        self.reachable = reachable_goals(space, self.goals)
        #: ``own[label id, c]``: the goal reached by terminating with those labels and violated set (-1: left out).
        self.own = np.array(
            [[goal_index.get(space.goal(labels, c), -1) for c in range(space.size)] for labels in self.label_sets],
            dtype=np.int64,
        )
        #: ``(K, |C|)`` float32: the constraint bits of each violated set, as networks read them.
        self.bits = np.array([[(c >> i) & 1 for i in range(len(constraints))] for c in range(space.size)],
                             dtype=np.float32)

    def label_id(self, labels: frozenset[str]) -> int:
        """The index of ``labels`` among the label sets, or an InputError for a set the learner was not built for."""
        index = self._label_index.get(labels)
        if index is None:
            raise InputError(
                f"the env showed the labels {sorted(labels)}, which are not among the {len(self.label_sets)} "
                "label sets the learner was built for",
                hint="give the env a possible_labels() method listing every label set a step can show",
            )
        return index

    def sample_violated(self, rng: np.random.Generator, size: int, bits: np.ndarray) -> np.ndarray:
        """Counterfactual violated sets for ``size`` replayed states whose constraint bits are ``bits`` (point 4)."""
        width = len(self.space.constraints)
        if width == 0:
            return np.zeros(size, dtype=np.int64)
        density = rng.random((size, 1))
        drawn = (rng.random((size, width)) < density).astype(np.int64) @ (1 << np.arange(width))
        return drawn if self.any_violated_set else drawn | bits

    def targets(self, torch: Any, own: Any, terminal: Any, best_next: Any, live_next: Any, reward: float,
                gamma: float) -> Any:
        """``(B, G)`` one-step targets of every goal for a batch of transitions into ``(s', c')``.

        ``own`` (``(B,)``) is the goal terminating in ``(s', c')`` reaches (-1:
        none), ``terminal`` (``(B, 1)``) whether the env ended the episode there,
        ``best_next`` the bootstrapped value of going on from ``s'`` and
        ``live_next`` which goals ``c'`` can still reach. Terminating pays
        ``reward`` at the goal's own ``(s', c')`` and the penalty anywhere else
        (the extended reward); where the env ended the episode that is the
        target, elsewhere ``gamma`` times the better of terminating and going
        on (a goal out of reach goes on at :data:`UNREACHABLE`).
        """
        device = best_next.device
        hit = own[:, None] == torch.arange(len(self.goals), device=device)[None, :]
        ends = torch.where(hit, torch.tensor(reward, device=device), torch.tensor(PENALTY, device=device))
        going_on = torch.where(live_next, best_next, torch.tensor(UNREACHABLE, device=device))
        return torch.where(terminal, ends, gamma * torch.maximum(going_on, ends))


class Replay:
    """A ring buffer of primitive transitions, observations stored raw (uint8 images stay uint8).

    ``action`` is an example action: an int for DQN's discrete actions, a
    float vector for TD3's continuous ones; every stored action has its shape.
    """

    def __init__(self, capacity: int, observation: np.ndarray, action: Any = 0) -> None:
        example = np.asarray(action)
        self.capacity = capacity
        self.observations = np.zeros((capacity, *observation.shape), dtype=observation.dtype)
        self.next_observations = np.zeros_like(self.observations)
        self.actions = np.zeros((capacity, *example.shape), dtype=np.int64 if example.dtype.kind in "iub" else np.float32)
        self.bits = np.zeros(capacity, dtype=np.int64)  # constraint bits true in s
        self.next_bits = np.zeros(capacity, dtype=np.int64)  # ... and in s'
        self.next_labels = np.zeros(capacity, dtype=np.int64)  # label-set id of s'
        self.terminal = np.zeros(capacity, dtype=bool)  # the env ended the episode on entering s'
        self.episode = np.full(capacity, -1, dtype=np.int64)  # which exploration episode it came from
        self.size = 0
        self.position = 0

    def add(self, obs: Any, action: Any, bits: int, next_obs: Any, next_bits: int, next_label: int, terminal: bool,
            episode: int) -> None:
        i = self.position
        self.episode[i] = episode
        self.observations[i] = obs
        self.next_observations[i] = next_obs
        self.actions[i], self.bits[i], self.next_bits[i] = action, bits, next_bits
        self.next_labels[i], self.terminal[i] = next_label, terminal
        self.position = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)


#: How many episode starts :meth:`DeepGoalLearner.start_values` averages over (the first ones of a run).
START_PROBES = 16


def reached_goals(scalars: Mapping[str, Any], n_goals: int) -> np.ndarray:
    """The per-goal reach counts a learner state records (zeros for a state written before they were counted).

    Raises:
        ValueError: a count list of another length, or a count that is not a non-negative integer.
    """
    counts = scalars.get("reached")
    if counts is None:
        return np.zeros(n_goals, dtype=np.int64)
    if not isinstance(counts, list) or len(counts) != n_goals or not all(
        isinstance(n, int) and not isinstance(n, bool) and 0 <= n <= MAX_COUNT for n in counts
    ):
        raise ValueError(f"'reached' must list {n_goals} non-negative counts")
    return np.asarray(counts, dtype=np.int64)


def learned_provenance(learner: WorldValueLearner[Any], steps_requested: int | None, partial: bool) -> dict[str, Any]:
    """What a learner's primitives record of it besides the weights: goals, settings, counters, where it ran.

    Shared by deep q-learning and TD3 (:meth:`DeepGoalLearner.primitives`,
    :meth:`~smc.skills.td3.TD3GoalLearner.primitives`); each adds its own
    entries to ``training``.
    """
    rate = learner.steps / learner.wall_seconds if learner.wall_seconds > 0 else None
    return {
        "goals": learner.goals,
        "constraints": learner.constraints,
        "gamma": learner.config.gamma,
        "env": learner.fingerprint,
        "steps": learner.steps,
        "steps_requested": steps_requested if steps_requested is not None else learner.steps,
        "seed": learner.seed,
        "partial": partial,
        "hyperparameters": learner.config.to_json(),
        "training": {
            "updates": learner.updates,
            "episodes": learner.episodes,
            "wall_seconds": round(learner.wall_seconds, 3),
            "steps_per_second": None if rate is None else round(rate, 1),
            "reached": [int(n) for n in learner.reached],
            "device": str(learner.device),
            "torch": learner.torch.__version__,
        },
    }


#: What Adam keeps per parameter, saved by :meth:`WorldValueLearner.state` for ``--resume``.
_ADAM_MOMENTS = ("exp_avg", "exp_avg_sq", "step")


class _LearnerSettings(Protocol):
    """What :class:`WorldValueLearner` reads of a learner's settings (:class:`DQNConfig`, :class:`~smc.skills.td3.TD3Config`)."""

    @property
    def gamma(self) -> float: ...
    @property
    def threads(self) -> int: ...
    @property
    def episode_length(self) -> int: ...
    def to_json(self) -> dict[str, Any]: ...


SettingsT = TypeVar("SettingsT", bound=_LearnerSettings)
LearnerT = TypeVar("LearnerT", bound="WorldValueLearner[Any]")


class WorldValueLearner(ABC, Generic[SettingsT]):
    """What the DQN and TD3 learners of world value functions share: setup, the exploration loop, state, weights.

    Both learn every goal's ``Q_MAX`` and ``Q_MIN`` from one stream of
    goal-directed exploration and write the same resume state; they differ in
    their action spaces, networks and updates. The shared part is kept here,
    once, so that the two cannot drift apart in what a bundle records (reach
    counts, wall time, the resume state's layout) or in how their randomness
    is drawn. A learner reads the env's spaces (:meth:`_read_spaces`),
    builds its networks (:meth:`_build_networks`), names its Adams
    (:meth:`_adams`), and says how an episode starts, how an action is
    explored, how the env steps and when the networks learn (the hooks
    :meth:`run` calls).

    Args:
        purpose: what needs torch, named when it is missing.
        env, constraints, seed, device, label_sets, fingerprint: as for
            :class:`DeepGoalLearner`.
        config: the learner's settings.
    """

    online: Any
    """The networks that learn and act."""
    target: Any
    """Their slowly following copies, read by the targets."""

    def __init__(
        self,
        purpose: str,
        env: gymnasium.Env,
        constraints: Iterable[str],
        config: SettingsT,
        *,
        seed: int,
        device: str,
        label_sets: Sequence[frozenset[str]] | None,
        fingerprint: EnvFingerprint | None,
    ) -> None:
        torch = require_torch(purpose)
        self.torch = torch
        self.config = config
        self.device = resolve_device(device)
        self._read_spaces(env)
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
        # Labels are a function of the observation where the env has a model
        # (see the module docstring, point 4).
        self.table = GoalTable(self.space, self.label_sets, any_violated_set=model_of(env) is not None)
        self.goals = self.table.goals
        self._bit_table = torch.as_tensor(self.table.bits, device=self.device)
        self.replay: Replay | None = None
        self.steps = 0
        self.episodes = 0
        self.updates = 0
        self.wall_seconds = 0.0
        #: ``reached[g]``: exploration steps that entered a state where terminating reaches goal ``g``.
        self.reached = np.zeros(len(self.goals), dtype=np.int64)

    @property
    def n_goals(self) -> int:
        return len(self.goals)

    def _build_networks(self, build: Callable[[], Any]) -> None:
        """``online`` and ``target`` from ``build``, on the device: the target a copy of the online networks, in eval mode.

        Both are built, in that order, so that the torch seed draws the same initial weights for every learner.
        """
        self.online = build().to(self.device)
        self.target = build().to(self.device)
        self.target.load_state_dict(self.online.state_dict())
        self.target.eval()

    @abstractmethod
    def _read_spaces(self, env: gymnasium.Env) -> None:
        """Keep what the learner needs of the env's action and observation spaces, or raise an InputError for spaces
        it cannot learn (before anything else is checked or built)."""

    @abstractmethod
    def _adams(self) -> tuple[tuple[str, Any], ...]:
        """The learner's Adam optimisers, each with the prefix of its moments' names in :meth:`state`."""

    def _hindsight(self, index: np.ndarray, violated: np.ndarray, steps: int) -> np.ndarray:
        """``(B, G)`` lower bounds on ``Q_MAX`` from what the stored episodes went on to reach (point 6).

        Terminating ``k + 1`` steps after the replayed ``(s, a)`` at the goal
        the episode was then in (its labels, and the violated set ``c``
        stepped along the stored steps from the drawn one) would have earned
        ``gamma**(k + 1)``, so the optimal value is at least that; -inf where
        no goal was met within ``steps`` steps of the same episode. Exact in
        deterministic envs; where transitions are random a lucky episode can
        overstate it (set the learner's ``hindsight_steps`` to 0 for those).

        All ``steps`` look-aheads of the batch at once, as ``(B, K)`` arrays:
        a few array operations whatever ``K``, so that TD3 can look a whole
        exploration episode ahead for the price DQN's eight steps cost
        step by step. ``c`` is stepped once with the union of the labels
        entered, which :meth:`~smc.skills.goals.ConstraintSpace.step` (an OR
        of the state entered) gives exactly.
        """
        replay = self.replay
        assert replay is not None
        b = len(index)
        bound = np.full((b, self.n_goals), -np.inf, dtype=np.float32)
        span = min(steps, self.config.episode_length, replay.size)
        if span == 0:
            return bound
        ahead = np.arange(span)
        j = (index[:, None] + ahead) % replay.capacity  # (B, K): the k-th stored step after each
        # Never past the newest step, where the ring holds the oldest (of the same episode where it is the longer).
        newer = (replay.position - 1 - index) % replay.capacity
        same = (replay.episode[j] == replay.episode[index][:, None]) & (ahead <= newer[:, None])
        ended_before = np.zeros_like(same)
        ended_before[:, 1:] = np.logical_or.accumulate(replay.terminal[j[:, :-1]], axis=1)
        alive = np.logical_and.accumulate(same, axis=1) & ~ended_before
        c = self.space.step(violated[:, None], replay.bits[j], np.bitwise_or.accumulate(replay.next_bits[j], axis=1))
        own = self.table.own[replay.next_labels[j], c]
        hit = alive & (own >= 0)
        rows, ks = np.nonzero(hit)
        values = (self.config.gamma ** (ahead + 1)).astype(np.float32)
        np.maximum.at(bound, (rows, own[rows, ks]), values[ks])
        return bound

    # -- exploring ------------------------------------------------------------

    @abstractmethod
    def _start_episode(self) -> tuple[Any, int, int]:
        """Reset the env (its seed drawn from ``self.rng``): ``(observation, violated set, constraint bits)``."""

    @abstractmethod
    def _explore(self, obs: Any, violated: int, goal: int, total: int) -> Any:
        """The exploration action towards ``goal`` after ``self.steps`` of a ``total``-step run."""

    def _goal_after(self, goal: int | None, violated: int) -> int:
        """The goal to explore towards from violated set ``violated``, ``goal`` being the one pursued so far (None at an
        episode's start and once it is reached).

        Here a goal is drawn uniformly from every goal and kept until reached (the deep q-learner's rule);
        :class:`~smc.skills.td3.TD3GoalLearner` can draw rarely reached goals more often.
        """
        return int(self.rng.integers(self.n_goals)) if goal is None else goal

    @abstractmethod
    def _step(self, action: Any, violated: int, bits: int) -> tuple[Any, int, int, int, bool, bool]:
        """Step the env: ``(observation, violated set, constraint bits, label-set id, terminated, truncated)``."""

    @abstractmethod
    def _learn(self, total: int) -> None:
        """Update the networks if the schedule says so, after ``self.steps`` of a ``total``-step run."""

    def run(
        self: LearnerT,
        steps: int,
        *,
        on_episode: Callable[[LearnerT], bool | None] | None = None,
        should_stop: Callable[[], bool] | None = None,
    ) -> None:
        """Explore and learn until ``self.steps`` reaches ``steps`` (a total, not an increment).

        Every episode explores towards a goal drawn at random
        (:meth:`_goal_after`), switching to another when it is reached.
        ``on_episode`` is called after every exploration episode (True
        stops); ``should_stop`` is polled before every step (Ctrl-C).
        """
        started = time.perf_counter()
        try:
            while self.steps < steps:
                obs, violated, bits = self._start_episode()
                replay = self.replay
                assert replay is not None
                goal = self._goal_after(None, violated)
                self.episodes += 1
                for _ in range(self.config.episode_length):
                    if self.steps >= steps or (should_stop is not None and should_stop()):
                        return
                    action = self._explore(obs, violated, goal, steps)
                    next_obs, next_violated, next_bits, next_label, terminated, truncated = self._step(action, violated, bits)
                    replay.add(obs, action, bits, next_obs, next_bits, next_label, bool(terminated), self.episodes)
                    self.steps += 1
                    self._learn(steps)
                    own = self.table.own[next_label, next_violated]
                    if own >= 0:
                        self.reached[own] += 1
                    goal = self._goal_after(None if own == goal else goal, next_violated)
                    if terminated or truncated:
                        break
                    obs, violated, bits = next_obs, next_violated, next_bits
                # Counted before the callback, which writes checkpoints: theirs must say how long they took.
                now = time.perf_counter()
                self.wall_seconds, started = self.wall_seconds + now - started, now
                if on_episode is not None and on_episode(self):
                    return
        finally:
            self.wall_seconds += time.perf_counter() - started

    # -- saving and resuming --------------------------------------------------

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """What ``--resume`` needs besides the weights: ``(tensors, scalars)``.

        Tensors: the target networks (``target.*``) and the moments of each
        Adam (``PREFIX.N.exp_avg``, ``PREFIX.N.exp_avg_sq``, ``PREFIX.N.step``,
        by parameter order; the prefixes of :meth:`_adams`). Scalars: counters,
        the label sets, the settings and the generator state. The replay
        buffer is not kept (it would be hundreds of MB of images): a resumed
        run refills it for ``learning_starts`` steps before updating again, so
        it continues the same schedule but is not bit-identical to an
        uninterrupted one.
        """
        tensors = {f"target.{name}": t.detach().cpu().numpy() for name, t in self.target.state_dict().items()}
        for prefix, optimizer in self._adams():
            for index, entry in optimizer.state_dict()["state"].items():
                for key in _ADAM_MOMENTS:
                    tensors[f"{prefix}.{index}.{key}"] = entry[key].detach().cpu().numpy().astype(np.float32).reshape(
                        entry[key].shape)
        scalars = {
            "version": 1,
            "config": self.config.to_json(),
            "constraints": list(self.constraints),
            "fingerprint": self.fingerprint.digest,
            "label_sets": [sorted(labels) for labels in self.label_sets],
            "seed": self.seed,
            "steps": self.steps,
            "episodes": self.episodes,
            "updates": self.updates,
            "wall_seconds": self.wall_seconds,
            "reached": [int(n) for n in self.reached],
            "rng": self.rng.bit_generator.state,
        }
        return tensors, scalars

    @classmethod
    @abstractmethod
    def _from_state(cls: type[LearnerT], env: gymnasium.Env, scalars: dict[str, Any], *, device: str,
                    where: str) -> LearnerT:
        """A fresh learner with the settings, label sets and seed :meth:`state` recorded, checked against ``env``.

        Raises ValueError (or KeyError, TypeError, InputError) where the state is not this learner's.
        """

    @classmethod
    def restore(
        cls: type[LearnerT], env: gymnasium.Env, weights: dict[str, np.ndarray], tensors: dict[str, np.ndarray],
        scalars: dict[str, Any], *, device: str = "cpu", where: str = "learner.json",
    ) -> LearnerT:
        """A learner continuing from :meth:`state` and the bundle's weights (checked against ``env``)."""
        torch = require_torch("--resume")
        try:
            learner = cls._from_state(env, scalars, device=device, where=where)
            learner.rng.bit_generator.state = scalars["rng"]
            learner.steps, learner.episodes = int(scalars["steps"]), int(scalars["episodes"])
            learner.updates, learner.wall_seconds = int(scalars["updates"]), float(scalars["wall_seconds"])
            learner.reached = reached_goals(scalars, learner.n_goals)
            learner.online.load_state_dict({n: torch.from_numpy(a.copy()) for n, a in weights.items()})
            learner.target.load_state_dict(
                {n.removeprefix("target."): torch.from_numpy(a.copy()) for n, a in tensors.items() if n.startswith("target.")}
            )
            for prefix, optimizer in learner._adams():
                state = optimizer.state_dict()
                for index in range(len(state["param_groups"][0]["params"])):
                    if f"{prefix}.{index}.step" in tensors:
                        state["state"][index] = {key: torch.from_numpy(tensors[f"{prefix}.{index}.{key}"].copy())
                                                 for key in _ADAM_MOMENTS}
                optimizer.load_state_dict(state)
        except (KeyError, TypeError, ValueError, AttributeError, RuntimeError, InputError) as error:
            # InputError: a setting out of its bounds (the configs, the network specs)
            message = error.message if isinstance(error, InputError) else str(error)
            raise FormatError(f"learner state cannot be resumed: {message}", file=where) from None
        return learner

    # -- results --------------------------------------------------------------

    def weights(self) -> dict[str, np.ndarray]:
        """The online networks' parameters as float32 arrays (what a bundle's weights file holds)."""
        return {name: t.detach().cpu().numpy().astype(np.float32) for name, t in self.online.state_dict().items()}


class DeepGoalLearner(WorldValueLearner[DQNConfig]):
    """Learns deep ``Q_MAX`` and ``Q_MIN`` for every goal from one stream of experience.

    Args:
        env: a labelled env with a ``Discrete`` action space.
        constraints: the constraint propositions ``C``.
        config: hyper-parameters.
        seed: seeds the learner (numpy, torch and through them every reset).
        device: ``cpu``, ``cuda`` or ``auto``.
        network: the architecture (default: :func:`~smc.skills.networks.choose_network`).
        label_sets: the achievable label sets (default: :func:`discover_label_sets`).
    """

    def __init__(
        self,
        env: gymnasium.Env,
        constraints: Iterable[str] = (),
        config: DQNConfig | None = None,
        *,
        seed: int = 0,
        device: str = "cpu",
        network: NetworkSpec | None = None,
        label_sets: Sequence[frozenset[str]] | None = None,
        fingerprint: EnvFingerprint | None = None,
    ) -> None:
        super().__init__("deep q-learning", env, constraints, config or DQNConfig(), seed=seed, device=device,
                         label_sets=label_sets, fingerprint=fingerprint)
        torch = self.torch
        self.device_name = device
        self.primitive = TaskPrimitive(env, self.constraints)
        self._reachable = self.table.reachable
        self._own = self.table.own
        space = env.observation_space
        check_replay_size(self.config.buffer_capacity, int(np.prod(space.shape or (1,))) * np.dtype(space.dtype or np.int64).itemsize)
        self.spec = network or choose_network(
            env.observation_space, constraints=len(self.constraints), goals=len(self.goals),
            actions=self.n_actions, hidden=self.config.hidden, geometry=view_geometry_of(env),
            kind=self.config.network, gamma=self.config.gamma,
        )
        self._build_networks(lambda: build_pair(self.spec, torch))
        # fused: one kernel for the whole parameter set, measured 1.5x faster per update on a CPU
        self.learning_rate = self.config.learning_rate or LEARNING_RATES[self.spec.kind]
        self.optimizer = torch.optim.Adam(self.online.parameters(), lr=self.learning_rate, fused=True)
        self.losses: list[float] = []
        self._starts: list[tuple[Any, int]] = []  # the first START_PROBES episode starts, for start_values

    def _read_spaces(self, env: gymnasium.Env) -> None:
        if not isinstance(env.action_space, gymnasium.spaces.Discrete):
            raise InputError(
                f"deep q-learning needs a Discrete action space, got {env.action_space}",
                hint="continuous actions are learned by TD3 world value functions (smc.skills.td3.TD3GoalLearner; "
                "smc train --learner td3)",
            )
        self.n_actions = int(env.action_space.n)

    def _adams(self) -> tuple[tuple[str, Any], ...]:
        return (("adam", self.optimizer),)

    def start_values(self) -> np.ndarray | None:
        """Per goal, the greedy ``Q_MAX`` averaged over the run's first episode starts (None before any episode).

        The value a skill machine acts on where it begins: sampled along
        training, how much it still moves says whether the networks have
        settled (a goal never reached keeps whatever its targets bootstrap).
        """
        if not self._starts:
            return None
        torch = self.torch
        with torch.inference_mode():
            inputs = encode_observations(self.spec, np.stack([np.asarray(o) for o, _ in self._starts]), torch, self.device)
            values = self.online.q_max(inputs, self._bit_table[[c for _, c in self._starts]])  # (N, G, A)
        return values.max(dim=2).values.mean(dim=0).cpu().numpy().astype(np.float64)

    # -- acting ---------------------------------------------------------------

    def epsilon(self, total: int) -> float:
        """The exploration rate after ``self.steps`` of a ``total``-step run."""
        config = self.config
        decay = max(1.0, config.epsilon_fraction * total)
        share = min(1.0, self.steps / decay)
        return config.epsilon_start + share * (config.epsilon_end - config.epsilon_start)

    def _anneal(self, total: int) -> None:
        """Set Adam's step size for ``self.steps`` of a ``total``-step run (linear decay)."""
        anneal(self.optimizer, self.learning_rate, self.config.learning_rate_final, self.steps, total)

    def _greedy(self, observation: Any, violated: int, goal: int) -> int:
        torch = self.torch
        with torch.inference_mode():
            inputs = encode_observations(self.spec, np.asarray(observation)[None], torch, self.device)
            values = self.online.q_max(inputs, self._bit_table[[violated]])[0, goal]
        return int(values.argmax())

    # -- learning -------------------------------------------------------------

    def _update(self) -> float:
        torch = self.torch
        replay = self.replay
        assert replay is not None
        config = self.config
        index = self.rng.integers(replay.size, size=config.batch_size)
        labelled = np.flatnonzero(replay.next_labels[: replay.size] != self.table.empty_label) if config.labelled_share else ()
        if len(labelled):
            count = int(round(config.labelled_share * config.batch_size))
            index[:count] = labelled[self.rng.integers(len(labelled), size=count)]
        bits, next_bits = replay.bits[index], replay.next_bits[index]
        violated = self.table.sample_violated(self.rng, config.batch_size, bits)
        next_violated = self.space.step(violated, bits, next_bits)
        own = self._own[replay.next_labels[index], next_violated]  # (B,)
        device = self.device
        obs = encode_observations(self.spec, replay.observations[index], torch, device)
        next_obs = encode_observations(self.spec, replay.next_observations[index], torch, device)
        c_in, c_next = self._bit_table[violated], self._bit_table[next_violated]
        live = torch.as_tensor(self._reachable[violated], device=device)  # (B, G): only these are fitted
        live_next = torch.as_tensor(self._reachable[next_violated], device=device)
        actions = torch.as_tensor(replay.actions[index], device=device)
        terminal = torch.as_tensor(replay.terminal[index], device=device)[:, None]
        own_goal = torch.as_tensor(own, device=device)
        hindsight = torch.as_tensor(self._hindsight(index, violated, config.hindsight_steps), device=device)
        loss: Any = 0.0
        for name, reward in (("q_max", R_MAX), ("q_min", R_MIN)):
            if name in self.online.derived:  # computed from the other network (a VIN's Q_MIN), nothing to fit
                continue
            with torch.no_grad():
                # Double DQN: the online network picks the action, the target network values it,
                # which keeps the max over noisy estimates from inflating every bootstrapped value.
                greedy = getattr(self.online, name)(next_obs, c_next).argmax(dim=2, keepdim=True)
                best_next = getattr(self.target, name)(next_obs, c_next).gather(2, greedy).squeeze(2)
                target = self.table.targets(torch, own_goal, terminal, best_next, live_next, reward, config.gamma)
                if name == "q_max":
                    target = torch.maximum(target, hindsight)
            values = getattr(self.online, name)(obs, c_in)  # (B, G, A)
            chosen = values.gather(2, actions[:, None, None].expand(-1, self.n_goals, 1)).squeeze(2)
            errors = torch.nn.functional.smooth_l1_loss(chosen, target, reduction="none")
            loss = loss + (errors * live).sum() / live.sum().clamp(min=1)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(self.online.parameters(), config.max_grad_norm)
        self.optimizer.step()
        self.updates += 1
        if self.updates % config.target_update_every == 0:
            self.target.load_state_dict(self.online.state_dict())
        return float(loss.detach())

    # -- exploring (the hooks of WorldValueLearner.run) ------------------------

    def _start_episode(self) -> tuple[Any, int, int]:
        (obs, violated), info = self.primitive.reset(seed=int(self.rng.integers(2**31)))
        label = self.table.label_id(frozenset(info["labels"]))
        bits = self.space.bits(self.label_sets[label])
        if self.replay is None:
            self.replay = Replay(self.config.buffer_capacity, np.asarray(obs))
        if len(self._starts) < START_PROBES:
            self._starts.append((np.asarray(obs).copy(), int(violated)))
        return obs, violated, bits

    def _explore(self, obs: Any, violated: int, goal: int, total: int) -> int:
        if self.rng.random() < self.epsilon(total):
            return int(self.rng.integers(self.n_actions))
        return self._greedy(obs, violated, goal)

    def _step(self, action: int, violated: int, bits: int) -> tuple[Any, int, int, int, bool, bool]:
        # The task primitive keeps the violated set and the constraint bits itself.
        (next_obs, next_violated), _, terminated, truncated, info = self.primitive.step(action)
        next_label = self.table.label_id(frozenset(info["labels"]))
        next_bits = self.space.bits(self.label_sets[next_label])
        return next_obs, next_violated, next_bits, next_label, terminated, truncated

    def _learn(self, total: int) -> None:
        if self.steps >= self.config.learning_starts and self.steps % self.config.train_every == 0:
            self._anneal(total)
            loss = self._update()
            if self.updates % 100 == 0:
                self.losses.append(loss)

    # -- saving and resuming --------------------------------------------------

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """What ``--resume`` needs besides the weights (:meth:`WorldValueLearner.state`), and the network's spec.

        Adam's moments are ``adam.N.*``.
        """
        tensors, scalars = super().state()
        return tensors, {**scalars, "network": self.spec.to_json()}

    @classmethod
    def _from_state(cls, env: gymnasium.Env, scalars: dict[str, Any], *, device: str, where: str) -> DeepGoalLearner:
        hidden = scalars["config"].get("hidden")
        config = DQNConfig(**{**scalars["config"], "hidden": None if hidden is None else tuple(hidden)})
        network = scalars["network"]
        spec = NetworkSpec.from_json(network, where, version=2 if isinstance(network, dict) and "gamma" in network else 1)
        label_sets = [frozenset(names) for names in scalars["label_sets"]]
        learner = cls(env, scalars["constraints"], config, seed=int(scalars["seed"]), device=device,
                      network=spec, label_sets=label_sets)
        if scalars.get("version") != 1 or scalars["fingerprint"] != learner.fingerprint.digest:
            raise ValueError("it belongs to another env or another version of smc")
        return learner

    # -- results --------------------------------------------------------------

    def primitives(self, *, steps_requested: int | None = None, partial: bool = False) -> NetworkPrimitives:
        """What has been learned so far, ready to run or to save."""
        provenance = learned_provenance(self, steps_requested, partial)
        provenance["training"] |= {
            "learning_rate": self.learning_rate,
            "final_loss": None if not self.losses else self.losses[-1],
        }
        return NetworkPrimitives(self.spec, self.weights(), method="dqn", **provenance)
