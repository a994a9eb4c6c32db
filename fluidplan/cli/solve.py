"""``fluidplan solve``: solve the potential once and save it."""

from __future__ import annotations

import time

import click

from ..api import save_solution, solve
from ..errors import ConvergenceError, InputError
from ..io.atomic import output_batch, preflight_outputs
from .console import Progress, emit_json, result, warn
from .inputs import refuse_overwrite_inputs, resolve_problem, with_goal_yaws
from .notices import goal_notices, solver_notices
from .options import (
    debug_option,
    goal_option,
    goal_tolerance_option,
    json_option,
    max_memory_option,
    quiet_option,
    robot_radius_option,
    scenario_option,
    solver_options,
)
from .resources import guard_memory

EPILOG = """\b
Examples:
  fluidplan solve map.png --goal 120,40 -o potential.npz
  fluidplan solve maps/willow.yaml --goal 12.5,30.2          # ROS map: world metres
  fluidplan solve -s configs/demo.yaml --solver sor --json
  fluidplan solve map.png --goal 120,40 --goal 10,80 -o potential.npz   # two goals
  fluidplan solve map.png --goal 120,40 --starts starts.csv     # + its goal_x,goal_y goals
  fluidplan solve maps/willow.yaml --goal 12.5,30.2 --goal-tolerance 0.3
"""


@click.command("solve", epilog=EPILOG)
@click.argument("map_path", metavar="[MAP]", required=False,
                type=click.Path(dir_okay=False, path_type=str))
@scenario_option
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=str),
              default="potential.npz", show_default=True, help="Where to write the potential.")
@goal_option
@goal_tolerance_option
@click.option("--starts", "starts_file", type=click.Path(dir_okay=False, path_type=str),
              default=None, help="A start CSV (as for plan) whose goal_x,goal_y[,goal_theta] "
                                 "columns add goals to solve; - reads it from standard "
                                 "input.")
@solver_options
@robot_radius_option
@max_memory_option
@json_option
@quiet_option
@debug_option
def command(map_path, scenario, output, goal, goal_tolerance, starts_file, solver,
            source_model, tol, robot_radius, max_memory, as_json, quiet):
    """Solve the fluid potential of MAP once and save it to potential.npz.

    MAP is an image (PNG, PGM, ...), a ROS map_server YAML or a MovingAI .map.
    The goal is a sink draining the fluid that every free cell of its region
    emits (source model "distributed"), so the potential serves any start.

    Several goals (repeated --goal, robots' own goals in the scenario, goal
    columns of --starts) are one solve each, into the same potential.npz; the
    map's multigrid hierarchy is built once for all of them.  The first --goal
    (else the scenario's goal) is the default goal of starts without their own.
    """
    problem, scen, map_file, inputs, goals, yaws = resolve_problem(
        map_path, scenario, goal, source_model=source_model, solver=solver, tol=tol,
        robot_radius=robot_radius, goal_tolerance=goal_tolerance, starts_file=starts_file)
    refuse_overwrite_inputs([output], inputs)
    preflight_outputs([output])
    guard_memory(problem, max_memory, goals)
    t0 = time.perf_counter()
    progress = Progress("solving", quiet=quiet or as_json)
    try:
        solution = with_goal_yaws(solve(problem, callback=progress, goals=goals), yaws)
    except (InputError, ConvergenceError) as exc:   # Eq. (2) per region, or no convergence
        where = scenario if scenario is not None and isinstance(exc, InputError) else map_file
        raise exc.at(path=where) from None
    finally:
        progress.done()
    notices = solver_notices(solution) + goal_notices(solution)
    with output_batch():        # stdout first: a stdout that cannot be written leaves no file
        meta = save_solution(output, solution, map_path=map_file)
        if not quiet:
            for n in notices:
                warn(n)
        if as_json:
            emit_json({"output": output, **meta, "warnings": notices,
                       "total_seconds": time.perf_counter() - t0})
        elif not quiet:
            h, w = meta["shape"]
            n_goals = len(meta["goals"])
            several = f", {n_goals} goals" if n_goals > 1 else ""
            result(f"{output}: {w} x {h} map{several}, {meta['solved_cells']:,} cells solved "
                   f"({meta['source_model']} source), {meta['solver']}: "
                   f"{meta['iterations']} iterations, relative residual "
                   f"{meta['residual']:.1e}, {meta['seconds']:.2f} s")
    return 0
