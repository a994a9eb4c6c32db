"""``fluidplan bench table1|scale|quality|reuse|robots|all``: benchmarks against the peers.

Each subcommand measures fluidplan and its peers in the same run and prints
the tables (or ``--json``); ``--markdown FILE`` also writes them as Markdown
with the machine and the date (``make bench`` writes BENCHMARKS.md this way).
Peers are optional (``pip install 'fluidplan[bench]'``): a missing one is
reported as skipped.
"""

from __future__ import annotations

import math
import os
import sys
import time

import click

from ..errors import InputError
from ..io.atomic import atomic_write, output_batch, preflight_outputs
from .console import emit_json, result
from .inputs import refuse_overwrite_inputs
from .options import debug_option, json_option

ALL_EPILOG = """\b
Examples:
  fluidplan bench all --markdown BENCHMARKS.md      # what `make bench` runs (~10-15 min)
  fluidplan bench all --quick                       # a smoke run in seconds
  fluidplan bench table1 --json | jq '.rows[] | {M, mu, speedup}'
"""


def _ints(text: str | None, option: str) -> tuple[int, ...] | None:
    if text is None:
        return None
    try:
        vals = tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise InputError("must be a comma-separated list of integers", key=option,
                         value=text) from None
    if not vals or any(v < 1 for v in vals):
        raise InputError("must list positive integers", key=option, value=text)
    return vals


def _floats(text: str | None, option: str) -> tuple[float, ...] | None:
    if text is None:
        return None
    try:
        vals = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise InputError("must be a comma-separated list of numbers", key=option,
                         value=text) from None
    if not vals or any(not (math.isfinite(v) and v > 0) for v in vals):
        raise InputError("must list positive numbers", key=option, value=text)
    return vals


def _names(text: str | None, option: str, allowed) -> tuple[str, ...] | None:
    if text is None:
        return None
    vals = tuple(v.strip() for v in text.split(",") if v.strip())
    bad = [v for v in vals if v not in allowed]
    if not vals or bad:
        raise InputError(f"must list names from {', '.join(allowed)}", key=option,
                         value=text)
    return vals


def _clean(o):
    """JSON-safe: non-finite floats become null."""
    if isinstance(o, float):
        return o if math.isfinite(o) else None
    if isinstance(o, dict):
        return {str(k): _clean(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_clean(v) for v in o]
    try:
        import numpy as np

        if isinstance(o, np.floating):
            return _clean(float(o))
        if isinstance(o, np.integer):
            return int(o)
        if isinstance(o, np.ndarray):
            return _clean(o.tolist())
        if isinstance(o, np.bool_):
            return bool(o)
    except ImportError:  # pragma: no cover
        pass
    return o


def _output(sections, *, as_json, markdown, quick, command, t0, machine=None) -> int:
    from ..bench import report

    machine = machine or report.machine_info()
    machine["load_average_end"] = report._loadavg()
    total = time.perf_counter() - t0
    with output_batch():        # stdout first: a stdout that cannot be written leaves no file
        if markdown:
            text = report.render_markdown(sections, machine, command=command,
                                          total_seconds=total, quick=quick)
            with atomic_write(markdown, "w") as fh:
                fh.write(text)
        _emit(sections, machine, total, as_json=as_json, markdown=markdown)
    return 0


def _emit(sections, machine, total, *, as_json, markdown) -> None:
    from ..bench import report

    if as_json:
        if len(sections) == 1:
            doc = {"machine": machine, **report.section_json(sections[0])}
        else:
            doc = {"machine": machine, "seconds": total,
                   "benches": {s.name: report.section_json(s) for s in sections},
                   "targets": [g.as_dict() for s in sections for g in s.targets]}
        emit_json(_clean(doc))
    else:
        result(report.render_text(sections, machine), nl=False, escape=False)
        if markdown:
            result(f"wrote {markdown}")


def _start(markdown, scen_files=None):
    """Refuse a Markdown output that cannot be written or would overwrite an input (a
    ``.scen`` file or its map, given or bundled), before any benchmark runs."""
    from ..bench import report
    from ..bench.common import Log

    if markdown:
        if scen_files is not None:
            inputs = [f for scen in scen_files for f in (scen, scen.with_suffix(""))]
            refuse_overwrite_inputs([markdown], inputs)
        preflight_outputs([markdown])
    return report.machine_info(), time.perf_counter(), Log


def output_options(f):
    f = click.option("-q", "--quiet", is_flag=True,
                     help="No progress lines on stderr.")(f)
    f = click.option("--quick", is_flag=True,
                     help="Tiny sizes: a smoke run in seconds (the numbers mean nothing).")(f)
    f = click.option("--markdown", type=click.Path(dir_okay=False, path_type=str),
                     default=None, metavar="FILE",
                     help="Also write the tables, machine and date as Markdown to FILE.")(f)
    f = json_option(f)
    return debug_option(f)


def _command_line() -> str:
    """The command as typed when run from the console script, else the command path."""
    argv0 = sys.argv[0] if sys.argv else ""
    if argv0.endswith("fluidplan"):
        return " ".join(["fluidplan", *sys.argv[1:]])
    ctx = click.get_current_context(silent=True)
    return ctx.command_path if ctx is not None else "fluidplan bench"


# -- the group ------------------------------------------------------------------------------------

@click.group("bench", epilog=ALL_EPILOG)
@debug_option
def command():
    """Benchmarks against the peers (pyamg, scipy, scikit-fmm), measured side by side.

    \b
    table1   the seed's Table I: GSO vs MAM, beside the paper's numbers
    scale    solve time, iterations, residual, memory from 256² to 4096²
    quality  MovingAI paths: success, length/optimum, clearance, turning
    reuse    one solve + K traces vs K A* queries vs one Dijkstra
    robots   shaped robots and discs on ROS maps: success, cost, clearance, length
    all      all five (what `make bench` runs)

    Progress goes to stderr; tables (or --json) to stdout.
    """


TABLE1_EPILOG = """\b
Examples:
  fluidplan bench table1
  fluidplan bench table1 --sizes 64,128 --mu 1e-3 --json
"""


@command.command("table1", epilog=TABLE1_EPILOG)
@click.option("--sizes", default=None, metavar="M,...", help="Grid sizes M [64,128,256].")
@click.option("--mu", "mus", default=None, metavar="MU,...",
              help="Update thresholds µ of Eq. (27) [1e-3,5e-4].")
@output_options
def table1_cmd(sizes, mus, as_json, markdown, quick, quiet):
    """The seed's Table I: GSO vs MAM iterations and seconds on its Figure 1 room."""
    from ..bench import table1

    sizes = _ints(sizes, "--sizes") or table1.SIZES
    if any(m < 16 for m in sizes):
        raise InputError("the Figure 1 room needs M >= 16", key="--sizes", value=sizes)
    mus = _floats(mus, "--mu") or table1.MUS
    machine, t0, Log = _start(markdown)
    sec = table1.run(sizes=sizes, mus=mus, quick=quick, log=Log(quiet))
    return _output([sec], as_json=as_json, markdown=markdown, quick=quick,
                   command=_command_line(), t0=t0, machine=machine)


SCALE_EPILOG = """\b
Examples:
  fluidplan bench scale                                   # 256² ... 4096², ~6 min
  fluidplan bench scale --sizes 1024,2048 --families forest,maze3
  fluidplan bench scale --sizes 4096 --families forest --json
"""


@command.command("scale", epilog=SCALE_EPILOG)
@click.option("--sizes", default=None, metavar="N,...",
              help="Map sides [256,512,1024,2048,4096].")
@click.option("--families", default=None, metavar="NAME,...",
              help="Maps [forest,rooms,maze3,clutter,blobs,willow-up]; any of the "
                   "gallery's rooms, forest, caves, warehouse, serpentine, maze1, maze3, or "
                   "the held-out clutter, blobs, willow-up (upscaled Willow Garage, from "
                   "1024² up). Given explicitly, they run at every size.")
@click.option("--families-2048", "fam2048", default=None, metavar="NAME,...",
              help="Maps run above 1024² [forest,maze3,clutter,willow-up] (about 45 s "
                   "each at 2048²).")
@click.option("--families-4096", "fam4096", default=None, metavar="NAME,...",
              help="Families run at 4096² and above [forest] (about a minute each).")
@click.option("--sor-max", type=click.IntRange(0), default=None,
              help="Largest side for --solver sor, on open maps (forest, caves) [256].")
@click.option("--sa-max", type=click.IntRange(0), default=None,
              help="Largest side for pyamg smoothed aggregation [1024].")
@click.option("--peer-max", type=click.IntRange(0), default=None,
              help="Largest side for any pyamg or direct run [2048].")
@click.option("--direct-max", type=click.IntRange(0), default=None,
              help="Largest side for scipy's direct solver [1024].")
@output_options
def scale_cmd(sizes, families, fam2048, fam4096, sor_max, sa_max, peer_max, direct_max,
              as_json, markdown, quick, quiet):
    """Solve time, iterations, residual and peak memory as maps grow, against pyamg,
    scipy's direct solver and scipy's Dijkstra."""
    from ..bench import scale

    sizes = _ints(sizes, "--sizes") or scale.SIZES
    if any(s < 8 for s in sizes):
        raise InputError("map sides must be at least 8", key="--sizes", value=sizes)
    names = scale.MAP_NAMES
    given = _names(families, "--families", names)
    families = given or scale.FAMILIES_DEFAULT
    fam2048 = _names(fam2048, "--families-2048", names) or given or scale.FAMILIES_2048
    fam4096 = _names(fam4096, "--families-4096", names) or given or scale.FAMILIES_4096
    machine, t0, Log = _start(markdown)
    sec = scale.run(sizes=sizes, families=families, quick=quick,
                    sor_max=scale.SOR_MAX if sor_max is None else sor_max,
                    sa_max=scale.SA_MAX if sa_max is None else sa_max,
                    peer_max=scale.PEER_MAX if peer_max is None else peer_max,
                    direct_max=scale.DIRECT_MAX if direct_max is None else direct_max,
                    families_2048=fam2048, families_4096=fam4096,
                    sor_families=given or scale.SOR_FAMILIES, log=Log(quiet))
    return _output([sec], as_json=as_json, markdown=markdown, quick=quick,
                   command=_command_line(), t0=t0, machine=machine)


QUALITY_EPILOG = """\b
Examples:
  fluidplan bench quality                                 # the bundled MovingAI maps
  fluidplan bench quality --scen benchmarks/movingai/den520d.map.scen --longest 10
  fluidplan bench quality --methods shortest,streamline --json
"""


@command.command("quality", epilog=QUALITY_EPILOG)
@click.option("--scen", "scen_files", multiple=True,
              type=click.Path(dir_okay=False, path_type=str), metavar="FILE.scen",
              help="MovingAI scenario file(s); the map is FILE minus .scen. Repeatable. "
                   "Default: the ones bundled in benchmarks/movingai/.")
@click.option("--longest", type=click.IntRange(0), default=None,
              help="Longest problems per map [2].")
@click.option("--stratified", type=click.IntRange(0), default=None,
              help="Further problems per map, one per length stratum [2].")
@click.option("--methods", default=None, metavar="NAME,...",
              help="fluidplan methods besides the default [shortest,sfm,fdc,streamline].")
@output_options
def quality_cmd(scen_files, longest, stratified, methods, as_json, markdown, quick, quiet):
    """Path quality on MovingAI problems: success, length / published optimum, clearance,
    turning and time, beside an octile Dijkstra and scikit-fmm."""
    from pathlib import Path

    from ..bench import quality
    from ..core.problem import PLANNERS

    methods = _names(methods, "--methods", PLANNERS) or quality.METHODS
    files = None
    if scen_files:
        files = []
        for f in scen_files:
            p = Path(f)
            if not os.path.lexists(p):      # a FIFO or device: refused by the reader
                raise InputError("scenario file not found", path=p)
            if not p.name.endswith(".scen"):
                raise InputError("expected a MovingAI .scen file", path=p)
            files.append(p)
    machine, t0, Log = _start(markdown, quality.bundled_scen_files() if files is None else files)
    sec = quality.run(scen_files=files, methods=methods,
                      longest=quality.LONGEST if longest is None else longest,
                      stratified=quality.STRATIFIED if stratified is None else stratified,
                      quick=quick, log=Log(quiet))
    return _output([sec], as_json=as_json, markdown=markdown, quick=quick,
                   command=_command_line(), t0=t0, machine=machine)


REUSE_EPILOG = """\b
Examples:
  fluidplan bench reuse
  fluidplan bench reuse --starts 1,10,100,1000 --process-starts 1000
  fluidplan bench reuse --process-starts 1000,10000,100000   # ~10 min, ~15 GB here
"""


@command.command("reuse", epilog=REUSE_EPILOG)
@click.option("--family", default="forest", show_default=True, help="Map family.")
@click.option("--size", type=click.IntRange(16), default=1024, show_default=True,
              help="Map side.")
@click.option("--starts", "ks", default=None, metavar="K,...",
              help="Numbers of starts, in process [1,10,100,1000,10000,100000].")
@click.option("--process-starts", "pks", default=None, metavar="K,...",
              help="Numbers of starts for the whole `plan --reuse` command [1000,10000].")
@click.option("--astar-budget", type=click.FloatRange(0), default=None, metavar="SECONDS",
              help="Time for the A* queries; beyond it A* is extrapolated [20].")
@output_options
def reuse_cmd(family, size, ks, pks, astar_budget, as_json, markdown, quick, quiet):
    """One solve serving K starts, against K A* queries and one Dijkstra + K paths."""
    from ..bench import reuse
    from ..gallery import FAMILIES

    _names(family, "--family", tuple(FAMILIES))
    ks = _ints(ks, "--starts") or reuse.KS
    pks = _ints(pks, "--process-starts") or reuse.PROCESS_KS
    machine, t0, Log = _start(markdown)
    sec = reuse.run(family=family, size=size, ks=ks, process_ks=pks,
                    astar_budget=reuse.ASTAR_BUDGET if astar_budget is None else astar_budget,
                    quick=quick, log=Log(quiet))
    return _output([sec], as_json=as_json, markdown=markdown, quick=quick,
                   command=_command_line(), t0=t0, machine=machine)


ROBOTS_EPILOG = """\b
Examples:
  fluidplan bench robots                                  # 4 ROS maps + grid maps, ~12 min
  fluidplan bench robots --maps depot,tb3_sandbox --movingai den520d --families rooms
  fluidplan bench robots --maps /path/to/map.yaml --families '' --movingai '' --json
"""


def _list(text, option, allowed=None):
    """A comma-separated list; '' means none; None the bench's default."""
    if text is None:
        return None
    if not text.strip():
        return ()
    return _names(text, option, allowed) if allowed else tuple(
        v.strip() for v in text.split(",") if v.strip())


@command.command("robots", epilog=ROBOTS_EPILOG)
@click.option("--maps", default=None, metavar="NAME|PATH,...",
              help="ROS maps: names in benchmarks/rosmaps/ or paths to map YAMLs "
                   "[warehouse,depot,willow-2010-02-18-0.10,tb3_sandbox]; '' for none.")
@click.option("--movingai", default=None, metavar="NAME|PATH,...",
              help="MovingAI maps for the length table: names in benchmarks/movingai/ or "
                   ".map paths [den520d,Berlin_0_256]; '' for none.")
@click.option("--families", default=None, metavar="NAME,...",
              help="Generated map families for the length table [all of "
                   "fluidplan.gallery.FAMILIES]; '' for none.")
@click.option("--size", type=click.IntRange(16), default=None,
              help="Side of the generated maps [256].")
@output_options
def robots_cmd(maps, movingai, families, size, as_json, markdown, quick, quiet):
    """Shaped robots and TurtleBot3 discs on ROS maps (issue 12): success checked by a
    footprint oracle, shaped and fleet cost, clearance beside a Nav2-style peer, and
    length against the exact optimum at a clearance."""
    from ..bench import robots
    from ..gallery import FAMILIES

    machine, t0, Log = _start(markdown)
    sec = robots.run(maps=_list(maps, "--maps"), movingai=_list(movingai, "--movingai"),
                     families=_list(families, "--families", tuple(FAMILIES)),
                     size=size, quick=quick,
                     log=Log(quiet))
    return _output([sec], as_json=as_json, markdown=markdown, quick=quick,
                   command=_command_line(), t0=t0, machine=machine)


@command.command("all", epilog=ALL_EPILOG)
@output_options
def all_cmd(as_json, markdown, quick, quiet):
    """table1, scale, quality, reuse and robots with their defaults, one after the other."""
    from ..bench import quality, reuse, robots, scale, table1

    machine, t0, Log = _start(markdown, quality.bundled_scen_files())
    log = Log(quiet)
    sections = [table1.run(quick=quick, log=log), scale.run(quick=quick, log=log),
                quality.run(quick=quick, log=log, missing_ok=True),
                reuse.run(quick=quick, log=log),
                robots.run(quick=quick, log=log)]
    log(f"all: {time.perf_counter() - t0:.0f} s")
    return _output(sections, as_json=as_json, markdown=markdown, quick=quick,
                   command=_command_line(), t0=t0, machine=machine)
