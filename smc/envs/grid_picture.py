"""Pictures of gridworlds: walls, rooms, objects and the agent, on the canvas of :mod:`smc.canvas`.

Every object cell gets its proposition's icon from the layout
(:attr:`~smc.envs.layout.GridLayout.icons`; the office's are in
:mod:`smc.envs.office_icons`) or, without one, a coloured disc with its
initials, and its proposition's name in small type. :func:`draw_grid` finds
the layout of an env through wrappers: smc's gridworlds and Gymnasium's
FrozenLake (whose map becomes a layout).

Example:
    >>> from smc.canvas import save_picture
    >>> from smc.envs import make_env
    >>> env = make_env("office", start="classic")
    >>> _ = env.reset(seed=0)
    >>> save_picture(draw_grid(env), "office.svg")  # or office.png
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from gymnasium.envs.toy_text.frozen_lake import FrozenLakeEnv

from smc.canvas import Box, Drawing, Ellipse, Point, Polygon, Rect, Shape, Text
from smc.envs.frozenlake import FROZENLAKE_MOVES, frozenlake_layout
from smc.envs.layout import MOVES, Cell, GridLayout
from smc.errors import InputError

__all__ = ["GridGeometry", "draw_grid", "draw_layout", "grid_geometry", "layout_of"]

FLOOR = "#fbfaf6"
GRID_LINE = "#dedbd2"
WALL = "#1f1f1f"
SOLID = "#3b3b3b"
LABEL = "#555555"
AGENT = "#d62728"
#: The numbered marks of a plan's targets.
MARK = "#1f5fa8"
GENERIC_COLORS = ("#e0a100", "#2f8fbf", "#8e5cc2", "#3aa37a", "#d05a5a", "#6b7a8f")


def _generic(box: Box, name: str, color: str) -> list[Shape]:
    """A disc with the proposition's initials, for propositions without an icon."""
    x0, y0, x1, y1 = box
    side = min(x1 - x0, y1 - y0)
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    initials = "".join(part[0] for part in name.split("_") if part).upper()[:3]
    return [
        Ellipse(
            (cx - side / 2, cy - side / 2, cx + side / 2, cy + side / 2),
            fill=color,
            outline="#444444",
            width=max(1, side / 30),
        ),
        Text((cx, cy), initials, "#ffffff", side * (0.5 if len(initials) < 3 else 0.36)),
    ]


def _icon(layout: GridLayout, proposition: str, box: Box) -> Sequence[Shape]:
    icon = layout.icons.get(proposition)
    if icon is not None:
        return icon.draw(box)
    index = layout.propositions.index(proposition)
    return _generic(box, proposition, GENERIC_COLORS[index % len(GENERIC_COLORS)])


def layout_of(target: Any) -> tuple[GridLayout, Cell | None]:
    """The layout of an env (wrapped or not) and its agent's cell, or a bare layout.

    Raises:
        InputError: the env is not a gridworld (it has no layout and no map).
    """
    if isinstance(target, GridLayout):
        return target, None
    unwrapped = getattr(target, "unwrapped", target)
    layout = getattr(unwrapped, "layout", None)
    if isinstance(layout, GridLayout):
        return layout, getattr(unwrapped, "agent_cell", None)
    if isinstance(unwrapped, FrozenLakeEnv):
        return frozenlake_layout(unwrapped.desc), None
    raise InputError(f"cannot draw {type(unwrapped).__name__}: it is not a gridworld (no layout)")


def draw_grid(
    target: Any,
    *,
    cell_size: int = 64,
    agent: Cell | None = None,
    show_agent: bool = True,
    path: Sequence[Cell] = (),
    marks: Sequence[Cell] = (),
) -> Drawing:
    """Draw a gridworld env (its current agent cell included) or a :class:`GridLayout`.

    Args:
        target: an smc grid env or FrozenLake, wrapped or not, or a layout.
        cell_size: pixels per cell (at least 24).
        agent: draw the agent here instead of where the env has it.
        show_agent: draw the agent at all.
        path: cells of a trajectory, drawn as a line under the agent.
        marks: cells to number 1, 2, ... in a corner (a plan's targets, in order).
    """
    layout, env_agent = layout_of(target)
    return draw_layout(
        layout, cell_size=cell_size, agent=agent if agent is not None else env_agent, show_agent=show_agent,
        path=path, marks=marks,
    )


def draw_layout(
    layout: GridLayout,
    *,
    cell_size: int = 64,
    agent: Cell | None = None,
    show_agent: bool = True,
    path: Sequence[Cell] = (),
    marks: Sequence[Cell] = (),
) -> Drawing:
    """Draw ``layout`` with the agent at ``agent`` (if given and shown), a path under it and numbered marks."""
    if cell_size < 24:
        raise InputError(f"cell_size must be at least 24 pixels, got {cell_size}")
    margin = cell_size // 4
    wall = max(3, cell_size // 12)
    width, height = layout.width * cell_size + 2 * margin, layout.height * cell_size + 2 * margin

    def corner(x: float, y: float) -> Point:
        """The pixel position of the bottom-left corner of cell ``(x, y)``."""
        return margin + x * cell_size, margin + (layout.height - y) * cell_size

    shapes: list[Shape] = []
    left, top = corner(0, layout.height)
    right, bottom = corner(layout.width, 0)
    shapes.append(Rect((left, top, right, bottom), fill=FLOOR))
    for x in range(1, layout.width):
        shapes.append(
            Polygon((corner(x, layout.height), corner(x, 0)), fill=None, outline=GRID_LINE, width=1, closed=False)
        )
    for y in range(1, layout.height):
        shapes.append(
            Polygon((corner(0, y), corner(layout.width, y)), fill=None, outline=GRID_LINE, width=1, closed=False)
        )
    for cell in layout.blocked:
        x0, y0 = corner(cell[0], cell[1] + 1)
        shapes.append(Rect((x0, y0, x0 + cell_size, y0 + cell_size), fill=SOLID))
    for pair in layout.walls:
        (ax, ay), (bx, by) = sorted(pair)
        if ay == by:  # side by side: a vertical wall at x = bx
            (sx, sy), (ex, ey) = corner(bx, ay + 1), corner(bx, ay)
        else:  # one above the other: a horizontal wall at the top of a
            (sx, sy), (ex, ey) = corner(ax, by), corner(ax + 1, by)
        half = wall / 2
        shapes.append(Rect((min(sx, ex) - half, min(sy, ey) - half, max(sx, ex) + half, max(sy, ey) + half), fill=WALL))
    shapes.append(Rect((left, top, right, bottom), fill=None, outline=WALL, width=wall))

    name_size = max(8, cell_size * 0.17)
    for cell, labels in sorted(layout.objects.items()):
        x0, y0 = corner(cell[0], cell[1] + 1)
        pad = cell_size * 0.12
        icon_box = (x0 + pad, y0 + pad * 0.8, x0 + cell_size - pad, y0 + cell_size * 0.74)
        for proposition in sorted(labels, key=layout.propositions.index):
            shapes.extend(_icon(layout, proposition, icon_box))
        if all(layout.icons[p].caption for p in labels if p in layout.icons):
            caption = "/".join(sorted(labels, key=layout.propositions.index))
            shapes.append(Text((x0 + cell_size / 2, y0 + cell_size * 0.87), caption, LABEL, name_size))

    def centre(cell: Cell) -> Point:
        x0, y0 = corner(cell[0], cell[1] + 1)
        return x0 + cell_size / 2, y0 + cell_size / 2

    if len(path) > 1:
        shapes.append(
            Polygon(
                tuple(centre(c) for c in path), fill=None, outline="#e8836f", width=max(2, cell_size / 14), closed=False
            )
        )
    badge = cell_size * 0.17
    for number, cell in enumerate(marks, start=1):
        x0, y0 = corner(cell[0], cell[1] + 1)
        cx, cy = x0 + cell_size - badge * 1.1, y0 + badge * 1.1
        shapes.append(Ellipse((cx - badge, cy - badge, cx + badge, cy + badge), fill=MARK, outline="#ffffff", width=1))
        shapes.append(Text((cx, cy), str(number), "#ffffff", badge * 1.2))
    if show_agent and agent is not None:
        cx, cy = centre(agent)
        r = cell_size * 0.2
        shapes.append(
            Ellipse((cx - r, cy - r, cx + r, cy + r), fill=AGENT, outline="#ffffff", width=max(2, cell_size / 24))
        )
    return Drawing(width=int(width), height=int(height), background="#ffffff", shapes=tuple(shapes))


@dataclass(frozen=True)
class GridGeometry:
    """Where each env state is drawn and which way each action points.

    Attributes:
        layout: the grid layout (walls and objects) to draw under values.
        cells: for each state index, its ``(x, y)`` cell, or None when the
            state is not shown (another mode).
        moves: ``(dx, dy)`` per env action (``y`` grows upwards).
    """

    layout: GridLayout
    cells: tuple[Cell | None, ...]
    moves: tuple[Cell, ...]


def grid_geometry(env: Any, mode: int = 0) -> GridGeometry:
    """The :class:`GridGeometry` of an smc gridworld (one mode at a time) or a FrozenLake env.

    Raises:
        InputError: the env is not a grid that can be drawn, or has no such mode.
    """
    unwrapped = env.unwrapped
    layout, _ = layout_of(env)
    if hasattr(unwrapped, "cell_of"):
        n = int(unwrapped.observation_space.n)
        cells = tuple(unwrapped.cell_of(s) if unwrapped.mode_of(s) == mode else None for s in range(n))
        if not any(cells):
            raise InputError(f"the env has no mode {mode}")
        return GridGeometry(layout, cells, MOVES)
    width, height = layout.width, layout.height  # FrozenLake: row-major from the top row
    cells = tuple((s % width, height - 1 - s // width) for s in range(width * height))
    return GridGeometry(layout, cells, FROZENLAKE_MOVES)
