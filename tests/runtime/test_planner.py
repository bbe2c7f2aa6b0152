"""The global planner against the product-MDP optimum, and what it refuses."""

from __future__ import annotations

import json
from dataclasses import asdict

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from smc.envs import make_env, model_of, solve
from smc.errors import InputError, UnachievableTaskError
from smc.pipeline import read_compile_input, skill_machine_for_env, text_compile_input
from smc.runtime import execute
from smc.runtime.planner import BlindSpot, _machine_values, blind_spot_warnings, plan_globally, planner_for
from smc.runtime.report import optimal_returns
from smc.skills import default_bundle, load_bundle, value_iteration
from smc.skills.primitives import label_goal_primitives

from .worlds import tasks, worlds


def _machine(text: str, env, primitives):
    sm, _ = skill_machine_for_env(text_compile_input(text), env, bundle_constraints=primitives.constraints)
    return sm


def _run(world, text, constraints, every_state=False):
    """Global and greedy returns and the optimum from every start, and the plan's blind spots (None: skip).

    ``every_state`` starts in every state instead of the model's start cells, labelled ones included.
    """
    env = world.env()
    primitives = value_iteration(env, constraints, goals="states")
    try:
        sm = _machine(text, env, primitives)
    except UnachievableTaskError:
        return None
    model = model_of(env)
    starts = list(range(model.n_states)) if every_state else list(model.start_states)
    if not starts:
        return None
    runs = {
        planner: execute(sm, primitives, env, episodes=len(starts), start_states=starts, planner=planner, max_steps=200)
        for planner in ("global", "greedy")
    }
    optimum, _ = optimal_returns(model, sm, starts)
    return runs, optimum, plan_globally(sm, primitives).blind_spots


@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_global_return_is_the_product_optimum_on_labelled_cell_worlds(data):
    world = data.draw(worlds())
    text = data.draw(tasks(world.propositions))
    found = _run(world, text, world.propositions)
    assume(found is not None)
    runs, optimum, blind = found
    returns = np.array([e.discounted_return for e in runs["global"]])
    np.testing.assert_allclose(returns, optimum, atol=1e-9, err_msg=text)
    assert blind == () and all(e.surprises == 0 for e in runs["global"])
    assert np.all(returns >= np.array([e.discounted_return for e in runs["greedy"]]) - 1e-9)


@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_any_constraints_give_the_optimum_because_routes_are_followed(data):
    """Fewer constraints do not hide routes in a deterministic world: the plan follows them through the values."""
    world = data.draw(worlds())
    text = data.draw(tasks(world.propositions))
    constraints = tuple(data.draw(st.lists(st.sampled_from(world.propositions), unique=True)))
    found = _run(world, text, constraints)
    assume(found is not None)
    runs, optimum, blind = found
    returns = np.array([e.discounted_return for e in runs["global"]])
    np.testing.assert_allclose(returns, optimum, atol=1e-9, err_msg=f"{text} with constraints {constraints}")
    assert blind == ()


@settings(max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_the_optimum_from_starts_on_a_constraint(data):
    """A start's labels are no step: legs that leave the constraint an episode starts on are followed too."""
    world = data.draw(worlds())
    text = data.draw(tasks(world.propositions))
    constraints = tuple(data.draw(st.lists(st.sampled_from(world.propositions), unique=True, min_size=1)))
    found = _run(world, text, constraints, every_state=True)
    assume(found is not None)
    runs, optimum, _ = found
    returns = np.array([e.discounted_return for e in runs["global"]])
    np.testing.assert_allclose(returns, optimum, atol=1e-9, err_msg=f"{text} with constraints {constraints}")


@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_label_goal_values_are_the_maximum_over_their_states(data):
    """Deterministic worlds: deriving label goals from state goals equals solving for label goals."""
    world = data.draw(worlds(max_side=4))
    constraints = tuple(data.draw(st.lists(st.sampled_from(world.propositions), unique=True, max_size=2)))
    env = world.env()
    states = value_iteration(env, constraints, goals="states")
    labels = value_iteration(env, constraints)
    derived = label_goal_primitives(states)
    assert derived.goals == labels.goals and derived.goal_kind == "labels"
    np.testing.assert_allclose(derived.q_max, labels.q_max, atol=1e-6)
    np.testing.assert_allclose(derived.q_min, labels.q_min, atol=1e-6)


@pytest.fixture(scope="module")
def office_states():
    env = make_env("office")
    return env, value_iteration(env, ("decoration",), goals="states")


@pytest.fixture(scope="module")
def coffee_plan(office_states):
    """The office's coffee task planned globally, and its classic start (2, 1)."""
    env, primitives = office_states
    sm, _ = skill_machine_for_env(read_compile_input("tasks/office/coffee.ltl"), env,
                                  bundle_constraints=primitives.constraints)
    return env, primitives, sm, plan_globally(sm, primitives), env.unwrapped.state_of((2, 1))


def test_the_classic_coffee_route_is_the_published_optimum(coffee_plan):
    env, primitives, sm, plan, start = coffee_plan
    route = plan.route(start)
    assert route.outcome == "accept" and route.steps == 15
    stages = route.stages()
    assert [sorted(legs[-1].labels) for legs in stages] == [["coffee"], ["office"]]
    assert stages[0][-1].state == env.unwrapped.state_of((3, 6))  # the far coffee, not the nearest
    assert [sum(leg.steps for leg in legs) for legs in stages] == [12, 3]
    # The legs before a stage's last end where the labels change on the way: there the executor re-plans.
    assert all(leg.next_machine_state == leg.machine_state for legs in stages for leg in legs[:-1])
    assert route.value == pytest.approx(0.9**14)
    assert plan.followed == 1.0 and plan.blind_spots == ()
    (episode,) = execute(sm, primitives, env, start_states=[start], planner="global", record=True)
    assert episode.steps == 15 and episode.success and episode.planner == "global"
    assert episode.observations[12] == stages[0][-1].state and episode.surprises == 0
    assert plan.values.flags.writeable is False


def test_routes_are_followed_in_a_deterministic_env_and_assumed_in_a_stochastic_one():
    """Deterministic: the plan follows each route through the values, so a decoration-only bundle sees the
    office on the way to a coffee. Stochastic: routes are assumed, the blind spot is named, slips are counted."""
    env = make_env("office-sink")
    task = read_compile_input("tasks/office-sink/office-until-coffee.ltl")
    primitives = value_iteration(env, ("decoration",), goals="states")
    sm, _ = skill_machine_for_env(task, env, bundle_constraints=primitives.constraints)
    plan = plan_globally(sm, primitives)
    assert plan.followed == 1.0 and plan.blind_spots == ()
    starts = list(model_of(env).start_states)
    episodes = execute(sm, primitives, env, episodes=len(starts), start_states=starts, planner="global")
    assert all(e.success and e.surprises == 0 for e in episodes)
    # From (4, 3) the nearest coffee's route crosses the office, which would fail the task: the plan goes round.
    (close,) = execute(sm, primitives, env, start_states=[env.unwrapped.state_of((4, 3))], planner="global",
                       record=True)
    assert close.success and env.unwrapped.state_of((4, 4)) not in close.observations[:-1]

    lake = make_env("frozen-lake")
    primitives = value_iteration(lake, goals="states")
    sm, _ = skill_machine_for_env(read_compile_input("tasks/frozen-lake/goal.ltl"), lake,
                                  bundle_constraints=primitives.constraints)
    plan = plan_globally(sm, primitives)
    assert plan.followed == 0.0
    assert [(b.proposition, b.shown, b.fails, b.constraint) for b in plan.blind_spots] == [("hole", True, True, False)]
    assert "hole is not one of the bundle's constraints" in plan.blind_spots[0].describe()
    episodes = execute(sm, primitives, lake, episodes=300, seed=0, planner="global")
    failed = [e for e in episodes if e.outcome == "failure"]
    assert failed and all(e.surprises == 1 for e in failed)  # measured: each slip into a hole


def test_label_goal_and_network_primitives_are_refused_with_the_reason():
    env = make_env("office")
    labels = value_iteration(env, ("decoration",))
    assert labels.goal_kind == "labels" and load_bundle(default_bundle("office-long")).goal_kind == "labels"
    assert planner_for(labels, None) == "greedy"
    with pytest.raises(InputError, match="needs a bundle with state goals") as refused:
        planner_for(labels, "global", bundle="labels.wvf")
    assert refused.value.file == "labels.wvf"  # the error names the bundle, as `smc run` prints it
    sm, _ = skill_machine_for_env(read_compile_input("tasks/office/coffee.ltl"), env,
                                  bundle_constraints=labels.constraints)
    with pytest.raises(InputError, match="state goals"):
        plan_globally(sm, labels)
    with pytest.raises(InputError, match="planner must be one of"):
        planner_for(labels, "optimal")

    class Network:  # anything that is not a table, as a network bundle is not
        goal_kind = "labels"

    with pytest.raises(InputError, match="tabular primitives with state goals"):
        planner_for(Network(), "global")  # type: ignore[arg-type]


def test_the_action_table_replans_every_step_to_the_same_returns(office_states):
    """A stateless policy for vectorised evaluators: acting on the table reaches the executor's returns."""
    env, primitives = office_states
    model = model_of(env)
    starts = np.array(model.start_states)
    for path in ("tasks/office/coffee.ltl", "tasks/office/coffee-mail.ltl"):
        sm, _ = skill_machine_for_env(read_compile_input(path), env, bundle_constraints=primitives.constraints)
        plan = plan_globally(sm, primitives)
        table = plan.action_table(primitives.q_max)
        assert table.shape == (sm.states, 108) and not table.flags.writeable
        assert np.all(table[list(sm.terminal_states)] == -1)
        returns = []
        for start in starts:
            s, u, total, discount = int(start), sm.initial, 0.0, 1.0
            while u not in sm.terminal_states:
                s = int(model.successors.states[s, table[u, s], 0])
                u, reward = sm.step(u, model.labels[s])
                total += discount * reward
                discount *= sm.gamma
            returns.append(total)
        episodes = execute(sm, primitives, env, episodes=len(starts), start_states=list(starts), planner="global")
        np.testing.assert_allclose(returns, [e.discounted_return for e in episodes], atol=1e-12)


_LAKE = ("SFFF", "FHFH", "FFFH", "HFFG")


def _muddy_lake(*mud: int, constraints: tuple[str, ...] = ("mud",)):
    """The slippery 4 x 4 FrozenLake with ``mud`` on frozen cells, and a bundle with mud as its constraint."""
    from smc.envs.frozenlake import labeller_for_map

    base = labeller_for_map(_LAKE)

    def label(obs, info):
        return base(obs, info) | ({"mud"} if int(obs) in mud else frozenset())

    lake = make_env("frozen-lake", labeller=label, propositions=("goal", "hole", "mud"))
    return lake, value_iteration(lake, constraints, goals="states")


@pytest.mark.parametrize("mud", [4, 9, 13, 14])
def test_a_stochastic_plan_never_claims_more_than_the_product_optimum(mud):
    """Slips make every route assumed: a leg through mud may be taken only if the violated set says it avoids it.

    The claim is checked against the product MDP's optimum by value iteration on the lake's own model; with
    mud on cell 14 no route to the goal avoids both it and the holes, so the optimum, and the claim, are 0."""
    lake, primitives = _muddy_lake(mud)
    sm = _machine("F goal & G !hole & G !mud", lake, primitives)
    plan = plan_globally(sm, primitives)
    assert plan.followed == 0.0  # nothing is followed on a slippery lake: the check under test is in play
    model = model_of(lake)
    start = model.start_states[0]
    optimum = solve(model, sm, sm.gamma).q[start, sm.initial].max()
    assert plan.value(start, sm.initial) <= optimum + 1e-9


def test_a_plan_through_a_stochastic_world_delivers_what_it_claims():
    lake, primitives = _muddy_lake(13)
    sm = _machine("F goal & G !hole & G !mud", lake, primitives)
    plan = plan_globally(sm, primitives)
    model = model_of(lake)
    start = model.start_states[0]
    claimed = plan.value(start, sm.initial)
    assert claimed > 0.0  # a route exists (via cell 14, round the mud)
    episodes = execute(sm, primitives, lake, episodes=300, seed=0, planner="global")
    returns = np.array([e.discounted_return for e in episodes])
    margin = 3 * returns.std(ddof=1) / np.sqrt(len(returns))  # three standard errors of the sampled mean
    optimum = solve(model, sm, sm.gamma).q[start, sm.initial].max()
    assert claimed - margin <= returns.mean() <= optimum + margin
    assert any(e.success for e in episodes)  # at the claimed ~1/5 success, 300 episodes all failing is ~1e-26


def test_a_route_as_json_is_the_legs_it_plans(coffee_plan):
    env, primitives, sm, plan, start = coffee_plan
    planned = plan.route(start)
    route = json.loads(json.dumps(planned.to_json()))
    assert (route["start"], route["machine_state"], route["steps"], route["outcome"]) == (start, sm.initial, 15, "accept")
    assert route["value"] == pytest.approx(0.9**14)
    legs = route["legs"]
    # Chained: each leg starts where the last one ended, in the machine state it left; one reward, at the end.
    assert legs[0]["machine_state"] == sm.initial and legs[-1]["next_machine_state"] in sm.accepting_states
    assert all(a["next_machine_state"] == b["machine_state"] for a, b in zip(legs, legs[1:]))
    assert [leg["reward"] for leg in legs] == [0.0] * (len(legs) - 1) + [1.0]
    assert sum(leg["steps"] for leg in legs) == 15 and legs[0]["value"] == pytest.approx(0.9**14)
    assert all(leg["followed"] is True and leg["violated"] == [] for leg in legs)
    assert env.unwrapped.state_of((3, 6)) in [leg["state"] for leg in legs]  # the far coffee
    # Every field of every leg but the goal's index, as dataclasses.asdict reads the legs (sets sorted).
    for written, leg in zip(legs, planned.legs, strict=True):
        fields = {k: sorted(v) if isinstance(v, frozenset) else v for k, v in asdict(leg).items() if k != "goal"}
        assert written == fields
    assert "coffee" in next(leg["labels"] for leg in legs if leg["next_machine_state"] != leg["machine_state"])
    # From the middle of the task: the route starts in the machine state it is given.
    after = plan.route(start, legs[-1]["machine_state"])
    assert after.machine_state == legs[-1]["machine_state"] == after.legs[0].machine_state != sm.initial


def test_where_no_leg_is_worth_taking_the_plan_says_none_and_the_table_minus_one():
    # In a hole of the lake nothing more can be won: no route, value 0, and -1 in the action table exactly
    # where the plan's value is 0.
    lake = make_env("frozen-lake")
    primitives = value_iteration(lake, goals="states")
    sm = _machine("F goal", lake, primitives)
    plan = plan_globally(sm, primitives)
    hole = 5  # row 1, column 1 of the 4 x 4 map
    route = plan.route(hole)
    assert (route.legs, route.value, route.outcome, route.start) == ((), 0.0, "none", hole)
    table = plan.action_table(primitives.q_max)
    values = np.array([plan.value(s, sm.initial) for s in range(16)])
    np.testing.assert_array_equal(table[sm.initial] == -1, values == 0.0)
    assert table[sm.initial, hole] == -1 and table[sm.initial, 0] in range(4)


def test_blind_spot_warnings_name_every_machine_state_and_the_fix():
    lake, primitives = _muddy_lake(9)
    sm = _machine("F (mud & X F goal) & G !hole", lake, primitives)
    plan = plan_globally(sm, primitives)
    fail = next(iter(sm.terminal_states - sm.accepting_states))
    assert [(b.proposition, b.machine_state, b.moves_to, b.fails) for b in plan.blind_spots] == [
        ("hole", 0, fail, True), ("hole", 1, fail, True)]
    assert blind_spot_warnings(plan) == (
        "the global plan may cross what it cannot see: crossing a state showing hole in machine state 0 fails "
        "the task, and hole is not one of the bundle's constraints (and in machine states 1); a bundle with hole "
        "among its constraints sees it (smc train --constraints mud,hole --goals states)",
    )
    # The other wordings: a setback that is not a failure, a missing proposition, a constraint crossed (only
    # where a leg ends on it: the violated set sees every state a step enters, docs/THEORY.md section 6).
    spot = BlindSpot("mud", shown=False, machine_state=1, moves_to=0, fails=False, constraint=True)
    assert spot.describe() == (
        "crossing a state without mud in machine state 1 sets the task back to machine state 0, and the "
        "violated set cannot see it crossed on a leg that ends on it"
    )


def test_the_machines_own_values_are_its_discounted_distance_to_acceptance(office_states):
    # One letter a step, the reward 1 on the accepting edge: gamma ** (letters still needed - 1), by a
    # breadth-first search from the accepting states here, not value iteration.
    env, primitives = office_states
    sm, _ = skill_machine_for_env(read_compile_input("tasks/office/coffee-mail.ltl"), env,
                                  bundle_constraints=primitives.constraints)
    letters = sorted(set(model_of(env).labels), key=sorted)
    distance = {u: 0 for u in sm.accepting_states}
    changed = True
    while changed:
        changed = False
        for u in set(range(sm.states)) - sm.terminal_states:
            reach = [distance[v] + 1 for v in (sm.step(u, letter)[0] for letter in letters) if v in distance]
            if reach and distance.get(u, len(letters) + sm.states) > min(reach):
                distance[u], changed = min(reach), True
    expected = [0.0 if u in sm.terminal_states else sm.gamma ** (distance[u] - 1) for u in range(sm.states)]
    np.testing.assert_allclose(_machine_values(sm, letters, sm.gamma, sm.step), expected, rtol=1e-12)
    assert sorted(set(distance.values())) == [0, 1, 2, 3]  # coffee and mail in either order, then the office


def test_a_blind_spot_can_be_a_state_that_lacks_what_the_route_assumes():
    # "mud U goal" with mud on most frozen cells: the assumed middle shows mud, and a slip onto ice without it
    # fails the task; the bundle has no constraints, so neither that nor a hole can be seen.
    lake, primitives = _muddy_lake(1, 2, 3, 4, 6, 8, 9, 10, 13, 14, constraints=())
    sm = _machine("mud U goal", lake, primitives)
    plan = plan_globally(sm, primitives)
    fail = next(iter(sm.terminal_states - sm.accepting_states))
    assert [(b.proposition, b.shown, b.machine_state, b.moves_to, b.fails, b.constraint) for b in plan.blind_spots] == [
        ("mud", False, sm.initial, fail, True, False), ("hole", True, sm.initial, fail, True, False)]
    assert "crossing a state without mud in machine state 0 fails the task" in blind_spot_warnings(plan)[0]


def test_a_constraint_shown_where_a_leg_may_end_and_where_it_fails_is_a_blind_spot():
    # Mud on cell 9 and on the goal (15): a leg may end on mud (at the goal, accepting), and crossing the other
    # mud fails; the violated set sees mud entered only as the leg's end, so the plan names it (and the hole).
    lake, primitives = _muddy_lake(9, 15)
    sm = _machine("F goal & G (mud -> goal) & G !hole", lake, primitives)
    plan = plan_globally(sm, primitives)
    fail = next(iter(sm.terminal_states - sm.accepting_states))
    assert [(b.proposition, b.shown, b.machine_state, b.moves_to, b.fails, b.constraint) for b in plan.blind_spots] == [
        ("hole", True, sm.initial, fail, True, False), ("mud", True, sm.initial, fail, True, True)]
    assert blind_spot_warnings(plan)[1].endswith(
        "crossing a state showing mud in machine state 0 fails the task, and the violated set cannot see it "
        "crossed on a leg that ends on it")


def test_legs_into_a_state_that_ends_the_episode_are_valued_by_their_length():
    """Entering a terminal goal is worth 1, not gamma: the plan must still count that step, take the one-step
    leg into it, and not mistake a terminal goal two steps on for the state an action enters."""
    lake = make_env("frozen-lake", is_slippery=False)
    primitives = value_iteration(lake, goals="states")
    sm = _machine("F goal", lake, primitives)
    plan = plan_globally(sm, primitives)
    optimum = solve(model_of(lake), sm, sm.gamma).q[:, sm.initial].max(axis=1)
    assert optimum[0] == pytest.approx(0.9**5)
    for start in range(16):
        route = plan.route(start)
        assert plan.value(start, sm.initial) == route.value == pytest.approx(optimum[start], abs=1e-9), start
        if optimum[start] > 0.0:  # the reward comes on the route's last step
            assert route.outcome == "accept" and 0.9 ** (route.steps - 1) == pytest.approx(route.value), start
