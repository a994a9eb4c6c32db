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

from ..collision import EPS
from ..indexing import index_dtype
from ..pages import without_huge_pages
from ..path import POSE_DECIMALS
from .field import MOVES, STEP_LEN
from .tighten import MARGIN

__all__ = ["CLEARANCE_WEIGHT", "route_costs", "route_successor", "disc_moves", "DiscRoute"]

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


#: The route graph is written a band of this many nodes at a time.
_GRAPH_BAND = 32768


def _cell_graph(solved: np.ndarray, cost: np.ndarray | None, move_ok):
    """The moves between the ``solved`` cells (see :func:`route_successor`): ``(cells, node,
    graph)``, the flat cells of the nodes, the node of every flat cell (-1 where none) and
    the CSR matrix of the moves' costs.

    A fresh process writes hundreds of MB of new graph here: without numpy's huge-page
    request it takes 2.3-2.6 s instead of 3.7-4.2 s at 2048² (where the kernel compacts
    memory on such a fault; see :mod:`fluidplan.core.pages`).
    """
    with without_huge_pages():
        return _build_cell_graph(solved, cost, move_ok)


def _build_cell_graph(solved, cost, move_ok):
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
    # which moves leave each node (a row of flags per node), then the CSR matrix written a
    # band of rows at a time: a row's edges in move order, as np.nonzero lists them
    valid = np.empty((m, len(moves)), dtype=bool)
    for k, ((dr, dc), length, cross) in enumerate(moves):
        ok = solved & at(pad, dr, dc)
        for cr, cc in cross:
            ok &= at(pad, cr, cc)
        col = ok.ravel()[cells]
        if move_ok is not None:
            here = np.flatnonzero(col)
            col[here] = move_ok(cells[here], cells[here] + dr * w + dc, length)
        valid[:, k] = col
        del ok, col
    counts = valid.sum(axis=1)
    itype = index_dtype(m, int(counts.sum()))
    indptr = np.zeros(m + 1, dtype=itype)
    np.cumsum(counts, out=indptr[1:])
    del counts
    indices = np.empty(int(indptr[-1]), dtype=itype)
    data = np.empty(int(indptr[-1]))
    offset = np.array([dr * w + dc for (dr, dc), _, _ in moves], dtype=np.int64)
    lengths = np.array([length for _, length, _ in moves])
    # a move pays the mean cost of the cells it passes: its ends, and the two a knight's
    # move crosses (a diagonal only touches its side cells' shared corner)
    knight = np.array([abs(dr) + abs(dc) == 3 for (dr, dc), _, _ in moves])
    crossed = np.array([[cr * w + cc for cr, cc in cross] if abs(dr) + abs(dc) == 3
                        else [0, 0] for (dr, dc), _, cross in moves], dtype=np.int64)
    passed = np.where(knight, 4.0, 2.0)
    for a in range(0, m, _GRAPH_BAND):
        b = min(a + _GRAPH_BAND, m)
        row, mv = np.nonzero(valid[a:b])
        src = cells[a + row]
        dst = src + offset[mv]
        lo, hi = int(indptr[a]), int(indptr[b])
        indices[lo:hi] = node[dst]
        total = cflat[src] + cflat[dst]
        kn = np.flatnonzero(knight[mv])
        if kn.size:
            sk, mk = src[kn], mv[kn]
            total[kn] += cflat[sk + crossed[mk, 0]]
            total[kn] += cflat[sk + crossed[mk, 1]]
        data[lo:hi] = lengths[mv] * total / passed[mv]
    graph = sp.csr_matrix((data, indices, indptr), shape=(m, m))
    return cells, node, graph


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
    cells, node, graph = _cell_graph(solved, cost, move_ok)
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
    from the walls all along.  Those whose ends' clearances sum to more than twice that plus
    the move's length pass by the Lipschitz bound, the others by the exact segment test.
    ``None`` for a point."""
    if radius <= 0:
        return None
    d = cmap.field.ravel()
    w = cmap.field.shape[1]
    need = radius + margin

    def ok(src, dst, length):
        # D >= d(a) - t and D >= d(b) - (length - t) at distance t from a: at least
        # (d(a) + d(b) - length) / 2 all along
        sure = 0.5 * (d[src] + d[dst] - length) > need
        out = sure.copy()
        doubt = np.flatnonzero(~sure)
        if doubt.size:
            r0, c0 = np.divmod(src[doubt], w)
            r1, c1 = np.divmod(dst[doubt], w)
            out[doubt] = cmap.segments_clear(c0, r0, c1, r1, need)
        return out

    return ok


#: The moves of the gate lattice (half cells), each with its reverse: the 8 neighbours, the 8
#: knight's moves and the 16 moves (1, 3) and (2, 3) and their turns, 32 directions in all.
#: A disc with little to spare crosses a door near its perpendicular: a crossing θ off it
#: needs about ``radius * tan²θ`` to spare: θ is at most 9.2° with 32 directions, 13.3°
#: with 16, so the worst spare needed is about half.
_LATTICE_MOVES = [(0, 1), (1, 0), (1, 1), (1, -1), (1, 2), (2, 1), (1, -2), (2, -1),
                  (1, 3), (3, 1), (1, -3), (3, -1), (2, 3), (3, 2), (2, -3), (3, -2)]


#: A gate point with a neighbour that keeps more by this fraction of their distance is on a
#: slope, not a ridge (see :class:`DiscRoute`).
_SLOPE = 0.98


class DiscRoute:
    """The cheapest routes of a disc of ``radius`` (cells) to the sinks, over the cell centres
    that keep the radius and the *gate points* of the half-cell lattice.

    The centres alone miss a passage the exact disc passes with less than about a cell to
    spare: no chain of centres keeps the radius through it, so the route goes the long
    way round (a tightening keeps its homotopy) or finds none.  The narrowest point of such
    a passage is a point of the half-cell lattice (the midpoint of two nearest wall points,
    which are square corners or feet on square sides, see :func:`..solution.disc_space`),
    so the graph also holds every lattice point -- a square corner or an edge midpoint --
    that keeps the radius and lies on a cell whose centre does not: the gate points, along
    the border of the disc's space.  They are joined to each other and to the centres by
    the 32 moves of :data:`_LATTICE_MOVES` on the half-cell lattice; every move that touches
    a gate point is kept only where its segment keeps the radius all along (the Lipschitz
    bound, else the exact segment test), as :func:`disc_moves` does for the moves between
    centres.  A route is then a polyline that keeps the radius as it is, and the tightening
    that follows keeps it too.

    The radius is kept *closed* here (clearance >= ``radius``, to the float tolerance
    :data:`~..collision.EPS`): a disc passes a passage exactly twice its radius wide,
    touching both walls, as the exact optimum does.  That is sound as written because every
    node is a point of the half-cell lattice, which paths.csv's decimals hold exactly: the
    rounding that the tightening's :data:`~.tighten.MARGIN` is for does not move them.  Only
    a start off paths.csv's lattice is held to ``radius + margin`` on its first segment.

    ``solved`` marks the cells of the disc's potential (a centre node must be one of them
    and keep the radius); ``cost`` is the cost per unit length of every cell centre
    (:func:`route_costs`), a gate point pays the same function of its own clearance.
    """

    def __init__(self, cmap, solved: np.ndarray, sinks: list[tuple[int, int]], radius: float,
                 prefer: float = 0.0, margin: float = MARGIN,
                 weight: float = CLEARANCE_WEIGHT) -> None:
        h, w = solved.shape
        self.shape = (h, w)
        self.cmap = cmap
        # the lattice nodes are written as they are: their moves keep the radius closed (see
        # the class notes); a start that paths.csv rounds keeps the margin as well
        self.need = need = float(radius)
        self.need_start = float(radius) + margin
        self.prefer = float(prefer)
        d = cmap.field
        centres = solved & (d > radius)
        cost = route_costs(d, radius, prefer, weight)
        cells, node, graph = _cell_graph(centres, cost, disc_moves(cmap, radius, 0.0))
        m = cells.size
        # the gate points: lattice points (i, j) of the (2h + 1) x (2w + 1) lattice, not
        # centres, on a cell whose centre is not a node, keeping at least ``need``; the
        # float32 lattice of the clearance map picks the candidates, the exact query decides
        lat = cmap.lattice()
        # cell (r, c) is (2r + 2, 2c + 2) here; lattice point (i, j) is (i + 1, j + 1), and the
        # cells whose closed squares hold it are among the 9 around it
        outside = np.zeros((2 * h + 3, 2 * w + 3), bool)    # a cell whose centre is no node
        outside[2:-1:2, 2:-1:2] = ~centres
        near = np.zeros((2 * h + 1, 2 * w + 1), bool)
        for di in range(3):
            for dj in range(3):
                near |= outside[di:di + 2 * h + 1, dj:dj + 2 * w + 1]
        # the float32 lattice is within 1e-6 (relative) of the exact clearance: a point above
        # ``need + tol`` keeps it for sure (its clearance is taken that much lower), one
        # within ``tol`` of it is decided by the exact point query below
        tol = 2e-6 * (need + 1.0)
        cand = (lat >= need - tol) & near
        cand[1::2, 1::2] &= ~centres     # a centre that is no node may be a gate (at d = R)
        # only the points on a ridge of the clearance: one with a neighbour that keeps more by
        # the full distance between them (along a straight wall) lies on a slope, and a way
        # through it is as good one step higher
        pad = cmap.lattice(ring=1)
        for di, dj in ((0, 1), (1, 0), (1, 1), (1, -1), (0, -1), (-1, 0), (-1, -1), (-1, 1)):
            nb = pad[1 + di:1 + di + 2 * h + 1, 1 + dj:1 + dj + 2 * w + 1]
            cand &= nb < lat + _SLOPE * 0.5 * float(np.hypot(di, dj))
        gi, gj = np.nonzero(cand)
        gx, gy = 0.5 * gj - 0.5, 0.5 * gi - 0.5
        gd = lat[gi, gj].astype(np.float64) - tol
        close = np.flatnonzero(gd < need + tol)
        if close.size:
            # a lattice clearance is half the root of a whole number k of squared half cells,
            # and float32 holds it to 2^-24 (relative): below k = 2^22, (2 lat)^2 rounds back
            # to k itself, so its exact clearance is known without a query
            k2 = np.rint((2.0 * lat[gi[close], gj[close]].astype(np.float64)) ** 2)
            exact = 0.5 * np.sqrt(k2)
            far = np.flatnonzero(k2 >= 2.0 ** 22)
            if far.size:
                exact[far] = cmap.points(gx[close[far]], gy[close[far]])
            gd[close] = exact
            ok = gd >= need - EPS
            gi, gj, gx, gy, gd = gi[ok], gj[ok], gx[ok], gy[ok], gd[ok]
        k = gi.size
        self.gates = k
        # every node on the lattice: centres 0..m-1 as numbered by _cell_graph, gates after
        gid = np.full((2 * h + 1, 2 * w + 1), -1, dtype=index_dtype(m + k))
        cr, cc = np.divmod(cells, w)
        gid[2 * cr + 1, 2 * cc + 1] = np.arange(m)
        gid[gi, gj] = m + np.arange(k)
        self.x = np.concatenate([cc.astype(np.float64), gx])
        self.y = np.concatenate([cr.astype(np.float64), gy])
        clear = np.concatenate([d.ravel()[cells], gd])
        ncost = np.concatenate([cost.ravel()[cells], route_costs(gd, radius, prefer, weight)])
        rows, cols, vals = [], [], []
        for di, dj in _LATTICE_MOVES:
            for si, sj in ((di, dj), (-di, -dj)):
                ti, tj = gi + si, gj + sj
                on = (ti >= 0) & (ti <= 2 * h) & (tj >= 0) & (tj <= 2 * w)
                src = (m + np.arange(k))[on]
                dst = gid[ti[on], tj[on]]
                has = dst >= 0
                src, dst = src[has], dst[has]
                # a gate-gate pair is seen from both ends: keep it once, from its lower id
                once = (dst < m) | (src < dst)
                src, dst = src[once], dst[once]
                if not src.size:
                    continue
                length = 0.5 * float(np.hypot(di, dj))
                if di == 0 or dj == 0:
                    # half a cell along a row or column of the lattice: no side or corner of a
                    # square (on the lattice's lines) starts or ends strictly inside it, so
                    # the distance to each square is monotone along it and the segment keeps
                    # the lesser of its ends' clearances, exactly
                    ok = np.minimum(clear[src], clear[dst]) >= need - EPS
                    src, dst = src[ok], dst[ok]
                    rows.append(src - m)
                    cols.append(dst)
                    vals.append(length * 0.5 * (ncost[src] + ncost[dst]))
                    continue
                ok = 0.5 * (clear[src] + clear[dst] - length) > need
                doubt = np.flatnonzero(~ok)
                if doubt.size:
                    s, t = src[doubt], dst[doubt]
                    ok[doubt] = cmap.segments_clear(self.x[s], self.y[s], self.x[t], self.y[t],
                                                    need)
                src, dst = src[ok], dst[ok]
                rows.append(src - m)
                cols.append(dst)
                vals.append(length * 0.5 * (ncost[src] + ncost[dst]))
        # each move that touches a gate is stored once, in its gate's row, and the search
        # takes the graph as undirected (the centres' moves are stored both ways already)
        nn = m + k
        gates = sp.csr_matrix((np.concatenate([np.zeros(0)] + vals),
                               (np.concatenate([np.zeros(0, np.int64)] + rows),
                                np.concatenate([np.zeros(0, np.int64)] + cols))), shape=(k, nn))
        # the centres' rows, then the gates' (what sp.vstack gives, without its copies)
        it = index_dtype(nn, graph.nnz + gates.nnz)
        full = sp.csr_matrix((np.concatenate([graph.data, gates.data]),
                              np.concatenate([graph.indices.astype(it, copy=False),
                                              gates.indices.astype(it, copy=False)]),
                              np.concatenate([graph.indptr.astype(it, copy=False),
                                              (gates.indptr[1:] + graph.nnz).astype(it)])),
                             shape=(m + k, nn))
        sink_nodes = np.array([node[r * w + c] for r, c in sinks], dtype=np.int64)
        sink_nodes = sink_nodes[sink_nodes >= 0]
        if sink_nodes.size:
            dist, pred, _ = dijkstra(full, directed=False, indices=sink_nodes, min_only=True,
                                     return_predecessors=True)
        else:
            dist, pred = np.full(nn, np.inf), np.full(nn, -9999)
        succ = np.where(pred >= 0, pred, -1).astype(np.int64)
        succ[sink_nodes] = -1
        self.succ = succ
        self.dist = dist
        self.gid = gid
        self.node = node

    def walk(self, sx, sy) -> tuple[list[np.ndarray], list[np.ndarray], list[bool]]:
        """The route of each start ``(sx, sy)`` (grid frame, its disc keeping the radius):
        its vertices from the start to a sink, and whether it reaches one.  A start goes to
        its cell's centre where that is a node on a route and the segment to it keeps the
        radius, else to the node on its cell's border (a gate point) whose segment from it
        keeps the radius and whose route is cheapest.  A start that paths.csv rounds (off its
        lattice) keeps ``radius + margin`` on that segment."""
        h, w = self.shape
        sx = np.asarray(sx, dtype=np.float64)
        sy = np.asarray(sy, dtype=np.float64)
        exact = (np.round(sx, POSE_DECIMALS) == sx) & (np.round(sy, POSE_DECIMALS) == sy)
        need = np.where(exact, self.need, self.need_start)
        r = np.clip(np.floor(sy + 0.5).astype(np.int64), 0, h - 1)
        c = np.clip(np.floor(sx + 0.5).astype(np.int64), 0, w - 1)
        first = self.gid[2 * r + 1, 2 * c + 1]
        first = np.where((first >= 0) & np.isfinite(self.dist[np.maximum(first, 0)]), first, -1)
        at = np.flatnonzero(first >= 0)
        if at.size:
            q = first[at]
            seen = self.cmap.segments_clear(sx[at], sy[at], self.x[q], self.y[q], need[at])
            first[at[~seen]] = -1
        for j in np.flatnonzero(first < 0):
            best = np.inf
            for di in (-1, 0, 1):
                for dj in (-1, 0, 1):
                    q = self.gid[2 * r[j] + 1 + di, 2 * c[j] + 1 + dj]
                    if q < 0 or not np.isfinite(self.dist[q]):
                        continue
                    if not self.cmap.segments_clear(sx[j], sy[j], self.x[q], self.y[q],
                                                    need[j])[0]:
                        continue
                    score = self.dist[q] + np.hypot(sx[j] - self.x[q], sy[j] - self.y[q])
                    if score < best:
                        best, first[j] = score, q
        # all the walkers step at once along the pointers
        hist = [first.copy()]
        pos = first.copy()
        live = pos >= 0
        while live.any():
            nxt = np.where(live, self.succ[np.maximum(pos, 0)], -1)
            pos = np.where(live, nxt, pos)
            live = nxt >= 0
            hist.append(np.where(live, nxt, -1))
        seq = np.stack(hist, axis=1)
        xs, ys, ok = [], [], []
        for j in range(sx.size):
            if first[j] < 0:
                xs.append(sx[j:j + 1].copy())
                ys.append(sy[j:j + 1].copy())
                ok.append(False)
                continue
            v = seq[j][seq[j] >= 0]
            px, py = self.x[v], self.y[v]
            if px[0] != sx[j] or py[0] != sy[j]:
                px = np.concatenate([[sx[j]], px])
                py = np.concatenate([[sy[j]], py])
            if self.prefer <= 0:          # else the centring step moves every vertex
                px, py = _straight(px, py)
            xs.append(px)
            ys.append(py)
            ok.append(True)
        return xs, ys, ok


def _straight(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The polyline without the vertices inside straight runs (steps in the same direction,
    of any lengths: a centre, a gate point half a cell on and the centre beyond): the same
    points, so the same clearance, with fewer vertices to pull taut."""
    if x.size < 3:
        return x, y
    dx, dy = np.diff(x), np.diff(y)
    cross = dx[:-1] * dy[1:] - dy[:-1] * dx[1:]
    dot = dx[:-1] * dx[1:] + dy[:-1] * dy[1:]
    keep = np.concatenate([[True], (np.abs(cross) > 1e-12) | (dot <= 0), [True]])
    return x[keep], y[keep]
