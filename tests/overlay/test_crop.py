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


def test_a_radius_potential_is_drawn_on_the_map_with_the_inflated_cells_grey():
    """A potential solved for discs of radius 2 lives on their configuration space;
    on_map draws the map's own walls, and its free cells where the disc does not fit
    (an independent distance transform: centre nearer than 2 to a blocked square) in
    their own grey, keyed in the legend."""
    from scipy import ndimage

    from fluidplan.overlay import on_map
    from fluidplan.overlay.colour import FREE_RGB, INFLATED_RGB, OCCUPIED_RGB
    from tests.builders import solved_on

    free = np.ones((30, 40), dtype=bool)
    free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
    free[10:20, 15:22] = False
    sol = solved_on(free, (24, 35), robot_radius=2.0)
    assert not np.array_equal(sol.point.grid.free, free)   # the premise: a C-space
    # the exact distance from a cell centre to the nearest blocked square
    near = ndimage.distance_transform_edt(free) - 0.5
    tight = free & (near < 2.0 - 1e-9)
    inflated = free & ~sol.point.grid.free
    assert np.array_equal(inflated & ~tight, np.zeros_like(free))
    drawn = render_overlay(on_map(sol.point, sol.grid), scale=1, crop=False, layers="map",
                           legend="none")
    img = px(drawn.image)
    assert np.all(img[~free] == OCCUPIED_RGB)
    assert np.all(img[inflated] == INFLATED_RGB) and inflated.sum() > 100
    assert np.all(img[free & ~inflated] == FREE_RGB)
    # without on_map the inflated cells are drawn as walls, which the map does not have
    plain = px(render_overlay(sol.point, scale=1, crop=False, layers="map",
                              legend="none").image)
    assert np.all(plain[inflated] == OCCUPIED_RGB)
    # the legend says what the grey is
    keyed = render_overlay(on_map(sol.point, sol.grid), scale=4, crop=False, layers="map",
                           legend="below")
    strip = px(keyed.image)[30 * 4:]
    assert keyed.legend == "below" and np.all(strip == INFLATED_RGB, axis=-1).sum() > 20
    bare = px(render_overlay(sol.point, scale=4, crop=False, layers="map,paths",
                             legend="below").image)[30 * 4:]
    assert not np.all(bare == INFLATED_RGB, axis=-1).any()
    assert on_map(sol.point, None) is sol.point
