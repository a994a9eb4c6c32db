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
    whenever ``keep`` is given, which implies touching nothing)."""
    if keep is None:
        return segments_valid(obstacles, a[:, 0], a[:, 1], b[:, 0], b[:, 1])
    return keep.cmap.segments_clear(a[:, 0], a[:, 1], b[:, 0], b[:, 1], need)


def _both_valid(obstacles, keep, a, q, b, need_aq, need_qb) -> np.ndarray:
    """Which vertices ``q`` leave both segments ``a -> q`` and ``q -> b`` valid (one query)."""
    n = q.shape[0]
    ok = _valid(obstacles, keep, np.concatenate([a, q]), np.concatenate([q, b]),
                np.concatenate([need_aq, need_qb]))
    return ok[:n] & ok[n:]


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
            cat, pid, need = _round_corners(obstacles, keep, cat, pid, need)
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
    here = cmap.points(x, y)
    v = np.flatnonzero(~first & ~last & (here < keep.prefer))
    if v.size:
        best = np.minimum(here[v], keep.prefer)
        bx, by = x[v].copy(), y[v].copy()
        angles = np.arange(8) * (np.pi / 4)
        for step in _CENTRE_STEPS:
            for ang in angles:
                qx = x[v] + step * np.cos(ang)
                qy = y[v] + step * np.sin(ang)
                gain = np.minimum(cmap.points(qx, qy), keep.prefer)
                better = gain > best + 1e-9
                bx, by, best = np.where(better, qx, bx), np.where(better, qy, by), \
                    np.where(better, gain, best)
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
            v = np.flatnonzero(live & ((local % 2) == parity))
            if v.size == 0:
                continue
            if keep is not None:
                moved[v] = _snap(obstacles, keep, cat, v, need)
            a, p, b = cat[v - 1], cat[v], cat[v + 1]
            ab = b - a
            ll = (ab * ab).sum(axis=1)
            t = np.clip(((p - a) * ab).sum(axis=1) / np.where(ll > 0, ll, 1.0), 0.0, 1.0)
            target = a + t[:, None] * ab
            lo = np.zeros(v.size)                 # a fraction known to be valid
            hi = np.ones(v.size)                  # the fraction to try
            pin = pinned[v]
            for _k in range(_RELAX_BISECTIONS):
                q = _moved(p, hi, target, pin)
                ok = _both_valid(obstacles, keep, a, q, b, need[v - 1], need[v])
                lo = np.where(ok, hi, lo)
                if ok.all():
                    break
                hi = np.where(ok, hi, 0.5 * (lo + hi))
            q = _moved(p, lo, target, pin)
            move = q - p
            cat[v] = q
            moved[v] = np.maximum(moved[v], np.abs(move).max(axis=1))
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


def _round_corners(obstacles, keep, cat, pid, need):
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
    paths.csv's lattice and the three segments they make are tested instead.
    """
    for _ in range(_ROUND_ROUNDS):
        first, last, _local = _ends(pid)
        v = np.flatnonzero(~first & ~last)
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
        cat, pid, need = new_cat, new_pid, new_need
    return cat, pid, need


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
