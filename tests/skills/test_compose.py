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
from smc.skills.compose import conjunction, disjunction, negation, primitive_values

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
    # Composition is in float64 whatever the tables' dtype, constants included.
    assert everything.dtype == np.float64
    assert compose(B_FALSE, office.q_max, office.q_min, office.goals).dtype == np.float64
    assert np.array_equal(compose(B_FALSE, office.q_max, office.q_min, office.goals), office.q_min)
    with pytest.raises(InputError):
        compose(B_TRUE, office.q_max, office.q_min, office.goals, negation_kind="x")


def test_de_morgan_double_negation_is_exact_on_float32_tables(office):
    # The tables are float32; composing in float64 makes (sup + inf) - ((sup + inf) - q) == q
    # exactly (float32 sums are exact in float64), which float32 arithmetic does not give.
    assert office.q_max.dtype == np.float32
    twice = compose(neg(neg(var("coffee"))), office.q_max, office.q_min, office.goals, negation_kind="de-morgan")
    once = compose(var("coffee"), office.q_max, office.q_min, office.goals)
    assert twice.dtype == once.dtype == np.float64
    assert np.array_equal(twice, once)


def test_negations_on_learned_tables_follow_their_definitions(office):
    # Learned tables are not two-valued, and Q_MAX can even fall below Q_MIN: there the two
    # negations part, and each must be its own formula (recomputed here, not through negation()).
    rng = np.random.default_rng(0)
    q_max = rng.uniform(-1, 1, office.q_max.shape)
    q_min = rng.uniform(-1, 1, office.q_max.shape)
    a = compose(var("coffee"), q_max, q_min, office.goals)
    de_morgan = compose(neg(var("coffee")), q_max, q_min, office.goals, negation_kind="de-morgan")
    np.testing.assert_array_equal(de_morgan, (q_max + q_min) - a)
    boolean = compose(neg(var("coffee")), q_max, q_min, office.goals)
    # Boolean: at or below the midpoint of the bounds reads as false, so it negates to Q_SUP.
    np.testing.assert_array_equal(boolean, np.where(2 * a <= q_max + q_min, q_max, q_min))
    assert not np.array_equal(boolean, de_morgan)


def test_boolean_negation_tie_and_offset_bounds():
    # Halfway between the bounds counts as nearer Q_INF (so its negation is Q_SUP), and the
    # distances are to the bounds themselves, not to zero (Q_INF = -2 here).
    sup, inf = np.array([2.0, 2.0, 2.0]), np.array([-2.0, -2.0, -2.0])
    assert np.array_equal(negation(np.array([0.0, 1.5, -1.5]), sup, inf), np.array([2.0, -2.0, 2.0]))


def test_single_operands_and_the_mask_cache(office):
    x = np.array([[0.3, -0.2]])
    assert np.array_equal(conjunction(x), x) and np.array_equal(disjunction(x), x)
    # masks is the callers' cache: filled with each primitive's goal mask, then read back.
    masks = {}
    first = compose(parse_label("coffee & !mail"), office.q_max, office.q_min, office.goals, masks=masks)
    assert set(masks) == {var("coffee"), var("mail")}
    assert np.array_equal(masks[var("coffee")], goal_mask(var("coffee"), office.goals))
    assert np.array_equal(compose(parse_label("coffee & !mail"), office.q_max, office.q_min, office.goals, masks=masks), first)
    planted = {var("coffee"): np.ones(len(office.goals), dtype=bool)}
    assert np.array_equal(compose(var("coffee"), office.q_max, office.q_min, office.goals, masks=planted), office.q_max)


def test_greedy_actions_against_a_loop_over_states(office):
    # The terminate column (index 4) is the best one at some states: greedy_actions must ignore it.
    composed = compose(parse_label("coffee & !@decoration"), office.q_max, office.q_min, office.goals)
    assert (composed.max(axis=-2).argmax(axis=-1) == 4).any()
    assert skill_values(composed, 4).shape == composed.shape[:-2] + (4,)
    assert skill_values(composed).shape == composed.shape[:-2] + (5,)
    expected = np.empty(composed.shape[:2], dtype=int)
    for s in range(composed.shape[0]):
        for c in range(composed.shape[1]):
            best = [max(composed[s, c, g, a] for g in range(composed.shape[2])) for a in range(4)]
            expected[s, c] = best.index(max(best))
    assert np.array_equal(greedy_actions(composed, 4), expected)


def test_error_messages_name_the_bad_input(office):
    with pytest.raises(InputError, match=r"^unknown negation 'x'; expected one of boolean, de-morgan$"):
        compose(B_TRUE, office.q_max, office.q_min, office.goals, negation_kind="x")
    with pytest.raises(InputError, match=r"^unknown negation 'classical'; expected one of boolean, de-morgan$"):
        negation(np.zeros(1), np.ones(1), np.zeros(1), "classical")
    with pytest.raises(InputError, match=r"^not a primitive: "):
        primitive_values(neg(var("a")), office.q_max, office.q_min, office.goals)
