"""Value maps of skill primitives: the skill-machines paper's primitive pictures.

One panel per primitive ``p`` (a proposition, or a constraint primitive
``@c``): each cell is coloured by the primitive's value ``max_g max_a
Q_p(s, c, g, a)`` (terminate included, so the cells where ``p`` holds are the
brightest), and carries the greedy env action as an arrow (terminate
disabled, ties to the lowest action, as a skill machine acts) or a dot where
terminating is best. The panels are drawn over the env's own picture
(:mod:`smc.envs.grid_picture`), so walls and objects stay visible.

Works for every env :func:`smc.envs.grid_picture.grid_geometry` can place:
smc gridworlds (one mode at a time) and Gymnasium's FrozenLake.

Example:
    >>> from smc.envs import make_env
    >>> from smc.skills import default_bundle, load_bundle
    >>> env = make_env("office")
    >>> image = value_map_picture(load_bundle(default_bundle("office"), env), env)
    >>> image.save("office-values.png")
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np
from PIL import Image

from smc.canvas import Drawing, Ellipse, Polygon, Rect, Shape, Text
from smc.envs.grid_picture import draw_layout, grid_geometry
from smc.errors import InputError
from smc.logic.boolexpr import BoolExpr, constraint, to_string, var
from smc.logic.parser import parse_label
from smc.skills.compose import compose_fast
from smc.skills.protocol import TabularSkillPrimitives

__all__ = ["value_map_drawing", "value_map_picture"]

# A light-to-dark sequential palette (ColorBrewer YlOrRd), so icons and walls
# drawn on top stay readable at both ends.
_PALETTE = ("#ffffcc", "#ffeda0", "#fed976", "#feb24c", "#fd8d3c", "#fc4e2a", "#e31a1c", "#b10026")
_ARROW = "#1f1f1f"
_UNREACHED = "#e9e7e1"


def _colour(value: float) -> str:
    """The palette colour of a value in [0, 1] (linear between palette stops)."""
    t = min(max(value, 0.0), 1.0) * (len(_PALETTE) - 1)
    low = int(np.floor(t))
    high = min(low + 1, len(_PALETTE) - 1)
    frac = t - low
    a = [int(_PALETTE[low][i : i + 2], 16) for i in (1, 3, 5)]
    b = [int(_PALETTE[high][i : i + 2], 16) for i in (1, 3, 5)]
    return "#" + "".join(f"{round(x + (y - x) * frac):02x}" for x, y in zip(a, b))


def _shift(shape: Shape, dx: float, dy: float) -> Shape:
    if isinstance(shape, (Rect, Ellipse)):
        x0, y0, x1, y1 = shape.box
        return dataclasses.replace(shape, box=(x0 + dx, y0 + dy, x1 + dx, y1 + dy))
    if isinstance(shape, Polygon):
        return dataclasses.replace(shape, points=tuple((x + dx, y + dy) for x, y in shape.points))
    return dataclasses.replace(shape, at=(shape.at[0] + dx, shape.at[1] + dy))


def _arrow(cx: float, cy: float, dx: int, dy: int, size: float) -> Polygon:
    """A filled arrow centred on (cx, cy) pointing along (dx, dy) in grid coordinates."""
    ux, uy = dx, -dy  # screen y grows downwards
    px, py = -uy, ux
    tail, head, half, barb = size * 0.24, size * 0.27, size * 0.045, size * 0.13
    neck = head - barb * 1.1
    points = (
        (cx - ux * tail + px * half, cy - uy * tail + py * half),
        (cx + ux * neck + px * half, cy + uy * neck + py * half),
        (cx + ux * neck + px * barb, cy + uy * neck + py * barb),
        (cx + ux * head, cy + uy * head),
        (cx + ux * neck - px * barb, cy + uy * neck - py * barb),
        (cx + ux * neck - px * half, cy + uy * neck - py * half),
        (cx - ux * tail - px * half, cy - uy * tail - py * half),
    )
    return Polygon(points, fill=_ARROW, outline=None, width=0)


def value_map_drawing(
    primitives: TabularSkillPrimitives,
    env: gymnasium.Env,
    *,
    skills: Sequence[BoolExpr | str] | None = None,
    violated: int = 0,
    mode: int = 0,
    cell_size: int = 40,
    columns: int = 4,
):
    """The value maps as a :class:`~smc.canvas.Drawing` (PNG or SVG via ``save_picture``).

    Args:
        primitives: the bundle's values.
        env: the env they belong to (for the layout).
        skills: which primitives (or any skill expressions) to draw; default
            every proposition, then every constraint primitive ``@c``.
        violated: the violated-constraint index ``c`` to show (0: none yet).
        mode: for envs with modes (OfficeLong), which mode's cells to show.
        cell_size: pixels per cell.
        columns: panels per row.
    """
    if not 0 <= violated < primitives.n_violated:
        raise InputError(f"violated index must be in 0..{primitives.n_violated - 1}, got {violated}")
    if columns < 1:
        raise InputError(f"columns must be positive, got {columns}")
    geometry = grid_geometry(env, mode)
    if len(geometry.cells) != primitives.n_states or len(geometry.moves) != primitives.n_actions:
        raise InputError(
            f"the bundle has {primitives.n_states} states and {primitives.n_actions} actions; "
            f"the env {len(geometry.cells)} and {len(geometry.moves)}"
        )
    if skills is None:
        expressions = [var(p) for p in primitives.propositions] + [constraint(c) for c in primitives.constraints]
    else:
        expressions = [parse_label(s) if isinstance(s, str) else s for s in skills]
    if not expressions:
        raise InputError("nothing to draw: no skills given")

    base = draw_layout(geometry.layout, cell_size=cell_size, show_agent=False)
    margin = cell_size // 4
    height_of_grid = geometry.layout.height
    title_height = int(cell_size * 0.7)
    panel_w, panel_h = base.width, base.height + title_height
    rows = -(-len(expressions) // columns)
    legend_h = int(cell_size * 0.9)
    n_cols = min(columns, len(expressions))
    width, height = n_cols * panel_w, rows * panel_h + legend_h

    shapes: list[Shape] = []
    for index, expression in enumerate(expressions):
        composed = compose_fast(expression, primitives.q_max[:, violated], primitives.q_min[:, violated], primitives.goals)
        best = composed.max(axis=-2)  # (S, A + 1)
        value = best.max(axis=-1)
        moves = best[:, : primitives.n_actions]
        greedy = moves.argmax(axis=-1)
        stop = best[:, primitives.terminate_action] >= moves.max(axis=-1)
        ox, oy = (index % columns) * panel_w, (index // columns) * panel_h + title_height
        heat = []
        marks: list[Shape] = []
        for state, cell in enumerate(geometry.cells):
            if cell is None:
                continue
            x0 = margin + cell[0] * cell_size
            y0 = margin + (height_of_grid - 1 - cell[1]) * cell_size
            reached = value[state] > 0
            heat.append(Rect((x0, y0, x0 + cell_size, y0 + cell_size), fill=_colour(value[state]) if reached else _UNREACHED))
            cx, cy = x0 + cell_size / 2, y0 + cell_size / 2
            if not reached:
                continue
            if stop[state]:
                r = cell_size * 0.17
                marks.append(Ellipse((cx - r, cy - r, cx + r, cy + r), fill="#ffffff", outline=_ARROW, width=max(2, cell_size / 14)))
                r *= 0.4
                marks.append(Ellipse((cx - r, cy - r, cx + r, cy + r), fill=_ARROW))
            else:
                dx, dy = geometry.moves[greedy[state]]
                marks.append(_arrow(cx, cy, dx, dy, cell_size))
        # The heat map goes over the floor and under the grid lines, walls and icons.
        layered = [base.shapes[0], *heat, *base.shapes[1:], *marks]
        shapes.extend(_shift(shape, ox, oy) for shape in layered)
        shapes.append(Text((ox + panel_w / 2, oy - title_height / 2 + margin / 2), to_string(expression), "#1f1f1f", cell_size * 0.4))

    # Legend: the palette from 0 to 1.
    steps = 40
    bar_w = min(width - 2 * margin, cell_size * 8)
    left = (width - bar_w) / 2
    top = rows * panel_h + legend_h * 0.2
    for i in range(steps):
        x = left + bar_w * i / steps
        shapes.append(Rect((x, top, x + bar_w / steps + 0.5, top + legend_h * 0.3), fill=_colour(i / (steps - 1))))
    size = cell_size * 0.3
    shapes.append(Text((left - size * 1.2, top + legend_h * 0.15), "0", "#1f1f1f", size))
    shapes.append(Text((left + bar_w + size * 1.2, top + legend_h * 0.15), "1", "#1f1f1f", size))
    caption = f"max_g Q (gamma {primitives.gamma:g}, {primitives.method}); arrow: greedy action; ring: terminate; grey: no value"
    fitted = min(size, width / (0.55 * len(caption)))
    shapes.append(Text((width / 2, top + legend_h * 0.6), caption, "#555555", fitted))
    return Drawing(width=int(width), height=int(height), background="#ffffff", shapes=tuple(shapes))


def value_map_picture(primitives: TabularSkillPrimitives, env: gymnasium.Env, **options: Any) -> Image.Image:
    """:func:`value_map_drawing` rasterised to a Pillow image."""
    return value_map_drawing(primitives, env, **options).to_image()
