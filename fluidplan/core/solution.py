"""A solution: every potential the planner needs for one map and goal, solved once.

The point-robot potential is solved on the cells where a point robot fits:
every free cell, or, for robots of a radius ``R``, the cells that hold a point
of the half-cell lattice more than ``R`` from every wall (a disc's
configuration space, :func:`disc_space`: the centre, or a corner or edge
midpoint of the cell where a passage is too narrow for its centres).  Each robot
shape gets its own potential, solved on its configuration space (the cells
where it fits in some heading, DESIGN-NOTES §5; a circle is a disc), so the
flow never leads it into a gap it cannot pass.  All of them are stages of
:func:`solve`; planning reads a solution and only traces (``plan --reuse``
never solves).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import ModelError
from .clearance import lattice_field
from .grid import Frame, OccupancyGrid
from .potential import Potential, solve_potential
from .problem import Problem, SolverOptions
from .shapes.cspace import ConfigurationSpace, CspaceTables
from .shapes.shape import Shape

__all__ = ["ShapeSpace", "Solution", "solve", "solve_shape", "disc_space", "centre_space"]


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
    """The point-robot potential and one :class:`ShapeSpace` per robot shape (by ``Shape.key``).

    ``radius`` (cells) is the point robots': ``point`` is solved where a disc of
    it fits, on the map ``map_grid`` (``point.grid`` when the radius is 0).
    """

    point: Potential
    shapes: dict[tuple, ShapeSpace] = field(default_factory=dict)
    radius: float = 0.0
    map_grid: OccupancyGrid | None = None

    @property
    def grid(self) -> OccupancyGrid:
        """The map as loaded."""
        return self.map_grid if self.map_grid is not None else self.point.grid

    @property
    def frame(self) -> Frame:
        return self.point.frame

    def space(self, shape: Shape) -> ShapeSpace | None:
        """The configuration space solved for ``shape``, or ``None`` if it was not."""
        return self.shapes.get(shape.key)


#: How far below the radius a gate point's exact clearance may be (cells): the float
#: tolerance of the clearance queries (:data:`.collision.EPS`), no more.  A gate keeps the
#: radius *closed*: the disc passes a passage exactly twice its radius wide, touching both
#: walls, as the reference optimum of the length bench does; the path through it is written
#: exactly (gates are on the half-cell lattice, which paths.csv's decimals hold), see
#: :class:`.tracing.DiscRoute`.
GATE_TOLERANCE = 1e-9


def disc_space(lattice: np.ndarray, radius: float) -> np.ndarray:
    """The cells where a disc of ``radius`` fits, from the exact clearance of the half-cell
    lattice (:func:`~.clearance.lattice_field`).

    A cell is in when its centre keeps more than the radius (touching a wall counts as
    meeting it, as for every start and goal pose), or when a point of its boundary on the
    lattice (a corner or an edge midpoint) keeps at least the radius (to
    :data:`GATE_TOLERANCE`).  The second kind are *gates*: a passage the exact disc passes
    with less than a cell to spare may hold no cell centre that keeps the radius on its way
    through, but its narrowest point, the midpoint of the two nearest points of the walls on
    either side (corners or feet of perpendiculars, on the lattice), is a lattice point.
    Without gates such a passage is closed to the disc's potential, and the disc goes the
    long way round or is told the goal is unreachable.
    """
    h, w = (lattice.shape[0] - 1) // 2, (lattice.shape[1] - 1) // 2
    out = centre_space(lattice, radius)
    need = radius - GATE_TOLERANCE
    for di in range(3):
        for dj in range(3):
            if (di, dj) != (1, 1):
                out |= lattice[di:di + 2 * h:2, dj:dj + 2 * w:2] >= need
    return out


def centre_space(lattice: np.ndarray, radius: float) -> np.ndarray:
    """The cells whose centre keeps more than ``radius``: where a disc may start or end."""
    return lattice[1::2, 1::2] > radius


def solve_shape(grid: OccupancyGrid, point: Potential, shape: Shape, *,
                solver: SolverOptions | None = None, callback=None,
                clearance: np.ndarray | None = None) -> ShapeSpace:
    """The configuration space of ``shape`` on the map ``grid``, and its potential.

    A circle's space is a disc's (from ``clearance``, the exact clearance of the
    half-cell lattice, :func:`~.clearance.lattice_field`); other shapes get their pose
    lattice's tables.
    """
    ends = None
    if shape.kind == "circle":
        lat = lattice_field(grid.free) if clearance is None else clearance
        cfree = disc_space(lat, shape.radius)
        ends = centre_space(lat, shape.radius)
        tables = None
    else:
        cs = ConfigurationSpace(grid.free, shape)
        cfree = cs.cfree
        tables = None if cs.too_big else cs.tables
    sinks = tuple(s for s in point.sinks if (cfree if ends is None else ends)[s.cell])
    if not sinks:
        return ShapeSpace(shape, cfree, None, "the robot fits in no heading at the goal", tables)
    problem = Problem(grid=grid.with_free(cfree), frame=point.frame, sinks=sinks,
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
    grid = problem.grid
    wanted = [r.shape for r in problem.robots if r.shape is not None] + list(shapes)
    clearance = None
    if problem.robot_radius > 0 or any(s.kind == "circle" for s in wanted):
        clearance = lattice_field(grid.free)
    point_problem = problem
    if problem.robot_radius > 0:
        cfree = disc_space(clearance, problem.robot_radius)
        ends = centre_space(clearance, problem.robot_radius)
        off = [s for s in problem.sinks if not ends[s.cell]]
        if off:
            raise ModelError(f"the goal is closer than the robot radius to a wall: a disc of "
                             f"radius {problem.robot_radius:g} cells does not fit there",
                             key="robot.radius", value=problem.robot_radius)
        point_problem = replace(problem, grid=grid.with_free(cfree))
    point = solve_potential(point_problem, solver=opts, callback=callback)
    spaces: dict[tuple, ShapeSpace] = {}
    for shape in wanted:
        if shape.key not in spaces:
            spaces[shape.key] = solve_shape(grid, point, shape, solver=opts, callback=callback,
                                            clearance=clearance)
    return Solution(point, spaces, radius=problem.robot_radius,
                    map_grid=grid if problem.robot_radius > 0 else None)
