"""The seed's follow of the global path with 3-DOF poses (seed §7).

Along the global path from the configuration-space potential, the robot turns
toward its direction of motion within the bitmap technique's rotation bounds
(Eq. 28-38, :func:`fluidplan.core.bitmap.rotation_bounds`) and the exact pose
checks, then steps; where it cannot, a lattice search takes over
(:mod:`.search`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..bitmap import rotation_bounds
from ..grid import wrap_degrees
from ..path import Status
from .cspace import ConfigurationSpace, lattice_cell
from .search import SearchWindow, lattice_search

__all__ = ["FollowResult", "PoseFollower", "compress"]


@dataclass
class FollowResult:
    """The lattice poses of a follow, how it ended, and what it took."""

    status: Status
    poses: list[tuple[int, int, int]] = field(default_factory=list)
    searches: int = 0
    bitmap_limited: int = 0
    expansions: int = 0


class PoseFollower:
    """Follows a global cell path with lattice poses of one shape on one map."""

    def __init__(self, cs: ConfigurationSpace) -> None:
        self.cs = cs
        self.fp = cs.fp
        self.free = cs.free
        self.lattice_free = cs.lattice_free
        self.pose_free = cs.pose_free

    def _bitmap_bounds(self, ix: int, iy: int, k: int) -> tuple[float, float]:
        """The seed's rotation bounds (degrees clockwise, anticlockwise) at this pose."""
        shape = self.fp.shape
        sub = self.fp.sub
        if shape.kind == "rectangle":
            b, a = shape.length / 2.0, shape.width / 2.0
        else:
            b, a = self.fp.radius, 0.0
        r, c = lattice_cell(ix, iy, sub)
        rb = rotation_bounds(~self.free, (r, c), self.fp.theta(k), b, a)
        return rb.clockwise, rb.anticlockwise

    def follow(self, start: tuple[int, int, int], cells: list[tuple[int, int]],
               *, max_iter: int | None = None) -> FollowResult:
        """Follow the global cell path ``cells`` from the lattice pose ``start`` to its last cell.

        ``poses`` are the lattice poses after ``start``; the status is
        :attr:`Status.STUCK` when the follow and its local repairs give up.
        """
        fp = self.fp
        sub = fp.sub
        ix, iy, k = start
        goal = cells[-1]
        lattice: list[tuple[int, int, int]] = []
        res = FollowResult(Status.REACHED)
        path_idx = {c: i for i, c in enumerate(cells)}
        progress = 0
        limit = max_iter or 40 * sub * (len(cells) + 10)
        stall = 0
        best_progress = 0
        it = 0
        while lattice_cell(ix, iy, sub) != goal:
            it += 1
            if it > limit:
                res.status = Status.STUCK
                break
            cell = lattice_cell(ix, iy, sub)
            if cell in path_idx:
                progress = max(progress, path_idx[cell])
            look = min(progress + 3, len(cells) - 1)
            ty, tx = cells[look][0] * sub, cells[look][1] * sub
            if progress > best_progress:
                best_progress = progress
                stall = 0
            else:
                stall += 1
            step = None
            if stall < 6 * sub:
                step = self._greedy_step(ix, iy, k, tx, ty, res)
            if step is None:
                # the seed's follow is stuck: search the (x, y, θ) lattice nearby
                res.searches += 1
                target_idx = min(progress + 12, len(cells) - 1)
                seq, n = lattice_search(self.cs, (ix, iy, k), cells, target_idx,
                                        SearchWindow.local(fp.radius))
                res.expansions += n
                if seq is None:
                    res.status = Status.STUCK
                    break
                lattice.extend(seq)
                ix, iy, k = seq[-1]
                stall = 0
                cell = lattice_cell(ix, iy, sub)
                progress = max(progress, path_idx.get(cell, progress))
                best_progress = progress
                continue
            lattice.extend(step)
            ix, iy, k = step[-1]
        res.poses = lattice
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
            d = wrap_degrees(w - cur)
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


def compress(poses: list[tuple[float, float, float]]) -> list[tuple[float, float, float]]:
    """Merge runs of equal translation steps at one heading, and runs of same-way turns."""
    if len(poses) < 3:
        return poses
    out = [poses[0], poses[1]]
    for p in poses[2:]:
        a, b = out[-2], out[-1]
        d1 = (b[0] - a[0], b[1] - a[1], _wrap(b[2] - a[2]))
        d2 = (p[0] - b[0], p[1] - b[1], _wrap(p[2] - b[2]))
        same_translation = (d1[2] == 0 and d2[2] == 0 and abs(d1[0] * d2[1] - d1[1] * d2[0])
                            < 1e-12 and d1[0] * d2[0] + d1[1] * d2[1] > 0)
        same_turn = (d1[0] == d1[1] == d2[0] == d2[1] == 0 and d1[2] * d2[2] > 0
                     and abs(_wrap(p[2] - a[2])) < 90.0 and abs(d1[2]) + abs(d2[2]) < 90.0)
        if same_translation or same_turn:
            out[-1] = p
        else:
            out.append(p)
    return out


def _wrap(d: float) -> float:
    return wrap_degrees(d)
