"""The Python API: what the CLI does, as functions, in the map's frame.

>>> import fluidplan
>>> sol = fluidplan.solve_map("tb3_sandbox.yaml", goal=(1.5, 0.5))   # doctest: +SKIP
>>> paths = sol.plan([(-2.0, -0.5), (0.5, 1.5, 1.57)])               # doctest: +SKIP
>>> paths[0].x, paths[0].y, paths[0].theta     # metres, radians     # doctest: +SKIP
>>> paths[0].col, paths[0].row                 # cells, every frame  # doctest: +SKIP
>>> sol.plot(paths)                            # fluidplan[plot]     # doctest: +SKIP
>>> fluidplan.paths_frame(paths)               # fluidplan[pandas]   # doctest: +SKIP
>>> sol.save("potential.npz")                                        # doctest: +SKIP
>>> sol = fluidplan.load_solution("potential.npz")                   # doctest: +SKIP

**Frames.**  A solution has the frame of its map: the *world* frame on a ROS map
(metres, angles in radians counter-clockwise from +x, REP-103), the *grid* frame on a
plain image (cells, ``x`` = column, ``y`` = row down the image, angles in degrees
counter-clockwise on screen), as in the CLI.  Goals and starts given as tuples are in
that frame, and :func:`plan` returns :class:`MapPath` objects whose ``x, y, theta`` are
in it (``frame=`` asks for another) and whose ``col, row`` are cells.
:class:`Robot` objects are always in the grid frame; :func:`robot_at` builds one from
the map's frame (a :class:`Shape` in its units, a heading in its angle unit).
``MapPath.planned`` is the planner's grid-frame result, what :func:`plan` returned
before the frame was explicit.  The CLI's commands parse their options, call these,
and report.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .core.grid import Frame
from .core.path import PlannedPath, Status
from .core.potential import Potential, estimate_solve_bytes, source_term
from .core.problem import Endpoint, PlannerOptions, Problem, Robot, SolverOptions, SpeedOptions
from .core.shapes.shape import Shape
from .core.solution import Solution as _CoreSolution
from .core.solution import snap_goal
from .core.solution import solve as _solve
from .errors import InputError
from .io.maps import LoadedMap, load_map
from .io.potential_npz import load_solution as _load_solution
from .io.potential_npz import save_solution
from .io.scenario import Scenario, check_point_on_map, load_scenario
from .results import MapPath, _frame_like, paths_frame

if TYPE_CHECKING:                    # imported when first used: see __getattr__
    from .core.planner import MissingShapeError, Planner

#: The public API, re-exported by :mod:`fluidplan`.
__all__ = [
    # loading and solving
    "load_map", "load_scenario", "problem_from_map", "solve", "solve_map", "load_solution",
    "save_solution", "check_scenario",
    # planning, in the map's frame
    "plan", "robot_at", "robots_from", "paths_frame",
    # the objects they take and return
    "Solution", "MapPath", "Robot", "Shape", "Frame", "Scenario", "LoadedMap", "Potential",
    "PlannedPath", "Status", "Planner", "MissingShapeError", "PlannerOptions",
    "SpeedOptions", "SolverOptions",
]


def __getattr__(name: str):
    # the planner (and scipy.ndimage, scipy.spatial under it) is imported when first used:
    # ``fluidplan solve`` never plans, and its start-up is part of every solve it times
    if name in ("Planner", "MissingShapeError"):
        from .core import planner

        return getattr(planner, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass(frozen=True, eq=False)
class Solution(_CoreSolution):
    """Every potential the planner needs for one map and goal (what :func:`solve_map`,
    :func:`solve` and :func:`load_solution` return), with the API's methods."""

    def plan(self, starts, **kwargs) -> list[MapPath]:
        """:func:`plan` on this solution."""
        return plan(self, starts, **kwargs)

    def plot(self, paths=(), ax=None, **kwargs):
        """Draw the map, the potential's contours and ``paths`` in the map's frame (metres
        on a ROS map) with matplotlib, and return the axes; see
        :func:`fluidplan.plot.plot_solution` for the options.  Needs
        ``pip install 'fluidplan[plot]'``."""
        from .plot import plot_solution

        return plot_solution(self, paths, ax, **kwargs)

    def save(self, path) -> None:
        """:func:`save_solution` (``potential.npz``)."""
        save_solution(path, self)


def _api_solution(sol: _CoreSolution) -> Solution:
    """The core's solution as the API's (the same fields, and the methods)."""
    if isinstance(sol, Solution):
        return sol
    return Solution(**{f.name: getattr(sol, f.name) for f in fields(sol)})


def problem_from_map(loaded: LoadedMap, goal, *, frame: str | None = None,
                     source_model: str = "distributed", solver: SolverOptions | None = None,
                     robots=(), robot_radius: float = 0.0) -> Problem:
    """A problem with one sink at ``goal`` (frame coordinates) on a loaded map; point
    starts plan as discs of ``robot_radius`` (frame units: metres on a ROS map)."""
    fr = Frame.for_grid(loaded.grid, frame or loaded.default_frame)
    try:
        col, row = check_point_on_map(loaded.grid, fr, goal, "goal")
    except InputError as exc:
        raise InputError(exc.message, key="goal", value=list(goal)) from None
    return Problem(grid=loaded.grid, frame=fr, sinks=(Endpoint(col, row, -1.0),),
                   source_model=source_model, solver=solver or SolverOptions(),
                   robots=tuple(robots), robot_radius=float(robot_radius) / fr.cell_size)


def solve(problem: Problem, *, solver: SolverOptions | None = None, callback=None,
          shapes: Iterable[Shape] = (), goals: Iterable = ()) -> Solution:
    """Solve the fluid model of a problem for every robot shape it holds (seed §1, §6, §7),
    and for every goal: its sinks, its robots' own goals and ``goals`` (grid ``(x, y)``),
    one solve each on the same map (the others are the solution's ``alternates``)."""
    return _api_solution(_solve(problem, solver=solver, callback=callback, shapes=shapes,
                                goals=goals))


def solve_map(map_path, goal, **kwargs) -> Solution:
    """Load a map and solve with one sink at ``goal``; keyword arguments as
    :func:`problem_from_map`."""
    return solve(problem_from_map(load_map(Path(map_path)), goal, **kwargs))


def robots_from(starts, frame: Frame, *, prefix: str = "start", taken=()) -> list[Robot]:
    """Robots from ``starts``: :class:`Robot` objects (grid frame, kept as they are) or
    ``(x, y)`` / ``(x, y, theta)`` tuples in ``frame``, named ``start1``, ``start2``, ...

    A tuple whose point lies too far off the map to convert to cells is refused.
    """
    names = set(taken)
    out = []
    for i, s in enumerate(starts):
        if isinstance(s, Robot):
            out.append(s)
            continue
        vals = tuple(float(v) for v in s)
        if len(vals) not in (2, 3):
            raise InputError("a start is (x, y) or (x, y, theta)", value=s)
        col, row = (float(v) for v in frame.to_grid(vals[0], vals[1]))
        if not (math.isfinite(col) and math.isfinite(row)):
            raise InputError("the start lies too far off the map to convert to cells",
                             value=list(vals))
        theta = float(frame.theta_to_grid(vals[2])) if len(vals) > 2 else None
        name = f"{prefix}{i + 1}"
        while name in names:
            name += "_"
        names.add(name)
        out.append(Robot(name=name, x=col, y=row, theta=theta))
    return out


def plan(solution: _CoreSolution, starts, *, method: str | None = None,
         planner: PlannerOptions | None = None, speed: SpeedOptions | None = None,
         frame: str | Frame | None = None) -> list[MapPath]:
    """A path from every start down ``solution``, in order.

    ``starts``: ``(x, y)`` / ``(x, y, theta)`` tuples in the solution's frame, or
    :class:`Robot` objects (grid frame; see :func:`robot_at`).  Each path's ``x, y,
    theta`` are in ``frame``: the solution's own by default (metres and radians on a ROS
    map), ``"grid"`` for cells and degrees, ``"world"`` for metres and radians on a map
    with a resolution.  ``MapPath.planned`` is the grid-frame path itself.
    """
    options = planner or PlannerOptions()
    if method is not None:
        options = replace(options, method=method)
    out_frame = _frame_like(solution.frame, frame)
    robots = robots_from(starts, solution.frame)
    from .core.planner import Planner

    return [MapPath(p, out_frame) for p in Planner(solution, options, speed).plan(robots)]


def robot_at(where, x: float, y: float, theta: float | None = None, *,
             shape: Shape | None = None, name: str = "robot") -> Robot:
    """A :class:`Robot` from a pose in the map's frame.

    ``where``: a :class:`Solution`, a :class:`LoadedMap` (its default frame) or a
    :class:`Frame`.  ``x, y`` in its units, ``theta`` in its angle unit (radians in the
    world frame, degrees in the grid frame) and ``shape`` with lengths in its units
    (metres on a ROS map).  Solve for the shape first (``solve(problem, shapes=[...])``,
    or ``robots=`` of :func:`problem_from_map`): :func:`plan` refuses a shape the
    solution was not solved for.
    """
    if isinstance(where, Frame):
        fr = where
    elif isinstance(where, LoadedMap):
        fr = Frame.for_grid(where.grid, where.default_frame)
    else:
        fr = where.frame
    pose = (x, y) if theta is None else (x, y, theta)
    (robot,) = robots_from([pose], fr, prefix=name)
    cells = None if shape is None else shape.scaled(1.0 / fr.cell_size)
    return replace(robot, name=name, shape=cells)


def load_solution(path) -> Solution:
    """A solution saved by :func:`save_solution` (or ``fluidplan solve``), every check passed."""
    return _api_solution(_load_solution(path)[0])


def _shape_verdict(free, robot: Robot, goal: Endpoint, spaces: dict
                   ) -> tuple[Status, str, str]:
    """What ``run`` will decide for a shaped robot: its configuration space and the lattice
    search, then the circumscribed-disc certificate, without the potential.  Returns the
    status, the reason (when not reached) and how it was decided."""
    from .core.clearance import ClearanceMap
    from .core.shapes.certificate import DiscCertificate
    from .core.shapes.cspace import ConfigurationSpace
    from .core.shapes.motion import ShapeMotionPlanner
    from .core.shapes.search import goal_distance

    # the certificate first: one disc route per radius answers every robot of that shape,
    # and needs no configuration space; the lattice search costs a search per robot
    rc = float(robot.shape.circumradius)
    cert_key = ("certificate", rc)
    if cert_key not in spaces:
        cmap = spaces.get("clearance_map") or ClearanceMap(free)
        spaces["clearance_map"] = cmap
        spaces[cert_key] = DiscCertificate(cmap, goal, rc)
    if spaces[cert_key].path(robot.x, robot.y) is not None:
        return Status.REACHED, "", "its circumscribed disc travels from start to goal"
    key = robot.shape.key
    goal_cell = goal.cell
    if key not in spaces:
        cs = ConfigurationSpace(free, robot.shape)
        ok = not cs.too_big and bool(np.isfinite(goal_distance(cs, goal_cell)).any())
        spaces[key] = (cs, ShapeMotionPlanner(cs) if ok else None)
    cs, motions = spaces[key]
    if cs.too_big:
        return (Status.UNREACHABLE, "the robot is wider than the map in every direction",
                "its size")
    lattice = f"{cs.fp.K} headings, 1/{cs.fp.sub}-cell positions"
    if motions is None:
        return (Status.UNREACHABLE, "the robot fits in no heading at the goal",
                f"configuration space ({lattice})")
    status, reason = motions.decide((robot.x, robot.y, robot.theta), goal_cell)
    if status is Status.REACHED:
        return (status, reason, f"start pose collision free; start and goal connected in "
                                f"the configuration space ({lattice})")
    return status, reason, f"lattice search over {lattice}"


def _own_goal(grid, goal, tolerance: float, memo: dict) -> Endpoint | None:
    """A robot's own goal as a sink, moved within ``tolerance`` (cells) to a free cell as
    the solve moves it; ``None`` where none is free within it."""
    key = tuple(goal)
    if key not in memo:
        placed = snap_goal(grid.free, goal, tolerance)
        memo[key] = None if placed is None else Endpoint(placed[0], placed[1], -1.0)
    return memo[key]


def check_scenario(scen: Scenario) -> dict:
    """What a scenario asks for, and whether each start can reach a goal; solves nothing.

    Returns a JSON-ready document: the map, the free regions, every goal,
    source and start with its region and the status ``run`` will give it (for a
    shaped robot: its start pose and the lattice search over its configuration
    space), and the memory a solve would need.
    """
    problem = scen.problem
    grid = scen.grid
    frame = scen.frame
    if problem.goal_tolerance > 0:      # the sinks where the solve places them
        placed = [_own_goal(grid, (e.x, e.y), problem.goal_tolerance, {}) for e in problem.sinks]
        if any(p is None for p in placed):
            raise InputError(f"no free cell lies within the goal tolerance "
                             f"{frame.length_from_grid(problem.goal_tolerance):g} of the goal",
                             path=scen.path, key="goal_tolerance")
        problem = replace(problem, sinks=tuple(Endpoint(p.x, p.y, e.rate)
                                               for p, e in zip(placed, problem.sinks, strict=True)))
    labels = grid.regions
    sizes = {}
    for s in problem.sinks:
        lab = grid.region_of(s.cell)
        sizes[lab] = int((labels == lab).sum())
    try:
        sources = source_term(problem).sources
    except InputError as exc:
        raise exc.at(path=scen.path) from None
    goal_regions = {grid.region_of(s.cell) for s in problem.sinks}

    def point(x, y):
        fx, fy = frame.from_grid(x, y)
        return [round(float(fx), 6), round(float(fy), 6)]

    starts = []
    spaces: dict = {}
    own_goals: dict = {}
    for r in scen.all_starts:
        lab = grid.region_of(r.cell)
        rr, cc = r.cell
        how = "the start's free region holds the goal"
        goal, regions = problem.sinks[0], goal_regions
        if r.goal is not None:      # its own goal (placed as a goal tolerance places it)
            goal = _own_goal(grid, r.goal, problem.goal_tolerance, own_goals)
            regions = {grid.region_of(goal.cell)} if goal is not None else set()
        if not grid.in_bounds(rr, cc):
            status, reason = Status.OFF_MAP, "the start is off the map"
        elif not grid.free[rr, cc]:
            status, reason = Status.START_BLOCKED, "the start lies on an obstacle"
        elif lab not in regions:
            status, reason = Status.UNREACHABLE, "the start's free region holds no goal"
        elif r.shape is not None:
            status, reason, how = _shape_verdict(grid.free, r, goal,
                                                 spaces.setdefault(goal.cell, {}))
        else:
            status, reason = Status.REACHED, ""
        starts.append({"name": r.name, "at": point(r.x, r.y), "region": lab,
                       "shape": None if r.shape is None else r.shape.describe()["type"],
                       "status": str(status), "reason": reason,
                       "decided_by": how if status == Status.REACHED or r.shape else "",
                       "reaches_goal": status == Status.REACHED})
    return {
        "scenario": str(scen.path),
        "map": {"path": str(scen.map.path), "kind": scen.map.kind, "width": grid.width,
                "height": grid.height, "resolution": grid.resolution,
                "sha256": grid.sha256},
        "frame": frame.kind,
        "free_fraction": grid.free_fraction,
        "free_cells": int(grid.free.sum()),
        "regions": grid.region_count,
        "source_model": problem.source_model,
        "goals": [{"at": point(s.x, s.y), "rate": -s.rate, "region": grid.region_of(s.cell),
                   "region_cells": sizes[grid.region_of(s.cell)]} for s in problem.sinks]
        + [{"at": point(*goal), "rate": 1.0, "region": grid.region_of(e.cell),
            "region_cells": int((labels == grid.region_of(e.cell)).sum()),
            **({} if (e.x, e.y) == goal else {"placed_at": point(e.x, e.y)})}
           for goal, e in own_goals.items() if e is not None
           and not any(e.cell == s.cell for s in problem.sinks)],
        "sources": [{"at": point(s.x, s.y), "rate": s.rate, "region": grid.region_of(s.cell)}
                    for s in sources],
        "starts": starts,
        "estimated_solve_bytes": estimate_solve_bytes(grid.shape, sum(sizes.values())),
    }
