"""The guard that refuses a solve that will not fit in memory, before it starts."""

from __future__ import annotations

import numpy as np

from ..core.grid import cell_of
from ..core.potential import estimate_solve_bytes
from ..core.problem import Problem
from ..errors import ResourceError
from ..system import available_memory, hard_memory_limit, memory_limits

__all__ = ["guard_memory", "available_memory", "memory_limit"]


def kept_goal_bytes(problem: Problem, goals=()) -> int:
    """What every goal but the first keeps once solved: one float64 potential per cell for
    the points and one per robot shape (the hierarchy and the solve's work arrays are
    shared, one goal at a time).  Goals are told apart by cell, as the solver does."""
    cells = {cell_of(x, y)
             for x, y in [*goals, *(r.goal for r in problem.robots if r.goal is not None)]}
    cells -= {s.cell for s in problem.sinks}
    shapes = {r.shape.key for r in problem.robots if r.shape is not None}
    return len(cells) * 8 * problem.grid.free.size * (1 + len(shapes))


def guard_memory(problem: Problem, max_memory: int | None, goals=()) -> int:
    """Refuse a solve whose memory estimate exceeds the limit, before allocating it.

    The cheap bounds come first: the map's size alone (a refusal without
    labelling its regions, which costs 4+ bytes a cell itself), then every
    free cell; only when the limit falls in between are the goal's regions
    counted for the exact estimate.  Goals beyond the first (``goals``, grid
    ``(x, y)``, and the robots' own) add what each keeps
    (:func:`kept_goal_bytes`).
    """
    grid = problem.grid
    limit, src = memory_limit(max_memory)
    factor = _virtual_factor(problem.solver.method, src)
    kept = kept_goal_bytes(problem, goals)
    also = f", and {_gib(kept)} GiB the further goals keep" if kept else ""

    def refuse(need: int, what: str):
        return ResourceError(
            f"solving this map needs about {_gib(need)} GiB ({what}{also}) but the limit "
            f"is {_gib(limit)} GiB ({src})", path=grid.source)

    method = problem.solver.method
    floor = int(factor * estimate_solve_bytes(grid.shape, 0, method)) + kept
    if limit is not None and floor > limit:
        raise refuse(floor, f"at the least, for its {grid.width} x {grid.height} cells alone")
    n_free = int(np.count_nonzero(grid.free))
    upper = int(factor * estimate_solve_bytes(grid.shape, n_free, method)) + kept
    if limit is None or upper <= limit:
        return upper
    labels = grid.regions
    n = 0
    seen = set()
    for s in problem.sinks:
        lab = grid.region_of(s.cell)
        if lab and lab not in seen:
            seen.add(lab)
            n += int(np.count_nonzero(labels == lab))
    need = int(factor * estimate_solve_bytes(grid.shape, n, method)) + kept
    if need > limit:
        raise refuse(need, f"{n:,} free cells to solve in a {grid.width} x {grid.height} map")
    return need


#: Address space a solve maps per byte of its resident estimate, where the two differ: the
#: sparse LU (SuperLU) reserves far more than it touches (a 1024^2 maze: 3.0 GiB mapped,
#: 0.6 GiB resident, against an estimate of 2.0 GiB).  Under ``ulimit -v`` it is the
#: mapping that fails, and SuperLU then crashes instead of reporting it.
ADDRESS_SPACE_FACTOR = {"direct": 1.6}


def _virtual_factor(method: str, source: str) -> float:
    return ADDRESS_SPACE_FACTOR.get(method, 1.0) if source.startswith("address-space") else 1.0


def memory_limit(max_memory: int | None) -> tuple[int | None, str]:
    """The bytes a job may use, and what sets that: ``--max-memory`` if given, but never more
    than a hard limit (``ulimit -v``, a cgroup) allows; else the smallest limit known
    (:mod:`fluidplan.system`)."""
    hard = hard_memory_limit()
    if max_memory is not None:
        if hard is not None and hard.bytes < max_memory:
            return hard.bytes, hard.source
        return max_memory, "--max-memory"
    limits = memory_limits()
    return (limits[0].bytes, limits[0].source) if limits else (None, "unknown")


def _gib(nbytes: int) -> str:
    """Bytes in GiB with three significant digits: 9.54, 0.0012."""
    return f"{nbytes / 2**30:.3g}"


#: Peak memory of ``plan``, fitted like the solve's (see :func:`estimate_plan_bytes`).
PLAN_BASE_BYTES = 150 * 2**20
PLAN_BYTES_PER_CELL = 120
PLAN_BYTES_PER_POSE = 500


def estimate_plan_bytes(solution, robots, spacing: float | None = None) -> int:
    """Peak memory of planning ``robots`` on ``solution`` and writing their paths.

    The tracing tables cost per cell of the map; every pose of every path costs
    its arrays, its profile and its share of ``paths.csv``.  A path is guessed
    at 1.5 times the straight line from its start to the nearest goal, at one
    pose per ``spacing`` cells (or per cell).
    """
    grid = solution.grid
    n = len(robots)
    if n == 0:
        return PLAN_BASE_BYTES
    xs = np.fromiter((r.x for r in robots), dtype=np.float64, count=n)
    ys = np.fromiter((r.y for r in robots), dtype=np.float64, count=n)
    near = np.full(n, np.inf)
    for s in solution.point.sinks:
        near = np.minimum(near, np.hypot(xs - s.x, ys - s.y))
    near = np.where(np.isfinite(near), np.minimum(near, grid.width + grid.height), 0.0)
    step = min(spacing, 1.0) if spacing else 1.0
    poses = float(np.sum(1.5 * near / step + 2.0))
    return int(PLAN_BASE_BYTES + PLAN_BYTES_PER_CELL * grid.width * grid.height
               + PLAN_BYTES_PER_POSE * poses)


def guard_plan_memory(solution, robots, max_memory: int | None, *,
                      spacing: float | None = None) -> int:
    """Refuse a plan whose memory estimate exceeds the limit, before tracing anything."""
    need = estimate_plan_bytes(solution, robots, spacing)
    limit, src = memory_limit(max_memory)
    if limit is not None and need > limit:
        raise ResourceError(f"planning {len(robots):,} starts on this {solution.grid.width} x "
                            f"{solution.grid.height} map needs about {_gib(need)} GiB but the "
                            f"limit is {_gib(limit)} GiB ({src}); plan them in smaller "
                            "batches", path=solution.grid.source)
    return need
