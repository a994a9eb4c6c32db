"""A brute-force check of :mod:`.visibility`: Dijkstra on a fine lattice.

The lattice is the grid upsampled by ``k`` (points ``(-1/2 + i/k, -1/2 + j/k)``,
``k`` even so that cell centres, edges and corners are lattice points), with
every primitive offset ``(di, dj)``, ``gcd(|di|, |dj|) = 1``, of length up to
``radius`` lattice steps as an edge (8-, 16-, 32-, 48-, 72-connected for
radius 2, 3, 4, 5, 6).  ``s`` and ``g`` join the lattice points within ``radius / k`` of them.

Validity (the geometry of :mod:`.clearance`):

* c > 0: a point needs exact clearance ``>= c - 1e-9``, an edge exact segment
  clearance ``>= c - 1e-9`` (:class:`.clearance.ClearanceField`).
* c = 0: a point must lie in the closed square of a free cell and not on a
  *pinch* (a corner whose two blocked cells are diagonal); an edge is cut at
  every crossing of a cell border, and each piece's midpoint must lie in a
  free cell's interior, or on a border with a free cell on at least one side;
  every crossing at a lattice corner must not be a pinch.  This walk shares
  no code with the row test of :mod:`.visibility`.

Every lattice path is a valid path, so its length is ``>=`` the continuous
optimum, and it converges to it from above as ``k`` and ``radius`` grow (the
corners where the optimum bends are lattice points; the remaining error is
the angular one of the offset set plus ``O(1/k)`` at ``s`` and ``g``).  Meant for
maps up to ~40 x 40 cells.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from .clearance import ClearanceField

__all__ = ["lattice_shortest_path", "offsets", "valid_c0_walk"]

_EPS = 1e-9


def offsets(radius: int) -> np.ndarray:
    """Primitive lattice offsets of length ``<= radius`` (one of each +- pair)."""
    out = []
    for di in range(0, radius + 1):
        for dj in range(-radius, radius + 1):
            if (di == 0 and dj <= 0) or di * di + dj * dj > radius * radius:
                continue
            if math.gcd(di, abs(dj)) == 1:
                out.append((di, dj))
    return np.array(out, dtype=np.int64)


def _on_line(v):
    """Whether ``v`` is (within 1e-9) a half-integer, i.e. on a cell border."""
    return np.abs(v - 0.5 - np.round(v - 0.5)) <= _EPS


def valid_c0_walk(free: np.ndarray, ax, ay, bx, by) -> np.ndarray:
    """c = 0 validity of segments by walking their cell-border crossings."""
    free = np.asarray(free, bool)
    h, w = free.shape
    fp = np.pad(free, 1, constant_values=False)  # index = cell + 1
    ax, ay, bx, by = (np.atleast_1d(np.asarray(v, float)) for v in (ax, ay, bx, by))
    n = len(ax)
    inside = ((np.minimum(ax, bx) >= -0.5) & (np.maximum(ax, bx) <= w - 0.5)
              & (np.minimum(ay, by) >= -0.5) & (np.maximum(ay, by) <= h - 0.5))
    dx = bx - ax
    dy = by - ay
    # crossing parameters of the lines x = c + 1/2 and y = r + 1/2
    nx = int(np.max(np.floor(np.abs(dx))) + 2) if n else 0
    ny = int(np.max(np.floor(np.abs(dy))) + 2) if n else 0
    ts = [np.zeros((n, 1)), np.ones((n, 1))]
    for a, d, cnt in ((ax, dx, nx), (ay, dy, ny)):
        first = np.floor(np.minimum(a, a + d) - 0.5) + 0.5
        lines = first[:, None] + np.arange(cnt + 1)[None, :]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (lines - a[:, None]) / d[:, None]
        t = np.where((d[:, None] != 0) & (t > 0) & (t < 1), t, np.nan)
        ts.append(t)
    t = np.sort(np.concatenate(ts, axis=1), axis=1)  # NaN last
    ok = inside.copy()
    # midpoints of consecutive crossings
    t0, t1 = t[:, :-1], t[:, 1:]
    mid = 0.5 * (t0 + t1)
    real = np.isfinite(mid) & (t1 - t0 > 1e-12)
    mid = np.where(real, mid, 0.0)
    mx = ax[:, None] + mid * dx[:, None]
    my = ay[:, None] + mid * dy[:, None]
    onx = _on_line(mx)
    ony = _on_line(my)
    cx = np.clip(np.round(mx), -1, w).astype(np.int64) + 1
    cy = np.clip(np.round(my), -1, h).astype(np.int64) + 1
    # on a vertical border x = c + 1/2: cells c and c + 1
    cl = np.clip(np.floor(mx - 0.5 + _EPS), -1, w - 1).astype(np.int64) + 1
    rt = np.clip(np.floor(my - 0.5 + _EPS), -1, h - 1).astype(np.int64) + 1
    interior = fp[cy, cx]
    vert = fp[cy, cl] | fp[cy, cl + 1]
    horiz = fp[rt, cx] | fp[rt + 1, cx]
    piece = np.where(onx & ~ony, vert, np.where(ony & ~onx, horiz, interior))
    ok &= np.all(piece | ~real, axis=1)
    # crossings exactly at lattice corners must not be pinches
    inner = np.isfinite(t) & (t > 0) & (t < 1)
    px = ax[:, None] + np.where(inner, t, 0.0) * dx[:, None]
    py = ay[:, None] + np.where(inner, t, 0.0) * dy[:, None]
    corner = inner & _on_line(px) & _on_line(py)
    if corner.any():
        j = np.clip(np.floor(px[corner] - 0.5 + _EPS), -1, w - 1).astype(np.int64) + 1
        i = np.clip(np.floor(py[corner] - 0.5 + _EPS), -1, h - 1).astype(np.int64) + 1
        nw, ne, sw, se = fp[i, j], fp[i, j + 1], fp[i + 1, j], fp[i + 1, j + 1]
        pinch = (nw & se & ~ne & ~sw) | (ne & sw & ~nw & ~se)
        bad = np.zeros(corner.shape, bool)
        bad[corner] = pinch
        ok &= ~bad.any(axis=1)
    point = (dx == 0) & (dy == 0)
    if point.any():
        ok[point] = inside[point] & _points_ok_c0(free, ax[point], ay[point])
    return ok


def _points_ok_c0(free, x, y):
    h, w = free.shape
    fp = np.pad(np.asarray(free, bool), 1, constant_values=False)
    j = np.clip(np.floor(x - 0.5 + _EPS), -1, w - 1).astype(np.int64) + 1
    i = np.clip(np.floor(y - 0.5 + _EPS), -1, h - 1).astype(np.int64) + 1
    onx = _on_line(x)
    ony = _on_line(y)
    cj = np.clip(np.round(x), -1, w).astype(np.int64) + 1
    ci = np.clip(np.round(y), -1, h).astype(np.int64) + 1
    nw, ne, sw, se = fp[i, j], fp[i, j + 1], fp[i + 1, j], fp[i + 1, j + 1]
    at_corner = (nw | ne | sw | se) & ~((nw & se & ~ne & ~sw) | (ne & sw & ~nw & ~se))
    on_v = fp[ci, j] | fp[ci, j + 1]
    on_h = fp[i, cj] | fp[i + 1, cj]
    inside = fp[ci, cj]
    return np.where(onx & ony, at_corner, np.where(onx, on_v, np.where(ony, on_h, inside)))


def lattice_shortest_path(free, s, g, clearance: float = 0.0, k: int = 8, radius: int = 4,
                          field: ClearanceField | None = None):
    """Shortest lattice path from ``s`` to ``g`` keeping ``clearance`` (cells).

    Parameters
    ----------
    free : numpy.ndarray
        ``bool[H, W]``, at most a few thousand cells.
    s, g : (float, float)
        Start and goal, x = col, y = row.
    clearance : float
        ``c >= 0`` in cells.
    k : int
        Lattice points per cell along each axis (even).
    radius : int
        Longest offset, in lattice steps.

    Returns
    -------
    (length, path) : (float, numpy.ndarray or None)
        ``inf, None`` when ``s`` or ``g`` is invalid or not connected.
    """
    if k % 2:
        raise ValueError("k must be even (cell borders must be lattice lines)")
    free = np.asarray(free, bool)
    h, w = free.shape
    c = float(clearance)
    fld = field if (field is not None or c == 0) else ClearanceField(free)
    nxp, nyp = k * w + 1, k * h + 1
    jj, ii = np.meshgrid(np.arange(nxp), np.arange(nyp))
    X = -0.5 + jj.ravel() / k
    Y = -0.5 + ii.ravel() / k
    s = np.array(s, float)
    g = np.array(g, float)
    allx = np.concatenate([X, [s[0], g[0]]])
    ally = np.concatenate([Y, [s[1], g[1]]])

    def pts_ok(px, py):
        if c > 0:
            return fld.segments(px, py, px, py, c) >= c - _EPS
        return _points_ok_c0(free, px, py)

    def seg_ok(a, b):
        if c > 0:
            return fld.segments(allx[a], ally[a], allx[b], ally[b], c) >= c - _EPS
        return valid_c0_walk(free, allx[a], ally[a], allx[b], ally[b])

    okp = pts_ok(allx, ally)
    npts = nxp * nyp
    si, gi = npts, npts + 1
    if not (okp[si] and okp[gi]):
        return math.inf, None
    rows, cols, wts = [], [], []
    ids = np.arange(npts).reshape(nyp, nxp)
    for di, dj in offsets(radius):
        a = ids[max(0, -di):nyp - max(0, di), max(0, -dj):nxp - max(0, dj)].ravel()
        b = a + di * nxp + dj
        keep = okp[a] & okp[b]
        a, b = a[keep], b[keep]
        good = seg_ok(a, b)
        rows.append(a[good])
        cols.append(b[good])
        wts.append(np.full(good.sum(), math.hypot(di, dj) / k))
    # s and g: to every valid lattice point within radius / k, and to each other
    for p in (si, gi):
        d = np.hypot(X - allx[p], Y - ally[p])
        near = np.flatnonzero((d <= radius / k + 1e-12) & okp[:npts])
        a = np.full(len(near), p)
        good = seg_ok(a, near)
        rows.append(a[good])
        cols.append(near[good])
        wts.append(d[near][good])
    if seg_ok(np.array([si]), np.array([gi]))[0]:
        rows.append(np.array([si]))
        cols.append(np.array([gi]))
        wts.append(np.array([float(np.hypot(*(g - s)))]))
    r = np.concatenate(rows)
    cc = np.concatenate(cols)
    wt = np.concatenate(wts)
    wt = np.maximum(wt, 1e-300)  # csgraph drops explicit zeros
    graph = coo_matrix((wt, (r, cc)), shape=(npts + 2, npts + 2)).tocsr()
    dist, pred = dijkstra(graph, directed=False, indices=si, return_predecessors=True)
    if not np.isfinite(dist[gi]):
        return math.inf, None
    path = [gi]
    while path[-1] != si:
        path.append(pred[path[-1]])
    path = np.array(path[::-1])
    return float(dist[gi]), np.stack([allx[path], ally[path]], 1)
