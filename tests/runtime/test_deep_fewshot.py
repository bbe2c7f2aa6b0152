"""Few-shot learning over network-like primitives (a DQN Q_T on top of the skill machine), on Moving Targets."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from smc.envs import make_env
from smc.errors import InputError
from smc.pipeline import skill_machine_for_env
from smc.runtime import execute
from smc.runtime.execute import ZeroShotPolicy
from smc.skills.reference import ReferencePrimitives

pytest.importorskip("torch")

from smc.runtime.deep_fewshot import DeepFewShotConfig, learn_few_shot_deep  # noqa: E402

ANY = Path(__file__).resolve().parents[2] / "tasks" / "moving-targets" / "any.ltl"
CONFIG = DeepFewShotConfig(steps=300, eval_every=150, eval_episodes=2, eval_max_steps=30, learning_starts=64,
                           batch_size=16)


@pytest.fixture(scope="module")
def setting():
    env = make_env("moving-targets", observation="symbolic")
    primitives = ReferencePrimitives.for_env(env)
    sm, _ = skill_machine_for_env(ANY, env, bundle_constraints=primitives.constraints, repeat=True)
    return env, primitives, sm


def test_the_curve_starts_at_the_zero_shot_skill_machine(setting) -> None:
    env, primitives, sm = setting
    result = learn_few_shot_deep(sm, primitives, env, CONFIG)
    zero_shot = [execute(sm, primitives, env, seed=seed, max_steps=CONFIG.eval_max_steps)[0]
                 for seed in CONFIG.evaluation_seeds()]
    assert result.curve.steps == (0, 150, 300) and not result.interrupted and result.q is None
    assert result.curve.mean_return[0] == pytest.approx(np.mean([e.discounted_return for e in zero_shot]))
    assert result.curve.mean_return[0] > 0
    assert all(0 <= rate <= 1 for rate in result.curve.success_rate)


def test_without_the_skill_machine_learning_starts_from_nothing(setting) -> None:
    env, primitives, sm = setting
    plain = learn_few_shot_deep(sm, primitives, env, DeepFewShotConfig(
        steps=1, eval_every=1, eval_episodes=2, eval_max_steps=30, use_skill_machine=False))
    guided = learn_few_shot_deep(sm, primitives, env, DeepFewShotConfig(
        steps=1, eval_every=1, eval_episodes=2, eval_max_steps=30))
    # Q_T = 0 picks the first action (north) everywhere: it walks into the wall and stays.
    assert plain.curve.mean_return[0] < guided.curve.mean_return[0]


def test_stopping_keeps_a_curve_of_what_was_learned(setting) -> None:
    env, primitives, sm = setting
    result = learn_few_shot_deep(sm, primitives, env, CONFIG, should_stop=lambda: True)
    assert result.interrupted and result.curve.steps == (0, 150, 255)


def test_bad_settings_are_input_errors() -> None:
    with pytest.raises(InputError, match="eval episodes"):
        DeepFewShotConfig(eval_episodes=0)
    with pytest.raises(InputError, match="epsilon end"):
        DeepFewShotConfig(epsilon_end=1.5)


def test_learning_keeps_the_skill_machines_head_start(setting) -> None:
    # Enough updates for a DQN's first estimates to take over: the rule of the
    # tabular QL-SM, max(gamma Q_T, (1 - gamma) delta_Q), fell here to a fifth of
    # the zero-shot return; the skill machine's behaviour must survive them.
    env, primitives, sm = setting
    config = DeepFewShotConfig(steps=900, eval_every=300, eval_episodes=3, eval_max_steps=30, learning_starts=100,
                               train_every=1, batch_size=32, target_update_every=50)
    curve = learn_few_shot_deep(sm, primitives, env, config).curve
    assert curve.steps == (0, 300, 600, 900)
    assert curve.mean_return[0] > 0
    assert min(curve.mean_return) >= 0.8 * curve.mean_return[0], curve.mean_return


def test_the_result_carries_the_greedy_policy_it_evaluated(setting) -> None:
    env, primitives, sm = setting
    guided = learn_few_shot_deep(sm, primitives, env, DeepFewShotConfig(steps=1, eval_every=1, eval_episodes=1))
    plain = learn_few_shot_deep(sm, primitives, env, DeepFewShotConfig(steps=1, eval_every=1, eval_episodes=1,
                                                                        use_skill_machine=False))
    zero_shot = ZeroShotPolicy(sm, primitives)
    observation, _ = env.reset(seed=3)
    for _ in range(10):
        # Before any update, Q_T is the skill (with the machine) or 0 (without: the first action).
        assert guided.policy(observation, sm.initial, 0) == zero_shot.action(sm.initial, observation, 0)
        assert plain.policy(observation, sm.initial, 0) == 0
        observation, *_ = env.step(zero_shot.action(sm.initial, observation, 0))


def test_the_plain_dqn_can_have_the_world_value_functions_torso_and_training_aids(setting, monkeypatch) -> None:
    # benchmarks/deep.py's per-task comparator: the same VIN and the same DQNConfig aids as the WVFs.
    from smc.runtime import deep_fewshot
    from smc.skills.deep import DQNConfig

    aids = DQNConfig(network="vin", learning_starts=32, batch_size=16, target_update_every=7)
    config = DeepFewShotConfig.like(aids, steps=120, eval_every=120, eval_episodes=1, eval_max_steps=10,
                                    use_skill_machine=False)
    assert (config.network, config.learning_starts, config.batch_size, config.target_update_every) == ("vin", 32, 16, 7)
    assert (config.learning_rate_final, config.max_grad_norm) == (aids.learning_rate_final, aids.max_grad_norm)
    built = []
    real = deep_fewshot.build_network

    def recording(spec, torch):
        built.append(spec)
        return real(spec, torch)

    monkeypatch.setattr(deep_fewshot, "build_network", recording)
    env, primitives, sm = setting
    result = learn_few_shot_deep(sm, primitives, env, config)
    assert [spec.kind for spec in built] == ["vin", "vin"]  # online and target
    assert built[0].goals == sm.states and built[0].actions == 4 and built[0].gamma == sm.gamma
    observation, _ = env.reset(seed=0)
    assert result.policy(observation, sm.initial, 0) in range(4)
    with pytest.raises(InputError, match="plain DQN"):
        DeepFewShotConfig(network="vin")
