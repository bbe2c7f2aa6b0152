"""Value-map pictures of primitives."""

from __future__ import annotations

import gymnasium
import pytest

from smc.canvas import save_picture
from smc.envs import make_env
from smc.envs.grid_picture import grid_geometry
from smc.errors import InputError
from smc.skills import default_bundle, load_bundle, value_iteration
from smc.viz.values import value_map_drawing, value_map_picture

CELL = 40
MARGIN = CELL // 4
TITLE = int(CELL * 0.7)


@pytest.fixture(scope="module")
def office():
    env = make_env("office")
    return env, load_bundle(default_bundle("office"), env)


def _pixel(image, cell, panel=0, columns=4, height=9):
    panel_w = 12 * CELL + 2 * MARGIN
    panel_h = height * CELL + 2 * MARGIN + TITLE
    x = (panel % columns) * panel_w + MARGIN + cell[0] * CELL + 3
    y = (panel // columns) * panel_h + TITLE + MARGIN + (height - 1 - cell[1]) * CELL + 3
    return image.getpixel((x, y))


def test_one_panel_per_primitive_and_constraint(office):
    env, primitives = office
    image = value_map_picture(primitives, env)
    panel_w, panel_h = 12 * CELL + 2 * MARGIN, 9 * CELL + 2 * MARGIN + TITLE
    # 8 propositions and @decoration: 9 panels, 4 per row, plus the legend.
    assert image.size == (4 * panel_w, 3 * panel_h + int(CELL * 0.9))


def test_heat_is_brightest_next_to_the_target(office):
    env, primitives = office
    image = value_map_picture(primitives, env, skills=["mail"], columns=1)
    near, far = _pixel(image, (7, 3), columns=1), _pixel(image, (0, 8), columns=1)
    # Dark red (value near 1) next to the mail, pale yellow (value near 0) far away.
    assert near[1] < 80 and far[1] > 200


def test_svg_and_png_files(tmp_path, office):
    env, primitives = office
    drawing = value_map_drawing(primitives, env, skills=["coffee & !@decoration"], violated=1)
    save_picture(drawing, tmp_path / "v.svg")
    save_picture(drawing, tmp_path / "v.png")
    assert (tmp_path / "v.svg").read_text().startswith("<svg")
    assert (tmp_path / "v.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_frozen_lake_and_modes():
    lake = make_env("frozen-lake")
    image = value_map_picture(value_iteration(lake), lake)
    assert image.size[0] > 0
    geometry = grid_geometry(lake)
    assert geometry.cells[15] == (3, 0) and geometry.moves[0] == (-1, 0)
    long = make_env("office-long")
    geometry = grid_geometry(long, mode=3)
    assert sum(c is not None for c in geometry.cells) == 108


def test_errors(office):
    env, primitives = office
    with pytest.raises(InputError, match="not a gridworld"):
        value_map_picture(primitives, gymnasium.make("CartPole-v1"))
    with pytest.raises(InputError, match="states"):
        value_map_picture(primitives, make_env("four-rooms"))
    with pytest.raises(InputError, match="violated index"):
        value_map_picture(primitives, env, violated=2)
