"""Turning command-line arguments into the library's inputs, shared by the commands."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from ..api import load_solution, problem_from_map, robots_from
from ..core.problem import Endpoint, Problem
from ..core.solution import Solution
from ..errors import InputError
from ..io.maps import load_map
from ..io.scenario import Scenario, check_point_on_map, load_scenario
from ..io.starts_csv import read_starts

__all__ = ["resolve_problem", "refuse_overwrite_inputs", "collect_starts",
           "solution_and_scenario"]


def resolve_problem(map_arg, scenario_arg, goal, *, source_model=None, solver=None,
                    tol=None, robot_radius=None) -> tuple[Problem, Scenario | None, Path]:
    """The problem of ``solve``: a map and/or a scenario, a goal ``(x, y)``, solver options."""
    scenario = None
    if scenario_arg is not None:
        scenario = load_scenario(scenario_arg)
        problem = scenario.problem
        map_path = scenario.map.path
        if map_arg is not None:
            other = load_map(map_arg)
            if other.grid.sha256 != scenario.grid.sha256:
                raise InputError(f"MAP is not the scenario's map ({scenario.map.path}); give "
                                 "one or the other", path=map_arg)
        if goal is not None:
            try:
                col, row = check_point_on_map(problem.grid, problem.frame, goal, "goal")
            except InputError as exc:
                raise InputError(exc.message, key="--goal", value=_text(goal),
                                 path=scenario.map.path) from None
            problem = replace(problem, sinks=(Endpoint(col, row, -1.0),))
    else:
        if map_arg is None:
            raise InputError("give a MAP (image, ROS YAML or MovingAI .map) or -s SCENARIO")
        if goal is None:
            raise InputError("without a scenario, --goal X,Y is required", key="--goal")
        loaded = load_map(map_arg)
        try:
            problem = problem_from_map(loaded, goal)
        except InputError as exc:
            raise InputError(exc.message, key="--goal", value=_text(goal),
                             path=loaded.path) from None     # name the map the goal is off
        map_path = loaded.path
    kw = {}
    if solver is not None:
        kw["method"] = solver
    if tol is not None:
        kw["tol"] = tol
    if kw:
        try:
            problem = replace(problem, solver=replace(problem.solver, **kw))
        except InputError as exc:
            raise InputError(exc.message, key=f"--{(exc.key or '').split('.')[-1]}",
                             value=exc.value if exc.has_value else None) from None
    if source_model is not None:
        problem = replace(problem, source_model=source_model)
    if robot_radius is not None:
        problem = replace(problem, robot_radius=robot_radius / problem.frame.cell_size)
    return problem, scenario, Path(map_path)


def check_radius(solution: Solution, frame, robot_radius, scenario, potential_path,
                 scenario_path) -> None:
    """A radius asked for (``--robot-radius``, or the scenario's) must be the one solved for:
    ``plan --reuse`` never solves."""
    want = None
    if robot_radius is not None:
        want, where = robot_radius / frame.cell_size, "--robot-radius"
    elif scenario is not None:
        want, where = scenario.problem.robot_radius, "robot.radius"
    if want is None or abs(want - solution.radius) <= 1e-9 * max(1.0, want):
        return
    have = solution.radius * frame.cell_size
    scen = f" -s {scenario_path}" if scenario_path else ""
    raise InputError(f"{where} is {want * frame.cell_size:g} but the potential was solved for "
                     f"robot radius {have:g}; solve for it with: fluidplan solve{scen} "
                     f"--robot-radius {want * frame.cell_size:g} -o {potential_path}",
                     path=potential_path)


def _text(point) -> str:
    """A parsed point as the user typed it (for messages)."""
    return ",".join(f"{v:g}" for v in point)


def refuse_overwrite_inputs(outputs, inputs) -> None:
    """Never overwrite an input with an output (data is never lost)."""
    ins = {Path(p).resolve() for p in inputs if p is not None}
    outs: set[Path] = set()
    for out in outputs:
        if out is None:
            continue
        resolved = Path(out).resolve()
        if resolved in ins:
            raise InputError("output would overwrite an input file", path=out)
        if resolved in outs:        # e.g. --overlay OUTDIR/paths.csv
            raise InputError("two outputs would be written to the same file", path=out)
        outs.add(resolved)


def collect_starts(frame, scenario, start_args, starts_file, *, prefix="start"):
    """Every start to plan: the scenario's robots and starts, ``--starts`` and ``--start``."""
    starts = list(scenario.all_starts) if scenario is not None else []
    taken = {r.name for r in starts}
    if starts_file is not None:
        extra = read_starts(starts_file, frame, taken=taken)
        starts.extend(extra)
        taken |= {r.name for r in extra}
    for n, point in enumerate(start_args or (), start=1):
        name = f"{prefix}{n}"
        while name in taken:
            name += "_"
        taken.add(name)
        try:
            (robot,) = robots_from([point], frame)
        except InputError as exc:
            raise InputError(exc.message, key="--start", value=_text(point)) from None
        starts.append(replace(robot, name=name))
    return starts


def solution_and_scenario(potential_path, scenario_path
                          ) -> tuple[Solution, Scenario | None, object]:
    """Load a saved solution and, if given, the scenario it must have been solved for.

    Returns ``(solution, scenario or None, frame)``: the scenario's frame when
    there is one, else the solution's.  A scenario on another map (by content,
    not by name) is an input error naming the potential.
    """
    solution = load_solution(potential_path)
    if scenario_path is None:
        return solution, None, solution.frame
    scen = load_scenario(scenario_path)
    if scen.grid.sha256 != solution.grid.sha256:
        raise InputError(f"the potential was solved on another map than the scenario's "
                         f"({scen.map.path}); solve it again", path=potential_path)
    return solution, scen, scen.frame
