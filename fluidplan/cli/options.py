"""Options shared by several commands, defined once."""

from __future__ import annotations

import click

from ..core.problem import PLANNERS, SOLVERS, SOURCE_MODELS

__all__ = ["common", "json_option", "quiet_option", "scenario_option", "solver_options",
           "planner_option", "max_memory_option"]


def common(f):
    """``--debug`` on every command (the group has it too)."""
    return click.option("--debug", is_flag=True, expose_value=False,
                        help="Show the traceback of any error.")(f)


json_option = click.option("--json", "as_json", is_flag=True,
                           help="Print one JSON document on stdout instead of a summary.")
quiet_option = click.option("-q", "--quiet", is_flag=True,
                            help="No progress and no summary; errors still go to stderr.")
scenario_option = click.option(
    "-s", "--scenario", type=click.Path(dir_okay=False, path_type=str), default=None,
    help="Scenario YAML (version 1): goal, sources, robots, options.")
planner_option = click.option(
    "--method", type=click.Choice(PLANNERS), default=None,
    help="Path tracer: sfm (Eq. 19-21), fdc (SFM + Eq. 22-24), or streamline "
         "(continuous, any-angle). Default: the scenario's, else streamline.")
max_memory_option = click.option(
    "--max-memory", type=str, default=None, metavar="SIZE",
    help="Refuse a job whose estimated memory exceeds SIZE (e.g. 4G, 500M). "
         "Default: the memory available on this machine.")


def solver_options(f):
    f = click.option("--tol", type=click.FloatRange(0, 0.5, min_open=True), default=None,
                     help="Relative residual ||b - A phi|| / ||b|| to reach [1e-10].")(f)
    f = click.option("--solver", type=click.Choice(SOLVERS), default=None,
                     help="auto = multigrid (flexible CG, K-cycle); mam = the seed's "
                          "4-level cycles; sor = the seed's GSO; direct = sparse LU.")(f)
    f = click.option("--source-model", type=click.Choice(SOURCE_MODELS), default=None,
                     help="distributed (default): every free cell emits, the goal drains; "
                          "point: the seed's point sources (the robots' starts).")(f)
    return f
