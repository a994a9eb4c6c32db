"""A* over the (x, y, θ) lattice: local repairs of the seed's follow, and the complete search.

The seed admits its method fails in "narrow passages ... composed of continuous
turns".  There the robot searches the lattice of poses of
:class:`~fluidplan.core.shapes.cspace.ConfigurationSpace`:

* :func:`lattice_search` -- a local A* toward a cell further along the global
  path, inside a window and a budget of expansions (the follow's repair);
* :func:`complete_search` -- A* from the start to the goal over the whole
  lattice with no budget: it finds a path whenever the lattice holds one, and
  otherwise proves there is none.  Positions where every heading is free
  (*open*) are one state each, so open floor costs what a point robot's
  search would; the heading is chosen when the robot leaves it.

Translations cost their length, a rotation step the arc its farthest point
travels (halved: turning on the spot is cheap); the heuristic is the
straight-line distance, or a precomputed distance to the goal over the cells
where the robot fits.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from .cspace import ConfigurationSpace, lattice_cell

__all__ = ["SEARCH_BUDGET", "SearchWindow", "lattice_search", "complete_search",
           "SearchResult", "distance_to"]

#: States a local search may expand before giving up.
SEARCH_BUDGET = 150_000

_SQ2 = math.sqrt(2.0)
#: (dx, dy, dk, length) of each lattice move, in lattice steps.
_LATTICE_MOVES = [(1, 0, 0, 1.0), (-1, 0, 0, 1.0), (0, 1, 0, 1.0), (0, -1, 0, 1.0),
                  (1, 1, 0, _SQ2), (1, -1, 0, _SQ2), (-1, 1, 0, _SQ2), (-1, -1, 0, _SQ2),
                  (0, 0, 1, 0.0), (0, 0, -1, 0.0)]
_TRANSLATIONS = [(dx, dy, step) for dx, dy, dk, step in _LATTICE_MOVES if dk == 0]


@dataclass(frozen=True)
class SearchWindow:
    """Where a local search may go and how long it may take.

    ``pad`` cells around the path stretch it aims along, or the whole map when
    ``whole_map``; at most ``budget`` expansions.
    """

    pad: int
    budget: int
    whole_map: bool = False

    @classmethod
    def local(cls, radius: float) -> SearchWindow:
        return cls(pad=int(math.ceil(radius)) + 5, budget=SEARCH_BUDGET)


def _rotation_cost(cs: ConfigurationSpace) -> float:
    fp = cs.fp
    return 2 * math.pi * fp.radius / fp.K * 0.5


def lattice_search(cs: ConfigurationSpace, start: tuple[int, int, int],
                   cells: list[tuple[int, int]], target_idx: int, window: SearchWindow
                   ) -> tuple[list[tuple[int, int, int]] | None, int]:
    """Lattice poses from ``start`` (exclusive) to one on the cell ``cells[target_idx]``.

    Returns ``(poses or None, expansions)``.
    """
    fp = cs.fp
    sub = fp.sub
    ix, iy, k = start
    tr, tc = cells[target_idx]
    if window.whole_map:
        r0, r1, c0, c1 = 0, cs.h - 1, 0, cs.w - 1
    else:
        here = lattice_cell(ix, iy, sub)
        span = cells[max(0, target_idx - 40):target_idx + 1] + [here]
        pad = window.pad
        r0 = max(min(r for r, _ in span) - pad, 0)
        r1 = min(max(r for r, _ in span) + pad, cs.h - 1)
        c0 = max(min(c for _, c in span) - pad, 0)
        c1 = min(max(c for _, c in span) + pad, cs.w - 1)
    rot_cost = _rotation_cost(cs)
    goal_x, goal_y = tc * sub, tr * sub
    frontier = [(math.hypot(goal_x - ix, goal_y - iy) / sub, 0.0, start)]
    came: dict = {start: None}
    cost = {start: 0.0}
    found = None
    n = 0
    while frontier and n < window.budget:
        _, g, s = heapq.heappop(frontier)
        if g > cost[s] + 1e-12:
            continue
        n += 1
        sx, sy, sk = s
        if lattice_cell(sx, sy, sub) == (tr, tc):
            found = s
            break
        for dx, dy, dk, step in _LATTICE_MOVES:
            nx, ny, nk = sx + dx, sy + dy, (sk + dk) % fp.K
            if not (c0 * sub <= nx <= c1 * sub and r0 * sub <= ny <= r1 * sub):
                continue
            nxt = (nx, ny, nk)
            ng = g + (step / sub if dk == 0 else rot_cost)
            if ng < cost.get(nxt, math.inf) - 1e-12:
                if not cs.lattice_free(nx, ny, nk):
                    cost[nxt] = -1.0  # blocked: never better
                    continue
                cost[nxt] = ng
                came[nxt] = s
                hx = math.hypot(goal_x - nx, goal_y - ny) / sub
                heapq.heappush(frontier, (ng + hx, ng, nxt))
    if found is None:
        return None, n
    seq = []
    s = found
    while s is not None and s != start:
        seq.append(s)
        s = came[s]
    seq.reverse()
    return seq, n


@dataclass
class SearchResult:
    """What :func:`complete_search` found: the lattice poses (or ``None``) and its effort."""

    poses: list[tuple[int, int, int]] | None
    expansions: int
    exhausted: bool


#: The heading of an open state: any.
ANY = -1


def complete_search(cs: ConfigurationSpace, start: tuple[int, int, int],
                    goal_cell: tuple[int, int], distance: np.ndarray | None = None,
                    budget: int | None = None) -> SearchResult:
    """A* from the lattice pose ``start`` to any pose whose cell is ``goal_cell``.

    ``distance`` (cells, ``inf`` where unreachable), if given, is a lower bound of
    the distance to the goal from every cell and guides the search; the
    straight line is used otherwise.  Without a ``budget`` the search ends only
    when it reaches the goal or has expanded every lattice pose reachable from
    the start (``exhausted``: there is no lattice path).
    """
    fp = cs.fp
    sub, kk = fp.sub, fp.K
    rot_cost = _rotation_cost(cs)
    gr, gc = goal_cell
    h, w = cs.h, cs.w

    def cell(ix, iy):
        return lattice_cell(ix, iy, sub)

    if distance is not None:
        def heur(ix, iy):
            r, c = cell(ix, iy)
            if 0 <= r < h and 0 <= c < w:
                return max(float(distance[r, c]) - 1.5, 0.0)
            return math.inf
    else:
        def heur(ix, iy):
            return math.hypot(gc - ix / sub, gr - iy / sub)

    def is_open(ix, iy):
        return cs.position_open(ix, iy)

    sx, sy, sk = start
    s0 = (sx, sy, ANY if is_open(sx, sy) else sk)
    cost = {s0: 0.0}
    came: dict = {s0: None}
    frontier = [(heur(sx, sy), 0.0, s0)]
    n = 0
    found = None
    while frontier:
        if budget is not None and n >= budget:
            return SearchResult(None, n, False)
        _, g, s = heapq.heappop(frontier)
        if g > cost[s] + 1e-12:
            continue
        n += 1
        x, y, k = s
        if cell(x, y) == (gr, gc):
            found = s
            break
        # translations; from an open position the robot may leave at any heading
        for dx, dy, step in _TRANSLATIONS:
            nx, ny = x + dx, y + dy
            ng = g + step / sub
            if is_open(nx, ny):
                cand = [(nx, ny, ANY)]
            elif k == ANY:
                cand = [(nx, ny, j) for j in cs.free_headings(nx, ny)]
            elif cs.lattice_free(nx, ny, k):
                cand = [(nx, ny, k)]
            else:
                continue
            for nxt in cand:
                if ng < cost.get(nxt, math.inf) - 1e-12:
                    cost[nxt] = ng
                    came[nxt] = s
                    heapq.heappush(frontier, (ng + heur(nx, ny), ng, nxt))
        # rotations on the spot (at an open position every heading is one state already)
        if k != ANY:
            for dk in (1, -1):
                nk = (k + dk) % kk
                if cs.lattice_free(x, y, nk):
                    nxt = (x, y, nk)
                    ng = g + rot_cost
                    if ng < cost.get(nxt, math.inf) - 1e-12:
                        cost[nxt] = ng
                        came[nxt] = s
                        heapq.heappush(frontier, (ng + heur(x, y), ng, nxt))
    if found is None:
        return SearchResult(None, n, True)
    chain = []
    s = found
    while s is not None:
        chain.append(s)
        s = came[s]
    chain.reverse()
    return SearchResult(_headings_chosen(chain, sk, kk), n, False)


def _headings_chosen(chain: list[tuple[int, int, int]], start_k: int, kk: int
                     ) -> list[tuple[int, int, int]]:
    """Lattice poses for a chain of states: an open state keeps the heading the robot has,
    and turns on the spot (every heading is free there) to the one the next state needs."""
    out = []
    k = start_k
    for i, (x, y, sk) in enumerate(chain):
        if sk == ANY:
            nxt = chain[i + 1][2] if i + 1 < len(chain) else ANY
            if nxt != ANY and nxt != k:
                out.append((x, y, k))
                # the shorter way round, one heading step at a time
                step = 1 if (nxt - k) % kk <= kk // 2 else -1
                while k != nxt:
                    k = (k + step) % kk
                    out.append((x, y, k))
                continue
            out.append((x, y, k))
        else:
            # a step into this state from an open one at another heading cannot happen:
            # the turn was made on the open position before the step
            assert sk == k or not out or (out[-1][0], out[-1][1]) == (x, y)
            k = sk
            out.append((x, y, k))
    return out


def distance_to(mask: np.ndarray, cell: tuple[int, int]) -> np.ndarray:
    """Octile distance from every cell of ``mask`` to ``cell`` through ``mask``.

    8-connected, a diagonal step only between two free side cells; ``inf``
    where ``cell`` cannot be reached.  A lattice path's length is at least this,
    less the rounding of its two ends to cells.
    """
    mask = np.asarray(mask, dtype=bool)
    h, w = mask.shape
    idx = np.full(mask.shape, -1, dtype=np.int64)
    nodes = np.flatnonzero(mask)
    idx.ravel()[nodes] = np.arange(nodes.size)
    a, b, wt = [], [], []
    pad = np.pad(mask, 1)
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        ok = mask & pad[1 + dr:1 + dr + h, 1 + dc:1 + dc + w]
        if dr and dc:
            ok &= pad[1 + dr:1 + dr + h, 1:1 + w] & pad[1:1 + h, 1 + dc:1 + dc + w]
        rr, cc = np.nonzero(ok)
        a.append(idx[rr, cc])
        b.append(idx[rr + dr, cc + dc])
        wt.append(np.full(rr.size, _SQ2 if dr and dc else 1.0))
    a, b, wt = np.concatenate(a), np.concatenate(b), np.concatenate(wt)
    graph = sp.csr_matrix((wt, (a, b)), shape=(nodes.size, nodes.size))
    out = np.full(mask.shape, np.inf)
    r, c = cell
    if not (0 <= r < h and 0 <= c < w and mask[r, c]):
        return out
    dist = dijkstra(graph, directed=False, indices=int(idx[r, c]))
    out.ravel()[nodes] = dist
    return out
