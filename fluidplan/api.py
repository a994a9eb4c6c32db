"""The Python API: what the CLI does, as functions and objects.

>>> import fluidplan
>>> pot = fluidplan.solve_map("maps/fig1.png", goal=(50, 12))        # doctest: +SKIP
>>> paths = pot.plan([(5, 5), (60, 40)])                               # doctest: +SKIP
>>> pot.save("potential.npz"); pot2 = fluidplan.Potential.load("potential.npz")  # doctest: +SKIP

The CLI is a thin layer over these; a scenario loaded here and through the
CLI gives the same objects.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from .core import potential as _core_potential
from .core.grid import Frame
from .core.problem import Endpoint, Problem, Robot, SolverOptions
from .errors import InputError
from .io.maps import LoadedMap, load_map
from .io.scenario import Scenario, check_point_on_map, load_scenario
from .io.store import load_potential, save_potential

__all__ = ["Potential", "load_scenario", "load_map", "problem_from_map", "solve",
           "solve_map", "Scenario", "LoadedMap"]


class Potential(_core_potential.Potential):
    """A solved potential with file I/O: ``Potential.load(path)``, ``pot.save(path)``."""

    meta: dict | None = None

    @classmethod
    def of(cls, pot: _core_potential.Potential) -> Potential:
        if isinstance(pot, cls):
            return pot
        return cls(phi=pot.phi, grid=pot.grid, frame=pot.frame, sinks=pot.sinks,
                   sources=pot.sources, source_model=pot.source_model, info=pot.info)

    @classmethod
    def load(cls, path) -> Potential:
        pot, meta = load_potential(path)
        out = cls.of(pot)
        object.__setattr__(out, "meta", meta)
        return out

    def save(self, path, *, map_path=None, extra=None) -> dict:
        return save_potential(path, self, map_path=map_path, extra=extra)

    def plan(self, starts, method: str = "shortest", **kwargs):
        """Paths from ``starts``: :class:`Robot` (grid frame) or ``(x, y[, theta])`` tuples
        in this potential's frame (world metres for a ROS map).  See
        :func:`fluidplan.core.descent.plan` for the options."""
        robots = []
        for i, s in enumerate(starts):
            if isinstance(s, Robot):
                robots.append(s)
                continue
            vals = tuple(float(v) for v in s)
            col, row = self.frame.to_grid(vals[0], vals[1])
            theta = float(self.frame.theta_to_grid(vals[2])) if len(vals) > 2 else None
            robots.append(Robot(name=f"start{i + 1}", x=float(col), y=float(row), theta=theta))
        return super().plan(robots, method=method, **kwargs)


def problem_from_map(loaded: LoadedMap, goal, *, frame: str | None = None,
                     source_model: str = "distributed", solver: SolverOptions | None = None,
                     robots=()) -> Problem:
    """A problem with one sink at ``goal`` (frame coordinates) on a loaded map."""
    fr = Frame.for_grid(loaded.grid, frame or loaded.default_frame)
    try:
        col, row = check_point_on_map(loaded.grid, fr, goal, "goal")
    except InputError as exc:
        raise InputError(exc.message, key="--goal", value=list(goal)) from None
    return Problem(grid=loaded.grid, frame=fr, sinks=(Endpoint(col, row, -1.0),),
                   source_model=source_model, solver=solver or SolverOptions(),
                   robots=tuple(robots))


def solve(problem: Problem, *, solver: SolverOptions | None = None, callback=None) -> Potential:
    """Solve the fluid model of a problem (seed §1, §6)."""
    return Potential.of(_core_potential.solve_potential(problem, solver=solver,
                                                        callback=callback))


def solve_map(map_path, goal, **kwargs) -> Potential:
    """Load a map and solve with one sink at ``goal``; keyword arguments as
    :func:`problem_from_map`."""
    return solve(problem_from_map(load_map(Path(map_path)), goal, **kwargs))


def with_robots(problem: Problem, robots: tuple[Robot, ...]) -> Problem:
    return replace(problem, robots=tuple(robots))
