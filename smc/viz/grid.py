"""Pictures of gridworlds: walls, rooms, objects, decorations and the agent.

A picture is first built as a :class:`Drawing`, a flat list of shapes in
pixel coordinates, and only then rasterised (Pillow, for PNG and
``render_mode="rgb_array"``) or written as SVG. Both outputs come from the
same shapes, so they always show the same thing.

Known propositions get icons in the spirit of the skill-machines paper's
office figure (a cup for ``coffee``, an envelope for ``mail``, a person at a
desk for ``office``, a potted plant for ``decoration``, big room letters for
``a``-``d``); any other proposition gets a coloured disc with its initials.
Every object cell also carries its proposition's name in small type.

Example:
    >>> from smc.envs import make_env
    >>> from smc.viz.grid import draw_grid, save_picture
    >>> env = make_env("office", start="classic")
    >>> _ = env.reset(seed=0)
    >>> save_picture(draw_grid(env), "office.svg")  # or office.png
"""

from __future__ import annotations

import functools
import io
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any
from xml.sax.saxutils import escape, quoteattr

from PIL import Image, ImageDraw, ImageFont

from smc.errors import InputError
from smc.fileio import atomic_writer

if TYPE_CHECKING:
    from smc.envs.grid import Cell, GridLayout

__all__ = ["Rect", "Ellipse", "Polygon", "Text", "Shape", "Drawing", "draw_grid", "render_grid", "save_picture"]

Point = tuple[float, float]

FLOOR = "#fbfaf6"
GRID_LINE = "#dedbd2"
WALL = "#1f1f1f"
SOLID = "#3b3b3b"
LABEL = "#555555"
AGENT = "#d62728"
FONT_FAMILY = "Aileron, Helvetica, Arial, sans-serif"  # Pillow's bundled default font is Aileron


@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle, optionally with rounded corners."""

    box: tuple[float, float, float, float]
    fill: str | None
    outline: str | None = None
    width: float = 0
    radius: float = 0


@dataclass(frozen=True)
class Ellipse:
    """An ellipse inscribed in ``box``."""

    box: tuple[float, float, float, float]
    fill: str | None
    outline: str | None = None
    width: float = 0


@dataclass(frozen=True)
class Polygon:
    """A closed polygon, or an open polyline when ``closed`` is False."""

    points: tuple[Point, ...]
    fill: str | None
    outline: str | None = None
    width: float = 0
    closed: bool = True


@dataclass(frozen=True)
class Text:
    """Text centred on ``at``."""

    at: Point
    text: str
    color: str
    size: float


Shape = Rect | Ellipse | Polygon | Text


@functools.lru_cache(maxsize=32)
def _font(size: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    return ImageFont.load_default(size=size)


@dataclass(frozen=True)
class Drawing:
    """A picture as shapes, in pixels with ``y`` growing downwards."""

    width: int
    height: int
    background: str
    shapes: tuple[Shape, ...]

    def to_image(self) -> Image.Image:
        """Rasterise with Pillow (RGB)."""
        image = Image.new("RGB", (self.width, self.height), self.background)
        pen = ImageDraw.Draw(image)
        for shape in self.shapes:
            if isinstance(shape, Rect):
                pen.rounded_rectangle(
                    shape.box, radius=shape.radius, fill=shape.fill, outline=shape.outline, width=round(shape.width)
                )
            elif isinstance(shape, Ellipse):
                pen.ellipse(shape.box, fill=shape.fill, outline=shape.outline, width=round(shape.width))
            elif isinstance(shape, Polygon):
                if shape.closed:
                    pen.polygon(shape.points, fill=shape.fill, outline=shape.outline, width=round(shape.width))
                else:
                    pen.line(shape.points, fill=shape.outline, width=round(shape.width), joint="curve")
            else:
                pen.text(shape.at, shape.text, fill=shape.color, font=_font(round(shape.size)), anchor="mm")
        return image

    def to_svg(self) -> str:
        """The same shapes as an SVG document."""

        def paint(fill: str | None, outline: str | None, width: float) -> str:
            stroke = f' stroke="{outline}" stroke-width="{width:g}"' if outline and width else ""
            return f' fill="{fill or "none"}"{stroke}'

        body = [f'<rect width="{self.width}" height="{self.height}" fill="{self.background}"/>']
        for shape in self.shapes:
            if isinstance(shape, Rect):
                x0, y0, x1, y1 = shape.box
                body.append(
                    f'<rect x="{x0:g}" y="{y0:g}" width="{x1 - x0:g}" height="{y1 - y0:g}" rx="{shape.radius:g}"'
                    f"{paint(shape.fill, shape.outline, shape.width)}/>"
                )
            elif isinstance(shape, Ellipse):
                x0, y0, x1, y1 = shape.box
                body.append(
                    f'<ellipse cx="{(x0 + x1) / 2:g}" cy="{(y0 + y1) / 2:g}" rx="{(x1 - x0) / 2:g}" '
                    f'ry="{(y1 - y0) / 2:g}"{paint(shape.fill, shape.outline, shape.width)}/>'
                )
            elif isinstance(shape, Polygon):
                points = " ".join(f"{x:g},{y:g}" for x, y in shape.points)
                tag = "polygon" if shape.closed else "polyline"
                fill = shape.fill if shape.closed else None
                joins = "" if shape.closed else ' stroke-linejoin="round" stroke-linecap="round"'
                body.append(f'<{tag} points="{points}"{paint(fill, shape.outline, shape.width)}{joins}/>')
            else:
                # A baseline 0.35 em below the centre: renderers disagree on
                # dominant-baseline, but all honour a plain baseline.
                x, y = shape.at
                body.append(
                    f'<text x="{x:g}" y="{y + 0.35 * shape.size:g}" font-family={quoteattr(FONT_FAMILY)} '
                    f'font-size="{shape.size:g}" fill="{shape.color}" text-anchor="middle">{escape(shape.text)}</text>'
                )
        return (
            f'<svg xmlns="http://www.w3.org/2000/svg" width="{self.width}" height="{self.height}" '
            f'viewBox="0 0 {self.width} {self.height}">\n' + "\n".join(body) + "\n</svg>\n"
        )


# -- icons ----------------------------------------------------------------------
# Each icon draws into the box (x0, y0, x1, y1) of the upper part of a cell.

ROOM_COLORS = ("#d8cff2", "#cfe6f5", "#d6efd3", "#f6dccb")


def _room_letter(box: tuple[float, float, float, float], letter: str, color: str) -> list[Shape]:
    x0, y0, x1, y1 = box
    side = min(x1 - x0, y1 - y0)
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    square = (cx - side / 2, cy - side / 2, cx + side / 2, cy + side / 2)
    return [
        Rect(square, fill=color, outline="#6c6489", width=max(1, side / 24), radius=side / 6),
        Text((cx, cy), letter.upper(), "#2e2850", side * 0.72),
    ]


def _coffee(box: tuple[float, float, float, float]) -> list[Shape]:
    x0, y0, x1, y1 = box
    w, h = x1 - x0, y1 - y0
    cup = (x0 + 0.18 * w, y0 + 0.38 * h, x0 + 0.68 * w, y0 + 0.92 * h)
    steam = [
        Polygon(
            ((x0 + f * w, y0 + 0.32 * h), (x0 + (f + 0.06) * w, y0 + 0.2 * h), (x0 + f * w, y0 + 0.06 * h)),
            fill=None,
            outline="#b69c86",
            width=max(1, w / 22),
            closed=False,
        )
        for f in (0.3, 0.45)
    ]
    return [
        *steam,
        Ellipse(
            (x0 + 0.56 * w, y0 + 0.5 * h, x0 + 0.86 * w, y0 + 0.78 * h),
            fill=None,
            outline="#6b3e1d",
            width=max(2, w / 12),
        ),
        Rect(cup, fill="#8b5a2b", outline="#5a3515", width=max(1, w / 28), radius=w / 10),
        Rect((x0 + 0.26 * w, y0 + 0.42 * h, x0 + 0.6 * w, y0 + 0.5 * h), fill="#3d2410", radius=w / 30),
    ]


def _mail(box: tuple[float, float, float, float]) -> list[Shape]:
    x0, y0, x1, y1 = box
    w, h = x1 - x0, y1 - y0
    left, top, right, bottom = x0 + 0.1 * w, y0 + 0.22 * h, x1 - 0.1 * w, y1 - 0.12 * h
    return [
        Rect((left, top, right, bottom), fill="#f4e3a1", outline="#8a6d1a", width=max(1, w / 22), radius=w / 24),
        Polygon(
            ((left, top), ((left + right) / 2, (top + bottom) / 2 + 0.06 * h), (right, top)),
            fill=None,
            outline="#8a6d1a",
            width=max(1, w / 22),
            closed=False,
        ),
    ]


def _office(box: tuple[float, float, float, float]) -> list[Shape]:
    x0, y0, x1, y1 = box
    w, h = x1 - x0, y1 - y0
    return [
        Ellipse((x0 + 0.38 * w, y0 + 0.04 * h, x0 + 0.62 * w, y0 + 0.34 * h), fill="#3b6fb6"),
        Polygon(
            (
                (x0 + 0.26 * w, y0 + 0.66 * h),
                (x0 + 0.32 * w, y0 + 0.4 * h),
                (x0 + 0.68 * w, y0 + 0.4 * h),
                (x0 + 0.74 * w, y0 + 0.66 * h),
            ),
            fill="#3b6fb6",
        ),
        Rect((x0 + 0.08 * w, y0 + 0.62 * h, x1 - 0.08 * w, y0 + 0.74 * h), fill="#7a5230", radius=w / 40),
        Rect((x0 + 0.14 * w, y0 + 0.74 * h, x0 + 0.22 * w, y1), fill="#7a5230"),
        Rect((x1 - 0.22 * w, y0 + 0.74 * h, x1 - 0.14 * w, y1), fill="#7a5230"),
    ]


def _decoration(box: tuple[float, float, float, float]) -> list[Shape]:
    x0, y0, x1, y1 = box
    w, h = x1 - x0, y1 - y0
    leaves = [
        Ellipse(
            (x0 + a * w, y0 + b * h, x0 + (a + 0.34) * w, y0 + (b + 0.34) * h),
            fill=color,
            outline="#1e5b24",
            width=max(1, w / 36),
        )
        for a, b, color in (
            (0.12, 0.16, "#3f9a46"),
            (0.54, 0.16, "#3f9a46"),
            (0.33, 0.0, "#55b45b"),
            (0.33, 0.3, "#4aa851"),
        )
    ]
    pot = Polygon(
        ((x0 + 0.26 * w, y0 + 0.62 * h), (x0 + 0.74 * w, y0 + 0.62 * h), (x0 + 0.66 * w, y1), (x0 + 0.34 * w, y1)),
        fill="#c0603a",
        outline="#7d3518",
        width=max(1, w / 36),
    )
    return [*leaves, pot]


def _generic(box: tuple[float, float, float, float], name: str, color: str) -> list[Shape]:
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


GENERIC_COLORS = ("#e0a100", "#2f8fbf", "#8e5cc2", "#3aa37a", "#d05a5a", "#6b7a8f")


def _icon(proposition: str, index: int, box: tuple[float, float, float, float]) -> list[Shape]:
    """The icon for a proposition (``index`` is its position among the layout's propositions)."""
    if proposition in ("a", "b", "c", "d"):
        return _room_letter(box, proposition, ROOM_COLORS["abcd".index(proposition)])
    special = {"coffee": _coffee, "mail": _mail, "office": _office, "decoration": _decoration}
    if proposition in special:
        return special[proposition](box)
    return _generic(box, proposition, GENERIC_COLORS[index % len(GENERIC_COLORS)])


# -- the grid -------------------------------------------------------------------


def _resolve(target: Any) -> tuple[GridLayout, Cell | None]:
    """A layout and the agent's cell from an env (wrapped or not) or a bare layout."""
    unwrapped = getattr(target, "unwrapped", target)
    layout = getattr(unwrapped, "layout", None)
    if layout is not None and hasattr(unwrapped, "agent_cell"):
        return layout, unwrapped.agent_cell
    if hasattr(target, "free_cells") and hasattr(target, "walls"):
        return target, None
    raise InputError(f"cannot draw {type(target).__name__}: it is not a gridworld (no layout)")


def draw_grid(
    target: Any,
    *,
    cell_size: int = 64,
    agent: Cell | None = None,
    show_agent: bool = True,
    path: Sequence[Cell] = (),
) -> Drawing:
    """Draw a gridworld env (its current agent cell included) or a :class:`GridLayout`.

    Args:
        target: an smc grid env, wrapped or not, or a layout.
        cell_size: pixels per cell (at least 24).
        agent: draw the agent here instead of where the env has it.
        show_agent: draw the agent at all.
        path: cells of a trajectory, drawn as a line under the agent.
    """
    if cell_size < 24:
        raise InputError(f"cell_size must be at least 24 pixels, got {cell_size}")
    layout, env_agent = _resolve(target)
    agent = agent if agent is not None else env_agent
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
            shapes.extend(_icon(proposition, layout.propositions.index(proposition), icon_box))
        if not labels & {"a", "b", "c", "d"}:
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
    if show_agent and agent is not None:
        cx, cy = centre(agent)
        r = cell_size * 0.2
        shapes.append(
            Ellipse((cx - r, cy - r, cx + r, cy + r), fill=AGENT, outline="#ffffff", width=max(2, cell_size / 24))
        )
    return Drawing(width=int(width), height=int(height), background="#ffffff", shapes=tuple(shapes))


def render_grid(target: Any, **options: Any) -> Image.Image:
    """:func:`draw_grid` rasterised to a Pillow image (what ``render("rgb_array")`` returns)."""
    return draw_grid(target, **options).to_image()


def save_picture(picture: Image.Image | Drawing, path: str | Path) -> None:
    """Write a picture to ``path`` atomically; the suffix picks PNG or SVG.

    A :class:`Drawing` can become either; a Pillow image only PNG. The file
    is written next to ``path`` under a temporary name and renamed into
    place, so a failure never leaves half a picture behind.
    """
    target = Path(path)
    suffix = target.suffix.lower()
    if suffix == ".svg":
        if not isinstance(picture, Drawing):
            raise InputError(f"cannot write {target} as SVG from a raster image; pass draw_grid(...) instead")
        data = picture.to_svg().encode("utf-8")
    elif suffix == ".png":
        image = picture.to_image() if isinstance(picture, Drawing) else picture
        buffer = io.BytesIO()
        image.save(buffer, format="PNG")
        data = buffer.getvalue()
    else:
        raise InputError(f"cannot write {target}: picture files end in .png or .svg")
    with atomic_writer(target, "wb") as handle:
        handle.write(data)
