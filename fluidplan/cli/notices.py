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

__all__ = ["solver_notices", "planner_notices"]


def _potentials(solution: Solution):
    yield "the potential", solution.point
    for space in solution.shapes.values():
        if space.potential is not None:
            shape = space.shape.describe()["type"]
            yield f"the potential of the {shape} robot's configuration space", space.potential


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
