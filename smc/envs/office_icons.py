"""The office's pictures: a cup, an envelope, a person at a desk, a potted plant, room letters.

Icons in the spirit of the skill-machines paper's office figure, drawn on the
canvas of :mod:`smc.canvas`. :data:`OFFICE_ICONS` is what the office layout
carries, so every office variant draws the same way; propositions without an
icon get the generic disc of :mod:`smc.envs.grid_picture`.
"""

from __future__ import annotations

import functools

from smc.canvas import Box, Ellipse, Icon, Polygon, Rect, Shape, Text

__all__ = ["OFFICE_ICONS"]

ROOM_COLORS = ("#d8cff2", "#cfe6f5", "#d6efd3", "#f6dccb")


def _room_letter(box: Box, *, letter: str, color: str) -> list[Shape]:
    x0, y0, x1, y1 = box
    side = min(x1 - x0, y1 - y0)
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    square = (cx - side / 2, cy - side / 2, cx + side / 2, cy + side / 2)
    return [
        Rect(square, fill=color, outline="#6c6489", width=max(1, side / 24), radius=side / 6),
        Text((cx, cy), letter.upper(), "#2e2850", side * 0.72),
    ]


def _coffee(box: Box) -> list[Shape]:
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


def _mail(box: Box) -> list[Shape]:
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


def _office(box: Box) -> list[Shape]:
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


def _decoration(box: Box) -> list[Shape]:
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


#: The icon of each office proposition.
OFFICE_ICONS: dict[str, Icon] = {
    **{
        room: Icon(functools.partial(_room_letter, letter=room, color=color), caption=False)
        for room, color in zip("abcd", ROOM_COLORS)
    },
    "coffee": Icon(_coffee),
    "mail": Icon(_mail),
    "office": Icon(_office),
    "decoration": Icon(_decoration),
}
