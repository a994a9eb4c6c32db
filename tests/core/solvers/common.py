"""Small builders shared by the solver tests (maps from the gallery, right-hand sides)."""

from __future__ import annotations

import numpy as np

from fluidplan import gallery
from fluidplan.core.grid import Frame, OccupancyGrid
from fluidplan.core.laplacian import grid_graph
from fluidplan.core.problem import Endpoint, Problem

FAMILIES = sorted(gallery.FAMILIES)


def graph(family, size=96, seed=3):
    """The free-cell graph of a generated map."""
    return grid_graph(gallery.FAMILIES[family](size, size, seed))


def rhs(n, sink=None):
    """The distributed emission: every node emits 1/n, one node (the middle) drains 1."""
    f = np.full(n, 1.0 / n)
    f[n // 2 if sink is None else sink] -= 1.0
    return f


def problem(free, goal_rc, **kw) -> Problem:
    """A one-sink problem on ``free`` in the grid frame, the goal given as (row, col)."""
    grid = OccupancyGrid.from_free(free)
    r, c = goal_rc
    return Problem(grid=grid, frame=Frame.for_grid(grid), sinks=(Endpoint(c, r, -1.0),), **kw)


def middle_free_cell(free):
    cells = np.argwhere(free)
    return tuple(int(v) for v in cells[len(cells) // 2])
