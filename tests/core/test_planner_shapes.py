"""Shaped robots (seed §7) planned end to end: doors, corners, statuses, no collision.

Every reached path is checked by tests/shape_checker.py, which shares no code
with the planner: poses and finely interpolated motions against closed squares.
"""

from __future__ import annotations

import numpy as np
import pytest

from fluidplan import gallery
from fluidplan.core.grid import wrap_degrees
from fluidplan.core.path import Status
from fluidplan.core.planner import plan
from fluidplan.core.problem import Robot
from fluidplan.core.shapes import Shape
from fluidplan.core.shapes.footprint import Lattice, footprint_clearance
from tests.builders import solved_on, three_rooms
from tests.shape_checker import check_motion

RECT = Shape("rectangle", length=10, width=3)
TRIANGLE = Shape("polygon", points=[[-3, -2], [4, 0], [-3, 2]])
ELL = Shape("polygon", points=[[-4, -1.5], [4, -1.5], [4, 1.5], [-1, 1.5], [-1, 4], [-4, 4]])
BIG = Shape("rectangle", length=9, width=8)
SHAPES = {"rectangle 10x3": RECT, "triangle": TRIANGLE, "L-shape": ELL}


def assert_collision_free(free, path):
    problems = check_motion(~free, path.shape.outline(), path.x, path.y, path.theta)
    assert problems == [], problems[:3]


# -- acceptance: doors, corners, the big rectangle --------------------------------------

@pytest.fixture(scope="module")
def rooms_potential():
    free = three_rooms()
    return free, solved_on(free, (60, 60), shapes=[RECT, TRIANGLE, ELL, BIG])


@pytest.mark.parametrize("name", list(SHAPES))
def test_shapes_pass_doors_by_turning(rooms_potential, name):
    free, pot = rooms_potential
    # facing up in room A: the door to B is in a vertical wall
    (p,) = plan(pot, [Robot(name, 12.0, 20.0, 90.0, SHAPES[name])])
    assert p.status == Status.REACHED, p.info
    assert_collision_free(free, p)
    turn = np.abs(wrap_degrees(np.diff(p.theta))).sum()
    assert turn >= 90.0                              # it had to turn to get through
    # every pose between the start and the goal is a lattice pose: it keeps the margin
    margin = Lattice.for_radius(SHAPES[name].circumradius).margin
    inner = footprint_clearance(free, SHAPES[name].outline(), p.x[1:-1], p.y[1:-1],
                                p.theta[1:-1])
    assert inner >= margin - 1e-9 and p.min_clearance > 0
    assert p.x.size == p.theta.size == p.speed.size == p.time.size


@pytest.mark.parametrize("name", list(SHAPES))
def test_shapes_turn_the_corner_of_an_l_corridor(name):
    free = gallery.l_corridor(96, width=9)
    rows, cols = np.nonzero(free)
    top = (int(rows.min()) + 6, int(cols[rows == rows.min()].mean()))   # end of the vertical arm
    right = (int(rows[cols == cols.max()].mean()), int(cols.max()) - 6)  # end of the other arm
    robot = Robot(name, float(right[1]), float(right[0]), None, SHAPES[name])
    (p,) = plan(solved_on(free, top, robots=[robot]), [robot])
    assert p.status == Status.REACHED, p.info
    assert_collision_free(free, p)


def test_big_rectangle_gets_a_clear_status(rooms_potential):
    _, pot = rooms_potential
    (p,) = plan(pot, [Robot("big", 19.0, 19.0, 0.0, BIG)])
    assert p.status == Status.UNREACHABLE
    # it fits in rooms A and C but no door: the goal's region of its space is C alone
    assert p.reason == ("start and goal not connected in the configuration space: the robot "
                        "fits in no heading somewhere between them")


def test_start_pose_in_collision_is_no_feasible_pose(rooms_potential):
    _, pot = rooms_potential
    # centre free, but facing along x the 10-long body reaches into the wall
    (p,) = plan(pot, [Robot("stuck", 5.0, 20.0, 0.0, RECT)])
    assert p.status == Status.NO_FEASIBLE_POSE
    (q,) = plan(pot, [Robot("corner", 4.0, 4.0, None, RECT)])
    assert q.status == Status.NO_FEASIBLE_POSE
    assert q.reason == "no collision-free heading at the start"
    assert p.reason == "the footprint at the start pose overlaps an obstacle"


def test_robots_of_different_shapes_share_one_potential(rooms_potential):
    free, pot = rooms_potential
    robots = [Robot("point", 10.0, 10.0), Robot("rect", 12.0, 20.0, 90.0, RECT),
              Robot("tri", 20.0, 25.0, 0.0, TRIANGLE), Robot("big", 19.0, 19.0, 0.0, BIG)]
    paths = plan(pot, robots)
    assert [p.status for p in paths] == [Status.REACHED, Status.REACHED, Status.REACHED,
                                         Status.UNREACHABLE]
    for p in paths[1:3]:
        assert_collision_free(free, p)
    # each shape was solved on its own configuration space, the point robot on the map
    for shape in (RECT, TRIANGLE, BIG):
        space = pot.space(shape)
        assert space is not None and space.potential is not None
        assert (space.cfree <= free).all() and space.cfree.sum() < free.sum()
        assert np.isfinite(space.potential.phi).sum() <= space.cfree.sum()
