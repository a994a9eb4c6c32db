"""Options shared by several commands, and the callbacks that parse them, defined once.

As in rasterio's ``rio/options.py``: a callback turns the text of an option into
the value the library takes, or raises ``click.BadParameter`` naming the
option.  Limits on values belong to the library's option objects
(:mod:`fluidplan.core.problem`); the commands turn their errors into the
option's name.
"""

from __future__ import annotations

import math
import os
import re
import stat
from dataclasses import replace

import click

from ..core.path import Status
from ..core.problem import PLANNERS, SOLVERS, SOURCE_MODELS, SolverOptions
from ..errors import InputError
from ..io.numbers import NUMBER_FORM, parse_number
from ..io.starts_csv import MAX_COORDINATE

__all__ = ["debug_option", "json_option", "quiet_option", "scenario_option", "solver_options",
           "planner_option", "max_memory_option", "goal_option", "start_option",
           "goal_tolerance_option",
           "robot_radius_option", "clearance_option", "spacing_option", "planner_overrides",
           "parse_point", "parse_size", "NUMBER", "png_output", "fail_on_option",
           "parse_fail_on", "DEFAULT_FAIL_ON"]


def debug_option(f):
    """``--debug`` on every command (the group has it too)."""
    return click.option("--debug", is_flag=True, expose_value=False,
                        help="Show the traceback of any error.")(f)


def parse_point(text: str, option: str, *, allow_theta: bool) -> tuple[float, ...]:
    """``X,Y`` or ``X,Y,THETA`` from the command line; ``click.BadParameter`` if malformed."""
    parts = [p.strip() for p in text.split(",")]
    sizes = (2, 3) if allow_theta else (2,)
    form = "X,Y[,THETA]" if allow_theta else "X,Y"

    def bad(message):
        return click.BadParameter(f"{message} (got {text!r})", param_hint=option)

    if len(parts) not in sizes:
        raise bad(f"must be {form}")
    vals = []
    for p in parts:
        try:
            v = parse_number(p)         # ASCII decimals: not "3_0", not Unicode digits
        except ValueError:
            raise bad(f"must be {form} with numbers") from None
        if not math.isfinite(v):
            raise bad("values must be finite")
        if abs(v) > MAX_COORDINATE:
            raise bad(f"values must be at most {MAX_COORDINATE:g} in size")
        vals.append(v)
    return tuple(vals)


class Number(click.ParamType):
    """A number option read as every number of fluidplan is (:func:`parse_number`: ASCII
    decimals, not ``3_0`` nor Unicode digits, which click's ``float`` accepts)."""

    name = "number"

    def convert(self, value, param, ctx):
        if isinstance(value, float):
            return value
        try:
            return parse_number(str(value))
        except ValueError:
            self.fail(f"{value!r} is not {NUMBER_FORM}", param, ctx)


NUMBER = Number()


def png_output(ctx, param, value):
    """A PNG output's path: it must end in ``.png`` (the only image format written), unless
    it names a FIFO, a terminal or a null device, which are written through."""
    if value is None:
        return None
    if os.path.splitext(value)[1].lower() != ".png" and not _special_file(value):
        raise click.BadParameter(f"only PNG images are written; name the file *.png "
                                 f"(got {value!r})")
    return value


def _special_file(path) -> bool:
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):
        return False
    return stat.S_ISFIFO(mode) or stat.S_ISCHR(mode)


def _goal(ctx, param, value):
    return tuple(parse_point(v, "--goal", allow_theta=True) for v in value or ())


def _starts(ctx, param, value):
    return tuple(parse_point(v, "--start", allow_theta=True) for v in value or ())


_UNITS = {"": 1, "B": 1, "K": 1 << 10, "KB": 1 << 10, "M": 1 << 20, "MB": 1 << 20,
          "G": 1 << 30, "GB": 1 << 30, "T": 1 << 40, "TB": 1 << 40}
#: The largest size an option may give (1 PiB): more than any machine, far from overflow.
MAX_SIZE = 1 << 50
_SIZE = re.compile(r"\s*([0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE]([+-]?[0-9]+))?\s*([KMGT]?I?B?)\s*",
                   re.ASCII | re.IGNORECASE)


def parse_size(text: str, option: str = "--max-memory") -> int:
    """``"4G"`` -> bytes; raises ``click.BadParameter``.

    A positive decimal in ASCII digits with an optional unit (B, K, M, G, T,
    with or without ``B``/``iB``, powers of 1024), at least 1 byte and at most
    :data:`MAX_SIZE`: ``inf``, ``nan`` and ``1e400G`` are not sizes.
    """
    m = _SIZE.fullmatch(text)
    unit = (m.group(3) if m else "").upper().replace("IB", "B")
    if m is None or unit not in _UNITS or (unit == "B" and m.group(3).upper() == "IB"):
        raise click.BadParameter(f"{text!r} is not a size like 4G or 500M", param_hint=option)
    exponent = int(m.group(2) or 0)
    if abs(exponent) > 30:
        raise click.BadParameter(f"{text!r} is not a size between 1 byte and "
                                 f"{MAX_SIZE >> 50} PiB", param_hint=option)
    value = float(m.group(1)) * 10.0 ** exponent * _UNITS[unit]
    if not (1 <= value <= MAX_SIZE):
        raise click.BadParameter(f"{text!r} is not a size between 1 byte and "
                                 f"{MAX_SIZE >> 50} PiB", param_hint=option)
    return int(value)


def _tol(ctx, param, value):
    """``--tol``, checked by the solver options that own its limits."""
    if value is None:
        return None
    try:
        SolverOptions(tol=value)
    except InputError as exc:
        raise click.BadParameter(f"{exc.message} (got {value!r})", param_hint="--tol") from None
    return value


def _size(ctx, param, value):
    return None if value is None else parse_size(value)


json_option = click.option("--json", "as_json", is_flag=True,
                           help="Print one JSON document on stdout instead of a summary.")
quiet_option = click.option("-q", "--quiet", is_flag=True,
                            help="No progress and no summary; errors still go to stderr.")
scenario_option = click.option(
    "-s", "--scenario", type=click.Path(dir_okay=False, path_type=str), default=None,
    help="Scenario YAML (version 1): goal, sources, robots, options.")
planner_option = click.option(
    "--method", type=click.Choice(PLANNERS), default=None,
    help="Path tracer: shortest (the shortest route over all moves, keeping the preferred "
         "clearance where it can; the default), descent (the shortest of the paths along "
         "which phi falls, Theorem 2), sfm (Eq. 19-21), fdc (SFM + Eq. 22-24), or streamline "
         "(continuous, any-angle). Default: the scenario's, else shortest.")
max_memory_option = click.option(
    "--max-memory", "max_memory", type=str, default=None, metavar="SIZE", callback=_size,
    help="Refuse a job whose estimated memory exceeds SIZE (e.g. 4G, 500M). "
         "Default: the memory available on this machine.")
goal_option = click.option(
    "--goal", "goal", metavar="X,Y[,YAW]", multiple=True, callback=_goal,
    help="The sink, in the map's frame (grid: column,row; ROS: world metres). Repeat it to "
         "solve several goals of the map into one potential.npz (the first is the default "
         "goal of starts without their own); the goal_x,goal_y columns of --starts add "
         "theirs. YAW (radians counter-clockwise from +x on a world-frame map, degrees on a "
         "grid) does not change the solve.")
start_option = click.option(
    "--start", "start_args", multiple=True, metavar="X,Y[,THETA]", callback=_starts,
    help="A start in the map's frame; repeatable.")


def _length(option):
    def check(ctx, param, value):
        if value is None:
            return None
        if not (math.isfinite(value) and value >= 0):
            raise click.BadParameter(f"must be a length of at least 0 (got {value!r})",
                                     param_hint=option)
        return value
    return check


robot_radius_option = click.option(
    "--robot-radius", type=NUMBER, default=None, metavar="R", callback=_length("--robot-radius"),
    help="Plan point starts as discs of radius R (map units: metres on a ROS map): paths "
         "keep R from every wall. Default: the scenario's robot.radius, else 0.")
clearance_option = click.option(
    "--clearance", type=NUMBER, default=None, metavar="C", callback=_length("--clearance"),
    help="Keep C (map units) from walls beyond the robot's radius where the free space "
         "allows, as much as it allows elsewhere; never a reason to fail. Default: the "
         "scenario's planner.clearance, else on a world-frame map 0.55 m from the robot's "
         "centre (Nav2's stock inflation radius; 0.55 - R beyond a radius R) and 0 on a grid.")
spacing_option = click.option(
    "--spacing", type=NUMBER, default=None, metavar="D", callback=_length("--spacing"),
    help="Poses at most D apart along every path (map units). Default: one cell.")


goal_tolerance_option = click.option(
    "--goal-tolerance", "goal_tolerance", type=NUMBER, default=None, metavar="T",
    callback=_length("--goal-tolerance"),
    help="A goal on an obstacle (or where the robot does not fit) moves to the nearest "
         "cell within T (map units) where it fits, and the outputs say where. Default: "
         "the scenario's goal_tolerance, else 0: such a goal is an error (exit 2). "
         "plan --reuse checks it against the one the potential was solved with.")


#: The statuses ``--fail-on`` may name: every one but ``reached``, which never fails.
FAIL_ON_STATUSES = tuple(str(s) for s in Status if s != Status.REACHED)
#: Without ``--fail-on``: every status but ``reached`` gives exit 3 (SPEC.md).
DEFAULT_FAIL_ON = frozenset(FAIL_ON_STATUSES)


def parse_fail_on(text: str, option: str = "--fail-on") -> frozenset[str]:
    """``"stuck,off_map"`` -> the statuses that give exit 3; ``click.BadParameter``
    naming the valid ones for any other name (``reached`` included: it never fails)."""
    names = [n.strip() for n in text.split(",")]
    valid = ", ".join(FAIL_ON_STATUSES)
    if not any(names):
        raise click.BadParameter(f"name at least one status of: {valid} (got {text!r})",
                                 param_hint=option)
    bad = [n for n in names if n not in FAIL_ON_STATUSES]
    if bad:
        why = ("'reached' never gives exit 3; " if bad == ["reached"] else
               f"unknown status {', '.join(repr(b) for b in bad)}; ")
        raise click.BadParameter(f"{why}valid statuses: {valid} (got {text!r})",
                                 param_hint=option)
    return frozenset(names)


def _fail_on(ctx, param, value):
    return DEFAULT_FAIL_ON if value is None else parse_fail_on(value)


fail_on_option = click.option(
    "--fail-on", "fail_on", metavar="STATUS,...", default=None, callback=_fail_on,
    help="The path statuses that give exit 3, comma-separated, of: "
         + ", ".join(FAIL_ON_STATUSES) + ". Default: all of them (every status but "
         "reached); e.g. --fail-on unreachable,stuck lets blocked and off-map starts pass.")


def planner_overrides(planner, frame, *, clearance=None, spacing=None):
    """``planner`` with the command line's ``--clearance`` and ``--spacing`` (frame units)."""
    kw = {}
    if clearance is not None:
        kw["clearance"] = clearance / frame.cell_size
    if spacing is not None:
        if spacing <= 0:
            raise click.BadParameter("must be a positive length", param_hint="--spacing")
        kw["spacing"] = spacing / frame.cell_size
    return replace(planner, **kw) if kw else planner


def solver_options(f):
    f = click.option("--tol", type=NUMBER, default=None, callback=_tol,
                     help="Relative residual ||b - A phi|| / ||b|| to reach, between 0 and 1 "
                          "[1e-10].")(f)
    f = click.option("--solver", type=click.Choice(SOLVERS), default=None,
                     help="auto = multigrid (flexible CG, K-cycle); mam = the seed's "
                          "4-level cycles; sor = the seed's GSO; direct = sparse LU.")(f)
    f = click.option("--source-model", type=click.Choice(SOURCE_MODELS), default=None,
                     help="distributed (default): every free cell emits, the goal drains; "
                          "point: the seed's point sources (the robots' starts).")(f)
    return f
