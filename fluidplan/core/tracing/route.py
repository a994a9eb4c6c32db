"""The shortest route to the goal, keeping a preferred clearance: one search serves every start.

Descending φ restricts a route to the paths along which the fluid flows
(Property 4's set Υ).  That set is free of local minima, but it sometimes goes
round an obstacle the long way.  The route here is the shortest over *all*
moves of the solved region -- the same cells, the same goal -- with a cost
that prefers clearance, the analogue of a Nav2 inflation layer:

* a move costs its length times ``1 + weight q²``, where ``q`` is how far the
  cells it joins reach into the preferred margin: ``q = (R + C - d) / C``
  clipped to ``[0, 1]`` for a cell whose centre is ``d`` from the nearest wall,
  ``R`` the robot's radius and ``C`` the preferred clearance;
* so a route keeps ``C`` from the walls where the free space allows, keeps to
  the middle of a passage narrower than that, and is never refused because of
  it.

One Dijkstra from the sinks over the 8-connected cells (a diagonal move only
between two free side cells, as everywhere) gives every cell its next cell on
its route, so tracing a start is a walk along a pointer table, like SFM's.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from ..indexing import index_dtype
from .field import MOVES, STEP_LEN

__all__ = ["CLEARANCE_WEIGHT", "route_costs", "route_successor"]

#: How much dearer a move along a wall is than one in the open (``1 + weight`` times).
CLEARANCE_WEIGHT = 3.0


def route_costs(clearance: np.ndarray, radius: float, prefer: float,
                weight: float = CLEARANCE_WEIGHT) -> np.ndarray:
    """The cost per unit length of passing each cell: ``1 + weight q²`` (see the module)."""
    if prefer <= 0:
        return np.ones(clearance.shape)
    q = np.clip((radius + prefer - clearance) / prefer, 0.0, 1.0)
    return 1.0 + weight * q * q


def route_successor(solved: np.ndarray, sinks: list[tuple[int, int]],
                    cost: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Next cell (flat index, -1 at a sink or where none) on every cell's cheapest route.

    ``solved`` marks the cells a route may use; ``cost`` is the cost per unit
    length of each cell (1 everywhere by default), a move paying the mean of
    its two cells.  Returns ``(successor, route cost)``.
    """
    h, w = solved.shape
    n = h * w
    cost = np.ones((h, w)) if cost is None else np.asarray(cost, dtype=np.float64)
    pad = np.pad(solved, 1)
    pcost = np.pad(cost, 1, constant_values=np.inf)
    rows_l, cols_l, data_l = [], [], []
    flat = np.arange(n).reshape(h, w)
    for k, (dr, dc) in enumerate(MOVES):
        ok = solved & pad[1 + dr:1 + dr + h, 1 + dc:1 + dc + w]
        if dr and dc:
            ok &= pad[1 + dr:1 + dr + h, 1:1 + w] & pad[1:1 + h, 1 + dc:1 + dc + w]
        src = flat[ok]
        rows_l.append(src)
        cols_l.append(src + dr * w + dc)
        mean = 0.5 * (cost[ok] + pcost[1 + dr:1 + dr + h, 1 + dc:1 + dc + w][ok])
        data_l.append(STEP_LEN[k] * mean)
    rows = np.concatenate(rows_l)
    cols = np.concatenate(cols_l)
    data = np.concatenate(data_l)
    itype = index_dtype(n, rows.size)
    graph = sp.csr_matrix((data, (rows.astype(itype), cols.astype(itype))), shape=(n, n))
    sink_flat = np.array([r * w + c for r, c in sinks], dtype=np.int64)
    # the moves are symmetric, so the tree of cheapest routes *from* the sinks gives each
    # cell its predecessor, which is its next cell on its cheapest route *to* a sink
    dist, pred, _ = dijkstra(graph, directed=True, indices=sink_flat, min_only=True,
                             return_predecessors=True)
    succ = np.where(pred >= 0, pred, -1).astype(np.int64, copy=False)
    succ[sink_flat] = -1
    return succ, dist
