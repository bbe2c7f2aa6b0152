"""Gridworld layouts: cells, thin walls, solid cells and the objects carrying propositions.

Coordinates: ``x`` grows to the right, ``y`` grows upwards, ``(0, 0)`` is the
bottom-left cell. Actions: 0 up (``y+1``), 1 right (``x+1``), 2 down
(``y-1``), 3 left (``x-1``). Moving into a wall, a solid cell or off the grid
leaves the agent where it is. A layout is static and immutable; the env that
moves an agent over it is :class:`smc.envs.grid.GridEnv`, and its picture is
drawn by :mod:`smc.envs.grid_picture`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from smc.canvas import Icon
from smc.errors import InputError

__all__ = [
    "ACTIONS",
    "MOVES",
    "Cell",
    "GridLayout",
    "Start",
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
        icons: how pictures draw each proposition (others get a generic disc).
    """

    width: int
    height: int
    propositions: tuple[str, ...]
    objects: Mapping[Cell, frozenset[str]]
    symbols: Mapping[str, str]
    walls: frozenset[frozenset[Cell]] = frozenset()
    blocked: frozenset[Cell] = frozenset()
    classic_start: Cell | None = None
    icons: Mapping[str, Icon] = field(default_factory=dict, compare=False)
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
    between rows, so the office prints much like the figure in docs/OFFICE.md.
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
