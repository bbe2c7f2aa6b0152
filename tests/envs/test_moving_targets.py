"""Moving Targets: the board, pickups and respawns, the egocentric views, and the shortest-path yardstick."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from smc.envs import make_env, possible_labels_of
from smc.envs.moving_targets import (
    BOARD,
    FREE_CELLS,
    MOVING_TARGETS_PROPOSITIONS,
    OBJECTS,
    VALUE_DEPTH,
    MovingTargetsEnv,
    ShortestPathOracle,
    board_distances,
    goal_values,
    run_oracle,
)
from smc.errors import InputError
from smc.skills.goals import ConstraintSpace

MOVES = ((-1, 0), (0, 1), (1, 0), (0, -1))


def _bfs(source, blocked=frozenset()):
    """Reference shortest paths: plain BFS over the board text."""
    seen = {source: 0}
    queue = deque([source])
    while queue:
        r, c = queue.popleft()
        for dr, dc in MOVES:
            nxt = (r + dr, c + dc)
            if BOARD[nxt[0]][nxt[1]] == "#" or nxt in seen:
                continue
            seen[nxt] = seen[(r, c)] + 1
            if nxt not in blocked:
                queue.append(nxt)
    return seen


def test_board_has_58_free_cells_and_distances_are_shortest_paths() -> None:
    assert len(FREE_CELLS) == sum(row.count(" ") for row in BOARD) == 58
    distance = board_distances()
    for i, cell in enumerate(FREE_CELLS):
        reference = _bfs(cell)
        assert [int(distance[i, j]) for j in range(len(FREE_CELLS))] == [reference[other] for other in FREE_CELLS]


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), actions=st.lists(st.integers(0, 3), min_size=1, max_size=60))
def test_pickups_label_the_step_and_respawn_elsewhere(seed: int, actions: list[int]) -> None:
    env = MovingTargetsEnv(observation="symbolic")
    env.reset(seed=seed)
    cells = [env.agent, *env.objects]
    assert len(set(cells)) == 7 and all(c in FREE_CELLS for c in cells)
    for action in actions:
        before_agent, before_objects = env.agent, env.objects
        _, reward, terminated, truncated, info = env.step(action)
        dr, dc = MOVES[action]
        target = (before_agent[0] + dr, before_agent[1] + dc)
        expected = before_agent if BOARD[target[0]][target[1]] == "#" else target
        assert env.agent == expected and reward == 0.0 and not terminated and not truncated
        if expected in before_objects:
            index = before_objects.index(expected)
            assert info["labels"] == frozenset(OBJECTS[index])
            respawned = env.objects[index]
            assert respawned not in (env.agent, *(o for i, o in enumerate(env.objects) if i != index))
            assert [o for i, o in enumerate(env.objects) if i != index] == [o for i, o in enumerate(before_objects) if i != index]
        else:
            assert info["labels"] == frozenset() and env.objects == before_objects
        assert len({env.agent, *env.objects}) == 7


def _boards(env: MovingTargetsEnv, actions: list[int], extra_draws: bool) -> list[tuple]:
    """The board after every step; with ``extra_draws`` something else draws from the env's main stream first."""
    boards = []
    for action in actions:
        if extra_draws:
            env.np_random.integers(1000)
        env.step(action)
        boards.append((env.agent, env.objects))
    return boards


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_respawns_do_not_depend_on_other_draws_from_the_main_stream(seed: int) -> None:
    # Common random numbers: the executor and the yardstick, reset alike, must meet the same respawns
    # whenever they pick the same objects in the same order, whatever else draws from np_random.
    actions = [int(a) for a in np.random.default_rng(seed).integers(4, size=300)]
    plain, disturbed = MovingTargetsEnv(observation="symbolic"), MovingTargetsEnv(observation="symbolic")
    plain.reset(seed=seed)
    disturbed.reset(seed=seed)
    first = _boards(plain, actions, extra_draws=False)
    assert first[0][1] != first[-1][1]  # 300 random steps picked something up: the respawns were exercised
    assert _boards(disturbed, actions, extra_draws=True) == first
    again = MovingTargetsEnv(observation="symbolic")
    again.reset(seed=seed)
    assert _boards(again, actions, extra_draws=False) == first  # deterministic under a seed


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_later_episodes_start_alike_however_many_objects_the_earlier_ones_picked(seed: int) -> None:
    # Two policies on the same seeded episodes: one picks many objects, the other few (wall bumps).
    # Before respawns had their own stream only episode 0 started on the same board.
    busy, idle = MovingTargetsEnv(observation="symbolic"), MovingTargetsEnv(observation="symbolic")
    walk = [int(a) for a in np.random.default_rng(seed).integers(4, size=200)]
    for episode in range(3):
        busy.reset(seed=seed if episode == 0 else None)
        idle.reset(seed=seed if episode == 0 else None)
        assert (busy.agent, busy.objects) == (idle.agent, idle.objects)
        _boards(busy, walk, extra_draws=False)
        _boards(idle, [0] * 20, extra_draws=False)


@pytest.mark.parametrize("view", ["wrap", "pad"])
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_symbolic_view_puts_the_agent_at_the_centre(view: str, seed: int) -> None:
    env = MovingTargetsEnv(observation="symbolic", view=view)
    obs, _ = env.reset(seed=seed)
    side = obs.shape[0]
    centre = side // 2
    agent = env.agent
    for (r, c), (colour, shape) in zip(env.objects, OBJECTS):
        if view == "wrap":
            position = ((r - agent[0] + centre) % side, (c - agent[1] + centre) % side)
        else:
            position = (r - agent[0] + centre, c - agent[1] + centre)
        expected = np.zeros(6, dtype=np.uint8)
        expected[1 + ("beige", "blue", "purple").index(colour)] = 1
        expected[4 + ("square", "circle").index(shape)] = 1
        assert obs[position].tolist() == expected.tolist()
    assert obs[..., 1:].sum() == 12  # six objects, a colour and a shape each
    assert obs[centre, centre, 0] == 0  # the agent stands on floor


@pytest.mark.parametrize(("view", "size"), [("wrap", None), ("wrap", 84), ("pad", None)])
def test_rgb_views_have_the_advertised_shape_and_show_the_agent_in_the_middle(view, size) -> None:
    env = MovingTargetsEnv(view=view, size=size)
    obs, _ = env.reset(seed=3)
    assert obs.shape == env.observation_space.shape and obs.dtype == np.uint8
    at = int((env.cells // 2 + 0.5) / env.cells * obs.shape[0])  # the middle of the agent's cell
    assert obs[at, at].tolist() == [255, 255, 255]


def test_bad_options_are_input_errors() -> None:
    for kwargs in ({"observation": "depth"}, {"view": "tilted"}, {"size": 5}, {"size": True}, {"render_mode": "human"}):
        with pytest.raises(InputError):
            MovingTargetsEnv(**kwargs)


def test_registered_with_its_propositions_and_constraints() -> None:
    env = make_env("moving-targets")
    assert env.spec.max_episode_steps == 50
    assert env.unwrapped.propositions == MOVING_TARGETS_PROPOSITIONS
    assert env.unwrapped.suggested_constraints == MOVING_TARGETS_PROPOSITIONS
    assert possible_labels_of(env) == {frozenset(), *(frozenset(o) for o in OBJECTS)}


class _AnyObject:
    """A one-state repeating machine that pays for any pickup (Table 9.2, task 1)."""

    initial = 0
    terminal_states: frozenset[int] = frozenset()
    accepting_states: frozenset[int] = frozenset()

    def step(self, state, labels):
        return 0, 1.0 if labels else 0.0


class _NeverBlueSquare(_AnyObject):
    """Task 3's shape: blue or square pays, a blue square fails (state 1)."""

    terminal_states = frozenset({1})

    def step(self, state, labels):
        if {"blue", "square"} <= labels:
            return 1, 0.0
        return 0, 1.0 if labels & {"blue", "square"} else 0.0


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_oracle_heads_for_a_nearest_object_on_the_any_object_task(seed: int) -> None:
    env = MovingTargetsEnv(observation="symbolic")
    env.reset(seed=seed)
    oracle = ShortestPathOracle(_AnyObject(), 0.9)
    action = oracle.action(env.agent, env.objects, 0)
    dr, dc = MOVES[action]
    step = (env.agent[0] + dr, env.agent[1] + dc)
    nearest = min(_bfs(env.agent)[o] for o in env.objects)
    if step in env.objects:
        assert nearest == 1
    else:
        # The first step goes one cell closer to an object at (at most) the nearest distance + 2:
        # the plan values the next pickups too, never a detour longer than that.
        assert BOARD[step[0]][step[1]] != "#"
        assert min(_bfs(step)[o] for o in env.objects) < min(_bfs(env.agent)[o] for o in env.objects) + 2


def test_oracle_never_fails_task_3_and_collects_often() -> None:
    results = run_oracle(_NeverBlueSquare(), episodes=20, seed=1, max_steps=50)
    assert not any(r.failed for r in results)
    assert np.mean([r.rewards for r in results]) > 8  # about one object in four steps
    again = run_oracle(_NeverBlueSquare(), episodes=20, seed=1, max_steps=50)
    assert [r.rewards for r in again] == [r.rewards for r in results]


def _brute_force_values(agent, objects, violated, goals, constraints, gamma):
    """``Q_MAX`` by breadth-first search over (cell, objects picked, just picked), as goal_values defines it.

    Picked objects are gone (no respawn) and at most ``VALUE_DEPTH`` may be
    picked, the first move included; terminating in a state pays ``gamma**k``
    at its goal: the labels of the object just picked (or none) and the
    violated set ``c`` plus every picked object's constraints.
    """
    names = tuple(constraints)

    def goal_of(picked, just):
        labels = frozenset(OBJECTS[just]) if just is not None else frozenset()
        return labels, frozenset(violated) | {p for i in picked for p in OBJECTS[i] if p in names}

    def moved(cell, picked, action):
        r, c = cell[0] + MOVES[action][0], cell[1] + MOVES[action][1]
        nxt = cell if BOARD[r][c] == "#" else (r, c)
        here = [i for i, o in enumerate(objects) if o == nxt and i not in picked]
        if not here:
            return nxt, picked, None
        if len(picked) == VALUE_DEPTH:
            return None
        return nxt, picked | {here[0]}, here[0]

    values = np.zeros((len(goals), 4))
    index = {goal: g for g, goal in enumerate(goals)}
    for action in range(4):
        first = moved(agent, frozenset(), action)
        if first is None:
            continue
        seen = {first: 1}
        queue = deque([first])
        while queue:
            state = queue.popleft()
            goal = goal_of(state[1], state[2])
            if goal in index and values[index[goal], action] == 0:
                values[index[goal], action] = gamma ** seen[state]
            for a in range(4):
                nxt = moved(state[0], state[1], a)
                if nxt is not None and nxt not in seen:
                    seen[nxt] = seen[state] + 1
                    queue.append(nxt)
    return values


@settings(max_examples=25, deadline=None)
@given(cells=st.lists(st.sampled_from(FREE_CELLS), min_size=7, max_size=7, unique=True),
       constraints=st.lists(st.sampled_from(MOVING_TARGETS_PROPOSITIONS), unique=True, max_size=5),
       violated_bits=st.integers(0, 31))
def test_goal_values_are_the_breadth_first_values_of_every_goal(cells, constraints, violated_bits) -> None:
    space = ConstraintSpace(tuple(constraints))
    violated = space.subset(violated_bits % space.size)
    label_sets = sorted({frozenset(), frozenset({"blue"}), *(frozenset(o) for o in OBJECTS)}, key=sorted)
    goals = [(g.labels, g.violated) for g in space.goals_of(label_sets)]
    agent, objects = cells[0], cells[1:]
    found = goal_values(agent, objects, violated, goals, space.constraints, 0.9)
    np.testing.assert_allclose(found, _brute_force_values(agent, objects, violated, goals, space.constraints, 0.9),
                               atol=1e-12)

