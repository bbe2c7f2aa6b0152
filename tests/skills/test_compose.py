"""Boolean composition: the general operators agree with the per-goal fast path on exact WVFs."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from smc.envs import make_env
from smc.errors import InputError
from smc.logic.boolexpr import B_FALSE, B_TRUE, conj, constraint, disj, neg, var
from smc.logic.parser import parse_label
from smc.skills import (
    compose,
    compose_fast,
    goal_mask,
    greedy_actions,
    skill_values,
    value_iteration,
)
from smc.skills.compose import negation

PROPOSITIONS = ("a", "b", "c", "d", "coffee", "mail", "office", "decoration")


@pytest.fixture(scope="module")
def office():
    return value_iteration(make_env("office"), ("decoration",))


def expressions():
    leaves = st.one_of(
        st.sampled_from([var(p) for p in PROPOSITIONS] + [constraint("decoration"), B_TRUE, B_FALSE])
    )
    return st.recursive(
        leaves,
        lambda inner: st.one_of(
            inner.map(neg),
            st.lists(inner, min_size=2, max_size=3).map(lambda xs: conj(*xs)),
            st.lists(inner, min_size=2, max_size=3).map(lambda xs: disj(*xs)),
        ),
        max_leaves=8,
    )


@settings(max_examples=60, deadline=None)
@given(expression=expressions())
def test_general_path_equals_fast_path_on_exact_values(office, expression):
    fast = compose_fast(expression, office.q_max, office.q_min, office.goals).astype(np.float64)
    boolean = compose(expression, office.q_max, office.q_min, office.goals, negation_kind="boolean")
    de_morgan = compose(expression, office.q_max, office.q_min, office.goals, negation_kind="de-morgan")
    # The Boolean negation only ever selects one of the two tables: exact equality.
    assert np.array_equal(boolean, fast)
    np.testing.assert_allclose(de_morgan, fast, atol=1e-6)
    assert np.array_equal(greedy_actions(boolean, 4), greedy_actions(fast, 4))


def test_fast_path_is_a_goal_mask(office):
    skill = parse_label("coffee & !decoration & !@decoration")
    mask = goal_mask(skill, office.goals)
    assert [str(g) for g, m in zip(office.goals, mask) if m] == ["{coffee}"]
    composed = compose_fast(skill, office.q_max, office.q_min, office.goals)
    assert np.array_equal(composed[:, :, mask], office.q_max[:, :, mask])
    assert np.array_equal(composed[:, :, ~mask], office.q_min[:, :, ~mask])


def test_operators_on_small_arrays():
    sup, inf = np.array([1.0, 0.5, -1.0]), np.array([0.0, 0.0, -1.0])
    assert np.array_equal(negation(sup, sup, inf), inf)
    assert np.array_equal(negation(inf, sup, inf), sup)
    assert np.array_equal(negation(sup, sup, inf, "de-morgan"), inf)
    assert np.array_equal(negation(np.array([0.9, 0.1, -1.0]), sup, inf), np.array([0.0, 0.5, -1.0]))
    with pytest.raises(InputError):
        negation(sup, sup, inf, "classical")


def test_single_state_slices_compose_like_whole_tables(office):
    skill = parse_label("(mail | coffee) & !@decoration")
    whole = skill_values(compose(skill, office.q_max, office.q_min, office.goals), 4)
    state = 14
    q_max, q_min = office.values(state, 0)
    single = skill_values(compose(skill, q_max, q_min, office.goals), 4)
    assert np.array_equal(whole[state, 0], single)


def test_constants_and_unknown_negation(office):
    everything = compose(B_TRUE, office.q_max, office.q_min, office.goals)
    assert np.array_equal(everything, office.q_max)
    assert np.array_equal(compose(B_FALSE, office.q_max, office.q_min, office.goals), office.q_min)
    with pytest.raises(InputError):
        compose(B_TRUE, office.q_max, office.q_min, office.goals, negation_kind="x")
