"""Pictures of Moving Targets: the board, an episode's path, and the value maps of a network bundle.

The board is drawn from above (not egocentric): walls grey, objects in their
colours (squares as squares, circles as discs), the agent as a white square
with a dark outline. A network bundle's value maps fix one arrangement of
the objects and put the agent on every free cell in turn: each panel shows
one primitive ``p``'s value ``max_g max_a Q_p`` there (the networks
evaluated for all cells in one batch), so what the networks learned about
distances to each kind of object can be seen.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from smc.canvas import Drawing, Ellipse, Polygon, Rect, Shape, Text
from smc.envs.moving_targets import _RGB, _WALL, FREE_CELLS, OBJECTS, MovingTargetsEnv
from smc.logic.boolexpr import var
from smc.skills.compose import compose

__all__ = ["board_drawing", "network_value_maps"]

_CELL = 28
_PALETTE = ("#ffffcc", "#ffeda0", "#fed976", "#feb24c", "#fd8d3c", "#fc4e2a", "#e31a1c", "#b10026")


def _hex(rgb: tuple[int, int, int]) -> str:
    return "#{:02x}{:02x}{:02x}".format(*rgb)


def _board_shapes(env: MovingTargetsEnv, left: float, top: float, shade: dict[tuple[int, int], str] | None = None,
                  agent: bool = True) -> list[Shape]:
    shapes: list[Shape] = []
    size = len(_WALL)
    for r in range(size):
        for c in range(size):
            box = (left + c * _CELL, top + r * _CELL, left + (c + 1) * _CELL, top + (r + 1) * _CELL)
            if _WALL[r, c]:
                shapes.append(Rect(box, _hex(_RGB["wall"])))
            elif shade is not None and (r, c) in shade:
                shapes.append(Rect(box, shade[(r, c)], outline="#d0d0d0", width=1))
            else:
                shapes.append(Rect(box, "#111111" if shade is None else "#e9e7e1"))
    for (r, c), (colour, shape) in zip(env.objects, OBJECTS):
        inset = _CELL * 0.18
        box = (left + c * _CELL + inset, top + r * _CELL + inset, left + (c + 1) * _CELL - inset, top + (r + 1) * _CELL - inset)
        fill = _hex(_RGB[colour])
        shapes.append(Rect(box, fill, outline="#222222", width=1) if shape == "square" else Ellipse(box, fill, outline="#222222", width=1))
    if agent:
        r, c = env.agent
        inset = _CELL * 0.3
        shapes.append(Rect((left + c * _CELL + inset, top + r * _CELL + inset, left + (c + 1) * _CELL - inset,
                            top + (r + 1) * _CELL - inset), "#ffffff", outline="#000000", width=2))
    return shapes


def board_drawing(env: MovingTargetsEnv, path: Sequence[tuple[int, int]] = ()) -> Drawing:
    """The board from above; ``path`` (``info["cell"]`` values, ``y`` up) is drawn as a line."""
    side = len(_WALL) * _CELL
    shapes = _board_shapes(env, 0, 0)
    if len(path) > 1:
        points = tuple(((x + 0.5) * _CELL, (len(_WALL) - 1 - y + 0.5) * _CELL) for x, y in path)
        shapes.append(Polygon(points, None, outline="#ff3b30", width=3, closed=False))
    return Drawing(side, side, "#ffffff", tuple(shapes))


def network_value_maps(primitives: Any, env: MovingTargetsEnv, *, seed: int = 0) -> Drawing:
    """One panel per proposition: ``max_g max_a Q_p`` with the agent on each free cell, objects as at ``reset(seed)``."""
    env.reset(seed=seed)
    objects = env.objects
    cells = [cell for cell in FREE_CELLS if cell not in objects]
    observations = []
    for cell in cells:
        env.set_state(cell, objects)
        observations.append(env._observe())
    q_max, q_min = primitives.batch_values(np.stack(observations), np.zeros(len(cells), dtype=np.int64))
    side = len(_WALL) * _CELL
    gap, title = 16, 22
    names = primitives.propositions
    shapes: list[Shape] = []
    for panel, name in enumerate(names):
        values = compose(var(name), q_max, q_min, primitives.goals).max(axis=(1, 2))  # (cells,)
        low, high = float(values.min()), float(values.max())
        span = high - low if high > low else 1.0
        shade = {cell: _PALETTE[min(len(_PALETTE) - 1, int((v - low) / span * len(_PALETTE)))] for cell, v in zip(cells, values)}
        left = panel * (side + gap)
        shapes.append(Text((left + side / 2, title / 2), f"{name}  ({low:.2f} to {high:.2f})", "#000000", 13))
        shapes += _board_shapes(env, left, title, shade, agent=False)
    return Drawing(len(names) * (side + gap) - gap, side + title, "#ffffff", tuple(shapes))
