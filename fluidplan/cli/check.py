"""``fluidplan check SCENARIO``: validate inputs; write nothing."""

from __future__ import annotations

import click

from ..api import check_scenario
from ..io.scenario import load_scenario
from .console import emit_json, result, warn
from .options import debug_option, json_option, quiet_option
from .planning import WARNINGS

EPILOG = """\b
Examples:
  fluidplan check configs/demo.yaml
  fluidplan check configs/demo.yaml --json | jq '.starts[] | select(.reaches_goal == false)'
"""


@click.command("check", epilog=EPILOG)
@click.argument("scenario", type=click.Path(dir_okay=False, path_type=str))
@json_option
@quiet_option
@debug_option
def command(scenario, as_json, quiet):
    """Validate SCENARIO and its map, start list and robots; write nothing.

    Prints the map size, the free fraction, the number of free regions, and
    the region of every goal, source and start; warns about starts that
    cannot reach a goal.  Exit 0 when the inputs are valid, 2 when not.
    """
    doc = check_scenario(load_scenario(scenario))
    starts = doc["starts"]
    frame_kind = doc["frame"]
    failed = [s for s in starts if not s["reaches_goal"]]
    for s in failed[:WARNINGS]:        # named one by one up to plan's limit, then counted
        warn(f"start {s['name']!r} at {s['at']} cannot reach the goal: {s['status']} "
             f"({s['reason']})")
    if len(failed) > WARNINGS:
        warn(f"... and {len(failed) - WARNINGS} more starts that cannot reach the goal "
             "(--json lists all)")
    if as_json:
        emit_json(doc)
    elif not quiet:
        m = doc["map"]
        result(f"scenario {doc['scenario']}: valid")
        res = f", {m['resolution']} m/cell" if m["resolution"] else ""
        result(f"map {m['path']} ({m['kind']}): {m['width']} x {m['height']} cells{res}, "
                   f"{frame_kind} frame")
        result(f"free: {doc['free_fraction']:.1%} of cells ({doc['free_cells']:,}), "
                   f"{doc['regions']} free region{'s' if doc['regions'] != 1 else ''}")
        for g in doc["goals"]:
            result(f"goal {g['at']}: region {g['region']} ({g['region_cells']:,} cells)")
        for s in doc["sources"]:
            result(f"source {s['at']} rate {s['rate']:g}: region {s['region']}")
        ok = sum(1 for s in starts if s["reaches_goal"])
        result(f"starts: {len(starts)} ({ok} can reach a goal)")
        for s in starts[:50]:
            mark = "" if s["reaches_goal"] else f"  <- {s['status']}: {s['reason']}"
            shape = f" [{s['shape']}]" if s["shape"] else ""
            if s["shape"] and s["decided_by"]:
                mark += f" ({s['decided_by']})"
            result(f"  {s['name']}{shape} {s['at']}: region {s['region']}{mark}")
        if len(starts) > 50:
            result(f"  ... and {len(starts) - 50} more (--json lists all)")
    return 0
