"""Goal-oriented TD3 world value functions, for envs with continuous actions (thesis 9.2, Safety Gym).

The continuous counterpart of :class:`~smc.skills.deep.DeepGoalLearner`.
A ``max`` over a ``Box`` of actions cannot be taken by enumeration, so each
world value function (``Q_MAX`` and ``Q_MIN``) is learned as Twin Delayed
DDPG (Fujimoto, van Hoof and Meger 2018) learns one Q-function: a critic
pair and an actor whose action stands in for the ``max``. What is kept from
the deep learner, unchanged and shared (:class:`~smc.skills.deep.GoalTable`,
:class:`~smc.skills.deep.Replay`, and the setup, exploration loop, resume
state and weights of :class:`~smc.skills.deep.WorldValueLearner`):

1. the goals (achievable label sets times violated sets), which goals each
   violated set ``c`` can still reach, and the violated-set update
   ``c' = c | (l' & C)`` (:meth:`~smc.skills.goals.ConstraintSpace.step`);
2. the one-step targets: terminating pays ``R`` at the goal's own
   ``(s', c')`` and the penalty elsewhere, where the env ends the episode
   that is the target, else ``gamma`` times the better of terminating and
   going on; goals out of reach are not fitted;
3. all-goal relabelling with counterfactual violated sets: every replayed
   transition teaches every goal, and each is paired with a fresh ``c``;
4. hindsight lower bounds on ``Q_MAX``'s targets from the goals the stored
   episode went on to reach, here a whole exploration episode ahead
   (``hindsight_steps``).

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
Gaussian noise, switching goal when it is reached (optionally also when it
is out of reach, rarely reached goals drawn more often:
:attr:`TD3Config.goal_draw`). Randomness comes from one seeded numpy
generator (the torch seed only draws the initial weights).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np

from smc.errors import FormatError, InputError, LimitError
from smc.limits import (
    MAX_ACTIONS,
    MAX_CONSTRAINTS,
    MAX_EPISODE_STEPS,
    MAX_GOALS,
    MAX_LAYERS,
    MAX_OBSERVATIONS,
    MAX_WIDTH,
    check_range,
)
from smc.skills.deep import (
    UNREACHABLE,
    LearnedPrimitives,
    Replay,
    WorldValueLearner,
    anneal,
    learned_provenance,
    reachable_goals,
)
from smc.skills.goals import R_MAX, R_MIN
from smc.skills.protocol import EnvFingerprint
from smc.skills.task_primitive import labels_of_info
from smc.skills.torch_support import require_torch, resolve_device

__all__ = [
    "GOAL_DRAWS",
    "WVF_NAMES",
    "ActorCriticPrimitives",
    "ActorCriticSpec",
    "TD3Config",
    "TD3GoalLearner",
    "build_actor_critics",
    "goal_rows",
]

#: The ways exploration can pick its goal (:attr:`TD3Config.goal_draw`).
GOAL_DRAWS = ("uniform", "rare")

#: The two world value functions, each with its terminal reward at the intended goal.
WVF_NAMES: dict[str, float] = {"q_max": R_MAX, "q_min": R_MIN}


@dataclass(frozen=True)
class TD3Config:
    """Hyper-parameters of :class:`TD3GoalLearner` (TD3's own defaults unless noted).

    The networks, batch and update rate are sized for a CPU, not TD3's own
    (MLPs of 256-256, batches of 256, an update every step): each update
    runs ``batch_size x G`` rows (every transition relabelled for every goal,
    ``G = 9`` on safety-gym) through six networks and back, so at TD3's sizes
    one update took 145 ms on one core of the 2-core development machine and
    the acceptance budget of safety-gym (5e5 env steps in 60 CPU-minutes)
    was out of reach by a factor of 20. At 64-64 units, 64 transitions and
    an update every 2 env steps, an update takes about 8 ms there and 5e5
    steps about 45 CPU-minutes (env stepping and acting included). Fewer
    goal rows were not an option: the batch is subsampled, never the goals.
    """

    gamma: float = 0.97
    """Discount; TD3's own (and the skill-machines reference's) is 0.99. It sets the critics' action gaps: one step of
    progress toward a goal is worth about ``(1 - gamma) x Q``, 0.009 near a safety-gym goal at 0.99, and where a 0.99
    bundle stalled on task 1 its critic's values over the whole action box spanned 0.005-0.028. On safety-gym (5e5
    steps, seed 0) 0.97 took Table 9.3's zero-shot success from 96, 81, 73, 95, 78, 100% to 97, 90, 73, 90, 82, 99%
    (the shipped bundle), though at 1.2-3.7x the yardstick's steps against 1.2-1.9x; 0.95 gave the shortest episodes
    of any bundle but 88, 70, 57, 81, 67, 88% (seed 1: 90, 77, 55, 76, 67, 90%, against 75, 69, 51, 43, 72, 94% at
    0.99). At seed 1, 0.97 scored 82, 74, 57, 71, 70, 97% against 75, 69, 51, 43, 72, 94% at 0.99, higher on five
    tasks of six (at seed 0 on three, one equal): a mean over the six of 75 against 67% (seed 0: 89 against 87%),
    though the seeds' spread (10-20 points) is as large as the effect."""
    actor_learning_rate: float = 3e-4
    """Adam's step size for the actors."""
    critic_learning_rate: float = 3e-4
    """Adam's step size for the critics."""
    learning_rate_final: float = 0.1
    """Both step sizes at the end of the run, as a share of their start; they decay linearly over the
    run (1 is TD3's constant rate; a tenth, as the deep q-learner decays). Values an executor compares
    must have stopped moving: on the reach task of tests/skills/test_td3.py a constant 3e-3 left the
    critics' values wandering by 0.05, and on safety-gym at a constant 3e-4 task 1's zero-shot success
    swung from 15% at the 100,000-step checkpoint to 80% at 150,000 (seed 0)."""
    batch_size: int = 64
    """Transitions per update (each teaches every goal, so ``batch_size x G`` rows; TD3's 256 is 4x the cost)."""
    buffer_capacity: int = 200_000
    """Transitions the replay buffer keeps."""
    learning_starts: int = 5_000
    """Env steps of uniformly random actions before the first update."""
    train_every: int = 2
    """Env steps between critic updates (TD3's 1 doubles the cost; the replay ratio is then 64 / 2 per step)."""
    policy_delay: int = 2
    """Critic updates per actor (and target network) update."""
    tau: float = 0.005
    """Polyak averaging rate of the target networks."""
    exploration_noise: float = 0.2
    """Standard deviation of the Gaussian added to the acting actor, as a share of the action half-range (the
    skill-machines reference's 0.2 for safety-gym, against TD3's 0.1: the goals are sparse and far apart)."""
    policy_noise: float = 0.2
    """Standard deviation of the target policy smoothing noise, as a share of the action half-range."""
    noise_clip: float = 0.5
    """Bound on the smoothing noise, as a share of the action half-range."""
    episode_length: int = 200
    """Exploration steps before the env is reset."""
    hindsight_steps: int = 200
    """How far ahead in a stored episode goals reached are read as lower bounds on ``Q_MAX``'s targets, as the deep
    q-learner's ``hindsight_steps`` (0: plain TD3 targets). A whole exploration episode by default: safety-gym's goals
    lie tens of steps apart, where one-step bootstrapping alone carries a sparse reward back slowly. Exact where the
    env is deterministic (MuJoCo is); set 0 where it is not."""
    hidden: tuple[int, ...] = (64, 64)
    """Widths of the actors' and critics' hidden layers (TD3's 256-256 costs 18x per update on a CPU). 128-128 adds
    7.5 ms per update (25,000 safety-gym steps, 10,000 updates: 182 s of CPU against 108 s, one core); with an update
    every 3 steps to stay within safety-gym's 60 CPU-minutes (it took 48) it scored 84, 75, 54, 67, 57, 96% on Table
    9.3 (seed 0), below 64-64's 96, 81, 73, 95, 78, 100% at gamma 0.99."""
    goal_heads: bool = True
    """Whether each actor and critic ends in one output per goal, the goal's own read off by its one-hot (which
    stays an input). With the goal an input only, a goal changes just the first layer's biases. On safety-gym
    (5e5 steps) heads at seed 0 took Table 9.3's zero-shot success from 87, 85, 66, 86, 76, 95% to 96, 81, 73, 95,
    78, 100% (the bundle shipped before gamma 0.97), but seeds 1 and 2 scored 75, 69, 51, 43, 72, 94% and 75, 69, 49, 52, 76, 100%,
    against 89, 82, 49, 81, 64, 100% for seed 1 without heads: the seeds' spread is larger than the heads' effect,
    which is unproven. They cost 7.7% more parameters and about a tenth more CPU time (40 CPU-minutes against
    36-37). True stays the default because the shipped bundle's recipe is the default command. False is the
    architecture of bundles made before heads existed."""
    goal_draw: str = "uniform"
    """How exploration picks the goal it heads for. ``uniform``: any goal, equally likely, kept until reached (the deep
    q-learner's rule). ``rare``: only a goal the violated set can still reach, drawn half uniformly and half in
    proportion to ``1 / sqrt(1 + n)`` for a goal reached ``n`` times so far, and drawn again as soon as the pursued goal
    is out of reach. Uniform draws spend episodes on goals put out of reach by the first step into a constraint, and
    on safety-gym (seed 0, 5e5 steps) reached the goal of a button inside a blue region 9,727 times against 235,694
    for the empty one. Rare draws did not help there: over seeds 0, 1 and 2 Table 9.3's zero-shot success averaged
    71, 67, 55, 65, 71, 97% against uniform draws' 82, 73, 58, 63, 75, 98% (seed 0 alone: 95, 89, 73, 95, 79, 98%
    with ``G !blue`` never broken, against the then-shipped bundle's 96, 81, 73, 95, 78, 100% and 11%, but at 1.6-2.4x
    the yardstick's steps), and the goal of a button inside blue was still reached only about 10,000 times: the
    draws aim exploration at it, the actor does not get there more often. So uniform stays the default."""
    action_smoothness: float = 0.0
    """Weight of a penalty on each actor's change of action between a replayed observation and the next (squared,
    as a share of the action half-range, summed over action dimensions), added to the actor's loss: the temporal term
    of CAPS (Mysore et al. 2021). A deterministic actor that reads its own velocity can settle into a cycle of period
    two, turning full left and full right on alternate steps and going nowhere; the penalty prices that chatter,
    while the small step-to-step changes of steady driving cost next to nothing. On safety-gym (5e5 steps, seed 0,
    gamma 0.97) 0.02 took every one of Table 9.3's six tasks within 1.5x of the yardstick's steps (1.26-1.44x, against
    1.22-3.68x without) and ``G !blue`` on task 2 to 5% broken (7% without), but zero-shot success on tasks 3-5 fell
    from 73, 90, 82% to 51, 86, 61% (tasks 1, 2, 6: 98, 90, 98% against 97, 90, 99%); 0.005 scored 80, 75, 49, 62, 67,
    98%. It prices the rarely reached goals' chatter as dearly as the others' while their critics' action gaps are
    smaller. Over seeds 0-2 0.02 averaged 76% success over the six tasks against 82% without (seed 1 gained, seed 2
    lost on five tasks), so 0 stays the default and the shipped bundle's recipe."""
    threads: int = 1
    """``torch.set_num_threads`` on a CPU (1: a second thread on a shared 2-core machine was measured slower)."""

    def __post_init__(self) -> None:
        if not 0.0 < self.gamma < 1.0:
            raise InputError(f"gamma must be strictly between 0 and 1, got {self.gamma}")
        for name in ("batch_size", "buffer_capacity", "train_every", "policy_delay", "episode_length", "threads"):
            if getattr(self, name) < 1:
                raise InputError(f"{name.replace('_', ' ')} must be positive, got {getattr(self, name)}")
        check_range("hindsight steps", self.hindsight_steps, 0, MAX_EPISODE_STEPS)
        if self.actor_learning_rate <= 0 or self.critic_learning_rate <= 0 or self.learning_starts < 0:
            raise InputError("learning rates must be positive and learning starts non-negative")
        if not 0.0 < self.learning_rate_final <= 1.0:
            raise InputError(f"final learning rate share must be in (0, 1], got {self.learning_rate_final}")
        if not 0.0 < self.tau <= 1.0:
            raise InputError(f"tau must be in (0, 1], got {self.tau}")
        if min(self.exploration_noise, self.policy_noise, self.noise_clip) < 0:
            raise InputError("noise scales must be non-negative")
        if self.action_smoothness < 0:
            raise InputError(f"action smoothness must be non-negative, got {self.action_smoothness}")
        if self.goal_draw not in GOAL_DRAWS:
            raise InputError(f"goal draw must be one of {', '.join(GOAL_DRAWS)}, got {self.goal_draw!r}")
        if not self.hidden or min(self.hidden) < 1:
            raise InputError(f"hidden widths must be positive, got {self.hidden}")

    def to_json(self) -> dict[str, Any]:
        data = dataclasses.asdict(self)
        data["hidden"] = list(self.hidden)
        return data


def build_actor_critics(
    torch: Any, features: int, low: np.ndarray, high: np.ndarray, hidden: Sequence[int], heads: int = 0
) -> Any:
    """Both world value functions' actors and twin critics, as one module (``q_max.*``, ``q_min.*``).

    ``features`` is the width of the rows they read: the observation, the
    violated set's bits and the goal's one-hot. An actor maps a row to an
    action in ``[low, high]`` (``tanh``, scaled); a critic maps a row and an
    action to ``(Q1, Q2)``. ``heads`` (the number of goals, or 0 for none):
    every network has one output (an action, a value) per goal and a row
    reads the one its goal's one-hot, the row's last ``heads`` features,
    picks (:attr:`TD3Config.goal_heads`).
    """
    nn = torch.nn
    actions = len(low)
    outputs = max(1, heads)

    def pick(out: Any, rows: Any) -> Any:
        """Each row's goal's own output: ``(N, outputs * width)`` to ``(N, width)``."""
        return (out.view(out.shape[0], heads, -1) * rows[:, -heads:, None]).sum(1)

    def mlp(inputs: int, outputs: int) -> Any:
        layers: list[Any] = []
        for width in hidden:
            layers += [nn.Linear(inputs, width), nn.ReLU()]
            inputs = width
        return nn.Sequential(*layers, nn.Linear(inputs, outputs))

    class Actor(nn.Module):  # type: ignore[name-defined]
        def __init__(self) -> None:
            super().__init__()
            self.body = mlp(features, actions * outputs)
            # Not in the state dict: the action box is the bundle's ``actions`` field, not a tensor to keep.
            self.register_buffer("middle", torch.as_tensor((high + low) / 2, dtype=torch.float32), persistent=False)
            self.register_buffer("spread", torch.as_tensor((high - low) / 2, dtype=torch.float32), persistent=False)

        def forward(self, rows: Any) -> Any:
            out = self.body(rows)
            return self.middle + self.spread * torch.tanh(pick(out, rows) if heads else out)

    class Critic(nn.Module):  # type: ignore[name-defined]
        def __init__(self) -> None:
            super().__init__()
            self.q1 = mlp(features + actions, outputs)
            self.q2 = mlp(features + actions, outputs)

        def value(self, network: Any, rows: Any, action: Any) -> Any:
            """One of the twins' values of ``action`` in each row, ``(N,)``."""
            out = network(torch.cat([rows, action], dim=1))
            return (out * rows[:, -heads:]).sum(1) if heads else out.squeeze(1)

        def forward(self, rows: Any, action: Any) -> tuple[Any, Any]:
            return self.value(self.q1, rows, action), self.value(self.q2, rows, action)

    class WorldValueFunction(nn.Module):  # type: ignore[name-defined]
        def __init__(self) -> None:
            super().__init__()
            self.actor = Actor()
            self.critic = Critic()

    return nn.ModuleDict({name: WorldValueFunction() for name in WVF_NAMES})


@dataclass(frozen=True)
class ActorCriticSpec:
    """The actors and critics of :func:`build_actor_critics` as plain data (it goes into the bundle manifest).

    Attributes:
        observation_size: the width of the (rank-1 ``Box``) observation.
        constraints: how many violated-constraint bits are inputs.
        goals: ``G``, whose one-hots are inputs.
        hidden: the hidden widths of every actor and critic (none: linear).
        low, high: the action box, one bound per action dimension.
        goal_heads: one output per goal (:attr:`TD3Config.goal_heads`); a
            manifest without the field is a bundle made before heads, without them.
    """

    observation_size: int
    constraints: int
    goals: int
    hidden: tuple[int, ...]
    low: tuple[float, ...]
    high: tuple[float, ...]
    goal_heads: bool = False

    def __post_init__(self) -> None:
        # Every size within smc.limits, as network specs are bounded: a manifest is a file anyone can write,
        # and the actors and critics it describes are allocated and run.
        if len(self.hidden) > MAX_LAYERS or len(self.low) > MAX_ACTIONS:
            raise LimitError(f"actors and critics have at most {MAX_LAYERS} hidden layers and {MAX_ACTIONS} action "
                             f"dimensions, got {len(self.hidden)} and {len(self.low)}")
        check_range("observation_size", self.observation_size, 1, MAX_OBSERVATIONS)
        check_range("constraints", self.constraints, 0, MAX_CONSTRAINTS)
        check_range("goals", self.goals, 1, MAX_GOALS)
        for width in self.hidden:
            check_range("hidden widths", width, 1, MAX_WIDTH)
        if not self.low or len(self.low) != len(self.high):
            raise InputError(f"the action box needs as many lower as upper bounds, got {len(self.low)} and {len(self.high)}")
        if not all(np.isfinite(lo) and np.isfinite(hi) and lo < hi for lo, hi in zip(self.low, self.high)):
            raise InputError(f"the action box must be bounded with low < high, got {list(self.low)} .. {list(self.high)}")

    @property
    def actions(self) -> int:
        """The action's dimension."""
        return len(self.low)

    @property
    def features(self) -> int:
        """The width of a row: observation, violated bits, goal one-hot."""
        return self.observation_size + self.constraints + self.goals

    @property
    def heads(self) -> int:
        """:func:`build_actor_critics`' ``heads``: the goals if each has its own outputs, else 0."""
        return self.goals if self.goal_heads else 0

    def network_json(self) -> dict[str, Any]:
        """The manifest's ``network`` field."""
        return {"kind": "td3", "observation_size": self.observation_size, "constraints": self.constraints,
                "goals": self.goals, "hidden": list(self.hidden), "goal_heads": self.goal_heads}

    def actions_json(self) -> dict[str, Any]:
        """The manifest's ``actions`` field: the ``Box`` the actors act in."""
        return {"shape": [self.actions], "low": list(self.low), "high": list(self.high)}

    @classmethod
    def from_json(cls, network: Any, actions: Any, where: str) -> ActorCriticSpec:
        """Read :meth:`network_json` and :meth:`actions_json` output; anything else is a FormatError naming ``where``."""
        keys = {"kind", "observation_size", "constraints", "goals", "hidden"}
        if not isinstance(network, dict) or set(network) - {"goal_heads"} != keys or network["kind"] != "td3":
            raise FormatError(f"manifest field 'network' must have exactly {', '.join(sorted(keys))} (and "
                              "optionally goal_heads), kind td3", file=where)
        goal_heads = network.get("goal_heads", False)
        if not isinstance(goal_heads, bool):
            raise FormatError("manifest field 'network': goal_heads must be true or false", file=where)
        sizes = [network[name] for name in ("observation_size", "constraints", "goals")]
        hidden = network["hidden"]
        if not all(_is_int(v) for v in sizes) or not isinstance(hidden, list) or not all(_is_int(h) for h in hidden):
            raise FormatError("manifest field 'network' needs integer sizes and a list of integer hidden widths",
                              file=where)
        if not isinstance(actions, dict) or set(actions) != {"shape", "low", "high"}:
            raise FormatError("manifest field 'actions' must have exactly high, low, shape", file=where)
        shape, low, high = actions["shape"], actions["low"], actions["high"]
        numbers = (low, high)
        if (not isinstance(shape, list) or len(shape) != 1 or not _is_int(shape[0])
                or not all(isinstance(b, list) and len(b) == shape[0] for b in numbers)
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for b in numbers for v in b)):
            raise FormatError("manifest field 'actions' must give a shape [A] and A lower and A upper bounds",
                              file=where)
        try:
            return cls(sizes[0], sizes[1], sizes[2], tuple(hidden), tuple(map(float, low)), tuple(map(float, high)),
                       goal_heads)
        except InputError as error:
            raise FormatError(f"manifest fields 'network' and 'actions': {error.message}", file=where) from None

    def parameter_shapes(self) -> dict[str, tuple[int, ...]]:
        """The shape of every tensor of :func:`build_actor_critics`' state dict, by name."""
        shapes: dict[str, tuple[int, ...]] = {}

        def mlp(prefix: str, inputs: int, outputs: int) -> None:
            for i, width in enumerate((*self.hidden, outputs)):
                shapes[f"{prefix}.{2 * i}.weight"] = (width, inputs)
                shapes[f"{prefix}.{2 * i}.bias"] = (width,)
                inputs = width

        outputs = max(1, self.heads)
        for name in WVF_NAMES:
            mlp(f"{name}.actor.body", self.features, self.actions * outputs)
            mlp(f"{name}.critic.q1", self.features + self.actions, outputs)
            mlp(f"{name}.critic.q2", self.features + self.actions, outputs)
        return shapes

    def describe(self) -> str:
        """One line, e.g. ``td3 mlp 64-64, a head per goal -> 9 goals x Box(2)``."""
        widths = "-".join(map(str, self.hidden)) or "linear"
        heads = ", a head per goal" if self.goal_heads else ""
        return f"td3 mlp {widths}{heads} -> {self.goals} goals x Box({self.actions})"


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def goal_rows(torch: Any, observations: Any, bits: Any, goals: int) -> Any:
    """``(N * G, F)``: each observation with its violated bits (``(N, |C|)``) and each goal's one-hot, goal-major.

    What every actor and critic reads: ``N`` observations become ``N x G``
    rows of one forward pass.
    """
    n = observations.shape[0]
    state = torch.cat([observations, bits], dim=1)
    eye = torch.eye(goals, device=observations.device)
    return torch.cat([state[:, None, :].expand(n, goals, -1), eye[None].expand(n, goals, goals)], dim=2).reshape(n * goals, -1)


class ActorCriticPrimitives(LearnedPrimitives):
    """TD3 skill primitives: per world value function an actor and twin critics, for continuous actions.

    Not :class:`~smc.skills.protocol.SkillPrimitives`: there is no table of
    action values to compose, only an actor action and its value per goal
    (:meth:`act`); they are :class:`~smc.skills.protocol.ContinuousSkillPrimitives`,
    which the executor composes per goal (:mod:`smc.runtime.execute`).

    Args:
        spec: the architecture and the action box.
        weights: float32 arrays by tensor name, the state dict of
            :func:`build_actor_critics`.
        goals, constraints, gamma, env: as for the other kinds.
        method, steps, steps_requested, seed, partial, hyperparameters,
        training: provenance, written into the bundle manifest.
        device: where the networks run.
    """

    def __init__(
        self, spec: ActorCriticSpec, weights: dict[str, np.ndarray], *, method: str = "td3", device: str = "cpu",
        **provenance: Any,
    ) -> None:
        super().__init__(spec, weights, method=method, device=device, **provenance)
        self.spec: ActorCriticSpec = spec
        if spec.constraints != len(self.constraints):
            raise InputError(f"the networks read {spec.constraints} constraint bits, the bundle has {len(self.constraints)} constraints")
        expected = spec.parameter_shapes()
        given = {name: array.shape for name, array in self.weights.items()}
        if given != expected:
            different = sorted(set(given) ^ set(expected)) or sorted(n for n in expected if given[n] != expected[n])
            raise InputError(f"the weights do not fit the networks {spec.describe()} (first difference: {different[0]})")
        self.action_low = np.asarray(spec.low, dtype=np.float32)
        self.action_high = np.asarray(spec.high, dtype=np.float32)
        self._reachable = reachable_goals(self.space, self.goals)

    def module(self) -> tuple[Any, Any, Any]:
        """``(module, torch, device)``: the actors and critics, built on first use, in eval mode."""
        if self._module is None:
            torch = require_torch("TD3 primitives")
            device = resolve_device(self._device_name)
            module = build_actor_critics(torch, self.spec.features, self.action_low, self.action_high, self.spec.hidden,
                                         self.spec.heads)
            module.load_state_dict({name: torch.from_numpy(array.copy()) for name, array in self.weights.items()})
            self._module = (module.to(device).eval(), torch, device)
        return self._module

    def act(self, observations: Any, violated: Any) -> tuple[np.ndarray, np.ndarray]:
        """Every world value function's actor action for every goal, and its critic value there.

        Returns ``(actions, values)`` of shapes ``(N, 2, G, A)`` and
        ``(N, 2, G)``, ``Q_MAX`` first: ``min(Q1, Q2)`` at the function's own
        actor's action, all goals of all ``N`` observations in one forward pass
        per network. A goal whose violated set lacks a constraint already in
        ``c`` can never be reached: its values are
        :data:`~smc.skills.deep.UNREACHABLE`.
        """
        module, torch, device = self.module()
        index = np.asarray(violated, dtype=np.int64).reshape(-1)
        n, g = len(index), self.n_goals
        with torch.inference_mode():
            obs = torch.as_tensor(np.asarray(observations, dtype=np.float32).reshape(n, -1), device=device)
            rows = goal_rows(torch, obs, torch.as_tensor(self._bits[index], device=device), g)
            actions, values = [], []
            for name in WVF_NAMES:
                action = module[name].actor(rows)
                actions.append(action.reshape(n, g, -1).cpu().numpy())
                values.append(torch.minimum(*module[name].critic(rows, action)).reshape(n, g).cpu().numpy())
        reachable = self._reachable[index]
        return np.stack(actions, axis=1), np.where(reachable[:, None], np.stack(values, axis=1), UNREACHABLE)


class TD3GoalLearner(WorldValueLearner[TD3Config]):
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
        super().__init__("TD3 world value functions", env, constraints, config or TD3Config(), seed=seed,
                         device=device, label_sets=label_sets, fingerprint=fingerprint)
        torch = self.torch
        self.spec = ActorCriticSpec(self.observation_size, len(self.constraints), len(self.goals),
                                    self.config.hidden, tuple(map(float, self.low)), tuple(map(float, self.high)),
                                    self.config.goal_heads)
        self._build_networks(lambda: build_actor_critics(torch, self.spec.features, self.low, self.high, self.config.hidden,
                                                         self.spec.heads))
        wvfs = list(self.online.values())
        self.actor_optimizer = torch.optim.Adam([p for w in wvfs for p in w.actor.parameters()],
                                                lr=self.config.actor_learning_rate, fused=True)
        self.critic_optimizer = torch.optim.Adam([p for w in wvfs for p in w.critic.parameters()],
                                                 lr=self.config.critic_learning_rate, fused=True)
        self._low = torch.as_tensor(self.low, device=self.device)
        self._high = torch.as_tensor(self.high, device=self.device)
        self._half_range = torch.as_tensor(self.half_range, device=self.device)

    def _read_spaces(self, env: gymnasium.Env) -> None:
        space = env.action_space
        if not isinstance(space, gymnasium.spaces.Box) or len(space.shape) != 1:
            raise InputError(f"TD3 needs a Box action space of rank 1, got {space}",
                             hint="use --learner dqn for a Discrete action space")
        if not (np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))):
            raise InputError(f"TD3 needs a bounded action space, got {space}")
        observation_space = env.observation_space
        if not isinstance(observation_space, gymnasium.spaces.Box) or len(observation_space.shape) != 1:
            raise InputError(f"TD3 world value functions read vector observations (a Box of rank 1), got {observation_space}")
        self.observation_size = observation_space.shape[0]
        self.low = np.asarray(space.low, dtype=np.float32)
        self.high = np.asarray(space.high, dtype=np.float32)
        self.half_range = (self.high - self.low) / 2

    def _adams(self) -> tuple[tuple[str, Any], ...]:
        return ("actor_adam", self.actor_optimizer), ("critic_adam", self.critic_optimizer)

    # -- the networks' inputs and outputs ---------------------------------------

    def rows(self, observations: Any, violated: Any) -> Any:
        """``(N * G, F)``: each observation with its violated set's bits and each goal's one-hot, goal-major per observation."""
        torch = self.torch
        obs = torch.as_tensor(np.asarray(observations, dtype=np.float32), device=self.device)
        bits = self._bit_table[torch.as_tensor(np.asarray(violated, dtype=np.int64), device=self.device)]
        return goal_rows(torch, obs, bits, self.n_goals)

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
        next_violated = self.space.step(violated, bits, next_bits)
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
        hindsight = torch.as_tensor(self._hindsight(index, violated, config.hindsight_steps), device=device)
        weight = live.sum().clamp(min=1)
        critic_loss: Any = 0.0
        for name, reward in WVF_NAMES.items():
            with torch.no_grad():
                target = self.target[name]
                next_action = torch.clamp(target.actor(next_rows) + smoothing_t, self._low, self._high)
                best_next = torch.minimum(*target.critic(next_rows, next_action)).reshape(b, g)
                y = self.table.targets(torch, own, terminal, best_next, live_next, reward, config.gamma)
                if name == "q_max":
                    y = torch.maximum(y, hindsight)
            q1, q2 = self.online[name].critic(rows, taken)
            errors = (q1.reshape(b, g) - y) ** 2 + (q2.reshape(b, g) - y) ** 2
            critic_loss = critic_loss + (errors * live).sum() / weight
        self.critic_optimizer.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_optimizer.step()
        self.updates += 1
        if self.updates % config.policy_delay:
            return
        self.actor_optimizer.zero_grad(set_to_none=True)
        self._actor_loss(rows, next_rows, live).backward()
        self.actor_optimizer.step()
        with torch.no_grad():
            for online, target in zip(self.online.parameters(), self.target.parameters()):
                target.lerp_(online, config.tau)

    def _actor_loss(self, rows: Any, next_rows: Any, live: Any) -> Any:
        """Both actors' loss over a batch's ``(B * G)`` goal rows: minus ``Q1`` at the actor's action, plus the
        :attr:`TD3Config.action_smoothness` penalty on its change to the next rows' action, averaged over the
        ``(B, G)`` rows ``live`` marks (the goals reachable from each row's violated set)."""
        smoothness = self.config.action_smoothness
        weight = live.sum().clamp(min=1)
        loss: Any = 0.0
        for name in WVF_NAMES:
            wvf = self.online[name]
            action = wvf.actor(rows)
            per_row = -wvf.critic.value(wvf.critic.q1, rows, action).reshape(live.shape)
            if smoothness:
                change = ((action - wvf.actor(next_rows)) / self._half_range) ** 2
                per_row = per_row + smoothness * change.sum(dim=1).reshape(live.shape)
            loss = loss + (per_row * live).sum() / weight
        return loss

    # -- exploring (the hooks of WorldValueLearner.run) ------------------------

    def _start_episode(self) -> tuple[Any, int, int]:
        obs, info = self.env.reset(seed=int(self.rng.integers(2**31)))
        label = self.table.label_id(labels_of_info(info, "reset()"))
        if self.replay is None:
            self.replay = Replay(self.config.buffer_capacity, np.asarray(obs, dtype=np.float32), self.low)
        return obs, 0, self.space.bits(self.label_sets[label])

    def _explore(self, obs: Any, violated: int, goal: int, total: int) -> np.ndarray:
        # The same whatever the budget: uniform until learning starts, then the actor plus noise.
        if self.steps < self.config.learning_starts:
            return self.rng.uniform(self.low, self.high).astype(np.float32)
        action = self.policy(np.asarray(obs)[None], [violated])[0, goal]
        noise = self.rng.standard_normal(len(self.low)) * self.config.exploration_noise * self.half_range
        return np.clip(action + noise, self.low, self.high).astype(np.float32)

    def _goal_after(self, goal: int | None, violated: int) -> int:
        live = self.table.reachable[violated]
        # No goal left to weigh where every goal of this violated set was left out (GoalTable).
        if self.config.goal_draw == "uniform" or not live.any():
            return super()._goal_after(goal, violated)
        if goal is not None and live[goal]:
            return goal
        rarity = np.where(live, 1.0 / np.sqrt(1.0 + self.reached), 0.0)
        share = 0.5 * live / live.sum() + 0.5 * rarity / rarity.sum()
        return int(self.rng.choice(self.n_goals, p=share))

    def _step(self, action: np.ndarray, violated: int, bits: int) -> tuple[Any, int, int, int, bool, bool]:
        next_obs, _, terminated, truncated, info = self.env.step(action)
        next_label = self.table.label_id(labels_of_info(info, "step()"))
        next_bits = self.space.bits(self.label_sets[next_label])
        return next_obs, self.space.step(violated, bits, next_bits), next_bits, next_label, terminated, truncated

    def _learn(self, total: int) -> None:
        config = self.config
        replay = self.replay
        assert replay is not None
        # The buffer's fill, not the step count: a resumed run starts with an empty buffer.
        if replay.size >= min(config.learning_starts, config.buffer_capacity) and self.steps % config.train_every == 0:
            anneal(self.actor_optimizer, config.actor_learning_rate, config.learning_rate_final, self.steps, total)
            anneal(self.critic_optimizer, config.critic_learning_rate, config.learning_rate_final, self.steps, total)
            self._update()

    # -- saving and resuming --------------------------------------------------

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """What ``--resume`` needs besides the weights (:meth:`~smc.skills.deep.WorldValueLearner.state`), marked as TD3's.

        Each Adam's moments have their own prefix, ``actor_adam.N.*`` and ``critic_adam.N.*``.
        """
        tensors, scalars = super().state()
        return tensors, {**scalars, "learner": "td3"}

    @classmethod
    def _from_state(cls, env: gymnasium.Env, scalars: dict[str, Any], *, device: str, where: str) -> TD3GoalLearner:
        if scalars.get("version") != 1 or scalars.get("learner") != "td3":
            raise ValueError("it is not a TD3 learner's state of this version of smc")
        # A state written before hindsight bounds (or heads) were added resumes without them, as it was trained; one
        # from before goal draws draws uniformly, the default.
        config = TD3Config(**{"hindsight_steps": 0, "goal_heads": False, **scalars["config"],
                              "hidden": tuple(scalars["config"]["hidden"])})
        label_sets = [frozenset(names) for names in scalars["label_sets"]]
        learner = cls(env, scalars["constraints"], config, seed=int(scalars["seed"]), device=device,
                      label_sets=label_sets)
        if scalars["fingerprint"] != learner.fingerprint.digest:
            raise ValueError("it belongs to another env")
        return learner

    # -- results --------------------------------------------------------------

    def primitives(self, *, steps_requested: int | None = None, partial: bool = False) -> ActorCriticPrimitives:
        """What has been learned so far, ready to run or to save."""
        return ActorCriticPrimitives(self.spec, self.weights(), **learned_provenance(self, steps_requested, partial))
