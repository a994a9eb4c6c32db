"""Building the multigrid hierarchy: the setup half of setup/solve (pyamg's factory).

From the fine graph down, each level either eliminates an independent set of
degree-1/2 nodes exactly (while they are at least :data:`.coarsen.ELIMINATE_MIN_FRACTION`
of the level) or smooths and aggregates; the coarsest is solved directly.
Every level numbers its nodes for its own kernels (colour-sorted, or kept
nodes first), so the maps between levels are renumbered once the hierarchy
is complete.
"""

from __future__ import annotations

import numpy as np

from ...pages import without_huge_pages
from .._kernels import Csr, index_dtype
from .coarsen import (
    aggregate,
    aggregate_red_black,
    degree_count,
    eliminate_low_degree,
    is_grid_graph,
)
from .hierarchy import DEFAULT_SCHEDULE, Hierarchy, Schedule
from .levels import EliminationLevel, SmoothingLevel, direct_level, smoothing_level

__all__ = ["build_hierarchy", "KCYCLE_MIN_RATIO", "GAMMA"]

#: Use the K-cycle on a level when it is at least this many times smaller than
#: the previous smoothing level (keeps the work of a cycle O(n)).
KCYCLE_MIN_RATIO = 2.8
#: Over-correction of the coarse-grid correction on the fused path: piecewise-constant
#: aggregation undershoots smooth errors (the values tried: docs/multigrid.md).
GAMMA = 1.5


def build_hierarchy(rows: np.ndarray, cols: np.ndarray, edges: np.ndarray,
                    schedule: Schedule = DEFAULT_SCHEDULE) -> Hierarchy:
    """Build the hierarchy for the graph with node cells ``(rows, cols)`` and ``edges``.

    The graph must be connected.  ``schedule`` says how deep to build and how
    to cycle (:class:`.Schedule`; :data:`.SEED_SCHEDULE` is the seed's MAM).
    """
    # the setup allocates and frees many large temporaries: numpy's huge-page request makes
    # it slower (docs/multigrid.md, "Setup and huge pages"); the solve keeps the default
    with without_huge_pages():
        return _build(rows, cols, edges, schedule)


def _build(rows, cols, edges, schedule: Schedule) -> Hierarchy:
    max_levels, eliminate = schedule.max_levels, schedule.eliminate
    coarse_size, coarse_sweeps = schedule.coarse_size, schedule.coarse_sweeps
    n = int(rows.size)
    it = index_dtype(n)
    a = np.ascontiguousarray(edges[:, 0], dtype=it)
    b = np.ascontiguousarray(edges[:, 1], dtype=it)
    w = np.ones(a.size)
    a0, b0 = a, b
    br = rows.astype(it)
    bc = cols.astype(it)
    levels: list = []
    numbering = _Renumbering(n, it)
    smooth_sizes: list[int] = []
    unit = True     # all edge weights are 1 (the fine level)
    cells = is_grid_graph(br, bc, a.size)    # the full grid graph of distinct cells
    dmax = None
    while True:
        last_grid = max_levels is not None and len(smooth_sizes) + 1 >= max_levels
        if n <= coarse_size and coarse_sweeps is None or (n <= 1):
            levels.append(direct_level(n, a, b, w))
            break
        cnt = degree_count(n, a, b) if eliminate or unit else None
        if dmax is None:
            dmax = float(cnt.max()) if n and cnt is not None else 0.0
        res = eliminate_low_degree(n, a, b, w, cnt) if eliminate and not last_grid else None
        if res is not None:
            lv, a, b, w, keep, order = res
            numbering.next_level(order)
            lv.prev, numbering.last = numbering.last, lv
            levels.append(lv)
            br, bc = br[keep], bc[keep]
            n = keep.size
            unit = cells = False
            continue
        lv, order, inv, a, b = smoothing_level(n, a, b, w, br, bc, cnt if unit else None)
        edges_lv = (a, b, w)
        numbering.next_level(order)
        br, bc = br[order], bc[order]
        lv.kcycle = bool(smooth_sizes) and n * KCYCLE_MIN_RATIO <= smooth_sizes[-1]
        smooth_sizes.append(n)
        levels.append(lv)
        if last_grid or n <= 1:
            if coarse_sweeps is None:       # solve the last grid directly
                levels[-1] = direct_level(n, a, b, w, lv.d)
            break
        if lv.rb:
            nc, agg, a, b, w, br, bc = aggregate_red_black(lv, a, b, br, bc, cells)
        else:
            nc, agg, a, b, w, br, bc = aggregate(n, a, b, w, br, bc)
        unit = cells = False
        lv.agg = agg
        numbering.last = lv
        if nc >= n:  # cannot coarsen (should not happen on a connected graph)
            levels[-1] = direct_level(n, *edges_lv)
            break
        n = nc
    numbering.apply(levels)
    perm = numbering.perm
    inv_perm = np.empty_like(perm)
    inv_perm[perm] = np.arange(perm.size)
    h = Hierarchy(levels=levels, perm=perm, inv_perm=inv_perm, schedule=schedule, dmax=dmax,
                  edges=edges)
    for k, lv in enumerate(levels):
        if isinstance(lv, SmoothingLevel):
            lv.finalize(levels[k + 1].n if lv.agg is not None else 0, h.fused, GAMMA)
        elif isinstance(lv, EliminationLevel):
            lv.finalize()
    if not isinstance(levels[0], SmoothingLevel):
        h.A0 = _laplacian(int(rows.size), inv_perm[a0], inv_perm[b0])
    h.info = {
        "levels": len(levels),
        "sizes": [lv.n for lv in levels],
        "kinds": [lv.kind for lv in levels],
        "grids": len(smooth_sizes),
    }
    return h


def _laplacian(n: int, a: np.ndarray, b: np.ndarray) -> Csr:
    """The unit-weight graph Laplacian of the edges ``(a, b)`` as raw CSR."""
    diag = np.arange(n, dtype=a.dtype)
    deg = degree_count(n, a, b).astype(np.float64)
    return Csr.from_coo(n, n, np.concatenate([a, b, diag]), np.concatenate([b, a, diag]),
                        np.concatenate([np.full(2 * a.size, -1.0), deg]))


class _Renumbering:
    """The renumberings of the levels' nodes, recorded during the build, applied after.

    Each new level numbers its own nodes (``new = old[order]``); the map into
    it, held by the level before (``last``; ``None``: the caller's order,
    ``perm``), must follow.  Applying them once the hierarchy is complete,
    coarsest first, spares a chain of elimination levels from passing every
    renumbering up the whole chain again.
    """

    def __init__(self, n: int, dtype):
        self.perm = np.arange(n, dtype=dtype)
        self.last = None    # the level whose map into the next level is not final yet

    def next_level(self, order: np.ndarray) -> None:
        """The level after :attr:`last` renumbered its nodes: record it."""
        self._record(self.last, order)

    def _record(self, lv, order: np.ndarray) -> None:
        if lv is None:
            self.perm = self.perm[order]
        else:
            lv.out_perm = order if lv.out_perm is None else lv.out_perm[order]

    def apply(self, levels: list) -> None:
        """Apply the recorded renumberings, coarsest first.

        An elimination level keeps its kept nodes first, in the next level's
        order, so a renumbering of its output renumbers its own input in turn,
        which goes up to the level before (or, above level 0, into ``perm``).
        """
        for lv in reversed(levels):
            order = getattr(lv, "out_perm", None)
            if order is None:
                continue
            lv.out_perm = None
            inv = np.empty_like(order)
            inv[order] = np.arange(order.size, dtype=order.dtype)
            if isinstance(lv, SmoothingLevel):
                lv.agg = inv[lv.agg]
                if lv.m2 is not None:
                    lv.m2.remap_columns(inv)
                continue
            lv.nbr = inv[lv.nbr]
            own = np.concatenate([order, np.arange(lv.n_next, lv.n, dtype=order.dtype)])
            self._record(lv.prev, own)
