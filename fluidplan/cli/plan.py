"""``fluidplan plan --reuse potential.npz``: trace paths from any number of starts."""

from __future__ import annotations

import time
from pathlib import Path

import click

from ..errors import InputError
from ..io.atomic import output_batch, preflight_outputs
from .console import warn
from .inputs import (
    check_radius,
    check_tolerance,
    collect_starts,
    refuse_overwrite_inputs,
    solution_and_scenario,
)
from .notices import planner_notices
from .options import (
    clearance_option,
    debug_option,
    fail_on_option,
    goal_tolerance_option,
    json_option,
    max_memory_option,
    planner_option,
    png_output,
    quiet_option,
    robot_radius_option,
    scenario_option,
    spacing_option,
    start_option,
)
from .planning import PlanReport, plan_robots, planner_options, write_plan_files
from .resources import guard_plan_memory

EPILOG = """\b
Examples:
  fluidplan plan --reuse potential.npz --start 10,20 --start 200,40,90 -o out/
  fluidplan plan --reuse potential.npz --starts starts.csv -o out/ --overlay out/overlay.png
  fluidplan plan --reuse potential.npz -s configs/demo.yaml --method fdc --json
  fluidplan plan --reuse potential.npz --starts starts.csv --fail-on unreachable
"""


@click.command("plan", epilog=EPILOG)
@click.option("--reuse", "potential_path", required=True,
              type=click.Path(dir_okay=False, path_type=str),
              help="A potential.npz written by 'fluidplan solve' or 'fluidplan run'.")
@scenario_option
@start_option
@click.option("--starts", "starts_file", type=click.Path(dir_okay=False, path_type=str),
              default=None, help="CSV of starts with a header: x,y[,theta][,name]"
                                 "[,goal_x,goal_y[,goal_theta]]; a start with goal columns "
                                 "goes to its own goal, which the potential must hold "
                                 "(solve --starts adds them). goal_theta (radians on a "
                                 "world-frame map, degrees on a grid) is the heading of the "
                                 "last pose: a point robot's last pose takes it, a shaped "
                                 "robot turns to it at the goal. - reads it from standard "
                                 "input.")
@planner_option
@robot_radius_option
@goal_tolerance_option
@clearance_option
@spacing_option
@fail_on_option
@click.option("-o", "--output", "outdir", type=click.Path(file_okay=False, path_type=str),
              default="out", show_default=True,
              help="Folder for paths.csv and summary.csv.")
@click.option("--overlay", type=click.Path(dir_okay=False, path_type=str), default=None,
              callback=png_output, help="Also draw the map, potential and paths into this PNG.")
@max_memory_option
@json_option
@quiet_option
@debug_option
def command(potential_path, scenario, start_args, starts_file, method, robot_radius,
            goal_tolerance, clearance, spacing, fail_on, outdir, overlay, max_memory, as_json,
            quiet):
    """Trace a path from every start down a saved potential, without solving again.

    Starts come from --start, --starts and the scenario's robots and starts.
    Exit 0 when every path reached its goal, 3 when some did not (summary.csv
    says why: unreachable, start_blocked, off_map, stuck, no_feasible_pose;
    --fail-on chooses which of them give exit 3).

    A goal (the scenario's, a robot's own, a goal column of --starts), a shape,
    source model, frame or goal tolerance the potential was not solved for is
    exit 2, naming it and the solve command that adds it.
    """
    t0 = time.perf_counter()
    solution, scen, frame = solution_and_scenario(potential_path, scenario, agree=True,
                                                  goal_tolerance=goal_tolerance)
    check_radius(solution, frame, robot_radius, scen, potential_path, scenario)
    check_tolerance(solution, frame, goal_tolerance, scen, potential_path, scenario)
    starts = collect_starts(frame, scen, start_args, starts_file, solution=solution,
                            goal_tolerance=goal_tolerance)
    if not starts:
        raise InputError("no starts: give --start X,Y, --starts FILE.csv, or a scenario "
                         "with robots or starts")
    out = Path(outdir)
    targets = [out / "paths.csv", out / "summary.csv", overlay]
    refuse_overwrite_inputs(targets, [potential_path, scen, starts_file])
    preflight_outputs(targets)
    planner, speed = planner_options(scen, method, frame, clearance=clearance, spacing=spacing,
                                     radius=solution.radius)
    if not quiet:
        for n in planner_notices(planner, starts, method=method, clearance=clearance,
                                 spacing=spacing):
            warn(n)
    guard_plan_memory(solution, starts, max_memory, spacing=planner.spacing)
    paths = plan_robots(solution, starts, planner, speed, potential_path=potential_path,
                        scenario_path=scenario, quiet=quiet or as_json,
                        starts_file=starts_file)
    # all of paths.csv, summary.csv and the overlay, or none; stdout first (see run)
    with output_batch():
        rows, outputs = write_plan_files(out, paths, solution, frame, overlay)
        return PlanReport(paths, planner, frame, rows, outputs, fail_on=fail_on).emit(
            as_json=as_json, quiet=quiet, t0=t0)
