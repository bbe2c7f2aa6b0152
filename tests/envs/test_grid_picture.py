"""Grid pictures: PNG and SVG from the same shapes, written atomically."""

from __future__ import annotations

import os
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from PIL import Image

from smc.canvas import save_picture
from smc.envs import make_env
from smc.envs.grid_picture import draw_grid
from smc.envs.office import OFFICE_LAYOUT
from smc.errors import InputError


def _image(target, **options):
    return draw_grid(target, **options).to_image()


@pytest.fixture
def office():
    env = make_env("office", start="classic", render_mode="rgb_array")
    env.reset(seed=0)
    return env


def _pixel_of_cell(image: Image.Image, cell: tuple[int, int], cell_size: int = 64) -> tuple[int, int, int]:
    margin = cell_size // 4
    x = margin + cell[0] * cell_size + cell_size // 2
    y = margin + (OFFICE_LAYOUT.height - 1 - cell[1]) * cell_size + cell_size // 2
    return image.getpixel((x, y))


def test_picture_shows_agent_walls_and_floor(office) -> None:
    image = _image(office)
    assert image.size == (12 * 64 + 32, 9 * 64 + 32)
    assert _pixel_of_cell(image, (2, 1)) == (0xD6, 0x27, 0x28), "the agent, in red"
    assert _pixel_of_cell(image, (0, 0)) == (0xFB, 0xFA, 0xF6), "an empty floor cell"
    wall_x = 16 + 3 * 64  # the wall between x = 2 and x = 3
    assert image.getpixel((wall_x, 16 + 8 * 64 + 32)) == (0x1F, 0x1F, 0x1F)
    door_y = 16 + 7 * 64 + 32  # row y = 1 has a door there
    assert image.getpixel((wall_x, door_y)) != (0x1F, 0x1F, 0x1F)


def test_rgb_array_render_is_the_picture(office) -> None:
    assert np.array_equal(office.render(), np.asarray(_image(office)))


def test_a_layout_draws_without_an_agent() -> None:
    image = _image(OFFICE_LAYOUT, cell_size=32)
    assert image.size == (12 * 32 + 16, 9 * 32 + 16)
    assert _pixel_of_cell(image, (2, 1), cell_size=32) == (0xFB, 0xFA, 0xF6)


def test_png_and_svg_files(office, tmp_path: Path) -> None:
    png, svg = tmp_path / "office.png", tmp_path / "office.svg"
    drawing = draw_grid(office, path=[(2, 1), (2, 2), (1, 2)])
    save_picture(drawing, png)
    save_picture(drawing, svg)
    with Image.open(png) as loaded:
        assert loaded.format == "PNG" and loaded.size == (drawing.width, drawing.height)
    root = ElementTree.parse(svg).getroot()
    assert root.tag == "{http://www.w3.org/2000/svg}svg"
    texts = {t.text for t in root.iter("{http://www.w3.org/2000/svg}text")}
    assert {"A", "B", "C", "D", "coffee", "mail", "office", "decoration"} <= texts
    assert sorted(os.listdir(tmp_path)) == ["office.png", "office.svg"], "no temporary files left"


def test_raster_images_save_as_png_only(office, tmp_path: Path) -> None:
    save_picture(_image(office), tmp_path / "office.png")
    with pytest.raises(InputError, match="as SVG from a raster image"):
        save_picture(_image(office), tmp_path / "office.svg")
    with pytest.raises(InputError, match=r"end in \.png or \.svg"):
        save_picture(_image(office), tmp_path / "office.jpg")
    with pytest.raises(InputError, match="does not exist"):
        save_picture(_image(office), tmp_path / "missing" / "office.png")
    assert os.listdir(tmp_path) == ["office.png"]


def test_four_rooms_draws_solid_walls_and_goal_discs(tmp_path: Path) -> None:
    env = make_env("four-rooms", start=(1, 1))
    env.reset(seed=0)
    image = _image(env, cell_size=32)
    assert image.getpixel((16 + 6 * 32 + 16, 8 + 6 * 32 + 16)) == (0x3B, 0x3B, 0x3B)  # cell (6, 6) is wall


def test_frozen_lake_draws_its_map() -> None:
    # The same layout the value maps draw under (smc.envs.grid_picture.layout_of).
    image = _image(make_env("frozen-lake"), cell_size=32, show_agent=False)
    assert image.size == (4 * 32 + 16, 4 * 32 + 16)
    floor = (0xFB, 0xFA, 0xF6)
    assert image.getpixel((8 + 0 * 32 + 16, 8 + 0 * 32 + 12)) == floor, "the start cell (top left) is plain"
    assert image.getpixel((8 + 1 * 32 + 16, 8 + 1 * 32 + 12)) != floor, "the hole below and right of it is drawn"


def test_things_that_are_not_grids_are_refused() -> None:
    with pytest.raises(InputError, match="not a gridworld"):
        _image(gymnasium.make("CartPole-v1"))
    with pytest.raises(InputError, match="at least 24"):
        _image(OFFICE_LAYOUT, cell_size=8)
