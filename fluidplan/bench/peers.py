"""The peers fluidplan is measured against, each behind an optional import.

A peer that is not installed is *skipped*, never a crash: :func:`peer_status`
says which are available, and every function taking an optional library
raises :class:`PeerMissing` (with the reason) when it is not.

``pyamg``     algebraic multigrid as a CG preconditioner on the same graph
              Laplacian fluidplan solves (Ruge-Stüben with the second pass, the
              best configuration measured here; and smoothed aggregation).  The
              null space (the constants) is projected out of every residual.
``direct``    scipy's sparse LU (SuperLU) on the system with one node pinned.
``dijkstra``  scipy's csgraph Dijkstra from the goal on the 8-connected grid
              without corner cutting: the navigation function of ROS NavFn, and
              the octile optimum the MovingAI scenarios publish.
``astar``     a plain A* (binary heap, octile heuristic) for one start-goal
              query; pure Python, which is what a user gets without a compiled
              library.
``skfmm``     scikit-fmm's fast marching travel time from the goal on the free
              mask, descended by steepest descent: the geodesic peer.
"""

from __future__ import annotations

import heapq
import importlib
import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.ndimage import distance_transform_edt
from scipy.sparse.csgraph import dijkstra

__all__ = ["PeerMissing", "peer_status", "import_peer", "pyamg_solve", "direct_solve",
           "octile_graph", "dijkstra_from", "extract_paths", "astar", "fmm_travel_time",
           "descend", "SQRT2", "PEERS"]

SQRT2 = math.sqrt(2.0)
#: Optional libraries, by the name the tables use.
PEERS = {"pyamg": "pyamg", "scikit-fmm": "skfmm"}
#: The 8 moves (dr, dc), in increasing flat-offset order so CSR columns come out sorted.
MOVES8 = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))


class PeerMissing(RuntimeError):
    """An optional peer library is not installed (the row is reported as skipped)."""


def import_peer(name: str):
    """Import an optional peer (``"pyamg"`` or ``"scikit-fmm"``) or raise :class:`PeerMissing`."""
    module = PEERS.get(name, name)
    try:
        return importlib.import_module(module)
    except Exception as exc:  # ImportError, or a broken install
        raise PeerMissing(f"{name} is not installed ({type(exc).__name__}: {exc}); "
                          f"pip install 'fluidplan[bench]'") from None


def peer_status() -> dict[str, str]:
    """``{peer: version}`` for the installed peers, ``{peer: "skipped: ..."}`` for the rest."""
    out = {}
    for name in PEERS:
        try:
            mod = import_peer(name)
            out[name] = str(getattr(mod, "__version__", "installed"))
        except PeerMissing as exc:
            out[name] = f"skipped: {exc}"
    return out


# -- linear solvers ---------------------------------------------------------------------------

@dataclass
class SolveResult:
    seconds: float
    setup: float
    iterations: int
    residual: float
    floor: float
    converged: bool
    note: str = ""
    x: np.ndarray | None = None

    def as_row(self) -> dict:
        return {"seconds": self.seconds, "setup_seconds": self.setup,
                "iterations": self.iterations, "residual": self.residual,
                "residual_floor": self.floor, "converged": self.converged, "note": self.note}


def residual_floor(A: sp.csr_matrix, b: np.ndarray, x: np.ndarray) -> float:
    """The smallest relative residual float64 can certify for ``x`` (the same criterion
    fluidplan's solvers use): ``eps * || |A| |x| + |b| || / ||b||``."""
    absA = abs(A)
    bound = absA @ np.abs(x) + np.abs(b)
    return float(np.finfo(np.float64).eps * np.linalg.norm(bound) / np.linalg.norm(b))


def _true_residual(A, b, x) -> float:
    return float(np.linalg.norm(b - A @ x) / np.linalg.norm(b))


def projected_pcg(A, b, M, tol: float, maxiter: int, stall: int = 60):
    """CG preconditioned by ``M`` on the singular Laplacian, constants projected out.

    Every residual and preconditioned residual has its mean removed (the null
    space of a connected graph Laplacian is the constants).  Stops when the
    recurrence residual is below ``tol``, after ``maxiter`` iterations, or when
    it has not fallen tenfold in ``stall`` iterations.
    """
    nb = float(np.linalg.norm(b))
    x = np.zeros_like(b)
    r = b - b.mean()
    z = M(r)
    z -= z.mean()
    p = z.copy()
    rz = float(r @ z)
    hist = [float(np.linalg.norm(r)) / nb]
    it = 0
    for it in range(1, maxiter + 1):
        q = A @ p
        alpha = rz / float(p @ q)
        x += alpha * p
        r -= alpha * q
        r -= r.mean()
        hist.append(float(np.linalg.norm(r)) / nb)
        if hist[-1] < tol:
            break
        if it > stall and hist[-1] > 0.1 * min(hist[:-stall]):
            break
        z = M(r)
        z -= z.mean()
        rz_new = float(r @ z)
        p = z + (rz_new / rz) * p
        rz = rz_new
    return x, it, hist


def pyamg_solve(A: sp.csr_matrix, b: np.ndarray, kind: str = "rs", tol: float = 1e-10,
                maxiter: int = 300) -> SolveResult:
    """Set up pyamg (``"rs"``: Ruge-Stüben, second pass; ``"sa"``: smoothed aggregation)
    and solve ``A x = b`` by projected PCG with one V-cycle per iteration.

    Converged means the *true* relative residual is below ``tol`` or at the
    float64 rounding floor, the test fluidplan's own solvers pass.
    """
    pyamg = import_peer("pyamg")
    t0 = time.perf_counter()
    if kind == "rs":
        ml = pyamg.ruge_stuben_solver(A, CF=("RS", {"second_pass": True}), max_coarse=100)
    elif kind == "sa":
        ml = pyamg.smoothed_aggregation_solver(A, max_coarse=100)
    else:
        raise ValueError(f"unknown pyamg kind {kind!r}")
    t1 = time.perf_counter()
    M = ml.aspreconditioner(cycle="V")
    x, it, hist = projected_pcg(A, b, M, tol * 0.5, maxiter)
    t2 = time.perf_counter()
    res = _true_residual(A, b, x)
    floor = residual_floor(A, b, x)
    ok = bool(np.all(np.isfinite(x))) and (res < tol or res <= floor)
    note = "" if ok else (f"not converged: residual {res:.1e} after {it} CG iterations"
                          + (" (stalled)" if it < maxiter else ""))
    return SolveResult(seconds=t2 - t0, setup=t1 - t0, iterations=it, residual=res,
                       floor=floor, converged=ok, note=note, x=x)


def direct_solve(A: sp.csr_matrix, b: np.ndarray, tol: float = 1e-10) -> SolveResult:
    """scipy's SuperLU on ``A`` with node 0 pinned (the constant of the region is free)."""
    from scipy.sparse.linalg import spsolve

    t0 = time.perf_counter()
    Ac = A.tocsc()[1:, 1:]
    x = np.zeros_like(b)
    x[1:] = spsolve(Ac, b[1:])
    t1 = time.perf_counter()
    res = _true_residual(A, b, x)
    floor = residual_floor(A, b, x)
    ok = bool(np.all(np.isfinite(x))) and (res < tol or res <= floor)
    return SolveResult(seconds=t1 - t0, setup=0.0, iterations=1, residual=res, floor=floor,
                       converged=ok, note="" if ok else f"residual {res:.1e}", x=x)


# -- graph search ------------------------------------------------------------------------------

def octile_graph(free: np.ndarray) -> sp.csr_matrix:
    """The 8-connected graph of the free cells, no corner cutting, built straight as CSR.

    Node ``r * W + c`` is cell ``(r, c)``; blocked cells are nodes without
    edges.  A straight move costs 1, a diagonal move sqrt(2) and needs both
    cells beside it free (the MovingAI rule).
    """
    free = np.asarray(free, dtype=bool)
    h, w = free.shape
    pad = np.zeros((h + 2, w + 2), dtype=bool)
    pad[1:-1, 1:-1] = free

    def at(dr, dc):
        return pad[1 + dr:h + 1 + dr, 1 + dc:w + 1 + dc]

    valid = np.empty((h, w, 8), dtype=bool)
    for k, (dr, dc) in enumerate(MOVES8):
        ok = free & at(dr, dc)
        if dr and dc:
            ok &= at(dr, 0) & at(0, dc)
        valid[:, :, k] = ok
    valid = valid.reshape(-1, 8)
    n = h * w
    itype = np.int32 if n < 2**31 - w - 2 else np.int64
    offsets = np.array([dr * w + dc for dr, dc in MOVES8], dtype=itype)
    weights = np.array([SQRT2 if dr and dc else 1.0 for dr, dc in MOVES8])
    counts = valid.sum(axis=1)
    indptr = np.zeros(n + 1, dtype=itype)
    np.cumsum(counts, out=indptr[1:])
    node = np.arange(n, dtype=itype)
    rows_k, cols_k = np.nonzero(valid)           # row-major: per node, moves in order
    indices = (node[rows_k] + offsets[cols_k]).astype(itype)
    data = weights[cols_k]
    return sp.csr_matrix((data, indices, indptr), shape=(n, n))


def dijkstra_from(free: np.ndarray, goal_rc: tuple[int, int], graph=None):
    """Octile distances and predecessors from the goal (graph build + run).

    Returns ``(dist, pred, build_seconds, run_seconds)`` with ``dist`` and
    ``pred`` flat over the ``H x W`` cells.
    """
    t0 = time.perf_counter()
    g = octile_graph(free) if graph is None else graph
    t1 = time.perf_counter()
    w = free.shape[1]
    dist, pred = dijkstra(g, directed=True, indices=goal_rc[0] * w + goal_rc[1],
                          return_predecessors=True)
    t2 = time.perf_counter()
    return dist, pred, t1 - t0, t2 - t1


def extract_paths(pred: np.ndarray, starts_flat: np.ndarray, chunk: int = 1024
                  ) -> list[np.ndarray]:
    """Follow the predecessor field from every start to the goal, a chunk of starts at
    a time, all starts of a chunk in one vectorised walk.

    Returns the flat cell sequence (start first, goal last) of each start; a
    start the search never reached (or the goal itself) gets just ``[start]``.
    """
    starts_flat = np.asarray(starts_flat, dtype=np.int64)
    out: list[np.ndarray] = []
    for s0 in range(0, starts_flat.size, chunk):
        cur = starts_flat[s0:s0 + chunk].copy()
        steps = [cur]
        alive = pred[cur] >= 0
        while alive.any():
            cur = np.where(alive, pred[cur], cur)
            steps.append(cur)
            alive = pred[cur] >= 0
        walk = np.stack(steps, axis=1)              # (k, T): stays put once at the end
        ends = np.argmax(walk == walk[:, -1:], axis=1)
        out.extend(walk[k, :ends[k] + 1] for k in range(walk.shape[0]))
    return out


def astar(free_pad: bytearray, width: int, start: int, goal: int):
    """A* from ``start`` to ``goal`` on the 8-connected grid without corner cutting.

    ``free_pad`` is the free mask padded by one blocked cell on every side,
    flattened (``bytes``), ``width`` its padded width; cells are flat indices
    into it.  Returns ``(path, cost, expanded)`` with ``path`` the list of flat
    cells from start to goal (``None`` if unreachable).
    """
    w = width
    gr, gc = divmod(goal, w)
    straight = ((-w, 0, 0), (w, 0, 0), (-1, 0, 0), (1, 0, 0))
    diagonal = ((-w - 1, -w, -1), (-w + 1, -w, 1), (w - 1, w, -1), (w + 1, w, 1))
    s2m1 = SQRT2 - 1.0

    def heur(c):
        r, q = divmod(c, w)
        dr = abs(r - gr)
        dc = abs(q - gc)
        return (dr if dr > dc else dc) + s2m1 * (dr if dr < dc else dc)

    g = {start: 0.0}
    parent = {start: -1}
    closed = set()
    heap = [(heur(start), 0.0, start)]
    push, pop = heapq.heappush, heapq.heappop
    expanded = 0
    while heap:
        f, gc_, c = pop(heap)
        if c in closed:
            continue
        if c == goal:
            path = [c]
            while parent[path[-1]] >= 0:
                path.append(parent[path[-1]])
            path.reverse()
            return path, gc_, expanded
        closed.add(c)
        expanded += 1
        for d, _, _ in straight:
            nb = c + d
            if free_pad[nb] and nb not in closed:
                ng = gc_ + 1.0
                if ng < g.get(nb, math.inf):
                    g[nb] = ng
                    parent[nb] = c
                    push(heap, (ng + heur(nb), ng, nb))
        for d, s1, s2 in diagonal:
            nb = c + d
            if free_pad[nb] and free_pad[c + s1] and free_pad[c + s2] and nb not in closed:
                ng = gc_ + SQRT2
                if ng < g.get(nb, math.inf):
                    g[nb] = ng
                    parent[nb] = c
                    push(heap, (ng + heur(nb), ng, nb))
    return None, math.inf, expanded


def pad_free(free: np.ndarray) -> tuple[bytes, int]:
    """``free`` padded by one blocked cell, as flat bytes, and the padded width."""
    pad = np.zeros((free.shape[0] + 2, free.shape[1] + 2), dtype=np.uint8)
    pad[1:-1, 1:-1] = free
    return pad.tobytes(), pad.shape[1]


# -- fast marching ------------------------------------------------------------------------------

def fmm_travel_time(free: np.ndarray, goal_rc: tuple[int, int]) -> np.ndarray:
    """scikit-fmm travel time (unit speed) from the goal over the free mask; inf elsewhere."""
    skfmm = import_peer("scikit-fmm")
    phi = np.ones(free.shape)
    phi[goal_rc] = -1.0
    phi = np.ma.MaskedArray(phi, mask=~free)
    t = skfmm.travel_time(phi, np.ones(free.shape), dx=1.0)
    out = np.asarray(np.ma.filled(t, np.inf), dtype=np.float64)
    out[goal_rc] = 0.0
    return out


def descend(value: np.ndarray, free: np.ndarray, goal_rc: tuple[int, int],
            starts_rc: np.ndarray, max_steps: int | None = None) -> list[np.ndarray | None]:
    """Steepest descent of ``value`` (8 neighbours, drop per unit length, no corner
    cutting) from every start, all at once.  Returns each flat cell sequence, or
    ``None`` for a start that found no lower neighbour before the goal."""
    h, w = free.shape
    v = np.where(free & np.isfinite(value), value, np.inf)
    pad = np.pad(v, 1, constant_values=np.inf)
    fpad = np.pad(free, 1, constant_values=False)
    best = np.zeros((h, w))
    succ = np.arange(h * w).reshape(h, w)
    rr, cc = np.mgrid[0:h, 0:w]
    for dr, dc in MOVES8:
        nv = pad[1 + dr:h + 1 + dr, 1 + dc:w + 1 + dc]
        ok = np.isfinite(nv) & np.isfinite(v)
        if dr and dc:
            ok &= fpad[1 + dr:h + 1 + dr, 1:w + 1] & fpad[1:h + 1, 1 + dc:w + 1 + dc]
        with np.errstate(invalid="ignore"):
            drop = np.where(ok, (v - nv) / (SQRT2 if dr and dc else 1.0), 0.0)
        better = drop > best
        best = np.where(better, drop, best)
        succ = np.where(better, (rr + dr) * w + (cc + dc), succ)
    succ = succ.ravel()
    goal = goal_rc[0] * w + goal_rc[1]
    succ[goal] = goal
    cur = np.asarray(starts_rc[:, 0] * w + starts_rc[:, 1], dtype=np.int64)
    steps = [cur]
    cap = max_steps or 4 * int(free.sum()) + 16
    for _ in range(cap):
        nxt = succ[cur]
        if np.array_equal(nxt, cur):
            break
        cur = nxt
        steps.append(cur)
    walk = np.stack(steps, axis=1)
    out: list[np.ndarray | None] = []
    for k in range(walk.shape[0]):
        seq = walk[k]
        if seq[-1] != goal:
            out.append(None)
            continue
        end = int(np.argmax(seq == goal))
        out.append(seq[:end + 1])
    return out


def clearance_map(free: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For every cell, the nearest blocked cell (by centre distance) as ``(rows, cols)``
    arrays, plus the distance from the cell's centre to that cell's edge; outside the
    map counts as blocked.  :func:`point_clearance` uses it for points anywhere."""
    blocked = np.pad(~np.asarray(free, dtype=bool), 1, constant_values=True)
    d, (ir, ic) = distance_transform_edt(~blocked, return_indices=True)
    return (ir[1:-1, 1:-1] - 1, ic[1:-1, 1:-1] - 1,
            np.maximum(d[1:-1, 1:-1] - 0.5, 0.0))


def point_clearance(cmap, px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """Distance from points ``(x, y)`` to the square of the blocked cell nearest their
    cell (a close upper bound of the distance to the nearest blocked square)."""
    ir, ic, _ = cmap
    h, w = ir.shape
    r = np.clip(np.floor(py + 0.5).astype(np.int64), 0, h - 1)
    c = np.clip(np.floor(px + 0.5).astype(np.int64), 0, w - 1)
    br, bc = ir[r, c], ic[r, c]
    dx = np.maximum(np.abs(px - bc) - 0.5, 0.0)
    dy = np.maximum(np.abs(py - br) - 0.5, 0.0)
    return np.hypot(dx, dy)


# -- string pulling ----------------------------------------------------------------------------

def segments_clear(free: np.ndarray, ax, ay, bx, by, per_cell: int = 60,
                   eps: float = 1e-6) -> np.ndarray:
    """For each segment ``a -> b`` (grid frame), whether every sampled point, nudged by
    ``±eps`` on both axes, lies in a free cell (no blocked cell touched, no corner cut)."""
    ax, ay, bx, by = (np.asarray(v, float) for v in (ax, ay, bx, by))
    seg = np.hypot(bx - ax, by - ay)
    n = np.maximum(np.ceil(seg - 1e-9).astype(np.int64), 1) * per_cell
    owner = np.repeat(np.arange(seg.size), n + 1)
    start = np.repeat(np.cumsum(n + 1) - (n + 1), n + 1)
    t = (np.arange(owner.size) - start) / n[owner]
    px = ax[owner] + t * (bx - ax)[owner]
    py = ay[owner] + t * (by - ay)[owner]
    h, w = free.shape
    ok = np.ones(owner.size, dtype=bool)
    for ox in (-eps, eps):
        for oy in (-eps, eps):
            c = np.floor(px + ox + 0.5).astype(np.int64)
            r = np.floor(py + oy + 0.5).astype(np.int64)
            inside = (r >= 0) & (r < h) & (c >= 0) & (c < w)
            hit = np.zeros(owner.size, dtype=bool)
            hit[inside] = free[r[inside], c[inside]]
            ok &= hit
    return np.bincount(owner, weights=~ok, minlength=seg.size) == 0


def taut(free: np.ndarray, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pull a grid path taut inside its corridor (string pulling): drop alternate interior
    vertices, all at once, while the segment replacing each stays clear; repeat until
    nothing changes.  The ends never move and every kept segment is valid.  This is
    the post-processing any grid planner's path can be given; it is applied to the
    peer's optimal path so that lengths and turning compare like with like."""
    p = np.stack([np.asarray(x, float), np.asarray(y, float)], axis=1)
    if p.shape[0] < 3:
        return p[:, 0], p[:, 1]
    stale = np.zeros(p.shape[0], dtype=bool)
    parity, quiet = 0, 0
    while quiet < 2 and p.shape[0] > 2:
        idx = np.arange(1, p.shape[0] - 1)
        cand = idx[((idx % 2) == parity) & ~stale[idx]]
        removed = 0
        if cand.size:
            a, b = p[cand - 1], p[cand + 1]
            ok = segments_clear(free, a[:, 0], a[:, 1], b[:, 0], b[:, 1])
            stale[cand[~ok]] = True
            gone = cand[ok]
            removed = gone.size
            if removed:
                stale[gone - 1] = False
                stale[gone + 1] = False
                keep = np.ones(p.shape[0], dtype=bool)
                keep[gone] = False
                p, stale = p[keep], stale[keep]
        quiet = quiet + 1 if removed == 0 else 0
        parity ^= 1
    return p[:, 0], p[:, 1]
