"""What every tracer shares for one potential: φ, its masks, and the successor tables.

SFM (Eq. 19-21): from ``P`` step to the 8-neighbour ``N`` maximising
``g(P, N) = ξ (φ(P) - φ(N))`` with ``ξ = 1`` for axis and ``1/√2`` for
diagonal moves.  SFM is memoryless, so its successor of every cell is computed
once, vectorised, and all starts walk the pointer field together.

Shortest descent (``descent``, Theorem 2): every path along which φ falls (Property 4, the
set Υ) loses the same potential, so "the shortest path in Υ is the one that
uses fewest steps"; the seed approximates it with SFM/FDC because searching Υ
"is not economical".  Υ is a DAG, so one Dijkstra from the sink over the
downhill moves finds it exactly for every cell at once; the successor of a
cell is its downhill neighbour on that shortest descent.

A move is allowed onto a solved cell; a diagonal move also needs both side
cells solved (no corner cutting).  With no lower neighbour, the seed's escape
(Property 2) widens the comparison ring by ring until a lower cell is found.

A :class:`DescentField` keeps what it computes (successors, escapes, the
blocked features), as scikit-image's MCP keeps its costs: build one per
potential and trace any number of starts with it.
"""

from __future__ import annotations

import heapq
import math

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from ..collision import BlockedFeatures, blocked_features
from ..flow import velocity
from ..indexing import index_dtype
from ..speed import reference_gradient

__all__ = ["MOVES", "XI", "STEP_LEN", "DescentField"]

SQRT1_2 = 1.0 / math.sqrt(2.0)
#: The 8 moves (dr, dc) and their distance factor ξ of Eq. (21); axis moves first so that
#: ties go to the shorter step.
MOVES = np.array([(0, 1), (-1, 0), (0, -1), (1, 0), (-1, 1), (-1, -1), (1, -1), (1, 1)])
XI = np.array([1.0, 1.0, 1.0, 1.0, SQRT1_2, SQRT1_2, SQRT1_2, SQRT1_2])
STEP_LEN = 1.0 / XI


class DescentField:
    """φ on a grid with everything the tracers derive from it, computed once.

    Parameters
    ----------
    phi:
        ``H x W`` potential, NaN on the cells that were not solved.
    sinks:
        The goal cells ``(row, col)``: a path ends on one.
    """

    def __init__(self, phi: np.ndarray, sinks: list[tuple[int, int]]) -> None:
        self.phi = phi
        self.shape = phi.shape
        self.solved = np.isfinite(phi)
        self.h, self.w = phi.shape
        #: The seed's M, the grid size of Eq. (22).
        self.size = max(self.h, self.w)
        self.phi_or_inf = np.where(self.solved, phi, np.inf)
        scale = float(np.nanmax(np.abs(phi))) if self.solved.any() else 1.0
        #: Below this a difference of φ is rounding noise, not flow (DESIGN-NOTES §3).
        self.noise_floor = 64.0 * np.finfo(np.float64).eps * max(scale, 1e-300)
        self.sink = np.zeros(self.shape, dtype=bool)
        for r, c in sinks:
            self.sink[r, c] = True
        self._sfm: np.ndarray | None = None
        self._shortest: np.ndarray | None = None
        self._escape: dict[int, list[int] | None] = {}
        self._g_ref: float | None = None
        self._obstacles: BlockedFeatures | None = None
        #: Octile length of each cell's shortest descent, once computed.
        self.descent_length: np.ndarray | None = None
        self._velocity: tuple[np.ndarray, np.ndarray] | None = None
        self._padded: dict[int, tuple[np.ndarray | None, np.ndarray]] = {}

    # -- neighbour tables ---------------------------------------------------------------
    def neighbour_drops(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """``g(P, N)`` of Eq. (20) for the 8 moves at each cell; ``-inf`` if not allowed."""
        p = self.phi_or_inf
        h, w = self.shape
        here = p[rows, cols]
        out = np.full((rows.size, 8), -np.inf)
        for k, (dr, dc) in enumerate(MOVES):
            rr, cc = rows + dr, cols + dc
            ok = (rr >= 0) & (rr < h) & (cc >= 0) & (cc < w)
            rr_c, cc_c = np.clip(rr, 0, h - 1), np.clip(cc, 0, w - 1)
            ok &= self.solved[rr_c, cc_c]
            if dr and dc:
                ok &= self.solved[np.clip(rows + dr, 0, h - 1), cols]
                ok &= self.solved[rows, np.clip(cols + dc, 0, w - 1)]
            g = XI[k] * (here - p[rr_c, cc_c])                # Eq. (20)-(21)
            out[:, k] = np.where(ok, g, -np.inf)
        return out

    @property
    def sfm_successor(self) -> np.ndarray:
        """SFM successor (flat index) of every cell; -1 = none (sink, blocked, or flat)."""
        if self._sfm is None:
            rows, cols = np.nonzero(self.solved)
            g = self.neighbour_drops(rows, cols)
            best = np.argmax(g, axis=1)                        # Eq. (19)
            gbest = g[np.arange(rows.size), best]
            succ = np.full(self.h * self.w, -1, dtype=np.int64)
            ok = gbest > self.noise_floor
            nr = rows + MOVES[best, 0]
            nc = cols + MOVES[best, 1]
            flat = rows * self.w + cols
            succ[flat[ok]] = (nr * self.w + nc)[ok]
            succ[np.flatnonzero(self.sink.ravel())] = -1
            self._sfm = succ
        return self._sfm

    @property
    def shortest_successor(self) -> np.ndarray:
        """Successor on the shortest descending path (Theorem 2); -1 = none."""
        if self._shortest is None:
            w = self.shape[1]
            down = self._downhill()                                  # Property 4: φ falls
            offsets = MOVES[:, 0] * w + MOVES[:, 1]
            graph = self._uphill_graph(down, offsets)
            sinks = np.flatnonzero(self.sink.ravel())
            # the search tree from the sinks over the uphill edges is the DP's argmin:
            # a cell's predecessor in it is its next cell on the shortest descent
            dist, pred, _ = dijkstra(graph, directed=True, indices=sinks, min_only=True,
                                     return_predecessors=True)
            succ = np.where(pred >= 0, pred, -1).astype(np.int64, copy=False)
            succ[sinks] = -1
            self._shortest = succ
            self.descent_length = dist
        return self._shortest

    def _uphill_graph(self, down: np.ndarray, offsets: np.ndarray) -> sp.csr_matrix:
        """CSR of the edges ``N -> P`` for every downhill move ``P -> N``, built without a sort.

        Row ``N`` lists, direction by direction, the cells ``P = N - offset_k``
        whose move ``k`` falls onto ``N``; one search from the sinks over these
        edges is the dynamic programme of Theorem 2.
        """
        h, w = self.shape
        n = h * w
        arrive = np.zeros((8, h, w), dtype=bool)     # arrive[k][N] = down[k][N - offset_k]
        for k, (dr, dc) in enumerate(MOVES):
            rs = slice(max(dr, 0), h + min(dr, 0))
            cs = slice(max(dc, 0), w + min(dc, 0))
            rd = slice(max(-dr, 0), h + min(-dr, 0))
            cd = slice(max(-dc, 0), w + min(-dc, 0))
            arrive[k][rs, cs] = down[k][rd, cd]
        # row-major (cell, direction) order is CSR order: one mask gathers every row
        arrive_t = np.ascontiguousarray(arrive.reshape(8, n).T)          # (n, 8)
        counts = arrive_t.sum(axis=1, dtype=np.int64)
        indptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(counts, out=indptr[1:])
        nnz = int(indptr[-1])
        index_type = index_dtype(n, nnz)
        hit = np.flatnonzero(arrive_t)
        cell, k = hit >> 3, hit & 7
        indices = (cell - offsets[k]).astype(index_type, copy=False)
        data = STEP_LEN[k]
        return sp.csr_matrix((data, indices, indptr.astype(index_type)), shape=(n, n))

    def _downhill(self) -> np.ndarray:
        """``(8, H, W)``: the move is allowed (no corner cutting) and φ falls by more than noise."""
        h, w = self.shape
        pp = np.pad(self.phi_or_inf, 1, constant_values=np.inf)
        sp_ = np.pad(self.solved, 1, constant_values=False)
        out = np.zeros((8, h, w), dtype=bool)
        for k, (dr, dc) in enumerate(MOVES):
            ok = self.solved & sp_[1 + dr:1 + dr + h, 1 + dc:1 + dc + w]
            if dr and dc:
                ok &= sp_[1 + dr:1 + dr + h, 1:1 + w] & sp_[1:1 + h, 1 + dc:1 + dc + w]
            with np.errstate(invalid="ignore"):
                drop = XI[k] * (self.phi_or_inf - pp[1 + dr:1 + dr + h, 1 + dc:1 + dc + w])
            out[k] = ok & (drop > self.noise_floor)
        return out

    @property
    def obstacles(self) -> BlockedFeatures:
        """Blocked features of the solved cells (for exact segment checks)."""
        if self._obstacles is None:
            self._obstacles = blocked_features(self.solved)
        return self._obstacles

    @property
    def reference_gradient(self) -> float:
        """The typical ``|∇φ|`` that Eq. (25)'s speeds are measured against."""
        if self._g_ref is None:
            self._g_ref = reference_gradient(self.phi)
        return self._g_ref

    @property
    def velocity(self) -> tuple[np.ndarray, np.ndarray]:
        """The flow ``-∇φ`` at the cell centres (:func:`fluidplan.core.flow.velocity`)."""
        if self._velocity is None:
            self._velocity = velocity(self.phi)
        return self._velocity

    def interpolate(self, arr: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Bilinear interpolation of a cell-centre field over the solved cells only.

        Corners off the solved cells get no weight; NaN where no corner is solved.
        """
        h, w = self.shape
        wp = w + 2
        # one ring of unsolved cells around the map, so every corner index is in bounds
        val, wgt = self._padded_values(arr), self._padded_values(None)
        x0 = np.clip(np.floor(x), -1, w - 1)
        y0 = np.clip(np.floor(y), -1, h - 1)
        fx, fy = np.clip(x - x0, 0.0, 1.0), np.clip(y - y0, 0.0, 1.0)
        base = ((y0 + 1) * wp + (x0 + 1)).astype(np.int64)
        acc = np.zeros(x.size)
        wsum = np.zeros(x.size)
        for off, wt in ((0, (1 - fx) * (1 - fy)), (1, fx * (1 - fy)),
                        (wp, (1 - fx) * fy), (wp + 1, fx * fy)):
            at = base + off
            wt *= wgt[at]
            acc += wt * val[at]
            wsum += wt
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(wsum > 1e-12, acc / wsum, np.nan)

    def _padded_values(self, arr: np.ndarray | None) -> np.ndarray:
        """``arr`` on the solved cells (0 elsewhere) inside a ring of zeros, flat; cached.

        The streamline tracer interpolates the same velocity arrays at every
        step, so each is padded once.  ``None`` stands for the solved mask padded
        the same way (the interpolation weights).
        """
        key = -1 if arr is None else id(arr)
        hit = self._padded.get(key)
        if hit is None or hit[0] is not arr:
            h, w = self.shape
            out = np.zeros((h + 2, w + 2))
            out[1:-1, 1:-1] = self.solved if arr is None else np.where(self.solved, arr, 0.0)
            hit = self._padded[key] = (arr, out.ravel())
        return hit[1]

    def is_sink(self, flat: np.ndarray) -> np.ndarray:
        return self.sink.ravel()[flat]

    # -- Property 2: the escape from flat regions --------------------------------------------
    def escape_route(self, flat: int) -> list[int] | None:
        """Cells from ``flat`` (exclusive) to the nearest cell lower by more than noise.

        Rings are widened in octile distance through solved cells, diagonal
        moves only between free side cells; ``None`` if nothing lower is
        reachable (cannot happen in a region that holds the sink).
        """
        if flat in self._escape:
            return self._escape[flat]
        h, w = self.shape
        r0, c0 = divmod(flat, w)
        level = self.phi_or_inf[r0, c0] - self.noise_floor
        dist = {flat: 0.0}
        prev: dict[int, int] = {}
        heap = [(0.0, flat)]
        target = None
        while heap:
            d, cur = heapq.heappop(heap)
            if d > dist.get(cur, math.inf):
                continue
            r, c = divmod(cur, w)
            if cur != flat and (self.phi_or_inf[r, c] < level or self.sink[r, c]):
                target = cur
                break
            for (dr, dc), step in zip(MOVES, STEP_LEN, strict=True):
                rr, cc = r + dr, c + dc
                if not (0 <= rr < h and 0 <= cc < w and self.solved[rr, cc]):
                    continue
                if dr and dc and not (self.solved[r + dr, c] and self.solved[r, c + dc]):
                    continue
                nxt = rr * w + cc
                nd = d + step
                if nd < dist.get(nxt, math.inf):
                    dist[nxt] = nd
                    prev[nxt] = cur
                    heapq.heappush(heap, (nd, nxt))
        if target is None:
            self._escape[flat] = None
            return None
        route = [target]
        while prev[route[-1]] != flat:
            route.append(prev[route[-1]])
        route.reverse()
        self._escape[flat] = route
        return route
