"""An independent footprint checker for shaped robots: exact pose clearance, proven motions.

Frames
------
The footprint is a simple polygon in the body frame: body ``x`` forward,
body ``y`` to the left, the origin the point a pose names and the robot turns
about.  A pose ``(x, y, theta)`` is in the grid frame (x = column, y = row, the
row axis pointing *down* the screen) with ``theta`` in **degrees,
counter-clockwise as seen on the screen**, so

* forward = ``(cos t, -sin t)`` in (col, row), and
* left    = ``(-sin t, -cos t)``;

``theta = 0`` faces +column, ``theta = 90`` faces row 0.  A body point
``(bx, by)`` lands at ``(x + bx cos t - by sin t, y - bx sin t - by cos t)``.
Blocked cells are closed unit squares, the outside of the map blocked (the
geometry of :mod:`.clearance`).

Pose clearance (exact)
    The distance between the closed polygon and the union of blocked squares:
    0 when they touch or overlap.  It is the exact minimum clearance of the
    polygon's boundary (a closed polyline, :meth:`.ClearanceField.polylines`),
    unless a blocked square lies wholly inside the polygon -- then its centre
    is inside, found by scanlines through the cell centres of the polygon's
    bounding box (even-odd crossings, prefix sums of blocked cells per row).

Motions (a proof)
    Between consecutive poses the translation is interpolated linearly and the
    heading the short way round.  A body point at radius ``rho <= r_max`` (the
    farthest vertex) moves at most ``|dp| dt + rho |dtheta| dt`` when the
    parameter advances by ``dt``, so with ``n = ceil((|dp| + r_max |dtheta|) /
    delta)`` equal steps no point of the robot moves more than ``delta``
    between samples, and every intermediate configuration is within ``delta /
    2`` of a sample, point by point.  If every sample has clearance
    ``> delta / 2``, no intermediate configuration meets a blocked square.  A
    motion that fails the test is retried with ``delta / 4`` down to
    ``min_delta``; a sample with clearance 0 is a definite collision, anything
    else left is reported as unproven.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .clearance import ClearanceField

__all__ = ["place", "pose_clearance", "check_motion", "MotionCheck"]


def place(polygon, x, y, theta):
    """Footprint vertices in the grid frame, ``(n, k, 2)`` for ``n`` poses (theta in degrees)."""
    poly = np.asarray(polygon, float).reshape(-1, 2)
    x = np.atleast_1d(np.asarray(x, float))
    y = np.atleast_1d(np.asarray(y, float))
    t = np.radians(np.atleast_1d(np.asarray(theta, float)))
    c, s = np.cos(t)[:, None], np.sin(t)[:, None]
    bx, by = poly[None, :, 0], poly[None, :, 1]
    gx = x[:, None] + bx * c - by * s
    gy = y[:, None] - bx * s - by * c
    return np.stack([gx, gy], axis=-1)


def _field(free_or_field) -> ClearanceField:
    if isinstance(free_or_field, ClearanceField):
        return free_or_field
    return ClearanceField(free_or_field)


def _contains_blocked(fld: ClearanceField, verts: np.ndarray) -> np.ndarray:
    """Per pose: is some blocked cell centre strictly inside the polygon?  (n, k, 2) input."""
    n, k, _ = verts.shape
    out = np.zeros(n, bool)
    if n == 0:
        return out
    h, w = fld.shape
    blocked = ~fld.free
    pre = np.zeros((h, w + 1), np.int32)
    pre[:, 1:] = np.cumsum(blocked, axis=1)
    ys = verts[..., 1]
    r0 = np.clip(np.ceil(ys.min(axis=1)), 0, h).astype(np.int64)
    r1 = np.clip(np.floor(ys.max(axis=1)), -1, h - 1).astype(np.int64)
    cnt = np.maximum(r1 - r0 + 1, 0)
    tot = int(cnt.sum())
    if tot == 0:
        return out
    pose = np.repeat(np.arange(n), cnt)
    row = r0[pose] + (np.arange(tot) - np.repeat(np.cumsum(cnt) - cnt, cnt))
    a = verts[pose]
    b = np.roll(a, -1, axis=1)
    ya, yb = a[..., 1], b[..., 1]
    yr = row[:, None].astype(float)
    # half-open rule: an edge crosses the scanline when exactly one end is below it
    crosses = (ya <= yr) != (yb <= yr)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = a[..., 0] + (yr - ya) / (yb - ya) * (b[..., 0] - a[..., 0])
    xc = np.where(crosses, xc, np.inf)
    xc.sort(axis=1)
    hit = np.zeros(tot, bool)
    for j in range(0, k - 1, 2):
        x0, x1 = xc[:, j], xc[:, j + 1]
        live = np.isfinite(x1)
        c0 = np.clip(np.floor(np.where(live, x0, 0)) + 1, 0, w).astype(np.int64)   # > x0
        c1 = np.clip(np.ceil(np.where(live, x1, 0)) - 1, -1, w - 1).astype(np.int64)  # < x1
        ok = live & (c1 >= c0)
        hit |= ok & ((pre[row, np.clip(c1 + 1, 0, w)] - pre[row, c0]) > 0)
    np.logical_or.at(out, pose, hit)
    return out


def pose_clearance(free_or_field, polygon, x, y, theta) -> np.ndarray:
    """Exact clearance (cells) of the footprint at each pose; 0 when touching/overlapping.

    ``x, y, theta`` are scalars or equal-length arrays (``theta`` in degrees,
    counter-clockwise on screen; see the module docstring).
    """
    fld = _field(free_or_field)
    verts = place(polygon, x, y, theta)
    rings = np.concatenate([verts, verts[:, :1]], axis=1)
    clr = fld.polylines(list(rings))
    pos = clr > 0
    if pos.any():
        inside = _contains_blocked(fld, verts[pos])
        clr[np.flatnonzero(pos)[inside]] = 0.0
    return clr


@dataclass
class MotionCheck:
    """The verdict on a sequence of poses.

    ``ok`` is True only when every pose is free and every motion is proven
    free.  ``pose_clearance`` holds each pose's exact clearance (cells).
    ``first_bad_pose`` is the first pose with clearance 0 (or None);
    ``first_bad_motion`` the first motion ``i -> i+1`` not proven free, with
    ``motion_t`` the parameter of its worst sample and ``motion_status``
    ``"collision"`` (a sample touches a blocked square) or ``"unproven"``.
    ``samples`` counts the poses evaluated.
    """

    ok: bool
    pose_clearance: np.ndarray
    first_bad_pose: int | None
    first_bad_motion: int | None
    motion_t: float | None
    motion_status: str | None
    samples: int
    delta: float

    def describe(self) -> str:
        if self.ok:
            return f"all {len(self.pose_clearance)} poses and motions proven free"
        parts = []
        if self.first_bad_pose is not None:
            parts.append(f"pose {self.first_bad_pose} touches a blocked cell")
        if self.first_bad_motion is not None:
            parts.append(f"motion {self.first_bad_motion} {self.motion_status} at "
                         f"t={self.motion_t:.4f}")
        return "; ".join(parts)


def check_motion(free_or_field, polygon, xs, ys, thetas, delta: float = 0.1,
                 min_delta: float = 1.0 / 256, max_samples: int = 2_000_000) -> MotionCheck:
    """Prove every pose and every motion between consecutive poses collision free.

    Parameters
    ----------
    free_or_field : numpy.ndarray or ClearanceField
        The map.
    polygon : array_like
        ``(k, 2)`` body-frame footprint (x forward, y left), cells.
    xs, ys, thetas : array_like
        Poses (grid frame; ``thetas`` in degrees counter-clockwise on screen).
    delta : float
        Largest motion of any robot point between samples, cells; a sample
        must have clearance ``> delta / 2``.
    min_delta : float
        Smallest ``delta`` tried on motions that fail at ``delta``.
    max_samples : int
        Cap on the samples of one refinement round.

    Returns
    -------
    MotionCheck
    """
    fld = _field(free_or_field)
    poly = np.asarray(polygon, float).reshape(-1, 2)
    xs = np.atleast_1d(np.asarray(xs, float))
    ys = np.atleast_1d(np.asarray(ys, float))
    th = np.atleast_1d(np.asarray(thetas, float))
    npose = len(xs)
    pc = pose_clearance(fld, poly, xs, ys, th)
    bad_pose = np.flatnonzero(pc <= 0)
    first_pose = int(bad_pose[0]) if len(bad_pose) else None
    rmax = float(np.max(np.hypot(poly[:, 0], poly[:, 1])))
    nmot = max(npose - 1, 0)
    dx = np.diff(xs)
    dy = np.diff(ys)
    dth = (np.diff(th) + 180.0) % 360.0 - 180.0  # the short way round
    sweep = np.hypot(dx, dy) + rmax * np.radians(np.abs(dth))
    status = np.full(nmot, "", dtype=object)
    worst_t = np.full(nmot, np.nan)
    todo = np.flatnonzero(~((pc[:-1] <= 0) | (pc[1:] <= 0))) if nmot else np.zeros(0, int)
    # motions whose end poses already collide are collisions at t = 0 or 1
    for i in range(nmot):
        if pc[i] <= 0 or pc[i + 1] <= 0:
            status[i] = "collision"
            worst_t[i] = 0.0 if pc[i] <= 0 else 1.0
    d = float(delta)
    samples = npose
    while len(todo):
        nsteps = np.maximum(np.ceil(sweep[todo] / d), 1).astype(np.int64)
        if int((nsteps - 1).sum()) > max_samples:
            status[todo] = "unproven"
            break
        inner = nsteps - 1  # the end poses are already known
        mot = np.repeat(todo, inner)
        j = np.arange(int(inner.sum())) - np.repeat(np.cumsum(inner) - inner, inner) + 1
        t = j / np.repeat(nsteps, inner)
        if len(mot):
            c = pose_clearance(fld, poly, xs[mot] + t * dx[mot], ys[mot] + t * dy[mot],
                               th[mot] + t * dth[mot])
        else:
            c = np.zeros(0)
        samples += len(mot)
        fail_sample = c <= d / 2
        ends_fail = (pc[todo] <= d / 2) | (pc[todo + 1] <= d / 2)
        failed = ends_fail.copy()
        if len(mot):
            fm = np.zeros(nmot, bool)
            np.logical_or.at(fm, mot, fail_sample)
            failed |= fm[todo]
            coll = np.zeros(nmot, bool)
            np.logical_or.at(coll, mot, c <= 0)
            for i in np.unique(mot[c <= 0]):
                sel = (mot == i) & (c <= 0)
                status[i] = "collision"
                worst_t[i] = float(t[sel][0])
        done = ~failed
        status[todo[done]] = "ok"
        still = todo[failed & (status[todo] != "collision")]
        if len(mot):
            for i in still:
                sel = mot == i
                if sel.any():
                    worst_t[i] = float(t[sel][np.argmin(c[sel])])
        if d / 4 < min_delta:
            status[still] = "unproven"
            break
        d /= 4
        todo = still
    bad_mot = [i for i in range(nmot) if status[i] != "ok"]
    first_mot = bad_mot[0] if bad_mot else None
    return MotionCheck(
        ok=first_pose is None and first_mot is None,
        pose_clearance=pc,
        first_bad_pose=first_pose,
        first_bad_motion=first_mot,
        motion_t=None if first_mot is None else float(worst_t[first_mot]),
        motion_status=None if first_mot is None else str(status[first_mot]),
        samples=samples,
        delta=float(delta),
    )
