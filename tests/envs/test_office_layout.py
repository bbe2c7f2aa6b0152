"""The office layout of OFFICE.md, pinned cell by cell."""

from __future__ import annotations

import pytest

from smc.envs import OfficeEnv, make_env
from smc.envs.layout import MOVES
from smc.envs.office import OFFICE_LAYOUT

# Copied from OFFICE.md (the corrected layout): `|` is a wall between two
# cells, `---` under a cell is a wall below it.
FIGURE = """\
8    .   .   . | .   .   . | .   .   . | .   .   .
7    .   b   .   .   n   .   .   n   .   .   c   .
6    .   .   . | f   .   . | .   .   . | .   .   .
    ---     --- ---     --- ---     --- ---     ---
5    .   .   . | .   .   . | .   .   . | .   .   .
4    .   n   . | .   g   . | .   e   . | .   n   .
3    .   .   . | .   .   . | .   .   . | .   .   .
    ---     --- --- --- --- --- --- --- ---     ---
2    .   .   . | .   .   . | .   .   f | .   .   .
1    .   a   @   .   n   .   .   n   .   .   d   .
0    .   .   . | .   .   . | .   .   . | .   .   .
"""

LETTERS = {"a": "a", "b": "b", "c": "c", "d": "d", "e": "mail", "f": "coffee", "g": "office", "n": "decoration"}


def _parse_figure() -> tuple[set[frozenset], dict, tuple[int, int]]:
    """Walls, objects and the start cell as the figure draws them."""
    walls: set[frozenset] = set()
    objects: dict[tuple[int, int], str] = {}
    start = None
    last_y = None
    for line in FIGURE.splitlines():
        if line.strip().startswith("---"):
            for x in range(12):
                if line[4 + 4 * x : 7 + 4 * x] == "---":
                    walls.add(frozenset({(x, last_y), (x, last_y - 1)}))
            continue
        y = int(line[:4])
        last_y = y
        for x in range(12):
            char = line[5 + 4 * x]
            if char in LETTERS:
                objects[(x, y)] = LETTERS[char]
            elif char == "@":
                start = (x, y)
            if x < 11 and line[7 + 4 * x] == "|":
                walls.add(frozenset({(x, y), (x + 1, y)}))
    assert start is not None
    return walls, objects, start


WALLS, OBJECTS, START = _parse_figure()


def test_the_figure_parses_to_the_documented_door_rules() -> None:
    # 3 column boundaries x 7 rows + 12 - 2 + 12 - 4 row crossings.
    assert len(WALLS) == 3 * 7 + 10 + 8


def test_every_wall_blocks_both_ways_and_nothing_else_does() -> None:
    for x in range(12):
        for y in range(9):
            for action, (dx, dy) in enumerate(MOVES):
                target = (x + dx, y + dy)
                inside = 0 <= target[0] < 12 and 0 <= target[1] < 9
                blocked = not inside or frozenset({(x, y), target}) in WALLS
                expected = (x, y) if blocked else target
                assert OFFICE_LAYOUT.move((x, y), action) == expected, ((x, y), action)


def test_every_object_is_where_the_figure_and_table_put_it() -> None:
    table = {
        (1, 1): "a", (1, 7): "b", (10, 7): "c", (10, 1): "d", (7, 4): "mail",
        (8, 2): "coffee", (3, 6): "coffee", (4, 4): "office",
        (4, 1): "decoration", (7, 1): "decoration", (4, 7): "decoration",
        (7, 7): "decoration", (1, 4): "decoration", (10, 4): "decoration",
    }  # fmt: skip
    assert table == OBJECTS
    for x in range(12):
        for y in range(9):
            expected = {table[(x, y)]} if (x, y) in table else set()
            assert OFFICE_LAYOUT.labels((x, y)) == expected, (x, y)


def test_observation_is_y_times_12_plus_x_and_info_gives_the_cell() -> None:
    env = OfficeEnv()
    for x in range(12):
        for y in range(9):
            assert env.state_of((x, y)) == y * 12 + x
            assert env.cell_of(y * 12 + x) == (x, y)


def test_classic_start_is_the_figures_start() -> None:
    env = make_env("office", start="classic")
    for seed in range(5):
        obs, info = env.reset(seed=seed)
        assert info["cell"] == START == (2, 1) and obs == 14 and info["labels"] == frozenset()


def test_uniform_start_covers_the_94_cells_without_objects() -> None:
    env = OfficeEnv()
    starts = {env.cell_of(s) for s in env.model().start_states}
    assert len(starts) == 94 and not starts & set(OBJECTS)


def test_actions_move_as_documented() -> None:
    env = OfficeEnv(start=(5, 3))
    env.reset(seed=0)
    assert [env.step(a)[4]["cell"] for a in (0, 3, 2, 1)] == [(5, 4), (4, 4), (4, 3), (5, 3)]


def test_stepping_on_a_decoration_is_allowed_and_labelled() -> None:
    env = OfficeEnv(start=(3, 1))
    env.reset(seed=0)
    assert env.step(1)[4]["labels"] == {"decoration"}


def test_text_render_draws_the_figure() -> None:
    env = OfficeEnv(start="classic", render_mode="ansi")
    env.reset(seed=0)
    lines = env.render().splitlines()
    assert lines[0] == "+---+---+---+---+---+---+---+---+---+---+---+---+"
    assert lines[3] == "| .   b   .   .   n   .   .   n   .   .   c   . |"
    assert lines[6] == "+---+   +---+---+   +---+---+   +---+---+   +---+"
    assert lines[15] == "| .   a   @   .   n   .   .   n   .   .   d   . |"
    assert "n=decoration" in lines[-1]


@pytest.mark.parametrize("bad", [(12, 0), (0, 9), "middle", 7])
def test_bad_start_is_an_input_error(bad: object) -> None:
    from smc.errors import InputError

    with pytest.raises(InputError, match="start"):
        OfficeEnv(start=bad)  # type: ignore[arg-type]
