"""Actor-critic bundles: TD3 primitives survive a save and a load, and a tampered tensor is refused."""

from __future__ import annotations

import json

import numpy as np
import pytest

from smc.errors import FormatError

pytest.importorskip("torch", reason="TD3 needs pip install 'smc[deep]'")

from safetensors.numpy import load, save  # noqa: E402

from smc.skills.bundle import file_entry, load_bundle, manifest_digest  # noqa: E402
from smc.skills.td3 import (  # noqa: E402
    ActorCriticPrimitives,
    ActorCriticSpec,
    TD3Config,
    TD3GoalLearner,
    build_actor_critics,
    goal_rows,
)
from smc.skills.td3_bundle import ACTOR_CRITIC_SCHEMA, save_actor_critic_bundle  # noqa: E402
from tests.skills.test_td3 import Reach  # noqa: E402


@pytest.fixture()
def saved(tmp_path):
    learner = TD3GoalLearner(Reach(), (), TD3Config(hidden=(8,), learning_starts=10, batch_size=8), seed=3)
    learner.run(30)
    path = tmp_path / "reach.wvf"
    tensors, scalars = learner.state()
    save_actor_critic_bundle(learner.primitives(steps_requested=50, partial=True), path,
                             learner_tensors=tensors, learner_scalars=scalars)
    return learner, path


def test_an_actor_critic_bundle_round_trips_with_its_action_box(saved) -> None:
    learner, path = saved
    manifest = json.loads((path / "manifest.json").read_text())
    assert manifest["schema"] == ACTOR_CRITIC_SCHEMA
    assert manifest["actions"] == {"shape": [1], "low": [-1.0], "high": [1.0]}
    assert manifest["network"] == {"kind": "td3", "observation_size": 1, "constraints": 0, "goals": 2, "hidden": [8],
                                   "goal_heads": True}
    assert "q_max.actor.body.2.weight" in manifest["tensors"] and "q_min.critic.q2.0.bias" in manifest["tensors"]
    loaded = load_bundle(path, Reach())
    assert isinstance(loaded, ActorCriticPrimitives)
    assert (loaded.steps, loaded.steps_requested, loaded.partial, loaded.method) == (30, 50, True, "td3")
    assert loaded.weights.keys() == learner.weights().keys()
    for name, array in learner.weights().items():
        np.testing.assert_array_equal(loaded.weights[name], array)
    xs = np.linspace(-1, 0.7, 5)[:, None]
    actions, values = loaded.act(xs, np.zeros(5, dtype=np.int64))
    assert actions.shape == (5, 2, 2, 1) and values.shape == (5, 2, 2)
    np.testing.assert_allclose(actions[:, 0], learner.policy(xs, np.zeros(5, dtype=np.int64), "q_max"), rtol=1e-6)
    np.testing.assert_allclose(
        values[:, 1, 0], learner.critic_values(xs, np.zeros(5, dtype=np.int64), actions[:, 1, 0], "q_min")[:, 0], rtol=1e-6
    )


def test_a_tampered_actor_tensor_is_refused_even_with_the_files_resealed(saved) -> None:
    _, path = saved
    weights = dict(load((path / "weights.safetensors").read_bytes()))
    weights["q_max.actor.body.0.weight"] = weights["q_max.actor.body.0.weight"] + np.float32(0.5)
    data = save(weights)
    (path / "weights.safetensors").write_bytes(data)
    manifest = json.loads((path / "manifest.json").read_text())
    manifest["files"]["weights.safetensors"] = file_entry(data)
    manifest["sha256"] = manifest_digest(manifest)
    (path / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(FormatError, match=r"tensor q_max\.actor\.body\.0\.weight does not match its sha256"):
        load_bundle(path, Reach())


def test_an_action_box_that_does_not_fit_the_tensors_is_refused(saved) -> None:
    _, path = saved
    manifest = json.loads((path / "manifest.json").read_text())
    manifest["actions"] = {"shape": [2], "low": [-1.0, -1.0], "high": [1.0, 1.0]}
    manifest["sha256"] = manifest_digest(manifest)
    (path / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(FormatError, match=r"tensor q_max\.actor\.body\.2\.bias has shape \(2,\), the network td3 mlp 8, a head "
                                          r"per goal -> 2 goals x Box\(2\) needs \(4,\)"):
        load_bundle(path)


@pytest.mark.parametrize("goal_heads", [True, False])
@pytest.mark.parametrize("hidden", [(), (5,), (4, 3)])
def test_parameter_shapes_are_those_of_the_built_networks(goal_heads, hidden) -> None:
    torch = pytest.importorskip("torch")
    spec = ActorCriticSpec(observation_size=3, constraints=1, goals=4, hidden=hidden, low=(-1.0, 0.0),
                           high=(1.0, 2.0), goal_heads=goal_heads)
    module = build_actor_critics(torch, spec.features, np.array(spec.low), np.array(spec.high), hidden, spec.heads)
    assert {name: tuple(t.shape) for name, t in module.state_dict().items()} == spec.parameter_shapes()
    assert ActorCriticSpec.from_json(json.loads(json.dumps(spec.network_json())), spec.actions_json(), "x") == spec


def test_each_row_reads_the_head_of_its_own_goal() -> None:
    # With heads, an actor's action and a critic's value for a row are the
    # outputs of that row's goal (its one-hot, the row's last features) among
    # every goal's outputs of the same layers.
    torch = pytest.importorskip("torch")
    torch.manual_seed(0)
    goals, actions = 3, 2
    low, high = np.array([-1.0, 0.0]), np.array([1.0, 2.0])
    module = build_actor_critics(torch, 2 + goals, low, high, (6,), goals)
    observations = torch.randn(4, 2)
    rows = goal_rows(torch, observations, torch.zeros(4, 0), goals)  # goal-major: row 3 * i + g has goal g
    with torch.no_grad():
        wvf = module["q_max"]
        every = torch.tanh(wvf.actor.body(rows)).view(-1, goals, actions)
        action = wvf.actor(rows)
        q1, q2 = wvf.critic(rows, action)
        joined = torch.cat([rows, action], dim=1)
        for row in range(len(rows)):
            goal = row % goals
            expected = (torch.as_tensor(high + low) / 2 + torch.as_tensor(high - low) / 2 * every[row, goal]).float()
            torch.testing.assert_close(action[row], expected)
            torch.testing.assert_close(q1[row], wvf.critic.q1(joined)[row, goal])
            torch.testing.assert_close(q2[row], wvf.critic.q2(joined)[row, goal])


def test_a_manifest_from_before_goal_heads_reads_as_goal_input_only() -> None:
    old = {"kind": "td3", "observation_size": 1, "constraints": 0, "goals": 2, "hidden": [8]}
    actions = {"shape": [1], "low": [-1.0], "high": [1.0]}
    spec = ActorCriticSpec.from_json(old, actions, "m.json")
    assert not spec.goal_heads and spec.heads == 0
    assert spec.parameter_shapes()["q_max.critic.q1.2.weight"] == (1, 8)
    with pytest.raises(FormatError, match="goal_heads must be true or false"):
        ActorCriticSpec.from_json({**old, "goal_heads": 1}, actions, "m.json")
    with pytest.raises(FormatError, match="must have exactly"):
        ActorCriticSpec.from_json({**old, "heads": True}, actions, "m.json")
