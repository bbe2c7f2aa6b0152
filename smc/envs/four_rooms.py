"""The four-rooms gridworld of Sutton, Precup and Singh (1999)."""

from __future__ import annotations

from smc.envs.grid import GridEnv
from smc.envs.layout import Cell, GridLayout, Start

__all__ = ["FOUR_ROOMS_LAYOUT", "four_rooms_layout", "FourRoomsEnv"]

#: The classic map, top row first; ``w`` is a wall cell. The hallways are the
#: gaps at (6, 9), (6, 2), (2, 6) and (9, 5) in the env's coordinates.
FOUR_ROOMS_MAP = (
    "wwwwwwwwwwwww",
    "w     w     w",
    "w     w     w",
    "w           w",
    "w     w     w",
    "w     w     w",
    "ww wwww     w",
    "w     www www",
    "w     w     w",
    "w     w     w",
    "w           w",
    "w     w     w",
    "wwwwwwwwwwwww",
)

#: One goal in the middle of each room, as in the thesis' Boolean task algebra
#: examples (Figure 2.2: "top-left, top-right, bottom-left, bottom-right").
#: The right-hand rooms are 6 and 4 rows tall; their goals sit on the same
#: rows as the left-hand ones so the four goals form a square.
FOUR_ROOMS_GOALS: dict[str, Cell] = {
    "top_left": (3, 9),
    "top_right": (9, 9),
    "bottom_left": (3, 3),
    "bottom_right": (9, 3),
}


def four_rooms_layout() -> GridLayout:
    """Build the 13 x 13 layout (11 x 11 inside the outer wall) from the map."""
    height = len(FOUR_ROOMS_MAP)
    blocked = frozenset(
        (x, height - 1 - row) for row, line in enumerate(FOUR_ROOMS_MAP) for x, char in enumerate(line) if char == "w"
    )
    return GridLayout(
        width=len(FOUR_ROOMS_MAP[0]),
        height=height,
        propositions=tuple(FOUR_ROOMS_GOALS),
        objects={cell: frozenset({name}) for name, cell in FOUR_ROOMS_GOALS.items()},
        symbols={"top_left": "1", "top_right": "2", "bottom_left": "3", "bottom_right": "4"},
        blocked=blocked,
    )


#: The four-rooms layout (immutable, shared).
FOUR_ROOMS_LAYOUT = four_rooms_layout()


class FourRoomsEnv(GridEnv):
    """Four rooms joined by four one-cell hallways (Sutton, Precup, Singh 1999).

    ## Description

    A 13 x 13 grid whose border is wall, leaving 11 x 11 inside, split into
    four rooms (5 x 5 top-left, 5 x 6 top-right, 5 x 5 bottom-left, 5 x 4
    bottom-right) by walls with one-cell hallways: 104 free cells. One goal
    sits in each room. It is the domain of the thesis' Boolean composition
    examples: ``top_left | bottom_left`` is "go to a left room", ``!top_left``
    any other goal, and so on. Map (``#`` wall, ``1``-``4`` goals)::

        #############
        #     #     #
        #     #     #
        #  1     2  #
        #     #     #
        #     #     #
        ## ####     #
        #     ### ###
        #     #     #
        #  3  #  4  #
        #           #
        #     #     #
        #############

    ## Action Space

    | Num | Action | Effect |
    |-----|--------|--------|
    | 0   | up     | y + 1  |
    | 1   | right  | x + 1  |
    | 2   | down   | y - 1  |
    | 3   | left   | x - 1  |

    Moving into a wall leaves the agent where it is.

    ## Observation

    ``Discrete(104)``: the number of the free cell, counting free cells
    row by row from the bottom (sorted by ``(y, x)``, with ``y`` up and the
    outer wall at ``x, y = 0`` and ``12``). ``info["cell"]`` is ``(x, y)``;
    ``env.unwrapped.cell_of(obs)`` and ``state_of(cell)`` convert.

    ## Rewards

    Always 0.0: rewards come from the task's reward machine.

    ## Termination

    Never terminates; the registered env truncates after 500 steps.

    ## Propositions

    ``top_left`` (3, 9), ``top_right`` (9, 9), ``bottom_left`` (3, 3),
    ``bottom_right`` (9, 3): true while the agent is on that goal. No
    suggested constraints.

    ## Starting State

    ``start="uniform"`` (default): uniformly over the 100 free cells that are
    not goals. ``start=(x, y)``: that cell. There is no classic start.

    ## Registered Configurations

    * ``smc/FourRooms-v0`` (short name ``four-rooms``)
    """

    def __init__(self, *, start: Start = "uniform", render_mode: str | None = None) -> None:
        super().__init__(FOUR_ROOMS_LAYOUT, start=start, render_mode=render_mode)
