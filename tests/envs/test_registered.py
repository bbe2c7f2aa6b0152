"""One test module over every registered smc env: the Gymnasium contract and ours."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import smc.envs
from smc.envs import model_of, possible_labels_of, propositions_of
from smc.envs.registry import TASK_ENV_ID

#: Every env smc registers but the task env, which needs a task to be made (tests/runtime/test_taskenv.py).
ALL_IDS = sorted(env_id for env_id in gymnasium.registry if env_id.startswith("smc/") and env_id != TASK_ENV_ID)
#: The envs without a tabular model (images, continuous control) have their own test modules
#: (tests/envs/test_moving_targets.py, tests/envs/test_minigrid.py, tests/envs/test_safety_gym.py).
UNMODELLED_IDS = ("smc/DoorKey-5x5-v0", "smc/MovingTargets-v0", "smc/SafetyGym-v1")
SMC_IDS = [env_id for env_id in ALL_IDS if env_id not in UNMODELLED_IDS]


def test_every_built_in_env_is_registered() -> None:
    assert ALL_IDS == [
        "smc/DoorKey-5x5-v0", "smc/FourRooms-v0", "smc/MovingTargets-v0",
        "smc/Office-v0", "smc/OfficeLong-v0", "smc/OfficeSink-v0", "smc/SafetyGym-v1",
    ]


def test_registration_is_idempotent() -> None:
    smc.envs.register_envs()
    assert sorted(i for i in gymnasium.registry if i.startswith("smc/")) == sorted([*ALL_IDS, TASK_ENV_ID])


@pytest.fixture(scope="module", params=SMC_IDS)
def env_id(request: pytest.FixtureRequest) -> str:
    return request.param


@pytest.fixture(scope="module")
def model(env_id: str) -> smc.envs.TabularModel:
    found = model_of(gymnasium.make(env_id))
    assert found is not None
    return found


@pytest.mark.parametrize("render_mode", [None, "ansi", "rgb_array"])
def test_gymnasium_env_checker_passes_without_warnings(env_id: str, render_mode: str | None) -> None:
    env = gymnasium.make(env_id, render_mode=render_mode)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)


def test_renders_are_text_and_pictures(env_id: str) -> None:
    text = gymnasium.make(env_id, render_mode="ansi")
    text.reset(seed=0)
    frame = text.render()
    assert isinstance(frame, str) and "@" in frame
    picture = gymnasium.make(env_id, render_mode="rgb_array")
    picture.reset(seed=0)
    image = picture.render()
    assert isinstance(image, np.ndarray) and image.dtype == np.uint8 and image.ndim == 3 and image.shape[2] == 3


def _rollout(env_id: str, seed: int, steps: int) -> list[tuple]:
    env = gymnasium.make(env_id)
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    trace = [(obs, info["labels"], info["cell"])]
    for _ in range(steps):
        obs, reward, terminated, _, info = env.step(env.action_space.sample())
        assert reward == 0.0
        trace.append((obs, info["labels"], info["cell"]))
        if terminated:  # office-sink's sink: start again
            obs, info = env.reset()
            trace.append((obs, info["labels"], info["cell"]))
    return trace


def test_seeded_episodes_are_deterministic(env_id: str) -> None:
    assert _rollout(env_id, seed=3, steps=200) == _rollout(env_id, seed=3, steps=200)
    starts = {_rollout(env_id, seed=s, steps=0)[0][0] for s in range(20)}
    assert len(starts) > 1, "the default start is uniform over many cells"


def test_labels_and_steps_agree_with_the_model(env_id: str, model: smc.envs.TabularModel) -> None:
    env = gymnasium.make(env_id)
    assert env.observation_space == gymnasium.spaces.Discrete(model.n_states)
    assert model.propositions == propositions_of(env) == env.unwrapped.propositions
    obs, info = env.reset(seed=11)
    assert obs in model.start_states
    assert info["labels"] == model.labels[obs]
    env.action_space.seed(11)
    for _ in range(300):
        action = env.action_space.sample()
        before = obs
        obs, _, terminated, _, info = env.step(action)
        assert model.transitions[before, action, obs] == 1.0
        assert info["labels"] == model.labels[obs]
        assert info["cell"] == env.unwrapped.cell_of(obs)
        assert terminated == model.terminal[obs]  # the episode ends exactly where the model says
        if terminated:
            obs, info = env.reset()


def test_model_is_a_valid_deterministic_table(model: smc.envs.TabularModel) -> None:
    assert model.transitions.dtype == np.float64
    assert np.array_equal(model.transitions.sum(axis=2), np.ones((model.n_states, model.n_actions)))
    assert model.successors.deterministic
    assert not model.transitions.flags.writeable


def test_start_cells_carry_no_object(env_id: str, model: smc.envs.TabularModel) -> None:
    env = gymnasium.make(env_id).unwrapped
    assert all(not env.layout.labels(env.cell_of(s)) for s in model.start_states)


def test_possible_labels_are_labels_of_entered_states(env_id: str, model: smc.envs.TabularModel) -> None:
    possible = possible_labels_of(gymnasium.make(env_id))
    assert possible is not None and frozenset() in possible
    assert possible <= set(model.labels)
    for proposition in model.propositions:
        assert any(proposition in labels for labels in possible), proposition


def test_episode_state_lives_on_the_instance(env_id: str) -> None:
    first, second = gymnasium.make(env_id), gymnasium.make(env_id)
    first.reset(seed=0)
    obs, _ = second.reset(seed=0)
    for action in [0, 1, 2, 3] * 10:
        first.step(action)
    assert second.unwrapped.agent_cell == second.unwrapped.cell_of(obs)
