"""A Nav2-style peer planner: the inflation costmap and a NavFn-like navigation function.

Followed from ros-navigation/navigation2 at commit
``a3a97043ee93d92fe8d70ec56d183933169beb1c``:

``nav2_costmap_2d/include/nav2_costmap_2d/inflation_layer.hpp`` (``computeCost``)
    distance 0 -> ``LETHAL_OBSTACLE`` (254); ``distance * resolution <=
    inscribed_radius`` -> ``INSCRIBED_INFLATED_OBSTACLE`` (253); otherwise
    ``(unsigned char)(252 * exp(-cost_scaling_factor * (distance * resolution -
    inscribed_radius)))``.
``nav2_costmap_2d/plugins/inflation_layer.cpp`` (``updateCosts``, ``computeCaches``,
``applyInflation``)
    ``distance`` is the exact Euclidean distance *in cells* between cell
    centres to the nearest lethal cell (a Felzenszwalb-Huttenlocher distance
    transform; here ``scipy.ndimage.distance_transform_edt``, also exact);
    cells farther than ``cell_inflation_radius = ceil(inflation_radius /
    resolution)`` (``Costmap2D::cellDistance``) are left at 0; the cost comes
    from a table at ``COST_LUT_PRECISION = 100`` steps per cell,
    ``lut[(unsigned)(distance * 100 + 0.5)]``.  The layer's code default for
    ``cost_scaling_factor`` is 10.0; ``nav2_bringup/params/nav2_params.yaml``
    sets 3.0 (and ``inflation_radius`` 0.70 there); the issue asks for 3.0
    and 0.55, our defaults.
``nav2_navfn_planner/src/navfn.cpp`` and ``include/nav2_navfn_planner/navfn.hpp``
    ``setCostmap``: a cost ``v < 253`` becomes ``COST_NEUTRAL + COST_FACTOR *
    v`` (50 + 0.8 v, truncated to an integer, at most 253); 253 and 254 become
    ``COST_OBS`` (impassable); ``setupNavFn`` makes the array's outer ring
    ``COST_OBS``.  The potential grows from the goal by ``updateCell``, a
    planar-wave (eikonal) update with that traversal cost per cell.
    ``calcPath``: from the start cell, steps of ``pathStep = 0.5`` cell along
    the bilinearly interpolated, per-cell normalised gradient (``gradCell``:
    ``dx = (p[l] - p) + (p - p[r])`` over the finite neighbours); where any
    of the 8 neighbours is unreached or an oscillation is seen, it moves to
    the lowest 8-neighbour instead; it ends when the nearest cell is the
    goal, appending the goal cell.

Where this module differs, on purpose
    * The potential is the eikonal travel time with speed ``1 / weight``
      computed by ``skfmm.travel_time`` (fast marching, 2nd order) when
      scikit-fmm is importable, instead of NavFn's quadratic-approximation
      update; without scikit-fmm (or ``method="dijkstra"``) it is scipy's
      Dijkstra on the 8-connected cell graph, edge cost = step length x the
      mean weight of its two cells, diagonals only where both side cells
      are passable.  The Dijkstra field is metric-biased (octile), so its
      paths hug 45-degree directions more than NavFn's.
    * Bilinear interpolation uses the four cells around the point (NavFn
      always uses the cell and its +x/+y neighbours, extrapolating for
      negative offsets); grid-following moves never cut a corner past an
      impassable cell.
    * The map's outside counts as lethal (the project's convention), so the
      inflation also rises towards the map border; the ``COST_OBS`` ring is
      that outside ring, not the map's own first and last rows/columns.
    * Nav2 roots the field at the robot and descends from the goal; here one
      field per goal serves many starts (the cost is symmetric), and each
      path starts at its start point (not its cell) and ends at the goal
      cell's centre.

Everything is in grid coordinates (x = column, y = row, cells); parameters in
metres with the map ``resolution`` in metres per cell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from .clearance import ClearanceField

__all__ = [
    "LETHAL_OBSTACLE", "INSCRIBED_INFLATED_OBSTACLE", "COST_NEUTRAL", "COST_FACTOR",
    "COST_OBS", "compute_cost", "inflation_costmap", "navfn_weights",
    "navigation_function", "descend", "Nav2Path", "Nav2Peer",
]

LETHAL_OBSTACLE = 254
INSCRIBED_INFLATED_OBSTACLE = 253
COST_NEUTRAL = 50
COST_FACTOR = 0.8
COST_OBS = 254
COST_LUT_PRECISION = 100


def compute_cost(distance, resolution: float, inscribed_radius: float = 0.0,
                 cost_scaling_factor: float = 3.0) -> np.ndarray:
    """``InflationLayer::computeCost`` of distances in cells (uint8)."""
    d = np.asarray(distance, float)
    factor = np.exp(-cost_scaling_factor * (d * resolution - inscribed_radius))
    cost = np.floor((INSCRIBED_INFLATED_OBSTACLE - 1) * factor)
    cost = np.where(d * resolution <= inscribed_radius, INSCRIBED_INFLATED_OBSTACLE, cost)
    cost = np.where(d == 0, LETHAL_OBSTACLE, cost)
    return cost.astype(np.uint8)


def inflation_costmap(free, resolution: float, inscribed_radius: float = 0.0,
                      inflation_radius: float = 0.55, cost_scaling_factor: float = 3.0,
                      outside_lethal: bool = True) -> np.ndarray:
    """The static map with Nav2's inflation layer, ``uint8[H, W]``.

    Parameters
    ----------
    free : numpy.ndarray
        ``bool[H, W]``; blocked cells are lethal.
    resolution : float
        Metres per cell.
    inscribed_radius, inflation_radius : float
        Metres (the robot's inscribed radius; 0 for a point).
    cost_scaling_factor : float
        ``k`` in ``252 exp(-k (d - r_inscribed))``, per metre.
    outside_lethal : bool
        Treat the outside of the map as lethal (pad by one lethal ring).
    """
    free = np.asarray(free, bool)
    lethal = ~free
    pad = 1 if outside_lethal else 0
    if pad:
        lethal = np.pad(lethal, pad, constant_values=True)
    if lethal.any():
        dist = ndimage.distance_transform_edt(~lethal)
    else:
        dist = np.full(lethal.shape, np.inf)
    if pad:
        dist = dist[pad:-pad, pad:-pad]
    cell_radius = max(0, math.ceil(inflation_radius / resolution))
    nlut = cell_radius * COST_LUT_PRECISION + 1
    lut = compute_cost(np.arange(nlut + 1) / COST_LUT_PRECISION, resolution,
                       inscribed_radius, cost_scaling_factor)
    within = dist <= cell_radius
    scaled = np.minimum(np.floor(np.where(within, dist, 0) * COST_LUT_PRECISION + 0.5),
                        nlut).astype(np.int64)
    cost = np.where(within, lut[scaled], 0).astype(np.uint8)
    cost[~free] = LETHAL_OBSTACLE
    return cost


def navfn_weights(costmap) -> np.ndarray:
    """``NavFn::setCostmap``: traversal cost per cell, ``inf`` where impassable (>= 253)."""
    cm = np.asarray(costmap).astype(np.int64)
    v = np.minimum((COST_NEUTRAL + COST_FACTOR * cm).astype(np.int64), COST_OBS - 1)
    return np.where(cm < INSCRIBED_INFLATED_OBSTACLE, v.astype(float), np.inf)


def _have_skfmm() -> bool:
    try:
        import skfmm  # noqa: F401
    except ImportError:
        return False
    return True


def navigation_function(weights, goal, method: str = "auto") -> np.ndarray:
    """Potential (travel cost to ``goal``) over the grid; ``inf`` where not reached.

    Parameters
    ----------
    weights : numpy.ndarray
        ``float[H, W]`` cost per cell (``inf`` impassable), from :func:`navfn_weights`.
    goal : (int, int)
        Goal cell as ``(x, y)`` = (col, row).
    method : {"auto", "fmm", "dijkstra"}
        ``fmm``: ``skfmm.travel_time`` with speed ``1 / weight`` (the goal
        cell's value is half a cell's cost); ``dijkstra``: 8-connected graph
        (goal 0).  ``auto`` is ``fmm`` when scikit-fmm is importable.
    """
    w = np.asarray(weights, float)
    h, wd = w.shape
    gx, gy = int(goal[0]), int(goal[1])
    passable = np.isfinite(w)
    if not (0 <= gx < wd and 0 <= gy < h) or not passable[gy, gx]:
        return np.full(w.shape, np.inf)
    if method == "auto":
        method = "fmm" if _have_skfmm() else "dijkstra"
    if method == "fmm":
        import skfmm

        wp = np.pad(w, 1, constant_values=np.inf)   # the COST_OBS ring
        okp = np.isfinite(wp)
        phi = np.ones(wp.shape)
        phi[gy + 1, gx + 1] = -1.0
        speed = np.where(okp, 1.0 / np.where(okp, wp, 1.0), 1.0)
        t = skfmm.travel_time(np.ma.MaskedArray(phi, ~okp), speed, dx=1.0)
        pot = np.ma.filled(t, np.inf)[1:-1, 1:-1].astype(float)
        pot[~passable] = np.inf
        return pot
    if method != "dijkstra":
        raise ValueError(f"unknown method {method!r}")
    idx = np.full(w.shape, -1, np.int64)
    idx[passable] = np.arange(passable.sum())
    rows, cols, wts = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        r0, r1 = max(0, -dr), h - max(0, dr)
        c0, c1 = max(0, -dc), wd - max(0, dc)
        a = passable[r0:r1, c0:c1] & passable[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
        if dr and dc:
            a &= passable[r0 + dr:r1 + dr, c0:c1] & passable[r0:r1, c0 + dc:c1 + dc]
        ia = idx[r0:r1, c0:c1][a]
        ib = idx[r0 + dr:r1 + dr, c0 + dc:c1 + dc][a]
        cost = math.hypot(dr, dc) * 0.5 * (w[r0:r1, c0:c1][a] + w[r0 + dr:r1 + dr,
                                                                     c0 + dc:c1 + dc][a])
        rows.append(ia)
        cols.append(ib)
        wts.append(cost)
    n = int(passable.sum())
    g = coo_matrix((np.concatenate(wts), (np.concatenate(rows), np.concatenate(cols))),
                   shape=(n, n)).tocsr()
    d = dijkstra(g, directed=False, indices=idx[gy, gx])
    pot = np.full(w.shape, np.inf)
    pot[passable] = d
    return pot


def _cell_gradients(pot):
    """``NavFn::gradCell`` for every cell: unit descent direction (0 where undefined)."""
    p = np.pad(pot, 1, constant_values=np.inf)
    c = p[1:-1, 1:-1]
    fin = np.isfinite(c)

    def side(nb, sign):
        ok = np.isfinite(nb) & fin
        return np.where(ok, sign * (nb - np.where(fin, c, 0.0)), 0.0)

    gx = side(p[1:-1, :-2], 1.0) + side(p[1:-1, 2:], -1.0)
    gy = side(p[:-2, 1:-1], 1.0) + side(p[2:, 1:-1], -1.0)
    # gx = (p[l] - p) + (p - p[r]); the second term is -(p[r] - p)
    norm = np.hypot(gx, gy)
    safe = np.where(norm > 0, norm, 1.0)
    return np.where(norm > 0, gx / safe, 0.0), np.where(norm > 0, gy / safe, 0.0)


_NB8 = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))


def descend(pot, starts, goal, step: float = 0.5, max_steps: int | None = None):
    """NavFn-style ``calcPath`` from many starts at once.

    Parameters
    ----------
    pot : numpy.ndarray
        Potential from :func:`navigation_function`.
    starts : array_like
        ``(n, 2)`` start points (x, y).
    goal : (int, int)
        Goal cell (x, y).
    step : float
        Step length in cells in gradient mode (NavFn's ``pathStep``).
    max_steps : int, optional
        Default ``4 * (H + W)`` (NavFn: ``max_cycles_factor`` x the larger side).

    Returns
    -------
    list of numpy.ndarray or None
        Per start its polyline (x, y), from the start to the goal cell's centre,
        or None when the descent fails.
    """
    pot = np.asarray(pot, float)
    h, w = pot.shape
    starts = np.atleast_2d(np.asarray(starts, float))
    n = len(starts)
    gxr, gyr = int(goal[0]), int(goal[1])
    if max_steps is None:
        max_steps = 4 * (h + w)
    gradx, grady = _cell_gradients(pot)
    pp = np.pad(pot, 1, constant_values=np.inf)  # index = cell + 1
    pos = starts.copy()
    hist = [[tuple(p)] for p in pos]
    active = np.ones(n, bool)
    failed = np.zeros(n, bool)
    osc = np.zeros(n, bool)
    cx = np.rint(pos[:, 0]).astype(np.int64)
    cy = np.rint(pos[:, 1]).astype(np.int64)
    bad0 = ~((cx >= 0) & (cx < w) & (cy >= 0) & (cy < h))
    bad0 |= ~np.isfinite(pp[np.clip(cy, -1, h) + 1, np.clip(cx, -1, w) + 1])
    failed[bad0] = True
    active[bad0] = False
    prev2 = np.full((n, 2), np.nan)
    prev1 = np.full((n, 2), np.nan)
    for _ in range(max_steps):
        idx = np.flatnonzero(active)
        if len(idx) == 0:
            break
        p = pos[idx]
        cx = np.rint(p[:, 0]).astype(np.int64)
        cy = np.rint(p[:, 1]).astype(np.int64)
        at_goal = (cx == gxr) & (cy == gyr)
        for k in idx[at_goal]:
            hist[k].append((float(gxr), float(gyr)))
        active[idx[at_goal]] = False
        keep = ~at_goal
        idx, p, cx, cy = idx[keep], p[keep], cx[keep], cy[keep]
        if len(idx) == 0:
            break
        nb = np.stack([pp[cy + 1 + dr, cx + 1 + dc] for dr, dc in _NB8], 1)
        grid = ~np.all(np.isfinite(nb), axis=1) | osc[idx]
        new = p.copy()
        # ---- grid following: the lowest 8-neighbour (no corner cutting)
        gi = np.flatnonzero(grid)
        if len(gi):
            here = pp[cy[gi] + 1, cx[gi] + 1]
            best = here.copy()
            bx = cx[gi].astype(float)
            by = cy[gi].astype(float)
            for (dr, dc), col in zip(_NB8, nb[gi].T, strict=True):
                ok = col < best
                if dr and dc:
                    ok &= np.isfinite(pp[cy[gi] + 1 + dr, cx[gi] + 1]) & np.isfinite(
                        pp[cy[gi] + 1, cx[gi] + 1 + dc])
                best = np.where(ok, col, best)
                bx = np.where(ok, cx[gi] + dc, bx)
                by = np.where(ok, cy[gi] + dr, by)
            moved = best < here
            # already on the cell centre and no lower neighbour: a dead end
            oncentre = (p[gi, 0] == cx[gi]) & (p[gi, 1] == cy[gi])
            dead = ~moved & oncentre
            new[gi, 0] = np.where(moved, bx, cx[gi])
            new[gi, 1] = np.where(moved, by, cy[gi])
            failed[idx[gi[dead]]] = True
            active[idx[gi[dead]]] = False
        # ---- gradient mode: bilinear interpolation of the unit cell gradients
        di = np.flatnonzero(~grid)
        if len(di):
            q = p[di]
            x0 = np.floor(q[:, 0]).astype(np.int64)
            y0 = np.floor(q[:, 1]).astype(np.int64)
            fx = q[:, 0] - x0
            fy = q[:, 1] - y0
            x1 = np.minimum(x0 + 1, w - 1)
            y1 = np.minimum(y0 + 1, h - 1)
            x0c = np.maximum(x0, 0)
            y0c = np.maximum(y0, 0)

            def interp(gr, y0c=y0c, y1=y1, x0c=x0c, x1=x1, fx=fx, fy=fy):
                top = (1 - fx) * gr[y0c, x0c] + fx * gr[y0c, x1]
                bot = (1 - fx) * gr[y1, x0c] + fx * gr[y1, x1]
                return (1 - fy) * top + fy * bot

            vx = interp(gradx)
            vy = interp(grady)
            norm = np.hypot(vx, vy)
            zero = norm == 0
            ss = step / np.where(zero, 1.0, norm)
            new[di, 0] = q[:, 0] + vx * ss
            new[di, 1] = q[:, 1] + vy * ss
            failed[idx[di[zero]]] = True
            active[idx[di[zero]]] = False
        live = active[idx]
        pos[idx[live]] = new[live]
        for k, pt in zip(idx[live], new[live], strict=True):
            hist[k].append((float(pt[0]), float(pt[1])))
        # NavFn's oscillation test: the point equals the one two steps back
        osc[idx] = False
        li = idx[live]
        osc[li] = np.all(np.abs(new[live] - prev2[li]) < 1e-9, axis=1)
        prev2[li] = prev1[li]
        prev1[li] = new[live]
    out = []
    for k in range(n):
        if failed[k] or active[k]:
            out.append(None)
        else:
            out.append(np.array(hist[k], float))
    return out


@dataclass
class Nav2Path:
    """One peer path: polyline in grid coordinates; lengths/clearances in cells and metres."""

    path: np.ndarray | None
    length: float
    min_clearance: float
    resolution: float

    @property
    def reached(self) -> bool:
        return self.path is not None

    @property
    def length_m(self) -> float:
        return self.length * self.resolution

    @property
    def min_clearance_m(self) -> float:
        return self.min_clearance * self.resolution


class Nav2Peer:
    """Costmap + navigation function + gradient paths, one field per goal.

    Parameters
    ----------
    free : numpy.ndarray
        ``bool[H, W]``.
    resolution : float
        Metres per cell.
    robot_radius : float
        Inscribed radius in metres (0 for a point; TurtleBot3 0.105).
    inflation_radius, cost_scaling_factor : float
        Nav2's inflation parameters (metres, 1/metre).
    method : {"auto", "fmm", "dijkstra"}
        See :func:`navigation_function`.
    """

    def __init__(self, free, resolution: float, robot_radius: float = 0.0,
                 inflation_radius: float = 0.55, cost_scaling_factor: float = 3.0,
                 method: str = "auto", field: ClearanceField | None = None):
        self.free = np.asarray(free, bool)
        self.resolution = float(resolution)
        self.costmap = inflation_costmap(self.free, resolution, robot_radius, inflation_radius,
                                         cost_scaling_factor)
        self.weights = navfn_weights(self.costmap)
        self.method = method
        self.field = field if field is not None else ClearanceField(self.free)
        self._fields: dict = {}

    def potential(self, goal) -> np.ndarray:
        """The navigation function to goal cell ``goal`` (cached)."""
        key = (int(round(goal[0])), int(round(goal[1])))
        if key not in self._fields:
            self._fields[key] = navigation_function(self.weights, key, self.method)
        return self._fields[key]

    def plan(self, starts, goal) -> list[Nav2Path]:
        """Paths from every start to ``goal`` (grid coordinates), with exact clearance."""
        key = (int(round(goal[0])), int(round(goal[1])))
        paths = descend(self.potential(key), starts, key)
        good = [p for p in paths if p is not None]
        clr = iter(self.field.polylines(good)) if good else iter(())
        out = []
        for p in paths:
            if p is None:
                out.append(Nav2Path(None, math.inf, math.nan, self.resolution))
            else:
                length = float(np.sum(np.hypot(*np.diff(p, axis=0).T))) if len(p) > 1 else 0.0
                out.append(Nav2Path(p, length, float(next(clr)), self.resolution))
        return out
