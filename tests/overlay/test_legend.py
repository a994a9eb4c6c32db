"""The legend and the caption (fluidplan.overlay.legend): where they go, what they hide."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import features

from fluidplan.errors import InputError
from fluidplan.io.traces import Trace
from fluidplan.overlay import add_caption
from fluidplan.overlay.colour import UNSOLVED_RGB
from fluidplan.overlay.legend import font, font_size
from tests.overlay.helpers import changed_cells, draw, polyline_cells, px, solved


def test_legend_below_adds_a_strip_and_keeps_the_map(room, room_paths):
    none = draw(room, room_paths, scale=4, legend="none")
    below = draw(room, room_paths, scale=4, legend="below", caption="a caption")
    assert below.width == none.width and below.height > none.height
    assert np.array_equal(px(below)[:none.height], px(none))
    captioned = add_caption(none, "word " * 80)
    assert captioned.width == none.width and captioned.height > none.height + 40
    assert np.array_equal(px(captioned)[:none.height], px(none))


def test_unsolved_cells_are_named_in_the_legend():
    free = np.ones((20, 30), dtype=bool)
    free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
    free[:, 14:16] = False  # two regions: only the left one holds the goal
    pot = solved(free, (5, 10))
    with_legend = draw(pot, scale=4, layers="potential", legend="below")
    assert with_legend.height > 80  # the strip with the colour bar and the hatch swatch
    strip = px(with_legend)[80:].reshape(-1, 3)
    assert {UNSOLVED_RGB[0], UNSOLVED_RGB[1]} <= {tuple(c) for c in strip.tolist()}
    # without unsolved cells the strip has no hatch swatch
    pot_all = solved(np.pad(np.ones((18, 28), bool), 1), (5, 10))
    strip = px(draw(pot_all, scale=4, layers="potential", legend="below"))[80:]
    assert not {UNSOLVED_RGB[1]} & {tuple(c) for c in strip.reshape(-1, 3).tolist()}


def test_legend_inside_stays_in_one_corner_off_the_paths(room, room_paths):
    left = room_paths[1:2]  # along the bottom to the goal: the top corners are free
    none = draw(room, left, scale=8, legend="none")
    inside = draw(room, left, scale=8, legend="auto")
    assert inside.size == none.size
    diff = np.any(px(inside) != px(none), axis=2)
    assert diff.any()
    ys, xs = np.nonzero(diff)
    assert xs.max() - xs.min() + 1 < 0.6 * none.width
    assert ys.max() - ys.min() + 1 < 0.6 * none.height
    assert ys.min() <= 3 and (xs.max() >= none.width - 4 or xs.min() <= 3)  # a top corner
    on_path = np.zeros(room.grid.shape, dtype=bool)
    for p in left:
        on_path |= polyline_cells(p.x, p.y, room.grid.shape)
    assert not (changed_cells(none, inside, 8) & on_path).any()


def test_auto_legend_gives_way_when_the_whole_border_is_busy(room):
    # a path round the room close to its walls: every place for the box would hide it
    loop = Trace("loop", np.array([2.0, 37.0, 37.0, 2.0, 2.0]),
                 np.array([2.0, 2.0, 27.0, 27.0, 3.0]))
    none = draw(room, [loop], scale=8, legend="none")
    auto = draw(room, [loop], scale=8, legend="auto")
    assert np.array_equal(px(auto), px(none))
    forced = draw(room, [loop], scale=8, legend="inside")
    assert not np.array_equal(px(forced), px(none))


def test_auto_legend_finds_room_between_paths_on_the_edge(room, room_paths):
    # a start near three corners and the goal in the fourth: the box goes between them
    none = draw(room, room_paths, scale=8, legend="none")
    auto = draw(room, room_paths, scale=8, legend="auto")
    changed = changed_cells(none, auto, 8)
    assert changed.any()
    on_path = np.zeros(room.grid.shape, dtype=bool)
    for p in room_paths:
        on_path |= polyline_cells(p.x, p.y, room.grid.shape)
    assert not (changed & on_path).any()


def test_bad_legend_is_refused(room):
    with pytest.raises(InputError, match="legend"):
        draw(room, legend="left")


def test_fonts_grow_with_the_image_within_bounds():
    assert font_size(100, 100) == 11 and font_size(5000, 800) == 16
    assert font_size(10_000, 10_000) == 22
    small, large = font(11), font(22)
    if features.check("freetype2"):  # without FreeType, Pillow has one bitmap font
        assert small.getbbox("phi")[3] < large.getbbox("phi")[3]
    else:
        assert small.getbbox("phi") == large.getbbox("phi")
