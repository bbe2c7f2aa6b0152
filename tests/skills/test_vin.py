"""The value-iteration network: exact planning on true maps, its plain-data spec, its bundles.

Needs the ``smc[deep]`` extra; without PyTorch it skips.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

torch = pytest.importorskip("torch")

from smc.envs import ViewGeometry, make_env, view_geometry_of  # noqa: E402
from smc.envs.moving_targets import _WALL, OBJECTS, goal_values  # noqa: E402
from smc.errors import FormatError, InputError  # noqa: E402
from smc.limits import MAX_VIEW_SIDE, MAX_VIN_ITERATIONS  # noqa: E402
from smc.skills.bundle import load_bundle  # noqa: E402
from smc.skills.deep import DeepGoalLearner, DQNConfig  # noqa: E402
from smc.skills.goals import ConstraintSpace  # noqa: E402
from smc.skills.netbundle import save_network_bundle  # noqa: E402
from smc.skills.networks import NetworkSpec, _distinct_rows, build_network, build_pair, choose_network  # noqa: E402

CONSTRAINTS = ("beige", "blue", "purple", "square", "circle")
SPACE = ConstraintSpace(CONSTRAINTS)


def _true_maps(board, goals, c: int, view: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Walls, passable cells and exit values of the agent-centred view, written down from the board.

    Exit values are those of goals one pickup (or none) settles: 1 for
    arriving on the object that ends at goal ``(labels, c | its bits)``
    (gamma for ``({}, c | its bits)``, a step later), 1 for arriving on an
    empty cell for goal ``({}, c)``.
    """
    size = 10 if view == "wrap" else 17
    centre = size // 2
    row, col = board.agent

    def at(r: int, q: int) -> tuple[int, int]:
        return ((r - row + centre) % size, (q - col + centre) % size) if view == "wrap" else (r - row + centre, q - col + centre)

    wall, passable, exits = np.ones((size, size)), np.ones((size, size)), np.zeros((size, size, len(goals)))
    objects = {cell: OBJECTS[i] for i, cell in enumerate(board.objects)}
    for r in range(10):
        for q in range(10):
            wall[at(r, q)] = float(_WALL[r, q])
            if _WALL[r, q]:
                continue
            passable[at(r, q)] = 0.0 if (r, q) in objects else 1.0
            for g, goal in enumerate(goals):
                wanted = SPACE.index(goal.violated)
                if (r, q) in objects:
                    labels = frozenset(objects[(r, q)])
                    after = c | SPACE.index(labels)
                    # Arriving on the object ends at its goal, or one step later (off the emptied cell) at ({}, c').
                    exits[at(r, q)][g] = float(goal.labels == labels and wanted == after) or 0.9 * (not goal.labels and wanted == after)
                else:
                    exits[at(r, q)][g] = float(not goal.labels and wanted == c)
    return wall, passable, exits


def _settled_by_one_pickup(goal, c: int) -> bool:
    """Goal ``g`` is reached by one pickup or none, never by a longer route (so local exit values are exact)."""
    wanted = SPACE.index(goal.violated)
    if not goal.labels:
        return wanted == c
    return wanted == c | SPACE.index(goal.labels) and all(
        SPACE.index(frozenset(o)) & ~wanted for o in OBJECTS if frozenset(o) != goal.labels
    )


@pytest.fixture(scope="module")
def goals():
    env = make_env("moving-targets", observation="symbolic")
    return DeepGoalLearner(env, CONSTRAINTS, DQNConfig(), seed=0).goals


@pytest.mark.parametrize("view", ["wrap", "pad"])
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), c=st.integers(0, 31))
def test_on_the_true_maps_the_vin_is_exact_value_iteration(goals, view, seed, c) -> None:
    env = make_env("moving-targets", observation="symbolic", view=view)
    board = env.unwrapped
    board.reset(seed=seed)
    spec = choose_network(env.observation_space, constraints=5, goals=len(goals), actions=4, geometry=view_geometry_of(env))
    assert spec.kind == "vin"
    wall, passable, exits = _true_maps(board, goals, c, view)
    tensor = torch.tensor
    q = build_network(spec, torch).plan(
        tensor(wall, dtype=torch.float32).flatten()[None], tensor(passable, dtype=torch.float32).flatten()[None],
        tensor(exits, dtype=torch.float32).reshape(1, -1, len(goals)),
    )[0].detach().numpy()
    reference = goal_values(board.agent, board.objects, SPACE.subset(c), [(g.labels, g.violated) for g in goals], CONSTRAINTS, 0.9)
    # The VIN gives the agent's own cell no exit value: a move into a wall is worth what the best
    # other move is, a step later (for goal ({}, c), gamma**2 rather than terminating in place, gamma).
    bumps = np.array([_WALL[board.agent[0] + dr, board.agent[1] + dc] for dr, dc in ((-1, 0), (0, 1), (1, 0), (0, -1))])
    empty = next(i for i, g in enumerate(goals) if not g.labels and SPACE.index(g.violated) == c)
    reference[empty, bumps] = 0.9 * reference[empty, np.logical_not(bumps)].max()
    settled = np.array([_settled_by_one_pickup(g, c) for g in goals])
    np.testing.assert_allclose(q[settled], reference[settled], atol=1e-5)


def test_too_few_sweeps_do_not_see_far_goals(goals) -> None:
    env = make_env("moving-targets", observation="symbolic")
    board = env.unwrapped
    board.set_state((1, 1), [(8, 8), (1, 5), (2, 5), (1, 6), (2, 6), (1, 7)])  # the beige square 14 steps away
    spec = choose_network(env.observation_space, constraints=5, goals=len(goals), actions=4, geometry=view_geometry_of(env))
    wall, passable, exits = (torch.tensor(a, dtype=torch.float32) for a in _true_maps(board, goals, 0, "wrap"))
    args = (wall.flatten()[None], passable.flatten()[None], exits.reshape(1, -1, len(goals)))
    far = next(i for i, g in enumerate(goals) if g.labels == frozenset(OBJECTS[0]) and SPACE.index(g.violated) == 9)
    short = build_network(dataclasses.replace(spec, iterations=5), torch).plan(*args)[0, far]
    full = build_network(spec, torch).plan(*args)[0, far]
    assert float(short.max()) == 0.0 and float(full.max()) == pytest.approx(0.9**14)


def test_the_vin_reads_the_pixels_it_is_given(goals) -> None:
    # One forward pass on real observations: cells that look alike share exit values, so
    # deduplicating them must not change the output (the reference reads every cell).
    env = make_env("moving-targets")
    spec = choose_network(env.observation_space, constraints=5, goals=len(goals), actions=4, geometry=view_geometry_of(env))
    network = build_network(spec, torch)
    observations = np.stack([env.reset(seed=s)[0] for s in range(6)])
    inputs = torch.as_tensor(observations).permute(0, 3, 1, 2).float() / 255
    bits = torch.as_tensor(np.random.default_rng(0).integers(0, 2, (6, 5)), dtype=torch.float32)
    q = network(inputs, bits)
    assert q.shape == (6, len(goals), 4)
    per_cell = torch.cat([network(inputs[i : i + 1] + 1e-3 * torch.rand_like(inputs[i : i + 1]), bits[i : i + 1]) for i in range(6)])
    np.testing.assert_allclose(q.detach().numpy(), per_cell.detach().numpy(), atol=5e-3)


@settings(max_examples=50, deadline=None)
@given(rows=st.lists(st.lists(st.sampled_from([0.0, 0.5, 1.0, -0.0]), min_size=3, max_size=3), min_size=1, max_size=30))
def test_distinct_rows_are_exact(rows) -> None:
    matrix = torch.tensor(rows, dtype=torch.float32)
    kinds, which = _distinct_rows(matrix, torch)
    assert torch.equal(kinds[which], matrix)
    assert len(kinds) <= len({tuple(np.asarray(r, dtype=np.float32).view(np.int32)) for r in rows})


def test_the_vin_is_chosen_where_the_env_declares_its_view_geometry() -> None:
    env = make_env("moving-targets")
    geometry = view_geometry_of(env)
    assert geometry == ViewGeometry((10, 10), 3, (5, 5), ((-1, 0), (0, 1), (1, 0), (0, -1)), True)
    space = env.observation_space
    assert choose_network(space, constraints=5, goals=80, actions=4, geometry=geometry).kind == "vin"
    assert choose_network(space, constraints=5, goals=80, actions=4, geometry=geometry, kind="cnn").kind == "cnn"
    assert choose_network(space, constraints=5, goals=80, actions=4).kind == "cnn"
    assert view_geometry_of(make_env("moving-targets", size=84)) is None
    with pytest.raises(InputError, match="declares its view geometry"):
        choose_network(space, constraints=5, goals=80, actions=4, kind="vin")
    with pytest.raises(InputError, match="not a"):
        choose_network(make_env("moving-targets", view="pad").observation_space, constraints=5, goals=80, actions=4,
                       geometry=geometry)
    with pytest.raises(InputError, match="cnn or vin"):
        DQNConfig(network="resnet")


def test_a_vin_spec_round_trips_and_its_shapes_are_its_parameters() -> None:
    env = make_env("moving-targets")
    spec = choose_network(env.observation_space, constraints=5, goals=80, actions=4, geometry=view_geometry_of(env))
    assert NetworkSpec_from(spec) == spec
    pair = build_pair(spec, torch)
    assert {name: tuple(t.shape) for name, t in pair.state_dict().items()} == spec.parameter_shapes()
    assert pair.derived == ("q_min",) and not any(name.startswith("q_min") for name in spec.parameter_shapes())
    data = spec.to_json()
    data["geometry"]["moves"] = [[1, 1]] * 4
    with pytest.raises(FormatError, match="north, east, south or west"):
        type(spec).from_json(data, "manifest.json")
    old = {k: v for k, v in spec.to_json().items() if k not in ("geometry", "iterations", "gamma")}
    with pytest.raises(FormatError, match="must have exactly"):
        type(spec).from_json(old, "manifest.json")  # a version-2 manifest needs the VIN fields
    cnn = choose_network(env.observation_space, constraints=5, goals=80, actions=4)
    old_cnn = {k: v for k, v in cnn.to_json().items() if k not in ("geometry", "iterations", "gamma")}
    assert type(spec).from_json(old_cnn, "manifest.json", version=1) == cnn  # version-1 manifests still load


def _moving_targets_vin_json() -> dict:
    env = make_env("moving-targets")
    return choose_network(env.observation_space, constraints=5, goals=80, actions=4,
                          geometry=view_geometry_of(env)).to_json()


def _edit(data: dict, path: str, value: object) -> dict:
    *parents, key = path.split(".")
    node = data
    for parent in parents:
        node = node[parent]
    node[key] = value
    return data


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        ("iterations", 10**9, f"iterations must be an integer from 0 to {MAX_VIN_ITERATIONS:,}"),
        ("iterations", MAX_VIN_ITERATIONS + 1, "iterations must be an integer from 0"),
        ("hidden", [10**9], "hidden widths must be an integer from 1 to"),
        ("hidden", [8] * 1000, "a network reads observations of rank at most 3 and has at most 64 layers"),
        ("conv", [[10**9, 3, 3], [32, 1, 1]], "conv channels must be an integer from 1 to"),
        ("observation_shape", [30, 10**9, 3], "observation_shape entries must be an integer from 1 to"),
        ("observation_shape", [30, 5000, 3], "image sides must be an integer from 1 to 4,096"),
        ("goals", 10**9, "goals must be an integer from 1 to"),
        ("actions", 10**9, "actions must be an integer from 1 to"),
        ("constraints", 9, "constraints must be an integer from 0 to 8"),
        ("observation_size", -1, "observation_size must be an integer from 0"),
        ("geometry.cells", [10**6, 10**6], "a view's cells must be an integer from 1 to"),
        ("geometry.pixels", 10**9, "a view's pixels per cell must be an integer from 1 to"),
    ],
)
def test_every_architecture_field_a_manifest_carries_is_bounded(path, value, message) -> None:
    """Before anything is built: a crafted VIN of 10**9 sweeps would run one forward pass for days."""
    with pytest.raises(FormatError, match="manifest field 'network': " + message):
        NetworkSpec.from_json(_edit(_moving_targets_vin_json(), path, value), "manifest.json")


def test_the_bounds_admit_the_largest_vin_they_allow() -> None:
    """A VIN at every bound at once builds: the limits refuse crafted manifests, not any network smc could make."""
    side = MAX_VIEW_SIDE
    geometry = ViewGeometry((side, side), 1, (side // 2, side // 2), ((-1, 0), (0, 1), (1, 0), (0, -1)), True)
    spec = NetworkSpec("vin", (side, side, 3), 0, ((32, 1, 1),), (16,), 8, 4, 4, 1 / 255, geometry=geometry,
                       iterations=MAX_VIN_ITERATIONS, gamma=0.9)
    assert NetworkSpec_from(spec) == spec


def NetworkSpec_from(spec):  # noqa: N802 - reads as the round trip it is
    return type(spec).from_json(json.loads(json.dumps(spec.to_json())), "manifest.json")


def test_a_vin_bundle_round_trips_and_its_q_min_is_zero(tmp_path) -> None:
    env = make_env("moving-targets")
    config = DQNConfig(learning_starts=40, batch_size=8, train_every=2, episode_length=20)
    learner = DeepGoalLearner(env, CONSTRAINTS, config, seed=0)
    assert learner.spec.kind == "vin"
    learner.run(80)
    assert learner.updates > 0
    primitives = learner.primitives()
    path = save_network_bundle(primitives, tmp_path / "mt.wvf")
    loaded = load_bundle(path, make_env("moving-targets"))
    assert loaded.spec == primitives.spec
    observations = np.stack([env.reset(seed=s)[0] for s in range(3)])
    q_max, q_min = loaded.batch_values(observations, [0, 3, 31])
    expected, _ = primitives.batch_values(observations, [0, 3, 31])
    np.testing.assert_array_equal(q_max, expected)
    assert np.all(q_min == 0.0) and np.all(q_max >= 0.0) and np.all(q_max <= 0.9)
    manifest = json.loads((path / "manifest.json").read_text())
    assert manifest["schema"] == "smc.wvf-network/2" and manifest["network"]["kind"] == "vin"
