"""A solution: every potential the planner needs for one map and goal, solved once.

The point-robot potential is solved on the map's free cells.  Each robot shape
gets its own potential, solved on its configuration space (the cells where it
fits in some heading, DESIGN-NOTES §5), so the flow never leads it into a gap it
cannot pass.  Both are stages of :func:`solve`; planning reads a solution and
only traces (``plan --reuse`` never solves).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .grid import Frame, OccupancyGrid
from .potential import Potential, solve_potential
from .problem import Problem, SolverOptions
from .shapes.cspace import ConfigurationSpace, CspaceTables
from .shapes.shape import Shape

__all__ = ["ShapeSpace", "Solution", "solve", "solve_shape"]


@dataclass(frozen=True, eq=False)
class ShapeSpace:
    """A robot shape's configuration space on the map, and the potential solved on it.

    ``cfree`` holds the cells where the robot fits in some heading and sub-cell
    offset, ``tables`` which lattice poses are free (``None`` for a shape wider
    than the map).  ``potential`` is ``None`` when no goal cell lies in
    ``cfree``; ``reason`` then says so.
    """

    shape: Shape
    cfree: np.ndarray
    potential: Potential | None
    reason: str = ""
    tables: CspaceTables | None = None


@dataclass(frozen=True, eq=False)
class Solution:
    """The point-robot potential and one :class:`ShapeSpace` per robot shape (by ``Shape.key``)."""

    point: Potential
    shapes: dict[tuple, ShapeSpace] = field(default_factory=dict)
    #: The point robots' radius (cells): ``point`` is solved where a disc of it fits.
    radius: float = 0.0

    @property
    def grid(self) -> OccupancyGrid:
        return self.point.grid

    @property
    def frame(self) -> Frame:
        return self.point.frame

    def space(self, shape: Shape) -> ShapeSpace | None:
        """The configuration space solved for ``shape``, or ``None`` if it was not."""
        return self.shapes.get(shape.key)


def solve_shape(point: Potential, shape: Shape, *, solver: SolverOptions | None = None,
                callback=None) -> ShapeSpace:
    """The configuration space of ``shape`` on ``point``'s map, and its potential."""
    cs = ConfigurationSpace(point.grid.free, shape)
    cfree = cs.cfree
    tables = None if cs.too_big else cs.tables
    sinks = tuple(s for s in point.sinks if cfree[s.cell])
    if not sinks:
        return ShapeSpace(shape, cfree, None, "the robot fits in no heading at the goal", tables)
    problem = Problem(grid=point.grid.with_free(cfree), frame=point.frame, sinks=sinks,
                      source_model="distributed")
    return ShapeSpace(shape, cfree, solve_potential(problem, solver=solver, callback=callback),
                      tables=tables)


def solve(problem: Problem, *, solver: SolverOptions | None = None, callback=None,
          shapes=()) -> Solution:
    """Solve the fluid model of ``problem`` (seed §1, §6) for every robot it holds.

    The point potential, then the configuration space and potential of each
    distinct shape among ``problem.robots`` and ``shapes``.
    """
    opts = solver or problem.solver
    point = solve_potential(problem, solver=opts, callback=callback)
    spaces: dict[tuple, ShapeSpace] = {}
    for shape in [r.shape for r in problem.robots if r.shape is not None] + list(shapes):
        if shape.key not in spaces:
            spaces[shape.key] = solve_shape(point, shape, solver=opts, callback=callback)
    return Solution(point, spaces)
