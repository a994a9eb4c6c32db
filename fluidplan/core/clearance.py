"""Exact Euclidean clearance of points, segments and polylines on an occupancy grid.

Conventions are those of :mod:`fluidplan.core.collision`: grid frame ``x`` =
column, ``y`` = row, cell ``(r, c)`` is the closed square
``[c - ½, c + ½] x [r - ½, r + ½]``, and everything off the map is blocked.
The *clearance* of a point is its Euclidean distance to the union ``B`` of the
blocked closed squares; of a segment or a polyline, the minimum over all of its
points (not over its vertices only).  Distances are in cells.

Why the half-cell lattice transform is exact
--------------------------------------------
Call the points with both coordinates in ``½ℤ`` the *lattice*.  The nearest
point of one closed square to a point ``p`` is ``p`` clamped to the square,
coordinate by coordinate; the square's sides lie on ``½ℤ``, so when ``p`` is a
lattice point, its clamp is one too (a corner of the square, the foot of a
perpendicular on a side, or ``p`` itself).  The nearest point of ``B`` to a
lattice point is therefore a lattice point of a blocked square, and the
Euclidean distance transform (``scipy.ndimage.distance_transform_edt``) of the
lattice, with every lattice point of a blocked closed square marked blocked
(:func:`~fluidplan.core.collision.blocked_features`, which has a blocked ring
of off-map squares around the map), is exact at every lattice point: at cell
centres, square corners and edge midpoints alike.

Where the exactness of the point and segment queries comes from
---------------------------------------------------------------
A corner of the blocked squares is *convex* when exactly one of the four
cells around it is blocked; a map has few of them.  Any other corner has a
straight piece of ``B`` through it: two blocked cells around it share a side
there, or two diagonal ones put a side on each side of it, on one line.

*Points.*  Let ``n`` be the nearest point of ``B`` to ``p`` outside ``B``: it
is ``p`` clamped to one square, so a corner of it or the foot of a
perpendicular on one of its sides.  A foot on a vertical side lies in ``p``'s
row and is found from the nearest blocked cell left and right of ``p`` in that
row (tabulated once per map), a foot on a horizontal side likewise in ``p``'s
column (a point on the line between two rows or columns is in both).  A
corner that is not convex is nearest only as the foot of a perpendicular on
the straight piece through it (else a point of the piece is nearer), which the
row or column finds.  So ``D(p) = min(row foot, column foot, nearest convex
corner)``.

*Segments.*  If a segment ``s = [a, b]`` meets ``B``, its clearance is 0;
:func:`~fluidplan.core.collision.segments_valid` decides that (exact to
``EPS``).  Otherwise take a closest pair, ``p`` on ``s`` and ``n`` in ``B``.
At an end point the rule for points applies.  Inside ``s``, ``n`` is a convex
corner, or the foot on a straight piece ``σ`` of ``B`` parallel to ``s``: then
slide ``p`` and ``n`` together at the same distance until ``p`` reaches an end
of ``s`` or ``n`` the end of ``σ`` (taken maximal).  That end is a convex
corner: any other corner has a straight piece through it along ``σ`` (then
``σ`` goes on) or across it (then ``B`` comes nearer to ``s``).  Hence
``D(s) = min(feet(a), feet(b), min over convex corners v of dist(v, s))``,
every term an upper bound.

*Which corners.*  The lattice distances ``L`` give, by the 1-Lipschitz property
of ``D``, a lower bound ``L(q) - |q - m| - ℓ/2`` on a piece of length ``ℓ``
with midpoint ``m``, for any lattice point ``q``, and an upper bound
``L(q) + |q - m|`` on its minimum.  Pieces of at most 2 cells whose lower
bound is below the best upper bound ``U`` of their group (a segment, a
polyline, or the cap asked for) get the formula above, with every convex corner within
``U + ℓ/2`` of its midpoint (read off a raster of the corners, or a k-d tree
query where that reach is long).  The minimiser of a group lies
on a piece whose lower bound is at most the minimum, so it is never dropped,
and its corner is within reach: the result is exact up to floating point
(the lattice is stored in float32; the bounds carry a relative margin of
``1e-6`` for it).

*Cell centres without the transform.*  For a few cells,
:func:`~fluidplan.core.collision.square_distances` scans rows instead
(:class:`~fluidplan.core.collision.RowTables`), exact as well.
"""

from __future__ import annotations

import numpy as np

from .collision import EPS, RowTables, blocked_features, segments_valid

__all__ = ["ClearanceMap", "distance_field", "lattice_field"]

#: Segments are cut into pieces of at most this many cells; the pieces the bounds leave
#: undecided get the exact formula.  Bisecting them further costs more than it saves:
#: 4-cell pieces without bisection took the planner's tightening (nearly all exact segment
#: checks) 30.5 s where bisection down to ½ cell took 48.1 s (12 plans: forest, rooms
#: 1024², maze3 512², maze1 256² at clearance default, 0 and 0.6), with the same paths; with
#: the corner raster of :data:`_WINDOW_REACH`, pieces of 1.5-3 cells took 27-30 s (2:
#: 28.2-28.6 s) against 31.7 s at 4 with the tree.
_PIECE = 2.0
#: Relative margin on the float32 lattice distances used for bounds.
_MARGIN = 1e-6
#: Work arrays of the k-d tree queries hold at most this many neighbours at once.
_CHUNK = 2_000_000
#: Segments are taken in chunks of about this many cells of length (whole groups).
_CHUNK_LENGTH = 1_000_000.0
#: Pieces whose corners lie within this many cells of their midpoint read them off a raster
#: of the convex corners (a window of at most 9 x 9 corner points); the others ask the k-d
#: tree.  The raster is padded by _WINDOW_PAD so that no window leaves it: a window starts
#: at most ``_WINDOW_REACH + ½`` before the map and spans ``2 _WINDOW_REACH + 2`` points.
_WINDOW_REACH = 3.5
_WINDOW_PAD = 10


def _to_segment(ex, ey, dx, dy, length):
    """Distance from the points ``(ex, ey)``, relative to a segment's start, to the segment
    ``(dx, dy)`` of that ``length`` (a point segment where the length is 0)."""
    ll = length ** 2
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(ll > 0, np.clip((ex * dx + ey * dy) / ll, 0.0, 1.0), 0.0)
    return np.hypot(ex - t * dx, ey - t * dy)


def _feature_transform(features: np.ndarray) -> np.ndarray:
    """Index of the nearest blocked lattice point of every lattice point (``int32``)."""
    from scipy import ndimage  # here: kept off the start-up of a point solve

    return ndimage.distance_transform_edt(~features, return_distances=False,
                                          return_indices=True)


def _lattice_sq(ft: np.ndarray, rows: slice, cols: slice) -> np.ndarray:
    """Squared lattice distances (in half cells, ``int64``) over ``ft[:, rows, cols]``."""
    h, w = ft.shape[1:]
    dy = ft[0, rows, cols] - np.arange(h, dtype=np.int64)[rows, None]
    dx = ft[1, rows, cols] - np.arange(w, dtype=np.int64)[None, cols]
    dy *= dy
    dx *= dx
    dy += dx
    return dy


def _centres(ft: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Exact clearance of every cell centre from the lattice feature transform."""
    h, w = shape
    # cell (r, c) is lattice point (2r + 3, 2c + 3) of blocked_features (a one-cell ring)
    d2 = _lattice_sq(ft, slice(3, 2 * h + 2, 2), slice(3, 2 * w + 2, 2))
    out = np.sqrt(d2, dtype=np.float64)
    out *= 0.5
    return out


def distance_field(free: np.ndarray) -> np.ndarray:
    """Exact clearance of every cell centre (cells; 0 on blocked cells).

    Parameters
    ----------
    free : (H, W) array_like of bool
        ``True`` on free cells.

    Returns
    -------
    ndarray of float64, shape (H, W)
        The Euclidean distance from each cell centre to the nearest blocked
        closed square or the outside of the map: one distance transform of the
        half-cell lattice (exact there, see the module notes).
    """
    free = np.asarray(free, dtype=bool)
    return _centres(_feature_transform(blocked_features(free, with_chebyshev=False).features),
                    free.shape)


def lattice_field(free: np.ndarray) -> np.ndarray:
    """Exact clearance of every point of the half-cell lattice of the map (cells).

    Returns
    -------
    ndarray of float64, shape (2H + 1, 2W + 1)
        Element ``(i, j)`` is the point ``(x, y) = (j/2 - 1/2, i/2 - 1/2)``: the cell
        centres at odd ``(i, j)`` (``distance_field`` is ``[1::2, 1::2]``), the square
        corners at even ``(i, j)``, the edge midpoints between.  One distance transform
        (exact at lattice points, see the module notes).
    """
    free = np.asarray(free, dtype=bool)
    h, w = free.shape
    ft = _feature_transform(blocked_features(free, with_chebyshev=False).features)
    # point (i, j) here is lattice point (i + 2, j + 2) of blocked_features (a one-cell ring)
    d2 = _lattice_sq(ft, slice(2, 2 * h + 3), slice(2, 2 * w + 3))
    out = np.sqrt(d2, dtype=np.float64)
    out *= 0.5
    return out


def _as_float(*arrays):
    return [np.atleast_1d(np.asarray(a, dtype=np.float64)).ravel() for a in arrays]


class ClearanceMap:
    """Exact clearance queries on one map, built once, batched and vectorised.

    Parameters
    ----------
    free : (H, W) array_like of bool
        ``True`` on free cells.

    Attributes
    ----------
    field : ndarray of float64, shape (H, W)
        :func:`distance_field` of ``free``: the exact clearance of every cell centre.
    obstacles : BlockedFeatures
        The blocked lattice of :mod:`~fluidplan.core.collision`, for
        :func:`~fluidplan.core.collision.segments_valid` (the strict test, which
        refuses a segment that touches a blocked square).

    Notes
    -----
    Memory, per cell of the map: 16 bytes of float32 lattice distances, 8 of
    ``field``, 16 of row and column tables, 4 of blocked features, 1 of the
    raster of convex corners, and a k-d tree of them; the build adds 32 bytes
    of feature transform.
    Queries work in chunks of bounded size.
    """

    def __init__(self, free: np.ndarray):
        free = np.asarray(free, dtype=bool)
        if free.ndim != 2:
            raise ValueError(f"free must be a 2-D array, got shape {free.shape}")
        self.shape = free.shape
        self.obstacles = blocked_features(free, with_chebyshev=False)
        ft = _feature_transform(self.obstacles.features)
        self.field = _centres(ft, self.shape)
        lat = np.empty(ft.shape[1:], dtype=np.float32)
        for lo in range(0, lat.shape[0], 256):                # int64 work, a band at a time
            band = slice(lo, lo + 256)
            lat[band] = _lattice_sq(ft, band, slice(None))
        del ft
        np.sqrt(lat, out=lat)
        lat *= np.float32(0.5)
        self._lattice = lat
        self._rows = RowTables(free)      # feet of perpendiculars in a point's row ...
        self._cols = RowTables(free.T)    # ... and in its column
        # convex corners: one blocked cell of the four around; the corner between padded
        # cells (i, j) and (i + 1, j + 1) is at (x, y) = (j - ½, i - ½)
        bp = np.pad(~free, 1, constant_values=True).astype(np.int8)
        ci, cj = np.nonzero(bp[:-1, :-1] + bp[:-1, 1:] + bp[1:, :-1] + bp[1:, 1:] == 1)
        from scipy.spatial import cKDTree

        self._corners = (cKDTree(np.column_stack([cj - 0.5, ci - 0.5]).astype(np.float64))
                         if ci.size else None)
        # the same corners as a raster, padded by _WINDOW_PAD all round (see _window_min)
        pad = _WINDOW_PAD
        self._corner_grid = np.zeros((self.shape[0] + 1 + 2 * pad, self.shape[1] + 1 + 2 * pad),
                                     dtype=bool)
        self._corner_grid[ci + pad, cj + pad] = True
        # the direction from each convex corner away from its one blocked cell
        up = bp[ci, cj] + bp[ci, cj + 1]                  # the blocked cell is in the upper row
        left = bp[ci, cj] + bp[ci + 1, cj]                # ... in the left column
        self._outward = np.column_stack([np.where(left > 0, 1.0, -1.0),
                                         np.where(up > 0, 1.0, -1.0)]) * np.sqrt(0.5)

    def lattice(self, ring: int = 0) -> np.ndarray:
        """The clearance of the half-cell lattice points (float32: to about ``1e-6``
        relative), as :func:`lattice_field` lays them out, with ``ring`` (0 or 1) more
        points all round (off the map: 0)."""
        h, w = self.shape
        return self._lattice[2 - ring:2 * h + 3 + ring, 2 - ring:2 * w + 3 + ring]

    def convex_corners(self, x, y, radius: float, k: int = 4):
        """The up to ``k`` convex corners within ``radius`` of each point ``(x, y)``.

        Returns ``(cx, cy, ox, oy)``, each ``(n, k)``: a corner's position and the
        unit direction from it away from its one blocked cell (the outward
        diagonal); NaN where there are fewer than ``k``.
        """
        x, y = _as_float(x, y)
        shape = (x.size, k)
        if self._corners is None or x.size == 0:
            nan = np.full(shape, np.nan)
            return nan, nan.copy(), nan.copy(), nan.copy()
        dist, idx = self._corners.query(np.column_stack([x, y]), k=k, distance_upper_bound=radius)
        dist = np.asarray(dist).reshape(shape)
        idx = np.asarray(idx).reshape(shape)
        found = np.isfinite(dist)
        idx = np.where(found, idx, 0)
        pts = self._corners.data[idx]
        out = self._outward[idx]
        cx = np.where(found, pts[..., 0], np.nan)
        cy = np.where(found, pts[..., 1], np.nan)
        return cx, cy, np.where(found, out[..., 0], np.nan), np.where(found, out[..., 1], np.nan)

    # -- bounds from the lattice ------------------------------------------------------
    def _bounds(self, mx: np.ndarray, my: np.ndarray, half: np.ndarray):
        """Lower and upper bound of the clearance over a piece (midpoint, half length).

        A lattice point ``q`` gives ``L(q) - |q - m| - half <= D <= L(q) + |q - m|``
        on the piece (1-Lipschitz).  Long pieces use the lattice point nearest to
        the midpoint ``m``; pieces of at most a cell, where that rounding is most
        of the slack, keep the best of the four lattice points around ``m``.
        """
        lh, lw = self._lattice.shape
        lat = self._lattice.ravel()
        u = np.clip(np.rint(2.0 * my + 3.0), 0, lh - 1)
        v = np.clip(np.rint(2.0 * mx + 3.0), 0, lw - 1)
        lo, hi = self._lattice_bound(lat, u, v, mx, my)
        short = np.flatnonzero(half <= 0.5)
        if short.size:
            sx, sy = mx[short], my[short]
            uf = np.clip(np.floor(2.0 * sy + 3.0), 0, lh - 2)
            vf = np.clip(np.floor(2.0 * sx + 3.0), 0, lw - 2)
            for du, dv in ((0, 0), (0, 1), (1, 0), (1, 1)):
                a, b = self._lattice_bound(lat, uf + du, vf + dv, sx, sy)
                lo[short] = np.maximum(lo[short], a)
                hi[short] = np.minimum(hi[short], b)
        return lo - half, hi

    def _lattice_bound(self, lat, u, v, mx, my):
        """``L(q) -/+ |q - m|`` for the lattice point ``q = (u, v)`` (float32 rounding included)."""
        lq = lat[u.astype(np.int64) * self._lattice.shape[1] + v.astype(np.int64)]
        lq = lq.astype(np.float64)
        delta = np.hypot(0.5 * v - 1.5 - mx, 0.5 * u - 1.5 - my)
        delta += _MARGIN * lq + EPS
        return lq - delta, lq + delta

    # -- queries ------------------------------------------------------------------------
    def _feet(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Distance to the nearest blocked square of the point's row or column (an upper
        bound on the clearance; exact where the nearest point is a foot on a side)."""
        return np.minimum(self._rows.foot(x, y), self._cols.foot(y, x))

    def points(self, x, y) -> np.ndarray:
        """Exact clearance of the points ``(x, y)`` (0 on blocked squares and off the map).

        Parameters
        ----------
        x, y : array_like of float
            Grid-frame coordinates, broadcast together.

        Returns
        -------
        ndarray of float64
            One distance per point, in the broadcast shape.
        """
        x, y = np.broadcast_arrays(np.asarray(x, dtype=np.float64),
                                   np.asarray(y, dtype=np.float64))
        px, py = _as_float(x, y)
        # a point is a segment of length 0
        got = self._group_min(px, py, px, py, np.arange(px.size), np.full(px.size, np.inf),
                              decide=False)
        return got.reshape(x.shape)

    def segment_clearance(self, x0, y0, x1, y1, cap=np.inf) -> np.ndarray:
        """Exact minimum clearance of every segment ``(x0, y0) -> (x1, y1)``.

        Parameters
        ----------
        x0, y0, x1, y1 : array_like of float
            End points, one segment per element (broadcast together with ``cap``;
            the result is flat).
        cap : float or array_like, optional
            ``>= 0``; values above ``cap`` are reported as ``cap`` (less work).

        Returns
        -------
        ndarray of float64
            ``min(clearance, cap)``; 0 where the segment touches a blocked
            square or leaves the map; NaN for a non-finite end point.
        """
        x0, y0, x1, y1, cap = _as_float(*np.broadcast_arrays(x0, y0, x1, y1, cap))
        n = x0.size
        if (cap < 0).any() or np.isnan(cap).any():
            raise ValueError("cap must be >= 0")
        return self._group_min(x0, y0, x1, y1, np.arange(n), cap, decide=False)

    def segments_clear(self, x0, y0, x1, y1, need) -> np.ndarray:
        """True where the whole segment keeps a clearance of at least ``need``.

        Parameters
        ----------
        x0, y0, x1, y1 : array_like of float
            End points, one segment per element (broadcast together with
            ``need``; the result is flat).
        need : float or array_like of float
            Required clearance (cells, ``>= 0``), per segment or for all.

        Returns
        -------
        ndarray of bool
            ``segment_clearance >= need - EPS``.  At ``need = 0`` every segment
            passes, touching or crossing walls included:
            :func:`~fluidplan.core.collision.segments_valid` is the strict test
            that refuses touching.
        """
        x0, y0, x1, y1, need = _as_float(*np.broadcast_arrays(x0, y0, x1, y1, need))
        n = x0.size
        if (need < 0).any() or np.isnan(need).any():
            raise ValueError("need must be >= 0")
        got = self._group_min(x0, y0, x1, y1, np.arange(n), need, decide=True)
        return got >= need - EPS

    def polyline_clearance(self, x, y, bounds) -> np.ndarray:
        """Exact minimum clearance of every polyline of a concatenation.

        Parameters
        ----------
        x, y : array_like of float
            The vertices of all polylines, one after the other.
        bounds : array_like of int
            Polyline ``j`` is the vertices ``bounds[j]:bounds[j + 1]``, as in
            :func:`~fluidplan.core.collision.min_clearances`.

        Returns
        -------
        ndarray of float64
            One value per polyline: the minimum over every point of its segments
            (of its single point for one vertex; ``inf`` for none).
        """
        x, y = _as_float(x, y)
        bounds = np.asarray(bounds, dtype=np.int64)
        npoly = bounds.size - 1
        if npoly < 1:
            return np.zeros(0)
        counts = np.diff(bounds)
        if (counts < 0).any() or bounds[0] < 0 or bounds[-1] > x.size:
            raise ValueError("bounds must be non-decreasing indices into x and y")
        owner = np.repeat(np.arange(npoly), counts)
        # segments between consecutive vertices of one polyline, and one point segment
        # for every single-vertex polyline
        i = np.arange(bounds[0], bounds[-1] - 1)
        i = i[owner[i - bounds[0]] == owner[i + 1 - bounds[0]]]
        solo = bounds[:-1][counts == 1]
        a = np.concatenate([i, solo])
        b = np.concatenate([i + 1, solo])
        group = owner[a - bounds[0]]
        order = np.argsort(group, kind="stable")
        a, b, group = a[order], b[order], group[order]
        out = np.full(npoly, np.inf)
        if a.size:
            got = self._group_min(x[a], y[a], x[b], y[b], group,
                                  np.full(npoly, np.inf), decide=False)
            has = np.zeros(npoly, dtype=bool)
            has[group] = True
            out[has] = got[has]
        return out

    # -- the engine -----------------------------------------------------------------
    def _group_min(self, x0, y0, x1, y1, group, cap, decide):
        """``min(clearance, cap)`` per group of segments, ``group`` sorted (or, with
        ``decide``, any value below ``cap - EPS`` where it is known to be below);
        NaN for a group with a non-finite coordinate.

        Groups are taken in chunks of about ``_CHUNK_LENGTH`` cells of segments, so
        that the pieces of one chunk stay bounded (a single longer group is one chunk).
        """
        finite = np.isfinite(x0) & np.isfinite(y0) & np.isfinite(x1) & np.isfinite(y1)
        bad = ~finite
        if bad.any():
            x0, y0, x1, y1 = (np.where(finite, a, -1.0) for a in (x0, y0, x1, y1))
        out = cap.copy()                       # a group without segments keeps its cap
        length = np.hypot(x1 - x0, y1 - y0) + _PIECE
        # chunk boundaries: the first segment of a group, once the length since the
        # last boundary exceeds the budget
        starts = np.flatnonzero(np.r_[True, group[1:] != group[:-1]])
        cum = np.r_[0.0, np.cumsum(length)]
        cuts = [0]
        while cuts[-1] < x0.size:
            nxt = int(np.searchsorted(cum, cum[cuts[-1]] + _CHUNK_LENGTH, side="right")) - 1
            j = int(np.searchsorted(starts, max(nxt, cuts[-1] + 1), side="left"))
            cuts.append(int(starts[j]) if j < starts.size else x0.size)
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            g = group[a:b]
            glo, ghi = int(g[0]), int(g[-1]) + 1
            out[glo:ghi] = self._chunk_min(x0[a:b], y0[a:b], x1[a:b], y1[a:b], g - glo,
                                           cap[glo:ghi], decide)
        out[group[bad]] = np.nan
        return out

    def _chunk_min(self, x0, y0, x1, y1, group, cap, decide):
        """:meth:`_group_min` of one chunk."""
        dx, dy = x1 - x0, y1 - y0
        length = np.hypot(dx, dy)
        best = cap.copy()                      # a true upper bound per group, always
        h, w = self.shape
        outside = ~((np.minimum(x0, x1) > -0.5) & (np.maximum(x0, x1) < w - 0.5)
                    & (np.minimum(y0, y1) > -0.5) & (np.maximum(y0, y1) < h - 0.5))
        np.minimum.at(best, group[outside], 0.0)
        # pieces of at most _PIECE cells, in segment order, of the groups not yet decided
        m = np.maximum(np.ceil(length / _PIECE), 1).astype(np.int64)
        qs = np.repeat(np.arange(x0.size), m)
        k = np.arange(qs.size) - np.repeat(np.cumsum(m) - m, m)
        qt0 = k / m[qs]
        qt1 = (k + 1) / m[qs]
        live = ~self._settled(best, cap, decide)[group[qs]]
        qs, qt0, qt1 = qs[live], qt0[live], qt1[live]
        if not qs.size:
            return best
        # their bounds: the upper ones lower their group's best, and a piece whose lower
        # bound reaches that best cannot hold the minimum
        tm = 0.5 * (qt0 + qt1)
        half = 0.5 * (qt1 - qt0) * length[qs]
        qlb, ub = self._bounds(x0[qs] + tm * dx[qs], y0[qs] + tm * dy[qs], half)
        np.minimum.at(best, group[qs], ub)
        keep = (qlb < best[group[qs]]) & ~self._settled(best, cap, decide)[group[qs]]
        qs, qt0, qt1, qlb = qs[keep], qt0[keep], qt1[keep], qlb[keep]
        if not qs.size:
            return best
        exact = np.full(x0.size, np.inf)
        radius = best[group[qs]]
        # 1. the feet of perpendiculars from the end points (the corners come next)
        s = qs[np.r_[True, qs[1:] != qs[:-1]]]          # qs is in segment order
        exact[s] = np.minimum(self._feet(x0[s], y0[s]), self._feet(x1[s], y1[s]))
        # 2. convex corners within the radius of the undecided pieces
        self._corner_min(x0, y0, dx, dy, length, qs, qt0, qt1, radius, exact)
        # 3. pieces that may touch a blocked square: the strict test decides, on the piece
        # (at most _PIECE long, so a crossing or two) rather than the whole segment;
        # every other piece keeps a clearance above its bound, so none of them touches.
        # Every term so far is a distance to a point of the blocked set, an upper bound:
        # a group it already puts at 0, or (deciding) below its cap, needs no strict test
        np.minimum.at(best, group, exact)
        maybe = np.flatnonzero(qlb <= EPS)
        if maybe.size:
            g = group[qs[maybe]]
            done = best[g] <= 0.0
            if decide:
                done |= best[g] < cap[g] - EPS
            maybe = maybe[~done]
        if maybe.size:
            ms, mt0, mt1 = qs[maybe], qt0[maybe], qt1[maybe]
            touch = ~segments_valid(self.obstacles, x0[ms] + mt0 * dx[ms], y0[ms] + mt0 * dy[ms],
                                    x0[ms] + mt1 * dx[ms], y0[ms] + mt1 * dy[ms])
            best[group[ms[touch]]] = 0.0
        return best

    @staticmethod
    def _settled(best, cap, decide):
        """Which groups are decided: at 0, or (``decide``) known to be below their cap."""
        settled = best <= 0.0
        if decide:
            settled |= best < cap - EPS
        return settled

    def _corner_min(self, x0, y0, dx, dy, length, qs, qt0, qt1, radius, exact):
        """Lower ``exact[s]`` to the distance from segment ``s`` to every convex corner
        that can lie within ``radius`` of its piece ``[qt0, qt1]``.

        A corner within ``radius`` of the piece is within ``radius + η`` of its
        midpoint (``η`` its half length): a k-d tree of the convex corners gives
        them, nearest first, ``k`` at a time until one falls beyond that bound.
        """
        if self._corners is None:
            return
        tm = 0.5 * (qt0 + qt1)
        centre = np.column_stack([x0[qs] + tm * dx[qs], y0[qs] + tm * dy[qs]])
        bound = radius + 0.5 * (qt1 - qt0) * length[qs] + EPS
        near = bound <= _WINDOW_REACH
        if near.any():
            self._window_min(x0, y0, dx, dy, length, qs[near], centre[near], bound[near], exact)
            far = ~near
            qs, centre, bound = qs[far], centre[far], bound[far]
        corners = self._corners.data
        todo = np.argsort(bound, kind="stable")      # similar bounds share a query
        k = 4
        while todo.size:
            more = []
            step = max(_CHUNK // (8 * k), 1)
            for lo in range(0, todo.size, step):
                sel = todo[lo:lo + step]
                d, idx = self._corners.query(centre[sel], k=k,
                                             distance_upper_bound=float(bound[sel].max()))
                d = d.reshape(sel.size, k)
                idx = idx.reshape(sel.size, k)
                near = d <= bound[sel, None]
                more.append(sel[near[:, -1]])
                piece, col = np.nonzero(near)
                v = corners[idx[piece, col]]
                s = qs[sel[piece]]
                np.minimum.at(exact, s, _to_segment(v[:, 0] - x0[s], v[:, 1] - y0[s], dx[s],
                                                    dy[s], length[s]))
            # pieces whose k nearest corners were all within the bound may have more
            todo = np.concatenate(more)
            k *= 4

    def _window_min(self, x0, y0, dx, dy, length, qs, centre, bound, exact):
        """:meth:`_corner_min` for pieces whose ``bound`` is at most :data:`_WINDOW_REACH`:
        every convex corner in the square of half side ``bound`` round the piece's midpoint
        (a superset of those within ``bound``; each corner is a point of the blocked set, so
        its distance to the segment is an upper bound on the clearance, and the minimiser
        is among them)."""
        if not qs.size:
            return
        pad = _WINDOW_PAD
        g = self._corner_grid
        gw = g.shape[1]
        flat = g.ravel()
        # the corner at (x, y) = (j - ½, i - ½) is raster point (i + pad, j + pad); the first
        # column that may be within the bound, and so on (pieces lie on the map: the others
        # were decided before)
        j0 = np.floor(centre[:, 0] - bound + 0.5).astype(np.int64)
        i0 = np.floor(centre[:, 1] - bound + 0.5).astype(np.int64)
        span = int(np.floor(2.0 * float(bound.max()))) + 2
        base = (i0 + pad) * gw + (j0 + pad)
        sx, sy, sdx, sdy, sl = x0[qs], y0[qs], dx[qs], dy[qs], length[qs]
        best = np.full(qs.size, np.inf)
        for di in range(span):
            for dj in range(span):
                sel = np.flatnonzero(flat[base + (di * gw + dj)])
                if not sel.size:
                    continue
                d = _to_segment((j0[sel] + (dj - 0.5)) - sx[sel], (i0[sel] + (di - 0.5)) - sy[sel],
                                sdx[sel], sdy[sel], sl[sel])
                best[sel] = np.minimum(best[sel], d)
        np.minimum.at(exact, qs, best)
