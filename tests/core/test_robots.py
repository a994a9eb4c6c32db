"""Shaped robots (seed §7): footprints, configuration space, 3-DOF paths, no collision.

Every reached path is checked by tests/shape_checker.py, which shares no code
with the planner: poses and finely interpolated motions against closed squares.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fluidplan import gallery
from fluidplan.core.descent import NO_FEASIBLE_POSE, REACHED, UNREACHABLE, plan
from fluidplan.core.grid import Frame, OccupancyGrid
from fluidplan.core.potential import solve_potential
from fluidplan.core.problem import Endpoint, Problem, Robot, Shape
from fluidplan.core.robots import MARGIN, Footprint, ShapedPlanner, polygon_at
from tests.shape_checker import check_motion, pose_hits, triangulate

RECT = Shape("rectangle", length=10, width=3)
TRIANGLE = Shape("polygon", points=[[-3, -2], [4, 0], [-3, 2]])
ELL = Shape("polygon", points=[[-4, -1.5], [4, -1.5], [4, 1.5], [-1, 1.5], [-1, 4], [-4, 4]])
BIG = Shape("rectangle", length=9, width=8)
SHAPES = {"rectangle 10x3": RECT, "triangle": TRIANGLE, "L-shape": ELL}


def three_rooms() -> np.ndarray:
    """Rooms A | B side by side, C below B; walls 3 thick, doors 6 wide.

    The door A-B is in a vertical wall, the door B-C in a horizontal one, so
    a long robot must turn between them.
    """
    free = np.zeros((74, 74), bool)
    free[3:35, 3:35] = True          # A
    free[3:35, 38:71] = True         # B
    free[38:71, 38:71] = True        # C
    free[17:23, 35:38] = True        # door A-B: 6 wide, through a wall 3 thick
    free[35:38, 49:55] = True        # door B-C
    return free


def potential_for(free, goal_rc):
    grid = OccupancyGrid.from_free(free)
    r, c = goal_rc
    return solve_potential(Problem(grid=grid, frame=Frame.for_grid(grid),
                                   sinks=(Endpoint(float(c), float(r), -1.0),)))


def assert_collision_free(free, path):
    problems = check_motion(~free, path.shape.outline(), path.x, path.y, path.theta)
    assert problems == [], problems[:3]


# -- footprints ---------------------------------------------------------------------------

@settings(max_examples=40, deadline=None)
@given(st.sampled_from(list(SHAPES.values()) + [BIG, Shape("circle", radius=2.5)]),
       st.floats(0, 0.99), st.floats(0, 0.99), st.floats(0, 360))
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


def test_orientation_steps_are_fine_enough():
    fp = Footprint(RECT)
    arc = 2 * math.pi * fp.radius / fp.K
    assert arc <= 2 * MARGIN


# -- configuration space ------------------------------------------------------------------

def test_configuration_space_grows_obstacles_by_what_cannot_pass():
    free = three_rooms()
    planner = ShapedPlanner(free, RECT)
    cfree = planner.cfree
    assert cfree[20, 36]                      # the 10 x 3 robot fits in the door, turned
    assert not cfree[4, 4]                    # but not with its centre in a corner
    big = ShapedPlanner(free, BIG).cfree
    assert big[19, 19] and big[55, 55]        # rooms A and C hold it ...
    assert not big[20, 36] and not big[36, 52]  # ... the doors do not


# -- acceptance: doors, corners, the big rectangle --------------------------------------

@pytest.fixture(scope="module")
def rooms_potential():
    free = three_rooms()
    return free, potential_for(free, (60, 60))


@pytest.mark.parametrize("name", list(SHAPES))
def test_shapes_pass_doors_by_turning(rooms_potential, name):
    free, pot = rooms_potential
    # facing up in room A: the door to B is in a vertical wall
    (p,) = plan(pot, [Robot(name, 12.0, 20.0, 90.0, SHAPES[name])])
    assert p.status == REACHED, p.info
    assert_collision_free(free, p)
    turn = np.abs((np.diff(p.theta) + 180) % 360 - 180).sum()
    assert turn >= 90.0                              # it had to turn to get through
    assert p.min_clearance >= MARGIN - 1e-9
    assert p.x.size == p.theta.size == p.speed.size == p.time.size


@pytest.mark.parametrize("name", list(SHAPES))
def test_shapes_turn_the_corner_of_an_l_corridor(name):
    free = gallery.l_corridor(96, width=9)
    rows, cols = np.nonzero(free)
    top = (int(rows.min()) + 6, int(cols[rows == rows.min()].mean()))   # end of the vertical arm
    right = (int(rows[cols == cols.max()].mean()), int(cols.max()) - 6)  # end of the other arm
    pot = potential_for(free, top)
    (p,) = plan(pot, [Robot(name, float(right[1]), float(right[0]), None, SHAPES[name])])
    assert p.status == REACHED, p.info
    assert_collision_free(free, p)


def test_big_rectangle_gets_a_clear_status(rooms_potential):
    _, pot = rooms_potential
    (p,) = plan(pot, [Robot("big", 19.0, 19.0, 0.0, BIG)])
    assert p.status == UNREACHABLE
    assert "region" in p.info["reason"] or "goal" in p.info["reason"]


def test_start_pose_in_collision_is_no_feasible_pose(rooms_potential):
    _, pot = rooms_potential
    # centre free, but facing along x the 10-long body reaches into the wall
    (p,) = plan(pot, [Robot("stuck", 5.0, 20.0, 0.0, RECT)])
    assert p.status == NO_FEASIBLE_POSE
    (q,) = plan(pot, [Robot("corner", 4.0, 4.0, None, RECT)])
    assert q.status == NO_FEASIBLE_POSE


def test_robots_of_different_shapes_share_one_potential(rooms_potential):
    free, pot = rooms_potential
    robots = [Robot("point", 10.0, 10.0), Robot("rect", 12.0, 20.0, 90.0, RECT),
              Robot("tri", 20.0, 25.0, 0.0, TRIANGLE), Robot("big", 19.0, 19.0, 0.0, BIG)]
    paths = plan(pot, robots)
    assert [p.status for p in paths] == [REACHED, REACHED, REACHED, UNREACHABLE]
    for p in paths[1:3]:
        assert_collision_free(free, p)
    # each shape got its own configuration space
    from fluidplan.core.descent import _shape_key

    for shape in (RECT, TRIANGLE, BIG):
        assert _shape_key(shape) in pot._cspace
