"""Every loader, fed random bytes and random mutations of valid files: an SmcError or a value, never anything else.

The loaders are the ones the commands use: :func:`smc.pipeline.read_compile_input`
(task files, rm-txt files, DFA, reward-machine and skill-machine documents in
JSON and YAML, whatever their schema), :func:`smc.pipeline.read_alphabet`
and :func:`smc.skills.load_bundle` (with :func:`~smc.skills.bundle.read_learner_state`).
Each example is written to a fresh folder; after the loader ran, the folder
must hold exactly what it held before (a loader writes nothing, least of all
when it fails).
"""

from __future__ import annotations

import json
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from smc.envs import make_env
from smc.errors import SmcError
from smc.machines.formats import dump_dfa, dump_reward_machine
from smc.machines.rmtxt import write_rm_txt
from smc.machines.skill import dump_skill_machine
from smc.pipeline import build, read_alphabet, read_compile_input, text_compile_input
from smc.skills import GoalQLearner, load_bundle, save_bundle
from smc.skills.bundle import manifest_digest, read_learner_state

ROOT = Path(__file__).resolve().parents[1]
TASK = (ROOT / "tasks" / "office" / "coffee.ltl").read_text(encoding="utf-8")
SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def _valid_documents() -> dict[str, str]:
    """One valid file of every kind a machine loader reads, by file name."""
    given = text_compile_input(TASK, "coffee.ltl")
    dfa, _ = build("dfa", given)
    rm, _ = build("rm", given)
    sm, _ = build("sm", given)
    return {
        "coffee.ltl": TASK,
        "coffee.dfa.json": dump_dfa(dfa, "json"),
        "coffee.rm.yaml": dump_reward_machine(rm, "yaml"),
        "coffee.rm.txt": write_rm_txt(rm),
        "coffee.sm.json": dump_skill_machine(sm, "json"),
        "coffee.sm.yaml": dump_skill_machine(sm, "yaml"),
        "alphabet.json": json.dumps([[], ["coffee"], ["office"], ["decoration"]]),
    }


VALID = _valid_documents()


def _loader(name: str) -> Callable[[Path], Any]:
    return read_alphabet if name == "alphabet.json" else read_compile_input


def _listing(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _load_in(folder: Path, load: Callable[[], Any]) -> None:
    """Run ``load``: a value or an SmcError, and the folder unchanged."""
    before = _listing(folder)
    try:
        load()
    except SmcError:
        pass
    assert _listing(folder) == before, "a loader changed the folder it read from"


# -- JSON mutations ---------------------------------------------------------------

json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-(2**70), 2**70) | st.floats(allow_nan=False) | st.text(max_size=12),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
    max_leaves=12,
)


def _paths(value: Any, prefix: tuple = ()) -> list[tuple]:
    found = [prefix]
    if isinstance(value, dict):
        for key, item in value.items():
            found += _paths(item, (*prefix, key))
    elif isinstance(value, list):
        for index, item in enumerate(value):
            found += _paths(item, (*prefix, index))
    return found


@st.composite
def mutated(draw: st.DrawFn, document: Any) -> Any:
    """``document`` with one to three random edits: a value replaced, a key dropped, a list entry doubled."""
    data = json.loads(json.dumps(document))
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(data)
        path = draw(st.sampled_from(paths))
        if not path:
            data = draw(json_values)
            continue
        parent: Any = data
        for key in path[:-1]:
            parent = parent[key]
        key = path[-1]
        action = draw(st.sampled_from(["replace", "drop", "double", "number"]))
        if action == "replace":
            parent[key] = draw(json_values)
        elif action == "drop":
            del parent[key]
        elif action == "double" and isinstance(parent, list):
            parent.insert(key, parent[key])
        else:
            parent[key] = draw(st.sampled_from([-1, 0, 1, 2, 10**12, 1e12, 0.5, True, "1"]))
    return data


@pytest.mark.parametrize("name", [n for n in VALID if n.endswith((".json", ".yaml"))])
@SETTINGS
@given(data=st.data())
def test_mutated_documents(name: str, data: st.DataObject) -> None:
    original = VALID[name]
    document = json.loads(original) if name.endswith(".json") else yaml.safe_load(original)
    edited = data.draw(mutated(document))
    text = json.dumps(edited) if name.endswith(".json") else yaml.safe_dump(edited)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / name
        path.write_text(text, encoding="utf-8")
        _load_in(Path(folder), lambda: _loader(name)(path))


@st.composite
def mutated_text(draw: st.DrawFn, text: str) -> str:
    """``text`` with characters inserted, deleted or swapped, and whole lines repeated or dropped."""
    chars = list(text)
    for _ in range(draw(st.integers(1, 4))):
        position = draw(st.integers(0, len(chars)))
        action = draw(st.sampled_from(["insert", "delete", "line"]))
        if action == "insert":
            chars[position:position] = list(draw(st.text(alphabet="()[],'&|!~ 0123456789-.#\n\tabFGXU\"", max_size=6)))
        elif action == "delete" and chars:
            del chars[position : position + draw(st.integers(1, 8))]
        else:
            lines = "".join(chars).split("\n")
            index = draw(st.integers(0, len(lines) - 1))
            lines[index:index] = [lines[index]] if draw(st.booleans()) else []
            if not draw(st.booleans()):
                del lines[index]
            chars = list("\n".join(lines))
    return "".join(chars)


@pytest.mark.parametrize("name", ["coffee.ltl", "coffee.rm.txt"])
@SETTINGS
@given(data=st.data())
def test_mutated_text_files(name: str, data: st.DataObject) -> None:
    text = data.draw(mutated_text(VALID[name]))
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / name
        path.write_text(text, encoding="utf-8")
        _load_in(Path(folder), lambda: read_compile_input(path))


@pytest.mark.parametrize("name", list(VALID))
@SETTINGS
@given(payload=st.binary(max_size=512), keep=st.integers(0, 400))
def test_random_bytes(name: str, payload: bytes, keep: int) -> None:
    # Either pure noise, or a valid file's start followed by noise.
    data = VALID[name].encode("utf-8")[:keep] + payload
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / name
        path.write_bytes(data)
        _load_in(Path(folder), lambda: _loader(name)(path))


# -- bundles ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def valid_bundle(tmp_path_factory: pytest.TempPathFactory) -> Path:
    env = make_env("four-rooms")
    learner = GoalQLearner(env, (), seed=0)
    learner.run(300)
    return save_bundle(learner.primitives(), tmp_path_factory.mktemp("bundle") / "fr.wvf", learner_state=learner.state())


def _load_bundle_and_state(path: Path) -> None:
    try:
        load_bundle(path, make_env("four-rooms"))
    finally:
        read_learner_state(path)


@SETTINGS
@given(data=st.data(), reseal=st.booleans())
def test_mutated_bundle_manifests(valid_bundle: Path, data: st.DataObject, reseal: bool) -> None:
    manifest = json.loads((valid_bundle / "manifest.json").read_text())
    edited = data.draw(mutated(manifest))
    if reseal and isinstance(edited, dict):  # a consistent writer with a wrong field, not just an edit
        try:
            edited["sha256"] = manifest_digest(edited)
        except ValueError:
            pass
    with tempfile.TemporaryDirectory() as folder:
        copy = Path(folder) / "fr.wvf"
        shutil.copytree(valid_bundle, copy)
        (copy / "manifest.json").write_text(json.dumps(edited))
        _load_in(Path(folder), lambda: _load_bundle_and_state(copy))


@SETTINGS
@given(member=st.sampled_from(["arrays.npz", "learner.npz", "manifest.json"]), payload=st.binary(max_size=256),
       keep=st.integers(0, 4000))
def test_damaged_bundle_files(valid_bundle: Path, member: str, payload: bytes, keep: int) -> None:
    with tempfile.TemporaryDirectory() as folder:
        copy = Path(folder) / "fr.wvf"
        shutil.copytree(valid_bundle, copy)
        original = (copy / member).read_bytes()
        (copy / member).write_bytes(original[:keep] + payload)
        _load_in(Path(folder), lambda: _load_bundle_and_state(copy))
