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

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import ModelError
from .clearance import lattice_field
from .grid import Frame, OccupancyGrid, cell_of
from .potential import Potential, solve_potential
from .problem import Endpoint, Problem, SolverOptions
from .shapes.cspace import ConfigurationSpace, CspaceTables
from .shapes.shape import Shape

__all__ = ["ShapeSpace", "Solution", "solve", "solve_shape", "disc_space", "centre_space",
           "snap_goal", "same_goal", "shape_space", "NOT_SOLVED"]

def same_goal(a, b) -> bool:
    """Whether two goals ``(x, y)`` (grid frame) are the same goal: in the same cell (the
    solver sees cells, so one solve serves both)."""
    return cell_of(float(a[0]), float(a[1])) == cell_of(float(b[0]), float(b[1]))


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
    #: What another goal's solve reuses (not saved): where a disc may end (the centres
    #: keeping its radius; ``None`` for other shapes: ``cfree``) and the grid of ``cfree``.
    ends: np.ndarray | None = field(default=None, repr=False)
    cgrid: OccupancyGrid | None = field(default=None, repr=False)

    @property
    def sink(self) -> Endpoint | None:
        """The strongest sink of the shape's potential (``None`` when it was not solved)."""
        if self.potential is None:
            return None
        return min(self.potential.sinks, key=lambda e: e.rate)


@dataclass(frozen=True, eq=False)
class Solution:
    """The point-robot potential and one :class:`ShapeSpace` per robot shape (by ``Shape.key``).

    ``radius`` (cells) is the point robots': ``point`` is solved where a disc of
    it fits, on the map ``map_grid`` (``point.grid`` when the radius is 0).

    One solution is one goal.  The solutions of the other goals solved on the
    same map (robots' own goals) are its ``alternates``; :meth:`for_goal` finds
    the one of a goal.  ``requested`` is the goal as asked when a goal
    tolerance moved the sink off it (``None``: the sink is the goal asked for),
    ``tolerance`` that tolerance (cells).  ``goal_theta`` is the heading (grid
    degrees) asked for at this goal (``solve --goal X,Y,YAW``), which a robot
    heading here without a goal heading of its own ends in (``None``: none).
    """

    point: Potential
    shapes: dict[tuple, ShapeSpace] = field(default_factory=dict)
    radius: float = 0.0
    map_grid: OccupancyGrid | None = None
    alternates: tuple[Solution, ...] = ()
    requested: tuple[float, float] | None = None
    tolerance: float = 0.0
    goal_theta: float | None = None

    @property
    def goal(self) -> tuple[float, float]:
        """The goal this solution was solved for, as asked (grid frame): the requested
        point, else its strongest sink."""
        if self.requested is not None:
            return self.requested
        s = min(self.point.sinks, key=lambda e: e.rate)
        return (s.x, s.y)

    @property
    def by_goal(self) -> tuple[Solution, ...]:
        """This solution and its alternates: one per goal solved."""
        return (self,) + tuple(self.alternates)

    def for_goal(self, goal) -> Solution | None:
        """The solution of ``goal`` (grid ``(x, y)``; ``None``: this one's own), or ``None``
        when that goal was not solved.  A goal matches the point asked for or, when there
        is one sink, that sink."""
        if goal is None:
            return self
        for sol in self.by_goal:
            if sol.requested is not None and same_goal(sol.requested, goal):
                return sol
            sinks = sol.point.sinks
            if sol.requested is None and len(sinks) == 1 and same_goal(
                    (sinks[0].x, sinks[0].y), goal):
                return sol
        return None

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
                clearance: np.ndarray | None = None, base: ShapeSpace | None = None,
                goal=None, tolerance: float = 0.0) -> ShapeSpace:
    """The configuration space of ``shape`` on the map ``grid``, and its potential.

    A circle's space is a disc's (from ``clearance``, the exact clearance of the
    half-cell lattice, :func:`~.clearance.lattice_field`); other shapes get their pose
    lattice's tables.  ``base``, a space of the same shape solved for another goal,
    gives them instead (they do not depend on the goal).  With a ``tolerance``
    (cells) and the goal ``goal`` asked for, a goal where the robot does not fit
    moves to the nearest cell within it where it does (:func:`snap_goal`).
    """
    base = base if base is not None else shape_space(grid, shape, clearance)
    cfree, tables, cgrid, ends = base.cfree, base.tables, base.cgrid, base.ends
    fits = cfree if ends is None else ends
    sinks = tuple(s for s in point.sinks if fits[s.cell])
    if not sinks and tolerance > 0 and goal is not None:
        moved = snap_goal(fits, goal, tolerance)
        if moved is not None:
            sinks = (Endpoint(moved[0], moved[1], -1.0),)
    if not sinks:
        why = "the robot fits in no heading at the goal"
        if tolerance > 0:
            why += " nor anywhere within the goal tolerance"
        return _space(shape, cfree, None, why, tables, ends, cgrid)
    problem = Problem(grid=cgrid, frame=point.frame, sinks=sinks, source_model="distributed")
    return _space(shape, cfree, solve_potential(problem, solver=solver, callback=callback),
                  "", tables, ends, cgrid)


#: The reason of a shape's space in the solution of a goal no robot of that shape heads to:
#: its configuration space is there (it does not depend on the goal), its potential is not.
NOT_SOLVED = "not solved for this goal (no robot of this shape heads to it)"


def shape_space(grid: OccupancyGrid, shape: Shape, clearance: np.ndarray | None = None
                ) -> ShapeSpace:
    """The goal-independent half of :func:`solve_shape`: the configuration space of
    ``shape`` (its cells, lattice tables, where a disc may end, its grid), no potential."""
    if shape.kind == "circle":
        lat = lattice_field(grid.free) if clearance is None else clearance
        cfree = disc_space(lat, shape.radius)
        ends = centre_space(lat, shape.radius)
        tables = None
    else:
        cs = ConfigurationSpace(grid.free, shape)
        cfree, ends = cs.cfree, None
        tables = None if cs.too_big else cs.tables
    return ShapeSpace(shape, cfree, None, NOT_SOLVED, tables, ends=ends,
                      cgrid=grid.with_free(cfree))


def _space(shape, cfree, potential, reason, tables, ends, cgrid) -> ShapeSpace:
    if cgrid is None and potential is not None:
        cgrid = potential.grid
    return ShapeSpace(shape, cfree, potential, reason, tables, ends=ends, cgrid=cgrid)


def snap_goal(space: np.ndarray, goal, tolerance: float) -> tuple[float, float] | None:
    """The goal ``(x, y)`` (grid frame) if its cell is in ``space``, else the centre of the
    nearest cell of ``space`` within ``tolerance`` (cells) of it (ties: the lower row, then
    column), else ``None``."""
    x, y = float(goal[0]), float(goal[1])
    h, w = space.shape
    r, c = cell_of(x, y)
    if 0 <= r < h and 0 <= c < w and space[r, c]:
        return x, y
    t = float(tolerance)
    r0, r1 = max(int(math.floor(y - t)), 0), min(int(math.ceil(y + t)), h - 1)
    c0, c1 = max(int(math.floor(x - t)), 0), min(int(math.ceil(x + t)), w - 1)
    if r0 > r1 or c0 > c1:
        return None
    rr, cc = np.nonzero(space[r0:r1 + 1, c0:c1 + 1])
    if rr.size == 0:
        return None
    rr, cc = rr + r0, cc + c0
    d = np.hypot(cc - x, rr - y)
    ok = d <= t
    if not ok.any():
        return None
    rr, cc, d = rr[ok], cc[ok], d[ok]
    best = np.lexsort((cc, rr, d))[0]
    return float(cc[best]), float(rr[best])


def solve(problem: Problem, *, solver: SolverOptions | None = None, callback=None,
          shapes=(), goals=(), on_goal=None) -> Solution:
    """Solve the fluid model of ``problem`` (seed §1, §6) for every robot and goal it holds.

    The point potential, then the configuration space and potential of each
    distinct shape among ``problem.robots`` and ``shapes``, for the problem's
    sinks and then for every other goal: the robots' own goals and ``goals``
    (grid ``(x, y)``).  What does not depend on the goal is built once: the
    clearance, the spaces of the discs and shapes, their grids and graphs, and
    the multigrid hierarchy of each (:func:`.solvers.multigrid.reuse_hierarchies`).
    The other goals' solutions are the first's ``alternates``.  ``on_goal(i, n)``,
    if given, is called before the solve of goal ``i`` of ``n``.
    """
    from .solvers.multigrid import reuse_hierarchies

    opts = solver or problem.solver
    grid = problem.grid
    wanted = [r.shape for r in problem.robots if r.shape is not None] + list(shapes)
    extra: list[tuple[float, float]] = []
    for g in [r.goal for r in problem.robots if r.goal is not None] + [tuple(g) for g in goals]:
        if not any(same_goal(g, h) for h in extra):
            extra.append((float(g[0]), float(g[1])))
    default = _default_goal(problem)
    extra = [g for g in extra if default is None or not same_goal(g, default)]
    if extra and problem.source_model == "point" and problem.sources:
        raise ModelError("explicit 'sources' balance the scenario's sinks only; robots with "
                         "their own goals need source_model: distributed", key="sources")
    clearance = None
    if problem.robot_radius > 0 or any(s.kind == "circle" for s in wanted):
        clearance = lattice_field(grid.free)
    space = ends = None
    point_grid = grid
    if problem.robot_radius > 0:
        space = disc_space(clearance, problem.robot_radius)
        ends = centre_space(clearance, problem.robot_radius)
        point_grid = grid.with_free(space)
    tol = problem.goal_tolerance
    bases: dict[tuple, ShapeSpace] = {}
    for shape in wanted:            # built once: a configuration space has no goal
        if shape.key not in bases:
            bases[shape.key] = shape_space(grid, shape, clearance)
    out: list[Solution] = []
    with reuse_hierarchies():
        jobs = [(problem.sinks, default)] + [((Endpoint(x, y, -1.0),), (x, y)) for x, y in extra]
        for i, (sinks, goal) in enumerate(jobs):
            if on_goal is not None:
                on_goal(i, len(jobs))
            sinks, requested = _placed_sinks(problem, sinks, grid.free if ends is None
                                             else ends, tol)
            # the robots heading to this goal (the point model's default sources)
            robots = tuple(r for r in problem.robots
                           if (r.goal is None and i == 0)
                           or (r.goal is not None and goal is not None
                               and same_goal(r.goal, goal)))
            point_problem = replace(problem, grid=point_grid, sinks=sinks, robots=robots)
            point = solve_potential(point_problem, solver=opts, callback=callback)
            # a shape's potential for the goals its robots head to (every shape asked for
            # by ``shapes``: the default goal's); its space alone for the others
            mine = {r.shape.key for r in robots if r.shape is not None}
            if i == 0:
                mine |= {sh.key for sh in shapes}
            spaces = {key: (solve_shape(grid, point, base.shape, solver=opts,
                                        callback=callback, base=base, goal=goal,
                                        tolerance=tol) if key in mine else base)
                      for key, base in bases.items()}
            out.append(Solution(point, spaces, radius=problem.robot_radius,
                                map_grid=grid if problem.robot_radius > 0 else None,
                                requested=requested, tolerance=tol))
    return replace(out[0], alternates=tuple(out[1:]))


def _default_goal(problem: Problem) -> tuple[float, float] | None:
    """The problem's own goal: its one sink's point (``None`` for several sinks)."""
    if len(problem.sinks) != 1:
        return None
    return (problem.sinks[0].x, problem.sinks[0].y)


def _placed_sinks(problem: Problem, sinks, fits: np.ndarray, tol: float):
    """The sinks to solve for, and the goal as asked when a tolerance moved it (else None).

    A sink where the point robots do not fit (on an obstacle; for a radius, closer than it
    to a wall) moves to the nearest cell within the tolerance where they do; without one,
    or with none within it, it is an error."""
    out = []
    requested = None
    for s in sinks:
        if _on(fits, s.cell) and fits[s.cell]:
            out.append(s)
            continue
        moved = snap_goal(fits, (s.x, s.y), tol) if tol > 0 else None
        if moved is None:
            where = (f"a disc of radius {problem.robot_radius:g} cells does not fit there"
                     if problem.robot_radius > 0 else "it lies on an obstacle")
            within = f" nor within the goal tolerance of {tol:g} cells" if tol > 0 else ""
            if problem.robot_radius > 0:
                raise ModelError(f"the goal is closer than the robot radius to a wall: "
                                 f"{where}{within}", key="robot.radius",
                                 value=problem.robot_radius)
            raise ModelError(f"the goal (cell col={s.cell[1]}, row={s.cell[0]}) cannot be "
                             f"reached: {where}{within}", key="goal", value=[s.x, s.y])
        out.append(Endpoint(moved[0], moved[1], s.rate))
        requested = (s.x, s.y) if len(sinks) == 1 else None
    return tuple(out), requested


def _on(mask: np.ndarray, cell) -> bool:
    r, c = cell
    return 0 <= r < mask.shape[0] and 0 <= c < mask.shape[1]
