"""Turning command-line arguments into the library's inputs, shared by the commands."""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

from ..api import robots_from
from ..core.grid import Frame
from ..core.problem import Endpoint, Problem
from ..core.solution import Solution
from ..errors import InputError
from ..io.files import STDIN
from ..io.maps import LoadedMap, load_map
from ..io.potential_npz import load_solution as load_potential_file
from ..io.scenario import Scenario, goal_of, load_scenario
from ..io.starts_csv import read_starts

__all__ = ["resolve_problem", "refuse_overwrite_inputs", "collect_starts",
           "solution_and_scenario", "with_goal_yaws"]


def resolve_problem(map_arg, scenario_arg, goals=(), *, source_model=None, solver=None,
                    tol=None, robot_radius=None, goal_tolerance=None, starts_file=None
                    ) -> tuple[Problem, Scenario | None, Path, list, list]:
    """The problem of ``solve``: a map and/or a scenario, goals ``(x, y[, yaw])``, solver
    options, the goal tolerance (frame units) and a start list whose goal columns add goals.

    The first ``--goal`` is the problem's goal (it replaces the scenario's); the other
    goals, the scenario's start list's and ``starts_file``'s are solved besides it.
    Returns ``(problem, scenario or None, map file, inputs, further goals, yaws)``;
    ``inputs`` are what :func:`refuse_overwrite_inputs` must protect (the scenario, the
    maps loaded), the further goals are grid ``(x, y)`` for :func:`fluidplan.api.solve`,
    ``yaws`` the ``((x, y), theta)`` of the goals given with a heading
    (:func:`with_goal_yaws`).
    """
    scenario = None
    goals = tuple(goals or ())
    if scenario_arg is not None:
        scenario = load_scenario(scenario_arg)
        problem = scenario.problem
        map_path = scenario.map.path
        inputs: list = [scenario]
        if map_arg is not None:
            other = load_map(map_arg)
            inputs.append(other)
            if other.grid.sha256 != scenario.grid.sha256:
                raise InputError(f"MAP is not the scenario's map ({scenario.map.path}); give "
                                 "one or the other", path=map_arg)
        grid_path = scenario.map.path
    else:
        if map_arg is None:
            raise InputError("give a MAP (image, ROS YAML or MovingAI .map) or -s SCENARIO")
        if not goals:
            raise InputError("without a scenario, --goal X,Y is required", key="--goal")
        loaded = load_map(map_arg)
        inputs = [loaded]
        grid_path = map_path = loaded.path
        problem = None
    tolerance = goal_tolerance
    if tolerance is None:
        tolerance = 0.0 if problem is None else problem.goal_tolerance * problem.frame.cell_size
    placed, yaws = [], []
    for g in goals:
        frame = problem.frame if problem is not None else Frame.for_grid(
            loaded.grid, loaded.default_frame)
        grid = problem.grid if problem is not None else loaded.grid
        try:
            col, row, theta = goal_of(frame, grid, g, tolerance=tolerance)
        except InputError as exc:
            raise InputError(exc.message, key="--goal", value=_text(g),
                             path=grid_path) from None     # name the map the goal is off
        placed.append((col, row))
        if theta is not None:
            yaws.append(((col, row), theta))
    if problem is None:
        problem = Problem(
            grid=loaded.grid, frame=Frame.for_grid(loaded.grid, loaded.default_frame),
            sinks=(Endpoint(placed[0][0], placed[0][1], -1.0),))
    elif placed:
        problem = replace(problem, sinks=(Endpoint(placed[0][0], placed[0][1], -1.0),))
    extra = list(placed[1:])
    if scenario is not None:
        extra += [r.goal for r in scenario.all_starts if r.goal is not None]
    if starts_file is not None:
        if str(starts_file) != STDIN:
            inputs.append((Path(starts_file), "the start list"))
        for r in read_starts(starts_file, problem.frame, grid=problem.grid,
                             tolerance=tolerance):
            if r.goal is not None:
                extra.append(r.goal)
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
    problem = replace(problem, goal_tolerance=tolerance / problem.frame.cell_size)
    return problem, scenario, Path(map_path), inputs, extra, yaws


def with_goal_yaws(solution: Solution, yaws) -> Solution:
    """``solution`` with the heading asked at each goal of ``yaws`` (``((x, y), theta)``,
    grid) kept on that goal's solution, so that ``potential.npz`` holds it."""
    if not yaws:
        return solution
    asked = {id(solution.for_goal(g)): t for g, t in yaws}
    sols = [replace(sol, goal_theta=asked.get(id(sol), sol.goal_theta), alternates=())
            for sol in solution.by_goal]
    return replace(sols[0], alternates=tuple(sols[1:]))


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


def check_tolerance(solution: Solution, frame, goal_tolerance, scenario, potential_path,
                    scenario_path) -> None:
    """A goal tolerance asked for (``--goal-tolerance``, or the scenario's) must be the one
    the potential was solved with: it places the sinks, and ``plan --reuse`` never solves."""
    if goal_tolerance is not None:
        want, where = goal_tolerance / frame.cell_size, "--goal-tolerance"
    elif scenario is not None:
        want, where = scenario.problem.goal_tolerance, "goal_tolerance"
    else:
        return
    have = solution.tolerance
    if abs(want - have) <= 1e-9 * max(1.0, want):
        return
    scen = f" -s {scenario_path}" if scenario_path else " MAP --goal X,Y"
    raise InputError(f"{where} is {want * frame.cell_size:g} but the potential was solved with "
                     f"goal tolerance {have * frame.cell_size:g}; plan --reuse never solves: "
                     f"fluidplan solve{scen} --goal-tolerance {want * frame.cell_size:g} "
                     f"-o {potential_path}", path=potential_path)


def _text(point) -> str:
    """A parsed point as the user typed it (for messages)."""
    return ",".join(f"{v:g}" for v in point)


def input_files(inputs) -> list[tuple[Path, str]]:
    """Every file the inputs read, with what each is: a :class:`Scenario` brings its map
    (and a ROS map its image) and its start list; a :class:`LoadedMap` its image."""
    out: list[tuple[Path, str]] = []
    for item in inputs:
        if item is None:
            continue
        if isinstance(item, Scenario):
            out.append((item.path, "the scenario"))
            if item.starts_path is not None:
                out.append((item.starts_path, f"the start list of {item.path}"))
            item = item.map
        if isinstance(item, LoadedMap):
            out.append((item.path, "the map"))
            if item.image_path is not None and item.image_path != item.path:
                out.append((item.image_path, f"the map image of {item.path}"))
        elif isinstance(item, tuple):
            out.append((Path(item[0]), item[1]))
        elif str(item) != STDIN:
            out.append((Path(item), "an input"))
    return out


def _identity(path: Path) -> tuple[Path, tuple[int, int] | None]:
    """A file's resolved path, and its (device, inode) when it exists (a hard link or a
    second name of it has the same)."""
    try:
        st = os.stat(path)
        ino = (st.st_dev, st.st_ino)
    except (OSError, ValueError):
        ino = None
    try:
        return Path(os.path.realpath(path)), ino
    except (OSError, ValueError):
        return Path(path), ino


def refuse_overwrite_inputs(outputs, inputs) -> None:
    """Never overwrite an input with an output (data is never lost).

    ``inputs`` are paths, or a :class:`Scenario` / :class:`LoadedMap` standing
    for every file it read (:func:`input_files`): a scenario's map and start
    list, a ROS map's image.  A file is the same by its resolved path or by its
    inode (a hard link, a symbolic link, ``./x`` and ``x``).
    """
    ins: dict = {}
    for p, what in input_files(inputs):
        real, ino = _identity(p)
        ins.setdefault(real, what)
        if ino is not None:
            ins.setdefault(ino, what)
    outs: set = set()
    for out in outputs:
        if out is None:
            continue
        real, ino = _identity(Path(out))
        hit = ins.get(real) or (ins.get(ino) if ino is not None else None)
        if hit is not None:
            raise InputError(f"output would overwrite an input file ({hit})", path=out)
        if real in outs or (ino is not None and ino in outs):   # --overlay OUTDIR/paths.csv
            raise InputError("two outputs would be written to the same file", path=out)
        outs.add(real)
        if ino is not None:
            outs.add(ino)


def collect_starts(frame, scenario, start_args, starts_file, *, prefix="start", solution=None,
                   goal_tolerance=None):
    """Every start to plan: the scenario's robots and starts, ``--starts`` and ``--start``.

    With the ``solution`` planned on, the goal columns of ``--starts`` are checked on its
    map (off it, or on an obstacle without a goal tolerance, is an error naming the line).
    """
    starts = list(scenario.all_starts) if scenario is not None else []
    taken = {r.name for r in starts}
    if starts_file is not None:
        tol = goal_tolerance
        if tol is None:
            tol = (scenario.problem.goal_tolerance * frame.cell_size if scenario is not None
                   else (solution.tolerance * frame.cell_size if solution is not None else 0.0))
        extra = read_starts(starts_file, frame, taken=taken,
                            grid=None if solution is None else solution.grid, tolerance=tol)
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
    if solution is not None:            # a goal solved with a heading: its robots end in it
        for i, r in enumerate(starts):
            sol = solution.for_goal(r.goal) if r.goal_theta is None else None
            if sol is not None and sol.goal_theta is not None:
                starts[i] = replace(r, goal_theta=sol.goal_theta)
    return starts


def solution_and_scenario(potential_path, scenario_path, *, agree: bool = False,
                          goal_tolerance=None) -> tuple[Solution, Scenario | None, object]:
    """Load a saved solution and, if given, the scenario it must have been solved for.

    Returns ``(solution, scenario or None, frame)``: the scenario's frame when
    there is one, else the solution's.  The scenario is read first, so a
    potential of another map (by content, not by name) is refused from its
    meta, before any of its arrays is read.  With ``agree`` (``plan --reuse``,
    which never solves), every other thing the scenario asks of the potential
    must hold too (:func:`check_agreement`).
    """
    if scenario_path is None:
        solution = load_potential_file(potential_path)[0]
        return solution, None, solution.frame
    scen = load_scenario(scenario_path, goal_tolerance=goal_tolerance)

    def same_map(meta: dict) -> None:
        if meta.get("map_sha256") != scen.grid.sha256:
            raise InputError(f"the potential was solved on another map than the scenario's "
                             f"({scen.map.path}); solve it again", path=potential_path)

    solution = load_potential_file(potential_path, expect=same_map)[0]
    if agree:
        check_agreement(solution, scen, potential_path)
    return solution, scen, scen.frame


def check_agreement(solution: Solution, scen: Scenario, potential_path) -> None:
    """What a scenario asks for and a saved potential lacks is exit 2, naming the key and
    the value on each side (SPEC.md, Version 2: ``plan --reuse`` never solves): the frame
    (and in the world frame its resolution and origin), the source model, the goal or
    sinks, and explicit point sources.  The robot radius is :func:`check_radius`'s, a robot
    shape the planner's (a missing shape names the command that adds it)."""
    want, have = scen.problem, solution.point
    fix = f"; plan --reuse never solves: fluidplan solve -s {scen.path} -o {potential_path}"

    def refuse(key: str, asked, solved) -> InputError:
        return InputError(f"the scenario asks for {asked} but the potential was solved for "
                          f"{solved}{fix}", path=scen.path, key=key)

    if scen.frame.kind != have.frame.kind:
        raise refuse("frame", f"frame {scen.frame.kind}", f"frame {have.frame.kind}")
    if scen.frame.kind == "world":
        r0, r1 = scen.grid.resolution, have.grid.resolution
        if not _close(r0, r1):
            raise refuse("resolution", f"resolution {r0:g}", f"resolution {r1:g}")
        o0, o1 = tuple(scen.grid.origin), tuple(have.grid.origin)
        if not all(_close(a, b) for a, b in zip(o0, o1, strict=True)):
            raise refuse("origin", f"origin {_nums(o0)}", f"origin {_nums(o1)}")
    if want.source_model != have.source_model:
        raise refuse("source_model", f"source_model {want.source_model}",
                     f"source_model {have.source_model}")
    one = len(want.sinks) == 1 and want.sinks[0].rate == -1.0
    if one and solution.for_goal((want.sinks[0].x, want.sinks[0].y)) is None:
        have_goals = [_nums(scen.frame.from_grid(*s.goal)) for s in solution.by_goal]
        raise refuse("goal", f"goal {_endpoints(scen.frame, want.sinks)}",
                     "goal " + (have_goals[0] if len(have_goals) == 1 else
                                "[" + ", ".join(have_goals) + "]"))
    if not one and _endpoint_set(want.sinks) != _endpoint_set(have.sinks):
        key = "sinks"
        raise refuse(key, f"{key} {_endpoints(scen.frame, want.sinks)}",
                     f"{key} {_endpoints(scen.frame, have.sinks)}")
    if (want.source_model == "point" and want.sources
            and _endpoint_set(want.sources) != _endpoint_set(have.sources)):
        raise refuse("sources", f"sources {_endpoints(scen.frame, want.sources)}",
                     f"sources {_endpoints(scen.frame, have.sources)}")


def _close(a, b) -> bool:
    if a is None or b is None:
        return a is b
    return abs(float(a) - float(b)) <= 1e-9 * max(1.0, abs(float(a)), abs(float(b)))


def _nums(values) -> str:
    return "[" + ", ".join(f"{float(v):g}" for v in values) + "]"


def _endpoint_set(points) -> set:
    """Endpoints as the solver sees them: the cell each lies in and its rate."""
    return {(e.cell, round(float(e.rate), 9)) for e in points}


def _endpoints(frame, points) -> str:
    """Endpoints in the scenario's frame: ``[x, y]``, with the rate where it is not 1."""
    out = []
    for e in sorted(points, key=lambda e: (e.cell, e.rate)):
        x, y = frame.from_grid(e.x, e.y)
        text = _nums((x, y))
        if abs(abs(e.rate) - 1.0) > 1e-12:
            text += f" rate {abs(e.rate):g}"
        out.append(text)
    return out[0] if len(out) == 1 else "[" + ", ".join(out) + "]"
