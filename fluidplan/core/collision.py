"""Exact, batched checks of straight motions against the grid.

A cell ``(r, c)`` is the closed square ``[c - ½, c + ½] x [r - ½, r + ½]`` in
grid coordinates (``x`` = column, ``y`` = row).  A straight segment is *valid*
when it touches no blocked closed square and stays on the map.  Touching
counts: a diagonal step between two cells passes through the shared corner of
the two cells beside it, so both must be free -- the MovingAI no-corner-cutting
rule falls out of the definition instead of being a special case.

The check is exact up to a tolerance of ``EPS`` cells.  The plane is split
into *features*: cell interiors, the edges between cells and the vertices
where four cells meet; a feature is blocked when any cell whose closed square
holds it is blocked.  A segment is sampled at its end points, at every
crossing of a cell boundary; each sample lies in exactly one feature, looked
up with a single gather (see :func:`_valid_chunk` for why that suffices).

The clearance of cell centres (:func:`square_distances`, :func:`min_clearances`)
is measured here by scanning rows (:class:`RowTables`); the exact clearance of
arbitrary points, segments and polylines, and of every cell at once, is in
:mod:`fluidplan.core.clearance`, which builds on this module.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["BlockedFeatures", "blocked_features", "segments_valid", "points_free",
           "chebyshev_clearance", "RowTables", "square_distances", "min_clearances", "EPS"]

EPS = 1e-9
#: chebyshev_clearance stops counting here (its lower bound is all a fast accept needs).
CLEARANCE_CAP = 48
#: Work arrays of segments_valid are kept below this many samples per chunk.
_CHUNK_SAMPLES = 1_000_000


@dataclass(frozen=True, eq=False)
class BlockedFeatures:
    """The blocked features of a grid (and, optionally, its Chebyshev clearance)."""

    features: np.ndarray            # (2H + 5) x (2W + 5) bool, with a blocked margin
    chebyshev: np.ndarray | None = None  # chebyshev_clearance(free)

    @property
    def shape(self) -> tuple[int, int]:
        fh, fw = self.features.shape
        return (fh - 5) // 2, (fw - 5) // 2


def blocked_features(free: np.ndarray, *, with_chebyshev: bool = True) -> BlockedFeatures:
    """Blocked features of ``free`` (``True`` = free), with a blocked ring outside the map."""
    bp = np.pad(~np.asarray(free, dtype=bool), 1, constant_values=True)  # (H+2, W+2)
    h, w = bp.shape
    f = np.ones((2 * h + 1, 2 * w + 1), dtype=bool)
    f[1::2, 1::2] = bp                                                    # interiors
    f[2:-1:2, 1::2] = bp[:-1, :] | bp[1:, :]                              # horizontal edges
    f[1::2, 2:-1:2] = bp[:, :-1] | bp[:, 1:]                              # vertical edges
    f[2:-1:2, 2:-1:2] = bp[:-1, :-1] | bp[1:, :-1] | bp[:-1, 1:] | bp[1:, 1:]  # vertices
    cheb = chebyshev_clearance(free) if with_chebyshev else None
    return BlockedFeatures(features=f, chebyshev=cheb)


def _feature_index(u: np.ndarray, n: int) -> np.ndarray:
    """Feature index along one axis for padded cell coordinate ``u`` (cell ``i`` at ``u = i``)."""
    v = u + 0.5                      # cell boundaries at integers
    k = np.rint(v)
    on = np.abs(v - k) < EPS
    idx = np.where(on, 2 * k, 2 * np.floor(v) + 1)
    return np.clip(idx, 0, n - 1).astype(np.int64)


def points_blocked(obs: BlockedFeatures, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """True where a point touches a blocked closed square; off the map counts as blocked."""
    f = obs.features
    return f[_feature_index(y + 1.0, f.shape[0]), _feature_index(x + 1.0, f.shape[1])]


def points_free(obs: BlockedFeatures, x, y) -> np.ndarray:
    """True where the point ``(x, y)`` touches only free squares."""
    return ~points_blocked(obs, np.asarray(x, float), np.asarray(y, float))


def chebyshev_clearance(free: np.ndarray, cap: int = CLEARANCE_CAP) -> np.ndarray:
    """Chebyshev distance (cells) from every cell to the nearest blocked cell or the outside.

    A free cell with value ``k`` is the centre of a ``(2k - 1)``-cell square of
    free cells, so a point at L∞ offset ``o`` from its cell centre has a free
    L∞ ball of radius ``k - ½ - o`` around it: the basis of a fast accept.
    Values are capped at ``cap`` (a lower bound is all the fast accept needs),
    which keeps this to ``cap`` rounds of a separable 3 x 3 erosion.
    """
    free = np.asarray(free, dtype=bool)
    chebyshev = np.zeros(free.shape, dtype=np.float64)
    cur = free.copy()
    for k in range(1, cap + 1):
        if not cur.any():
            break
        chebyshev[cur] = k
        # erode by one cell in the chessboard metric (the outside counts as blocked)
        nxt = cur.copy()
        nxt[1:, :] &= cur[:-1, :]
        nxt[:-1, :] &= cur[1:, :]
        nxt[0, :] = False
        nxt[-1, :] = False
        tmp = nxt.copy()
        tmp[:, 1:] &= nxt[:, :-1]
        tmp[:, :-1] &= nxt[:, 1:]
        tmp[:, 0] = False
        tmp[:, -1] = False
        cur = tmp
    return chebyshev


def _free_radius(chebyshev: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    h, w = chebyshev.shape
    c = np.floor(x + 0.5)
    r = np.floor(y + 0.5)
    inside = (c >= 0) & (c < w) & (r >= 0) & (r < h)
    k = chebyshev[np.clip(r, 0, h - 1).astype(np.int64), np.clip(c, 0, w - 1).astype(np.int64)]
    off = np.maximum(np.abs(x - c), np.abs(y - r))
    return np.where(inside, k - 0.5 - off, -1.0)


def segments_valid(obs: BlockedFeatures, x0, y0, x1, y1) -> np.ndarray:
    """For each segment ``(x0, y0) -> (x1, y1)``: True if it touches no blocked square.

    A segment covered by the free L∞ balls around its two ends (``obs.chebyshev``)
    is accepted without sampling.  Vectorised over segments; long segments
    are processed in chunks so memory stays bounded.
    """
    x0 = np.atleast_1d(np.asarray(x0, dtype=np.float64))
    y0 = np.atleast_1d(np.asarray(y0, dtype=np.float64))
    x1 = np.atleast_1d(np.asarray(x1, dtype=np.float64))
    y1 = np.atleast_1d(np.asarray(y1, dtype=np.float64))
    k = x0.size
    out = np.zeros(k, dtype=bool)
    if k == 0:
        return out
    todo = np.arange(k)
    if obs.chebyshev is not None:
        span = np.maximum(np.abs(x1 - x0), np.abs(y1 - y0))
        ra, rb = _free_radius(obs.chebyshev, x0, y0), _free_radius(obs.chebyshev, x1, y1)
        easy = (ra > 0) & (rb > 0) & (ra + rb > span + 1e-6)
        out[easy] = True
        todo = np.flatnonzero(~easy)
    if todo.size == 0:
        return out
    ncross = (np.abs(np.floor(x1[todo] + 0.5) - np.floor(x0[todo] + 0.5))
              + np.abs(np.floor(y1[todo] + 0.5) - np.floor(y0[todo] + 0.5))).astype(np.int64)
    order = np.argsort(ncross, kind="stable")
    ncross = ncross[order]
    todo = todo[order]
    start = 0
    m = todo.size
    while start < m:
        # the chunk's padded width is set by its longest segment (sorted, so the last)
        stop = start + 1
        step = 1
        while stop < m and (stop + step - start) * (int(ncross[min(stop + step, m) - 1])
                                                   + 2) <= _CHUNK_SAMPLES:
            stop = min(stop + step, m)
            step *= 2
        lmax = int(ncross[stop - 1])
        idx = todo[start:stop]
        out[idx] = _valid_chunk(obs, x0[idx], y0[idx], x1[idx], y1[idx], lmax)
        start = stop
    return out


def _valid_chunk(obs, x0, y0, x1, y1, lmax):
    """Sample the end points and every crossing of a cell boundary.

    Between two crossings the segment runs inside one cell, whose interior is
    covered by the edge feature of the crossing where it entered (an edge is
    blocked when either of its cells is); a crossing through a corner lands on
    the vertex feature.  So no midpoints are needed, and at a crossing of a
    vertical line the column feature is known exactly: only the other axis is
    computed.
    """
    f = obs.features
    fh, fw = f.shape
    flat = f.ravel()
    blocked = flat[_feature_index(y0 + 1.0, fh) * fw + _feature_index(x0 + 1.0, fw)]
    blocked |= flat[_feature_index(y1 + 1.0, fh) * fw + _feature_index(x1 + 1.0, fw)]
    if lmax > 0:
        jh = np.arange(lmax, dtype=np.float64) + 0.5
        j2 = 2 * np.arange(lmax, dtype=np.int64)
        dx, dy = x1 - x0, y1 - y0
        for d, p0, p1, q0, dq, along_x in ((dx, x0, x1, y0, dy, True),
                                           (dy, y0, y1, x0, dx, False)):
            c0, c1 = np.floor(p0 + 0.5), np.floor(p1 + 0.5)
            n = np.abs(c1 - c0)
            if not n.any():
                continue
            lo = np.minimum(c0, c1)
            # the k-th crossing is of the line lo + k + ½; there the other coordinate is
            # q = q0 + (line - p0) · dq/d, shifted by 1.5 into padded feature units
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                slope = np.where(n > 0, dq / d, 0.0)
            v = (lo - p0)[:, None] + jh
            v *= slope[:, None]
            v += (q0 + 1.5)[:, None]
            # feature index of v: 2k on (within EPS of) the boundary k, else 2⌊v⌋ + 1
            other = np.floor(v + EPS)
            other += np.floor(v - EPS)
            nq = fh if along_x else fw
            other = np.clip(other + 1.0, 0, nq - 1).astype(np.int64)
            line_idx = np.clip((2 * lo + 4).astype(np.int64)[:, None] + j2, 0,
                               (fw if along_x else fh) - 1)
            idx = other * fw + line_idx if along_x else line_idx * fw + other
            hit = flat[idx]
            hit &= j2 < 2 * n[:, None]
            blocked |= hit.any(axis=1)
    return ~blocked


class RowTables:
    """The nearest blocked cell left and right of every cell, row by row.

    ``left[R, C]`` / ``right[R, C]`` hold the padded column of the nearest
    blocked cell at or left / right of padded cell ``(R, C)``; the map is padded
    with one blocked cell on every side, so both always exist.  Built with two
    accumulations over the map; ``RowTables(free.T)`` gives the columns.

    Parameters
    ----------
    free : (H, W) array_like of bool
        ``True`` on free cells.
    """

    def __init__(self, free: np.ndarray):
        free = np.asarray(free, dtype=bool)
        self.shape = free.shape
        bp = np.pad(~free, 1, constant_values=True)
        col = np.arange(bp.shape[1], dtype=np.int32)
        # C order (RowTables(free.T) starts from a transposed view): every query ravels them
        self.left = np.ascontiguousarray(
            np.maximum.accumulate(np.where(bp, col, -1), axis=1), dtype=np.int32)
        right = np.where(bp, col, bp.shape[1])[:, ::-1]
        self.right = np.ascontiguousarray(np.minimum.accumulate(right, axis=1)[:, ::-1],
                                          dtype=np.int32)

    def _gap(self, flat: np.ndarray, px: np.ndarray) -> np.ndarray:
        """Distance along the row from padded ``px`` to the blocked squares of the row
        of padded cell ``flat`` (``px`` within that cell's column)."""
        return np.maximum(np.minimum(px - self.left.ravel()[flat] - 0.5,
                                     self.right.ravel()[flat] - 0.5 - px), 0.0)

    def foot(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Distance from each on-map point ``(x, y)`` to the blocked squares of its row.

        An upper bound on the clearance, equal to it where the nearest blocked
        point is the foot of a horizontal perpendicular on a square's side.  A
        point on the line between two rows is in both.

        Parameters
        ----------
        x, y : ndarray of float
            Grid-frame coordinates on the map.

        Returns
        -------
        ndarray of float64
        """
        h, w = self.shape
        px = np.clip(x, -0.5, w - 0.5) + 1.0
        py = np.clip(y, -0.5, h - 0.5) + 1.0
        c = np.floor(px + 0.5).astype(np.int64)
        a = self._gap(np.floor(py + 0.5).astype(np.int64) * (w + 2) + c, px)
        b = self._gap(np.ceil(py - 0.5).astype(np.int64) * (w + 2) + c, px)
        return np.minimum(a, b)

    def distances(self, x, y, cap=None) -> np.ndarray:
        """Exact clearance of the points ``(x, y)`` by scanning rows outwards.

        The distance to a square splits into the distance to its column
        interval and to its row interval, so ``D(p)² = min over rows r of
        gx_r(p)² + gy_r(p)²``, ``gx_r`` the distance along row ``r`` to its blocked
        squares (:meth:`foot`'s tables).  Rows are taken outwards from the
        point's own and the scan stops once ``gy_r`` exceeds the best found (or
        ``cap``): ``O(min(D(p), cap))`` rows per point.

        Parameters
        ----------
        x, y : array_like of float
            Grid-frame coordinates (0 is returned off the map).
        cap : array_like of float, optional
            Per point; where the clearance exceeds it, ``cap`` is returned.

        Returns
        -------
        ndarray of float64, flat
            ``min(D, cap)``.
        """
        h, w = self.shape
        x = np.asarray(x, dtype=np.float64).ravel()
        y = np.asarray(y, dtype=np.float64).ravel()
        out = np.zeros(x.size)
        inside = np.flatnonzero((x > -0.5) & (x < w - 0.5) & (y > -0.5) & (y < h - 0.5))
        if inside.size == 0:
            return out
        px, py = x[inside] + 1.0, y[inside] + 1.0          # padded coordinates
        r0 = np.floor(py + 0.5).astype(np.int64)
        c0 = np.floor(px + 0.5).astype(np.int64)
        stop = np.full(inside.size, np.inf)
        if cap is not None:
            stop = np.broadcast_to(np.asarray(cap, dtype=np.float64), x.shape)[inside] ** 2
        best = np.full(inside.size, np.inf)
        act = np.arange(inside.size)
        k = 0
        while act.size:
            for r in ((r0[act] + k,) if k == 0 else (r0[act] + k, r0[act] - k)):
                gx = self._gap(np.clip(r, 0, h + 1) * (w + 2) + c0[act], px[act])
                gy = np.maximum(np.abs(py[act] - r) - 0.5, 0.0)
                d2 = np.where((r >= 0) & (r <= h + 1), gx * gx + gy * gy, np.inf)
                best[act] = np.minimum(best[act], d2)
            k += 1
            # rows k away from the point's row are at least k - 1 away from it
            act = act[np.minimum(best[act], stop[act]) > (k - 1.0) ** 2]
        out[inside] = np.sqrt(best)
        if cap is not None:
            out[inside] = np.minimum(out[inside], np.sqrt(stop))
        return out


def square_distances(free: np.ndarray, rows: np.ndarray, cols: np.ndarray,
                     chebyshev: np.ndarray | None = None, cap: int = CLEARANCE_CAP) -> np.ndarray:
    """Exact distance from each cell centre to the nearest blocked square (or the outside).

    A blocked cell's square is ``[c ± ½] x [r ± ½]``; the outside of the map
    counts as blocked.  Rows are scanned outwards from each cell
    (:meth:`RowTables.distances`): ``O(distance)`` work per cell, no loop over
    blocked cells and no transform of the whole map
    (:func:`fluidplan.core.clearance.distance_field` gives every cell at once).
    ``chebyshev`` and ``cap`` are accepted for compatibility and not needed.
    """
    return RowTables(free).distances(np.asarray(cols, dtype=np.float64),
                                     np.asarray(rows, dtype=np.float64))


def _coarse_bounds(free: np.ndarray, rows: np.ndarray, cols: np.ndarray,
                   block: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds on the clearance of cell centres, from blocks of cells.

    A block of ``block x block`` cells is blocked when any of its cells is (or it
    reaches off the map).  The centre distance ``d`` from a cell's block to the
    nearest blocked block, less or plus the half diagonals of both
    (``(block - 1)/√2`` and ``block/√2``), bounds the distance to the nearest
    blocked square from below and from above.  Far from walls, where the
    Chebyshev clearance stops counting, these keep :func:`min_clearances` from
    measuring every cell.
    """
    from scipy import ndimage  # here: keeps scipy.ndimage off the import of the planner

    free = np.asarray(free, dtype=bool)
    h, w = free.shape
    nh, nw = -(-h // block), -(-w // block)
    padded = np.zeros((nh * block, nw * block), dtype=bool)
    padded[:h, :w] = free
    coarse = np.zeros((nh + 2, nw + 2), dtype=bool)       # a blocked ring outside the map
    coarse[1:-1, 1:-1] = padded.reshape(nh, block, nw, block).all(axis=(1, 3))
    d = block * ndimage.distance_transform_edt(coarse)[rows // block + 1, cols // block + 1]
    slack = (2 * block - 1) / np.sqrt(2.0)
    return np.maximum(d - slack, 0.0), d + slack


def min_clearances(free: np.ndarray, rows: np.ndarray, cols: np.ndarray, bounds: np.ndarray,
                   chebyshev: np.ndarray | None = None, cap: int = CLEARANCE_CAP) -> np.ndarray:
    """Smallest :func:`square_distances` over each group ``[bounds[j], bounds[j+1])`` of cells.

    Each group gets an upper bound: the nearest blocked square straight along
    a cell's row or column (:meth:`RowTables.foot`), a bound from 8 x 8 blocks
    of cells, and with ``chebyshev`` (:func:`chebyshev_clearance` of ``free`` at
    ``cap``) ``(k - ½)√2``.  Only the cells whose lower bound (from the blocks,
    and ``k - ½``) does not exceed it are measured, each row scan stopping just
    beyond it; the values are those of :func:`square_distances`.
    """
    rows = np.asarray(rows, dtype=np.int64)
    cols = np.asarray(cols, dtype=np.int64)
    bounds = np.asarray(bounds, dtype=np.int64)
    lengths = np.diff(bounds)
    out = np.full(lengths.size, np.inf)
    if rows.size == 0:
        return out
    group = np.repeat(np.arange(lengths.size), lengths)
    by_row = RowTables(free)
    x, y = cols.astype(np.float64), rows.astype(np.float64)
    lower, upper = _coarse_bounds(free, rows, cols)
    upper = np.minimum(upper, np.minimum(by_row.foot(x, y),
                                         RowTables(np.asarray(free).T).foot(y, x)))
    if chebyshev is not None:
        k = chebyshev[rows, cols]                       # 0 on a blocked cell
        lower = np.maximum(lower, k - 0.5)
        upper = np.minimum(upper, np.where(k < cap, np.maximum(k - 0.5, 0.0) * np.sqrt(2.0),
                                           np.inf))
    bound = np.full(lengths.size, np.inf)
    np.minimum.at(bound, group, upper)
    bound *= 1.0 + 1e-9                      # so that rounding never cuts the minimum off
    cand = np.flatnonzero(lower <= bound[group])
    uniq, inv = np.unique(rows[cand] * free.shape[1] + cols[cand], return_inverse=True)
    limit = np.zeros(uniq.size)
    np.maximum.at(limit, inv, bound[group[cand]])
    d = by_row.distances(uniq % free.shape[1], uniq // free.shape[1], limit)[inv]
    np.minimum.at(out, group[cand], d)
    return out
