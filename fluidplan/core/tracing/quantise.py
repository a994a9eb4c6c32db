"""Point paths as they will be written: poses on the lattice of the output's precision.

``paths.csv`` writes ``col, row`` with :data:`~fluidplan.core.path.POSE_DECIMALS`
decimals.  A path valid in float64 may not be once rounded: a streamline
running 1e-4 cells from a wall, or a start 0.4999 cells off its cell centre,
lands *on* the wall's edge when written, and the segment check (closed
squares: touching counts) fails.  So every point path is rounded here, in the
core, and checked again as rounded (:func:`~fluidplan.core.collision.segments_valid`,
the planner's own exact check).  Where rounding broke the path, its poses move
among the lattice points around their exact positions -- each at most one
lattice step (1e-3 cells) from where the tracer put it -- until every segment
is valid again; failing that, a pose inside the path whose neighbours see each
other is dropped.  What no such repair saves is reported, never written.
"""

from __future__ import annotations

import numpy as np

from ..collision import BlockedFeatures, points_free, segments_valid
from ..path import POSE_DECIMALS

__all__ = ["quantise_paths"]

#: Rounds of segment repair (each may let a neighbour's repair succeed).
_ROUNDS = 3


def _valid_segments(obs: BlockedFeatures, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """For each pose i < n-1: the segment i -> i+1 is valid; a lone pose: it is free."""
    if x.size == 1:
        return segments_valid(obs, x, y, x, y)
    return segments_valid(obs, x[:-1], y[:-1], x[1:], y[1:])


def _repair(obs: BlockedFeatures, x: np.ndarray, y: np.ndarray, qx: np.ndarray,
            qy: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray, bool]:
    """One path: ``(qx, qy, ok)`` with the rounded poses repaired where they can be.

    First every pose that rounds onto a blocked square goes to the nearest free lattice
    point around it; then the two ends of each segment still touching one try the
    lattice points around them together (nearest first) until the segment and its two
    neighbours are valid; last, a pose inside the path whose neighbours see each other
    is dropped.
    """
    n = qx.size
    free = points_free(obs, qx, qy)
    for k in np.flatnonzero(~free):
        for cx, cy in _corners(x[k], y[k], scale):
            if points_free(obs, np.array([cx]), np.array([cy]))[0]:
                qx[k], qy[k] = cx, cy
                break
    for _ in range(_ROUNDS):
        ok = _valid_segments(obs, qx, qy)
        if ok.all():
            return qx, qy, True
        if n == 1:
            break
        for k in np.flatnonzero(~ok):
            _repair_segment(obs, x, y, qx, qy, int(k), scale)
    ok = _valid_segments(obs, qx, qy)
    if ok.all():
        return qx, qy, True
    # last resort, inside the path: drop a pose whose neighbours see each other
    keep = np.ones(n, dtype=bool)
    for k in range(1, n - 1):
        if (not ok[k - 1] or not ok[k]) and keep[k - 1]:
            if segments_valid(obs, qx[k - 1:k], qy[k - 1:k], qx[k + 1:k + 2],
                              qy[k + 1:k + 2])[0]:
                keep[k] = False
    qx, qy = qx[keep], qy[keep]
    return qx, qy, bool(_valid_segments(obs, qx, qy).all())


def _repair_segment(obs, x, y, qx, qy, k: int, scale: float) -> None:
    """Move the ends of segment ``k`` (poses k, k+1) among the lattice points around them
    so that it and its neighbouring segments are valid; leaves them if none does."""
    lo, hi = max(k - 1, 0), min(k + 2, qx.size - 1)
    options = [[(qx[j], qy[j])] + _corners(x[j], y[j], scale) for j in (k, k + 1)]
    combos = sorted(((a, b) for a in options[0] for b in options[1]),
                    key=lambda ab: (ab[0][0] - x[k]) ** 2 + (ab[0][1] - y[k]) ** 2
                    + (ab[1][0] - x[k + 1]) ** 2 + (ab[1][1] - y[k + 1]) ** 2)
    for a, b in combos:
        tx, ty = qx[lo:hi + 1].copy(), qy[lo:hi + 1].copy()
        tx[k - lo], ty[k - lo] = a
        tx[k + 1 - lo], ty[k + 1 - lo] = b
        if _valid_segments(obs, tx, ty).all():
            (qx[k], qy[k]), (qx[k + 1], qy[k + 1]) = a, b
            return


def _corners(x: float, y: float, scale: float):
    """The lattice points around ``(x, y)``, nearest first."""
    fx, fy = np.floor(x * scale), np.floor(y * scale)
    pts = [((fx + i) / scale, (fy + j) / scale) for i in (0, 1) for j in (0, 1)]
    return sorted(pts, key=lambda p: (p[0] - x) ** 2 + (p[1] - y) ** 2)


def quantise_paths(obs: BlockedFeatures, xs: list[np.ndarray], ys: list[np.ndarray],
                   decimals: int = POSE_DECIMALS
                   ) -> tuple[list[np.ndarray], list[np.ndarray], list[bool]]:
    """Every path rounded to ``decimals`` and repaired (see the module); returns the
    rounded poses and, per path, whether it is valid as rounded."""
    if not xs:
        return [], [], []
    lens = np.array([x.size for x in xs])
    bounds = np.concatenate([[0], np.cumsum(lens)])
    cx, cy = np.concatenate(xs), np.concatenate(ys)
    qx, qy = np.round(cx, decimals), np.round(cy, decimals)
    # one batched check of every segment; only the paths with a bad one are repaired
    seg = segments_valid(obs, qx[:-1], qy[:-1], qx[1:], qy[1:]) if cx.size > 1 else \
        np.ones(0, dtype=bool)
    lone = segments_valid(obs, qx, qy, qx, qy)
    out_x, out_y, good = [], [], []
    scale = 10.0 ** decimals
    for j in range(len(xs)):
        a, b = bounds[j], bounds[j + 1]
        px, py = qx[a:b], qy[a:b]
        fine = bool(lone[a:b].all() and seg[a:b - 1].all()) if b > a else True
        if not fine:
            px, py, fine = _repair(obs, cx[a:b], cy[a:b], px.copy(), py.copy(), scale)
        out_x.append(px)
        out_y.append(py)
        good.append(fine)
    return out_x, out_y, good
