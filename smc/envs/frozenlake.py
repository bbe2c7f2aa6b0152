"""Bring your own env: Gymnasium's ``FrozenLake-v1`` with a labeller.

FrozenLake knows nothing of smc. A labeller maps its observation (the cell
index ``row * ncol + col``) to the propositions ``goal`` and ``hole``;
:class:`~smc.envs.labelled.Labelled` does the rest, including a tabular model
built from FrozenLake's own ``P`` table, so the optimal solver works on it.

Example:
    >>> from smc.envs import make_env
    >>> env = make_env("frozen-lake", is_slippery=False)
    >>> obs, info = env.reset(seed=0)
    >>> sorted(env.step(1)[4]["labels"])
    []
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from typing import Any

from smc.envs.layout import Cell, GridLayout
from smc.errors import InputError

__all__ = ["FROZENLAKE_MOVES", "FROZENLAKE_PROPOSITIONS", "frozenlake_labeller", "frozenlake_layout", "labeller_for_map"]

#: The propositions of every FrozenLake labeller, in order.
FROZENLAKE_PROPOSITIONS: tuple[str, ...] = ("goal", "hole")

#: ``(dx, dy)`` of FrozenLake's actions 0 left, 1 down, 2 right, 3 up (``y`` upwards).
FROZENLAKE_MOVES: tuple[Cell, ...] = ((-1, 0), (0, -1), (1, 0), (0, 1))

#: FrozenLake's default 4 x 4 map (``gymnasium.envs.toy_text.frozen_lake.MAPS["4x4"]``).
_DEFAULT_MAP = ("SFFF", "FHFH", "FFFH", "HFFG")


def _rows(desc: Sequence[str] | Sequence[bytes] | Any) -> list[str]:
    """The map as row strings, top row first, checked to be a rectangle."""
    rows = ["".join(c.decode() if isinstance(c, bytes) else str(c) for c in row) for row in desc]
    if not rows or any(len(row) != len(rows[0]) for row in rows):
        raise InputError("a FrozenLake map must be a non-empty list of rows of equal length")
    return rows


def labeller_for_map(desc: Sequence[str] | Sequence[bytes] | Any) -> Callable[[Any, dict[str, Any]], Iterable[str]]:
    """A labeller for a FrozenLake map: ``goal`` on ``G`` cells, ``hole`` on ``H`` cells.

    Args:
        desc: the map, as FrozenLake's ``desc`` array or a list of row strings.
    """
    rows = _rows(desc)
    cells = "".join(rows)
    labels = tuple(frozenset({"goal"}) if c == "G" else frozenset({"hole"}) if c == "H" else frozenset() for c in cells)

    def label(obs: Any, info: dict[str, Any]) -> frozenset[str]:
        return labels[int(obs)]

    label.propositions = FROZENLAKE_PROPOSITIONS  # type: ignore[attr-defined]
    label.for_env = _for_env  # type: ignore[attr-defined]
    label.__qualname__ = "frozenlake_labeller" if tuple(rows) == _DEFAULT_MAP else f"labeller_for_map({rows!r})"
    return label


def _for_env(env: Any) -> Callable[[Any, dict[str, Any]], Iterable[str]]:
    """The labeller of ``env``'s own map (FrozenLake8x8, a custom ``desc``): how :class:`Labelled` binds one.

    An env without a map keeps the default map's labeller.
    """
    desc = getattr(env.unwrapped, "desc", None)
    return labeller_for_map(_DEFAULT_MAP if desc is None else desc)


#: The FrozenLake labeller for ``--labeller smc.envs.frozenlake:frozenlake_labeller``: written for the
#: default 4 x 4 map, it labels any FrozenLake (8 x 8, a custom map) from that env's own map once
#: :class:`~smc.envs.labelled.Labelled` binds it (its ``for_env``).
frozenlake_labeller = labeller_for_map(_DEFAULT_MAP)


def frozenlake_layout(desc: Sequence[str] | Sequence[bytes] | Any) -> GridLayout:
    """A FrozenLake map as a :class:`~smc.envs.layout.GridLayout`, for pictures (row 0 is the top)."""
    rows = _rows(desc)
    height = len(rows)
    objects = {
        (col, height - 1 - row): frozenset({"goal" if char == "G" else "hole"})
        for row, text in enumerate(rows)
        for col, char in enumerate(text)
        if char in "GH"
    }
    return GridLayout(
        width=len(rows[0]), height=height, propositions=FROZENLAKE_PROPOSITIONS, objects=objects,
        symbols={"goal": "G", "hole": "H"},
    )
