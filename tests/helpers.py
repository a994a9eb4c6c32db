"""Test helpers written independently of the planner and solvers.

Nothing here imports fluidplan's numeric code: these are the independent
checks (a stencil Laplacian, a Dijkstra, a path validator) the tests hold the
product against.
"""

from __future__ import annotations

import heapq
import math

import numpy as np


def stencil_laplacian(phi: np.ndarray, free: np.ndarray) -> np.ndarray:
    """``sum over free 4-neighbours N of (phi(P) - phi(N))`` at every free cell P.

    A plain double loop, deliberately unlike the solvers' vectorised graph code.
    """
    h, w = free.shape
    out = np.full(free.shape, np.nan)
    for r in range(h):
        for c in range(w):
            if not free[r, c]:
                continue
            s = 0.0
            for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                rr, cc = r + dr, c + dc
                if 0 <= rr < h and 0 <= cc < w and free[rr, cc]:
                    s += phi[r, c] - phi[rr, cc]
            out[r, c] = s
    return out


def stencil_laplacian_fast(phi: np.ndarray, free: np.ndarray) -> np.ndarray:
    """The same as :func:`stencil_laplacian` with padding (for big grids)."""
    p = np.pad(np.where(free, phi, 0.0), 1)
    m = np.pad(free, 1)
    c = p[1:-1, 1:-1]
    out = np.zeros(free.shape)
    for sl in ((slice(2, None), slice(1, -1)), (slice(None, -2), slice(1, -1)),
               (slice(1, -1), slice(2, None)), (slice(1, -1), slice(None, -2))):
        nb = m[sl]
        out += np.where(nb & free, c - p[sl], 0.0)
    out[~free] = np.nan
    return out


def largest_component(free: np.ndarray) -> np.ndarray:
    """Largest 4-connected component by flood fill (no scipy)."""
    h, w = free.shape
    seen = np.zeros_like(free, dtype=bool)
    best: list = []
    for r0 in range(h):
        for c0 in range(w):
            if free[r0, c0] and not seen[r0, c0]:
                comp = [(r0, c0)]
                seen[r0, c0] = True
                k = 0
                while k < len(comp):
                    r, c = comp[k]
                    k += 1
                    for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                        rr, cc = r + dr, c + dc
                        if 0 <= rr < h and 0 <= cc < w and free[rr, cc] and not seen[rr, cc]:
                            seen[rr, cc] = True
                            comp.append((rr, cc))
                if len(comp) > len(best):
                    best = comp
    out = np.zeros_like(free, dtype=bool)
    for r, c in best:
        out[r, c] = True
    return out


def octile_distances(free: np.ndarray, goal: tuple[int, int]) -> np.ndarray:
    """Octile shortest distance from every cell to ``goal`` (row, col); no corner cutting.

    Dijkstra with a heap, 8 neighbours, diagonal moves need both side cells free
    (the MovingAI rule).  ``inf`` where unreachable.
    """
    h, w = free.shape
    dist = np.full(free.shape, np.inf)
    dist[goal] = 0.0
    heap = [(0.0, goal[0], goal[1])]
    sq2 = math.sqrt(2.0)
    moves = [(1, 0, 1.0), (-1, 0, 1.0), (0, 1, 1.0), (0, -1, 1.0),
             (1, 1, sq2), (1, -1, sq2), (-1, 1, sq2), (-1, -1, sq2)]
    while heap:
        d, r, c = heapq.heappop(heap)
        if d > dist[r, c]:
            continue
        for dr, dc, cost in moves:
            rr, cc = r + dr, c + dc
            if not (0 <= rr < h and 0 <= cc < w and free[rr, cc]):
                continue
            if dr and dc and not (free[r + dr, c] and free[r, c + dc]):
                continue
            nd = d + cost
            if nd < dist[rr, cc]:
                dist[rr, cc] = nd
                heapq.heappush(heap, (nd, rr, cc))
    return dist


def segment_cells(x0, y0, x1, y1) -> set[tuple[int, int]]:
    """Cells (row, col) whose closed square ``[c±0.5] x [r±0.5]`` meets the segment.

    Exact for axis and diagonal steps; for other segments, clipped with the
    Liang-Barsky test against every candidate square in the bounding box.
    """
    cells = set()
    cmin, cmax = math.floor(min(x0, x1) - 0.5), math.ceil(max(x0, x1) + 0.5)
    rmin, rmax = math.floor(min(y0, y1) - 0.5), math.ceil(max(y0, y1) + 0.5)
    dx, dy = x1 - x0, y1 - y0
    eps = 1e-9
    for r in range(rmin, rmax + 1):
        for c in range(cmin, cmax + 1):
            lo, hi = 0.0, 1.0
            ok = True
            for p, q in ((-dx, x0 - (c - 0.5) + eps), (dx, (c + 0.5) - x0 + eps),
                         (-dy, y0 - (r - 0.5) + eps), (dy, (r + 0.5) - y0 + eps)):
                if p == 0:
                    if q < 0:
                        ok = False
                        break
                else:
                    t = q / p
                    if p < 0:
                        lo = max(lo, t)
                    else:
                        hi = min(hi, t)
                    if lo > hi:
                        ok = False
                        break
            if ok:
                cells.add((r, c))
    return cells


def check_path(free: np.ndarray, xs, ys, goal: tuple[int, int] | None = None) -> list[str]:
    """Everything wrong with a grid-frame path (``x`` = col, ``y`` = row); [] if valid.

    No pose and no point of a segment between poses may lie on a blocked or
    off-map cell (closed squares: touching a blocked cell's corner counts, which
    is exactly the no-corner-cutting rule for diagonal steps).
    """
    problems = []
    h, w = free.shape
    pts = list(zip(xs, ys, strict=True))
    for i in range(len(pts) - 1):
        (x0, y0), (x1, y1) = pts[i], pts[i + 1]
        for r, c in segment_cells(x0, y0, x1, y1):
            if not (0 <= r < h and 0 <= c < w) or not free[r, c]:
                problems.append(f"segment {i} ({x0:.3f},{y0:.3f})->({x1:.3f},{y1:.3f}) "
                                f"touches blocked cell row={r} col={c}")
                break
    if goal is not None and pts:
        gx, gy = pts[-1]
        if (int(math.floor(gy + 0.5)), int(math.floor(gx + 0.5))) != goal:
            problems.append(f"path ends at ({gx},{gy}), not on the goal cell {goal}")
    return problems


def path_length(xs, ys) -> float:
    return float(np.sum(np.hypot(np.diff(xs), np.diff(ys))))


def path_clearance(free: np.ndarray, xs, ys) -> float:
    """Exact distance from a grid-frame polyline to the nearest blocked or off-map square.

    Brute force over every blocked closed square (and a ring of off-map ones):
    a segment and a disjoint box are nearest at a box corner or a segment end,
    and they meet when the Liang-Barsky clip leaves some of the segment.
    """
    h, w = free.shape
    pad = np.pad(free, 1)
    rr, cc = np.nonzero(~pad)
    lo_x, hi_x = cc - 1.5, cc - 0.5
    lo_y, hi_y = rr - 1.5, rr - 0.5
    corners = [(lo_x, lo_y), (lo_x, hi_y), (hi_x, lo_y), (hi_x, hi_y)]
    best = math.inf
    x = np.asarray(xs, dtype=float)
    y = np.asarray(ys, dtype=float)
    for i in range(max(x.size - 1, 1)):
        ax, ay = x[i], y[i]
        bx, by = (x[i + 1], y[i + 1]) if x.size > 1 else (ax, ay)
        dx, dy = bx - ax, by - ay
        # box corners to the segment
        ll = dx * dx + dy * dy
        d = np.full(rr.size, np.inf)
        for qx, qy in corners:
            t = np.clip(((qx - ax) * dx + (qy - ay) * dy) / ll, 0, 1) if ll > 0 else 0.0
            d = np.minimum(d, np.hypot(qx - (ax + t * dx), qy - (ay + t * dy)))
        # segment ends to the box
        for px, py in ((ax, ay), (bx, by)):
            ex = np.maximum(np.maximum(lo_x - px, px - hi_x), 0)
            ey = np.maximum(np.maximum(lo_y - py, py - hi_y), 0)
            d = np.minimum(d, np.hypot(ex, ey))
        # do they meet (Liang-Barsky)?
        t0 = np.zeros(rr.size)
        t1 = np.ones(rr.size)
        meets = np.ones(rr.size, dtype=bool)
        for p, q in ((-dx, ax - lo_x), (dx, hi_x - ax), (-dy, ay - lo_y), (dy, hi_y - ay)):
            if p == 0:
                meets &= q >= 0
            else:
                t = q / p
                if p < 0:
                    t0 = np.maximum(t0, t)
                else:
                    t1 = np.minimum(t1, t)
        meets &= t0 <= t1
        d[meets] = 0.0
        best = min(best, float(d.min()))
    return best
