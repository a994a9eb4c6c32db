"""The crop of an overlay to the free area (fluidplan.overlay.crop_box), and what it keeps."""

from __future__ import annotations

import numpy as np

from fluidplan.core.planner import plan
from fluidplan.core.problem import Robot
from fluidplan.core.solution import Solution
from fluidplan.overlay import Box, crop_box, render_overlay
from fluidplan.overlay.colour import PALETTE
from tests.overlay.helpers import px, solved


def building():
    """A 100 x 80 map that is all wall but a 21 x 16 room (rows 30-45, columns 50-70)."""
    free = np.zeros((80, 100), dtype=bool)
    free[30:46, 50:71] = True
    return solved(free, (68, 43))


def test_the_box_is_the_free_area_and_a_margin():
    pot = building()
    # the room's cells, 21 wide and 16 tall: 5% of 21 is 1.05 cells, less than the 3 cells
    # of the smallest margin, so 3 cells on every side
    assert crop_box(pot) == Box(30 - 3, 46 + 3, 50 - 3, 71 + 3)
    # a pose outside the room (drawn with a warning) widens the box to it
    from fluidplan.io.traces import Trace

    stray = Trace("stray", np.array([55.0, 20.0]), np.array([35.0, 35.0]))
    assert crop_box(pot, [stray]) == Box(27, 49, 20 - 3, 74)
    # a large free area: the margin is 5% of its longer side
    free = np.zeros((300, 400), dtype=bool)
    free[100:200, 20:380] = True
    big = crop_box(solved(free, (30, 150)))
    assert big == Box(100 - 18, 200 + 18, 20 - 18, 380 + 18)  # ceil(0.05 * 360) = 18


def test_the_box_stays_on_the_map():
    free = np.ones((30, 40), dtype=bool)
    assert crop_box(solved(free, (5, 5))) == Box(0, 30, 0, 40)


def test_crop_cuts_the_full_picture_and_scales_up_the_part_drawn():
    pot = building()
    full = render_overlay(pot, scale=4, crop=False, legend="none",
                          layers="map,potential,contours,paths")
    assert full.image.size == (400, 320) and full.box == Box(0, 80, 0, 100)
    cut = render_overlay(pot, scale=4, legend="none", layers="map,potential,contours,paths")
    b = cut.box
    assert cut.image.size == (4 * (b.col1 - b.col0), 4 * (b.row1 - b.row0))
    assert np.array_equal(px(cut.image),
                          px(full.image)[4 * b.row0:4 * b.row1, 4 * b.col0:4 * b.col1])
    # the default scale is that of the part drawn: 27 x 22 cells get 8 px per cell
    assert render_overlay(pot, legend="none").scale == 8
    assert render_overlay(pot, legend="none", crop=False).scale == 8


def test_a_cropped_path_is_drawn_on_its_cells():
    pot = building()
    paths = plan(Solution(pot), [Robot("a", 52.0, 32.0)])
    assert paths[0].reached and paths[0].x.size > 5
    k = 6
    drawn = render_overlay(pot, paths, scale=k, layers="map,paths", legend="none")
    img = px(drawn.image)
    # where the pose (col, row) of the map must be, from the room's bounds alone: the box
    # starts 3 cells before the room's first row (30) and column (50)
    col0, row0 = 50 - 3, 30 - 3
    colour = np.array(PALETTE[0])
    for x, y in zip(paths[0].x[1:], paths[0].y[1:], strict=True):
        if np.hypot(x - 68, y - 43) < 2:
            continue  # under the goal's ring
        u, v = int((x - col0 + 0.5) * k), int((y - row0 + 0.5) * k)
        near = img[max(0, v - 1):v + 2, max(0, u - 1):u + 2].reshape(-1, 3)
        assert (near == colour).all(axis=1).any(), (x, y)
