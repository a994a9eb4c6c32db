"""``fluidplan run SCENARIO``: solve, plan and draw in one."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import click

from ..api import save_solution, solve
from ..errors import ConvergenceError, InputError
from ..io.atomic import output_batch, preflight_outputs
from ..io.scenario import load_scenario
from .console import Progress, warn
from .inputs import refuse_overwrite_inputs
from .notices import goal_notices, planner_notices, solver_notices
from .options import (
    DEFAULT_FAIL_ON,
    clearance_option,
    debug_option,
    fail_on_option,
    goal_tolerance_option,
    json_option,
    max_memory_option,
    quiet_option,
    robot_radius_option,
    spacing_option,
)
from .planning import PlanReport, plan_robots, planner_options, write_plan_files
from .resources import guard_memory

EPILOG = """\b
Examples:
  fluidplan run configs/demo.yaml -o out/
  fluidplan run configs/demo.yaml -o out/ --json | jq .counts
  fluidplan run configs/demo.yaml -o out/ --fail-on unreachable,stuck
"""


@click.command("run", epilog=EPILOG)
@click.argument("scenario", type=click.Path(dir_okay=False, path_type=str))
@click.option("-o", "--output", "outdir", type=click.Path(file_okay=False, path_type=str),
              default="out", show_default=True,
              help="Folder for potential.npz, paths.csv, summary.csv and overlay.png.")
@robot_radius_option
@goal_tolerance_option
@clearance_option
@spacing_option
@fail_on_option
@max_memory_option
@json_option
@quiet_option
@debug_option
def command(scenario, outdir, robot_radius, goal_tolerance, clearance, spacing, fail_on,
            max_memory, as_json, quiet):
    """Solve the scenario's potential, plan every robot and start, draw the overlay.

    Writes OUTDIR/potential.npz, paths.csv, summary.csv and overlay.png.  Exit 0
    when every path reached its goal, 3 when some did not (--fail-on chooses
    which statuses count).  Robots and starts with their own goal
    (robots[].goal, goal_x,goal_y in the start list) each go to it: one solve
    per distinct goal, all in the one potential.npz.
    """
    t0 = time.perf_counter()
    return run_scenario(scenario, outdir, robot_radius=robot_radius,
                        goal_tolerance=goal_tolerance, clearance=clearance,
                        spacing=spacing, fail_on=fail_on, max_memory=max_memory,
                        quiet=quiet or as_json, notice=None if quiet else warn,
                        finish=lambda report: report.emit(as_json=as_json, quiet=quiet, t0=t0))


def run_scenario(scenario, outdir, *, robot_radius=None, goal_tolerance=None, clearance=None,
                 spacing=None, fail_on=DEFAULT_FAIL_ON, max_memory=None, quiet=True,
                 notice=None, finish: Callable[[PlanReport], object] = lambda report: report):
    """What ``run`` does for one scenario (``batch`` runs each scenario through it).

    ``quiet`` hides the progress; ``notice(text)`` receives the solver's, the goals' and
    the planner's notices (None: dropped).  ``finish(report)`` runs before the
    outputs are committed (``run`` prints its stdout there, so that a stdout that
    cannot be written leaves no output either); its value is returned.
    """
    scen = load_scenario(scenario, goal_tolerance=goal_tolerance)
    starts = list(scen.all_starts)
    if not starts:
        raise InputError("the scenario has no robots and no starts to plan", path=scenario,
                         key="robots")
    out = Path(outdir)
    targets = [out / n for n in ("potential.npz", "paths.csv", "summary.csv", "overlay.png")]
    refuse_overwrite_inputs(targets, [scen])
    preflight_outputs(targets)
    problem = scen.problem
    if robot_radius is not None:
        problem = replace(problem, robot_radius=robot_radius / scen.frame.cell_size)
    goals = [r.goal for r in scen.starts if r.goal is not None]
    guard_memory(problem, max_memory, goals)
    progress = Progress("solving", quiet=quiet)
    try:
        solution = solve(problem, callback=progress, goals=goals)
    except InputError as exc:               # e.g. Eq. (2) per region (seed's point model)
        raise exc.at(path=scenario) from None
    except ConvergenceError as exc:
        raise exc.at(path=scen.map.path) from None
    finally:
        progress.done()
    planner, speed = planner_options(scen, None, scen.frame, clearance=clearance,
                                     spacing=spacing, radius=solution.radius)
    if notice is not None:
        notes = solver_notices(solution) + goal_notices(solution)
        for n in notes + planner_notices(planner, starts, clearance=clearance,
                                         spacing=spacing):
            notice(n)
    paths = plan_robots(solution, starts, planner, speed, quiet=quiet)
    # the four outputs of a run are committed together, or none; stdout is written first,
    # so that a stdout that cannot be written leaves no output either
    with output_batch():
        save_solution(out / "potential.npz", solution, map_path=scen.map.path)
        rows, outputs = write_plan_files(out, paths, solution, scen.frame,
                                         out / "overlay.png")
        outputs = {"potential": str(out / "potential.npz"), **outputs}
        return finish(PlanReport(paths, planner, scen.frame, rows, outputs, fail_on=fail_on))
