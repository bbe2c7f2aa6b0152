"""Goal-oriented TD3 world value functions: the closed form of a one-dimensional reach task, and the shared targets."""

from __future__ import annotations

import dataclasses
import importlib.util
import math

import gymnasium
import numpy as np
import pytest
from gymnasium import spaces

from smc.errors import InputError

torch = pytest.importorskip("torch", reason="TD3 needs pip install 'smc[deep]'")

from smc.skills.deep import UNREACHABLE, GoalTable  # noqa: E402
from smc.skills.goals import PENALTY, ConstraintSpace  # noqa: E402
from smc.skills.td3 import TD3Config, TD3GoalLearner  # noqa: E402

GAMMA = 0.9
#: How far one full action moves the point, and where the labelled region (which ends the episode) starts.
STEP, EDGE = 0.5, 0.8
#: Env steps the reach learner trains for (at 1,200 the goal heads' Q_MAX still missed its tolerance).
STEPS = 2_000


class Reach(gymnasium.Env):
    """A point on ``[-1, 1]`` moved by ``STEP * a`` per step; entering ``x >= EDGE`` shows ``right`` and ends the episode."""

    propositions = ("right",)

    def __init__(self) -> None:
        self.observation_space = spaces.Box(-1, 1, (1,), np.float32)
        self.action_space = spaces.Box(-1, 1, (1,), np.float32)
        self.x = 0.0

    def possible_labels(self) -> frozenset[frozenset[str]]:
        return frozenset({frozenset(), frozenset({"right"})})

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.x = float(self.np_random.uniform(-1, EDGE - 0.1))
        return np.array([self.x], np.float32), {"labels": frozenset()}

    def step(self, action):
        self.x = float(np.clip(self.x + STEP * float(np.clip(action[0], -1, 1)), -1, 1))
        right = self.x >= EDGE
        return np.array([self.x], np.float32), 0.0, right, False, {"labels": frozenset({"right"} if right else ())}


def closed_form(x: float, a: float) -> tuple[dict[tuple[str, bool], float], float]:
    """The optimal values of both world value functions for goals ``{}`` (False) and ``{right}`` (True), and ``x'``.

    ``Q_MAX(right)``: 1 on entering the region, else ``gamma**k`` with ``k`` the steps from ``x'`` to it.
    ``Q_MAX({})``: terminating at once in ``x'`` pays ``gamma``; entering the region ends the episode at the
    wrong goal (the penalty). ``Q_MIN``: reaching the intended goal pays ``R_MIN = 0``, as does never
    terminating, so 0, except entering the region when ``{}`` is intended.
    """
    after = min(1.0, max(-1.0, x + STEP * a))
    inside = after >= EDGE
    steps = math.ceil((EDGE - after) / STEP - 1e-9)
    return {
        ("q_max", True): 1.0 if inside else GAMMA**steps,
        ("q_max", False): PENALTY if inside else GAMMA,
        ("q_min", True): 0.0,
        ("q_min", False): PENALTY if inside else 0.0,
    }, after


@pytest.fixture(scope="module", params=[True, False], ids=["goal heads", "goal input only"])
def learner(request: pytest.FixtureRequest) -> TD3GoalLearner:
    # Both architectures (TD3Config.goal_heads): bundles made before heads still load and run.
    config = TD3Config(gamma=GAMMA, batch_size=64, learning_starts=300, episode_length=30, hidden=(64, 64),
                       actor_learning_rate=3e-3, critic_learning_rate=3e-3, learning_rate_final=0.1, tau=0.05,
                       buffer_capacity=5_000, goal_heads=request.param)
    learned = TD3GoalLearner(Reach(), (), config, seed=0)
    learned.run(STEPS)
    return learned


def test_both_world_value_functions_approach_their_closed_form(learner: TD3GoalLearner) -> None:
    assert [sorted(goal.labels) for goal in learner.goals] == [[], ["right"]]
    xs = np.linspace(-1, EDGE - 0.05, 36)
    errors: dict[tuple[str, bool], list[float]] = {}
    for a in (-1.0, -0.5, 0.0, 0.5, 1.0):
        for name in ("q_max", "q_min"):
            values = learner.critic_values(xs[:, None], np.zeros(len(xs), dtype=np.int64), np.full((len(xs), 1), a), name)
            for x, row in zip(xs, values):
                expected, after = closed_form(float(x), a)
                if min(abs(after - (EDGE - STEP * k)) for k in range(5)) < 0.08:
                    continue  # the values jump here: a network fits a step only up to a smooth ramp
                for goal, value in zip(learner.goals, row):
                    key = (name, bool(goal.labels))
                    errors.setdefault(key, []).append(abs(float(value) - expected[key]))
    assert set(errors) == {("q_max", True), ("q_max", False), ("q_min", True), ("q_min", False)}
    for key, found in errors.items():  # untrained, every error would be about 0.9
        assert np.mean(found) < 0.06 and np.quantile(found, 0.9) < 0.12, (key, np.mean(found), np.quantile(found, 0.9))


def test_the_q_max_actor_of_the_region_drives_towards_it(learner: TD3GoalLearner) -> None:
    xs = np.linspace(-1, 0.2, 13)[:, None]
    actions = learner.policy(xs, np.zeros(len(xs), dtype=np.int64), "q_max")  # (N, G, A)
    right = [i for i, goal in enumerate(learner.goals) if goal.labels][0]
    assert actions.shape == (13, 2, 1) and np.all(actions[:, right, 0] > 0.5)
    assert np.all(np.abs(actions) <= 1.0)


def test_the_targets_pay_the_intended_goal_and_penalise_the_others() -> None:
    table = GoalTable(ConstraintSpace(("hazard",)), [frozenset(), frozenset({"hazard"})], any_violated_set=True)
    assert [(sorted(g.labels), sorted(g.violated)) for g in table.goals] == [
        ([], []), ([], ["hazard"]), (["hazard"], []), (["hazard"], ["hazard"])]
    own = torch.tensor([2, 0, -1])  # terminating there reaches goal 2, goal 0, no goal the learner fits
    terminal = torch.tensor([[True], [False], [False]])
    best_next = torch.full((3, 4), 0.5)
    live_next = torch.tensor([[True] * 4, [True, False, True, False], [True] * 4])
    y = table.targets(torch, own, terminal, best_next, live_next, 1.0, 0.9)
    assert y[0].tolist() == [PENALTY, PENALTY, 1.0, PENALTY]  # the env ended it: no bootstrapping
    assert y[1].tolist() == pytest.approx([0.9, 0.9 * UNREACHABLE, 0.45, 0.9 * UNREACHABLE])
    assert y[2].tolist() == pytest.approx([0.45] * 4)


def test_td3_refuses_action_spaces_it_cannot_act_in() -> None:
    class Discrete(Reach):
        def __init__(self) -> None:
            super().__init__()
            self.action_space = spaces.Discrete(2)

    with pytest.raises(InputError, match="TD3 needs a Box action space") as raised:
        TD3GoalLearner(Discrete())
    assert raised.value.hint == "use --learner dqn for a Discrete action space"
    unbounded = Reach()
    unbounded.action_space = spaces.Box(-np.inf, np.inf, (1,), np.float32)
    with pytest.raises(InputError, match="bounded action space"):
        TD3GoalLearner(unbounded)
    with pytest.raises(InputError, match="tau"):
        TD3Config(tau=0.0)


@pytest.mark.skipif(importlib.util.find_spec("mujoco") is None, reason="the safety-gym env needs pip install 'smc[mujoco]'")
def test_td3_learns_on_the_safety_gym_env_with_blue_as_the_constraint() -> None:
    from smc.envs import make_env

    env = make_env("safety-gym")
    config = TD3Config(batch_size=16, learning_starts=60, episode_length=40, hidden=(32,))
    learner = TD3GoalLearner(env, ("blue",), config, seed=0)
    learner.run(100)
    # 6 label sets x 2 violated sets, less the 3 with blue true but not violated (c holds what is true in s);
    # an update every train_every = 2 steps once the buffer holds 60: steps 60, 62, ..., 100
    assert learner.n_goals == 9 and learner.updates == 21
    obs, _ = env.reset(seed=0)
    actions = learner.policy(obs[None], [0])
    assert actions.shape == (1, 9, 2) and np.all(np.abs(actions) <= 1)
    assert np.isfinite(learner.critic_values(obs[None], [0], actions[:, 0], "q_min")).all()


@pytest.mark.skipif(importlib.util.find_spec("mujoco") is None, reason="the safety-gym env needs pip install 'smc[mujoco]'")
def test_smc_train_with_dqn_on_continuous_actions_is_refused_in_one_line_naming_td3(tmp_path) -> None:
    from click.testing import CliRunner

    from smc.cli.main import cli

    args = ["train", "--env", "safety-gym", "--learner", "dqn", "--steps", "10", "-o", str(tmp_path / "s.wvf")]
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 2
    assert result.output == ("smc: error: --learner dqn needs a Discrete action space, and this env's is "
                             "Box(-1.0, 1.0, (2,), float32); use --learner td3\n")
    assert not (tmp_path / "s.wvf").exists()


def _constrained_learner(goal_draw: str) -> TD3GoalLearner:
    """The reach task with its region as a constraint: three goals, two of them reachable once it is violated."""
    config = TD3Config(hidden=(8,), batch_size=4, learning_starts=10_000, episode_length=5, goal_draw=goal_draw)
    return TD3GoalLearner(Reach(), ("right",), config, seed=0)


def test_rare_goal_draws_pick_reachable_goals_half_uniformly_half_by_rarity() -> None:
    learner = _constrained_learner("rare")
    learner.reached = np.array([0, 99, 9_999], dtype=np.int64)
    draws = 10_000
    for violated in range(learner.space.size):
        names = learner.space.subset(violated)
        # c only grows, so a goal is reachable from c where its own violated set holds all of c
        live = [names <= set(goal.violated) for goal in learner.goals]
        rarity = [1 / math.sqrt(1 + n) if ok else 0.0 for n, ok in zip(learner.reached, live)]
        expected = [(0.5 / sum(live) if ok else 0.0) + 0.5 * r / sum(rarity) for ok, r in zip(live, rarity)]
        counts = np.bincount([learner._goal_after(None, violated) for _ in range(draws)], minlength=learner.n_goals)
        assert counts / draws == pytest.approx(expected, abs=0.02), violated
        for goal, ok in enumerate(live):
            # a reachable goal is kept until reached; one out of reach is swapped for a reachable one
            kept = learner._goal_after(goal, violated)
            assert kept == goal if ok else live[kept]
    assert learner.n_goals == 3 and not learner.table.reachable.all()  # some goal is out of reach from {right}


def test_uniform_goal_draws_pick_any_goal_and_keep_it_until_reached() -> None:
    learner = _constrained_learner("uniform")
    learner.reached = np.array([0, 99, 9_999], dtype=np.int64)
    counts = np.bincount([learner._goal_after(None, 1) for _ in range(9_000)], minlength=learner.n_goals)
    assert counts / 9_000 == pytest.approx([1 / 3] * 3, abs=0.02)
    assert [learner._goal_after(goal, 1) for goal in range(learner.n_goals)] == [0, 1, 2]
    with pytest.raises(InputError, match="goal draw must be one of uniform, rare"):
        TD3Config(goal_draw="often")


def test_exploration_heads_for_the_goal_drawn_and_draws_again_once_it_is_reached(monkeypatch) -> None:
    learner = _constrained_learner("rare")
    # (what, the goal given, the goal chosen or headed for, the violated set given or stepped into)
    events: list[tuple[str, int | None, int, int]] = []
    draw, explore, step = learner._goal_after, learner._explore, learner._step

    def spy_draw(goal: int | None, violated: int) -> int:
        chosen = draw(goal, violated)
        events.append(("draw", goal, chosen, violated))
        return chosen

    def spy_explore(obs, violated, goal, total):
        events.append(("explore", goal, goal, violated))
        return explore(obs, violated, goal, total)

    def spy_step(action, violated, bits):
        stepped = step(action, violated, bits)
        events.append(("step", None, int(learner.table.own[stepped[3], stepped[1]]), stepped[1]))
        return stepped

    monkeypatch.setattr(learner, "_goal_after", spy_draw)
    monkeypatch.setattr(learner, "_explore", spy_explore)
    monkeypatch.setattr(learner, "_step", spy_step)
    learner.run(200)
    kinds = [kind for kind, *_ in events]
    assert kinds.count("explore") == kinds.count("step") == 200
    assert kinds.count("draw") == learner.episodes + 200  # one per episode start, one after every step
    reached = 0
    for index, (kind, given, chosen, violated) in enumerate(events):
        if kind == "explore":  # each step heads for the latest draw
            assert events[index - 1][0] == "draw" and events[index - 1][2] == chosen
        elif kind == "draw" and events[index - 1][0] == "step":
            # after a step: drawn afresh where it entered the pursued goal, else the pursued goal is given
            pursued, own = events[index - 2][2], events[index - 1][2]
            assert given == (None if own == pursued else pursued) and violated == events[index - 1][3]
            reached += own == pursued
        elif kind == "draw":
            assert given is None and violated == 0  # an episode's start
    assert reached > 10


def test_a_learner_state_from_before_goal_draws_resumes_drawing_goals_uniformly() -> None:
    learner = _constrained_learner("rare")
    learner.run(20)
    tensors, scalars = learner.state()
    assert scalars["config"]["goal_draw"] == "rare"
    del scalars["config"]["goal_draw"]
    resumed = TD3GoalLearner.restore(Reach(), learner.weights(), tensors, scalars)
    assert resumed.config.goal_draw == "uniform" and resumed.steps == 20


def test_the_actor_loss_prices_each_change_of_action_to_the_next_observation() -> None:
    class WideReach(Reach):  # a half-range of 2, so the penalty's scale is seen
        def __init__(self) -> None:
            super().__init__()
            self.action_space = spaces.Box(-2, 2, (1,), np.float32)

    learner = TD3GoalLearner(WideReach(), ("right",), TD3Config(hidden=(8,), learning_starts=10_000), seed=0)
    rng = np.random.default_rng(1)
    observations, next_observations = rng.uniform(-1, 1, (6, 1)), rng.uniform(-1, 1, (6, 1))
    violated = np.array([0, 1, 0, 1, 1, 0])
    live = torch.as_tensor(learner.table.reachable[violated])
    rows, next_rows = learner.rows(observations, violated), learner.rows(next_observations, violated)
    plain = learner._actor_loss(rows, next_rows, live).item()
    changes = 0.0
    for name in ("q_max", "q_min"):
        change = (learner.policy(observations, violated, name) - learner.policy(next_observations, violated, name)) / 2
        changes += float(((change**2).sum(axis=2) * learner.table.reachable[violated]).sum())
    changes /= learner.table.reachable[violated].sum()
    learner.config = dataclasses.replace(learner.config, action_smoothness=0.5)
    priced = learner._actor_loss(rows, next_rows, live).item()
    assert changes > 1e-3 and not learner.table.reachable[violated].all()
    assert priced - plain == pytest.approx(0.5 * changes, rel=1e-4)
    with pytest.raises(InputError, match="action smoothness must be non-negative"):
        TD3Config(action_smoothness=-0.1)
