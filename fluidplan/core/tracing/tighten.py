"""Pulling traced paths taut, and spacing their poses.

A traced path is *tightened* by removing vertices while the straight segment
that replaces them touches no blocked cell: the path is pulled taut inside its
own corridor and keeps its homotopy.  Every kept segment is a valid straight
motion (:func:`fluidplan.core.collision.segments_valid`), so the path stays
valid.
"""

from __future__ import annotations

import numpy as np

from ..collision import BlockedFeatures, segments_valid
from ..grid import wrap_degrees

__all__ = ["tighten", "resample", "resample_poses"]


def tighten(obstacles: BlockedFeatures, xs: list[np.ndarray], ys: list[np.ndarray]
            ) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Pull every path taut inside its corridor by removing vertices.

    Repeatedly, for alternating interior vertices of every path at once, the
    vertex is dropped when the segment joining its neighbours touches no
    blocked cell.  The end points never move; each kept segment is a valid
    straight motion, so the path stays valid and keeps its homotopy.
    """
    if not xs:
        return [], []
    parts = [_drop_collinear(np.stack([x, y], axis=1)) for x, y in zip(xs, ys, strict=True)]
    lens = np.array([p.shape[0] for p in parts])
    cat = np.concatenate(parts, axis=0)
    pid = np.repeat(np.arange(len(parts)), lens)
    # a vertex whose test failed is not tried again until a neighbour of it goes
    stale = np.zeros(cat.shape[0], dtype=bool)
    parity = 0
    quiet_rounds = 0
    while quiet_rounds < 2 and cat.shape[0]:
        first = np.concatenate([[True], pid[1:] != pid[:-1]])
        last = np.concatenate([pid[1:] != pid[:-1], [True]])
        local = np.arange(cat.shape[0]) - np.maximum.accumulate(
            np.where(first, np.arange(cat.shape[0]), 0))
        cand = np.flatnonzero(~first & ~last & ((local % 2) == parity) & ~stale)
        removed = 0
        if cand.size:
            a, b = cat[cand - 1], cat[cand + 1]
            ok = segments_valid(obstacles, a[:, 0], a[:, 1], b[:, 0], b[:, 1])
            stale[cand[~ok]] = True
            removed = int(ok.sum())
            if removed:
                gone = cand[ok]
                stale[gone - 1] = False
                stale[gone + 1] = False
                keep = np.ones(cat.shape[0], dtype=bool)
                keep[gone] = False
                cat, pid, stale = cat[keep], pid[keep], stale[keep]
        quiet_rounds = quiet_rounds + 1 if removed == 0 else 0
        parity ^= 1
    bounds = np.concatenate([[0], np.cumsum(np.bincount(pid, minlength=len(parts)))])
    return ([cat[bounds[i]:bounds[i + 1], 0].copy() for i in range(len(parts))],
            [cat[bounds[i]:bounds[i + 1], 1].copy() for i in range(len(parts))])


def _drop_collinear(p: np.ndarray) -> np.ndarray:
    """Remove vertices inside straight runs of equal steps (always valid to drop)."""
    if p.shape[0] < 3:
        return p
    d = np.diff(p, axis=0)
    same = np.all(np.abs(d[1:] - d[:-1]) < 1e-12, axis=1)
    keep = np.concatenate([[True], ~same, [True]])
    return p[keep]


def resample(x: np.ndarray, y: np.ndarray, spacing: float = 1.0
             ) -> tuple[np.ndarray, np.ndarray]:
    """Insert points so that no step is longer than ``spacing`` (vertices kept)."""
    if x.size < 2:
        return x, y
    seg = np.hypot(np.diff(x), np.diff(y))
    n = np.maximum(np.ceil(seg / spacing - 1e-9).astype(np.int64), 1)
    base = np.repeat(np.arange(seg.size), n)
    first = np.cumsum(n) - n                      # index of each segment's first point
    t = (np.arange(base.size) - first[base]) / n[base]
    ox = x[base] + t * (x[base + 1] - x[base])
    oy = y[base] + t * (y[base + 1] - y[base])
    return np.concatenate([ox, x[-1:]]), np.concatenate([oy, y[-1:]])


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
