"""MiniGrid DoorKey, labelled: the worked example of a third-party image env, end to end."""

from __future__ import annotations

import json
import subprocess
import sys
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


# -- any registered MiniGrid env: one layout, labelled from its objects -------------------------


def test_a_pose_layout_is_an_index_whose_model_steps_as_minigrid_does() -> None:
    """The derived model against MiniGrid's own step, from random poses (the env is the reference)."""
    from smc.envs import model_of

    for env_id in ("MiniGrid-FourRooms-v0", "MiniGrid-LavaGapS5-v0"):
        env = make_env(env_id)
        model = model_of(env)
        assert model is not None and env.observation_space.n == model.n_states
        poses, grid_env = env.env, env.unwrapped
        rng = np.random.default_rng(0)
        free = [s for s in range(model.n_states) if grid_env.grid.get(*poses.pose(s)[:2]) is None]
        for state in rng.choice(free, 300):
            action = int(rng.integers(env.action_space.n))
            env.reset(seed=0)
            x, y, direction = poses.pose(state)
            grid_env.agent_pos, grid_env.agent_dir = (x, y), direction
            obs, _, terminated, _, info = env.step(action)
            assert obs == model.successors.states[state, action, 0]
            assert terminated == model.terminal[obs]
            assert info["labels"] == model.labels[obs]
            here = grid_env.grid.get(*grid_env.agent_pos)
            assert info["labels"] == ({here.type} if here is not None and here.type in ("goal", "lava") else set())


def test_one_layout_at_every_reset_with_the_start_drawn_where_the_env_draws_it() -> None:
    env = make_env("MiniGrid-FourRooms-v0")
    layouts, starts = set(), []
    for seed in range(6):
        obs, _ = env.reset(seed=seed)
        layouts.add(env.unwrapped.grid.encode().tobytes())
        starts.append(obs)
        assert env.reset(seed=seed)[0] == obs  # seeded: the same start again
    assert len(layouts) == 1 and len(set(starts)) > 1
    fixed = make_env("MiniGrid-Empty-8x8-v0")
    assert {fixed.reset(seed=seed)[0] for seed in range(4)} == {fixed.env.index(1, 1, 0)}  # Empty's own start


def test_objects_are_named_by_kind_and_by_colour_where_a_kind_has_several() -> None:
    from smc.envs import suggested_constraints_of

    assert propositions_of(make_env("MiniGrid-Empty-5x5-v0")) == ("goal",)
    lava = make_env("MiniGrid-LavaGapS5-v0")
    assert propositions_of(lava) == ("goal", "lava") and suggested_constraints_of(lava) == ("lava",)
    assert suggested_constraints_of(make_env("MiniGrid-Empty-5x5-v0")) == ()
    assert propositions_of(make_env("MiniGrid-DoorKey-5x5-v0")) == ("door", "goal", "key", "carrying_key", "open_door")
    assert propositions_of(make_env("MiniGrid-RedBlueDoors-6x6-v0")) == (
        "door_blue", "door_red", "open_door_blue", "open_door_red")


def test_an_image_layout_is_labelled_from_the_env_state_within_its_possible_labels() -> None:
    from smc.envs import possible_labels_of

    env = make_env("MiniGrid-DoorKey-5x5-v0")
    assert env.observation_space.shape == (5, 5, 3)
    possible = possible_labels_of(env)
    env.reset(seed=0)
    grid_env = env.unwrapped
    right, left, forward, pickup, toggle = 1, 0, 2, 3, 5  # the DoorKey walk above: the same layout (seed 0)
    plan = [right, pickup, forward, forward, right, toggle, forward, forward, right, right, toggle, left, forward, forward]
    seen = []
    for action in plan:
        _, _, terminated, _, info = env.step(action)
        front = grid_env.grid.get(*grid_env.front_pos)
        assert ("key" in info["labels"]) == (front is not None and front.type == "key")
        assert ("carrying_key" in info["labels"]) == (grid_env.carrying is not None)
        assert info["labels"] in possible
        seen.append(info["labels"])
    assert terminated and seen[-1] == {"carrying_key", "goal"}
    assert {"carrying_key", "door", "open_door"} in seen


def test_a_minigrid_id_trains_and_runs_with_defaults_through_a_real_process(tmp_path) -> None:
    smc = [sys.executable, "-m", "smc"]
    train = subprocess.run([*smc, "train", "--env", "MiniGrid-Empty-5x5-v0", "--steps", "3000", "-o", "e.wvf"],
                           capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert train.returncode == 0, train.stderr
    assert "primitives 1/1 near optimal" in train.stderr  # tables, checked against the layout's exact model
    (tmp_path / "goal.ltl").write_text("F goal\n")
    run = subprocess.run([*smc, "run", "goal.ltl", "--env", "MiniGrid-Empty-5x5-v0", "--bundle", "e.wvf",
                          "--episodes", "3", "--json"], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert run.returncode == 0, run.stderr
    report = json.loads(run.stdout)
    assert report["summary"]["success_rate"] == 1.0, report


def test_a_minigrid_id_without_the_package_names_the_extra_in_one_line(tmp_path) -> None:
    script = ("import sys; sys.modules['minigrid'] = None\nfrom smc.cli.entry import main\n"
              "main(['train', '--env', 'MiniGrid-Empty-5x5-v0', '-o', 'e.wvf'])\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=tmp_path, timeout=60)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.splitlines() == ["smc: error: MiniGrid envs need the minigrid package",
                                        "  hint: pip install 'smc[minigrid]'"]
    assert not list(tmp_path.iterdir())
