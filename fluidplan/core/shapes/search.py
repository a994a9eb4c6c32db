"""Searches of the (x, y, θ) lattice: local repairs of the seed's follow, and the complete search.

The seed admits its method fails in "narrow passages ... composed of continuous
turns".  There the robot searches the lattice of poses of
:class:`~fluidplan.core.shapes.cspace.ConfigurationSpace`:

* :func:`lattice_search` -- a local A* toward a cell further along the global
  path, inside a window and a budget of expansions (the follow's repair).
  Translations cost their length, a rotation step the arc its farthest point
  travels (halved: turning on the spot is cheap); the heuristic is the
  straight-line distance.
* :func:`complete_search` -- from the start to the goal with no budget: it
  finds a path whenever the lattice holds one, and otherwise proves there is
  none.  It runs Dijkstra's search (scipy's, compiled) over an
  :class:`ArcGraph`: the lattice with each position's free headings grouped
  into arcs, one node each, so open floor costs one node per position and a
  position by a wall a few, where one node per heading made the search of an
  AMR on Willow Garage's map take 126-158 s (5.4M poses expanded in Python).
"""

from __future__ import annotations

import heapq
import math
import weakref
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy import ndimage
from scipy.sparse.csgraph import dijkstra

from .cspace import ConfigurationSpace, centre_distance, lattice_cell

__all__ = ["SEARCH_BUDGET", "SearchWindow", "lattice_search",
           "complete_search", "SearchResult", "ArcGraph", "distance_to", "goal_distance",
           "inflation_cost"]

#: States a local search may expand before giving up (about 0.25 s): where it gives up,
#: the circumscribed disc's certificate and then the complete search take over.
SEARCH_BUDGET = 20_000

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
    """What :func:`complete_search` found: the lattice poses from the start (or ``None``)
    and its effort."""

    poses: list[tuple[int, int, int]] | None
    expansions: int
    exhausted: bool


#: The region the complete search tries first: the cells where the detour over the shortest
#: path of cells is at most this fraction.  Then the whole lattice.
REGION = 0.15


def complete_search(cs: ConfigurationSpace, start: tuple[int, int, int],
                    goal_cell: tuple[int, int], cost: np.ndarray | None = None
                    ) -> SearchResult:
    """A shortest lattice path from the pose ``start`` to any pose on ``goal_cell``.

    Complete at the lattice's resolution: it finds a path whenever the lattice
    holds one and otherwise proves there is none (``exhausted``).  Dijkstra's
    search over an :class:`ArcGraph` (compiled code), first of a region: the
    cells ``c`` with ``d_s(c) + d_g(c) <= (1 + REGION) d_g(start)``, ``d_s`` and
    ``d_g`` the octile distances from the start and the goal over the cells
    where the robot fits.  Where the robot must go further round (a door it
    passes only at headings it cannot take nearer), the whole lattice: its graph
    is built once per configuration space and searched once per goal, from the
    goal outward, so that every further start of the shape reads its tree.
    A step costs its length times the mean ``cost`` (``>= 1``, per cell; 1
    where None) of the cells the two positions are based in: a preference, as
    an inflation layer's, that never makes a path fail.  Turns on the spot are
    free in the search, and the path turns the least it must before each step.
    ``expansions`` counts the arcs searched.
    """
    sx, sy, sk = start
    # cells as the configuration space has them: a position is based in the cell it is
    # ``(px, py) / sub`` beyond the centre of
    r, c = sy // cs.fp.sub, sx // cs.fp.sub
    cfree = cs.cfree
    if not (0 <= r < cs.h and 0 <= c < cs.w and cfree[r, c]):
        return SearchResult(None, 0, True)
    d_g = goal_distance(cs, goal_cell)
    if not np.isfinite(d_g[r, c]):
        return SearchResult(None, 0, True)
    region = (distance_to(cfree, (r, c), corners=True) + d_g
              <= (1.0 + REGION) * d_g[r, c] + 6.0)
    arcs = ArcGraph.build(cs, ndimage.binary_dilation(region, iterations=2) & cfree, cost)
    node = arcs.arc_at(sx, sy, sk)
    goals = arcs.nodes_on_cell(goal_cell)
    n = 0
    if node >= 0 and goals.size:
        dist, pred = dijkstra(arcs.graph, directed=False, indices=node,
                              return_predecessors=True)
        n = int(np.isfinite(dist).sum())
        best = int(goals[np.argmin(dist[goals])])
        if np.isfinite(dist[best]):
            return SearchResult(arcs.poses(_back(pred, best)[::-1], start), n, False)
    whole = _whole_graph(cs, cost)
    node = whole.arc_at(sx, sy, sk)
    tree = whole.tree(goal_cell)
    if node < 0 or not np.isfinite(tree.dist[node]):
        return SearchResult(None, n + tree.size, True)
    return SearchResult(whole.poses(_back(tree.pred, node), start), n + tree.size, False)


def _back(pred: np.ndarray, node: int) -> list[int]:
    """The nodes from ``node`` along Dijkstra's predecessors to the search's source."""
    chain = [node]
    while pred[chain[-1]] >= 0:
        chain.append(int(pred[chain[-1]]))
    return chain


_WHOLE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_GOAL_DISTANCE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _whole_graph(cs: ConfigurationSpace, cost: np.ndarray | None) -> ArcGraph:
    """The :class:`ArcGraph` of the whole of ``cs`` for the step ``cost``, built once."""
    got = _WHOLE.get(cs)
    if got is None or got.cost is not cost:
        got = _WHOLE[cs] = ArcGraph.build(cs, None, cost)
    return got


def inflation_cost(free: np.ndarray, inscribed: float, reach: float, per_cell: float
                   ) -> np.ndarray | None:
    """Nav2's inflation, as a step cost per cell: ``1 + 4.03 exp(-k (d - r))`` where the
    distance ``d`` from the cell's centre to the nearest wall square is below ``reach``
    (cells), ``r`` the footprint's inscribed radius and ``k = 3 / m`` (``per_cell``
    metres a cell); 1 beyond.  That is NavFn's step cost (neutral 50 plus 0.8 of the
    costmap's ``252 exp(-k (d - r))``) over its neutral cost.  None where ``reach``
    asks for nothing beyond the inscribed radius.
    """
    if reach <= inscribed:
        return None
    d = np.maximum(centre_distance(free) - 0.5, 0.0)
    k = 3.0 * per_cell
    return np.where(d < reach, 1.0 + 0.8 * 252.0 / 50.0 * np.exp(-k * np.maximum(d - inscribed,
                                                                                0.0)), 1.0)


def goal_distance(cs: ConfigurationSpace, goal_cell: tuple[int, int]) -> np.ndarray:
    """Octile distance over ``cs.cfree`` to the cells the positions on ``goal_cell`` are based
    in (it and the cells above and left of it), crossing corners as the lattice's diagonal
    moves do: where it is ``inf`` at a position's base cell, no lattice path joins them;
    ``inf`` everywhere where the robot fits at no such position.  Computed once per
    configuration space and goal."""
    got = _GOAL_DISTANCE.setdefault(cs, {})
    if goal_cell not in got:
        gr, gc = goal_cell
        got[goal_cell] = distance_to(cs.cfree, [(gr - i, gc - j) for i in (0, 1)
                                                for j in (0, 1)], corners=True)
    return got[goal_cell]


def _in_region(pos: np.ndarray, width: int, sub: int, region: np.ndarray) -> np.ndarray:
    """Which lattice indices ``pos`` are based in a cell of ``region``."""
    iy, ix = np.divmod(pos, width)
    return region[iy // sub, ix // sub]


def distance_to(mask: np.ndarray, cell, *, corners: bool = False) -> np.ndarray:
    """Octile distance from every cell of ``mask`` to ``cell`` (or the nearest of a list of
    cells) through ``mask``.

    8-connected, a diagonal step only between two free side cells unless
    ``corners`` (as the lattice's diagonal moves, which may cross a corner
    between two cells the robot fits in at no position); ``inf`` where no such
    cell can be reached (cells outside ``mask`` are not sources).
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
        if dr and dc and not corners:
            ok &= pad[1 + dr:1 + dr + h, 1:1 + w] & pad[1:1 + h, 1 + dc:1 + dc + w]
        rr, cc = np.nonzero(ok)
        a.append(idx[rr, cc])
        b.append(idx[rr + dr, cc + dc])
        wt.append(np.full(rr.size, _SQ2 if dr and dc else 1.0))
    a, b, wt = np.concatenate(a), np.concatenate(b), np.concatenate(wt)
    graph = sp.csr_matrix((wt, (a, b)), shape=(nodes.size, nodes.size))
    out = np.full(mask.shape, np.inf)
    cells = [cell] if isinstance(cell[0], (int, np.integer)) else list(cell)
    src = sorted({int(idx[r, c]) for r, c in cells
                  if 0 <= r < h and 0 <= c < w and mask[r, c]})
    if not src:
        return out
    dist = dijkstra(graph, directed=False, indices=src, min_only=True)
    out.ravel()[nodes] = dist
    return out


# -- the lattice as a graph of arcs of free headings -----------------------------------------

#: set bits of each byte
_POP8 = np.array([bin(b).count("1") for b in range(256)], dtype=np.uint8)
#: ``_NTH[b, i]``: where the ``i``-th set bit of the byte ``b`` is
_NTH = np.array([[i for i in range(8) if b >> i & 1] + [0] * (8 - bin(b).count("1"))
                 for b in range(256)], dtype=np.uint8)
#: ``_UPTO[s]``: the bits ``0..s`` of a byte
_UPTO = np.array([(2 << s) - 1 for s in range(8)], dtype=np.uint8)


@dataclass(frozen=True, eq=False)
class ArcGraph:
    """The lattice with its headings grouped into *arcs*, one graph node each.

    At a lattice position the free headings form arcs: runs of consecutive
    headings, circularly.  The robot turns on the spot from any heading of an
    arc to any other (every heading between is free there), so one node stands
    for the whole arc; a position free at every heading is one node.  A
    translation joins arc ``A`` at ``P`` to arc ``B`` at a neighbour ``Q`` when
    some heading lies in both; two arcs of a circle meet exactly when one holds
    the other's first heading, so each arc emits one edge per direction, to the
    arc of the neighbour that holds its first heading.  The graph thus has the
    lattice's connectivity exactly (the moves of :func:`lattice_search`) with one
    node per arc instead of one per heading: 1.6M nodes for an AMR on the whole
    of Willow Garage's map at 80 headings, against 18M free band poses.

    A position whose headings form arcs (a *part* row) keeps them packed, as
    the tables do: its free headings, its arcs' first headings, and how many arcs
    start in the bytes before each byte, so that the arc holding a heading is a
    count of the starts up to it (the arc before the first start wraps round
    from the last).
    """

    sub: int
    headings: int
    width: int            #: lattice positions per row (``w * sub``)
    height: int           #: lattice rows (``h * sub``)
    state: np.ndarray     #: per lattice index: its node where one, -2 - its part row, or -1
    node_pos: np.ndarray  #: lattice index ``iy * width + ix`` of each node
    node_part: np.ndarray  #: part row of each node, -1 at a position that is one node
    part_first: np.ndarray  #: first node of each part row's arcs
    part_arcs: np.ndarray  #: how many arcs each part row has
    free_b: np.ndarray    #: (part rows, bytes) free headings, bit ``k % 8`` of byte ``k // 8``
    start_b: np.ndarray   #: (part rows, bytes) the first heading of each arc, so packed
    before_b: np.ndarray  #: (part rows, bytes) arcs starting in the bytes before
    graph: sp.csr_matrix
    cost: np.ndarray | None = None  #: the per-cell step cost the graph was built with
    trees: dict = field(default_factory=dict)  #: goal cell -> its shortest-path tree

    @classmethod
    def build(cls, cs: ConfigurationSpace, region: np.ndarray | None = None,
              cost: np.ndarray | None = None) -> ArcGraph:
        """The graph of the lattice positions based in the cells of ``region`` (all if None);
        a step costs its length times the mean ``cost`` of its two positions' cells."""
        t = cs.tables
        sub, kk, h, w = t.sub, t.headings, cs.h, cs.w
        n, width, height = h * w, w * sub, h * sub
        n_lat = height * width

        def lattice_index(flat: np.ndarray) -> np.ndarray:
            # ``phase * n + cell`` of the tables -> lattice index
            phase, cell = np.divmod(flat, n)
            (py, px), (cy, cx) = np.divmod(phase, sub), np.divmod(cell, w)
            return (cy * sub + py) * width + cx * sub + px

        band_pos = lattice_index(t.band)
        open_pos = lattice_index(np.flatnonzero(t.open.reshape(-1)))
        rows = np.arange(band_pos.size)
        if region is not None:
            rows = rows[_in_region(band_pos, width, sub, region)]
            open_pos = open_pos[_in_region(open_pos, width, sub, region)]
        # rows and nodes in lattice order, so that the neighbours' lookups below run
        # through memory in order
        rows = rows[np.argsort(band_pos[rows], kind="stable")]
        band_pos = band_pos[rows]
        bits = t.bits[rows]
        open_pos = np.sort(open_pos)
        # rows free at every heading and at none, from the packed bits
        whole, rest = divmod(kk, 8)
        full = (bits[:, :whole] == 255).all(axis=1)
        if rest:
            full &= (bits[:, whole] & ((1 << rest) - 1)) == (1 << rest) - 1
        empty = ~bits.any(axis=1)
        part = np.flatnonzero(~full & ~empty)
        free_b = bits[part]
        # an arc starts at a free heading whose predecessor (circularly) is blocked
        prev = np.empty_like(free_b)
        prev[:, 1:] = (free_b[:, 1:] << 1) | (free_b[:, :-1] >> 7)
        prev[:, 0] = (free_b[:, 0] << 1) | ((free_b[:, (kk - 1) >> 3] >> ((kk - 1) & 7)) & 1)
        start_b = free_b & ~prev
        pop = _POP8[start_b]
        part_arcs = pop.sum(axis=1, dtype=np.int64)
        before_b = np.zeros_like(pop)
        for j in range(1, pop.shape[1]):
            before_b[:, j] = before_b[:, j - 1] + pop[:, j - 1]
        # nodes: one per open position, then the band rows' in lattice order
        row_arcs = full.astype(np.int64)
        row_arcs[part] = part_arcs
        n_open = open_pos.size
        row_first = n_open + np.cumsum(row_arcs) - row_arcs
        n_nodes = n_open + int(row_arcs.sum())
        index = np.int32 if max(n_lat, n_nodes + 2, part.size + 2) < 2**31 - 1 else np.int64
        state = np.full(n_lat, -1, dtype=index)
        state[open_pos] = np.arange(n_open)
        full_rows = np.flatnonzero(full)
        state[band_pos[full_rows]] = row_first[full_rows]
        state[band_pos[part]] = -2 - np.arange(part.size)
        part_first = row_first[part]
        # the arcs' first headings: each set bit of start_b, by row, then heading
        flat = start_b.ravel()
        at = np.flatnonzero(flat)
        cnt = _POP8[flat[at]].astype(np.int64)
        at_bit = np.repeat(at, cnt)
        nth = np.arange(at_bit.size) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        arc_part, arc_byte = np.divmod(at_bit, start_b.shape[1])
        arc_k = arc_byte * 8 + _NTH[flat[at_bit], nth]
        del at, cnt, at_bit, nth, arc_byte
        arc_node = part_first[arc_part] + (np.arange(arc_part.size)
                                           - (np.cumsum(part_arcs) - part_arcs)[arc_part])
        node_pos = np.empty(n_nodes, dtype=np.int64)
        node_pos[:n_open] = open_pos
        node_pos[row_first[full_rows]] = band_pos[full_rows]
        node_pos[arc_node] = band_pos[part[arc_part]]
        node_part = np.full(n_nodes, -1, dtype=index)
        node_part[arc_node] = arc_part
        out = cls(sub=sub, headings=kk, width=width, height=height, state=state,
                  node_pos=node_pos, node_part=node_part, part_first=part_first,
                  part_arcs=part_arcs, free_b=free_b, start_b=start_b, before_b=before_b,
                  graph=sp.csr_matrix((n_nodes, n_nodes)), cost=cost)
        # each node's first heading (0 for a whole circle) and its edges
        src_k = np.zeros(n_nodes, dtype=np.int64)
        src_k[arc_node] = arc_k
        del arc_node, arc_k, arc_part
        # a position on the lattice's edge is free only for a footprint within half a cell
        # less the margin of its origin; then its neighbours off the lattice are none
        grid = state.reshape(height, width)
        edge = bool((grid[[0, -1], :] != -1).any() or (grid[:, [0, -1]] != -1).any())
        iy, ix = np.divmod(node_pos, width) if edge else (None, None)
        ends = np.empty((n_nodes, len(_TRANSLATIONS)), dtype=index)
        for d, (dx, dy, _) in enumerate(_TRANSLATIONS):
            q = node_pos + (dy * width + dx)
            if edge:
                inside = (ix + dx >= 0) & (ix + dx < width) & (iy + dy >= 0) & (iy + dy < height)
                ends[:, d] = np.where(inside, out.nodes_at(np.where(inside, q, 0), src_k), -1)
            else:
                ends[:, d] = out.nodes_at(q, src_k)
        del src_k, iy, ix
        object.__setattr__(out, "graph", _edge_graph(ends, node_pos, cost, w, sub))
        return out

    def _label(self, part: np.ndarray, k: np.ndarray) -> np.ndarray:
        """The arc (0, 1, ... within its row) of each part row holding heading ``k``, -1
        where the heading is blocked there."""
        j = part * self.free_b.shape[1] + (k >> 3)
        s = k & 7
        starts = self.start_b.ravel()[j]
        lab = self.before_b.ravel()[j].astype(np.int64)
        lab += _POP8[starts & _UPTO[s]]
        lab -= 1
        wraps = np.flatnonzero(lab < 0)
        lab[wraps] = self.part_arcs[part[wraps]] - 1
        lab[((self.free_b.ravel()[j] >> s) & 1) == 0] = -1
        return lab

    def nodes_at(self, q: np.ndarray, k: np.ndarray) -> np.ndarray:
        """The node holding heading ``k`` at each lattice index ``q``, -1 where none."""
        out = self.state[q].astype(np.int64)
        at = np.flatnonzero(out <= -2)
        part = -2 - out[at]
        lab = self._label(part, k[at])
        out[at] = np.where(lab >= 0, self.part_first[part] + lab, -1)
        return out

    def arc_at(self, ix: int, iy: int, k: int) -> int:
        """The node of the pose ``(ix, iy, k)``, or -1 where it is not free."""
        if not (0 <= ix < self.width and 0 <= iy < self.height):
            return -1
        return int(self.nodes_at(np.array([iy * self.width + ix]),
                                 np.array([k % self.headings]))[0])

    def holds(self, node: int, k: int) -> bool:
        """Is heading ``k`` in the arc ``node``?"""
        part = int(self.node_part[node])
        if part < 0:
            return True
        lab = int(self._label(np.array([part]), np.array([k % self.headings]))[0])
        return lab >= 0 and int(self.part_first[part]) + lab == node

    def nodes_on_cell(self, cell: tuple[int, int]) -> np.ndarray:
        """The nodes whose lattice position lies in ``cell`` (SPEC's rounding)."""
        r, c = cell
        sub, width = self.sub, self.width
        ys = np.arange(r * sub - sub // 2, r * sub + (sub - 1) // 2 + 1)
        xs = np.arange(c * sub - sub // 2, c * sub + (sub - 1) // 2 + 1)
        ys = ys[(ys >= 0) & (ys < self.height)]
        xs = xs[(xs >= 0) & (xs < width)]
        q = (ys[:, None] * width + xs[None, :]).ravel()
        st = self.state[q].astype(np.int64)
        out = [st[st >= 0]]
        for part in -2 - st[st <= -2]:
            out.append(self.part_first[part] + np.arange(self.part_arcs[part]))
        return np.concatenate(out)

    def tree(self, goal_cell: tuple[int, int]) -> ShortestTree:
        """Dijkstra's tree from every node on ``goal_cell`` (kept for the next start)."""
        got = self.trees.get(goal_cell)
        if got is None:
            goals = self.nodes_on_cell(goal_cell)
            if goals.size == 0:
                dist = np.full(self.graph.shape[0], np.inf)
                pred = np.full(self.graph.shape[0], -9999)
            else:
                dist, pred, _ = dijkstra(self.graph, directed=False, indices=goals,
                                         return_predecessors=True, min_only=True)
            if len(self.trees) >= 4:
                self.trees.pop(next(iter(self.trees)))
            got = self.trees[goal_cell] = ShortestTree(dist, pred,
                                                       int(np.isfinite(dist).sum()))
        return got

    def poses(self, chain: list[int], start: tuple[int, int, int]
              ) -> list[tuple[int, int, int]]:
        """Lattice poses along a chain of nodes from ``start``: the robot keeps its heading
        while the next arc holds it, and otherwise turns on the spot, one heading step at
        a time and the shorter way within its arc, to the nearest heading both arcs hold."""
        kk, width = self.headings, self.width
        x, y, k = start
        out = [(x, y, k)]
        for a, b in zip(chain, chain[1:], strict=False):
            if not self.holds(b, k):
                turns = []
                for step in (1, -1):
                    for d in range(1, kk):
                        if not self.holds(a, k + step * d):
                            break
                        if self.holds(b, k + step * d):
                            turns.append((d, step))
                            break
                if not turns:  # the arcs share no heading: no edge joins them
                    raise AssertionError("a translation between arcs with no common heading")
                d, step = min(turns)
                for _ in range(d):
                    k = (k + step) % kk
                    out.append((x, y, k))
            y, x = divmod(int(self.node_pos[b]), width)
            out.append((x, y, k))
        return out


#: the index in ``_TRANSLATIONS`` of each move's reverse
_REVERSE = [next(j for j, (ex, ey, _) in enumerate(_TRANSLATIONS) if (ex, ey) == (-dx, -dy))
            for dx, dy, _ in _TRANSLATIONS]


def _edge_graph(ends: np.ndarray, node_pos: np.ndarray, cost: np.ndarray | None,
                w: int, sub: int) -> sp.csr_matrix:
    """The arcs' graph from each node's edge per move (``ends[node, move]``, -1 where none),
    each edge once, in one of its two directions: search it undirected.

    An edge emitted from both ends is kept from the lower node.  A step costs its
    length times the mean ``cost`` of the cells its two positions are based in.
    """
    n = ends.shape[0]
    valid = ends >= 0
    # the far end's edge back along the same move, and whether it is this one
    me = np.arange(n, dtype=ends.dtype)[:, None]
    back = ends[np.where(valid, ends, 0), _REVERSE]
    keep = valid & ~((back == me) & (ends < me))
    del valid, back, me
    per_row = keep.sum(axis=1)
    col = ends[keep]
    step = np.broadcast_to(np.array([s / sub for _, _, s in _TRANSLATIONS]), ends.shape)[keep]
    if cost is not None:
        iy, ix = np.divmod(node_pos, w * sub)
        node_cost = cost.ravel()[(iy // sub) * w + ix // sub]
        row = np.repeat(np.arange(n), per_row)
        step *= 0.5 * (node_cost[row] + node_cost[col])
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(per_row, out=indptr[1:])
    index = ends.dtype if indptr[-1] < 2**31 - 1 else np.int64
    return sp.csr_matrix((step, col.astype(index, copy=False), indptr.astype(index)),
                         shape=(n, n))


@dataclass(frozen=True)
class ShortestTree:
    """Distances (lattice cells) and predecessors toward the goal from every node."""

    dist: np.ndarray
    pred: np.ndarray
    size: int
