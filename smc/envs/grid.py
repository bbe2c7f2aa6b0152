"""Gridworlds: one base class carries walls, movement, labels, models and rendering.

A gridworld is a :class:`GridLayout` (cells, thin walls between cells, solid
wall cells, objects carrying propositions) plus, optionally, a small finite
*mode* that steps change (OfficeLong's letters and coffee cups). Subclasses
only build their layout and, where they need one, override the mode hooks;
everything else (the deterministic next-state table, the tabular model, the
labels, ``reset``/``step``, text and picture rendering) lives here once.
Coordinates and actions are those of :mod:`smc.envs.layout`.

Observation index: the free cells are numbered in row-major order from the
bottom row (sorted by ``(y, x)``), and the observation is
``mode * n_free_cells + cell_number``. Where every cell is free and there is
one mode (the office), that is simply ``y * width + x``.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from smc.envs.layout import ACTIONS, Cell, GridLayout, Start, layout_text
from smc.envs.model import START_OPTION, Successors, TabularModel, reachable_labels
from smc.errors import InputError

__all__ = ["GridEnv"]


class GridEnv(gymnasium.Env[int, int]):
    """A deterministic gridworld that reports labels and exposes its model.

    Subclasses pass a :class:`GridLayout` and may override the mode hooks
    (:meth:`_mode_count`, :meth:`_enter`, :meth:`_mode_labels`,
    :meth:`_mode_info`) to add a small finite memory, :meth:`_move` to
    change the dynamics of particular cells, or :meth:`_ends_episode` to
    make entering a cell end the episode. The whole next-state table is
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

    #: Propositions the env suggests treating as constraints (docs/THEORY.md section 6).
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
        terminal = np.array([self._ends_episode(self.cell_of(s)) for s in range(n_cells * n_modes)], dtype=bool)
        terminal.setflags(write=False)
        self._terminal = terminal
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

    def _ends_episode(self, cell: Cell) -> bool:
        """Whether entering ``cell`` ends the episode (``terminated``); no cell does by default."""
        return False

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
        not read them (docs/THEORY.md section 1). ``options={"start_state": s}``
        starts in state ``s`` instead of a random start cell.
        """
        super().reset(seed=seed)
        self._state = self._start_states[int(self.np_random.integers(len(self._start_states)))]
        if options and START_OPTION in options:  # start exactly here (evaluations "from every start")
            wanted = options[START_OPTION]
            n_states = len(self._labels)
            if isinstance(wanted, bool) or not isinstance(wanted, (int, np.integer)) or not 0 <= wanted < n_states:
                raise InputError(f"reset option {START_OPTION!r} must be a state in 0..{n_states - 1}, got {wanted!r}")
            self._state = int(wanted)
        return self._state, self._info()

    def step(self, action: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
        """Move; the reward is always 0 (tasks come from reward machines).

        ``terminated`` is true on entering a cell that ends the episode (see
        :meth:`_ends_episode`); in the plain gridworlds, never.
        """
        if not self.action_space.contains(action):
            raise InputError(f"action {action!r} is not one of 0..3 ({', '.join(ACTIONS)})")
        self._state = int(self._next_state[self._state, int(action)])
        return self._state, 0.0, bool(self._terminal[self._state]), False, self._info()

    def _info(self) -> dict[str, Any]:
        return {
            "labels": self._labels[self._state],
            "cell": self.agent_cell,
            **self._mode_info(self.mode_of(self._state)),
        }

    def render(self) -> str | np.ndarray | None:
        """The text grid (``"ansi"``) or an RGB picture (``"rgb_array"``)."""
        if self.render_mode == "ansi":
            lines = [layout_text(self.layout, self.agent_cell), self.layout.legend() + "\n"]
            status = self._mode_info(self.mode_of(self._state))
            if status:
                lines.append(" ".join(f"{key}={value}" for key, value in status.items()) + "\n")
            return "".join(lines)
        if self.render_mode == "rgb_array":
            from smc.envs.grid_picture import draw_layout

            return np.asarray(draw_layout(self.layout, agent=self.agent_cell).to_image())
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
                terminal=self._terminal,
            )
        return self._model

    def possible_labels(self) -> frozenset[frozenset[str]]:
        """Every label set a step can enter, from the configured start states."""
        successors = Successors(
            states=self._next_state[:, :, None], probabilities=np.ones((*self._next_state.shape, 1))
        )
        return reachable_labels(successors, self._start_states, self._labels)
