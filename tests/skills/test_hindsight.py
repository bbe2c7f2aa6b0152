"""Hindsight lower bounds on ``Q_MAX``: the batched look-ahead against a walk along each stored episode."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium import spaces
from hypothesis import given, settings
from hypothesis import strategies as st

torch = pytest.importorskip("torch", reason="the deep learners need pip install 'smc[deep]'")

from smc.skills.deep import Replay  # noqa: E402
from smc.skills.td3 import TD3Config, TD3GoalLearner  # noqa: E402

LABEL_SETS = (frozenset(), frozenset({"a"}), frozenset({"b"}), frozenset({"a", "b"}))


class Labelled(gymnasium.Env):
    """Only its spaces and labels matter: the replay buffer is written by the test."""

    propositions = ("a", "b")

    def __init__(self) -> None:
        self.observation_space = spaces.Box(-1, 1, (1,), np.float32)
        self.action_space = spaces.Box(-1, 1, (1,), np.float32)

    def possible_labels(self) -> frozenset[frozenset[str]]:
        return frozenset(LABEL_SETS)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        return np.zeros(1, np.float32), {"labels": frozenset()}

    def step(self, action):
        return np.zeros(1, np.float32), 0.0, False, False, {"labels": frozenset()}


def walked_bounds(learner: TD3GoalLearner, index: np.ndarray, violated: np.ndarray, steps: int) -> np.ndarray:
    """The reference: from each replayed step, walk its episode one stored step at a time."""
    replay = learner.replay
    bound = np.full((len(index), learner.n_goals), -np.inf)
    for row, (start, c) in enumerate(zip(index.tolist(), violated.tolist())):
        for k in range(steps):
            j = (start + k) % replay.capacity
            if (k and j == replay.position) or replay.episode[j] != replay.episode[start]:
                break  # the oldest stored step is not the newest one's successor
            c = learner.space.step(c, int(replay.bits[j]), int(replay.next_bits[j]))
            goal = learner.table.own[replay.next_labels[j], c]
            if goal >= 0:
                bound[row, goal] = max(bound[row, goal], learner.config.gamma ** (k + 1))
            if replay.terminal[j]:
                break
    return bound


@pytest.fixture(scope="module")
def learner() -> TD3GoalLearner:
    return TD3GoalLearner(Labelled(), ("b",), TD3Config(gamma=0.9, episode_length=6), seed=0,
                          label_sets=list(LABEL_SETS))


@settings(max_examples=150, deadline=None)
@given(
    capacity=st.integers(1, 12),
    episodes=st.lists(st.lists(st.tuples(st.integers(0, 3), st.booleans()), min_size=1, max_size=6),
                      min_size=1, max_size=5),
    steps=st.integers(0, 9),
    data=st.data(),
)
def test_the_batched_bounds_equal_a_walk_along_each_episode(learner, capacity, episodes, steps, data) -> None:
    replay = Replay(capacity, np.zeros(1, np.float32), np.zeros(1, np.float32))
    for number, episode in enumerate(episodes, start=1):
        labels = 0
        for next_labels, terminal in episode:
            bits, next_bits = (learner.space.bits(LABEL_SETS[i]) for i in (labels, next_labels))
            replay.add(np.zeros(1), np.zeros(1), bits, np.zeros(1), next_bits, next_labels, terminal, number)
            labels = next_labels
    learner.replay = replay
    index = np.array(data.draw(st.lists(st.integers(0, replay.size - 1), min_size=1, max_size=8)))
    violated = learner.table.sample_violated(np.random.default_rng(len(index)), len(index), replay.bits[index])
    expected = walked_bounds(learner, index, violated, steps)
    np.testing.assert_allclose(learner._hindsight(index, violated, steps), expected, rtol=1e-6)


def test_td3_raises_q_max_targets_alone_to_the_bounds_of_its_own_look_ahead(monkeypatch) -> None:
    config = TD3Config(gamma=0.9, episode_length=6, learning_starts=10**6, hindsight_steps=5, batch_size=32,
                       critic_learning_rate=3e-2, learning_rate_final=1.0)
    learned = TD3GoalLearner(Labelled(), ("b",), config, seed=0, label_sets=list(LABEL_SETS))
    learned.run(200)  # fills the buffer, no update yet
    asked = set()

    def bound_everywhere(index, violated, steps):
        asked.add(steps)
        return np.full((len(index), learned.n_goals), 5.0, dtype=np.float32)

    monkeypatch.setattr(learned, "_hindsight", bound_everywhere)
    observations, violated = np.zeros((4, 1), np.float32), np.zeros(4, dtype=np.int64)
    before = {name: learned.critic_values(observations, violated, np.zeros((4, 1)), name) for name in ("q_max", "q_min")}
    for _ in range(150):
        learned._update()
    after = {name: learned.critic_values(observations, violated, np.zeros((4, 1)), name) for name in ("q_max", "q_min")}
    assert asked == {5}
    live = learned.table.reachable[0]
    assert np.all(after["q_max"][:, live] > 3.0), after["q_max"]  # the bound of 5, far above any return here
    assert np.all(np.abs(after["q_min"]) <= 1.5), (before["q_min"], after["q_min"])  # Q_MIN's targets stay in [-1, 0]
