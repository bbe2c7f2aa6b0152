"""Moving Targets: collect objects that respawn, seen from the agent's point of view (thesis 9.2.2).

The domain of the paper's function-approximation experiments (Nangue Tasse et
al. 2020, "A Boolean task algebra for RL"; skill machines, section 9.2.2): a
walled 10 x 10 board, six objects (two shapes in three colours) that respawn
on a random free cell as soon as they are picked up, and propositions that
name the shape and colour of the object picked up on the current step.

Observations are images centred on the agent (the board shifted with
wrap-around, as in the paper). The paper renders them at 84 x 84 x 3; this
env renders any size, and defaults to a cheaper one that trains on a CPU (see
:data:`DEFAULT_OBSERVATION_SIZE`). ``observation="symbolic"`` gives the same
egocentric view as one-hot channels instead of colours.

The optimal yardstick of the paper's tasks is :class:`ShortestPathOracle`
(the second half of this module).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import permutations
from typing import Any, Protocol

import gymnasium
import numpy as np
from gymnasium import spaces

from smc.envs.model import ViewGeometry
from smc.errors import InputError

__all__ = [
    "BOARD",
    "COLOURS",
    "DEFAULT_PIXELS_PER_CELL",
    "VIEWS",
    "FREE_CELLS",
    "MOVING_TARGETS_PROPOSITIONS",
    "OBJECTS",
    "SHAPES",
    "DEPTH",
    "MovingTargetsEnv",
    "OracleEpisode",
    "ShortestPathOracle",
    "board_distances",
    "goal_values",
    "run_oracle",
]

#: The board, row 0 at the top; ``#`` is wall.
BOARD: tuple[str, ...] = (
    "##########",
    "#        #",
    "#        #",
    "#    #   #",
    "#   ##   #",
    "#  ##    #",
    "#   #    #",
    "#        #",
    "#        #",
    "##########",
)

COLOURS: tuple[str, ...] = ("beige", "blue", "purple")
SHAPES: tuple[str, ...] = ("square", "circle")

#: The propositions, in order: the three colours, then the two shapes.
MOVING_TARGETS_PROPOSITIONS: tuple[str, ...] = COLOURS + SHAPES

#: The six objects as (colour, shape), one of each, in a fixed order.
OBJECTS: tuple[tuple[str, str], ...] = tuple((colour, shape) for colour in COLOURS for shape in SHAPES)

_SIZE = len(BOARD)
_WALL = np.array([[char == "#" for char in row] for row in BOARD], dtype=bool)

#: The free cells as (row, column), row-major from the top.
FREE_CELLS: tuple[tuple[int, int], ...] = tuple(
    (r, c) for r in range(_SIZE) for c in range(_SIZE) if not _WALL[r, c]
)

#: (row, column) steps of the actions 0 north, 1 east, 2 south, 3 west (smc's up, right, down, left).
_MOVES: tuple[tuple[int, int], ...] = ((-1, 0), (0, 1), (1, 0), (0, -1))

#: Pixels per board cell when no size is given: 3, enough to tell a square
#: (filled) from a circle (a plus sign); the paper's 84 x 84 is 8.4 per cell.
DEFAULT_PIXELS_PER_CELL = 3

#: How the view is centred on the agent: ``wrap`` shifts the board with
#: wrap-around (the paper's), ``pad`` places it on a 17 x 17 field of wall
#: (no wrap: what is 3 cells east in the view is 3 cells east on the board).
VIEWS = ("wrap", "pad")

_PADDED = 2 * _SIZE - 3  # the agent is never on the border, so 17 cells show the whole board from anywhere

_RGB: dict[str, tuple[int, int, int]] = {
    "floor": (0, 0, 0),
    "wall": (120, 120, 120),
    "agent": (255, 255, 255),
    "beige": (230, 200, 140),
    "blue": (40, 90, 250),
    "purple": (170, 40, 200),
}


def board_distances() -> np.ndarray:
    """Shortest path lengths between free cells (Floyd-Warshall), indexed by :data:`FREE_CELLS`."""
    n = len(FREE_CELLS)
    index = {cell: i for i, cell in enumerate(FREE_CELLS)}
    distance = np.full((n, n), np.inf)
    np.fill_diagonal(distance, 0.0)
    for i, (r, c) in enumerate(FREE_CELLS):
        for dr, dc in _MOVES:
            j = index.get((r + dr, c + dc))
            if j is not None:
                distance[i, j] = 1.0
    for k in range(n):
        distance = np.minimum(distance, distance[:, k : k + 1] + distance[k : k + 1, :])
    return distance


def _cell_sprite(shape: str, pixels: int) -> np.ndarray:
    """Which pixels of a ``pixels``-wide cell an object of ``shape`` covers."""
    if shape == "square":
        return np.ones((pixels, pixels), dtype=bool)
    centre = (pixels - 1) / 2
    ys, xs = np.mgrid[0:pixels, 0:pixels]
    if pixels <= 4:  # a plus sign: the corners stay empty, unlike a square's
        return (np.abs(ys - centre) < 0.6) | (np.abs(xs - centre) < 0.6)
    return (ys - centre) ** 2 + (xs - centre) ** 2 <= (pixels / 2) ** 2 * 0.9


class MovingTargetsEnv(gymnasium.Env):
    """Pick up objects of given shapes and colours on a walled board; they respawn at once.

    ## Description

    A 10 x 10 board whose border and an inner diagonal wall are solid (``#``)::

        ##########
        #        #
        #        #
        #    #   #
        #   ##   #
        #  ##    #
        #   #    #
        #        #
        #        #
        ##########

    Six objects lie on free cells, one of each colour (``beige``, ``blue``,
    ``purple``) and shape (``square``, ``circle``). The agent picks one up by
    entering its cell; the object then respawns on a uniformly random free
    cell that holds neither the agent nor another object, drawn from a
    stream of the episode's own (seeded at each reset from the env's
    ``np_random``), so two runs reset alike see the same respawns whenever
    they pick the same objects in the same order. Tasks (what to
    collect, in what order, what never to touch) come from reward machines;
    the paper's are in ``tasks/moving-targets/``.

    ## Action Space

    ``Discrete(4)``: 0 north, 1 east, 2 south, 3 west. Moving into a wall
    leaves the agent where it is. Deterministic.

    ## Observation

    ``observation="rgb"`` (default): a ``size x size x 3`` uint8 image of
    the board centred on the agent, shifted with wrap-around so that the
    agent's cell is always cell (5, 5) of the view; walls grey, floor black,
    the agent white, objects in their colour, a square filling its cell and
    a circle a disc (a plus sign at 3 pixels or fewer per cell). ``size`` is
    :data:`DEFAULT_OBSERVATION_SIZE` (30, 3 pixels per cell) by default;
    84 is the paper's (rendered at 9 pixels per cell and resized).
    ``observation="symbolic"``: the same view as ``10 x 10 x 6`` uint8
    one-hot channels (wall, beige, blue, purple, square, circle).

    ## Rewards

    Always 0.0: rewards come from the task's reward machine.

    ## Termination

    Never terminates; the registered env truncates after 50 steps (the
    paper's evaluation episodes).

    ## Propositions

    ``beige blue purple square circle``. On the step that picks an object up,
    its colour and its shape are true (``{"blue", "square"}``); on every
    other step none is. All five are the suggested constraints (the paper's
    ``C = P``).

    ## Starting State

    The agent and the six objects on distinct uniformly random free cells.

    ## Info

    ``labels``; ``cell``, the agent's ``(x, y)`` with ``x`` to the right and
    ``y`` upwards from the bottom-left corner (smc's grid convention);
    ``objects``, each object's ``(x, y)`` in :data:`OBJECTS` order.

    ## Registered Configurations

    * ``smc/MovingTargets-v0`` (short name ``moving-targets``)
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 4}
    propositions: tuple[str, ...] = MOVING_TARGETS_PROPOSITIONS
    suggested_constraints: tuple[str, ...] = MOVING_TARGETS_PROPOSITIONS

    def __init__(self, *, observation: str = "rgb", size: int | None = None, view: str = "wrap",
                 render_mode: str | None = None) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputError(f"unknown render_mode {render_mode!r}; expected rgb_array")
        if observation not in ("rgb", "symbolic"):
            raise InputError(f"observation must be 'rgb' or 'symbolic', got {observation!r}")
        if view not in VIEWS:
            raise InputError(f"view must be one of {', '.join(VIEWS)}, got {view!r}")
        cells = _SIZE if view == "wrap" else _PADDED
        if size is None:
            size = DEFAULT_PIXELS_PER_CELL * cells
        if isinstance(size, bool) or not isinstance(size, int) or not cells <= size <= 252:
            raise InputError(f"observation size must be an integer from {cells} to 252 pixels, got {size!r}")
        self.observation = observation
        self.view = view
        self.cells = cells
        self.size = size
        self.render_mode = render_mode
        self.action_space = spaces.Discrete(len(_MOVES))
        if observation == "rgb":
            self.observation_space = spaces.Box(0, 255, (size, size, 3), dtype=np.uint8)
        else:
            self.observation_space = spaces.Box(0, 1, (cells, cells, 6), dtype=np.uint8)
        self._pixels = -(-size // cells)  # pixels per cell before resizing
        self._sprites = {shape: _cell_sprite(shape, self._pixels) for shape in SHAPES}
        self._agent = FREE_CELLS[0]
        self._objects: list[tuple[int, int]] = list(FREE_CELLS[1 : 1 + len(OBJECTS)])
        self._respawns = np.random.default_rng(0)  # replaced at every reset

    # -- state ----------------------------------------------------------------

    @property
    def agent(self) -> tuple[int, int]:
        """The agent's (row, column)."""
        return self._agent

    @property
    def objects(self) -> tuple[tuple[int, int], ...]:
        """Each object's (row, column), in :data:`OBJECTS` order."""
        return tuple(self._objects)

    def set_state(self, agent: tuple[int, int], objects: Sequence[tuple[int, int]]) -> None:
        """Place the agent and the objects (tests and pictures); cells must be free and distinct."""
        cells = [tuple(agent), *(tuple(o) for o in objects)]
        if len(objects) != len(OBJECTS) or len(set(cells)) != len(cells) or any(c not in FREE_CELLS for c in cells):
            raise InputError("the agent and the six objects need distinct free cells")
        self._agent = cells[0]  # type: ignore[assignment]
        self._objects = cells[1:]  # type: ignore[assignment]

    def _respawn(self, index: int) -> None:
        taken = {self._agent, *self._objects}
        free = [cell for cell in FREE_CELLS if cell not in taken]
        self._objects[index] = free[int(self._respawns.integers(len(free)))]

    # -- Gymnasium API --------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        picks = self.np_random.choice(len(FREE_CELLS), size=1 + len(OBJECTS), replace=False)
        self._agent = FREE_CELLS[int(picks[0])]
        self._objects = [FREE_CELLS[int(i)] for i in picks[1:]]
        # Respawns draw from their own stream, seeded once per episode from the main one: where the
        # k-th pickup of an episode respawns then depends only on the episode's start and the pickups
        # so far, not on how many draws anything else made. So the executor and the yardstick, resetting
        # alike, meet the same boards for as long as they pick the same objects (common random numbers).
        self._respawns = np.random.default_rng(np.random.SeedSequence(int(self.np_random.integers(2**63))))
        return self._observe(), self._info(frozenset())

    def step(self, action: int):
        if not self.action_space.contains(action):
            raise InputError(f"action {action!r} is not one of 0..3 (north, east, south, west)")
        dr, dc = _MOVES[int(action)]
        target = (self._agent[0] + dr, self._agent[1] + dc)
        if not _WALL[target]:
            self._agent = target
        labels: frozenset[str] = frozenset()
        if self._agent in self._objects:
            index = self._objects.index(self._agent)
            labels = frozenset(OBJECTS[index])
            self._respawn(index)
        return self._observe(), 0.0, False, False, self._info(labels)

    def _info(self, labels: frozenset[str]) -> dict[str, Any]:
        return {
            "labels": labels,
            "cell": _xy(self._agent),
            "objects": tuple(_xy(cell) for cell in self._objects),
        }

    def possible_labels(self) -> frozenset[frozenset[str]]:
        """Every label set a step can show: none, or one object's colour and shape."""
        return frozenset({frozenset(), *(frozenset(o) for o in OBJECTS)})

    def view_geometry(self) -> ViewGeometry | None:
        """Where cells and moves are in the observation, when each cell is a whole number of pixels.

        The agent's view cell is the view's centre (5, 5) wrapped, (8, 8)
        padded; ``None`` for a resized picture (84 x 84 is 8.4 pixels per
        cell), which no cell-by-cell reader can take apart.
        """
        pixels = 1 if self.observation == "symbolic" else self._pixels
        if self.observation == "rgb" and self.size != pixels * self.cells:
            return None
        centre = _SIZE // 2 if self.view == "wrap" else _PADDED // 2
        return ViewGeometry((self.cells, self.cells), pixels, (centre, centre), _MOVES, self.view == "wrap")

    def reference_values(self, goals: Sequence[tuple[frozenset[str], frozenset[str]]], constraints: Sequence[str],
                         violated: frozenset[str], gamma: float) -> np.ndarray:
        """``Q_MAX`` of every goal for the four actions from the current board, by search (:func:`goal_values`).

        ``goals`` are ``(labels, violated)`` pairs, ``constraints`` the
        ordered constraint propositions, ``violated`` the set ``c`` now. What
        learned primitives are measured against (``smc.skills.reference``).
        """
        return goal_values(self._agent, self._objects, violated, goals, constraints, gamma)

    def yardstick(self, machine: Any, *, episodes: int, seed: int, max_steps: int, gamma: float) -> tuple[str, list[float], list[float]]:
        """The shortest-path oracle's discounted returns and total rewards on comparable episodes.

        See :class:`ShortestPathOracle`; it runs on a fresh board
        seeded like the run it is compared with.
        """
        results = run_oracle(machine, episodes=episodes, seed=seed, max_steps=max_steps, gamma=gamma)
        return "shortest-path oracle", [r.discounted_return for r in results], [r.rewards for r in results]

    # -- pictures -------------------------------------------------------------

    def _board_rgb(self, pixels: int, sprites: dict[str, np.ndarray], agent: bool = True) -> np.ndarray:
        image = np.zeros((_SIZE * pixels, _SIZE * pixels, 3), dtype=np.uint8)
        image[np.repeat(np.repeat(_WALL, pixels, axis=0), pixels, axis=1)] = _RGB["wall"]
        for (r, c), (colour, shape) in zip(self._objects, OBJECTS):
            block = image[r * pixels : (r + 1) * pixels, c * pixels : (c + 1) * pixels]
            block[sprites[shape]] = _RGB[colour]
        if agent:
            r, c = self._agent
            inset = max(1, pixels // 4) if pixels >= 4 else 0
            image[r * pixels + inset : (r + 1) * pixels - inset, c * pixels + inset : (c + 1) * pixels - inset] = _RGB["agent"]
        return image

    def _centred(self, board: np.ndarray, per_cell: int, outside: Any) -> np.ndarray:
        """``board`` (one ``per_cell``-pixel block per cell) moved so the agent's cell is the view's centre."""
        row, col = self._agent
        if self.view == "wrap":
            shift = ((_SIZE // 2 - row) * per_cell, (_SIZE // 2 - col) * per_cell)
            return np.roll(board, shift, axis=(0, 1))
        side = _PADDED * per_cell
        view = np.empty((side, side, board.shape[2]), dtype=board.dtype)
        view[...] = outside
        top, left = (_PADDED // 2 - row) * per_cell, (_PADDED // 2 - col) * per_cell
        view[top : top + board.shape[0], left : left + board.shape[1]] = board
        return view

    def _observe(self) -> np.ndarray:
        if self.observation == "symbolic":
            grid = np.zeros((_SIZE, _SIZE, 6), dtype=np.uint8)
            grid[..., 0] = _WALL
            for (r, c), (colour, shape) in zip(self._objects, OBJECTS):
                grid[r, c, 1 + COLOURS.index(colour)] = 1
                grid[r, c, 4 + SHAPES.index(shape)] = 1
            return self._centred(grid, 1, (1, 0, 0, 0, 0, 0))
        p = self._pixels
        image = self._centred(self._board_rgb(p, self._sprites), p, _RGB["wall"])
        if image.shape[0] != self.size:
            from PIL import Image

            image = np.asarray(Image.fromarray(image).resize((self.size, self.size), Image.Resampling.BOX))
        return image

    def picture(self, pixels: int = 24) -> np.ndarray:
        """The whole board from above (not egocentric), ``pixels`` per cell: what ``smc viz`` draws."""
        return self._board_rgb(pixels, {shape: _cell_sprite(shape, pixels) for shape in SHAPES})

    def render(self) -> np.ndarray | None:
        """The board from above, 24 pixels per cell (``render_mode="rgb_array"``)."""
        return self.picture() if self.render_mode == "rgb_array" else None


def _xy(cell: tuple[int, int]) -> tuple[int, int]:
    return (cell[1], _SIZE - 1 - cell[0])


# -- the yardstick: a planner that sees the whole board ----------------------------
#
# Moving Targets has no tabular model (where objects respawn is random and the
# state space is the positions of seven things), so "optimal" is measured the
# way the paper's authors did, with shortest paths on the board. The planner
# (:class:`ShortestPathOracle`) knows the board, the positions of all six
# objects and the task's reward machine. Before every step it:
#
# 1. computes, for the current reward-machine state ``u``, which objects are
#    *forbidden*: those whose pickup would take the machine to a terminal
#    state that is not accepting (task 3's blue square);
# 2. considers every sequence of up to :data:`DEPTH` distinct objects on the
#    board, not forbidden at the machine state in which it would be picked;
#    each leg is a shortest path over free cells that crosses no other
#    object (so nothing unplanned is picked up on the way), and the
#    sequence's value is ``sum_k gamma**t_k * r_k`` with ``t_k`` the step of
#    the ``k``-th pickup and ``r_k`` the machine's reward for it;
# 3. takes the first step of a best sequence (ties: the shorter first leg,
#    then the lower action index). If no sequence earns a reward, it walks
#    towards the nearest allowed object.
#
# Where picked objects respawn is not foreseen: the planner plans again at the
# next step with what it then sees. Its return on the same episodes is the
# yardstick ``smc run`` and ``benchmarks/deep.py`` report against.

#: Pickups a plan looks ahead (task 2 needs three for its first reward).
DEPTH = 3

Cell = tuple[int, int]


class MachineLike(Protocol):
    initial: int
    terminal_states: frozenset[int]
    accepting_states: frozenset[int]

    def step(self, state: int, labels: frozenset[str]) -> tuple[int, float]: ...


def _paths(source: Cell, blocked: frozenset[Cell]) -> dict[Cell, tuple[int, int]]:
    """BFS from ``source`` avoiding ``blocked``: each reached cell's (distance, first action)."""
    reached: dict[Cell, tuple[int, int]] = {source: (0, -1)}
    queue = deque([source])
    while queue:
        cell = queue.popleft()
        distance, first = reached[cell]
        for action, (dr, dc) in enumerate(_MOVES):
            nxt = (cell[0] + dr, cell[1] + dc)
            if _WALL[nxt] or nxt in reached:
                continue
            reached[nxt] = (distance + 1, action if first < 0 else first)
            if nxt not in blocked:
                queue.append(nxt)
    return reached


class ShortestPathOracle:
    """The planner of the module docstring, for one reward machine."""

    def __init__(self, machine: MachineLike, gamma: float) -> None:
        self.machine = machine
        self.gamma = gamma
        self._steps: dict[tuple[int, int], tuple[int, float]] = {}

    def _machine_step(self, u: int, index: int) -> tuple[int, float]:
        key = (u, index)
        if key not in self._steps:
            self._steps[key] = self.machine.step(u, frozenset(OBJECTS[index]))
        return self._steps[key]

    def _forbidden(self, u: int, index: int) -> bool:
        nxt, _ = self._machine_step(u, index)
        return nxt in self.machine.terminal_states and nxt not in self.machine.accepting_states

    def action(self, agent: Cell, objects: Sequence[Cell], u: int) -> int:
        """The first action of a best plan from this board and machine state."""
        cells = tuple(objects)
        legs: dict[tuple[int, int], tuple[int, int]] = {}  # (from, to) -> (distance, first action); from -1 = agent

        def leg(origin: int, target: int) -> tuple[int, int] | None:
            key = (origin, target)
            if key not in legs:
                start = agent if origin < 0 else cells[origin]
                blocked = frozenset(c for i, c in enumerate(cells) if i not in (origin, target))
                found = _paths(start, blocked).get(cells[target])
                legs[key] = found if found is not None else (-1, -1)
            found = legs[key]
            return None if found[0] < 0 else found

        best: tuple[float, int, int] | None = None  # (value, -first leg, -action)
        for depth in range(1, DEPTH + 1):
            for order in permutations(range(len(cells)), depth):
                value, time, u_now, origin = 0.0, 0, u, -1
                first: tuple[int, int] | None = None
                for target in order:
                    if self._forbidden(u_now, target):
                        break
                    step = leg(origin, target)
                    if step is None:
                        break
                    first = first or step
                    time += step[0]
                    u_now, reward = self._machine_step(u_now, target)
                    value += self.gamma ** time * reward
                    if u_now in self.machine.terminal_states:
                        break
                    origin = target
                if first is None:
                    continue
                candidate = (value, -first[0], -first[1])
                if best is None or candidate > best:
                    best = candidate
        if best is None:  # every object is forbidden or walled off: any move will do
            return 0
        return -best[2]


#: Pickups a reference value looks ahead: a goal's violated set needs at most three (its own object and
#: one per colour still missing, which can carry the missing shape).
VALUE_DEPTH = 3


def goal_values(
    agent: Cell,
    objects: Sequence[Cell],
    violated: frozenset[str],
    goals: Sequence[tuple[frozenset[str], frozenset[str]]],
    constraints: Sequence[str],
    gamma: float,
) -> np.ndarray:
    """The optimal ``Q_MAX(s, c, g, a)`` of a task primitive on this board: ``(G, 4)`` floats.

    Terminating at goal ``g = (l, c_g)`` ``k`` env steps from now pays
    ``gamma**k`` (1 on arrival, discounted per step), never reaching it 0.
    The search enumerates, after each action, every sequence of up to
    :data:`VALUE_DEPTH` pickups, each leg a shortest path that crosses no
    object not yet picked (crossing one *is* a pickup, another sequence);
    each pickup adds its object's constraints to ``c``. A sequence ending
    in object ``o`` with violated set ``c'`` reaches goal ``(labels(o), c')``;
    one more step back the way the agent came (a cell now empty) reaches
    ``({}, c')``. Objects picked on the way respawn somewhere
    unforeseeable; the search treats them as gone, so values of goals that
    need two or more pickups ignore where they reappear, and routes of more
    than :data:`VALUE_DEPTH` pickups are not searched (a lower bound there;
    exact for goals of one pickup or none, which is what the primitives of
    a skill machine mostly pursue).
    """
    names = tuple(constraints)
    bit = {name: 1 << i for i, name in enumerate(names)}
    c0 = sum(bit[name] for name in violated)
    object_bits = [sum(bit.get(p, 0) for p in labels) for labels in OBJECTS]
    label_of = {frozenset(labels): i for i, labels in enumerate(OBJECTS)}
    best: dict[tuple[int, int], float] = {}  # (object index or -1 for no labels, violated mask) -> value
    cells = tuple(objects)
    searched: dict[tuple[Cell, frozenset[int]], dict[Cell, tuple[int, int]]] = {}

    def record(key: tuple[int, int], value: float) -> None:
        if value > best.get(key, 0.0):
            best[key] = value

    def extend(position: Cell, remaining: frozenset[int], c: int, discount: float, depth: int) -> None:
        if depth == VALUE_DEPTH:
            return
        key = (position, remaining)
        if key not in searched:
            searched[key] = _paths(position, frozenset(cells[i] for i in remaining))
        reached = searched[key]
        for target in remaining:
            found = reached.get(cells[target])
            if found is None:
                continue
            value, c_next, left = discount * gamma ** found[0], c | object_bits[target], remaining - {target}
            record((target, c_next), value)
            record((-1, c_next), value * gamma)
            extend(cells[target], left, c_next, value, depth + 1)

    values = np.zeros((len(goals), len(_MOVES)))
    everything = frozenset(range(len(cells)))
    for action, (dr, dc) in enumerate(_MOVES):
        best.clear()
        nxt = (agent[0] + dr, agent[1] + dc)
        nxt = agent if _WALL[nxt] else nxt
        if nxt in cells:
            picked = cells.index(nxt)
            c1 = c0 | object_bits[picked]
            record((picked, c1), gamma)
            record((-1, c1), gamma * gamma)
            extend(nxt, everything - {picked}, c1, gamma, 1)
        else:
            record((-1, c0), gamma)
            extend(nxt, everything, c0, gamma, 0)
        for g, (labels, goal_violated) in enumerate(goals):
            who = -1 if not labels else label_of.get(frozenset(labels))
            if who is not None:
                values[g, action] = best.get((who, sum(bit[name] for name in goal_violated)), 0.0)
    return values


@dataclass(frozen=True)
class OracleEpisode:
    """What the oracle achieved in one episode."""

    rewards: float
    discounted_return: float
    failed: bool


def run_oracle(
    machine: MachineLike,
    *,
    episodes: int,
    seed: int,
    max_steps: int = 50,
    gamma: float = 0.9,
    env: Any = None,
) -> list[OracleEpisode]:
    """Run the oracle for ``episodes`` episodes, seeding the first reset as ``smc run`` does."""
    board = env if env is not None else MovingTargetsEnv(observation="symbolic")
    oracle = ShortestPathOracle(machine, gamma)
    results = []
    for index in range(episodes):
        board.reset(seed=seed if index == 0 else None)
        u, total, discounted, discount, failed = machine.initial, 0.0, 0.0, 1.0, False
        for _ in range(max_steps):
            action = oracle.action(board.agent, board.objects, u)
            _, _, _, _, info = board.step(action)
            u, reward = machine.step(u, info["labels"])
            total += reward
            discounted += discount * reward
            discount *= gamma
            if u in machine.terminal_states:
                failed = u not in machine.accepting_states
                break
        results.append(OracleEpisode(total, discounted, failed))
    return results
