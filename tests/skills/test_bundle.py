"""WVF bundles: round trip, reproducible bytes, refusal of anything damaged or foreign."""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from smc.envs import SHORT_NAMES, make_env
from smc.errors import FormatError, InputError, OutputError
from smc.skills import (
    SCHEMA,
    GoalQLearner,
    default_bundle,
    load_bundle,
    read_learner_state,
    save_bundle,
    shipped_bundles,
    value_iteration,
)
from smc.skills.bundle import manifest_digest
from smc.skills.ship import NETWORK_BUNDLES, SHIPPED, bundle_directory, stale_bundles


@pytest.fixture(scope="module")
def office_primitives():
    env = make_env("office")
    return value_iteration(env, ("decoration",))


@pytest.fixture()
def bundle(tmp_path, office_primitives):
    return save_bundle(office_primitives, tmp_path / "office.wvf")


def _manifest(path: Path) -> dict:
    return json.loads((path / "manifest.json").read_text())


def _write_manifest(path: Path, manifest: dict) -> None:
    """Write an edited manifest with its hash recomputed: a consistent writer with a wrong field."""
    manifest["sha256"] = manifest_digest(manifest)
    (path / "manifest.json").write_text(json.dumps(manifest))


@pytest.mark.parametrize(
    "edit",
    [
        lambda m: m.update(gamma=0.5),
        lambda m: m.update(steps=10**6),
        lambda m: m.update(partial=not m["partial"]),
        lambda m: m["hyperparameters"].update(tolerance=1.0),
        lambda m: m.pop("sha256"),
    ],
)
def test_any_manifest_edit_is_detected_by_its_hash(bundle, edit):
    manifest = _manifest(bundle)
    edit(manifest)
    (bundle / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(FormatError, match="sha256"):
        load_bundle(bundle)


def test_round_trip(bundle, office_primitives):
    loaded = load_bundle(bundle, make_env("office"))
    for name in ("goals", "constraints", "gamma", "env", "method", "steps", "iterations", "seed", "partial"):
        assert getattr(loaded, name) == getattr(office_primitives, name), name
    assert np.array_equal(loaded.q_max, office_primitives.q_max)
    assert np.array_equal(loaded.q_min, office_primitives.q_min)
    assert not loaded.q_max.flags.writeable


def test_manifest_fields(bundle):
    manifest = _manifest(bundle)
    assert manifest["schema"] == SCHEMA == "smc.wvf-bundle/2"
    assert manifest["goal_kind"] == "labels"
    assert manifest["env"]["id"] == "smc/Office-v0"
    assert manifest["env"]["fingerprint"].startswith("sha256:")
    assert manifest["constraints"] == ["decoration"]
    assert manifest["goals"][:2] == [{"labels": [], "violated": []}, {"labels": [], "violated": ["decoration"]}]
    assert manifest["rewards"] == {"r_max": 1.0, "r_min": 0.0, "penalty": -1.0}
    assert manifest["actions"] == {"env": 4, "terminate": 4}
    assert manifest["arrays"]["q_max"]["shape"] == [108, 2, 18, 5]
    assert manifest["arrays"]["q_max"]["dtype"] == "float32"
    assert set(manifest["files"]) == {"arrays.npz"}
    assert sorted(os.listdir(bundle)) == ["arrays.npz", "manifest.json"]


def test_same_primitives_same_bytes(tmp_path, office_primitives):
    a = save_bundle(office_primitives, tmp_path / "a.wvf")
    b = save_bundle(office_primitives, tmp_path / "b.wvf")
    for name in ("arrays.npz", "manifest.json"):
        assert (a / name).read_bytes() == (b / name).read_bytes()


def test_overwrites_a_bundle_atomically_but_nothing_else(tmp_path, office_primitives):
    target = save_bundle(office_primitives, tmp_path / "x.wvf")
    save_bundle(office_primitives.replace(partial=True), target)
    assert load_bundle(target).partial
    assert [p.name for p in tmp_path.iterdir()] == ["x.wvf"]  # no temporary left behind
    other = tmp_path / "not-a-bundle"
    other.mkdir()
    (other / "precious.txt").write_text("keep me")
    with pytest.raises(InputError, match="not a WVF bundle"):
        save_bundle(office_primitives, other)
    assert (other / "precious.txt").read_text() == "keep me"
    with pytest.raises(InputError, match="does not exist"):
        save_bundle(office_primitives, tmp_path / "missing" / "x.wvf")


def test_failed_write_keeps_the_old_bundle(tmp_path, office_primitives, monkeypatch):
    target = save_bundle(office_primitives, tmp_path / "x.wvf")
    before = (target / "manifest.json").read_bytes()
    real_rename = os.rename

    def failing_rename(src, dst):
        if Path(dst) == target and Path(src).name.endswith(".tmp"):
            raise OSError("disk full")
        return real_rename(src, dst)

    monkeypatch.setattr(os, "rename", failing_rename)
    with pytest.raises(OutputError, match="disk full"):
        save_bundle(office_primitives.replace(partial=True), target)
    monkeypatch.undo()
    assert (target / "manifest.json").read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["x.wvf"]


def test_truncated_arrays_refused(bundle):
    data = (bundle / "arrays.npz").read_bytes()
    (bundle / "arrays.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(FormatError, match="arrays.npz does not match the manifest"):
        load_bundle(bundle)


def test_tampered_arrays_refused_even_with_a_matching_file_hash(bundle):
    # Rewrite the archive with one value changed and fix up the file hash:
    # the per-array hash still catches it.
    from smc.skills.bundle import file_entry, npz_bytes

    with np.load(bundle / "arrays.npz") as archive:
        arrays = {k: archive[k].copy() for k in archive.files}
    arrays["q_max"][0, 0, 0, 0] = 0.5
    data = npz_bytes(arrays)
    (bundle / "arrays.npz").write_bytes(data)
    manifest = _manifest(bundle)
    manifest["files"]["arrays.npz"] = file_entry(data)
    _write_manifest(bundle, manifest)
    with pytest.raises(FormatError, match="array q_max does not match its sha256"):
        load_bundle(bundle)


def test_corrupt_archive_with_a_matching_file_hash_refused(bundle):
    # Damage the LZMA stream of a member and fix up the file hash: reading the
    # member fails inside the decompressor, which must still be a FormatError.
    import io
    import zipfile

    from smc.skills.bundle import file_entry

    data = bytearray((bundle / "arrays.npz").read_bytes())
    with zipfile.ZipFile(io.BytesIO(bytes(data))) as archive:
        member = archive.infolist()[0]
    start = member.header_offset + 30 + len(member.filename) + len(member.extra) + 20
    for i in range(start, start + 40):
        data[i] ^= 0x5A
    (bundle / "arrays.npz").write_bytes(bytes(data))
    manifest = _manifest(bundle)
    manifest["files"]["arrays.npz"] = file_entry(bytes(data))
    _write_manifest(bundle, manifest)
    with pytest.raises(FormatError, match="not a readable .npz archive"):
        load_bundle(bundle)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda m: m.update(schema="smc.wvf-bundle/3"), "newer than this smc understands"),
        (lambda m: m.pop("goal_kind"), "goal_kind: missing"),
        (lambda m: m.update(goal_kind="cells"), "goal_kind: expected 'labels' or 'states'"),
        (lambda m: m.update(schema="smc.wvf-bundle/1"), "not a field of smc.wvf-bundle/1"),
        (lambda m: m["goals"][0].update(state=3), "state goals belong in goal_states"),
        (lambda m: m.update(schema="smc.dfa/1"), "unsupported bundle schema"),
        (lambda m: m.pop("goals"), "goals: missing"),
        (lambda m: m.update(gamma="0.9"), "gamma: expected a number"),
        (lambda m: m["goals"].pop(), "arrays.q_max: shape"),
        (lambda m: m.update(constraints=[]), "arrays.q_max: shape"),
        (lambda m: m["env"].update(id="smc/Other-v0"), "env.fingerprint: does not match"),
        (lambda m: m.update(rewards={"r_max": 1.0, "r_min": 0.0, "penalty": -2.0}), "rewards"),
        (lambda m: m["arrays"]["q_min"].update(dtype="float64"), "dtype"),
        (lambda m: m["goals"].reverse(), "bundle order"),
        (lambda m: m.update(partial="no"), "partial: expected a Boolean"),
        (lambda m: m["files"].update({"arrays.npz": "sha256:0"}), "files.arrays.npz: expected an object"),
    ],
)
def test_manifest_damage_refused(bundle, edit, message):
    manifest = _manifest(bundle)
    edit(manifest)
    _write_manifest(bundle, manifest)
    with pytest.raises(FormatError, match=message):
        load_bundle(bundle)


@pytest.fixture(scope="module")
def office_state_goals():
    return value_iteration(make_env("office"), ("decoration",), goals="states")


def test_state_goals_round_trip_with_one_entry_per_state(tmp_path, office_state_goals):
    path = save_bundle(office_state_goals, tmp_path / "states.wvf")
    manifest = _manifest(path)
    assert manifest["goal_kind"] == "states" and "goals" not in manifest
    assert len(manifest["goal_states"]) == 108
    assert manifest["goal_states"][13] == {"state": 13, "labels": ["a"]}
    loaded = load_bundle(path, make_env("office"))
    assert loaded.goal_kind == "states" and loaded.goals == office_state_goals.goals
    assert loaded.goal_states == tuple(range(108))
    assert np.array_equal(loaded.q_max, office_state_goals.q_max)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda m: m["goal_states"].reverse(), "non-negative and ascending"),
        (lambda m: m["goal_states"][0].update(labels=["coffee", "coffee"]), "lists a name twice"),
        (lambda m: m["goal_states"][0].update(extra=1), "exactly 'state' and 'labels'"),
        (lambda m: m["goal_states"][5].update(labels=["unicorn"]), "not a proposition"),
        (lambda m: m["goal_states"].pop(), "arrays.q_max: shape"),
        (lambda m: m.update(goal_kind="labels"), "goals: missing"),
    ],
)
def test_state_goal_manifest_damage_refused(tmp_path, office_state_goals, edit, message):
    path = save_bundle(office_state_goals, tmp_path / "states.wvf")
    manifest = _manifest(path)
    edit(manifest)
    _write_manifest(path, manifest)
    with pytest.raises(FormatError, match=message):
        load_bundle(path)


def test_version_1_bundles_still_load_with_label_goals(bundle, office_primitives):
    """As smc wrote them before state goals: no goal kind; sealed, as every manifest must be."""
    manifest = _manifest(bundle)
    manifest["schema"] = "smc.wvf-bundle/1"
    del manifest["goal_kind"]
    manifest["sha256"] = manifest_digest(manifest)
    (bundle / "manifest.json").write_text(json.dumps(manifest))
    loaded = load_bundle(bundle, make_env("office"))
    assert loaded.goal_kind == "labels" and loaded.goals == office_primitives.goals
    assert np.array_equal(loaded.q_max, office_primitives.q_max)
    manifest["sha256"] = "sha256:0"  # a version 1 manifest is held to its hash
    (bundle / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(FormatError, match="does not match its sha256"):
        load_bundle(bundle)


@pytest.mark.parametrize("schema", ["smc.wvf-bundle/1", "smc.wvf-bundle/2"])
def test_unsealed_manifests_are_refused_whatever_their_version(bundle, schema):
    """Without the seal an edit to method, steps, partial or gamma would load unchecked."""
    manifest = _manifest(bundle)
    manifest["schema"] = schema
    if schema.endswith("/1"):
        del manifest["goal_kind"]
    del manifest["sha256"]
    manifest.update(method="value-iteration", steps=10, partial=False, gamma=0.5)
    (bundle / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(FormatError, match="has no sha256: an unsealed manifest"):
        load_bundle(bundle)


def test_unreadable_inputs(tmp_path, bundle):
    with pytest.raises(InputError, match="does not exist"):
        load_bundle(tmp_path / "nope.wvf")
    (tmp_path / "file.wvf").write_text("x")
    with pytest.raises(FormatError, match="not a bundle directory"):
        load_bundle(tmp_path / "file.wvf")
    (bundle / "manifest.json").write_text("{not json")
    with pytest.raises(FormatError, match="invalid JSON"):
        load_bundle(bundle)
    (bundle / "manifest.json").unlink()
    with pytest.raises(FormatError, match="manifest.json is missing"):
        load_bundle(bundle)


def test_other_env_refused(bundle):
    with pytest.raises(FormatError, match="trained on another env: env id smc/Office-v0"):
        load_bundle(bundle, make_env("office-sink"))
    with pytest.raises(FormatError, match="observation space"):
        load_bundle(bundle, make_env("four-rooms"))


def test_learner_state_round_trip(tmp_path):
    env = make_env("four-rooms")
    learner = GoalQLearner(env, (), seed=0)
    learner.run(500)
    path = save_bundle(learner.primitives(), tmp_path / "fr.wvf", learner_state=learner.state())
    state = read_learner_state(path)
    resumed = GoalQLearner.restore(env, state)
    assert resumed.steps == 500 and resumed.n_goals == learner.n_goals
    assert load_bundle(path, env).method == "q-learning"
    data = (path / "learner.npz").read_bytes()
    (path / "learner.npz").write_bytes(data[:-10])
    with pytest.raises(FormatError, match="learner.npz does not match"):
        read_learner_state(path)


def test_default_bundles_ship_load_and_are_fresh():
    shipped = shipped_bundles()
    # The network bundle ships once `python -m smc.skills.ship moving-targets` has made it (half an hour of training).
    expected = [name for name in SHIPPED if name not in NETWORK_BUNDLES or (bundle_directory() / f"{name}.wvf").is_dir()]
    assert list(shipped) == expected, "every built-in env but MiniGrid's ships a bundle"
    for short in expected:
        env_id = SHORT_NAMES[short]
        assert default_bundle(short) == default_bundle(env_id) == shipped[short]
        size = sum(f.stat().st_size for f in default_bundle(short).iterdir())
        if short in NETWORK_BUNDLES:  # needs the deep extra to load
            assert size < 5_000_000, short
            continue
        primitives = load_bundle(default_bundle(short), make_env(short))
        assert primitives.method == "value-iteration" and not primitives.partial
        assert size < 300_000, short
    with pytest.raises(InputError, match="no shipped bundle"):
        default_bundle("CartPole-v1")


def test_shipped_bundles_are_up_to_date():
    tables = [name for name in SHIPPED if name not in NETWORK_BUNDLES]
    assert stale_bundles(tables) == []


def test_the_shipped_network_bundle_is_up_to_date():
    pytest.importorskip("torch")
    made = [name for name in NETWORK_BUNDLES if (bundle_directory() / f"{name}.wvf").is_dir()
            and (name != "safety-gym" or importlib.util.find_spec("mujoco") is not None)]  # its env needs smc[mujoco]
    assert stale_bundles(made) == []


def test_copy_of_a_bundle_still_loads(tmp_path, bundle):
    copy = tmp_path / "copy.wvf"
    shutil.copytree(bundle, copy)
    assert load_bundle(copy).n_goals == 18
