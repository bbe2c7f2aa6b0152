"""Goal-oriented Q-learning: convergence to the exact values, reproducibility, resume."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

from smc.envs import make_env
from smc.errors import FormatError, InputError
from smc.skills import GoalQLearner, QLearningConfig, value_iteration
from smc.skills.bundle import npz_bytes


def _greedy(table):
    return table[..., :-1].argmax(axis=-1)


def test_converges_to_exact_values_on_deterministic_frozen_lake():
    env = make_env("frozen-lake", is_slippery=False)
    exact = value_iteration(env)
    learner = GoalQLearner(env, (), seed=0)
    learner.run(4000)
    learned = learner.primitives()
    assert learned.goals == exact.goals
    np.testing.assert_allclose(learned.q_max, exact.q_max, atol=1e-6)
    np.testing.assert_allclose(learned.q_min, exact.q_min, atol=1e-6)
    assert np.array_equal(_greedy(learned.q_max), _greedy(exact.q_max))


def test_office_learned_equals_exact_with_constraints():
    env = make_env("office")
    exact = value_iteration(env, ("decoration",))
    learner = GoalQLearner(env, ("decoration",), seed=0)
    learner.run(20_000)
    learned = learner.primitives()
    assert learned.goals == exact.goals
    # A learning rate of 1 on a deterministic env backs up exactly what value
    # iteration computes, so the converged tables agree to the last bit.
    assert np.array_equal(learned.q_max, exact.q_max)
    assert np.array_equal(learned.q_min, exact.q_min)


def test_stochastic_frozen_lake_approaches_exact_values():
    env = make_env("frozen-lake")
    exact = value_iteration(env)
    config = QLearningConfig(learning_rate=0.05)
    learner = GoalQLearner(env, (), config, seed=0)
    learner.run(20_000)
    learned = learner.primitives()
    assert learned.goals == exact.goals
    goal = next(i for i, g in enumerate(exact.goals) if g.labels == frozenset({"goal"}))
    # State values of the primitive "reach the goal": Q-learning's max over
    # noisy estimates overestimates a little on a slippery lake. Measured over
    # seeds 0-3: mean error 0.009-0.038, largest 0.067-0.148; the bounds are
    # the worst seed's with a margin of 1.6x.
    error = learned.q_max[:, 0, goal].max(axis=-1) - exact.q_max[:, 0, goal].max(axis=-1)
    assert np.abs(error).mean() < 0.06
    assert np.abs(error).max() < 0.25
    # Over the whole table (every goal, action and state): at a constant learning rate alpha each estimate
    # keeps fluctuating about its fixed point with a standard deviation of at most
    # sigma * sqrt(alpha / (2 - alpha)), sigma <= 1 for targets in [-1, 1]: 0.16 at alpha 0.05; three of
    # those, 0.48, bounds the largest of these few hundred entries once learning has converged. After 2,000
    # of the 20,000 steps the largest error is still 0.6 to 1.1 (seeds 0 to 3): not converged.
    alpha = config.learning_rate
    assert np.abs(learned.q_max - exact.q_max).max() < 3 * np.sqrt(alpha / (2 - alpha))


def test_same_seed_same_bytes_other_seed_other_bytes():
    def run(seed):
        learner = GoalQLearner(make_env("four-rooms"), (), seed=seed)
        learner.run(1500)
        return npz_bytes(learner.state())

    assert run(5) == run(5)
    assert run(5) != run(6)


def test_resume_from_an_episode_boundary_is_bit_identical():
    env = make_env("office")
    straight = GoalQLearner(env, ("decoration",), seed=2)
    straight.run(3000)

    first = GoalQLearner(make_env("office"), ("decoration",), seed=2)
    first.run(3000, on_episode=lambda learner: learner.steps >= 1200)
    assert 1200 <= first.steps < 3000
    saved = {k: np.array(v) for k, v in first.state().items()}
    resumed = GoalQLearner.restore(make_env("office"), saved)
    resumed.run(3000)
    assert npz_bytes(resumed.state()) == npz_bytes(straight.state())


def test_should_stop_stops_mid_episode():
    learner = GoalQLearner(make_env("office"), (), seed=0)
    calls = []
    learner.run(10_000, should_stop=lambda: len(calls) > 50 or calls.append(1))
    assert 0 < learner.steps < 100
    primitives = learner.primitives(steps_requested=10_000, partial=True)
    assert primitives.partial and primitives.steps == learner.steps


def test_unvisited_states_have_penalty_terminate_values():
    learner = GoalQLearner(make_env("office", start="classic"), (), QLearningConfig(episode_length=3), seed=0)
    learner.run(3)
    primitives = learner.primitives()
    far = make_env("office").unwrapped.state_of((11, 8))
    assert np.all(primitives.q_max[far, :, :, -1] == -1.0)


def test_errors():
    with pytest.raises(InputError, match="Discrete"):
        GoalQLearner(_Boxed(), ())
    with pytest.raises(InputError, match="not a proposition"):
        GoalQLearner(make_env("office"), ("coffe",))
    with pytest.raises(InputError, match="learning rate"):
        QLearningConfig(learning_rate=0.0)
    with pytest.raises(InputError, match="gamma"):
        QLearningConfig(gamma=1.0)
    learner = GoalQLearner(make_env("office"), (), seed=0)
    learner.run(200)
    state = learner.state()
    state["q_max"] = state["q_max"][:, :, :1]
    with pytest.raises(FormatError, match="shape"):
        GoalQLearner.restore(make_env("office"), state)
    with pytest.raises(FormatError, match="another env"):
        GoalQLearner.restore(make_env("office-sink"), learner.state())


class _Boxed(gymnasium.Env):
    """A labelled env with a continuous observation space."""

    observation_space = gymnasium.spaces.Box(0.0, 1.0, (2,))
    action_space = gymnasium.spaces.Discrete(2)
    propositions = ("p",)


def _scalars(state, **changes):
    import json

    scalars = json.loads(str(state["scalars"][()]))
    scalars.update(changes)
    return np.array(json.dumps(scalars))


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda s: s.pop("q_min"), "lacks the array 'q_min'"),
        (lambda s: s.update(terminal=np.zeros(3, dtype=bool)), "'terminal' does not have shape"),
        (lambda s: s.update(label_id=s["label_id"] + 100), "'label_id' names label sets"),
        (lambda s: s.update(replay_next=s["replay_next"] + 1000), "out of range"),
        (lambda s: s.update(replay_actions=s["replay_actions"][:5]), "replay buffer is inconsistent"),
        (lambda s: s.update(scalars=_scalars(s, replay_position=10**9)), "replay buffer is inconsistent"),
        (lambda s: s.update(scalars=_scalars(s, rng={"bit_generator": "MT19937"})), "malformed"),
        (lambda s: s.update(scalars=_scalars(s, label_sets=[["nope"]])), "unknown propositions"),
    ],
)
def test_restore_refuses_a_modified_state(edit, message):
    # learner.npz is hash-checked, but a consistent edit (hash fixed up) must
    # still be refused with a FormatError, never an IndexError or half-used.
    learner = GoalQLearner(make_env("office"), ("decoration",), seed=0)
    learner.run(300)
    state = {k: np.array(v) for k, v in learner.state().items()}
    edit(state)
    with pytest.raises(FormatError, match=message):
        GoalQLearner.restore(make_env("office"), state)


def test_train_bundle_checkpoints_reports_progress_and_stops_with_a_partial_bundle(tmp_path):
    from smc.skills import load_bundle
    from smc.skills.train import TrainOptions, train_bundle

    env = make_env("four-rooms")
    seen = []
    result = train_bundle(
        env, tmp_path / "fr.wvf", TrainOptions(steps=3000, checkpoint_every=1000), on_progress=seen.append
    )
    assert not result.interrupted and result.steps == result.total == 3000
    assert [p.steps for p in seen] == sorted(p.steps for p in seen) and seen[-1].steps == 3000
    assert load_bundle(result.path, env).steps == 3000
    calls = []
    stopped = train_bundle(
        env, tmp_path / "stopped.wvf", TrainOptions(steps=50_000), should_stop=lambda: len(calls) > 500 or calls.append(1)
    )
    assert stopped.interrupted and stopped.steps < 50_000
    partial = load_bundle(stopped.path, env)
    assert partial.partial and partial.steps == stopped.steps


def test_state_goals_learned_equal_exact_on_the_office():
    """Goals per state: the same learner, run on the thesis' goal space, reaches the exact tables."""
    env = make_env("office")
    exact = value_iteration(env, ("decoration",), goals="states")
    learner = GoalQLearner(env, ("decoration",), seed=0, goals="states")
    learner.run(8_000)  # equal from 7,000 steps with this seed (benchmarks/planner.py: 5,000-7,000 over 3 seeds)
    learned = learner.primitives()
    assert learned.goal_kind == "states" and learned.goals == exact.goals
    assert np.array_equal(learned.q_max, exact.q_max)
    assert np.array_equal(learned.q_min, exact.q_min)


def test_state_goals_cover_only_the_states_seen_and_resume_bit_identically():
    env = make_env("four-rooms")
    learner = GoalQLearner(env, (), seed=3, goals="states")
    learner.run(150)
    early = learner.primitives()
    seen = np.flatnonzero(learner.label_id >= 0)
    assert early.goal_states == tuple(seen) and len(seen) < 104
    resumed = GoalQLearner.restore(env, {k: np.array(v) for k, v in learner.state().items()})
    assert resumed.goals == "states"
    learner.run(600)
    resumed.run(600)
    assert np.array_equal(learner.primitives().q_max, resumed.primitives().q_max)


def test_state_goals_too_big_for_a_table_are_refused():
    with pytest.raises(InputError, match="state goals for 2700 states .* MiB"):
        GoalQLearner(make_env("office-long"), ("decoration",), goals="states")
    with pytest.raises(InputError, match="goals must be one of labels, states"):
        GoalQLearner(make_env("office"), goals="cells")
