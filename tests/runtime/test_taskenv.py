"""The task env (a labelled env plus a reward machine, as a Gymnasium env) and the skill-machine policy over it.

References are independent of the wrapper: the raw labelled env stepped with
the same seed and actions, and the reward machine stepped by hand on its
labels; the policy is checked against the executor's recorded actions.
"""

from __future__ import annotations

import importlib.util
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given, settings
from hypothesis import strategies as st

import smc
from smc.envs import make_env
from smc.envs.registry import TASK_ENV_ID
from smc.errors import InputError, ParseError, UnachievableTaskError
from smc.runtime.policy import SkillMachinePolicy, skill_machine_policy
from smc.runtime.taskenv import TaskEnv, task_env

TASK = "F coffee & G !decoration"
PROPOSITIONS = ("a", "b", "c", "d", "coffee", "mail", "office", "decoration")
CELLS = 108  # the office's Discrete observation


@pytest.fixture(scope="module")
def office_task() -> TaskEnv:
    return task_env("office", "F (coffee & X F office) & G !decoration", counterfactual=True)


@pytest.mark.parametrize("make", [
    lambda: task_env("office", TASK),
    lambda: gymnasium.make(TASK_ENV_ID, env="office", task=TASK).unwrapped,
    lambda: task_env("four-rooms", "F top_left & G !bottom_right"),
], ids=["task_env", "gymnasium.make", "four-rooms"])
def test_gymnasium_env_checker_passes_without_warnings(make) -> None:
    env = make()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env)


def test_the_observation_is_a_flat_box_of_env_cell_machine_state_and_labels() -> None:
    env = task_env("office", TASK)
    machine_states = env.reward_machine.states
    assert env.observation_space == gymnasium.spaces.Box(0.0, 1.0, (CELLS + machine_states + len(PROPOSITIONS),),
                                                         np.float32)
    assert env.action_space == gymnasium.spaces.Discrete(4)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**16), actions=st.lists(st.integers(0, 3), min_size=1, max_size=120))
def test_reward_and_observation_follow_the_reward_machine(office_task: TaskEnv, seed: int, actions: list[int]) -> None:
    raw = make_env("office")
    machine = office_task.reward_machine
    obs, info = office_task.reset(seed=seed)
    raw_obs, raw_info = raw.reset(seed=seed)
    u = machine.initial
    _check_observation(obs, raw_obs, u, raw_info["labels"], machine.states)
    for action in actions:
        obs, reward, terminated, truncated, info = office_task.step(action)
        raw_obs, _, raw_terminated, raw_truncated, raw_info = raw.step(action)
        before, (u, expected) = u, machine.step(u, raw_info["labels"])
        assert reward == expected
        assert info["machine_state"] == u
        assert terminated == (u in machine.terminal_states or raw_terminated)
        assert truncated == raw_truncated
        _check_observation(obs, raw_obs, u, raw_info["labels"], machine.states)
        _check_counterfactuals(info["counterfactual"], machine, before, action, obs, reward, terminated,
                               raw_info["labels"])
        if terminated or truncated:
            break


def _check_observation(obs: np.ndarray, cell: int, u: int, labels: frozenset[str], machine_states: int) -> None:
    assert obs.dtype == np.float32
    env_part, rest = obs[:CELLS], obs[CELLS:]
    assert env_part.sum() == 1 and env_part[cell] == 1
    assert rest[:machine_states].tolist() == [float(i == u) for i in range(machine_states)]
    assert rest[machine_states:].tolist() == [float(p in labels) for p in PROPOSITIONS]


def _check_counterfactuals(experiences, machine, actual, action, next_obs, reward, terminated, labels) -> None:
    live = [u for u in range(machine.states) if u not in machine.terminal_states]
    assert len(experiences) == len(live)
    for u, (obs, taken, u_reward, u_next_obs, u_done) in zip(live, experiences):
        target, paid = machine.step(u, labels)
        assert taken == action and u_reward == paid
        assert obs[CELLS:CELLS + machine.states].argmax() == u
        assert u_next_obs[CELLS:CELLS + machine.states].argmax() == target
        assert u_done == (target in machine.terminal_states)  # the office never ends an episode itself
        if u == actual:
            assert (u_reward, u_done) == (reward, terminated) and np.array_equal(u_next_obs, next_obs)


def test_a_task_file_and_repeat_mode() -> None:
    from_file = task_env("office", "tasks/office/coffee.ltl")
    assert from_file.reward_machine == smc.compile_task("tasks/office/coffee.ltl").reward_machine
    assert task_env("office", "F coffee", repeat=True).reward_machine.repeat


@pytest.mark.parametrize("task", ["F office", "F (mail & X F coffee) & F office", TASK])
def test_the_policy_takes_the_executors_actions_and_tracks_its_constraints(task: str) -> None:
    """Episode by episode, step by step; "F office" walks through decoration, so constraints get violated."""
    env = task_env("office", task)
    policy = skill_machine_policy(env)
    assert policy.primitives.constraints == ("decoration",)
    episodes = smc.execute(policy.skill_machine, policy.primitives, make_env("office"), episodes=25, seed=7,
                           record=True)
    obs, _ = env.reset(seed=7)
    state, violated_somewhere = None, False
    for episode in episodes:
        taken, violated, start, done = [], [], True, False
        while not done:
            action, state = policy.predict(obs, state, np.array([start]))
            taken.append(int(action))
            violated.append(int(state[0][0]))
            obs, _, terminated, truncated, _ = env.step(action)
            start, done = False, terminated or truncated
        assert tuple(taken) == episode.actions
        assert violated == _violated_decoration(episode)
        violated_somewhere |= any(violated)
        obs, _ = env.reset()
    assert violated_somewhere or task != "F office"


def _violated_decoration(episode: smc.runtime.Episode) -> list[int]:
    """The violated set before each step, by the rule written out: ``c' = c | l'`` over {decoration} (a state a
    step entered showed it), restarted to nothing violated whenever the machine moves or pays (the state that
    step entered starts the next stage's trace, which does not read its labels)."""
    violated, out = 0, []  # office starts carry no labels
    for u, next_u, reward, labels in zip(episode.machine_states, episode.machine_states[1:], episode.rewards,
                                          episode.labels):
        out.append(violated)
        violated = violated | ("decoration" in labels) if next_u == u and reward == 0 else 0
    return out


@pytest.mark.parametrize("task", ["F office", "F (mail & X F coffee) & F office"])
def test_the_global_planner_takes_the_executors_actions(task: str) -> None:
    """``planner=None`` is what ``smc run`` runs by default: the global plan over the office's state goals."""
    policy = skill_machine_policy("office", task, planner=None)
    assert policy.planner == "global"
    episodes = smc.execute(policy.skill_machine, policy.primitives, make_env("office"), episodes=15, seed=3,
                           record=True, planner="global")
    env = task_env("office", task)
    obs, _ = env.reset(seed=3)
    for episode in episodes:
        taken, state, done = [], None, False  # a fresh state starts an episode, as episode_start does
        while not done:
            action, state = policy.predict(obs, state)
            taken.append(int(action))
            obs, _, terminated, truncated, _ = env.step(action)
            done = terminated or truncated
        assert tuple(taken) == episode.actions
        obs, _ = env.reset()
    greedy = smc.execute(policy.skill_machine, policy.primitives, make_env("office"), episodes=15, seed=3,
                         record=True, planner="greedy")
    assert [e.actions for e in greedy] != [e.actions for e in episodes]  # the two planners are told apart


def test_a_state_given_is_left_as_it_was() -> None:
    policy = skill_machine_policy("office", "F office", planner="global")
    env = task_env("office", "F office")
    action, state = policy.predict(env.reset(seed=0)[0])
    follower = state[3][0]
    leg = follower.leg
    obs = env.step(int(action))[0]
    first, after = policy.predict(obs, state)
    assert state[3][0] is follower and follower.leg == leg and after[3][0] is not follower
    again, _ = policy.predict(obs, state)
    assert int(again) == int(first)


def test_the_policy_predicts_a_batch_as_each_env_alone() -> None:
    envs = [task_env("office", "F office") for _ in range(3)]
    policy = skill_machine_policy(envs[0])
    observations = [env.reset(seed=seed)[0] for seed, env in enumerate(envs)]
    alone = [None, None, None]
    state = None
    for _ in range(12):
        actions, state = policy.predict(np.stack(observations), state, np.array([state is None] * 3))
        for i, env in enumerate(envs):
            single, alone[i] = policy.predict(observations[i], alone[i])
            assert int(single) == actions[i]
            observations[i], *_ = env.step(actions[i])


def test_deep_primitives_over_image_observations_in_repeat_mode() -> None:
    pytest.importorskip("torch", reason="the moving-targets bundle is a network (pip install 'smc[deep]')")
    env = task_env("moving-targets", "F (blue & square)", repeat=True)
    policy = skill_machine_policy(env)
    (episode,) = smc.execute(policy.skill_machine, policy.primitives, make_env("moving-targets"), seed=1,
                             max_steps=20, record=True)
    obs, _ = env.reset(seed=1)
    taken, state = [], None
    for _ in episode.actions:
        action, state = policy.predict(obs[None], state)
        taken.append(int(action[0]))
        obs, *_ = env.step(taken[-1])
    assert tuple(taken) == episode.actions


def test_unknown_env_is_an_input_error() -> None:
    with pytest.raises(InputError, match="unknown environment 'ofice'") as caught:
        task_env("ofice", TASK)
    assert "office" in (caught.value.hint or "")


def test_a_proposition_the_env_lacks_is_an_input_error() -> None:
    with pytest.raises(InputError, match=r"proposition 'tea' does not exist in env office .*coffee"):
        task_env("office", "F tea")


def test_a_task_never_achieved_is_refused() -> None:
    with pytest.raises(UnachievableTaskError, match="can never be achieved"):
        task_env("office", "F coffee & G !coffee")


def test_bad_task_text_is_a_parse_error() -> None:
    with pytest.raises(ParseError):
        task_env("office", "F (coffee")


def test_a_missing_task_file_is_an_input_error() -> None:
    with pytest.raises(InputError, match="nothing.ltl"):
        task_env("office", "nothing.ltl")


def test_policy_refusals() -> None:
    with pytest.raises(InputError, match="not a task env"):
        skill_machine_policy(make_env("office"))
    with pytest.raises(InputError, match="give the task"):
        skill_machine_policy("office")
    with pytest.raises(InputError, match="already has its task"):
        skill_machine_policy(task_env("office", TASK), TASK)
    with pytest.raises(InputError, match="no shipped bundle"):
        skill_machine_policy(task_env(make_env("FrozenLake8x8-v1"), "F goal"))
    with pytest.raises(InputError, match="width"):
        skill_machine_policy("office", TASK).predict(np.zeros(5, np.float32))


def test_env_options_need_an_env_name() -> None:
    with pytest.raises(InputError, match="env options"):
        task_env(make_env("office"), TASK, start="classic")


def test_a_policy_for_the_registered_id() -> None:
    env = gymnasium.make(TASK_ENV_ID, env="office", task="F office")
    policy = skill_machine_policy(env)
    obs, _ = env.reset(seed=0)
    action, _ = policy.predict(obs)
    assert env.action_space.contains(int(action))


def test_the_library_exports() -> None:
    assert smc.task_env is task_env and smc.skill_machine_policy is skill_machine_policy
    assert smc.TaskEnv is TaskEnv and smc.SkillMachinePolicy is SkillMachinePolicy


@pytest.mark.skipif(importlib.util.find_spec("stable_baselines3") is None,
                    reason="stable-baselines3 is in the test extra: pip install 'smc[test]'")
def test_sb3_dqn_trains_and_evaluate_policy_scores_the_skill_machine_as_the_executor_does() -> None:
    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import DummyVecEnv

    torch.set_num_threads(1)
    env = task_env("office", TASK, max_episode_steps=100)
    model = sb3.DQN("MlpPolicy", env, learning_starts=200, train_freq=4, seed=0, device="cpu")
    model.learn(2000)
    assert model.num_timesteps == 2000 and model.replay_buffer.observations.shape[-1] == env.observation_space.shape[0]
    trained, _ = evaluate_policy(model, task_env("office", TASK, max_episode_steps=100), n_eval_episodes=2, warn=False)
    assert 0.0 <= trained <= 1.0

    policy = smc.skill_machine_policy("office", TASK)
    for seed in (0, 5):
        vec = DummyVecEnv([lambda: task_env("office", TASK)])
        vec.seed(seed)
        rewards, lengths = evaluate_policy(policy, vec, n_eval_episodes=20, return_episode_rewards=True, warn=False)
        episodes = smc.execute(policy.skill_machine, policy.primitives, make_env("office"), episodes=20, seed=seed)
        assert rewards == [e.total_reward for e in episodes]
        assert lengths == [e.steps for e in episodes]


@pytest.mark.skipif(importlib.util.find_spec("stable_baselines3") is None,
                    reason="stable-baselines3 is in the test extra: pip install 'smc[test]'")
def test_counterfactual_experiences_go_into_an_sb3_replay_buffer_as_they_are() -> None:
    from stable_baselines3.common.buffers import ReplayBuffer

    env = task_env("office", "F (coffee & X F office) & G !decoration", counterfactual=True)
    buffer = ReplayBuffer(64, env.observation_space, env.action_space, device="cpu")
    env.reset(seed=0)
    added = 0
    for action in [0, 1, 2, 3, 3, 2]:
        *_, info = env.step(action)
        for obs, taken, reward, next_obs, terminated in info["counterfactual"]:
            buffer.add(obs, next_obs, np.array(taken), np.array(reward), np.array(terminated), [{}])
            added += 1
    assert buffer.size() == added == 12
    states = env.reward_machine.states
    one_hots = buffer.observations[:added, 0, : CELLS + states]
    assert np.array_equal(one_hots.sum(axis=1), np.full(added, 2.0))  # one cell, one machine state
    assert sorted(one_hots[:, CELLS:].argmax(axis=1).tolist()) == sorted([0, 1] * 6)  # both live states, every step
