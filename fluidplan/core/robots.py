"""Shaped robots that rotate: configuration space, 3-DOF following, lattice search.

Seed §7 plans for rigid rectangular, triangular and L-shaped robots with three
degrees of freedom ``(x, y, θ)``; the global path from the potential guides
the robot, and the bitmap technique (:mod:`fluidplan.core.bitmap`) bounds its
rotations.  This module is that, with the gaps the seed admits closed:

* **Poses live on a lattice**: positions every ``1/SUB`` cell, headings every
  ``360/K`` degrees (``K`` grows with the robot, so that a rotation step moves
  no point of it along an arc longer than ``STEP`` cells).
* **Collision** is decided for the footprint grown by ``MARGIN`` cells (a
  Minkowski sum with a square): a cell is hit when its closed square meets
  the grown polygon.  In one lattice motion (a translation step of at most
  ``√2/SUB`` or a rotation step of arc at most ``STEP``) every point of the
  robot stays within ``max(√2/SUB, STEP) / 2 <= MARGIN`` of where it is at
  one of the two end poses, so checking both end poses proves the whole
  motion -- translation and rotation interpolated in between -- collision
  free.  No motion is ever output that was not proved this way.
* **Configuration space** for the flow: a cell is free when the robot fits
  there in *some* heading and sub-cell offset; obstacles are grown by what the
  robot cannot pass in any orientation (DESIGN-NOTES §5), so the potential
  never leads it into a gap it cannot fit.
* **Following**: along the global path, turn toward the direction of motion
  within the bitmap bounds (Eq. 28-38) and the exact pose checks, then step.
* **Fallback** where the greedy follow fails (the seed: "narrow passages ...
  composed of continuous turns"): A* over the ``(x, y, θ)`` lattice in a
  window around the failure, guided by the potential's route.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field

import numpy as np

from .bitmap import rotation_bounds
from .problem import Shape

__all__ = ["MARGIN", "SUB", "Footprint", "ShapedPlanner", "polygon_at", "orientation_count"]

#: Clearance kept around the footprint, in cells.
MARGIN = 0.2
#: Lattice positions per cell along each axis.
SUB = 4
#: Largest displacement of any robot point in one rotation step, in cells.
STEP = 0.4
#: States the fallback search may expand before giving up (per attempt).
SEARCH_BUDGET = 150_000


def orientation_count(radius: float) -> int:
    """Headings on the lattice: enough that one step moves no point more than STEP."""
    k = math.ceil(2 * math.pi * max(radius, 0.5) / STEP)
    k = int(math.ceil(k / 8) * 8)
    return int(min(max(k, 16), 360))


def polygon_at(outline: np.ndarray, x: float, y: float, theta_deg: float) -> np.ndarray:
    """Body-frame outline -> grid coordinates at pose ``(x, y, θ)``.

    Body x points along θ (counter-clockwise on screen), body y to the left;
    grid y points down, so forward is ``(cos θ, -sin θ)`` and left
    ``(-sin θ, -cos θ)``.
    """
    t = math.radians(theta_deg)
    c, s = math.cos(t), math.sin(t)
    bx, by = outline[:, 0], outline[:, 1]
    return np.stack([x + bx * c - by * s, y - bx * s - by * c], axis=1)


def _cells_touching(poly: np.ndarray, half: float) -> np.ndarray:
    """Offsets ``(drow, dcol)`` of cells whose square of half-size ``half`` meets ``poly``.

    A square meets a polygon iff a polygon vertex lies in it, its centre lies
    in the polygon (it is then inside), or an edge of the polygon crosses it.
    """
    xmin, ymin = poly.min(axis=0)
    xmax, ymax = poly.max(axis=0)
    cols = np.arange(math.floor(xmin - half) - 1, math.ceil(xmax + half) + 2)
    rows = np.arange(math.floor(ymin - half) - 1, math.ceil(ymax + half) + 2)
    cc, rr = np.meshgrid(cols, rows)
    cx, cy = cc.ravel().astype(np.float64), rr.ravel().astype(np.float64)
    hit = np.zeros(cx.size, dtype=bool)
    # vertices inside a square
    for vx, vy in poly:
        hit |= (np.abs(vx - cx) <= half) & (np.abs(vy - cy) <= half)
    # square centre inside the polygon
    hit |= _inside(poly, cx, cy)
    n = len(poly)
    # edges crossing a square: Liang-Barsky clip of each edge against every square
    for i in range(n):
        x1, y1 = poly[i]
        x2, y2 = poly[(i + 1) % n]
        dx, dy = x2 - x1, y2 - y1
        lo = np.zeros(cx.size)
        hi = np.ones(cx.size)
        ok = np.ones(cx.size, dtype=bool)
        for p, q in ((-dx, x1 - (cx - half)), (dx, (cx + half) - x1),
                     (-dy, y1 - (cy - half)), (dy, (cy + half) - y1)):
            if p == 0:
                ok &= q >= 0
            else:
                t = q / p
                if p < 0:
                    lo = np.maximum(lo, t)
                else:
                    hi = np.minimum(hi, t)
        hit |= ok & (lo <= hi)
    return np.stack([rr.ravel()[hit], cc.ravel()[hit]], axis=1).astype(np.int64)


class Footprint:
    """A shape's grown footprints on the pose lattice, cached by (phase, heading)."""

    def __init__(self, shape: Shape, k: int | None = None, margin: float = MARGIN) -> None:
        self.shape = shape
        self.outline = shape.outline()
        self.radius = shape.circumradius
        self.K = k or orientation_count(self.radius + margin)
        self.margin = margin
        self._cache: dict[tuple[int, int, int], np.ndarray] = {}

    def theta(self, k: int) -> float:
        return (k % self.K) * 360.0 / self.K

    def heading_index(self, theta_deg: float) -> int:
        return int(round((theta_deg % 360.0) * self.K / 360.0)) % self.K

    def offsets(self, px: int, py: int, k: int) -> np.ndarray:
        """Cells hit by the grown footprint at sub-cell phase ``(px, py)``, heading ``k``."""
        key = (px, py, k % self.K)
        off = self._cache.get(key)
        if off is None:
            poly = polygon_at(self.outline, px / SUB, py / SUB, self.theta(k))
            off = _cells_touching(poly, 0.5 + self.margin)
            self._cache[key] = off
        return off

    def offsets_at(self, x: float, y: float, theta_deg: float) -> tuple[np.ndarray, int, int]:
        """Cells hit at an arbitrary pose (not cached); returns offsets and the base cell."""
        cx, cy = math.floor(x), math.floor(y)
        poly = polygon_at(self.outline, x - cx, y - cy, theta_deg)
        return _cells_touching(poly, 0.5 + self.margin), cy, cx


@dataclass
class FollowResult:
    status: str
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    searches: int = 0
    bitmap_limited: int = 0
    expansions: int = 0
    info: dict = field(default_factory=dict)


class ShapedPlanner:
    """Configuration space and pose checks of one shape on one map."""

    def __init__(self, free: np.ndarray, shape: Shape) -> None:
        self.free = np.asarray(free, dtype=bool)
        self.h, self.w = self.free.shape
        # wider in every direction than the map is long: it fits nowhere
        self.too_big = not shape.min_width <= max(self.h, self.w)
        if self.too_big:
            # larger than the whole map: it fits nowhere; skip the footprint tables
            self._cfree = np.zeros_like(self.free)
            self.fp = None
            return
        self.fp = Footprint(shape)
        self.pad = int(math.ceil(self.fp.radius + self.fp.margin)) + 3
        self.blocked_p = np.pad(~self.free, self.pad, constant_values=True)
        self._flat = self.blocked_p.ravel()
        self._pw = self.blocked_p.shape[1]
        self._deltas: dict[tuple[int, int, int], np.ndarray] = {}
        self._memo: dict[tuple[int, int, int], bool] = {}
        self._cfree = None

    # -- pose checks ------------------------------------------------------------------
    def lattice_free(self, ix: int, iy: int, k: int) -> bool:
        """Is the grown footprint at lattice pose ``(ix/SUB, iy/SUB, θ_k)`` free?"""
        k %= self.fp.K
        key = (ix, iy, k)
        got = self._memo.get(key)
        if got is not None:
            return got
        cx, px = divmod(ix, SUB)
        cy, py = divmod(iy, SUB)
        if not (0 <= cx < self.w and 0 <= cy < self.h):
            self._memo[key] = False
            return False
        dk = (px, py, k)
        deltas = self._deltas.get(dk)
        if deltas is None:
            off = self.fp.offsets(px, py, k)
            deltas = off[:, 0] * self._pw + off[:, 1]
            self._deltas[dk] = deltas
        base = (cy + self.pad) * self._pw + cx + self.pad
        ok = not self._flat[base + deltas].any()
        self._memo[key] = ok
        return ok

    def pose_free(self, x: float, y: float, theta_deg: float) -> bool:
        """Is the grown footprint at an arbitrary pose free?"""
        off, cy, cx = self.fp.offsets_at(x, y, theta_deg)
        r = cy + self.pad + off[:, 0]
        c = cx + self.pad + off[:, 1]
        if (r.min() < 0 or c.min() < 0 or r.max() >= self.blocked_p.shape[0]
                or c.max() >= self.blocked_p.shape[1]):
            return False
        return not self.blocked_p[r, c].any()

    # -- configuration space ------------------------------------------------------------------
    def _fits(self, px: int, py: int, k: int, region=None) -> np.ndarray:
        """Cells where the robot fits at phase ``(px, py)`` and heading ``k`` (vectorised)."""
        off = self.fp.offsets(px, py, k)
        hit = np.zeros((self.h, self.w), dtype=bool)
        b = self.blocked_p
        p = self.pad
        for dr, dc in off:
            hit |= b[p + dr:p + dr + self.h, p + dc:p + dc + self.w]
        return ~hit & self.free

    @property
    def cfree(self) -> np.ndarray:
        """Cells where the robot fits in some heading and sub-cell offset."""
        if self._cfree is None:
            fits = np.zeros((self.h, self.w), dtype=bool)
            for k in range(self.fp.K):
                fits |= self._fits(0, 0, k)
            # refine at the frontier: other sub-cell offsets, cell by cell, until stable
            checked = fits.copy()
            while True:
                grown = fits.copy()
                grown[1:] |= fits[:-1]
                grown[:-1] |= fits[1:]
                grown[:, 1:] |= fits[:, :-1]
                grown[:, :-1] |= fits[:, 1:]
                frontier = np.argwhere(grown & self.free & ~checked)
                if frontier.size == 0:
                    break
                checked[frontier[:, 0], frontier[:, 1]] = True
                ok = self._cells_fit(frontier)
                if not ok.any():
                    break
                fits[frontier[ok, 0], frontier[ok, 1]] = True
            self._cfree = fits
        return self._cfree

    def _cells_fit(self, cells: np.ndarray) -> np.ndarray:
        """For each cell ``(r, c)``: does the robot fit at some sub-cell offset and heading?"""
        base = (cells[:, 0] + self.pad) * self._pw + cells[:, 1] + self.pad
        ok = np.zeros(len(cells), dtype=bool)
        for py in range(SUB):
            for px in range(SUB):
                deltas = [self.fp.offsets(px, py, k) for k in range(self.fp.K)]
                width = max(len(d) for d in deltas)
                table = np.zeros((self.fp.K, width), dtype=np.int64)  # pad with the centre
                for k, d in enumerate(deltas):
                    table[k, :len(d)] = d[:, 0] * self._pw + d[:, 1]
                todo = np.flatnonzero(~ok)
                if todo.size == 0:
                    return ok
                for lo in range(0, todo.size, 256):
                    sel = todo[lo:lo + 256]
                    hit = self._flat[base[sel, None, None] + table[None, :, :]].any(axis=2)
                    ok[sel] |= ~hit.all(axis=1)
        return ok

    # -- following ------------------------------------------------------------------------
    def free_headings(self, ix: int, iy: int) -> list[int]:
        return [k for k in range(self.fp.K) if self.lattice_free(ix, iy, k)]

    def _bitmap_bounds(self, ix: int, iy: int, k: int) -> tuple[float, float]:
        """The seed's rotation bounds (degrees clockwise, anticlockwise) at this pose."""
        shape = self.fp.shape
        if shape.kind == "rectangle":
            b, a = shape.length / 2.0, shape.width / 2.0
        else:
            b, a = self.fp.radius, 0.0
        r = int(round(iy / SUB))
        c = int(round(ix / SUB))
        rb = rotation_bounds(~self.free, (r, c), self.fp.theta(k), b, a)
        return rb.clockwise, rb.anticlockwise

    def follow(self, start: tuple[float, float, float | None], cells: list[tuple[int, int]],
               goal: tuple[int, int], *, guide: np.ndarray | None = None,
               max_iter: int | None = None) -> FollowResult:
        """Follow the global cell path ``cells`` from ``start`` to ``goal`` with 3-DOF poses."""
        from .descent import NO_FEASIBLE_POSE, REACHED, STUCK

        fp = self.fp
        sx, sy, st = start
        poses: list[tuple[float, float, float]] = []
        if st is None:
            first = cells[min(3, len(cells) - 1)]
            st = math.degrees(math.atan2(-(first[0] - sy), first[1] - sx)) if len(cells) > 1 \
                else 0.0
            cand = [st + d for d in sorted(np.arange(0.0, 360.0, 360.0 / fp.K),
                                           key=lambda a: min(a, 360 - a))]
            ok = [t for t in cand if self.pose_free(sx, sy, t)]
            if not ok:
                return FollowResult(NO_FEASIBLE_POSE, np.array([sx]), np.array([sy]),
                                    np.array([st]))
            st = ok[0]
        elif not self.pose_free(sx, sy, st):
            return FollowResult(NO_FEASIBLE_POSE, np.array([sx]), np.array([sy]),
                                np.array([st]))
        poses.append((sx, sy, st))
        # onto the lattice: the nearest lattice pose that is free (a motion of at most
        # STEP/2 in position and half a heading step, covered by the margin)
        ix, iy = int(round(sx * SUB)), int(round(sy * SUB))
        k = fp.heading_index(st)
        if not self.lattice_free(ix, iy, k):
            found = None
            for dx in (0, 1, -1):
                for dy in (0, 1, -1):
                    for dk in (0, 1, -1):
                        jx, jy = int(math.floor(sx * SUB)) + dx, int(math.floor(sy * SUB)) + dy
                        if (abs(jx / SUB - sx) <= 0.5 / SUB + 1e-9 and abs(jy / SUB - sy)
                                <= 0.5 / SUB + 1e-9 and self.lattice_free(jx, jy, k + dk)):
                            found = (jx, jy, k + dk)
                            break
                    if found:
                        break
                if found:
                    break
            if found is None:
                return FollowResult(NO_FEASIBLE_POSE, np.array([sx]), np.array([sy]),
                                    np.array([st]))
            ix, iy, k = found
        k %= fp.K
        lattice: list[tuple[int, int, int]] = [(ix, iy, k)]
        res = FollowResult(REACHED, np.zeros(0), np.zeros(0), np.zeros(0))
        path_idx = {c: i for i, c in enumerate(cells)}
        progress = 0
        gx, gy = goal[1] * SUB, goal[0] * SUB
        limit = max_iter or 40 * SUB * (len(cells) + 10)
        stall = 0
        best_progress = 0
        it = 0
        while (int(round(iy / SUB)), int(round(ix / SUB))) != goal:
            it += 1
            if it > limit:
                res.status = STUCK
                break
            cell = (int(round(iy / SUB)), int(round(ix / SUB)))
            if cell in path_idx:
                progress = max(progress, path_idx[cell])
            look = min(progress + 3, len(cells) - 1)
            ty, tx = cells[look][0] * SUB, cells[look][1] * SUB
            if progress > best_progress:
                best_progress = progress
                stall = 0
            else:
                stall += 1
            step = None
            if stall < 6 * SUB:
                step = self._greedy_step(ix, iy, k, tx, ty, res)
            if step is None:
                # the seed's follow is stuck: search the (x, y, θ) lattice
                res.searches += 1
                target_idx = min(progress + 12, len(cells) - 1)
                seq = self._search(ix, iy, k, cells, target_idx, res)
                if seq is None:
                    seq = self._search(ix, iy, k, cells, len(cells) - 1, res, wide=True)
                if seq is None:
                    res.status = STUCK
                    break
                lattice.extend(seq)
                ix, iy, k = seq[-1]
                stall = 0
                cell = (int(round(iy / SUB)), int(round(ix / SUB)))
                progress = max(progress, path_idx.get(cell, progress))
                best_progress = progress
                continue
            lattice.extend(step)
            ix, iy, k = step[-1]
        del gx, gy
        out = poses + [(a / SUB, b / SUB, fp.theta(c)) for a, b, c in lattice]
        out = _compress(out)
        res.x = np.array([p[0] for p in out])
        res.y = np.array([p[1] for p in out])
        res.theta = np.array([p[2] for p in out])
        return res

    def _greedy_step(self, ix, iy, k, tx, ty, res) -> list[tuple[int, int, int]] | None:
        """Turn toward the target (within the bitmap bounds) and take one lattice step."""
        fp = self.fp
        dist = math.hypot(tx - ix, ty - iy)
        if dist < 1e-9:
            return None
        want = math.degrees(math.atan2(-(ty - iy), tx - ix))
        # the robot may drive forwards or backwards: turn toward the nearer of the two
        cur = fp.theta(k)
        best_dk = None
        for w in (want, want + 180.0):
            d = (w - cur + 180.0) % 360.0 - 180.0
            dk = int(round(d * fp.K / 360.0))
            if best_dk is None or abs(dk) < abs(best_dk):
                best_dk = dk
        seq: list[tuple[int, int, int]] = []
        if best_dk:
            cw, ccw = self._bitmap_bounds(ix, iy, k)
            limit_deg = ccw if best_dk > 0 else cw
            allowed = int(math.floor(limit_deg * fp.K / 360.0)) if math.isfinite(limit_deg) \
                else abs(best_dk)
            n = min(abs(best_dk), max(allowed, 0))
            if n < abs(best_dk):
                res.bitmap_limited += 1
            sgn = 1 if best_dk > 0 else -1
            kk = k
            for _ in range(n):
                if not self.lattice_free(ix, iy, kk + sgn):
                    break
                kk = (kk + sgn) % fp.K
                seq.append((ix, iy, kk))
            k = kk
        # one translation step that brings the robot closer to the target
        moves = sorted(((dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy),
                       key=lambda m: math.hypot(tx - ix - m[0], ty - iy - m[1]))
        for dx, dy in moves:
            if math.hypot(tx - ix - dx, ty - iy - dy) >= dist:
                break
            if self.lattice_free(ix + dx, iy + dy, k):
                seq.append((ix + dx, iy + dy, k))
                return seq
        # blocked: try other headings (small turns first) that open a closer step
        for dk in sorted(range(-fp.K // 4, fp.K // 4 + 1), key=abs):
            if dk == 0:
                continue
            sgn = 1 if dk > 0 else -1
            kk, ok, turn = k, True, []
            for _ in range(abs(dk)):
                if not self.lattice_free(ix, iy, kk + sgn):
                    ok = False
                    break
                kk = (kk + sgn) % fp.K
                turn.append((ix, iy, kk))
            if not ok:
                continue
            for dx, dy in moves:
                if math.hypot(tx - ix - dx, ty - iy - dy) >= dist:
                    break
                if self.lattice_free(ix + dx, iy + dy, kk):
                    return seq + turn + [(ix + dx, iy + dy, kk)]
        return None

    def _search(self, ix, iy, k, cells, target_idx, res, wide=False):
        """A* on the (x, y, θ) lattice from the current pose to the cell ``cells[target_idx]``.

        Translations cost their length, a rotation step the arc its farthest
        point travels; the heuristic is the straight-line distance (admissible).
        The search stays in a window around the path between here and the
        target, so it is local and bounded.
        """
        fp = self.fp
        tr, tc = cells[target_idx]
        here = (int(round(iy / SUB)), int(round(ix / SUB)))
        span = cells[max(0, target_idx - 40):target_idx + 1] + [here]
        pad = int(math.ceil(fp.radius)) + (12 if wide else 5)
        r0 = max(min(r for r, _ in span) - pad, 0)
        r1 = min(max(r for r, _ in span) + pad, self.h - 1)
        c0 = max(min(c for _, c in span) - pad, 0)
        c1 = min(max(c for _, c in span) + pad, self.w - 1)
        if wide:
            r0, r1, c0, c1 = 0, self.h - 1, 0, self.w - 1
        rot_cost = 2 * math.pi * fp.radius / fp.K * 0.5
        start = (ix, iy, k)
        goal_x, goal_y = tc * SUB, tr * SUB
        frontier = [(math.hypot(goal_x - ix, goal_y - iy) / SUB, 0.0, start)]
        came: dict = {start: None}
        cost = {start: 0.0}
        budget = SEARCH_BUDGET * (3 if wide else 1)
        found = None
        n = 0
        while frontier and n < budget:
            _, g, s = heapq.heappop(frontier)
            if g > cost[s] + 1e-12:
                continue
            n += 1
            sx, sy, sk = s
            if (int(round(sy / SUB)), int(round(sx / SUB))) == (tr, tc):
                found = s
                break
            for dx, dy, dk, step in _LATTICE_MOVES:
                nx, ny, nk = sx + dx, sy + dy, (sk + dk) % fp.K
                if not (c0 * SUB <= nx <= c1 * SUB and r0 * SUB <= ny <= r1 * SUB):
                    continue
                nxt = (nx, ny, nk)
                ng = g + (step / SUB if dk == 0 else rot_cost)
                if ng < cost.get(nxt, math.inf) - 1e-12:
                    if not self.lattice_free(nx, ny, nk):
                        cost[nxt] = -1.0  # blocked: never better
                        continue
                    cost[nxt] = ng
                    came[nxt] = s
                    hx = math.hypot(goal_x - nx, goal_y - ny) / SUB
                    heapq.heappush(frontier, (ng + hx, ng, nxt))
        res.expansions += n
        if found is None:
            return None
        seq = []
        s = found
        while s is not None and s != start:
            seq.append(s)
            s = came[s]
        seq.reverse()
        return seq


_SQ2 = math.sqrt(2.0)
_LATTICE_MOVES = [(1, 0, 0, 1.0), (-1, 0, 0, 1.0), (0, 1, 0, 1.0), (0, -1, 0, 1.0),
                  (1, 1, 0, _SQ2), (1, -1, 0, _SQ2), (-1, 1, 0, _SQ2), (-1, -1, 0, _SQ2),
                  (0, 0, 1, 0.0), (0, 0, -1, 0.0)]


def _compress(poses: list[tuple[float, float, float]]) -> list[tuple[float, float, float]]:
    """Merge runs of equal translation steps at one heading, and runs of same-way turns."""
    if len(poses) < 3:
        return poses
    out = [poses[0], poses[1]]
    for p in poses[2:]:
        a, b = out[-2], out[-1]
        d1 = (b[0] - a[0], b[1] - a[1], _ang(b[2] - a[2]))
        d2 = (p[0] - b[0], p[1] - b[1], _ang(p[2] - b[2]))
        same_translation = (d1[2] == 0 and d2[2] == 0 and abs(d1[0] * d2[1] - d1[1] * d2[0])
                            < 1e-12 and d1[0] * d2[0] + d1[1] * d2[1] > 0)
        same_turn = (d1[0] == d1[1] == d2[0] == d2[1] == 0 and d1[2] * d2[2] > 0
                     and abs(_ang(p[2] - a[2])) < 90.0 and abs(d1[2]) + abs(d2[2]) < 90.0)
        if same_translation or same_turn:
            out[-1] = p
        else:
            out.append(p)
    return out


def _ang(d: float) -> float:
    return (d + 180.0) % 360.0 - 180.0


def footprint_clearance(free: np.ndarray, outline: np.ndarray, x, y, theta,
                        reach: float = 6.0) -> float:
    """Smallest distance (cells) from the footprint, over all poses, to an occupied square.

    Exact for each pose: the distance between a polygon and a square is the
    smallest vertex-to-edge distance between them (0 when they meet).  Only
    occupied cells within ``reach`` of the footprint are considered; beyond
    that the clearance is reported as ``reach``.
    """
    h, w = free.shape
    blocked = np.pad(~free, 1, constant_values=True)
    best = reach
    for px, py, pt in zip(x, y, theta, strict=True):
        poly = polygon_at(outline, px, py, pt)
        lo = np.floor(poly.min(axis=0) - reach).astype(int)
        hi = np.ceil(poly.max(axis=0) + reach).astype(int)
        c0, r0 = max(lo[0], -1), max(lo[1], -1)
        c1, r1 = min(hi[0], w), min(hi[1], h)
        sub = blocked[r0 + 1:r1 + 2, c0 + 1:c1 + 2]
        rr, cc = np.nonzero(sub)
        if rr.size == 0:
            continue
        by = (rr + r0).astype(float)
        bx = (cc + c0).astype(float)
        d = _poly_square_distance(poly, bx, by)
        best = min(best, float(d.min()))
        if best <= 0.0:
            return 0.0
    return best


def _poly_square_distance(poly: np.ndarray, bx: np.ndarray, by: np.ndarray) -> np.ndarray:
    """Distance from a polygon to each unit square centred at ``(bx, by)``."""
    n = len(poly)
    d = np.full(bx.size, np.inf)
    # polygon vertices to squares
    for vx, vy in poly:
        ex = np.maximum(np.abs(vx - bx) - 0.5, 0.0)
        ey = np.maximum(np.abs(vy - by) - 0.5, 0.0)
        d = np.minimum(d, np.hypot(ex, ey))
    # square corners to polygon edges
    corners = [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)]
    for i in range(n):
        ax, ay = poly[i]
        qx, qy = poly[(i + 1) % n]
        ux, uy = qx - ax, qy - ay
        ll = ux * ux + uy * uy
        for ox, oy in corners:
            px_, py_ = bx + ox, by + oy
            t = np.clip(((px_ - ax) * ux + (py_ - ay) * uy) / ll, 0.0, 1.0)
            d = np.minimum(d, np.hypot(px_ - (ax + t * ux), py_ - (ay + t * uy)))
    # overlap: a square centre inside the polygon, or touching (distance 0 already)
    d[_inside(poly, bx, by)] = 0.0
    return d


def _inside(poly: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Even-odd rule: which points ``(x, y)`` lie inside the polygon."""
    inside = np.zeros(x.size, dtype=bool)
    n = len(poly)
    for i in range(n):
        x1, y1 = poly[i]
        x2, y2 = poly[(i + 1) % n]
        if y1 != y2:
            crosses = (y1 > y) != (y2 > y)
            xc = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
            inside ^= crosses & (xc > x)
    return inside
