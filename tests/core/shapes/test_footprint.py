"""Footprints on the pose lattice, against the independent checker (tests/shape_checker.py)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from fluidplan.core.shapes import Shape
from fluidplan.core.shapes.cspace import ConfigurationSpace
from fluidplan.core.shapes.footprint import (
    MARGIN,
    SUB,
    Footprint,
    footprint_clearance,
    polygon_at,
)
from tests.builders import three_rooms
from tests.shape_checker import check_motion, pose_hits, triangulate

RECT = Shape("rectangle", length=10, width=3)
TRIANGLE = Shape("polygon", points=[[-3, -2], [4, 0], [-3, 2]])
ELL = Shape("polygon", points=[[-4, -1.5], [4, -1.5], [4, 1.5], [-1, 1.5], [-1, 4], [-4, 4]])
BIG = Shape("rectangle", length=9, width=8)
SHAPES = [RECT, TRIANGLE, ELL, BIG, Shape("circle", radius=2.5)]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(SHAPES), st.floats(0, 0.99), st.floats(0, 0.99), st.floats(0, 360))
def test_grown_footprint_covers_every_cell_the_checker_sees(shape, fx, fy, theta):
    """The planner's raster (grown by MARGIN) holds every cell the footprint touches."""
    fp = Footprint(shape, k=8)
    off, cy, cx = fp.offsets_at(10 + fx, 10 + fy, theta)
    planner_cells = {(cy + int(r), cx + int(c)) for r, c in off}
    tris = triangulate(shape.outline())
    occupied = np.ones((21, 21), bool)
    for r in range(21):
        for c in range(21):
            only = np.zeros_like(occupied)
            only[r, c] = True
            if pose_hits(only, tris, 10 + fx, 10 + fy, theta) == (r, c):
                assert (r, c) in planner_cells


def test_polygon_placement_convention():
    # theta = 90 points toward row 0: the nose of the triangle goes up the screen
    poly = polygon_at(TRIANGLE.outline(), 10.0, 10.0, 90.0)
    nose = poly[np.argmax(TRIANGLE.outline()[:, 0])]
    np.testing.assert_allclose(nose, [10.0, 6.0], atol=1e-12)
    # body y is the robot's left: at theta = 0 (facing +col) left is toward row 0
    left = polygon_at(np.array([[0.0, 1.0]]), 0.0, 0.0, 0.0)[0]
    np.testing.assert_allclose(left, [0.0, -1.0], atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.sampled_from([RECT, TRIANGLE, ELL]), st.integers(0, 70 * SUB), st.integers(0, 70 * SUB),
       st.integers(0, 10_000), st.sampled_from([(1, 0, 0), (0, 1, 0), (1, 1, 0), (1, -1, 0),
                                                (0, 0, 1), (0, 0, -1)]))
def test_every_lattice_motion_between_free_poses_is_collision_free(shape, ix, iy, k, move):
    """The margin's promise, checked by code that shares nothing with the planner.

    Wherever both end poses of one lattice step (a translation or one heading
    step) are free for the planner, the independent checker finds no collision
    anywhere along the interpolated motion.
    """
    free = three_rooms()
    cs = ConfigurationSpace(free, shape)
    k %= cs.fp.K
    dx, dy, dk = move
    a, b = (ix, iy, k), (ix + dx, iy + dy, (k + dk) % cs.fp.K)
    if not (cs.lattice_free(*a) and cs.lattice_free(*b)):
        return
    xs = [a[0] / SUB, b[0] / SUB]
    ys = [a[1] / SUB, b[1] / SUB]
    th = [cs.fp.theta(a[2]), cs.fp.theta(b[2])]
    assert check_motion(~free, shape.outline(), xs, ys, th) == []


def test_footprint_clearance_by_hand():
    # a 4 x 2 rectangle facing +col with its centre at (5, 5) in a 11 x 11 room whose
    # outer ring is wall: it spans cols 3..7 and rows 4..6; the nearest walls are the
    # squares of col 0 / row 0 (edges at 0.5) and col 10 / row 10 (edges at 9.5)
    free = np.zeros((11, 11), bool)
    free[1:10, 1:10] = True
    rect = Shape("rectangle", length=4, width=2).outline()
    got = footprint_clearance(free, rect, np.array([5.0]), np.array([5.0]), np.array([0.0]))
    assert abs(got - 2.5) < 1e-12                   # 3 - 0.5 (cols) < 4 - 0.5 (rows)
    # touching a wall square is clearance 0
    got = footprint_clearance(free, rect, np.array([2.5]), np.array([5.0]), np.array([0.0]))
    assert got == 0.0
    assert MARGIN > 0
