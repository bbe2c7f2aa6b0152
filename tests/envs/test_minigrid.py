"""MiniGrid DoorKey, labelled: the worked example of a third-party image env, end to end."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("minigrid")

from smc.envs import make_env, propositions_of  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def test_doorkey_reports_its_labels_from_the_env_state() -> None:
    env = make_env("doorkey")
    obs, info = env.reset(seed=0)
    assert obs.shape == (5, 5, 3) and obs.dtype == np.uint8
    assert propositions_of(env) == ("key", "door", "goal", "carrying", "open")
    grid = env.unwrapped
    seen = set()
    rng = np.random.default_rng(0)
    for _ in range(400):
        _, _, terminated, truncated, info = env.step(int(rng.integers(7)))
        labels = info["labels"]
        seen |= labels
        front = grid.grid.get(*grid.front_pos)
        assert ("key" in labels) == (front is not None and front.type == "key")
        assert ("carrying" in labels) == (grid.carrying is not None)
        if terminated or truncated:
            env.reset(seed=int(rng.integers(100)))
    assert {"key", "carrying"} <= seen


def test_the_observation_is_minigrids_code_image_with_each_channel_spread_over_0_255() -> None:
    import gymnasium
    from minigrid.core.constants import COLOR_TO_IDX, OBJECT_TO_IDX
    from minigrid.wrappers import FullyObsWrapper, ImgObsWrapper

    env = make_env("doorkey")
    raw = ImgObsWrapper(FullyObsWrapper(gymnasium.make("MiniGrid-DoorKey-5x5-v0")))
    largest = np.array([max(OBJECT_TO_IDX.values()), max(COLOR_TO_IDX.values()), 3])  # state: door 0-2, direction 0-3
    rng = np.random.default_rng(1)
    obs, codes = env.reset(seed=3)[0], raw.reset(seed=3)[0]
    for _ in range(200):
        assert obs.dtype == np.uint8 and np.array_equal(obs, codes * (255 // largest))
        action = int(rng.integers(7))
        obs, _, done, _, _ = env.step(action)
        codes, _, raw_done, _, _ = raw.step(action)
        assert done == raw_done
        if done:
            obs, codes = env.reset(seed=4)[0], raw.reset(seed=4)[0]


def test_the_goal_reached_behind_a_door_closed_again_is_a_possible_label_set() -> None:
    """Through the door, turn, close it, walk to the goal: ``goal`` without ``open`` (a learner met it exploring)."""
    from smc.envs.minigrid import DOORKEY_LABEL_SETS

    env = make_env("doorkey")
    env.reset(seed=0)  # agent at (1, 3) facing west, key north of it, door east of (1, 1), goal at (3, 3)
    right, left, forward, pickup, toggle = 1, 0, 2, 3, 5
    plan = [right, pickup, forward, forward, right, toggle, forward, forward, right, right, toggle, left, forward, forward]
    seen = []
    for action in plan:
        _, _, terminated, _, info = env.step(action)
        seen.append(info["labels"])
        assert info["labels"] in DOORKEY_LABEL_SETS
    assert terminated and seen[-1] == {"carrying", "goal"}
    assert {"carrying", "door", "open"} in seen and {"carrying", "door"} in seen[seen.index({"carrying", "door", "open"}):]


def test_a_doorkey_task_compiles_trains_and_runs_end_to_end() -> None:
    pytest.importorskip("torch")
    from smc.pipeline import skill_machine_for_env
    from smc.runtime import execute
    from smc.skills.deep import DeepGoalLearner, DQNConfig

    env = make_env("doorkey")
    learner = DeepGoalLearner(env, (), DQNConfig(learning_starts=100, episode_length=60), seed=0)
    learner.run(600)
    primitives = learner.primitives()
    assert frozenset({"carrying"}) in {g.labels for g in primitives.goals}
    sm, _ = skill_machine_for_env(ROOT / "tasks" / "minigrid" / "doorkey-goal.ltl", env, bundle_constraints=())
    episodes = execute(sm, primitives, env, episodes=3, seed=0, max_steps=40, record=True)
    assert len(episodes) == 3
    for episode in episodes:
        # What each outcome means, read from the recorded labels: success is entering the goal ("F goal"),
        # a timeout is the 40-step cap reached short of it (DoorKey ends an episode only at the goal).
        reached = any("goal" in labels for labels in episode.labels)
        assert len(episode.actions) == len(episode.labels) == episode.steps
        assert episode.success == reached == ("goal" in episode.labels[-1])
        assert (episode.outcome == "timeout") == (not reached) == (episode.steps == 40)
    again = execute(sm, primitives, env, episodes=3, seed=0, max_steps=40, record=True)
    assert [e.actions for e in again] == [e.actions for e in episodes]  # seeded: the same episodes again
