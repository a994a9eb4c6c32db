"""Turning command-line arguments into a problem, shared by solve/run/check/plan."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from ..api import Potential, problem_from_map
from ..core.potential import estimate_solve_bytes
from ..core.problem import Endpoint, Problem, SolverOptions
from ..errors import InputError, ResourceError
from ..io.csvio import parse_point_arg
from ..io.maps import load_map
from ..io.scenario import Scenario, check_point_on_map, load_scenario
from ..io.system import available_memory
from .report import parse_size

__all__ = ["resolve_problem", "guard_memory", "available_memory", "refuse_overwrite_inputs"]


def resolve_problem(map_arg, scenario_arg, goal_arg, *, source_model=None, solver=None,
                    tol=None) -> tuple[Problem, Scenario | None, Path]:
    """The problem of ``solve``: a map and/or a scenario, a goal, solver options."""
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
        if goal_arg is not None:
            xy = parse_point_arg(goal_arg, option="--goal", allow_theta=False)
            try:
                col, row = check_point_on_map(problem.grid, problem.frame, xy, "goal")
            except InputError as exc:
                raise InputError(exc.message, key="--goal", value=goal_arg,
                                 path=scenario.map.path) from None
            problem = replace(problem, sinks=(Endpoint(col, row, -1.0),))
    else:
        if map_arg is None:
            raise InputError("give a MAP (image, ROS YAML or MovingAI .map) or -s SCENARIO")
        if goal_arg is None:
            raise InputError("without a scenario, --goal X,Y is required", key="--goal")
        loaded = load_map(map_arg)
        xy = parse_point_arg(goal_arg, option="--goal", allow_theta=False)
        try:
            problem = problem_from_map(loaded, xy)
        except InputError as exc:
            raise exc.at(path=loaded.path) from None     # name the map the goal is off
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
    return problem, scenario, Path(map_path)


def guard_memory(problem: Problem, max_memory: str | None) -> int:
    """Refuse a solve whose memory estimate exceeds the limit, before allocating it.

    The cheap bounds come first: the map's size alone (a refusal without
    labelling its regions, which costs 4+ bytes a cell itself), then every
    free cell; only when the limit falls in between are the goal's regions
    counted for the exact estimate.
    """
    grid = problem.grid
    limit = parse_size(max_memory) if max_memory else available_memory()
    src = "--max-memory" if max_memory else "available memory"

    def refuse(need: int, what: str):
        return ResourceError(
            f"solving this map needs about {_gib(need)} GiB ({what}) but the limit is "
            f"{_gib(limit)} GiB ({src})", path=grid.source)

    method = problem.solver.method
    floor = estimate_solve_bytes(grid.shape, 0, method)
    if limit is not None and floor > limit:
        raise refuse(floor, f"at the least, for its {grid.width} x {grid.height} cells alone")
    n_free = int(np.count_nonzero(grid.free))
    upper = estimate_solve_bytes(grid.shape, n_free, method)
    if limit is None or upper <= limit:
        return upper
    labels = grid.regions
    n = 0
    seen = set()
    for s in problem.sinks:
        lab = grid.region_of(s.cell)
        if lab and lab not in seen:
            seen.add(lab)
            n += int(np.count_nonzero(labels == lab))
    need = estimate_solve_bytes(grid.shape, n, method)
    if need > limit:
        raise refuse(need, f"{n:,} free cells to solve in a {grid.width} x {grid.height} map")
    return need


def _gib(nbytes: int) -> str:
    """Bytes in GiB with three significant digits: 9.54, 0.0012."""
    return f"{nbytes / 2**30:.3g}"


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


def solver_opts(problem: Problem) -> SolverOptions:
    return problem.solver


def collect_starts(frame, scenario, start_args, starts_file, *, prefix="start"):
    """Every start to plan: the scenario's robots and starts, ``--starts`` and ``--start``."""
    from ..core.problem import Robot
    from ..io.csvio import read_starts

    starts = list(scenario.all_starts) if scenario is not None else []
    taken = {r.name for r in starts}
    if starts_file is not None:
        extra = read_starts(starts_file, frame, taken=taken)
        starts.extend(extra)
        taken |= {r.name for r in extra}
    for n, text in enumerate(start_args or (), start=1):
        vals = parse_point_arg(text, option="--start", allow_theta=True)
        col, row = frame.to_grid(vals[0], vals[1])
        if not (np.isfinite(col) and np.isfinite(row)):
            raise InputError("the start lies too far off the map to convert to cells",
                             key="--start", value=text)
        theta = float(frame.theta_to_grid(vals[2])) if len(vals) > 2 else None
        name = f"{prefix}{n}"
        while name in taken:
            name += "_"
        taken.add(name)
        starts.append(Robot(name=name, x=float(col), y=float(row), theta=theta))
    return starts


def potential_and_scenario(potential_path, scenario_path):
    """Load a saved potential and, if given, the scenario it must have been solved for.

    Returns ``(potential, scenario or None, frame)``: the scenario's frame when
    there is one, else the potential's.  A scenario on another map (by content,
    not by name) is an input error naming the potential.
    """
    pot = Potential.load(potential_path)
    if scenario_path is None:
        return pot, None, pot.frame
    scen = load_scenario(scenario_path)
    if scen.grid.sha256 != pot.meta["map_sha256"]:
        raise InputError(f"the potential was solved on another map than the scenario's "
                         f"({scen.map.path}); solve it again", path=potential_path)
    return pot, scen, scen.frame

