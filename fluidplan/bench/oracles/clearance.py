"""Exact clearance of points, segments and polylines on an occupancy grid.

Geometry (the conventions of every oracle in this package)
------------------------------------------------------------
A map is a bool array ``free[row, col]``.  Grid frame: ``x`` = column,
``y`` = row, cell centres at integers; cell ``(r, c)`` is the *closed* square
``[c - 1/2, c + 1/2] x [r - 1/2, r + 1/2]``.  Everything outside the map is
blocked.  The clearance of a point ``p`` is its Euclidean distance to the
union ``B`` of the blocked closed squares (the outside included): 0 on or in
a blocked square.  The clearance of a polyline is the minimum over *all* its
points, not only its vertices.  Lengths are in cells.

Method
------
*Exact evaluation of one segment* ``[a, b]`` against ``B`` with a bound
``R`` (the value returned is ``min(R, clearance)``), by rows.  Only rows
``r`` whose band ``[r - 1/2, r + 1/2]`` comes within ``R`` of the segment in
``y`` can hold a square nearer than ``R``.  Within one row, the squares are
translates of one another along ``x``, and ``t -> dist(seg, square + t e_x)``
is convex (the distance from ``t e_x`` to the convex set ``seg - square``), so
the nearest blocked square of the row is the nearest blocked column at or
left of the minimiser ``t*``, or the nearest at or right of it.  ``t*`` is the
``x`` of the segment's point whose ``y`` is nearest ``r``.  Two look-ups per
row (prefix maxima / suffix minima of blocked column indices) and two exact
segment-square distances.  Steep segments are done in the transposed frame,
so the work is ``min(|dx|, |dy|) + 2R + 1`` rows.

*Segment-square distance*: 0 when the closed segment meets the closed square
(Liang-Barsky clipping); otherwise the distance between two disjoint convex
polygons, attained at a vertex of one of them: the minimum of the two
endpoint-to-square distances and the four corner-to-segment distances.

*Bounds that prune*: on the half-integer lattice ``(Z/2)^2`` the distance
transform of the blocked lattice points (``scipy.ndimage.distance_transform_edt``
with sampling 1/2) is the *exact* clearance, because the point of a square
nearest to a lattice point is the lattice point clamped to the square, which
is again on the lattice.  Clearance is 1-Lipschitz, so for any ``p`` and the
four lattice points ``l`` around it ``max(E(l) - |p - l|) <= clr(p) <=
min(E(l) + |p - l|)``, and along a segment of length ``L`` with lower bounds
``La, Lb`` at its ends ``clr >= (La + Lb - L) / 2``.  A polyline's minimum is
then found by evaluating exactly only the segments whose lower bound does not
exceed the best upper bound so far, with that upper bound as ``R``; the
answer is the exact minimum (each evaluated value is ``min(R, true)`` with
``R`` at least the true minimum, and the segment attaining the minimum is
always evaluated).

All arithmetic is float64; values are exact up to rounding (~1e-12 cells).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy import ndimage

__all__ = [
    "ClearanceField",
    "point_clearance",
    "polyline_clearance",
    "polylines_clearance",
    "segment_clearance",
    "segment_square_distance",
    "point_square_distance",
]

_CHUNK = 1 << 21  # (segment, row) pairs evaluated per numpy pass


def point_square_distance(px, py, cx, cy):
    """Distance from points ``(px, py)`` to the closed unit squares centred at ``(cx, cy)``."""
    dx = np.maximum(np.abs(np.asarray(px, float) - cx) - 0.5, 0.0)
    dy = np.maximum(np.abs(np.asarray(py, float) - cy) - 0.5, 0.0)
    return np.hypot(dx, dy)


def _point_segment_distance(kx, ky, px, py, ux, uy, uu):
    """Distance from ``k`` to the segment ``p + t u``, ``t in [0, 1]`` (``uu = |u|^2``)."""
    wx = kx - px
    wy = ky - py
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(uu > 0, (wx * ux + wy * uy) / np.where(uu > 0, uu, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    return np.hypot(wx - t * ux, wy - t * uy)


def _slab(p, d):
    """Parameter interval of ``p + t d`` inside ``[-1/2, 1/2]`` (may be empty)."""
    inside = np.abs(p) <= 0.5
    zero = d == 0
    safe = np.where(zero, 1.0, d)
    ta = (-0.5 - p) / safe
    tb = (0.5 - p) / safe
    lo = np.where(zero, np.where(inside, -np.inf, np.inf), np.minimum(ta, tb))
    hi = np.where(zero, np.where(inside, np.inf, -np.inf), np.maximum(ta, tb))
    return lo, hi


def segment_square_distance(ax, ay, bx, by, cx, cy):
    """Exact distance from closed segments ``[a, b]`` to closed unit squares centred at ``c``.

    Parameters
    ----------
    ax, ay, bx, by : array_like
        Segment endpoints (broadcast together).
    cx, cy : array_like
        Square centres (integers in the grid frame, but any value works).

    Returns
    -------
    numpy.ndarray
        0 where the segment meets the square (touching included); otherwise
        the minimum over the two endpoint-to-square and the four
        corner-to-segment distances (two disjoint convex polygons are
        nearest at a vertex of one of them).
    """
    px = np.asarray(ax, float) - cx
    py = np.asarray(ay, float) - cy
    qx = np.asarray(bx, float) - cx
    qy = np.asarray(by, float) - cy
    ux = qx - px
    uy = qy - py
    lox, hix = _slab(px, ux)
    loy, hiy = _slab(py, uy)
    t0 = np.maximum(np.maximum(lox, loy), 0.0)
    t1 = np.minimum(np.minimum(hix, hiy), 1.0)
    meets = t0 <= t1
    uu = ux * ux + uy * uy
    d = np.minimum(point_square_distance(px, py, 0.0, 0.0),
                   point_square_distance(qx, qy, 0.0, 0.0))
    for kx in (-0.5, 0.5):
        for ky in (-0.5, 0.5):
            d = np.minimum(d, _point_segment_distance(kx, ky, px, py, ux, uy, uu))
    return np.where(meets, 0.0, d)


class ClearanceField:
    """Exact clearance queries on one map (precomputed look-ups, reused by every query).

    Parameters
    ----------
    free : numpy.ndarray
        ``bool[H, W]``, True where a cell is free.

    Attributes
    ----------
    lattice : numpy.ndarray
        ``float[2H + 5, 2W + 5]``, the exact clearance at the half-integer
        lattice points ``(x, y) = ((J - 3) / 2, (I - 3) / 2)``.
    """

    def __init__(self, free: np.ndarray):
        free = np.asarray(free, dtype=bool)
        if free.ndim != 2:
            raise ValueError("free must be a 2-D bool array")
        self.free = free
        self.shape = free.shape
        blocked = np.pad(~free, 1, constant_values=True)  # padded index = cell index + 1
        self._tables = (self._row_tables(blocked), self._row_tables(blocked.T.copy()))
        # Half-integer lattice: padded cell (i, j) has its centre at lattice (2i+1, 2j+1)
        # and its closed square covers the 3 x 3 lattice block around it.
        hp, wp = blocked.shape
        lat = np.zeros((2 * hp + 1, 2 * wp + 1), bool)
        lat[1::2, 1::2] = blocked
        lat = ndimage.binary_dilation(lat, structure=np.ones((3, 3), bool))
        self.lattice = ndimage.distance_transform_edt(~lat, sampling=0.5)
        self._lattice_flat = self.lattice.ravel()

    @staticmethod
    def _row_tables(blocked):
        w = blocked.shape[1]
        idx = np.arange(w, dtype=np.int32)
        left = np.maximum.accumulate(np.where(blocked, idx, -1), axis=1).astype(np.int32)
        right = np.minimum.accumulate(np.where(blocked, idx, w)[:, ::-1], axis=1)[:, ::-1]
        return left, np.ascontiguousarray(right, dtype=np.int32)

    # ----------------------------------------------------------------- bounds
    def inside(self, x, y):
        """True where ``(x, y)`` lies strictly inside the map rectangle."""
        h, w = self.shape
        return (x > -0.5) & (x < w - 0.5) & (y > -0.5) & (y < h - 0.5)

    def bounds(self, x, y):
        """Lower and upper bounds of the clearance at points (exact at lattice points).

        Returns
        -------
        (lower, upper) : tuple of numpy.ndarray
            ``lower <= clearance <= upper``, from the nearest lattice point
            ``l``: ``E(l) -+ |p - l|``, so ``upper - lower <= sqrt(2)/2``; both 0
            outside the map.
        """
        x = np.asarray(x, float)
        y = np.asarray(y, float)
        ins = self.inside(x, y)
        nr, nc = self.lattice.shape
        # nearest lattice point l (spacing 1/2, index 2x + 3): |p - l| <= sqrt(2)/4
        xi = np.minimum(np.maximum(2.0 * x + 3.5, 0.0), nc - 1.0)
        yi = np.minimum(np.maximum(2.0 * y + 3.5, 0.0), nr - 1.0)
        j = xi.astype(np.intp)
        i = yi.astype(np.intp)
        r = 0.5 * np.hypot(xi - 0.5 - j, yi - 0.5 - i)
        e = self._lattice_flat.take(i * nc + j)
        lo = np.where(ins, np.maximum(e - r, 0.0), 0.0)
        hi = np.where(ins, e + r, 0.0)
        return lo, hi

    # ------------------------------------------------------------ exact core
    def _rows(self, ax, ay, bx, by, bound, tables, nrows):
        """``min(bound, clearance)`` of segments, scanning rows (frame of ``tables``)."""
        left, right = tables
        ymin = np.minimum(ay, by)
        ymax = np.maximum(ay, by)
        r0 = np.maximum(np.ceil(ymin - 0.5 - bound), -1).astype(np.int64)
        r1 = np.minimum(np.floor(ymax + 0.5 + bound), nrows).astype(np.int64)
        counts = np.maximum(r1 - r0 + 1, 0)
        out = np.array(bound, dtype=float, copy=True)
        nseg = len(ax)
        if nseg == 0:
            return out
        csum = np.cumsum(counts)
        start = 0
        while start < nseg:
            # segments [start, stop) with at most _CHUNK rows in total (at least one segment)
            base = csum[start - 1] if start else 0
            stop = int(np.searchsorted(csum, base + _CHUNK, side="right"))
            stop = max(stop, start + 1)
            sl = slice(start, stop)
            cnt = counts[sl]
            tot = int(cnt.sum())
            if tot:
                seg = np.repeat(np.arange(start, stop), cnt)
                offs = np.arange(tot) - np.repeat(np.cumsum(cnt) - cnt, cnt)
                r = r0[seg] + offs
                sax, say, sbx, sby = ax[seg], ay[seg], bx[seg], by[seg]
                dy = sby - say
                ys = np.clip(r, ymin[seg], ymax[seg])
                with np.errstate(invalid="ignore", divide="ignore"):
                    s = np.where(dy != 0, (ys - say) / np.where(dy != 0, dy, 1.0), 0.0)
                xs = sax + np.clip(s, 0.0, 1.0) * (sbx - sax)
                ri = r + 1
                cl = left[ri, np.floor(xs).astype(np.int64) + 1] - 1
                cr = right[ri, np.ceil(xs).astype(np.int64) + 1] - 1
                d = np.minimum(segment_square_distance(sax, say, sbx, sby, cl, r),
                               segment_square_distance(sax, say, sbx, sby, cr, r))
                firsts = np.cumsum(cnt) - cnt
                nz = cnt > 0
                red = np.minimum.reduceat(d, firsts[nz])
                idx = np.arange(start, stop)[nz]
                out[idx] = np.minimum(out[idx], red)
            start = stop
        return out

    def segments(self, ax, ay, bx, by, bound=None):
        """Exact clearance of segments, capped at ``bound``.

        Parameters
        ----------
        ax, ay, bx, by : array_like
            Endpoints (1-D, equal length); a degenerate segment is a point.
        bound : float or array_like, optional
            Return ``min(bound, clearance)``.  A small bound is much faster (only
            rows within ``bound`` are read).  Default: no cap (the point
            upper bound of the lattice is used as the window).

        Returns
        -------
        numpy.ndarray
            Clearances in cells.
        """
        ax, ay, bx, by = (np.atleast_1d(np.asarray(v, float)).ravel() for v in (ax, ay, bx, by))
        n = len(ax)
        if bound is None:
            _, ua = self.bounds(ax, ay)
            _, ub = self.bounds(bx, by)
            bound = np.minimum(ua, ub)
        bound = np.broadcast_to(np.asarray(bound, float), (n,)).copy()
        ok = self.inside(ax, ay) & self.inside(bx, by) & (bound > 0)
        out = np.where(ok, bound, 0.0)
        if not ok.any():
            return out
        steep = np.abs(by - ay) > np.abs(bx - ax)
        h, w = self.shape
        for sel, tables, args, nrows in (
            (ok & ~steep, self._tables[0], (ax, ay, bx, by), h),
            (ok & steep, self._tables[1], (ay, ax, by, bx), w),
        ):
            if sel.any():
                sub = [v[sel] for v in args]
                out[sel] = self._rows(*sub, out[sel], tables, nrows)
        return out

    def at_least(self, ax, ay, bx, by, c, tol=1e-9):
        """Whether each segment keeps clearance ``>= c - tol`` (exact; early exit).

        Same row scan as :meth:`segments` with ``bound = c``, but rows are taken
        from the ``a`` end in growing slices and a segment stops at its first
        row holding a square nearer than ``c - tol``.
        """
        ax, ay, bx, by = (np.atleast_1d(np.asarray(v, float)).ravel() for v in (ax, ay, bx, by))
        c = float(c)
        ok = self.inside(ax, ay) & self.inside(bx, by)
        if c <= tol:
            return ok | (c <= 0)
        steep = np.abs(by - ay) > np.abs(bx - ax)
        h, w = self.shape
        out = ok.copy()
        for sel, tables, args, nrows in (
            (ok & ~steep, self._tables[0], (ax, ay, bx, by), h),
            (ok & steep, self._tables[1], (ay, ax, by, bx), w),
        ):
            if not sel.any():
                continue
            sax, say, sbx, sby = (v[sel] for v in args)
            left, right = tables
            ymin = np.minimum(say, sby)
            ymax = np.maximum(say, sby)
            r0 = np.maximum(np.ceil(ymin - 0.5 - c), -1).astype(np.int64)
            r1 = np.minimum(np.floor(ymax + 0.5 + c), nrows).astype(np.int64)
            up = say <= sby
            first = np.where(up, r0, r1)
            step = np.where(up, 1, -1)
            count = np.maximum(r1 - r0 + 1, 0)
            dy = sby - say
            nz = dy != 0
            safe = np.where(nz, dy, 1.0)

            def row_ok(seg, r, sax=sax, say=say, sbx=sbx, sby=sby, ymin=ymin, ymax=ymax,
                       nz=nz, safe=safe, left=left, right=right):
                a_x, a_y, b_x, b_y = sax[seg], say[seg], sbx[seg], sby[seg]
                ys = np.minimum(np.maximum(r, ymin[seg]), ymax[seg])
                t = np.where(nz[seg], (ys - a_y) / safe[seg], 0.0)
                xs = a_x + np.minimum(np.maximum(t, 0.0), 1.0) * (b_x - a_x)
                ri = r + 1
                cl = left[ri, np.floor(xs).astype(np.int64) + 1] - 1
                cr = right[ri, np.ceil(xs).astype(np.int64) + 1] - 1
                d = np.minimum(segment_square_distance(a_x, a_y, b_x, b_y, cl, r),
                               segment_square_distance(a_x, a_y, b_x, b_y, cr, r))
                return d >= c - tol

            out[sel] = progressive_rows(first, step, count, row_ok)
        return out

    def points(self, xy):
        """Exact clearance of points ``xy`` (``(..., 2)``, columns x, y)."""
        xy = np.asarray(xy, float)
        shape = xy.shape[:-1]
        x = xy[..., 0].ravel()
        y = xy[..., 1].ravel()
        return self.segments(x, y, x, y).reshape(shape)

    def polylines(self, polylines: Sequence[np.ndarray], return_segment: bool = False):
        """Exact minimum clearance of each polyline.

        Parameters
        ----------
        polylines : sequence of array_like
            Each ``(n_i, 2)`` (x, y); ``n_i >= 1`` (one vertex: a point).
        return_segment : bool
            Also return, per polyline, the index of a segment (or of the
            vertex, for one-vertex polylines) where the minimum is attained.

        Returns
        -------
        numpy.ndarray or (numpy.ndarray, numpy.ndarray)
        """
        arrs = [np.asarray(p, float).reshape(-1, 2) for p in polylines]
        m = len(arrs)
        if m == 0:
            empty = np.zeros(0)
            return (empty, np.zeros(0, np.intp)) if return_segment else empty
        lens = np.array([len(a) for a in arrs])
        if (lens < 1).any():
            raise ValueError("a polyline needs at least one vertex")
        pts = np.concatenate(arrs)
        x = np.ascontiguousarray(pts[:, 0])
        y = np.ascontiguousarray(pts[:, 1])
        n = len(x)
        starts = np.cumsum(lens) - lens
        pid = np.repeat(np.arange(m), lens)
        # Segment i joins vertex i to vertex i + 1 of the same polyline; a polyline's last
        # vertex starts no segment, except in a one-vertex polyline (a point: i -> i).
        last = starts + lens - 1
        nxt = np.minimum(np.arange(n) + 1, n - 1)
        nxt[last] = last
        real = np.ones(n, bool)
        real[last] = lens == 1
        lo, hi = self.bounds(x, y)
        bx, by = x[nxt], y[nxt]
        length = np.hypot(bx - x, by - y)
        lob = lo[nxt]
        lb = np.maximum(np.maximum((lo + lob - length) / 2, np.maximum(lo, lob) - length), 0.0)
        lb[~real] = np.inf
        best = np.minimum.reduceat(hi, starts)
        where = np.full(m, -1, np.intp)
        # Round 1: per polyline the (first) segment of least lower bound.
        lbmin = np.minimum.reduceat(lb, starts)
        hit = np.flatnonzero(lb == lbmin[pid])
        keep = np.ones(len(hit), bool)
        keep[1:] = pid[hit[1:]] != pid[hit[:-1]]
        first = hit[keep]
        vals = self.segments(x[first], y[first], bx[first], by[first], best)
        improved = vals <= best
        where[improved] = first[improved]
        best = np.minimum(best, vals)
        lb[first] = np.inf
        # Round 2..: every other segment whose lower bound does not exceed the best so
        # far, in increasing order of lower bound, the bound tightening as it goes.
        cand = np.flatnonzero(lb <= best[pid] + 1e-12)
        cand = cand[np.argsort(lb[cand], kind="stable")]
        chunk = 4096
        while len(cand):
            cur, cand = cand[:chunk], cand[chunk:]
            cur = cur[lb[cur] <= best[pid[cur]] + 1e-12]
            if len(cur) == 0:
                continue
            vals = self.segments(x[cur], y[cur], bx[cur], by[cur], best[pid[cur]])
            p = pid[cur]
            o = np.lexsort((vals, p))
            uniq, fi = np.unique(p[o], return_index=True)
            v = vals[o][fi]
            better = v < best[uniq]
            where[uniq[better]] = cur[o][fi][better]
            best[uniq] = np.minimum(best[uniq], v)
            chunk = min(chunk * 2, 1 << 18)
        if return_segment:
            return best, np.where(where >= 0, where - starts, 0)
        return best


def progressive_rows(first, step, count, row_ok, passes=(4, 16, 64, 256)):
    """All-rows-pass test of segments with an early exit, rows visited from one end.

    Parameters
    ----------
    first, step, count : numpy.ndarray
        Per segment its first row, the direction (+-1) and the number of rows.
    row_ok : callable
        ``row_ok(seg, row) -> bool array`` for flattened (segment, row) pairs.

    Returns
    -------
    numpy.ndarray
        True where every row passed.  Rows are taken in growing slices
        (``passes``, then doubling), and a segment stops at its first failed
        slice -- most blocked segments fail within a few rows of their start.
    """
    n = len(first)
    ok = np.ones(n, bool)
    done = np.zeros(n, np.int64)
    alive = np.flatnonzero(count > 0)
    width = passes[0]
    k = 0
    while len(alive):
        take = np.minimum(count[alive] - done[alive], width)
        tot = int(take.sum())
        seg = np.repeat(alive, take)
        off = np.arange(tot) - np.repeat(np.cumsum(take) - take, take) + done[seg]
        rows = first[seg] + step[seg] * off
        good = row_ok(seg, rows)
        bad = np.zeros(n, bool)
        bad[seg[~good]] = True
        ok[bad] = False
        done[alive] += take
        alive = alive[~bad[alive] & (done[alive] < count[alive])]
        k += 1
        width = passes[k] if k < len(passes) else width * 2
    return ok


def _field(free_or_field) -> ClearanceField:
    if isinstance(free_or_field, ClearanceField):
        return free_or_field
    return ClearanceField(free_or_field)


def point_clearance(free_or_field, xy) -> np.ndarray:
    """Exact clearance of points ``xy`` (``(..., 2)`` array, x = col, y = row), in cells."""
    return _field(free_or_field).points(xy)


def segment_clearance(free_or_field, a, b) -> np.ndarray:
    """Exact clearance of segments ``a[i] -> b[i]`` (``(n, 2)`` arrays), in cells."""
    a = np.atleast_2d(np.asarray(a, float))
    b = np.atleast_2d(np.asarray(b, float))
    return _field(free_or_field).segments(a[:, 0], a[:, 1], b[:, 0], b[:, 1])


def polyline_clearance(free_or_field, polyline) -> float:
    """Exact minimum clearance of one polyline (``(n, 2)``, x = col, y = row), in cells."""
    return float(_field(free_or_field).polylines([polyline])[0])


def polylines_clearance(free_or_field, polylines) -> np.ndarray:
    """Exact minimum clearance of each polyline of a sequence, in cells."""
    return _field(free_or_field).polylines(polylines)
