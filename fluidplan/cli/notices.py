"""Requests that were not met as asked: what a command tells the user on stderr.

A run that did what was asked in another way than asked still exits 0, but
never silently (issue 14, class 15).  Exit 4 is kept for what SPEC.md says:
no solver of the chain -- the requested one, then its fallbacks -- reached
the tolerance or the float64 rounding floor of the map.  Reaching the floor
instead of a tolerance below it, or reaching the tolerance only by a
fallback, is exit 0 with a warning from :func:`solver_notices`.
"""

from __future__ import annotations

from ..core.solution import Solution

__all__ = ["solver_notices", "planner_notices", "goal_notices"]


def _potentials(solution: Solution):
    several = len(solution.by_goal) > 1
    for sol in solution.by_goal:
        where = ""
        if several:
            x, y = sol.frame.from_grid(*sol.goal)
            where = f" of goal [{float(x):g}, {float(y):g}]"
        yield f"the potential{where}", sol.point
        for space in sol.shapes.values():
            if space.potential is not None:
                shape = space.shape.describe()["type"]
                yield (f"the potential{where} of the {shape} robot's configuration space",
                       space.potential)


def goal_notices(solution: Solution) -> list[str]:
    """One sentence per goal a goal tolerance moved: where it was asked, where it went."""
    out = []
    frame = solution.frame
    for sol in solution.by_goal:
        ax, ay = sol.goal
        moved = [("", s) for s in sol.point.sinks] if sol.requested is not None else []
        for space in sol.shapes.values():
            sink = space.sink
            if sink is not None and (sink.x, sink.y) != (ax, ay) and (
                    not moved or (sink.x, sink.y) != (moved[0][1].x, moved[0][1].y)):
                moved.append((f" for the {space.shape.describe()['type']} robot", sink))
        for who, sink in moved:
            gx, gy = (float(v) for v in frame.from_grid(ax, ay))
            sx, sy = (float(v) for v in frame.from_grid(sink.x, sink.y))
            d = frame.length_from_grid(((sink.x - ax) ** 2 + (sink.y - ay) ** 2) ** 0.5)
            out.append(f"goal [{gx:g}, {gy:g}]{who}: the robot does not fit there; the sink "
                       f"moved to [{sx:g}, {sy:g}], {float(d):.3g} away (goal tolerance "
                       f"{frame.length_from_grid(sol.tolerance):g})")
    return out


def solver_notices(solution: Solution) -> list[str]:
    """One sentence per solved region whose solve did not go as requested."""
    out: list[str] = []
    for what, pot in _potentials(solution):
        regions = pot.info.get("regions") or [pot.info]
        for reg in regions:
            out.extend(_region_notices(what, reg, len(regions) > 1))
    return list(dict.fromkeys(out))


def _region_notices(what: str, reg: dict, several: bool) -> list[str]:
    where = f"{what} (free region {reg['label']})" if several and "label" in reg else what
    out = []
    requested, solver = reg.get("requested"), reg.get("solver")
    attempts = reg.get("attempts") or []
    if requested not in (None, "auto") and solver != requested and attempts:
        first = attempts[0]
        out.append(f"{where}: solver {requested!r} missed the tolerance (relative residual "
                   f"{first['residual']:.1e} after {first['iterations']} iterations); the "
                   f"fallback {solver!r} reached it")
    if reg.get("converged_by") == "rounding floor":
        out.append(f"{where}: the solve stopped at relative residual {reg['residual']:.1e}, "
                   f"the float64 rounding floor of this map, above the requested tolerance "
                   f"{reg['tol']:.1e}")
    return out


def planner_notices(planner, robots, *, method=None, clearance=None, spacing=None
                    ) -> list[str]:
    """Command-line planning options that some or all starts do not use."""
    out = []
    shaped = sum(1 for r in robots if r.shape is not None)
    if method is not None and shaped:
        who = ("the shaped robot follows its configuration space" if shaped == 1 else
               f"the {shaped} shaped robots follow their configuration spaces")
        out.append(f"--method {method} applies to point robots; {who}")
    if clearance is not None and clearance > 0 and planner.method != "shortest" and (
            shaped < len(robots)):
        out.append(f"--clearance is a preference of the method 'shortest'; the point robots "
                   f"of method {planner.method!r} do not keep it")
    if spacing is not None and not planner.tighten and shaped < len(robots):
        out.append("--spacing spaces tightened paths; with planner.tighten false the point "
                   "robots keep their cell-to-cell steps")
    return out
