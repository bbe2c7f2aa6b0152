"""The four-rooms layout of Sutton, Precup and Singh (1999)."""

from __future__ import annotations

import pytest

from smc.envs import FourRoomsEnv
from smc.envs.four_rooms import FOUR_ROOMS_LAYOUT
from smc.errors import InputError

HALLWAYS = {(6, 9), (6, 2), (2, 6), (9, 5)}


def _room(cell: tuple[int, int]) -> str | None:
    x, y = cell
    if cell in HALLWAYS:
        return None
    if 1 <= x <= 5:
        return "top_left" if y >= 7 else "bottom_left"
    return "top_right" if y >= 6 else "bottom_right"


def test_interior_is_11_by_11_inside_an_outer_wall_with_104_free_cells() -> None:
    layout = FOUR_ROOMS_LAYOUT
    assert (layout.width, layout.height) == (13, 13)
    for i in range(13):
        for cell in ((i, 0), (i, 12), (0, i), (12, i)):
            assert cell in layout.blocked
    assert len(layout.free_cells) == 104


def test_rooms_have_the_classic_sizes_and_four_hallways() -> None:
    sizes: dict[str | None, int] = {}
    for cell in FOUR_ROOMS_LAYOUT.free_cells:
        sizes[_room(cell)] = sizes.get(_room(cell), 0) + 1
    assert sizes == {"top_left": 25, "top_right": 30, "bottom_left": 25, "bottom_right": 20, None: 4}


def test_rooms_connect_only_through_the_hallways() -> None:
    for cell in FOUR_ROOMS_LAYOUT.free_cells:
        for action in range(4):
            target = FOUR_ROOMS_LAYOUT.move(cell, action)
            if target != cell and None not in (_room(cell), _room(target)):
                assert _room(cell) == _room(target), (cell, target)


def test_one_goal_in_the_middle_of_each_room() -> None:
    env = FourRoomsEnv()
    assert env.propositions == ("top_left", "top_right", "bottom_left", "bottom_right")
    for cell, labels in FOUR_ROOMS_LAYOUT.objects.items():
        (name,) = labels
        assert _room(cell) == name
    assert {c: set(ls) for c, ls in FOUR_ROOMS_LAYOUT.objects.items()} == {
        (3, 9): {"top_left"}, (9, 9): {"top_right"}, (3, 3): {"bottom_left"}, (9, 3): {"bottom_right"},
    }  # fmt: skip


def test_observation_numbers_free_cells_from_the_bottom_row() -> None:
    env = FourRoomsEnv()
    assert env.observation_space.n == 104
    assert env.cell_of(0) == (1, 1) and env.cell_of(103) == (11, 11)
    # Rows y = 1..5 hold 10, 11 (a hallway), 10, 10 and 6 free cells.
    assert env.state_of((2, 6)) == 47


def test_there_is_no_classic_start() -> None:
    with pytest.raises(InputError, match="no classic start"):
        FourRoomsEnv(start="classic")
