"""Euclidean shortest paths that keep a clearance ``c``: a visibility-graph reference.

The geometry is that of :mod:`.clearance`: blocked closed unit squares
centred on the blocked cells, the outside of the map blocked, lengths in cells.
A path *keeps clearance c* when every point of it is at distance >= c from
every blocked square.  This module finds the shortest such path from ``s`` to
``g``, independently of any planner.

c = 0 (exact)
    The infimum over paths through the open free space: a path may touch
    walls and slide along them, but not pass between two blocked squares
    that share only a corner (a *pinch*), and not run along an edge shared by
    two blocked squares.  It is a polyline bending only at convex corners of
    the union ``B`` of blocked squares -- lattice corners with exactly one of
    their four cells blocked -- so the visibility graph over those corners
    (plus ``s`` and ``g``) holds the optimum.  A segment is valid when its
    open part meets no blocked square's interior and passes through no pinch
    (:meth:`VisibilityOracle.valid_c0`: rows crossed by the segment, the
    columns each row's part spans, prefix sums of blocked cells; exact up to
    a 1e-9 tolerance at cell borders).  The length returned is exact.

c > 0 (bracketed, not exact)
    The obstacle is ``B + D(c)`` (Minkowski sum with a disc): offset edges and,
    around each convex corner ``v`` of ``B``, a quarter arc of radius ``c``.
    The optimum is tangent segments and arcs.  We do **not** build that
    tangent graph; we bracket its length ``L*(c)``:

    * *upper bound* -- the arcs replaced by circumscribed polygons: nodes at
      ``v + c / cos(delta / 2) n(psi)``, ``psi`` at the midpoints of ``m``
      equal steps ``delta = 90 deg / m`` of each quarter arc; an edge is valid
      when its exact clearance (:mod:`.clearance`) is ``>= c - 1e-9``.  The
      path found keeps clearance ``c``, so its length is ``>= L*(c)``; it is
      the path returned.
    * *lower bound* -- the arcs replaced by inscribed polygons: with the
      regular polygon ``P`` inscribed in ``D(c)`` (vertices at ``k delta``),
      ``B + P`` lies inside ``B + D(c)``, so its shortest path ``L_P <=
      L*(c)``; that path bends only at convex vertices of ``B + P``, i.e. at
      ``v + c n(k delta)``, and each of its segments avoids ``int(B + P)``,
      hence keeps Euclidean clearance ``>= c cos(delta / 2)`` (``P`` contains
      the disc of that radius).  The graph on those nodes whose edges are
      valid at clearance ``c cos(delta / 2) - 1e-9`` therefore contains that
      path, and its shortest path is ``<= L_P <= L*(c)``.

    Both brackets tighten as ``O(c delta^2)`` per radian turned; the result
    reports ``upper``, ``lower`` and ``gap = upper / lower - 1``.

Search
    A* with the Euclidean heuristic (consistent) over the *reduced*
    visibility graph: an edge is a candidate only when its line is tangent
    to the obstacle at both ends (both boundary neighbours of the node lie on
    one side of it; always true at ``s`` and ``g``).  Edge checks are lazy in
    two ways.  By default (``eager=True``) the edges out of a node are
    checked only when that node is expanded, all of them in one vectorised
    call that walks each edge row by row from its origin in growing slices and
    drops it at its first blocked row, so a blocked edge costs a few rows, not
    its length.  With ``eager=False`` it is classic lazy A*: expanding ``u``
    gives every node a tentative parent without a check; a node's edge is
    checked when it reaches the top of the queue and, if blocked, the node is
    re-parented to the best *closed* node that sees it and queued again.  A
    node closes only with a checked edge, so the first time ``g`` closes its
    length is optimal for the graph, in both modes.  (On a Willow Garage
    query the first mode took 1.2 s, the second 13.7 s: there, most queued
    tentative edges are blocked and their re-parenting scans the closed set.)
    Only nodes in the 4-connected free region of ``s`` take part (a necessary
    condition for connection at any c).

Cost: every expansion touches every node of the region (numpy), so a query
costs ``O(expanded x nodes)`` plus the rows walked.  At c > 0 there are up to
``m + 1`` nodes per convex corner; on noisy SLAM maps with thousands of
corners this is slow (see ``scripts/oracle_report.py``).

References: Lozano-Perez & Wesley (1979) visibility graphs; the reduced
(tangent) visibility graph as in Liu & Arimoto (1992); lazy edge evaluation
as in Lazy PRM / Lazy Theta* (Nash, Koenig & Tovey 2010).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from .clearance import ClearanceField, progressive_rows

__all__ = ["VisibilityOracle", "VisResult", "shortest_path", "convex_corners"]

_EPS = 1e-9


@dataclass
class VisResult:
    """One query's answer (lengths in cells).

    ``length`` is the length of ``path`` (for c > 0 the upper bound, a path
    that keeps clearance c); ``lower``/``upper`` bracket the optimum (equal
    to ``length`` at c = 0); ``gap = upper / lower - 1``; ``expanded`` counts
    the nodes closed by the search(es); ``path`` is ``(k, 2)`` x, y vertices
    (``None`` when unreachable, then every length is ``inf``).
    """

    length: float
    lower: float
    upper: float
    path: np.ndarray | None
    expanded: int
    exact: bool
    clearance: float
    path_lower: np.ndarray | None = None
    info: dict = field(default_factory=dict)

    @property
    def gap(self) -> float:
        if not math.isfinite(self.upper) or self.lower <= 0:
            return 0.0 if self.upper == self.lower else math.inf
        return self.upper / self.lower - 1.0

    @property
    def reachable(self) -> bool:
        return self.path is not None


@dataclass
class GoalTable:
    """Every graph node's distance to one goal (:meth:`VisibilityOracle.from_goal`)."""

    goal: tuple[float, float]
    ok: bool
    comp: int
    graphs: dict = field(default_factory=dict)


def convex_corners(free: np.ndarray):
    """Convex corners of the union of blocked squares (the outside blocked).

    Returns
    -------
    (x, y, sx, sy) : tuple of numpy.ndarray
        Corner coordinates (half-integers) and the direction ``(sx, sy)`` in
        ``{-1, 1}^2`` from the corner to the centre of its one blocked cell.
    """
    b = np.pad(~np.asarray(free, bool), 1, constant_values=True)
    q = (b[:-1, :-1], b[:-1, 1:], b[1:, :-1], b[1:, 1:])  # NW, NE, SW, SE of each corner
    count = q[0].astype(np.int8) + q[1] + q[2] + q[3]
    xs, ys, sxs, sys_ = [], [], [], []
    for quad, (sx, sy) in zip(q, ((-1, -1), (1, -1), (-1, 1), (1, 1)), strict=True):
        i, j = np.nonzero((count == 1) & quad)
        # corner between padded cells (i, j) and (i+1, j+1): x = j - 1/2, y = i - 1/2
        xs.append(j - 0.5)
        ys.append(i - 0.5)
        sxs.append(np.full(len(i), sx))
        sys_.append(np.full(len(i), sy))
    return (np.concatenate(xs), np.concatenate(ys), np.concatenate(sxs).astype(float),
            np.concatenate(sys_).astype(float))


class _Graph:
    """Nodes with their two boundary-neighbour directions (for the tangency test)."""

    def __init__(self, x, y, a1, a2, comp):
        self.x, self.y, self.a1, self.a2, self.comp = x, y, a1, a2, comp


class VisibilityOracle:
    """Shortest paths keeping clearance ``c`` on one map; nodes are built once per c.

    Parameters
    ----------
    free : numpy.ndarray
        ``bool[H, W]`` free cells.
    clearance : float
        ``c >= 0`` in cells.
    arc_segments : int
        ``m``, polygon sides per quarter arc for the c > 0 brackets
        (``delta = 90 deg / m``).
    field : ClearanceField, optional
        A field of the same map to reuse.
    """

    def __init__(self, free, clearance: float = 0.0, arc_segments: int = 24,
                 field: ClearanceField | None = None, eager: bool = True):
        self.free = np.asarray(free, bool)
        if clearance < 0:
            raise ValueError("clearance must be >= 0")
        self.c = float(clearance)
        self.m = int(arc_segments)
        self.eager = eager
        self.field = field if field is not None else ClearanceField(self.free)
        h, w = self.free.shape
        self.labels, _ = ndimage.label(self.free)
        blocked = np.pad(~self.free, 1, constant_values=True)
        # prefix sums for the c = 0 test, in both frames
        self._c0 = (self._c0_tables(blocked), self._c0_tables(blocked.T.copy()))
        cx, cy, sx, sy = convex_corners(self.free)
        self._corners = (cx, cy, sx, sy)
        if self.c == 0:
            self.graphs = {"exact": self._corner_graph()}
        else:
            self.graphs = {"upper": self._arc_graph("upper"), "lower": self._arc_graph("lower")}

    # ------------------------------------------------------------------ nodes
    def _component_of(self, x, y):
        h, w = self.free.shape
        c = np.clip(np.rint(x).astype(np.intp), 0, w - 1)
        r = np.clip(np.rint(y).astype(np.intp), 0, h - 1)
        return self.labels[r, c]

    def _corner_graph(self):
        cx, cy, sx, sy = self._corners
        a1 = np.stack([sx, np.zeros_like(sx)], 1)
        a2 = np.stack([np.zeros_like(sy), sy], 1)
        comp = self._component_of(cx - sx / 2, cy - sy / 2)  # the free diagonal cell
        keep = comp > 0
        return _Graph(cx[keep], cy[keep], a1[keep], a2[keep], comp[keep])

    def _arc_graph(self, kind):
        cx, cy, sx, sy = self._corners
        m, c = self.m, self.c
        delta = (math.pi / 2) / m
        if kind == "upper":
            psi = (np.arange(m) + 0.5) * delta
            radius = c / math.cos(delta / 2)
            need = c
        else:
            psi = np.arange(m + 1) * delta
            radius = c
            need = c * math.cos(delta / 2)
        k = len(psi)
        # n(psi) = cos(psi) n1 + sin(psi) n2, n1 = (0, -sy), n2 = (-sx, 0)
        cs, sn = np.cos(psi), np.sin(psi)
        nx = -sx[:, None] * sn[None, :]
        ny = -sy[:, None] * cs[None, :]
        x = cx[:, None] + radius * nx
        y = cy[:, None] + radius * ny
        # boundary neighbours: the adjacent polygon vertices; at the two ends the offset
        # edges, along (sx, 0) before the first vertex and (0, sy) after the last.
        a1x = np.empty_like(x)
        a1y = np.empty_like(y)
        a2x = np.empty_like(x)
        a2y = np.empty_like(y)
        a1x[:, 1:] = x[:, :-1] - x[:, 1:]
        a1y[:, 1:] = y[:, :-1] - y[:, 1:]
        a1x[:, 0] = sx
        a1y[:, 0] = 0.0
        a2x[:, :-1] = x[:, 1:] - x[:, :-1]
        a2y[:, :-1] = y[:, 1:] - y[:, :-1]
        a2x[:, -1] = 0.0
        a2y[:, -1] = sy
        x, y = x.ravel(), y.ravel()
        a1 = np.stack([a1x.ravel(), a1y.ravel()], 1)
        a2 = np.stack([a2x.ravel(), a2y.ravel()], 1)
        a1 /= np.linalg.norm(a1, axis=1, keepdims=True)
        a2 /= np.linalg.norm(a2, axis=1, keepdims=True)
        keep = self.field.inside(x, y)
        if keep.any():
            ok = self.field.segments(x[keep], y[keep], x[keep], y[keep], need) >= need - _EPS
            keep[np.flatnonzero(keep)[~ok]] = False
        comp = self._component_of(x, y)
        keep &= comp > 0
        del k
        return _Graph(x[keep], y[keep], a1[keep], a2[keep], comp[keep])

    def need(self, kind):
        """Clearance an edge must keep in graph ``kind``."""
        if kind == "lower":
            return self.c * math.cos((math.pi / 2) / self.m / 2)
        return self.c

    # ------------------------------------------------------------- validity
    @staticmethod
    def _c0_tables(blocked):
        hp, wp = blocked.shape
        pre = np.zeros((hp, wp + 1), np.int32)
        pre[:, 1:] = np.cumsum(blocked, axis=1)
        both = blocked[:-1] & blocked[1:]  # line between padded rows i and i+1
        preb = np.zeros((hp - 1, wp + 1), np.int32)
        preb[:, 1:] = np.cumsum(both, axis=1)
        # pinch at the corner between padded (i, j), (i+1, j+1): exactly a diagonal pair
        nw, ne, sw, se = blocked[:-1, :-1], blocked[:-1, 1:], blocked[1:, :-1], blocked[1:, 1:]
        pinch = ((nw & se & ~ne & ~sw) | (ne & sw & ~nw & ~se))
        prep = np.zeros((hp - 1, wp), np.int32)
        prep[:, 1:] = np.cumsum(pinch, axis=1)
        return pre, preb, pinch, prep

    def valid_c0(self, ax, ay, bx, by):
        """Exact c = 0 validity of segments (open part avoids int(B) and every pinch)."""
        ax, ay, bx, by = (np.atleast_1d(np.asarray(v, float)) for v in (ax, ay, bx, by))
        out = self.field.inside(ax, ay) | _on_map(self.free.shape, ax, ay)
        out &= self.field.inside(bx, by) | _on_map(self.free.shape, bx, by)
        steep = np.abs(by - ay) > np.abs(bx - ax)
        h, w = self.free.shape
        for sel, tabs, args, ncols in ((out & ~steep, self._c0[0], (ax, ay, bx, by), w),
                                       (out & steep, self._c0[1], (ay, ax, by, bx), h)):
            if sel.any():
                sub = [v[sel] for v in args]
                out[sel] = _c0_rows(*sub, tabs, ncols)
        return out

    def valid(self, kind, ax, ay, bx, by):
        """Validity of segments in graph ``kind`` ("exact" at c = 0, "upper", "lower")."""
        if kind == "exact":
            return self.valid_c0(ax, ay, bx, by)
        return self.field.at_least(ax, ay, bx, by, self.need(kind), _EPS)

    def start_ok(self, p):
        """Whether a start/goal point is admissible at this clearance."""
        x, y = float(p[0]), float(p[1])
        h, w = self.free.shape
        if self.c == 0:
            if not (-0.5 <= x <= w - 0.5 and -0.5 <= y <= h - 0.5):
                return False
            return bool(self.free[min(max(round(y), 0), h - 1), min(max(round(x), 0), w - 1)])
        return bool(self.field.segments([x], [y], [x], [y], self.c)[0] >= self.c - _EPS)

    # --------------------------------------------------------------- search
    def query(self, s, g, max_expanded: int | None = None) -> VisResult:
        """Shortest path from ``s`` to ``g`` (points x, y in the grid frame).

        ``max_expanded`` caps the nodes one search may close; a search cut
        short answers ``inf`` with ``info["gave_up"] = True`` (not a claim that
        the goal is unreachable).
        """
        self._budget = max_expanded
        s = (float(s[0]), float(s[1]))
        g = (float(g[0]), float(g[1]))
        none = VisResult(math.inf, math.inf, math.inf, None, 0, self.c == 0, self.c)
        if not (self.start_ok(s) and self.start_ok(g)):
            none.info["reason"] = "start or goal closer than c to a blocked square"
            return none
        cs, cg = self._component_of(np.array([s[0], g[0]]), np.array([s[1], g[1]]))
        if cs != cg or cs == 0:
            none.info["reason"] = "start and goal in different free regions"
            return none
        if self.c == 0:
            length, path, n = self._astar("exact", s, g, cs)
            res = VisResult(length, length, length, path, n, True, 0.0)
            res.info["gave_up"] = self._gave_up
            return res
        up, path_u, nu = self._astar("upper", s, g, cs)
        gave_up = self._gave_up
        # the lower bound is <= the upper one: nodes outside the ellipse |sn| + |ng| <= upper
        # cannot lie on it
        lo, path_l, nl = self._astar("lower", s, g, cs, bound=up)
        return VisResult(up, lo, up, path_u, nu + nl, False, self.c, path_lower=path_l,
                         info={"expanded_upper": nu, "expanded_lower": nl,
                               "gave_up": gave_up or self._gave_up})

    def from_goal(self, g) -> GoalTable:
        """One exhaustive search from ``g`` over each graph: every node's distance to ``g``,
        from which :meth:`query_from` answers any start (one visibility test, no search).

        A shortest path from a start ``s`` leaves it along a segment to a node ``v``
        tangent there (or straight to ``g``), then follows the graph; so its length is the
        least ``|s v| + d(v)`` over the nodes ``v`` that ``s`` sees, which is what
        :meth:`query` finds with A* (the same graphs, the same validity tests).  Worth it
        when many starts share a goal on a map where A* expands most of the graph anyway
        (a maze).
        """
        g = (float(g[0]), float(g[1]))
        table = GoalTable(g, self.start_ok(g), int(self._component_of(np.array([g[0]]),
                                                                      np.array([g[1]]))[0]))
        if not table.ok or table.comp == 0:
            return table
        self._budget = None
        for kind in self.graphs:
            table.graphs[kind] = self._astar(kind, g, g, table.comp, exhaust=True)
        return table

    def query_from(self, table: GoalTable, s) -> VisResult:
        """The answer of :meth:`query` for start ``s`` and ``table``'s goal (see
        :meth:`from_goal`)."""
        s = (float(s[0]), float(s[1]))
        none = VisResult(math.inf, math.inf, math.inf, None, 0, self.c == 0, self.c)
        if not (self.start_ok(s) and table.ok):
            none.info["reason"] = "start or goal closer than c to a blocked square"
            return none
        cs = int(self._component_of(np.array([s[0]]), np.array([s[1]]))[0])
        if cs != table.comp or cs == 0:
            none.info["reason"] = "start and goal in different free regions"
            return none
        out = {kind: self._from_table(kind, table.graphs[kind], s) for kind in table.graphs}
        if self.c == 0:
            length, path = out["exact"]
            return VisResult(length, length, length, path, 0, True, 0.0,
                             info={"gave_up": False})
        (up, path_u), (lo, path_l) = out["upper"], out["lower"]
        return VisResult(up, lo, up, path_u, 0, False, self.c, path_lower=path_l,
                         info={"gave_up": False})

    def _from_table(self, kind, tab, s):
        gt, parent, x, y, a1x, a1y, a2x, a2y = tab
        dx, dy = x - s[0], y - s[1]
        d2 = dx * dx + dy * dy
        ok = np.isfinite(gt) & ((dx * a1y - dy * a1x) * (dx * a2y - dy * a2x) >= -1e-12 * d2)
        idx = np.flatnonzero(ok)
        cost = gt[idx] + np.sqrt(d2[idx])
        order = np.argsort(cost, kind="stable")
        batch, pos = 16, 0
        while pos < order.size:
            w = idx[order[pos:pos + batch]]
            good = self.valid(kind, np.full(w.size, s[0]), np.full(w.size, s[1]), x[w], y[w])
            if good.any():
                v = int(w[np.argmax(good)])
                path = [v]
                while parent[path[-1]] >= 0:
                    path.append(int(parent[path[-1]]))
                pts = np.concatenate([[s], np.stack([x[path], y[path]], 1)])
                length = float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))
                return length, pts
            pos += batch
            batch = min(batch * 4, 4096)
        return math.inf, None

    def _reparent(self, kind, v, x, y, gt, parent, checked, closed, tangent):
        """The best closed node that sees ``v`` (candidates checked cheapest first)."""
        cl = np.flatnonzero(closed)
        dx = x[v] - x[cl]
        dy = y[v] - y[cl]
        ok = tangent(cl, dx, dy) & tangent(np.full(len(cl), v), dx, dy)
        cl = cl[ok]
        cost = gt[cl] + np.hypot(dx[ok], dy[ok])
        order = np.argsort(cost, kind="stable")
        gt[v] = np.inf
        parent[v] = -1
        batch, pos = 8, 0
        while pos < len(order):
            idx = order[pos:pos + batch]
            w = cl[idx]
            good = self.valid(kind, x[w], y[w], np.full(len(w), x[v]), np.full(len(w), y[v]))
            if good.any():
                k = idx[np.argmax(good)]
                gt[v] = cost[k]
                parent[v] = cl[k]
                checked[v] = True
                return
            pos += batch
            batch = min(batch * 4, 4096)

    def _astar(self, kind, s, g, comp, bound=math.inf, exhaust=False):
        """A* from ``s`` to ``g``; with ``exhaust``, Dijkstra from ``s`` over the whole
        component instead, returning every node's distance and parent and the node arrays
        (:meth:`from_goal`)."""
        gr = self.graphs[kind]
        sel = gr.comp == comp
        if math.isfinite(bound):
            sel &= (np.hypot(gr.x - s[0], gr.y - s[1]) + np.hypot(gr.x - g[0], gr.y - g[1])
                    <= bound * (1 + 1e-9) + 1e-9)
        x = np.concatenate([gr.x[sel], [s[0], g[0]]])
        y = np.concatenate([gr.y[sel], [s[1], g[1]]])
        a1 = np.concatenate([gr.a1[sel], np.zeros((2, 2))])
        a2 = np.concatenate([gr.a2[sel], np.zeros((2, 2))])
        n = len(x)
        si, gi = n - 2, n - 1
        h = np.zeros(n) if exhaust else np.hypot(x - g[0], y - g[1])
        gt = np.full(n, np.inf)       # tentative cost
        parent = np.full(n, -1, np.intp)
        checked = np.zeros(n, bool)   # is (parent, node) known valid?
        closed = np.zeros(n, bool)
        open_f = np.full(n, np.inf)   # the open list: f of open nodes, inf elsewhere
        gt[si] = 0.0
        checked[si] = True
        open_f[si] = h[si]
        expanded = 0
        valid = self.valid
        budget = getattr(self, "_budget", None)
        self._gave_up = False
        a1x, a1y = np.ascontiguousarray(a1[:, 0]), np.ascontiguousarray(a1[:, 1])
        a2x, a2y = np.ascontiguousarray(a2[:, 0]), np.ascontiguousarray(a2[:, 1])

        def tangent(idx, dx, dy):
            c1 = dx * a1y[idx] - dy * a1x[idx]
            c2 = dx * a2y[idx] - dy * a2x[idx]
            return c1 * c2 >= -1e-12 * (dx * dx + dy * dy)

        while True:
            v = int(np.argmin(open_f))
            if not math.isfinite(open_f[v]):
                break
            if not checked[v]:
                # lazy: the edge from the tentative parent is checked only now
                p = parent[v]
                if valid(kind, x[p:p + 1], y[p:p + 1], x[v:v + 1], y[v:v + 1])[0]:
                    checked[v] = True
                else:
                    self._reparent(kind, v, x, y, gt, parent, checked, closed, tangent)
                    open_f[v] = gt[v] + h[v]
                    continue
            open_f[v] = np.inf
            closed[v] = True
            expanded += 1
            if v == gi and not exhaust:
                break
            if budget is not None and expanded >= budget:
                self._gave_up = True
                break
            dx = x - x[v]
            dy = y - y[v]
            d2 = dx * dx + dy * dy
            cand = gt[v] + np.sqrt(d2)
            tol = -1e-12 * d2
            ok = (cand < gt - 1e-12) & ~closed
            # tangent at the far ends (all nodes at once: no gathers) and at v
            ok &= (dx * a1y - dy * a1x) * (dx * a2y - dy * a2x) >= tol
            ok &= (dx * a1y[v] - dy * a1x[v]) * (dx * a2y[v] - dy * a2x[v]) >= tol
            idx = np.flatnonzero(ok)
            if len(idx) == 0:
                continue
            if self.eager and len(idx) > 1:
                vv = np.full(len(idx), v)
                good = valid(kind, x[vv], y[vv], x[idx], y[idx])
                idx = idx[good]
                checked[idx] = True
            else:
                checked[idx] = False
            gt[idx] = cand[idx]
            parent[idx] = v
            open_f[idx] = cand[idx] + h[idx]
        if exhaust:
            gt = np.where(closed, gt, np.inf)
            return gt, np.where(closed, parent, -1), x, y, a1x, a1y, a2x, a2y
        if not closed[gi]:
            return math.inf, None, expanded
        path = [gi]
        while path[-1] != si:
            path.append(parent[path[-1]])
        path = np.array(path[::-1])
        pts = np.stack([x[path], y[path]], 1)
        length = float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))
        return length, pts, expanded


def _on_map(shape, x, y):
    h, w = shape
    return (x >= -0.5) & (x <= w - 0.5) & (y >= -0.5) & (y <= h - 0.5)


def _c0_rows(ax, ay, bx, by, tabs, ncols):
    """c = 0 validity of non-steep segments, rows = the table's first axis."""
    pre, preb, pinch, prep = tabs
    e = _EPS
    ymin = np.minimum(ay, by)
    ymax = np.maximum(ay, by)
    dy = by - ay
    dx = bx - ax
    out = np.ones(len(ax), bool)
    flat = (ymax - ymin) <= 2 * e
    # --- rows whose open band meets the segment: interior of blocked squares
    r_lo = np.floor(ymin - 0.5 + e).astype(np.int64) + 1
    r_hi = np.ceil(ymax + 0.5 - e).astype(np.int64) - 1
    cnt = np.maximum(r_hi - r_lo + 1, 0)
    up = ay <= by
    first = np.where(up, r_lo, r_hi)
    step = np.where(up, 1, -1)
    nz_all = dy != 0
    safe_all = np.where(nz_all, dy, 1.0)

    def row_ok(seg, r):
        y0 = np.maximum(ymin[seg], r - 0.5 + e)
        y1 = np.minimum(ymax[seg], r + 0.5 - e)
        nz = nz_all[seg]
        safe = safe_all[seg]
        a_x, a_y, d_x = ax[seg], ay[seg], dx[seg]
        t0 = np.where(nz, (y0 - a_y) / safe, 0.0)
        t1 = np.where(nz, (y1 - a_y) / safe, 1.0)
        xa = a_x + np.clip(t0, 0, 1) * d_x
        xb = a_x + np.clip(t1, 0, 1) * d_x
        xlo = np.minimum(xa, xb)
        xhi = np.maximum(xa, xb)
        c_lo = np.floor(xlo - 0.5 + e).astype(np.int64) + 1
        c_hi = np.ceil(xhi + 0.5 - e).astype(np.int64) - 1
        ri = np.clip(r + 1, 0, pre.shape[0] - 1)
        jlo = np.clip(c_lo + 1, 0, ncols + 2)
        jhi = np.clip(c_hi + 2, 0, ncols + 2)
        hits = ((pre[ri, jhi] - pre[ri, jlo]) > 0) & (c_hi >= c_lo)
        # a pinch where the segment crosses the line y = r + 1/2 at a lattice corner
        yl = r + 0.5
        cross = (yl > ymin[seg] + e) & (yl < ymax[seg] - e)
        tl = np.where(nz, (yl - a_y) / safe, 0.0)
        xl = a_x + tl * d_x
        k = np.rint(xl - 0.5)
        corner = cross & (np.abs(xl - 0.5 - k) <= e)
        if corner.any():
            # corner (k + 1/2, r + 1/2) lies between padded rows r+1, r+2 and padded
            # columns k+1, k+2: pinch index (r + 1, k + 1)
            pi = np.clip(r[corner] + 1, 0, pinch.shape[0] - 1)
            pj = np.clip(k[corner].astype(np.int64) + 1, 0, pinch.shape[1] - 1)
            ph = np.zeros(len(hits), bool)
            ph[corner] = pinch[pi, pj]
            hits |= ph
        return ~hits

    out &= progressive_rows(first, step, cnt, row_ok)
    # --- segments lying on a grid line y = r + 1/2: both sides blocked, or a pinch
    if flat.any():
        fi = np.flatnonzero(flat)
        yv = 0.5 * (ay[fi] + by[fi])
        r = np.rint(yv - 0.5)
        online = np.abs(yv - 0.5 - r) <= e
        fi, r = fi[online], r[online].astype(np.int64)
        if len(fi):
            xlo = np.minimum(ax[fi], bx[fi])
            xhi = np.maximum(ax[fi], bx[fi])
            c_lo = np.floor(xlo - 0.5 + e).astype(np.int64) + 1
            c_hi = np.ceil(xhi + 0.5 - e).astype(np.int64) - 1
            li = np.clip(r + 1, 0, preb.shape[0] - 1)  # line between padded rows r+1, r+2
            both = (preb[li, np.clip(c_hi + 2, 0, ncols + 2)]
                    - preb[li, np.clip(c_lo + 1, 0, ncols + 2)]) > 0
            both &= c_hi >= c_lo
            # corners strictly inside: x = k + 1/2 with xlo + e < k + 1/2 < xhi - e
            k_lo = np.floor(xlo - 0.5 + e).astype(np.int64) + 1
            k_hi = np.ceil(xhi - 0.5 - e).astype(np.int64) - 1
            pj_lo = np.clip(k_lo + 1, 0, prep.shape[1] - 1)
            pj_hi = np.clip(k_hi + 2, 0, prep.shape[1] - 1)
            pin = (k_hi >= k_lo) & ((prep[li, pj_hi] - prep[li, pj_lo]) > 0)
            out[fi] &= ~(both | pin)
    return out


def shortest_path(free, s, g, clearance: float = 0.0, arc_segments: int = 24) -> VisResult:
    """One query: the shortest path from ``s`` to ``g`` keeping ``clearance`` (cells)."""
    return VisibilityOracle(free, clearance, arc_segments).query(s, g)
