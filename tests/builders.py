"""The one way tests build problems and solutions (goals are ``(row, col)`` cells here).

Unlike ``tests/helpers.py`` (independent oracles), this module uses the product:
it is the shared shorthand for "this map, a sink at this cell, solved".
"""

from __future__ import annotations

import numpy as np

from fluidplan.core.grid import Frame, OccupancyGrid
from fluidplan.core.potential import Potential
from fluidplan.core.problem import Endpoint, Problem, Robot
from fluidplan.core.solution import Solution, solve

__all__ = ["problem_on", "solved_on", "solution_of_phi", "robots_at", "three_rooms"]


def problem_on(free, goal_cell, *, robots=(), source_model="distributed", frame=None,
               **kwargs) -> Problem:
    """A problem with one sink at the cell ``goal_cell = (row, col)`` of the mask ``free``."""
    grid = OccupancyGrid.from_free(np.asarray(free, dtype=bool))
    r, c = goal_cell
    return Problem(grid=grid, frame=frame or Frame.for_grid(grid),
                   sinks=(Endpoint(float(c), float(r), -1.0),), source_model=source_model,
                   robots=tuple(robots), **kwargs)


def solved_on(free, goal_cell, *, robots=(), shapes=(), **kwargs) -> Solution:
    """:func:`problem_on`, solved for its robots' shapes and ``shapes``."""
    return solve(problem_on(free, goal_cell, robots=robots, **kwargs), shapes=shapes)


def solution_of_phi(phi: np.ndarray, sink_cell) -> Solution:
    """A solution holding a given ``phi`` (NaN = not solved) with its sink at ``sink_cell``."""
    free = np.isfinite(phi)
    grid = OccupancyGrid.from_free(free)
    r, c = sink_cell
    return Solution(Potential(phi=phi, grid=grid, frame=Frame.for_grid(grid),
                              sinks=(Endpoint(float(c), float(r), -1.0),)))


def robots_at(points, prefix: str = "start") -> list[Robot]:
    """Point robots at grid points ``(x, y)`` or ``(x, y, theta)``, named ``start1``, ..."""
    out = []
    for i, p in enumerate(points):
        theta = float(p[2]) if len(p) > 2 and p[2] is not None else None
        out.append(Robot(f"{prefix}{i + 1}", float(p[0]), float(p[1]), theta))
    return out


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
