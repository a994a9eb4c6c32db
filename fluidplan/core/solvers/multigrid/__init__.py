"""Multigrid for the Neumann-Poisson problem on a masked grid (seed §6, MAM).

The seed's MAM visits four grids ``h -> 2h -> 4h -> 8h -> 4h -> 2h -> h`` with
three relaxation sweeps on each.  On a *masked* grid a coarse cell must not
let fluid through a wall that its children do not (DESIGN-NOTES §2), so this
hierarchy is built from the free-cell graph itself: wall-aware aggregation
and exact elimination of low-degree nodes (:mod:`.coarsen`), multicolour
Gauss-Seidel (:mod:`.levels`), V- or K-cycles fused into a few sparse
products (:mod:`.hierarchy`), as a preconditioner of flexible CG.  The design
and the measurements behind it are in docs/multigrid.md.

``build_hierarchy(rows, cols, edges, Schedule(...))`` is the setup (:mod:`.build`),
``Hierarchy.solve(b, tol=..., maxiter=...)`` the solve, and :func:`solve` the
two behind the solvers' common interface.
"""

from __future__ import annotations

import hashlib
from contextlib import contextmanager
from contextvars import ContextVar

import numpy as np

from ...problem import SolverOptions
from ..interface import RegionGraph, SolveResult
from .build import build_hierarchy
from .hierarchy import SEED_SCHEDULE, Hierarchy, Schedule

__all__ = ["build_hierarchy", "Hierarchy", "Schedule", "SEED_SCHEDULE", "solve", "MAX_ITER",
           "reuse_hierarchies"]

#: Flexible CG steps allowed when ``options.max_iter`` is not set.
MAX_ITER = 300


def solve(graph: RegionGraph, f: np.ndarray, options: SolverOptions, *,
          callback=None) -> SolveResult:
    """Flexible CG preconditioned by the K-cycle of a hierarchy built for ``graph``."""
    h = _hierarchy(graph)
    x, iterations = h.solve(f, tol=options.tol, maxiter=options.max_iter or MAX_ITER,
                            callback=callback)
    return SolveResult(x=x, iterations=iterations, levels=h.info)


#: The hierarchies built inside :func:`reuse_hierarchies`, by their graph's digest.
_REUSED: ContextVar[dict | None] = ContextVar("fluidplan_hierarchies", default=None)


@contextmanager
def reuse_hierarchies():
    """Within this block, a hierarchy is built once per graph and reused by every later
    solve on the same graph (the same cells and edges).

    The Neumann Laplacian and so its hierarchy do not depend on the sources and
    sinks: every goal solved on one map (or one configuration space) shares them.
    Outside the block nothing is kept, so memory is freed with the solve.
    """
    if _REUSED.get() is not None:       # nested: the outer block keeps them
        yield
        return
    token = _REUSED.set({})
    try:
        yield
    finally:
        _REUSED.reset(token)


def _hierarchy(graph: RegionGraph) -> Hierarchy:
    cache = _REUSED.get()
    if cache is None:
        return build_hierarchy(graph.rows, graph.cols, graph.edges)
    # the same arrays again (one region: every goal's graph is the map's own) need no
    # digest; the entry holds them, so their ids stay theirs while the block lasts
    same = (id(graph.rows), id(graph.cols), id(graph.edges))
    seen = cache.get(same)
    if seen is not None:
        return seen[1]
    h = hashlib.blake2b(digest_size=20)
    for a in (graph.rows, graph.cols, graph.edges):
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype.str}{a.shape}".encode())
        h.update(a.tobytes())
    key = h.hexdigest()
    got = cache.get(key)
    if got is None:
        got = cache[key] = build_hierarchy(graph.rows, graph.cols, graph.edges)
    cache[same] = ((graph.rows, graph.cols, graph.edges), got)
    return got
