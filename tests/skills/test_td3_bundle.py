"""Actor-critic bundles: TD3 primitives survive a save and a load, and a tampered tensor is refused."""

from __future__ import annotations

import json

import numpy as np
import pytest

from smc.errors import FormatError

pytest.importorskip("torch", reason="TD3 needs pip install 'smc[deep]'")

from safetensors.numpy import load, save  # noqa: E402

from smc.skills.bundle import file_entry, load_bundle, manifest_digest  # noqa: E402
from smc.skills.td3 import ActorCriticPrimitives, TD3Config, TD3GoalLearner  # noqa: E402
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
    assert manifest["network"] == {"kind": "td3", "observation_size": 1, "constraints": 0, "goals": 2, "hidden": [8]}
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
    with pytest.raises(FormatError, match=r"tensor q_max\.actor\.body\.2\.bias has shape \(1,\), the network td3 mlp 8 -> 2 goals x Box\(2\) needs \(2,\)"):
        load_bundle(path)
