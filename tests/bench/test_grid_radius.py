"""The robot radius of the length bench's grid rows (fluidplan.bench.robots.grid_radius).

The clearances here come from :func:`tests.helpers.path_clearance` (a loop over the
blocked squares), not from the bench's or the planner's clearance code.
"""

from __future__ import annotations

import numpy as np

from fluidplan import gallery
from fluidplan.api import plan
from fluidplan.bench.robots import GRID_RADIUS, grid_radius
from fluidplan.core.path import Status
from fluidplan.core.problem import PlannerOptions
from tests.builders import robots_at, solved_on
from tests.helpers import path_clearance


def _centres(free):
    cc = np.zeros(free.shape)
    for r, c in np.argwhere(free):
        cc[r, c] = path_clearance(free, [float(c)], [float(r)])
    return cc


def test_a_map_that_holds_the_radius_keeps_it():
    free = np.ones((12, 12), bool)
    free[5, 2:9] = False
    assert grid_radius(_centres(free), free) == GRID_RADIUS


def test_a_one_wide_maze_gets_half_what_its_corridors_hold_and_that_disc_plans():
    free = gallery.FAMILIES["maze1"](21, 21, 3)
    cc = _centres(free)
    # corridors one cell wide: their centres keep 0.5, a junction's sqrt(0.5)
    assert np.median(cc[free]) == 0.5 and cc[free].max() < 1.0
    radius = grid_radius(cc, free)
    assert radius == 0.25
    cells = np.argwhere(free)
    goal = tuple(int(v) for v in cells[-1])
    (p,) = plan(solved_on(free, goal, robot_radius=radius),
                robots_at([(float(cells[0][1]), float(cells[0][0]))]),
                planner=PlannerOptions(clearance=0.0))
    assert p.status is Status.REACHED, p.reason
    assert path_clearance(free, np.round(p.x, 3), np.round(p.y, 3)) >= radius - 1e-9
