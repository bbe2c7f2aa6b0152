"""The Labelled wrapper, labeller loading, short names and the FrozenLake example."""

from __future__ import annotations

from pathlib import Path

import gymnasium
import numpy as np
import pytest

from smc.envs import (
    Labelled,
    frozenlake_labeller,
    load_labeller,
    make_env,
    model_of,
    possible_labels_of,
    propositions_of,
    resolve_env_id,
)
from smc.errors import InputError


def cliff(obs: int, info: dict) -> set[str]:
    """A labeller for CliffWalking: the bottom row between start and goal is the cliff."""
    return {"cliff"} if 37 <= obs <= 46 else set()


cliff.propositions = ("cliff",)  # type: ignore[attr-defined]


def test_labelled_adds_propositions_and_labels_on_reset_and_step() -> None:
    env = Labelled(gymnasium.make("CliffWalking-v1"), cliff)
    assert env.propositions == ("cliff",) == propositions_of(env)
    obs, info = env.reset(seed=0)
    assert obs == 36 and info["labels"] == frozenset()
    obs, _, _, _, info = env.step(1)  # right, off the start into the cliff
    assert info["labels"] == frozenset() and obs == 36, "CliffWalking sends the agent back to the start"
    obs, _, _, _, info = env.step(0)
    assert isinstance(info["labels"], frozenset)


def test_explicit_propositions_override_the_attribute() -> None:
    env = Labelled(gymnasium.make("CliffWalking-v1"), cliff, ["cliff", "start"])
    assert env.propositions == ("cliff", "start")


def test_labeller_without_propositions_is_an_input_error() -> None:
    with pytest.raises(InputError, match="has no propositions attribute"):
        Labelled(gymnasium.make("CliffWalking-v1"), lambda obs, info: ())


@pytest.mark.parametrize(
    ("propositions", "message"),
    [
        ([], "declares no propositions"),
        ("cliff", "not the string"),
        (["Cliff"], "bad proposition name 'Cliff'"),
        (["true"], "bad proposition name 'true'"),
        (["2x"], "bad proposition name"),
        (["a", "a"], "declared twice"),
    ],
)
def test_malformed_propositions_are_input_errors(propositions: object, message: str) -> None:
    with pytest.raises(InputError, match=message):
        Labelled(gymnasium.make("CliffWalking-v1"), cliff, propositions)  # type: ignore[arg-type]


def test_a_name_outside_the_propositions_names_labeller_and_name() -> None:
    env = Labelled(gymnasium.make("CliffWalking-v1"), lambda obs, info: {"lava"}, ["cliff"])
    with pytest.raises(InputError) as raised:
        env.reset(seed=0)
    message = str(raised.value)
    assert "test_labelled" in message and "'lava'" in message and "(cliff)" in message
    assert "\n" not in message


def test_a_labeller_that_raises_is_an_input_error() -> None:
    def broken(obs: int, info: dict) -> set[str]:
        raise KeyError("position")

    env = Labelled(gymnasium.make("CliffWalking-v1"), broken, ["cliff"])
    with pytest.raises(InputError, match=r"labeller .*broken failed on observation 36: KeyError"):
        env.reset(seed=0)


@pytest.mark.parametrize(("result", "message"), [("cliff", "returned the string"), (3, "not an iterable")])
def test_a_labeller_returning_the_wrong_type_is_an_input_error(result: object, message: str) -> None:
    env = Labelled(gymnasium.make("CliffWalking-v1"), lambda obs, info: result, ["cliff"])
    with pytest.raises(InputError, match=message):
        env.reset(seed=0)


def test_toy_text_envs_get_a_model_through_the_wrapper() -> None:
    env = Labelled(gymnasium.make("CliffWalking-v1"), cliff)
    model = model_of(env)
    assert model is not None and model.n_states == 48 and model.start_states == (36,)
    assert model.labels[40] == {"cliff"} and model.propositions == ("cliff",)
    assert possible_labels_of(env) == {frozenset()}, "the cliff teleports back: its label is never seen after a step"


def test_relabelling_an_smc_env_keeps_its_dynamics() -> None:
    env = Labelled(gymnasium.make("smc/Office-v0"), lambda obs, info: {"left"} if obs % 12 < 6 else (), ["left"])
    model = model_of(env)
    office = model_of(gymnasium.make("smc/Office-v0"))
    assert model is not None and office is not None
    assert np.array_equal(model.transitions, office.transitions)
    assert model.labels[0] == {"left"} and model.labels[11] == frozenset()


def test_envs_without_a_table_have_no_model() -> None:
    env = Labelled(gymnasium.make("CartPole-v1"), lambda obs, info: {"left"} if obs[0] < 0 else (), ["left"])
    assert model_of(env) is None and possible_labels_of(env) is None
    assert env.reset(seed=0)[1]["labels"] <= {"left"}


# -- the FrozenLake example -------------------------------------------------------


def test_frozen_lake_is_labelled_automatically() -> None:
    for name in ("frozen-lake", "FrozenLake-v1"):
        env = make_env(name, is_slippery=False)
        assert propositions_of(env) == ("goal", "hole")
        env.reset(seed=0)
        labels = [env.step(a)[4]["labels"] for a in (1, 1, 2, 2, 1, 2)]  # down down right right down right
        assert labels[-1] == {"goal"} and not any(labels[:-1])


def test_frozen_lake_holes_are_labelled_and_terminal() -> None:
    env = make_env("frozen-lake", is_slippery=False)
    env.reset(seed=0)
    env.step(2)  # FrozenLake's actions: 0 left, 1 down, 2 right, 3 up
    _, _, terminated, _, info = env.step(1)  # row 1, column 1 is a hole
    assert terminated and info["labels"] == {"hole"}
    model = model_of(env)
    assert model is not None
    assert set(np.flatnonzero(model.terminal)) == {5, 7, 11, 12, 15}
    assert possible_labels_of(env) == {frozenset(), frozenset({"goal"}), frozenset({"hole"})}


def test_frozen_lake_labeller_follows_the_map() -> None:
    env = make_env("frozen-lake", map_name="8x8")
    model = model_of(env)
    assert model is not None and model.n_states == 64
    assert model.labels[63] == {"goal"} and sum("hole" in ls for ls in model.labels) == 10
    assert frozenlake_labeller(15, {}) == {"goal"} and frozenlake_labeller.propositions == ("goal", "hole")


# -- make_env, short names, labeller specs --------------------------------------------


def test_short_names_and_ids_resolve() -> None:
    assert resolve_env_id("office") == "smc/Office-v0"
    assert resolve_env_id("four-rooms") == "smc/FourRooms-v0"
    assert resolve_env_id("smc/OfficeSink-v0") == "smc/OfficeSink-v0"
    assert resolve_env_id("FrozenLake-v1") == "FrozenLake-v1"
    assert resolve_env_id("smc.envs:smc/Office-v0") == "smc/Office-v0"


def test_unknown_env_lists_short_names_and_suggests() -> None:
    with pytest.raises(
        InputError, match="unknown environment 'ofice'; known short names: office, office-long"
    ) as raised:
        resolve_env_id("ofice")
    assert raised.value.hint == "did you mean 'office'?"


def test_unimportable_env_module_is_an_input_error() -> None:
    with pytest.raises(InputError, match="cannot import module 'no_such_module_xyz'"):
        resolve_env_id("no_such_module_xyz:Env-v0")


def test_envs_without_labels_need_a_labeller() -> None:
    with pytest.raises(InputError, match="reports no labels; give a labeller"):
        make_env("CartPole-v1")
    with pytest.raises(InputError, match="without a labeller"):
        make_env("office", propositions=["a"])


def test_bad_env_arguments_are_input_errors() -> None:
    with pytest.raises(InputError, match="env 'smc/Office-v0' has no option 'colour'"):
        make_env("office", colour="red")


def test_make_env_accepts_a_labeller_spec() -> None:
    env = make_env("FrozenLake-v1", labeller="smc.envs.frozenlake:frozenlake_labeller")
    assert isinstance(env, Labelled) and env.labeller_name == "smc.envs.frozenlake:frozenlake_labeller"
    assert [env.label(s, {}) for s in range(16)] == [frozenlake_labeller(s, {}) for s in range(16)]
    env = make_env("CliffWalking-v1", labeller=cliff)
    assert env.propositions == ("cliff",)


@pytest.mark.parametrize("name", ["FrozenLake8x8-v1", "FrozenLake-v1"])
def test_frozen_lake_is_labelled_from_its_own_map(name: str) -> None:
    # Regression: the labeller read the default 4 x 4 map, an IndexError on 8 x 8 and wrong on custom maps.
    custom = ("SFH", "FFG") if name == "FrozenLake-v1" else None
    for labeller in (None, "smc.envs.frozenlake:frozenlake_labeller"):
        env = make_env(name, labeller=labeller, **({"desc": list(custom)} if custom else {}))
        rows = ["".join(c.decode() for c in row) for row in env.unwrapped.desc]
        expected = [{"G": {"goal"}, "H": {"hole"}}.get(c, set()) for c in "".join(rows)]
        assert [set(env.label(s, {})) for s in range(len(expected))] == expected


def test_load_labeller_from_a_file(tmp_path: Path) -> None:
    source = tmp_path / "labels.py"
    source.write_text("def label(obs, info):\n    return {'far'} if obs > 40 else ()\nlabel.propositions = ('far',)\n")
    labeller = load_labeller(f"{source}:label")
    env = make_env("CliffWalking-v1", labeller=labeller)
    assert env.propositions == ("far",)


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("frozenlake_labeller", "must be given as module:function"),
        ("smc.envs.frozenlake:", "must be given as module:function"),
        ("no_such_module_xyz:label", "cannot import module 'no_such_module_xyz'"),
        ("smc.envs.frozenlake:nothing", "has no 'nothing'"),
        ("smc.envs.frozenlake:FROZENLAKE_PROPOSITIONS", "is not a function"),
        ("/no/such/file.py:label", "does not exist"),
    ],
)
def test_bad_labeller_specs_are_input_errors(spec: str, message: str) -> None:
    with pytest.raises(InputError, match=message):
        load_labeller(spec)


def test_a_labeller_file_that_fails_to_load_is_an_input_error(tmp_path: Path) -> None:
    source = tmp_path / "broken.py"
    source.write_text("raise RuntimeError('boom')\n")
    with pytest.raises(InputError, match=r"cannot load labeller file .*RuntimeError: boom"):
        load_labeller(f"{source}:label")


def test_a_toy_text_env_starts_where_asked_and_steps_on_from_there() -> None:
    # Taxi ignores reset's options; Labelled starts it in the asked start state, as its model says it can.
    env = Labelled(gymnasium.make("Taxi-v4"), lambda obs, info: (), ["aboard"])
    starts = model_of(env).start_states
    for start in (starts[0], starts[len(starts) // 2], starts[-1]):
        obs, info = env.reset(seed=0, options={"start_state": start})
        assert obs == start == env.unwrapped.s
        assert list(info["action_mask"]) == list(env.unwrapped.action_mask(start))
        (_, following, _, _), = env.unwrapped.P[start][0]
        assert env.step(0)[0] == following
    assert env.reset(seed=0, options={"start_state": 499})[0] != 499  # not a start state: left where reset put it


def test_the_labeller_sees_the_step_reward_but_must_agree_with_the_model() -> None:
    def fell(obs: int, info: dict) -> set[str]:
        return {"fell"} if info.get("reward") == -100 else set()

    env = Labelled(gymnasium.make("CliffWalking-v1"), fell, ["fell"])
    assert env.reset(seed=0)[1]["labels"] == frozenset()
    with pytest.raises(InputError, match=r"labelled a step into state 36 with \{fell\}, but the state itself with \{\}"):
        env.step(1)  # right from the start: into the cliff, and back to the start
    plain = Labelled(gymnasium.make("CliffWalking-v1"), cliff)
    plain.reset(seed=0)
    assert "reward" not in plain.step(0)[4]  # the env's info is its own
