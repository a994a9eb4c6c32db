"""What ``plan`` and ``run`` share: planning options, the plan, its files and its report."""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path

from ..core.path import PlannedPath, Status
from ..core.planner import MissingGoalError, MissingShapeError, Planner
from ..core.problem import PlannerOptions, SpeedOptions
from ..core.solution import Solution
from ..errors import InputError
from ..io.paths_csv import write_paths_csv, write_summary_csv
from .console import emit_json, plan_with_progress, result, warn
from .exitcodes import ExitCode
from .options import DEFAULT_FAIL_ON, planner_overrides

__all__ = ["planner_options", "plan_robots", "write_plan_files", "PlanReport", "WARNINGS",
           "status_counts"]

#: Starts named one by one on stderr when they do not reach their goal; the rest are counted.
WARNINGS = 20



def planner_options(scenario, method: str | None, frame, *, clearance=None, spacing=None,
                    radius: float = 0.0) -> tuple[PlannerOptions, SpeedOptions]:
    """The scenario's planner and speed options (or the defaults), with the command line's
    ``--method``, ``--clearance`` and ``--spacing`` (frame units); a clearance neither asks
    for is the frame's default beyond the robots' ``radius`` (cells)."""
    if scenario is not None:
        planner, speed = scenario.problem.planner, scenario.problem.speed
    else:
        planner, speed = PlannerOptions(), SpeedOptions()
    if method is not None:
        planner = replace(planner, method=method)
    planner = planner_overrides(planner, frame, clearance=clearance, spacing=spacing)
    return planner.for_radius(frame, radius), speed


def plan_robots(solution: Solution, robots, planner: PlannerOptions, speed: SpeedOptions, *,
                potential_path=None, scenario_path=None, quiet=True, starts_file=None
                ) -> list[PlannedPath]:
    """Plan every robot; a shape or goal the saved solution lacks names the command that
    adds it.  Progress on stderr (a terminal, not ``quiet``) for many starts."""
    out = potential_path or "potential.npz"
    try:
        return plan_with_progress(Planner(solution, planner, speed), robots, quiet=quiet)
    except MissingShapeError as exc:
        scen = scenario_path or "SCENARIO.yaml"
        raise InputError(f"{exc.message}; solve for it with: fluidplan solve -s {scen} -o {out}",
                         path=potential_path) from None
    except MissingGoalError as exc:
        frame = solution.frame
        if scenario_path is not None:
            how = f"-s {scenario_path}"
        else:
            how = "MAP " + " ".join(
                "--goal " + ",".join(f"{float(v):g}" for v in frame.from_grid(*s.goal))
                for s in solution.by_goal)
            if solution.tolerance > 0:
                how += f" --goal-tolerance {frame.length_from_grid(solution.tolerance):g}"
        if starts_file is not None:
            how += f" --starts {starts_file}"
        raise InputError(f"{exc.message}; plan --reuse never solves: add it with: fluidplan "
                         f"solve {how} -o {out}", path=potential_path) from None


def picture_of(solution: Solution):
    """What a picture of ``solution`` draws: its (first goal's) potential over the map as
    loaded, with the marker of every goal solved."""
    from ..overlay import on_map

    return on_map(solution.point, solution.grid,
                  sinks=[e for sol in solution.by_goal for e in sol.point.sinks])


def write_plan_files(outdir: Path, paths, solution: Solution, frame, overlay=None) -> tuple[
        list[dict], dict[str, str]]:
    """``paths.csv``, ``summary.csv`` and the overlay; returns the summary rows and outputs."""
    goal = solution.point.sinks[0]
    write_paths_csv(outdir / "paths.csv", paths, frame)
    rows = write_summary_csv(outdir / "summary.csv", paths, frame,
                             default_goal=(goal.x, goal.y))
    outputs = {"paths": str(outdir / "paths.csv"), "summary": str(outdir / "summary.csv")}
    if overlay is not None:
        from ..io.images import save_png
        from ..overlay import render_overlay

        save_png(render_overlay(picture_of(solution), paths).image, overlay)
        outputs["overlay"] = str(overlay)
    return rows, outputs


def status_counts(paths) -> dict[str, int]:
    """Paths per status, every status named (0 for none), in the order of :class:`Status`."""
    counts = {str(s): 0 for s in Status}
    for p in paths:
        counts[str(p.status)] += 1
    return counts


@dataclass
class PlanReport:
    """The outcome of a batch of paths: what stdout says, what stderr warns, the exit code.

    ``fail_on``: the statuses that give exit 3 (``--fail-on``; default all but reached).
    """

    paths: list[PlannedPath]
    planner: PlannerOptions
    frame: object
    rows: list[dict]
    outputs: dict[str, str]
    fail_on: frozenset[str] = DEFAULT_FAIL_ON

    @property
    def reached(self) -> int:
        return sum(1 for p in self.paths if p.status == Status.REACHED)

    @property
    def exit_code(self) -> int:
        failed = any(str(p.status) in self.fail_on for p in self.paths)
        return int(ExitCode.NOT_REACHED if failed else ExitCode.OK)

    def document(self, t0: float) -> dict:
        """The ``--json`` document (without the schema version and angle unit that
        :func:`emit_json` adds); ``compute_seconds`` counts from ``t0``."""
        return {"method": self.planner.method, "tighten": self.planner.tighten,
                "clearance": self.planner.clearance * self.frame.cell_size,
                "paths": self.rows, "reached": self.reached, "total": len(self.paths),
                "counts": status_counts(self.paths), "outputs": self.outputs,
                "frame": self.frame.kind, "angle_unit": self.frame.angle_unit,
                "fail_on": sorted(self.fail_on), "exit_code": self.exit_code,
                "compute_seconds": time.perf_counter() - t0}

    def warnings(self) -> list[str]:
        """One line per path that did not reach its goal, up to :data:`WARNINGS`, then a count."""
        failed = [p for p in self.paths if p.status != Status.REACHED]
        lines = [f"{p.name}: {p.status} ({p.reason})" for p in failed[:WARNINGS]]
        if len(failed) > WARNINGS:
            lines.append(f"... and {len(failed) - WARNINGS} more that did not reach their "
                         "goal (summary.csv gives each reason)")
        return lines

    def summary(self) -> str:
        """The one-line summary of the paths and the files written."""
        detail = ", ".join(f"{v} {k}" for k, v in sorted(status_counts(self.paths).items())
                           if v)
        return (f"{len(self.paths)} paths ({self.planner.method}): {detail}; wrote "
                + ", ".join(self.outputs.values()))

    def emit(self, *, as_json: bool, quiet: bool, t0: float) -> int:
        """Print the summary (or the JSON document) and the warnings; return the exit code."""
        if as_json:
            emit_json(self.document(t0))
        elif not quiet:
            result(self.summary())
            for line in self.warnings():
                warn(line)
        return self.exit_code
