"""Exact world value functions by value iteration."""

from __future__ import annotations

import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from smc.envs import make_env, model_of
from smc.errors import InputError
from smc.skills import PENALTY, ConstraintSpace, Goal, exact_values, value_iteration
from tests.runtime.worlds import worlds


@pytest.fixture(scope="module")
def office():
    env = make_env("office")
    return env, value_iteration(env, ("decoration",))


def test_office_shapes_goals_and_speed(office):
    env, primitives = office
    assert primitives.q_max.shape == (108, 2, 18, 5)
    assert primitives.q_max.dtype == np.float32
    assert primitives.method == "value-iteration" and not primitives.partial
    started = time.perf_counter()
    value_iteration(env, ("decoration",))
    assert time.perf_counter() - started < 1.0
    labels = {g.labels for g in primitives.goals}
    assert frozenset({"coffee"}) in labels and frozenset() in labels and len(labels) == 9


def test_office_values_are_discounted_distances(office):
    env, primitives = office
    start = env.unwrapped.state_of((2, 1))
    coffee = primitives.goals.index(Goal(frozenset({"coffee"})))
    # Nine moves from the classic start to the coffee at (8, 2), then terminate.
    assert primitives.q_max[start, 0, coffee, :4].max() == pytest.approx(0.9**9, rel=1e-6)
    here = primitives.goals.index(Goal(frozenset()))
    assert primitives.q_max[start, 0, here, 4] == 1.0
    assert primitives.q_max[start, 0, coffee, 4] == PENALTY
    # After a violation the unviolated goals can never be reached again.
    assert primitives.q_max[start, 1, coffee, :4].max() == 0.0


def test_q_min_is_zero_for_moves_and_bounds_q_max(office):
    _, primitives = office
    assert np.all(primitives.q_min[..., :4] == 0.0)
    assert set(np.unique(primitives.q_min[..., 4])) == {PENALTY, 0.0}
    assert np.all(primitives.q_max >= primitives.q_min)


def _per_goal_oracle(model, gamma):
    """A plain per-goal, per-state loop over the dense model (no constraints)."""
    labels = sorted(set(model.labels), key=sorted)
    dense = model.transitions
    n, a = model.n_states, model.n_actions
    out = []
    for reward in (1.0, 0.0):
        q = np.zeros((n, len(labels), a + 1))
        for g, goal_labels in enumerate(labels):
            value = np.zeros(n)
            for _ in range(2000):
                term = np.array([reward if model.labels[s] == goal_labels else PENALTY for s in range(n)])
                moves = np.zeros((n, a))
                for s in range(n):
                    for act in range(a):
                        for t in np.flatnonzero(dense[s, act]):
                            nxt = term[t] if model.terminal[t] else gamma * value[t]
                            moves[s, act] += dense[s, act, t] * nxt
                    if model.terminal[s]:
                        moves[s] = term[s]
                new = np.maximum(moves.max(axis=1), term)
                done = np.max(np.abs(new - value)) < 1e-12
                value = new
                if done:
                    break
            q[:, g, :a], q[:, g, a] = moves, term
        out.append(q)
    return out


def test_stochastic_frozen_lake_matches_a_per_goal_oracle():
    env = make_env("frozen-lake")
    model = model_of(env)
    q_max, q_min, goals, _ = exact_values(model, (), gamma=0.9)
    oracle_max, oracle_min = _per_goal_oracle(model, 0.9)
    assert [g.labels for g in goals] == sorted(set(model.labels), key=sorted)
    np.testing.assert_allclose(q_max[:, 0], oracle_max, atol=1e-9)
    np.testing.assert_allclose(q_min[:, 0], oracle_min, atol=1e-9)


def test_errors():
    env = make_env("office")
    with pytest.raises(InputError, match="not a proposition"):
        value_iteration(env, ("coffe",))
    with pytest.raises(InputError, match="gamma"):
        value_iteration(env, (), gamma=1.0)
    import gymnasium

    with pytest.raises(InputError, match="no tabular model"):
        value_iteration(gymnasium.make("CartPole-v1"), ())


def test_constraints_may_be_any_iterable():
    # value_iteration reads the constraints twice (values, then the bundle
    # fields); a generator used to leave the bundle with none.
    primitives = value_iteration(make_env("office"), (name for name in ["decoration"]))
    assert primitives.constraints == ("decoration",) and primitives.n_violated == 2


def test_state_goal_values_are_distances_to_one_cell():
    env = make_env("office", start="classic")
    primitives = value_iteration(env, ("decoration",), goals="states")
    assert primitives.goal_kind == "states" and primitives.q_max.shape == (108, 2, 216, 5)
    state_of = env.unwrapped.state_of
    start, near, far = state_of((2, 1)), state_of((8, 2)), state_of((3, 6))
    k = primitives.n_violated
    # Each coffee cell is its own goal: 9 moves to the near one, 12 to the far one.
    assert primitives.q_max[start, 0, near * k, :4].max() == pytest.approx(0.9**9, rel=1e-6)
    assert primitives.q_max[start, 0, far * k, :4].max() == pytest.approx(0.9**12, rel=1e-6)
    assert primitives.goals[far * k] == Goal(frozenset({"coffee"}), frozenset(), far)
    with pytest.raises(InputError, match="MiB"):
        value_iteration(make_env("office-long"), ("decoration",), goals="states")


@settings(max_examples=30, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_values_where_the_violated_set_holds_the_states_constraints_are_those_of_the_xor_rule(data):
    # docs/THEORY.md section 6, Lemma 2: from a settled (s, c), c holding the
    # constraints true in s, counting a change of truth (the rule smc had)
    # and counting a state entered give the same violated sets, so the same
    # values; the rules differ only where s shows a constraint c lacks.
    world = data.draw(worlds(max_side=4, max_propositions=3))
    constraints = tuple(data.draw(st.lists(st.sampled_from(world.propositions), unique=True, min_size=1)))
    env = world.env()
    entered = value_iteration(env, constraints, goals="states")
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(ConstraintSpace, "step", staticmethod(lambda index, before, after: index | (before ^ after)))
        changed = value_iteration(env, constraints, goals="states")
    space = ConstraintSpace(constraints)
    bits = space.bits_table(model_of(env).labels)
    settled = (bits[:, None] & ~np.arange(space.size)[None, :]) == 0  # (S, K)
    for table in ("q_max", "q_min"):
        np.testing.assert_array_equal(getattr(entered, table)[settled], getattr(changed, table)[settled])
