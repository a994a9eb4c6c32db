"""Footprints on the pose lattice, against the independent checker (tests/shape_checker.py)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from fluidplan.core.shapes import Shape
from fluidplan.core.shapes.cspace import ConfigurationSpace
from fluidplan.core.shapes.footprint import (
    MIN_MARGIN,
    Footprint,
    Lattice,
    cells_touching,
    cells_touching_many,
    footprint_clearance,
    inscribed_radius,
    polygon_at,
    polygon_square_distance,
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
    fp = Footprint(shape, Lattice(sub=1, headings=8, margin=MIN_MARGIN))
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


_CS: dict = {}


@settings(max_examples=60, deadline=None)
@given(st.sampled_from([RECT, TRIANGLE, ELL]), st.integers(0, 140), st.integers(0, 140),
       st.integers(0, 10_000), st.sampled_from([(1, 0, 0), (0, 1, 0), (1, 1, 0), (1, -1, 0),
                                                (0, 0, 1), (0, 0, -1)]))
def test_every_lattice_motion_between_free_poses_is_collision_free(shape, ix, iy, k, move):
    """The margin's promise, checked by code that shares nothing with the planner.

    Wherever both end poses of one lattice step (a translation or one heading
    step) are free for the planner, the independent checker finds no collision
    anywhere along the interpolated motion.
    """
    free = three_rooms()
    cs = _CS.setdefault(shape.key, ConfigurationSpace(free, shape))
    k %= cs.fp.K
    dx, dy, dk = move
    sub = cs.fp.sub
    a, b = (ix, iy, k), (ix + dx, iy + dy, (k + dk) % cs.fp.K)
    if not (cs.lattice_free(*a) and cs.lattice_free(*b)):
        return
    xs = [a[0] / sub, b[0] / sub]
    ys = [a[1] / sub, b[1] / sub]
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


def test_polygon_square_distance_by_hand():
    # a unit-high sliver crossing a square without a vertex in it or its centre inside it
    sliver = np.array([[-5.0, 0.2], [5.0, 0.2], [5.0, 0.4], [-5.0, 0.4]])
    assert polygon_square_distance(sliver, np.array([0.0]), np.array([0.0]))[0] == 0.0
    # a triangle whose corner region covers the square's corner only
    tri = np.array([[0.3, 0.3], [3.0, 0.3], [0.3, 3.0]])
    assert polygon_square_distance(tri, np.array([0.0]), np.array([0.0]))[0] == 0.0
    # apart: vertex (2, 0.2) of the box to the square [-0.5, 0.5]^2 is 1.5 away
    box = np.array([[2.0, -0.2], [3.0, -0.2], [3.0, 0.2], [2.0, 0.2]])
    assert abs(polygon_square_distance(box, np.array([0.0]), np.array([0.0]))[0] - 1.5) < 1e-12
    # a square corner (0.5, 0.5) to the edge x + y = 2 of a triangle: 1 / sqrt(2)
    far = np.array([[2.0, 0.0], [3.0, 0.0], [0.0, 3.0], [0.0, 2.0]])
    got = polygon_square_distance(far, np.array([0.0]), np.array([0.0]))[0]
    assert abs(got - 1.0 / np.sqrt(2.0)) < 1e-12


def test_inscribed_radius_by_hand():
    assert inscribed_radius(Shape("rectangle", length=10, width=4).outline()) == 2.0
    # the triangle's nearest edge runs from (-3, -2) to (4, 0): 8 / sqrt(53) from the origin
    assert abs(inscribed_radius(TRIANGLE.outline()) - 8.0 / np.sqrt(53.0)) < 1e-12
    # an outline that does not hold its origin has none
    assert inscribed_radius(np.array([[1.0, 1.0], [2.0, 1.0], [2.0, 2.0]])) == 0.0


def test_lattice_motions_are_covered_by_the_margin():
    """The margin bounds how far a point moves in half a step, for every lattice."""
    for r in (0.5, 2.0, 5.2, 10.0, 16.7, 40.0):
        lat = Lattice.for_radius(r)
        half_translation = np.sqrt(2.0) / (2 * lat.sub)
        half_rotation = 2 * r * np.sin(np.pi / (2 * lat.headings))
        assert half_translation <= lat.margin + 1e-12 and half_rotation <= lat.margin + 1e-12
        assert lat.margin >= MIN_MARGIN and lat.headings % 8 == 0


def test_the_rasters_of_many_poses_at_once_are_each_pose_s_own():
    # axis-aligned edges (no clip along one axis), a concave outline, a near-circle, and a
    # spread of offsets and headings in one batch, against cells_touching pose by pose
    rng = np.random.default_rng(5)
    for shape in (Shape("rectangle", length=3.0, width=1.2),
                  Shape("polygon", points=[[-2, -1], [2, -1], [2, 1], [-0.5, 1], [-0.5, 0],
                                           [-2, 0]]),
                  Shape("circle", radius=1.7)):
        outline = shape.outline()
        poses = [(0.0, 0.0, 0.0), (0.25, 0.5, 90.0), (0.75, 0.25, 45.0)] + [
            (float(x), float(y), float(t)) for x, y, t in
            zip(rng.uniform(-1, 1, 20), rng.uniform(-1, 1, 20), rng.uniform(0, 360, 20),
                strict=True)]
        polys = np.stack([polygon_at(outline, x, y, t) for x, y, t in poses])
        for half in (0.5, 0.7):
            got = cells_touching_many(polys, half)
            assert len(got) == len(poses)
            for poly, cells in zip(polys, got, strict=True):
                assert np.array_equal(cells, cells_touching(poly, half))
