"""Gridworlds: one base class carries walls, movement, labels, models and rendering.

A gridworld is a :class:`GridLayout` (cells, thin walls between cells, solid
wall cells, objects carrying propositions) plus, optionally, a small finite
*mode* that steps change (OfficeLong's letters and coffee cups). Subclasses
only build their layout and, where they need one, override the mode hooks;
everything else (the deterministic next-state table, the tabular model, the
labels, ``reset``/``step``, text and picture rendering) lives here once.

Coordinates: ``x`` grows to the right, ``y`` grows upwards, ``(0, 0)`` is the
bottom-left cell. Actions: 0 up (``y+1``), 1 right (``x+1``), 2 down
(``y-1``), 3 left (``x-1``). Moving into a wall, a solid cell or off the grid
leaves the agent where it is.

Observation index: the free cells are numbered in row-major order from the
bottom row (sorted by ``(y, x)``), and the observation is
``mode * n_free_cells + cell_number``. Where every cell is free and there is
one mode (the office), that is simply ``y * width + x``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from smc.envs.model import START_OPTION, Successors, TabularModel, reachable_labels
from smc.errors import InputError

__all__ = [
    "Cell",
    "ACTIONS",
    "MOVES",
    "GridLayout",
    "GridEnv",
    "layout_text",
]

Cell = tuple[int, int]

#: Action names by index; the index is the Gymnasium action.
ACTIONS: tuple[str, ...] = ("up", "right", "down", "left")

#: ``(dx, dy)`` of each action.
MOVES: tuple[Cell, ...] = ((0, 1), (1, 0), (0, -1), (-1, 0))

Start = str | Cell


@dataclass(frozen=True)
class GridLayout:
    """The static part of a gridworld: geometry and where the objects are.

    Attributes:
        width: number of columns (``x`` in ``0..width-1``).
        height: number of rows (``y`` in ``0..height-1``).
        propositions: the layout's propositions, in their documented order.
        objects: the propositions true in each cell that has any.
        symbols: one character per proposition, for text rendering.
        walls: pairs of adjacent cells with a thin wall between them.
        blocked: solid cells the agent can never enter.
        classic_start: the start cell used by the literature, if there is one.
    """

    width: int
    height: int
    propositions: tuple[str, ...]
    objects: Mapping[Cell, frozenset[str]]
    symbols: Mapping[str, str]
    walls: frozenset[frozenset[Cell]] = frozenset()
    blocked: frozenset[Cell] = frozenset()
    classic_start: Cell | None = None
    free_cells: tuple[Cell, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        for cell, labels in self.objects.items():
            if not self.inside(cell) or cell in self.blocked:
                raise InputError(f"object at {cell} is not on a free cell of the grid")
            unknown = labels - set(self.propositions)
            if unknown:
                raise InputError(f"object at {cell} has unknown proposition {sorted(unknown)[0]!r}")
        for proposition in self.propositions:
            if len(self.symbols.get(proposition, "")) != 1:
                raise InputError(f"proposition {proposition!r} needs a one-character symbol")
        for wall in self.walls:
            first, second = sorted(wall)
            if abs(first[0] - second[0]) + abs(first[1] - second[1]) != 1:
                raise InputError(f"wall between {first} and {second}: cells are not adjacent")
        cells = tuple((x, y) for y in range(self.height) for x in range(self.width) if (x, y) not in self.blocked)
        object.__setattr__(self, "free_cells", cells)

    def inside(self, cell: Cell) -> bool:
        """Whether ``cell`` lies on the grid."""
        return 0 <= cell[0] < self.width and 0 <= cell[1] < self.height

    def wall_between(self, first: Cell, second: Cell) -> bool:
        """Whether a thin wall separates two adjacent cells."""
        return frozenset((first, second)) in self.walls

    def move(self, cell: Cell, action: int) -> Cell:
        """The cell reached by ``action`` from ``cell`` (the same cell if blocked)."""
        dx, dy = MOVES[action]
        target = (cell[0] + dx, cell[1] + dy)
        if not self.inside(target) or target in self.blocked or self.wall_between(cell, target):
            return cell
        return target

    def labels(self, cell: Cell) -> frozenset[str]:
        """The propositions true in ``cell``."""
        return self.objects.get(cell, frozenset())

    def legend(self) -> str:
        """One line naming each symbol, e.g. ``a=a e=mail @=agent``."""
        entries = [f"{self.symbols[p]}={p}" for p in self.propositions]
        return " ".join([*entries, "@=agent"])


def layout_text(layout: GridLayout, agent: Cell | None = None) -> str:
    """The layout as a text grid: ``|`` and ``---`` walls, symbols, ``@`` agent.

    Each cell is three characters wide and one line high; wall lines sit
    between rows, so the office prints much like the figure in OFFICE.md.
    Solid cells are drawn with ``#``.
    """
    width, height = layout.width, layout.height
    canvas = [[" "] * (4 * width + 1) for _ in range(2 * height + 1)]

    def row_of(y: int) -> int:
        return 2 * (height - 1 - y) + 1

    for x in range(width):
        for y in range(height):
            row, col = row_of(y), 4 * x + 2
            if (x, y) in layout.blocked:
                # Fill the cell and the gaps towards solid neighbours so solid
                # regions read as one block.
                canvas[row][col - 1 : col + 2] = "###"
                if (x + 1, y) in layout.blocked:
                    canvas[row][col + 2] = "#"
                if (x, y - 1) in layout.blocked:
                    canvas[row + 1][col - 1 : col + 2] = "###"
                continue
            labels = layout.labels((x, y))
            symbol = layout.symbols[min(labels, key=layout.propositions.index)] if labels else "."
            canvas[row][col] = "@" if (x, y) == agent else symbol
            if x == 0 or layout.wall_between((x - 1, y), (x, y)):
                canvas[row][col - 2] = "|"
            if x == width - 1 or layout.wall_between((x, y), (x + 1, y)):
                canvas[row][col + 2] = "|"
            if y == height - 1 or layout.wall_between((x, y), (x, y + 1)):
                canvas[row - 1][col - 1 : col + 2] = "---"
            if y == 0 or layout.wall_between((x, y), (x, y - 1)):
                canvas[row + 1][col - 1 : col + 2] = "---"
    for row in range(0, 2 * height + 1, 2):
        for col in range(0, 4 * width + 1, 4):
            left = canvas[row][col - 1] if col > 0 else " "
            right = canvas[row][col + 1] if col < 4 * width else " "
            up = canvas[row - 1][col] if row > 0 else " "
            down = canvas[row + 1][col] if row < 2 * height else " "
            if left == right == "#" or up == down == "#":
                canvas[row][col] = "#"
            elif "-" in (left, right) or "|" in (up, down):
                canvas[row][col] = "+"
    return "\n".join("".join(line).rstrip() for line in canvas) + "\n"


class GridEnv(gymnasium.Env[int, int]):
    """A deterministic gridworld that reports labels and exposes its model.

    Subclasses pass a :class:`GridLayout` and may override the mode hooks
    (:meth:`_mode_count`, :meth:`_enter`, :meth:`_mode_labels`,
    :meth:`_mode_info`) to add a small finite memory, or :meth:`_move` to
    change the dynamics of particular cells. The whole next-state table is
    computed once in ``__init__``; ``step`` is a table look-up and
    :meth:`model` reads the same table, so the two can never disagree.

    Args:
        layout: the grid.
        start: ``"uniform"`` (every free cell that carries no proposition,
            so an episode never starts on an object), ``"classic"`` (the
            layout's classic start cell) or an explicit ``(x, y)`` cell.
        render_mode: ``None``, ``"ansi"`` or ``"rgb_array"``.
    """

    metadata: dict[str, Any] = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}

    #: Propositions the env suggests treating as constraints (THEORY.md section 6).
    suggested_constraints: tuple[str, ...] = ()

    #: Propositions that depend on the mode rather than the cell.
    mode_propositions: tuple[str, ...] = ()

    def __init__(self, layout: GridLayout, *, start: Start = "uniform", render_mode: str | None = None) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            modes = ", ".join(self.metadata["render_modes"])
            raise InputError(f"unknown render_mode {render_mode!r}; expected one of: {modes}")
        self.layout = layout
        self.render_mode = render_mode
        self.propositions: tuple[str, ...] = layout.propositions + self.mode_propositions
        self._cell_number = {cell: n for n, cell in enumerate(layout.free_cells)}
        n_cells, n_modes = len(layout.free_cells), self._mode_count()
        # Observations are plain ints (they go into JSON episode logs); Discrete
        # accepts them although its type parameter says numpy integer.
        self.observation_space = spaces.Discrete(n_cells * n_modes)  # type: ignore[assignment]
        self.action_space = spaces.Discrete(len(ACTIONS))  # type: ignore[assignment]
        next_state = np.empty((n_cells * n_modes, len(ACTIONS)), dtype=np.int64)
        labels: list[frozenset[str]] = []
        for mode in range(n_modes):
            mode_labels = self._mode_labels(mode)
            for cell in layout.free_cells:
                state = self.state_of(cell, mode)
                labels.append(layout.labels(cell) | mode_labels)
                for action in range(len(ACTIONS)):
                    target = self._move(cell, action)
                    next_state[state, action] = self.state_of(target, self._enter(mode, target))
        next_state.setflags(write=False)
        self._next_state = next_state
        self._labels = tuple(labels)
        self._start_states = self._start_states_for(start)
        self._state = self._start_states[0]
        self._model: TabularModel | None = None

    # -- hooks for subclasses -------------------------------------------------

    def _mode_count(self) -> int:
        """How many modes there are (1: a plain gridworld)."""
        return 1

    def _enter(self, mode: int, cell: Cell) -> int:
        """The mode after entering ``cell`` in ``mode`` (picking things up, delivering)."""
        return mode

    def _mode_labels(self, mode: int) -> frozenset[str]:
        """Propositions true in every cell while in ``mode``."""
        return frozenset()

    def _mode_info(self, mode: int) -> dict[str, Any]:
        """Extra ``info`` entries describing ``mode`` (also shown under the text render)."""
        return {}

    def _move(self, cell: Cell, action: int) -> Cell:
        """Where ``action`` takes the agent from ``cell``."""
        return self.layout.move(cell, action)

    # -- states ---------------------------------------------------------------

    def state_of(self, cell: Cell, mode: int = 0) -> int:
        """The observation (model state index) of ``cell`` in ``mode``."""
        return mode * len(self._cell_number) + self._cell_number[cell]

    def cell_of(self, state: int) -> Cell:
        """The ``(x, y)`` cell of an observation."""
        return self.layout.free_cells[state % len(self._cell_number)]

    def mode_of(self, state: int) -> int:
        """The mode of an observation."""
        return state // len(self._cell_number)

    @property
    def agent_cell(self) -> Cell:
        """The agent's current ``(x, y)`` cell."""
        return self.cell_of(self._state)

    def _start_states_for(self, start: Start) -> tuple[int, ...]:
        if start == "uniform":
            cells = [c for c in self.layout.free_cells if not self.layout.labels(c)]
        elif start == "classic":
            if self.layout.classic_start is None:
                raise InputError(f"{type(self).__name__} has no classic start cell; use 'uniform' or an (x, y) cell")
            cells = [self.layout.classic_start]
        elif isinstance(start, (tuple, list)) and len(start) == 2:
            cell = (int(start[0]), int(start[1]))
            if cell not in self._cell_number:
                raise InputError(f"start cell {cell} is not a free cell of {type(self).__name__}")
            cells = [cell]
        else:
            raise InputError(f"start must be 'uniform', 'classic' or an (x, y) cell, got {start!r}")
        return tuple(self.state_of(cell) for cell in cells)

    # -- Gymnasium API --------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[int, dict[str, Any]]:
        """Start an episode in a start cell, with every counter back at its initial value.

        ``info["labels"]`` holds the start state's labels; reward machines do
        not read them (THEORY.md section 1). ``options={"start_state": s}``
        starts in state ``s`` instead of a random start cell.
        """
        super().reset(seed=seed)
        self._state = self._start_states[int(self.np_random.integers(len(self._start_states)))]
        if options and START_OPTION in options:  # start exactly here (evaluations "from every start")
            wanted = options[START_OPTION]
            if isinstance(wanted, bool) or not isinstance(wanted, (int, np.integer)) or not 0 <= wanted < self.observation_space.n:
                raise InputError(f"reset option {START_OPTION!r} must be a state in 0..{self.observation_space.n - 1}, got {wanted!r}")
            self._state = int(wanted)
        return self._state, self._info()

    def step(self, action: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
        """Move; the reward is always 0 and episodes never terminate (tasks come from reward machines)."""
        if not self.action_space.contains(action):
            raise InputError(f"action {action!r} is not one of 0..3 ({', '.join(ACTIONS)})")
        self._state = int(self._next_state[self._state, int(action)])
        return self._state, 0.0, False, False, self._info()

    def _info(self) -> dict[str, Any]:
        return {
            "labels": self._labels[self._state],
            "cell": self.agent_cell,
            **self._mode_info(self.mode_of(self._state)),
        }

    def render(self) -> str | np.ndarray | None:  # type: ignore[override]
        """The text grid (``"ansi"``) or an RGB picture (``"rgb_array"``)."""
        if self.render_mode == "ansi":
            lines = [layout_text(self.layout, self.agent_cell), self.layout.legend() + "\n"]
            status = self._mode_info(self.mode_of(self._state))
            if status:
                lines.append(" ".join(f"{key}={value}" for key, value in status.items()) + "\n")
            return "".join(lines)
        if self.render_mode == "rgb_array":
            from smc.viz.grid import render_grid  # the picture code imports this module

            return np.asarray(render_grid(self).convert("RGB"))
        return None

    # -- what solvers read ----------------------------------------------------

    def model(self) -> TabularModel:
        """The full tabular model (built on first use, then cached)."""
        if self._model is None:
            self._model = TabularModel.deterministic(
                self._next_state,
                labels=self._labels,
                start_states=self._start_states,
                propositions=self.propositions,
            )
        return self._model

    def possible_labels(self) -> frozenset[frozenset[str]]:
        """Every label set a step can enter, from the configured start states."""
        successors = Successors(
            states=self._next_state[:, :, None], probabilities=np.ones((*self._next_state.shape, 1))
        )
        return reachable_labels(successors, self._start_states, self._labels)
