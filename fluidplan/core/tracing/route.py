"""The shortest route to the goal, keeping a preferred clearance: one search serves every start.

Descending φ restricts a route to the paths along which the fluid flows
(Property 4's set Υ).  That set is free of local minima, but it sometimes goes
round an obstacle the long way.  The route here is the shortest over *all*
moves of the solved region -- the same cells, the same goal -- with a cost
that prefers clearance, the analogue of a Nav2 inflation layer:

* a move costs its length times ``1 + weight q²``, where ``q`` is how far the
  cells it joins reach into the preferred margin: ``q = (R + C - d) / C``
  clipped to ``[0, 1]`` for a cell whose points reach ``d`` from the nearest wall,
  ``R`` the robot's radius and ``C`` the preferred clearance;
* so a route keeps ``C`` from the walls where the free space allows, keeps to
  the middle of a passage narrower than that, and is never refused because of
  it.

One Dijkstra from the sinks over the cells gives every cell its next cell on its
route, so tracing a start is a walk along a pointer table, like SFM's.  The
moves are the 8 neighbours (a diagonal only between two free side cells, as
everywhere) and the 8 knight's moves (through the 4 cells the segment
crosses): 16 directions make route lengths within 2.7% of the Euclidean ones
instead of 8.2%, so a route rarely picks the longer of two ways round.  The
route is then pulled taut (:mod:`.tighten`).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from ..indexing import index_dtype
from .field import MOVES, STEP_LEN
from .tighten import MARGIN

__all__ = ["CLEARANCE_WEIGHT", "route_costs", "route_successor", "disc_moves"]

#: How much dearer a move along a wall is than one in the open (``1 + weight`` times).
CLEARANCE_WEIGHT = 50.0


#: How far off its cell centre a route's vertex may move to gain clearance (cells): the
#: centring step (:func:`.tighten.centre`) realises what a cell offers within this reach.
CENTRE_REACH = 0.5


def route_costs(clearance: np.ndarray, radius: float, prefer: float,
                weight: float = CLEARANCE_WEIGHT) -> np.ndarray:
    """The cost per unit length of passing each cell: ``1 + weight q²`` (see the module).

    ``clearance`` is each cell centre's; a cell is charged for the clearance a
    point within :data:`CENTRE_REACH` of its centre can have (its centre's plus
    the reach, by the 1-Lipschitz bound), since the route's vertices are centred
    before they are pulled taut: a corridor an even number of cells wide has its
    middle between two rows of centres, and is not dearer than an odd one.
    """
    if prefer <= 0:
        return np.ones(clearance.shape)
    q = np.clip((radius + prefer - clearance - CENTRE_REACH) / prefer, 0.0, 1.0)
    return 1.0 + weight * q * q


#: The knight's moves (dr, dc) and the two cells besides the ends each one crosses.
KNIGHT = [((dr, dc), ((0, int(np.sign(dc))), (dr, dc - int(np.sign(dc)))) if abs(dc) == 2
           else ((int(np.sign(dr)), 0), (dr - int(np.sign(dr)), dc)))
          for dr, dc in ((1, 2), (2, 1), (-1, 2), (-2, 1), (1, -2), (2, -1), (-1, -2), (-2, -1))]


def route_successor(solved: np.ndarray, sinks: list[tuple[int, int]],
                    cost: np.ndarray | None = None, move_ok=None) -> tuple[np.ndarray, np.ndarray]:
    """Next cell (flat index, -1 at a sink or where none) on every cell's cheapest route.

    ``solved`` marks the cells a route may use; ``cost`` is the cost per unit
    length of each cell (1 everywhere by default), a move paying the mean of
    the cells it passes.  ``move_ok(src, dst, length)``, if given, keeps only
    the moves between those flat cells that it accepts (a disc robot's moves
    must keep its radius from the walls all along).  Returns ``(successor,
    route cost)``.
    """
    h, w = solved.shape
    n = h * w
    cost = np.ones((h, w)) if cost is None else np.asarray(cost, dtype=np.float64)
    cflat = cost.ravel()
    # the graph's nodes are the solved cells alone, numbered in row-major order
    cells = np.flatnonzero(solved.ravel())
    m = cells.size
    node = np.full(n, -1, dtype=index_dtype(m))
    node[cells] = np.arange(m)
    pad = np.pad(solved, 2)

    def at(a, dr, dc):                     # the padded array seen from every cell, shifted
        return a[2 + dr:2 + dr + h, 2 + dc:2 + dc + w]

    moves = [((dr, dc), STEP_LEN[k], [(dr, 0), (0, dc)] if dr and dc else [])
             for k, (dr, dc) in enumerate(MOVES)]
    moves += [(mv, float(np.hypot(*mv)), list(cross)) for mv, cross in KNIGHT]
    # which moves leave each node (True per node and move), then the CSR matrix written in
    # place: node i's edges are in move order from indptr[i] on, no sort
    valid = []
    for (dr, dc), length, cross in moves:
        ok = solved & at(pad, dr, dc)
        for cr, cc in cross:
            ok &= at(pad, cr, cc)
        src = np.flatnonzero(ok.ravel()[cells])              # nodes
        if move_ok is not None and src.size:
            src = src[move_ok(cells[src], cells[src] + dr * w + dc, length)]
        valid.append(src)
    counts = np.zeros(m, dtype=np.int64)
    for src in valid:
        counts[src] += 1
    itype = index_dtype(m, int(counts.sum()))
    indptr = np.zeros(m + 1, dtype=itype)
    np.cumsum(counts, out=indptr[1:])
    indices = np.empty(int(indptr[-1]), dtype=itype)
    data = np.empty(int(indptr[-1]))
    filled = indptr[:-1].astype(np.int64)
    for ((dr, dc), length, cross), src in zip(moves, valid, strict=True):
        pos = filled[src]
        filled[src] += 1
        here = cells[src]
        dst = here + dr * w + dc
        indices[pos] = node[dst]
        # a move pays the mean cost of the cells it passes: its ends, and the two a knight's
        # move crosses (a diagonal only touches its side cells' shared corner)
        crossed = cross if abs(dr) + abs(dc) == 3 else []
        total = cflat[here] + cflat[dst]
        for cr, cc in crossed:
            total += cflat[here + cr * w + cc]
        data[pos] = length * total / (2 + len(crossed))
    graph = sp.csr_matrix((data, indices, indptr), shape=(m, m))
    sink_nodes = np.array([node[r * w + c] for r, c in sinks], dtype=np.int64)
    # the moves are symmetric, so the tree of cheapest routes *from* the sinks gives each
    # cell its predecessor, which is its next cell on its cheapest route *to* a sink
    dist_n, pred, _ = dijkstra(graph, directed=True, indices=sink_nodes, min_only=True,
                               return_predecessors=True)
    succ = np.full(n, -1, dtype=np.int64)
    has = pred >= 0
    succ[cells[has]] = cells[pred[has]]
    succ[cells[sink_nodes]] = -1
    dist = np.full(n, np.inf)
    dist[cells] = dist_n
    return succ, dist


def disc_moves(cmap, radius: float, margin: float = MARGIN):
    """``move_ok`` for a disc of ``radius`` (cells) on the :class:`~..clearance.ClearanceMap`
    ``cmap``: the moves between two cell centres that keep more than ``radius + margin``
    from the walls all along.  Those whose ends keep that plus half the move pass by the
    Lipschitz bound, the others by the exact segment test.  ``None`` for a point."""
    if radius <= 0:
        return None
    d = cmap.field.ravel()
    w = cmap.field.shape[1]
    need = radius + margin

    def ok(src, dst, length):
        sure = np.minimum(d[src], d[dst]) - 0.5 * length > need
        out = sure.copy()
        doubt = np.flatnonzero(~sure)
        if doubt.size:
            r0, c0 = np.divmod(src[doubt], w)
            r1, c1 = np.divmod(dst[doubt], w)
            out[doubt] = cmap.segments_clear(c0, r0, c1, r1, need)
        return out

    return ok
