"""Pulling traced paths taut, and spacing their poses.

A traced path is *tightened* by removing vertices while the straight segment
that replaces them touches no blocked cell (and keeps the clearance asked,
:class:`Keep`): the path is pulled taut inside its own corridor and keeps its
homotopy.  Its vertices may then be *relaxed* off the cell centres toward the
line between their neighbours, the way a string pulled taut wraps round the
corners.  Every kept segment is a valid straight motion
(:func:`fluidplan.core.collision.segments_valid`, and
:meth:`~fluidplan.core.clearance.ClearanceMap.segments_clear`), so the path
stays valid.  What a segment keeps carries :data:`MARGIN` for the rounding of
paths.csv, except a *tight* one of a disc's lattice route, which keeps the
radius closed with both ends written as they are (:class:`Keep`).

Paths to one goal share their ways there, and what happens to a vertex depends
on its own path alone: a batch checks each distinct segment, and moves and
centres each distinct vertex, once (:func:`_distinct`).  Each path gets what it
gets alone; 300 starts on a 1024² maze try about 11 times fewer distinct
segments than segments.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..clearance import ClearanceMap
from ..collision import BlockedFeatures, segments_valid
from ..grid import wrap_degrees
from ..path import POSE_DECIMALS

__all__ = ["Keep", "tighten", "centre", "resample", "resample_poses", "tight_segments"]


@dataclass(frozen=True, eq=False)
class Keep:
    """The clearance every segment of a path keeps while it is pulled taut (cells).

    More than ``floor`` always (a disc robot's radius; at 0 the strict rule of
    :func:`~fluidplan.core.collision.segments_valid`: no touching), and at least
    ``min(prefer, what the traced path had there)``: tightening never brings a
    path nearer a wall than its route kept, up to the preferred clearance.

    "More than" is ``floor + MARGIN``, so that the path keeps the floor once paths.csv has
    rounded its vertices.  With ``exact`` (a disc's route over the half-cell lattice, whose
    points paths.csv writes as they are), a segment of the traced path that keeps the
    floor but not ``floor + MARGIN`` -- through a passage exactly twice the radius wide --
    and whose two ends are on paths.csv's lattice is *tight*: it keeps the floor itself
    (closed, to :data:`~fluidplan.core.collision.EPS`), and every segment made from it
    keeps its ends on that lattice (a vertex of a tight segment moves only to rounded
    points; a joined segment with an end off it goes back to ``floor + MARGIN``; a tight
    corner is not rounded).  What such a path keeps as written is then what was checked.
    """

    cmap: ClearanceMap
    floor: float = 0.0
    prefer: float = 0.0
    exact: bool = False

    @property
    def loose(self) -> float:
        """What a segment keeps when it is not tight: ``floor + MARGIN``."""
        return self.floor + MARGIN


def _written(p: np.ndarray) -> np.ndarray:
    """Which points ``(n, 2)`` paths.csv writes as they are (on its decimals' lattice)."""
    return (np.round(p, POSE_DECIMALS) == p).all(axis=1)


def _tight(keep: Keep | None, need: np.ndarray) -> np.ndarray:
    """Which needs are tight (below ``floor + MARGIN``: only with ``keep.exact``)."""
    if keep is None or not keep.exact:
        return np.zeros(need.shape, dtype=bool)
    return need < keep.loose


def _needs(keep: Keep | None, cat: np.ndarray, last: np.ndarray) -> np.ndarray:
    """The clearance each segment (vertex i to i + 1) must keep; 0 after a path's last vertex."""
    need = np.zeros(cat.shape[0])
    if keep is None:
        return need
    seg = np.flatnonzero(~last)
    need[seg] = keep.loose
    exact = keep.exact and keep.floor > 0
    if keep.prefer > 0 or exact:
        a, b = cat[seg], cat[seg + 1]
        cap = max(keep.prefer, keep.loose) if exact else keep.prefer
        had = keep.cmap.segment_clearance(a[:, 0], a[:, 1], b[:, 0], b[:, 1], cap=cap)
        if keep.prefer > 0:
            need[seg] = np.maximum(np.minimum(had, keep.prefer), need[seg])
        if exact:
            tight = (had < keep.loose) & _written(a) & _written(b)
            need[seg[tight]] = keep.floor
    return need


def _valid(obstacles: BlockedFeatures, keep: Keep | None, a: np.ndarray, b: np.ndarray,
           need: np.ndarray) -> np.ndarray:
    """Which segments ``a -> b`` are valid motions keeping ``need`` (exact; ``need`` > 0
    whenever ``keep`` is given, which implies touching nothing).

    Paths to one goal share their ways to it, and a vertex's move depends on its own path
    alone, so many paths try the very same segment: each distinct one is checked once.
    """
    n = a.shape[0]
    key = np.empty((n, 5))
    key[:, :2], key[:, 2:4], key[:, 4] = a, b, need
    got = _distinct(key)
    if got is None:
        return _check(obstacles, keep, a, b, need)
    first, inv = got
    return _check(obstacles, keep, a[first], b[first], need[first])[inv]


#: Fewer rows than this go straight through; so does a batch with more than this share of
#: distinct rows (the sort would not pay).
_DEDUP_MIN = 64
_DEDUP_SHARE = 0.8
#: Odd 64-bit constants mixing a row's columns into one hash.
_MIX = np.array([0x9E3779B97F4A7C15, 0xBF58476D1CE4E5B9, 0x94D049BB133111EB,
                 0xD6E8FEB86659FD93, 0xA0761D6478BD642F, 0xE7037ED1A0B428DB,
                 0x8EBC6AF09C88C6E3, 0x589965CC75374CC3, 0x1D8E4E27C47D124F,
                 0xC2B2AE3D27D4EB4F], dtype=np.uint64)


def _distinct(key: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The distinct rows of a float array ``(n, m)``, ``m <= 10``, bit for bit: ``(first,
    inv)`` with ``key[first][inv]`` equal to ``key``, or ``None`` when there are few rows or
    most are distinct.  Rows are hashed to one 64-bit word and sorted; rows whose hashes
    clash by chance (odds of about ``n² 2⁻⁶⁴``) stay rows of their own."""
    n, m = key.shape
    if n < _DEDUP_MIN:
        return None
    bits = np.ascontiguousarray(key).view(np.uint64)
    h = bits[:, 0] * _MIX[0]
    for j in range(1, m):
        h ^= (bits[:, j] + _MIX[j]) * _MIX[(j + 5) % _MIX.size]
        h ^= h >> np.uint64(29)
    _, first, inv = np.unique(h, return_index=True, return_inverse=True)
    if first.size > _DEDUP_SHARE * n:
        return None
    inv = inv.reshape(-1)
    clash = np.flatnonzero((bits != bits[first[inv]]).any(axis=1))
    if clash.size:                                          # odds of about n² 2⁻⁶⁴
        inv = inv.copy()
        inv[clash] = first.size + np.arange(clash.size)
        first = np.concatenate([first, clash])
    return first, inv


def _check(obstacles, keep, a, b, need) -> np.ndarray:
    if keep is None:
        return segments_valid(obstacles, a[:, 0], a[:, 1], b[:, 0], b[:, 1])
    return keep.cmap.segments_clear(a[:, 0], a[:, 1], b[:, 0], b[:, 1], need)


def _both_valid(obstacles, keep, a, q, b, need_aq, need_qb) -> np.ndarray:
    """Which vertices ``q`` leave both segments ``a -> q`` and ``q -> b`` valid: ``q -> b``
    is checked only where ``a -> q`` passed (most tried moves fail, on one side or both)."""
    ok = _valid(obstacles, keep, a, q, need_aq)
    rest = np.flatnonzero(ok)
    if rest.size:
        ok[rest] = _valid(obstacles, keep, q[rest], b[rest], need_qb[rest])
    return ok


#: How much more than the floor every segment a tightening makes keeps (cells): the floor
#: itself is touching, and a path is written with its col, row rounded to 3 decimals (up to
#: 7.1e-4 cells off), so what it keeps must survive that as written.
MARGIN = 2e-3


def tighten(obstacles: BlockedFeatures, xs: list[np.ndarray], ys: list[np.ndarray],
            keep: Keep | None = None, *, relax: bool = False
            ) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Pull every path taut inside its corridor by removing vertices (and moving them).

    Repeatedly, for alternating interior vertices of every path at once, the
    vertex is dropped when the segment joining its neighbours is a valid
    motion that keeps what ``keep`` asks.  With ``relax``, the vertices left
    are then moved toward the straight line between their neighbours as far as
    both segments stay valid (a string pulled taut round the corners, off the
    cell centres), and dropped again where that makes them redundant.  The end
    points never move; the path stays valid and keeps its homotopy.
    """
    if not xs:
        return [], []
    parts = [_drop_collinear(np.stack([x, y], axis=1)) for x, y in zip(xs, ys, strict=True)]
    lens = np.array([p.shape[0] for p in parts])
    cat = np.concatenate(parts, axis=0)
    pid = np.repeat(np.arange(len(parts)), lens)
    last = np.concatenate([pid[1:] != pid[:-1], [True]])
    need = _needs(keep, cat, last)
    cat, pid, need = _remove(obstacles, keep, cat, pid, need)
    if relax:
        cat = _relax(obstacles, keep, cat, pid, need)
        cat, pid, need = _remove(obstacles, keep, cat, pid, need)
        if keep is not None:
            cat, pid, need, arc = _wrap_corners(obstacles, keep, cat, pid, need)
            cat, pid, need = _round_corners(obstacles, keep, cat, pid, need, arc)
            cat, pid, need = _drop_repeats(cat, pid, need)
    bounds = np.concatenate([[0], np.cumsum(np.bincount(pid, minlength=len(parts)))])
    return ([cat[bounds[i]:bounds[i + 1], 0].copy() for i in range(len(parts))],
            [cat[bounds[i]:bounds[i + 1], 1].copy() for i in range(len(parts))])


#: Centring: the offsets (cells) a vertex of a traced path may move by, in 8 directions.
_CENTRE_STEPS = (0.5, 0.25)


def centre(keep: Keep, xs: list[np.ndarray], ys: list[np.ndarray]
           ) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Move the inner vertices of cell-centre paths off the centres to more clearance.

    A passage's middle often lies between two rows of cell centres (a corridor
    an even number of cells wide); a route through centres then keeps half a
    cell less than the passage allows.  Each inner vertex nearer a wall than
    ``keep.prefer`` moves by up to half a cell to the point of the most clearance
    (up to ``prefer``) among 16 nearby offsets, where both its segments stay
    valid; what the path keeps after that is what tightening keeps.
    """
    if not xs or keep.prefer <= 0:
        return xs, ys
    cmap = keep.cmap
    sizes = [x.size for x in xs]
    x = np.concatenate(xs).astype(np.float64)
    y = np.concatenate(ys).astype(np.float64)
    pid = np.repeat(np.arange(len(xs)), sizes)
    first, last, _ = _ends(pid)
    inner = np.flatnonzero(~first & ~last)
    # where a vertex goes depends on its place alone: paths that share a cell move it once
    got = _distinct(np.stack([x[inner], y[inner]], axis=1))
    u, inv = (inner, None) if got is None else (inner[got[0]], got[1])
    here = cmap.points(x[u], y[u])
    bx, by = x[u].copy(), y[u].copy()
    low = np.flatnonzero(here < keep.prefer)
    if low.size:
        best = np.minimum(here[low], keep.prefer)
        lx, ly = bx[low], by[low]
        cx, cy = lx.copy(), ly.copy()
        angles = np.arange(8) * (np.pi / 4)
        for step in _CENTRE_STEPS:
            for ang in angles:
                qx = lx + step * np.cos(ang)
                qy = ly + step * np.sin(ang)
                gain = np.minimum(cmap.points(qx, qy), keep.prefer)
                better = gain > best + 1e-9
                cx, cy, best = np.where(better, qx, cx), np.where(better, qy, cy), \
                    np.where(better, gain, best)
        bx[low], by[low] = cx, cy
    if inv is not None:
        bx, by = bx[inv], by[inv]
    v = inner
    if v.size:
        moved = (bx != x[v]) | (by != y[v])
        v, bx, by = v[moved], bx[moved], by[moved]
        # a move must leave both segments valid; a vertex whose neighbour moved as well is
        # checked against the neighbour's new place
        nx, ny = x.copy(), y.copy()
        nx[v], ny[v] = bx, by
        for _ in range(3):
            a = np.stack([nx[v - 1], ny[v - 1]], 1)
            q = np.stack([nx[v], ny[v]], 1)
            b = np.stack([nx[v + 1], ny[v + 1]], 1)
            floor = np.full(v.size, keep.floor + MARGIN)
            ok = _both_valid(keep.cmap.obstacles, keep, a, q, b, floor, floor)
            if ok.all():
                break
            nx[v[~ok]], ny[v[~ok]] = x[v[~ok]], y[v[~ok]]
            v = v[ok]
        x, y = nx, ny
    bounds = np.concatenate([[0], np.cumsum(sizes)])
    return ([x[bounds[i]:bounds[i + 1]] for i in range(len(xs))],
            [y[bounds[i]:bounds[i + 1]] for i in range(len(xs))])


def _ends(pid: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    first = np.concatenate([[True], pid[1:] != pid[:-1]])
    last = np.concatenate([pid[1:] != pid[:-1], [True]])
    local = np.arange(pid.size) - np.maximum.accumulate(np.where(first, np.arange(pid.size), 0))
    return first, last, local


def _remove(obstacles, keep, cat, pid, need):
    # a vertex whose test failed is not tried again until a neighbour of it goes
    stale = np.zeros(cat.shape[0], dtype=bool)
    parity = 0
    quiet_rounds = 0
    while quiet_rounds < 2 and cat.shape[0]:
        first, last, local = _ends(pid)
        cand = np.flatnonzero(~first & ~last & ((local % 2) == parity) & ~stale)
        removed = 0
        if cand.size:
            joined = np.minimum(need[cand - 1], need[cand])
            off = _tight(keep, joined) & ~(_written(cat[cand - 1]) & _written(cat[cand + 1]))
            if off.any():                         # a tight segment keeps its ends written
                joined[off] = keep.loose
            ok = _valid(obstacles, keep, cat[cand - 1], cat[cand + 1], joined)
            stale[cand[~ok]] = True
            removed = int(ok.sum())
            if removed:
                gone = cand[ok]
                need[gone - 1] = joined[ok]
                stale[gone - 1] = False
                stale[gone + 1] = False
                kept = np.ones(cat.shape[0], dtype=bool)
                kept[gone] = False
                cat, pid, stale, need = cat[kept], pid[kept], stale[kept], need[kept]
        quiet_rounds = quiet_rounds + 1 if removed == 0 else 0
        parity ^= 1
    return cat, pid, need


#: Relaxation: passes over the vertices, and bisections of each vertex's move.
_RELAX_PASSES = 20
_RELAX_BISECTIONS = 6


def _relax(obstacles, keep, cat, pid, need):
    """Move each interior vertex toward the chord of its neighbours, as far as both of its
    segments stay valid (the largest fraction found by bisection), alternate vertices at a
    time, until nothing moves.  A vertex is tried again only while it or a neighbour moved
    in the pass before (its own path alone decides: a batch gives what one by one gives).
    A vertex of a tight segment (:class:`Keep`) moves only to points paths.csv writes as
    they are."""
    cat = cat.copy()
    first, last, local = _ends(pid)
    inner = ~first & ~last
    live = inner.copy()
    tight = _tight(keep, need) & ~last         # a path's last vertex has no segment
    pinned = np.zeros(cat.shape[0], dtype=bool)
    pinned[1:] = tight[:-1]
    pinned |= tight
    for _ in range(_RELAX_PASSES):
        moved = np.zeros(cat.shape[0])
        for parity in (0, 1):
            every = np.flatnonzero(live & ((local % 2) == parity))
            if every.size == 0:
                continue
            # a vertex's move depends on its neighbours, its segments' needs and whether
            # it is pinned: paths that share the way there move it once
            key = np.empty((every.size, 9))
            key[:, 0:2], key[:, 2:4], key[:, 4:6] = cat[every - 1], cat[every], cat[every + 1]
            key[:, 6], key[:, 7], key[:, 8] = need[every - 1], need[every], pinned[every]
            got = _distinct(key)
            v, inv = (every, None) if got is None else (every[got[0]], got[1])
            step = np.zeros(v.size)
            if keep is not None:
                step = _snap(obstacles, keep, cat, v, need)
            a, p, b = cat[v - 1], cat[v], cat[v + 1]
            ab = b - a
            ll = (ab * ab).sum(axis=1)
            t = np.clip(((p - a) * ab).sum(axis=1) / np.where(ll > 0, ll, 1.0), 0.0, 1.0)
            target = a + t[:, None] * ab
            lo = np.zeros(v.size)                 # a fraction known to be valid
            hi = np.ones(v.size)                  # the fraction to try
            pin = pinned[v]
            act = np.arange(v.size)               # a vertex whose try passed is done
            for _k in range(_RELAX_BISECTIONS):
                q = _moved(p[act], hi[act], target[act], pin[act])
                ok = _both_valid(obstacles, keep, a[act], q, b[act], need[v[act] - 1],
                                 need[v[act]])
                lo[act[ok]] = hi[act[ok]]
                act = act[~ok]
                if not act.size:
                    break
                hi[act] = 0.5 * (lo[act] + hi[act])
            q = _moved(p, lo, target, pin)
            step = np.maximum(step, np.abs(q - p).max(axis=1))
            if inv is not None:
                q, step = q[inv], step[inv]
            cat[every] = q
            moved[every] = step
        went = moved >= 1e-3
        live = inner & (went | np.r_[False, went[:-1]] | np.r_[went[1:], False])
        if not live.any():
            break
    return cat


def _moved(p, frac, target, pin):
    """``p`` moved by ``frac`` toward ``target``, rounded to paths.csv's lattice where
    ``pin`` (a vertex of a tight segment; ``frac = 0`` leaves it where it is)."""
    q = p + frac[:, None] * (target - p)
    if pin.any():
        q[pin] = np.round(q[pin], POSE_DECIMALS)
    return q


#: Corner rounding: rounds of chamfering, bisections of each chamfer, and the least clearance
#: (cells) a corner must keep for it to be rounded (below it the arc is too small to matter).
_ROUND_ROUNDS = 3
_ROUND_BISECTIONS = 8
_ROUND_MIN_CLEARANCE = 0.05
#: Only turns of more than 3 degrees are rounded (cos of the angle at the vertex, 177 deg).
_ROUND_COS = float(np.cos(np.radians(177.0)))


def _round_corners(obstacles, keep, cat, pid, need, skip=None):
    """Cut each corner that keeps a clearance ``c`` by the longest valid chamfer, in rounds.

    A path kept ``c`` from a wall corner is taut along an arc of radius ``c``
    round it, which a single vertex can only circumscribe: at a 90 degree turn
    that costs (2 - pi/2) c, 5% of the path in a 3-wide maze for a disc of radius
    1.  Each round replaces every such vertex ``V`` (neighbours ``P``, ``N``) by
    ``V + s (P - V)/|P - V|`` and ``V + s (N - V)/|N - V|``, with the largest
    ``s`` (up to half of either segment) whose joining segment keeps the lesser
    clearance of the two.  Three rounds leave about 0.02 c of that loss at a
    90 degree turn.  Only turns of more than 3 degrees are cut.  The new vertices
    lie on valid segments and each chamfer is tested exactly: the path stays valid.
    At a corner of a tight segment (:class:`Keep`) the new vertices are rounded to
    paths.csv's lattice and the three segments they make are tested instead.  Vertices
    in ``skip`` (on an arc :func:`_wrap_corners` drew) are left as they are.
    """
    skip = np.zeros(cat.shape[0], dtype=bool) if skip is None else skip
    for _ in range(_ROUND_ROUNDS):
        first, last, _local = _ends(pid)
        v = np.flatnonzero(~first & ~last & ~skip)
        if v.size == 0:
            break
        want = np.minimum(need[v - 1], need[v])
        a, p, b = cat[v - 1], cat[v], cat[v + 1]
        ua, ub = a - p, b - p
        la, lb = np.hypot(*ua.T), np.hypot(*ub.T)
        cos = (ua * ub).sum(axis=1) / np.maximum(la * lb, 1e-300)
        v_ok = (want > _ROUND_MIN_CLEARANCE) & (la > 1e-6) & (lb > 1e-6) & (cos > _ROUND_COS)
        v, want, p = v[v_ok], want[v_ok], p[v_ok]
        if v.size == 0:
            break
        ua = ua[v_ok] / la[v_ok, None]
        ub = ub[v_ok] / lb[v_ok, None]
        # a corner of a tight segment: its chamfer's ends are rounded to paths.csv's lattice,
        # so they leave the two segments by a little, which are checked again as well
        pin = _tight(keep, need[v - 1]) | _tight(keep, need[v])
        ends = (cat[v - 1], cat[v + 1], need[v - 1], need[v])
        smax = 0.5 * np.minimum(la[v_ok], lb[v_ok])
        lo, hi = np.zeros(v.size), smax.copy()
        for _k in range(_ROUND_BISECTIONS):
            _q1, _q2, ok = _chamfer(obstacles, keep, p, ua, ub, hi, want, pin, ends)
            lo = np.where(ok, hi, lo)
            if ok.all():
                break
            hi = np.where(ok, hi, 0.5 * (lo + hi))
        cut = lo > 1e-3
        if not cut.any():
            break
        # the chamfers found (each ``lo`` > 0 was tested as it is: the same points again)
        q1, q2, _ok = _chamfer(obstacles, keep, p, ua, ub, lo, want, pin, ends, check=False)
        v, want, q1, q2 = v[cut], want[cut], q1[cut], q2[cut]
        # every cut vertex becomes two: q1 (segment to q2 keeps ``want``), then q2
        reps = np.ones(cat.shape[0], dtype=np.int64)
        reps[v] = 2
        at = np.cumsum(reps) - reps                       # where each old vertex lands
        new_cat = np.repeat(cat, reps, axis=0)
        new_pid = np.repeat(pid, reps)
        new_need = np.repeat(need, reps)
        new_cat[at[v]] = q1
        new_cat[at[v] + 1] = q2
        new_need[at[v]] = want
        new_need[at[v] + 1] = need[v]
        cat, pid, need, skip = new_cat, new_pid, new_need, np.repeat(skip, reps)
    return cat, pid, need


def _drop_repeats(cat, pid, need):
    """Remove every vertex equal to the one before it on its path (a segment of length 0,
    as chamfers meeting in the middle leave); what the next segment keeps stays."""
    rep = np.zeros(cat.shape[0], dtype=bool)
    rep[1:] = (pid[1:] == pid[:-1]) & (cat[1:] == cat[:-1]).all(axis=1)
    if not rep.any():
        return cat, pid, need
    i = np.flatnonzero(rep)
    need = need.copy()
    need[i - 1] = need[i]          # i - 1 now starts the segment i started
    kept = ~rep
    return cat[kept], pid[kept], need[kept]


def _chamfer(obstacles, keep, p, ua, ub, s, want, pin, ends, check: bool = True):
    """The chamfers ``p + s ua``, ``p + s ub`` of corners ``p``, and (``check``) whether each
    is valid (keeps ``want``; else None).  Those of a tight segment's corner (``pin``) are
    rounded to paths.csv's lattice, so they leave the corner's segments by a little: their
    segments from the previous vertex and to the next (``ends``: those vertices and what
    the segments keep) are checked again as well."""
    q1, q2 = p + s[:, None] * ua, p + s[:, None] * ub
    if pin.any():
        q1[pin] = np.round(q1[pin], POSE_DECIMALS)
        q2[pin] = np.round(q2[pin], POSE_DECIMALS)
    if not check:
        return q1, q2, None
    ok = _valid(obstacles, keep, q1, q2, want)
    if pin.any():
        a, b, need_a, need_b = ends
        k = np.flatnonzero(pin)
        ok[k] = _valid(obstacles, keep, np.concatenate([q1[k], a[k], q2[k]]),
                       np.concatenate([q2[k], q1[k], b[k]]),
                       np.concatenate([want[k], need_a[k], need_b[k]])
                       ).reshape(3, -1).all(axis=0)
    return q1, q2, ok


#: Corner wrapping: the most an arc's straight piece turns by (radians: the circumscribed
#: polygon's extra length is about ``r theta step² / 12``, 0.1% of ``r theta`` at 10 deg),
#: the rounds of reverting the corners whose pieces failed, and how far (cells, beyond the
#: clearance its segments keep) a wall corner may lie from a vertex's segments and still be
#: the corner the vertex bends at.
_WRAP_STEP = float(np.radians(10.0))
_WRAP_ROUNDS = 8
_WRAP_SLACK = 0.25
_WRAP_CANDIDATES = 6


def _left(ux: np.ndarray, uy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The left normal of direction ``u``."""
    return -uy, ux


def _tangents(kx, ky, r, s, a, b):
    """The common tangents from disc ``a`` to disc ``b`` (index arrays into the per-node
    centre ``k``, radius ``r`` and side ``s``): the unit direction of each and whether it
    exists.  A disc with ``s = +1`` is passed with its centre on the left (the path turns
    left round it), ``-1`` on the right; a point has ``r = 0``.  The tangent point on a disc
    is ``k - s r left(u)``: with ``e = s_b r_b - s_a r_a``, ``k_b - k_a = lam u + e left(u)``,
    so ``u`` is the direction of ``k_b - k_a`` turned by ``-atan2(e, lam)``."""
    dx, dy = kx[b] - kx[a], ky[b] - ky[a]
    e = s[b] * r[b] - s[a] * r[a]
    dd = dx * dx + dy * dy
    ok = dd > e * e + 1e-12
    lam = np.sqrt(np.where(ok, dd - e * e, 1.0))
    ang = np.arctan2(dy, dx) - np.arctan2(e, lam)
    return np.cos(ang), np.sin(ang), ok


def _wrap_corners(obstacles, keep, cat, pid, need):
    """Wrap every corner vertex round the wall corner it bends at, as a taut string does.

    A path that keeps ``c`` from the walls is taut along the common tangents of
    the discs of radius ``c`` round the convex wall corners it bends at, and
    along arcs of those discs (a string pulled round pegs); one vertex per
    corner can only circumscribe the arc, and chamfers (:func:`_round_corners`)
    leave each tangent where the vertex put it.  Here each inner vertex ``V``
    that bends at a corner ``K`` -- the convex corner on the inside of its turn
    nearest its two segments, within their clearance plus :data:`_WRAP_SLACK`
    -- becomes the disc of radius ``r`` round ``K`` (``r`` the larger clearance
    its two segments keep), every other vertex a disc of radius 0.  The path is
    then the tangents between consecutive discs (outer where both turn the same
    way, inner otherwise) and, round each disc, its arc drawn as a circumscribed
    polygon of pieces turning at most :data:`_WRAP_STEP`, which keeps ``r`` from
    ``K`` (its corners are the vertices; the tangent points lie on the lines
    between).  A disc the path would turn the wrong way round is not bent at and
    goes; a piece that fails the exact check sends the corners at its ends back
    to their vertices (the vertices skipped between them come back), in rounds.
    A path whose pieces still fail, or that would not be shorter, stays as it
    was.  Every piece kept was checked (:func:`_valid`): the path stays valid.
    Paths with a tight segment (:class:`Keep`) are left as they are.

    Returns ``(cat, pid, need, arc)``: the new vertices, their paths, what each
    segment keeps, and which vertices lie on a wrapped arc.
    """
    nv = cat.shape[0]
    first, last, _local = _ends(pid)
    arc0 = np.zeros(nv, dtype=bool)
    v = np.flatnonzero(~first & ~last)
    if v.size == 0:
        return cat, pid, need, arc0
    npaths = int(pid[-1]) + 1
    tight_path = np.zeros(npaths, dtype=bool)
    tight = _tight(keep, need) & ~last
    if tight.any():
        tight_path[pid[tight]] = True
    want = np.maximum(need[v - 1], need[v])
    px, py = cat[:, 0], cat[:, 1]
    ax, ay = px[v] - px[v - 1], py[v] - py[v - 1]
    bx, by = px[v + 1] - px[v], py[v + 1] - py[v]
    turn = np.arctan2(ax * by - ay * bx, ax * bx + ay * by)
    ok = ((want > _ROUND_MIN_CLEARANCE) & (np.abs(turn) > np.radians(3.0))
          & ~tight_path[pid[v]])
    v, want, turn = v[ok], want[ok], turn[ok]
    kx, ky = px.copy(), py.copy()                 # every node a disc of radius 0 at first
    r = np.zeros(nv)
    s = np.zeros(nv)
    if v.size:
        side = np.sign(turn)
        reach = want / np.maximum(np.cos(0.5 * np.abs(turn)), 0.2) + _WRAP_SLACK + 1.0
        cx, cy, ox, oy = keep.cmap.convex_corners(px[v], py[v], float(reach.max()),
                                                  _WRAP_CANDIDATES)
        best = np.full(v.size, np.inf)
        pick = np.full(v.size, -1)
        for j in range(cx.shape[1]):
            qx, qy = cx[:, j], cy[:, j]
            d = np.minimum(_seg_dist(qx, qy, px[v - 1], py[v - 1], px[v], py[v]),
                           _seg_dist(qx, qy, px[v], py[v], px[v + 1], py[v + 1]))
            inside = ((side * _cross(px[v] - px[v - 1], py[v] - py[v - 1],
                                     qx - px[v - 1], qy - py[v - 1]) > 0)
                      & (side * _cross(px[v + 1] - px[v], py[v + 1] - py[v],
                                       qx - px[v], qy - py[v]) > 0)
                      & ((px[v] - qx) * ox[:, j] + (py[v] - qy) * oy[:, j] > 0))
            slack = d - want
            good = np.isfinite(d) & inside & (slack <= _WRAP_SLACK) & (slack < best)
            best = np.where(good, slack, best)
            pick = np.where(good, j, pick)
        has = pick >= 0
        v, side, want, pick = v[has], side[has], want[has], pick[has]
        kx[v] = cx[has, pick]
        ky[v] = cy[has, pick]
        r[v] = want * (1.0 + 1e-9) + 1e-9
        s[v] = side
    if not (r > 0).any():
        return cat, pid, need, arc0
    active = np.ones(nv, dtype=bool)
    # consecutive vertices bending at the same corner the same way are one disc
    same = np.zeros(nv, dtype=bool)
    same[1:] = ((r[1:] > 0) & (r[:-1] > 0) & (kx[1:] == kx[:-1]) & (ky[1:] == ky[:-1])
                & (s[1:] == s[:-1]) & (pid[1:] == pid[:-1]))
    active[same] = False
    r[same] = np.maximum(r[same], r[np.flatnonzero(same) - 1])
    orig_len = np.bincount(pid[:-1][~last[:-1]],
                           weights=np.hypot(*np.diff(cat, axis=0)[~last[:-1]].T),
                           minlength=npaths)
    failed_path = tight_path.copy()
    # each round either returns paths whose every piece was checked in that very build, or
    # sends corners back to their vertices, or (after _WRAP_ROUNDS) leaves whole paths as
    # they were; a path left as it was is its own valid segments, so the rounds end
    for rnd in range(_WRAP_ROUNDS + 3):
        q, qpid, qneed, qarc, bad_nodes, bad_pairs = _wrap_build(keep, cat, pid, need, active,
                                                                 kx, ky, r, s, failed_path)
        if not bad_nodes.size and not bad_pairs:
            # a path that would not be shorter stays as it was
            qlast = np.concatenate([qpid[1:] != qpid[:-1], [True]])
            new_len = np.bincount(qpid[:-1][~qlast[:-1]],
                                  weights=np.hypot(*np.diff(q, axis=0)[~qlast[:-1]].T),
                                  minlength=npaths)
            worse = (new_len > orig_len + 1e-9) & ~failed_path
            if not worse.any():
                return q, qpid, qneed, qarc
            failed_path |= worse
        elif rnd >= _WRAP_ROUNDS:                 # still failing: those paths stay as they were
            failed_path[pid[bad_nodes]] = True
            failed_path[pid[[a for a, _b in bad_pairs]]] = True
        else:
            for a, b in bad_pairs:                # both ends back to points, skipped ones back
                active[a:b + 1] = True
                r[a:b + 1] = 0.0
                s[a:b + 1] = 0.0
                kx[a:b + 1], ky[a:b + 1] = px[a:b + 1], py[a:b + 1]
            r[bad_nodes] = 0.0
            s[bad_nodes] = 0.0
            kx[bad_nodes], ky[bad_nodes] = px[bad_nodes], py[bad_nodes]
    return cat, pid, need, arc0


def _cross(ax, ay, bx, by):
    return ax * by - ay * bx


def _seg_dist(qx, qy, ax, ay, bx, by):
    """Distance from points ``q`` to segments ``a -> b`` (NaN where ``q`` is NaN)."""
    dx, dy = bx - ax, by - ay
    ll = dx * dx + dy * dy
    t = np.clip(((qx - ax) * dx + (qy - ay) * dy) / np.where(ll > 0, ll, 1.0), 0.0, 1.0)
    return np.hypot(ax + t * dx - qx, ay + t * dy - qy)


def _wrap_build(keep, cat, pid, need, active, kx, ky, r, s, failed_path):
    """The wrapped paths for the current discs (see :func:`_wrap_corners`):
    ``(q, qpid, qneed, qarc, bad_nodes, bad_pairs)``, the vertices, their paths, what each
    segment keeps, which lie on arcs, the discs whose arc failed the exact check, and the
    ``(a, b)`` nodes of failed tangents.  The nodes of a path in ``failed_path`` are its own
    vertices, as they were.  Each path's result depends on that path alone."""
    nv = cat.shape[0]
    keep_path = failed_path[pid]
    act = active | keep_path
    rr = np.where(keep_path, 0.0, r)
    ss = np.where(keep_path, 0.0, s)
    kxx = np.where(keep_path, cat[:, 0], kx)
    kyy = np.where(keep_path, cat[:, 1], ky)
    for _ in range(nv):                           # drop the discs bent the wrong way round
        nodes = np.flatnonzero(act)
        a, b = nodes[:-1], nodes[1:]
        pair_ok = pid[a] == pid[b]
        ux, uy, exists = _tangents(kxx, kyy, rr, ss, a, b)
        exists |= (rr[a] == 0) & (rr[b] == 0)     # two points: a segment, maybe of length 0
        inner = np.flatnonzero(pair_ok[:-1] & pair_ok[1:]) + 1   # node index with in and out
        theta = np.arctan2(_cross(ux[inner - 1], uy[inner - 1], ux[inner], uy[inner]),
                           ux[inner - 1] * ux[inner] + uy[inner - 1] * uy[inner])
        n_in = nodes[inner]
        disc = rr[n_in] > 0
        wrong = disc & ((ss[n_in] * theta <= 1e-12)
                        | ~exists[inner - 1] | ~exists[inner])
        if not wrong.any():
            break
        # the first of each run of consecutive wrong discs goes (dropping one changes its
        # neighbours' tangents); a rule within each path, so that a path's result never
        # depends on the others'
        bad_pos = np.zeros(nodes.size, dtype=bool)
        bad_pos[inner[wrong]] = True
        bad_pos[1:] &= ~bad_pos[:-1].copy()
        act[nodes[bad_pos]] = False
    # per node: its output vertices -- a disc's m corners of the circumscribed polygon (its
    # tangent points lie on the straight lines in and out), a point itself
    m = np.zeros(nodes.size, dtype=np.int64)
    th = np.zeros(nodes.size)
    th[inner] = theta
    is_disc = rr[nodes] > 0
    m[is_disc] = np.maximum(np.ceil(np.abs(th[is_disc]) / _WRAP_STEP - 1e-9), 1)
    count = np.where(is_disc, m, 1)
    total = int(count.sum())
    owner = np.repeat(np.arange(nodes.size), count)
    k = np.arange(total) - np.repeat(np.cumsum(count) - count, count)   # place in its node
    node = nodes[owner]
    on_disc = is_disc[owner]
    cxn, cyn, rn, sn = kxx[node], kyy[node], rr[node], ss[node]
    # the arrival direction (pair owner - 1) and the radial angle at the arrival point
    # k - s r left(u_in); the corners at the middles of m equal steps of the turn
    npairs = a.size
    uin = np.clip(owner - 1, 0, max(npairs - 1, 0))
    lin_x, lin_y = _left(ux[uin], uy[uin])
    phi_a = np.arctan2(-sn * lin_y, -sn * lin_x)
    step = th[owner] / np.maximum(m[owner], 1)
    ring = rn / np.cos(0.5 * np.abs(step))
    qx = np.where(on_disc, cxn + ring * np.cos(phi_a + (k + 0.5) * step), cxn)
    qy = np.where(on_disc, cyn + ring * np.sin(phi_a + (k + 0.5) * step), cyn)
    q = np.stack([qx, qy], axis=1)
    qpid = pid[node]
    qarc = on_disc & ~keep_path[node]
    # what the segment from each vertex keeps: along an arc the lesser of its node's two
    # segments; from a node's last vertex to the next node's first (a tangent, with the ends
    # of the arcs it joins) also the least of the original segments it replaces
    lo = nodes[:-1]
    seg_need = np.minimum.reduceat(need[:-1], lo) if lo.size else np.zeros(0)
    arc_need = np.where(is_disc, np.minimum(need[np.maximum(nodes - 1, 0)], need[nodes]),
                        np.inf)
    leaves = k == count[owner] - 1                   # this vertex starts a tangent
    out = np.clip(owner, 0, max(npairs - 1, 0))
    nxt = np.clip(owner + 1, 0, nodes.size - 1)
    tangent_need = np.minimum(np.minimum(seg_need[out], arc_need[owner]), arc_need[nxt]) \
        if npairs else np.zeros(total)
    qneed = np.where(leaves, tangent_need, arc_need[owner])
    qlast = np.concatenate([qpid[1:] != qpid[:-1], [True]])
    qneed = np.where(qlast, 0.0, qneed)
    seg = np.flatnonzero(~qlast)
    good = _valid(keep.cmap.obstacles, keep, q[seg], q[seg + 1], qneed[seg])
    bad = seg[~good]
    bad_arc = bad[~leaves[bad]]
    bad_nodes = np.unique(node[bad_arc])
    bad_tan = bad[leaves[bad]]
    bad_pairs = sorted({(int(nodes[owner[i]]), int(nodes[owner[i] + 1])) for i in bad_tan})
    return q, qpid, qneed, qarc, bad_nodes, bad_pairs


#: Snapping: how far from a vertex (beyond its segments' clearance) corners are looked for,
#: how many, and the offsets (in units of that clearance) tried out from a corner along its
#: outward diagonal: on it at 90 degree turns, a little farther at sharper ones.
_SNAP_REACH = 2.0
_SNAP_CORNERS = 4
_SNAP_OFFSETS = (1.0, 1.1, 1.42)


def _snap(obstacles, keep, cat, v, need) -> np.ndarray:
    """Move vertices ``v`` onto a nearby convex corner of the walls (offset outward by their
    segments' clearance) where that is valid and shortens the path: the taut path bends
    only at corners, and moving toward the chord alone can jam between two of them.
    A vertex of a tight segment goes only to rounded points (see :class:`Keep`).
    Returns how far each vertex moved (the larger coordinate change)."""
    a, p, b = cat[v - 1], cat[v], cat[v + 1]
    clear = np.maximum(need[v - 1], need[v])
    pin = _tight(keep, need[v - 1]) | _tight(keep, need[v])
    cx, cy, ox, oy = keep.cmap.convex_corners(p[:, 0], p[:, 1], _SNAP_REACH + clear.max(),
                                              _SNAP_CORNERS)
    here = np.hypot(*(p - a).T) + np.hypot(*(b - p).T)
    best = here.copy()
    pick = p.copy()
    for j in range(cx.shape[1]):
        for f in _SNAP_OFFSETS:
            off = f * clear                          # at least MARGIN: never on the corner
            q = np.stack([cx[:, j] + off * ox[:, j], cy[:, j] + off * oy[:, j]], axis=1)
            if pin.any():
                q[pin] = np.round(q[pin], POSE_DECIMALS)
            length = np.hypot(*(q - a).T) + np.hypot(*(b - q).T)
            try_ = np.flatnonzero(np.isfinite(length) & (length < best - 1e-9))
            if try_.size == 0:
                continue
            ok = _both_valid(obstacles, keep, a[try_], q[try_], b[try_], need[v[try_] - 1],
                             need[v[try_]])
            won = try_[ok]
            best[won] = length[won]
            pick[won] = q[won]
    cat[v] = pick
    return np.abs(pick - p).max(axis=1, initial=0.0)


def _drop_collinear(p: np.ndarray) -> np.ndarray:
    """Remove vertices inside straight runs of equal steps (always valid to drop)."""
    if p.shape[0] < 3:
        return p
    d = np.diff(p, axis=0)
    same = np.all(np.abs(d[1:] - d[:-1]) < 1e-12, axis=1)
    keep = np.concatenate([[True], ~same, [True]])
    return p[keep]


def tight_segments(keep: Keep, xs: list[np.ndarray], ys: list[np.ndarray]
                   ) -> list[np.ndarray]:
    """Per path, which segments keep less than ``floor + MARGIN`` (one batched query)."""
    if not xs:
        return []
    sizes = np.array([max(x.size - 1, 0) for x in xs])
    a = np.concatenate([np.stack([x[:-1], y[:-1]], 1) for x, y in zip(xs, ys, strict=True)])
    b = np.concatenate([np.stack([x[1:], y[1:]], 1) for x, y in zip(xs, ys, strict=True)])
    low = (keep.cmap.segment_clearance(a[:, 0], a[:, 1], b[:, 0], b[:, 1], cap=keep.loose)
           < keep.loose) if a.size else np.zeros(0, dtype=bool)
    return np.split(low, np.cumsum(sizes)[:-1])


def resample(x: np.ndarray, y: np.ndarray, spacing: float = 1.0, keep: Keep | None = None,
             low: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Insert points so that no step is longer than ``spacing`` (vertices kept).

    With ``keep`` (``exact``, see :class:`Keep`), a segment that keeps less than
    ``floor + MARGIN`` (``low``, per segment, :func:`tight_segments`, if known) gets its
    points only if, rounded as paths.csv writes them, every step between them still keeps
    the floor (else it stays one step: its ends are written as they are).
    """
    if x.size < 2:
        return x, y
    seg = np.hypot(np.diff(x), np.diff(y))
    n = np.maximum(np.ceil(seg / spacing - 1e-9).astype(np.int64), 1)
    base = np.repeat(np.arange(seg.size), n)
    first = np.cumsum(n) - n                      # index of each segment's first point
    t = (np.arange(base.size) - first[base]) / n[base]
    ox = x[base] + t * (x[base + 1] - x[base])
    oy = y[base] + t * (y[base + 1] - y[base])
    ox, oy = np.concatenate([ox, x[-1:]]), np.concatenate([oy, y[-1:]])
    if keep is None or not keep.exact or keep.floor <= 0 or not (n > 1).any():
        return ox, oy
    split = np.flatnonzero(n > 1)
    cm = keep.cmap
    if low is None:
        low = split[cm.segment_clearance(x[split], y[split], x[split + 1], y[split + 1],
                                         cap=keep.loose) < keep.loose]
    else:
        low = split[np.asarray(low, dtype=bool)[split]]
    if low.size == 0:
        return ox, oy
    sub = np.flatnonzero(np.isin(base, low))      # the steps on those segments
    qx, qy = np.round(ox, POSE_DECIMALS), np.round(oy, POSE_DECIMALS)
    ok = cm.segments_clear(qx[sub], qy[sub], qx[sub + 1], qy[sub + 1], keep.floor)
    bad = np.unique(base[sub[~ok]])
    if bad.size == 0:
        return ox, oy
    drop = np.zeros(ox.size, dtype=bool)
    drop[:-1] = np.isin(base, bad)
    drop[first[bad]] = False                      # the segments' own first vertices stay
    return ox[~drop], oy[~drop]


def resample_poses(x: np.ndarray, y: np.ndarray, theta: np.ndarray, spacing: float,
                   radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Poses of a shaped path no farther apart than ``spacing``, the poses given kept.

    Between two poses the position moves on the straight segment and the
    heading turns the short way round, in proportion, as the motion was
    verified; a turn on the spot is split so that no point of the robot
    (``radius`` from its origin) travels more than ``spacing`` between poses.
    """
    if x.size < 2:
        return x, y, theta
    ds = np.hypot(np.diff(x), np.diff(y))
    dth = wrap_degrees(np.diff(theta))
    arc = np.radians(np.abs(dth)) * radius
    n = np.maximum(np.ceil(np.maximum(ds, arc) / spacing - 1e-9).astype(np.int64), 1)
    base = np.repeat(np.arange(ds.size), n)
    first = np.cumsum(n) - n
    t = (np.arange(base.size) - first[base]) / n[base]
    ox = x[base] + t * (x[base + 1] - x[base])
    oy = y[base] + t * (y[base + 1] - y[base])
    oth = theta[base] + t * dth[base]
    return (np.concatenate([ox, x[-1:]]), np.concatenate([oy, y[-1:]]),
            np.concatenate([oth, theta[-1:]]))
