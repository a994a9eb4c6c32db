"""Each layer of the overlay (fluidplan.overlay.layers), drawn alone or over another."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fluidplan import gallery
from fluidplan.api import solve
from fluidplan.core.grid import Frame, OccupancyGrid
from fluidplan.core.path import PlannedPath
from fluidplan.core.problem import Endpoint, Problem
from fluidplan.core.shapes import Shape
from fluidplan.io.traces import Trace
from fluidplan.overlay import render_overlay
from fluidplan.overlay.colour import FREE_RGB, LUT, PALETTE, UNSOLVED_RGB
from fluidplan.overlay.layers import footprint_poses, polygon_at
from tests.overlay.helpers import (
    changed_cells,
    dilate,
    draw,
    polyline_cells,
    px,
    ramp,
    solved,
)

# -- map and potential ------------------------------------------------------------------


def test_map_layer_shows_free_occupied_unknown_distinctly():
    state = np.zeros((8, 10), dtype=np.uint8)
    state[0, :] = state[-1, :] = state[:, 0] = state[:, -1] = 1
    state[3:5, 6:8] = 2
    grid = OccupancyGrid(state)
    pot = solve(Problem(grid=grid, frame=Frame.for_grid(grid),
                        sinks=(Endpoint(2, 2, -1.0),))).point
    img = px(draw(pot, scale=2, layers="map", legend="none"))
    free_c, occ_c, unk_c = (tuple(img[2 * r, 2 * c]) for r, c in ((2, 2), (0, 0), (3, 6)))
    assert len({free_c, occ_c, unk_c}) == 3
    cells = img[::2, ::2]
    assert np.all(np.all(cells[state == 0] == free_c, axis=1))
    assert np.all(np.all(cells[state == 1] == occ_c, axis=1))
    assert np.all(np.all(cells[state == 2] == unk_c, axis=1))


def test_potential_layer_shows_many_colours_over_free_space(room):
    img = px(draw(room, scale=3, layers="potential", legend="none"))
    mask = np.repeat(np.repeat(room.grid.free, 3, 0), 3, 1)
    colours = {tuple(c) for c in img[mask].reshape(-1, 3).tolist()}
    assert len(colours) >= 100
    # and they are the colour map's own colours, dark at the goal
    lut = {tuple(c) for c in LUT.tolist()}
    assert colours <= lut
    gx, gy = 35, 24
    assert tuple(img[3 * gy + 1, 3 * gx + 1]) == tuple(LUT[0])


def test_unsolved_free_cells_are_hatched():
    free = np.ones((20, 30), dtype=bool)
    free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
    free[:, 14:16] = False  # two regions: only the left one holds the goal
    pot = solved(free, (5, 10))
    assert np.isnan(pot.phi[10, 20])
    img = px(draw(pot, scale=4, layers="potential", legend="none"))
    right = img[4:76, 4 * 17:4 * 29].reshape(-1, 3)
    got = {tuple(c) for c in right.tolist()}
    assert got == {UNSOLVED_RGB[0], UNSOLVED_RGB[1]}
    assert not got & {tuple(c) for c in LUT.tolist()}


# -- contours ---------------------------------------------------------------------------

def test_contours_of_a_ramp_are_vertical_lines():
    pot = ramp(12, 40)
    k, levels = 4, 8
    img = px(draw(pot, scale=k, layers="contours", legend="none", color_scale="linear",
                  contour_levels=levels))
    line = np.any(img != FREE_RGB, axis=2)
    cols = np.flatnonzero(line.any(axis=0))
    assert len(cols) == levels - 1
    interior = slice(k, 11 * k)
    assert line[interior][:, cols].all()  # each line crosses the whole room


def test_contours_over_the_potential_stay_visible(room):
    plain = px(draw(room, scale=3, layers="potential", legend="none"))
    lined = px(draw(room, scale=3, layers="potential,contours", legend="none"))
    diff = np.any(plain != lined, axis=2)
    assert diff.sum() > 50
    # a contour pixel differs clearly from the colour below it
    delta = np.abs(plain[diff].astype(int) - lined[diff].astype(int)).sum(axis=1)
    assert np.median(delta) > 60


# -- flow -------------------------------------------------------------------------------

def test_flow_arrows_point_downhill():
    pot = ramp(12, 40)
    k = 8
    drawn = render_overlay(pot, scale=k, layers="flow", legend="none", arrow_spacing=32)
    assert drawn.arrows > 10
    img = px(drawn.image)
    ink = np.any(img != FREE_RGB, axis=2)
    ink[:, :k] = ink[:, -k:] = False  # the walls are not ink here (no map layer), but be safe
    ys, xs = np.nonzero(ink)
    block = 4 * k
    rel = (xs % block) - block / 2.0  # position inside each arrow's block, 0 at its centre
    # the heads (the mass of the triangles) sit on the downhill (-x) side
    assert rel.mean() < -1.0


# -- paths ------------------------------------------------------------------------------

def test_paths_layer_changes_path_cells_and_almost_nothing_else(room, room_paths):
    for k in (1, 3, 6):
        base = draw(room, room_paths, scale=k, layers="map", legend="none")
        drawn = draw(room, room_paths, scale=k, layers="map,paths", legend="none")
        changed = changed_cells(base, drawn, k)
        at_pose = np.zeros(room.grid.shape, dtype=bool)  # the cells the path visits
        on_path = np.zeros(room.grid.shape, dtype=bool)  # every cell its segments cross
        for p in room_paths:
            at_pose[np.floor(p.y + 0.5).astype(int), np.floor(p.x + 0.5).astype(int)] = True
            on_path |= polyline_cells(p.x, p.y, room.grid.shape)
        covered = (changed & at_pose).sum() / at_pose.sum()
        assert covered >= 0.9, (k, covered)
        # the markers: a start dot per path, the goal ring, at most 6 pixels across
        markers = np.zeros_like(on_path)
        for x, y in [(p.x[0], p.y[0]) for p in room_paths] + [(35, 24)]:
            markers[int(round(y)), int(round(x))] = True
        allowed = dilate(on_path, 1) | dilate(markers, math.ceil(6 / k))
        stray = (changed & ~allowed).sum()
        assert stray <= 0.01 * on_path.size, (k, stray)


def test_each_path_gets_its_own_colour(room, room_paths):
    img = px(draw(room, room_paths, scale=6, layers="paths", legend="none"))
    for i, p in enumerate(room_paths):
        # a pixel on the middle of a segment of the path, the one farthest from the others
        mx, my = (p.x[1:] + p.x[:-1]) / 2, (p.y[1:] + p.y[:-1]) / 2
        others = np.concatenate([np.stack([q.x, q.y], 1) for q in room_paths if q is not p])
        far = np.hypot(mx[:, None] - others[:, 0], my[:, None] - others[:, 1]).min(axis=1)
        j = int(np.argmax(far))
        c = img[int((my[j] + 0.5) * 6), int((mx[j] + 0.5) * 6)]
        assert tuple(c) == PALETTE[i]


def test_unreached_start_is_marked_with_a_cross(room):
    lost = PlannedPath(name="lost", status="unreachable", x=np.array([8.0]), y=np.array([8.0]),
                       theta=np.array([0.0]), phi=np.zeros(1), speed=np.zeros(1),
                       time=np.zeros(1), start=(8.0, 8.0))
    base = draw(room, [], scale=4, layers="map,paths", legend="none")
    img = draw(room, [lost], scale=4, layers="map,paths", legend="none")
    changed = changed_cells(base, img, 4)
    assert changed[8, 8]
    ys, xs = np.nonzero(changed)
    assert max(abs(ys - 8).max(), abs(xs - 8).max()) <= 2


# -- robots -----------------------------------------------------------------------------

def test_footprints_are_placed_in_the_spec_frame():
    """The overlay places a footprint with the planner's polygon_at."""
    box = np.array([[1.0, 0.0], [0.0, 1.0]])  # body: ahead, left
    # theta = 0 faces +column and the robot's left is toward row 0
    assert np.allclose(polygon_at(box, 10, 20, 0), [[11, 20], [10, 19]])
    # theta = 90 points toward row 0; its left is -column
    assert np.allclose(polygon_at(box, 10, 20, 90), [[10, 19], [9, 20]])
    assert np.allclose(polygon_at(box, 10, 20, 180), [[9, 20], [10, 21]])
    assert np.allclose(polygon_at(box, 10, 20, -90), [[10, 21], [11, 20]])


@settings(max_examples=60, deadline=None)
@given(theta=st.floats(-720, 720), bx=st.floats(-20, 20), by=st.floats(-20, 20),
       x=st.floats(-50, 50), y=st.floats(-50, 50))
def test_footprint_matches_a_rotation_in_the_y_up_screen_frame(theta, bx, by, x, y):
    # independent derivation: on screen with y up, (col, -row), CCW by theta is the
    # standard rotation and body y (left) is 90 degrees CCW from body x (heading)
    z = complex(x, -y) + complex(bx, by) * complex(math.cos(math.radians(theta)),
                                                   math.sin(math.radians(theta)))
    got = polygon_at(np.array([[bx, by]]), x, y, theta)[0]
    assert got == pytest.approx([z.real, -z.imag], abs=1e-9)


def test_footprint_poses_sample_by_arc_length_and_turn_the_short_way():
    x = np.array([0.0, 10.0, 10.0, 10.0])
    y = np.array([0.0, 0.0, 0.0, 10.0])
    th = np.array([350.0, 350.0, 10.0, 10.0])  # a turn on the spot at (10, 0)
    poses = footprint_poses(x, y, th, spacing=2.5)
    assert np.allclose(poses[0], [0, 0, 350]) and np.allclose(poses[-1], [10, 10, 10])
    step = np.hypot(np.diff(poses[:, 0]), np.diff(poses[:, 1]))
    assert np.allclose(step, 2.5)
    assert len(poses) == 9
    assert np.allclose(poses[1:4, 2], 350.0)  # straight moves keep their heading
    # between the two poses of the turn the heading moves through 0, not 180
    turn = footprint_poses([0.0, 4.0], [0.0, 0.0], [350.0, 10.0], spacing=2.0)
    assert np.allclose(turn[1], [2.0, 0.0, 360.0])
    assert len(footprint_poses(np.arange(1000.0), np.zeros(1000), np.zeros(1000), 1.0,
                               max_count=50)) <= 50
    assert footprint_poses([], [], [], 1.0).shape == (0, 3)
    assert np.allclose(footprint_poses([3.0], [4.0], [5.0], 1.0), [[3, 4, 5]])


def test_robots_layer_draws_footprints_where_the_robot_is(room):
    shape = Shape("rectangle", length=6.0, width=2.0)
    x = np.array([4.0, 12.0, 12.0])
    y = np.array([4.0, 4.0, 8.0])
    tr = Trace("box", x, y, theta=np.array([0.0, 0.0, -90.0]), shape=shape)
    k = 6
    base = draw(room, [tr], scale=k, layers="map", legend="none")
    drawn = render_overlay(room, [tr], scale=k, layers="map,robots", legend="none")
    changed = changed_cells(base, drawn.image, k)
    assert drawn.footprints >= 3
    cover = np.zeros(room.grid.shape, dtype=bool)
    for px_, py_, th in footprint_poses(x, y, tr.theta, 1.2 * shape.circumradius):
        cover |= gallery.fill_polygon(room.grid.shape, polygon_at(shape.outline(), px_, py_,
                                                                  th))
    assert (changed & cover).sum() >= 0.9 * cover.sum()
    assert (changed & ~dilate(cover, 1)).sum() == 0
    # at the start the robot faces +column: its 6-cell length lies along the row
    assert changed[4, 2:7].all() and not changed[8:11, 4].any()
    # a point robot has no footprint
    point = Trace("dot", x, y)
    same = draw(room, [point], scale=k, layers="map,robots", legend="none")
    assert np.array_equal(px(same), px(base))
