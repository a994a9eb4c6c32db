"""Planning and writing the outputs of ``plan`` and ``run`` (shared)."""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import click

from ..core.descent import REACHED
from ..core.problem import PlannerOptions, SpeedOptions
from ..io.tables import write_paths_csv, write_summary_csv
from .exitcodes import ExitCode
from .report import emit_json


def plan_all(pot, starts, *, method=None, planner: PlannerOptions | None = None,
             speed: SpeedOptions | None = None):
    planner = planner or PlannerOptions()
    if method is not None:
        planner = replace(planner, method=method)
    paths = pot.plan(starts, method=planner.method, rho=planner.rho,
                     tighten_paths=planner.tighten, speed=speed or SpeedOptions(),
                     max_steps=planner.max_steps)
    return paths, planner


def write_plan_outputs(pot, starts, frame, outdir: Path, *, method=None, planner=None,
                       speed=None, overlay=None, as_json=False, quiet=False, t0=None,
                       extra_outputs=None) -> int:
    t0 = t0 if t0 is not None else time.perf_counter()
    paths, planner = plan_all(pot, starts, method=method, planner=planner, speed=speed)
    goal = pot.sinks[0]
    write_paths_csv(outdir / "paths.csv", paths, frame)
    rows = write_summary_csv(outdir / "summary.csv", paths, frame,
                             default_goal=(goal.x, goal.y))
    outputs = dict(extra_outputs or {})
    outputs.update({"paths": str(outdir / "paths.csv"), "summary": str(outdir / "summary.csv")})
    if overlay is not None:
        from ..io.images import save_png
        from ..overlay import render_overlay

        save_png(render_overlay(pot, paths).image, overlay)
        outputs["overlay"] = str(overlay)
    reached = sum(1 for p in paths if p.status == REACHED)
    code = ExitCode.OK if reached == len(paths) else ExitCode.NOT_REACHED
    if as_json:
        emit_json({"method": planner.method, "tighten": planner.tighten, "paths": rows,
                   "reached": reached, "total": len(paths), "outputs": outputs,
                   "frame": frame.kind, "seconds": time.perf_counter() - t0})
    elif not quiet:
        counts: dict[str, int] = {}
        for p in paths:
            counts[p.status] = counts.get(p.status, 0) + 1
        detail = ", ".join(f"{v} {k}" for k, v in sorted(counts.items()))
        click.echo(f"{len(paths)} paths ({planner.method}): {detail}; wrote "
                   + ", ".join(outputs.values()))
        for p in paths:
            if p.status != REACHED:
                click.echo(f"fluidplan: warning: {p.name}: {p.status}", err=True)
    return int(code)
