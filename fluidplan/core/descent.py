"""Tracing paths down the potential: SFM, FDC, streamlines, escape, tightening.

One solved potential serves any number of starts (seed §4 "reuse").

``sfm``  the Steepest Falling Method, Eq. (19)-(21): from ``P`` step to the
         8-neighbour ``N`` maximising ``g(P, N) = ξ (φ(P) - φ(N))`` with
         ``ξ = 1`` for axis and ``1/√2`` for diagonal moves.  SFM is
         memoryless, so its successor of every cell is computed once,
         vectorised, and all starts walk the pointer field together.
``fdc``  SFM plus the Flow Direction Correction, Eq. (22)-(24): when the best
         two candidates differ by less than ``ε = |φ(P)| / (ρ M)``, stretch
         each candidate's line in its own direction and compare again, at
         most ``⌊M/16⌋`` stretches.  ``φ = 0`` at the sink, so ``|φ(P)|`` is
         the potential drop from ``P`` to the goal.
``shortest`` the shortest of all descending paths.  Theorem 2: every path
         along which φ falls (Property 4, the set Υ) loses the same potential,
         so "the shortest path in Υ is the one that uses fewest steps"; the
         seed approximates it with SFM/FDC because searching Υ "is not
         economical".  Υ is a DAG, so one Dijkstra from the sink over the
         downhill moves finds it exactly for every cell at once; the successor
         of a cell is its downhill neighbour on that shortest descent.
``streamline``  beyond the seed: the flow ``-∇φ`` (bilinear on the cell
         centres, zero normal flux at walls) traced in continuous space with
         half-cell midpoint (RK2) steps; any step that would touch a blocked
         cell, climb, or stall is replaced by an SFM step.

Every method uses the seed's flat-region escape (Property 2): with no lower
neighbour, widen the comparison ring by ring (octile distance, no corner
cutting) until a lower cell is found, and go there.  A diagonal move always
needs both side cells free.  Every path may then be *tightened*: vertices are
removed while the straight segment that replaces them touches no blocked cell
(the path is pulled taut inside its own corridor, keeping its homotopy).
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from .flow import velocity
from .geometry import min_clearances, obstacles, segments_valid
from .problem import Robot, SpeedOptions
from .speed import reference_gradient, speed_profile, speed_profiles

__all__ = ["Path", "plan", "DescentField", "STATUSES", "REACHED", "UNREACHABLE",
           "START_BLOCKED", "STUCK", "NO_FEASIBLE_POSE"]

REACHED = "reached"
UNREACHABLE = "unreachable"
START_BLOCKED = "start_blocked"
STUCK = "stuck"
NO_FEASIBLE_POSE = "no_feasible_pose"
STATUSES = (REACHED, UNREACHABLE, START_BLOCKED, STUCK, NO_FEASIBLE_POSE)

SQRT1_2 = 1.0 / math.sqrt(2.0)
# the 8 moves (dr, dc) and their distance factor ξ of Eq. (21); axis moves first so that
# ties go to the shorter step
MOVES = np.array([(0, 1), (-1, 0), (0, -1), (1, 0), (-1, 1), (-1, -1), (1, -1), (1, 1)])
XI = np.array([1.0, 1.0, 1.0, 1.0, SQRT1_2, SQRT1_2, SQRT1_2, SQRT1_2])
STEP_LEN = 1.0 / XI
#: Starts are traced in batches of this many (bounds the history arrays).
BATCH = 4096


@dataclass(eq=False)
class Path:
    """One start's result: status, poses, and the profile along them.

    Poses are in the grid frame (``x`` = column, ``y`` = row, cells);
    ``theta`` in degrees, counter-clockwise on screen.  An unreached start has
    a single pose (its start) or none.
    """

    name: str
    status: str
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    phi: np.ndarray
    speed: np.ndarray
    time: np.ndarray
    start: tuple[float, float]
    goal: tuple[float, float] | None = None
    seconds: float = 0.0
    min_clearance: float = math.nan
    fallbacks: int = 0
    method: str = "sfm"
    shape: object = None
    info: dict = field(default_factory=dict)

    @property
    def reached(self) -> bool:
        return self.status == REACHED

    @property
    def steps(self) -> int:
        return int(self.x.size)

    def length(self) -> float:
        """Length of the polyline in cells."""
        if self.x.size < 2:
            return 0.0
        return float(np.hypot(np.diff(self.x), np.diff(self.y)).sum())

    def clearance(self) -> float:
        """Smallest distance (cells) from a pose to the edge of an occupied cell."""
        return self.min_clearance

    def turning(self) -> float:
        """Total absolute heading change along the path, in degrees (smoothness)."""
        if self.x.size < 3:
            return 0.0
        dx, dy = np.diff(self.x), np.diff(self.y)
        keep = np.hypot(dx, dy) > 1e-12
        ang = np.arctan2(-dy[keep], dx[keep])
        if ang.size < 2:
            return 0.0
        d = np.diff(ang)
        d = (d + np.pi) % (2 * np.pi) - np.pi
        return float(np.degrees(np.abs(d).sum()))


class DescentField:
    """Everything the tracers share for one potential: φ, masks, successors."""

    def __init__(self, phi: np.ndarray, sinks: list[tuple[int, int]]) -> None:
        self.phi = phi
        self.shape = phi.shape
        self.solved = np.isfinite(phi)
        self.h, self.w = phi.shape
        self.M = max(self.h, self.w)
        self.phi_inf = np.where(self.solved, phi, np.inf)
        self._obs = None
        scale = float(np.nanmax(np.abs(phi))) if self.solved.any() else 1.0
        # below this a difference of φ is rounding noise, not flow (DESIGN-NOTES §3)
        self.delta = 64.0 * np.finfo(np.float64).eps * max(scale, 1e-300)
        self.sink = np.zeros(self.shape, dtype=bool)
        for r, c in sinks:
            self.sink[r, c] = True
        self._succ: np.ndarray | None = None
        self._shortest: np.ndarray | None = None
        self._escape: dict[int, list[int]] = {}
        self._g_ref: float | None = None
        self._padded: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    # -- neighbour tables ---------------------------------------------------------------
    def neighbour_drops(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """``g(P, N)`` of Eq. (20) for the 8 moves at each cell; ``-inf`` if not allowed.

        A move is allowed onto a solved cell; a diagonal move also needs both
        side cells solved (no corner cutting).
        """
        p = self.phi_inf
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
    def succ(self) -> np.ndarray:
        """SFM successor (flat index) of every cell; -1 = none (sink, blocked, or flat)."""
        if self._succ is None:
            rows, cols = np.nonzero(self.solved)
            g = self.neighbour_drops(rows, cols)
            best = np.argmax(g, axis=1)                        # Eq. (19)
            gbest = g[np.arange(rows.size), best]
            succ = np.full(self.h * self.w, -1, dtype=np.int64)
            ok = gbest > self.delta
            nr = rows + MOVES[best, 0]
            nc = cols + MOVES[best, 1]
            flat = rows * self.w + cols
            succ[flat[ok]] = (nr * self.w + nc)[ok]
            succ[np.flatnonzero(self.sink.ravel())] = -1
            self._succ = succ
        return self._succ

    @property
    def shortest_succ(self) -> np.ndarray:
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
        index_type = np.int32 if n < 2**31 - 1 and nnz < 2**31 - 1 else np.int64
        hit = np.flatnonzero(arrive_t)
        cell, k = hit >> 3, hit & 7
        indices = (cell - offsets[k]).astype(index_type, copy=False)
        data = STEP_LEN[k]
        return sp.csr_matrix((data, indices, indptr.astype(index_type)), shape=(n, n))

    def _downhill(self) -> np.ndarray:
        """``(8, H, W)``: the move is allowed (no corner cutting) and φ falls by more than noise."""
        h, w = self.shape
        pp = np.pad(self.phi_inf, 1, constant_values=np.inf)
        sp_ = np.pad(self.solved, 1, constant_values=False)
        out = np.zeros((8, h, w), dtype=bool)
        for k, (dr, dc) in enumerate(MOVES):
            ok = self.solved & sp_[1 + dr:1 + dr + h, 1 + dc:1 + dc + w]
            if dr and dc:
                ok &= sp_[1 + dr:1 + dr + h, 1:1 + w] & sp_[1:1 + h, 1 + dc:1 + dc + w]
            with np.errstate(invalid="ignore"):
                drop = XI[k] * (self.phi_inf - pp[1 + dr:1 + dr + h, 1 + dc:1 + dc + w])
            out[k] = ok & (drop > self.delta)
        return out

    @property
    def obs(self):
        """Blocked features of the solved cells (for exact segment checks)."""
        if self._obs is None:
            self._obs = obstacles(self.solved)
        return self._obs

    @property
    def g_ref(self) -> float:
        if self._g_ref is None:
            self._g_ref = reference_gradient(self.phi)
        return self._g_ref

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
        level = self.phi_inf[r0, c0] - self.delta
        dist = {flat: 0.0}
        prev: dict[int, int] = {}
        heap = [(0.0, flat)]
        target = None
        while heap:
            d, cur = heapq.heappop(heap)
            if d > dist.get(cur, math.inf):
                continue
            r, c = divmod(cur, w)
            if cur != flat and (self.phi_inf[r, c] < level or self.sink[r, c]):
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

    # -- FDC, Eq. (22)-(24) --------------------------------------------------------------------
    def fdc_next(self, flat: np.ndarray, rho: float) -> np.ndarray:
        """The FDC successor of each cell in ``flat`` (-1 where SFM has none)."""
        h, w = self.shape
        rows, cols = np.divmod(flat, w)
        g = self.neighbour_drops(rows, cols)
        best = np.argmax(g, axis=1)
        gbest = g[np.arange(flat.size), best]
        out = np.where(gbest > self.delta, (rows + MOVES[best, 0]) * w + cols + MOVES[best, 1],
                       -1)
        eps = np.abs(self.phi_inf[rows, cols]) / (rho * self.M)          # Eq. (22)
        order = np.sort(g, axis=1)
        g2 = order[:, -2]
        ambiguous = (gbest > self.delta) & np.isfinite(g2) & (g2 > self.delta) & (
            gbest - g2 <= eps)
        idx = np.flatnonzero(ambiguous)
        if idx.size == 0:
            return out
        kmax = max(self.M // 16, 1)
        gi = g[idx]
        cand = gi >= (gbest[idx] - eps[idx])[:, None]                   # two or more lines
        cand &= gi > self.delta
        ri, ci = rows[idx], cols[idx]
        here = self.phi_inf[ri, ci]
        alive = cand.copy()
        last = np.where(cand, gi, -np.inf)
        decided = np.zeros(idx.size, dtype=bool)
        choice = best[idx].copy()
        for k in range(2, kmax + 1):                                     # Eq. (23)-(24)
            todo = ~decided
            if not todo.any():
                break
            vals = np.full(gi.shape, -np.inf)
            for m in range(8):
                col_alive = alive[:, m] & todo
                if not col_alive.any():
                    continue
                dr, dc = MOVES[m]
                rr, cc = ri + k * dr, ci + k * dc
                pr, pc = ri + (k - 1) * dr, ci + (k - 1) * dc
                inb = (rr >= 0) & (rr < h) & (cc >= 0) & (cc < w)
                rr_c, cc_c = np.clip(rr, 0, h - 1), np.clip(cc, 0, w - 1)
                ok = inb & self.solved[rr_c, cc_c]
                if dr and dc:
                    ok &= self.solved[np.clip(pr + dr, 0, h - 1), np.clip(pc, 0, w - 1)]
                    ok &= self.solved[np.clip(pr, 0, h - 1), np.clip(pc + dc, 0, w - 1)]
                ok &= col_alive
                v = XI[m] * (here - self.phi_inf[rr_c, cc_c])
                vals[:, m] = np.where(ok, v, -np.inf)
                alive[:, m] &= ok | ~todo
            live = np.isfinite(vals) & todo[:, None]
            last = np.where(live, vals, last)
            nlive = live.sum(axis=1)
            srt = np.sort(np.where(live, vals, -np.inf), axis=1)
            with np.errstate(invalid="ignore"):
                lead = srt[:, -1] - srt[:, -2]
            win = todo & (((nlive >= 2) & (lead > eps[idx])) | (nlive == 1))
            choice = np.where(win, np.argmax(np.where(live, vals, -np.inf), axis=1), choice)
            decided |= win
            stop = todo & (nlive == 0)
            choice = np.where(stop, np.argmax(last, axis=1), choice)
            decided |= stop
        undecided = ~decided
        choice = np.where(undecided, np.argmax(last, axis=1), choice)
        out[idx] = (ri + MOVES[choice, 0]) * w + ci + MOVES[choice, 1]
        return out


# -- the walkers --------------------------------------------------------------------------

def _walk_cells(field: DescentField, starts: np.ndarray, method: str, rho: float,
                max_steps: int) -> tuple[list[np.ndarray], list[int], list[bool]]:
    """Walk cell to cell from each start (flat indices) to a sink.

    Returns per start: the cells visited, the number of escapes used, and
    whether a sink was reached.
    """
    k = starts.size
    pos = starts.copy()
    done = field.is_sink(pos)
    failed = np.zeros(k, dtype=bool)
    hist = [pos.copy()]
    jumps: dict[tuple[int, int], list[int]] = {}
    escapes = np.zeros(k, dtype=np.int64)
    fdc_cache = np.full(field.h * field.w, -2, dtype=np.int64) if method == "fdc" else None
    succ = {"sfm": lambda: field.succ, "shortest": lambda: field.shortest_succ,
            "fdc": lambda: None}[method]()
    step = 0
    while not (done | failed).all() and step < max_steps:
        step += 1
        active = ~(done | failed)
        idx = np.flatnonzero(active)
        cur = pos[idx]
        if method == "fdc":
            need = fdc_cache[cur] == -2
            if need.any():
                todo = np.unique(cur[need])
                fdc_cache[todo] = field.fdc_next(todo, rho)
            nxt = fdc_cache[cur]
        else:
            nxt = succ[cur]
        flat_cells = np.flatnonzero(nxt < 0)
        for j in flat_cells:  # Property 2 escape: rare, handled one by one
            route = field.escape_route(int(cur[j]))
            i = int(idx[j])
            if route is None:
                failed[i] = True
                nxt[j] = cur[j]
                continue
            jumps[(i, step)] = route[:-1]
            escapes[i] += 1
            nxt[j] = route[-1]
        pos[idx] = nxt
        done[idx] = field.is_sink(nxt)
        row = np.full(k, -1, dtype=np.int64)
        row[idx] = nxt
        hist.append(row)
    failed |= ~done
    table = np.stack(hist, axis=0)
    cells = []
    for i in range(k):
        col = table[:, i]
        col = col[col >= 0]
        if any(key[0] == i for key in jumps):
            seq: list[int] = [int(col[0])]
            for s in range(1, col.size):
                if (i, s) in jumps:
                    seq.extend(jumps[(i, s)])
                seq.append(int(col[s]))
            col = np.asarray(seq, dtype=np.int64)
        cells.append(col)
    return cells, escapes.tolist(), (~failed).tolist()


def _padded(field: DescentField, arr: np.ndarray) -> np.ndarray:
    """``arr`` on the solved cells (0 elsewhere) inside a ring of zeros, flat; cached.

    The streamline tracer interpolates the same velocity arrays at every step,
    so each is padded once per field.  Index ``-1`` is the solved mask padded
    the same way (the interpolation weights).
    """
    key = -1 if arr is None else id(arr)
    hit = field._padded.get(key)
    if hit is None or hit[0] is not arr:
        h, w = field.shape
        out = np.zeros((h + 2, w + 2))
        out[1:-1, 1:-1] = field.solved if arr is None else np.where(field.solved, arr, 0.0)
        hit = field._padded[key] = (arr, out.ravel())
    return hit[1]


def _interp(field: DescentField, arr: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Bilinear interpolation of a cell-centre field over solved cells only.

    Corners off the solved cells get no weight; NaN where no corner is solved.
    """
    h, w = field.shape
    wp = w + 2
    # one ring of unsolved cells around the map, so every corner index is in bounds
    val, wgt = _padded(field, arr), _padded(field, None)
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


def _walk_streamlines(field: DescentField, starts_xy: np.ndarray, max_steps: int,
                      h_step: float = 0.5):
    """Trace ``x' = -∇φ`` from each start; returns per start (xs, ys, fallbacks, ok)."""
    hgt, wid = field.shape
    u, v = velocity(field.phi)
    k = starts_xy.shape[0]
    x = starts_xy[:, 0].astype(np.float64).copy()
    y = starts_xy[:, 1].astype(np.float64).copy()
    done = np.zeros(k, dtype=bool)
    failed = np.zeros(k, dtype=bool)
    stall = np.zeros(k, dtype=np.int64)
    fallbacks = np.zeros(k, dtype=np.int64)
    xs = [x.copy()]
    ys = [y.copy()]
    extra: dict[tuple[int, int], list[tuple[float, float]]] = {}
    succ = field.succ

    def cell_of(px, py):
        return np.floor(py + 0.5).astype(np.int64), np.floor(px + 0.5).astype(np.int64)

    r, c = cell_of(x, y)
    done = field.sink[r, c]
    step = 0
    while not (done | failed).all() and step < max_steps:
        step += 1
        idx = np.flatnonzero(~(done | failed))
        px, py = x[idx], y[idx]
        r, c = cell_of(px, py)
        phi_here = field.phi_inf[r, c]
        # midpoint (RK2) step of length h along the normalised flow
        ux, vy = _interp(field, u, px, py), _interp(field, v, px, py)
        nrm = np.hypot(ux, vy)
        with np.errstate(invalid="ignore", divide="ignore"):
            mx = px + 0.5 * h_step * ux / nrm
            my = py + 0.5 * h_step * vy / nrm
        stay = ~(np.isfinite(mx) & np.isfinite(my))
        mx[stay], my[stay] = px[stay], py[stay]
        ux2, vy2 = _interp(field, u, mx, my), _interp(field, v, mx, my)
        n2 = np.hypot(ux2, vy2)
        with np.errstate(invalid="ignore", divide="ignore"):
            nx = px + h_step * ux2 / n2
            ny = py + h_step * vy2 / n2
        good = np.isfinite(nx) & np.isfinite(ny) & (nrm > 0) & (n2 > 0)
        nr, nc = cell_of(np.where(good, nx, px), np.where(good, ny, py))
        inb = (nr >= 0) & (nr < hgt) & (nc >= 0) & (nc < wid)
        good &= inb
        nr_c, nc_c = np.clip(nr, 0, hgt - 1), np.clip(nc, 0, wid - 1)
        phi_next = field.phi_inf[nr_c, nc_c]
        same = (nr_c == r) & (nc_c == c)
        # never climb from cell to cell; do not linger in one cell
        good &= (phi_next < phi_here) | (same & (stall[idx] < 3))
        gi = np.flatnonzero(good)
        if gi.size:
            ok = segments_valid(field.obs, px[gi], py[gi], nx[gi], ny[gi])
            good[gi[~ok]] = False
        # accepted continuous steps
        acc = idx[good]
        x[acc], y[acc] = nx[good], ny[good]
        stall[acc] = np.where(same[good], stall[acc] + 1, 0)
        # SFM fallback: jump to the centre of the SFM successor of the current cell
        bad = np.flatnonzero(~good)
        if bad.size:
            bi = idx[bad]
            flat = r[bad] * wid + c[bad]
            nxt = succ[flat]
            nxt = np.where(field.sink.ravel()[flat], flat, nxt)
            fallbacks[bi] += 1
            stall[bi] = 0
            for j in np.flatnonzero(nxt < 0):  # Property 2 escape: rare
                i = int(bi[j])
                route = field.escape_route(int(flat[j]))
                if route is None:
                    failed[i] = True
                    nxt[j] = flat[j]
                    continue
                # keyed by the history row this step's position will be written to
                extra[(i, len(xs))] = [(float(q % wid), float(q // wid)) for q in route[:-1]]
                nxt[j] = route[-1]
            y[bi] = (nxt // wid).astype(np.float64)
            x[bi] = (nxt % wid).astype(np.float64)
        rr, cc = cell_of(x[idx], y[idx])
        arrived = field.sink[np.clip(rr, 0, hgt - 1), np.clip(cc, 0, wid - 1)]
        # finish exactly on the sink's cell centre
        fin = idx[arrived]
        done[fin] = True
        row_x = np.full(k, np.nan)
        row_y = np.full(k, np.nan)
        row_x[idx], row_y[idx] = x[idx], y[idx]
        xs.append(row_x)
        ys.append(row_y)
        if fin.size:
            fx = np.full(k, np.nan)
            fy = np.full(k, np.nan)
            fr, fc = cell_of(x[fin], y[fin])
            fx[fin], fy[fin] = fc.astype(float), fr.astype(float)
            xs.append(fx)
            ys.append(fy)
    failed |= ~done
    tx = np.stack(xs, axis=0)
    ty = np.stack(ys, axis=0)
    out = []
    for i in range(k):
        cx, cy = tx[:, i], ty[:, i]
        keep = np.isfinite(cx)
        cx, cy = cx[keep], cy[keep]
        if any(key[0] == i for key in extra):
            # splice escape routes in before the step that jumped
            steps = np.flatnonzero(keep)
            px_l: list[float] = []
            py_l: list[float] = []
            for sx, sy, s in zip(cx, cy, steps, strict=True):
                if (i, s) in extra:
                    for ex_, ey_ in extra[(i, s)]:
                        px_l.append(ex_)
                        py_l.append(ey_)
                px_l.append(float(sx))
                py_l.append(float(sy))
            cx, cy = np.asarray(px_l), np.asarray(py_l)
        # drop repeated points
        if cx.size > 1:
            mv = np.concatenate([[True], (np.diff(cx) != 0) | (np.diff(cy) != 0)])
            cx, cy = cx[mv], cy[mv]
        out.append((cx, cy, int(fallbacks[i]), not bool(failed[i])))
    return out


# -- tightening -------------------------------------------------------------------------------

def tighten(field: DescentField, xs: list[np.ndarray], ys: list[np.ndarray]
            ) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Pull every path taut inside its corridor by removing vertices.

    Repeatedly, for alternating interior vertices of every path at once, the
    vertex is dropped when the segment joining its neighbours touches no
    blocked cell.  The end points never move; each kept segment is a valid
    straight motion, so the path stays valid and keeps its homotopy.
    """
    if not xs:
        return [], []
    parts = [_drop_collinear(np.stack([x, y], axis=1)) for x, y in zip(xs, ys, strict=True)]
    lens = np.array([p.shape[0] for p in parts])
    cat = np.concatenate(parts, axis=0)
    pid = np.repeat(np.arange(len(parts)), lens)
    # a vertex whose test failed is not tried again until a neighbour of it goes
    stale = np.zeros(cat.shape[0], dtype=bool)
    parity = 0
    quiet_rounds = 0
    while quiet_rounds < 2 and cat.shape[0]:
        first = np.concatenate([[True], pid[1:] != pid[:-1]])
        last = np.concatenate([pid[1:] != pid[:-1], [True]])
        local = np.arange(cat.shape[0]) - np.maximum.accumulate(
            np.where(first, np.arange(cat.shape[0]), 0))
        cand = np.flatnonzero(~first & ~last & ((local % 2) == parity) & ~stale)
        removed = 0
        if cand.size:
            a, b = cat[cand - 1], cat[cand + 1]
            ok = segments_valid(field.obs, a[:, 0], a[:, 1], b[:, 0], b[:, 1])
            stale[cand[~ok]] = True
            removed = int(ok.sum())
            if removed:
                gone = cand[ok]
                stale[gone - 1] = False
                stale[gone + 1] = False
                keep = np.ones(cat.shape[0], dtype=bool)
                keep[gone] = False
                cat, pid, stale = cat[keep], pid[keep], stale[keep]
        quiet_rounds = quiet_rounds + 1 if removed == 0 else 0
        parity ^= 1
    bounds = np.concatenate([[0], np.cumsum(np.bincount(pid, minlength=len(parts)))])
    return ([cat[bounds[i]:bounds[i + 1], 0].copy() for i in range(len(parts))],
            [cat[bounds[i]:bounds[i + 1], 1].copy() for i in range(len(parts))])


def _drop_collinear(p: np.ndarray) -> np.ndarray:
    """Remove vertices inside straight runs of equal steps (always valid to drop)."""
    if p.shape[0] < 3:
        return p
    d = np.diff(p, axis=0)
    same = np.all(np.abs(d[1:] - d[:-1]) < 1e-12, axis=1)
    keep = np.concatenate([[True], ~same, [True]])
    return p[keep]


def resample(x: np.ndarray, y: np.ndarray, spacing: float = 1.0
             ) -> tuple[np.ndarray, np.ndarray]:
    """Insert points so that no step is longer than ``spacing`` (vertices kept)."""
    if x.size < 2:
        return x, y
    seg = np.hypot(np.diff(x), np.diff(y))
    n = np.maximum(np.ceil(seg / spacing - 1e-9).astype(np.int64), 1)
    base = np.repeat(np.arange(seg.size), n)
    first = np.cumsum(n) - n                      # index of each segment's first point
    t = (np.arange(base.size) - first[base]) / n[base]
    ox = x[base] + t * (x[base + 1] - x[base])
    oy = y[base] + t * (y[base + 1] - y[base])
    return np.concatenate([ox, x[-1:]]), np.concatenate([oy, y[-1:]])


# -- the batch planner ------------------------------------------------------------------------

def plan(potential, starts, method: str = "shortest", *, rho: float = 3.0,
         tighten_paths: bool = True, speed: SpeedOptions | None = None,
         max_steps: int | None = None, resample_spacing: float = 1.0) -> list[Path]:
    """Plan a path from every start down ``potential``.

    ``starts`` holds :class:`~fluidplan.core.problem.Robot` (grid frame) or
    ``(x, y)`` / ``(x, y, theta)`` tuples.  Every start gets a :class:`Path`
    with a status; a bad start never stops the others.
    """
    t0 = time.perf_counter()
    speed = speed or SpeedOptions()
    robots = [_as_robot(s, i) for i, s in enumerate(starts)]
    phi = potential.phi
    field = getattr(potential, "_field", None)
    if field is None:
        field = DescentField(phi, potential.goal_cells)
        try:
            object.__setattr__(potential, "_field", field)
        except (AttributeError, TypeError):
            pass
    h, w = field.shape
    results: list[Path | None] = [None] * len(robots)
    todo = []
    shaped: dict = {}
    for i, rb in enumerate(robots):
        r, c = rb.cell
        if not (0 <= r < h and 0 <= c < w) or not potential.grid.free[r, c]:
            results[i] = _unreached(rb, START_BLOCKED, method)
        elif rb.shape is not None:
            shaped.setdefault(_shape_key(rb.shape), []).append(i)
        elif not field.solved[r, c]:
            results[i] = _unreached(rb, UNREACHABLE, method)
        else:
            todo.append(i)
    for group in shaped.values():
        for i, p in zip(group, _plan_shaped(potential, [robots[j] for j in group], speed),
                        strict=True):
            results[i] = p
    steps_cap = max_steps or 4 * int(field.solved.sum()) + 16
    frame = getattr(potential, "frame", None)
    cell_size = frame.cell_size if frame is not None else 1.0
    if method not in ("sfm", "fdc", "streamline", "shortest"):
        raise ValueError(f"unknown method {method!r}")
    for b0 in range(0, len(todo), BATCH):
        batch = todo[b0:b0 + BATCH]
        tb = time.perf_counter()
        if method == "streamline":
            sxy = np.array([[robots[i].x, robots[i].y] for i in batch], dtype=np.float64)
            traced = _walk_streamlines(field, sxy, 2 * steps_cap)
            xs = [t[0] for t in traced]
            ys = [t[1] for t in traced]
            fb = [t[2] for t in traced]
            ok = [t[3] for t in traced]
        else:
            cells = np.array([robots[i].cell[0] * w + robots[i].cell[1] for i in batch],
                             dtype=np.int64)
            seqs, fb, ok = _walk_cells(field, cells, method, rho, steps_cap)
            xs = [(s % w).astype(np.float64) for s in seqs]
            ys = [(s // w).astype(np.float64) for s in seqs]
            # a path starts at the start itself, which may lie off its cell centre
            for j, i in enumerate(batch):
                if xs[j][0] != robots[i].x or ys[j][0] != robots[i].y:
                    xs[j] = np.concatenate([[robots[i].x], xs[j]])
                    ys[j] = np.concatenate([[robots[i].y], ys[j]])
        if tighten_paths:
            sel = [j for j in range(len(batch)) if ok[j]]
            tx, ty = tighten(field, [xs[j] for j in sel], [ys[j] for j in sel])
            for j, a, b in zip(sel, tx, ty, strict=True):
                xs[j], ys[j] = a, b
        per_start = (time.perf_counter() - tb) / max(len(batch), 1)
        done = []
        for j, i in enumerate(batch):
            if not ok[j]:
                results[i] = _unreached(robots[i], STUCK, method, xs[j], ys[j])
                continue
            if resample_spacing and tighten_paths:
                xs[j], ys[j] = resample(xs[j], ys[j], resample_spacing)
            done.append(j)
        finished = _finish_many(field, [robots[batch[j]] for j in done], [xs[j] for j in done],
                                [ys[j] for j in done], speed, method,
                                [fb[j] for j in done], per_start, cell_size)
        for j, p in zip(done, finished, strict=True):
            results[batch[j]] = p
    for p in results:
        p.info.setdefault("planner_seconds", time.perf_counter() - t0)
    return results  # type: ignore[return-value]


def _shape_key(shape) -> str:
    return repr(sorted(shape.describe().items()))


def configuration_space_potential(potential, shape):
    """The potential solved on ``shape``'s configuration space (cached on ``potential``).

    Returns ``(planner, cspace_potential or None, reason)``: ``None`` when no
    goal cell is in the robot's configuration space.
    """
    from .potential import solve_potential
    from .problem import Problem
    from .robots import ShapedPlanner

    cache = getattr(potential, "_cspace", None)
    if cache is None:
        cache = {}
        try:
            object.__setattr__(potential, "_cspace", cache)
        except (AttributeError, TypeError):
            pass
    key = _shape_key(shape)
    if key in cache:
        return cache[key]
    planner = ShapedPlanner(potential.grid.free, shape)
    cfree = planner.cfree
    sinks = tuple(s for s in potential.sinks if cfree[s.cell])
    if not sinks:
        out = (planner, None, "the robot fits nowhere on the goal cell")
    else:
        grid = potential.grid.with_free(cfree)
        prob = Problem(grid=grid, frame=potential.frame, sinks=sinks,
                       source_model="distributed")
        out = (planner, solve_potential(prob), "")
    cache[key] = out
    return out


def _plan_shaped(potential, robots: list[Robot], speed: SpeedOptions) -> list[Path]:
    """Plan rigid robots of one shape: configuration space, global path, 3-DOF follow."""
    from .robots import footprint_clearance

    t0 = time.perf_counter()
    planner, cpot, reason = configuration_space_potential(potential, robots[0].shape)
    out = []
    cell_size = potential.frame.cell_size if getattr(potential, "frame", None) else 1.0
    for rb in robots:
        r, c = rb.cell
        tr = time.perf_counter()
        if not planner.cfree[r, c]:
            p = _unreached(rb, NO_FEASIBLE_POSE, "shaped")
            p.info["reason"] = "the robot fits in no heading at its start"
            out.append(p)
            continue
        if cpot is None or not np.isfinite(cpot.phi[r, c]):
            p = _unreached(rb, UNREACHABLE, "shaped")
            p.info["reason"] = reason or ("the start's free region of the configuration space "
                                          "holds no goal")
            out.append(p)
            continue
        field = DescentField(cpot.phi, cpot.goal_cells)
        cells, _, ok = _walk_cells(field, np.array([r * field.w + c]), "shortest", 3.0,
                                   4 * int(field.solved.sum()) + 16)
        seq = [(int(v // field.w), int(v % field.w)) for v in cells[0]]
        goal = seq[-1]
        res = planner.follow((rb.x, rb.y, rb.theta), seq, goal)
        if res.status != REACHED:
            p = _unreached(rb, res.status, "shaped", res.x, res.y)
            p.theta = res.theta
            p.fallbacks = res.searches
            p.info.update(searches=res.searches, bitmap_limited=res.bitmap_limited)
            out.append(p)
            continue
        x, y, th = res.x, res.y, res.theta
        hh, ww = field.shape
        rr = np.clip(np.floor(y + 0.5).astype(np.int64), 0, hh - 1)
        cc = np.clip(np.floor(x + 0.5).astype(np.int64), 0, ww - 1)
        phi = field.phi_inf[rr, cc]
        phi = np.where(np.isfinite(phi), phi, np.nan)
        # time: a turn on the spot takes as long as its farthest point's arc
        dth = np.radians(np.abs((np.diff(th) + 180.0) % 360.0 - 180.0))
        ds = np.hypot(np.diff(x), np.diff(y))
        eff = np.maximum(ds, dth * planner.fp.radius)
        cum = np.concatenate([[0.0], np.cumsum(eff)])
        spd, tm = speed_profile(cum, np.zeros_like(cum), phi, speed, field.g_ref, cell_size)
        clear = footprint_clearance(potential.grid.free, planner.fp.outline, x, y, th)
        p = Path(name=rb.name, status=REACHED, x=x, y=y, theta=th, phi=phi, speed=spd,
                 time=tm, start=(rb.x, rb.y), goal=(float(goal[1]), float(goal[0])),
                 seconds=time.perf_counter() - tr, min_clearance=clear,
                 fallbacks=res.searches, method="shaped", shape=rb.shape)
        p.info.update(searches=res.searches, bitmap_limited=res.bitmap_limited,
                      expansions=res.expansions, headings=planner.fp.K)
        out.append(p)
    for p in out:
        p.info.setdefault("shape_seconds", time.perf_counter() - t0)
    return out


def _as_robot(s, i: int) -> Robot:
    if isinstance(s, Robot):
        return s
    vals = tuple(float(v) for v in s)
    theta = vals[2] if len(vals) > 2 else None
    return Robot(name=f"start{i + 1}", x=vals[0], y=vals[1], theta=theta)


def _unreached(rb: Robot, status: str, method: str, xs=None, ys=None) -> Path:
    x = np.array([rb.x]) if xs is None else np.asarray(xs, float)
    y = np.array([rb.y]) if ys is None else np.asarray(ys, float)
    n = x.size
    th = np.full(n, rb.theta if rb.theta is not None else 0.0)
    return Path(name=rb.name, status=status, x=x, y=y, theta=th, phi=np.full(n, np.nan),
                speed=np.zeros(n), time=np.zeros(n), start=(rb.x, rb.y), method=method,
                shape=rb.shape)


def _finish_many(field: DescentField, rbs: list[Robot], xs, ys, speed: SpeedOptions,
                 method: str, fallbacks, seconds: float, cell_size: float = 1.0) -> list[Path]:
    """Potential, speed (Eq. 25), headings and clearance of many reached paths at once."""
    if not rbs:
        return []
    h, w = field.shape
    lengths = np.array([x.size for x in xs])
    bounds = np.concatenate([[0], np.cumsum(lengths)])
    x = np.concatenate(xs)
    y = np.concatenate(ys)
    rr = np.clip(np.floor(y + 0.5).astype(np.int64), 0, h - 1)
    cc = np.clip(np.floor(x + 0.5).astype(np.int64), 0, w - 1)
    phi = field.phi_inf[rr, cc]
    phi = np.where(np.isfinite(phi), phi, np.nan)
    # the potential at a pose: bilinear where it can be, the cell's value otherwise
    pb = _interp(field, field.phi_inf, x, y)
    phi = np.where(np.isfinite(pb), pb, phi)
    spd, tm = speed_profiles(x, y, phi, bounds, speed, field.g_ref, cell_size)
    # heading of the step arriving at each pose; the first pose: the start's theta or the
    # heading of the first step
    seg = np.degrees(np.arctan2(-np.diff(y), np.diff(x))) if x.size > 1 else np.zeros(0)
    th = np.zeros(x.size)
    th[1:] = seg
    clearance = min_clearances(field.solved, rr, cc, bounds, field.obs.room)
    out = []
    for j, rb in enumerate(rbs):
        a, b = bounds[j], bounds[j + 1]
        t = th[a:b].copy()
        if b - a >= 2:
            t[0] = seg[a] if rb.theta is None else rb.theta
        else:
            t[:] = rb.theta if rb.theta is not None else 0.0
        out.append(Path(name=rb.name, status=REACHED, x=x[a:b], y=y[a:b], theta=t,
                        phi=phi[a:b], speed=spd[a:b], time=tm[a:b], start=(rb.x, rb.y),
                        goal=(float(cc[b - 1]), float(rr[b - 1])), seconds=seconds,
                        min_clearance=float(clearance[j]), fallbacks=int(fallbacks[j]),
                        method=method, shape=rb.shape))
    return out
