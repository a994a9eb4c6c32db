"""The guard that refuses a solve that will not fit in memory, before it starts."""

from __future__ import annotations

import numpy as np

from ..core.potential import estimate_solve_bytes
from ..core.problem import Problem
from ..errors import ResourceError
from ..system import available_memory

__all__ = ["guard_memory", "available_memory"]


def guard_memory(problem: Problem, max_memory: int | None) -> int:
    """Refuse a solve whose memory estimate exceeds the limit, before allocating it.

    The cheap bounds come first: the map's size alone (a refusal without
    labelling its regions, which costs 4+ bytes a cell itself), then every
    free cell; only when the limit falls in between are the goal's regions
    counted for the exact estimate.
    """
    grid = problem.grid
    limit = max_memory if max_memory else available_memory()
    src = "--max-memory" if max_memory else "available memory"

    def refuse(need: int, what: str):
        return ResourceError(
            f"solving this map needs about {_gib(need)} GiB ({what}) but the limit is "
            f"{_gib(limit)} GiB ({src})", path=grid.source)

    method = problem.solver.method
    floor = estimate_solve_bytes(grid.shape, 0, method)
    if limit is not None and floor > limit:
        raise refuse(floor, f"at the least, for its {grid.width} x {grid.height} cells alone")
    n_free = int(np.count_nonzero(grid.free))
    upper = estimate_solve_bytes(grid.shape, n_free, method)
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
    need = estimate_solve_bytes(grid.shape, n, method)
    if need > limit:
        raise refuse(need, f"{n:,} free cells to solve in a {grid.width} x {grid.height} map")
    return need


def _gib(nbytes: int) -> str:
    """Bytes in GiB with three significant digits: 9.54, 0.0012."""
    return f"{nbytes / 2**30:.3g}"
