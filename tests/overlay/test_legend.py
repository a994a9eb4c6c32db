"""The legend and the caption (fluidplan.overlay.legend): where they go, what they hide."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import features

from fluidplan.core.problem import Shape
from fluidplan.errors import InputError
from fluidplan.io.traces import Trace
from fluidplan.overlay import add_caption, render_overlay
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


def test_auto_legend_goes_below_when_every_place_inside_hides_a_path(room):
    # a path that sweeps the room in rows 5 cells apart: every place for the box
    # (more than 5 cells tall) would hide it
    rows = np.repeat(np.arange(2.0, 28.0, 5.0), 2)
    cols = np.tile([2.0, 37.0, 37.0, 2.0], len(rows) // 4 + 1)[:len(rows)]
    loop = Trace("loop", cols, rows)
    none = draw(room, [loop], scale=8, legend="none")
    drawn = render_overlay(room, [loop], scale=8, legend="auto")
    auto = drawn.image
    assert drawn.legend == "below"
    assert auto.width == none.width and auto.height > none.height
    assert np.array_equal(px(auto)[:none.height], px(none))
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


def _path_pixels(pot, paths, k):
    """The pixels the paths layer draws: where the picture with paths and markers differs
    from the map alone."""
    bare = draw(pot, [], scale=k, layers="map", legend="none", crop=False)
    lines = draw(pot, paths, scale=k, layers="map,paths", legend="none", crop=False)
    return np.any(px(bare) != px(lines), axis=2)


def test_the_legend_covers_no_path_pixel_when_a_free_corner_exists(room, room_paths):
    for paths in (room_paths, room_paths[:1], room_paths[1:]):
        drawn = render_overlay(room, paths, scale=8, layers="map,paths", crop=False)
        none = draw(room, paths, scale=8, layers="map,paths", legend="none", crop=False)
        assert drawn.legend == "inside"
        legend = np.any(px(drawn.image) != px(none), axis=2)
        assert legend.sum() > 500
        assert not (legend & _path_pixels(room, paths, 8)).any()


def test_the_legend_goes_over_the_outside_rather_than_the_shelves():
    # an L-shaped depot: the top-right 26 x 26 cells are outside the building, shelves
    # stand in rows in the free part
    free = np.ones((60, 60), dtype=bool)
    free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
    free[:26, 34:] = False
    for r in range(30, 56, 6):
        free[r:r + 2, 6:30] = False
    pot = solved(free, (5, 5))
    drawn = render_overlay(pot, [], scale=6, layers="map,potential", crop=False)
    none = draw(pot, [], scale=6, layers="map,potential", legend="none", crop=False)
    changed = np.any(px(drawn.image) != px(none), axis=2)
    ys, xs = np.nonzero(changed)
    assert drawn.legend == "inside" and xs.size
    assert xs.min() >= 35 * 6 and ys.max() < 25 * 6   # beyond the wall, in the outside


def test_up_to_ten_paths_are_keyed_by_name_beyond_that_by_group():
    from fluidplan.overlay.legend import MAX_KEYED, key_rows

    x = np.array([1.0, 2.0])
    few = [Trace(f"r{i}", x, x) for i in range(MAX_KEYED - 1)] + [
        Trace("stuck", np.zeros(0), np.zeros(0), status="start_blocked")]
    rows = key_rows(few)
    assert [label for _, label in rows] == [f"r{i}" for i in range(9)] + [
        "stuck: start_blocked"]
    assert rows[-1][0] == "cross" and len({kind for kind, _ in rows[:-1]}) == 9
    cart = Shape("rectangle", 4, 2)
    many = ([Trace(f"p{i}", x, x) for i in range(9)] + [Trace(f"c{i}", x, x, shape=cart)
                                                         for i in range(4)]
            + [Trace(f"u{i}", np.zeros(0), np.zeros(0), status="no_path") for i in range(2)])
    assert key_rows(many) == [("many", "9 reached (point robots)"),
                              ("many", "4 reached (rectangle 4 x 2)"), ("cross", "2 no_path")]
    assert key_rows([Trace(f"p{i}", x, x) for i in range(40)]) == [("many", "40 paths reached")]


def test_a_legend_of_many_paths_stays_small(room):
    x = np.array([20.0, 21.0])
    paths = [Trace(f"p{i}", x, x + i * 0.01) for i in range(200)]
    grouped = render_overlay(room, paths, scale=8, legend="below", layers="map,paths")
    none = draw(room, paths, scale=8, legend="none", layers="map,paths")
    assert 0 < grouped.image.height - none.height < 60   # one row, not 200
