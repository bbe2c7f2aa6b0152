"""Deep primitives: the networks, the network bundle format, and the learner against exact value iteration.

These need the ``smc[deep]`` extra (CI installs it); without PyTorch they skip.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from gymnasium import spaces
from hypothesis import given, settings
from hypothesis import strategies as st

torch = pytest.importorskip("torch")

from smc.envs import make_env, model_of  # noqa: E402
from smc.errors import FormatError, InputError  # noqa: E402
from smc.skills.bundle import load_bundle, manifest_digest  # noqa: E402
from smc.skills.deep import DeepGoalLearner, DQNConfig, reachable_goals  # noqa: E402
from smc.skills.exact import exact_values  # noqa: E402
from smc.skills.goals import ConstraintSpace  # noqa: E402
from smc.skills.netbundle import save_network_bundle  # noqa: E402
from smc.skills.networks import NATURE_CONV, NetworkSpec, build_pair, choose_network  # noqa: E402

#: The cheap version of the office benchmark (benchmarks/deep.py runs the full one).
OFFICE_TEST_CONFIG = DQNConfig(train_every=1, target_update_every=50, learning_rate=1e-3, batch_size=256, learning_starts=500)


@settings(max_examples=20, deadline=None)
@given(
    kind=st.sampled_from(["onehot", "mlp", "cnn"]),
    side=st.integers(7, 40),
    channels=st.integers(1, 4),
    hidden=st.lists(st.integers(1, 16), max_size=2),
    constraints=st.integers(0, 3),
    goals=st.integers(1, 6),
    actions=st.integers(1, 5),
)
def test_parameter_shapes_are_those_of_the_built_networks(kind, side, channels, hidden, constraints, goals, actions) -> None:
    if kind == "onehot":
        space = spaces.Discrete(side)
    elif kind == "mlp":
        space = spaces.Box(0, 1, (side,), dtype=np.float32)
    else:
        space = spaces.Box(0, 255, (side, side, channels), dtype=np.uint8)
    spec = choose_network(space, constraints=constraints, goals=goals, actions=actions, hidden=hidden)
    pair = build_pair(spec, torch)
    assert {name: tuple(t.shape) for name, t in pair.state_dict().items()} == spec.parameter_shapes()
    assert NetworkSpec.from_json(json.loads(json.dumps(spec.to_json())), "x") == spec


def test_the_network_is_chosen_from_the_observation_space() -> None:
    assert choose_network(spaces.Discrete(108), constraints=1, goals=18, actions=4).kind == "onehot"
    assert choose_network(spaces.Box(-1, 1, (8,)), constraints=0, goals=2, actions=2).kind == "mlp"
    big = choose_network(spaces.Box(0, 255, (84, 84, 3), dtype=np.uint8), constraints=5, goals=80, actions=4)
    assert big.kind == "cnn" and big.conv == NATURE_CONV and big.scale == pytest.approx(1 / 255)
    small = choose_network(spaces.Box(0, 255, (30, 30, 3), dtype=np.uint8), constraints=5, goals=80, actions=4)
    assert small.kind == "cnn" and small.conv[0][2] == 3
    with pytest.raises(InputError, match="no network reads"):
        choose_network(spaces.Dict({"a": spaces.Discrete(2)}), constraints=0, goals=1, actions=1)


@settings(max_examples=50, deadline=None)
@given(constraints=st.integers(0, 4), data=st.data())
def test_reachable_goals_are_those_whose_violated_set_contains_c(constraints, data) -> None:
    names = tuple(f"p{i}" for i in range(constraints))
    space = ConstraintSpace(names)
    goals = space.goals_of([frozenset()])
    table = reachable_goals(space, goals)
    c = data.draw(st.integers(0, space.size - 1))
    for g, goal in enumerate(goals):
        assert table[c, g] == (space.subset(c) <= goal.violated)


def test_the_step_size_decays_linearly_to_its_final_share_over_the_run() -> None:
    config = DQNConfig(learning_starts=10, train_every=1, batch_size=8, learning_rate=1e-3, learning_rate_final=0.25)
    learner = DeepGoalLearner(make_env("office"), (), config, seed=0)
    seen: list[tuple[int, float]] = []
    step = learner.optimizer.step

    def recording_step(*args, **kwargs):
        seen.append((learner.steps, learner.optimizer.param_groups[0]["lr"]))
        return step(*args, **kwargs)

    learner.optimizer.step = recording_step
    learner.run(120)
    assert len(seen) == 120 - 10 + 1
    for steps, rate in seen:
        assert rate == pytest.approx(1e-3 * (1 - 0.75 * steps / 120))
    assert seen[-1][1] == pytest.approx(0.25e-3)


@pytest.mark.parametrize("share", [0.0, -0.5, 1.5])
def test_a_final_step_size_share_outside_0_1_is_refused(share) -> None:
    with pytest.raises(InputError, match="final learning rate share"):
        DQNConfig(learning_rate_final=share)


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        ({"buffer_capacity": 10**13}, "buffer capacity must be an integer from 1 to 10,000,000"),
        ({"buffer_capacity": 1e13}, "buffer capacity must be an integer"),  # as JSON writes 10**13
        ({"batch_size": 10**9}, "batch size must be an integer from 1 to"),
        ({"hindsight_steps": 10**9}, "hindsight steps must be an integer from 0 to"),
        ({"episode_length": 0}, "episode length must be an integer from 1 to"),
        ({"threads": 10**6}, "threads must be an integer from 1 to"),
        ({"train_every": 4.0}, "train every must be an integer"),
        ({"learning_rate": float("nan")}, "must be finite numbers"),
        ({"max_grad_norm": float("inf")}, "must be finite numbers"),
    ],
)
def test_every_setting_a_resumed_learner_carries_is_bounded(settings, message) -> None:
    """A resumed learner's settings come from its learner.json: refused before a buffer is allocated."""
    with pytest.raises(InputError, match=message):
        DQNConfig(**settings)


def test_a_replay_buffer_larger_than_its_bound_is_refused_before_any_step() -> None:
    """Capacity times two observations: Moving Targets' 2,700-byte pictures, ten million of them, are 50 GiB."""
    with pytest.raises(InputError, match="replay buffer of 10,000,000 transitions of 2,700-byte observations"):
        DeepGoalLearner(make_env("moving-targets"), (), DQNConfig(buffer_capacity=10_000_000))


@pytest.fixture(scope="module")
def office_learner() -> DeepGoalLearner:
    env = make_env("office")
    learner = DeepGoalLearner(env, ("decoration",), OFFICE_TEST_CONFIG, seed=0)
    learner.run(6000)
    return learner


def test_office_one_hot_values_approach_value_iteration(office_learner) -> None:
    env = make_env("office")
    q_max, q_min, goals, _ = exact_values(model_of(env), ("decoration",))
    primitives = office_learner.primitives()
    assert primitives.goals == goals
    cells = np.arange(108)
    errors = []
    for c in (0, 1):
        learned_max, learned_min = primitives.batch_values(cells, np.full(108, c))
        errors.append(np.abs(learned_max - q_max[:, c, :, :4]))
        errors.append(np.abs(learned_min - q_min[:, c, :, :4]))
    error = np.concatenate([e.ravel() for e in errors])
    # The benchmark trains longer and reaches 0.05 everywhere; here, a sixth of the budget.
    assert float(np.mean(error)) < 0.03 and float(np.percentile(error, 99)) < 0.2


def test_office_skill_machine_from_the_networks_succeeds_from_every_start(office_learner) -> None:
    from smc.pipeline import skill_machine_for_env
    from smc.runtime import execute

    env = make_env("office")
    primitives = office_learner.primitives()
    task = Path(__file__).resolve().parents[2] / "tasks" / "office" / "coffee.ltl"
    sm, _ = skill_machine_for_env(task, env, bundle_constraints=primitives.constraints)
    starts = list(model_of(env).start_states)
    episodes = execute(sm, primitives, env, episodes=len(starts), start_states=starts, max_steps=200)
    assert all(e.success for e in episodes)


@pytest.fixture()
def saved(tmp_path, office_learner) -> Path:
    return save_network_bundle(office_learner.primitives(), tmp_path / "office-deep.wvf")


def test_network_bundles_round_trip_through_safetensors(saved) -> None:
    env = make_env("office")
    loaded = load_bundle(saved, env)
    assert sorted(p.name for p in saved.iterdir()) == ["manifest.json", "weights.safetensors"]
    manifest = json.loads((saved / "manifest.json").read_text())
    assert manifest["schema"] == "smc.wvf-network/2" and manifest["network"]["kind"] == "onehot"
    assert set(loaded.weights) == set(manifest["tensors"])
    first = loaded.batch_values(np.arange(108), np.zeros(108, dtype=int))
    again = load_bundle(saved).batch_values(np.arange(108), np.zeros(108, dtype=int))
    assert np.array_equal(first[0], again[0]) and np.array_equal(first[1], again[1])


def _rehash(bundle: Path, manifest: dict) -> None:
    import hashlib

    data = (bundle / "weights.safetensors").read_bytes()
    manifest["files"]["weights.safetensors"] = {"sha256": "sha256:" + hashlib.sha256(data).hexdigest(), "bytes": len(data)}
    manifest["sha256"] = manifest_digest(manifest)  # resealed: only the tensor-level checks can catch it now
    (bundle / "manifest.json").write_text(json.dumps(manifest))


def test_a_modified_weights_file_is_refused(saved) -> None:
    data = bytearray((saved / "weights.safetensors").read_bytes())
    data[-3] ^= 0xFF
    (saved / "weights.safetensors").write_bytes(bytes(data))
    with pytest.raises(FormatError, match="does not match its sha256"):
        load_bundle(saved)


def test_a_tensor_changed_behind_the_manifest_is_refused(saved) -> None:
    from safetensors.numpy import load, save

    manifest = json.loads((saved / "manifest.json").read_text())
    tensors = dict(load((saved / "weights.safetensors").read_bytes()))
    name = sorted(tensors)[0]
    tensors[name] = tensors[name] + 1.0
    (saved / "weights.safetensors").write_bytes(save(tensors))
    _rehash(saved, manifest)  # the file hash is right, the tensor hash is not
    with pytest.raises(FormatError, match=f"tensor {name} does not match its sha256"):
        load_bundle(saved)


def test_tensor_shapes_that_disagree_with_the_network_are_refused(saved) -> None:
    from safetensors.numpy import load, save

    manifest = json.loads((saved / "manifest.json").read_text())
    tensors = dict(load((saved / "weights.safetensors").read_bytes()))
    name = "q_max.head.0.bias"
    tensors[name] = np.zeros(7, dtype=np.float32)
    manifest["tensors"][name]["shape"] = [7]
    (saved / "weights.safetensors").write_bytes(save(tensors))
    _rehash(saved, manifest)
    with pytest.raises(FormatError, match="has shape"):
        load_bundle(saved)


def test_a_network_bundle_for_another_env_is_refused(saved) -> None:
    with pytest.raises(FormatError, match="another env"):
        load_bundle(saved, make_env("moving-targets"))
