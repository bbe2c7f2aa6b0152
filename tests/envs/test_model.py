"""TabularModel: validation, immutability and the sparse successor table."""

from __future__ import annotations

import numpy as np
import pytest

from smc.envs import TabularModel, make_env, model_of
from smc.errors import InputError


def _model(**changes: object) -> TabularModel:
    fields: dict[str, object] = {
        "transitions": np.full((2, 1, 2), 0.5),
        "labels": (frozenset(), frozenset({"p"})),
        "start_states": (0,),
        "terminal": np.zeros(2, dtype=bool),
        "propositions": ("p",),
    }
    fields.update(changes)
    return TabularModel(**fields)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"transitions": np.ones((2, 2))}, "shape"),
        ({"transitions": np.full((2, 1, 2), 0.4)}, "rows sum to 1"),
        ({"terminal": np.zeros(3, dtype=bool)}, "terminal must have shape"),
        ({"labels": (frozenset(),)}, "2 states but 1 label sets"),
        ({"labels": (frozenset(), frozenset({"q"}))}, "label 'q'"),
        ({"start_states": ()}, "start states"),
        ({"start_states": (2,)}, "start states"),
    ],
)
def test_malformed_models_are_rejected(changes: dict, message: str) -> None:
    with pytest.raises(InputError, match=message):
        _model(**changes)


def test_models_are_read_only() -> None:
    model = _model()
    with pytest.raises(ValueError):
        model.transitions[0, 0, 0] = 1.0
    with pytest.raises(ValueError):
        model.terminal[0] = True


def test_successors_list_exactly_the_non_zero_entries() -> None:
    model = model_of(make_env("frozen-lake"))
    assert model is not None
    successors = model.successors
    dense = np.zeros_like(model.transitions)
    rows, actions = np.indices(successors.states.shape[:2])
    for k in range(successors.states.shape[2]):
        np.add.at(dense, (rows, actions, successors.states[:, :, k]), successors.probabilities[:, :, k])
    np.testing.assert_allclose(dense, model.transitions)
    assert successors.states.shape[2] == 3 and not successors.deterministic


def test_deterministic_models_skip_the_scan_and_agree_with_it() -> None:
    next_state = np.array([[1, 0], [1, 1]])
    model = TabularModel.deterministic(next_state, (frozenset(), frozenset()), (0,), ())
    assert model.successors.deterministic
    assert np.array_equal(model.successors.states[:, :, 0], next_state)
    rescanned = TabularModel(model.transitions, model.labels, model.start_states, model.terminal, ())
    assert np.array_equal(rescanned.successors.states, model.successors.states)
