"""``fluidplan check SCENARIO``: validate inputs; write nothing."""

from __future__ import annotations

import click

from ..core.potential import emission, estimate_solve_bytes
from ..errors import InputError
from ..io.scenario import load_scenario
from .options import common, json_option, quiet_option
from .report import emit_json

EPILOG = """\b
Examples:
  fluidplan check configs/demo.yaml
  fluidplan check configs/demo.yaml --json | jq '.starts[] | select(.reaches_goal == false)'
"""


def _point(frame, x, y):
    fx, fy = frame.from_grid(x, y)
    return [round(float(fx), 6), round(float(fy), 6)]


@click.command("check", epilog=EPILOG)
@click.argument("scenario", type=click.Path(dir_okay=False, path_type=str))
@json_option
@quiet_option
@common
def command(scenario, as_json, quiet):
    """Validate SCENARIO and its map, start list and robots; write nothing.

    Prints the map size, the free fraction, the number of free regions, and
    the region of every goal, source and start; warns about starts that
    cannot reach a goal.  Exit 0 when the inputs are valid, 2 when not.
    """
    scen = load_scenario(scenario)
    problem = scen.problem
    grid = scen.grid
    frame = scen.frame
    sizes = {}
    labels = grid.regions
    for s in problem.sinks:
        lab = grid.region_of(s.cell)
        sizes[lab] = int((labels == lab).sum())
    try:
        _, sources, _ = emission(problem)
    except InputError as exc:
        raise exc.at(path=scen.path) from None
    goal_regions = {grid.region_of(s.cell) for s in problem.sinks}
    starts = []
    for r in scen.all_starts:
        row, col = r.cell
        lab = grid.region_of((row, col))
        starts.append({"name": r.name, "at": _point(frame, r.x, r.y), "region": lab,
                       "shape": None if r.shape is None else r.shape.describe()["type"],
                       "reaches_goal": lab in goal_regions and lab != 0})
    doc = {
        "scenario": str(scen.path),
        "map": {"path": str(scen.map.path), "kind": scen.map.kind, "width": grid.width,
                "height": grid.height, "resolution": grid.resolution,
                "sha256": grid.sha256},
        "frame": frame.kind,
        "free_fraction": grid.free_fraction,
        "free_cells": int(grid.free.sum()),
        "regions": grid.region_count,
        "source_model": problem.source_model,
        "goals": [{"at": _point(frame, s.x, s.y), "rate": -s.rate,
                   "region": grid.region_of(s.cell), "region_cells": sizes[grid.region_of(
                       s.cell)]} for s in problem.sinks],
        "sources": [{"at": _point(frame, s.x, s.y), "rate": s.rate,
                     "region": grid.region_of(s.cell)} for s in sources],
        "starts": starts,
        "estimated_solve_bytes": estimate_solve_bytes(grid.shape, sum(sizes.values())),
    }
    for s in starts:
        if not s["reaches_goal"]:
            click.echo(f"fluidplan: warning: start {s['name']!r} at {s['at']} lies in free "
                       f"region {s['region']}, which holds no goal: it cannot reach it",
                       err=True)
    if as_json:
        emit_json(doc)
    elif not quiet:
        m = doc["map"]
        click.echo(f"scenario {doc['scenario']}: valid")
        res = f", {m['resolution']} m/cell" if m["resolution"] else ""
        click.echo(f"map {m['path']} ({m['kind']}): {m['width']} x {m['height']} cells{res}, "
                   f"{frame.kind} frame")
        click.echo(f"free: {doc['free_fraction']:.1%} of cells ({doc['free_cells']:,}), "
                   f"{doc['regions']} free region{'s' if doc['regions'] != 1 else ''}")
        for g in doc["goals"]:
            click.echo(f"goal {g['at']}: region {g['region']} ({g['region_cells']:,} cells)")
        for s in doc["sources"]:
            click.echo(f"source {s['at']} rate {s['rate']:g}: region {s['region']}")
        ok = sum(1 for s in starts if s["reaches_goal"])
        click.echo(f"starts: {len(starts)} ({ok} can reach a goal)")
        for s in starts[:50]:
            mark = "" if s["reaches_goal"] else "  <- cannot reach a goal"
            shape = f" [{s['shape']}]" if s["shape"] else ""
            click.echo(f"  {s['name']}{shape} {s['at']}: region {s['region']}{mark}")
        if len(starts) > 50:
            click.echo(f"  ... and {len(starts) - 50} more (--json lists all)")
    return 0
