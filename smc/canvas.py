"""A picture canvas with no knowledge of environments: shapes, drawings, files.

A picture is first built as a :class:`Drawing`, a flat list of shapes in
pixel coordinates with ``y`` growing downwards, and only then rasterised
(Pillow, for PNG and ``render_mode="rgb_array"``) or written as SVG. Both
outputs come from the same shapes, so they always show the same thing. Envs
draw themselves on it (:mod:`smc.envs.grid_picture`), and so do the value
maps of :mod:`smc.viz.values`; this module knows neither.
"""

from __future__ import annotations

import functools
import io
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING
from xml.sax.saxutils import escape, quoteattr

from smc.documents import syntax_of
from smc.errors import InputError
from smc.fileio import atomic_writer

if TYPE_CHECKING:
    from PIL import Image, ImageFont

__all__ = [
    "Box",
    "Drawing",
    "Ellipse",
    "Icon",
    "Point",
    "Polygon",
    "Rect",
    "Shape",
    "Text",
    "save_picture",
]

Point = tuple[float, float]
#: ``(x0, y0, x1, y1)``: the box a shape or an icon is drawn into.
Box = tuple[float, float, float, float]

FONT_FAMILY = "Aileron, Helvetica, Arial, sans-serif"  # Pillow's bundled default font is Aileron


@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle, optionally with rounded corners."""

    box: Box
    fill: str | None
    outline: str | None = None
    width: float = 0
    radius: float = 0


@dataclass(frozen=True)
class Ellipse:
    """An ellipse inscribed in ``box``."""

    box: Box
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


@dataclass(frozen=True)
class Icon:
    """How to draw one proposition in a cell: shapes for the cell's icon box.

    Attributes:
        draw: the shapes of the icon inside a box.
        caption: whether the proposition's name is printed under the icon
            (a room letter says its name already).
    """

    draw: Callable[[Box], Sequence[Shape]]
    caption: bool = True


@functools.lru_cache(maxsize=32)
def _font(size: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    from PIL import ImageFont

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
        from PIL import Image, ImageDraw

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


def save_picture(picture: Image.Image | Drawing, path: str | Path) -> None:
    """Write a picture to ``path`` atomically; the suffix picks PNG or SVG (none: SVG).

    A :class:`Drawing` can become either; a Pillow image only PNG. The file
    is written next to ``path`` under a temporary name and renamed into
    place, so a failure never leaves half a picture behind.
    """
    target = Path(path)
    suffix = syntax_of(target) or ("svg" if not target.suffix else None)  # a device or FIFO: SVG, as on stdout
    if suffix == "svg":
        if not isinstance(picture, Drawing):
            raise InputError(f"cannot write {target} as SVG from a raster image; pass draw_grid(...) instead")
        data = picture.to_svg().encode("utf-8")
    elif suffix == "png":
        image = picture.to_image() if isinstance(picture, Drawing) else picture
        buffer = io.BytesIO()
        image.save(buffer, format="PNG")
        data = buffer.getvalue()
    else:
        raise InputError(f"cannot write {target}: picture files end in .png or .svg")
    with atomic_writer(target, "wb") as handle:
        handle.write(data)
